//! The serial hydraulic robot of seed 000: N accumulators (FREE actuators) filled one after
//! another through passive orifice valves from one square-wave pressure source.
//!
//! Seed 000 eq. 1 / 21, generalised to N = 1..8 segments, with x_i = V_i - 1 as the state:
//!
//! dx_i/dt = (q_i - q_{i+1}) / Vref_i,  q_i = K_i phi(P_{i-1} - P_i),  P_0 = u(t),  q_{N+1} = 0,
//!
//! where phi(dP) = sgn(dP) sqrt(|dP|) is the orifice law (eq. 7), K_i = Cd A_i sqrt(2/rho)
//! (eq. 8) and P_i(x) = sum_n c_n x^n is the accumulator polynomial (eq. 3-4). Each case is
//! integrated cycle after cycle to the cyclic steady state; its events t_B, t_C, t_E, t_F and
//! objective J_vol (eq. 22-24) come from the evaluated cycle ([`sim`]).
//!
//! Files: `scene.rs`/`schema.rs`/`keys.rs` (the scene sections, settable keys, validation),
//! `equations.rs`, `input.rs`, `constants.rs` (the model), `sim.rs` (one case end to end),
//! `locomotion.rs` (advance per cycle from the extender's kinematics), `gpu.rs` (the kernels of
//! shaders/robot/), `columns.rs` (results columns), `trajectory.rs` (`softsweep simulate`).

pub mod columns;
pub mod constants;
pub mod equations;
pub mod gpu;
pub mod input;
pub mod keys;
pub mod locomotion;
pub mod scene;
pub mod schema;
pub mod sim;
pub mod trajectory;

pub use equations::{FlowLaw, Robot, RobotParams};
pub use input::{WaveKind, Waveform};
pub use keys::Key;
pub use scene::{Case, Params};

use crate::error::{Error, SceneError};
use crate::model::{cpu_each, Cases, CaseOutcome, Eval, Invalid, Model, ModelOptions, Objective, Precision, Sense, SummaryContext};
use crate::output::table::{Cell, Column};
use crate::scene::{Envelope, Space};
use schema::OutputSpec;
use serde_json::json;
use crate::ode::MethodKind;
use sim::{Outcome, Status};

/// Metrics of a robot case (heatmaps, refine).
pub const METRICS: &[&str] = &["j_vol", "v_fwd", "v_rev", "t_b", "t_c", "t_e", "t_f", "cycles", "locomotion_mm", "locomotion_fwd_mm", "locomotion_rev_mm"];

/// The robot model: the base values of a scene and its output options.
#[derive(Debug, Clone)]
pub struct RobotModel {
    /// Base values of every case.
    pub base: Params,
    /// `[output]` (work counters, error estimate).
    pub output: OutputSpec,
}

/// The robot's totals over a set of cases.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RobotTally {
    /// Cases visiting a non-monotone accumulator range.
    pub nonmonotone: u64,
    /// Work counters (steps, rejected, rhs_evals, jac_evals).
    pub work: [u64; 4],
    /// Largest per-case j_vol_err (when the estimate is on).
    pub est_max: Option<f64>,
}

impl CaseOutcome for Outcome {
    fn status(&self) -> usize {
        Status::ALL.iter().position(|s| *s == self.status).unwrap_or(Status::ALL.len() - 1)
    }
    fn message(&self) -> &str {
        &self.message
    }
    fn add_note(&mut self, note: &str) {
        self.message = if self.message.is_empty() { note.to_string() } else { format!("{}; {note}", self.message) };
    }
}

impl RobotModel {
    /// Evaluate resolved cases in one batch: on the GPU with the method they name, or on every
    /// core (in order).
    pub fn evaluate_cases(cases: &[Case], ev: &Eval) -> Result<Vec<Outcome>, Error> {
        match ev.gpu {
            Some(g) => {
                let out = gpu::evaluate(g, cases, ev.precision == Precision::F64)?;
                (ev.progress)(cases.len());
                Ok(out)
            }
            None => Ok(cpu_each(Cases::Range(0..cases.len()), ev.progress, |k| {
                let c = &cases[k];
                sim::run_case(&c.robot, &c.events, &c.solver, ev.precision)
            })),
        }
    }
}

