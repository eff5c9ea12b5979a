//! Command scenes (`model = "command"`): the user's own simulator, run once per case as an
//! external program (an analysis driver, as Dakota's fork interface runs one).
//!
//! ```toml
//! model = "command"
//! [command]
//! run = ["python3", "{scene_dir}/fem_driver.py", "{parameters}", "{results}"]  # argv, no shell
//! # shell = true                   # run = "a shell line"; placeholders are then shell-quoted
//! parameters_format = "json"       # json | toml | dakota (Dakota's standard parameters file)
//! results_format = "json"          # json (by name) | dakota (one value per line, optional label)
//! files = ["template.inp"]         # copied into each case's work directory (from the scene's folder)
//! template = ["template.inp"]      # {{name}} replaced by the case's values in these copies
//! work_directory = "cases/{case}"  # under the run's folder (--out); must name {case}
//! keep = "failed"                  # work directories kept: failed (default) | all | none
//! timeout = "900s"                 # per attempt (s, min, h; or a number of seconds)
//! jobs = 2                         # cases at once (default: the cores)
//! retries = 1                      # attempts after a failure before the run's on_failure
//! [[command.parameters]]           # the sweepable inputs
//! name = "wall"
//! unit = "mm"
//! value = 5.0                      # or a sweep axis / design factor over `wall`
//! min = 1.0                        # optional bounds: a case outside is `invalid`
//! # allowed = [0, 3, 4, 5, 6]      # or the only valid values (a fixed value or an axis's
//! #                                # listed values outside them are refused at once)
//! [[command.responses]]            # what the results file must hold
//! name = "elongation"
//! unit = "mm"
//! goal = "maximize"                # the objective of best.csv (default: the first response, maximized)
//! ```
//!
//! Placeholders of `run` and `work_directory`: `{case}`, `{parameters}`, `{results}`,
//! `{work_directory}`, `{scene_dir}`, `{attempt}` and every parameter's name (its value);
//! `{{` and `}}` are literal braces.

use crate::error::SceneError;
use crate::scene::{swept_canonical, CaseOutputSpec, Envelope, RunSpec, SweepSpec};
use serde::{Deserialize, Serialize};
use std::path::{Component, Path, PathBuf};

/// The TOML schema of a command scene.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct CommandSceneFile {
    /// Must be "command".
    pub model: String,
    /// Scene name (default: file stem).
    pub name: Option<String>,
    /// Free text.
    pub description: Option<String>,
    /// The driver.
    pub command: CommandSpec,
    /// Sweep axes or a design.
    pub sweep: Option<SweepSpec>,
    /// Outputs.
    #[serde(default)]
    pub output: CaseOutputSpec,
    /// How the sweep runs.
    #[serde(default)]
    pub run: RunSpec,
}

/// `run = [...]` (argv) or `run = "..."` (a shell line, with `shell = true`).
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(untagged)]
pub enum RunLine {
    /// Program and arguments.
    Argv(Vec<String>),
    /// One line for `sh -c`.
    Shell(String),
}

/// `[command]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct CommandSpec {
    /// The command of one case.
    pub run: RunLine,
    /// Run through `sh -c` (default false).
    pub shell: Option<bool>,
    /// json (default), toml or dakota.
    pub parameters_format: Option<String>,
    /// json (default) or dakota.
    pub results_format: Option<String>,
    /// Name of the parameters file in the work directory (default params.json, params.toml
    /// or params.in).
    pub parameters_file: Option<String>,
    /// Name of the results file (default results.json or results.out).
    pub results_file: Option<String>,
    /// Files copied into each work directory.
    #[serde(default)]
    pub files: Vec<String>,
    /// Which of `files` get `{{name}}` substitution.
    #[serde(default)]
    pub template: Vec<String>,
    /// Work directory of a case, under the run's folder.
    pub work_directory: Option<String>,
    /// failed (default), all or none.
    pub keep: Option<String>,
    /// Per-attempt limit: "900s", "15min", "2h" or seconds.
    pub timeout: Option<toml::Value>,
    /// Cases at once.
    pub jobs: Option<usize>,
    /// Attempts after a failure.
    pub retries: Option<u32>,
    /// The inputs.
    #[serde(default)]
    pub parameters: Vec<ParameterSpec>,
    /// The outputs.
    #[serde(default)]
    pub responses: Vec<ResponseSpec>,
}

/// `[[command.parameters]]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ParameterSpec {
    /// Name (a sweep key, a placeholder, a column).
    pub name: String,
    /// Unit ("-" when absent).
    pub unit: Option<String>,
    /// Value when not swept.
    pub value: Option<f64>,
    /// Smallest valid value.
    pub min: Option<f64>,
    /// Largest valid value.
    pub max: Option<f64>,
    /// The only valid values, where a parameter takes a few (channel sides 0, 3, 4, ...).
    pub allowed: Option<Vec<f64>>,
}

