//! The contract between the sweep engine and a physical model.
//!
//! A model owns its scene sections, its sweepable keys (with units), the validation of a case
//! (one place: [`Model::validate`]), its CPU evaluation (generic over f32/f64 inside), its
//! per-case statuses, its output columns and metrics, and optionally a GPU path. The engine
//! (crate::sweep) knows nothing of valves or fibres: it expands axes into cases, evaluates
//! them in chunks through [`Model::evaluate`], applies the failure policy, and feeds the sinks
//! (results rows, best cases, status counts, heatmaps) from the outcomes.
//!
//! Adding a model: a folder under `src/models/` with a type implementing this trait, and one
//! line in the registry (`src/models/mod.rs`). `src/models/free/` is the worked example.

use crate::error::{Error, SceneError};
use crate::gpu::GpuContext;
use crate::output::table::{Cell, Column};
use crate::scene::{Envelope, Space};
use serde::{de::DeserializeOwned, Serialize};

/// Floating-point precision of an evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, serde::Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Precision {
    /// IEEE binary64.
    F64,
    /// IEEE binary32.
    F32,
}

impl Precision {
    /// "f64" / "f32".
    pub fn as_str(&self) -> &'static str {
        match self {
            Precision::F64 => "f64",
            Precision::F32 => "f32",
        }
    }
    /// Unit roundoff (2^-53, 2^-24).
    pub fn unit_roundoff(&self) -> f64 {
        match self {
            Precision::F64 => f64::EPSILON / 2.0,
            Precision::F32 => f32::EPSILON as f64 / 2.0,
        }
    }
}

/// Accuracy presets (`--accuracy`): a model maps them to its own numerical settings (the
/// robot: RODAS4 tolerances measured by `softsweep bench`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Accuracy {
    /// Screening.
    Fast,
    /// The default.
    Balanced,
    /// Reference quality.
    Precise,
}

impl Accuracy {
    /// Name as on the command line.
    pub fn as_str(&self) -> &'static str {
        match self {
            Accuracy::Fast => "fast",
            Accuracy::Balanced => "balanced",
            Accuracy::Precise => "precise",
        }
    }
}

/// The command line's model options, applied in this order before `--set` (and recorded in a
/// shard's part.json so that `softsweep merge` rebuilds the same scene).
#[derive(Debug, Clone, Default, PartialEq, Serialize, serde::Deserialize)]
pub struct ModelOptions {
    /// `--accuracy`.
    pub accuracy: Option<Accuracy>,
    /// `--method`.
    pub method: Option<String>,
    /// `--error-estimate`.
    pub error_estimate: bool,
}

/// Why a case cannot be evaluated: the dotted key at fault and what was expected.
#[derive(Debug, Clone, PartialEq)]
pub struct Invalid {
    /// Dotted key path.
    pub key: String,
    /// What was expected.
    pub message: String,
}

impl Invalid {
    /// An invalid value at `key`.
    pub fn new(key: impl Into<String>, message: impl Into<String>) -> Invalid {
        Invalid { key: key.into(), message: message.into() }
    }
}

impl std::fmt::Display for Invalid {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.key, self.message)
    }
}

/// Direction of an objective.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Sense {
    /// Larger is better.
    Maximize,
    /// Smaller is better.
    Minimize,
}

impl Sense {
    /// Whether score `a` is better than `b` (ties are broken by the case index elsewhere).
    pub fn better(&self, a: f64, b: f64) -> bool {
        match self {
            Sense::Maximize => a > b,
            Sense::Minimize => a < b,
        }
    }
}

/// What "best" means for a model's cases.
#[derive(Debug, Clone, PartialEq)]
pub struct Objective {
    /// The metric ranked.
    pub metric: String,
    /// Its direction.
    pub sense: Sense,
}

/// Which cases of a space to evaluate.
#[derive(Debug, Clone)]
pub enum Cases<'a> {
    /// A contiguous range of flat indices.
    Range(std::ops::Range<usize>),
    /// Listed flat indices.
    List(&'a [usize]),
}

