//! Tube scenes (`model = "tube"`, seed 002): the channel, wall, length, Yeoh material, the
//! optional fibre and the pressure; every scalar is a sweep axis or a design factor.
//!
//! ```toml
//! model = "tube"
//! [tube]
//! unit = "mm"                 # lengths (m, cm, mm, in)
//! inner_radius = 6.5          # or channel = { shape = "hexagon", area = 132.665 }
//! wall = 5.0                  # thinnest point; outer = "circumscribed" (default) | "offset"
//! length = 100.0
//! [tube.material]             # Yeoh; c30 optional
//! c10 = 0.11
//! c20 = 0.02
//! unit = "MPa"
//! [tube.fibre]                # omit for a bare tube
//! winding_angle = 9.0         # deg from the cross-section plane, or angle_from_axis = 81.0
//! families = 1                # 1: one helix (twists), 2: balanced +-alpha (no twist)
//! hand = "right"              # of a single helix: "right" | "left"
//! diameter = 0.5              # for the pitch and gap columns
//! [load]
//! pressure = 60.0
//! unit = "kPa"
//! ```

use super::geometry::{self, Outer, MAX_SIDES};
use crate::error::SceneError;
use crate::scene::units::{lookup, LENGTH_UNITS, PRESSURE_UNITS};
use crate::scene::{fixed_or_swept, resolve_key, swept_canonical, CaseOutputSpec, Envelope, LoadSpec, RunSpec, SweepSpec};
use serde::{Deserialize, Serialize};

/// The TOML schema of a tube scene.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct TubeSceneFile {
    /// Must be "tube".
    pub model: String,
    /// Scene name (default: file stem).
    pub name: Option<String>,
    /// Free text.
    pub description: Option<String>,
    /// The actuator.
    pub tube: TubeSpec,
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

/// `[tube]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct TubeSpec {
    /// Length unit of radii, wall, length, fibre diameter and the length outputs.
    pub unit: String,
    /// Circular channel radius (exclusive with `channel`).
    pub inner_radius: Option<f64>,
    /// A channel by shape and area (exclusive with `inner_radius`).
    pub channel: Option<ChannelSpec>,
    /// Wall thickness (a polygon's thinnest point).
    pub wall: Option<f64>,
    /// Reading of a polygon's outer surface.
    pub outer: Option<Outer>,
    /// Channel length.
    pub length: Option<f64>,
    /// Yeoh coefficients.
    pub material: MaterialSpec,
    /// The fibre (absent: a bare tube).
    pub fibre: Option<FibreSpec>,
}

/// `channel = { shape = "...", area = ... }` (or `sides = n`).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ChannelSpec {
    /// circle, triangle, square, pentagon or hexagon.
    pub shape: Option<String>,
    /// Number of sides (0: circle; 3..=12).
    pub sides: Option<f64>,
    /// Area in the length unit squared.
    pub area: Option<f64>,
}

/// `[tube.material]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialSpec {
    /// C10.
    pub c10: Option<f64>,
    /// C20.
    pub c20: Option<f64>,
    /// C30 (default 0).
    pub c30: Option<f64>,
    /// Stress unit.
    pub unit: String,
}

/// `[tube.fibre]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct FibreSpec {
    /// Degrees from the cross-section plane (seed 002's convention).
    pub winding_angle: Option<f64>,
    /// Degrees from the axis (90 - winding_angle).
    pub angle_from_axis: Option<f64>,
    /// 1 or 2.
    pub families: Option<f64>,
    /// "right" or "left".
    pub hand: Option<String>,
    /// Fibre diameter (length unit; default 0).
    pub diameter: Option<f64>,
}



/// Every settable scalar of a tube case, in the scene's units.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TubeParams {
    /// Channel area S (length unit^2).
    pub area: f64,
    /// Sides of the channel (0: circle).
    pub sides: f64,
    /// Wall thickness t.
    pub wall: f64,
    /// Channel length L.
    pub length: f64,
    /// C10, C20, C30 (material unit).
    pub yeoh: [f64; 3],
    /// Whether there is a fibre.
    pub fibre: bool,
    /// Winding angle from the cross-section plane (deg).
    pub winding_angle: f64,
    /// Fibre families (1 or 2).
    pub families: f64,
    /// +1 right-handed, -1 left-handed.
    pub hand: f64,
    /// Fibre diameter.
    pub diameter: f64,
    /// Pressure (load unit).
    pub pressure: f64,
}

/// A parsed tube scene: the model's part.
#[derive(Debug, Clone)]
pub struct TubeScene {
    /// Length unit name and its value in m.
    pub unit: (String, f64),
    /// Stress unit of the material.
    pub material_unit: (String, f64),
    /// Pressure unit.
    pub load_unit: (String, f64),
    /// Outer-surface reading.
    pub outer: Outer,
    /// Base values.
    pub base: TubeParams,
    /// Whether the channel was given as `inner_radius` (a circle).
    pub by_radius: bool,
}