/// `[[command.responses]]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ResponseSpec {
    /// Name (a key of the results file, a column, a metric).
    pub name: String,
    /// Unit ("-" when absent).
    pub unit: Option<String>,
    /// "maximize" or "minimize": this response ranks best.csv.
    pub goal: Option<String>,
}

/// Format of the parameters file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ParamsFormat {
    /// `{"name": value, ...}`.
    Json,
    /// `name = value` lines.
    Toml,
    /// Dakota's standard parameters file.
    Dakota,
}

/// Format of the results file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ResultsFormat {
    /// `{"name": value, ...}`.
    Json,
    /// One value per line in the responses' order, each optionally followed by its label.
    Dakota,
}

/// Which work directories stay after their case.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Keep {
    /// Those of cases that did not end `ok`.
    Failed,
    /// Every one.
    All,
    /// None.
    None,
}

/// A parameter as the model uses it.
#[derive(Debug, Clone, Serialize)]
pub struct Parameter {
    /// Name.
    pub name: String,
    /// Unit.
    pub unit: String,
    /// Bounds.
    pub min: Option<f64>,
    /// Bounds.
    pub max: Option<f64>,
    /// The only valid values (empty: any within the bounds).
    pub allowed: Vec<f64>,
}

impl Parameter {
    /// Whether `v` is a valid value: finite, within the bounds, one of `allowed` where given.
    /// The message says what was expected.
    pub fn check(&self, v: f64) -> Result<(), String> {
        let f = crate::output::fmt_f64;
        if !v.is_finite() {
            return Err(format!("expected a finite number, got {}", f(v)));
        }
        if self.min.is_some_and(|lo| v < lo) || self.max.is_some_and(|hi| v > hi) {
            let b = |x: Option<f64>, d: &str| x.map(f).unwrap_or_else(|| d.into());
            return Err(format!("expected a value in [{}, {}], got {}", b(self.min, "-inf"), b(self.max, "inf"), f(v)));
        }
        if !self.allowed.is_empty() && !self.allowed.contains(&v) {
            return Err(format!("expected one of {}, got {}", self.allowed.iter().map(|&a| f(a)).collect::<Vec<_>>().join(", "), f(v)));
        }
        Ok(())
    }
}

/// A response as the model uses it.
#[derive(Debug, Clone, Serialize)]
pub struct Response {
    /// Name.
    pub name: String,
    /// Unit.
    pub unit: String,
}

/// A file copied into each work directory.
#[derive(Debug, Clone, Serialize)]
pub struct CopiedFile {
    /// Where it is read from (not part of the run identity: a moved checkout resumes).
    #[serde(skip)]
    pub source: PathBuf,
    /// Its name in the work directory.
    pub name: String,
    /// Its text, when it is a template (checked at parse).
    #[serde(skip)]
    pub template: Option<String>,
    /// SHA-256 of its bytes (part of the run identity).
    pub sha256: String,
}

/// A file the command line names (the driver script, a solver input): hashed so that an edited
/// driver is seen by `--resume` and `merge`.
#[derive(Debug, Clone, Serialize)]
pub struct ProgramFile {
    /// 1-based position in `run` (argv), or 0 for a word of a shell line.
    pub arg: usize,
    /// The file as the command line names it (after `{scene_dir}`), relative to the scene's folder.
    pub name: String,
    /// Where it was read from (not part of the identity).
    #[serde(skip)]
    pub path: PathBuf,
    /// SHA-256 of its bytes.
    pub sha256: String,
}

/// A parsed command scene: the model's part.
#[derive(Debug, Clone, Serialize)]
pub struct CommandScene {
    /// The command line (argv, or one shell line).
    pub run: Vec<String>,
    /// Whether `run` is one line for `sh -c`.
    pub shell: bool,
    /// Parameters file format and name.
    pub parameters_format: ParamsFormat,
    /// File name in the work directory.
    pub parameters_file: String,
    /// Results file format.
    pub results_format: ResultsFormat,
    /// File name in the work directory.
    pub results_file: String,
    /// Files copied into each work directory.
    pub files: Vec<CopiedFile>,
    /// Files named by the command line, hashed (part of the run identity).
    pub programs: Vec<ProgramFile>,
    /// Work directory template (relative to the run's folder).
    pub work_directory: String,
    /// Which work directories stay.
    pub keep: Keep,
    /// Per-attempt limit, s (None: no limit).
    pub timeout: Option<f64>,
    /// Cases at once.
    pub jobs: usize,
    /// Attempts after a failure.
    pub retries: u32,
    /// Inputs.
    pub parameters: Vec<Parameter>,
    /// Outputs.
    pub responses: Vec<Response>,
    /// The objective: response index and whether larger is better.
    pub objective: (usize, bool),
    /// The scene's folder (the default `{scene_dir}`; files are read relative to it). Not part
    /// of the run identity: a checkout moved elsewhere resumes and merges.
    #[serde(skip)]
    pub scene_dir: PathBuf,
    /// Base values (NaN: swept).
    pub base: Vec<f64>,
}

