//! The outputs of a finished run or of a merge, from its checked chunk files and its sinks:
//! results.csv (the chunks' rows copied in case order, never re-parsed), best.csv, the
//! heatmap matrices and figures of every view, slice tables, and summary.json. Heatmap cells
//! that this command did not feed from outcomes (resumed or merged chunks, views at the best
//! case) come from the chunks' rows, or for a scene that writes no rows by evaluating those
//! cells again (the same deterministic evaluation on the run's backend; a merge uses the CPU in
//! the parts' precision).

use super::chunk;
use super::sink::{keep, Partial, Views};
use super::Sweep;
use crate::backend::Backend;
use crate::error::Error;
use crate::model::{Cases, Model, Precision, Sense, SummaryContext};
use crate::output::atomic::{write_atomic, write_json_atomic};
use crate::output::heatmap::write_matrix;
use crate::output::figure::{self, Heatmap};
use crate::scene::FailurePolicy;
use serde_json::json;
use std::collections::BTreeMap;
use std::ops::Range;
use std::path::{Path, PathBuf};

/// How the run was made (for summary.json) and where its chunks are.
pub struct Finish {
    /// Folders holding the chunks (the run's, or the parts').
    pub dirs: Vec<PathBuf>,
    /// Cases per chunk.
    pub chunk_size: usize,
    /// Run identity.
    pub identity: String,
    /// cpu / gpu.
    pub backend: String,
    /// Precision.
    pub precision: Precision,
    /// Device.
    pub device: String,
    /// Worker threads (0: mixed).
    pub threads: usize,
    /// Failure policy.
    pub on_failure: FailurePolicy,
    /// GPU time of the dispatches.
    pub gpu_kernel_s: Option<f64>,
    /// Wall time spent building the GPU pipelines (shader compilation).
    pub gpu_pipeline_s: Option<f64>,
    /// When the command started.
    pub t0: std::time::Instant,
    /// Whether this is `softsweep merge` (else a run finishing its own chunks): the wording
    /// of errors.
    pub merging: bool,
    /// How the results table is written.
    pub format: crate::scene::TableFormat,
}

/// Where heatmap cells not fed from outcomes come from.
pub enum CellSource<'a> {
    /// The chunks' rows.
    Rows,
    /// Evaluating the cells again on this backend.
    Evaluate(&'a Backend),
}

/// The chunk files of `dirs`, checked: one identity, every case of `0..n` exactly once.
fn collect(dirs: &[PathBuf], n: usize, ident: &str, merging: bool) -> Result<Vec<(PathBuf, chunk::ChunkHeader)>, Error> {
    let mut all = vec![];
    for d in dirs {
        for p in chunk::list(d)? {
            let h = chunk::read_header(&p)?;
            if h.identity != ident && !merging {
                return Err(Error::Chunk {
                    path: p,
                    message: format!(
                        "written by another run (identity {}, this run's {}) while this run was finishing: two softsweep runs are writing into one folder at once; give each its own --out",
                        &h.identity[..12.min(h.identity.len())],
                        &ident[..12.min(ident.len())]
                    ),
                });
            }
            if h.identity != ident {
                return Err(Error::Merge(format!(
                    "{} belongs to another run (identity {} vs {}): the parts differ in scene, overrides, precision, backend, chunk size, failure policy or version",
                    p.display(),
                    &h.identity[..12.min(h.identity.len())],
                    &ident[..12.min(ident.len())]
                )));
            }
            if h.total != n || h.first + h.count > n || h.count == 0 {
                return Err(Error::Merge(format!("{}: cases {}..{} of a {}-case sweep do not fit this scene's {n} cases", p.display(), h.first, h.first + h.count, h.total)));
            }
            all.push((p, h));
        }
    }
    all.sort_by_key(|(_, h)| h.first);
    let mut next = 0usize;
    let mut gaps = vec![];
    for w in 0..all.len() {
        let (p, h) = &all[w];
        if h.first < next {
            let prev = &all[w - 1].0;
            return Err(Error::Merge(format!("parts overlap: cases {}-{} are in both {} and {}", h.first, (h.first + h.count).min(next) - 1, prev.display(), p.display())));
        }
        if h.first > next {
            gaps.push(format!("{}-{}", next, h.first - 1));
        }
        next = h.first + h.count;
    }
    if next < n {
        gaps.push(format!("{}-{}", next, n - 1));
    }
    if !gaps.is_empty() && !merging {
        return Err(Error::Chunk {
            path: chunk::dir_of(&dirs[0]),
            message: format!(
                "cases {} of this run are missing from its chunk files at the end of the run: another process removed them (another softsweep run into the same folder?); run again with its own --out",
                gaps.iter().take(8).cloned().collect::<Vec<_>>().join(", ")
            ),
        });
    }
    if !gaps.is_empty() {
        return Err(Error::Merge(format!(
            "parts incomplete: cases {}{} missing; run the missing shards or --resume them",
            gaps.iter().take(8).cloned().collect::<Vec<_>>().join(", "),
            if gaps.len() > 8 { ", ..." } else { "" }
        )));
    }
    Ok(all)
}

