//! One case end to end: integrate cycle after cycle from rest until the cyclic steady state,
//! locate the events t_B, t_C, t_E, t_F on the dense output of the evaluated cycle and form
//! the objective (seed 000 eq. 22-24, read as in MODEL-NOTES section 1).
//!
//! Time is cycle-local (each cycle runs on [0, period]), so event times are those of Fig. 12
//! and f32 keeps its resolution over any number of cycles.

use crate::ode::warp::integrate_warped;
use crate::ode::{integrate, Budget, Dense, Failure, Method, Observer, Stats};
use super::input::{warped_spans, Span, Waveform, Window};
use super::equations::{dispatch_n, Robot, RobotParams};
use crate::model::Precision;
use crate::real::Real;

/// Event volumes and the objective's weights (seed 000 Fig. 2, eq. 22-24).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct EventSpec {
    /// Contact volume coefficient V_c (spirals touch the cannula).
    pub contact: f64,
    /// Anchoring volume coefficient V_a.
    pub anchor: f64,
    /// Index (0-based) of the front anchor (Act 1).
    pub front: usize,
    /// Index of the extender (Act 2).
    pub extender: usize,
    /// Index of the rear anchor (last actuator).
    pub rear: usize,
    /// Weights c1, c2, c3 of eq. 24.
    pub weights: [f64; 3],
    /// The extender's kinematics, when the scene asks for locomotion.
    pub locomotion: Option<super::locomotion::Extender>,
}

/// Solver settings of a case.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SolverSettings {
    /// Method and its accuracy setting.
    #[serde(skip)]
    pub method: Method,
    /// Fixed number of cycles (the last is evaluated); None: run to the cyclic steady state.
    pub cycles: Option<u32>,
    /// Steady state: max_i |x_i(end of cycle) - x_i(start of cycle)| <= steady_tol.
    pub steady_tol: f64,
    /// Fewest cycles before the steady state may be declared.
    pub min_cycles: u32,
    /// Cycle cap.
    pub max_cycles: u32,
    /// Step budget of the whole case (accepted + rejected).
    pub max_steps: u64,
    /// Accelerate the convergence to the cyclic steady state (Anderson(1) on the cycle map).
    pub accelerate: bool,
    /// The state cycle 1 starts from.
    pub start: Start,
    /// Seconds after each input edge integrated in the warped time t = s^2
    /// (crate::ode::warp; adaptive methods only, 0 = off).
    pub warp: f64,
}

impl SolverSettings {
    /// The spans one cycle is integrated on: the input's smooth pieces, with the first `warp`
    /// seconds after each edge split off and warped when the method is adaptive (RK4's fixed
    /// step is a step in t).
    pub fn spans(&self, input: &Waveform) -> Vec<Span> {
        let tau = if self.method.rtol().is_some() { self.warp } else { 0.0 };
        warped_spans(&input.spans(), tau)
    }
}

/// The state the first cycle starts from (`solver.start`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Start {
    /// Every actuator at its reference volume (V = 1).
    Rest,
    /// Each accumulator filled to its equilibrium at the input's high level, then drained to
    /// the level at the cycle's end ([`super::equations::drained_state`]): the cyclic steady
    /// state's start whenever the valves let the actuators drain within the low phase, so
    /// that the first cycle is already the steady one (default).
    Drained,
}

impl Start {
    /// The scene's name of this start.
    pub fn as_str(self) -> &'static str {
        match self {
            Start::Rest => "rest",
            Start::Drained => "drained",
        }
    }
}

/// The initial state x = V - 1 of a case's first cycle: rest, or the drained state (rest
/// where a level is not crossed).
pub fn start_state(p: &RobotParams, start: Start) -> Vec<f64> {
    let rest = vec![0.0; p.n()];
    match start {
        Start::Rest => rest,
        Start::Drained => {
            let spans = p.input.spans();
            // The input level at the end of the cycle (where the next cycle starts from).
            let end = spans.last().map(|sp| sp.u_at(sp.t1)).unwrap_or(p.input.low);
            super::equations::drained_state(p, p.input.high.max(p.input.low), end).unwrap_or(rest)
        }
    }
}

/// Per-case status. Order of precedence: failures first, then `no_steady_state`, then
/// `event_missing`, then `ok`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// All events found on a steady cycle.
    Ok,
    /// One or more events missing; their windows contribute 0 to J_vol.
    EventMissing,
    /// The cycle cap was reached before the steady-state tolerance; results are of the last cycle.
    NoSteadyState,
    /// The step budget ran out.
    MaxSteps,
    /// The step size underflowed.
    StepTooSmall,
    /// The state became NaN or infinite.
    NonFinite,
    /// The case's parameters are invalid (e.g. a swept combination violates a constraint).
    Invalid,
}

