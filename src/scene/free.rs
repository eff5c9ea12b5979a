//! FREE wrap-angle scenes (`model = "free"`, seed 000 section II-D, Table I): the geometry of
//! one FREE, the design targets of eq. 18-20, sweep axes over the wrap angles and the volume
//! coefficient, and the outputs (best k designs, 2-D slices, optionally every case).
//!
//! ```toml
//! model = "free"
//! [free]
//! unit = "mm"          # length unit of radius, length and the helix-radius target (required)
//! radius = 5.0
//! length = 300.0
//! volume = 1.30
//! gamma = -14.0        # fixed angles in degrees; an angle may instead be a sweep axis
//! [target]
//! tube_diameter = 19.0 # R^ = D / 2 (or helix_radius = 9.5)
//! [[sweep.axes]]
//! key = "alpha"
//! start = -90.0
//! stop = 90.0
//! step = 1.0
//! ```

use super::schema::{AxisSpec, SliceSpec};
use super::{axis_len, axis_values, check_slices, line_col, sha256_hex};
use crate::error::SceneError;
use crate::model::free::Objective;
use serde::{Deserialize, Serialize};

/// The TOML schema of a FREE scene.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct FreeSceneFile {
    /// Must be "free".
    pub model: String,
    /// Scene name (default: file stem).
    pub name: Option<String>,
    /// Free text.
    pub description: Option<String>,
    /// Geometry and fixed values.
    pub free: FreeSpec,
    /// Design targets (eq. 19).
    #[serde(default)]
    pub target: TargetSpec,
    /// Weights (eq. 18, 20).
    #[serde(default)]
    pub cost: CostSpec,
    /// Sweep axes.
    pub sweep: Option<FreeSweepSpec>,
    /// Outputs.
    #[serde(default)]
    pub output: FreeOutputSpec,
}

/// Geometry of the FREE and the values of unswept quantities.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct FreeSpec {
    /// Length unit of `radius`, `length`, `target.helix_radius`, `target.tube_diameter` and
    /// of the outputs rho and R: m, cm, mm or in. The cost mixes R with the dimensionless
    /// lambda_x and delta, so the unit changes the optimum (MODEL-NOTES: Table II needs mm).
    pub unit: String,
    /// Rest radius r (Table I: 5 mm).
    pub radius: f64,
    /// Rest length L (Table I: 300 mm).
    pub length: f64,
    /// Volume coefficient V (seed: 1.30), >= 1.
    pub volume: Option<f64>,
    /// Wrap angle alpha in degrees, [-90, 90].
    pub alpha: Option<f64>,
    /// Wrap angle beta in degrees.
    pub beta: Option<f64>,
    /// Wrap angle gamma of the third (spiral) fiber in degrees; absent: a two-fiber FREE
    /// (kinematics only, no spiral outputs and no cost).
    pub gamma: Option<f64>,
}

/// Design targets (eq. 19); defaults are Table I's.
#[derive(Debug, Clone, Deserialize, Serialize, Default)]
#[serde(deny_unknown_fields)]
pub struct TargetSpec {
    /// R^ in the scene's length unit.
    pub helix_radius: Option<f64>,
    /// Tube diameter D: R^ = D / 2 (Table I).
    pub tube_diameter: Option<f64>,
    /// lambda_x^ (default 1).
    pub lambda_x: Option<f64>,
    /// delta^ in rad (default 0).
    pub twist: Option<f64>,
}

/// Q of eq. 18: three numbers (the diagonal) or three rows (symmetric, positive semidefinite).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(untagged)]
pub enum QSpec {
    /// Diagonal.
    Diagonal([f64; 3]),
    /// Full matrix, rows.
    Full([[f64; 3]; 3]),
}

/// Cost weights.
#[derive(Debug, Clone, Deserialize, Serialize, Default)]
#[serde(deny_unknown_fields)]
pub struct CostSpec {
    /// Q (default identity, eq. 20).
    pub q: Option<QSpec>,
}

