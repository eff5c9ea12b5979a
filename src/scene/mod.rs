//! Scenes: parse a TOML scene file, validate it, and generate its cases from flat indices.
//!
//! A scene declares the robot, the input, the events, the objective, the solver, the sweep
//! axes and the outputs. Every error names the file and either the line/column (syntax, an
//! unknown key, a wrong type) or the dotted key path (a value out of range).

pub mod free;
pub mod keys;
pub mod schema;

use crate::error::SceneError;
use crate::method::Method;
use crate::model::constants::{self, pressure_unit, ACTUATOR_LENGTH, ACTUATOR_RADIUS};
use crate::model::{FlowLaw, RobotParams, WaveKind, Waveform};
use crate::sim::{EventSpec, SolverSettings, MAX_SEGMENTS};
pub use keys::{parse_key, Key};
use schema::*;
use sha2::{Digest, Sha256};

/// SHA-256 of a scene's text, in hex.
/// SHA-256 of a text, as lowercase hex.
pub fn sha256_hex(text: &str) -> String {
    let mut h = Sha256::new();
    h.update(text.as_bytes());
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

/// Check `output.slices` against the swept keys; on failure (key path, message).
pub(crate) fn check_slices(slices: &[SliceSpec], axes: &[&str]) -> Result<(), (String, String)> {
    for (k, sl) in slices.iter().enumerate() {
        let p = format!("output.slices[{}]", k + 1);
        for (field, key) in [("rows", &sl.rows), ("columns", &sl.columns)] {
            if !axes.contains(&key.as_str()) {
                return Err((format!("{p}.{field}"), format!("`{key}` is not a swept key; expected one of the sweep.axes keys")));
            }
        }
        if sl.rows == sl.columns {
            return Err((format!("{p}.columns"), "rows and columns must be different axes".into()));
        }
        for key in sl.at.keys() {
            if !axes.contains(&key.as_str()) || key == &sl.rows || key == &sl.columns {
                return Err((format!("{p}.at.{key}"), "expected a swept key other than rows and columns".into()));
            }
        }
    }
    Ok(())
}

/// The built-in default scene: the paper's valve sweep (seed 000 Fig. 10).
pub const DEFAULT_SCENE: &str = include_str!("../../sweeps/paper-valves.toml");
/// Name shown for the embedded default scene.
pub const DEFAULT_SCENE_NAME: &str = "sweeps/paper-valves.toml (embedded)";

/// A scene of either model.
#[derive(Debug, Clone)]
pub enum AnyScene {
    /// The serial robot ODE (valve sweeps).
    Robot(Box<Scene>),
    /// FREE wrap-angle geometry.
    Free(Box<free::FreeScene>),
}

impl AnyScene {
    /// Parse scene text of either model, by its top-level `model` key (default "robot").
    pub fn from_str(text: &str, file: &str, stem: &str) -> Result<AnyScene, SceneError> {
        let model = toml::from_str::<toml::Table>(text).ok().and_then(|t| t.get("model").and_then(|m| m.as_str().map(String::from)));
        Ok(match model.as_deref() {
            Some("free") => AnyScene::Free(Box::new(free::FreeScene::from_str(text, file, stem)?)),
            _ => AnyScene::Robot(Box::new(Scene::from_str(text, file, stem)?)),
        })
    }
    /// Read a scene file of either model.
    pub fn from_file(path: &std::path::Path) -> Result<AnyScene, SceneError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| SceneError::Io { file: file.clone(), source })?;
        let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "scene".into());
        AnyScene::from_str(&text, &file, &stem)
    }
}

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
    pub locomotion: Option<crate::model::locomotion::ExtenderSpec>,
    /// Objective weights.
    pub weights: [f64; 3],
    /// Method name.
    pub method: String,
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
    pub fn extender(&self) -> Option<crate::model::locomotion::Extender> {
        self.locomotion.map(|l| crate::model::locomotion::Extender {
            alpha_deg: l.alpha_deg,
            beta_deg: l.beta_deg,
            length: l.length.unwrap_or(self.accumulators[self.roles[1]].length),
        })
    }

    /// Check every value; on failure return (dotted key, what was expected).
    pub fn validate(&self) -> Result<(), (String, String)> {
        let bad = |k: &str, m: String| Err((k.to_string(), m));
        let pos = |k: &str, v: f64| -> Result<(), (String, String)> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err((k.to_string(), format!("expected a positive number, got {v}")))
            }
        };
        let nonneg = |k: &str, v: f64| -> Result<(), (String, String)> {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err((k.to_string(), format!("expected a number >= 0, got {v}")))
            }
        };
        pos("fluid.density", self.density)?;
        if !(self.cd > 0.0 && self.cd <= 1.0) {
            return bad("fluid.discharge_coefficient", format!("expected a number in (0, 1], got {}", self.cd));
        }
        for (i, v) in self.valves.iter().enumerate() {
            let p = format!("valves[{}]", i + 1);
            match (v.k, v.area) {
                (Some(_), Some(_)) => return bad(&p, "give either `k` or `area`, not both".into()),
                (None, None) => return bad(&p, "expected `k` (m^3 Pa^-1/2 s^-1) or `area` (m^2)".into()),
                (Some(k), None) => nonneg(&format!("{p}.k"), k)?,
                (None, Some(a)) => nonneg(&format!("{p}.area"), a)?,
            }
            if let Some(cd) = v.cd {
                if !(cd > 0.0 && cd <= 1.0) {
                    return bad(&format!("{p}.cd"), format!("expected a number in (0, 1], got {cd}"));
                }
            }
        }
        for (i, a) in self.accumulators.iter().enumerate() {
            let p = format!("accumulators[{}]", i + 1);
            if a.coefficients.is_empty() || a.coefficients.len() > crate::model::robot::MAX_ORDER {
                return bad(
                    &format!("{p}.coefficients"),
                    format!("expected 1 to {} coefficients c1..cn, got {}", crate::model::robot::MAX_ORDER, a.coefficients.len()),
                );
            }
            for (n, c) in a.coefficients.iter().enumerate() {
                if !c.is_finite() {
                    return bad(&format!("{p}.coefficients[{}]", n + 1), format!("expected a finite number, got {c}"));
                }
            }
            if let Some(v) = a.vref {
                pos(&format!("{p}.vref"), v)?;
            }
            pos(&format!("{p}.radius"), a.radius)?;
            pos(&format!("{p}.length"), a.length)?;
            pos(&format!("{p}.scale"), a.scale)?;
        }
        nonneg("laminar.pressure", self.laminar)?;
        if !self.low.is_finite() {
            return bad("input.low", format!("expected a finite number, got {}", self.low));
        }
        if !self.amplitude.is_finite() {
            return bad("input.amplitude", format!("expected a finite number, got {}", self.amplitude));
        }
        pos("input.period", self.period)?;
        if !(self.duty > 0.0 && self.duty < 1.0) {
            return bad("input.duty", format!("expected a number in (0, 1), got {}", self.duty));
        }
        if self.waveform == WaveKind::Trapezoid {
            pos("input.rise", self.rise)?;
            let tf = self.duty * self.period;
            if self.rise > tf || tf + self.rise > self.period {
                return bad(
                    "input.rise",
                    format!("expected rise <= duty * period ({tf}) and duty * period + rise <= period ({}), got {}", self.period, self.rise),
                );
            }
        }
        pos("events.contact", self.contact)?;
        pos("events.anchor", self.anchor)?;
        if self.anchor <= self.contact {
            return bad(
                "events.anchor",
                format!("expected the anchoring volume V_a > the contact volume V_c = {}, got {}", self.contact, self.anchor),
            );
        }
        for (j, w) in self.weights.iter().enumerate() {
            if !w.is_finite() {
                return bad(&format!("objective.c{}", j + 1), format!("expected a finite number, got {w}"));
            }
        }
        match self.method.as_str() {
            "rk4" => {
                pos("solver.dt", self.dt)?;
                if self.dt > self.period {
                    return bad("solver.dt", format!("expected a step <= the period {}, got {}", self.period, self.dt));
                }
            }
            "dopri5" | "rodas3" | "rodas4" => {
                if !(self.rtol > 0.0 && self.rtol < 1.0) {
                    return bad("solver.rtol", format!("expected a number in (0, 1), got {}", self.rtol));
                }
                pos("solver.atol", self.atol)?;
            }
            m => return bad("solver.method", format!("expected rk4, dopri5, rodas3 or rodas4, got `{m}`")),
        }
        for (k, v) in [("solver.cycles", self.cycles_raw), ("solver.max_cycles", self.max_cycles_raw)] {
            if !(v.is_finite() && v >= 0.0 && v.fract() == 0.0 && v <= 1e9) {
                return bad(k, format!("expected a whole number of cycles, got {v}"));
            }
        }
        if let Some(c) = self.cycles {
            if c == 0 {
                return bad("solver.cycles", "expected at least 1 cycle".into());
            }
        }
        pos("solver.steady_tol", self.steady_tol)?;
        if self.min_cycles == 0 || self.max_cycles < self.min_cycles {
            return bad("solver.max_cycles", format!("expected 1 <= min_cycles ({}) <= max_cycles ({})", self.min_cycles, self.max_cycles));
        }
        if self.max_steps == 0 {
            return bad("solver.max_steps", "expected a positive step budget".into());
        }
        if let Some(l) = self.locomotion {
            for (k, v) in [("locomotion.alpha", l.alpha_deg), ("locomotion.beta", l.beta_deg)] {
                if !(v.is_finite() && v.abs() < 90.0) {
                    return bad(k, format!("expected a wrap angle in (-90, 90) deg, got {v}"));
                }
            }
            if let Some(len) = l.length {
                pos("locomotion.length", len)?;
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
        let method = match self.method.as_str() {
            "rk4" => Method::Rk4 { dt: self.dt },
            "dopri5" => Method::Dopri5 { rtol: self.rtol, atol: self.atol },
            "rodas4" => Method::Rodas4 { rtol: self.rtol, atol: self.atol },
            _ => Method::Rodas3 { rtol: self.rtol, atol: self.atol },
        };
        let solver = SolverSettings {
            method,
            cycles: self.cycles,
            steady_tol: self.steady_tol,
            min_cycles: self.min_cycles,
            max_cycles: self.max_cycles,
            max_steps: self.max_steps,
            accelerate: self.accelerate,
        };
        Case { robot, events, solver }
    }
}

