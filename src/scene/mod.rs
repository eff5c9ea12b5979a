//! The scene envelope: what every scene file has besides its model's own sections.
//!
//! A scene is TOML with a top-level `model` key (default `"robot"`), a `name` and
//! `description`, the model's sections, and the envelope read here: `[[sweep.axes]]` (the
//! case space, expanded by [`expand`]), the common part of `[output]` (folder, heatmaps,
//! slices) and `[run]` (chunk size, failure policy). Every error names the file and either the
//! line/column ([`parse_toml`]) or the dotted key path.

mod axes;
pub mod design;
pub mod units;

pub use axes::{axis_len, axis_values, check_grid, decode_coded, encode_coded, expand, AlphaSpec, Axis, AxisSpec, Design, Factor, FactorSpec, Space, SweepSpec};

use crate::error::SceneError;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

/// SHA-256 of a text, as lowercase hex.
pub fn sha256_hex(text: &str) -> String {
    sha256_bytes_hex(text.as_bytes())
}

/// SHA-256 of a file's bytes, streamed (a mesh of gigabytes is not read into memory), as
/// lowercase hex; Err for anything but a regular file (a device such as /dev/zero never ends).
pub fn sha256_file_hex(path: &std::path::Path) -> std::io::Result<String> {
    let m = std::fs::metadata(path)?;
    if !m.is_file() {
        return Err(std::io::Error::new(std::io::ErrorKind::InvalidInput, "not a regular file"));
    }
    let mut h = Sha256::new();
    std::io::copy(&mut std::fs::File::open(path)?, &mut h)?;
    Ok(h.finalize().iter().map(|b| format!("{b:02x}")).collect())
}

/// Copy the regular file `from` to `to` (permissions too, as `std::fs::copy` does) and return
/// the SHA-256 of the bytes copied, reading `from` once: what was copied is what was hashed.
pub fn copy_file_sha256_hex(from: &std::path::Path, to: &std::path::Path) -> std::io::Result<String> {
    use std::io::{Read, Write};
    let m = std::fs::metadata(from)?;
    if !m.is_file() {
        return Err(std::io::Error::new(std::io::ErrorKind::InvalidInput, "not a regular file"));
    }
    let (mut src, mut dst) = (std::fs::File::open(from)?, std::fs::File::create(to)?);
    let (mut h, mut buf) = (Sha256::new(), vec![0u8; 1 << 16]);
    loop {
        let n = match src.read(&mut buf) {
            Ok(0) => break,
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(e),
        };
        h.update(&buf[..n]);
        dst.write_all(&buf[..n])?;
    }
    dst.set_permissions(m.permissions())?;
    Ok(h.finalize().iter().map(|b| format!("{b:02x}")).collect())
}

/// SHA-256 of bytes, as lowercase hex (a binary file is hashed as it is, never decoded).
pub fn sha256_bytes_hex(bytes: &[u8]) -> String {
    let mut h = Sha256::new();
    h.update(bytes);
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

/// 1-based line and column of a byte offset.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map(|l| l.chars().count()).unwrap_or(0) + 1;
    (line, col)
}

/// Deserialize a scene file's schema `T`; a syntax error, an unknown key or a wrong type is
/// reported with the file, line and column.
pub fn parse_toml<T: serde::de::DeserializeOwned>(text: &str, file: &str) -> Result<T, SceneError> {
    toml::from_str(text).map_err(|e| {
        let (line, column) = e.span().map(|s| line_col(text, s.start)).unwrap_or((1, 1));
        let mut message = e.message().trim().replace('\n', "; ");
        if message.is_empty() {
            // toml reports a file cut off after `key = ` with no message of its own.
            let at = e.span().map(|s| s.start).unwrap_or(0);
            message = if text[at.min(text.len())..].trim().is_empty() {
                "the file ends where a value was expected (cut off after `=`?)".into()
            } else {
                "invalid TOML here: expected a value (a number, a \"string\", true/false, [an array] or {an inline table})".into()
            };
        }
        SceneError::Parse { file: file.into(), line, column, message }
    })
}

