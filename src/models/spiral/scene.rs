//! Spiral scenes (`model = "spiral"`, seed 001), the quasi-static analysis: the centreline (one
//! of three spiral families, each with its coefficients), the section, the Yeoh wall and the
//! pressure; every scalar is a sweep axis or a design factor, the family too
//! (`spiral.centreline`: 0 Archimedes, 1 logarithmic, 2 golden).
//!
//! ```toml
//! model = "spiral"
//! [spiral]
//! unit = "mm"
//! centreline = "logarithmic"      # archimedes | logarithmic | golden (or an axis 0 | 1 | 2)
//! start_radius = 20.0             # r where the arc begins (the clamped base)
//! length = 142.0                  # arc length (Table I: sweep curve)
//! archimedes = { a = 3.6 }        # r = a theta (lost from Table I: a reading)
//! logarithmic = { a = 3.2, b = 0.18 }
//! golden = { a = 0.94 }
//! [spiral.section]
//! top = 4.0
//! side = 3.0
//! bottom = 1.6
//! chamber_area = 56.0
//! aspect = 1.0                    # h_c / w_c (a reading)
//! [spiral.material]
//! c10 = 0.096
//! c20 = 0.0095
//! unit = "MPa"
//! [analysis]
//! target_angle = 270.0            # optional: the pressure for this unwinding (deg)
//! max_pressure = 1.0              # in the load unit
//! nodes = 129
//! [load]
//! pressure = 0.1
//! unit = "MPa"
//! ```

use crate::error::SceneError;
use crate::scene::units::{lookup, LENGTH_UNITS, PRESSURE_UNITS};
use crate::scene::{fixed_or_swept, resolve_key, swept_canonical, CaseOutputSpec, Envelope, LoadSpec, RunSpec, SweepSpec};
use serde::{Deserialize, Serialize};

/// The TOML schema of a spiral scene.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SpiralSceneFile {
    /// Must be "spiral".
    pub model: String,
    /// Scene name (default: file stem).
    pub name: Option<String>,
    /// Free text.
    pub description: Option<String>,
    /// The actuator.
    pub spiral: SpiralSpec,
    /// What is computed.
    #[serde(default)]
    pub analysis: AnalysisSpec,
    /// The pressure.
    pub load: LoadSpec,
    /// Sweep axes or a design.
    pub sweep: Option<SweepSpec>,
    /// Outputs.
    #[serde(default)]
    pub output: CaseOutputSpec,
    /// How the sweep runs.
    #[serde(default)]
    pub run: RunSpec,
}

/// `[spiral]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SpiralSpec {
    /// Length unit.
    pub unit: String,
    /// "archimedes", "logarithmic" or "golden".
    pub centreline: Option<String>,
    /// Start radius.
    pub start_radius: Option<f64>,
    /// Arc length.
    pub length: Option<f64>,
    /// r = a theta.
    pub archimedes: Option<Coefficients>,
    /// r = a e^(b theta).
    pub logarithmic: Option<Coefficients>,
    /// r = a phi^(2 theta / pi).
    pub golden: Option<Coefficients>,
    /// The section.
    pub section: SectionSpec,
    /// The wall.
    pub material: MaterialSpec,
}

/// A family's coefficients.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Coefficients {
    /// a.
    pub a: Option<f64>,
    /// b (logarithmic only).
    pub b: Option<f64>,
}

/// `[spiral.section]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SectionSpec {
    /// Top strip (fabric side) thickness.
    pub top: Option<f64>,
    /// Each side wall's thickness.
    pub side: Option<f64>,
    /// Bottom strip thickness.
    pub bottom: Option<f64>,
    /// Chamber area (length unit squared).
    pub chamber_area: Option<f64>,
    /// h_c / w_c (default 1).
    pub aspect: Option<f64>,
}

/// `[spiral.material]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialSpec {
    /// C10.
    pub c10: Option<f64>,
    /// C20 (default 0).
    pub c20: Option<f64>,
    /// Stress unit.
    pub unit: String,
    /// Density, kg/m^3 (default 1070, a silicone: a reading; the impact analysis only).
    pub density: Option<f64>,
}

