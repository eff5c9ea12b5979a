//! The commands behind the CLI, as library functions returning `Result` (only `main` prints
//! errors and exits).

use crate::backend::{cpu, BackendChoice};
use crate::error::Error;
use crate::output::{atomic::write_atomic, fmt_f64, summary};
use crate::scene::Scene;
use crate::sim::{run_record, Outcome, Precision, Record};
use crate::stream::FailurePolicy;
use std::path::{Path, PathBuf};

/// Load a robot scene file, or the embedded default when `path` is None (a FREE scene is
/// refused with a clear error: it has no ODE to integrate).
pub fn load_scene(path: Option<&Path>) -> Result<Scene, Error> {
    Ok(match path {
        Some(p) => match crate::scene::AnyScene::from_file(p)? {
            crate::scene::AnyScene::Robot(s) => *s,
            crate::scene::AnyScene::Free(_) => {
                return Err(Error::Unsupported(format!(
                    "{}: a FREE scene (model = \"free\") has no robot ODE; `softsweep run` evaluates it",
                    p.display()
                )))
            }
        },
        None => Scene::default_scene(),
    })
}

/// Output folder: `--out`, else the scene's `output.dir`, else `out/<name>/`.
pub fn out_dir(scene: &Scene, out: Option<&Path>) -> PathBuf {
    out.map(Path::to_path_buf)
        .or_else(|| scene.output.dir.as_ref().map(PathBuf::from))
        .unwrap_or_else(|| PathBuf::from("out").join(&scene.name))
}

/// Options of `softsweep run`.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Backend.
    pub backend: BackendChoice,
    /// Precision.
    pub precision: Precision,
    /// Output folder.
    pub out: Option<PathBuf>,
    /// `key=value` overrides.
    pub sets: Vec<String>,
    /// Integration method override.
    pub method: Option<String>,
    /// No progress output.
    pub quiet: bool,
    /// Accuracy preset (applied before `method` and `sets`).
    pub accuracy: Option<crate::scene::Accuracy>,
    /// Add the per-case accuracy estimate (as `output.error_estimate = true`).
    pub error_estimate: bool,
    /// Cases per chunk (default: the scene's run.chunk, else 65,536).
    pub chunk: Option<usize>,
    /// Skip the chunks a previous run of the same identity finished.
    pub resume: bool,
    /// `K/N`: evaluate one shard of the chunks.
    pub shard: Option<String>,
    /// Failure policy (default: the scene's run.on_failure, else record).
    pub on_failure: Option<FailurePolicy>,
    /// Keep the chunk files after results.csv is written.
    pub keep_chunks: bool,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            backend: BackendChoice::Cpu,
            precision: Precision::F64,
            out: None,
            sets: vec![],
            method: None,
            quiet: true,
            accuracy: None,
            error_estimate: false,
            chunk: None,
            resume: false,
            shard: None,
            on_failure: None,
            keep_chunks: false,
        }
    }
}

/// What a run produced.
#[derive(Debug, Clone)]
pub struct RunReport {
    /// Output folder.
    pub dir: PathBuf,
    /// The summary written.
    pub summary: serde_json::Value,
}

