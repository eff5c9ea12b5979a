//! Sweeps that outgrow one run (issue 8): streamed in fixed-size chunks, resumable, sharded.
//!
//! A robot sweep is evaluated chunk by chunk: chunk c holds the cases
//! [c * chunk, min(n, (c + 1) * chunk)), generated from their flat index (no case list in
//! memory). Each chunk is published atomically (written to a temporary name, fsynced,
//! renamed) as `chunks/c-<c>.csv`: a first line `# {header JSON}` (format, run identity, case
//! range), the results.csv rows of its cases, and a last line `# {footer JSON}` (status
//! counts, work, best case, evaluation time). The run identity is a SHA-256 over the version,
//! the resolved scene (after --set, --method, --accuracy), the output options, the precision,
//! the backend and the chunk size: `--resume` skips chunks whose file is complete and has the
//! same identity, and refuses a folder holding chunks of another identity.
//!
//! `--shard K/N` evaluates the chunks c with c mod N = K (each case in exactly one shard) and
//! leaves them with a `part.json`; `softsweep merge DIR...` checks that the parts share one
//! identity and cover every chunk exactly once, then [`finalize`]s: results.csv is the chunks'
//! rows in order, summary.json and the heatmaps come from the footers and the rows. A single
//! run finalizes the same way, so one run and the merge of its shards are byte-identical
//! except for timing fields.
//!
//! Memory: one chunk of outcomes and rows (`DEFAULT_CHUNK` = 65,536 cases: about 40 MB for
//! three segments) plus, for heatmaps, 8 bytes per drawn cell and metric; views with more
//! than [`MAX_HEATMAP_CELLS`] cells are not drawn (summary.json says so).

use crate::error::Error;
use crate::output::atomic::write_atomic;
use crate::output::{heatmap, results, summary};
use crate::scene::Scene;
use crate::sim::{ErrorEstimate, Outcome, Status};
use serde::{Deserialize, Serialize};
use std::io::BufRead;
use std::path::{Path, PathBuf};

/// Cases per chunk on the CPU unless `--chunk` says otherwise.
pub const DEFAULT_CHUNK: usize = 65_536;
/// Cases per chunk on the GPU (about 160 MB of outcomes on the host).
pub const DEFAULT_GPU_CHUNK: usize = 262_144;
/// Largest heatmap view drawn (cells); 8 bytes per cell and metric are held while drawing.
pub const MAX_HEATMAP_CELLS: usize = 4 << 20;
const FORMAT: &str = "softsweep-chunk-1";

/// First line of a chunk file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChunkHeader {
    /// File format.
    pub format: String,
    /// Run identity (see the module docs).
    pub identity: String,
    /// softsweep version that wrote it.
    pub version: String,
    /// Scene source.
    pub scene: String,
    /// Chunk number.
    pub chunk: usize,
    /// First case.
    pub first: usize,
    /// Cases in this chunk.
    pub count: usize,
    /// Cases in the whole sweep.
    pub total: usize,
}

/// Aggregates of a set of cases (a chunk's footer, or the merge of all).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Aggregate {
    /// Cases.
    pub cases: u64,
    /// Cases per status, in `Status::ALL` order.
    pub status_counts: [u64; 7],
    /// Cases visiting a non-monotone accumulator range.
    pub nonmonotone: u64,
    /// Work counters (steps, rejected, rhs_evals, jac_evals).
    pub work: [u64; 4],
    /// Best case: (index, J_vol) among cases with an objective (largest J, lowest index).
    pub best: Option<(usize, f64)>,
    /// The best case as summary.json writes it.
    pub best_json: Option<serde_json::Value>,
    /// Evaluation time of these cases, s.
    pub elapsed_s: f64,
    /// Largest per-case j_vol_err (when the estimate is on).
    pub est_max: Option<f64>,
}

