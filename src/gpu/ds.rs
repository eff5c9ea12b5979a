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

// The f32 kernel's compensated Horner scheme on the CPU, operation for operation as
// shaders/robot/diffs_wide.wgsl writes it (Rust neither reassociates nor contracts f32
// operations): the model its accuracy is tested on (below). An error-free transformation has
// one exact result, so the product's error is taken from f64 (a product of two f32 is exact
// there) instead of Dekker's splitting. The CPU's own f32 robot keeps forming the differences
// in f64 (models::robot::Robot::diffs): with this scheme in its place the default sweep in f32
// took 2.4-3.0 s against 1.75-1.94 s (docs/PERFORMANCE.md, 2026-12-17).

/// a + b = s + e exactly (Knuth's TwoSum).
#[inline(always)]
pub fn two_sum(a: f32, b: f32) -> (f32, f32) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

/// s + e for |a| >= |b| (Dekker's FastTwoSum).
#[inline(always)]
pub fn fast_two_sum(a: f32, b: f32) -> (f32, f32) {
    let s = a + b;
    (s, b - (s - a))
}

/// a b = p + e exactly (barring underflow).
#[inline(always)]
pub fn two_prod(a: f32, b: f32) -> (f32, f32) {
    let p = a * b;
    (p, (a as f64 * b as f64 - p as f64) as f32)
}

/// The sum of two pairs (ds.wgsl's ds_add).
#[inline(always)]
pub fn ds_add(a: (f32, f32), b: (f32, f32)) -> (f32, f32) {
    let s = two_sum(a.0, b.0);
    fast_two_sum(s.0, s.1 + (a.1 + b.1))
}

/// e (c_0 + e (c_1 + ... + e c_{n-1})) by the compensated Horner scheme (Graillat, Langlois
/// and Louvet 2005) with the coefficients as pairs (hi, lo) and e = e.0 + e.1: the f32 Horner
/// value s and, alongside, the Horner sum r of its rounding errors (each TwoProd and TwoSum
/// error, the coefficients' low halves and s e.1), returned as the normalised pair s + r. As
/// accurate as Horner in twice the precision (measured on lavapipe: error within 3e-14 of
/// sum |c_k e^k|, against 1.4e-14 for Horner on double-f32 pairs) for fewer operations: one
/// TwoProd and one TwoSum per coefficient, the error sum in plain f32, where the pair Horner
/// takes a pair sum and a pair product. shaders/robot/diffs_wide.wgsl evaluates the same
/// sequence.
#[inline(always)]
pub fn comp_horner(hi: &[f32], lo: &[f32], e: (f32, f32)) -> (f32, f32) {
    let n = hi.len();
    let (mut s, mut r) = (hi[n - 1], lo[n - 1]);
    for k in (0..n - 1).rev() {
        let p = two_prod(s, e.0);
        let q = two_sum(p.0, hi[k]);
        r = r * e.0 + (((p.1 + q.1) + lo[k]) + s * e.1);
        s = q.0;
    }
    let p = two_prod(s, e.0);
    fast_two_sum(p.0, p.1 + (r * e.0 + s * e.1))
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The error-free transformations are exact over check_inputs (in f64 a sum or product of
    /// two f32 is exact), and the pair sum is within 2^-44 of the larger operand.
    #[test]
    fn cpu_transformations_are_exact() {
        for [a, b, c, d] in check_inputs() {
            let (s, e) = two_sum(a, c);
            assert_eq!(s as f64 + e as f64, a as f64 + c as f64);
            let (p, e) = two_prod(a, c);
            assert_eq!(p as f64 + e as f64, a as f64 * c as f64);
            let (x, y) = (a as f64 + b as f64, c as f64 + d as f64);
            let (h, l) = ds_add((a, b), (c, d));
            assert!((h as f64 + l as f64 - (x + y)).abs() <= 2f64.powi(-44) * x.abs().max(y.abs()));
        }
    }

    /// The compensated Horner value against the polynomial in f64 (whose own error is ~2^-52 of
    /// sum |c_k e^k|): within 2^-42 of that sum, on the scales of the robot's expansions
    /// (|e| from 1e-7 to 1, coefficients over four decades, either sign), and far more accurate
    /// than plain f32 Horner on near-cancelling sums.
    #[test]
    fn compensated_horner_is_as_accurate_as_twice_f32() {
        let mut rng = crate::rng::SplitMix(7);
        let mut worst_plain = 0.0f64;
        for k in 0..20_000 {
            let n = 1 + k % 5;
            let e = (rng.next_f64() - 0.5) * 10f64.powf(-7.0 * rng.next_f64());
            let (eh, el) = pair(e);
            let (mut hi, mut lo, mut c) = (vec![], vec![], vec![]);
            for _ in 0..n {
                let (h, l) = pair((rng.next_f64() - 0.5) * 10f64.powf(4.0 * rng.next_f64() - 2.0));
                hi.push(h);
                lo.push(l);
                c.push(h as f64 + l as f64);
            }
            let x = eh as f64 + el as f64;
            let (mut exact, mut plain, mut scale) = (0.0f64, 0.0f32, 0.0f64);
            for j in (0..n).rev() {
                exact = (exact + c[j]) * x;
                plain = (plain + hi[j]) * eh;
                scale += (c[j] * x.powi(j as i32 + 1)).abs();
            }
            let (s, r) = comp_horner(&hi, &lo, (eh, el));
            assert!(r.abs() <= s.abs() * f32::EPSILON || s == 0.0, "pair not normalised: {s} {r}");
            let err = (s as f64 + r as f64 - exact).abs() / scale;
            assert!(err <= 2f64.powi(-42), "n {n} e {e:e}: error {err:e} of the terms' sum");
            worst_plain = worst_plain.max((plain as f64 - exact).abs() / scale);
        }
        assert!(worst_plain > 2f64.powi(-26), "plain f32 Horner {worst_plain:e}: the check would not tell the two apart");
    }
}
