//! The robot's scene sections (seed 000): fluid, accumulators (eq. 3, Table III), valves
//! (eq. 7-8), the optional laminar region, the input, events and objective (eq. 22-24), the
//! optional locomotion section and the solver; [`Params`] holds every settable scalar of a
//! case in the scene's units, [`Params::validate`] is the one check of a case and
//! [`Params::resolve`] turns it into SI model parameters.

use super::constants::{self, ACTUATOR_LENGTH, ACTUATOR_RADIUS};
use super::equations::{FlowLaw, RobotParams};
use super::input::{WaveKind, Waveform};
use super::keys::Key;
use super::schema::*;
use super::sim::{EventSpec, SolverSettings, MAX_SEGMENTS};
use crate::error::SceneError;
use crate::ode::MethodKind;
use crate::scene::{DefaultView, Envelope, OutputCommon};

/// The built-in default scene: the paper's valve sweep (seed 000 Fig. 10).
pub const DEFAULT_SCENE: &str = include_str!("../../../sweeps/paper-valves.toml");
/// Name shown for the embedded default scene.
pub const DEFAULT_SCENE_NAME: &str = "sweeps/paper-valves.toml (embedded)";

/// One accumulator in the scene's own units.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Accumulator {
    /// Label.
    pub name: String,
    /// Unit name of the coefficients.
    pub unit: String,
    /// Value of the unit in Pa.
    pub unit_pa: f64,
    /// c_1..c_n in `unit`.
    pub coefficients: Vec<f64>,
    /// Explicit reference volume in m^3 (None: pi r^2 L).
    pub vref: Option<f64>,
    /// Radius in m.
    pub radius: f64,
    /// Length in m.
    pub length: f64,
    /// Stiffness scale.
    pub scale: f64,
}

impl Accumulator {
    /// Reference volume in m^3.
    pub fn vref(&self) -> f64 {
        self.vref.unwrap_or(std::f64::consts::PI * self.radius * self.radius * self.length)
    }
}

/// One valve.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Valve {
    /// K in m^3 Pa^-1/2 s^-1 (exclusive with `area`).
    pub k: Option<f64>,
    /// Orifice area in m^2.
    pub area: Option<f64>,
    /// Own discharge coefficient.
    pub cd: Option<f64>,
}

/// Every sweepable scalar of a scene, in the scene's units. A case is this struct with the
/// axis values applied; [`Params::resolve`] turns it into SI model parameters.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Params {
    /// Fluid density, kg/m^3.
    pub density: f64,
    /// Default discharge coefficient.
    pub cd: f64,
    /// Accumulators.
    pub accumulators: Vec<Accumulator>,
    /// Valves.
    pub valves: Vec<Valve>,
    /// Laminar transition pressure in `laminar_unit` (0: off).
    pub laminar: f64,
    /// Unit of `laminar` (name, Pa).
    pub laminar_unit: (String, f64),
    /// "piecewise" or "smooth".
    pub laminar_shape: String,
    /// Waveform kind.
    pub waveform: WaveKind,
    /// Unit of the input levels (name, Pa).
    pub input_unit: (String, f64),
    /// Low level.
    pub low: f64,
    /// Amplitude.
    pub amplitude: f64,
    /// Period, s.
    pub period: f64,
    /// Duty.
    pub duty: f64,
    /// Rise time, s.
    pub rise: f64,
    /// V_c.
    pub contact: f64,
    /// V_a.
    pub anchor: f64,
    /// Front, extender, rear (0-based).
    pub roles: [usize; 3],
    /// The extender, when the scene asks for locomotion.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub locomotion: Option<super::locomotion::ExtenderSpec>,
    /// Objective weights.
    pub weights: [f64; 3],
    /// Integration method.
    pub method: MethodKind,
    /// rtol.
    pub rtol: f64,
    /// atol.
    pub atol: f64,
    /// rk4 step.
    pub dt: f64,
    /// Fixed cycles.
    pub cycles: Option<u32>,
    /// Steady-state tolerance.
    pub steady_tol: f64,
    /// Min cycles.
    pub min_cycles: u32,
    /// Cycle cap.
    pub max_cycles: u32,
    /// Step budget.
    pub max_steps: u64,
    /// Anderson acceleration of the cyclic steady state.
    pub accelerate: bool,
    /// The first cycle's start.
    pub start: super::sim::Start,
    /// Seconds after each input edge integrated in warped time (0 = off).
    pub warp: f64,
    /// `solver.cycles` as last set (checked to be a whole number).
    pub cycles_raw: f64,
    /// `solver.max_cycles` as last set.
    pub max_cycles_raw: f64,
}