/// `softsweep run`: evaluate every case, write results.csv and summary.json.
pub fn run(scene_path: Option<&Path>, opt: &RunOptions) -> Result<RunReport, Error> {
    let mut scene = match scene_path {
        None => Scene::default_scene(),
        Some(p) => match crate::scene::AnyScene::from_file(p)? {
            crate::scene::AnyScene::Robot(s) => *s,
            crate::scene::AnyScene::Free(s) => return run_free(*s, opt),
        },
    };
    prepare(&mut scene, opt.accuracy, opt.method.as_deref(), &opt.sets, opt.error_estimate)?;
    // The GPU kernels: fixed-step RK4, adaptive DOPRI5 and RODAS4 (the default); rodas3 runs
    // on the CPU only.
    let on_gpu = matches!(scene.base.method.as_str(), "rk4" | "rodas4" | "dopri5");
    let gpu = match opt.backend {
        BackendChoice::Cpu => None,
        BackendChoice::Gpu => {
            if !on_gpu {
                return Err(Error::Unsupported(format!(
                    "--backend gpu: method {} does not run on the GPU (rk4, dopri5 and rodas4 do: --method rodas4); use --backend cpu",
                    scene.base.method
                )));
            }
            let ctx = crate::backend::gpu::GpuContext::new().map_err(|e| Error::Unsupported(format!("--backend gpu: {e}")))?;
            if opt.precision == Precision::F64 && !ctx.f64 {
                return Err(Error::Unsupported(format!("--backend gpu: adapter {} has no f64 shaders; use --precision f32", ctx.adapter)));
            }
            Some(ctx)
        }
        BackendChoice::Auto => {
            let ctx = if on_gpu { crate::backend::gpu::GpuContext::new().ok() } else { None };
            let ctx = ctx.filter(|c| opt.precision == Precision::F32 || c.f64);
            if !opt.quiet {
                match &ctx {
                    Some(c) => eprintln!("softsweep: backend auto -> gpu ({})", c.adapter),
                    None if !on_gpu => eprintln!("softsweep: backend auto -> cpu (method {} runs on the CPU only)", scene.base.method),
                    None => eprintln!("softsweep: backend auto -> cpu (no usable GPU adapter)"),
                }
            }
            ctx
        }
    };
    let backend = if gpu.is_some() { "gpu" } else { "cpu" };
    let n = scene.case_count();
    // The GPU wants large batches (its time slices wait for the slowest case of a batch).
    let default_chunk = if gpu.is_some() { crate::stream::DEFAULT_GPU_CHUNK } else { crate::stream::DEFAULT_CHUNK };
    let chunk = opt.chunk.or(scene.run.chunk).unwrap_or(default_chunk).max(1);
    let policy = opt.on_failure.or(scene.run.on_failure).unwrap_or(FailurePolicy::Record);
    let shard = opt.shard.as_deref().map(crate::stream::parse_shard).transpose()?;
    let backend_id = match &gpu {
        Some(g) => format!("gpu:{}", g.adapter),
        None => "cpu".to_string(),
    };
    let ident = crate::stream::identity(&scene, opt.precision.as_str(), &backend_id, chunk);
    let dir = out_dir(&scene, opt.out.as_deref());
    std::fs::create_dir_all(&dir).map_err(|source| Error::Output { path: dir.clone(), source })?;
    let progress = Progress::new(n as u64, opt.quiet);
    let f64_ = opt.precision == Precision::F64;
    let mut eval = |range: std::ops::Range<usize>| -> Result<(Vec<Outcome>, Option<Vec<crate::sim::ErrorEstimate>>), Error> {
        let base = range.start;
        let report = |d: usize| {
            if shard.is_none() {
                progress.update((base + d) as u64)
            }
        };
        let mut outs = match &gpu {
            None => cpu::run_range(&scene, opt.precision, range.clone(), false, &report),
            Some(ctx) => run_gpu_robot(ctx, &scene, range.clone(), f64_, false, &report)?,
        };
        apply_failure_policy(&scene, policy, base, &mut outs, gpu.is_some() || !f64_)?;
        // Per-case accuracy estimate: a second evaluation at the tighter setting, in f64, on
        // the same backend where it has f64 (else on the CPU).
        let est = if scene.output.error_estimate {
            let tight = match gpu.as_ref().filter(|g| g.f64) {
                Some(ctx) => run_gpu_robot(ctx, &scene, range.clone(), true, true, &|_| {})?,
                None => cpu::run_range(&scene, Precision::F64, range.clone(), true, &|_| {}),
            };
            Some(outs.iter().zip(&tight).map(|(a, b)| crate::sim::estimate(a, b)).collect())
        } else {
            None
        };
        Ok((outs, est))
    };
    let sopt = crate::stream::StreamOptions { chunk, resume: opt.resume, shard };
    let mine = crate::stream::run_chunks(&scene, &dir, &ident, &sopt, &mut eval, &|d| {
        if shard.is_some() {
            progress.update(d as u64)
        }
    })?;
    progress.finish();
    let device = gpu.as_ref().map(|g| g.adapter.clone()).unwrap_or_else(cpu_name);
    let threads = rayon::current_num_threads();
    let extra = vec![
        ("accuracy", opt.accuracy.map(|a| serde_json::Value::from(a.as_str())).unwrap_or(serde_json::Value::Null)),
        ("on_failure", serde_json::Value::from(policy.as_str())),
        // GPU time of the dispatches (timestamp queries), where the adapter measures it.
        ("gpu_kernel_s", gpu.as_ref().and_then(|g| g.kernel_seconds()).map(serde_json::Value::from).unwrap_or(serde_json::Value::Null)),
    ];
    if let Some((k, m)) = shard {
        let part = crate::stream::Part {
            identity: ident.clone(),
            shard: (k, m),
            chunks: mine.clone(),
            total: n,
            chunk,
            scene: scene.source.clone(),
            scene_text: scene.text.clone(),
            sets: opt.sets.clone(),
            method: opt.method.clone(),
            accuracy: opt.accuracy,
            error_estimate: opt.error_estimate,
            precision: opt.precision,
            backend: backend.into(),
            backend_id: backend_id.clone(),
            device,
            threads,
            on_failure: policy,
        };
        crate::stream::write_part(&dir, &part)?;
        let cases: usize = mine.iter().map(|c| (((c + 1) * chunk).min(n)) - c * chunk).sum();
        return Ok(RunReport {
            dir,
            summary: serde_json::json!({ "cases": cases, "shard": format!("{k}/{m}"), "chunks": mine.len(), "elapsed_s": null, "cases_per_s": null, "backend": backend, "precision": opt.precision.as_str(), "status_counts": null, "best": null }),
        });
    }
    let chunks = crate::stream::collect(std::slice::from_ref(&dir), n, chunk, Some(&ident))?;
    let info = summary::RunInfo { backend: backend.into(), precision: opt.precision.as_str().into(), device, threads, elapsed_s: 0.0, files: vec![] };
    let sum = crate::stream::finalize(&scene, &chunks, &dir, info, &extra)?;
    if !opt.keep_chunks {
        crate::stream::remove_chunks(&dir);
    }
    Ok(RunReport { dir, summary: sum })
}

/// The command line's changes to a scene, in order: accuracy preset, method, `--set`s, the
/// error estimate (`run` and `merge` rebuild a part's scene the same way).
fn prepare(scene: &mut Scene, accuracy: Option<crate::scene::Accuracy>, method: Option<&str>, sets: &[String], error_estimate: bool) -> Result<(), Error> {
    if let Some(a) = accuracy {
        scene.apply_accuracy(a);
    }
    if let Some(m) = method {
        scene.set_method(m)?;
    }
    scene.apply_overrides(sets)?;
    scene.output.error_estimate |= error_estimate;
    Ok(())
}

/// Cases whose integration failed (max_steps, step_too_small, non_finite) under the scene's
/// failure policy: `abort` stops with an error naming the case, `retry` evaluates them again
/// on the CPU in f64 (only where that differs from how they ran: `can_retry`), `record`
/// keeps them.
fn apply_failure_policy(scene: &Scene, policy: FailurePolicy, first: usize, outs: &mut [Outcome], can_retry: bool) -> Result<(), Error> {
    use crate::sim::Status;
    for (k, o) in outs.iter_mut().enumerate() {
        if !matches!(o.status, Status::MaxSteps | Status::StepTooSmall | Status::NonFinite) {
            continue;
        }
        match policy {
            FailurePolicy::Record => {}
            FailurePolicy::Abort => return Err(Error::CaseFailed { case: first + k, status: o.status.as_str().into(), message: o.message.clone() }),
            FailurePolicy::Retry if can_retry => {
                let mut r = cpu::eval_case_at(scene, first + k, Precision::F64, false);
                let note = format!("retried on the CPU in f64 after {}: {}", o.status.as_str(), o.message);
                r.message = if r.message.is_empty() { note } else { format!("{}; {note}", r.message) };
                *o = r;
            }
            FailurePolicy::Retry => {}
        }
    }
    Ok(())
}