impl Status {
    /// Name as written in results.csv.
    pub fn as_str(&self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::EventMissing => "event_missing",
            Status::NoSteadyState => "no_steady_state",
            Status::MaxSteps => "max_steps",
            Status::StepTooSmall => "step_too_small",
            Status::NonFinite => "non_finite",
            Status::Invalid => "invalid",
        }
    }
    /// All statuses, in order.
    pub const ALL: [Status; 7] = [
        Status::Ok,
        Status::EventMissing,
        Status::NoSteadyState,
        Status::MaxSteps,
        Status::StepTooSmall,
        Status::NonFinite,
        Status::Invalid,
    ];
    /// Whether the objective is defined (the integration finished).
    pub fn has_objective(&self) -> bool {
        matches!(self, Status::Ok | Status::EventMissing | Status::NoSteadyState)
    }
}

impl From<Failure> for Status {
    fn from(f: Failure) -> Self {
        match f {
            Failure::MaxSteps => Status::MaxSteps,
            Failure::StepTooSmall => Status::StepTooSmall,
            Failure::NonFinite => Status::NonFinite,
        }
    }
}

/// Result of one case.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Outcome {
    /// J_vol (eq. 24); NaN when the status has no objective.
    pub j_vol: f64,
    /// V_fwd (eq. 22).
    pub v_fwd: f64,
    /// V_rev (eq. 23).
    pub v_rev: f64,
    /// Event times in s within the evaluated cycle (None: not found).
    pub t_b: Option<f64>,
    /// t_C.
    pub t_c: Option<f64>,
    /// t_E.
    pub t_e: Option<f64>,
    /// t_F.
    pub t_f: Option<f64>,
    /// Per-actuator smallest volume coefficient V over the evaluated cycle.
    pub v_min: Vec<f64>,
    /// Per-actuator largest V over the evaluated cycle.
    pub v_max: Vec<f64>,
    /// Cycles integrated (the last one is evaluated).
    pub cycles: u32,
    /// Status.
    pub status: Status,
    /// Explanation for a non-ok status (empty for ok).
    pub message: String,
    /// The evaluated cycle visits volumes where an accumulator's dP/dV <= 0.
    pub nonmonotone: bool,
    /// Work counters over all cycles.
    pub stats: Stats,
    /// Largest change of the state over the last cycle (the steady-state residual).
    pub cycle_residual: f64,
    /// Locomotion per cycle (when the scene has a `[locomotion]` section).
    pub locomotion: Option<super::locomotion::Locomotion>,
    /// The per-case accuracy estimate, when the scene asks for it (`output.error_estimate`).
    pub estimate: Option<ErrorEstimate>,
}

impl Outcome {
    /// The locomotion to write for a scene that asks for it: the computed one, or
    /// `no_objective` (NaN strokes) for a case whose integration failed before it.
    pub fn locomotion_or_failed(&self) -> super::locomotion::Locomotion {
        use super::locomotion::{LocoStatus, Locomotion};
        self.locomotion.unwrap_or(Locomotion::failed(LocoStatus::NoObjective))
    }

    /// An outcome for a case that could not be evaluated at all.
    pub fn invalid(n: usize, message: String) -> Self {
        Outcome {
            j_vol: f64::NAN,
            v_fwd: f64::NAN,
            v_rev: f64::NAN,
            t_b: None,
            t_c: None,
            t_e: None,
            t_f: None,
            v_min: vec![f64::NAN; n],
            v_max: vec![f64::NAN; n],
            cycles: 0,
            status: Status::Invalid,
            message,
            nonmonotone: false,
            stats: Stats::default(),
            cycle_residual: f64::NAN,
            locomotion: None,
            estimate: None,
        }
    }
}

/// One sample of a trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Cycle-local time (s) plus the cycle's start time.
    pub t: f64,
    /// Input in Pa.
    pub u: f64,
    /// Volume coefficients V_i.
    pub v: Vec<f64>,
    /// Pressures in Pa.
    pub p: Vec<f64>,
    /// Valve flows in m^3/s.
    pub q: Vec<f64>,
}

struct CycleObserver<T: Real, const N: usize> {
    window: Window,
    /// Cycle-local start time of the current piece (observer times are piece-local).
    offset: f64,
    xa: T,
    xc: T,
    front: usize,
    ext: usize,
    rear: usize,
    tb: Option<(f64, T)>,
    tc: Option<(f64, T)>,
    te: Option<(f64, T)>,
    tf: Option<(f64, T)>,
    xmin: [T; N],
    xmax: [T; N],
}

impl<T: Real, const N: usize> CycleObserver<T, N> {
    fn new(ev: &EventSpec, y0: &[T; N]) -> Self {
        CycleObserver {
            window: Window::Inflate,
            offset: 0.0,
            xa: T::c(ev.anchor - 1.0),
            xc: T::c(ev.contact - 1.0),
            front: ev.front,
            ext: ev.extender,
            rear: ev.rear,
            tb: None,
            tc: None,
            te: None,
            tf: None,
            xmin: *y0,
            xmax: *y0,
        }
    }
}