/// Largest tube sweep (the GPU indexes cases with u32).
pub const MAX_TUBE_CASES: u64 = u32::MAX as u64;

/// Metrics of a tube scene.
pub const TUBE_METRICS: &[&str] = &["elongation", "twist", "radial_expansion", "lz", "a", "b", "pitch", "gap_ratio", "residual", "iterations"];

/// Parse and validate a tube scene's text.
pub fn parse(text: &str, file: &str, stem: &str) -> Result<(TubeScene, Envelope), SceneError> {
    let sf: TubeSceneFile = crate::scene::parse_toml(text, file)?;
    let inv = |key: &str, message: String| SceneError::Invalid { file: file.into(), key: key.into(), message };
    if sf.model != "tube" {
        return Err(inv("model", format!("expected \"tube\", got \"{}\"", sf.model)));
    }
    let t = &sf.tube;
    let unit = lookup(LENGTH_UNITS, &t.unit, "length").map_err(|e| inv("tube.unit", e))?;
    let m = &t.material;
    let munit = lookup(PRESSURE_UNITS, &m.unit, "stress").map_err(|e| inv("tube.material.unit", e))?;
    let lunit = lookup(PRESSURE_UNITS, &sf.load.unit, "pressure").map_err(|e| inv("load.unit", e))?;
    let swept = swept_canonical(&sf.sweep, canonical_name);
    let is_swept = |k: &str| swept.iter().any(|s| s == k);
    // A value given in the file, or NaN where an axis sets it; neither is an error.
    let value = |key: &str, v: Option<f64>, default: Option<f64>| -> Result<f64, SceneError> { fixed_or_swept(v, is_swept(key), default).map_err(|m| inv(key, m)) };
    // The channel: a circle by radius, or a shape (or side count) and an area.
    let (area, sides, by_radius) = match (&t.inner_radius, &t.channel) {
        (Some(_), Some(_)) => return Err(inv("tube.channel", "give `inner_radius` or `channel`, not both".into())),
        (r, None) => {
            if is_swept("tube.channel.area") || is_swept("tube.channel.sides") {
                if r.is_some() {
                    return Err(inv("tube.inner_radius", "a sweep over the channel's area or sides needs `channel = { shape = ..., area = ... }`, not `inner_radius`".into()));
                }
                let sides = if is_swept("tube.channel.sides") { f64::NAN } else { 0.0 };
                let area = if is_swept("tube.channel.area") { f64::NAN } else { return Err(inv("tube.channel", "expected `channel = { area = ... }` beside a sweep over its sides".into())) };
                (area, sides, false)
            } else {
                let r = value("tube.inner_radius", *r, None)?;
                (std::f64::consts::PI * r * r, 0.0, true)
            }
        }
        (None, Some(c)) => {
            let sides = match (&c.shape, c.sides) {
                (Some(_), Some(_)) => return Err(inv("tube.channel", "give `shape` or `sides`, not both".into())),
                (Some(s), None) => {
                    if is_swept("tube.channel.sides") {
                        return Err(inv("tube.channel.shape", "is also a sweep axis (tube.channel.sides); give one or the other".into()));
                    }
                    geometry::sides_of(s).ok_or_else(|| inv("tube.channel.shape", format!("unknown shape `{s}`; expected one of {}", geometry::SHAPES.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", "))))? as f64
                }
                (None, s) => value("tube.channel.sides", s, Some(0.0))?,
            };
            (value("tube.channel.area", c.area, None)?, sides, false)
        }
    };
    let fibre = t.fibre.is_some();
    let f = t.fibre.clone().unwrap_or(FibreSpec { winding_angle: None, angle_from_axis: None, families: None, hand: None, diameter: None });
    if !fibre {
        if let Some(k) = swept.iter().find(|k| k.starts_with("tube.fibre.")) {
            return Err(inv(k, "the scene has no [tube.fibre] section (a bare tube); add one to sweep the fibre".into()));
        }
    }
    let winding_angle = if !fibre {
        f64::NAN
    } else {
        match (f.winding_angle, f.angle_from_axis) {
            (Some(_), Some(_)) => return Err(inv("tube.fibre", "give `winding_angle` or `angle_from_axis`, not both".into())),
            (None, Some(a)) => {
                if is_swept("tube.fibre.winding_angle") {
                    return Err(inv("tube.fibre.angle_from_axis", "the winding angle is also a sweep axis; give one or the other".into()));
                }
                90.0 - value("tube.fibre.angle_from_axis", Some(a), None)?
            }
            (w, None) if is_swept("tube.fibre.angle_from_axis") => {
                if w.is_some() {
                    return Err(inv("tube.fibre.winding_angle", "the angle from the axis is also a sweep axis; give one or the other".into()));
                }
                f64::NAN
            }
            (w, None) => value("tube.fibre.winding_angle", w, None)?,
        }
    };
    let hand = match f.hand.as_deref() {
        None | Some("right") => 1.0,
        Some("left") => -1.0,
        Some(h) => return Err(inv("tube.fibre.hand", format!("expected \"right\" or \"left\", got \"{h}\""))),
    };
    let base = TubeParams {
        area,
        sides,
        wall: value("tube.wall", t.wall, None)?,
        length: value("tube.length", t.length, None)?,
        yeoh: [value("tube.material.c10", m.c10, None)?, value("tube.material.c20", m.c20, Some(0.0))?, value("tube.material.c30", m.c30, Some(0.0))?],
        fibre,
        winding_angle,
        families: if fibre { value("tube.fibre.families", f.families, Some(1.0))? } else { 1.0 },
        hand,
        diameter: if fibre { value("tube.fibre.diameter", f.diameter, Some(0.0))? } else { 0.0 },
        pressure: value("load.pressure", sf.load.pressure, None)?,
    };
    let scene = TubeScene { unit: (t.unit.clone(), unit), material_unit: (m.unit.clone(), munit), load_unit: (sf.load.unit.clone(), lunit), outer: t.outer.unwrap_or(Outer::Circumscribed), base, by_radius };
    // Every fixed value is checked now (NaN: an axis sets it, checked with the axis).
    validate_fixed(&scene.base).map_err(|(k, msg)| inv(&k, msg))?;
    if sf.run.chunk == Some(0) {
        return Err(inv("run.chunk", "expected at least 1 case per chunk".into()));
    }
    let common = sf.output.common("elongation");
    let env = Envelope::new(text, file, stem, sf.name.clone(), sf.description.clone(), sf.sweep.clone(), common, sf.run.clone())?;
    Ok((scene, env))
}