/// One sweep axis.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Axis {
    /// The key as the user wrote it (used as the results.csv column name).
    pub name: String,
    /// Parsed key.
    #[serde(skip)]
    pub key: Key,
    /// Values, in order.
    pub values: Vec<f64>,
    /// Whether the axis is logarithmic.
    pub log: bool,
}

/// A parsed and validated scene.
#[derive(Debug, Clone)]
pub struct Scene {
    /// Name (output folder).
    pub name: String,
    /// Where it came from (file path or the embedded default).
    pub source: String,
    /// SHA-256 of the scene text.
    pub hash: String,
    /// Base parameters (before axis values).
    pub base: Params,
    /// Axes; the first varies slowest.
    pub axes: Vec<Axis>,
    /// Output options.
    pub output: OutputSpec,
    /// Run options (chunks, failure policy).
    pub run: RunSpec,
    /// Description.
    pub description: String,
    /// The scene text as read (kept so that `softsweep merge` can rebuild the scene of a part).
    pub text: String,
}

/// Largest sweep (cases) a scene may declare: flat indices and row counts stay exact.
pub const MAX_SWEEP_CASES: u64 = 1 << 40;

pub(crate) fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map(|l| l.chars().count()).unwrap_or(0) + 1;
    (line, col)
}

fn unit(file: &str, key: &str, name: &str) -> Result<(String, f64), SceneError> {
    pressure_unit(name).map(|v| (name.to_string(), v)).ok_or_else(|| SceneError::Invalid {
        file: file.into(),
        key: key.into(),
        message: format!(
            "unknown pressure unit `{name}`; expected one of {}",
            constants::PRESSURE_UNITS.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ")
        ),
    })
}