#[inline]
fn locate<T: Real, const N: usize>(d: &Dense<T, N>, comp: usize, level: T, dir: i32, ext: usize, offset: f64) -> Option<(f64, T)> {
    d.crossing(comp, level, dir).map(|th| (offset + d.time(th).f64(), d.comp(ext, th)))
}

impl<T: Real, const N: usize> Observer<T, N> for CycleObserver<T, N> {
    #[inline]
    fn step(&mut self, d: &Dense<T, N>) {
        let y1 = d.y1();
        for i in 0..N {
            self.xmin[i] = self.xmin[i].min(y1[i]);
            self.xmax[i] = self.xmax[i].max(y1[i]);
        }
        match self.window {
            Window::Inflate => {
                if self.tb.is_none() {
                    self.tb = locate(d, self.front, self.xa, 1, self.ext, self.offset);
                }
                if self.tc.is_none() {
                    self.tc = locate(d, self.rear, self.xc, 1, self.ext, self.offset);
                }
            }
            Window::Deflate => {
                if self.te.is_none() {
                    self.te = locate(d, self.front, self.xc, -1, self.ext, self.offset);
                }
                if self.tf.is_none() {
                    self.tf = locate(d, self.rear, self.xa, -1, self.ext, self.offset);
                }
            }
        }
    }
}

struct Sampler<'a, T: Real, const N: usize> {
    robot: &'a Robot<T, N>,
    next: usize,
    dt: f64,
    /// Start of the cycle in absolute time (added to written times).
    offset: f64,
    /// Cycle-local start of the current piece.
    piece_t0: f64,
    out: Vec<Sample>,
}

impl<T: Real, const N: usize> Sampler<'_, T, N> {
    /// Record a sample at cycle-local time t.
    fn push(&mut self, t: f64, y: &[T; N]) {
        let tt = T::c(t - self.piece_t0);
        self.out.push(Sample {
            t: t + self.offset,
            u: self.robot.u_pa(tt),
            v: y.iter().map(|x| x.f64() + 1.0).collect(),
            p: self.robot.pressures_pa(y).to_vec(),
            q: self.robot.flows(tt, y).to_vec(),
        });
    }
}

impl<T: Real, const N: usize> Observer<T, N> for Sampler<'_, T, N> {
    fn step(&mut self, d: &Dense<T, N>) {
        let (t0, t1) = (self.piece_t0 + d.time(T::zero()).f64(), self.piece_t0 + d.time(T::one()).f64());
        loop {
            let ts = self.next as f64 * self.dt;
            if ts > t1 + 1e-12 * self.dt {
                break;
            }
            if ts >= t0 - 1e-12 * self.dt {
                let y = d.at(T::c(ts - self.piece_t0));
                self.push(ts, &y);
            }
            self.next += 1;
        }
    }
}

/// Mass balance of one cycle (checked on request, see [`run_case_checked`]): the inflow
/// through valve 1, integral of q_1 dt by the trapezoid rule on the accepted steps' end
/// points, against the volume stored, sum_i Vref_i (V_i(end) - V_i(start)). In eq. 21 every
/// valve flow leaves one actuator and enters the next, so only q_1 changes the total.
///
/// The end points are the integrator's own states. Between them the flow is uncertain: the
/// sqrt law is not Lipschitz at dP = 0, so the flow of an interpolated state can be far off
/// near equilibrium (an interpolation error of 1e-8 in V reads as a flow of K sqrt(P' 1e-8));
/// Gauss nodes on the dense output put one Table III case with K1 = 9e-8 and a 1.4 MPa input
/// off by 6 % of the throughput, while the end points agree with the stored volume to 1e-4.
/// The rule's own uncertainty is bounded per step by |trapezoid - midpoint rule| (midpoint
/// flow on the dense output) and summed into `quadrature`: a step that crosses a kink of the
/// flow (a valve reaching dP = 0) is where the trapezoid rule is least accurate.
struct MassObserver<'a, T: Real, const N: usize> {
    robot: &'a Robot<T, N>,
    inflow: f64,
    throughput: f64,
    quadrature: f64,
}

