//! Seed 002's fibre-wound extending actuator as an incompressible thick tube with a Yeoh wall
//! (Rivlin's inflation, extension and torsion), closed ends, and a taut inextensible fibre on
//! the outer surface (../shared/SEED-MODELS.md, "Seed 002"; docs/MODEL.md, "Tube").
//!
//! `scene.rs` (the `[tube]` and `[load]` sections and the one validation of a case),
//! `geometry.rs` (equal-area polygon channels, both readings of the wall, pitch),
//! `equations.rs` (the potential and its continuation solve, generic over f32/f64), `dual.rs`
//! (exact second derivatives), `gpu.rs` (the kernel shaders/tube/tube.wgsl: its record and
//! output layouts) and this file (the [`Model`] contract: keys, statuses, columns, metrics).
//!
//! Cases are solved in nondimensional form (lengths / A, stresses / C10), so the f32 paths
//! see numbers of order one whatever the scene's units.

pub mod dual;
pub mod equations;
pub mod geometry;
pub mod gpu;
pub mod scene;

use crate::error::{Error, SceneError};
use crate::model::{cpu_each, Accuracy, CaseOutcome, Cases, Eval, Invalid, Model, ModelOptions, Objective, Precision, Sense, SummaryContext};
use crate::output::table::{Cell, Column, Kind};
use crate::scene::{Envelope, Space};
use equations::{Solution, Status, Tube, Winding};
use scene::{TubeParams, TubeScene, MAX_TUBE_CASES, TUBE_METRICS};
use serde_json::json;

/// A settable scalar of a tube scene.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TubeKey {
    /// tube.inner_radius (sets the channel area to pi r^2).
    InnerRadius,
    /// tube.channel.area
    Area,
    /// tube.channel.sides (0: circle)
    Sides,
    /// tube.wall
    Wall,
    /// tube.length
    Length,
    /// tube.material.c10, c20, c30 (index 0..3)
    Yeoh(usize),
    /// tube.fibre.winding_angle (deg from the cross-section plane)
    WindingAngle,
    /// tube.fibre.angle_from_axis (deg)
    AngleFromAxis,
    /// tube.fibre.families
    Families,
    /// tube.fibre.diameter
    Diameter,
    /// load.pressure
    Pressure,
}

/// A resolved tube case: the nondimensional tube and pressure, and what turns the solution
/// back into the scene's units.
#[derive(Debug, Clone)]
pub struct TubeCase {
    /// The tube with A = 1 and C10 = 1.
    pub tube: Tube,
    /// P / C10.
    pub p: f64,
    /// A in the scene's length unit.
    pub a0: f64,
    /// B in the scene's length unit.
    pub b0: f64,
    /// L.
    pub length: f64,
    /// Axial pitch of the fibre on the outer surface (NaN: no fibre).
    pub pitch: f64,
    /// (pitch - fibre diameter) / wall (NaN: no fibre).
    pub gap_ratio: f64,
    /// Gauss-Legendre points per panel of the wall (equations::WallRule).
    pub quadrature: usize,
}

/// The result of one tube case, in the scene's units.
#[derive(Debug, Clone, PartialEq)]
pub struct TubeOutcome {
    /// Index in [`TubeModel::STATUSES`].
    pub status: usize,
    /// (lz - 1) L.
    pub elongation: f64,
    /// End twist psi L, deg.
    pub twist: f64,
    /// b - B.
    pub radial_expansion: f64,
    /// Axial stretch.
    pub lz: f64,
    /// Deformed inner radius (equivalent).
    pub a: f64,
    /// Deformed outer radius.
    pub b: f64,
    /// |grad Pi| / (C10 A^2).
    pub residual: f64,
    /// Newton iterations.
    pub iterations: u32,
    /// Fibre pitch (geometry: given for every valid case; NaN without a fibre).
    pub pitch: f64,
    /// (pitch - d_f) / t.
    pub gap_ratio: f64,
}

/// Index of `invalid` in the statuses.
const INVALID: usize = 4;

