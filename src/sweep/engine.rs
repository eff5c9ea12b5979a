//! A run: the cases of a sweep (all, or one shard's) evaluated chunk by chunk. Chunk c holds
//! a contiguous range of flat indices (no case list in memory); each is evaluated on the
//! chosen backend, the failure policy applied, the sinks fed, and the chunk published as a
//! file ([`super::chunk`]). `--resume` skips chunks whose file is complete and has the run's
//! identity (SHA-256 over everything that determines the results, the failure policy
//! included) and refuses a folder holding chunks of another identity. A shard leaves its
//! chunks and a `part.json`; [`merge`] checks that parts share one identity and cover every
//! case exactly once, then finalizes as a single run does, so one run and the merge of its
//! shards write the same files (timing fields aside).
//!
//! Memory: one chunk of outcomes and rows (65,536 robot cases by default: about 40 MB for three
//! segments), the best cases, and 8 bytes per heatmap cell and metric.

use super::finalize::{finalize, CellSource, Finish};
use super::shard::{chunks, parse_shard, read_part, shard_range, write_part, Part, PART_FORMAT};
use super::sink::{keep, Partial, Views};
use super::{chunk, progress::Progress, Sweep};
use crate::backend::Backend;
use crate::error::Error;
use crate::model::{Cases, CaseOutcome, Eval, Model, Precision};
use crate::scene::FailurePolicy;
use rayon::prelude::*;
use std::path::{Path, PathBuf};

/// Options of a run.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Output folder (default: the scene's output.dir, else out/<name>/).
    pub out: Option<PathBuf>,
    /// Cases per chunk (default: the scene's run.chunk, else the backend's).
    pub chunk: Option<usize>,
    /// Skip the chunks a previous run of the same identity finished.
    pub resume: bool,
    /// `K/N`: evaluate one shard.
    pub shard: Option<String>,
    /// Failure policy (default: the scene's run.on_failure, else record).
    pub on_failure: Option<FailurePolicy>,
    /// Keep the chunk files after the outputs are written.
    pub keep_chunks: bool,
    /// The results table's format (default: the scene's output.format).
    pub format: Option<crate::scene::TableFormat>,
    /// No progress output.
    pub quiet: bool,
    /// Start a run estimated to take longer than [`CONFIRM_S`] (a `--resume` is not estimated
    /// again).
    pub yes: bool,
}

/// A run estimated to take longer than this (s) starts only with `--yes`.
pub const CONFIRM_S: f64 = 3600.0;
/// Runs of fewer cases start without an estimate.
const ESTIMATE_FROM: usize = 1_000_000;

/// Seconds that evaluating the cases `span` would take on `backend`, from a timed sample of
/// cases spread evenly over them (64, then 4x more until the sample takes 0.25 s or reaches
/// 4,096 cases), and the sample's size. A GPU's sample is dominated by dispatch overhead: the
/// estimate errs long.
fn estimate<M: Model>(sw: &Sweep<M>, backend: &Backend, span: &std::ops::Range<usize>) -> Result<(f64, usize), Error> {
    let planned = span.len();
    let mut m = 64usize;
    loop {
        let m_now = m.min(planned);
        let idx: Vec<usize> = (0..m_now).map(|j| span.start + ((j as u128 * planned as u128) / m_now as u128) as usize).collect();
        let t = std::time::Instant::now();
        sw.model.evaluate(&sw.space, Cases::List(&idx), &backend.eval(&|_| {}))?;
        let dt = t.elapsed().as_secs_f64();
        if dt >= 0.25 || m_now >= 4096 || m_now == planned {
            return Ok((dt / m_now as f64 * planned as f64, m_now));
        }
        m *= 4;
    }
}