impl<T: Real, const N: usize> Observer<T, N> for MassObserver<'_, T, N> {
    fn step(&mut self, d: &Dense<T, N>) {
        // In the step's variable theta: integral of q dt = integral of q dt/dtheta dtheta
        // (dt/dtheta = h, or h 2 s on a warped step, where q dt/dtheta is smooth).
        let (zero, half, one) = (T::zero(), T::c(0.5), T::one());
        let (w0, wm, w1) = (d.dtime(zero).f64(), d.dtime(half).f64(), d.dtime(one).f64());
        let q0 = self.robot.flows(d.time(zero), &d.y0())[0] * w0;
        let q1 = self.robot.flows(d.time(one), &d.y1())[0] * w1;
        let qm = self.robot.flows(d.time(half), &d.at_theta(half))[0] * wm;
        self.inflow += 0.5 * (q0 + q1);
        self.throughput += 0.5 * (q0.abs() + q1.abs());
        self.quadrature += (0.5 * (q0 + q1) - qm).abs();
    }
}

/// Mass balance of the evaluated cycle.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct MassBalance {
    /// Integral of the inflow q_1 over the cycle in m^3 (trapezoid rule on the step end points).
    pub inflow: f64,
    /// Integral of |q_1| over the cycle in m^3 (the scale of the balance).
    pub throughput: f64,
    /// Bound on the quadrature error of `inflow`: sum over steps of h |trapezoid - midpoint|.
    pub quadrature: f64,
    /// Volume stored over the cycle, sum_i Vref_i (V_i(end) - V_i(start)), in m^3.
    pub stored: f64,
}

impl MassBalance {
    /// Whether |stored - inflow| is within the quadrature bound plus `rel` of the throughput.
    pub fn balanced(&self, rel: f64) -> bool {
        (self.stored - self.inflow).abs() <= self.quadrature + rel * self.throughput
    }
    /// |stored - inflow| relative to the cycle's throughput (0 when nothing flowed).
    pub fn relative_error(&self) -> f64 {
        let d = (self.stored - self.inflow).abs();
        if self.throughput > 0.0 {
            d / self.throughput
        } else {
            d
        }
    }
}

/// Tolerances no tighter than precision `T` can meet: rtol >= 32 u, atol >= 32 u * 1e-2 for
/// DOPRI5, 16 u and 16 u * 1e-2 for the Rosenbrock methods (u = unit roundoff; for f32 rtol
/// >= 1.9e-6 and 9.5e-7). A tighter request would only shrink the step until it underflows.
pub fn clamp_tolerances<T: Real>(m: Method) -> Method {
    let rmin = 32.0 * T::UNIT_ROUNDOFF;
    // The Rosenbrock methods go to 16 u: with the pressure differences formed around the
    // equilibrium (Robot::diffs) their steps are no longer noise-bound there, and on the
    // default sweep in f32 16 u gives max |dJ_vol| 3.1e-6 against f64 at 0.40x its steps, where
    // 32 u gave 3.2e-5 (its error estimate lets event windows drift; docs/PERFORMANCE.md).
    let rmin_ros = 16.0 * T::UNIT_ROUNDOFF;
    match m {
        Method::Dopri5 { rtol, atol } => Method::Dopri5 { rtol: rtol.max(rmin), atol: atol.max(rmin * 1e-2) },
        Method::Rodas3 { rtol, atol } => Method::Rodas3 { rtol: rtol.max(rmin_ros), atol: atol.max(rmin_ros * 1e-2) },
        Method::Rodas4 { rtol, atol } => Method::Rodas4 { rtol: rtol.max(rmin_ros), atol: atol.max(rmin_ros * 1e-2) },
        m => m,
    }
}

/// The tighter setting of a per-case accuracy estimate: adaptive methods at rtol / 100 and
/// atol / 100, RK4 at dt / 4, steady-state tolerance / 100. Evaluated in f64 (for an f32 run
/// the estimate then includes the rounding of f32). At rtol / 10 the two evaluations agreed
/// by chance on 2 of 120 test cases (1e-10 apart, true error 4e-9): an adaptive method's
/// error is not smooth in the tolerance; / 100 (about 2.5x the nominal steps for RODAS4)
/// bounded all of them.
pub fn tighter(s: &SolverSettings) -> SolverSettings {
    let method = match s.method {
        Method::Rk4 { dt } => Method::Rk4 { dt: dt / 4.0 },
        Method::Dopri5 { rtol, atol } => Method::Dopri5 { rtol: rtol / 100.0, atol: atol / 100.0 },
        Method::Rodas3 { rtol, atol } => Method::Rodas3 { rtol: rtol / 100.0, atol: atol / 100.0 },
        Method::Rodas4 { rtol, atol } => Method::Rodas4 { rtol: rtol / 100.0, atol: atol / 100.0 },
    };
    SolverSettings { method, steady_tol: s.steady_tol / 100.0, ..*s }
}

/// Safety factor of [`estimate`]: 2 |J - J_tight| bounds |J - J_true| whenever the tighter
/// evaluation's own error is at most half the nominal one (order 4 at rtol / 100 predicts
/// 1 / 40; tests/accuracy.rs checks the bound on held-out cases).
pub const ESTIMATE_SAFETY: f64 = 2.0;