/// The rows of the `want`ed cases (sorted) from the chunk files that hold them.
fn rows_of(chunks: &[(PathBuf, chunk::ChunkHeader)], want: &[usize]) -> Result<BTreeMap<usize, Vec<String>>, Error> {
    let mut out = BTreeMap::new();
    for (p, h) in chunks {
        let lo = want.partition_point(|&c| c < h.first);
        let hi = want.partition_point(|&c| c < h.first + h.count);
        if lo == hi {
            continue;
        }
        let mut r = csv::ReaderBuilder::new().has_headers(false).comment(Some(b'#')).flexible(true).from_path(p).map_err(|e| Error::Chunk { path: p.clone(), message: e.to_string() })?;
        let mut k = lo;
        for (i, rec) in r.records().enumerate() {
            let rec = rec.map_err(|e| Error::Chunk { path: p.clone(), message: e.to_string() })?;
            let case = h.first + i;
            if k < hi && want[k] == case {
                out.insert(case, rec.iter().map(String::from).collect());
                k += 1;
            }
            if k == hi {
                break;
            }
        }
    }
    Ok(out)
}

/// Write the outputs of the run whose chunks `fin` names into `out`. `inflight`: this
/// command's sinks (totals over every chunk, views fed so far) when it evaluated the run; a
/// merge reads the totals from the chunks' footers.
pub fn finalize<M: Model>(
    sw: &Sweep<M>,
    fin: &Finish,
    inflight: Option<(Partial<M::Tally>, Views, Vec<Range<usize>>)>,
    out: &Path,
    source: &CellSource,
) -> Result<serde_json::Value, Error> {
    let n = sw.count();
    let chunks = collect(&fin.dirs, n, &fin.identity, fin.merging)?;
    let (mut total, mut views) = match inflight {
        Some((t, v, _)) => (Some(t), v),
        None => (None, Views::of(sw, None)),
    };
    let created = !out.exists();
    std::fs::create_dir_all(out).map_err(|source| Error::Output { path: out.to_path_buf(), source })?;
    let res = publish(sw, fin, &chunks, total.take(), &mut views, out, source);
    if res.is_err() && created {
        // Leave no empty folder behind (remove_dir fails on a folder that holds anything).
        let _ = std::fs::remove_dir(out);
    }
    res
}

/// The output files a run of this tool writes into its folder (by name; summary.json last).
fn is_output_name(name: &str) -> bool {
    let table_or_figure = |stem: &str| name.starts_with(stem) && (name.ends_with(".csv") || name.ends_with(".png") || name.ends_with(".svg"));
    matches!(name, "results.csv" | "results.parquet" | "best.csv" | "report.html") || table_or_figure("heatmap-") || (name.starts_with("slice-") && name.ends_with(".csv"))
}

/// Retire a finished run in `out` before the first file of a new one is published:
/// summary.json goes first (a folder without it holds no finished run), then the files it
/// lists, so that no file of the old run is ever read as the new run's. Only names of this
/// tool's outputs are removed.
pub(super) fn retire_previous(out: &Path) -> Result<(), Error> {
    let sp = out.join("summary.json");
    let Ok(text) = std::fs::read_to_string(&sp) else { return Ok(()) };
    let Ok(old) = serde_json::from_str::<serde_json::Value>(&text) else { return Ok(()) };
    if old["tool"] != "softsweep" {
        return Ok(());
    }
    std::fs::remove_file(&sp).map_err(|source| Error::Output { path: sp.clone(), source })?;
    if let Ok(d) = std::fs::File::open(out) {
        let _ = d.sync_all();
    }
    for f in old["files"].as_array().into_iter().flatten().filter_map(|f| f.as_str()) {
        if is_output_name(f) && !f.contains(['/', '\\']) {
            let p = out.join(f);
            if p.is_file() {
                std::fs::remove_file(&p).map_err(|source| Error::Output { path: p.clone(), source })?;
            }
        }
    }
    Ok(())
}