/// `softsweep merge`: combine the parts of a sharded run (folders written by `run --shard`)
/// into the results.csv, heatmaps and summary.json of one run, after checking that they are
/// parts of one run and cover every case exactly once.
pub fn merge(dirs: &[PathBuf], out: Option<&Path>) -> Result<RunReport, Error> {
    if dirs.is_empty() {
        return Err(Error::Merge("no part folders given".into()));
    }
    let parts: Vec<crate::stream::Part> = dirs.iter().map(|d| crate::stream::read_part(d)).collect::<Result<_, _>>()?;
    let p0 = &parts[0];
    for (d, p) in dirs.iter().zip(&parts).skip(1) {
        if p.identity != p0.identity {
            return Err(Error::Merge(format!(
                "{} is a part of another run than {} (identity {} vs {}): the scene, its overrides, precision, backend, chunk size or version differ",
                d.display(),
                dirs[0].display(),
                &p.identity[..12],
                &p0.identity[..12]
            )));
        }
    }
    // Rebuild the scene the parts ran (its text and the same overrides) and check it.
    let file = p0.scene.clone();
    let mut scene = match crate::scene::AnyScene::from_str(&p0.scene_text, &file, std::path::Path::new(&file).file_stem().and_then(|s| s.to_str()).unwrap_or("scene"))? {
        crate::scene::AnyScene::Robot(s) => *s,
        crate::scene::AnyScene::Free(_) => return Err(Error::Merge("FREE scenes are not sharded".into())),
    };
    if file == crate::scene::DEFAULT_SCENE_NAME {
        scene = Scene::default_scene();
    }
    prepare(&mut scene, p0.accuracy, p0.method.as_deref(), &p0.sets, p0.error_estimate)?;
    let ident = crate::stream::identity(&scene, p0.precision.as_str(), &p0.backend_id, p0.chunk);
    if ident != p0.identity {
        return Err(Error::Merge(format!("{}: the scene rebuilt from the part does not reproduce its identity (another softsweep version?)", dirs[0].display())));
    }
    let n = scene.case_count();
    let chunks = crate::stream::collect(dirs, n, p0.chunk, Some(&ident))?;
    let dir = out.map(Path::to_path_buf).unwrap_or_else(|| out_dir(&scene, None));
    let same = |f: &dyn Fn(&crate::stream::Part) -> String| if parts.iter().all(|p| f(p) == f(p0)) { f(p0) } else { "mixed".into() };
    let info = summary::RunInfo {
        backend: p0.backend.clone(),
        precision: p0.precision.as_str().into(),
        device: same(&|p| p.device.clone()),
        threads: if parts.iter().all(|p| p.threads == p0.threads) { p0.threads } else { 0 },
        elapsed_s: 0.0,
        files: vec![],
    };
    let extra = vec![
        ("accuracy", p0.accuracy.map(|a| serde_json::Value::from(a.as_str())).unwrap_or(serde_json::Value::Null)),
        ("on_failure", serde_json::Value::from(p0.on_failure.as_str())),
        ("gpu_kernel_s", serde_json::Value::Null),
    ];
    let sum = crate::stream::finalize(&scene, &chunks, &dir, info, &extra)?;
    Ok(RunReport { dir, summary: sum })
}

/// Progress: a bar with rate and ETA on a terminal (indicatif), plain lines every 2 s when
/// stderr is not a terminal, nothing with --quiet.
struct Progress {
    bar: Option<indicatif::ProgressBar>,
    plain: Option<std::sync::Mutex<std::time::Instant>>,
    t0: std::time::Instant,
    n: u64,
}

impl Progress {
    fn new(n: u64, quiet: bool) -> Self {
        use std::io::IsTerminal;
        let t0 = std::time::Instant::now();
        if quiet {
            return Progress { bar: None, plain: None, t0, n };
        }
        if std::io::stderr().is_terminal() {
            let bar = indicatif::ProgressBar::new(n);
            if let Ok(style) =
                indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} cases  {per_sec}  ETA {eta}  {elapsed}")
            {
                bar.set_style(style);
            }
            Progress { bar: Some(bar), plain: None, t0, n }
        } else {
            Progress { bar: None, plain: Some(std::sync::Mutex::new(t0)), t0, n }
        }
    }
    fn update(&self, done: u64) {
        if let Some(b) = &self.bar {
            b.set_position(done);
        } else if let Some(p) = &self.plain {
            if let Ok(mut last) = p.lock() {
                if last.elapsed().as_secs_f64() >= 2.0 || done == self.n {
                    *last = std::time::Instant::now();
                    let el = self.t0.elapsed().as_secs_f64();
                    eprintln!("softsweep: {done}/{} cases, {:.0} cases/s, {el:.1} s", self.n, done as f64 / el.max(1e-9));
                }
            }
        }
    }
    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

