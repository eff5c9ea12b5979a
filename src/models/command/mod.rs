//! The command model: any simulator as an external program run once per case, in the manner
//! of Dakota's fork interface (an analysis driver per case with a parameters file and a
//! results file, a work directory per case, evaluation concurrency, failure capture, restart).
//! The sweep engine gives it what it gives every model: axes and designs, chunks published
//! atomically (one case per chunk by default, so a killed run loses only the cases that were
//! running), `--resume`, shards and merge, the failure policy, best cases and heatmaps, and
//! `softsweep rsm` on the results.
//!
//! `scene.rs` (the `[command]` section and its checks), `files.rs` (parameters and results
//! files), `process.rs` (one attempt: process group, timeout, stop) and this file (a case: work
//! directory, files, attempts; the [`Model`] contract).
//!
//! A case's attempt: its work directory is made anew under the run's folder; the scene's files
//! are copied into it (templates filled); the parameters file is written; the driver runs
//! there with `SOFTSWEEP_CASE`, `SOFTSWEEP_WORK_DIR`, `SOFTSWEEP_RUN_DIR`, `SOFTSWEEP_RUN`
//! (the run identity), `SOFTSWEEP_ATTEMPT`, `SOFTSWEEP_PARAMETERS`, `SOFTSWEEP_RESULTS` and
//! `SOFTSWEEP_BIN` (this softsweep executable) added to softsweep's environment (nothing else of it changes); exit status 0 and a results
//! file holding every response as a finite number make the case `ok`.

pub mod files;
pub mod process;
pub mod scene;

use crate::error::{Error, SceneError};
use crate::model::{CaseOutcome, Cases, Eval, Invalid, Model, ModelOptions, Objective, Precision, RunInfo, Sense, SummaryContext};
use crate::output::table::{Cell, Column, Kind};
use crate::scene::{Envelope, Space};
use process::Exit;
use scene::{CommandScene, Keep, MAX_COMMAND_CASES};
use serde::{Deserialize, Serialize};
use serde_json::json;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

/// Statuses, as results.csv writes them.
pub const STATUSES: &[&str] = &["ok", "failed", "timeout", "bad_results", "invalid"];
const OK: usize = 0;
const FAILED: usize = 1;
const TIMEOUT: usize = 2;
const BAD_RESULTS: usize = 3;
const INVALID: usize = 4;

/// The values of a case: its flat index (it names the work directory) and one value per
/// parameter, in the scene's units.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CommandParams {
    /// Flat case index.
    pub case: usize,
    /// Parameter values (NaN in the base: swept).
    pub values: Vec<f64>,
}

/// The result of one case.
#[derive(Debug, Clone, PartialEq)]
pub struct CommandOutcome {
    /// Index in [`STATUSES`].
    pub status: usize,
    /// One value per response (NaN unless `ok`).
    pub values: Vec<f64>,
    /// Attempts made (0 for an invalid case).
    pub attempts: u32,
    /// Wall time of the case, all attempts, s.
    pub seconds: f64,
    /// Why, for a status other than `ok`.
    pub message: String,
}

impl CaseOutcome for CommandOutcome {
    fn status(&self) -> usize {
        self.status
    }
    fn message(&self) -> &str {
        &self.message
    }
    fn add_note(&mut self, note: &str) {
        if self.message.is_empty() {
            self.message = note.to_string();
        } else {
            self.message = format!("{}; {note}", self.message);
        }
    }
}

/// Totals of a set of cases: the wall time of each (for the summary's min, median and max)
/// and the attempts.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct CommandTally {
    /// Seconds per evaluated case.
    pub seconds: Vec<f64>,
    /// Attempts in all.
    pub attempts: u64,
    /// Cases that needed more than one attempt.
    pub repeated: u64,
}