/// `[analysis]`.
#[derive(Debug, Clone, Deserialize, Serialize, Default)]
#[serde(deny_unknown_fields)]
pub struct AnalysisSpec {
    /// "static" (default) or "impact".
    pub kind: Option<String>,
    /// Unwinding (deg) whose pressure is wanted.
    pub target_angle: Option<f64>,
    /// Upper end of that search, in the load unit.
    pub max_pressure: Option<f64>,
    /// Nodes along the arc (odd).
    pub nodes: Option<usize>,
    /// Impact: rod segments N (default 16).
    pub segments: Option<usize>,
    /// Impact: Gauss points per strip of the section (default 4).
    pub section_points: Option<usize>,
    /// Impact: the step as a fraction of the stability bound (default 0.7).
    pub courant: Option<f64>,
    /// Impact: end of the run, s (default 1).
    pub t_max: Option<f64>,
    /// Impact: most steps (default 10^7).
    pub max_steps: Option<u64>,
    /// Impact: mass-proportional damping, 1/s (default 0).
    pub damping: Option<f64>,
    /// Impact: "step", "ramp", "exponential" or "orifice".
    pub rise: Option<String>,
    /// Impact: the ramp's duration or the exponential's time constant, s.
    pub rise_time: Option<f64>,
    /// Impact: orifice coefficient k in dP/dt = k sqrt(P_s - P), (load unit)^(1/2) / s.
    pub valve: Option<f64>,
    /// Impact: the plate.
    pub plate: Option<PlateSpec>,
    /// Gravity (both analyses; absent: none).
    pub gravity: Option<GravitySpec>,
}

/// `[analysis.plate]`: a rigid rectangle in the base frame (base at the origin, its tangent
/// along +x, the spiral curling towards +y).
#[derive(Debug, Clone, Deserialize, Serialize, Default)]
#[serde(deny_unknown_fields)]
pub struct PlateSpec {
    /// Centre of the face, x (length unit).
    pub x: Option<f64>,
    /// Centre of the face, y (length unit).
    pub y: Option<f64>,
    /// Direction of the face's outward normal, deg from +x.
    pub angle: Option<f64>,
    /// Face width (length unit).
    pub width: Option<f64>,
    /// Depth behind the face (length unit; default the width).
    pub thickness: Option<f64>,
    /// Winkler stiffness, force per rod length per penetration (material unit; default
    /// 8 C10 W / H).
    pub stiffness: Option<f64>,
}

/// `[analysis.gravity]`.
#[derive(Debug, Clone, Deserialize, Serialize, Default)]
#[serde(deny_unknown_fields)]
pub struct GravitySpec {
    /// m/s^2 (default 9.81).
    pub g: Option<f64>,
    /// Direction of gravity, deg from the base tangent (default -90).
    pub angle: Option<f64>,
}

/// The analysis of a scene.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Kind {
    /// Quasi-static shape and target pressure.
    Static,
    /// Dynamic rod striking the plate.
    Impact,
}

/// The pressure's rise (impact).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum RiseKind {
    /// Instant.
    Step,
    /// Linear over rise_time.
    Ramp,
    /// First order, time constant rise_time.
    Exponential,
    /// Orifice with coefficient valve.
    Orifice,
}

/// The run settings of the impact analysis (not sweepable).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ImpactSettings {
    /// Rise law.
    pub rise: RiseKind,
    /// Segments.
    pub segments: usize,
    /// Gauss points per strip.
    pub section_points: usize,
    /// Fraction of the stability bound.
    pub courant: f64,
    /// Most steps.
    pub max_steps: u64,
}



/// Every settable scalar of a spiral case, in the scene's units.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpiralParams {
    /// 0 Archimedes, 1 logarithmic, 2 golden.
    pub centreline: f64,
    /// Archimedes a, logarithmic a and b, golden a.
    pub coefficients: [f64; 4],
    /// Start radius.
    pub start_radius: f64,
    /// Arc length.
    pub length: f64,
    /// Top, side, bottom, chamber area, aspect.
    pub section: [f64; 5],
    /// C10, C20 (material unit).
    pub yeoh: [f64; 2],
    /// Pressure (load unit).
    pub pressure: f64,
    /// Target unwinding (deg; NaN: none).
    pub target_angle: f64,
    /// Pressure limit of the target search (load unit).
    pub max_pressure: f64,
    /// Density, damping, rise time, valve, t_max, plate x, y, angle, width, thickness,
    /// stiffness, gravity g, gravity angle ([`KEYS`] 17..; NaN: not given / default).
    pub dynamic: [f64; 13],
}

