//! The TOML schema of a robot scene file, as written by users. Unknown keys are errors.

use crate::scene::{RunSpec, SliceSpec, SweepSpec};
use serde::{Deserialize, Serialize};

/// A whole scene file.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// Model: "robot" (the default).
    pub model: Option<String>,
    /// Scene name (default: file stem); names the default output folder `out/<name>/`.
    pub name: Option<String>,
    /// Free text.
    pub description: Option<String>,
    /// Working fluid (eq. 8).
    #[serde(default)]
    pub fluid: FluidSpec,
    /// One accumulator (actuator) per segment, in fill order.
    pub accumulators: Vec<AccumulatorSpec>,
    /// One valve per segment: valve i feeds accumulator i.
    pub valves: Vec<ValveSpec>,
    /// Optional laminar region of the orifice law.
    pub laminar: Option<LaminarSpec>,
    /// Pressure source.
    pub input: InputSpec,
    /// Event volumes.
    #[serde(default)]
    pub events: EventsSpec,
    /// Locomotion per cycle from the extender's kinematics (adds locomotion columns).
    pub locomotion: Option<LocomotionSpec>,
    /// Objective weights (eq. 24).
    #[serde(default)]
    pub objective: ObjectiveSpec,
    /// Solver.
    #[serde(default)]
    pub solver: SolverSpec,
    /// Sweep axes.
    pub sweep: Option<SweepSpec>,
    /// Outputs.
    #[serde(default)]
    pub output: OutputSpec,
    /// How the sweep runs (chunks, failure policy).
    #[serde(default)]
    pub run: RunSpec,
}

/// Fluid properties.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct FluidSpec {
    /// Density in kg/m^3 (seed 000: 997.45, water at 23 degC).
    #[serde(default = "default_rho")]
    pub density: f64,
    /// Discharge coefficient (seed 000: 0.62).
    #[serde(default = "default_cd")]
    pub discharge_coefficient: f64,
}
fn default_rho() -> f64 {
    super::constants::RHO_WATER
}
fn default_cd() -> f64 {
    super::constants::CD
}
impl Default for FluidSpec {
    fn default() -> Self {
        FluidSpec { density: default_rho(), discharge_coefficient: default_cd() }
    }
}

/// An accumulator: P = scale * sum_n c_n (V - 1)^n (eq. 3) in `unit`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct AccumulatorSpec {
    /// Label.
    pub name: Option<String>,
    /// Pressure unit of the coefficients: Pa, kPa, 100kPa, bar, MPa or psi (required).
    pub unit: String,
    /// c_1 .. c_n.
    pub coefficients: Vec<f64>,
    /// Reference volume (V = 1) in m^3; default pi r^2 L.
    pub vref: Option<f64>,
    /// Inner radius in m (default 5 mm, Table I).
    pub radius: Option<f64>,
    /// Length in m (default 300 mm, Table I).
    pub length: Option<f64>,
    /// Stiffness scale multiplying every coefficient (default 1).
    pub scale: Option<f64>,
}

/// A valve: either K directly or an orifice area (eq. 8).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ValveSpec {
    /// Valve coefficient K in m^3 Pa^-1/2 s^-1.
    pub k: Option<f64>,
    /// Orifice area in m^2 (K = Cd A sqrt(2/rho)).
    pub area: Option<f64>,
    /// Discharge coefficient of this valve (default: fluid.discharge_coefficient).
    pub cd: Option<f64>,
}

/// Laminar region of the orifice law.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct LaminarSpec {
    /// Transition pressure; 0 = pure sqrt law.
    pub pressure: f64,
    /// Unit of `pressure` (default Pa).
    pub unit: Option<String>,
    /// "piecewise" (linear below, sqrt above) or "smooth" (dP / (dP^2 + p_t^2)^(1/4)).
    pub shape: Option<String>,
}

/// The extender's kinematics for locomotion per cycle (seed 000 Table II, Fig. 2).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct LocomotionSpec {
    /// Fiber angle alpha in degrees (default 80, Table II's extender).
    pub alpha: Option<f64>,
    /// Fiber angle beta in degrees (default -80).
    pub beta: Option<f64>,
    /// Rest length of the extender in m (default: the extender accumulator's `length`).
    pub length: Option<f64>,
}

/// Pressure source.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct InputSpec {
    /// square, sine or trapezoid.
    pub waveform: super::input::WaveKind,
    /// Unit of `low` and `amplitude` (default Pa).
    pub unit: Option<String>,
    /// Low level (default 0).
    pub low: Option<f64>,
    /// High level minus low level.
    pub amplitude: f64,
    /// Period in s (give this or `frequency`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub period: Option<f64>,
    /// Frequency in Hz, the alternative to `period` (period = 1 / frequency).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frequency: Option<f64>,
    /// Fraction of the period from the start of the rise to the start of the fall (default 0.5).
    pub duty: Option<f64>,
    /// Rise and fall time of the trapezoid in s.
    pub rise: Option<f64>,
}