/// A sweep on the GPU (rk4 or rodas4 kernel), in chunks of at most 100,000 cases (within the
/// default 128 MiB storage binding and 65,535 workgroups of 64). Invalid cases get their status
/// on the host, as on the CPU.
fn run_gpu_robot(
    ctx: &crate::backend::gpu::GpuContext,
    scene: &Scene,
    range: std::ops::Range<usize>,
    f64_: bool,
    tight: bool,
    progress: &dyn Fn(usize),
) -> Result<Vec<crate::sim::Outcome>, Error> {
    // At most 100,000 cases a batch, fewer where the adapter's limits say so: per case the
    // largest binding holds max(inputs 2N + N order + 13 + 4 pieces, state 6N + 24) values of
    // 8 bytes (shaders/robot_adaptive.wgsl; the rk4 kernel needs less).
    let nseg = scene.base.n();
    let order = scene.base.accumulators.iter().map(|a| a.coefficients.len()).max().unwrap_or(1);
    let per_case = (2 * nseg + nseg * order + 13 + 16).max(6 * nseg + 24) * 8;
    let chunk = ctx.max_cases(per_case).min(100_000);
    let (first, n) = (range.start, range.end);
    let mut out: Vec<Option<crate::sim::Outcome>> = vec![None; n - first];
    let mut done = 0;
    let mut start = first;
    while start < n {
        let end = (start + chunk).min(n);
        let mut idx = vec![];
        let mut cases = vec![];
        for i in start..end {
            let p = scene.params(i);
            match p.validate() {
                Err((k, m)) => out[i - first] = Some(crate::sim::Outcome::invalid(p.n(), format!("{k}: {m}"))),
                Ok(()) => {
                    let mut c = p.resolve();
                    if tight {
                        c.solver = crate::sim::tighter(&c.solver);
                    }
                    // The rk4 kernel iterates the plain cycle map (no Anderson acceleration).
                    if matches!(c.solver.method, crate::method::Method::Rk4 { .. }) {
                        c.solver.accelerate = false;
                    }
                    idx.push(i);
                    cases.push(c);
                }
            }
        }
        let res = match scene.base.method.as_str() {
            "rk4" => ctx.run_rk4(&cases, f64_),
            "dopri5" => ctx.run_dopri5(&cases, f64_),
            _ => ctx.run_rodas4(&cases, f64_),
        }
        .map_err(|e| Error::Unsupported(format!("--backend gpu: {e}")))?;
        for (i, o) in idx.into_iter().zip(res) {
            out[i - first] = Some(o);
        }
        done += end - start;
        progress(done);
        start = end;
    }
    Ok(out.into_iter().map(|o| o.expect("every case evaluated")).collect())
}

/// The CPU's model name (from /proc/cpuinfo where present).
pub fn cpu_name() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| s.lines().find(|l| l.starts_with("model name")).map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string()))
        .unwrap_or_else(|| std::env::consts::ARCH.to_string())
}

/// Options of `softsweep robust`.
#[derive(Debug, Clone)]
pub struct RobustRunOptions {
    /// Flat case of the scene's sweep (default: the scene's base values).
    pub case: Option<usize>,
    /// `key=value` overrides.
    pub sets: Vec<String>,
    /// Accuracy preset.
    pub accuracy: Option<crate::scene::Accuracy>,
    /// The study.
    pub study: crate::robust::RobustOptions,
    /// Backend.
    pub backend: BackendChoice,
    /// Precision.
    pub precision: Precision,
    /// Output folder (default out/<scene name>/robust/).
    pub out: Option<PathBuf>,
}

/// `softsweep robust`: the distribution of J_vol under valve-coefficient errors, and its
/// local sensitivity; writes robust.csv (one row per draw) and robust.json.
pub fn robust(scene_path: Option<&Path>, opt: &RobustRunOptions) -> Result<(PathBuf, crate::robust::Robust, serde_json::Value), Error> {
    let mut scene = load_scene(scene_path)?;
    let params = match opt.case {
        Some(c) if c >= scene.case_count() => return Err(Error::Override { arg: format!("--case {c}"), message: format!("the scene has {} cases", scene.case_count()) }),
        Some(c) => scene.params(c),
        None => scene.base.clone(),
    };
    scene.base = params;
    scene.axes.clear();
    prepare(&mut scene, opt.accuracy, None, &opt.sets, false)?;
    let params = scene.base.clone();
    params.validate().map_err(|(key, message)| Error::Scene(crate::error::SceneError::Invalid { file: scene.source.clone(), key, message }))?;
    let case = params.resolve();
    let gpu = gpu_for(opt.backend)?;
    let r = crate::robust::study(&case, &opt.study, opt.precision, gpu.as_ref())?;
    let dir = opt.out.clone().unwrap_or_else(|| out_dir(&scene, None).join("robust"));
    std::fs::create_dir_all(&dir).map_err(|source| Error::Output { path: dir.clone(), source })?;
    let n = case.robot.n();
    write_atomic(&dir.join("robust.csv"), |w| {
        let mut cw = csv::Writer::from_writer(w);
        let mut h = vec!["draw".to_string()];
        h.extend((1..=n).map(|i| format!("dk{i}")));
        h.extend((1..=n).map(|i| format!("k{i}")));
        h.extend(["j_vol", "v_fwd", "v_rev"].map(String::from));
        if case.events.locomotion.is_some() {
            h.extend(["locomotion_mm", "locomotion_status"].map(String::from));
        }
        h.extend(["status", "message"].map(String::from));
        cw.write_record(&h)?;
        for (d, (rel, o)) in r.draws.iter().enumerate() {
            let mut row = vec![d.to_string()];
            row.extend(rel.iter().map(|v| fmt_f64(*v)));
            row.extend((0..n).map(|i| fmt_f64(case.robot.k[i] * (1.0 + rel[i]))));
            row.extend([o.j_vol, o.v_fwd, o.v_rev].map(fmt_f64));
            if case.events.locomotion.is_some() {
                let l = o.locomotion_or_failed();
                row.push(fmt_f64(l.mm));
                row.push(l.status.as_str().into());
            }
            row.push(o.status.as_str().into());
            row.push(o.message.clone());
            cw.write_record(&row)?;
        }
        cw.flush()
    })?;
    let js = serde_json::json!({
        "tool": "softsweep",
        "version": env!("CARGO_PKG_VERSION"),
        "scene": { "name": scene.name, "source": scene.source, "sha256": scene.hash },
        "case": opt.case,
        "k": case.robot.k,
        "tolerance": opt.study.tolerance,
        "distribution": opt.study.distribution,
        "draws": opt.study.draws,
        "seed": opt.study.seed,
        "valves_perturbed": if opt.study.valves.is_empty() { (1..=n).collect::<Vec<_>>() } else { opt.study.valves.iter().map(|v| v + 1).collect() },
        "backend": if gpu.is_some() { "gpu" } else { "cpu" },
        "precision": opt.precision.as_str(),
        "nominal_j_vol": r.nominal,
        "nominal_status": r.nominal_status.as_str(),
        "j_vol": r.j_vol,
        "nominal_locomotion_mm": r.nominal_locomotion_mm,
        "locomotion_mm": r.locomotion_mm,
        "status_counts": r.status_counts,
        "sensitivity_dj_dlnk": r.sensitivity,
        "sensitivity_method": "central differences at K_i (1 +- 1 %)",
        "files": ["robust.csv", "robust.json"],
    });
    crate::output::atomic::write_json_atomic(&dir.join("robust.json"), &js)?;
    Ok((dir, r, js))
}