impl Scene {
    /// Read and validate a scene file.
    pub fn from_file(path: &std::path::Path) -> Result<Scene, SceneError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| SceneError::Io { file: file.clone(), source })?;
        let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "scene".into());
        Scene::from_str(&text, &file, &stem)
    }

    /// The embedded default scene (the paper's valve sweep).
    pub fn default_scene() -> Scene {
        Scene::from_str(DEFAULT_SCENE, DEFAULT_SCENE_NAME, "paper-valves").expect("the embedded default scene is valid")
    }

    /// Parse and validate scene text; `file` names it in errors, `stem` is the default name.
    pub fn from_str(text: &str, file: &str, stem: &str) -> Result<Scene, SceneError> {
        let sf: SceneFile = toml::from_str(text).map_err(|e| {
            let (line, column) = e.span().map(|s| line_col(text, s.start)).unwrap_or((1, 1));
            SceneError::Parse { file: file.into(), line, column, message: e.message().trim().to_string() }
        })?;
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
                let d = crate::model::locomotion::ExtenderSpec::default();
                crate::model::locomotion::ExtenderSpec { alpha_deg: l.alpha.unwrap_or(d.alpha_deg), beta_deg: l.beta.unwrap_or(d.beta_deg), length: l.length }
            }),
            weights: [sf.objective.c1, sf.objective.c2, sf.objective.c3],
            method: s.method.clone().unwrap_or_else(|| "rodas4".into()),
            rtol,
            atol: s.atol.unwrap_or(rtol * 1e-2),
            dt: s.dt.unwrap_or(1e-4),
            cycles: s.cycles,
            steady_tol: s.steady_tol.unwrap_or(DEFAULT_STEADY_TOL),
            min_cycles: s.min_cycles.unwrap_or(2),
            max_cycles: s.max_cycles.unwrap_or(200),
            max_steps: s.max_steps.unwrap_or(10_000_000),
            accelerate: s.accelerate.unwrap_or(true),
            cycles_raw: s.cycles.unwrap_or(0) as f64,
            max_cycles_raw: s.max_cycles.unwrap_or(200) as f64,
        };
        if sf.input.waveform != WaveKind::Trapezoid && sf.input.rise.is_some() {
            return Err(inv("input.rise", "only a trapezoid input has a rise time".into()));
        }
        base.validate().map_err(|(k, m)| inv(&k, m))?;

        // Axes.
        let orders: Vec<usize> = base.accumulators.iter().map(|a| a.coefficients.len()).collect();
        let mut axes: Vec<Axis> = vec![];
        let sweep = sf.sweep.clone();
        if let Some(sw) = &sweep {
            // Size first (without expanding any axis), so a huge sweep is refused at once.
            let mut cases: u64 = 1;
            for (ai, a) in sw.axes.iter().enumerate() {
                let p = format!("sweep.axes[{}]", ai + 1);
                let len = axis_len(a).map_err(|(k, m)| inv(&format!("{p}.{k}"), m))?;
                cases = cases.checked_mul(len).ok_or_else(|| inv("sweep.axes", "the number of cases overflows 64 bits".into()))?;
            }
            // Streamed runs hold one chunk in memory (crate::stream), so the case count is
            // bounded by time and disk, not memory: refuse only beyond sweep.max_cases or 2^40.
            let limit = sw.max_cases.unwrap_or(MAX_SWEEP_CASES).min(MAX_SWEEP_CASES);
            if cases > limit {
                return Err(inv(
                    "sweep.axes",
                    format!(
                        "the sweep has {cases} cases, more than the {limit} {}; use fewer values or split it",
                        if sw.max_cases.is_some_and(|m| m < MAX_SWEEP_CASES) { "allowed by sweep.max_cases" } else { "a sweep may index" }
                    ),
                ));
            }
            for (ai, a) in sw.axes.iter().enumerate() {
                let p = format!("sweep.axes[{}]", ai + 1);
                let key = parse_key(&a.key, n, &orders).map_err(|m| inv(&format!("{p}.key"), m))?;
                if let Some(x) = axes.iter().find(|x| x.key.overlaps(&key)) {
                    return Err(inv(&format!("{p}.key"), format!("`{}` sets the same quantity as the axis `{}`", a.key, x.name)));
                }
                let values = axis_values(a).map_err(|(k, m)| inv(&format!("{p}.{k}"), m))?;
                let mut t = base.clone();
                for (vi, v) in values.iter().enumerate() {
                    t.set(key, *v);
                    t.validate().map_err(|(k, m)| inv(&format!("{p} value {} ({v}) -> {k}", vi + 1), m))?;
                }
                axes.push(Axis { name: a.key.clone(), key, values, log: a.log });
            }
        }
        for (k, m) in sf.output.heatmaps.iter().enumerate() {
            crate::output::heatmap::check_metric(base.locomotion.is_some(), m).map_err(|e| inv(&format!("output.heatmaps[{}]", k + 1), e))?;
        }
        let names: Vec<&str> = axes.iter().map(|a| a.name.as_str()).collect();
        if sf.run.chunk == Some(0) {
            return Err(inv("run.chunk", "expected at least 1 case per chunk".into()));
        }
        check_slices(&sf.output.slices, &names).map_err(|(k, m)| inv(&k, m))?;
        let hash = sha256_hex(text);
        Ok(Scene {
            name: sf.name.clone().unwrap_or_else(|| stem.to_string()),
            source: file.to_string(),
            hash,
            base,
            axes,
            output: sf.output.clone(),
            run: sf.run.clone(),
            description: sf.description.clone().unwrap_or_default(),
            text: text.to_string(),
        })
    }

    /// Unit of a key's values, for axis labels and the sidecar.
    pub fn unit_of(&self, key: &Key) -> String {
        let b = &self.base;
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
            Key::Period | Key::Rise | Key::Dt => "s".into(),
            Key::Frequency => "Hz".into(),
            Key::LocoAlpha | Key::LocoBeta => "deg".into(),
            Key::LocoLength => "m".into(),
            Key::Contact | Key::Anchor => "V".into(),
            Key::Cycles | Key::MaxCycles => "cycles".into(),
        }
    }

    /// Number of cases (1 without axes).
    pub fn case_count(&self) -> usize {
        self.axes.iter().map(|a| a.values.len()).product()
    }

    /// Axis indices of flat case `idx` (row-major: the last axis varies fastest).
    pub fn indices(&self, idx: usize) -> Vec<usize> {
        let mut rem = idx;
        let mut out = vec![0; self.axes.len()];
        for (k, a) in self.axes.iter().enumerate().rev() {
            let len = a.values.len();
            out[k] = rem % len;
            rem /= len;
        }
        out
    }

    /// Swept values of flat case `idx`.
    pub fn values(&self, idx: usize) -> Vec<f64> {
        self.indices(idx).iter().zip(&self.axes).map(|(&i, a)| a.values[i]).collect()
    }

    /// Parameters of flat case `idx` (a pure function of the scene and the index).
    pub fn params(&self, idx: usize) -> Params {
        let mut p = self.base.clone();
        for (v, a) in self.values(idx).iter().zip(&self.axes) {
            p.set(a.key, *v);
        }
        p
    }

    /// Choose the integration method (`--method`): rk4, dopri5, rodas3 or rodas4.
    pub fn set_method(&mut self, m: &str) -> Result<(), crate::error::Error> {
        self.base.method = m.to_string();
        self.base.validate().map_err(|(k, msg)| crate::error::Error::Override { arg: format!("--method {m}"), message: format!("{k}: {msg}") })
    }

    /// Apply `key=value` overrides to the base parameters (`--set`).
    pub fn apply_overrides(&mut self, sets: &[String]) -> Result<(), crate::error::Error> {
        let orders: Vec<usize> = self.base.accumulators.iter().map(|a| a.coefficients.len()).collect();
        for s in sets {
            let err = |m: String| crate::error::Error::Override { arg: format!("--set {s}"), message: m };
            let (k, v) = s.split_once('=').ok_or_else(|| err("expected key=value".into()))?;
            let key = parse_key(k.trim(), self.base.n(), &orders).map_err(err)?;
            let v: f64 = v.trim().parse().map_err(|_| err(format!("expected a number after `=`, got `{}`", v.trim())))?;
            self.base.set(key, v);
            // An override of a swept quantity pins it: drop that axis.
            self.axes.retain(|a| !a.key.overlaps(&key));
        }
        // Checked together, so that values set in pairs (two wrap angles) need not be valid
        // one at a time.
        self.base.validate().map_err(|(k, m)| crate::error::Error::Override {
            arg: sets.iter().map(|s| format!("--set {s}")).collect::<Vec<_>>().join(" "),
            message: format!("{k}: {m}"),
        })
    }
}

