//! The robot's GPU kernels (shaders/robot/): whole cases with fixed-step RK4 (`rk4.wgsl`) and
//! adaptive RODAS4 or DOPRI5 (`adaptive.wgsl`, METHOD 0 / 1), one invocation per case,
//! time-sliced across dispatches, and the right-hand side alone (`rhs.wgsl`), all with the
//! model functions of `common.wgsl`; the two case kernels form the pressure differences with
//! `diffs.wgsl`, or for f32 on the pure sqrt law with `diffs_wide.wgsl` (each piece's
//! expansion, double-f32, as the CPU's f32 robot does). This module owns their buffer layouts ([`Layout`]s
//! emitted into the prelude), packs the cases, specialises the kernels (prelude: precision,
//! sizes, float constants, the step functions generated from ode::tableau; overrides: flow
//! law, event roles, min_cycles, step budget, method, controller exponents) and decodes the
//! outcomes with the CPU's messages. Every kernel is checked against the CPU reference in
//! tests/gpu.rs and tests/gpu_parity.rs.

use super::equations::{f32_expansion_on, gpu_params_on, SECANT_BELOW, WIDE_JAC_FLOOR};
use super::input::Window;
use super::scene::Case;
use super::sim::{clamp_tolerances, outcome_from, start_state, CycleRecord, Outcome, Status};
use crate::gpu::ds::DS_WGSL;
use crate::gpu::{literal, unit_roundoff, Binding, GpuContext, GpuError, Kernel, Layout, Prelude};
use crate::ode::tableau::{ExplicitTableau, RosenbrockTableau, DOPRI5, RK4, RODAS4};
use crate::ode::{dyadic, Method, MethodKind, Stats, DYADIC_BITS};

/// The WGSL files of the robot kernels.
pub const COMMON_WGSL: &str = include_str!("../../../shaders/robot/common.wgsl");
/// Fixed-step RK4 kernel.
pub const RK4_WGSL: &str = include_str!("../../../shaders/robot/rk4.wgsl");
/// Adaptive RODAS4 / DOPRI5 kernel.
pub const ADAPTIVE_WGSL: &str = include_str!("../../../shaders/robot/adaptive.wgsl");
/// The pressure differences across the valves: plain (every law and precision but the one below).
pub const DIFFS_WGSL: &str = include_str!("../../../shaders/robot/diffs.wgsl");
/// The pressure differences of the f32 pure law from each piece's expansion, in double-f32.
pub const DIFFS_WIDE_WGSL: &str = include_str!("../../../shaders/robot/diffs_wide.wgsl");
/// Right-hand side kernel.
pub const RHS_WGSL: &str = include_str!("../../../shaders/robot/rhs.wgsl");

/// Steps per case and dispatch of the RK4 kernel: small enough for lavapipe's loop bound
/// (~5,900 RK4 steps per invocation) and for desktop watchdogs.
pub const STEP_BUDGET: u32 = 2048;

/// Step attempts per case and dispatch of the adaptive kernel (each attempt is 6 stages).
pub const RODAS_BUDGET: u32 = 512;

/// What the cases of one batch share (the kernel is specialised to it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BatchKey {
    /// Segments.
    pub n: usize,
    /// Polynomial order.
    pub order: usize,
    /// Flow law (0 sqrt, 1 piecewise, 2 smooth).
    pub law: u8,
    /// Input pieces per cycle.
    pub pieces: usize,
    /// Event roles (front, extender, rear), 0-based.
    pub roles: [usize; 3],
    /// Fewest cycles before a steady state.
    pub min_cycles: u32,
    /// The pieces carry the f32 pure law's re-expansion (Robot::expansion) and the kernels form
    /// the pressure differences in double-f32 (shaders/robot/diffs_wide.wgsl); false: the
    /// plain differences (shaders/robot/diffs.wgsl).
    pub wide: bool,
    /// The pieces say whether they are integrated in warped time (`warped`, the adaptive
    /// kernel's; solver.warp splits each edge piece); false for RK4, which steps in t.
    pub warp: bool,
}

impl BatchKey {
    /// Whether a batch in this precision and law forms its differences as the CPU's f32 pure
    /// law does (Robot::on).
    pub fn wide_for(f64_: bool, law: u8) -> bool {
        !f64_ && law == 0
    }
}

/// The model parameters at the head of every kernel's input record: a_i, b_i, the scaled
/// coefficients (row i), p_t and 1/sqrt(p_t) (Robot::gpu_params). The case kernels copy this
/// block into private memory (`IN_MODEL_LEN` values) and read it there.
fn model_fields(n: usize, order: usize) -> Layout {
    Layout::new("IN").field("a", n).field("b", n).field("c", n * order).field("pt", 1).field("pt_isqrt", 1)
}

