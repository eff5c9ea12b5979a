//! The spiral's kernels, one invocation per case, f32 or f64 from the same WGSL source:
//!
//! - the impact kernel (shaders/spiral/impact.wgsl) mirrors [`rod::simulate`] operation for
//!   operation (RATTLE on the segments, the chord iteration of the position constraints and
//!   the velocity solve with [`rod`]'s tridiagonal factorisation, warm-started multipliers,
//!   the step guard, the Winkler plate, the first crossing and the peak force of the first
//!   contact episode);
//! - the static kernel (shaders/spiral/static.wgsl) mirrors [`Actuator::shape`] (the section
//!   root of [`super::section::curvature`] at every arc node, Simpson and trapezoid
//!   integration) and [`Actuator::pressure_for`] (Illinois, with the tolerances of the
//!   kernel's precision).
//!
//! Both are time-sliced ([`GpuContext::run_sliced`]): a case's state lives in a buffer, each
//! dispatch advances it by a budget of work (steps; node roots) and the results do not depend
//! on the slicing. One pass per case cannot work on lavapipe, whose compiler bounds the loop
//! iterations of an invocation to 65,535 in all, every loop counted (Mesa gallivm's loop
//! limiter): a 10-segment impact takes ~230 per step. The kernels detect a cut dispatch (a
//! probe loop after the work), do not commit it, and retry it with half the budget (per case);
//! a single unit that does not fit ends the batch with [`GpuError::Truncated`].
//!
//! This module owns the record, output and state layouts of both, their preludes (sizes and
//! the constants of [`rod`] and the precision), the host-side preparation of every value the
//! kernels cannot form (anything transcendental: the rest nodes, exp(-c dt / 2), kappa0 along
//! the arc, the step, all in f64; and the values the CPU forms in its own precision T, such as
//! the masses' inverses and the section arms, formed here in T so the f32 kernel starts from
//! the same bits), the dispatch in batches within the adapter's limits, and the decoding into
//! [`Impact`] and [`StaticOut`].

use super::rod::{self, Drive, Impact, ImpactStatus, Rise, Rod};
use super::section;
use super::statics::{Actuator, StaticError};
use crate::gpu::{unit_roundoff, GpuContext, GpuError, Kernel, Layout, Prelude};
use crate::real::Real;

/// The impact kernel's WGSL.
pub const IMPACT_WGSL: &str = include_str!("../../../shaders/spiral/impact.wgsl");
/// The static kernel's WGSL.
pub const STATIC_WGSL: &str = include_str!("../../../shaders/spiral/static.wgsl");
/// What both kernels share (the record accessor, the stress, the loop-bound probe).
pub const COMMON_WGSL: &str = include_str!("../../../shaders/spiral/common.wgsl");

/// Largest dispatch in cases (65,535 workgroups of 64).
const MAX_DISPATCH: usize = 65_535 * 64;

/// Steps per case and dispatch the impact kernel starts with; halved (per case) whenever a
/// dispatch finds its loops cut short by the driver (lavapipe bounds the loop iterations of
/// an invocation to 65,535 in all: about 250 steps of a 10-segment rod).
pub const IMPACT_BUDGET: u32 = 1024;

/// Node roots per job and dispatch the static kernel starts with (halved likewise).
pub const STATIC_BUDGET: u32 = 256;

/// The kernels' status code beyond the CPU's: even a budget of one unit (one step, one node
/// root) does not fit the driver's loop bound.
const CUT_SHORT: u32 = 5;

/// Trip count of the kernels' probe loop (see `probe` in the WGSL).
const PROBE: f64 = 2.0;

/// One impact case for `segments` segments and `points` section points: the rest nodes x0
/// (2 (N + 1), x then y), kappa0 and 1 / l_i per joint, the arms y_k / (1 - kappa0_i y_k) per
/// joint and point (joint-major), the weights y w per point, the mass and inverse mass per
/// node (node 0, the clamped base: 0), h, h^2, C10, C20, the pressure arm, mu, h^4, k_c / mu,
/// the initial step dt0, exp(-c dt0 / 2), the supply, the rise law (0 step, 1 ramp, 2
/// exponential, 3 orifice) and its parameter (T, 1 / tau, k / 2), gravity, the plate (flag,
/// point, normal, stiffness, half-width, thickness), t_max, max_steps as two 16-bit halves
/// (clamped to u32), whether the f64 step check already failed, and the probe's trip count.
pub fn impact_record_layout(segments: usize, points: usize) -> Layout {
    let mut l = Layout::new("REC")
        .field("x0", 2 * (segments + 1))
        .field("k0", segments)
        .field("inv_len", segments)
        .field("arms", segments * points)
        .field("yw", points)
        .field("m", segments + 1)
        .field("w", segments + 1);
    for f in [
        "h", "h2", "c10", "c20", "arm", "mu", "h4", "kc_mu", "dt0", "half_damp", "supply", "rise", "rise_param", "gx", "gy", "plate", "px", "py", "nx", "ny", "kc", "half_width", "thickness", "t_max",
        "max_steps_lo", "max_steps_hi", "too_small", "probe",
    ] {
        l = l.field(f, 1);
    }
    l
}