/// "3.2 h", "41 days": a duration in words.
fn human(s: f64) -> String {
    match s {
        s if s < 120.0 => format!("{s:.0} s"),
        s if s < 7200.0 => format!("{:.0} min", s / 60.0),
        s if s < 172_800.0 => format!("{:.1} h", s / 3600.0),
        s if s < 3.2e9 => format!("{:.0} days", s / 86_400.0),
        s => format!("{:.1e} years", s / 3.156e7),
    }
}

/// A whole `softsweep run`: the scene's changes, the backend and the run options.
#[derive(Debug, Clone)]
pub struct Job {
    /// Model options (`--accuracy`, `--method`, `--error-estimate`).
    pub options: crate::model::ModelOptions,
    /// `--set` overrides.
    pub sets: Vec<String>,
    /// Backend.
    pub backend: crate::backend::BackendChoice,
    /// Precision.
    pub precision: Precision,
    /// Run options.
    pub run: RunOptions,
}

impl Default for Job {
    fn default() -> Self {
        Job { options: Default::default(), sets: vec![], backend: crate::backend::BackendChoice::Cpu, precision: Precision::F64, run: RunOptions { quiet: true, ..Default::default() } }
    }
}

/// Run the scene at `path` (None: the embedded default scene) of whatever model it names.
pub fn run_path(path: Option<&Path>, job: &Job) -> Result<RunReport, Error> {
    struct Go<'a>(&'a Job, String, String, String);
    impl crate::models::Visit for Go<'_> {
        type Out = RunReport;
        fn visit<M: Model>(self) -> Result<RunReport, Error> {
            let Go(job, text, file, stem) = self;
            let mut sw = Sweep::<M>::parse(&text, &file, &stem)?;
            sw.prepare(&job.options, &job.sets)?;
            sw.model.precision_support(job.precision).map_err(|m| Error::Override { arg: format!("--precision {}", job.precision.as_str()), message: m })?;
            let backend = Backend::select(job.backend, job.precision, sw.model.gpu_support())?;
            let mut rep = run(&sw, &backend, &job.run)?;
            rep.note = backend.note.clone();
            Ok(rep)
        }
    }
    let (text, file, stem) = crate::models::scene_text(path)?;
    let name = crate::scene::model_name(&text);
    crate::models::with_model(&name, &file.clone(), Go(job, text, file, stem))
}

/// What a run or merge produced.
#[derive(Debug, Clone)]
pub struct RunReport {
    /// Output folder.
    pub dir: PathBuf,
    /// The summary written (for a shard: what it did).
    pub summary: serde_json::Value,
    /// The shard, for a sharded run.
    pub shard: Option<(usize, usize)>,
    /// Cases evaluated by this command (not resumed).
    pub evaluated: usize,
    /// Wall time of the whole command, s.
    pub elapsed_s: f64,
    /// What `--backend auto` chose, and why.
    pub note: Option<String>,
}

/// Default chunk size: the model's where it asks for one (the command model: 1), else the
/// backend's; 4 times that when a scene writes no rows (its chunk files hold only aggregates,
/// so fewer files are published for the same memory).
fn default_chunk<M: Model>(sw: &Sweep<M>, backend: &Backend) -> usize {
    if let Some(c) = sw.model.default_chunk() {
        c
    } else if sw.env.output.results {
        backend.default_chunk()
    } else {
        backend.default_chunk() * 4
    }
}

/// The results table's format: `--format`, else the scene's; a design's run always writes
/// results.csv too (`rsm` and `sobol` read it; a design's runs are few).
fn table_format<M: Model>(sw: &Sweep<M>, given: Option<crate::scene::TableFormat>) -> crate::scene::TableFormat {
    use crate::scene::TableFormat;
    match given.unwrap_or(sw.env.output.format) {
        TableFormat::Parquet if sw.space.design.is_some() => TableFormat::Both,
        f => f,
    }
}