/// Sweep axes of a FREE scene: keys alpha, beta, gamma (degrees) and volume.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct FreeSweepSpec {
    /// Axes; the first varies slowest.
    pub axes: Vec<AxisSpec>,
    /// Refuse sweeps with more cases than this (default and at most 2^32 - 1).
    pub max_cases: Option<u64>,
}

/// Outputs of a FREE scene.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct FreeOutputSpec {
    /// Output folder (default out/<name>/).
    pub dir: Option<String>,
    /// Number of best designs written to best.csv (default 10 with a gamma fiber; ranking
    /// needs the cost, so 0 without one).
    pub best: Option<usize>,
    /// Also write results.csv with every case (default false: 5.9 M rows are 0.9 GB).
    #[serde(default)]
    pub all: bool,
    /// Metrics of the slice heatmaps (default cost, helix_radius, lambda_x, twist).
    pub heatmaps: Option<Vec<String>>,
    /// 2-D slices written as tidy tables and heatmaps; default: the first two axes at the
    /// best case's values of the others.
    #[serde(default)]
    pub slices: Vec<SliceSpec>,
}

impl Default for FreeOutputSpec {
    fn default() -> Self {
        FreeOutputSpec { dir: None, best: None, all: false, heatmaps: None, slices: vec![] }
    }
}

/// A swept or fixed quantity of a FREE case.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Slot {
    /// alpha (deg).
    Alpha = 0,
    /// beta (deg).
    Beta = 1,
    /// gamma (deg).
    Gamma = 2,
    /// Volume coefficient.
    Volume = 3,
}

impl Slot {
    /// All slots in order.
    pub const ALL: [Slot; 4] = [Slot::Alpha, Slot::Beta, Slot::Gamma, Slot::Volume];
    /// Key name.
    pub fn name(self) -> &'static str {
        ["alpha", "beta", "gamma", "volume"][self as usize]
    }
    /// Unit of the values.
    pub fn unit(self) -> &'static str {
        ["deg", "deg", "deg", "-"][self as usize]
    }
    fn parse(key: &str) -> Option<Slot> {
        let k = key.strip_prefix("free.").unwrap_or(key);
        Slot::ALL.into_iter().find(|s| s.name() == k)
    }
}

/// One axis of a FREE sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FreeAxis {
    /// Key as written.
    pub name: String,
    /// Quantity.
    pub slot: Slot,
    /// Values.
    pub values: Vec<f64>,
}

/// Metrics a FREE slice heatmap can show.
pub const FREE_METRICS: &[&str] = &["cost", "helix_radius", "lambda_x", "twist", "lambda1", "lambda2", "rho", "helix_angle"];

/// A parsed, validated FREE scene.
#[derive(Debug, Clone)]
pub struct FreeScene {
    /// Name.
    pub name: String,
    /// Source file.
    pub source: String,
    /// SHA-256 of the text.
    pub hash: String,
    /// Description.
    pub description: String,
    /// Length unit.
    pub unit: String,
    /// r.
    pub radius: f64,
    /// L.
    pub length: f64,
    /// Fixed values per slot (NaN: gamma absent). Swept slots keep their axis.
    pub fixed: [f64; 4],
    /// Whether a gamma fiber is present (spiral outputs and cost).
    pub spiral: bool,
    /// Targets and Q.
    pub objective: Objective<f64>,
    /// Axes; the first varies slowest (row-major, the last axis fastest).
    pub axes: Vec<FreeAxis>,
    /// Outputs.
    pub output: FreeOutputSpec,
    /// Heatmap metrics.
    pub heatmaps: Vec<String>,
    /// Number of best designs to report.
    pub best: usize,
}

/// Largest FREE sweep (the GPU indexes cases with u32).
pub const MAX_FREE_CASES: u64 = u32::MAX as u64;