/// One input piece of a cycle: length (s), input at its start and slope (scaled), window
/// (0 inflate, 1 deflate); with `warp` whether it is warped (1: integrated in s with
/// t = s^2, crate::ode::warp); with `wide` also the piece's expansion (Robot::expansion): whether
/// it has one (1) or uses the plain differences (0), the level u_ref, the expansion points x0
/// and the coefficients in two f32 halves, dh (the f32 rounding, as the CPU's f32 robot holds
/// them) and dl (the rest of the f64 value). The expansion is the layout's tail: diffs_wide.wgsl
/// copies PC_UREF to PC_STRIDE into private memory when a piece starts.
pub fn piece_layout(k: &BatchKey) -> Layout {
    let l = Layout::new("PC").field("len", 1).field("u0", 1).field("slope", 1).field("window", 1);
    let l = if k.warp { l.field("warped", 1) } else { l };
    if k.wide {
        l.field("expanded", 1).field("uref", 1).field("x0", k.n).field("dh", k.n * k.order).field("dl", k.n * k.order)
    } else {
        l
    }
}

/// The end of every case kernel's input record: with `wide` the run-time 1.0 of the
/// double-f32 sums (ds_one, shaders/ds.wgsl's DS_ONE), then the pieces.
fn with_pieces(l: Layout, k: &BatchKey) -> Layout {
    let l = if k.wide { l.field("ds_one", 1) } else { l };
    l.field("pieces", piece_layout(k).stride() * k.pieces)
}

/// Per-case input of the RK4 kernel.
pub fn rk4_input(k: &BatchKey) -> Layout {
    let mut l = model_fields(k.n, k.order);
    for f in ["dt", "cycles", "steady_tol", "max_cycles", "max_steps", "x_anchor", "x_contact"] {
        l = l.field(f, 1);
    }
    with_pieces(l, k)
}

/// Per-case input of the adaptive kernel.
pub fn adaptive_input(k: &BatchKey) -> Layout {
    let mut l = model_fields(k.n, k.order);
    for f in ["rtol", "atol", "cycles", "steady_tol", "stall_tol", "max_cycles", "max_steps", "x_anchor", "x_contact", "accelerate"] {
        l = l.field(f, 1);
    }
    with_pieces(l, k)
}

/// Per-case output: events (t, x_extender; t < 0 not found) for t_B, t_C, t_E, t_F, the range
/// of each x_i, cycles, status code, residual, accepted steps (and with the adaptive kernel
/// rejected steps and attempts).
pub fn output_layout(n: usize, adaptive: bool) -> Layout {
    let l = Layout::new("OUT").field("ev", 8).field("xmin", n).field("xmax", n).field("cycles", 1).field("status", 1).field("residual", 1).field("steps", 1);
    if adaptive {
        l.field("rejected", 1).field("attempts", 1)
    } else {
        l
    }
}

/// The RK4 kernel's state between dispatches.
pub fn rk4_state(n: usize) -> Layout {
    let mut l = Layout::new("ST").field("y", n).field("f0", n).field("ys", n).field("xmin", n).field("xmax", n).field("ev", 8);
    for f in ["cycle", "piece", "step", "t_off", "steps", "status", "residual"] {
        l = l.field(f, 1);
    }
    l
}

/// The adaptive kernel's state between dispatches (Anderson's previous pair ax, afx; the
/// stall rule's residual history).
pub fn adaptive_state(n: usize) -> Layout {
    let mut l = Layout::new("ST").field("y", n).field("ys", n).field("xmin", n).field("xmax", n).field("ev", 8).field("ax", n).field("afx", n).field("f0", n);
    for f in ["cycle", "piece", "t", "h", "t_off", "attempts", "accepted", "rejected", "status", "residual", "last_rejected", "have_prev"] {
        l = l.field(f, 1);
    }
    l.field("hist", 3).field("nhist", 1).field("errold", 1)
}

/// Parameters of the right-hand side kernel: the model fields and the input level u.
pub fn rhs_input(n: usize, order: usize) -> Layout {
    model_fields(n, order).field("u", 1)
}