/// Event volumes (Fig. 2, Fig. 12) and which actuators they refer to (1-based).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct EventsSpec {
    /// Contact volume coefficient V_c (default 1.12, Fig. 12).
    #[serde(default = "default_vc")]
    pub contact: f64,
    /// Anchoring volume coefficient V_a (default 1.30).
    #[serde(default = "default_va")]
    pub anchor: f64,
    /// Front anchor (default 1).
    pub front: Option<usize>,
    /// Extender (default 2, or 1 for a single segment).
    pub extender: Option<usize>,
    /// Rear anchor (default: the last segment).
    pub rear: Option<usize>,
}
fn default_vc() -> f64 {
    1.12
}
fn default_va() -> f64 {
    1.30
}
impl Default for EventsSpec {
    fn default() -> Self {
        EventsSpec { contact: default_vc(), anchor: default_va(), front: None, extender: None, rear: None }
    }
}

/// Objective weights of eq. 24: J = c1 V_fwd^2 + c2 V_rev^2 - c3 (V_fwd - V_rev)^2.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectiveSpec {
    /// c1.
    #[serde(default = "one")]
    pub c1: f64,
    /// c2.
    #[serde(default = "one")]
    pub c2: f64,
    /// c3.
    #[serde(default = "one")]
    pub c3: f64,
}
fn one() -> f64 {
    1.0
}
impl Default for ObjectiveSpec {
    fn default() -> Self {
        ObjectiveSpec { c1: 1.0, c2: 1.0, c3: 1.0 }
    }
}

/// Solver settings.
#[derive(Debug, Clone, Deserialize, Serialize, Default)]
#[serde(deny_unknown_fields)]
pub struct SolverSpec {
    /// rk4, dopri5, rodas3 or rodas4 (default rodas4).
    pub method: Option<crate::ode::MethodKind>,
    /// Relative tolerance of the adaptive methods.
    pub rtol: Option<f64>,
    /// Absolute tolerance on V - 1 (default rtol / 100).
    pub atol: Option<f64>,
    /// Step of rk4 in s.
    pub dt: Option<f64>,
    /// Fixed number of cycles (the last is evaluated); absent: run to the cyclic steady state.
    pub cycles: Option<u32>,
    /// Steady-state tolerance on max_i |V_i(cycle end) - V_i(cycle start)|.
    pub steady_tol: Option<f64>,
    /// Fewest cycles before the steady state is accepted (default 1).
    pub min_cycles: Option<u32>,
    /// The state cycle 1 starts from: "drained" (default) or "rest".
    pub start: Option<super::sim::Start>,
    /// Seconds after each edge of the input integrated in the warped time t = s^2, where the
    /// flows are roots of the elapsed time (default 2e-3; 0 = off; adaptive methods only).
    pub warp: Option<f64>,
    /// Cycle cap (default 200).
    pub max_cycles: Option<u32>,
    /// Step budget per case (default 10,000,000).
    pub max_steps: Option<u64>,
    /// Anderson(1) acceleration of the cycle map toward the steady state (default true).
    pub accelerate: Option<bool>,
}

/// Output options.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// Output folder (default out/<name>/).
    pub dir: Option<String>,
    /// Add work-count columns (steps, rejected, rhs_evals, jac_evals) to results.csv.
    #[serde(default)]
    pub work: bool,
    /// Add a per-case accuracy estimate (j_vol_err, t_err) to results.csv: every case is
    /// evaluated a second time at a tighter setting (see `sim::tighter`).
    #[serde(default)]
    pub error_estimate: bool,
    /// Metrics drawn as heatmaps of a 2-D sweep (default j_vol, v_fwd, v_rev).
    #[serde(default = "default_heatmaps")]
    pub heatmaps: Vec<String>,
    /// 2-D slices of a sweep with more axes, drawn as heatmaps too.
    #[serde(default)]
    pub slices: Vec<SliceSpec>,
    /// "csv" (default), "parquet" or "both".
    pub format: Option<crate::scene::TableFormat>,
    /// Figure formats: any of "png", "svg" (default both; `[]` for none).
    pub figures: Option<Vec<crate::output::figure::FigureFormat>>,
}

fn default_heatmaps() -> Vec<String> {
    ["j_vol", "v_fwd", "v_rev"].map(String::from).to_vec()
}

impl Default for OutputSpec {
    fn default() -> Self {
        OutputSpec { dir: None, work: false, error_estimate: false, heatmaps: default_heatmaps(), slices: vec![], format: None, figures: None }
    }
}
