//! The tube kernel (shaders/tube/tube.wgsl): one invocation per case, f32 or f64. This module
//! owns its record and output layouts, the prelude of numerical constants (from
//! [`super::equations`], the one source both paths read), the Gauss-Legendre rule binding,
//! and the decoding of outcomes.

use super::equations::{self, mode, Solution, Status};
use super::TubeCase;
use crate::gpu::{Binding, GpuContext, GpuError, Kernel, Layout, Prelude};

/// The kernel's WGSL.
pub const TUBE_WGSL: &str = include_str!("../../../shaders/tube/tube.wgsl");

/// Largest dispatch in cases (65,535 workgroups of 64).
const MAX_DISPATCH: usize = 65_535 * 64;

/// One nondimensional case: B^2, B^2 - A^2, A^2, Yeoh k1..k3, mode, cos and sin of the fibre
/// angle from the axis, P / C10, the wall rule (panels, ratio, mid, half:
/// [`equations::WallRule`]) and its check rule's (ratio, mid, half; twice the panels), A.
pub fn record_layout() -> Layout {
    let mut l = Layout::new("REC");
    for f in ["b02", "wall", "a02", "k1", "k2", "k3", "mode", "c", "s", "p", "panels", "ratio", "mid", "half", "check_ratio", "check_mid", "check_half", "inner"] {
        l = l.field(f, 1);
    }
    l
}

/// Per-case output.
pub fn output_layout() -> Layout {
    let mut l = Layout::new("OUT");
    for f in ["status", "a", "lz", "b", "psi", "strain", "expansion", "residual", "quadrature_error", "iterations"] {
        l = l.field(f, 1);
    }
    l
}

/// The kernel in f32 or f64 with `n` Gauss-Legendre points.
pub fn kernel(f64_: bool, n: usize) -> Kernel {
    let p = Prelude::new(f64_)
        .uint("QUADRATURE", n)
        .uint("NEWTON_MAX", equations::NEWTON_MAX as usize)
        .uint("BACKTRACK_MAX", equations::BACKTRACK_MAX as usize)
        .uint("MAX_ATTEMPTS", equations::MAX_ATTEMPTS as usize)
        .real("MIN_STEP", equations::MIN_STEP)
        .real("CORRECTOR_RATIO", equations::CORRECTOR_RATIO)
        .real("LIMIT_EIGEN_RATIO", equations::LIMIT_EIGEN_RATIO)
        .real("TOL_ULPS", equations::TOL_ULPS)
        .real("STEP_FLOOR", equations::STEP_FLOOR)
        .real("QUAD_TOL", equations::quadrature_tolerance(n, crate::gpu::unit_roundoff(f64_)))
        .real("QUAD_FLOOR", equations::QUADRATURE_FLOOR)
        .real("ROUNDING_WALL_FACTOR", equations::ROUNDING_WALL_FACTOR)
        .layout(&record_layout())
        .layout(&output_layout());
    Kernel::new("tube", &p, &[TUBE_WGSL])
}

/// The record of one case, as the CPU's potential computes its constants (in f64).
pub fn record(c: &TubeCase, out: &mut Vec<f64>) {
    let t = &c.tube;
    let alpha = t.winding.alpha();
    let (a0, b0) = (t.inner, t.outer);
    let r = equations::WallRule::of(a0, b0, c.quadrature);
    let k = r.check(a0, b0);
    out.extend([b0 * b0, b0 * b0 - a0 * a0, a0 * a0, t.yeoh[0], t.yeoh[1], t.yeoh[2], mode(&t.winding) as f64, alpha.cos(), alpha.sin(), c.p]);
    out.extend([r.panels as f64, r.ratio, r.mid, r.half, k.ratio, k.mid, k.half, a0]);
}

/// The Gauss-Legendre nodes then weights of `n` points.
pub fn rule_table(n: usize) -> Vec<f64> {
    let (x, w) = equations::rule(n);
    x.iter().chain(w).copied().collect()
}

/// Solve resolved cases on the GPU, in dispatches within the adapter's limits (one kernel per
/// quadrature order: the cases of a run share it).
pub fn evaluate(ctx: &GpuContext, cases: &[&TubeCase], f64_: bool, progress: &(dyn Fn(usize) + Sync)) -> Result<Vec<Solution>, GpuError> {
    if f64_ && !ctx.f64 {
        return Err(GpuError::NoF64(ctx.adapter.clone()));
    }
    let n = cases.first().map(|c| c.quadrature).unwrap_or(equations::QUADRATURE);
    if cases.iter().any(|c| c.quadrature != n) {
        return Err(GpuError::Validation("tube kernel: the cases of one dispatch must share their quadrature".into()));
    }
    let k = kernel(f64_, n);
    let (rl, ol) = (record_layout(), output_layout());
    let bytes = rl.stride().max(ol.stride()) * if f64_ { 8 } else { 4 };
    let chunk = ctx.max_cases(bytes).clamp(64, MAX_DISPATCH);
    let rule = rule_table(n);
    let mut out = Vec::with_capacity(cases.len());
    let mut rec = Vec::with_capacity(chunk.min(cases.len()) * rl.stride());
    for (i, part) in cases.chunks(chunk).enumerate() {
        rec.clear();
        for c in part {
            record(c, &mut rec);
        }
        let v = ctx.run(&k, &[Binding::Reals(&rec), Binding::Reals(&rule)], part.len() * ol.stride(), part.len(), f64_)?;
        for (o, c) in v.chunks_exact(ol.stride()).zip(part) {
            let status = Status::from_code(o[ol.at("status")] as u32);
            let hand = c.tube.winding.hand();
            let iterations = o[ol.at("iterations")] as u32;
            out.push(if matches!(status, Status::Ok | Status::FibreSlack | Status::Inaccurate) {
                Solution {
                    a: o[ol.at("a")],
                    lz: o[ol.at("lz")],
                    b: o[ol.at("b")],
                    psi: hand * o[ol.at("psi")],
                    strain: o[ol.at("strain")],
                    expansion: o[ol.at("expansion")],
                    iterations,
                    residual: o[ol.at("residual")],
                    quadrature_error: o[ol.at("quadrature_error")],
                    status,
                }
            } else {
                Solution { a: f64::NAN, lz: f64::NAN, b: f64::NAN, psi: f64::NAN, strain: f64::NAN, expansion: f64::NAN, iterations, residual: f64::NAN, quadrature_error: f64::NAN, status }
            });
        }
        progress((i * chunk + part.len()).min(cases.len()));
    }
    Ok(out)
}