impl Aggregate {
    /// Aggregate of one chunk's outcomes (`first` = flat index of the first).
    pub fn of(scene: &Scene, first: usize, outcomes: &[Outcome], est: Option<&[ErrorEstimate]>, elapsed_s: f64) -> Aggregate {
        let mut a = Aggregate { cases: outcomes.len() as u64, elapsed_s, ..Default::default() };
        for (k, o) in outcomes.iter().enumerate() {
            a.status_counts[Status::ALL.iter().position(|s| *s == o.status).unwrap_or(6)] += 1;
            a.nonmonotone += o.nonmonotone as u64;
            a.work[0] += o.stats.steps;
            a.work[1] += o.stats.rejected;
            a.work[2] += o.stats.rhs_evals;
            a.work[3] += o.stats.jac_evals;
            if o.status.has_objective() && o.j_vol.is_finite() && a.best.is_none_or(|(_, j)| o.j_vol > j) {
                a.best = Some((first + k, o.j_vol));
                a.best_json = Some(summary::case_json(scene, first + k, o));
            }
        }
        if let Some(e) = est {
            a.est_max = Some(e.iter().filter_map(|e| e.j_vol_err).fold(0.0f64, f64::max));
        }
        a
    }
    /// Merge a later chunk's aggregate (ties keep the lower case index).
    pub fn merge(&mut self, o: &Aggregate) {
        self.cases += o.cases;
        for (a, b) in self.status_counts.iter_mut().zip(o.status_counts) {
            *a += b;
        }
        self.nonmonotone += o.nonmonotone;
        for (a, b) in self.work.iter_mut().zip(o.work) {
            *a += b;
        }
        if let Some((i, j)) = o.best {
            if self.best.is_none_or(|(bi, bj)| j > bj || (j == bj && i < bi)) {
                self.best = Some((i, j));
                self.best_json = o.best_json.clone();
            }
        }
        self.elapsed_s += o.elapsed_s;
        self.est_max = match (self.est_max, o.est_max) {
            (Some(a), Some(b)) => Some(a.max(b)),
            (a, b) => a.or(b),
        };
    }
}

/// What to do with cases whose integration failed (max_steps, step_too_small, non_finite).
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

/// The run identity: SHA-256 over what determines the results.
pub fn identity(scene: &Scene, precision: &str, backend: &str, chunk: usize) -> String {
    let v = serde_json::json!({
        "version": env!("CARGO_PKG_VERSION"),
        "base": scene.base,
        "axes": scene.axes,
        "output": scene.output,
        "precision": precision,
        "backend": backend,
        "chunk": chunk,
        "cases": scene.case_count(),
    });
    crate::scene::sha256_hex(&v.to_string())
}

/// Chunks of a sweep of `n` cases.
pub fn chunk_count(n: usize, chunk: usize) -> usize {
    n.div_ceil(chunk.max(1))
}

fn chunk_path(dir: &Path, c: usize) -> PathBuf {
    dir.join("chunks").join(format!("c-{c:08}.csv"))
}

fn io_err(path: &Path, source: std::io::Error) -> Error {
    Error::Output { path: path.to_path_buf(), source }
}

fn bad(path: &Path, what: String) -> Error {
    Error::Chunk { path: path.to_path_buf(), message: what }
}

/// Read a chunk's header (first line).
pub fn read_header(path: &Path) -> Result<ChunkHeader, Error> {
    let f = std::fs::File::open(path).map_err(|e| io_err(path, e))?;
    let mut line = String::new();
    std::io::BufReader::new(f).read_line(&mut line).map_err(|e| io_err(path, e))?;
    let json = line.strip_prefix("# ").ok_or_else(|| bad(path, "not a softsweep chunk (no `# {header}` first line)".into()))?;
    let h: ChunkHeader = serde_json::from_str(json.trim()).map_err(|e| bad(path, format!("unreadable chunk header: {e}")))?;
    if h.format != FORMAT {
        return Err(bad(path, format!("chunk format `{}`, expected `{FORMAT}`", h.format)));
    }
    Ok(h)
}