/// The Rosenbrock step function for the prelude, generated from the tableau (KPP form, as
/// ode::rosenbrock::stage_solve evaluates it, term by term in the same order).
pub fn rosenbrock_step(tab: &RosenbrockTableau, f64_: bool) -> String {
    let lit = |x: f64| literal(x, f64_);
    let ind = "    ";
    let mut s = String::from(
        "fn rosenbrock_step(y: array<REAL, N_SEG>, f0: array<REAL, N_SEG>, ft: array<REAL, N_SEG>, lu: LU, h: REAL, inv_h: REAL, t: REAL) -> StepOut {\n",
    );
    for v in ["yt", "fs", "bb", "y1", "er", "zero"] {
        s += &format!("{ind}var {v}: array<REAL, N_SEG>;\n");
    }
    for st in 0..tab.stages {
        s += &format!("{ind}var k{st}: array<REAL, N_SEG>;\n");
    }
    for st in 0..tab.stages {
        if st == 0 || !tab.new_f[st] {
            if st == 0 {
                s += &format!("{ind}fs = f0;\n");
            }
        } else {
            s += &format!("{ind}yt = y;\n");
            for (j, &a) in tab.a[st].iter().enumerate() {
                if a != 0.0 {
                    s += &format!("{ind}for (var i = 0u; i < N; i = i + 1u) {{ yt[i] = yt[i] + REAL({}) * k{j}[i]; }}\n", lit(a));
                }
            }
            s += &format!("{ind}fs = rhs(t + REAL({}) * h, yt);\n", lit(tab.alpha[st]));
        }
        s += &format!("{ind}bb = fs;\n");
        for (j, &c) in tab.c[st].iter().enumerate() {
            if c != 0.0 {
                s += &format!("{ind}{{ let cc = REAL({}) * inv_h; for (var i = 0u; i < N; i = i + 1u) {{ bb[i] = bb[i] + cc * k{j}[i]; }} }}\n", lit(c));
            }
        }
        if tab.gamma_i[st] != 0.0 {
            s += &format!("{ind}{{ let gg = REAL({}) * h; for (var i = 0u; i < N; i = i + 1u) {{ bb[i] = bb[i] + gg * ft[i]; }} }}\n", lit(tab.gamma_i[st]));
        }
        s += &format!("{ind}k{st} = solve(lu, bb);\n");
    }
    s += &format!("{ind}y1 = y;\n{ind}for (var i = 0u; i < N; i = i + 1u) {{\n{ind}    er[i] = REAL(0.0);\n");
    for st in 0..tab.stages {
        if tab.m[st] != 0.0 {
            s += &format!("{ind}    y1[i] = y1[i] + REAL({}) * k{st}[i];\n", lit(tab.m[st]));
        }
        if tab.e[st] != 0.0 {
            s += &format!("{ind}    er[i] = er[i] + REAL({}) * k{st}[i];\n", lit(tab.e[st]));
        }
    }
    s += &format!("{ind}}}\n{ind}return StepOut(y1, er, zero, zero);\n}}\n");
    s
}

/// The explicit Runge-Kutta step function for the prelude, generated from the tableau as
/// ode::explicit::adaptive evaluates it (stage sums with a h, then b h, e h and the dense
/// weights d h); the last stage is f at the new state (FSAL).
pub fn explicit_step(tab: &ExplicitTableau, f64_: bool) -> String {
    let lit = |x: f64| literal(x, f64_);
    let ind = "    ";
    let mut s = String::from("fn explicit_step(y: array<REAL, N_SEG>, f0: array<REAL, N_SEG>, h: REAL, t: REAL) -> StepOut {\n");
    for v in ["yt", "y1", "er", "r4"] {
        s += &format!("{ind}var {v}: array<REAL, N_SEG>;\n");
    }
    s += &format!("{ind}let k0 = f0;\n");
    for st in 1..tab.stages {
        s += &format!("{ind}yt = y;\n");
        for (j, &a) in tab.a[st].iter().enumerate() {
            if a != 0.0 {
                s += &format!("{ind}{{ let aa = REAL({}) * h; for (var i = 0u; i < N; i = i + 1u) {{ yt[i] = yt[i] + aa * k{j}[i]; }} }}\n", lit(a));
            }
        }
        s += &format!("{ind}let k{st} = rhs(t + REAL({}) * h, yt);\n", lit(tab.c[st]));
    }
    for (name, w, init) in [("y1", tab.b, "y[i]"), ("er", tab.e, "REAL(0.0)"), ("r4", tab.d, "REAL(0.0)")] {
        s += &format!("{ind}for (var i = 0u; i < N; i = i + 1u) {{ {name}[i] = {init}; }}\n");
        for (st, &c) in w.iter().enumerate() {
            if c != 0.0 {
                s += &format!("{ind}{{ let ww = REAL({}) * h; for (var i = 0u; i < N; i = i + 1u) {{ {name}[i] = {name}[i] + ww * k{st}[i]; }} }}\n", lit(c));
            }
        }
    }
    s += &format!("{ind}return StepOut(y1, er, r4, k{});\n}}\n", tab.stages - 1);
    s
}

