//! The commands behind the CLI, as library functions returning `Result` (only `main` prints
//! errors and exits).

use crate::backend::{cpu, BackendChoice};
use crate::error::Error;
use crate::output::{atomic::write_atomic, fmt_f64, results, summary};
use crate::scene::Scene;
use crate::sim::{run_record, Precision, Record};
use std::path::{Path, PathBuf};

/// Load a scene file, or the embedded default when `path` is None.
pub fn load_scene(path: Option<&Path>) -> Result<Scene, Error> {
    Ok(match path {
        Some(p) => Scene::from_file(p)?,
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
    let mut scene = load_scene(scene_path)?;
    if let Some(m) = &opt.method {
        scene.set_method(m)?;
    }
    scene.apply_overrides(&opt.sets)?;
    // The GPU runs fixed-step RK4 so far (issue 3 adds the adaptive kernels).
    let rk4 = scene.base.method == "rk4";
    let gpu = match opt.backend {
        BackendChoice::Cpu => None,
        BackendChoice::Gpu => {
            if !rk4 {
                return Err(Error::Unsupported(format!(
                    "--backend gpu: method {} does not run on the GPU yet (rk4 does: --method rk4); use --backend cpu",
                    scene.base.method
                )));
            }
            Some(crate::backend::gpu::GpuContext::new().map_err(|e| Error::Unsupported(format!("--backend gpu: {e}")))?)
        }
        BackendChoice::Auto => {
            let ctx = if rk4 { crate::backend::gpu::GpuContext::new().ok() } else { None };
            let ctx = ctx.filter(|c| opt.precision == Precision::F32 || c.f64);
            if !opt.quiet {
                match &ctx {
                    Some(c) => eprintln!("softsweep: backend auto -> gpu ({})", c.adapter),
                    None if !rk4 => eprintln!("softsweep: backend auto -> cpu (method {} runs on the CPU only so far)", scene.base.method),
                    None => eprintln!("softsweep: backend auto -> cpu (no usable GPU adapter)"),
                }
            }
            ctx
        }
    };
    let backend = if gpu.is_some() { "gpu" } else { "cpu" };
    let n = scene.case_count();
    let t0 = std::time::Instant::now();
    let progress = Progress::new(n as u64, opt.quiet);
    let outcomes = match &gpu {
        None => cpu::run_sweep(&scene, opt.precision, &|d| progress.update(d as u64)),
        Some(ctx) => run_gpu_rk4(ctx, &scene, opt.precision == Precision::F64, &|d| progress.update(d as u64))?,
    };
    progress.finish();
    let elapsed = t0.elapsed().as_secs_f64();
    let dir = out_dir(&scene, opt.out.as_deref());
    std::fs::create_dir_all(&dir).map_err(|source| Error::Output { path: dir.clone(), source })?;
    write_atomic(&dir.join("results.csv"), |w| results::write(w, &scene, &outcomes))?;
    let mut files = vec!["results.csv".to_string()];
    files.extend(crate::output::heatmap::write_all(&dir, &scene, &outcomes)?);
    let info = summary::RunInfo {
        backend: backend.into(),
        precision: opt.precision.as_str().into(),
        device: gpu.as_ref().map(|g| g.adapter.clone()).unwrap_or_else(cpu_name),
        threads: rayon::current_num_threads(),
        elapsed_s: elapsed,
        files,
    };
    let sum = summary::summary(&scene, &outcomes, &info);
    write_atomic(&dir.join("summary.json"), |w| {
        serde_json::to_writer_pretty(&mut *w, &sum).map_err(std::io::Error::other)?;
        std::io::Write::write_all(w, b"\n")
    })?;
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

/// A sweep with fixed-step RK4 on the GPU, in chunks of at most 100,000 cases (within the
/// default 128 MiB storage binding and 65,535 workgroups of 64). Invalid cases get their status
/// on the host, as on the CPU.
fn run_gpu_rk4(
    ctx: &crate::backend::gpu::GpuContext,
    scene: &Scene,
    f64_: bool,
    progress: &dyn Fn(usize),
) -> Result<Vec<crate::sim::Outcome>, Error> {
    const CHUNK: usize = 100_000;
    let n = scene.case_count();
    let mut out: Vec<Option<crate::sim::Outcome>> = vec![None; n];
    let mut done = 0;
    let mut start = 0;
    while start < n {
        let end = (start + CHUNK).min(n);
        let mut idx = vec![];
        let mut cases = vec![];
        for i in start..end {
            let p = scene.params(i);
            match p.validate() {
                Err((k, m)) => out[i] = Some(crate::sim::Outcome::invalid(p.n(), format!("{k}: {m}"))),
                Ok(()) => {
                    let mut c = p.resolve();
                    // No Anderson acceleration on the GPU yet: the plain cycle iteration.
                    c.solver.accelerate = false;
                    idx.push(i);
                    cases.push(c);
                }
            }
        }
        let res = ctx.run_rk4(&cases, f64_).map_err(|e| Error::Unsupported(format!("--backend gpu: {e}")))?;
        for (i, o) in idx.into_iter().zip(res) {
            out[i] = Some(o);
        }
        done += end - start;
        progress(done);
        start = end;
    }
    Ok(out.into_iter().map(|o| o.expect("every case evaluated")).collect())
}

fn cpu_name() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| s.lines().find(|l| l.starts_with("model name")).map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string()))
        .unwrap_or_else(|| std::env::consts::ARCH.to_string())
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