/// Per-case output of the impact kernel: the status code, the first contact's time, the
/// peak force, the tip speed at contact, the node that touched first (0: none), the steps in
/// two 16-bit halves, the final step, the halvings, whether the run reached its loop (the
/// step and the tip are set only then) and the tip.
pub fn impact_output_layout() -> Layout {
    let mut l = Layout::new("OUT");
    for f in ["status", "time", "peak_force", "tip_speed", "contact_node", "steps_lo", "steps_hi", "dt", "halvings", "ran", "tip_x", "tip_y"] {
        l = l.field(f, 1);
    }
    l
}

/// What one step of the impact kernel carries to the next (a slot of the state): nodes,
/// velocities and forces per node, segments and multipliers, t, dt, exp(-c dt / 2), the
/// guard's stiffness, the steps (two 16-bit halves), the halvings, whether contact was found,
/// the peak force, the contact's time, tip speed and node.
pub fn impact_slot_layout(segments: usize) -> Layout {
    let mut l = Layout::new("SL").field("x", 2 * (segments + 1)).field("v", 2 * (segments + 1)).field("f", 2 * (segments + 1)).field("e", 2 * segments).field("lam", segments);
    for f in ["t", "dt", "half_damp", "kmax", "steps_lo", "steps_hi", "halvings", "contact", "peak", "time", "tip_speed", "contact_node"] {
        l = l.field(f, 1);
    }
    l
}

/// The per-case state of a time-sliced kernel: status (-2 not started, -1 running, else the
/// final code), the committed slot (0 or 1), the units of work per dispatch, two slots of
/// `slot` values (a dispatch reads the committed one and writes the other).
pub fn state_layout(slot: usize) -> Layout {
    Layout::new("ST").field("status", 1).field("cur", 1).field("budget", 1).field("slots", 2 * slot)
}

/// The impact kernel in f32 or f64 for `segments` segments and `points` section points.
pub fn impact_kernel(f64_: bool, segments: usize, points: usize) -> Kernel {
    let expn = if f64_ { "fn expn(x: REAL) -> REAL {\n    return exp_neg(x);\n}" } else { "fn expn(x: REAL) -> REAL {\n    return exp(x);\n}" };
    let p = Prelude::new(f64_)
        .uint("SEGMENTS", segments)
        .uint("POINTS", points)
        .uint("CONSTRAINT_ITERATIONS", rod::CONSTRAINT_ITERATIONS as usize)
        .uint("GUARD_EVERY", rod::GUARD_EVERY as usize)
        .real("CONSTRAINT_TOL", rod::CONSTRAINT_ULPS * unit_roundoff(f64_))
        .real("BENDING_BOUND", rod::BENDING_BOUND)
        .real("GUARD4", 4.0 * rod::GUARD * rod::GUARD)
        .code(expn)
        .layout(&impact_record_layout(segments, points))
        .layout(&impact_output_layout())
        .layout(&impact_slot_layout(segments))
        .layout(&state_layout(impact_slot_layout(segments).stride()));
    Kernel::new("spiral-impact", &p, &[COMMON_WGSL, IMPACT_WGSL])
}

/// The values [`rod::simulate`] forms in its precision T from the rod: the arms
/// T(y) / (1 - T(kappa0_i) T(y)), the masses T(m_i) and their inverses 1 / m_i in T (node 0:
/// 0), widened to f64 (exactly: the context rounds them back to the same T).
fn prepared<T: Real>(rod: &Rod) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let n = rod.segments;
    let mut arms = Vec::with_capacity(n * rod.nodes.len());
    for &k0 in &rod.k0 {
        for &(y, _) in &rod.nodes {
            arms.push((T::c(y) / (T::one() - T::c(k0) * T::c(y))).f64());
        }
    }
    let mut m = vec![0.0; n + 1];
    let mut w = vec![0.0; n + 1];
    for i in 1..=n {
        let mi = T::c(rod.mass(i));
        m[i] = mi.f64();
        w[i] = (T::one() / mi).f64();
    }
    (arms, m, w)
}