const LENGTH_UNITS: &[(&str, f64)] = &[("m", 1.0), ("cm", 1e-2), ("mm", 1e-3), ("in", 0.0254)];

impl FreeScene {
    /// Parse and validate a FREE scene's text.
    pub fn from_str(text: &str, file: &str, stem: &str) -> Result<FreeScene, SceneError> {
        let sf: FreeSceneFile = toml::from_str(text).map_err(|e| {
            let (line, column) = e.span().map(|s| line_col(text, s.start)).unwrap_or((1, 1));
            SceneError::Parse { file: file.into(), line, column, message: e.message().trim().to_string() }
        })?;
        let inv = |key: &str, message: String| SceneError::Invalid { file: file.into(), key: key.into(), message };
        if sf.model != "free" {
            return Err(inv("model", format!("expected \"free\", got \"{}\"", sf.model)));
        }
        let f = &sf.free;
        if !LENGTH_UNITS.iter().any(|(n, _)| *n == f.unit) {
            return Err(inv(
                "free.unit",
                format!("unknown length unit `{}`; expected one of {}", f.unit, LENGTH_UNITS.iter().map(|(n, _)| *n).collect::<Vec<_>>().join(", ")),
            ));
        }
        for (k, v) in [("free.radius", f.radius), ("free.length", f.length)] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(inv(k, format!("expected a positive length, got {v}")));
            }
        }
        // Axes: size first, without expanding.
        let mut axes: Vec<FreeAxis> = vec![];
        if let Some(sw) = &sf.sweep {
            let mut cases: u64 = 1;
            for (ai, a) in sw.axes.iter().enumerate() {
                let p = format!("sweep.axes[{}]", ai + 1);
                let len = axis_len(a).map_err(|(k, m)| inv(&format!("{p}.{k}"), m))?;
                cases = cases.saturating_mul(len);
            }
            let limit = sw.max_cases.unwrap_or(MAX_FREE_CASES).min(MAX_FREE_CASES);
            if cases > limit {
                return Err(inv(
                    "sweep.axes",
                    format!(
                        "the sweep has {cases} cases, more than the {limit} {}; use fewer values or split it",
                        if sw.max_cases.is_some_and(|m| m < MAX_FREE_CASES) { "allowed by sweep.max_cases" } else { "a FREE sweep can index" }
                    ),
                ));
            }
            for (ai, a) in sw.axes.iter().enumerate() {
                let p = format!("sweep.axes[{}]", ai + 1);
                let slot = Slot::parse(&a.key).ok_or_else(|| inv(&format!("{p}.key"), format!("unknown key `{}`; expected alpha, beta, gamma or volume", a.key)))?;
                if let Some(x) = axes.iter().find(|x| x.slot == slot) {
                    return Err(inv(&format!("{p}.key"), format!("`{}` is already swept by the axis `{}`", a.key, x.name)));
                }
                let values = axis_values(a).map_err(|(k, m)| inv(&format!("{p}.{k}"), m))?;
                for (vi, v) in values.iter().enumerate() {
                    check_value(slot, *v).map_err(|m| inv(&format!("{p} value {} ({v})", vi + 1), m))?;
                }
                axes.push(FreeAxis { name: a.key.clone(), slot, values });
            }
        }
        let swept = |s: Slot| axes.iter().any(|a| a.slot == s);
        let given = [f.alpha, f.beta, f.gamma, f.volume];
        let mut fixed = [f64::NAN; 4];
        for s in Slot::ALL {
            let key = format!("free.{}", s.name());
            match (given[s as usize], swept(s)) {
                (Some(_), true) => return Err(inv(&key, format!("`{}` is also a sweep axis; give one or the other", s.name()))),
                (Some(v), false) => {
                    check_value(s, v).map_err(|m| inv(&key, m))?;
                    fixed[s as usize] = v;
                }
                (None, false) if s != Slot::Gamma => {
                    return Err(inv(&key, format!("expected a value for `{}` or a sweep axis over it", s.name())));
                }
                _ => {}
            }
        }
        let spiral = f.gamma.is_some() || swept(Slot::Gamma);
        let t = &sf.target;
        let helix_radius = match (t.helix_radius, t.tube_diameter) {
            (Some(_), Some(_)) => return Err(inv("target", "give `helix_radius` or `tube_diameter`, not both".into())),
            (Some(r), None) => r,
            (None, Some(d)) => d / 2.0,
            (None, None) => f.radius * 19.0 / 10.0, // Table I: D = 19 mm for r = 5 mm
        };
        if !(helix_radius >= 0.0 && helix_radius.is_finite()) {
            return Err(inv("target.helix_radius", format!("expected a length >= 0, got {helix_radius}")));
        }
        let lambda_x = t.lambda_x.unwrap_or(1.0);
        let twist = t.twist.unwrap_or(0.0);
        for (k, v) in [("target.lambda_x", lambda_x), ("target.twist", twist)] {
            if !v.is_finite() {
                return Err(inv(k, format!("expected a finite number, got {v}")));
            }
        }
        let q = match &sf.cost.q {
            None => [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
            Some(QSpec::Diagonal(d)) => [d[0], 0.0, 0.0, 0.0, d[1], 0.0, 0.0, 0.0, d[2]],
            Some(QSpec::Full(m)) => [m[0][0], m[0][1], m[0][2], m[1][0], m[1][1], m[1][2], m[2][0], m[2][1], m[2][2]],
        };
        check_q(&q).map_err(|m| inv("cost.q", m))?;
        let heatmaps = sf.output.heatmaps.clone().unwrap_or_else(|| {
            if spiral { vec!["cost", "helix_radius", "lambda_x", "twist"] } else { vec!["lambda1", "lambda2", "twist"] }
                .into_iter()
                .map(String::from)
                .collect()
        });
        for (k, m) in heatmaps.iter().enumerate() {
            if !FREE_METRICS.contains(&m.as_str()) {
                return Err(inv(&format!("output.heatmaps[{}]", k + 1), format!("unknown metric `{m}`; expected one of {}", FREE_METRICS.join(", "))));
            }
        }
        let best = match sf.output.best {
            Some(k) if k > 0 && !spiral => {
                return Err(inv("output.best", "ranking needs the cost, which needs a gamma fiber (free.gamma or a gamma axis)".into()))
            }
            Some(k) => k,
            None => if spiral { 10 } else { 0 },
        };
        let names: Vec<&str> = axes.iter().map(|a| a.name.as_str()).collect();
        check_slices(&sf.output.slices, &names).map_err(|(k, m)| inv(&k, m))?;
        let hash = sha256_hex(text);
        Ok(FreeScene {
            name: sf.name.clone().unwrap_or_else(|| stem.to_string()),
            source: file.to_string(),
            hash,
            description: sf.description.clone().unwrap_or_default(),
            unit: f.unit.clone(),
            radius: f.radius,
            length: f.length,
            fixed,
            spiral,
            objective: Objective { helix_radius, lambda_x, twist, q },
            axes,
            output: sf.output.clone(),
            heatmaps,
            best,
        })
    }

    /// Number of cases.
    pub fn case_count(&self) -> usize {
        self.axes.iter().map(|a| a.values.len()).product()
    }

    /// Axis indices of flat case `idx` (the last axis varies fastest).
    pub fn indices(&self, idx: usize) -> Vec<usize> {
        let mut rem = idx;
        let mut out = vec![0; self.axes.len()];
        for (k, a) in self.axes.iter().enumerate().rev() {
            out[k] = rem % a.values.len();
            rem /= a.values.len();
        }
        out
    }

    /// Per slot: (values, stride, length) such that the slot's index in case `i` is
    /// `(i / stride) % length`; an unswept slot has its one fixed value.
    pub fn slot_tables(&self) -> [(Vec<f64>, usize, usize); 4] {
        let mut stride = vec![1usize; self.axes.len()];
        for k in (0..self.axes.len().saturating_sub(1)).rev() {
            stride[k] = stride[k + 1] * self.axes[k + 1].values.len();
        }
        Slot::ALL.map(|s| match self.axes.iter().position(|a| a.slot == s) {
            Some(k) => (self.axes[k].values.clone(), stride[k], self.axes[k].values.len()),
            None => (vec![self.fixed[s as usize]], 1, 1),
        })
    }

    /// Values (alpha, beta, gamma, volume) of case `idx`; gamma NaN when absent.
    pub fn values(&self, idx: usize) -> [f64; 4] {
        let mut v = self.fixed;
        for (k, i) in self.indices(idx).into_iter().enumerate() {
            v[self.axes[k].slot as usize] = self.axes[k].values[i];
        }
        v
    }

    /// Apply `key=value` overrides (`--set`): radius, length, volume, alpha, beta, gamma
    /// (optionally prefixed `free.`); a swept key is pinned (its axis dropped).
    pub fn apply_overrides(&mut self, sets: &[String]) -> Result<(), crate::error::Error> {
        for s in sets {
            let err = |m: String| crate::error::Error::Override { arg: format!("--set {s}"), message: m };
            let (k, v) = s.split_once('=').ok_or_else(|| err("expected key=value".into()))?;
            let v: f64 = v.trim().parse().map_err(|_| err(format!("expected a number after `=`, got `{}`", v.trim())))?;
            let k = k.trim();
            match k.strip_prefix("free.").unwrap_or(k) {
                "radius" | "length" => {
                    if !(v > 0.0 && v.is_finite()) {
                        return Err(err(format!("expected a positive length, got {v}")));
                    }
                    if k.ends_with("radius") {
                        self.radius = v
                    } else {
                        self.length = v
                    }
                }
                _ => {
                    let slot = Slot::parse(k).ok_or_else(|| err(format!("unknown key `{k}`; expected radius, length, volume, alpha, beta or gamma")))?;
                    check_value(slot, v).map_err(err)?;
                    self.fixed[slot as usize] = v;
                    self.axes.retain(|a| a.slot != slot);
                    if slot == Slot::Gamma {
                        self.spiral = true;
                    }
                }
            }
        }
        Ok(())
    }
}