/// The canonical dotted name of a key as a user may write it (`pressure`, `load.pressure`,
/// `winding_angle`, `tube.fibre.winding_angle`, `c10`, ...).
pub fn canonical_name(name: &str) -> Option<&'static str> {
    const KEYS: &[&str] = &[
        "tube.inner_radius",
        "tube.channel.area",
        "tube.channel.sides",
        "tube.wall",
        "tube.length",
        "tube.material.c10",
        "tube.material.c20",
        "tube.material.c30",
        "tube.fibre.winding_angle",
        "tube.fibre.angle_from_axis",
        "tube.fibre.families",
        "tube.fibre.diameter",
        "load.pressure",
    ];
    resolve_key(KEYS, "tube.", name)
}

/// Check the fixed values of a case (NaN values are set by axes and skipped): the key path
/// and what was expected.
pub fn validate_fixed(p: &TubeParams) -> Result<(), (String, String)> {
    check(p, true)
}

/// Check every value of a case.
pub fn validate(p: &TubeParams) -> Result<(), (String, String)> {
    check(p, false)
}

fn check(p: &TubeParams, skip_nan: bool) -> Result<(), (String, String)> {
    // A value is refused when it is checked (not an axis's NaN) and not `ok`.
    let refuse = |v: f64, ok: bool| !(skip_nan && v.is_nan() || ok);
    let err = |k: &str, m: String| Err((k.to_string(), m));
    for (k, v) in [("tube.channel.area", p.area), ("tube.wall", p.wall), ("tube.length", p.length)] {
        if refuse(v, v > 0.0 && v.is_finite()) {
            return err(k, format!("expected a positive number, got {v}"));
        }
    }
    if refuse(p.sides, p.sides == 0.0 || (p.sides >= 3.0 && p.sides <= MAX_SIDES as f64 && p.sides.fract() == 0.0)) {
        return err("tube.channel.sides", format!("expected 0 (a circle) or a whole number of sides from 3 to {MAX_SIDES}, got {}", p.sides));
    }
    if refuse(p.yeoh[0], p.yeoh[0] > 0.0 && p.yeoh[0].is_finite()) {
        return err("tube.material.c10", format!("expected C10 > 0 (the small-strain shear modulus is 2 C10), got {}", p.yeoh[0]));
    }
    for (k, v) in [("tube.material.c20", p.yeoh[1]), ("tube.material.c30", p.yeoh[2])] {
        if refuse(v, v.is_finite()) {
            return err(k, format!("expected a finite number, got {v}"));
        }
    }
    if p.fibre {
        if refuse(p.winding_angle, (0.0..90.0).contains(&p.winding_angle)) {
            return err(
                "tube.fibre.winding_angle",
                format!("expected a winding angle in [0, 90) degrees from the cross-section plane (0: hoop; 90, an axial fibre, locks the length and is not modelled), got {}", p.winding_angle),
            );
        }
        if refuse(p.families, p.families == 1.0 || p.families == 2.0) {
            return err("tube.fibre.families", format!("expected 1 (one helix) or 2 (balanced +-alpha), got {}", p.families));
        }
        if refuse(p.diameter, p.diameter >= 0.0 && p.diameter.is_finite()) {
            return err("tube.fibre.diameter", format!("expected a diameter >= 0, got {}", p.diameter));
        }
    }
    if refuse(p.pressure, p.pressure.is_finite()) {
        return err("load.pressure", format!("expected a finite pressure, got {}", p.pressure));
    }
    Ok(())
}