/// A per-case accuracy estimate from a second evaluation at the [`tighter`] setting. It
/// measures solver error; a `no_steady_state` case's distance to the steady state (both
/// evaluations stop at the same cycle cap) is not in it: that case's status says so.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ErrorEstimate {
    /// Estimated |J_vol error|: ESTIMATE_SAFETY |J - J_tight| (None: no objective on one side).
    pub j_vol_err: Option<f64>,
    /// Estimated event-time error in s: ESTIMATE_SAFETY max |t - t_tight| over the events
    /// found by both (None: an event found by only one of them, or no objective).
    pub t_err: Option<f64>,
    /// Why an estimate is missing (empty when both are present).
    pub note: String,
}

/// Compare a nominal outcome with its tighter re-evaluation.
pub fn estimate(nominal: &Outcome, tight: &Outcome) -> ErrorEstimate {
    if !nominal.status.has_objective() {
        return ErrorEstimate { j_vol_err: None, t_err: None, note: String::new() };
    }
    if !tight.status.has_objective() {
        return ErrorEstimate { j_vol_err: None, t_err: None, note: format!("no error estimate: the tighter evaluation ended {}", tight.status.as_str()) };
    }
    let j = ESTIMATE_SAFETY * (nominal.j_vol - tight.j_vol).abs();
    let mut t = Some(0.0f64);
    let mut only = vec![];
    for (name, a, b) in [("t_B", nominal.t_b, tight.t_b), ("t_C", nominal.t_c, tight.t_c), ("t_E", nominal.t_e, tight.t_e), ("t_F", nominal.t_f, tight.t_f)] {
        match (a, b) {
            (Some(a), Some(b)) => t = t.map(|t| t.max(ESTIMATE_SAFETY * (a - b).abs())),
            (None, None) => {}
            _ => {
                t = None;
                only.push(name);
            }
        }
    }
    let note = if only.is_empty() { String::new() } else { format!("no event-time estimate: {} found at one setting only", only.join(", ")) };
    ErrorEstimate { j_vol_err: Some(j), t_err: t, note }
}

/// What to record besides the outcome.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Record {
    /// Nothing.
    None,
    /// `samples` samples per cycle of the evaluated cycle.
    SteadyCycle {
        /// Samples per cycle.
        samples: usize,
    },
    /// `samples` samples per cycle of every cycle from rest.
    AllCycles {
        /// Samples per cycle.
        samples: usize,
    },
}

/// What a backend records of the evaluated cycle: each event as (time in the cycle, extender
/// x = V - 1 there) and the range of every actuator's x. The objective is formed from it by
/// [`outcome_from`], the one place for eq. 22-24, whichever backend integrated.
#[derive(Debug, Clone, PartialEq)]
pub struct CycleRecord {
    /// t_B, t_C, t_E, t_F with the extender's x at each.
    pub events: [Option<(f64, f64)>; 4],
    /// Smallest x_i over the cycle.
    pub x_min: Vec<f64>,
    /// Largest x_i over the cycle.
    pub x_max: Vec<f64>,
}

fn finish<T: Real, const N: usize>(
    p: &RobotParams,
    ev: &EventSpec,
    obs: &CycleObserver<T, N>,
    cycles: u32,
    stats: Stats,
    status: Status,
    message: String,
    residual: f64,
) -> Outcome {
    let conv = |e: Option<(f64, T)>| e.map(|(t, x)| (t, x.f64()));
    let rec = CycleRecord {
        events: [conv(obs.tb), conv(obs.tc), conv(obs.te), conv(obs.tf)],
        x_min: obs.xmin.iter().map(|x| x.f64()).collect(),
        x_max: obs.xmax.iter().map(|x| x.f64()).collect(),
    };
    outcome_from(p, ev, &rec, cycles, stats, status, message, residual)
}

