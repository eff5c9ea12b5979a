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
}

/// `[analysis]`.
#[derive(Debug, Clone, Deserialize, Serialize, Default)]
#[serde(deny_unknown_fields)]
pub struct AnalysisSpec {
    /// "static" (the only analysis so far).
    pub kind: Option<String>,
    /// Unwinding (deg) whose pressure is wanted.
    pub target_angle: Option<f64>,
    /// Upper end of that search, in the load unit.
    pub max_pressure: Option<f64>,
    /// Nodes along the arc (odd).
    pub nodes: Option<usize>,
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
];

/// Metrics of a spiral scene.
pub const SPIRAL_METRICS: &[&str] = &["unwinding", "tip_x", "tip_y", "rest_turning", "pressure_to_target", "curvature_margin"];

/// The canonical key a user's name stands for (full, without `spiral.`, or the last part).
pub fn canonical_name(name: &str) -> Option<&'static str> {
    resolve_key(KEYS, "spiral.", name)
}

const FAMILIES: &[&str] = &["archimedes", "logarithmic", "golden"];

/// Parse and validate a spiral scene's text.
pub fn parse(text: &str, file: &str, stem: &str) -> Result<(SpiralScene, Envelope), SceneError> {
    let sf: SpiralSceneFile = crate::scene::parse_toml(text, file)?;
    let inv = |key: &str, message: String| SceneError::Invalid { file: file.into(), key: key.into(), message };
    if sf.model != "spiral" {
        return Err(inv("model", format!("expected \"spiral\", got \"{}\"", sf.model)));
    }
    if let Some(k) = &sf.analysis.kind {
        if k != "static" {
            return Err(inv("analysis.kind", format!("expected \"static\" (the impact analysis is not implemented yet), got \"{k}\"")));
        }
    }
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
    };
    if (!base.target_angle.is_nan() || is_swept("analysis.target_angle")) && base.max_pressure.is_nan() && !is_swept("analysis.max_pressure") {
        return Err(inv("analysis.max_pressure", "a target_angle needs the upper end of the pressure search (max_pressure, in the load unit)".into()));
    }
    let scene = SpiralScene { unit: (sp.unit.clone(), unit), material_unit: (m.unit.clone(), munit), load_unit: (sf.load.unit.clone(), lunit), nodes, base };
    check(&scene.base, true).map_err(|(k, msg)| inv(&k, msg))?;
    if sf.run.chunk == Some(0) {
        return Err(inv("run.chunk", "expected at least 1 case per chunk".into()));
    }
    let common = sf.output.common("unwinding");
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
            return err(key, format!("expected a positive coefficient, got {v}"));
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
            return err(k, format!("expected a positive number, got {v}"));
        }
    }
    if refuse(p.yeoh[1], p.yeoh[1].is_finite()) {
        return err("spiral.material.c20", format!("expected a finite number, got {}", p.yeoh[1]));
    }
    if refuse(p.pressure, p.pressure.is_finite()) {
        return err("load.pressure", format!("expected a finite pressure, got {}", p.pressure));
    }
    if !(p.target_angle.is_nan() || p.target_angle > 0.0 && p.target_angle.is_finite()) {
        return err("analysis.target_angle", format!("expected a positive unwinding in degrees, got {}", p.target_angle));
    }
    if !(p.max_pressure.is_nan() || p.max_pressure > 0.0 && p.max_pressure.is_finite()) {
        return err("analysis.max_pressure", format!("expected a positive pressure, got {}", p.max_pressure));
    }
    Ok(())
}
