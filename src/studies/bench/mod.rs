//! `softsweep bench`: the speed-accuracy trade of the robot model measured on the user's own
//! machine.
//!
//! For a stratified sample of a scene's cases it computes a reference with the tightest f64
//! setting (RODAS4, rtol 1e-11, steady_tol 1e-10; its own uncertainty is reported as the
//! difference to rtol 1e-10), then for every (method, accuracy setting, precision, backend)
//! of the ladder measures wall time and the error against the reference: max and median
//! |dJ_vol| and event-time differences over the cases, and the fraction of cases whose status
//! differs. The laminar transition pressure is a ladder of its own, reported as a *model*
//! change (kind `model`), not as solver error. Outputs: bench.csv, bench.md and a log-log
//! work-precision diagram, work-precision.png and .svg ([`report`]).

pub mod peers;
pub mod report;

use crate::backend::BackendChoice;
use crate::error::Error;
use crate::model::Model;
use crate::gpu::GpuContext;
use crate::model::Precision;
use crate::models::robot::equations::FlowLaw;
use crate::models::robot::scene::{DEFAULT_RTOL, DEFAULT_STEADY_TOL};
use crate::models::robot::sim::{run_case, Outcome, Status};
use crate::models::robot::{Case, RobotModel};
use crate::ode::Method;
use crate::sweep::Sweep;

/// A robot scene.
pub type Scene = Sweep<RobotModel>;
use std::path::PathBuf;

/// Options of `softsweep bench`.
#[derive(Debug, Clone)]
pub struct BenchOptions {
    /// Output folder (default out/bench-<scene name>/).
    pub out: Option<PathBuf>,
    /// Sample size (stratified by outcome, see [`stratified`]).
    pub cases: usize,
    /// Backends: cpu, gpu (GPU rows only, plus the CPU f64 reference), auto (both where a GPU exists).
    pub backend: BackendChoice,
    /// Two rungs per family instead of the full ladder (for tests and a first look).
    pub quick: bool,
    /// Timed repetitions per configuration (the best is kept).
    pub repeat: usize,
    /// Peer baselines (None: not run).
    pub peers: Option<peers::PeerOptions>,
    /// `key=value` overrides of the scene.
    pub sets: Vec<String>,
    /// No progress lines.
    pub quiet: bool,
}

/// One configuration of the ladder.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    /// `solver` (same model, different numerics) or `model` (laminar regularisation).
    pub kind: &'static str,
    /// Method and its setting.
    pub method: Method,
    /// Steady-state tolerance used with it.
    pub steady_tol: f64,
    /// Precision.
    pub precision: Precision,
    /// `cpu` or `gpu`.
    pub backend: &'static str,
    /// Orifice law (None: the scene's).
    pub flow: Option<FlowLaw>,
}

impl Config {
    /// Series label of the work-precision diagram: method, precision, backend (and law).
    pub fn family(&self) -> String {
        let law = match self.flow {
            Some(FlowLaw::Piecewise { p_t }) if self.kind == "solver" => format!(" p_t {p_t} Pa"),
            _ => String::new(),
        };
        if self.kind == "model" {
            return format!("laminar {} {} {}", self.method.name(), self.precision.as_str(), self.backend);
        }
        format!("{} {} {}{law}", self.method.name(), self.precision.as_str(), self.backend)
    }
    /// The accuracy setting as text (`rtol=1e-6`, `dt=2e-5`, `p_t=1 Pa`).
    pub fn setting(&self) -> String {
        let m = match self.method {
            Method::Rk4 { dt } => format!("dt={dt:e}"),
            m => format!("rtol={:e}", m.rtol().unwrap_or(0.0)),
        };
        match self.flow {
            Some(FlowLaw::Piecewise { p_t }) | Some(FlowLaw::Smooth { p_t }) => format!("{m} p_t={p_t} Pa"),
            _ => m,
        }
    }
}

/// An adaptive method's setting on the ladder: atol = rtol / 100, steady_tol = rtol / 5 (the
/// default scene's ratios: rtol 5e-8, atol 5e-10, steady_tol 1e-8).
fn adaptive(m: &str, rtol: f64, precision: Precision, backend: &'static str, flow: Option<FlowLaw>) -> Config {
    let atol = rtol * 1e-2;
    let method = match m {
        "dopri5" => Method::Dopri5 { rtol, atol },
        "rodas3" => Method::Rodas3 { rtol, atol },
        _ => Method::Rodas4 { rtol, atol },
    };
    Config { kind: "solver", method, steady_tol: rtol * 0.2, precision, backend, flow }
}