/// Read a whole chunk: header, rows (raw CSV lines, newline included) and footer; an
/// incomplete or inconsistent file is an error.
fn read_chunk(path: &Path, rows: &mut dyn FnMut(&str) -> Result<(), Error>) -> Result<(ChunkHeader, Aggregate), Error> {
    let h = read_header(path)?;
    let f = std::fs::File::open(path).map_err(|e| io_err(path, e))?;
    let mut r = std::io::BufReader::new(f);
    let mut line = String::new();
    r.read_line(&mut line).map_err(|e| io_err(path, e))?;
    let mut n = 0usize;
    loop {
        line.clear();
        if r.read_line(&mut line).map_err(|e| io_err(path, e))? == 0 {
            return Err(bad(path, format!("incomplete chunk: {n} of {} rows and no footer", h.count)));
        }
        if let Some(json) = line.strip_prefix("# ") {
            let a: Aggregate = serde_json::from_str(json.trim()).map_err(|e| bad(path, format!("unreadable chunk footer: {e}")))?;
            if n != h.count || a.cases as usize != h.count {
                return Err(bad(path, format!("chunk holds {n} rows, its header says {}", h.count)));
            }
            return Ok((h, a));
        }
        rows(&line)?;
        n += 1;
    }
}

/// Options of a streamed run.
#[derive(Debug, Clone)]
pub struct StreamOptions {
    /// Cases per chunk.
    pub chunk: usize,
    /// Skip finished chunks of the same identity.
    pub resume: bool,
    /// (K, N): evaluate the chunks c with c mod N = K only.
    pub shard: Option<(usize, usize)>,
}

/// Parse `K/N` (0 <= K < N).
pub fn parse_shard(s: &str) -> Result<(usize, usize), Error> {
    let e = || Error::Override { arg: format!("--shard {s}"), message: "expected K/N with 0 <= K < N, e.g. 0/3".into() };
    let (k, n) = s.split_once('/').ok_or_else(e)?;
    let (k, n): (usize, usize) = (k.trim().parse().map_err(|_| e())?, n.trim().parse().map_err(|_| e())?);
    if n == 0 || k >= n {
        return Err(e());
    }
    Ok((k, n))
}

/// A shard's manifest (`part.json`): what `softsweep merge` needs to rebuild the run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Part {
    /// Run identity.
    pub identity: String,
    /// Shard K of N.
    pub shard: (usize, usize),
    /// Chunks of this part.
    pub chunks: Vec<usize>,
    /// Cases in the sweep.
    pub total: usize,
    /// Cases per chunk.
    pub chunk: usize,
    /// Scene source (file path or the embedded default's name).
    pub scene: String,
    /// Scene text.
    pub scene_text: String,
    /// `--set` overrides.
    pub sets: Vec<String>,
    /// `--method`.
    pub method: Option<String>,
    /// `--accuracy`.
    pub accuracy: Option<crate::scene::Accuracy>,
    /// `--error-estimate`.
    pub error_estimate: bool,
    /// Precision.
    pub precision: crate::sim::Precision,
    /// cpu / gpu.
    pub backend: String,
    /// Backend as in the identity (`cpu` or `gpu:<adapter>`).
    pub backend_id: String,
    /// Device description.
    pub device: String,
    /// Worker threads.
    pub threads: usize,
    /// Failure policy.
    pub on_failure: FailurePolicy,
}

/// Write `dir/part.json`.
pub fn write_part(dir: &Path, part: &Part) -> Result<(), Error> {
    crate::output::atomic::write_json_atomic(&dir.join("part.json"), part)
}

/// Read `dir/part.json`.
pub fn read_part(dir: &Path) -> Result<Part, Error> {
    let p = dir.join("part.json");
    let text = std::fs::read_to_string(&p).map_err(|e| Error::Merge(format!("{}: not a part of a sharded run ({e}); write parts with `softsweep run --shard K/N`", p.display())))?;
    serde_json::from_str(&text).map_err(|e| Error::Merge(format!("{}: unreadable part manifest: {e}", p.display())))
}