fn check_value(s: Slot, v: f64) -> Result<(), String> {
    match s {
        Slot::Volume if !(v >= 1.0 && v.is_finite()) => Err(format!("expected a volume coefficient V >= 1, got {v}")),
        Slot::Alpha | Slot::Beta | Slot::Gamma if !((-90.0..=90.0).contains(&v)) => {
            Err(format!("expected a wrap angle in [-90, 90] degrees, got {v}"))
        }
        _ => Ok(()),
    }
}

fn check_q(q: &[f64; 9]) -> Result<(), String> {
    if q.iter().any(|x| !x.is_finite()) {
        return Err("expected finite weights".into());
    }
    for (i, j) in [(0, 1), (0, 2), (1, 2)] {
        let (a, b) = (q[3 * i + j], q[3 * j + i]);
        if (a - b).abs() > 1e-12 * a.abs().max(b.abs()) {
            return Err(format!("expected a symmetric matrix, but Q[{}][{}] = {a} and Q[{}][{}] = {b}", i + 1, j + 1, j + 1, i + 1));
        }
    }
    let m = nalgebra::Matrix3::from_row_slice(q);
    let eig = m.symmetric_eigenvalues();
    let min = eig.min();
    if min < -1e-12 * eig.amax().max(1e-300) {
        return Err(format!("expected a positive semidefinite matrix (the cost must be >= 0); its smallest eigenvalue is {min}"));
    }
    Ok(())
}