/// The command model.
#[derive(Debug, Clone)]
pub struct CommandModel {
    /// The parsed scene.
    pub scene: CommandScene,
    /// Base values.
    base: CommandParams,
    /// The run's folder and identity, from [`Model::begin`].
    run: Arc<Mutex<Option<RunInfo>>>,
    /// Attempts made so far per case in this process (the failure policy's `retry` goes on
    /// counting where `retries` stopped).
    attempted: Arc<Mutex<std::collections::HashMap<usize, u32>>>,
}

/// Format a parameter value for a path, an argument or a template as results.csv writes it:
/// the shortest text that reads back as the same f64, in exponent form below 1e-3 and from
/// 1e7 (`1e-7`, not `0.0000001`).
pub fn value_text(v: f64) -> String {
    crate::output::fmt_f64(v)
}

/// A value quoted for `sh`.
fn shell_quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', "'\\''"))
}

impl CommandModel {
    fn names(&self) -> Vec<&str> {
        self.scene.parameters.iter().map(|p| p.name.as_str()).collect()
    }

    /// The text of placeholder `name` for a case.
    fn placeholder(&self, name: &str, p: &CommandParams, work: &Path, attempt: u32) -> String {
        let s = &self.scene;
        match name {
            "case" => p.case.to_string(),
            "parameters" => s.parameters_file.clone(),
            "results" => s.results_file.clone(),
            "work_directory" => work.display().to_string(),
            "scene_dir" => s.scene_dir.display().to_string(),
            "attempt" => attempt.to_string(),
            n => s.parameters.iter().position(|q| q.name == n).map(|i| value_text(p.values[i])).unwrap_or_default(),
        }
    }

    /// The work directory of a case (under the run's folder), or why it would leave it.
    fn work_dir(&self, run: &RunInfo, p: &CommandParams) -> Result<PathBuf, String> {
        let rel = scene::substitute(&self.scene.work_directory, &|n| self.placeholder(n, p, Path::new(""), 1));
        if !scene::stays_inside(&rel) {
            return Err(format!("the work directory {rel:?} would leave the run's folder"));
        }
        Ok(run.dir.join(rel))
    }

    /// Make the work directory of an attempt anew, after checking that nothing in its path
    /// below the run's folder is a symbolic link (a link would take the driver, and the
    /// removal of the folder, outside --out), that a folder already there is one softsweep made
    /// (it holds [`scene::WORK_MARKER`]; anything else is the user's and stops the run) and
    /// that no process of an earlier attempt there still runs (a driver's solver orphaned by a
    /// killed softsweep is killed first). The marker, with this attempt's token, is the first
    /// file written.
    fn claim(&self, run: &RunInfo, work: &Path, case: usize, attempt: u32, token: &str) -> Result<(), Error> {
        let io = |path: &Path, source: std::io::Error| Error::Output { path: path.to_path_buf(), source };
        no_links_below(&run.dir, work)?;
        match std::fs::symlink_metadata(work) {
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(io(work, e)),
            Ok(m) if m.is_dir() => {
                let Some(marker) = read_marker(work) else {
                    return Err(Error::Refused {
                        path: work.to_path_buf(),
                        message: format!(
                            "a folder softsweep did not make (it has no {}) is where case {case} would run, and a run removes its work directories: move it away, or use another --out or command.work_directory",
                            scene::WORK_MARKER
                        ),
                    });
                };
                process::stop_token(&marker.token).map_err(|m| Error::Refused { path: work.to_path_buf(), message: m })?;
                std::fs::remove_dir_all(work).map_err(|e| io(work, e))?;
            }
            Ok(_) => {
                return Err(Error::Refused {
                    path: work.to_path_buf(),
                    message: format!("a file softsweep did not write is where case {case}'s work directory would be made; move it away, or use another --out or command.work_directory"),
                })
            }
        }
        std::fs::create_dir_all(work).map_err(|e| io(work, e))?;
        no_links_below(&run.dir, work)?;
        let marker = Marker { format: MARKER_FORMAT.into(), identity: run.identity.clone(), case, attempt, token: token.to_string(), pid: std::process::id() };
        let mp = work.join(scene::WORK_MARKER);
        std::fs::write(&mp, serde_json::to_string(&marker).unwrap_or_default()).map_err(|e| io(&mp, e))
    }

