//! Seed 001's spiral soft pneumatic actuator (SoftER ejector): spiral centrelines, the
//! three-strip section and the quasi-static moment balance along the arc
//! (../shared/SEED-MODELS.md, "Seed 001").
//!
//! Registered as `model = "spiral"` with the quasi-static analysis (sweeps/seed001-spirals.toml).
//! Work in progress (issue 16): [`geometry`] (Archimedes, logarithmic and golden centrelines,
//! curvature and arc length in closed form), [`section`] (the section, the Yeoh nominal
//! stress in cancellation-free form, the section moment and its root, generic over f32/f64)
//! and [`statics`] (the shape along the arc, the unwinding, the tip, the pressure for a target
//! unwinding) are the CPU reference of the quasi-static analysis without gravity; `scene.rs`
//! and this file make it a scene model (keys, statuses, columns). Still to come: gravity, the
//! dynamic rod with contact (impact force, time to impact), the kernels.

pub mod geometry;
pub mod section;
pub mod statics;
pub mod scene;

use crate::error::{Error, SceneError};
use crate::model::{cpu_each, CaseOutcome, Cases, Eval, Invalid, Model, ModelOptions, Objective, Precision, Sense, SummaryContext};
use crate::output::table::{Cell, Column, Kind};
use crate::scene::{Envelope, Space};
use geometry::{Centreline, Spiral};
use scene::{SpiralParams, SpiralScene, KEYS, SPIRAL_METRICS};
use section::Section;
use serde_json::json;
use statics::{Actuator, StaticError};

/// A settable scalar of a spiral scene: an index into [`scene::KEYS`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SpiralKey(pub usize);

/// A resolved spiral case: the actuator with stresses in units of C10.
#[derive(Debug, Clone)]
pub struct SpiralCase {
    /// Lengths in the scene unit, C10 = 1.
    pub actuator: Actuator,
    /// P / C10.
    pub p: f64,
    /// Target unwinding (rad) and the search's upper pressure / C10, if any.
    pub target: Option<(f64, f64)>,
    /// C10 in the load unit (to turn pressures back).
    pub c10_load: f64,
    /// Nodes along the arc.
    pub nodes: usize,
}

/// The result of one spiral case.
#[derive(Debug, Clone, PartialEq)]
pub struct SpiralOutcome {
    /// Index in [`SpiralModel::STATUSES`].
    pub status: usize,
    /// Unwinding at the pressure (deg).
    pub unwinding: f64,
    /// Tip position relative to the base (scene length unit).
    pub tip: (f64, f64),
    /// The rest centreline's total turning (deg).
    pub rest_turning: f64,
    /// The pressure for the target unwinding (load unit; NaN: none or not reached).
    pub pressure_to_target: f64,
    /// The largest kappa0 H along the arc (a case needs < 1).
    pub curvature_margin: f64,
}

const STATUS_NOT_REACHED: usize = 3;
const STATUS_INVALID: usize = 4;

impl SpiralOutcome {
    fn failed(status: usize, margin: f64, turning: f64) -> SpiralOutcome {
        let n = f64::NAN;
        SpiralOutcome { status, unwinding: n, tip: (n, n), rest_turning: turning, pressure_to_target: n, curvature_margin: margin }
    }
}

impl CaseOutcome for SpiralOutcome {
    fn status(&self) -> usize {
        self.status
    }
    fn message(&self) -> &str {
        ""
    }
    fn add_note(&mut self, _note: &str) {}
}

/// The spiral model (quasi-static analysis).
#[derive(Debug, Clone)]
pub struct SpiralModel {
    /// The parsed scene.
    pub scene: SpiralScene,
    /// Pressures for a target unwinding already searched, keyed by everything of a case but
    /// its pressure and by the precision (a pressure axis would repeat the same search on
    /// every row); at most [`TARGET_CACHE`] entries, later cases search without caching.
    targets: std::sync::Arc<std::sync::Mutex<std::collections::HashMap<String, Result<f64, StaticError>>>>,
}

/// Most entries of the target-pressure cache.
pub const TARGET_CACHE: usize = 65_536;

impl SpiralModel {
    /// The centreline of a case.
    pub fn centreline(p: &SpiralParams) -> Centreline {
        let c = &p.coefficients;
        let spiral = match p.centreline as u32 {
            0 => Spiral::Archimedes { a: c[0] },
            1 => Spiral::Logarithmic { a: c[1], b: c[2] },
            _ => Spiral::Golden { a: c[3] },
        };
        let theta_start = match spiral.growth() {
            None => p.start_radius / c[0],
            Some((a, b)) => (p.start_radius / a).ln() / b,
        };
        Centreline { spiral, theta_start, length: p.length }
    }
}