/// Apply the failure policy to a chunk's outcomes: `abort` stops with an error naming the
/// first failed case, `retry` evaluates the failed cases again on the CPU in f64 (only where
/// that differs from how they ran) and notes it in their message, `record` keeps them.
/// Returns the number retried.
fn apply_policy<M: Model>(sw: &Sweep<M>, policy: FailurePolicy, first: usize, outs: &mut [M::Outcome], can_retry: bool) -> Result<u64, Error> {
    if policy == FailurePolicy::Record || (policy == FailurePolicy::Retry && !can_retry) {
        return Ok(0);
    }
    let failed: Vec<usize> = (0..outs.len()).filter(|&k| sw.model.failed(&outs[k])).collect();
    if failed.is_empty() {
        return Ok(0);
    }
    match policy {
        FailurePolicy::Record => Ok(0),
        FailurePolicy::Abort => {
            let o = &outs[failed[0]];
            Err(Error::CaseFailed { case: first + failed[0], status: M::STATUSES[o.status()].into(), message: o.message().into() })
        }
        FailurePolicy::Retry if !can_retry => Ok(0),
        FailurePolicy::Retry => {
            let idx: Vec<usize> = failed.iter().map(|k| first + k).collect();
            let again = sw.model.evaluate(&sw.space, Cases::List(&idx), &Eval::cpu_f64())?;
            for (&k, mut r) in failed.iter().zip(again) {
                let o = &outs[k];
                let how = if sw.model.retry_as_run() { "run again" } else { "retried on the CPU in f64" };
                r.add_note(&format!("{how} after {}: {}", M::STATUSES[o.status()], o.message()));
                outs[k] = r;
            }
            Ok(failed.len() as u64)
        }
    }
}

/// Prepare a run folder's chunks: remove a killed writer's temporaries; chunk files of another
/// identity are refused with --resume and removed without it (a fresh run); a file named like
/// a chunk that softsweep did not write is refused (never overwritten).
fn prepare_chunks(dir: &Path, ident: &str, resume: bool) -> Result<(), Error> {
    let cdir = chunk::dir_of(dir);
    std::fs::create_dir_all(&cdir).map_err(|source| Error::Output { path: cdir.clone(), source })?;
    chunk::remove_temporaries(&cdir)?;
    for p in chunk::list(dir)? {
        // A file named like a chunk without a softsweep header is not ours, and publishing
        // that chunk would replace it: refuse rather than destroy it.
        let Ok(h) = chunk::read_header(&p) else {
            return Err(Error::Chunk {
                path: p,
                message: "named like a softsweep chunk but not one (no softsweep header): a run here would replace it; move or rename it, or use another --out".into(),
            });
        };
        if resume && h.identity != ident {
            return Err(Error::Chunk {
                path: p,
                message: format!(
                    "--resume: this chunk belongs to another run (identity {}, written by softsweep {} for {}); this run's identity is {ident}: \
                     the scene, its overrides, precision, backend, chunk size, failure policy or version differ. Use another --out folder or run without --resume",
                    &h.identity[..12.min(h.identity.len())],
                    h.version,
                    h.scene
                ),
            });
        }
        if !resume {
            std::fs::remove_file(&p).map_err(|source| Error::Output { path: p.clone(), source })?;
        }
    }
    Ok(())
}

/// A chunk's result on its way to the run's totals.
enum Slot<M: Model> {
    /// Finished by an earlier run: its aggregates.
    Resumed(Partial<M::Tally>),
    /// Evaluated now: its range, aggregates and outcomes.
    Fresh(std::ops::Range<usize>, Partial<M::Tally>, Vec<M::Outcome>),
}

/// A chunk evaluated: its aggregates and outcomes.
type Evaluated<M> = (Partial<<M as Model>::Tally>, Vec<<M as Model>::Outcome>);

/// What evaluating one chunk needs (shared by the workers of a concurrent run).
struct ChunkRun<'a, M: Model> {
    sw: &'a Sweep<M>,
    backend: &'a Backend,
    policy: FailurePolicy,
    ident: &'a str,
    dir: &'a Path,
    n: usize,
    can_retry: bool,
}