/// The objective (seed 000 eq. 22-24) and status of an evaluated cycle.
#[allow(clippy::too_many_arguments)]
pub fn outcome_from(
    p: &RobotParams,
    ev: &EventSpec,
    rec: &CycleRecord,
    cycles: u32,
    stats: Stats,
    status: Status,
    mut message: String,
    residual: f64,
) -> Outcome {
    let [tb, tc, te, tf] = rec.events;
    let v_fwd = match (tb, tc) {
        (Some(b), Some(c)) if c.0 > b.0 => c.1 - b.1,
        _ => 0.0,
    };
    let v_rev = match (te, tf) {
        (Some(e), Some(f)) if f.0 > e.0 => e.1 - f.1,
        _ => 0.0,
    };
    let [c1, c2, c3] = ev.weights;
    let j_vol = c1 * v_fwd * v_fwd + c2 * v_rev * v_rev - c3 * (v_fwd - v_rev) * (v_fwd - v_rev);
    let mut missing = vec![];
    for (name, e) in [("t_B", tb), ("t_C", tc), ("t_E", te), ("t_F", tf)] {
        if e.is_none() {
            missing.push(name);
        }
    }
    let mut status = status;
    if !missing.is_empty() && status == Status::Ok {
        status = Status::EventMissing;
    }
    if !missing.is_empty() {
        let m = format!("events not found in the evaluated cycle: {}", missing.join(", "));
        if message.is_empty() {
            message = m;
        } else {
            message = format!("{message}; {m}");
        }
    }
    let v_min: Vec<f64> = rec.x_min.iter().map(|x| x + 1.0).collect();
    let v_max: Vec<f64> = rec.x_max.iter().map(|x| x + 1.0).collect();
    let nonmonotone = (0..v_min.len()).any(|i| nonmonotone_on(p, i, v_min[i], v_max[i]));
    let locomotion = ev.locomotion.map(|e| {
        if status.has_objective() {
            e.per_cycle(&rec.events)
        } else {
            super::locomotion::Locomotion::failed(super::locomotion::LocoStatus::NoObjective)
        }
    });
    Outcome {
        j_vol,
        v_fwd,
        v_rev,
        t_b: tb.map(|e| e.0),
        t_c: tc.map(|e| e.0),
        t_e: te.map(|e| e.0),
        t_f: tf.map(|e| e.0),
        v_min,
        v_max,
        cycles,
        status,
        message,
        nonmonotone,
        stats,
        cycle_residual: residual,
        locomotion,
        estimate: None,
    }
}

/// Whether accumulator i's dP/dV is <= 0 somewhere in [v_lo, v_hi] (checked at 257 points).
pub fn nonmonotone_on(p: &RobotParams, i: usize, v_lo: f64, v_hi: f64) -> bool {
    if !(v_lo.is_finite() && v_hi.is_finite()) {
        return false;
    }
    (0..=256).any(|k| {
        let v = v_lo + (v_hi - v_lo) * k as f64 / 256.0;
        p.dpressure(i, v) <= 0.0
    })
}

/// Evaluate one case in precision `T` with `N` segments.
pub fn run_n<T: Real, const N: usize>(
    p: &RobotParams,
    ev: &EventSpec,
    s: &SolverSettings,
    record: Record,
) -> (Outcome, Vec<Sample>) {
    let (o, samples, _) = run_inner::<T, N>(p, ev, s, record, false);
    (o, samples)
}

fn run_mass_n<T: Real, const N: usize>(p: &RobotParams, ev: &EventSpec, s: &SolverSettings) -> (Outcome, Option<MassBalance>) {
    let (o, _, m) = run_inner::<T, N>(p, ev, s, Record::None, true);
    (o, m)
}