    /// Fill a claimed work directory: files copied, templates filled, the parameters file
    /// written; a copied file or the driver that no longer has the hash the run's identity
    /// holds stops the run.
    fn prepare(&self, work: &Path, p: &CommandParams) -> Result<(), Error> {
        let io = |path: &Path, source: std::io::Error| Error::Output { path: path.to_path_buf(), source };
        let changed = |path: &Path| Error::Refused {
            path: path.to_path_buf(),
            message: "changed since this run started (its SHA-256 is part of the run's identity); the run stops, keeping the cases done: run again to start over with the edited file".into(),
        };
        for f in &self.scene.files {
            let to = work.join(&f.name);
            match &f.template {
                Some(text) => {
                    let filled = scene::fill_template(text, &|n| self.placeholder(n, p, work, 1));
                    std::fs::write(&to, filled).map_err(|e| io(&to, e))?;
                }
                None => {
                    // The run's identity holds the file's hash from the parse: a file edited
                    // since then would make this case another run's, so the run stops.
                    let now = crate::scene::copy_file_sha256_hex(&f.source, &to).map_err(|e| io(&to, e))?;
                    if now != f.sha256 {
                        return Err(changed(&f.source));
                    }
                }
            }
        }
        for prog in &self.scene.programs {
            if crate::scene::sha256_file_hex(&prog.path).ok().as_deref() != Some(prog.sha256.as_str()) {
                return Err(changed(&prog.path));
            }
        }
        let text = files::parameters_text(self.scene.parameters_format, &self.names(), &p.values, &self.scene.responses, p.case);
        let pf = work.join(&self.scene.parameters_file);
        std::fs::write(&pf, text).map_err(|e| io(&pf, e))
    }

    /// The argv of an attempt.
    fn argv(&self, p: &CommandParams, work: &Path, attempt: u32) -> Vec<String> {
        let s = &self.scene;
        if s.shell {
            let line = scene::substitute(&s.run[0], &|n| shell_quote(&self.placeholder(n, p, work, attempt)));
            vec!["sh".into(), "-c".into(), line]
        } else {
            s.run.iter().map(|a| scene::substitute(a, &|n| self.placeholder(n, p, work, attempt))).collect()
        }
    }