/// Evaluate the chunks of this run (all, or one shard's) into `dir/chunks/`, skipping finished
/// ones with --resume. `eval` evaluates a range of cases.
#[allow(clippy::type_complexity)]
pub fn run_chunks(
    scene: &Scene,
    dir: &Path,
    ident: &str,
    opt: &StreamOptions,
    eval: &mut dyn FnMut(std::ops::Range<usize>) -> Result<(Vec<Outcome>, Option<Vec<ErrorEstimate>>), Error>,
    progress: &dyn Fn(usize),
) -> Result<Vec<usize>, Error> {
    let n = scene.case_count();
    let cdir = dir.join("chunks");
    std::fs::create_dir_all(&cdir).map_err(|e| io_err(&cdir, e))?;
    // Existing files: leftovers of a killed write are removed; chunks of another identity are
    // refused with --resume and removed without it (a fresh run).
    remove_temporaries(&cdir)?;
    for e in std::fs::read_dir(&cdir).map_err(|e| io_err(&cdir, e))? {
        let p = e.map_err(|e| io_err(&cdir, e))?.path();
        let name = p.file_name().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        if !name.starts_with("c-") {
            continue;
        }
        if opt.resume {
            let h = read_header(&p)?;
            if h.identity != ident {
                return Err(bad(
                    &p,
                    format!(
                        "--resume: this chunk belongs to another run (identity {}, written by softsweep {} for {}); this run's identity is {ident}: \
                         the scene, its overrides, precision, backend, chunk size or version differ. Use another --out folder or run without --resume",
                        &h.identity[..12.min(h.identity.len())],
                        h.version,
                        h.scene
                    ),
                ));
            }
        } else {
            std::fs::remove_file(&p).map_err(|e| io_err(&p, e))?;
        }
    }
    let total = chunk_count(n, opt.chunk);
    let mine: Vec<usize> = (0..total).filter(|c| opt.shard.is_none_or(|(k, m)| c % m == k)).collect();
    let mut done = 0usize;
    for &c in &mine {
        let first = c * opt.chunk;
        let last = (first + opt.chunk).min(n);
        let path = chunk_path(dir, c);
        if opt.resume && path.exists() && read_chunk(&path, &mut |_| Ok(())).is_ok_and(|(h, _)| h.identity == ident && h.first == first && h.count == last - first) {
            done += last - first;
            progress(done);
            continue;
        }
        let t0 = std::time::Instant::now();
        let (outcomes, est) = eval(first..last)?;
        let elapsed = t0.elapsed().as_secs_f64();
        let header = ChunkHeader {
            format: FORMAT.into(),
            identity: ident.into(),
            version: env!("CARGO_PKG_VERSION").into(),
            scene: scene.source.clone(),
            chunk: c,
            first,
            count: last - first,
            total: n,
        };
        let agg = Aggregate::of(scene, first, &outcomes, est.as_deref(), elapsed);
        write_atomic(&path, |w| {
            writeln!(w, "# {}", serde_json::to_string(&header).map_err(std::io::Error::other)?)?;
            {
                let mut cw = csv::WriterBuilder::new().has_headers(false).from_writer(&mut *w);
                for (k, o) in outcomes.iter().enumerate() {
                    cw.write_record(results::row(scene, first + k, o, est.as_ref().map(|e| &e[k])))?;
                }
                cw.flush()?;
            }
            writeln!(w, "# {}", serde_json::to_string(&agg).map_err(std::io::Error::other)?)
        })?;
        done += last - first;
        progress(done);
    }
    Ok(mine)
}