fn gpu_for(backend: BackendChoice) -> Result<Option<crate::backend::gpu::GpuContext>, Error> {
    match backend {
        BackendChoice::Cpu => Ok(None),
        _ => match crate::backend::gpu::GpuContext::new() {
            Ok(g) => Ok(Some(g)),
            Err(e) if backend == BackendChoice::Gpu => Err(Error::Unsupported(format!("--backend gpu: {e}"))),
            Err(_) => Ok(None),
        },
    }
}

/// `softsweep robust --rank`: rank a sweep's designs by a quantile of J_vol under valve
/// errors ([`crate::robust::rank`]); writes rank.csv (one row per drawn design, best robust
/// score first) and rank.json.
pub fn robust_rank(
    scene_path: Option<&Path>,
    opt: &RobustRunOptions,
    rk: &crate::robust::RankOptions,
) -> Result<(PathBuf, crate::robust::Ranking, serde_json::Value), Error> {
    let mut scene = load_scene(scene_path)?;
    if opt.case.is_some() {
        return Err(Error::Override { arg: "--case".into(), message: "--rank ranks the whole sweep; leave --case out".into() });
    }
    prepare(&mut scene, opt.accuracy, None, &opt.sets, false)?;
    let gpu = gpu_for(opt.backend)?;
    let r = crate::robust::rank(&scene, &opt.study, rk, opt.precision, gpu.as_ref())?;
    let dir = opt.out.clone().unwrap_or_else(|| out_dir(&scene, None).join("robust"));
    std::fs::create_dir_all(&dir).map_err(|source| Error::Output { path: dir.clone(), source })?;
    let n = scene.base.n();
    let q = format!("p{}", fmt_f64(100.0 * rk.quantile));
    let loco = scene.base.locomotion.is_some();
    write_atomic(&dir.join("rank.csv"), |w| {
        let mut cw = csv::Writer::from_writer(w);
        let mut h = vec!["rank".to_string(), "case".into()];
        h.extend(scene.axes.iter().map(|a| a.name.clone()));
        h.extend((1..=n).map(|i| format!("k{i}")));
        h.extend(["nominal_j_vol", "nominal_rank", &format!("score_{q}"), "mean", "std", "p5", "p50", "p95", "failed_draws"].map(String::from));
        if loco {
            h.extend(["locomotion_p5_mm", "locomotion_p50_mm"].map(String::from));
        }
        h.push("status".into());
        cw.write_record(&h)?;
        for (j, d) in r.designs.iter().enumerate() {
            let p = scene.params(d.case);
            let mut row = vec![(j + 1).to_string(), d.case.to_string()];
            row.extend(scene.values(d.case).into_iter().map(fmt_f64));
            row.extend((0..n).map(|i| fmt_f64(p.k(i))));
            row.push(fmt_f64(d.nominal));
            row.push(d.nominal_rank.to_string());
            row.push(d.score.map(fmt_f64).unwrap_or_default());
            row.extend([d.j_vol.mean, d.j_vol.std, d.j_vol.p5, d.j_vol.p50, d.j_vol.p95].map(fmt_f64));
            row.push(d.failed_draws.to_string());
            if loco {
                let l = d.locomotion_mm.as_ref();
                row.push(fmt_f64(l.map_or(f64::NAN, |l| l.p5)));
                row.push(fmt_f64(l.map_or(f64::NAN, |l| l.p50)));
            }
            // ok: a score; failed_draws: more than the quantile's share of draws failed.
            row.push(if d.score.is_some() { "ok" } else { "failed_draws" }.into());
            cw.write_record(&row)?;
        }
        cw.flush()
    })?;
    let design = |d: &crate::robust::RankedDesign| {
        let mut m = serde_json::Map::new();
        m.insert("case".into(), serde_json::json!(d.case));
        for (a, v) in scene.axes.iter().zip(scene.values(d.case)) {
            m.insert(a.name.clone(), serde_json::json!(v));
        }
        m.insert("nominal_j_vol".into(), serde_json::json!(d.nominal));
        m.insert("nominal_rank".into(), serde_json::json!(d.nominal_rank));
        m.insert("score".into(), serde_json::json!(d.score));
        m.insert("j_vol".into(), serde_json::json!(d.j_vol));
        m.insert("locomotion_mm".into(), serde_json::json!(d.locomotion_mm));
        serde_json::Value::Object(m)
    };
    let nominal_best = r.designs.iter().find(|d| d.nominal_rank == 1);
    let js = serde_json::json!({
        "tool": "softsweep",
        "version": env!("CARGO_PKG_VERSION"),
        "scene": { "name": scene.name, "source": scene.source, "sha256": scene.hash },
        "objective": format!("{q} of J_vol over the draws (a failed draw counts as -inf)"),
        "tolerance": opt.study.tolerance,
        "distribution": opt.study.distribution,
        "draws": opt.study.draws,
        "seed": opt.study.seed,
        "common_random_numbers": true,
        "backend": if gpu.is_some() { "gpu" } else { "cpu" },
        "precision": opt.precision.as_str(),
        "cases": scene.case_count(),
        "cases_with_objective": r.with_objective,
        "designs_drawn": r.designs.len(),
        "complete": r.complete,
        "undrawn_above_best": r.undrawn_above_best,
        "evaluations": r.evaluations,
        "robust_best": r.designs.first().map(design),
        "nominal_best": nominal_best.map(design),
        "files": ["rank.csv", "rank.json"],
    });
    crate::output::atomic::write_json_atomic(&dir.join("rank.json"), &js)?;
    Ok((dir, r, js))
}