/// Write the outputs into `out` (see [`finalize`]).
fn publish<M: Model>(
    sw: &Sweep<M>,
    fin: &Finish,
    chunks: &[(PathBuf, chunk::ChunkHeader)],
    total: Option<Partial<M::Tally>>,
    views: &mut Views,
    out: &Path,
    source: &CellSource,
) -> Result<serde_json::Value, Error> {
    let obj = sw.model.objective();
    let k = keep(sw);
    let mut total = total;
    chunk::remove_temporaries(out)?;
    retire_previous(out)?;
    let mut files = vec![];
    // results.csv: the chunks' rows in case order (and their footers, for a merge).
    let mut merged: Partial<M::Tally> = Partial::default();
    if sw.env.output.results {
        let columns = sw.header();
        let header: Vec<String> = columns.iter().map(|c| c.name.clone()).collect();
        // results.parquet beside (or instead of) results.csv: a row group per chunk.
        let mut table = if fin.format.parquet() {
            let meta = vec![
                ("softsweep.version".to_string(), env!("CARGO_PKG_VERSION").to_string()),
                ("softsweep.model".to_string(), M::NAME.to_string()),
                ("softsweep.scene".to_string(), sw.env.source.clone()),
                ("softsweep.scene_sha256".to_string(), sw.env.hash.clone()),
                ("softsweep.identity".to_string(), fin.identity.clone()),
                ("softsweep.resolved_scene".to_string(), sw.model.identity().to_string()),
                ("softsweep.scene_text".to_string(), sw.env.text.clone()),
            ];
            Some(crate::output::parquet::ParquetTable::create(&out.join("results.parquet"), &columns, &meta)?)
        } else {
            None
        };
        // A chunk that cannot be read is reported as itself, a failed write as the table's
        // (the error of either, as it happened).
        let mut bad: Option<Error> = None;
        let rpath = out.join("results.csv");
        // Each chunk's rows: to results.csv as they are read, to the Parquet table in row groups
        // of `chunk_size` cases counted from case 0 (a single run's chunks; a merge's parts cut
        // their chunks at shard boundaries, and regrouping makes its file the single run's,
        // byte for byte). One row is one line of a chunk.
        let group = fin.chunk_size.max(1);
        let mut pending = String::new();
        let mut next_case = 0usize;
        let mut each = |sink: &mut dyn FnMut(&str) -> Result<(), Error>| -> std::io::Result<()> {
            for (p, _) in chunks {
                let mut text = String::new();
                let got = chunk::read::<M::Tally>(p, &mut |line| {
                    if table.is_some() {
                        text.push_str(line);
                    }
                    sink(line)
                });
                let got = got.and_then(|r| match table.as_mut() {
                    Some(t) => {
                        for line in text.split_inclusive('\n') {
                            pending.push_str(line);
                            next_case += 1;
                            if next_case.is_multiple_of(group) {
                                t.push_csv(&pending)?;
                                pending.clear();
                            }
                        }
                        Ok(r)
                    }
                    None => Ok(r),
                });
                match got {
                    Ok((_, part)) => merged.merge::<M>(&part, obj.sense, k),
                    Err(e) => {
                        let m = e.to_string();
                        bad = Some(e);
                        return Err(std::io::Error::other(m));
                    }
                }
            }
            Ok(())
        };
        let res = if fin.format.csv() {
            write_atomic(&rpath, |w| {
                {
                    let mut cw = csv::Writer::from_writer(&mut *w);
                    cw.write_record(&header)?;
                    cw.flush()?;
                }
                each(&mut |line| w.write_all(line.as_bytes()).map_err(|source| Error::Output { path: rpath.clone(), source }))
            })
        } else {
            each(&mut |_| Ok(())).map_err(|e| Error::Output { path: out.join("results.parquet"), source: e })
        };
        if let Some(e) = bad {
            return Err(e);
        }
        res?;
        if fin.format.csv() {
            files.push("results.csv".to_string());
        }
        if let Some(mut t) = table {
            if !pending.is_empty() {
                t.push_csv(&pending)?;
            }
            t.finish()?;
            files.push("results.parquet".to_string());
        }
    } else if total.is_none() {
        for (p, _) in chunks {
            let (_, part) = chunk::read::<M::Tally>(p, &mut |_| Ok(()))?;
            merged.merge::<M>(&part, obj.sense, k);
        }
    }
    let mut total = total.take().unwrap_or(merged);
    // The best cases, with ties in the model's order.
    let mut ranked: Vec<(f64, usize)> = total.top.iter().map(|t| (t.score, t.case)).collect();
    let ties = sw.model.order_ties(&mut ranked, fin.precision);
    let by_case: BTreeMap<usize, super::sink::TopEntry> = total.top.drain(..).map(|t| (t.case, t)).collect();
    let top: Vec<super::sink::TopEntry> = ranked.iter().filter_map(|(_, c)| by_case.get(c).cloned()).collect();
    let best = top.first().map(|t| t.case);
    if sw.env.output.best > 0 {
        let header: Vec<String> = sw.header().into_iter().map(|c| c.name).collect();
        write_atomic(&out.join("best.csv"), |w| {
            let mut cw = csv::Writer::from_writer(w);
            let mut h = vec!["rank".to_string()];
            h.extend(header.iter().cloned());
            cw.write_record(&h)?;
            for (j, t) in top.iter().enumerate() {
                let mut r = vec![(j + 1).to_string()];
                r.extend(t.row.iter().cloned());
                cw.write_record(&r)?;
            }
            cw.flush()
        })?;
        files.push("best.csv".to_string());
    }
    // Views: those that depend on the best case, then every cell not fed yet.
    views.extend(Views::of(sw, Some(best)));
    let missing = views.missing();
    if !missing.is_empty() {
        match source {
            CellSource::Rows => {
                let rows = rows_of(chunks, &missing)?;
                views.feed_rows(sw, &rows);
            }
            CellSource::Evaluate(b) => {
                let outs = sw.model.evaluate(&sw.space, Cases::List(&missing), &b.eval(&|_| {}))?;
                views.feed_list(sw, &missing, &outs);
            }
        }
    }
    files.extend(write_views(sw, views, out, best, obj.sense, &obj.metric)?);
    // summary.json.
    let axes: Vec<serde_json::Value> = sw
        .space
        .axes
        .iter()
        .enumerate()
        .map(|(i, a)| {
            json!({
                "key": a.name, "canonical": sw.model.canonical(a.key), "unit": sw.model.unit(a.key), "count": a.values.len(),
                "role": if sw.space.axes.len() == 2 { if i == 0 { "rows" } else { "columns" } } else { "axis" },
                "index_column": format!("i_{}", a.name),
                "min": a.values.iter().cloned().fold(f64::INFINITY, f64::min),
                "max": a.values.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
                "log": a.log,
            })
        })
        .collect();
    let eval_s = total.elapsed_s;
    let mut s = json!({
        "tool": "softsweep",
        "version": env!("CARGO_PKG_VERSION"),
        "model": M::NAME,
        "scene": { "name": sw.env.name, "source": sw.env.source, "sha256": sw.env.hash, "description": sw.env.description },
        "cases": total.cases,
        "backend": fin.backend,
        "precision": fin.precision.as_str(),
        "device": fin.device,
        "threads": fin.threads,
        "evaluation_s": eval_s,
        "cases_per_s": if eval_s > 0.0 { total.cases as f64 / eval_s } else { 0.0 },
        "order": "row-major: the first axis varies slowest, the last fastest",
        "axes": axes,
        "status_counts": total.status_counts,
        "best": top.first().map(|t| t.json.clone()).unwrap_or(serde_json::Value::Null),
        "accuracy": sw.options.accuracy.map(|a| serde_json::Value::from(a.as_str())).unwrap_or(serde_json::Value::Null),
        "on_failure": fin.on_failure.as_str(),
        "gpu_kernel_s": fin.gpu_kernel_s,
        "gpu_pipeline_s": fin.gpu_pipeline_s,
    });
    if let Some(d) = &sw.space.design {
        let mut info = d.info.clone();
        info["factors"] = json!(d
            .factors
            .iter()
            .map(|f| json!({ "key": f.name, "canonical": sw.model.canonical(f.key), "unit": sw.model.unit(f.key), "low": f.low, "high": f.high, "log": f.log, "coded_column": format!("x_{}", f.name) }))
            .collect::<Vec<_>>());
        let reps: u32 = d.replicates.iter().filter(|r| **r > 1).map(|r| r - 1).sum();
        if reps > 0 {
            info["replicates_note"] = json!(format!("{reps} replicate rows of the design (its centre points) are one evaluation each of a deterministic model: results.csv has one row per distinct point with its `replicates` count"));
        }
        s["design"] = info;
    }
    if sw.env.output.best > 0 {
        s["best_k"] = json!(top.iter().map(|t| t.json.clone()).collect::<Vec<_>>());
    }
    if let Some(rule) = sw.model.tie_rule() {
        s["best_ties"] = json!(ties.unwrap_or(0));
        s["tie_rule"] = json!(rule);
    }
    if !views.skipped.is_empty() {
        s["heatmaps_skipped"] = json!(views.skipped);
    }
    if fin.on_failure == FailurePolicy::Retry {
        s["retried_cases"] = json!(total.retried);
    }
    for (key, v) in sw.model.summary(&total.tally, &SummaryContext { precision: fin.precision, options: &sw.options }) {
        s[key] = v;
    }
    files.retain(|f| f != "summary.json");
    files.push("report.html".to_string());
    s["files"] = json!(files);
    // The time covers everything the user waits for but the write of this file.
    s["elapsed_s"] = json!(fin.t0.elapsed().as_secs_f64());
    write_report(sw, fin, out, &s, &top, &files)?;
    write_json_atomic(&out.join("summary.json"), &s)?;
    Ok(s)
}