    /// Run one case: attempts until one is `ok` or `1 + retries` were made. Err only for a
    /// problem of the run (its folder cannot be written) or a stop.
    fn run_case(&self, run: &RunInfo, p: &CommandParams) -> Result<CommandOutcome, Error> {
        let s = &self.scene;
        let t0 = std::time::Instant::now();
        let n = s.responses.len();
        let work = match self.work_dir(run, p) {
            Ok(w) => w,
            Err(m) => return Ok(CommandOutcome { status: INVALID, values: vec![f64::NAN; n], attempts: 0, seconds: 0.0, message: m }),
        };
        let mut last = (FAILED, String::new());
        let before = self.attempted.lock().map(|m| m.get(&p.case).copied().unwrap_or(0)).unwrap_or(0);
        let mut attempts = before;
        for attempt in (before + 1)..=(before + 1 + s.retries) {
            attempts = attempt;
            if let Ok(mut m) = self.attempted.lock() {
                m.insert(p.case, attempt);
            }
            let token = format!("{}-{}-{attempt}-{}-{}", &run.identity[..16.min(run.identity.len())], p.case, std::process::id(), process::nonce());
            self.claim(run, &work, p.case, attempt, &token)?;
            self.prepare(&work, p)?;
            let results = work.join(&s.results_file);
            let abs = std::fs::canonicalize(&work).unwrap_or(work.clone());
            let env: Vec<(String, String)> = vec![
                ("SOFTSWEEP_CASE".into(), p.case.to_string()),
                ("SOFTSWEEP_WORK_DIR".into(), abs.display().to_string()),
                ("SOFTSWEEP_RUN_DIR".into(), std::fs::canonicalize(&run.dir).unwrap_or(run.dir.clone()).display().to_string()),
                ("SOFTSWEEP_RUN".into(), run.identity.clone()),
                ("SOFTSWEEP_ATTEMPT".into(), attempt.to_string()),
                ("SOFTSWEEP_PARAMETERS".into(), s.parameters_file.clone()),
                ("SOFTSWEEP_RESULTS".into(), s.results_file.clone()),
                ("SOFTSWEEP_BIN".into(), std::env::current_exe().map(|p| p.display().to_string()).unwrap_or_else(|_| "softsweep".into())),
                (process::TOKEN_VAR.into(), token.clone()),
            ];
            let argv = self.argv(p, &abs, attempt);
            let exit = process::run(&argv, &abs, &env, &token, s.timeout, &crate::interrupt::requested);
            last = match exit {
                Exit::Stopped => return Err(Error::Interrupted { dir: run.dir.clone(), done: 0, planned: 0 }),
                Exit::Success => match std::fs::read_to_string(&results) {
                    Err(e) => (BAD_RESULTS, format!("no results file {} ({e})", s.results_file)),
                    Ok(text) => match files::read_results(s.results_format, &text, &s.responses) {
                        Ok(values) => {
                            let seconds = t0.elapsed().as_secs_f64();
                            if s.keep != Keep::All {
                                let _ = std::fs::remove_dir_all(&work);
                            }
                            let message = if attempt > 1 { format!("ok on attempt {attempt}") } else { String::new() };
                            return Ok(CommandOutcome { status: OK, values, attempts, seconds, message });
                        }
                        Err(m) => (BAD_RESULTS, format!("{}: {m}", s.results_file)),
                    },
                },
                Exit::Failed(why) => {
                    let err = process::tail(&abs.join("stderr.txt"), 5);
                    (FAILED, if err.is_empty() { why } else { format!("{why}; stderr: {err}") })
                }
                Exit::Timeout(limit) => (TIMEOUT, format!("killed after the {limit} s timeout")),
                Exit::NotStarted(m) => (FAILED, m),
                // Out of file descriptors or processes: the run's problem, not the case's; the
                // case is not recorded, so --resume runs it.
                Exit::Resources(m) => return Err(Error::Refused { path: work.clone(), message: format!("{m}; the run stops (the case is not recorded: lower command.jobs or raise the limit, then --resume)") }),
            };
        }
        if s.keep == Keep::None {
            let _ = std::fs::remove_dir_all(&work);
        }
        let (status, mut message) = last;
        if attempts > 1 {
            message = format!("{message} (after {attempts} attempts)");
        }
        Ok(CommandOutcome { status, values: vec![f64::NAN; n], attempts, seconds: t0.elapsed().as_secs_f64(), message })
    }

    /// Check one parameter's value: finite, within its bounds, one of its allowed values.
    fn check_one(&self, key: usize, v: f64) -> Result<(), Invalid> {
        let q = &self.scene.parameters[key];
        q.check(v).map_err(|m| Invalid::new(q.name.clone(), m))
    }

    /// Check every value of a case (NaN skipped with `skip_nan`: an axis sets it).
    fn check(&self, p: &CommandParams, skip_nan: bool) -> Result<(), Invalid> {
        for (k, &v) in p.values.iter().enumerate() {
            if !(skip_nan && v.is_nan()) {
                self.check_one(k, v)?;
            }
        }
        Ok(())
    }

    fn invalid_outcome(&self, why: &Invalid) -> CommandOutcome {
        CommandOutcome { status: INVALID, values: vec![f64::NAN; self.scene.responses.len()], attempts: 0, seconds: 0.0, message: why.to_string() }
    }
}

/// Format of [`Marker`].
const MARKER_FORMAT: &str = "softsweep-work-1";

/// What softsweep writes first into a work directory it makes ([`scene::WORK_MARKER`]).
#[derive(Debug, Clone, Serialize, Deserialize)]
struct Marker {
    format: String,
    /// The run identity.
    identity: String,
    case: usize,
    attempt: u32,
    /// The attempt's token ([`process::TOKEN_VAR`] in every process of the attempt).
    token: String,
    /// softsweep's process.
    pid: u32,
}