impl TubeOutcome {
    /// From a solution of case `c`.
    pub fn from_solution(s: &Solution, c: &TubeCase) -> TubeOutcome {
        let ok = s.status == Status::Ok;
        let v = |x: f64| if ok { x } else { f64::NAN };
        TubeOutcome {
            status: s.status as usize,
            elongation: v(s.strain * c.length),
            twist: v((s.psi / c.a0 * c.length).to_degrees()),
            radial_expansion: v(s.expansion * c.a0),
            lz: v(s.lz),
            a: v(s.a * c.a0),
            b: v(s.b * c.a0),
            residual: v(s.residual),
            iterations: s.iterations,
            pitch: c.pitch,
            gap_ratio: c.gap_ratio,
        }
    }
    fn invalid() -> TubeOutcome {
        let n = f64::NAN;
        TubeOutcome { status: INVALID, elongation: n, twist: n, radial_expansion: n, lz: n, a: n, b: n, residual: n, iterations: 0, pitch: n, gap_ratio: n }
    }
}

impl CaseOutcome for TubeOutcome {
    fn status(&self) -> usize {
        self.status
    }
    fn message(&self) -> &str {
        match self.status {
            1 => "the pressure continuation stopped short of the pressure (Newton failed away from a limit point)",
            2 => "the loading path from rest passes a pressure maximum below the pressure (limit point)",
            3 => "the equilibrium would compress the fibre (slack: the taut-fibre model does not apply)",
            5 => "the wall quadrature's error estimate exceeds the accuracy preset's bound (equations::quadrature_error; a thicker wall than the rule resolves)",
            _ => "",
        }
    }
    fn add_note(&mut self, _note: &str) {}
}

/// The tube model.
#[derive(Debug, Clone)]
pub struct TubeModel {
    /// The parsed scene.
    pub scene: TubeScene,
    /// Gauss-Legendre points per panel of the wall (`--accuracy`: fast 8, balanced 12, precise
    /// 16; panels: equations::WallRule).
    pub quadrature: usize,
}

/// The quadrature of an accuracy preset.
pub fn quadrature_of(a: Accuracy) -> usize {
    match a {
        Accuracy::Fast => 8,
        Accuracy::Balanced => equations::QUADRATURE,
        Accuracy::Precise => 16,
    }
}

impl TubeModel {
    /// The winding of a case (angles in deg from the cross-section plane).
    fn winding(p: &TubeParams) -> Winding {
        if !p.fibre {
            return Winding::Bare;
        }
        if p.winding_angle == 0.0 {
            return Winding::Hoop;
        }
        let alpha = (90.0 - p.winding_angle).to_radians();
        if p.families == 2.0 {
            Winding::Balanced { alpha }
        } else {
            Winding::Helix { alpha, hand: p.hand }
        }
    }
    /// Equivalent bore and outer radii of a case.
    pub fn radii(&self, p: &TubeParams) -> (f64, f64) {
        geometry::radii(p.sides as u32, p.area, p.wall, self.scene.outer)
    }
    /// The pitch and gap ratio of a case (None for a bare tube).
    pub fn pitch(&self, p: &TubeParams) -> Option<(f64, f64)> {
        if !p.fibre || !p.winding_angle.is_finite() {
            return None;
        }
        let (_, b) = self.radii(p);
        let pitch = geometry::pitch(b, p.winding_angle.to_radians());
        Some((pitch, (pitch - p.diameter) / p.wall))
    }
}