impl Model for SpiralModel {
    const NAME: &'static str = "spiral";
    const STATUSES: &'static [&'static str] = &["ok", "too_curved", "no_solution", "not_reached", "invalid"];
    const MAX_CASES: u64 = u32::MAX as u64;
    type Key = SpiralKey;
    type Params = SpiralParams;
    type Case = SpiralCase;
    type Outcome = SpiralOutcome;
    type Tally = ();

    fn parse(text: &str, file: &str, stem: &str) -> Result<(Self, Envelope), SceneError> {
        let (scene, env) = scene::parse(text, file, stem)?;
        Ok((SpiralModel { scene, targets: Default::default() }, env))
    }
    fn base(&self) -> &SpiralParams {
        &self.scene.base
    }
    fn base_mut(&mut self) -> &mut SpiralParams {
        &mut self.scene.base
    }
    fn apply_options(&mut self, opt: &ModelOptions) -> Result<(), Error> {
        if opt.method.is_some() || opt.accuracy.is_some() || opt.error_estimate {
            return Err(Error::Override { arg: "--method/--accuracy/--error-estimate".into(), message: "a spiral scene's static analysis has no such setting (analysis.nodes sets the arc's resolution)".into() });
        }
        Ok(())
    }
    fn identity(&self) -> serde_json::Value {
        let s = &self.scene;
        json!({ "base": s.base, "unit": s.unit.0, "material_unit": s.material_unit.0, "load_unit": s.load_unit.0, "nodes": s.nodes, "section_points": section::POINTS })
    }
    fn describe(&self) -> String {
        format!("spiral actuator scene (quasi-static, {} nodes along the arc)", self.scene.nodes)
    }
    fn parse_key(&self, name: &str) -> Result<SpiralKey, String> {
        let k = scene::canonical_name(name).ok_or_else(|| format!("unknown key `{name}`; expected one of {}", KEYS.join(", ")))?;
        Ok(SpiralKey(KEYS.iter().position(|x| *x == k).expect("a canonical key")))
    }
    fn canonical(&self, key: SpiralKey) -> String {
        KEYS[key.0].into()
    }
    fn unit(&self, key: SpiralKey) -> String {
        let s = &self.scene;
        match KEYS[key.0] {
            "spiral.centreline" | "spiral.section.aspect" => "-".into(),
            "spiral.logarithmic.b" => "1/rad".into(),
            "spiral.archimedes.a" => format!("{}/rad", s.unit.0),
            "spiral.section.chamber_area" => format!("{}^2", s.unit.0),
            "spiral.material.c10" | "spiral.material.c20" => s.material_unit.0.clone(),
            "load.pressure" | "analysis.max_pressure" => s.load_unit.0.clone(),
            "analysis.target_angle" => "deg".into(),
            _ => s.unit.0.clone(),
        }
    }
    fn set(&self, p: &mut SpiralParams, key: SpiralKey, v: f64) {
        match key.0 {
            0 => p.centreline = v,
            i @ 1..=4 => p.coefficients[i - 1] = v,
            5 => p.start_radius = v,
            6 => p.length = v,
            i @ 7..=11 => p.section[i - 7] = v,
            i @ 12..=13 => p.yeoh[i - 12] = v,
            14 => p.pressure = v,
            15 => p.target_angle = v,
            _ => p.max_pressure = v,
        }
    }
    fn validate(&self, p: &SpiralParams) -> Result<(), Invalid> {
        scene::check(p, false).map_err(|(k, m)| Invalid::new(k, m))
    }
    fn validate_base(&self) -> Result<(), Invalid> {
        scene::check(&self.scene.base, true).map_err(|(k, m)| Invalid::new(k, m))
    }
    fn check_set_value(&self, key: SpiralKey, v: f64) -> Result<(), String> {
        let mut p = self.scene.base.clone();
        self.set(&mut p, key, v);
        match scene::check(&p, true) {
            Err((k, m)) if k == KEYS[key.0] => Err(m),
            _ => Ok(()),
        }
    }
    fn resolve(&self, p: &SpiralParams) -> SpiralCase {
        let s = &self.scene;
        let c10 = p.yeoh[0];
        let to_c10 = s.load_unit.1 / (c10 * s.material_unit.1);
        let section = Section { top: p.section[0], side: p.section[1], bottom: p.section[2], chamber_area: p.section[3], aspect: p.section[4] };
        let actuator = Actuator { centreline: SpiralModel::centreline(p), section, c10: 1.0, c20: p.yeoh[1] / c10 };
        let target = (!p.target_angle.is_nan()).then(|| (p.target_angle.to_radians(), p.max_pressure * to_c10));
        SpiralCase { actuator, p: p.pressure * to_c10, target, c10_load: 1.0 / to_c10, nodes: s.nodes }
    }
    fn eval(&self, c: &SpiralCase, precision: Precision) -> SpiralOutcome {
        fn go<T: crate::real::Real>(m: &SpiralModel, c: &SpiralCase) -> SpiralOutcome {
            let a = &c.actuator;
            let cl = &a.centreline;
            let margin = cl.kappa0(0.0).max(cl.kappa0(cl.length)) * a.section.depth();
            let turning = cl.turning().to_degrees();
            let code = |e: StaticError| match e {
                StaticError::TooCurved => 1,
                StaticError::NoSolution => 2,
                StaticError::NotReached => STATUS_NOT_REACHED,
            };
            let shape = match a.shape::<T>(c.p, c.nodes) {
                Ok(s) => s,
                Err(e) => return SpiralOutcome::failed(code(e), margin, turning),
            };
            let mut o = SpiralOutcome { status: 0, unwinding: shape.unwinding.to_degrees(), tip: shape.tip, rest_turning: turning, pressure_to_target: f64::NAN, curvature_margin: margin };
            if let Some((target, pmax)) = c.target {
                // The search does not depend on the pressure: the same for every row of a
                // pressure axis (a pure function, so the cache never changes a result).
                let key = format!("{}{:?}", T::NAME, (a, target, pmax, c.nodes));
                let hit = m.targets.lock().ok().and_then(|t| t.get(&key).copied());
                let found = hit.unwrap_or_else(|| {
                    let r = a.pressure_for::<T>(target, pmax, c.nodes);
                    if let Ok(mut t) = m.targets.lock() {
                        if t.len() < TARGET_CACHE {
                            t.insert(key, r);
                        }
                    }
                    r
                });
                match found {
                    Ok(p) => o.pressure_to_target = p * c.c10_load,
                    Err(e) => o.status = code(e),
                }
            }
            o
        }
        match precision {
            Precision::F64 => go::<f64>(self, c),
            Precision::F32 => go::<f32>(self, c),
        }
    }
    fn invalid(&self, _why: &Invalid) -> SpiralOutcome {
        SpiralOutcome::failed(STATUS_INVALID, f64::NAN, f64::NAN)
    }
    fn failed(&self, o: &SpiralOutcome) -> bool {
        o.status == 2
    }
    fn gpu_support(&self) -> Result<(), String> {
        Err("the spiral model has no kernel yet (issue 16)".into())
    }
    fn evaluate(&self, space: &Space<SpiralKey>, cases: Cases, ev: &Eval) -> Result<Vec<SpiralOutcome>, Error> {
        if ev.gpu.is_some() {
            return Err(Error::Unsupported(format!("--backend gpu: {}", self.gpu_support().err().unwrap_or_default())));
        }
        Ok(cpu_each(cases, ev.progress, |i| self.eval_at(space, i, ev.precision)))
    }
    fn columns(&self, space: &Space<SpiralKey>) -> Vec<Column> {
        let mut h: Vec<Column> = space.swept().iter().map(|(name, _)| Column::new(*name, Kind::Float, true)).collect();
        h.push(Column::new("centreline", Kind::Text, true));
        h.push(Column::new("status", Kind::Text, true));
        h.extend(SPIRAL_METRICS.iter().map(|c| Column::new(*c, Kind::Float, true)));
        h
    }
    fn row(&self, space: &Space<SpiralKey>, idx: usize, o: &SpiralOutcome, out: &mut Vec<Cell>) {
        let p = self.params_at(space, idx);
        out.extend(space.swept_values(idx).into_iter().map(Cell::Float));
        const NAMES: [&str; 3] = ["archimedes", "logarithmic", "golden"];
        out.push(NAMES.iter().enumerate().find(|(k, _)| *k as f64 == p.centreline).map(|(_, n)| Cell::Str(n)).unwrap_or(Cell::Empty));
        out.push(Cell::Str(Self::STATUSES[o.status]));
        let opt = |v: f64| if v.is_nan() { Cell::Empty } else { Cell::Float(v) };
        out.extend([Cell::Float(o.unwinding), Cell::Float(o.tip.0), Cell::Float(o.tip.1), opt(o.rest_turning), opt(o.pressure_to_target), opt(o.curvature_margin)]);
    }
    fn metrics(&self) -> &'static [&'static str] {
        SPIRAL_METRICS
    }
    fn metric(&self, o: &SpiralOutcome, name: &str) -> f64 {
        match name {
            "unwinding" => o.unwinding,
            "tip_x" => o.tip.0,
            "tip_y" => o.tip.1,
            "rest_turning" => o.rest_turning,
            "pressure_to_target" => o.pressure_to_target,
            "curvature_margin" => o.curvature_margin,
            _ => f64::NAN,
        }
    }
    fn status_has_values(&self, status: usize) -> bool {
        status == 0 || status == STATUS_NOT_REACHED
    }
    fn objective(&self) -> Objective {
        Objective { metric: "unwinding".into(), sense: Sense::Maximize }
    }
    fn tally(&self, _t: &mut (), _o: &SpiralOutcome) {}
    fn merge_tally(_a: &mut (), _b: &()) {}
    fn summary(&self, _t: &(), _cx: &SummaryContext) -> serde_json::Map<String, serde_json::Value> {
        let s = &self.scene;
        let v = json!({
            "spiral": { "base": s.base, "nodes": s.nodes },
            "units": { "length": s.unit.0, "material": s.material_unit.0, "pressure": s.load_unit.0, "unwinding": "deg", "rest_turning": "deg" },
            "readings": { "base": "clamped at the start radius; the tip at the end of the arc", "target_angle": "an unwinding (the tip's rotation from rest)", "gravity": "not modelled" },
        });
        v.as_object().cloned().unwrap_or_default()
    }
}