/// The model a scene text declares (`model = "..."`, default `robot`); None when the text is
/// not TOML (the model's own parse then reports where).
pub fn model_name(text: &str) -> String {
    toml::from_str::<toml::Table>(text).ok().and_then(|t| t.get("model").and_then(|m| m.as_str().map(String::from))).unwrap_or_else(|| "robot".into())
}

/// What to do with cases whose evaluation failed (the model says which statuses are
/// failures: a robot integration that ran out of steps, a Newton solve that did not converge).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum FailurePolicy {
    /// Stop the run with an error naming the first failed case (finished chunks stay for --resume).
    Abort,
    /// Keep the status and NaN outputs and go on (the default).
    Record,
    /// Evaluate failed cases again on the CPU in f64 (for cases the GPU or f32 flagged); the
    /// message says so.
    Retry,
}

impl FailurePolicy {
    /// Name as in scenes and on the command line.
    pub fn as_str(&self) -> &'static str {
        match self {
            FailurePolicy::Abort => "abort",
            FailurePolicy::Record => "record",
            FailurePolicy::Retry => "retry",
        }
    }
}

/// `[run]`: how a sweep runs.
#[derive(Debug, Clone, Deserialize, Serialize, Default, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RunSpec {
    /// Cases whose evaluation failed: "abort", "record" (default: status and NaN) or "retry"
    /// (again on the CPU in f64).
    pub on_failure: Option<FailurePolicy>,
    /// Cases per chunk of a streamed run (default 65,536 on the CPU).
    pub chunk: Option<usize>,
}

/// A 2-D slice: two swept keys as rows and columns; every other axis held at the value given
/// in `at` (nearest grid value) or, when absent, at the best case's value.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SliceSpec {
    /// Swept key shown as rows.
    pub rows: String,
    /// Swept key shown as columns.
    pub columns: String,
    /// Values of the other swept keys.
    #[serde(default)]
    pub at: std::collections::BTreeMap<String, f64>,
}

/// Check `output.slices` against the swept keys; on failure (key path, message).
pub fn check_slices(slices: &[SliceSpec], axes: &[&str]) -> Result<(), (String, String)> {
    for (k, sl) in slices.iter().enumerate() {
        let p = format!("output.slices[{}]", k + 1);
        for (field, key) in [("rows", &sl.rows), ("columns", &sl.columns)] {
            if !axes.contains(&key.as_str()) {
                return Err((format!("{p}.{field}"), format!("`{key}` is not a swept key; expected one of the sweep.axes keys")));
            }
        }
        if sl.rows == sl.columns {
            return Err((format!("{p}.columns"), "rows and columns must be different axes".into()));
        }
        for key in sl.at.keys() {
            if !axes.contains(&key.as_str()) || key == &sl.rows || key == &sl.columns {
                return Err((format!("{p}.at.{key}"), "expected a swept key other than rows and columns".into()));
            }
        }
    }
    Ok(())
}

/// How the results table is written (`[output] format`, `--format`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum TableFormat {
    /// results.csv (the default).
    #[default]
    Csv,
    /// results.parquet (typed columns, a row group per chunk).
    Parquet,
    /// Both.
    Both,
}

impl TableFormat {
    /// Whether results.csv is written.
    pub fn csv(&self) -> bool {
        *self != TableFormat::Parquet
    }
    /// Whether results.parquet is written.
    pub fn parquet(&self) -> bool {
        *self != TableFormat::Csv
    }
    /// Name as in scenes.
    pub fn as_str(&self) -> &'static str {
        match self {
            TableFormat::Csv => "csv",
            TableFormat::Parquet => "parquet",
            TableFormat::Both => "both",
        }
    }
}

/// Which 2-D views a model draws when the scene names no slice.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DefaultView {
    /// The whole sweep when it has exactly two axes (besides any `output.slices`).
    WholeIf2D,
    /// The first two axes at the best case's values of the others, unless `output.slices`
    /// names slices.
    FirstTwoAtBest,
}