/// The rise law as (code, parameter): step 0; ramp 1 with its time (a ramp of time 0 is the
/// step: the CPU's min(t / 0, 1) is 1 at every t); exponential 2 with 1 / tau; orifice 3 with
/// k / 2.
fn rise_code(r: &Rise) -> (f64, f64) {
    match *r {
        Rise::Step => (0.0, 0.0),
        Rise::Ramp { time: 0.0 } => (0.0, 0.0),
        Rise::Ramp { time } => (1.0, time),
        Rise::Exponential { tau } => (2.0, 1.0 / tau),
        Rise::Orifice { k } => (3.0, 0.5 * k),
    }
}

/// Append the record of one impact case (layout [`impact_record_layout`]), with the values
/// the CPU forms in T formed in the kernel's precision.
pub fn impact_record(rod: &Rod, drive: &Drive, f64_: bool, out: &mut Vec<f64>) {
    let n = rod.segments;
    for p in rod.rest_nodes() {
        out.extend(p);
    }
    out.extend(&rod.k0);
    out.extend((0..n).map(|i| 1.0 / rod.joint_length(i)));
    let (arms, m, w) = if f64_ { prepared::<f64>(rod) } else { prepared::<f32>(rod) };
    out.extend(arms);
    out.extend(rod.nodes.iter().map(|&(_, yw)| yw));
    out.extend(m);
    out.extend(w);
    let kc = drive.plate.map(|p| p.stiffness).unwrap_or(0.0);
    let dt0 = rod.step(drive);
    // simulate's check, NaN included: !(dt0 > 0) || t_max / dt0 > max_steps.
    let too_small = dt0.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) || drive.t_max / dt0 > drive.max_steps as f64;
    let (rise, param) = rise_code(&drive.rise);
    let max_steps = drive.max_steps.min(u32::MAX as u64);
    out.extend([rod.h, rod.h * rod.h, rod.c10, rod.c20, rod.arm, rod.mu, rod.h.powi(4), kc / rod.mu, dt0, (-0.5 * drive.damping * dt0).exp(), drive.supply, rise, param, drive.gravity.0, drive.gravity.1]);
    match drive.plate {
        Some(p) => out.extend([1.0, p.point.0, p.point.1, p.normal.0, p.normal.1, p.stiffness, p.half_width, p.thickness]),
        None => out.extend([0.0; 8]),
    }
    out.extend([drive.t_max, (max_steps & 0xffff) as f64, (max_steps >> 16) as f64, if too_small { 1.0 } else { 0.0 }, PROBE]);
}

/// Decode one impact output as [`rod::simulate`] reports it: the contact's time, tip speed
/// and node only if a contact was found, the peak force only when the status is ok, the
/// step and the tip only if the run reached its loop (the initial step check's failure
/// reports the f64 step, as the CPU does).
fn decode_impact(o: &[f64], ol: &Layout, rod: &Rod, drive: &Drive) -> Impact {
    let nan = f64::NAN;
    let status = match o[ol.at("status")] as u32 {
        0 => ImpactStatus::Ok,
        1 => ImpactStatus::NoContact,
        2 => ImpactStatus::StepTooSmall,
        3 => ImpactStatus::NonFinite,
        _ => ImpactStatus::Invalid,
    };
    let node = o[ol.at("contact_node")] as usize;
    let contact = node > 0;
    let ran = o[ol.at("ran")] != 0.0;
    Impact {
        status,
        time: if contact { o[ol.at("time")] } else { nan },
        peak_force: if status == ImpactStatus::Ok { o[ol.at("peak_force")] } else { nan },
        tip_speed: if contact { o[ol.at("tip_speed")] } else { nan },
        contact_arc: if contact { node as f64 / rod.segments as f64 } else { nan },
        steps: o[ol.at("steps_lo")] as u64 + 65_536 * o[ol.at("steps_hi")] as u64,
        dt: if ran {
            o[ol.at("dt")]
        } else if status == ImpactStatus::StepTooSmall {
            rod.step(drive)
        } else {
            nan
        },
        halvings: o[ol.at("halvings")] as u32,
        tip: if ran { (o[ol.at("tip_x")], o[ol.at("tip_y")]) } else { (nan, nan) },
    }
}