fn whole(v: f64) -> u32 {
    if v.is_finite() && v >= 0.0 && v <= u32::MAX as f64 {
        v as u32
    } else {
        0
    }
}

/// A fully resolved case: model parameters, events and solver.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    /// Model.
    pub robot: RobotParams,
    /// Events and objective.
    pub events: EventSpec,
    /// Solver.
    pub solver: SolverSettings,
}

impl Params {
    /// Number of segments.
    pub fn n(&self) -> usize {
        self.valves.len()
    }

    /// Effective K of valve i (eq. 8 when given by area).
    pub fn k(&self, i: usize) -> f64 {
        let v = &self.valves[i];
        match (v.k, v.area) {
            (Some(k), _) => k,
            (None, Some(a)) => constants::k_from_area(a, v.cd.unwrap_or(self.cd), self.density),
            (None, None) => f64::NAN,
        }
    }

    /// Set one scalar.
    pub fn set(&mut self, key: Key, v: f64) {
        match key {
            Key::Density => self.density = v,
            Key::Cd => self.cd = v,
            Key::ValveK(i) => {
                self.valves[i].k = Some(v);
                self.valves[i].area = None;
            }
            Key::ValveArea(i) => {
                self.valves[i].area = Some(v);
                self.valves[i].k = None;
            }
            Key::ValveCd(i) => self.valves[i].cd = Some(v),
            Key::Vref(i) => self.accumulators[i].vref = Some(v),
            Key::Radius(i) => {
                self.accumulators[i].radius = v;
                self.accumulators[i].vref = None;
            }
            Key::Length(i) => {
                self.accumulators[i].length = v;
                self.accumulators[i].vref = None;
            }
            Key::Scale(i) => self.accumulators[i].scale = v,
            Key::Coeff(i, n) => self.accumulators[i].coefficients[n] = v,
            Key::Laminar => self.laminar = v,
            Key::Low => self.low = v,
            Key::Amplitude => self.amplitude = v,
            Key::Period => self.period = v,
            // f <= 0 gives a period that validation refuses (input.period must be > 0).
            Key::Frequency => self.period = if v > 0.0 { 1.0 / v } else { f64::NAN },
            Key::Duty => self.duty = v,
            Key::Rise => self.rise = v,
            Key::Contact => self.contact = v,
            Key::Anchor => self.anchor = v,
            Key::Weight(j) => self.weights[j] = v,
            Key::Rtol => self.rtol = v,
            Key::Atol => self.atol = v,
            Key::Dt => self.dt = v,
            Key::SteadyTol => self.steady_tol = v,
            Key::Warp => self.warp = v,
            Key::Cycles => {
                self.cycles = if v == 0.0 { None } else { Some(whole(v)) };
                self.cycles_raw = v;
            }
            Key::MaxCycles => {
                self.max_cycles = whole(v);
                self.max_cycles_raw = v;
            }
            // Setting any of these asks for locomotion (Table II's extender by default).
            Key::LocoAlpha => self.locomotion.get_or_insert_with(Default::default).alpha_deg = v,
            Key::LocoBeta => self.locomotion.get_or_insert_with(Default::default).beta_deg = v,
            Key::LocoLength => self.locomotion.get_or_insert_with(Default::default).length = Some(v),
        }
    }

    /// The extender's kinematics, when the scene asks for locomotion.
    pub fn extender(&self) -> Option<super::locomotion::Extender> {
        self.locomotion.map(|l| super::locomotion::Extender {
            alpha_deg: l.alpha_deg,
            beta_deg: l.beta_deg,
            length: l.length.unwrap_or(self.accumulators[self.roles[1]].length),
        })
    }

