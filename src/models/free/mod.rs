//! The FREE wrap-angle model (seed 000 section II-D, eq. 9-20, Table I-II): for each
//! (alpha, beta, gamma, V) the stretches lambda1, lambda2 and the twist delta of a
//! fiber-reinforced elastomer enclosure (eq. 12-14, safeguarded Newton), the spiral's bending
//! radius rho, helix radius R, helix angle phi and lambda_x (eq. 15-17), and the cost
//! Phi^T Q Phi against the design targets (eq. 18-20).
//!
//! This folder is the worked example of a model: `scene.rs` (its scene sections and
//! validation), `kinematics.rs` (the equations, generic over f32/f64), `cpu.rs` (the CPU sweep
//! with the kinematics hoisted out of the gamma loop), `gpu.rs` (the WGSL kernel's layouts and
//! dispatch; the kernel is shaders/free/free.wgsl), and this file (the [`Model`] contract:
//! keys, statuses, columns, metrics, the objective and summary fields). The registry line is
//! in `src/models/mod.rs`.

pub mod cpu;
pub mod gpu;
pub mod kinematics;
pub mod scene;

use crate::error::{Error, SceneError};
use crate::model::{Cases, CaseOutcome, Eval, Invalid, Model, ModelOptions, Objective, Precision, Sense, SummaryContext};
use crate::output::table::{Cell, Column, Kind};
use crate::scene::{Envelope, Space};
use kinematics::{Fiber, FreeOutcome, Status};
use scene::{check_value, FreeParams, FreeScene, Slot, FREE_METRICS, MAX_FREE_CASES};
use serde_json::json;

/// A settable value of a FREE scene: an angle or V (sweepable), or the geometry (`--set`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FreeKey {
    /// alpha, beta, gamma (deg) or volume.
    Slot(Slot),
    /// Rest radius r.
    Radius,
    /// Rest length L.
    Length,
}

/// A resolved FREE case.
#[derive(Debug, Clone)]
pub struct FreeCase {
    a: Fiber<f64>,
    b: Fiber<f64>,
    g: Option<Fiber<f64>>,
    v: f64,
    r: f64,
    l: f64,
}

/// The FREE model.
#[derive(Debug, Clone)]
pub struct FreeModel {
    /// The parsed scene.
    pub scene: FreeScene,
}

impl CaseOutcome for FreeOutcome {
    fn status(&self) -> usize {
        self.status as usize
    }
    fn message(&self) -> &str {
        ""
    }
    // FREE rows have no message column; a retried case is counted in summary.json.
    fn add_note(&mut self, _note: &str) {}
}