/// Largest command sweep: an external program per case; beyond this a reduced model is the
/// tool (and the engine's run-time estimate, which evaluates a sample, never applies).
pub const MAX_COMMAND_CASES: u64 = 100_000;

/// Placeholders every command line and work directory may use besides the parameter names.
pub const PLACEHOLDERS: &[&str] = &["case", "parameters", "results", "work_directory", "scene_dir", "attempt"];

/// Columns the sweep engine and this model write beside the parameters and responses
/// (`case`, a design's `replicates` and `run_order`, the model's `status`, `attempts` and
/// `message`); with `x_<factor>` and `i_<axis>` for every parameter, a parameter or response
/// may not take these names (results.csv would hold two columns of one name).
pub const ENGINE_COLUMNS: &[&str] = &["case", "status", "attempts", "message", "replicates", "run_order"];

/// File names softsweep itself writes in a work directory.
pub const WORK_FILES: &[&str] = &["stdout.txt", "stderr.txt", WORK_MARKER];

/// The marker softsweep writes first into every work directory it makes: the run identity,
/// the case, the attempt and the attempt's token (see `process`). A folder at a work
/// directory's path without it was not made by softsweep and is never removed.
pub const WORK_MARKER: &str = ".softsweep-work.json";

/// A duration: "900s", "15min", "2h", "1.5 h" or a number of seconds.
pub fn parse_duration(v: &toml::Value) -> Result<f64, String> {
    let s = match v {
        toml::Value::Integer(i) => *i as f64,
        toml::Value::Float(f) => *f,
        toml::Value::String(t) => {
            let t = t.trim();
            // The unit is the trailing run of letters; the number before it may have an
            // exponent ("1e3ms", "1.5e-1 h").
            let split = t.trim_end_matches(|c: char| c.is_ascii_alphabetic()).len();
            let (num, unit) = (t[..split].trim(), t[split..].trim());
            let x: f64 = num.parse().map_err(|_| format!("expected a duration such as \"900s\", \"15min\" or \"2h\", got {t:?}"))?;
            let scale = match unit {
                "" | "s" | "sec" => 1.0,
                "ms" => 1e-3,
                "min" | "m" => 60.0,
                "h" => 3600.0,
                other => return Err(format!("unknown time unit `{other}` in {t:?}; expected ms, s, min or h")),
            };
            x * scale
        }
        other => return Err(format!("expected a duration such as \"900s\" or a number of seconds, got {other}")),
    };
    // A year at most: beyond it a timeout is a typo (and Duration arithmetic stays finite).
    if s.is_finite() && s > 0.0 && s <= 366.0 * 86_400.0 {
        Ok(s)
    } else {
        Err(format!("expected a positive duration of at most a year, got {} s", crate::output::fmt_f64(s)))
    }
}

/// Whether `name` can be a parameter or response name (a column, a placeholder, a key).
fn check_name(name: &str) -> Result<(), String> {
    let ok = !name.is_empty() && name.chars().next().is_some_and(|c| c.is_ascii_alphabetic() || c == '_') && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    if ok {
        Ok(())
    } else {
        Err(format!("expected a name of letters, digits and `_` starting with a letter or `_`, got {name:?}"))
    }
}

/// The placeholders of a `{...}` template (`{{` and `}}` are literal braces): each name and
/// its byte offset, or the offset and message of a malformed one.
pub fn placeholders(t: &str) -> Result<Vec<(usize, String)>, (usize, String)> {
    let b = t.as_bytes();
    let mut out = vec![];
    let mut i = 0;
    while i < b.len() {
        match b[i] {
            b'{' if b.get(i + 1) == Some(&b'{') => i += 2,
            b'}' if b.get(i + 1) == Some(&b'}') => i += 2,
            b'{' => {
                let Some(j) = t[i + 1..].find('}') else { return Err((i, "a `{` without its `}` (write `{{` for a literal brace)".into())) };
                out.push((i, t[i + 1..i + 1 + j].to_string()));
                i += j + 2;
            }
            b'}' => return Err((i, "a `}` without its `{` (write `}}` for a literal brace)".into())),
            _ => i += 1,
        }
    }
    Ok(out)
}