/// The marker of a work directory softsweep made, if it is one.
fn read_marker(work: &Path) -> Option<Marker> {
    let p = work.join(scene::WORK_MARKER);
    let m = std::fs::symlink_metadata(&p).ok()?;
    if !m.is_file() {
        return None;
    }
    let text = std::fs::read_to_string(&p).ok()?;
    serde_json::from_str::<Marker>(&text).ok().filter(|m| m.format == MARKER_FORMAT)
}

/// Refuse a path below `root` any component of which (below `root`) is a symbolic link.
fn no_links_below(root: &Path, path: &Path) -> Result<(), Error> {
    let Ok(rel) = path.strip_prefix(root) else {
        return Err(Error::Refused { path: path.to_path_buf(), message: format!("not inside the run's folder {}", root.display()) });
    };
    let mut at = root.to_path_buf();
    for c in rel.components() {
        at.push(c);
        match std::fs::symlink_metadata(&at) {
            Ok(m) if m.file_type().is_symlink() => {
                return Err(Error::Refused {
                    path: at.clone(),
                    message: format!(
                        "a symbolic link on the way to a work directory: the driver would run, and softsweep would remove its folder, outside the run's folder {}; remove the link or use another --out",
                        root.display()
                    ),
                })
            }
            Ok(_) => {}
            Err(_) => break,
        }
    }
    Ok(())
}