impl<M: Model> ChunkRun<'_, M> {
    /// Evaluate the cases `r`, apply the failure policy and publish the chunk file; its
    /// aggregates and outcomes.
    fn evaluate(&self, r: &std::ops::Range<usize>, report: &(dyn Fn(usize) + Sync)) -> Result<Evaluated<M>, Error> {
        let sw = self.sw;
        let t = std::time::Instant::now();
        let mut outs = sw.model.evaluate(&sw.space, Cases::Range(r.clone()), &self.backend.eval(report))?;
        let retried = apply_policy(sw, self.policy, r.start, &mut outs, self.can_retry)?;
        let elapsed = t.elapsed().as_secs_f64();
        // Rows and their text in parallel (on the default sweep one chunk of 13,924 rows took
        // 65 ms on one thread after the cases' 1 s).
        let rows: Vec<Vec<crate::output::table::Cell>> =
            if sw.env.output.results { outs.par_iter().enumerate().map(|(j, o)| sw.row(r.start + j, o)).collect() } else { vec![] };
        let row_of = |case: usize| if rows.is_empty() { sw.row(case, &outs[case - r.start]) } else { rows[case - r.start].clone() };
        let mut part = Partial::of(sw, r.start, &outs, elapsed, &row_of);
        part.retried = retried;
        let header = chunk::ChunkHeader {
            format: chunk::FORMAT.into(),
            identity: self.ident.to_string(),
            version: env!("CARGO_PKG_VERSION").into(),
            model: M::NAME.into(),
            scene: sw.env.source.clone(),
            first: r.start,
            count: r.len(),
            total: self.n,
            rows: sw.env.output.results,
            sha256: String::new(),
        };
        let path = chunk::path(self.dir, r.start);
        let text = chunk::encode_rows(&rows).map_err(|m| Error::Chunk { path: path.clone(), message: m })?;
        chunk::write(&path, &header, text, &part)?;
        Ok((part, outs))
    }
}