impl Model for FreeModel {
    const NAME: &'static str = "free";
    const STATUSES: &'static [&'static str] = &["ok", "degenerate", "locked", "no_solution", "non_finite", "invalid"];
    const MAX_CASES: u64 = MAX_FREE_CASES;
    type Key = FreeKey;
    type Params = FreeParams;
    type Case = FreeCase;
    type Outcome = FreeOutcome;
    type Tally = ();

    fn parse(text: &str, file: &str, stem: &str) -> Result<(Self, Envelope), SceneError> {
        let (scene, env) = scene::parse(text, file, stem)?;
        Ok((FreeModel { scene }, env))
    }
    fn base(&self) -> &FreeParams {
        &self.scene.base
    }
    fn base_mut(&mut self) -> &mut FreeParams {
        &mut self.scene.base
    }
    fn apply_options(&mut self, opt: &ModelOptions) -> Result<(), Error> {
        let refuse = |arg: &str, what: &str| Err(Error::Override { arg: arg.into(), message: format!("a FREE scene has no {what} (the kinematics are solved by Newton to the precision's resolution)") });
        if opt.method.is_some() {
            return refuse("--method", "integrator");
        }
        if let Some(a) = opt.accuracy {
            return refuse(&format!("--accuracy {}", a.as_str()), "accuracy setting");
        }
        if opt.error_estimate {
            return refuse("--error-estimate", "error estimate");
        }
        Ok(())
    }
    fn identity(&self) -> serde_json::Value {
        json!({ "base": self.scene.base, "unit": self.scene.unit, "objective": self.scene.objective.q, "targets": [self.scene.objective.helix_radius, self.scene.objective.lambda_x, self.scene.objective.twist] })
    }
    fn describe(&self) -> String {
        format!("FREE wrap-angle scene ({} fibers)", if self.scene.base.spiral { 3 } else { 2 })
    }

    fn parse_key(&self, name: &str) -> Result<FreeKey, String> {
        let k = name.strip_prefix("free.").unwrap_or(name);
        match k {
            "radius" => Ok(FreeKey::Radius),
            "length" => Ok(FreeKey::Length),
            _ => Slot::parse(k).map(FreeKey::Slot).ok_or_else(|| format!("unknown key `{name}`; expected alpha, beta, gamma or volume (or, with --set, radius or length)")),
        }
    }
    fn sweepable(&self, key: FreeKey) -> Result<(), String> {
        match key {
            FreeKey::Slot(_) => Ok(()),
            _ => Err("the geometry (radius, length) is not a sweep axis of a FREE scene; sweep alpha, beta, gamma or volume".into()),
        }
    }
    fn canonical(&self, key: FreeKey) -> String {
        match key {
            FreeKey::Slot(s) => s.name().into(),
            FreeKey::Radius => "radius".into(),
            FreeKey::Length => "length".into(),
        }
    }
    fn unit(&self, key: FreeKey) -> String {
        match key {
            FreeKey::Slot(s) => s.unit().into(),
            _ => self.scene.unit.clone(),
        }
    }
    fn set(&self, p: &mut FreeParams, key: FreeKey, v: f64) {
        match key {
            FreeKey::Slot(s) => {
                p.fixed[s as usize] = v;
                if s == Slot::Gamma {
                    p.spiral = true;
                }
            }
            FreeKey::Radius => p.radius = v,
            FreeKey::Length => p.length = v,
        }
    }
    fn validate(&self, p: &FreeParams) -> Result<(), Invalid> {
        for (k, v) in [("free.radius", p.radius), ("free.length", p.length)] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(Invalid::new(k, format!("expected a positive length, got {v}")));
            }
        }
        for s in Slot::ALL {
            if s == Slot::Gamma && !p.spiral {
                continue;
            }
            check_value(s, p.fixed[s as usize]).map_err(|m| Invalid::new(format!("free.{}", s.name()), m))?;
        }
        Ok(())
    }
    fn validate_base(&self) -> Result<(), Invalid> {
        // Swept values are NaN in the base; every --set was checked on its own.
        Ok(())
    }
    fn check_axis_values(&self, key: FreeKey, values: &[f64]) -> Vec<(usize, Option<String>, String)> {
        values
            .iter()
            .enumerate()
            .filter_map(|(i, &v)| match key {
                FreeKey::Slot(s) => check_value(s, v).err().map(|m| (i, None, m)),
                _ => Some((i, None, "not a sweep axis".into())),
            })
            .collect()
    }
    fn check_set_value(&self, key: FreeKey, v: f64) -> Result<(), String> {
        match key {
            FreeKey::Slot(s) => check_value(s, v),
            _ if v > 0.0 && v.is_finite() => Ok(()),
            _ => Err(format!("expected a positive length, got {v}")),
        }
    }
    fn resolve(&self, p: &FreeParams) -> FreeCase {
        let f = |d: f64| Fiber::from_deg(d);
        FreeCase { a: f(p.fixed[0]), b: f(p.fixed[1]), g: p.spiral.then(|| f(p.fixed[2])), v: p.fixed[3], r: p.radius, l: p.length }
    }

    fn eval(&self, c: &FreeCase, precision: Precision) -> FreeOutcome {
        fn go<T: crate::real::Real>(c: &FreeCase, o: &kinematics::Objective<f64>) -> FreeOutcome {
            let g = c.g.map(|g| g.to::<T>());
            kinematics::evaluate::<T>(&c.a.to::<T>(), &c.b.to::<T>(), g.as_ref(), T::c(c.v), T::c(c.r), T::c(c.l), &o.to::<T>())
        }
        match precision {
            Precision::F64 => go::<f64>(c, &self.scene.objective),
            Precision::F32 => go::<f32>(c, &self.scene.objective),
        }
    }
    fn invalid(&self, _why: &Invalid) -> FreeOutcome {
        FreeOutcome::failed(Status::Invalid)
    }
    fn failed(&self, o: &FreeOutcome) -> bool {
        matches!(o.status, Status::NoSolution | Status::NonFinite)
    }
    fn gpu_support(&self) -> Result<(), String> {
        Ok(())
    }
    fn evaluate(&self, space: &Space<FreeKey>, cases: Cases, ev: &Eval) -> Result<Vec<FreeOutcome>, Error> {
        let b = &self.scene.base;
        let o = &self.scene.objective;
        if space.design.is_some() {
            // A design's points have no slot tables: the CPU reference per point.
            if ev.gpu.is_some() {
                return Err(Error::Unsupported("--backend gpu: the FREE kernel indexes a grid; a FREE design runs on the CPU (--backend cpu)".into()));
            }
            return Ok(crate::model::cpu_each(cases, ev.progress, |i| self.eval_at(space, i, ev.precision)));
        }
        match ev.gpu {
            Some(g) => Ok(gpu::evaluate(g, space, b, o, cases, ev.precision == Precision::F64, ev.progress)?),
            None => Ok(match ev.precision {
                Precision::F64 => cpu::evaluate::<f64>(space, b, o, cases, ev.progress),
                Precision::F32 => cpu::evaluate::<f32>(space, b, o, cases, ev.progress),
            }),
        }
    }

    fn columns(&self, _space: &Space<FreeKey>) -> Vec<Column> {
        let mut h: Vec<Column> = ["alpha", "beta", "gamma", "volume"].iter().map(|c| Column::new(*c, Kind::Float, true)).collect();
        h.push(Column::new("status", Kind::Text, true));
        h.extend(["lambda1", "lambda2", "twist", "rho", "helix_radius", "helix_angle", "lambda_x", "cost"].iter().map(|c| Column::new(*c, Kind::Float, true)));
        h
    }
    fn row(&self, space: &Space<FreeKey>, idx: usize, o: &FreeOutcome, out: &mut Vec<Cell>) {
        let p = self.params_at(space, idx);
        out.extend(p.fixed.map(Cell::Float));
        out.push(Cell::Str(o.status.as_str()));
        out.extend([o.lambda1, o.lambda2, o.twist, o.rho, o.helix_radius, o.helix_angle, o.lambda_x, o.cost].map(Cell::Float));
    }
    fn metrics(&self) -> Vec<String> {
        FREE_METRICS.iter().map(|m| m.to_string()).collect()
    }
    fn metric(&self, o: &FreeOutcome, name: &str) -> f64 {
        match name {
            "cost" => o.cost,
            "helix_radius" => o.helix_radius,
            "lambda_x" => o.lambda_x,
            "twist" => o.twist,
            "lambda1" => o.lambda1,
            "lambda2" => o.lambda2,
            "rho" => o.rho,
            "helix_angle" => o.helix_angle,
            _ => f64::NAN,
        }
    }
    fn objective(&self) -> Objective {
        Objective { metric: "cost".into(), sense: Sense::Minimize }
    }
    fn tally(&self, _t: &mut (), _o: &FreeOutcome) {}
    fn merge_tally(_a: &mut (), _b: &()) {}
    fn summary(&self, _t: &(), _cx: &SummaryContext) -> serde_json::Map<String, serde_json::Value> {
        let s = &self.scene;
        let b = &s.base;
        let o = &s.objective;
        let v = json!({
            "geometry": { "unit": s.unit, "radius": b.radius, "length": b.length,
                          "alpha": b.fixed[0], "beta": b.fixed[1], "gamma": b.fixed[2], "volume": b.fixed[3] },
            "objective": { "helix_radius": o.helix_radius, "lambda_x": o.lambda_x, "twist": o.twist, "q": o.q },
            "units": { "angles": "deg", "twist": "rad", "rho": s.unit, "helix_radius": s.unit, "helix_angle": "deg" },
        });
        v.as_object().cloned().unwrap_or_default()
    }
    /// Designs equal in cost to within rounding are ties (the paper's optimum is a four-fold
    /// one: alpha <-> beta and gamma -> -gamma at zero twist); which one rounding puts first
    /// depends on the backend, so ties are listed by case index and the lowest is the best.
    fn order_ties(&self, best: &mut [(f64, usize)], precision: Precision) -> Option<usize> {
        let u = precision.unit_roundoff();
        // Phi's entries carry an error of about 64 u (1 + |R^| + |lambda_x^| + |delta^|) (R and
        // lambda_x are of the size of their targets near the optimum), so the cost Phi^T Phi one
        // of 2 |Phi| e + e^2.
        let ob = &self.scene.objective;
        let e = 64.0 * u * (1.0 + ob.helix_radius.abs() + ob.lambda_x.abs() + ob.twist.abs());
        let qn = ob.q.iter().map(|x| x.abs()).fold(0.0, f64::max);
        let c0 = best.first()?.0;
        let tol = qn * (2.0 * (c0.abs() / qn.max(1e-300)).sqrt() * e + e * e);
        let n_tie = best.iter().take_while(|b| b.0 <= c0 + tol).count();
        best[..n_tie].sort_by_key(|b| b.1);
        Some(n_tie)
    }
    fn tie_rule(&self) -> Option<&'static str> {
        Some("designs whose cost is within rounding of the lowest (2 |Phi| e + e^2, e = 64 u (1 + |R^| + |lambda_x^| + |delta^|)) are ties, listed by case index; the first is `best`")
    }
    fn display(&self, metric: &str, values: &[f64]) -> (Vec<f64>, String) {
        // Costs span decades: draw log10(cost) so the valley around the optimum shows.
        if metric == "cost" {
            (values.iter().map(|v| if *v > 0.0 { v.log10() } else { f64::NAN }).collect(), "log10 cost".into())
        } else {
            (values.to_vec(), metric.to_string())
        }
    }
    fn axis_label(&self, name: &str, key: FreeKey) -> String {
        let u = self.unit(key);
        if u == "-" {
            name.to_string()
        } else {
            format!("{name} ({u})")
        }
    }
}