/// A parsed spiral scene: the model's part.
#[derive(Debug, Clone)]
pub struct SpiralScene {
    /// Length unit (name, m).
    pub unit: (String, f64),
    /// Material unit (name, Pa).
    pub material_unit: (String, f64),
    /// Load unit (name, Pa).
    pub load_unit: (String, f64),
    /// Nodes along the arc.
    pub nodes: usize,
    /// The analysis.
    pub kind: Kind,
    /// Impact settings.
    pub impact: ImpactSettings,
    /// Whether gravity is on.
    pub gravity: bool,
    /// Base values.
    pub base: SpiralParams,
}

/// The settable keys, canonical names.
pub const KEYS: &[&str] = &[
    "spiral.centreline",
    "spiral.archimedes.a",
    "spiral.logarithmic.a",
    "spiral.logarithmic.b",
    "spiral.golden.a",
    "spiral.start_radius",
    "spiral.length",
    "spiral.section.top",
    "spiral.section.side",
    "spiral.section.bottom",
    "spiral.section.chamber_area",
    "spiral.section.aspect",
    "spiral.material.c10",
    "spiral.material.c20",
    "load.pressure",
    "analysis.target_angle",
    "analysis.max_pressure",
    "spiral.material.density",
    "analysis.damping",
    "analysis.rise_time",
    "analysis.valve",
    "analysis.t_max",
    "analysis.plate.x",
    "analysis.plate.y",
    "analysis.plate.angle",
    "analysis.plate.width",
    "analysis.plate.thickness",
    "analysis.plate.stiffness",
    "analysis.gravity.g",
    "analysis.gravity.angle",
];

/// Metrics of an impact scene.
pub const IMPACT_METRICS: &[&str] = &["time_to_impact", "frequency", "peak_force", "tip_speed", "contact_arc", "steps"];

/// Metrics of a spiral scene.
pub const SPIRAL_METRICS: &[&str] = &["unwinding", "tip_x", "tip_y", "rest_turning", "pressure_to_target", "curvature_margin"];

/// The canonical key a user's name stands for (full, without `spiral.`, or the last part).
/// Seed 001's names for the section factors (Table IV): BT, CS, TT.
pub fn canonical_name(name: &str) -> Option<&'static str> {
    match name {
        "BT" => Some("spiral.section.bottom"),
        "CS" => Some("spiral.section.chamber_area"),
        "TT" => Some("spiral.section.top"),
        _ => resolve_key(KEYS, "spiral.", name),
    }
}

const FAMILIES: &[&str] = &["archimedes", "logarithmic", "golden"];