impl Model for RobotModel {
    const NAME: &'static str = "robot";
    const STATUSES: &'static [&'static str] = &["ok", "event_missing", "no_steady_state", "max_steps", "step_too_small", "non_finite", "invalid"];
    const MAX_CASES: u64 = 1 << 40;
    type Key = Key;
    type Params = Params;
    type Case = Case;
    type Outcome = Outcome;
    type Tally = RobotTally;

    fn parse(text: &str, file: &str, stem: &str) -> Result<(Self, Envelope), SceneError> {
        let (base, output, env) = scene::parse(text, file, stem)?;
        Ok((RobotModel { base, output }, env))
    }
    fn base(&self) -> &Params {
        &self.base
    }
    fn base_mut(&mut self) -> &mut Params {
        &mut self.base
    }
    fn apply_options(&mut self, opt: &ModelOptions) -> Result<(), Error> {
        if let Some(a) = opt.accuracy {
            // Method RODAS4 with the preset's tolerances (cycles, caps and step budget stay).
            let (rtol, atol, steady) = scene::accuracy_settings(a);
            self.base.method = MethodKind::Rodas4;
            self.base.rtol = rtol;
            self.base.atol = atol;
            self.base.steady_tol = steady;
        }
        if let Some(m) = &opt.method {
            self.base.method = MethodKind::parse(m).map_err(|message| Error::Override { arg: format!("--method {m}"), message })?;
            self.base.validate().map_err(|(k, msg)| Error::Override { arg: format!("--method {m}"), message: format!("{k}: {msg}") })?;
        }
        self.output.error_estimate |= opt.error_estimate;
        Ok(())
    }
    fn identity(&self) -> serde_json::Value {
        json!({ "base": self.base, "output": self.output })
    }
    fn describe(&self) -> String {
        format!("{} segments", self.base.n())
    }
    fn describe_more(&self) -> Vec<String> {
        self.base.extender().map(|e| format!("locomotion: extender {} / {} deg, length {} m (segment {})", e.alpha_deg, e.beta_deg, e.length, self.base.roles[1] + 1)).into_iter().collect()
    }

    fn parse_key(&self, name: &str) -> Result<Key, String> {
        let orders: Vec<usize> = self.base.accumulators.iter().map(|a| a.coefficients.len()).collect();
        keys::parse_key(name, self.base.n(), &orders)
    }
    fn canonical(&self, key: Key) -> String {
        key.canonical()
    }
    fn unit(&self, key: Key) -> String {
        self.base.unit_of(&key)
    }
    fn overlaps(a: &Key, b: &Key) -> bool {
        a.overlaps(b)
    }
    fn set(&self, p: &mut Params, key: Key, v: f64) {
        p.set(key, v)
    }
    fn validate(&self, p: &Params) -> Result<(), Invalid> {
        p.validate().map_err(|(k, m)| Invalid::new(k, m))
    }
    fn resolve(&self, p: &Params) -> Case {
        p.resolve()
    }

    fn eval(&self, c: &Case, precision: Precision) -> Outcome {
        sim::run_case(&c.robot, &c.events, &c.solver, precision)
    }
    fn invalid(&self, why: &Invalid) -> Outcome {
        Outcome::invalid(self.base.n(), why.to_string())
    }
    fn failed(&self, o: &Outcome) -> bool {
        matches!(o.status, Status::MaxSteps | Status::StepTooSmall | Status::NonFinite)
    }
    fn gpu_support(&self) -> Result<(), String> {
        if self.base.method == MethodKind::Rodas3 {
            return Err(format!("method {} does not run on the GPU (rk4, dopri5 and rodas4 do: --method rodas4)", self.base.method.as_str()));
        }
        if self.base.waveform == input::WaveKind::Sine {
            return Err("a sine input does not run on the GPU (transcendentals in f64 shaders; square and trapezoid do)".into());
        }
        Ok(())
    }
    /// Validated cases run in one batch on the chosen backend; with `output.error_estimate`
    /// every case is evaluated a second time at the tighter setting ([`sim::tighter`]) in f64
    /// (on the GPU where it has f64, else on the CPU).
    fn evaluate(&self, space: &Space<Key>, cases: Cases, ev: &Eval) -> Result<Vec<Outcome>, Error> {
        let n = cases.len();
        let mut out: Vec<Option<Outcome>> = vec![None; n];
        let mut resolved = vec![];
        let mut at = vec![];
        for k in 0..n {
            match self.case_at(space, cases.get(k)) {
                Ok(c) => {
                    resolved.push(c);
                    at.push(k);
                }
                Err(e) => out[k] = Some(self.invalid(&e)),
            }
        }
        let mut got = RobotModel::evaluate_cases(&resolved, ev)?;
        if self.output.error_estimate {
            let tight: Vec<Case> = resolved.iter().map(|c| Case { solver: sim::tighter(&c.solver), ..c.clone() }).collect();
            let tev = Eval { precision: Precision::F64, gpu: ev.gpu.filter(|g| g.f64), progress: &|_| {} };
            let t = RobotModel::evaluate_cases(&tight, &tev)?;
            for (o, t) in got.iter_mut().zip(&t) {
                o.estimate = Some(sim::estimate(o, t));
            }
        }
        for (k, o) in at.into_iter().zip(got) {
            out[k] = Some(o);
        }
        Ok(out.into_iter().map(|o| o.expect("every case evaluated")).collect())
    }

    fn columns(&self, space: &Space<Key>) -> Vec<Column> {
        columns::columns(space, &self.base, &self.output)
    }
    fn row(&self, space: &Space<Key>, idx: usize, o: &Outcome, out: &mut Vec<Cell>) {
        let p = self.params_at(space, idx);
        columns::row(&space.swept_values(idx), &p, o, &self.output, out)
    }
    fn metrics(&self) -> Vec<String> {
        METRICS.iter().map(|m| m.to_string()).collect()
    }
    fn check_metric(&self, name: &str) -> Result<(), String> {
        if !METRICS.contains(&name) {
            return Err(format!("unknown metric `{name}`; expected one of {}", METRICS.join(", ")));
        }
        if name.starts_with("locomotion") && self.base.locomotion.is_none() {
            return Err(format!("`{name}` needs a [locomotion] section (the extender's kinematics)"));
        }
        Ok(())
    }
    fn metric(&self, o: &Outcome, name: &str) -> f64 {
        let opt = |v: Option<f64>| v.unwrap_or(f64::NAN);
        if !o.status.has_objective() {
            return f64::NAN;
        }
        match name {
            "j_vol" => o.j_vol,
            "v_fwd" => o.v_fwd,
            "v_rev" => o.v_rev,
            "t_b" => opt(o.t_b),
            "t_c" => opt(o.t_c),
            "t_e" => opt(o.t_e),
            "t_f" => opt(o.t_f),
            "cycles" => o.cycles as f64,
            "locomotion_mm" => o.locomotion.map_or(f64::NAN, |m| m.mm),
            "locomotion_fwd_mm" => o.locomotion.map_or(f64::NAN, |m| m.fwd_mm),
            "locomotion_rev_mm" => o.locomotion.map_or(f64::NAN, |m| m.rev_mm),
            _ => f64::NAN,
        }
    }
    fn status_has_values(&self, status: usize) -> bool {
        Status::ALL.get(status).is_some_and(|s| s.has_objective())
    }
    fn objective(&self) -> Objective {
        Objective { metric: "j_vol".into(), sense: Sense::Maximize }
    }
    fn tally(&self, t: &mut RobotTally, o: &Outcome) {
        t.nonmonotone += o.nonmonotone as u64;
        t.work[0] += o.stats.steps;
        t.work[1] += o.stats.rejected;
        t.work[2] += o.stats.rhs_evals;
        t.work[3] += o.stats.jac_evals;
        if self.output.error_estimate {
            let e = o.estimate.as_ref().and_then(|e| e.j_vol_err).unwrap_or(0.0);
            t.est_max = Some(t.est_max.unwrap_or(0.0).max(e));
        }
    }
    fn merge_tally(a: &mut RobotTally, b: &RobotTally) {
        a.nonmonotone += b.nonmonotone;
        for (x, y) in a.work.iter_mut().zip(b.work) {
            *x += y;
        }
        a.est_max = match (a.est_max, b.est_max) {
            (Some(x), Some(y)) => Some(x.max(y)),
            (x, y) => x.or(y),
        };
    }
    fn summary(&self, t: &RobotTally, _cx: &SummaryContext) -> serde_json::Map<String, serde_json::Value> {
        let b = &self.base;
        let work = crate::ode::Stats { steps: t.work[0], rejected: t.work[1], rhs_evals: t.work[2], jac_evals: t.work[3] };
        let mut m = json!({
            "solver": {
                "method": b.method, "rtol": b.rtol, "atol": b.atol, "dt": b.dt, "cycles": b.cycles,
                "steady_tol": b.steady_tol, "min_cycles": b.min_cycles, "start": b.start.as_str(), "warp": b.warp, "max_cycles": b.max_cycles, "max_steps": b.max_steps,
            },
            "nonmonotone_cases": t.nonmonotone,
            "work": work,
            "resolved_scene": b,
        });
        if self.output.error_estimate {
            m["error_estimate"] = json!({
                "method": "second evaluation at rtol/100, atol/100, steady_tol/100 (rk4: dt/4) in f64; j_vol_err = 2 |J - J_tight|",
                "max_j_vol_err": t.est_max,
            });
        }
        m.as_object().cloned().unwrap_or_default()
    }
}