/// Accuracy presets (`--accuracy`): RODAS4 at three tolerances chosen from the
/// work-precision study of the default scene (`softsweep bench`, docs/PERFORMANCE.md, which
/// records the measured error and speed of each). atol = rtol / 100, steady_tol = rtol / 5.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Accuracy {
    /// Screening: rtol 2e-7. RODAS4 on this model has an accuracy cliff between rtol 3e-7
    /// (max |dJ_vol| 5e-6 on the benchmark sample) and 5e-7 (6e-4); looser settings save
    /// few steps (steps grow only as rtol^-0.2) and cost 100x in error.
    Fast,
    /// The default: rtol 5e-8.
    Balanced,
    /// Reference quality: rtol 1e-10.
    Precise,
}

impl Accuracy {
    /// (rtol, atol, steady_tol) of RODAS4.
    pub fn settings(&self) -> (f64, f64, f64) {
        let rtol = match self {
            Accuracy::Fast => 2e-7,
            Accuracy::Balanced => DEFAULT_RTOL,
            Accuracy::Precise => 1e-10,
        };
        (rtol, rtol * 1e-2, rtol * 0.2)
    }
    /// Name as on the command line.
    pub fn as_str(&self) -> &'static str {
        match self {
            Accuracy::Fast => "fast",
            Accuracy::Balanced => "balanced",
            Accuracy::Precise => "precise",
        }
    }
}