    /// Check every value; on failure return (dotted key, what was expected).
    pub fn validate(&self) -> Result<(), (String, String)> {
        // Key paths are formatted only for a value that fails (this runs for every case and
        // every axis value: no allocation on the way through).
        let bad = |k: &str, m: String| Err((k.to_string(), m));
        fn pos(v: f64, k: impl FnOnce() -> String) -> Result<(), (String, String)> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err((k(), format!("expected a positive number, got {v:?}")))
            }
        }
        fn nonneg(v: f64, k: impl FnOnce() -> String) -> Result<(), (String, String)> {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err((k(), format!("expected a number >= 0, got {v:?}")))
            }
        }
        pos(self.density, || "fluid.density".into())?;
        if !(self.cd > 0.0 && self.cd <= 1.0) {
            return bad("fluid.discharge_coefficient", format!("expected a number in (0, 1], got {:?}", self.cd));
        }
        for (i, v) in self.valves.iter().enumerate() {
            let p = || format!("valves[{}]", i + 1);
            match (v.k, v.area) {
                (Some(_), Some(_)) => return bad(&p(), "give either `k` or `area`, not both".into()),
                (None, None) => return bad(&p(), "expected `k` (m^3 Pa^-1/2 s^-1) or `area` (m^2)".into()),
                (Some(k), None) => nonneg(k, || format!("{}.k", p()))?,
                (None, Some(a)) => nonneg(a, || format!("{}.area", p()))?,
            }
            if let Some(cd) = v.cd {
                if !(cd > 0.0 && cd <= 1.0) {
                    return bad(&format!("{}.cd", p()), format!("expected a number in (0, 1], got {cd:?}"));
                }
            }
        }
        for (i, a) in self.accumulators.iter().enumerate() {
            let p = || format!("accumulators[{}]", i + 1);
            if a.coefficients.is_empty() || a.coefficients.len() > super::equations::MAX_ORDER {
                return bad(
                    &format!("{}.coefficients", p()),
                    format!("expected 1 to {} coefficients c1..cn, got {}", super::equations::MAX_ORDER, a.coefficients.len()),
                );
            }
            for (n, c) in a.coefficients.iter().enumerate() {
                if !c.is_finite() {
                    return bad(&format!("{}.coefficients[{}]", p(), n + 1), format!("expected a finite number, got {c:?}"));
                }
            }
            if let Some(v) = a.vref {
                pos(v, || format!("{}.vref", p()))?;
            }
            pos(a.radius, || format!("{}.radius", p()))?;
            pos(a.length, || format!("{}.length", p()))?;
            pos(a.scale, || format!("{}.scale", p()))?;
        }
        nonneg(self.laminar, || "laminar.pressure".into())?;
        if !self.low.is_finite() {
            return bad("input.low", format!("expected a finite number, got {:?}", self.low));
        }
        if !(self.amplitude.is_finite() && self.amplitude >= 0.0) {
            return bad("input.amplitude", format!("expected a finite number >= 0 (the high level is low + amplitude), got {}", crate::output::fmt_f64(self.amplitude)));
        }
        pos(self.period, || "input.period".into())?;
        if !(self.duty > 0.0 && self.duty < 1.0) {
            return bad("input.duty", format!("expected a number in (0, 1), got {:?}", self.duty));
        }
        if self.waveform == WaveKind::Trapezoid {
            pos(self.rise, || "input.rise".into())?;
            let tf = self.duty * self.period;
            if self.rise > tf || tf + self.rise > self.period {
                return bad(
                    "input.rise",
                    format!("expected rise <= duty * period ({tf:?}) and duty * period + rise <= period ({:?}), got {:?}", self.period, self.rise),
                );
            }
        }
        pos(self.contact, || "events.contact".into())?;
        pos(self.anchor, || "events.anchor".into())?;
        if self.anchor <= self.contact {
            return bad(
                "events.anchor",
                format!("expected the anchoring volume V_a > the contact volume V_c = {:?}, got {:?}", self.contact, self.anchor),
            );
        }
        for (j, w) in self.weights.iter().enumerate() {
            if !w.is_finite() {
                return bad(&format!("objective.c{}", j + 1), format!("expected a finite number, got {w:?}"));
            }
        }
        match self.method {
            MethodKind::Rk4 => {
                pos(self.dt, || "solver.dt".into())?;
                if self.dt > self.period {
                    return bad("solver.dt", format!("expected a step <= the period {:?}, got {:?}", self.period, self.dt));
                }
            }
            _ => {
                if !(self.rtol > 0.0 && self.rtol < 1.0) {
                    return bad("solver.rtol", format!("expected a number in (0, 1), got {:?}", self.rtol));
                }
                pos(self.atol, || "solver.atol".into())?;
            }
        }
        for (k, v) in [("solver.cycles", self.cycles_raw), ("solver.max_cycles", self.max_cycles_raw)] {
            if !(v.is_finite() && v >= 0.0 && v.fract() == 0.0 && v <= 1e9) {
                return bad(k, format!("expected a whole number of cycles, got {v:?}"));
            }
        }
        if let Some(c) = self.cycles {
            if c == 0 {
                return bad("solver.cycles", "expected at least 1 cycle".into());
            }
        }
        pos(self.steady_tol, || "solver.steady_tol".into())?;
        if !(self.warp.is_finite() && self.warp >= 0.0 && self.warp < 0.25 * self.period) {
            return bad("solver.warp", format!("expected seconds in [0, period / 4 = {:?}), got {:?}", 0.25 * self.period, self.warp));
        }
        if self.min_cycles == 0 || self.max_cycles < self.min_cycles {
            return bad("solver.max_cycles", format!("expected 1 <= min_cycles ({}) <= max_cycles ({})", self.min_cycles, self.max_cycles));
        }
        if self.max_steps == 0 {
            return bad("solver.max_steps", "expected a positive step budget".into());
        }
        if let Some(l) = self.locomotion {
            for (k, v) in [("locomotion.alpha", l.alpha_deg), ("locomotion.beta", l.beta_deg)] {
                if !(v.is_finite() && v.abs() < 90.0) {
                    return bad(k, format!("expected a wrap angle in (-90, 90) deg, got {v:?}"));
                }
            }
            if let Some(len) = l.length {
                pos(len, || "locomotion.length".into())?;
            }
            if let Some(e) = self.extender() {
                e.check().map_err(|m| ("locomotion".to_string(), m))?;
            }
        }
        Ok(())
    }

    /// SI model parameters of this case (call after [`Params::validate`]).
    pub fn resolve(&self) -> Case {
        let n = self.n();
        let robot = RobotParams {
            k: (0..n).map(|i| self.k(i)).collect(),
            vref: self.accumulators.iter().map(|a| a.vref()).collect(),
            coeffs: self
                .accumulators
                .iter()
                .map(|a| a.coefficients.iter().map(|c| c * a.unit_pa * a.scale).collect())
                .collect(),
            flow: {
                let pt = self.laminar * self.laminar_unit.1;
                if pt <= 0.0 {
                    FlowLaw::Sqrt
                } else if self.laminar_shape == "smooth" {
                    FlowLaw::Smooth { p_t: pt }
                } else {
                    FlowLaw::Piecewise { p_t: pt }
                }
            },
            input: Waveform {
                kind: self.waveform,
                low: self.low * self.input_unit.1,
                high: (self.low + self.amplitude) * self.input_unit.1,
                period: self.period,
                duty: self.duty,
                rise: self.rise,
            },
        };
        let events = EventSpec {
            contact: self.contact,
            anchor: self.anchor,
            front: self.roles[0],
            extender: self.roles[1],
            rear: self.roles[2],
            weights: self.weights,
            locomotion: self.extender(),
        };
        let method = self.method.with(self.dt, self.rtol, self.atol);
        let solver = SolverSettings {
            method,
            cycles: self.cycles,
            steady_tol: self.steady_tol,
            min_cycles: self.min_cycles,
            max_cycles: self.max_cycles,
            max_steps: self.max_steps,
            accelerate: self.accelerate,
            start: self.start,
            warp: self.warp,
        };
        Case { robot, events, solver }
    }
}