/// The ladder of configurations: CPU always (unless `gpu_only`), GPU rows where a context is given.
pub fn ladder(quick: bool, gpu: Option<&GpuContext>, gpu_only: bool) -> Vec<Config> {
    use Precision::{F32, F64};
    let pick = |v: &[f64]| -> Vec<f64> { if quick { vec![v[0], v[v.len() - 1]] } else { v.to_vec() } };
    let mut c = vec![];
    let f32_law = Some(FlowLaw::Piecewise { p_t: 0.1 });
    if !gpu_only {
        for r in pick(&[1e-4, 1e-5, 1e-6, 5e-7, 2e-7, 1e-7, 5e-8, 1e-8, 1e-9, 1e-10]) {
            c.push(adaptive("rodas4", r, F64, "cpu", None));
        }
        for r in pick(&[1e-4, 1e-5, 1e-6, 1e-7, 1e-8]) {
            c.push(adaptive("rodas3", r, F64, "cpu", None));
        }
        for r in pick(&[1e-4, 1e-6, 1e-8]) {
            c.push(adaptive("dopri5", r, F64, "cpu", None));
        }
        for dt in pick(&[1e-4, 5e-5, 2e-5]) {
            c.push(Config { kind: "solver", method: Method::Rk4 { dt }, steady_tol: DEFAULT_STEADY_TOL, precision: F64, backend: "cpu", flow: None });
        }
        // f32 on the pure law (each piece's expansion, issue 18) and, for scale, on the laminar
        // law with p_t = 0.1 Pa, which was the cure before it (docs/PERFORMANCE.md).
        for r in pick(&[1e-4, 1e-5, 2e-6]) {
            c.push(adaptive("rodas4", r, F32, "cpu", None));
        }
        for r in pick(&[1e-4, 1e-5, 2e-6]) {
            c.push(adaptive("rodas4", r, F32, "cpu", f32_law));
        }
        // The model ladder: the default setting on the laminar law (0 = the pure sqrt law).
        for pt in pick(&[0.1, 1.0, 10.0, 100.0]) {
            let mut k = adaptive("rodas4", DEFAULT_RTOL, F64, "cpu", Some(FlowLaw::Piecewise { p_t: pt }));
            k.kind = "model";
            c.push(k);
        }
    }
    if let Some(g) = gpu {
        if g.f64 {
            for r in pick(&[2e-7, 5e-8, 1e-9]) {
                c.push(adaptive("rodas4", r, F64, "gpu", None));
            }
        }
        // f32 on the paper's pure law: the kernels form the differences as the CPU's f32
        // robot does (shaders/robot/diffs_wide.wgsl).
        for r in pick(&[1e-4, 1e-5, 2e-6]) {
            c.push(adaptive("rodas4", r, F32, "gpu", None));
        }
        for dt in pick(&[1e-4, 2e-5]) {
            c.push(Config { kind: "solver", method: Method::Rk4 { dt }, steady_tol: DEFAULT_STEADY_TOL, precision: F32, backend: "gpu", flow: None });
        }
    }
    c
}

/// A stratified sample of a scene's cases: m evenly spaced indices along each of the d axes
/// (ends included), m = max(2, floor(n^(1/d))) capped at the axis length; all cases if the
/// sweep has at most n.
pub fn sample(scene: &Scene, n: usize) -> Vec<usize> {
    let total = scene.count();
    if total <= n || scene.space.axes.is_empty() {
        return (0..total.min(n.max(1))).collect();
    }
    let d = scene.space.axes.len();
    let m = ((n as f64).powf(1.0 / d as f64) + 1e-9).floor().max(2.0) as usize;
    let picks: Vec<Vec<usize>> = scene
        .space
        .axes
        .iter()
        .map(|a| {
            let len = a.values.len();
            let k = m.min(len);
            let mut v: Vec<usize> = (0..k).map(|j| if k == 1 { 0 } else { (j * (len - 1) + (k - 1) / 2) / (k - 1) }).collect();
            v.dedup();
            v
        })
        .collect();
    let strides: Vec<usize> = (0..d).map(|i| scene.space.axes[i + 1..].iter().map(|a| a.values.len()).product()).collect();
    let mut out = vec![0usize];
    for (i, p) in picks.iter().enumerate() {
        let st = strides[i];
        out = out.iter().flat_map(|base| p.iter().map(move |j| base + j * st)).collect();
    }
    out
}