/// The chunk files of the parts in `dirs`, checked: one identity, every chunk exactly once.
pub fn collect(dirs: &[PathBuf], n: usize, chunk: usize, ident: Option<&str>) -> Result<Vec<PathBuf>, Error> {
    let total = chunk_count(n, chunk);
    let mut at: Vec<Option<PathBuf>> = vec![None; total];
    let mut first_ident: Option<(String, PathBuf)> = ident.map(|i| (i.to_string(), PathBuf::from("this run")));
    for d in dirs {
        let cdir = d.join("chunks");
        let rd = std::fs::read_dir(&cdir).map_err(|e| io_err(&cdir, e))?;
        let mut names: Vec<PathBuf> = rd.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| p.file_name().is_some_and(|n| n.to_string_lossy().starts_with("c-"))).collect();
        names.sort();
        for p in names {
            let h = read_header(&p)?;
            match &first_ident {
                None => first_ident = Some((h.identity.clone(), p.clone())),
                Some((i, from)) if *i != h.identity => {
                    return Err(Error::Merge(format!(
                        "{} belongs to another run than {} (identity {} vs {}): the parts differ in scene, overrides, precision, backend, chunk size or version",
                        p.display(),
                        from.display(),
                        &h.identity[..12],
                        &i[..12.min(i.len())]
                    )))
                }
                _ => {}
            }
            if h.total != n || h.chunk >= total || h.first != h.chunk * chunk {
                return Err(Error::Merge(format!("{}: chunk {} of a {}-case sweep does not fit this scene's {n} cases in chunks of {chunk}", p.display(), h.chunk, h.total)));
            }
            if let Some(prev) = &at[h.chunk] {
                return Err(Error::Merge(format!(
                    "parts overlap: cases {}-{} (chunk {}) are in both {} and {}",
                    h.first,
                    h.first + h.count - 1,
                    h.chunk,
                    prev.display(),
                    p.display()
                )));
            }
            at[h.chunk] = Some(p);
        }
    }
    let missing: Vec<usize> = (0..total).filter(|c| at[*c].is_none()).collect();
    if !missing.is_empty() {
        let ranges: Vec<String> = missing.iter().take(8).map(|c| format!("{}-{}", c * chunk, ((c + 1) * chunk).min(n) - 1)).collect();
        return Err(Error::Merge(format!(
            "parts incomplete: {} of {total} chunks missing (cases {}{}); run the missing shards or --resume them",
            missing.len(),
            ranges.join(", "),
            if missing.len() > 8 { ", ..." } else { "" }
        )));
    }
    Ok(at.into_iter().map(|p| p.expect("checked")).collect())
}

fn parse_status(s: &str) -> Option<Status> {
    Status::ALL.iter().copied().find(|x| x.as_str() == s)
}