impl Scene {
    /// Apply an accuracy preset: method RODAS4 with the preset's tolerances (cycles, caps and
    /// step budget stay as the scene says).
    pub fn apply_accuracy(&mut self, a: Accuracy) {
        let (rtol, atol, steady) = a.settings();
        self.base.method = "rodas4".into();
        self.base.rtol = rtol;
        self.base.atol = atol;
        self.base.steady_tol = steady;
    }
}

/// Default relative tolerance (see docs/PERFORMANCE.md for the measurement behind it).
pub const DEFAULT_RTOL: f64 = 5e-8;
/// Default steady-state tolerance on V.
pub const DEFAULT_STEADY_TOL: f64 = 1e-8;

/// Round a grid value to 12 significant digits, so that 5e-7 * 60 reads 3e-5 rather than
/// 2.9999999999999997e-5 (the grid is meant in decimal; 12 digits keep every step distinct).
fn snap(v: f64) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    format!("{v:.11e}").parse().unwrap_or(v)
}

/// Number of values of an axis, without expanding it; on failure (field, message).
pub fn axis_len(a: &AxisSpec) -> Result<u64, (String, String)> {
    if let Some(v) = &a.values {
        if v.is_empty() {
            return Err(("values".into(), "the axis is empty; expected at least one value".into()));
        }
        return Ok(v.len() as u64);
    }
    match (a.start, a.stop, a.step, a.count) {
        (Some(s), Some(e), Some(step), None) if step > 0.0 && step.is_finite() && e >= s && s.is_finite() && e.is_finite() => {
            let n = ((e - s) / step * (1.0 + 1e-12) + 1e-9).floor();
            if n >= 1e15 {
                return Err(("step".into(), format!("the axis would have about {n:e} values")));
            }
            Ok(n as u64 + 1)
        }
        (_, _, None, Some(c)) if c >= 1 => Ok(c),
        // Anything else is reported with its precise message by axis_values.
        _ => axis_values(a).map(|v| v.len() as u64),
    }
}