/// A sample stratified by outcome: a grid sample of at most 4,096 candidates (see
/// [`sample`]) is evaluated once at the fast setting (RODAS4, rtol 1e-6) and split into strata
/// by status and by whether J_vol > 0; `n` cases are shared equally among the non-empty strata
/// (what one stratum cannot fill goes to the others), and within a stratum they are evenly
/// spaced in the order of J_vol (ties by case index). A plain grid sample of the paper's sweep
/// lands mostly where J_vol = 0 (a 4 x 4 sample: all 16 cases), which says nothing about the
/// objective's error.
pub fn stratified(scene: &Scene, n: usize) -> Vec<usize> {
    let cand = sample(scene, 4096);
    if cand.len() <= n {
        return cand;
    }
    use rayon::prelude::*;
    let pre: Vec<(usize, Status, f64)> = cand
        .par_iter()
        .map(|&i| {
            let p = scene.model.params_at(&scene.space, i);
            if p.validate().is_err() {
                return (i, Status::Invalid, 0.0);
            }
            let mut c = p.resolve();
            c.solver.method = Method::Rodas4 { rtol: 1e-6, atol: 1e-8 };
            c.solver.steady_tol = 2e-7;
            let o = run_case(&c.robot, &c.events, &c.solver, Precision::F64);
            (i, o.status, if o.j_vol.is_finite() { o.j_vol } else { 0.0 })
        })
        .collect();
    let mut strata: std::collections::BTreeMap<(Status, bool), Vec<(f64, usize)>> = Default::default();
    for (i, st, j) in pre {
        strata.entry((st, j > 0.0)).or_default().push((j, i));
    }
    let mut groups: Vec<Vec<(f64, usize)>> = strata.into_values().collect();
    for g in &mut groups {
        g.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    }
    // Equal shares, smallest strata first so that their leftovers go to the larger ones.
    groups.sort_by_key(|g| g.len());
    let mut left = n;
    let mut out = vec![];
    for (k, g) in groups.iter().enumerate() {
        let share = (left / (groups.len() - k)).min(g.len());
        for j in 0..share {
            let pos = if share == 1 { g.len() / 2 } else { j * (g.len() - 1) / (share - 1) };
            out.push(g[pos].1);
        }
        left -= share;
    }
    out.sort_unstable();
    out.dedup();
    out
}

/// The cases of a sample at one configuration (invalid cases are left out and counted).
pub fn cases_at(base: &[Case], cfg: &Config) -> Vec<Case> {
    base.iter()
        .map(|c| {
            let mut c = c.clone();
            c.solver.method = cfg.method;
            c.solver.steady_tol = cfg.steady_tol;
            if let Some(f) = cfg.flow {
                c.robot.flow = f;
            }
            if cfg.backend == "gpu" && matches!(cfg.method, Method::Rk4 { .. }) {
                // The rk4 kernel iterates the plain cycle map.
                c.solver.accelerate = false;
            }
            c
        })
        .collect()
}

/// Evaluate cases on the CPU (all threads) or the GPU; returns the outcomes, the wall time and
/// the GPU kernel time (where measured).
pub fn evaluate(cases: &[Case], precision: Precision, backend: &str, gpu: Option<&GpuContext>) -> Result<(Vec<Outcome>, f64, Option<f64>), Error> {
    let t0 = std::time::Instant::now();
    if backend == "gpu" {
        let g = gpu.ok_or_else(|| Error::Unsupported("bench: no GPU context".into()))?;
        let k0 = g.kernel_seconds();
        let f64_ = precision == Precision::F64;
        let r = match cases.first().map(|c| c.solver.method) {
            Some(Method::Rk4 { .. }) => crate::models::robot::gpu::run_rk4(g, cases, f64_),
            Some(Method::Dopri5 { .. }) => crate::models::robot::gpu::run_dopri5(g, cases, f64_),
            _ => crate::models::robot::gpu::run_rodas4(g, cases, f64_),
        }
        .map_err(|e| Error::Unsupported(format!("bench --backend gpu: {e}")))?;
        let wall = t0.elapsed().as_secs_f64();
        let kernel = match (k0, g.kernel_seconds()) {
            (Some(a), Some(b)) => Some(b - a),
            _ => None,
        };
        return Ok((r, wall, kernel));
    }
    use rayon::prelude::*;
    let r: Vec<Outcome> = cases.par_iter().map(|c| run_case(&c.robot, &c.events, &c.solver, precision)).collect();
    Ok((r, t0.elapsed().as_secs_f64(), None))
}