/// The kernel of a batch with `method` (RK4: rk4.wgsl; RODAS4 and DOPRI5: adaptive.wgsl with
/// METHOD 0 and 1), specialised.
pub fn kernel(key: &BatchKey, method: MethodKind, f64_: bool) -> Kernel {
    let u = unit_roundoff(f64_);
    let mut p = Prelude::new(f64_)
        .uint("N_SEG", key.n)
        .uint("NC", key.order)
        .uint("NP", key.pieces)
        .uint("IN_MODEL_LEN", model_fields(key.n, key.order).stride())
        .real("ROOT_TOL", 4.0 * u)
        .layout(&piece_layout(key));
    let (label, file, budget) = if method == MethodKind::Rk4 {
        p = p.layout(&rk4_input(key)).layout(&output_layout(key.n, false)).layout(&rk4_state(key.n));
        let t = RK4;
        for (name, v) in [("RK_A21", t.a[1][0]), ("RK_A32", t.a[2][1]), ("RK_A43", t.a[3][2]), ("RK_C2", t.c[1]), ("RK_C3", t.c[2]), ("RK_C4", t.c[3])] {
            p = p.real(name, v);
        }
        for (k, b) in t.b.iter().enumerate().take(4) {
            p = p.real(&format!("RK_B{}", k + 1), *b);
        }
        ("robot_rk4", RK4_WGSL, STEP_BUDGET)
    } else {
        p = p
            .layout(&adaptive_input(key))
            .layout(&output_layout(key.n, true))
            .layout(&adaptive_state(key.n))
            .real("JAC_FLOOR", 1e3 * u)
            // sqrt in the kernel's precision, as the CPU takes it (Robot::phi_dphi).
            .real("SQRT_JAC_FLOOR", if f64_ { (1e3 * u).sqrt() } else { ((1e3 * u) as f32).sqrt() as f64 })
            // On an expanded piece the differences carry f64's relative precision, and so
            // does the floor (Robot::expand_at); f32 only.
            .real("JAC_FLOOR_WIDE", WIDE_JAC_FLOOR)
            .real("SQRT_JAC_FLOOR_WIDE", (WIDE_JAC_FLOOR as f32).sqrt() as f64)
            .real("SECANT_BELOW", SECANT_BELOW)
            .real("GAMMA", RODAS4.gamma)
            .code(&rosenbrock_step(&RODAS4, f64_))
            .code(&explicit_step(&DOPRI5, f64_));
        ("robot_adaptive", ADAPTIVE_WGSL, RODAS_BUDGET)
    };
    let files: &[&str] = if key.wide { &[file, COMMON_WGSL, DIFFS_WIDE_WGSL, DS_WGSL] } else { &[file, COMMON_WGSL, DIFFS_WGSL] };
    let mut k = Kernel::new(label, &p, files)
        .unrolled()
        .constant("LAW", key.law as u32)
        .constant("FRONT", key.roles[0] as u32)
        .constant("EXT", key.roles[1] as u32)
        .constant("REAR", key.roles[2] as u32)
        .constant("MIN_CYCLES", key.min_cycles)
        .constant("STEP_BUDGET", budget);
    if method != MethodKind::Rk4 {
        k = k
            .constant("METHOD", if method == MethodKind::Dopri5 { 1 } else { 0 })
            .constant("EXPO_N", dyadic(0.2 - 0.75 * 0.04, DYADIC_BITS))
            .constant("BETA_N", dyadic(0.04, DYADIC_BITS))
            .constant("INIT_N", dyadic(0.2, 8));
    }
    k
}

/// The right-hand side kernel.
pub fn rhs_kernel(n: usize, order: usize, law: u8, f64_: bool) -> Kernel {
    let p = Prelude::new(f64_).uint("N_SEG", n).uint("NC", order).uint("IN_MODEL_LEN", model_fields(n, order).stride()).layout(&rhs_input(n, order));
    Kernel::new("robot_rhs", &p, &[RHS_WGSL, COMMON_WGSL]).unrolled().constant("LAW", law as u32)
}