/// Whether a rod's arrays have the sizes its segment count says, and the shared sizes of a
/// batch (segments, section points).
fn check_rod(rod: &Rod) -> Result<(), GpuError> {
    let n = rod.segments;
    if n < 2 || rod.rest.len() != n || rod.k0.len() != n || rod.nodes.is_empty() {
        return Err(GpuError::Validation(format!(
            "spiral impact kernel: a rod needs >= 2 segments, one rest angle and one kappa0 per segment and >= 1 section point (segments {n}, rest {}, k0 {}, points {})",
            rod.rest.len(),
            rod.k0.len(),
            rod.nodes.len()
        )));
    }
    Ok(())
}

/// Run impact cases on the GPU ([`rod::simulate`] from rest, no observer), one invocation per
/// case, time-sliced ([`GpuContext::run_sliced`]: each dispatch advances every case by at most
/// its budget of steps, the state kept in a buffer; the results do not depend on the
/// slicing), in batches within the adapter's limits. The kernel is specialised by the segment
/// and section point counts: the cases of one call must share them.
pub fn evaluate_impact(ctx: &GpuContext, cases: &[(&Rod, &Drive)], f64_: bool, progress: &(dyn Fn(usize) + Sync)) -> Result<Vec<Impact>, GpuError> {
    if f64_ && !ctx.f64 {
        return Err(GpuError::NoF64(ctx.adapter.clone()));
    }
    let Some(&(first, _)) = cases.first() else { return Ok(vec![]) };
    let (n, q) = (first.segments, first.nodes.len());
    for (rod, _) in cases {
        check_rod(rod)?;
        if rod.segments != n || rod.nodes.len() != q {
            return Err(GpuError::Validation("spiral impact kernel: the cases of one dispatch must share their segments and section points".into()));
        }
    }
    let k = impact_kernel(f64_, n, q);
    let (rl, ol, sl) = (impact_record_layout(n, q), impact_output_layout(), state_layout(impact_slot_layout(n).stride()));
    let bytes = rl.stride().max(ol.stride()).max(sl.stride()) * if f64_ { 8 } else { 4 };
    let chunk = ctx.max_cases(bytes).clamp(64, MAX_DISPATCH);
    let mut out = Vec::with_capacity(cases.len());
    let mut rec = Vec::with_capacity(chunk.min(cases.len()) * rl.stride());
    for (i, part) in cases.chunks(chunk).enumerate() {
        rec.clear();
        for (rod, drive) in part {
            impact_record(rod, drive, f64_, &mut rec);
        }
        debug_assert_eq!(rec.len(), part.len() * rl.stride());
        let mut state = vec![0.0; part.len() * sl.stride()];
        for s in state.chunks_exact_mut(sl.stride()) {
            s[sl.at("status")] = -2.0;
            s[sl.at("budget")] = IMPACT_BUDGET as f64;
        }
        // Each dispatch takes a step of every running case, or halves a budget (at most
        // log2(IMPACT_BUDGET) + 1 times per case), or ends a case.
        let most_steps = part.iter().map(|(_, d)| d.max_steps.min(u32::MAX as u64)).max().unwrap_or(0);
        let max_dispatches = most_steps + 2 * (IMPACT_BUDGET.ilog2() as u64 + 2) + 8;
        let v = ctx.run_sliced(&k, &rec, &state, sl.stride(), sl.at("status"), part.len() * ol.stride(), part.len() as u32, f64_, max_dispatches)?;
        for (j, (o, (rod, drive))) in v.chunks_exact(ol.stride()).zip(part).enumerate() {
            if o[ol.at("status")] as u32 == CUT_SHORT {
                let steps = o[ol.at("steps_lo")] as u64 + 65_536 * o[ol.at("steps_hi")] as u64;
                return Err(GpuError::Truncated { case: i * chunk + j, steps, expected: steps + 1 });
            }
            out.push(decode_impact(o, &ol, rod, drive));
        }
        progress((i * chunk + part.len()).min(cases.len()));
    }
    Ok(out)
}

/// The outcome of a static job: the shape at the job's pressure (unwinding in rad, tip in
/// the base frame) and, if a target was asked, the pressure that reaches it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StaticOut {
    /// [`Actuator::shape`]'s unwinding and tip, or its error.
    pub shape: Result<(f64, (f64, f64)), StaticError>,
    /// [`Actuator::pressure_for`]'s pressure, or its error; None without a target.
    pub target: Option<Result<f64, StaticError>>,
}