/// A shell word: as it is when it is plain, else single-quoted.
fn shell_word(w: &str) -> String {
    if !w.is_empty() && w.chars().all(|c| c.is_ascii_alphanumeric() || "-_./=:,+@%".contains(c)) {
        w.to_string()
    } else {
        format!("'{}'", w.replace('\'', "'\\''"))
    }
}

/// The command that writes these outputs again: `softsweep run` with every option that
/// determines them (or the `merge` of the parts).
fn reproduce<M: Model>(sw: &Sweep<M>, fin: &Finish, out: &Path) -> String {
    let mut c: Vec<String> = vec!["softsweep".into()];
    if fin.merging {
        c.push("merge".into());
        c.extend(fin.dirs.iter().map(|d| d.display().to_string()));
    } else {
        c.push("run".into());
        if sw.env.source != crate::models::DEFAULT_SCENE_NAME {
            c.push(sw.env.source.clone());
        }
        if fin.backend != "cpu" {
            c.extend(["--backend".into(), fin.backend.clone()]);
        }
        if fin.precision != crate::model::Precision::F64 {
            c.extend(["--precision".into(), fin.precision.as_str().into()]);
        }
        if let Some(a) = sw.options.accuracy {
            c.extend(["--accuracy".into(), a.as_str().into()]);
        }
        if let Some(m) = &sw.options.method {
            c.extend(["--method".into(), m.clone()]);
        }
        if sw.options.error_estimate {
            c.push("--error-estimate".into());
        }
        for set in &sw.sets {
            c.extend(["--set".into(), set.clone()]);
        }
        c.extend(["--chunk".into(), fin.chunk_size.to_string(), "--on-failure".into(), fin.on_failure.as_str().into()]);
    }
    if fin.format != crate::scene::TableFormat::Csv {
        c.extend(["--format".into(), fin.format.as_str().into()]);
    }
    c.extend(["--out".into(), out.display().to_string()]);
    c.iter().map(|w| shell_word(w)).collect::<Vec<_>>().join(" ")
}