/// Refuse a wide batch (f32, pure law) on an adapter whose f32 arithmetic breaks the
/// double-f32 differences.
fn require_double_f32(ctx: &GpuContext, key: &BatchKey) -> Result<(), GpuError> {
    if !key.wide {
        return Ok(());
    }
    let c = ctx.double_f32()?;
    if c.ok() {
        Ok(())
    } else {
        Err(GpuError::Unsupported(format!(
            "f32 on the pure sqrt law needs error-free double-f32 sums and products, and {} gives {} inexact sums and {} inexact products of {} (largest pair error {:.1e}); use --precision f64, the CPU backend, or a regularised orifice law",
            ctx.adapter, c.inexact_sums, c.inexact_products, c.items, c.worst_relative
        )))
    }
}

/// One case's model parameters (the `a`..`pt_isqrt` fields), its pieces and its batch key,
/// for a kernel in f64 or f32.
fn pack_robot(c: &Case, f64_: bool) -> Result<(Vec<f64>, Vec<f64>, BatchKey), GpuError> {
    let spans = c.solver.spans(&c.robot.input);
    let n = c.robot.n();
    let Some(first) = spans.first() else { return Err(GpuError::Unsupported("an input without pieces".into())) };
    let (v, order, law, _) = gpu_params_on(&c.robot, first);
    let key = BatchKey {
        n,
        order,
        law,
        pieces: spans.len(),
        roles: [c.events.front, c.events.extender, c.events.rear],
        min_cycles: c.solver.min_cycles,
        wide: BatchKey::wide_for(f64_, law),
        warp: c.solver.method.rtol().is_some(),
    };
    let head = v[..v.len() - 2].to_vec();
    let c_at = 2 * n;
    let pl = piece_layout(&key);
    let mut pieces = vec![];
    for sp in &spans {
        let (v, _, _, kind) = gpu_params_on(&c.robot, sp);
        if kind != 0 {
            return Err(GpuError::Unsupported("sine inputs (transcendentals in f64 shaders)".into()));
        }
        let len = v.len();
        let mut rec = vec![0.0; pl.stride()];
        rec[pl.at("len")] = sp.t1 - sp.t0;
        rec[pl.at("u0")] = v[len - 2];
        rec[pl.at("slope")] = v[len - 1];
        rec[pl.at("window")] = if sp.window == Window::Inflate { 0.0 } else { 1.0 };
        if key.warp {
            rec[pl.at("warped")] = if sp.warped { 1.0 } else { 0.0 };
        }
        if key.wide {
            let (dh, dl) = (pl.at("dh"), pl.at("dl"));
            match f32_expansion_on(&c.robot, sp) {
                Some(e) => {
                    rec[pl.at("expanded")] = 1.0;
                    rec[pl.at("uref")] = e.u_ref;
                    rec[pl.at("x0")..pl.at("x0") + n].copy_from_slice(&e.x0);
                    for (i, row) in e.d.iter().enumerate() {
                        for (m, &x) in row.iter().enumerate() {
                            let hi = x as f32 as f64;
                            rec[dh + i * order + m] = hi;
                            rec[dl + i * order + m] = x - hi;
                        }
                    }
                }
                // The plain differences on this piece: the polynomial itself around 0.
                None => rec[dh..dh + n * order].copy_from_slice(&v[c_at..c_at + n * order]),
            }
        }
        pieces.extend(rec);
    }
    Ok((head, pieces, key))
}