/// A static job: an actuator at pressure `p`, optionally a target (unwinding in rad, the
/// search's upper pressure), with `nodes` arc samples (made odd and >= 3, as the CPU does).
#[derive(Debug, Clone, Copy)]
pub struct StaticJob<'a> {
    /// The actuator.
    pub actuator: &'a Actuator,
    /// Pressure of the shape.
    pub p: f64,
    /// Target unwinding (rad) and the largest pressure searched.
    pub target: Option<(f64, f64)>,
    /// Arc nodes.
    pub nodes: usize,
}

/// The arc nodes [`Actuator::shape`] uses for `nodes`.
fn arc_nodes(nodes: usize) -> usize {
    nodes.max(3) | 1
}

/// One static case for `nodes` arc nodes and `points` section points: kappa0 at every node
/// (f64), the section's y and y w, the depth H, the pressure arm, C10, C20, M_P = P arm
/// (f64), the arc step h, the first node with kappa0 H >= 1 in f64 (`nodes` if none),
/// whether a target is asked, the target, pmax, and the Illinois tolerances 64 U pmax (on the
/// bracket) and 16 U target (on the residual), and the probe's trip count.
pub fn static_record_layout(nodes: usize, points: usize) -> Layout {
    let mut l = Layout::new("REC").field("kappa0", nodes).field("y", points).field("yw", points);
    for f in ["depth", "arm", "c10", "c20", "mp", "h", "bad", "has_target", "target", "pmax", "tol_p", "tol_f", "probe"] {
        l = l.field(f, 1);
    }
    l
}

/// Per-case output of the static kernel: the shape's status (0 ok, 1 too curved, 2 no
/// solution), unwinding and tip, the target's status (0 ok, 1 too curved, 2 no solution, 3
/// not reached, 4 none asked) and pressure.
pub fn static_output_layout() -> Layout {
    let mut l = Layout::new("OUT");
    for f in ["shape_status", "unwinding", "tip_x", "tip_y", "target_status", "pressure"] {
        l = l.field(f, 1);
    }
    l
}

/// A slot of the static kernel's state: the phase (0 the job's shape, 1 the shape at pmax, 2
/// the search's shapes, 3 done), the node of the shape under way and its running sums (Simpson
/// of q, psi, Simpson of cos psi and sin psi, the previous node's curvature), the Illinois
/// state (a, b, f(a), f(b), the side last moved, updates, c) and the results so far.
pub fn static_slot_layout() -> Layout {
    let mut l = Layout::new("SL");
    for f in ["phase", "node", "acc", "psi", "ax", "ay", "kprev", "a", "b", "fa", "fb", "side", "it", "c", "shape_status", "unwinding", "tip_x", "tip_y", "target_status", "pressure"] {
        l = l.field(f, 1);
    }
    l
}

/// The static kernel in f32 or f64 for `nodes` arc nodes and `points` section points. The
/// quarter turn is split for Cody-Waite reduction so that k PIO2_HI is exact: fdlibm's
/// 33-bit head in f64, 201 / 128 (8 bits) in f32.
pub fn static_kernel(f64_: bool, nodes: usize, points: usize) -> Kernel {
    let half_pi = std::f64::consts::FRAC_PI_2;
    let hi = if f64_ { 1.570_796_326_734_125_6 } else { 1.570_312_5 };
    let lo = if f64_ { 6.077_100_506_506_192e-11 } else { half_pi - hi };
    let p = Prelude::new(f64_)
        .uint("NODES", nodes)
        .uint("POINTS", points)
        .real("ROOT_TOL", 16.0 * unit_roundoff(f64_))
        .real("TWO_OVER_PI", std::f64::consts::FRAC_2_PI)
        .real("PIO2_HI", hi)
        .real("PIO2_LO", lo)
        .layout(&static_record_layout(nodes, points))
        .layout(&static_output_layout())
        .layout(&static_slot_layout())
        .layout(&state_layout(static_slot_layout().stride()));
    Kernel::new("spiral-static", &p, &[COMMON_WGSL, STATIC_WGSL])
}