/// `softsweep run`: evaluate the cases of a sweep (or one shard) into `opt.out`, then (unless
/// sharded) write its outputs.
pub fn run<M: Model>(sw: &Sweep<M>, backend: &Backend, opt: &RunOptions) -> Result<RunReport, Error> {
    let t0 = std::time::Instant::now();
    if opt.chunk == Some(0) {
        return Err(Error::Override { arg: "--chunk 0".into(), message: "expected at least 1 case per chunk".into() });
    }
    let n = sw.count();
    let chunk_size = opt.chunk.or(sw.env.run.chunk).unwrap_or_else(|| default_chunk(sw, backend)).max(1);
    let policy = opt.on_failure.or(sw.env.run.on_failure).unwrap_or(FailurePolicy::Record);
    let shard = opt.shard.as_deref().map(parse_shard).transpose()?;
    let ident = sw.identity(backend.precision, &backend.id(), chunk_size, policy);
    let dir = sw.out_dir(opt.out.as_deref());
    let span = shard.map(|(k, m)| shard_range(n, k, m)).unwrap_or(0..n);
    let planned = span.len();
    // A resumed run was started (with --yes where it needed one): no second estimate.
    if !opt.yes && !opt.resume && planned >= ESTIMATE_FROM {
        let (est, m) = estimate(sw, backend, &span)?;
        if est > CONFIRM_S {
            return Err(Error::Override {
                arg: "softsweep run".into(),
                message: format!(
                    "this run has {planned} cases; a timed sample of {m} of them says it would take about {} on this backend ({}, {} threads). Pass --yes to start it anyway, or split it into shards (--shard K/N) or use fewer values",
                    human(est),
                    backend.name(),
                    rayon::current_num_threads()
                ),
            });
        }
    }
    std::fs::create_dir_all(&dir).map_err(|source| Error::Output { path: dir.clone(), source })?;
    let _lock = crate::output::atomic::FolderLock::acquire(&dir)?;
    prepare_chunks(&dir, &ident, opt.resume)?;
    if shard.is_some() {
        // A shard's folder holds chunks and part.json only: a finished run found there (of
        // this scene or another) is retired before the first chunk is published, as a run
        // retires it before its outputs.
        super::finalize::retire_previous(&dir)?;
    } else if !opt.resume {
        super::shard::retire_part(&dir)?;
    }
    sw.model.begin(&crate::model::RunInfo { dir: dir.clone(), identity: ident.clone() })?;
    let plan = chunks(n, chunk_size, shard);
    let progress = Progress::new(planned as u64, opt.quiet);
    let obj = sw.model.objective();
    let k = keep(sw);
    let mut total: Partial<M::Tally> = Partial::default();
    let mut views = Views::of(sw, None);
    let mut fed = vec![];
    let can_retry = backend.gpu.is_some() || backend.precision != Precision::F64 || sw.model.retry_as_run();
    let cx = ChunkRun { sw, backend, policy, ident: &ident, dir: &dir, n, can_retry };
    // The chunks a previous run of this identity finished (their aggregates), by plan index.
    let resumed: Vec<Option<Partial<M::Tally>>> = plan
        .iter()
        .map(|r| {
            let path = chunk::path(&dir, r.start);
            if !(opt.resume && path.exists()) {
                return None;
            }
            match chunk::read::<M::Tally>(&path, &mut |_| Ok(())) {
                Ok((h, p)) if h.identity == ident && h.first == r.start && h.count == r.len() => Some(p),
                _ => None,
            }
        })
        .collect();
    let mut done = 0usize;
    let mut evaluated = 0usize;
    // Chunks are absorbed in plan order, so totals do not depend on which worker finished first.
    let mut absorb = |slot: Slot<M>| {
        match slot {
            Slot::Resumed(p) => total.merge::<M>(&p, obj.sense, k),
            Slot::Fresh(r, p, outs) => {
                views.feed(sw, r.start, &outs);
                fed.push(r.clone());
                total.merge::<M>(&p, obj.sense, k);
                evaluated += r.len();
            }
        }
    };
    let interrupted = |done: usize| Error::Interrupted { dir: dir.clone(), done, planned };
    let workers = sw.model.concurrent_chunks().max(1);
    if workers == 1 {
        for (r, res) in plan.iter().zip(resumed) {
            if let Some(p) = res {
                absorb(Slot::Resumed(p));
                done += r.len();
                progress.update(done as u64);
                continue;
            }
            if crate::interrupt::requested() {
                return Err(interrupted(done));
            }
            let base = done;
            let report = |d: usize| progress.update((base + d) as u64);
            let (p, outs) = cx.evaluate(r, &report).map_err(|e| if crate::interrupt::requested() { interrupted(done) } else { e })?;
            absorb(Slot::Fresh(r.clone(), p, outs));
            done += r.len();
            progress.update(done as u64);
        }
    } else {
        // One chunk per worker at a time (the command model: one case per chunk, one job per
        // worker); each worker publishes its chunk itself, the main thread absorbs them in order.
        let mut ready: std::collections::BTreeMap<usize, Slot<M>> = std::collections::BTreeMap::new();
        let mut queue = std::collections::VecDeque::new();
        for (i, res) in resumed.into_iter().enumerate() {
            match res {
                Some(p) => {
                    done += plan[i].len();
                    ready.insert(i, Slot::Resumed(p));
                }
                None => queue.push_back(i),
            }
        }
        progress.update(done as u64);
        let queue = std::sync::Mutex::new(queue);
        let stop = std::sync::atomic::AtomicBool::new(false);
        let mut first_error: Option<(usize, Error)> = None;
        let mut next = 0usize;
        std::thread::scope(|s| {
            let (tx, rx) = std::sync::mpsc::channel::<(usize, Result<Evaluated<M>, Error>)>();
            for _ in 0..workers.min(plan.len()) {
                let tx = tx.clone();
                let (queue, stop, cx, plan) = (&queue, &stop, &cx, &plan);
                s.spawn(move || loop {
                    if stop.load(std::sync::atomic::Ordering::SeqCst) || crate::interrupt::requested() {
                        break;
                    }
                    let Some(i) = queue.lock().ok().and_then(|mut q| q.pop_front()) else { break };
                    let res = cx.evaluate(&plan[i], &|_| {});
                    if res.is_err() {
                        stop.store(true, std::sync::atomic::Ordering::SeqCst);
                    }
                    if tx.send((i, res)).is_err() {
                        break;
                    }
                });
            }
            drop(tx);
            for (i, res) in rx {
                match res {
                    Ok((p, outs)) => {
                        done += plan[i].len();
                        progress.update(done as u64);
                        ready.insert(i, Slot::Fresh(plan[i].clone(), p, outs));
                    }
                    Err(e) => {
                        if first_error.as_ref().is_none_or(|(j, _)| i < *j) {
                            first_error = Some((i, e));
                        }
                    }
                }
                while let Some(slot) = ready.remove(&next) {
                    absorb(slot);
                    next += 1;
                }
            }
        });
        if crate::interrupt::requested() {
            return Err(interrupted(done));
        }
        if let Some((_, e)) = first_error {
            return Err(e);
        }
        // Chunks resumed after the last one evaluated (or every chunk, when all were resumed).
        while let Some(slot) = ready.remove(&next) {
            absorb(slot);
            next += 1;
        }
        debug_assert!(ready.is_empty() && next == plan.len());
    }
    progress.finish();
    let threads = rayon::current_num_threads();
    if let Some((ks, ns)) = shard {
        let p = Part {
            format: PART_FORMAT.into(),
            identity: ident.clone(),
            shard: (ks, ns),
            chunks: plan.iter().map(|r| (r.start, r.len())).collect(),
            total: n,
            chunk: chunk_size,
            scene: sw.env.source.clone(),
            stem: sw.stem.clone(),
            scene_text: sw.env.text.clone(),
            sets: sw.sets.clone(),
            options: sw.options.clone(),
            precision: backend.precision,
            backend: backend.name().into(),
            backend_id: backend.id(),
            device: backend.device(),
            threads,
            on_failure: policy,
        };
        write_part(&dir, &p)?;
        let elapsed_s = t0.elapsed().as_secs_f64();
        let summary = serde_json::json!({ "cases": planned, "shard": format!("{ks}/{ns}"), "chunks": plan.len(), "backend": backend.name(), "precision": backend.precision.as_str() });
        return Ok(RunReport { dir, summary, shard, evaluated, elapsed_s, note: None });
    }
    let fin = Finish {
        dirs: vec![dir.clone()],
        chunk_size,
        identity: ident,
        backend: backend.name().into(),
        precision: backend.precision,
        device: backend.device(),
        threads,
        on_failure: policy,
        gpu_kernel_s: backend.kernel_seconds(),
        gpu_pipeline_s: backend.pipeline_seconds(),
        t0,
        merging: false,
        format: table_format(sw, opt.format),
    };
    let source = if sw.env.output.results { CellSource::Rows } else { CellSource::Evaluate(backend) };
    let summary = finalize(sw, &fin, Some((total, views, fed)), &dir, &source)?;
    if !opt.keep_chunks {
        chunk::remove_all(&dir);
    }
    let elapsed_s = summary["elapsed_s"].as_f64().unwrap_or(0.0);
    Ok(RunReport { dir, summary, shard: None, evaluated, elapsed_s, note: None })
}