fn unit(file: &str, key: &str, name: &str) -> Result<(String, f64), SceneError> {
    crate::scene::units::lookup(constants::PRESSURE_UNITS, name, "pressure")
        .map(|v| (name.to_string(), v))
        .map_err(|message| SceneError::Invalid { file: file.into(), key: key.into(), message })
}

/// Parse and validate a robot scene's text; `file` names it in errors, `stem` is the default
/// name. Returns the base values, the robot's output options and the envelope (whose axes
/// the sweep engine expands).
pub fn parse(text: &str, file: &str, stem: &str) -> Result<(Params, OutputSpec, Envelope), SceneError> {
    {
        let sf: SceneFile = crate::scene::parse_toml(text, file)?;
        let inv = |key: &str, message: String| SceneError::Invalid { file: file.into(), key: key.into(), message };
        if let Some(m) = sf.model.as_deref().filter(|m| *m != "robot") {
            return Err(inv("model", format!("expected \"robot\" or \"free\", got \"{m}\"")));
        }
        let n = sf.valves.len();
        if n == 0 || n > MAX_SEGMENTS {
            return Err(inv("valves", format!("expected 1 to {MAX_SEGMENTS} segments ([[valves]] tables), got {n}")));
        }
        if sf.accumulators.len() != n {
            return Err(inv(
                "accumulators",
                format!("expected one [[accumulators]] table per valve ({n}), got {}", sf.accumulators.len()),
            ));
        }
        let mut accumulators = vec![];
        for (i, a) in sf.accumulators.iter().enumerate() {
            let (uname, upa) = unit(file, &format!("accumulators[{}].unit", i + 1), &a.unit)?;
            accumulators.push(Accumulator {
                name: a.name.clone().unwrap_or_else(|| format!("Act {}", i + 1)),
                unit: uname,
                unit_pa: upa,
                coefficients: a.coefficients.clone(),
                vref: a.vref,
                radius: a.radius.unwrap_or(ACTUATOR_RADIUS),
                length: a.length.unwrap_or(ACTUATOR_LENGTH),
                scale: a.scale.unwrap_or(1.0),
            });
            if a.vref.is_some() && (a.radius.is_some() || a.length.is_some()) {
                return Err(inv(&format!("accumulators[{}]", i + 1), "give either `vref` or `radius`/`length`, not both".into()));
            }
        }
        let valves = sf.valves.iter().map(|v| Valve { k: v.k, area: v.area, cd: v.cd }).collect();
        let (laminar, laminar_unit, laminar_shape) = match &sf.laminar {
            None => (0.0, ("Pa".to_string(), 1.0), "piecewise".to_string()),
            Some(l) => {
                let u = unit(file, "laminar.unit", l.unit.as_deref().unwrap_or("Pa"))?;
                let shape = l.shape.clone().unwrap_or_else(|| "piecewise".into());
                if shape != "piecewise" && shape != "smooth" {
                    return Err(inv("laminar.shape", format!("expected \"piecewise\" or \"smooth\", got \"{shape}\"")));
                }
                (l.pressure, u, shape)
            }
        };
        let input_unit = unit(file, "input.unit", sf.input.unit.as_deref().unwrap_or("Pa"))?;
        let role = |k: &str, v: Option<usize>, d: usize| -> Result<usize, SceneError> {
            let v = v.unwrap_or(d);
            if v >= 1 && v <= n {
                Ok(v - 1)
            } else {
                Err(inv(k, format!("expected a segment number in 1..={n}, got {v}")))
            }
        };
        let roles = [
            role("events.front", sf.events.front, 1)?,
            role("events.extender", sf.events.extender, 2.min(n))?,
            role("events.rear", sf.events.rear, n)?,
        ];
        let period = match (sf.input.period, sf.input.frequency) {
            (Some(p), None) => p,
            (None, Some(f)) if f > 0.0 => 1.0 / f,
            (None, Some(f)) => return Err(inv("input.frequency", format!("expected a positive frequency in Hz, got {f}"))),
            (Some(_), Some(_)) => return Err(inv("input", "give either `period` (s) or `frequency` (Hz), not both".into())),
            (None, None) => return Err(inv("input", "missing `period` (s) or `frequency` (Hz)".into())),
        };
        let s = &sf.solver;
        let rtol = s.rtol.unwrap_or(DEFAULT_RTOL);
        let base = Params {
            density: sf.fluid.density,
            cd: sf.fluid.discharge_coefficient,
            accumulators,
            valves,
            laminar,
            laminar_unit,
            laminar_shape,
            waveform: sf.input.waveform,
            input_unit,
            low: sf.input.low.unwrap_or(0.0),
            amplitude: sf.input.amplitude,
            period,
            duty: sf.input.duty.unwrap_or(0.5),
            rise: sf.input.rise.unwrap_or(0.0),
            contact: sf.events.contact,
            anchor: sf.events.anchor,
            roles,
            locomotion: sf.locomotion.as_ref().map(|l| {
                let d = super::locomotion::ExtenderSpec::default();
                super::locomotion::ExtenderSpec { alpha_deg: l.alpha.unwrap_or(d.alpha_deg), beta_deg: l.beta.unwrap_or(d.beta_deg), length: l.length }
            }),
            weights: [sf.objective.c1, sf.objective.c2, sf.objective.c3],
            method: s.method.unwrap_or(MethodKind::Rodas4),
            rtol,
            atol: s.atol.unwrap_or(rtol * 1e-2),
            dt: s.dt.unwrap_or(1e-4),
            cycles: s.cycles,
            steady_tol: s.steady_tol.unwrap_or(DEFAULT_STEADY_TOL),
            min_cycles: s.min_cycles.unwrap_or(1),
            max_cycles: s.max_cycles.unwrap_or(200),
            max_steps: s.max_steps.unwrap_or(10_000_000),
            accelerate: s.accelerate.unwrap_or(true),
            start: s.start.unwrap_or(super::sim::Start::Drained),
            warp: s.warp.unwrap_or(DEFAULT_WARP),
            cycles_raw: s.cycles.unwrap_or(0) as f64,
            max_cycles_raw: s.max_cycles.unwrap_or(200) as f64,
        };
        if sf.input.waveform != WaveKind::Trapezoid && sf.input.rise.is_some() {
            return Err(inv("input.rise", "only a trapezoid input has a rise time".into()));
        }
        base.validate().map_err(|(k, m)| inv(&k, m))?;

        if sf.run.chunk == Some(0) {
            return Err(inv("run.chunk", "expected at least 1 case per chunk".into()));
        }
        let common = OutputCommon {
            dir: sf.output.dir.clone(),
            results: true,
            best: 0,
            heatmaps: sf.output.heatmaps.clone(),
            slices: sf.output.slices.clone(),
            default_view: DefaultView::WholeIf2D,
            slice_tables: false,
            format: sf.output.format.unwrap_or_default(),
            figures: crate::scene::figures(&sf.output.figures),
        };
        let env = Envelope::new(text, file, stem, sf.name.clone(), sf.description.clone(), sf.sweep.clone(), common, sf.run.clone())?;
        Ok((base, sf.output.clone(), env))
    }
}