/// The common part of `[output]`, as the model's scene parse found it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OutputCommon {
    /// Output folder (default out/<name>/).
    pub dir: Option<String>,
    /// Write results.csv with every case.
    pub results: bool,
    /// Rows of best.csv (0: no best.csv; the summary still names the best case).
    pub best: usize,
    /// Metrics drawn as heatmaps.
    pub heatmaps: Vec<String>,
    /// 2-D slices.
    pub slices: Vec<SliceSpec>,
    /// Views drawn without slices.
    #[serde(skip)]
    pub default_view: DefaultView,
    /// Write each slice's cases as a tidy table `slice-<rows>-<columns>.csv`.
    pub slice_tables: bool,
    /// results.csv, results.parquet or both (not part of the run identity: the chunks are the
    /// same whatever the table's format).
    #[serde(skip)]
    pub format: TableFormat,
    /// Figure formats written for every figure (`[output] figures`, default PNG and SVG; not
    /// part of the run identity either).
    #[serde(skip)]
    pub figures: Vec<crate::output::figure::FigureFormat>,
}

/// `[load]` of the continuum models (tube, spiral): a gauge pressure and its unit.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct LoadSpec {
    /// Gauge pressure (absent: a sweep axis sets it).
    pub pressure: Option<f64>,
    /// Its unit (Pa, kPa, MPa, bar, psi).
    pub unit: String,
}

/// `[output]` of a model whose results.csv is written by default (tube, spiral).
#[derive(Debug, Clone, Deserialize, Serialize, Default)]
#[serde(deny_unknown_fields)]
pub struct CaseOutputSpec {
    /// Output folder (default out/<name>/).
    pub dir: Option<String>,
    /// Write results.csv with every case (default true).
    pub all: Option<bool>,
    /// Rows of best.csv (default 10), ranked by the model's objective.
    pub best: Option<usize>,
    /// Heatmap metrics (default: the objective).
    pub heatmaps: Option<Vec<String>>,
    /// 2-D slices.
    #[serde(default)]
    pub slices: Vec<SliceSpec>,
    /// "csv" (default), "parquet" or "both".
    pub format: Option<TableFormat>,
    /// Figure formats: any of "png", "svg" (default both; `[]` for none).
    pub figures: Option<Vec<crate::output::figure::FigureFormat>>,
}

impl CaseOutputSpec {
    /// The common part of `[output]`, with `metric` drawn by default.
    pub fn common(&self, metric: &str) -> OutputCommon {
        OutputCommon {
            dir: self.dir.clone(),
            results: self.all.unwrap_or(true),
            best: self.best.unwrap_or(10),
            heatmaps: self.heatmaps.clone().unwrap_or_else(|| vec![metric.to_string()]),
            slices: self.slices.clone(),
            default_view: DefaultView::FirstTwoAtBest,
            slice_tables: true,
            format: self.format.unwrap_or_default(),
            figures: figures(&self.figures),
        }
    }
}

/// The figure formats of `[output] figures` (default: every format), each once.
pub fn figures(given: &Option<Vec<crate::output::figure::FigureFormat>>) -> Vec<crate::output::figure::FigureFormat> {
    match given {
        None => crate::output::figure::FigureFormat::ALL.to_vec(),
        Some(v) => crate::output::figure::FigureFormat::ALL.into_iter().filter(|f| v.contains(f)).collect(),
    }
}

