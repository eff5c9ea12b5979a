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
pub mod gpu;
pub mod section;
pub mod rod;
pub mod statics;
pub mod scene;
pub mod trajectory;

use crate::error::{Error, SceneError};
use crate::model::{cpu_each, CaseOutcome, Cases, Eval, Invalid, Model, ModelOptions, Objective, Precision, Sense, SummaryContext};
use crate::output::table::{Cell, Column, Kind as ColKind};
use crate::scene::{Envelope, Space};
use geometry::{Centreline, Spiral};
use rod::{Drive, Impact, ImpactStatus, Plate, Rise, Rod};
use scene::{Kind, RiseKind, SpiralParams, SpiralScene, IMPACT_METRICS, KEYS, SPIRAL_METRICS};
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
    /// The dynamic case (impact analysis).
    pub impact: Option<ImpactCase>,
    /// Static analysis: the weight per length in the base frame (units of C10 times length).
    pub weight: (f64, f64),
    /// C10 in Pa.
    pub c10_pa: f64,
}

/// A resolved impact case: the rod (None: a joint's kappa0 H reaches 1) and its drive in
/// units of the scene length, C10 and density 1, and the units to turn results back.
#[derive(Debug, Clone)]
pub struct ImpactCase {
    /// The discrete rod.
    pub rod: Option<Rod>,
    /// Load, plate and run.
    pub drive: Drive,
    /// The time unit, s: length unit * sqrt(rho / C10).
    pub time_unit: f64,
    /// The force unit, N: C10 * length unit^2.
    pub force_unit: f64,
    /// The speed unit, m/s.
    pub speed_unit: f64,
}

impl SpiralCase {
    /// Pa per unit of the case's pressures (C10 in Pa).
    pub fn c10_load_pa(&self) -> f64 {
        self.c10_pa
    }
}

impl ImpactCase {
    /// The outcome of a run.
    pub fn outcome(&self, r: &Impact, margin: f64, turning: f64) -> SpiralOutcome {
        let status = match r.status {
            ImpactStatus::Ok => 0,
            ImpactStatus::Invalid => STATUS_INVALID,
            ImpactStatus::NoContact => STATUS_NO_CONTACT,
            ImpactStatus::StepTooSmall => STATUS_NO_CONTACT + 1,
            ImpactStatus::NonFinite => STATUS_NO_CONTACT + 2,
        };
        let mut o = SpiralOutcome::failed(status, margin, turning);
        o.steps = r.steps as f64;
        if status == 0 {
            o.time_to_impact = r.time * self.time_unit;
            o.frequency = 1.0 / o.time_to_impact;
            o.peak_force = r.peak_force * self.force_unit;
            o.tip_speed = r.tip_speed * self.speed_unit;
            o.contact_arc = r.contact_arc;
        }
        o
    }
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
    /// Impact: time from pressurisation to the first contact, s.
    pub time_to_impact: f64,
    /// Impact: actuation frequency 1 / time_to_impact, Hz.
    pub frequency: f64,
    /// Impact: peak contact force, N.
    pub peak_force: f64,
    /// Impact: tip speed at the first contact, m/s.
    pub tip_speed: f64,
    /// Impact: s / S of the node that touched first.
    pub contact_arc: f64,
    /// Impact: steps taken.
    pub steps: f64,
}

const STATUS_INVALID: usize = 1;
const STATUS_NOT_REACHED: usize = 3;
const STATUS_NO_CONTACT: usize = 4;