/// Errors of a set of outcomes against the reference.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct ErrorStats {
    /// Largest |dJ_vol| over cases where both have an objective.
    pub max_dj: f64,
    /// Median |dJ_vol| over the cases whose reference J_vol is not 0.
    pub median_dj: f64,
    /// Largest event-time difference in s over events found by both.
    pub max_dt: f64,
    /// Median event-time difference.
    pub median_dt: f64,
    /// Fraction of cases whose status differs from the reference's.
    pub status_differ: f64,
    /// Cases without an objective (failed integrations).
    pub failed: usize,
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Compare outcomes with the reference case by case.
pub fn compare(reference: &[Outcome], got: &[Outcome]) -> ErrorStats {
    let (mut dj, mut dj_med, mut dt, mut differ, mut failed) = (vec![], vec![], vec![], 0usize, 0usize);
    for (r, g) in reference.iter().zip(got) {
        if r.status != g.status {
            differ += 1;
        }
        if !g.status.has_objective() {
            failed += 1;
        }
        if r.status.has_objective() && g.status.has_objective() {
            // The median is over cases with J != 0 in the reference: where no window exists
            // every setting agrees exactly, and half the default sample is such cases.
            if r.j_vol != 0.0 {
                dj_med.push((r.j_vol - g.j_vol).abs());
            }
            dj.push((r.j_vol - g.j_vol).abs());
            for (a, b) in [(r.t_b, g.t_b), (r.t_c, g.t_c), (r.t_e, g.t_e), (r.t_f, g.t_f)] {
                if let (Some(a), Some(b)) = (a, b) {
                    dt.push((a - b).abs());
                }
            }
        }
    }
    let max = |v: &[f64]| if v.is_empty() { f64::NAN } else { v.iter().cloned().fold(0.0f64, f64::max) };
    ErrorStats {
        max_dj: max(&dj),
        median_dj: median(dj_med),
        max_dt: max(&dt),
        median_dt: median(dt.clone()),
        status_differ: differ as f64 / reference.len().max(1) as f64,
        failed,
    }
}

/// One row of bench.csv.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Row {
    /// `solver` or `model`.
    pub kind: String,
    /// Method name.
    pub method: String,
    /// Setting text.
    pub setting: String,
    /// f64 / f32.
    pub precision: String,
    /// cpu / gpu.
    pub backend: String,
    /// Series label.
    pub family: String,
    /// Cases evaluated.
    pub cases: usize,
    /// Worker threads (CPU) or 0 (GPU).
    pub threads: usize,
    /// Best wall time over the repetitions, s.
    pub wall_s: f64,
    /// GPU kernel time of the best repetition, s (timestamp queries; None on the CPU).
    pub kernel_s: Option<f64>,
    /// wall_s / cases.
    pub s_per_case: f64,
    /// Mean accepted steps per case.
    pub steps_per_case: f64,
    /// Errors against the reference.
    pub err: ErrorStats,
}

/// What `softsweep bench` measured.
#[derive(Debug, Clone)]
pub struct BenchReport {
    /// Output folder.
    pub dir: PathBuf,
    /// Scene file (or "(embedded)").
    pub scene: String,
    /// Scene name.
    pub name: String,
    /// Sampled case indices.
    pub sample: Vec<usize>,
    /// Rows, in ladder order.
    pub rows: Vec<Row>,
    /// Reference wall time, s.
    pub reference_s: f64,
    /// Reference uncertainty: max |dJ| between rtol 1e-11 and 1e-10.
    pub reference_dj: f64,
    /// Machine description.
    pub machine: String,
    /// Peer baselines (when run).
    pub peers: Vec<peers::PeerRow>,
    /// Notes (skipped configurations, peers not found).
    pub notes: Vec<String>,
}

/// The reference setting: RODAS4 at rtol 1e-11 (and its check at 1e-10).
pub fn reference_config(rtol: f64) -> Config {
    Config {
        kind: "reference",
        method: Method::Rodas4 { rtol, atol: rtol * 1e-2 },
        // At most 10 rtol: the stall rule's floor (sim::run_n); tighter only ends slow
        // modes at the cycle cap.
        steady_tol: (10.0 * rtol).max(1e-10),
        precision: Precision::F64,
        backend: "cpu",
        flow: None,
    }
}