/// Parse and validate a spiral scene's text.
pub fn parse(text: &str, file: &str, stem: &str) -> Result<(SpiralScene, Envelope), SceneError> {
    let sf: SpiralSceneFile = crate::scene::parse_toml(text, file)?;
    let inv = |key: &str, message: String| SceneError::Invalid { file: file.into(), key: key.into(), message };
    if sf.model != "spiral" {
        return Err(inv("model", format!("expected \"spiral\", got \"{}\"", sf.model)));
    }
    let kind = match sf.analysis.kind.as_deref() {
        None | Some("static") => Kind::Static,
        Some("impact") => Kind::Impact,
        Some(k) => return Err(inv("analysis.kind", format!("expected \"static\" or \"impact\", got \"{k}\""))),
    };
    let sp = &sf.spiral;
    let unit = lookup(LENGTH_UNITS, &sp.unit, "length").map_err(|e| inv("spiral.unit", e))?;
    let munit = lookup(PRESSURE_UNITS, &sp.material.unit, "stress").map_err(|e| inv("spiral.material.unit", e))?;
    let lunit = lookup(PRESSURE_UNITS, &sf.load.unit, "pressure").map_err(|e| inv("load.unit", e))?;
    let swept = swept_canonical(&sf.sweep, canonical_name);
    let is_swept = |k: &str| swept.iter().any(|s| s == k);
    let value = |key: &str, v: Option<f64>, default: Option<f64>| -> Result<f64, SceneError> { fixed_or_swept(v, is_swept(key), default).map_err(|m| inv(key, m)) };
    let centreline = match (&sp.centreline, is_swept("spiral.centreline")) {
        (Some(_), true) => return Err(inv("spiral.centreline", "is also a sweep axis; give one or the other".into())),
        (Some(c), false) => FAMILIES.iter().position(|f| f == c).ok_or_else(|| inv("spiral.centreline", format!("unknown centreline `{c}`; expected one of {}", FAMILIES.join(", "))))? as f64,
        (None, true) => f64::NAN,
        (None, false) => return Err(inv("spiral.centreline", "expected archimedes, logarithmic or golden (or a sweep axis over 0, 1, 2)".into())),
    };
    // A family's coefficients are needed where the family can be used.
    let uses = |k: f64| centreline.is_nan() || centreline == k;
    let coef = |c: &Option<Coefficients>, key_a: &str, used: bool| -> Result<f64, SceneError> {
        let a = c.as_ref().and_then(|c| c.a);
        if used { value(key_a, a, None) } else { value(key_a, a, Some(f64::NAN)) }
    };
    let coefficients = [
        coef(&sp.archimedes, "spiral.archimedes.a", uses(0.0))?,
        coef(&sp.logarithmic, "spiral.logarithmic.a", uses(1.0))?,
        if uses(1.0) { value("spiral.logarithmic.b", sp.logarithmic.as_ref().and_then(|c| c.b), None)? } else { value("spiral.logarithmic.b", sp.logarithmic.as_ref().and_then(|c| c.b), Some(f64::NAN))? },
        coef(&sp.golden, "spiral.golden.a", uses(2.0))?,
    ];
    let s = &sp.section;
    let m = &sp.material;
    let a = &sf.analysis;
    let nodes = a.nodes.unwrap_or(129);
    if !(3..=100_001).contains(&nodes) || nodes.is_multiple_of(2) {
        return Err(inv("analysis.nodes", format!("expected an odd number of nodes from 3 to 100001 (Simpson's rule), got {nodes}")));
    }
    let base = SpiralParams {
        centreline,
        coefficients,
        start_radius: value("spiral.start_radius", sp.start_radius, None)?,
        length: value("spiral.length", sp.length, None)?,
        section: [
            value("spiral.section.top", s.top, None)?,
            value("spiral.section.side", s.side, None)?,
            value("spiral.section.bottom", s.bottom, None)?,
            value("spiral.section.chamber_area", s.chamber_area, None)?,
            value("spiral.section.aspect", s.aspect, Some(1.0))?,
        ],
        yeoh: [value("spiral.material.c10", m.c10, None)?, value("spiral.material.c20", m.c20, Some(0.0))?],
        pressure: value("load.pressure", sf.load.pressure, None)?,
        target_angle: value("analysis.target_angle", a.target_angle, Some(f64::NAN))?,
        max_pressure: value("analysis.max_pressure", a.max_pressure, Some(f64::NAN))?,
        dynamic: [f64::NAN; 13],
    };
    let impact = impact_settings(a, kind, &inv)?;
    let mut base = base;
    let (pl, gr) = (a.plate.clone(), a.gravity.clone());
    let gravity = gr.is_some() || is_swept("analysis.gravity.g") || is_swept("analysis.gravity.angle");
    let dynamic = [
        ("spiral.material.density", m.density, Some(1070.0)),
        ("analysis.damping", a.damping, Some(0.0)),
        ("analysis.rise_time", a.rise_time, Some(f64::NAN)),
        ("analysis.valve", a.valve, Some(f64::NAN)),
        ("analysis.t_max", a.t_max, Some(1.0)),
        ("analysis.plate.x", pl.as_ref().and_then(|p| p.x), Some(f64::NAN)),
        ("analysis.plate.y", pl.as_ref().and_then(|p| p.y), Some(f64::NAN)),
        ("analysis.plate.angle", pl.as_ref().and_then(|p| p.angle), Some(f64::NAN)),
        ("analysis.plate.width", pl.as_ref().and_then(|p| p.width), Some(f64::NAN)),
        ("analysis.plate.thickness", pl.as_ref().and_then(|p| p.thickness), Some(f64::NAN)),
        ("analysis.plate.stiffness", pl.as_ref().and_then(|p| p.stiffness), Some(f64::NAN)),
        ("analysis.gravity.g", gr.as_ref().and_then(|g| g.g), Some(if gravity { 9.81 } else { 0.0 })),
        ("analysis.gravity.angle", gr.as_ref().and_then(|g| g.angle), Some(-90.0)),
    ];
    for (i, (key, v, default)) in dynamic.into_iter().enumerate() {
        base.dynamic[i] = value(key, v, default)?;
    }
    if kind == Kind::Impact {
        // What the impact analysis needs, given or swept.
        let need = |key: &str, v: f64, what: &str| -> Result<(), SceneError> { if v.is_nan() && !is_swept(key) { Err(inv(key, format!("the impact analysis needs {what}"))) } else { Ok(()) } };
        need("analysis.plate.x", base.dynamic[5], "the plate's face centre x (length unit)")?;
        need("analysis.plate.y", base.dynamic[6], "the plate's face centre y (length unit)")?;
        need("analysis.plate.angle", base.dynamic[7], "the direction of the plate's outward normal (deg)")?;
        need("analysis.plate.width", base.dynamic[8], "the plate's width (length unit)")?;
        match impact.rise {
            RiseKind::Ramp | RiseKind::Exponential => need("analysis.rise_time", base.dynamic[2], "rise_time (s) for this rise")?,
            RiseKind::Orifice => need("analysis.valve", base.dynamic[3], "valve (the orifice coefficient, (load unit)^(1/2)/s)")?,
            RiseKind::Step => {}
        }
        if !base.target_angle.is_nan() || is_swept("analysis.target_angle") {
            return Err(inv("analysis.target_angle", "belongs to the static analysis (kind = \"static\")".into()));
        }
    } else {
        for (k, v) in [("analysis.plate", pl.is_some()), ("analysis.rise", a.rise.is_some()), ("analysis.segments", a.segments.is_some()), ("analysis.damping", a.damping.is_some()), ("analysis.valve", a.valve.is_some()), ("analysis.rise_time", a.rise_time.is_some()), ("analysis.t_max", a.t_max.is_some())] {
            if v {
                return Err(inv(k, "belongs to the impact analysis (kind = \"impact\")".into()));
            }
        }
    }
    if (!base.target_angle.is_nan() || is_swept("analysis.target_angle")) && base.max_pressure.is_nan() && !is_swept("analysis.max_pressure") {
        return Err(inv("analysis.max_pressure", "a target_angle needs the upper end of the pressure search (max_pressure, in the load unit)".into()));
    }
    let scene = SpiralScene { unit: (sp.unit.clone(), unit), material_unit: (m.unit.clone(), munit), load_unit: (sf.load.unit.clone(), lunit), nodes, kind, impact, gravity, base };
    check(&scene.base, true).map_err(|(k, msg)| inv(&k, msg))?;
    if sf.run.chunk == Some(0) {
        return Err(inv("run.chunk", "expected at least 1 case per chunk".into()));
    }
    let common = sf.output.common(if kind == Kind::Impact { "peak_force" } else { "unwinding" });
    let env = Envelope::new(text, file, stem, sf.name.clone(), sf.description.clone(), sf.sweep.clone(), common, sf.run.clone())?;
    Ok((scene, env))
}