impl Model for TubeModel {
    const NAME: &'static str = "tube";
    const STATUSES: &'static [&'static str] = &["ok", "no_solution", "limit_point", "fibre_slack", "invalid", "inaccurate"];
    const MAX_CASES: u64 = MAX_TUBE_CASES;
    type Key = TubeKey;
    type Params = TubeParams;
    type Case = TubeCase;
    type Outcome = TubeOutcome;
    type Tally = ();

    fn parse(text: &str, file: &str, stem: &str) -> Result<(Self, Envelope), SceneError> {
        let (scene, env) = scene::parse(text, file, stem)?;
        Ok((TubeModel { scene, quadrature: equations::QUADRATURE }, env))
    }
    fn base(&self) -> &TubeParams {
        &self.scene.base
    }
    fn base_mut(&mut self) -> &mut TubeParams {
        &mut self.scene.base
    }
    fn apply_options(&mut self, opt: &ModelOptions) -> Result<(), Error> {
        let refuse = |arg: &str| Err(Error::Override { arg: arg.into(), message: "a tube scene has no integrator or error estimate (Newton converges to the precision's resolution; --accuracy sets the quadrature over the wall, --precision f32 or f64)".into() });
        if opt.method.is_some() {
            return refuse("--method");
        }
        if opt.error_estimate {
            return refuse("--error-estimate");
        }
        if let Some(a) = opt.accuracy {
            self.quadrature = quadrature_of(a);
        }
        Ok(())
    }
    fn identity(&self) -> serde_json::Value {
        let s = &self.scene;
        json!({ "base": s.base, "unit": s.unit.0, "material_unit": s.material_unit.0, "load_unit": s.load_unit.0, "outer": s.outer.as_str(), "quadrature": self.quadrature })
    }
    fn describe(&self) -> String {
        let b = &self.scene.base;
        let fibre = if !b.fibre {
            "bare".to_string()
        } else if b.families == 2.0 {
            "two balanced fibre families".into()
        } else {
            "one helical fibre".into()
        };
        format!("fibre-wound tube scene ({fibre}, outer surface read as {})", self.scene.outer.as_str())
    }

    fn parse_key(&self, name: &str) -> Result<TubeKey, String> {
        let Some(k) = scene::canonical_name(name) else {
            return Err(format!("unknown key `{name}`; expected tube.inner_radius, tube.channel.area, tube.channel.sides, tube.wall, tube.length, tube.material.c10|c20|c30, tube.fibre.winding_angle|angle_from_axis|families|diameter or load.pressure"));
        };
        Ok(match k {
            "tube.inner_radius" => TubeKey::InnerRadius,
            "tube.channel.area" => TubeKey::Area,
            "tube.channel.sides" => TubeKey::Sides,
            "tube.wall" => TubeKey::Wall,
            "tube.length" => TubeKey::Length,
            "tube.material.c10" => TubeKey::Yeoh(0),
            "tube.material.c20" => TubeKey::Yeoh(1),
            "tube.material.c30" => TubeKey::Yeoh(2),
            "tube.fibre.winding_angle" => TubeKey::WindingAngle,
            "tube.fibre.angle_from_axis" => TubeKey::AngleFromAxis,
            "tube.fibre.families" => TubeKey::Families,
            "tube.fibre.diameter" => TubeKey::Diameter,
            _ => TubeKey::Pressure,
        })
    }
    fn sweepable(&self, key: TubeKey) -> Result<(), String> {
        match key {
            TubeKey::InnerRadius if !self.scene.by_radius && !self.scene.base.area.is_nan() => Err("the channel is given by `channel` (shape and area): sweep tube.channel.area instead".into()),
            TubeKey::WindingAngle | TubeKey::AngleFromAxis | TubeKey::Families | TubeKey::Diameter if !self.scene.base.fibre => {
                Err("the scene has no [tube.fibre] section (a bare tube); add one to sweep the fibre".into())
            }
            _ => Ok(()),
        }
    }
    fn canonical(&self, key: TubeKey) -> String {
        match key {
            TubeKey::InnerRadius => "tube.inner_radius",
            TubeKey::Area => "tube.channel.area",
            TubeKey::Sides => "tube.channel.sides",
            TubeKey::Wall => "tube.wall",
            TubeKey::Length => "tube.length",
            TubeKey::Yeoh(0) => "tube.material.c10",
            TubeKey::Yeoh(1) => "tube.material.c20",
            TubeKey::Yeoh(_) => "tube.material.c30",
            TubeKey::WindingAngle => "tube.fibre.winding_angle",
            TubeKey::AngleFromAxis => "tube.fibre.angle_from_axis",
            TubeKey::Families => "tube.fibre.families",
            TubeKey::Diameter => "tube.fibre.diameter",
            TubeKey::Pressure => "load.pressure",
        }
        .into()
    }
    fn unit(&self, key: TubeKey) -> String {
        let s = &self.scene;
        match key {
            TubeKey::InnerRadius | TubeKey::Wall | TubeKey::Length | TubeKey::Diameter => s.unit.0.clone(),
            TubeKey::Area => format!("{}^2", s.unit.0),
            TubeKey::Sides | TubeKey::Families => "-".into(),
            TubeKey::Yeoh(_) => s.material_unit.0.clone(),
            TubeKey::WindingAngle | TubeKey::AngleFromAxis => "deg".into(),
            TubeKey::Pressure => s.load_unit.0.clone(),
        }
    }
    fn overlaps(a: &TubeKey, b: &TubeKey) -> bool {
        use TubeKey::*;
        a == b || matches!((a, b), (InnerRadius, Area) | (Area, InnerRadius) | (WindingAngle, AngleFromAxis) | (AngleFromAxis, WindingAngle))
    }
    fn set(&self, p: &mut TubeParams, key: TubeKey, v: f64) {
        match key {
            TubeKey::InnerRadius => p.area = std::f64::consts::PI * v * v,
            TubeKey::Area => p.area = v,
            TubeKey::Sides => p.sides = v,
            TubeKey::Wall => p.wall = v,
            TubeKey::Length => p.length = v,
            TubeKey::Yeoh(i) => p.yeoh[i] = v,
            TubeKey::WindingAngle => p.winding_angle = v,
            TubeKey::AngleFromAxis => p.winding_angle = 90.0 - v,
            TubeKey::Families => p.families = v,
            TubeKey::Diameter => p.diameter = v,
            TubeKey::Pressure => p.pressure = v,
        }
    }
    fn validate(&self, p: &TubeParams) -> Result<(), Invalid> {
        scene::validate(p).map_err(|(k, m)| Invalid::new(k, m))
    }
    fn check_set_value(&self, key: TubeKey, v: f64) -> Result<(), String> {
        let mut p = self.scene.base.clone();
        self.set(&mut p, key, v);
        match scene::validate_fixed(&p) {
            Err((k, m)) if k == self.canonical(key) || (key == TubeKey::InnerRadius && k == "tube.channel.area") || (key == TubeKey::AngleFromAxis && k == "tube.fibre.winding_angle") => Err(m),
            _ => Ok(()),
        }
    }
    fn validate_base(&self) -> Result<(), Invalid> {
        // Swept values are NaN in the base; fixed and --set values are checked one by one.
        scene::validate_fixed(&self.scene.base).map_err(|(k, m)| Invalid::new(k, m))
    }
    fn resolve(&self, p: &TubeParams) -> TubeCase {
        let (a0, b0) = self.radii(p);
        let c10 = p.yeoh[0];
        let p_nd = p.pressure * self.scene.load_unit.1 / (c10 * self.scene.material_unit.1);
        let tube = Tube { inner: 1.0, outer: b0 / a0, yeoh: [1.0, p.yeoh[1] / c10, p.yeoh[2] / c10], winding: TubeModel::winding(p) };
        let (pitch, gap_ratio) = self.pitch(p).unwrap_or((f64::NAN, f64::NAN));
        TubeCase { tube, p: p_nd, a0, b0, length: p.length, pitch, gap_ratio, quadrature: self.quadrature }
    }

    fn eval(&self, c: &TubeCase, precision: Precision) -> TubeOutcome {
        let s = match precision {
            Precision::F64 => equations::solve_with::<f64>(&c.tube, c.p, c.quadrature),
            Precision::F32 => equations::solve_with::<f32>(&c.tube, c.p, c.quadrature),
        };
        TubeOutcome::from_solution(&s, c)
    }
    fn invalid(&self, _why: &Invalid) -> TubeOutcome {
        TubeOutcome::invalid()
    }
    fn failed(&self, o: &TubeOutcome) -> bool {
        o.status == Status::NoSolution as usize
    }
    fn gpu_support(&self) -> Result<(), String> {
        Ok(())
    }
    fn evaluate(&self, space: &Space<TubeKey>, cases: Cases, ev: &Eval) -> Result<Vec<TubeOutcome>, Error> {
        match ev.gpu {
            None => Ok(cpu_each(cases, ev.progress, |i| self.eval_at(space, i, ev.precision))),
            Some(g) => {
                use rayon::prelude::*;
                let resolved: Vec<Result<TubeCase, Invalid>> = (0..cases.len()).into_par_iter().map(|k| self.case_at(space, cases.get(k))).collect();
                let valid: Vec<&TubeCase> = resolved.iter().filter_map(|r| r.as_ref().ok()).collect();
                let sols = gpu::evaluate(g, &valid, ev.precision == Precision::F64, ev.progress)?;
                let mut it = sols.into_iter().zip(valid);
                Ok(resolved
                    .iter()
                    .map(|r| match r {
                        Ok(_) => {
                            let (s, c) = it.next().expect("one solution per valid case");
                            TubeOutcome::from_solution(&s, c)
                        }
                        Err(e) => self.invalid(e),
                    })
                    .collect())
            }
        }
    }

    fn columns(&self, space: &Space<TubeKey>) -> Vec<Column> {
        let mut h: Vec<Column> = space.swept().iter().map(|(name, _)| Column::new(*name, Kind::Float, true)).collect();
        h.push(Column::new("shape", Kind::Text, true));
        h.extend(["bore_radius", "outer_radius"].iter().map(|c| Column::new(*c, Kind::Float, true)));
        h.push(Column::new("status", Kind::Text, true));
        h.extend(["elongation", "twist", "radial_expansion", "lz", "a", "b", "pitch", "gap_ratio", "residual"].iter().map(|c| Column::new(*c, Kind::Float, true)));
        h.push(Column::new("iterations", Kind::Int, true));
        h
    }
    fn row(&self, space: &Space<TubeKey>, idx: usize, o: &TubeOutcome, out: &mut Vec<Cell>) {
        let p = self.params_at(space, idx);
        out.extend(space.swept_values(idx).into_iter().map(Cell::Float));
        let valid = o.status != INVALID;
        if valid {
            let (a0, b0) = self.radii(&p);
            out.push(Cell::Text(geometry::shape_name(p.sides as u32)));
            out.extend([Cell::Float(a0), Cell::Float(b0)]);
        } else {
            out.extend([Cell::Empty, Cell::Empty, Cell::Empty]);
        }
        out.push(Cell::Str(Self::STATUSES[o.status]));
        out.extend([o.elongation, o.twist, o.radial_expansion, o.lz, o.a, o.b].map(Cell::Float));
        // Geometry without a fibre has no pitch: empty cells, not NaN.
        let opt = |v: f64| if v.is_nan() { Cell::Empty } else { Cell::Float(v) };
        out.extend([opt(o.pitch), opt(o.gap_ratio)]);
        out.push(Cell::Float(o.residual));
        out.push(Cell::Int(o.iterations as i64));
    }
    fn metrics(&self) -> Vec<String> {
        TUBE_METRICS.iter().map(|m| m.to_string()).collect()
    }
    fn metric(&self, o: &TubeOutcome, name: &str) -> f64 {
        match name {
            "elongation" => o.elongation,
            "twist" => o.twist,
            "radial_expansion" => o.radial_expansion,
            "lz" => o.lz,
            "a" => o.a,
            "b" => o.b,
            "residual" => o.residual,
            "iterations" => o.iterations as f64,
            "pitch" => o.pitch,
            "gap_ratio" => o.gap_ratio,
            _ => f64::NAN,
        }
    }
    fn status_has_values(&self, status: usize) -> bool {
        status == 0
    }
    fn objective(&self) -> Objective {
        Objective { metric: "elongation".into(), sense: Sense::Maximize }
    }
    fn tally(&self, _t: &mut (), _o: &TubeOutcome) {}
    fn merge_tally(_a: &mut (), _b: &()) {}
    fn summary(&self, _t: &(), _cx: &SummaryContext) -> serde_json::Map<String, serde_json::Value> {
        let s = &self.scene;
        let v = json!({
            "tube": { "base": s.base, "outer": s.outer.as_str() },
            "units": { "length": s.unit.0, "material": s.material_unit.0, "pressure": s.load_unit.0, "twist": "deg", "winding_angle": "deg from the cross-section plane" },
            "numerics": { "quadrature_points": self.quadrature, "newton_max": equations::NEWTON_MAX, "max_attempts": equations::MAX_ATTEMPTS, "min_step": equations::MIN_STEP },
        });
        v.as_object().cloned().unwrap_or_default()
    }
}
