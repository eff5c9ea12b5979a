//! Double-f32 arithmetic for f32 kernels (`shaders/ds.wgsl`: TwoSum, Dekker's product with a
//! bit-mask split, sum and product of pairs) and its check on an adapter: the error-free
//! transformations are exact only where the driver evaluates f32 `+ - *` as written (no
//! reassociation), which WGSL does not promise, so a kernel that relies on them asks
//! [`GpuContext::double_f32`] first.

use super::{Binding, GpuContext, GpuError, Kernel, Prelude};

/// The double-f32 functions, appended to an f32 kernel.
pub const DS_WGSL: &str = include_str!("../../shaders/ds.wgsl");

/// The check kernel: per item (a, b, c, d) it writes two_sum(a, c), two_prod(a, c),
/// ds_add((a, b), (c, d)) and ds_mul((a, b), (c, d)); binding 1 holds DS_ONE.
const CHECK_WGSL: &str = "
@group(0) @binding(0) var<storage, read> inp: array<f32>;
@group(0) @binding(1) var<storage, read> one: array<f32>;
@group(0) @binding(2) var<storage, read_write> out: array<f32>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let k = gid.x;
    if (k >= arrayLength(&inp) / 4u) {
        return;
    }
    DS_ONE = one[0];
    let x = vec2<f32>(inp[4u * k], inp[4u * k + 1u]);
    let y = vec2<f32>(inp[4u * k + 2u], inp[4u * k + 3u]);
    let r = array<vec2<f32>, 4>(two_sum(x.x, y.x), two_prod(x.x, y.x), ds_add(x, y), ds_mul(x, y));
    for (var j = 0u; j < 4u; j = j + 1u) {
        out[8u * k + 2u * j] = r[j].x;
        out[8u * k + 2u * j + 1u] = r[j].y;
    }
}
";

/// What [`check`] found over its inputs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DsCheck {
    /// Items checked.
    pub items: usize,
    /// Items whose TwoSum was not exact (s + e != a + b).
    pub inexact_sums: usize,
    /// Items whose Dekker product was not exact (p + e != a b).
    pub inexact_products: usize,
    /// Largest error of ds_add (relative to the larger operand) and of ds_mul (relative to the
    /// product) against f64.
    pub worst_relative: f64,
}

impl DsCheck {
    /// Whether the transformations were exact and the pair operations within 2^-40.
    pub fn ok(&self) -> bool {
        self.inexact_sums == 0 && self.inexact_products == 0 && self.worst_relative <= 2f64.powi(-40)
    }
}

/// The f32 pair (hi, lo) nearest to x.
pub fn pair(x: f64) -> (f32, f32) {
    let hi = x as f32;
    (hi, (x - hi as f64) as f32)
}

/// Inputs of the check: pairs of f64 values rounded to (hi, lo), of either sign, across
/// 2^-20..2^20 (the scaled pressures and states of the kernels), with near-cancellations.
pub fn check_inputs() -> Vec<[f32; 4]> {
    let mut rng = crate::rng::SplitMix(0x0d5e_ed5e);
    let mut v = vec![];
    for k in 0..4096i32 {
        let e = k % 41 - 20;
        let mut u = || (rng.next_f64() * 2.0 - 1.0) * 2f64.powi(e);
        let (a, b) = (u(), u());
        let (x, y) = (pair(a), pair(if k % 7 == 0 { -a * (1.0 + 1e-6) } else { b }));
        v.push([x.0, x.1, y.0, y.1]);
    }
    v
}

/// Run the double-f32 functions on the adapter over `inputs` and compare with f64 (in which
/// a sum or a product of two f32 is exact).
pub fn check(ctx: &GpuContext, inputs: &[[f32; 4]]) -> Result<DsCheck, GpuError> {
    let k = Kernel::new("ds_check", &Prelude::new(false), &[CHECK_WGSL, DS_WGSL]);
    let flat: Vec<f64> = inputs.iter().flatten().map(|&x| x as f64).collect();
    let out = ctx.run(&k, &[Binding::Reals(&flat), Binding::Reals(&[1.0])], 8 * inputs.len(), inputs.len(), false)?;
    let mut c = DsCheck { items: inputs.len(), inexact_sums: 0, inexact_products: 0, worst_relative: 0.0 };
    for (i, o) in inputs.iter().zip(out.chunks(8)) {
        let [a, b, x, y] = i.map(|v| v as f64);
        c.inexact_sums += usize::from(o[0] + o[1] != a + x);
        c.inexact_products += usize::from(o[2] + o[3] != a * x);
        let (p, q) = (a + b, x + y);
        let add = (o[4] + o[5] - (p + q)).abs() / p.abs().max(q.abs()).max(f64::MIN_POSITIVE);
        let mul = (o[6] + o[7] - p * q).abs() / (p * q).abs().max(f64::MIN_POSITIVE);
        c.worst_relative = c.worst_relative.max(add).max(mul);
    }
    Ok(c)
}