/// `softsweep refine`: the optimum of a sweep by a multi-level grid ([`crate::refine`]);
/// writes refine.csv (every evaluated case as in results.csv, with its level) and refine.json.
pub fn refine(
    scene_path: Option<&Path>,
    opt: &crate::refine::RefineOptions,
    sets: &[String],
    accuracy: Option<crate::scene::Accuracy>,
    backend: BackendChoice,
    precision: Precision,
    out: Option<&Path>,
) -> Result<(PathBuf, crate::refine::Refined, serde_json::Value), Error> {
    let mut scene = load_scene(scene_path)?;
    prepare(&mut scene, accuracy, None, sets, false)?;
    let gpu = gpu_for(backend)?;
    let r = crate::refine::refine(&scene, opt, precision, gpu.as_ref())?;
    let dir = out.map(Path::to_path_buf).unwrap_or_else(|| out_dir(&scene, None).join("refine"));
    std::fs::create_dir_all(&dir).map_err(|source| Error::Output { path: dir.clone(), source })?;
    write_atomic(&dir.join("refine.csv"), |w| {
        let mut cw = csv::Writer::from_writer(w);
        let mut h = crate::output::results::header(&scene);
        h.push("level".into());
        cw.write_record(&h)?;
        for (c, level, o) in &r.evaluated {
            let mut row = crate::output::results::row(&scene, *c, o, None);
            row.push(level.to_string());
            cw.write_record(&row)?;
        }
        cw.flush()
    })?;
    let best = r.evaluated.iter().find(|(c, _, _)| *c == r.best_case).map(|(c, _, o)| crate::output::summary::case_json(&scene, *c, o));
    let js = serde_json::json!({
        "tool": "softsweep",
        "version": env!("CARGO_PKG_VERSION"),
        "scene": { "name": scene.name, "source": scene.source, "sha256": scene.hash },
        "metric": opt.metric,
        "coarse": opt.coarse,
        "keep": opt.keep,
        "backend": if gpu.is_some() { "gpu" } else { "cpu" },
        "precision": precision.as_str(),
        "fine_cases": r.fine_cases,
        "evaluations": r.evaluations,
        "fraction_of_fine_grid": r.evaluations as f64 / r.fine_cases as f64,
        "levels": r.levels,
        "best": best,
        "files": ["refine.csv", "refine.json"],
    });
    crate::output::atomic::write_json_atomic(&dir.join("refine.json"), &js)?;
    Ok((dir, r, js))
}

/// Options of `softsweep simulate`.
#[derive(Debug, Clone)]
pub struct SimulateOptions {
    /// `key=value` overrides.
    pub sets: Vec<String>,
    /// Flat case index of the scene's sweep (default: the base values, axes ignored).
    pub case: Option<usize>,
    /// Output folder.
    pub out: Option<PathBuf>,
    /// Samples per cycle.
    pub samples: usize,
    /// Write every cycle from rest, not only the evaluated steady cycle.
    pub all_cycles: bool,
    /// Precision.
    pub precision: Precision,
    /// Integration method override.
    pub method: Option<String>,
}

/// `softsweep simulate`: one case's trajectory (time, input, V_i, P_i, q_i) to trajectory.csv.
pub fn simulate(scene_path: Option<&Path>, opt: &SimulateOptions) -> Result<(PathBuf, crate::sim::Outcome), Error> {
    let mut scene = load_scene(scene_path)?;
    let mut params = match opt.case {
        Some(c) => {
            if c >= scene.case_count() {
                return Err(Error::Override { arg: format!("--case {c}"), message: format!("the scene has {} cases", scene.case_count()) });
            }
            scene.params(c)
        }
        None => scene.base.clone(),
    };
    scene.base = params.clone();
    if let Some(m) = &opt.method {
        scene.set_method(m)?;
    }
    scene.apply_overrides(&opt.sets)?;
    params = scene.base.clone();
    params.validate().map_err(|(key, message)| {
        Error::Scene(crate::error::SceneError::Invalid { file: scene.source.clone(), key, message })
    })?;
    let case = params.resolve();
    let record = if opt.all_cycles { Record::AllCycles { samples: opt.samples } } else { Record::SteadyCycle { samples: opt.samples } };
    let (o, samples) = run_record(&case.robot, &case.events, &case.solver, opt.precision, record);
    let n = params.n();
    let dir = out_dir(&scene, opt.out.as_deref());
    std::fs::create_dir_all(&dir).map_err(|source| Error::Output { path: dir.clone(), source })?;
    let path = dir.join("trajectory.csv");
    write_atomic(&path, |w| {
        let mut cw = csv::Writer::from_writer(w);
        let mut h = vec!["t".to_string(), "u".to_string()];
        h.extend((1..=n).map(|i| format!("v{i}")));
        h.extend((1..=n).map(|i| format!("p{i}")));
        h.extend((1..=n).map(|i| format!("q{i}")));
        cw.write_record(&h)?;
        for s in &samples {
            let mut r = vec![fmt_f64(s.t), fmt_f64(s.u)];
            r.extend(s.v.iter().map(|v| fmt_f64(*v)));
            r.extend(s.p.iter().map(|v| fmt_f64(*v)));
            r.extend(s.q.iter().map(|v| fmt_f64(*v)));
            cw.write_record(&r)?;
        }
        cw.flush()
    })?;
    let t: Vec<f64> = samples.iter().map(|s| s.t).collect();
    let vs: Vec<Vec<f64>> = (0..n).map(|i| samples.iter().map(|s| s.v[i]).collect()).collect();
    // Legend labels: the accumulator's name up to any parenthesis ("Act 1 (front spiral)" -> "Act 1").
    let names: Vec<String> = params.accumulators.iter().map(|a| a.name.split(" (").next().unwrap_or(&a.name).to_string()).collect();
    let mut vlines = vec![];
    for (label, v) in [("t_B", o.t_b), ("t_C", o.t_c), ("t_E", o.t_e), ("t_F", o.t_f)] {
        if let Some(v) = v {
            vlines.push((v, label.to_string()));
        }
    }
    let plot = crate::output::plot::LinePlot {
        series: (0..n).map(|i| crate::output::plot::Series { label: names[i].clone(), x: &t, y: &vs[i] }).collect(),
        hlines: vec![(params.contact, format!("V_c {}", params.contact)), (params.anchor, format!("V_a {}", params.anchor))],
        vlines,
        x_label: if opt.all_cycles { "t (s)".into() } else { "t in the steady cycle (s)".into() },
        y_label: "V (volume coefficient)".into(),
        title: format!("{}: J_vol {:.4}, {}", scene.name, o.j_vol, o.status.as_str()),
    };
    let cv = crate::output::plot::line_plot(&plot);
    write_atomic(&dir.join("trajectory.png"), |w| cv.write_png(w))?;
    Ok((path, o))
}