impl Model for CommandModel {
    const NAME: &'static str = "command";
    const STATUSES: &'static [&'static str] = STATUSES;
    const MAX_CASES: u64 = MAX_COMMAND_CASES;
    type Key = usize;
    type Params = CommandParams;
    type Case = CommandParams;
    type Outcome = CommandOutcome;
    type Tally = CommandTally;

    fn parse(text: &str, file: &str, stem: &str) -> Result<(Self, Envelope), SceneError> {
        let (scene, env) = scene::parse(text, file, stem)?;
        let base = CommandParams { case: 0, values: scene.base.clone() };
        Ok((CommandModel { scene, base, run: Arc::new(Mutex::new(None)), attempted: Arc::default() }, env))
    }
    fn base(&self) -> &CommandParams {
        &self.base
    }
    fn base_mut(&mut self) -> &mut CommandParams {
        &mut self.base
    }
    fn apply_options(&mut self, opt: &ModelOptions) -> Result<(), Error> {
        let refuse = |arg: &str| Err(Error::Override { arg: arg.into(), message: "a command scene runs your program as it is: its accuracy and method are the program's own settings (a parameter or a template field)".into() });
        if opt.method.is_some() {
            return refuse("--method");
        }
        if opt.error_estimate {
            return refuse("--error-estimate");
        }
        if opt.accuracy.is_some() {
            return refuse("--accuracy");
        }
        Ok(())
    }
    /// Everything but `jobs` and `keep` (how many cases run at once and which work directories
    /// stay do not change a result: a run resumed on a bigger node with more jobs continues).
    /// The scene's folder and the absolute paths of its files are not in it (their contents'
    /// hashes are): a checkout moved elsewhere resumes and merges.
    fn identity(&self) -> serde_json::Value {
        let mut scene = json!(self.scene);
        if let Some(m) = scene.as_object_mut() {
            m.remove("jobs");
            m.remove("keep");
        }
        json!({ "command": scene, "base": self.base.values })
    }
    fn describe(&self) -> String {
        let s = &self.scene;
        format!(
            "external command `{}` ({} parameters, {} responses; {} at once, {} retries, timeout {})",
            s.run.join(" "),
            s.parameters.len(),
            s.responses.len(),
            s.jobs,
            s.retries,
            s.timeout.map(|t| format!("{t} s")).unwrap_or_else(|| "none".into())
        )
    }

    fn parse_key(&self, name: &str) -> Result<usize, String> {
        let n = name.strip_prefix("command.parameters.").unwrap_or(name);
        self.scene.parameters.iter().position(|p| p.name == n).ok_or_else(|| {
            format!("unknown key `{name}`; expected a parameter of [[command.parameters]]: {}", self.names().join(", "))
        })
    }
    fn canonical(&self, key: usize) -> String {
        self.scene.parameters[key].name.clone()
    }
    fn unit(&self, key: usize) -> String {
        self.scene.parameters[key].unit.clone()
    }
    fn set(&self, p: &mut CommandParams, key: usize, v: f64) {
        p.values[key] = v;
    }
    fn validate(&self, p: &CommandParams) -> Result<(), Invalid> {
        self.check(p, false)
    }
    fn validate_base(&self) -> Result<(), Invalid> {
        // Swept values are NaN in the base; the others are checked.
        self.check(&self.base, true)
    }
    fn check_set_value(&self, key: usize, v: f64) -> Result<(), String> {
        self.check_one(key, v).map_err(|e| e.message)
    }
    fn params_at(&self, space: &Space<usize>, idx: usize) -> CommandParams {
        let mut p = self.base.clone();
        p.case = idx;
        for (k, v) in space.assignments(idx) {
            self.set(&mut p, k, v);
        }
        p
    }
    fn resolve(&self, p: &CommandParams) -> CommandParams {
        p.clone()
    }

    fn eval(&self, case: &CommandParams, _precision: Precision) -> CommandOutcome {
        let run = self.run.lock().ok().and_then(|r| r.clone());
        let Some(run) = run else {
            return CommandOutcome { status: FAILED, values: vec![f64::NAN; self.scene.responses.len()], attempts: 0, seconds: 0.0, message: "a command scene runs only through `softsweep run` (it needs the run's folder)".into() };
        };
        match self.run_case(&run, case) {
            Ok(o) => o,
            Err(e) => CommandOutcome { status: FAILED, values: vec![f64::NAN; self.scene.responses.len()], attempts: 0, seconds: 0.0, message: e.to_string() },
        }
    }
    fn invalid(&self, why: &Invalid) -> CommandOutcome {
        self.invalid_outcome(why)
    }
    fn failed(&self, o: &CommandOutcome) -> bool {
        matches!(o.status, FAILED | TIMEOUT | BAD_RESULTS)
    }
    fn default_chunk(&self) -> Option<usize> {
        Some(1)
    }
    fn concurrent_chunks(&self) -> usize {
        self.scene.jobs
    }
    fn begin(&self, run: &RunInfo) -> Result<(), Error> {
        crate::interrupt::install().map_err(Error::Unsupported)?;
        process::reserve_descriptors(self.scene.jobs).map_err(|m| Error::Refused { path: run.dir.clone(), message: m })?;
        if let Ok(mut r) = self.run.lock() {
            *r = Some(run.clone());
        }
        Ok(())
    }
    fn retry_as_run(&self) -> bool {
        true
    }
    fn precision_support(&self, precision: Precision) -> Result<(), String> {
        match precision {
            Precision::F64 => Ok(()),
            _ => Err("a command scene runs your program, which computes in the precision it was written for; --precision f32 would change nothing (leave it out)".into()),
        }
    }
    fn gpu_support(&self) -> Result<(), String> {
        Err("a command scene runs your program, on the CPU it asks for; there is no GPU kernel to choose".into())
    }
    /// The cases in order, one after another in the calling thread (the engine runs
    /// `jobs` chunks at once); a stop ends the chunk with an error.
    fn evaluate(&self, space: &Space<usize>, cases: Cases, ev: &Eval) -> Result<Vec<CommandOutcome>, Error> {
        if ev.gpu.is_some() {
            return Err(Error::Unsupported(format!("--backend gpu: {}", self.gpu_support().err().unwrap_or_default())));
        }
        let run = self.run.lock().ok().and_then(|r| r.clone()).ok_or_else(|| Error::Unsupported("a command scene runs only through `softsweep run` (it needs the run's folder); `refine`, `robust` and the estimate do not run it".into()))?;
        let mut out = Vec::with_capacity(cases.len());
        for k in 0..cases.len() {
            let p = self.params_at(space, cases.get(k));
            let o = match self.validate(&p) {
                Err(e) => self.invalid_outcome(&e),
                Ok(()) => self.run_case(&run, &p)?,
            };
            out.push(o);
            (ev.progress)(k + 1);
        }
        Ok(out)
    }

    fn columns(&self, space: &Space<usize>) -> Vec<Column> {
        let mut h: Vec<Column> = space.swept().iter().map(|(name, _)| Column::new(*name, Kind::Float, true)).collect();
        h.push(Column::new("status", Kind::Text, true));
        h.extend(self.scene.responses.iter().map(|r| Column::new(r.name.clone(), Kind::Float, true)));
        h.push(Column::new("attempts", Kind::Int, true));
        h.push(Column::new("message", Kind::Text, true));
        h
    }
    fn row(&self, space: &Space<usize>, idx: usize, o: &CommandOutcome, out: &mut Vec<Cell>) {
        out.extend(space.swept_values(idx).into_iter().map(Cell::Float));
        out.push(Cell::Str(STATUSES[o.status]));
        out.extend(o.values.iter().map(|v| if o.status == OK { Cell::Float(*v) } else { Cell::Empty }));
        out.push(Cell::Int(o.attempts as i64));
        out.push(Cell::Text(o.message.clone()));
    }
    fn metrics(&self) -> Vec<String> {
        self.scene.responses.iter().map(|r| r.name.clone()).collect()
    }
    fn metric(&self, o: &CommandOutcome, name: &str) -> f64 {
        match self.scene.responses.iter().position(|r| r.name == name) {
            Some(i) if o.status == OK => o.values[i],
            _ => f64::NAN,
        }
    }
    fn status_has_values(&self, status: usize) -> bool {
        status == OK
    }
    fn objective(&self) -> Objective {
        let (i, max) = self.scene.objective;
        Objective { metric: self.scene.responses[i].name.clone(), sense: if max { Sense::Maximize } else { Sense::Minimize } }
    }
    fn tally(&self, t: &mut CommandTally, o: &CommandOutcome) {
        if o.attempts > 0 {
            t.seconds.push(o.seconds);
        }
        t.attempts += o.attempts as u64;
        if o.attempts > 1 {
            t.repeated += 1;
        }
    }
    fn merge_tally(a: &mut CommandTally, b: &CommandTally) {
        a.seconds.extend_from_slice(&b.seconds);
        a.attempts += b.attempts;
        a.repeated += b.repeated;
    }
    fn summary(&self, t: &CommandTally, _cx: &SummaryContext) -> serde_json::Map<String, serde_json::Value> {
        let s = &self.scene;
        let mut secs = t.seconds.clone();
        secs.sort_by(f64::total_cmp);
        let median = match secs.len() {
            0 => None,
            n if n % 2 == 1 => Some(secs[n / 2]),
            n => Some(0.5 * (secs[n / 2 - 1] + secs[n / 2])),
        };
        let v = json!({
            "command": {
                "run": s.run, "shell": s.shell, "jobs": s.jobs, "retries": s.retries, "timeout_s": s.timeout,
                "parameters_format": s.parameters_format, "results_format": s.results_format,
                "work_directory": s.work_directory, "keep": s.keep,
                "parameters": s.parameters, "responses": s.responses,
            },
            "case_timing": {
                "cases": secs.len(),
                "min_s": secs.first(), "median_s": median, "max_s": secs.last(),
                "total_s": secs.iter().sum::<f64>(),
                "attempts": t.attempts, "cases_with_retries": t.repeated,
            },
        });
        v.as_object().cloned().unwrap_or_default()
    }
    fn axis_label(&self, name: &str, key: usize) -> String {
        let u = self.unit(key);
        if u == "-" {
            name.to_string()
        } else {
            format!("{name} ({u})")
        }
    }
}