/// Replace the placeholders of `t` by `value(name)` (checked at parse: every name is known).
pub fn substitute(t: &str, value: &dyn Fn(&str) -> String) -> String {
    let mut out = String::with_capacity(t.len());
    let b = t.as_bytes();
    let mut i = 0;
    let mut last = 0;
    while i < b.len() {
        match b[i] {
            b'{' if b.get(i + 1) == Some(&b'{') => {
                out.push_str(&t[last..i + 1]);
                i += 2;
                last = i;
            }
            b'}' if b.get(i + 1) == Some(&b'}') => {
                out.push_str(&t[last..i + 1]);
                i += 2;
                last = i;
            }
            b'{' => {
                let j = t[i + 1..].find('}').map(|j| i + 1 + j).unwrap_or(b.len() - 1);
                out.push_str(&t[last..i]);
                out.push_str(&value(&t[i + 1..j]));
                i = j + 1;
                last = i;
            }
            _ => i += 1,
        }
    }
    out.push_str(&t[last..]);
    out
}

/// The `{{name}}` fields of a template file's text: (byte offset, name).
pub fn template_fields(text: &str) -> Vec<(usize, String)> {
    let mut out = vec![];
    let mut from = 0;
    while let Some(i) = text[from..].find("{{") {
        let at = from + i;
        match text[at + 2..].find("}}") {
            Some(j) if !text[at + 2..at + 2 + j].contains('\n') => {
                out.push((at, text[at + 2..at + 2 + j].trim().to_string()));
                from = at + 2 + j + 2;
            }
            _ => {
                out.push((at, String::new()));
                from = at + 2;
            }
        }
    }
    out
}

/// Fill a template file's `{{name}}` fields.
pub fn fill_template(text: &str, value: &dyn Fn(&str) -> String) -> String {
    let mut out = String::with_capacity(text.len());
    let mut from = 0;
    for (at, name) in template_fields(text) {
        let end = at + 2 + text[at + 2..].find("}}").unwrap_or(0) + 2;
        out.push_str(&text[from..at]);
        out.push_str(&value(&name));
        from = end;
    }
    out.push_str(&text[from..]);
    out
}

/// Whether a relative path stays inside the folder it is joined to (only plain components).
pub fn stays_inside(p: &str) -> bool {
    let path = Path::new(p);
    !p.is_empty() && path.components().all(|c| matches!(c, Component::Normal(_)))
}

/// The files the command line names, hashed: every argument (every word of a shell line) that,
/// with `{scene_dir}` filled and no other placeholder, names an existing file read from the
/// scene's folder (a program found on PATH, such as `python3`, is not hashed).
fn program_files(run: &[String], shell: bool, scene_dir: &Path) -> Result<Vec<ProgramFile>, String> {
    let words: Vec<(usize, String)> = if shell {
        run.iter().flat_map(|l| l.split_whitespace().map(|w| (0, w.trim_matches(['\'', '"']).to_string())).collect::<Vec<_>>()).collect()
    } else {
        run.iter().enumerate().map(|(i, a)| (i + 1, a.clone())).collect()
    };
    let mut out = vec![];
    for (arg, w) in words {
        let Ok(ph) = placeholders(&w) else { continue };
        if ph.iter().any(|(_, n)| n != "scene_dir") {
            continue;
        }
        let filled = substitute(&w, &|_| scene_dir.display().to_string());
        if filled.is_empty() {
            continue;
        }
        let path = if Path::new(&filled).is_absolute() { PathBuf::from(&filled) } else { scene_dir.join(&filled) };
        if !path.is_file() {
            continue;
        }
        let sha256 = crate::scene::sha256_file_hex(&path).map_err(|e| format!("cannot read {} (named by the command line): {e}", path.display()))?;
        let name = path.strip_prefix(scene_dir).map(|p| p.display().to_string()).unwrap_or(filled);
        out.push(ProgramFile { arg, name, path, sha256 });
    }
    Ok(out)
}