/// The canonical dotted key among `keys` that a user's `name` stands for: the key itself, the
/// key without the model's `prefix` (`"tube."`), or its last component when only one key ends
/// so.
pub fn resolve_key(keys: &[&'static str], prefix: &str, name: &str) -> Option<&'static str> {
    keys.iter().copied().find(|k| *k == name || k.strip_prefix(prefix) == Some(name)).or_else(|| {
        let mut hits = keys.iter().copied().filter(|k| k.rsplit('.').next() == Some(name));
        match (hits.next(), hits.next()) {
            (Some(k), None) => Some(k),
            _ => None,
        }
    })
}

/// The keys a sweep's axes or design factors set, canonical where `canonical` knows them.
pub fn swept_canonical(sweep: &Option<SweepSpec>, canonical: impl Fn(&str) -> Option<&'static str>) -> Vec<String> {
    sweep.iter().flat_map(|s| s.swept_keys().map(|k| canonical(k).unwrap_or(k).to_string()).collect::<Vec<_>>()).collect()
}

/// A scalar a scene gives as a value or leaves to a sweep axis: the value, NaN where an axis
/// sets it, or `default`; a value that is also swept, or neither given nor swept without a
/// default, is an error (the message for the key).
pub fn fixed_or_swept(v: Option<f64>, swept: bool, default: Option<f64>) -> Result<f64, String> {
    match (v, swept) {
        (Some(_), true) => Err("is also a sweep axis; give one or the other".into()),
        (Some(v), false) => Ok(v),
        (None, true) => Ok(f64::NAN),
        (None, false) => default.ok_or_else(|| "expected a value or a sweep axis over it".into()),
    }
}

/// A scene's envelope: its identity, case space spec, common outputs and run options.
#[derive(Debug, Clone)]
pub struct Envelope {
    /// Name (output folder `out/<name>/`).
    pub name: String,
    /// Where it came from (file path or the embedded default).
    pub source: String,
    /// SHA-256 of the scene text.
    pub hash: String,
    /// Description.
    pub description: String,
    /// The scene text as read (kept so that `softsweep merge` can rebuild a part's scene).
    pub text: String,
    /// `[sweep]`.
    pub sweep: Option<SweepSpec>,
    /// `[output]`, common part.
    pub output: OutputCommon,
    /// `[run]`.
    pub run: RunSpec,
}

impl Envelope {
    /// An envelope for scene text `text` from `file` (name: `name`, else `stem`).
    /// The name becomes a folder under `out/`: it must be one plain folder name; an
    /// `output.dir` must not be empty.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        text: &str,
        file: &str,
        stem: &str,
        name: Option<String>,
        description: Option<String>,
        sweep: Option<SweepSpec>,
        output: OutputCommon,
        run: RunSpec,
    ) -> Result<Envelope, SceneError> {
        let inv = |key: &str, message: String| SceneError::Invalid { file: file.into(), key: key.into(), message };
        if let Some(n) = &name {
            check_folder_name(n).map_err(|m| inv("name", m))?;
        }
        if let Some(d) = &output.dir {
            if d.trim().is_empty() {
                return Err(inv("output.dir", "expected a folder path, got an empty string (leave the key out for out/<name>/)".into()));
            }
            if d.chars().any(char::is_control) {
                return Err(inv("output.dir", format!("expected a folder path without control characters, got {d:?}")));
            }
        }
        Ok(Envelope {
            name: name.unwrap_or_else(|| stem.to_string()),
            source: file.to_string(),
            hash: sha256_hex(text),
            description: description.unwrap_or_default(),
            text: text.to_string(),
            sweep,
            output,
            run,
        })
    }
}

/// Whether `n` can name the run's folder under `out/`: not empty, not `.` or `..`, no path
/// separator or control character (so that a name never leaves `out/` nor is `out/` itself).
pub fn check_folder_name(n: &str) -> Result<(), String> {
    if n.trim().is_empty() {
        return Err("expected a name (it names the output folder out/<name>/), got an empty string".into());
    }
    if n == "." || n == ".." || n.contains(['/', '\\']) || n.chars().any(char::is_control) {
        return Err(format!("expected a plain name without `/`, `\\`, `..` or control characters (it names the output folder out/<name>/), got {n:?}; to write elsewhere use output.dir or --out"));
    }
    Ok(())
}

/// The stem (default scene name) of a scene path.
pub fn stem_of(path: &std::path::Path) -> String {
    path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "scene".into())
}