/// Write report.html from the summary and the best cases.
fn write_report<M: Model>(sw: &Sweep<M>, fin: &Finish, out: &Path, s: &serde_json::Value, top: &[super::sink::TopEntry], files: &[String]) -> Result<(), Error> {
    let obj = sw.model.objective();
    let statuses = M::STATUSES.iter().filter_map(|st| s["status_counts"][*st].as_u64().map(|n| (st.to_string(), n))).collect();
    let g = |k: &str| match &s[k] {
        serde_json::Value::String(t) => t.clone(),
        serde_json::Value::Null => "-".into(),
        v => v.to_string(),
    };
    let secs = |k: &str| s[k].as_f64().map(|v| format!("{v:.3} s")).unwrap_or_else(|| "-".into());
    let facts = vec![
        ("cases".to_string(), g("cases")),
        ("backend".into(), format!("{} ({})", g("backend"), g("device"))),
        ("precision".into(), g("precision")),
        ("threads".into(), g("threads")),
        ("evaluation".into(), secs("evaluation_s")),
        ("whole command".into(), secs("elapsed_s")),
        ("failure policy".into(), g("on_failure")),
        ("softsweep".into(), g("version")),
    ];
    // One entry per figure, with its PNG and SVG files together.
    let mut figures: Vec<(String, Vec<String>)> = vec![];
    for f in files.iter().filter(|f| f.ends_with(".png") || f.ends_with(".svg")) {
        let caption = f.trim_end_matches(".png").trim_end_matches(".svg").replace('-', " ");
        match figures.iter_mut().find(|(c, _)| *c == caption) {
            Some((_, v)) => v.push(f.clone()),
            None => figures.push((caption, vec![f.clone()])),
        }
    }
    let r = crate::output::report::Report {
        name: sw.env.name.clone(),
        model: M::NAME.into(),
        description: sw.env.description.clone(),
        hash: sw.env.hash.clone(),
        source: sw.env.source.clone(),
        command: reproduce(sw, fin, out),
        facts,
        statuses,
        objective: format!("{}, {} first", obj.metric, if obj.sense == Sense::Maximize { "largest" } else { "smallest" }),
        best_header: sw.header().into_iter().map(|c| c.name).collect(),
        best_rows: top.iter().take(10).map(|t| t.row.clone()).collect(),
        figures,
        files: files.to_vec(),
    };
    crate::output::report::write(&r, out)
}