/// Check the values of a case (with `skip_nan`, values an axis sets are skipped): the key path
/// and what was expected.
pub fn check(p: &SpiralParams, skip_nan: bool) -> Result<(), (String, String)> {
    let refuse = |v: f64, ok: bool| !(skip_nan && v.is_nan() || ok);
    let err = |k: &str, m: String| Err((k.to_string(), m));
    if refuse(p.centreline, [0.0, 1.0, 2.0].contains(&p.centreline)) {
        return err("spiral.centreline", format!("expected 0 (Archimedes), 1 (logarithmic) or 2 (golden), got {}", p.centreline));
    }
    let used = |k: f64| p.centreline.is_nan() || p.centreline == k;
    for (i, key, fam) in [(0, "spiral.archimedes.a", 0.0), (1, "spiral.logarithmic.a", 1.0), (2, "spiral.logarithmic.b", 1.0), (3, "spiral.golden.a", 2.0)] {
        let v = p.coefficients[i];
        if used(fam) && refuse(v, v > 0.0 && v.is_finite()) {
            return err(key, format!("expected a positive coefficient, got {v:?}"));
        }
    }
    let positive = [
        ("spiral.start_radius", p.start_radius),
        ("spiral.length", p.length),
        ("spiral.section.top", p.section[0]),
        ("spiral.section.side", p.section[1]),
        ("spiral.section.bottom", p.section[2]),
        ("spiral.section.chamber_area", p.section[3]),
        ("spiral.section.aspect", p.section[4]),
        ("spiral.material.c10", p.yeoh[0]),
    ];
    for (k, v) in positive {
        if refuse(v, v > 0.0 && v.is_finite()) {
            return err(k, format!("expected a positive number, got {v:?}"));
        }
    }
    if refuse(p.yeoh[1], p.yeoh[1].is_finite()) {
        return err("spiral.material.c20", format!("expected a finite number, got {:?}", p.yeoh[1]));
    }
    if refuse(p.pressure, p.pressure.is_finite()) {
        return err("load.pressure", format!("expected a finite pressure, got {:?}", p.pressure));
    }
    if !(p.target_angle.is_nan() || p.target_angle > 0.0 && p.target_angle.is_finite()) {
        return err("analysis.target_angle", format!("expected a positive unwinding in degrees, got {:?}", p.target_angle));
    }
    if !(p.max_pressure.is_nan() || p.max_pressure > 0.0 && p.max_pressure.is_finite()) {
        return err("analysis.max_pressure", format!("expected a positive pressure, got {:?}", p.max_pressure));
    }
    // The impact keys: NaN stands for "not given" where a default or no use applies.
    let d = &p.dynamic;
    type Rule = (usize, &'static str, fn(f64) -> bool);
    let rules: [Rule; 13] = [
        (0, "a positive density (kg/m^3)", |v| v > 0.0),
        (1, "a damping of at least 0 (1/s)", |v| v >= 0.0),
        (2, "a positive rise time (s)", |v| v > 0.0),
        (3, "a positive valve coefficient", |v| v > 0.0),
        (4, "a positive end time (s)", |v| v > 0.0),
        (5, "a finite x", |_| true),
        (6, "a finite y", |_| true),
        (7, "a finite angle (deg)", |_| true),
        (8, "a positive width", |v| v > 0.0),
        (9, "a positive thickness", |v| v > 0.0),
        (10, "a positive stiffness", |v| v > 0.0),
        (11, "a gravity of at least 0 (m/s^2)", |v| v >= 0.0),
        (12, "a finite angle (deg)", |_| true),
    ];
    for (i, what, ok) in rules {
        let v = d[i];
        if !v.is_nan() && (!v.is_finite() || !ok(v)) {
            return err(KEYS[17 + i], format!("expected {what}, got {v}"));
        }
    }
    Ok(())
}

/// The impact settings of `[analysis]` (defaults where the analysis is static).
fn impact_settings(a: &AnalysisSpec, kind: Kind, inv: &dyn Fn(&str, String) -> SceneError) -> Result<ImpactSettings, SceneError> {
    let rise = match a.rise.as_deref() {
        None if kind == Kind::Impact => return Err(inv("analysis.rise", "the impact analysis needs the pressure's rise: \"step\", \"ramp\", \"exponential\" or \"orifice\"".into())),
        None | Some("step") => RiseKind::Step,
        Some("ramp") => RiseKind::Ramp,
        Some("exponential") => RiseKind::Exponential,
        Some("orifice") => RiseKind::Orifice,
        Some(r) => return Err(inv("analysis.rise", format!("expected \"step\", \"ramp\", \"exponential\" or \"orifice\", got \"{r}\""))),
    };
    let segments = a.segments.unwrap_or(16);
    if !(2..=MAX_SEGMENTS).contains(&segments) {
        return Err(inv("analysis.segments", format!("expected 2 to {MAX_SEGMENTS} segments, got {segments}")));
    }
    let section_points = a.section_points.unwrap_or(4);
    if !(1..=crate::ode::quadrature::MAX_QUADRATURE).contains(&section_points) {
        return Err(inv("analysis.section_points", format!("expected 1 to {} Gauss points per strip, got {section_points}", crate::ode::quadrature::MAX_QUADRATURE)));
    }
    let courant = a.courant.unwrap_or(0.7);
    if !(courant > 0.0 && courant <= 1.0) {
        return Err(inv("analysis.courant", format!("expected a fraction of the stability bound in (0, 1], got {courant}")));
    }
    let max_steps = a.max_steps.unwrap_or(10_000_000);
    if max_steps == 0 || max_steps > u32::MAX as u64 {
        return Err(inv("analysis.max_steps", format!("expected 1 to {} steps, got {max_steps}", u32::MAX)));
    }
    Ok(ImpactSettings { rise, segments, section_points, courant, max_steps })
}

/// Most rod segments.
pub const MAX_SEGMENTS: usize = 256;