impl SpiralOutcome {
    fn failed(status: usize, margin: f64, turning: f64) -> SpiralOutcome {
        let n = f64::NAN;
        SpiralOutcome { status, unwinding: n, tip: (n, n), rest_turning: turning, pressure_to_target: n, curvature_margin: margin, time_to_impact: n, frequency: n, peak_force: n, tip_speed: n, contact_arc: n, steps: n }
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

/// The rod segments of an `--accuracy` preset (impact): fast 16, balanced 32, precise 64.
pub fn impact_segments(a: crate::model::Accuracy) -> usize {
    match a {
        crate::model::Accuracy::Fast => 16,
        crate::model::Accuracy::Balanced => 32,
        crate::model::Accuracy::Precise => 64,
    }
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

/// The status of a static error.
fn static_code(e: StaticError) -> usize {
    match e {
        StaticError::TooCurved => STATUS_INVALID,
        StaticError::NoSolution => 2,
        StaticError::NotReached => STATUS_NOT_REACHED,
    }
}

/// The largest kappa0 H at the ends of the arc and the rest turning (deg) of a case.
fn margin_turning(c: &SpiralCase) -> (f64, f64) {
    let cl = &c.actuator.centreline;
    (cl.kappa0(0.0).max(cl.kappa0(cl.length)) * c.actuator.section.depth(), cl.turning().to_degrees())
}

impl SpiralModel {
    /// The dynamic case of a resolved actuator (lengths in the scene unit, stresses in C10,
    /// density 1): time unit l sqrt(rho / C10), gravity g l rho / C10, damping c tau, the
    /// valve k tau sqrt(load unit / C10), the plate's Winkler stiffness / C10 (default 8 W / H).
    pub fn impact_case(&self, p: &SpiralParams, a: &Actuator, supply: f64) -> ImpactCase {
        let s = &self.scene;
        let d = &p.dynamic;
        let (l, c10) = (s.unit.1, p.yeoh[0] * s.material_unit.1);
        let rho = d[0];
        let tau = l * (rho / c10).sqrt();
        let cl = a.centreline;
        let set = &s.impact;
        let rod = Rod::new(|x| cl.turning_to(x), cl.length, set.segments, &a.section, set.section_points, 1.0, a.c20, 1.0);
        let rise = match set.rise {
            RiseKind::Step => Rise::Step,
            RiseKind::Ramp => Rise::Ramp { time: d[2] / tau },
            RiseKind::Exponential => Rise::Exponential { tau: d[2] / tau },
            RiseKind::Orifice => Rise::Orifice { k: d[3] * tau * (s.load_unit.1 / c10).sqrt() },
        };
        let g = d[11] * l * rho / c10;
        let ga = d[12].to_radians();
        let sec = &a.section;
        let width = sec.chamber().0 + 2.0 * sec.side;
        let stiffness = if d[10].is_nan() { 8.0 * width / sec.depth() } else { d[10] * s.material_unit.1 / c10 };
        let na = d[7].to_radians();
        let plate = Plate { point: (d[5], d[6]), normal: (na.cos(), na.sin()), stiffness, half_width: 0.5 * d[8], thickness: if d[9].is_nan() { d[8] } else { d[9] } };
        let drive = Drive { supply, rise, damping: d[1] * tau, gravity: (g * ga.cos(), g * ga.sin()), plate: Some(plate), t_max: d[4] / tau, courant: set.courant, max_steps: set.max_steps };
        ImpactCase { rod, drive, time_unit: tau, force_unit: c10 * l * l, speed_unit: l / tau }
    }
}

impl Model for SpiralModel {
    const NAME: &'static str = "spiral";
    const STATUSES: &'static [&'static str] = &["ok", "invalid", "no_solution", "not_reached", "no_contact", "step_too_small", "non_finite"];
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
        if opt.method.is_some() || opt.error_estimate {
            return Err(Error::Override { arg: "--method/--error-estimate".into(), message: "a spiral scene has no such setting (the impact analysis is RATTLE with a stability-bound step; analysis.courant sets the step)".into() });
        }
        if let Some(a) = &opt.accuracy {
            if self.scene.kind != Kind::Impact {
                return Err(Error::Override { arg: "--accuracy".into(), message: "the static analysis has no accuracy preset (analysis.nodes sets the arc's resolution)".into() });
            }
            self.scene.impact.segments = impact_segments(*a);
        }
        Ok(())
    }
    fn identity(&self) -> serde_json::Value {
        let s = &self.scene;
        json!({ "base": s.base, "unit": s.unit.0, "material_unit": s.material_unit.0, "load_unit": s.load_unit.0, "nodes": s.nodes, "section_points": section::POINTS, "kind": s.kind, "impact": s.impact, "gravity": s.gravity })
    }
    fn describe(&self) -> String {
        let s = &self.scene;
        match s.kind {
            Kind::Static => format!("spiral actuator scene (quasi-static, {} nodes along the arc{})", s.nodes, if s.gravity { ", gravity" } else { "" }),
            Kind::Impact => format!("spiral actuator scene (impact: {} rod segments, {} section points per strip, courant {})", s.impact.segments, s.impact.section_points, s.impact.courant),
        }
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
            "analysis.target_angle" | "analysis.plate.angle" | "analysis.gravity.angle" => "deg".into(),
            "spiral.material.density" => "kg/m^3".into(),
            "analysis.damping" => "1/s".into(),
            "analysis.rise_time" | "analysis.t_max" => "s".into(),
            "analysis.valve" => format!("{}^0.5/s", s.load_unit.0),
            "analysis.plate.stiffness" => s.material_unit.0.clone(),
            "analysis.gravity.g" => "m/s^2".into(),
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
            16 => p.max_pressure = v,
            i => p.dynamic[i - 17] = v,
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
        let impact = (s.kind == Kind::Impact).then(|| self.impact_case(p, &actuator, p.pressure * to_c10));
        let weight = if s.gravity && s.kind == Kind::Static {
            let sec = &actuator.section;
            let area = (sec.chamber().0 + 2.0 * sec.side) * sec.depth() - sec.chamber_area;
            let w = area * p.dynamic[11] * s.unit.1 * p.dynamic[0] / (c10 * s.material_unit.1);
            let ga = p.dynamic[12].to_radians();
            (w * ga.cos(), w * ga.sin())
        } else {
            (0.0, 0.0)
        };
        SpiralCase { actuator, p: p.pressure * to_c10, target, c10_load: 1.0 / to_c10, nodes: s.nodes, impact, weight, c10_pa: c10 * s.material_unit.1 }
    }
    fn eval(&self, c: &SpiralCase, precision: Precision) -> SpiralOutcome {
        fn go<T: crate::real::Real>(m: &SpiralModel, c: &SpiralCase) -> SpiralOutcome {
            let a = &c.actuator;
            let (margin, turning) = margin_turning(c);
            if let Some(ic) = &c.impact {
                let Some(rod) = &ic.rod else { return SpiralOutcome::failed(STATUS_INVALID, margin, turning) };
                return ic.outcome(&rod::simulate::<T>(rod, &ic.drive, None, None), margin, turning);
            }
            let code = static_code;
            let shape = match a.shape_with::<T>(c.p, c.nodes, c.weight) {
                Ok(s) => s,
                Err(e) => return SpiralOutcome::failed(code(e), margin, turning),
            };
            let mut o = SpiralOutcome { status: 0, unwinding: shape.unwinding.to_degrees(), tip: shape.tip, ..SpiralOutcome::failed(0, margin, turning) };
            if let Some((target, pmax)) = c.target {
                // The search does not depend on the pressure: the same for every row of a
                // pressure axis (a pure function, so the cache never changes a result).
                let key = format!("{}{:?}", T::NAME, (a, target, pmax, c.nodes, c.weight));
                let hit = m.targets.lock().ok().and_then(|t| t.get(&key).copied());
                let found = hit.unwrap_or_else(|| {
                    let r = a.pressure_for_with::<T>(target, pmax, c.nodes, c.weight);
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
        o.status == 2 || o.status == STATUS_NO_CONTACT + 2
    }
    fn gpu_support(&self) -> Result<(), String> {
        if self.scene.kind == Kind::Static && self.scene.gravity {
            return Err("the static analysis with gravity (a shooting method) runs on the CPU only; drop [analysis.gravity] or use --backend cpu".into());
        }
        Ok(())
    }
    fn evaluate(&self, space: &Space<SpiralKey>, cases: Cases, ev: &Eval) -> Result<Vec<SpiralOutcome>, Error> {
        let Some(g) = ev.gpu else { return Ok(cpu_each(cases, ev.progress, |i| self.eval_at(space, i, ev.precision))) };
        self.gpu_support().map_err(|m| Error::Unsupported(format!("--backend gpu: {m}")))?;
        use rayon::prelude::*;
        let f64_ = ev.precision == Precision::F64;
        let resolved: Vec<Result<SpiralCase, Invalid>> = (0..cases.len()).into_par_iter().map(|k| self.case_at(space, cases.get(k))).collect();
        let margins: Vec<(f64, f64)> = resolved.iter().map(|r| r.as_ref().map(margin_turning).unwrap_or((f64::NAN, f64::NAN))).collect();
        let mut out: Vec<Option<SpiralOutcome>> = resolved.iter().map(|r| r.as_ref().err().map(|e| self.invalid(e))).collect();
        if self.scene.kind == Kind::Impact {
            let mut idx = vec![];
            let mut jobs = vec![];
            for (k, r) in resolved.iter().enumerate() {
                if let Ok(c) = r {
                    let ic = c.impact.as_ref().expect("an impact case");
                    match &ic.rod {
                        Some(rod) => {
                            idx.push(k);
                            jobs.push((rod, &ic.drive));
                        }
                        None => out[k] = Some(SpiralOutcome::failed(STATUS_INVALID, margins[k].0, margins[k].1)),
                    }
                }
            }
            let res = gpu::evaluate_impact(g, &jobs, f64_, ev.progress)?;
            for (k, r) in idx.into_iter().zip(res) {
                let c = resolved[k].as_ref().expect("a valid case");
                out[k] = Some(c.impact.as_ref().expect("an impact case").outcome(&r, margins[k].0, margins[k].1));
            }
        } else {
            let idx: Vec<usize> = (0..resolved.len()).filter(|&k| resolved[k].is_ok()).collect();
            let jobs: Vec<gpu::StaticJob> = idx
                .iter()
                .map(|&k| {
                    let c = resolved[k].as_ref().expect("a valid case");
                    gpu::StaticJob { actuator: &c.actuator, p: c.p, target: c.target, nodes: c.nodes }
                })
                .collect();
            let res = gpu::evaluate_static(g, &jobs, f64_, ev.progress)?;
            for (k, r) in idx.into_iter().zip(res) {
                let c = resolved[k].as_ref().expect("a valid case");
                let (margin, turning) = margins[k];
                out[k] = Some(match r.shape {
                    Err(e) => SpiralOutcome::failed(static_code(e), margin, turning),
                    Ok((u, tip)) => {
                        let mut o = SpiralOutcome { status: 0, unwinding: u.to_degrees(), tip, ..SpiralOutcome::failed(0, margin, turning) };
                        match r.target {
                            Some(Ok(p)) => o.pressure_to_target = p * c.c10_load,
                            Some(Err(e)) => o.status = static_code(e),
                            None => {}
                        }
                        o
                    }
                });
            }
        }
        Ok(out.into_iter().map(|o| o.expect("every case answered")).collect())
    }
    fn columns(&self, space: &Space<SpiralKey>) -> Vec<Column> {
        let mut h: Vec<Column> = space.swept().iter().map(|(name, _)| Column::new(*name, ColKind::Float, true)).collect();
        h.push(Column::new("centreline", ColKind::Text, true));
        h.push(Column::new("status", ColKind::Text, true));
        h.extend(self.metrics().into_iter().map(|c| Column::new(c, ColKind::Float, true)));
        h
    }
    fn row(&self, space: &Space<SpiralKey>, idx: usize, o: &SpiralOutcome, out: &mut Vec<Cell>) {
        let p = self.params_at(space, idx);
        out.extend(space.swept_values(idx).into_iter().map(Cell::Float));
        const NAMES: [&str; 3] = ["archimedes", "logarithmic", "golden"];
        out.push(NAMES.iter().enumerate().find(|(k, _)| *k as f64 == p.centreline).map(|(_, n)| Cell::Str(n)).unwrap_or(Cell::Empty));
        out.push(Cell::Str(Self::STATUSES[o.status]));
        let opt = |v: f64| if v.is_nan() { Cell::Empty } else { Cell::Float(v) };
        if self.scene.kind == Kind::Impact {
            out.extend([opt(o.time_to_impact), opt(o.frequency), opt(o.peak_force), opt(o.tip_speed), opt(o.contact_arc), opt(o.steps)]);
        } else {
            out.extend([Cell::Float(o.unwinding), Cell::Float(o.tip.0), Cell::Float(o.tip.1), opt(o.rest_turning), opt(o.pressure_to_target), opt(o.curvature_margin)]);
        }
    }
    fn metrics(&self) -> Vec<String> {
        let m = if self.scene.kind == Kind::Impact { IMPACT_METRICS } else { SPIRAL_METRICS };
        m.iter().map(|m| m.to_string()).collect()
    }
    fn metric(&self, o: &SpiralOutcome, name: &str) -> f64 {
        match name {
            "unwinding" => o.unwinding,
            "tip_x" => o.tip.0,
            "tip_y" => o.tip.1,
            "rest_turning" => o.rest_turning,
            "pressure_to_target" => o.pressure_to_target,
            "curvature_margin" => o.curvature_margin,
            "time_to_impact" => o.time_to_impact,
            "frequency" => o.frequency,
            "peak_force" => o.peak_force,
            "tip_speed" => o.tip_speed,
            "contact_arc" => o.contact_arc,
            "steps" => o.steps,
            _ => f64::NAN,
        }
    }
    fn status_has_values(&self, status: usize) -> bool {
        status == 0 || status == STATUS_NOT_REACHED
    }
    fn objective(&self) -> Objective {
        let metric = if self.scene.kind == Kind::Impact { "peak_force" } else { "unwinding" };
        Objective { metric: metric.into(), sense: Sense::Maximize }
    }
    fn tally(&self, _t: &mut (), _o: &SpiralOutcome) {}
    fn merge_tally(_a: &mut (), _b: &()) {}
    fn summary(&self, _t: &(), _cx: &SummaryContext) -> serde_json::Map<String, serde_json::Value> {
        let s = &self.scene;
        let v = match s.kind {
            Kind::Static => json!({
                "spiral": { "base": s.base, "nodes": s.nodes, "analysis": "static" },
                "units": { "length": s.unit.0, "material": s.material_unit.0, "pressure": s.load_unit.0, "unwinding": "deg", "rest_turning": "deg" },
                "readings": { "base": "clamped at the start radius; the tip at the end of the arc", "target_angle": "an unwinding (the tip's rotation from rest)", "gravity": if s.gravity { "the rod's weight (shooting on the base moment)" } else { "none" } },
            }),
            Kind::Impact => json!({
                "spiral": { "base": s.base, "analysis": "impact", "settings": s.impact },
                "units": { "length": s.unit.0, "material": s.material_unit.0, "pressure": s.load_unit.0, "time_to_impact": "s", "frequency": "Hz", "peak_force": "N", "tip_speed": "m/s", "contact_arc": "s/S" },
                "readings": { "base": "clamped at the start radius, its tangent along +x, the spiral curling towards +y", "pressure": "load.pressure is the supply; analysis.rise how the chamber reaches it", "plate": "a rigid rectangle, Winkler contact per rod length (default 8 C10 W / H)", "peak_force": "largest total contact force over the first contact episode", "frequency": "1 / time_to_impact", "gravity": if s.gravity { "on" } else { "none" } },
            }),
        };
        v.as_object().cloned().unwrap_or_default()
    }
}