/// `softsweep bench`.
pub fn run(scene_path: Option<&std::path::Path>, opt: &BenchOptions) -> Result<BenchReport, Error> {
    let mut scene = Scene::load(scene_path, "softsweep bench")?;
    scene.prepare(&Default::default(), &opt.sets)?;
    let idx = stratified(&scene, opt.cases.max(1));
    let mut notes = vec![];
    let mut base = vec![];
    let mut kept = vec![];
    for &i in &idx {
        let p = scene.model.params_at(&scene.space, i);
        match p.validate() {
            Ok(()) => {
                let mut c = p.resolve();
                c.solver.max_cycles = c.solver.max_cycles.max(1000);
                base.push(c);
                kept.push(i);
            }
            Err((k, m)) => notes.push(format!("case {i} left out: {k}: {m}")),
        }
    }
    if base.is_empty() {
        return Err(Error::Unsupported(format!("bench: no valid case in the sample of {}", scene.env.source)));
    }
    let gpu = match opt.backend {
        BackendChoice::Cpu => None,
        BackendChoice::Gpu => Some(GpuContext::new().map_err(|e| Error::Unsupported(format!("bench --backend gpu: {e}")))?),
        BackendChoice::Auto => match GpuContext::new() {
            Ok(g) => Some(g),
            Err(e) => {
                notes.push(format!("no GPU rows: {e}"));
                None
            }
        },
    };
    let say = |s: &str| {
        if !opt.quiet {
            eprintln!("softsweep bench: {s}");
        }
    };
    say(&format!("{} cases of {} ({} in the scene); reference rodas4 rtol 1e-11", base.len(), scene.env.name, scene.count()));
    let (mut reference, reference_s, _) = evaluate(&cases_at(&base, &reference_config(1e-11)), Precision::F64, "cpu", None)?;
    let (check, _, _) = evaluate(&cases_at(&base, &reference_config(1e-10)), Precision::F64, "cpu", None)?;
    // At rtol 1e-11 a case can run out of steps (the Rosenbrock error estimate meets the
    // rounding of the sqrt law near equilibrium, as f32 does at its floor): such a case takes
    // its rtol 1e-10 result, and the report says how many.
    let mut fallback = 0;
    for (r, c) in reference.iter_mut().zip(&check) {
        if !r.status.has_objective() && c.status.has_objective() {
            *r = c.clone();
            fallback += 1;
        }
    }
    if fallback > 0 {
        notes.push(format!("reference: {fallback} case(s) ran out of steps at rtol 1e-11 and use rtol 1e-10"));
    }
    let reference_dj = compare(&reference, &check).max_dj;
    let configs = ladder(opt.quick, gpu.as_ref(), opt.backend == BackendChoice::Gpu);
    let mut rows = vec![];
    for cfg in &configs {
        let cases = cases_at(&base, cfg);
        let mut best: Option<(Vec<Outcome>, f64, Option<f64>)> = None;
        for _ in 0..opt.repeat.max(1) {
            let r = evaluate(&cases, cfg.precision, cfg.backend, gpu.as_ref())?;
            if best.as_ref().is_none_or(|b| r.1 < b.1) {
                best = Some(r);
            }
        }
        let (out, wall, kernel) = best.expect("at least one repetition");
        let err = compare(&reference, &out);
        let steps = out.iter().map(|o| o.stats.steps as f64).sum::<f64>() / out.len() as f64;
        let row = Row {
            kind: cfg.kind.into(),
            method: cfg.method.name().into(),
            setting: cfg.setting(),
            precision: cfg.precision.as_str().into(),
            backend: cfg.backend.into(),
            family: cfg.family(),
            cases: out.len(),
            threads: if cfg.backend == "cpu" { rayon::current_num_threads() } else { 0 },
            wall_s: wall,
            kernel_s: kernel,
            s_per_case: wall / out.len() as f64,
            steps_per_case: steps,
            err,
        };
        say(&format!(
            "{:<28} {:<22} {:>9.4} s  max|dJ| {:.2e}  max|dt| {:.2e} s  status differ {:.1} %",
            row.family, row.setting, row.wall_s, row.err.max_dj, row.err.max_dt, 100.0 * row.err.status_differ
        ));
        rows.push(row);
    }
    let peers = match &opt.peers {
        Some(p) => {
            let (rows, mut n) = peers::run(p, &say)?;
            notes.append(&mut n);
            rows
        }
        None => vec![],
    };
    let dir = opt.out.clone().unwrap_or_else(|| PathBuf::from("out").join(format!("bench-{}", scene.env.name)));
    let report = BenchReport {
        dir: dir.clone(),
        scene: scene.env.source.clone(),
        name: scene.env.name.clone(),
        sample: kept,
        rows,
        reference_s,
        reference_dj,
        machine: format!("{} ({} threads)", crate::backend::cpu_name(), rayon::current_num_threads()),
        peers,
        notes,
    };
    report::write_all(&dir, &report, gpu.as_ref().map(|g| g.adapter.as_str()))?;
    Ok(report)
}