/// Where a FREE sweep runs.
pub enum FreeEngine<'a> {
    /// The CPU reference in this precision.
    Cpu(Precision),
    /// The WGSL kernel (`shaders/free.wgsl`), f64 when true.
    Gpu(&'a crate::backend::gpu::GpuContext, bool),
}

impl FreeEngine<'_> {
    /// Rank a range of cases (k best by cost, status counts).
    pub fn rank(
        &self,
        scene: &crate::scene::free::FreeScene,
        k: usize,
        range: std::ops::Range<usize>,
        progress: &(dyn Fn(usize) + Sync),
    ) -> Result<cpu::free::Ranking, Error> {
        match self {
            FreeEngine::Cpu(Precision::F64) => Ok(cpu::free::rank::<f64>(scene, k, range, progress)),
            FreeEngine::Cpu(Precision::F32) => Ok(cpu::free::rank::<f32>(scene, k, range, progress)),
            FreeEngine::Gpu(ctx, f64_) => ctx.free_rank(scene, k, range, *f64_, progress).map_err(|e| Error::Unsupported(format!("--backend gpu: {e}"))),
        }
    }
    /// Every output of the listed cases.
    pub fn evaluate(&self, scene: &crate::scene::free::FreeScene, cases: &[usize]) -> Result<Vec<crate::model::free::FreeOutcome>, Error> {
        match self {
            FreeEngine::Cpu(Precision::F64) => Ok(cpu::free::evaluate::<f64>(scene, cases)),
            FreeEngine::Cpu(Precision::F32) => Ok(cpu::free::evaluate::<f32>(scene, cases)),
            FreeEngine::Gpu(ctx, f64_) => ctx.free_evaluate(scene, cases, *f64_).map_err(|e| Error::Unsupported(format!("--backend gpu: {e}"))),
        }
    }
}

/// Cases per block of results.csv when a FREE scene writes every case.
const FREE_BLOCK: usize = 1 << 20;