fn run_inner<T: Real, const N: usize>(
    p: &RobotParams,
    ev: &EventSpec,
    s: &SolverSettings,
    record: Record,
    check_mass: bool,
) -> (Outcome, Vec<Sample>, Option<MassBalance>) {
    let robot = Robot::<T, N>::new(p);
    let method = clamp_tolerances::<T>(s.method);
    let s = &SolverSettings { method, ..*s };
    let pieces: Vec<CyclePiece<T, N>> = s
        .spans(&p.input)
        .iter()
        .map(|sp| CyclePiece { t0: sp.t0, len: T::c(sp.t1 - sp.t0), window: sp.window, sys: robot.on(sp), warped: sp.warped })
        .collect();
    let mut y = [T::zero(); N];
    for (yi, x) in y.iter_mut().zip(start_state(p, s.start)) {
        *yi = T::c(x);
    }
    let mut stats = Stats::default();
    let mut budget = Budget { steps_left: s.max_steps };
    let period = p.input.period;
    let max_cycles = s.cycles.unwrap_or(s.max_cycles).max(1);
    let samples_per_cycle = match record {
        Record::None => 0,
        Record::SteadyCycle { samples } | Record::AllCycles { samples } => samples.max(2),
    };
    let mut all_samples = vec![];
    // Steady-state tolerance, never tighter than the precision and the solver can show: an
    // adaptive method's cycle map jumps by ~1e-2 rtol when its step sequence changes, so the
    // residual stalls there (measured on the default sweep); floor = max(64 u, rtol / 10).
    let floor = (64.0 * T::UNIT_ROUNDOFF).max(0.1 * s.method.rtol().unwrap_or(0.0));
    let steady_tol = s.steady_tol.max(floor);
    let stall_tol = steady_tol.max(10.0 * s.method.rtol().unwrap_or(0.0));
    let mut history: Vec<f64> = Vec::new();
    let accelerate = s.cycles.is_none() && !matches!(record, Record::AllCycles { .. }) && s.accelerate;
    let mut prev_pair: Option<([T; N], [T; N])> = None;
    for cycle in 1..=max_cycles {
        let y_start = y;
        let mut obs = CycleObserver::new(ev, &y);
        let mut sampler = Sampler { robot: &robot, next: 0, dt: period / (samples_per_cycle.max(1) as f64), offset: (cycle - 1) as f64 * period, piece_t0: 0.0, out: vec![] };
        let mut mass = MassObserver { robot: &robot, inflow: 0.0, throughput: 0.0, quadrature: 0.0 };
        for pc in &pieces {
            obs.window = pc.window;
            obs.offset = pc.t0;
            mass.robot = &pc.sys;
            let all = matches!(record, Record::AllCycles { .. });
            if all {
                sampler.robot = &pc.sys;
                sampler.piece_t0 = pc.t0;
            }
            let m = &s.method;
            let r = match (all, check_mass) {
                (false, false) => pc.integrate(m, y, &mut obs, &mut stats, &mut budget),
                (true, false) => pc.integrate(m, y, &mut Both(&mut obs, &mut sampler), &mut stats, &mut budget),
                (false, true) => pc.integrate(m, y, &mut Both(&mut obs, &mut mass), &mut stats, &mut budget),
                (true, true) => pc.integrate(m, y, &mut Both(&mut obs, &mut Both(&mut sampler, &mut mass)), &mut stats, &mut budget),
            };
            match r {
                Ok(y1) => y = y1,
                Err(f) => {
                    let why = match f {
                        Failure::MaxSteps => format!("the step budget (solver.max_steps = {}) ran out", s.max_steps),
                        Failure::StepTooSmall => "the step size fell below what the precision resolves".to_string(),
                        Failure::NonFinite => "the state became NaN or infinite".to_string(),
                    };
                    // Outputs of a partial cycle mean nothing: NaN / empty, with the reason.
                    let mut o = Outcome::invalid(N, format!("integration failed in cycle {cycle}: {why}"));
                    o.status = f.into();
                    o.cycles = cycle;
                    o.stats = stats;
                    all_samples.extend(sampler.out);
                    return (o, all_samples, None);
                }
            }
        }
        all_samples.extend(sampler.out);
        let balance = check_mass.then(|| MassBalance {
            inflow: mass.inflow,
            throughput: mass.throughput,
            quadrature: mass.quadrature,
            stored: (0..N).map(|i| p.vref[i] * (y[i].f64() - y_start[i].f64())).sum(),
        });
        let residual = (0..N).map(|i| (y[i] - y_start[i]).abs().f64()).fold(0.0, f64::max);
        let done_fixed = s.cycles.is_some() && cycle == max_cycles;
        let converged = s.cycles.is_none() && cycle >= s.min_cycles && residual <= steady_tol;
        // Stall at the solver's resolution: an adaptive method's cycle map jumps by about its
        // global error when the step sequence changes, so the residual can stop contracting
        // above steady_tol (seen with rodas4 at rtol 3e-8: 1e-7, while tighter runs of the same
        // case converge in 2 cycles to the same J within 1e-7). Accept when the residual is
        // below stall_tol and has not halved over the last 3 cycles.
        history.push(residual);
        let stalled = s.cycles.is_none()
            && history.len() >= 4
            && residual <= stall_tol
            && residual > 0.5 * history[history.len() - 4];
        let last_obs = obs;
        let last_start = y_start;
        if done_fixed || converged || stalled {
            let msg = if stalled && !converged {
                format!("steady at the solver's resolution: residual {residual:.2e} stopped contracting (steady_tol {steady_tol:.1e})")
            } else {
                String::new()
            };
            let o = finish(p, ev, &last_obs, cycle, stats, Status::Ok, msg, residual);
            if let Record::SteadyCycle { .. } = record {
                all_samples = sample_cycle::<T, N>(&robot, &pieces, &s.method, last_start, period, samples_per_cycle);
            }
            return (o, all_samples, balance);
        }
        if cycle == max_cycles {
            let msg = format!("cycle cap {max_cycles} reached; last cycle changed the state by {residual:.3e} > {steady_tol:.1e}");
            let o = finish(p, ev, &last_obs, cycle, stats, Status::NoSteadyState, msg, residual);
            if let Record::SteadyCycle { .. } = record {
                all_samples = sample_cycle::<T, N>(&robot, &pieces, &s.method, last_start, period, samples_per_cycle);
            }
            return (o, all_samples, balance);
        }
        // Anderson(1) acceleration of the cycle map x -> Phi(x) (only in steady-state mode and
        // when not recording every cycle): start the next cycle from
        // Phi(x_k) - g (Phi(x_k) - Phi(x_{k-1})), g = <r_k, r_k - r_{k-1}> / |r_k - r_{k-1}|^2,
        // r = Phi(x) - x. It only moves the start of the next cycle: the steady state is still
        // declared by the residual of an integrated cycle. Safeguard: |g| <= 4, else plain Phi.
        if accelerate {
            let next = anderson_step(&y_start, &y, &prev_pair);
            prev_pair = Some((y_start, y));
            y = next;
        }
    }
    unreachable!()
}