/// Write every view's heatmap matrices (CSV) and figures (PNG and/or SVG), and with slice tables the
/// view's rows; returns the file names.
fn write_views<M: Model>(sw: &Sweep<M>, views: &Views, out: &Path, best: Option<usize>, sense: Sense, metric: &str) -> Result<Vec<String>, Error> {
    use rayon::prelude::*;
    let header: Vec<String> = sw.header().into_iter().map(|c| c.name).collect();
    // Every table and figure is its own file: written in parallel (on the default sweep 60 ms
    // of PNG and SVG on one thread), listed in a fixed order.
    let mut jobs: Vec<(usize, Option<usize>)> = vec![];
    for (i, v) in views.views.iter().enumerate() {
        if v.table.is_some() {
            jobs.push((i, None));
        }
        jobs.extend((0..views.metrics.len()).map(|m| (i, Some(m))));
    }
    let written: Vec<Vec<String>> = jobs
        .par_iter()
        .map(|&(i, m)| -> Result<Vec<String>, Error> {
            let v = &views.views[i];
            let (ya, xa) = (&sw.space.axes[v.rows], &sw.space.axes[v.cols]);
            let Some(m) = m else {
                let name = format!("slice-{}-{}.csv", ya.name, xa.name);
                let t = v.table.as_deref().unwrap_or_default();
                write_atomic(&out.join(&name), |w| {
                    let mut cw = csv::Writer::from_writer(w);
                    cw.write_record(&header)?;
                    for r in t {
                        cw.write_record(r)?;
                    }
                    cw.flush()
                })?;
                return Ok(vec![name]);
            };
            let nc = xa.values.len();
            let optimum = best.and_then(|b| v.cases.iter().position(|&c| c == b)).map(|k| (k / nc, k % nc));
            let name = &views.metrics[m];
            let values = &v.values[m];
            let csv_name = format!("heatmap-{name}{}.csv", v.suffix);
            write_matrix(&out.join(&csv_name), (&ya.name, &ya.values), (&xa.name, &xa.values), values)?;
            let mut files = vec![csv_name];
            let (shown, label) = sw.model.display(name, values);
            let hm = Heatmap {
                values: &shown,
                xs: &xa.values,
                ys: &ya.values,
                x_log: xa.log,
                y_log: ya.log,
                value_label: label.clone(),
                x_label: sw.model.axis_label(&xa.name, xa.key),
                y_label: sw.model.axis_label(&ya.name, ya.key),
                title: if v.note.is_empty() { format!("{label} - {}", sw.env.name) } else { format!("{label} at {}", v.note) },
                optimum,
                optimum_label: format!("{} {metric}", if sense == Sense::Maximize { "max" } else { "min" }),
                marks: vec![],
                marks_label: String::new(),
            };
            files.extend(figure::save(&hm, out, &format!("heatmap-{name}{}", v.suffix), &sw.env.output.figures)?);
            Ok(files)
        })
        .collect::<Result<_, Error>>()?;
    Ok(written.concat())
}