impl Cases<'_> {
    /// Number of cases.
    pub fn len(&self) -> usize {
        match self {
            Cases::Range(r) => r.len(),
            Cases::List(l) => l.len(),
        }
    }
    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// The k-th case's flat index.
    pub fn get(&self, k: usize) -> usize {
        match self {
            Cases::Range(r) => r.start + k,
            Cases::List(l) => l[k],
        }
    }
    /// The flat indices.
    pub fn to_vec(&self) -> Vec<usize> {
        match self {
            Cases::Range(r) => r.clone().collect(),
            Cases::List(l) => l.to_vec(),
        }
    }
}

/// Where and how cases are evaluated.
#[derive(Clone, Copy)]
pub struct Eval<'a> {
    /// Precision.
    pub precision: Precision,
    /// The GPU, when the backend is the GPU.
    pub gpu: Option<&'a GpuContext>,
    /// Called with the number of cases finished (from worker threads).
    pub progress: &'a (dyn Fn(usize) + Sync),
}

impl<'a> Eval<'a> {
    /// The CPU in f64, without progress (the failure policy's retry).
    pub fn cpu_f64() -> Eval<'static> {
        Eval { precision: Precision::F64, gpu: None, progress: &|_| {} }
    }
    /// Backend name: "cpu" or "gpu".
    pub fn backend(&self) -> &'static str {
        if self.gpu.is_some() {
            "gpu"
        } else {
            "cpu"
        }
    }
}

/// A per-case result: every case ends with a status (no panics, no bare NaN).
pub trait CaseOutcome: Clone + Send + Sync + 'static {
    /// Index of the status in [`Model::STATUSES`].
    fn status(&self) -> usize;
    /// Why, for a non-ok status (empty otherwise).
    fn message(&self) -> &str;
    /// Add a note to the message (the failure policy's retry says so).
    fn add_note(&mut self, note: &str);
}

/// Options a model reads from the engine when it writes its summary.
pub struct SummaryContext<'a> {
    /// Precision of the run.
    pub precision: Precision,
    /// The model options applied.
    pub options: &'a ModelOptions,
}

/// What a run tells a model before it evaluates cases ([`Model::begin`]).
#[derive(Debug, Clone)]
pub struct RunInfo {
    /// The run's output folder (`--out`), created.
    pub dir: std::path::PathBuf,
    /// The run identity (SHA-256, hex).
    pub identity: String,
}