fn anderson_step<T: Real, const N: usize>(x: &[T; N], fx: &[T; N], prev: &Option<([T; N], [T; N])>) -> [T; N] {
    let Some((xp, fxp)) = prev else { return *fx };
    let (mut num, mut den) = (0.0, 0.0);
    for i in 0..N {
        let r = (fx[i] - x[i]).f64();
        let dr = r - (fxp[i] - xp[i]).f64();
        num += r * dr;
        den += dr * dr;
    }
    if !(den > 0.0) {
        return *fx;
    }
    let g = num / den;
    if !g.is_finite() || g.abs() > 4.0 {
        return *fx;
    }
    let mut out = *fx;
    for i in 0..N {
        out[i] = T::c(fx[i].f64() - g * (fx[i].f64() - fxp[i].f64()));
    }
    if all_finite_arr(&out) {
        out
    } else {
        *fx
    }
}

fn all_finite_arr<T: Real, const N: usize>(y: &[T; N]) -> bool {
    y.iter().all(|v| v.is_finite())
}

struct Both<'a, A, B>(&'a mut A, &'a mut B);
impl<T: Real, const N: usize, A: Observer<T, N>, B: Observer<T, N>> Observer<T, N> for Both<'_, A, B> {
    fn step(&mut self, d: &Dense<T, N>) {
        self.0.step(d);
        self.1.step(d);
    }
}

/// One piece of a cycle as the integrator runs it: its cycle-local start, its length in t,
/// its event window, the robot on its input, and whether it is integrated in warped time.
struct CyclePiece<T: Real, const N: usize> {
    t0: f64,
    len: T,
    window: Window,
    sys: Robot<T, N>,
    warped: bool,
}

impl<T: Real, const N: usize> CyclePiece<T, N> {
    /// Integrate the piece from y in piece-local time [0, len].
    #[inline(always)]
    fn integrate<O: Observer<T, N>>(&self, method: &Method, y: [T; N], obs: &mut O, stats: &mut Stats, budget: &mut Budget) -> Result<[T; N], Failure> {
        if self.warped {
            integrate_warped(method, &self.sys, self.len, y, obs, stats, budget)
        } else {
            integrate(method, &self.sys, T::zero(), self.len, y, obs, stats, budget)
        }
    }
}

fn sample_cycle<T: Real, const N: usize>(
    robot: &Robot<T, N>,
    pieces: &[CyclePiece<T, N>],
    method: &Method,
    y0: [T; N],
    period: f64,
    samples: usize,
) -> Vec<Sample> {
    let mut y = y0;
    let mut stats = Stats::default();
    let mut budget = Budget { steps_left: u64::MAX };
    let mut sampler = Sampler { robot, next: 0, dt: period / samples as f64, offset: 0.0, piece_t0: 0.0, out: vec![] };
    for pc in pieces {
        sampler.robot = &pc.sys;
        sampler.piece_t0 = pc.t0;
        match pc.integrate(method, y, &mut sampler, &mut stats, &mut budget) {
            Ok(y1) => y = y1,
            Err(_) => break,
        }
    }
    sampler.out
}

/// Largest number of segments a scene may declare.
pub const MAX_SEGMENTS: usize = 8;

/// Evaluate one case (dispatching on segment count and precision).
pub fn run_case(p: &RobotParams, ev: &EventSpec, s: &SolverSettings, precision: Precision) -> Outcome {
    run_record(p, ev, s, precision, Record::None).0
}

/// Evaluate one case and check the mass balance of its evaluated cycle ([`MassBalance`];
/// None when the integration failed). Costs three flow evaluations per accepted step more.
pub fn run_case_checked(p: &RobotParams, ev: &EventSpec, s: &SolverSettings, precision: Precision) -> (Outcome, Option<MassBalance>) {
    let n = p.n();
    match precision {
        Precision::F64 => dispatch_n!(n, f64, run_mass_n, p, ev, s),
        Precision::F32 => dispatch_n!(n, f32, run_mass_n, p, ev, s),
    }
}

/// Evaluate one case and record its trajectory.
pub fn run_record(p: &RobotParams, ev: &EventSpec, s: &SolverSettings, precision: Precision, record: Record) -> (Outcome, Vec<Sample>) {
    let n = p.n();
    match precision {
        Precision::F64 => dispatch_n!(n, f64, run_n, p, ev, s, record),
        Precision::F32 => dispatch_n!(n, f32, run_n, p, ev, s, record),
    }
}