/// Append the record of one static job (layout [`static_record_layout`]) for `n` arc nodes
/// (already odd); the tolerances are those of the kernel's precision.
pub fn static_record(job: &StaticJob, n: usize, f64_: bool, out: &mut Vec<f64>) {
    let a = job.actuator;
    let c = &a.centreline;
    let sec = &a.section;
    let depth = sec.depth();
    let h = c.length / (n - 1) as f64;
    let start = out.len();
    out.extend((0..n).map(|i| c.kappa0(i as f64 * h)));
    let bad = out[start..].iter().position(|&k0| k0 * depth >= 1.0).unwrap_or(n);
    let qn = sec.nodes::<f64>();
    out.extend(qn.iter().map(|p| p.0));
    out.extend(qn.iter().map(|p| p.1));
    let arm = sec.pressure_arm();
    let u = unit_roundoff(f64_);
    let (has, target, pmax) = match job.target {
        Some((t, pm)) => (1.0, t, pm),
        None => (0.0, 0.0, 0.0),
    };
    out.extend([depth, arm, a.c10, a.c20, job.p * arm, h, bad as f64, has, target, pmax, 64.0 * u * pmax, 16.0 * u * target, PROBE]);
}

/// A static status code as the CPU's result.
fn static_error(code: u32) -> StaticError {
    match code {
        1 => StaticError::TooCurved,
        3 => StaticError::NotReached,
        _ => StaticError::NoSolution,
    }
}

/// Run static jobs on the GPU ([`Actuator::shape`] at each job's pressure and, where asked,
/// [`Actuator::pressure_for`]), one invocation per job, time-sliced as [`evaluate_impact`]
/// (each dispatch does at most its budget of node roots per job), in batches within the
/// adapter's limits. The kernel is
/// specialised by the arc node count: the jobs of one call must share it.
pub fn evaluate_static(ctx: &GpuContext, jobs: &[StaticJob], f64_: bool, progress: &(dyn Fn(usize) + Sync)) -> Result<Vec<StaticOut>, GpuError> {
    if f64_ && !ctx.f64 {
        return Err(GpuError::NoF64(ctx.adapter.clone()));
    }
    let Some(first) = jobs.first() else { return Ok(vec![]) };
    let n = arc_nodes(first.nodes);
    if jobs.iter().any(|j| arc_nodes(j.nodes) != n) {
        return Err(GpuError::Validation("spiral static kernel: the jobs of one dispatch must share their arc nodes".into()));
    }
    let q = 3 * section::POINTS;
    let k = static_kernel(f64_, n, q);
    let (rl, ol, sl) = (static_record_layout(n, q), static_output_layout(), state_layout(static_slot_layout().stride()));
    let bytes = rl.stride().max(ol.stride()).max(sl.stride()) * if f64_ { 8 } else { 4 };
    // Each dispatch does a node root of every running job, or halves a budget, or ends a
    // job: a job is at most 202 shapes (its own, pmax's, 200 searched).
    let max_dispatches = 202 * n as u64 + 2 * (STATIC_BUDGET.ilog2() as u64 + 2) + 8;
    let chunk = ctx.max_cases(bytes).clamp(64, MAX_DISPATCH);
    let mut out = Vec::with_capacity(jobs.len());
    let mut rec = Vec::with_capacity(chunk.min(jobs.len()) * rl.stride());
    for (i, part) in jobs.chunks(chunk).enumerate() {
        rec.clear();
        for j in part {
            static_record(j, n, f64_, &mut rec);
        }
        debug_assert_eq!(rec.len(), part.len() * rl.stride());
        let mut state = vec![0.0; part.len() * sl.stride()];
        for s in state.chunks_exact_mut(sl.stride()) {
            s[sl.at("status")] = -1.0;
            s[sl.at("budget")] = STATIC_BUDGET as f64;
        }
        let v = ctx.run_sliced(&k, &rec, &state, sl.stride(), sl.at("status"), part.len() * ol.stride(), part.len() as u32, f64_, max_dispatches)?;
        for (jn, (o, j)) in v.chunks_exact(ol.stride()).zip(part).enumerate() {
            if o[ol.at("shape_status")] as u32 == CUT_SHORT {
                return Err(GpuError::Truncated { case: i * chunk + jn, steps: 0, expected: 1 });
            }
            let shape = match o[ol.at("shape_status")] as u32 {
                0 => Ok((o[ol.at("unwinding")], (o[ol.at("tip_x")], o[ol.at("tip_y")]))),
                c => Err(static_error(c)),
            };
            let target = j.target.map(|_| match o[ol.at("target_status")] as u32 {
                0 => Ok(o[ol.at("pressure")]),
                c => Err(static_error(c)),
            });
            out.push(StaticOut { shape, target });
        }
        progress((i * chunk + part.len()).min(jobs.len()));
    }
    Ok(out)
}