/// `softsweep merge`: combine the parts of a sharded run (folders written by `run --shard`)
/// into the outputs of one run, after checking that they are parts of one run and cover every
/// case exactly once.
pub fn merge(dirs: &[PathBuf], out: Option<&Path>, format: Option<crate::scene::TableFormat>) -> Result<RunReport, Error> {
    struct Go<'a> {
        dirs: &'a [PathBuf],
        parts: Vec<Part>,
        out: Option<&'a Path>,
        format: Option<crate::scene::TableFormat>,
    }
    impl crate::models::Visit for Go<'_> {
        type Out = RunReport;
        fn visit<M: Model>(self) -> Result<RunReport, Error> {
            merge_as::<M>(self.dirs, &self.parts, self.out, self.format)
        }
    }
    if dirs.is_empty() {
        return Err(Error::Merge("no part folders given".into()));
    }
    let parts: Vec<Part> = dirs.iter().map(|d| read_part(d)).collect::<Result<_, _>>()?;
    let p0 = &parts[0];
    for (d, p) in dirs.iter().zip(&parts).skip(1) {
        if p.identity != p0.identity {
            return Err(Error::Merge(format!(
                "{} is a part of another run than {} (identity {} vs {}): the scene, its overrides, precision, backend, chunk size, failure policy or version differ",
                d.display(),
                dirs[0].display(),
                &p.identity[..12.min(p.identity.len())],
                &p0.identity[..12.min(p0.identity.len())]
            )));
        }
    }
    let name = crate::scene::model_name(&p0.scene_text);
    crate::models::with_model(&name, &p0.scene, Go { dirs, parts: parts.clone(), out, format })
}