impl Params {
    /// Unit of a key's values, for axis labels and the sidecar.
    pub fn unit_of(&self, key: &Key) -> String {
        let b = self;
        match *key {
            Key::Density => "kg/m^3".into(),
            Key::Cd | Key::ValveCd(_) | Key::Scale(_) | Key::Duty | Key::Weight(_) | Key::Rtol | Key::Atol | Key::SteadyTol => "-".into(),
            Key::ValveK(_) => "m^3 Pa^-1/2 s^-1".into(),
            Key::ValveArea(_) => "m^2".into(),
            Key::Vref(_) => "m^3".into(),
            Key::Radius(_) | Key::Length(_) => "m".into(),
            Key::Coeff(i, _) => b.accumulators[i].unit.clone(),
            Key::Laminar => b.laminar_unit.0.clone(),
            Key::Low | Key::Amplitude => b.input_unit.0.clone(),
            Key::Period | Key::Rise | Key::Dt | Key::Warp => "s".into(),
            Key::Frequency => "Hz".into(),
            Key::LocoAlpha | Key::LocoBeta => "deg".into(),
            Key::LocoLength => "m".into(),
            Key::Contact | Key::Anchor => "V".into(),
            Key::Cycles | Key::MaxCycles => "cycles".into(),
        }
    }

}