/// Expand an axis into its values; on failure (field, message).
///
/// ```
/// use softsweep::scene::{axis_values, schema::AxisSpec};
/// let a = AxisSpec { key: "valves.area2".into(), values: None, start: Some(5e-7), stop: Some(5.9e-5),
///                    step: Some(5e-7), count: None, log: false };
/// let v = axis_values(&a).unwrap();
/// assert_eq!(v.len(), 118);           // the paper's grid
/// assert_eq!(v[59], 3e-5);            // decimal grid values, not 2.9999999999999997e-5
/// ```
pub fn axis_values(a: &AxisSpec) -> Result<Vec<f64>, (String, String)> {
    const MAX_AXIS: u64 = 100_000_000;
    let err = |k: &str, m: String| Err((k.to_string(), m));
    if let Some(v) = &a.values {
        if a.start.is_some() || a.stop.is_some() || a.step.is_some() || a.count.is_some() {
            return err("values", "give either `values` or `start`/`stop` with `step` or `count`".into());
        }
        if v.is_empty() {
            return err("values", "the axis is empty; expected at least one value".into());
        }
        if let Some(x) = v.iter().find(|x| !x.is_finite()) {
            return err("values", format!("expected finite numbers, got {x}"));
        }
        return Ok(v.clone());
    }
    let (start, stop) = match (a.start, a.stop) {
        (Some(s), Some(e)) => (s, e),
        _ => return err("start", "expected `values`, or `start` and `stop` with `step` or `count`".into()),
    };
    if !start.is_finite() || !stop.is_finite() {
        return err("start", "expected finite `start` and `stop`".into());
    }
    if stop < start {
        return err("stop", format!("expected stop ({stop}) >= start ({start})"));
    }
    match (a.step, a.count) {
        (Some(_), Some(_)) => err("step", "give either `step` or `count`, not both".into()),
        (None, None) => err("step", "expected `step` or `count`".into()),
        (Some(step), None) => {
            if a.log {
                return err("log", "a log range takes `count`, not `step`".into());
            }
            if !(step > 0.0 && step.is_finite()) {
                return err("step", format!("expected a positive step, got {step}"));
            }
            let n = ((stop - start) / step * (1.0 + 1e-12) + 1e-9).floor() as u64 + 1;
            if n > MAX_AXIS {
                return err("step", format!("the axis would have {n} values (more than {MAX_AXIS})"));
            }
            Ok((0..n).map(|i| snap(start + i as f64 * step)).collect())
        }
        (None, Some(count)) => {
            if count == 0 {
                return err("count", "the axis is empty; expected count >= 1".into());
            }
            if count > MAX_AXIS {
                return err("count", format!("expected at most {MAX_AXIS} values, got {count}"));
            }
            if count == 1 {
                if start != stop {
                    return err("count", "count = 1 needs start == stop".into());
                }
                return Ok(vec![start]);
            }
            let m = (count - 1) as f64;
            if a.log {
                if !(start > 0.0) {
                    return err("start", format!("a log range needs start > 0, got {start}"));
                }
                let (l0, l1) = (start.ln(), stop.ln());
                Ok((0..count).map(|i| if i == count - 1 { stop } else { (l0 + (l1 - l0) * i as f64 / m).exp() }).collect())
            } else {
                Ok((0..count).map(|i| if i == count - 1 { stop } else { snap(start + (stop - start) * i as f64 / m) }).collect())
            }
        }
    }
}