fn merge_as<M: Model>(dirs: &[PathBuf], parts: &[Part], out: Option<&Path>, format: Option<crate::scene::TableFormat>) -> Result<RunReport, Error> {
    let t0 = std::time::Instant::now();
    let p0 = &parts[0];
    let mut sw = Sweep::<M>::parse(&p0.scene_text, &p0.scene, &p0.stem)?;
    sw.prepare(&p0.options, &p0.sets)?;
    let ident = sw.identity(p0.precision, &p0.backend_id, p0.chunk, p0.on_failure);
    if ident != p0.identity {
        return Err(Error::Merge(format!("{}: the scene rebuilt from the part does not reproduce its identity (another softsweep version?)", dirs[0].display())));
    }
    let dir = out.map(Path::to_path_buf).unwrap_or_else(|| sw.out_dir(None));
    // The folder is held for the merge; one this merge made is removed again if it fails (a
    // refused merge leaves no folder).
    let made = !dir.exists();
    std::fs::create_dir_all(&dir).map_err(|source| Error::Output { path: dir.clone(), source })?;
    let _lock = crate::output::atomic::FolderLock::acquire(&dir)?;
    let same = |f: &dyn Fn(&Part) -> String| if parts.iter().all(|p| f(p) == f(p0)) { f(p0) } else { "mixed".into() };
    let fin = Finish {
        dirs: dirs.to_vec(),
        chunk_size: p0.chunk,
        identity: ident,
        backend: p0.backend.clone(),
        precision: p0.precision,
        device: same(&|p| p.device.clone()),
        threads: if parts.iter().all(|p| p.threads == p0.threads) { p0.threads } else { 0 },
        on_failure: p0.on_failure,
        gpu_kernel_s: None,
        gpu_pipeline_s: None,
        t0,
        merging: true,
        format: table_format(&sw, format),
    };
    let cpu = Backend::cpu(p0.precision);
    let source = if sw.env.output.results { CellSource::Rows } else { CellSource::Evaluate(&cpu) };
    let summary = match finalize(&sw, &fin, None, &dir, &source) {
        Ok(s) => s,
        Err(e) => {
            if made {
                let _ = std::fs::remove_dir_all(&dir);
            }
            return Err(e);
        }
    };
    let elapsed_s = summary["elapsed_s"].as_f64().unwrap_or(0.0);
    Ok(RunReport { dir, summary, shard: None, evaluated: 0, elapsed_s, note: None })
}