/// The robot's accuracy presets (`--accuracy`): RODAS4 at three tolerances chosen from the
/// work-precision study of the default scene (`softsweep bench`, docs/PERFORMANCE.md, which
/// records the measured error and speed of each): (rtol, atol, steady_tol), atol = rtol / 100
/// and steady_tol = rtol / 5; each with the default warp after the input edges. `fast` is
/// rtol 2e-6 (max |dJ_vol| 1.1e-6 on the default grid; looser settings save no steps: at 5e-6
/// the rejections grow), `balanced` the default scene's rtol 5e-7 (2.9e-7), `precise` 1e-10.
/// (Before the warp, RODAS4 had an accuracy cliff between rtol 3e-7 and 5e-7: 5e-6 against
/// 6e-4 on the benchmark sample, from the steps after the edges.)
pub fn accuracy_settings(a: crate::model::Accuracy) -> (f64, f64, f64) {
    use crate::model::Accuracy;
    let rtol = match a {
        Accuracy::Fast => 2e-6,
        Accuracy::Balanced => DEFAULT_RTOL,
        Accuracy::Precise => 1e-10,
    };
    (rtol, rtol * 1e-2, rtol * 0.2)
}

/// Default relative tolerance (see docs/PERFORMANCE.md for the measurement behind it).
pub const DEFAULT_RTOL: f64 = 5e-7;
/// Default warped interval after each input edge in s (crate::ode::warp; docs/PERFORMANCE.md
/// measures it).
pub const DEFAULT_WARP: f64 = 2e-3;
/// Default steady-state tolerance on V.
pub const DEFAULT_STEADY_TOL: f64 = 1e-8;

