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

use super::kinematics::Objective;
use crate::error::SceneError;
use crate::scene::{DefaultView, Envelope, OutputCommon, RunSpec, SliceSpec, SweepSpec};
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
    pub sweep: Option<SweepSpec>,
    /// Outputs.
    #[serde(default)]
    pub output: FreeOutputSpec,
    /// How the sweep runs (chunks, failure policy).
    #[serde(default)]
    pub run: RunSpec,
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
    /// Format of results.csv with `all`: "csv" (default), "parquet" or "both".
    pub format: Option<crate::scene::TableFormat>,
    /// Figure formats: any of "png", "svg" (default both; `[]` for none).
    pub figures: Option<Vec<crate::output::figure::FigureFormat>>,
}

impl Default for FreeOutputSpec {
    fn default() -> Self {
        FreeOutputSpec { dir: None, best: None, all: false, heatmaps: None, slices: vec![], format: None, figures: None }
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
    /// The slot a key names (`alpha` or `free.alpha`, ...).
    pub fn parse(key: &str) -> Option<Slot> {
        let k = key.strip_prefix("free.").unwrap_or(key);
        Slot::ALL.into_iter().find(|s| s.name() == k)
    }
}

/// Metrics a FREE slice heatmap can show.
pub const FREE_METRICS: &[&str] = &["cost", "helix_radius", "lambda_x", "twist", "lambda1", "lambda2", "rho", "helix_angle"];

/// The settable values of a FREE case: geometry, the angles and V (NaN where an axis sets
/// it, or gamma absent), and whether a gamma fiber is present.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FreeParams {
    /// Rest radius r (scene length unit).
    pub radius: f64,
    /// Rest length L.
    pub length: f64,
    /// alpha, beta, gamma (deg) and V.
    pub fixed: [f64; 4],
    /// Whether a gamma fiber is present (spiral outputs and cost).
    pub spiral: bool,
}

/// A parsed FREE scene: the model's part.
#[derive(Debug, Clone)]
pub struct FreeScene {
    /// Length unit.
    pub unit: String,
    /// Base values.
    pub base: FreeParams,
    /// Targets and Q.
    pub objective: Objective<f64>,
    /// Outputs.
    pub output: FreeOutputSpec,
}

/// Largest FREE sweep (the GPU indexes cases with u32).
pub const MAX_FREE_CASES: u64 = u32::MAX as u64;

use crate::scene::units::LENGTH_UNITS;

/// Parse and validate a FREE scene's text: the model's part and the envelope (whose axes the
/// sweep engine expands; the keys they name decide which values must be fixed here).
pub fn parse(text: &str, file: &str, stem: &str) -> Result<(FreeScene, Envelope), SceneError> {
    {
        let sf: FreeSceneFile = crate::scene::parse_toml(text, file)?;
        let inv = |key: &str, message: String| SceneError::Invalid { file: file.into(), key: key.into(), message };
        if sf.model != "free" {
            return Err(inv("model", format!("expected \"free\", got \"{}\"", sf.model)));
        }
        let f = &sf.free;
        crate::scene::units::lookup(LENGTH_UNITS, &f.unit, "length").map_err(|e| inv("free.unit", e))?;
        for (k, v) in [("free.radius", f.radius), ("free.length", f.length)] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(inv(k, format!("expected a positive length, got {v}")));
            }
        }
        // Which slots the axes or the design's factors sweep (the engine expands and checks them).
        let swept_slots: Vec<Slot> = sf.sweep.iter().flat_map(|sw| sw.swept_keys().filter_map(Slot::parse).collect::<Vec<_>>()).collect();
        let swept = |s: Slot| swept_slots.contains(&s);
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
        let best = match sf.output.best {
            Some(k) if k > 0 && !spiral => {
                return Err(inv("output.best", "ranking needs the cost, which needs a gamma fiber (free.gamma or a gamma axis)".into()))
            }
            Some(k) => k,
            None => if spiral { 10 } else { 0 },
        };
        if sf.run.chunk == Some(0) {
            return Err(inv("run.chunk", "expected at least 1 case per chunk".into()));
        }
        let common = OutputCommon {
            dir: sf.output.dir.clone(),
            results: sf.output.all,
            best,
            heatmaps,
            slices: sf.output.slices.clone(),
            default_view: DefaultView::FirstTwoAtBest,
            slice_tables: true,
            format: sf.output.format.unwrap_or_default(),
            figures: crate::scene::figures(&sf.output.figures),
        };
        let env = Envelope::new(text, file, stem, sf.name.clone(), sf.description.clone(), sf.sweep.clone(), common, sf.run.clone())?;
        let scene = FreeScene {
            unit: f.unit.clone(),
            base: FreeParams { radius: f.radius, length: f.length, fixed, spiral },
            objective: Objective { helix_radius, lambda_x, twist, q },
            output: sf.output.clone(),
        };
        Ok((scene, env))
    }
}

/// Check one value of a slot.
pub fn check_value(s: Slot, v: f64) -> Result<(), String> {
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