/// A physical model of the sweep engine.
pub trait Model: Sized + Send + Sync + 'static {
    /// `model = "..."` in a scene file.
    const NAME: &'static str;
    /// Status names, as results.csv writes them; index 0 is `ok`.
    const STATUSES: &'static [&'static str];
    /// Largest sweep (cases) a scene of this model may declare.
    const MAX_CASES: u64;
    /// A settable scalar of the scene.
    type Key: Copy + PartialEq + std::fmt::Debug + Send + Sync + 'static;
    /// Every settable scalar of a case, in the scene's units.
    type Params: Clone + Send + Sync + Serialize + std::fmt::Debug;
    /// A validated case, resolved to what the equations take (SI units).
    type Case: Send + Sync;
    /// The result of one case.
    type Outcome: CaseOutcome;
    /// Model-specific totals over a set of cases (summary.json), mergeable across chunks.
    type Tally: Default + Clone + Serialize + DeserializeOwned + Send + Sync + std::fmt::Debug;

    // ---- The scene.

    /// Parse a scene text (`file` names it in errors, `stem` is the default name): the
    /// model's sections and the envelope.
    fn parse(text: &str, file: &str, stem: &str) -> Result<(Self, Envelope), SceneError>;
    /// The base values of every case (before axis values are applied).
    fn base(&self) -> &Self::Params;
    /// The base values, to change (`--set`).
    fn base_mut(&mut self) -> &mut Self::Params;
    /// Apply the command line's model options (`--accuracy`, `--method`, `--error-estimate`).
    fn apply_options(&mut self, opt: &ModelOptions) -> Result<(), Error>;
    /// What determines the results besides the axes (for the run identity).
    fn identity(&self) -> serde_json::Value;
    /// A line describing the scene (`softsweep check`).
    fn describe(&self) -> String;
    /// More lines for `softsweep check`.
    fn describe_more(&self) -> Vec<String> {
        vec![]
    }

    // ---- Keys.

    /// Parse a dotted key.
    fn parse_key(&self, name: &str) -> Result<Self::Key, String>;
    /// Whether a key may be a sweep axis (some keys can only be `--set`).
    fn sweepable(&self, _key: Self::Key) -> Result<(), String> {
        Ok(())
    }
    /// The key's canonical dotted name.
    fn canonical(&self, key: Self::Key) -> String;
    /// The unit of a key's values ("-" when dimensionless).
    fn unit(&self, key: Self::Key) -> String;
    /// Whether two keys set the same quantity (only one of them may be swept).
    fn overlaps(a: &Self::Key, b: &Self::Key) -> bool {
        a == b
    }
    /// Set one scalar.
    fn set(&self, p: &mut Self::Params, key: Self::Key, v: f64);
    /// Check every value of a case: the one validation.
    fn validate(&self, p: &Self::Params) -> Result<(), Invalid>;
    /// Check the base values after `--set` (checked together, so that values set in pairs
    /// need not be valid one at a time); default: [`Model::validate`].
    fn validate_base(&self) -> Result<(), Invalid> {
        self.validate(self.base())
    }
    /// Check the values of one axis against the base (at scene parse): the index, subkey and
    /// message of every value refused, in order. Default: the base with the value set must
    /// validate (on every core, the base cloned once per worker: O(1) per value).
    fn check_axis_values(&self, key: Self::Key, values: &[f64]) -> Vec<(usize, Option<String>, String)> {
        use rayon::prelude::*;
        values
            .par_iter()
            .enumerate()
            .map_init(
                || self.base().clone(),
                |p, (i, &v)| {
                    self.set(p, key, v);
                    self.validate(p).err().map(|e| (i, Some(e.key), e.message))
                },
            )
            .flatten()
            .collect()
    }
    /// Check one combination of swept values (a case of the grid). Default: the base with
    /// the values set must validate.
    fn check_case(&self, values: &[(Self::Key, f64)]) -> Result<(), (Option<String>, String)> {
        let mut p = self.base().clone();
        for &(k, v) in values {
            self.set(&mut p, k, v);
        }
        self.validate(&p).map_err(|e| (Some(e.key), e.message))
    }
    /// Check one `--set` value on its own (default: nothing; the base is validated after all).
    fn check_set_value(&self, _key: Self::Key, _v: f64) -> Result<(), String> {
        Ok(())
    }
    /// Resolve validated values.
    fn resolve(&self, p: &Self::Params) -> Self::Case;

    // ---- Evaluation.

    /// The CPU reference for one case in `precision`.
    fn eval(&self, case: &Self::Case, precision: Precision) -> Self::Outcome;
    /// The outcome of a case that failed validation.
    fn invalid(&self, why: &Invalid) -> Self::Outcome;
    /// Whether an outcome is an evaluation failure (the failure policy applies to it).
    fn failed(&self, o: &Self::Outcome) -> bool;
    /// Cases per chunk this scene asks for by default (None: the backend's). An expensive
    /// model asks for one, so that a killed run loses only the cases that were running.
    fn default_chunk(&self) -> Option<usize> {
        None
    }
    /// How many chunks are evaluated at once (default 1: one chunk uses every core itself).
    /// A model whose cases are external programs evaluates one chunk per job.
    fn concurrent_chunks(&self) -> usize {
        1
    }
    /// Called once by `softsweep run` before any case is evaluated.
    fn begin(&self, _run: &RunInfo) -> Result<(), Error> {
        Ok(())
    }
    /// Whether the failure policy's `retry` evaluates a failed case again as it ran (an
    /// external program's failure may be transient) rather than on the CPU in f64.
    fn retry_as_run(&self) -> bool {
        false
    }
    /// Whether this scene evaluates in `precision` (Err: why the choice would be silently
    /// ignored). Default: every model with a CPU reference runs in f32 and f64.
    fn precision_support(&self, _precision: Precision) -> Result<(), String> {
        Ok(())
    }
    /// Whether this scene can run on the GPU (Err: why not).
    fn gpu_support(&self) -> Result<(), String> {
        Err(format!("the {} model has no GPU kernel", Self::NAME))
    }
    /// Evaluate cases of a space. Default: the CPU reference, every case in parallel in case
    /// order (validated, then evaluated or marked invalid).
    fn evaluate(&self, space: &Space<Self::Key>, cases: Cases, ev: &Eval) -> Result<Vec<Self::Outcome>, Error> {
        if ev.gpu.is_some() {
            return Err(Error::Unsupported(format!("--backend gpu: {}", self.gpu_support().err().unwrap_or_default())));
        }
        Ok(cpu_each(cases, ev.progress, |i| self.eval_at(space, i, ev.precision)))
    }
    /// The values of case `idx` of `space`.
    fn params_at(&self, space: &Space<Self::Key>, idx: usize) -> Self::Params {
        let mut p = self.base().clone();
        for (k, v) in space.assignments(idx) {
            self.set(&mut p, k, v);
        }
        p
    }
    /// Case `idx` resolved, or why it is invalid.
    fn case_at(&self, space: &Space<Self::Key>, idx: usize) -> Result<Self::Case, Invalid> {
        let p = self.params_at(space, idx);
        self.validate(&p)?;
        Ok(self.resolve(&p))
    }
    /// Evaluate case `idx` on the CPU.
    fn eval_at(&self, space: &Space<Self::Key>, idx: usize, precision: Precision) -> Self::Outcome {
        match self.case_at(space, idx) {
            Ok(c) => self.eval(&c, precision),
            Err(e) => self.invalid(&e),
        }
    }

    // ---- Outputs.

    /// Columns of a results row after `case` and the `i_<axis>` indices.
    fn columns(&self, space: &Space<Self::Key>) -> Vec<Column>;
    /// The cells of those columns for case `idx`.
    fn row(&self, space: &Space<Self::Key>, idx: usize, o: &Self::Outcome, out: &mut Vec<Cell>);
    /// Metrics (heatmaps, refine objectives): names of results columns.
    fn metrics(&self) -> Vec<String>;
    /// Whether `name` is a metric this scene has (Err: why not).
    fn check_metric(&self, name: &str) -> Result<(), String> {
        if self.metrics().iter().any(|m| m == name) {
            Ok(())
        } else {
            Err(format!("unknown metric `{name}`; expected one of {}", self.metrics().join(", ")))
        }
    }
    /// A metric of an outcome (NaN where the status has none).
    fn metric(&self, o: &Self::Outcome, name: &str) -> f64;
    /// Whether cases of a status carry metric values (else their metrics read as NaN).
    fn status_has_values(&self, _status: usize) -> bool {
        true
    }
    /// What the summary's `best` case is.
    fn objective(&self) -> Objective;
    /// Add one outcome to the model's totals.
    fn tally(&self, t: &mut Self::Tally, o: &Self::Outcome);
    /// Merge totals of two sets of cases.
    fn merge_tally(a: &mut Self::Tally, b: &Self::Tally);
    /// Model-specific summary.json fields.
    fn summary(&self, tally: &Self::Tally, cx: &SummaryContext) -> serde_json::Map<String, serde_json::Value>;
    /// Reorder the best cases so that ties within rounding are listed by case index
    /// (`best` holds (score, case), best first); returns how many tie with the first, or
    /// None when the model keeps the strict order.
    fn order_ties(&self, _best: &mut [(f64, usize)], _precision: Precision) -> Option<usize> {
        None
    }
    /// The rule [`Model::order_ties`] applies, in words.
    fn tie_rule(&self) -> Option<&'static str> {
        None
    }
    /// A heatmap's values as drawn (e.g. log10 of a cost) and the colour bar's label.
    fn display(&self, metric: &str, values: &[f64]) -> (Vec<f64>, String) {
        (values.to_vec(), metric.to_string())
    }
    /// An axis label of a figure.
    fn axis_label(&self, name: &str, key: Self::Key) -> String {
        format!("{name} ({})", self.unit(key))
    }
}

/// Evaluate `cases` with `f` on every core, in case order; `progress` gets the number done
/// (at most about 100 calls).
pub fn cpu_each<O: Send>(cases: Cases, progress: &(dyn Fn(usize) + Sync), f: impl Fn(usize) -> O + Sync) -> Vec<O> {
    use rayon::prelude::*;
    let n = cases.len();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let every = (n / 100).max(1);
    (0..n)
        .into_par_iter()
        .map(|k| {
            let o = f(cases.get(k));
            let d = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            if d.is_multiple_of(every) || d == n {
                progress(d);
            }
            o
        })
        .collect()
}