/// `softsweep run` on a FREE scene: rank every case, then evaluate the best k and the slices
/// in full on the same backend; results.csv with every case only with `output.all = true`.
pub fn run_free(mut scene: crate::scene::free::FreeScene, opt: &RunOptions) -> Result<RunReport, Error> {
    use crate::output::free as fo;
    if opt.method.is_some() {
        return Err(Error::Override { arg: "--method".into(), message: "a FREE scene has no integrator (the kinematics are solved by Newton)".into() });
    }
    scene.apply_overrides(&opt.sets)?;
    let gpu = match opt.backend {
        BackendChoice::Cpu => None,
        BackendChoice::Gpu => Some(crate::backend::gpu::GpuContext::new().map_err(|e| Error::Unsupported(format!("--backend gpu: {e}")))?),
        BackendChoice::Auto => {
            let ctx = crate::backend::gpu::GpuContext::new().ok().filter(|c| opt.precision == Precision::F32 || c.f64);
            if !opt.quiet {
                match &ctx {
                    Some(c) => eprintln!("softsweep: backend auto -> gpu ({})", c.adapter),
                    None => eprintln!("softsweep: backend auto -> cpu (no usable GPU adapter)"),
                }
            }
            ctx
        }
    };
    let engine = match &gpu {
        Some(c) => {
            if opt.precision == Precision::F64 && !c.f64 {
                return Err(Error::Unsupported(format!("--backend gpu: adapter {} has no f64 shaders; use --precision f32", c.adapter)));
            }
            FreeEngine::Gpu(c, opt.precision == Precision::F64)
        }
        None => FreeEngine::Cpu(opt.precision),
    };
    let n = scene.case_count();
    let t0 = std::time::Instant::now();
    let progress = Progress::new(n as u64, opt.quiet);
    let mut ranking = engine.rank(&scene, scene.best, 0..n, &|d| progress.update(d as u64))?;
    progress.finish();
    let elapsed = t0.elapsed().as_secs_f64();
    // GPU time of the sweep's dispatches (not of the slice evaluated below).
    let kernel_s = gpu.as_ref().and_then(|g| g.kernel_seconds());
    // Designs equal in cost to within rounding are ties (the paper's optimum is a four-fold
    // one: alpha <-> beta and gamma -> -gamma at zero twist); which one rounding puts first
    // depends on the backend, so ties are listed by case index and the lowest is the best.
    let u = match opt.precision {
        Precision::F64 => f64::EPSILON / 2.0,
        Precision::F32 => f32::EPSILON as f64 / 2.0,
    };
    // Phi's entries carry an error of about 64 u (1 + |R^| + |lambda_x^| + |delta^|) (R and
    // lambda_x are of the size of their targets near the optimum), so the cost Phi^T Phi one
    // of 2 |Phi| e + e^2.
    let ob = &scene.objective;
    let e = 64.0 * u * (1.0 + ob.helix_radius.abs() + ob.lambda_x.abs() + ob.twist.abs());
    let qn = ob.q.iter().map(|x| x.abs()).fold(0.0, f64::max);
    let ties = ranking.best.first().map(|b| b.0).map(|c0| {
        let tol = qn * (2.0 * (c0.abs() / qn.max(1e-300)).sqrt() * e + e * e);
        let n_tie = ranking.best.iter().take_while(|b| b.0 <= c0 + tol).count();
        ranking.best[..n_tie].sort_by_key(|b| b.1);
        n_tie
    });
    let best_idx = ranking.best.first().map(|b| b.1);
    let best_cases: Vec<usize> = ranking.best.iter().map(|b| b.1).collect();
    let slices = fo::slices(&scene, best_idx);
    // One evaluation of every case that is written in full (best k and slices).
    let mut wanted: Vec<usize> = best_cases.clone();
    for sl in &slices {
        wanted.extend(&sl.cases);
    }
    let full = engine.evaluate(&scene, &wanted)?;
    let (best_out, mut rest) = full.split_at(best_cases.len());
    let dir = out_dir_named(&scene.name, scene.output.dir.as_deref(), opt.out.as_deref());
    std::fs::create_dir_all(&dir).map_err(|source| Error::Output { path: dir.clone(), source })?;
    let best: Vec<(usize, crate::model::free::FreeOutcome)> = best_cases.iter().copied().zip(best_out.iter().copied()).collect();
    let mut files = vec![];
    if scene.best > 0 {
        files.push(fo::write_best(&dir, &scene, &best)?);
    }
    for sl in &slices {
        let (mine, r) = rest.split_at(sl.cases.len());
        rest = r;
        files.extend(fo::write_slice(&dir, &scene, sl, mine, best_idx)?);
    }
    if scene.output.all {
        let mut err = None;
        write_atomic(&dir.join("results.csv"), |w| {
            let mut cw = csv::Writer::from_writer(w);
            cw.write_record(fo::header(&scene))?;
            let mut start = 0;
            while start < n {
                let end = (start + FREE_BLOCK).min(n);
                let idx: Vec<usize> = (start..end).collect();
                let outs = match engine.evaluate(&scene, &idx) {
                    Ok(o) => o,
                    Err(e) => {
                        let msg = e.to_string();
                        err = Some(e);
                        return Err(std::io::Error::other(msg));
                    }
                };
                for (i, o) in idx.iter().zip(&outs) {
                    cw.write_record(fo::row(&scene, *i, o))?;
                }
                start = end;
            }
            cw.flush()
        })
        .map_err(|e| err.take().unwrap_or(e))?;
        files.push("results.csv".into());
    }
    let axes: Vec<serde_json::Value> = scene
        .axes
        .iter()
        .map(|a| {
            serde_json::json!({
                "key": a.name, "unit": a.slot.unit(), "count": a.values.len(), "index_column": format!("i_{}", a.name),
                "min": a.values.iter().cloned().fold(f64::INFINITY, f64::min),
                "max": a.values.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
            })
        })
        .collect();
    let o = &scene.objective;
    let sum = serde_json::json!({
        "tool": "softsweep",
        "version": env!("CARGO_PKG_VERSION"),
        "model": "free",
        "scene": { "name": scene.name, "source": scene.source, "sha256": scene.hash, "description": scene.description },
        "cases": n,
        "backend": if gpu.is_some() { "gpu" } else { "cpu" },
        "precision": opt.precision.as_str(),
        "device": gpu.as_ref().map(|g| g.adapter.clone()).unwrap_or_else(cpu_name),
        "threads": rayon::current_num_threads(),
        "elapsed_s": elapsed,
        "cases_per_s": if elapsed > 0.0 { n as f64 / elapsed } else { 0.0 },
        "gpu_kernel_s": kernel_s,
        "order": "row-major: the first axis varies slowest, the last fastest",
        "axes": axes,
        "geometry": { "unit": scene.unit, "radius": scene.radius, "length": scene.length,
                      "alpha": scene.fixed[0], "beta": scene.fixed[1], "gamma": scene.fixed[2], "volume": scene.fixed[3] },
        "objective": { "helix_radius": o.helix_radius, "lambda_x": o.lambda_x, "twist": o.twist, "q": o.q },
        "units": { "angles": "deg", "twist": "rad", "rho": scene.unit, "helix_radius": scene.unit, "helix_angle": "deg" },
        "status_counts": fo::counts_json(&ranking.counts),
        "best": best.first().map(|(i, b)| fo::case_json(&scene, *i, b)).unwrap_or(serde_json::Value::Null),
        "best_ties": ties.unwrap_or(0),
        "tie_rule": "designs whose cost is within rounding of the lowest (2 |Phi| e + e^2, e = 64 u (1 + |R^| + |lambda_x^| + |delta^|)) are ties, listed by case index; the first is `best`",
        "best_k": best.iter().map(|(i, b)| fo::case_json(&scene, *i, b)).collect::<Vec<_>>(),
        "files": files,
    });
    crate::output::atomic::write_json_atomic(&dir.join("summary.json"), &sum)?;
    Ok(RunReport { dir, summary: sum })
}

fn out_dir_named(name: &str, scene_dir: Option<&str>, out: Option<&Path>) -> PathBuf {
    out.map(Path::to_path_buf).or_else(|| scene_dir.map(PathBuf::from)).unwrap_or_else(|| PathBuf::from("out").join(name))
}