/// Parse and validate a command scene's text.
pub fn parse(text: &str, file: &str, stem: &str) -> Result<(CommandScene, Envelope), SceneError> {
    let sf: CommandSceneFile = crate::scene::parse_toml(text, file)?;
    let inv = |key: &str, message: String| SceneError::Invalid { file: file.into(), key: key.into(), message };
    if sf.model != "command" {
        return Err(inv("model", format!("expected \"command\", got \"{}\"", sf.model)));
    }
    let c = &sf.command;
    let scene_dir = Path::new(file).parent().map(|p| if p.as_os_str().is_empty() { Path::new(".") } else { p }).unwrap_or(Path::new(".")).to_path_buf();
    let scene_dir = std::fs::canonicalize(&scene_dir).unwrap_or(scene_dir);
    // Parameters and responses.
    let mut names: Vec<String> = vec![];
    let mut parameters = vec![];
    let swept = swept_canonical(&sf.sweep, |_| None);
    let mut base = vec![];
    for (i, p) in c.parameters.iter().enumerate() {
        let key = format!("command.parameters[{}]", i + 1);
        check_name(&p.name).map_err(|m| inv(&format!("{key}.name"), m))?;
        if PLACEHOLDERS.contains(&p.name.as_str()) {
            return Err(inv(&format!("{key}.name"), format!("`{}` is a placeholder of the command line; expected another name", p.name)));
        }
        if ENGINE_COLUMNS.contains(&p.name.as_str()) {
            return Err(inv(&format!("{key}.name"), format!("`{}` is a column results.csv already has ({}); expected another name", p.name, ENGINE_COLUMNS.join(", "))));
        }
        if names.contains(&p.name) {
            return Err(inv(&format!("{key}.name"), format!("`{}` names two parameters", p.name)));
        }
        names.push(p.name.clone());
        let is_swept = swept.iter().any(|s| s == &p.name);
        let v = crate::scene::fixed_or_swept(p.value, is_swept, None).map_err(|m| inv(&format!("{key}.value"), m))?;
        for (b, what) in [(p.min, "min"), (p.max, "max")] {
            if b.is_some_and(|b| !b.is_finite()) {
                return Err(inv(&format!("{key}.{what}"), "expected a finite bound".into()));
            }
        }
        if let (Some(lo), Some(hi)) = (p.min, p.max) {
            if lo > hi {
                return Err(inv(&format!("{key}.max"), format!("expected max >= min ({lo}), got {hi}")));
            }
        }
        let allowed = p.allowed.clone().unwrap_or_default();
        if p.allowed.is_some() && allowed.is_empty() {
            return Err(inv(&format!("{key}.allowed"), "expected at least one value".into()));
        }
        if let Some(a) = allowed.iter().find(|a| !a.is_finite()) {
            return Err(inv(&format!("{key}.allowed"), format!("expected finite values, got {a}")));
        }
        let q = Parameter { name: p.name.clone(), unit: p.unit.clone().unwrap_or_else(|| "-".into()), min: p.min, max: p.max, allowed };
        // A value the scene states outright is checked now, before any case runs: a fixed
        // value, and each value an axis lists.
        if !is_swept {
            q.check(v).map_err(|m| inv(&format!("{key}.value"), m))?;
        }
        for (j, axis) in sf.sweep.iter().flat_map(|s| s.axes.iter()).enumerate() {
            if axis.key == p.name {
                for x in axis.values.iter().flatten() {
                    q.check(*x).map_err(|m| inv(&format!("sweep.axes[{}].values", j + 1), format!("{}: {m}", p.name)))?;
                }
            }
        }
        parameters.push(q);
        base.push(v);
    }
    if c.responses.is_empty() {
        return Err(inv("command.responses", "expected at least one [[command.responses]] (name = ...): what the results file holds".into()));
    }
    let mut responses = vec![];
    let mut objective = None;
    let mut rnames: Vec<String> = vec![];
    for (i, r) in c.responses.iter().enumerate() {
        let key = format!("command.responses[{}]", i + 1);
        check_name(&r.name).map_err(|m| inv(&format!("{key}.name"), m))?;
        if rnames.contains(&r.name) || names.contains(&r.name) || ENGINE_COLUMNS.contains(&r.name.as_str()) {
            return Err(inv(&format!("{key}.name"), format!("`{}` is already a column (a parameter, another response, or one of {})", r.name, ENGINE_COLUMNS.join(", "))));
        }
        rnames.push(r.name.clone());
        match r.goal.as_deref() {
            None => {}
            Some(g @ ("maximize" | "minimize")) => {
                if objective.is_some() {
                    return Err(inv(&format!("{key}.goal"), "only one response may have a goal (it ranks best.csv)".into()));
                }
                objective = Some((i, g == "maximize"));
            }
            Some(g) => return Err(inv(&format!("{key}.goal"), format!("expected \"maximize\" or \"minimize\", got {g:?}"))),
        }
        responses.push(Response { name: r.name.clone(), unit: r.unit.clone().unwrap_or_else(|| "-".into()) });
    }
    // `x_<factor>` (a design's coded values) and `i_<axis>` (a grid's indices) are columns of
    // results.csv for every parameter that is swept; no parameter or response may take them.
    let all_names = c.parameters.iter().map(|p| (&p.name, "command.parameters")).chain(c.responses.iter().map(|r| (&r.name, "command.responses")));
    for (i, (n, table)) in all_names.enumerate() {
        let idx = if i < c.parameters.len() { i + 1 } else { i + 1 - c.parameters.len() };
        for prefix in ["x_", "i_"] {
            if let Some(rest) = n.strip_prefix(prefix) {
                if names.iter().any(|p| p == rest) {
                    return Err(inv(
                        &format!("{table}[{idx}].name"),
                        format!("`{n}` is the column results.csv writes for parameter `{rest}` ({} of a swept parameter); expected another name", if prefix == "x_" { "the coded value" } else { "the grid index" }),
                    ));
                }
            }
        }
    }
    // Formats and file names.
    let parameters_format = match c.parameters_format.as_deref().unwrap_or("json") {
        "json" => ParamsFormat::Json,
        "toml" => ParamsFormat::Toml,
        "dakota" => ParamsFormat::Dakota,
        f => return Err(inv("command.parameters_format", format!("expected \"json\", \"toml\" or \"dakota\", got {f:?}"))),
    };
    let results_format = match c.results_format.as_deref().unwrap_or("json") {
        "json" => ResultsFormat::Json,
        "dakota" => ResultsFormat::Dakota,
        f => return Err(inv("command.results_format", format!("expected \"json\" or \"dakota\", got {f:?}"))),
    };
    let default_params = match parameters_format {
        ParamsFormat::Json => "params.json",
        ParamsFormat::Toml => "params.toml",
        ParamsFormat::Dakota => "params.in",
    };
    let default_results = if results_format == ResultsFormat::Json { "results.json" } else { "results.out" };
    let plain_name = |key: &str, v: &Option<String>, d: &str| -> Result<String, SceneError> {
        let n = v.clone().unwrap_or_else(|| d.to_string());
        if n.is_empty() || n.contains(['/', '\\']) || n == "." || n == ".." || n.chars().any(char::is_control) {
            return Err(inv(key, format!("expected a plain file name (no folder), got {n:?}")));
        }
        if WORK_FILES.contains(&n.as_str()) {
            return Err(inv(key, format!("{n:?} is a file softsweep writes in every work directory ({}); expected another name", WORK_FILES.join(", "))));
        }
        Ok(n)
    };
    let parameters_file = plain_name("command.parameters_file", &c.parameters_file, default_params)?;
    let results_file = plain_name("command.results_file", &c.results_file, default_results)?;
    if parameters_file == results_file {
        return Err(inv("command.results_file", "must differ from the parameters file".into()));
    }
    // Placeholders of the command line and the work directory.
    let known = |n: &str| PLACEHOLDERS.contains(&n) || names.iter().any(|p| p == n);
    let check_placeholders = |key: &str, t: &str| -> Result<(), SceneError> {
        let ph = placeholders(t).map_err(|(at, m)| inv(key, format!("at character {}: {m}", at + 1)))?;
        for (at, n) in ph {
            if !known(&n) {
                return Err(inv(key, format!("unknown placeholder `{{{n}}}` at character {}; expected one of {} or a parameter name ({})", at + 1, PLACEHOLDERS.iter().map(|p| format!("{{{p}}}")).collect::<Vec<_>>().join(", "), names.join(", "))));
            }
        }
        Ok(())
    };
    let shell = c.shell.unwrap_or(false);
    let run = match (&c.run, shell) {
        (RunLine::Argv(v), false) => {
            if v.is_empty() || v[0].is_empty() {
                return Err(inv("command.run", "expected the program and its arguments, e.g. [\"python3\", \"driver.py\", \"{parameters}\", \"{results}\"]".into()));
            }
            for (i, a) in v.iter().enumerate() {
                check_placeholders(&format!("command.run[{}]", i + 1), a)?;
            }
            // The program must exist now, not fail every case later ({scene_dir} is known now;
            // a program named by another placeholder is found when its case runs).
            let prog = &substitute(&v[0], &|n| if n == "scene_dir" { scene_dir.display().to_string() } else { format!("{{{n}}}") });
            if placeholders(prog).map(|p| p.is_empty()).unwrap_or(false) {
                let found = if prog.contains('/') {
                    let p = if Path::new(prog).is_absolute() { PathBuf::from(prog) } else { scene_dir.join(prog) };
                    p.is_file()
                } else {
                    std::env::var_os("PATH").map(|path| std::env::split_paths(&path).any(|d| d.join(prog).is_file())).unwrap_or(false)
                };
                if !found {
                    return Err(inv("command.run[1]", format!("program `{prog}` not found ({}); give a program on PATH or a path (relative paths are read from the scene's folder {})", if prog.contains('/') { "no such file" } else { "not on PATH" }, scene_dir.display())));
                }
            }
            v.clone()
        }
        (RunLine::Shell(s), true) => {
            check_placeholders("command.run", s)?;
            vec![s.clone()]
        }
        (RunLine::Shell(_), false) => return Err(inv("command.run", "a string is a shell line: give the program and its arguments as an array (no shell), or set shell = true".into())),
        (RunLine::Argv(v), true) => {
            for (i, a) in v.iter().enumerate() {
                check_placeholders(&format!("command.run[{}]", i + 1), a)?;
            }
            vec![v.join(" ")]
        }
    };
    let work_directory = c.work_directory.clone().unwrap_or_else(|| "cases/{case}".into());
    check_placeholders("command.work_directory", &work_directory)?;
    let ph = placeholders(&work_directory).unwrap_or_default();
    if !ph.iter().any(|(_, n)| n == "case") {
        return Err(inv("command.work_directory", "must contain {case}, so that no two cases share a work directory".into()));
    }
    if let Some((_, n)) = ph.iter().find(|(_, n)| ["parameters", "results", "work_directory", "attempt"].contains(&n.as_str())) {
        return Err(inv("command.work_directory", format!("`{{{n}}}` cannot be used in the work directory itself")));
    }
    let sample = substitute(&work_directory, &|n| if n == "scene_dir" { "x".into() } else { "1".into() });
    if !stays_inside(&sample) || work_directory.contains("{scene_dir}") {
        return Err(inv("command.work_directory", format!("expected a relative path inside the run's folder (no `..`, no leading `/`), got {work_directory:?}")));
    }
    let keep = match c.keep.as_deref().unwrap_or("failed") {
        "failed" => Keep::Failed,
        "all" => Keep::All,
        "none" => Keep::None,
        k => return Err(inv("command.keep", format!("expected \"failed\", \"all\" or \"none\", got {k:?}"))),
    };
    let timeout = c.timeout.as_ref().map(parse_duration).transpose().map_err(|m| inv("command.timeout", m))?;
    let cores = std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1);
    let jobs = c.jobs.unwrap_or(cores);
    if jobs == 0 || jobs > 4096 {
        return Err(inv("command.jobs", format!("expected 1 to 4096 cases at once, got {jobs}")));
    }
    let retries = c.retries.unwrap_or(0);
    if retries > 100 {
        return Err(inv("command.retries", format!("expected at most 100 retries, got {retries}")));
    }
    // Copied files and templates.
    let mut files: Vec<CopiedFile> = vec![];
    for (i, f) in c.files.iter().enumerate() {
        let key = format!("command.files[{}]", i + 1);
        let source = if Path::new(f).is_absolute() { PathBuf::from(f) } else { scene_dir.join(f) };
        let sha256 = crate::scene::sha256_file_hex(&source).map_err(|e| inv(&key, format!("cannot read {}: {e} (a file, read from the scene's folder)", source.display())))?;
        let name = Path::new(f).file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        if name.is_empty() || files.iter().any(|g| g.name == name) || name == parameters_file || name == results_file || WORK_FILES.contains(&name.as_str()) {
            return Err(inv(&key, format!("two files would be copied to the same name {name:?} in the work directory (or it is the parameters or results file)")));
        }
        files.push(CopiedFile { source, name, template: None, sha256 });
    }
    for (i, t) in c.template.iter().enumerate() {
        let key = format!("command.template[{}]", i + 1);
        let Some(k) = c.files.iter().position(|f| f == t) else {
            return Err(inv(&key, format!("{t:?} is not one of command.files (a template is a copied file whose {{{{name}}}} fields are filled)")));
        };
        let text = std::fs::read_to_string(&files[k].source).map_err(|e| inv(&key, format!("cannot read {} as text: {e}", files[k].source.display())))?;
        for (at, n) in template_fields(&text) {
            if n != "case" && !names.contains(&n) {
                let (line, col) = crate::scene::line_col(&text, at);
                return Err(SceneError::Parse {
                    file: files[k].source.display().to_string(),
                    line,
                    column: col,
                    message: format!("template field `{{{{{n}}}}}` names no parameter; expected {{{{case}}}} or one of: {}", names.join(", ")),
                });
            }
        }
        files[k].template = Some(text);
    }
    let objective = objective.unwrap_or((0, true));
    let programs = program_files(&run, shell, &scene_dir).map_err(|m| inv("command.run", m))?;
    let scene = CommandScene {
        programs,
        run,
        shell,
        parameters_format,
        parameters_file,
        results_format,
        results_file,
        files,
        work_directory,
        keep,
        timeout,
        jobs,
        retries,
        parameters,
        responses,
        objective,
        scene_dir,
        base,
    };
    if sf.run.chunk == Some(0) {
        return Err(inv("run.chunk", "expected at least 1 case per chunk".into()));
    }
    let common = sf.output.common(&scene.responses[objective.0].name);
    let env = Envelope::new(text, file, stem, sf.name.clone(), sf.description.clone(), sf.sweep.clone(), common, sf.run.clone())?;
    Ok((scene, env))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn placeholders_and_braces() {
        assert_eq!(placeholders("a{case}b{{x}}").unwrap(), vec![(1, "case".to_string())]);
        assert!(placeholders("a{case").is_err());
        assert!(placeholders("a}b").is_err());
        let s = substitute("{case}/{{lit}}/{wall}", &|n| if n == "case" { "7".into() } else { "5.5".into() });
        assert_eq!(s, "7/{lit}/5.5");
    }

    #[test]
    fn templates_fill() {
        let t = "*Param\nwall={{ wall }}\nid={{case}}\n";
        assert_eq!(template_fields(t).iter().map(|(_, n)| n.as_str()).collect::<Vec<_>>(), vec!["wall", "case"]);
        assert_eq!(fill_template(t, &|n| if n == "wall" { "5".into() } else { "3".into() }), "*Param\nwall=5\nid=3\n");
    }

    #[test]
    fn durations() {
        assert_eq!(parse_duration(&toml::Value::String("900s".into())).unwrap(), 900.0);
        assert_eq!(parse_duration(&toml::Value::String("15min".into())).unwrap(), 900.0);
        assert_eq!(parse_duration(&toml::Value::String("2 h".into())).unwrap(), 7200.0);
        assert_eq!(parse_duration(&toml::Value::Integer(5)).unwrap(), 5.0);
        assert!(parse_duration(&toml::Value::String("5 days".into())).is_err());
        assert_eq!(parse_duration(&toml::Value::String("1e3ms".into())).unwrap(), 1.0);
        assert_eq!(parse_duration(&toml::Value::String("1.5e-1 h".into())).unwrap(), 540.0);
        assert!(parse_duration(&toml::Value::String("1e9h".into())).is_err());
        assert!(parse_duration(&toml::Value::Integer(0)).is_err());
    }

    /// A scene whose one parameter is `spec` and whose sweep is `sweep`.
    fn with_parameter(spec: &str, sweep: &str) -> Result<(CommandScene, Envelope), SceneError> {
        let text = format!("model = \"command\"\n[command]\nrun = [\"true\"]\n[[command.parameters]]\nname = \"sides\"\n{spec}\n[[command.responses]]\nname = \"f\"\n{sweep}");
        parse(&text, "s.toml", "s")
    }

    #[test]
    fn allowed_values_and_stated_values_are_checked_at_parse() {
        let axis = |v: &str| format!("[[sweep.axes]]\nkey = \"sides\"\nvalues = [{v}]\n");
        let (scene, _) = with_parameter("allowed = [0, 3, 4]", &axis("0, 3, 4")).unwrap();
        let q = &scene.parameters[0];
        assert!(q.check(3.0).is_ok() && q.check(0.0).is_ok());
        assert_eq!(q.check(2.0).unwrap_err(), "expected one of 0, 3, 4, got 2");
        assert!(q.check(f64::NAN).is_err());
        let err = |spec: &str, sweep: &str| with_parameter(spec, sweep).unwrap_err().to_string();
        let e = err("allowed = [0, 3, 4]", &axis("0, 2"));
        assert!(e.contains("sweep.axes[1].values") && e.contains("sides: expected one of 0, 3, 4, got 2"), "{e}");
        let e = err("value = -1.0\nmin = 0.1", "");
        assert!(e.contains("command.parameters[1].value") && e.contains("expected a value in [0.1, inf], got -1"), "{e}");
        let e = err("value = 2.0\nallowed = [0, 3]", "");
        assert!(e.contains("command.parameters[1].value") && e.contains("expected one of 0, 3, got 2"), "{e}");
        assert!(err("value = 3.0\nallowed = []", "").contains("command.parameters[1].allowed"));
        // An axis given as a range is checked per case (`invalid`), not at parse.
        assert!(with_parameter("min = 0.0", "[[sweep.axes]]\nkey = \"sides\"\nstart = -1.0\nstop = 1.0\ncount = 3\n").is_ok());
    }

    #[test]
    fn paths_stay_inside() {
        assert!(stays_inside("cases/1"));
        assert!(!stays_inside("../x/1"));
        assert!(!stays_inside("/tmp/1"));
        assert!(!stays_inside("a/../../1"));
        assert!(!stays_inside(""));
    }
}
