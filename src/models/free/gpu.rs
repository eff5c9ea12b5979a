//! The FREE kernel (shaders/free/free.wgsl): one invocation per (alpha, beta, gamma, V) case,
//! f32 or f64. This module owns its uniform block ([`FreeUniform`], with its WGSL twin
//! [`FreeUniform::WGSL`] emitted into the prelude; a naga test checks that both agree), the
//! table and output layouts, and the decoding of outcomes.

use super::kinematics::{Fiber, FreeOutcome, Objective, Status, MAX_NEWTON};
use super::scene::FreeParams;
use super::FreeKey;
use crate::gpu::{Binding, GpuContext, GpuError, Kernel, Layout, Prelude};
use crate::model::Cases;
use crate::scene::Space;

/// The kernel's WGSL.
pub const FREE_WGSL: &str = include_str!("../../../shaders/free/free.wgsl");

/// Uniform block of the FREE kernel.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub struct FreeUniform {
    /// First case of the dispatch (range mode).
    pub base: u32,
    /// Cases in the dispatch.
    pub count: u32,
    /// 1: the cases are the list binding's, 0: `base..base + count`.
    pub list: u32,
    /// Padding.
    pub pad: u32,
    /// Per slot (alpha, beta, gamma, volume): number of values.
    pub len: [u32; 4],
    /// Per slot: the slot index of case i is (i / stride) % len.
    pub stride: [u32; 4],
    /// Per slot: offset of its values in the table.
    pub off: [u32; 4],
}

impl FreeUniform {
    /// The same block in WGSL (uniform arrays need 16-byte strides, hence vec4).
    pub const WGSL: &'static str = "struct FreeUniform {\n    base: u32,\n    count: u32,\n    list: u32,\n    pad: u32,\n    len: vec4<u32>,\n    stride: vec4<u32>,\n    off: vec4<u32>,\n};\n";
}

/// The head of the table binding: r, L, the targets R^, lambda_x^, delta^ and Q (row-major);
/// the slot values follow at the uniform's offsets.
pub fn table_layout() -> Layout {
    Layout::new("TAB").field("r", 1).field("l", 1).field("helix_radius", 1).field("lambda_x", 1).field("twist", 1).field("q", 9)
}

/// Per-case output.
pub fn output_layout() -> Layout {
    let mut l = Layout::new("OUT");
    for f in ["status", "lambda1", "lambda2", "twist", "rho", "helix_radius", "tan_phi", "lambda_x", "cost"] {
        l = l.field(f, 1);
    }
    l
}

/// The kernel for a scene with (`spiral`) or without a gamma fiber.
pub fn kernel(spiral: bool, f64_: bool) -> Kernel {
    let p = Prelude::new(f64_).uint("MAX_NEWTON", MAX_NEWTON as usize).code(FreeUniform::WGSL).layout(&table_layout()).layout(&output_layout());
    Kernel::new("free", &p, &[FREE_WGSL]).constant("SPIRAL", spiral as u32)
}

/// The table binding and the uniform's per-slot fields of a FREE sweep.
fn table(space: &Space<FreeKey>, base: &FreeParams, o: &Objective<f64>) -> (Vec<f64>, FreeUniform) {
    let tl = table_layout();
    let mut tab = vec![0.0; tl.stride()];
    tab[tl.at("r")] = base.radius;
    tab[tl.at("l")] = base.length;
    tab[tl.at("helix_radius")] = o.helix_radius;
    tab[tl.at("lambda_x")] = o.lambda_x;
    tab[tl.at("twist")] = o.twist;
    tab[tl.at("q")..tl.at("q") + 9].copy_from_slice(&o.q);
    let mut u = FreeUniform::default();
    for (k, (vals, stride, len)) in super::cpu::slot_tables(space, base).into_iter().enumerate() {
        u.off[k] = tab.len() as u32;
        u.stride[k] = stride as u32;
        u.len[k] = len as u32;
        for v in vals {
            if k == 3 {
                tab.push(v);
            } else {
                let f = Fiber::from_deg(if v.is_nan() { 0.0 } else { v });
                tab.extend([f.c, f.s, f.sign]);
            }
        }
    }
    (tab, u)
}

/// Evaluate cases of a FREE sweep on the GPU, in dispatches within the adapter's limits.
pub fn evaluate(ctx: &GpuContext, space: &Space<FreeKey>, base: &FreeParams, obj: &Objective<f64>, cases: Cases, f64_: bool, progress: &(dyn Fn(usize) + Sync)) -> Result<Vec<FreeOutcome>, GpuError> {
    if f64_ && !ctx.f64 {
        return Err(GpuError::NoF64(ctx.adapter.clone()));
    }
    let k = kernel(base.spiral, f64_);
    let (tab, mut uni) = table(space, base, obj);
    let ol = output_layout();
    let chunk = ctx.max_cases(ol.stride() * if f64_ { 8 } else { 4 }).max(64);
    let n = cases.len();
    let mut out = Vec::with_capacity(n);
    let mut start = 0;
    while start < n {
        let end = (start + chunk).min(n);
        let list: Vec<u32>;
        uni.count = (end - start) as u32;
        match cases {
            Cases::Range(ref r) => {
                uni.base = (r.start + start) as u32;
                uni.list = 0;
                list = vec![];
            }
            Cases::List(l) => {
                uni.base = 0;
                uni.list = 1;
                list = l[start..end].iter().map(|&i| i as u32).collect();
            }
        }
        let v = ctx.run(&k, &[Binding::Uniform(bytemuck::bytes_of(&uni)), Binding::Reals(&tab), Binding::Words(&list)], (end - start) * ol.stride(), end - start, f64_)?;
        for c in v.chunks_exact(ol.stride()) {
            let rho = c[ol.at("rho")];
            let straight = rho < 0.0;
            let (rho, tphi) = if straight { (f64::INFINITY, f64::INFINITY) } else { (rho, c[ol.at("tan_phi")]) };
            out.push(FreeOutcome::from_raw(
                Status::from_code(c[ol.at("status")] as u32),
                c[ol.at("lambda1")],
                c[ol.at("lambda2")],
                c[ol.at("twist")],
                rho,
                c[ol.at("helix_radius")],
                tphi,
                c[ol.at("lambda_x")],
                c[ol.at("cost")],
                base.spiral,
            ));
        }
        progress(end);
        start = end;
    }
    Ok(out)
}