/// Write results.csv, the heatmaps and summary.json into `out` from checked chunk files.
/// `info` describes the run (backend, device, threads; elapsed_s is replaced by the chunks'
/// evaluation time). Returns the summary.
pub fn finalize(scene: &Scene, chunks: &[PathBuf], out: &Path, mut info: summary::RunInfo, extra: &[(&str, serde_json::Value)]) -> Result<serde_json::Value, Error> {
    std::fs::create_dir_all(out).map_err(|e| io_err(out, e))?;
    remove_temporaries(out)?;
    let mut agg = Aggregate::default();
    let header = results::header(scene);
    let col = |name: &str| header.iter().position(|h| h == name);
    write_atomic(&out.join("results.csv"), |w| {
        {
            let mut cw = csv::Writer::from_writer(&mut *w);
            cw.write_record(&header)?;
            cw.flush()?;
        }
        for p in chunks {
            let (_, a) = read_chunk(p, &mut |line| w.write_all(line.as_bytes()).map_err(|e| io_err(p, e)))
            .map_err(|e| std::io::Error::other(e.to_string()))?;
            agg.merge(&a);
        }
        Ok(())
    })?;
    let mut files = vec!["results.csv".to_string()];
    // Heatmaps: the cells of every view, read back from the rows.
    let views = heatmap::views(scene, agg.best.map(|b| b.0));
    let mut skipped = vec![];
    let mut want: Vec<usize> = vec![];
    for v in &views {
        if v.cases.len() <= MAX_HEATMAP_CELLS {
            want.extend(&v.cases);
        } else {
            skipped.push(format!("heatmap{} not drawn: {} cells (at most {MAX_HEATMAP_CELLS})", v.suffix, v.cases.len()));
        }
    }
    want.sort_unstable();
    want.dedup();
    if !want.is_empty() {
        let metrics: Vec<(String, usize)> = scene.output.heatmaps.iter().filter_map(|m| col(m).map(|c| (m.clone(), c))).collect();
        let status_col = col("status").expect("results.csv has a status column");
        let mut values: Vec<Vec<f64>> = vec![vec![f64::NAN; want.len()]; metrics.len()];
        for p in chunks {
            let h = read_header(p)?;
            let lo = want.partition_point(|&c| c < h.first);
            let hi = want.partition_point(|&c| c < h.first + h.count);
            if lo == hi {
                continue;
            }
            let mut row = h.first;
            let mut k = lo;
            read_chunk(p, &mut |line| {
                if k < hi && want[k] == row {
                    let ok = csv_field(line, status_col).and_then(|s| parse_status(&s)).is_some_and(|s| s.has_objective());
                    for (m, (_, c)) in metrics.iter().enumerate() {
                        values[m][k] = if ok { csv_field(line, *c).and_then(|s| s.parse::<f64>().ok()).unwrap_or(f64::NAN) } else { f64::NAN };
                    }
                    k += 1;
                }
                row += 1;
                Ok(())
            })?;
        }
        let lookup = |cases: &[usize], name: &str| -> Vec<f64> {
            let m = metrics.iter().position(|(n, _)| n == name);
            cases.iter().map(|c| m.and_then(|m| want.binary_search(c).ok().map(|k| values[m][k])).unwrap_or(f64::NAN)).collect()
        };
        for v in views.iter().filter(|v| v.cases.len() <= MAX_HEATMAP_CELLS) {
            files.extend(heatmap::write_view(out, scene, &lookup, v, agg.best.map(|b| b.0))?);
        }
    }
    info.elapsed_s = agg.elapsed_s;
    info.files = files;
    let mut sum = summary::summary_from(scene, &agg, &info);
    if !skipped.is_empty() {
        sum["heatmaps_skipped"] = serde_json::json!(skipped);
    }
    if scene.output.error_estimate {
        sum["error_estimate"] = serde_json::json!({
            "method": "second evaluation at rtol/100, atol/100, steady_tol/100 (rk4: dt/4) in f64; j_vol_err = 2 |J - J_tight|",
            "max_j_vol_err": agg.est_max,
        });
    }
    for (k, v) in extra {
        sum[*k] = v.clone();
    }
    crate::output::atomic::write_json_atomic(&out.join("summary.json"), &sum)?;
    Ok(sum)
}

/// Remove the temporary files that a killed writer left in `dir` (`.<name>.tmp-<pid>`, see
/// output::atomic): a run killed while finishing leaves one.
fn remove_temporaries(dir: &Path) -> Result<(), Error> {
    for e in std::fs::read_dir(dir).map_err(|e| io_err(dir, e))? {
        let p = e.map_err(|e| io_err(dir, e))?.path();
        let name = p.file_name().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        if name.starts_with('.') && name.contains(".tmp-") && p.is_file() {
            std::fs::remove_file(&p).map_err(|e| io_err(&p, e))?;
        }
    }
    Ok(())
}

/// Field `i` of one CSV line (quoted fields handled).
fn csv_field(line: &str, i: usize) -> Option<String> {
    let mut r = csv::ReaderBuilder::new().has_headers(false).from_reader(line.as_bytes());
    r.records().next()?.ok()?.get(i).map(String::from)
}

/// Remove a finished run's chunk files (after a successful finalize).
pub fn remove_chunks(dir: &Path) {
    let _ = std::fs::remove_dir_all(dir.join("chunks"));
}