/// Pack a batch: per case a record of `layout(key)` with the model fields, `solver(case)`
/// (name, value pairs) and the pieces; all cases must share one [`BatchKey`].
fn pack_batch(cases: &[Case], f64_: bool, layout: fn(&BatchKey) -> Layout, solver: impl Fn(&Case) -> Result<Vec<(&'static str, f64)>, GpuError>) -> Result<(Vec<f64>, BatchKey, Layout), GpuError> {
    let mut flat = vec![];
    let mut shape: Option<(BatchKey, Layout)> = None;
    for c in cases {
        let block = solver(c)?;
        let (hv, pieces, key) = pack_robot(c, f64_)?;
        let (k0, l) = shape.get_or_insert_with(|| (key, layout(&key)));
        if *k0 != key {
            return Err(GpuError::Unsupported("cases of one GPU batch must share segments, order, law, input shape, roles and min_cycles".into()));
        }
        let mut rec = vec![0.0; l.stride()];
        rec[..hv.len()].copy_from_slice(&hv);
        for (name, v) in block {
            rec[l.at(name)] = v;
        }
        if key.wide {
            rec[l.at("ds_one")] = 1.0;
        }
        let p0 = l.at("pieces");
        rec[p0..p0 + pieces.len()].copy_from_slice(&pieces);
        flat.extend(rec);
    }
    let (key, l) = shape.ok_or_else(|| GpuError::Unsupported("an empty batch".into()))?;
    Ok((flat, key, l))
}

/// Outcomes from the kernels' output records: the status codes are shared (0 ok, 1 ok by the
/// stall rule, 2 no steady state, 3 max steps, 4 step too small, 5 non-finite), and so are the
/// CPU's messages.
fn decode(cases: &[Case], out: &[f64], l: &Layout, n: usize, u: f64) -> Vec<Outcome> {
    let adaptive = l.stride() > output_layout(n, false).stride();
    cases
        .iter()
        .zip(out.chunks(l.stride()))
        .map(|(c, o)| {
            let e0 = l.at("ev");
            let ev = |k: usize| if o[e0 + 2 * k] >= 0.0 { Some((o[e0 + 2 * k], o[e0 + 2 * k + 1])) } else { None };
            let rec = CycleRecord { events: [ev(0), ev(1), ev(2), ev(3)], x_min: o[l.at("xmin")..l.at("xmin") + n].to_vec(), x_max: o[l.at("xmax")..l.at("xmax") + n].to_vec() };
            let cycles = o[l.at("cycles")] as u32;
            let code = o[l.at("status")] as u32;
            let residual = o[l.at("residual")];
            let rejected = if adaptive { o[l.at("rejected")] as u64 } else { 0 };
            let stats = Stats { steps: o[l.at("steps")] as u64, rejected, ..Default::default() };
            let steady = c.solver.steady_tol.max((64.0 * u).max(0.1 * c.solver.method.rtol().unwrap_or(0.0)));
            match code {
                0 => outcome_from(&c.robot, &c.events, &rec, cycles, stats, Status::Ok, String::new(), residual),
                1 => outcome_from(&c.robot, &c.events, &rec, cycles, stats, Status::Ok,
                    format!("steady at the solver's resolution: residual {residual:.2e} stopped contracting (steady_tol {steady:.1e})"), residual),
                2 => outcome_from(&c.robot, &c.events, &rec, cycles, stats, Status::NoSteadyState,
                    format!("cycle cap {} reached; last cycle changed the state by {residual:.3e} > {steady:.1e}", c.solver.cycles.unwrap_or(c.solver.max_cycles).max(1)), residual),
                _ => {
                    let status = match code {
                        3 => Status::MaxSteps,
                        4 => Status::StepTooSmall,
                        _ => Status::NonFinite,
                    };
                    let why = match status {
                        Status::MaxSteps => format!("the step budget (solver.max_steps = {}) ran out", c.solver.max_steps),
                        Status::StepTooSmall => "the step size fell below what the precision resolves".to_string(),
                        _ => "the state became NaN or infinite".to_string(),
                    };
                    let mut x = Outcome::invalid(n, format!("integration failed in cycle {cycles} on the GPU: {why}"));
                    x.status = status;
                    x.cycles = cycles;
                    x.stats = stats;
                    x
                }
            }
        })
        .collect()
}

/// The first cycle's start in a case's initial state: the state, the cycle's start (its
/// steady-state residual is taken against it) and the range of each x_i so far.
fn put_start(s0: &mut [f64], sl: &Layout, x0: &[f64]) {
    for f in ["y", "ys", "xmin", "xmax"] {
        s0[sl.at(f)..sl.at(f) + x0.len()].copy_from_slice(x0);
    }
}

/// Whole cases with fixed-step RK4 (shaders/robot/rk4.wgsl), one invocation per case,
/// time-sliced: each dispatch advances every case by at most [`STEP_BUDGET`] steps. All cases
/// must share the segment count, polynomial order, flow law kind, input shape (linear pieces:
/// square or trapezoid), event roles and min_cycles; steady-state mode runs without Anderson
/// acceleration (use `accelerate = false` on the CPU to compare).
pub fn run_rk4(ctx: &GpuContext, cases: &[Case], f64_: bool) -> Result<Vec<Outcome>, GpuError> {
    if f64_ && !ctx.f64 {
        return Err(GpuError::NoF64(ctx.adapter.clone()));
    }
    let Some(first) = cases.first() else { return Ok(vec![]) };
    let n = first.robot.n();
    let u = unit_roundoff(f64_);
    let (flat, key, _) = pack_batch(cases, f64_, rk4_input, |c| {
        let Method::Rk4 { dt } = c.solver.method else {
            return Err(GpuError::Unsupported(format!("method {}: this kernel runs rk4", c.solver.method.name())));
        };
        Ok(vec![
            ("dt", dt),
            ("cycles", c.solver.cycles.unwrap_or(0) as f64),
            ("steady_tol", c.solver.steady_tol.max(64.0 * u)),
            ("max_cycles", c.solver.max_cycles.max(1) as f64),
            ("max_steps", c.solver.max_steps as f64),
            ("x_anchor", c.events.anchor - 1.0),
            ("x_contact", c.events.contact - 1.0),
        ])
    })?;
    require_double_f32(ctx, &key)?;
    let ol = output_layout(n, false);
    let sl = rk4_state(n);
    // Initial state: the case's start (solver.start), cycle 1, piece 0, step 0, running;
    // events not found.
    let mut state = vec![0.0; sl.stride() * cases.len()];
    let mut most_steps = 0u64;
    for (k, c) in cases.iter().enumerate() {
        let s0 = &mut state[k * sl.stride()..(k + 1) * sl.stride()];
        s0[sl.at("ev")..sl.at("ev") + 8].fill(-1.0);
        put_start(s0, &sl, &start_state(&c.robot, c.solver.start));
        s0[sl.at("cycle")] = 1.0;
        s0[sl.at("status")] = -1.0;
        let Method::Rk4 { dt } = c.solver.method else { unreachable!("packed as rk4") };
        let per_cycle: u64 = c.robot.input.spans().iter().map(|sp| ((sp.t1 - sp.t0) / dt).ceil().max(1.0) as u64 + 1).sum();
        let cyc = c.solver.cycles.unwrap_or(c.solver.max_cycles).max(1) as u64;
        most_steps = most_steps.max((per_cycle * cyc).min(c.solver.max_steps + 1));
    }
    let max_dispatches = most_steps / STEP_BUDGET as u64 + 8;
    let out = ctx.run_sliced(&kernel(&key, MethodKind::Rk4, f64_), &flat, &state, sl.stride(), sl.at("status"), ol.stride() * cases.len(), cases.len() as u32, f64_, max_dispatches)?;
    // Fixed steps: a cycle has a known number of steps; a mismatch means the driver cut a
    // loop short, and the result is refused rather than returned.
    for (k, (c, o)) in cases.iter().zip(out.chunks(ol.stride())).enumerate() {
        let code = o[ol.at("status")] as u32;
        if code == 0 || code == 2 {
            let Method::Rk4 { dt } = c.solver.method else { unreachable!("packed as rk4") };
            let per_cycle: u64 = c
                .robot
                .input
                .spans()
                .iter()
                .map(|sp| {
                    let len = sp.t1 - sp.t0;
                    if f64_ {
                        (len / dt - 1e-9).ceil().max(1.0) as u64
                    } else {
                        ((len as f32) / (dt as f32) - 1e-9f32).ceil().max(1.0) as u64
                    }
                })
                .sum();
            let expected = per_cycle * o[ol.at("cycles")] as u64;
            let steps = o[ol.at("steps")] as u64;
            if steps != expected {
                return Err(GpuError::Truncated { case: k, steps, expected });
            }
        }
    }
    Ok(decode(cases, &out, &ol, n, u))
}

/// Whole cases with adaptive RODAS4 (shaders/robot/adaptive.wgsl, METHOD 0), one invocation
/// per case, time-sliced: each dispatch makes at most [`RODAS_BUDGET`] step attempts per case.
/// The same algorithm as the CPU reference (step control, events, steady state with the stall
/// rule and Anderson acceleration), so f64 results match it to rounding.
pub fn run_rodas4(ctx: &GpuContext, cases: &[Case], f64_: bool) -> Result<Vec<Outcome>, GpuError> {
    run_adaptive(ctx, cases, f64_, false)
}

/// Whole cases with adaptive Dormand-Prince 5(4) (METHOD 1), as [`run_rodas4`] does with
/// RODAS4: the CPU algorithm, Shampine's dense output for the events.
pub fn run_dopri5(ctx: &GpuContext, cases: &[Case], f64_: bool) -> Result<Vec<Outcome>, GpuError> {
    run_adaptive(ctx, cases, f64_, true)
}

fn run_adaptive(ctx: &GpuContext, cases: &[Case], f64_: bool, dopri: bool) -> Result<Vec<Outcome>, GpuError> {
    if f64_ && !ctx.f64 {
        return Err(GpuError::NoF64(ctx.adapter.clone()));
    }
    let Some(first) = cases.first() else { return Ok(vec![]) };
    let n = first.robot.n();
    let u = unit_roundoff(f64_);
    let (flat, key, _) = pack_batch(cases, f64_, adaptive_input, |c| {
        let m = if f64_ { clamp_tolerances::<f64>(c.solver.method) } else { clamp_tolerances::<f32>(c.solver.method) };
        let (rtol, atol) = match m {
            Method::Rodas4 { rtol, atol } if !dopri => (rtol, atol),
            Method::Dopri5 { rtol, atol } if dopri => (rtol, atol),
            _ => return Err(GpuError::Unsupported(format!("method {}: this kernel runs {}", m.name(), if dopri { "dopri5" } else { "rodas4" }))),
        };
        // sim::run_n's steady-state tolerances.
        let steady = c.solver.steady_tol.max((64.0 * u).max(0.1 * rtol));
        let stall = steady.max(10.0 * rtol);
        let accelerate = c.solver.cycles.is_none() && c.solver.accelerate;
        Ok(vec![
            ("rtol", rtol),
            ("atol", atol),
            ("cycles", c.solver.cycles.unwrap_or(0) as f64),
            ("steady_tol", steady),
            ("stall_tol", stall),
            ("max_cycles", c.solver.cycles.unwrap_or(c.solver.max_cycles).max(1) as f64),
            ("max_steps", c.solver.max_steps as f64),
            ("x_anchor", c.events.anchor - 1.0),
            ("x_contact", c.events.contact - 1.0),
            ("accelerate", if accelerate { 1.0 } else { 0.0 }),
        ])
    })?;
    require_double_f32(ctx, &key)?;
    let ol = output_layout(n, true);
    let sl = adaptive_state(n);
    let mut state = vec![0.0; sl.stride() * cases.len()];
    let mut most = 0u64;
    for (k, c) in cases.iter().enumerate() {
        let s0 = &mut state[k * sl.stride()..(k + 1) * sl.stride()];
        s0[sl.at("ev")..sl.at("ev") + 8].fill(-1.0);
        put_start(s0, &sl, &start_state(&c.robot, c.solver.start));
        s0[sl.at("cycle")] = 1.0;
        s0[sl.at("t")] = -1.0; // piece not started
        s0[sl.at("status")] = -1.0; // running
        most = most.max(c.solver.max_steps);
    }
    // Each dispatch makes RODAS_BUDGET attempts (a piece start or end costs one slot).
    let max_dispatches = most.saturating_mul(2) / RODAS_BUDGET as u64 + 64;
    let k = kernel(&key, if dopri { MethodKind::Dopri5 } else { MethodKind::Rodas4 }, f64_);
    let out = ctx.run_sliced(&k, &flat, &state, sl.stride(), sl.at("status"), ol.stride() * cases.len(), cases.len() as u32, f64_, max_dispatches)?;
    Ok(decode(cases, &out, &ol, n, u))
}

/// f(x) of the robot for every state in `states` (N values each, scaled as the model's
/// x = V - 1), in f32 or f64 on the GPU; `params` as Robot::gpu_params writes them.
pub fn robot_rhs(ctx: &GpuContext, params: &[f64], n: usize, order: usize, law: u8, states: &[f64], f64_: bool) -> Result<Vec<f64>, GpuError> {
    if f64_ && !ctx.f64 {
        return Err(GpuError::NoF64(ctx.adapter.clone()));
    }
    ctx.run(&rhs_kernel(n, order, law, f64_), &[Binding::Reals(params), Binding::Reals(states)], states.len(), states.len() / n, f64_)
}

/// Evaluate resolved cases on the GPU with the method they name (rk4, dopri5, rodas4), in
/// batches within the adapter's limits (at most 100,000 cases each).
pub fn evaluate(ctx: &GpuContext, cases: &[Case], f64_: bool) -> Result<Vec<Outcome>, GpuError> {
    let Some(first) = cases.first() else { return Ok(vec![]) };
    let n = first.robot.n();
    let order = first.robot.coeffs.iter().map(|c| c.len()).max().unwrap_or(1);
    // The largest binding per case: the input record (with up to 4 pieces, each with its
    // expansion when f32) or the state.
    let piece = 4 + if f64_ { 0 } else { 2 + n + 2 * n * order };
    let per_case = (2 * n + n * order + 2 + 10 + 4 * piece).max(adaptive_state(n).stride()) * 8;
    let batch = ctx.max_cases(per_case).min(100_000);
    let mut out = Vec::with_capacity(cases.len());
    for part in cases.chunks(batch) {
        out.extend(match part[0].solver.method {
            Method::Rk4 { .. } => run_rk4(ctx, part, f64_)?,
            Method::Dopri5 { .. } => run_dopri5(ctx, part, f64_)?,
            _ => run_rodas4(ctx, part, f64_)?,
        });
    }
    Ok(out)
}
