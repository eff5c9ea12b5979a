//! softsweep command line. Only this file prints errors and sets the exit code.

use clap::{Parser, Subcommand};
use softsweep::app;
use softsweep::backend::BackendChoice;
use softsweep::sim::Precision;
use std::path::PathBuf;

#[derive(Parser)]
#[command(name = "softsweep", version, about = "Design-space sweeps of serially actuated soft robots (seed 000)")]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

/// Where and in which precision cases are evaluated.
#[derive(clap::Args)]
struct Engine {
    /// Backend.
    #[arg(long, value_enum, default_value = "cpu")]
    backend: BackendChoice,
    /// Precision.
    #[arg(long, value_enum, default_value = "f64")]
    precision: Precision,
    /// Accuracy preset: RODAS4 at rtol 2e-7 (fast), 5e-8 (balanced, the default scene's
    /// setting) or 1e-10 (precise); measured error and speed in docs/PERFORMANCE.md.
    /// Applied before --method and --set.
    #[arg(long, value_enum)]
    accuracy: Option<softsweep::scene::Accuracy>,
}

#[derive(Subcommand)]
enum Cmd {
    /// Evaluate every case of a scene; write results.csv and summary.json.
    Run {
        /// Scene file (default: the embedded sweeps/paper-valves.toml).
        scene: Option<PathBuf>,
        #[command(flatten)]
        engine: Engine,
        /// Output folder (default: out/<scene name>/).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Override a scalar of the scene: key=value (repeatable; pins a swept key).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// Integration method (overrides the scene's solver.method): rk4, dopri5, rodas3, rodas4.
        #[arg(long)]
        method: Option<String>,
        /// Add j_vol_err and t_err to results.csv from a second evaluation of every case at a
        /// tighter setting (rtol/100 in f64; costs about 2.5-3.5x the run).
        #[arg(long)]
        error_estimate: bool,
        /// Cases per chunk (results are published chunk by chunk; default run.chunk, else 65536).
        #[arg(long)]
        chunk: Option<usize>,
        /// Skip the chunks that an interrupted run of the same scene and settings finished.
        #[arg(long)]
        resume: bool,
        /// Evaluate shard K of N (chunks c with c mod N = K) into --out; combine the parts
        /// with `softsweep merge`.
        #[arg(long, value_name = "K/N")]
        shard: Option<String>,
        /// Failed integrations: abort, record (status + NaN, the default) or retry (again on
        /// the CPU in f64). Overrides the scene's run.on_failure.
        #[arg(long, value_enum)]
        on_failure: Option<softsweep::stream::FailurePolicy>,
        /// Keep the chunk files after results.csv is written.
        #[arg(long)]
        keep_chunks: bool,
        /// No progress output.
        #[arg(long, short)]
        quiet: bool,
    },
    /// Combine the parts of a sharded run (folders of `run --shard K/N`) into one run's
    /// results.csv, heatmaps and summary.json, after checking that they belong to one run and
    /// cover every case exactly once.
    Merge {
        /// Part folders.
        #[arg(required = true)]
        parts: Vec<PathBuf>,
        /// Output folder (default: out/<scene name>/).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Find the optimum of a sweep without evaluating every case: a multi-level grid from a
    /// coarse grid down to the scene's own (fine) grid; writes refine.csv and refine.json.
    Refine {
        /// Scene file (default: the embedded sweeps/paper-valves.toml).
        scene: Option<PathBuf>,
        /// About this many points per axis on the coarse grid.
        #[arg(long, default_value_t = 9)]
        coarse: usize,
        /// Cases refined around at each level.
        #[arg(long, default_value_t = 4)]
        keep: usize,
        /// Metric maximised (j_vol, v_fwd, v_rev, locomotion_mm, ...).
        #[arg(long, default_value = "j_vol")]
        metric: String,
        /// Override a scalar: key=value (repeatable; pins a swept key).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        #[command(flatten)]
        engine: Engine,
        /// Output folder (default: out/<scene name>/refine/).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Integrate one case and write its trajectory (time, input, V_i, P_i, q_i).
    Simulate {
        /// Scene file (default: the embedded sweeps/paper-valves.toml).
        scene: Option<PathBuf>,
        /// Override a scalar: key=value (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// Take the values of this flat case index of the scene's sweep.
        #[arg(long)]
        case: Option<usize>,
        /// Output folder (default: out/<scene name>/).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Samples per cycle.
        #[arg(long, default_value_t = 2000)]
        samples: usize,
        /// Write every cycle from rest instead of the evaluated steady cycle.
        #[arg(long)]
        all_cycles: bool,
        /// Precision.
        #[arg(long, value_enum, default_value = "f64")]
        precision: Precision,
        /// Integration method (overrides the scene's solver.method): rk4, dopri5, rodas3, rodas4.
        #[arg(long)]
        method: Option<String>,
    },
    /// Measure the speed-accuracy trade: every method, accuracy setting, precision and backend
    /// on a stratified sample of the scene against a tight reference; writes bench.csv,
    /// bench.md and work-precision.png.
    Bench {
        /// Scene file (default: the embedded sweeps/paper-valves.toml).
        scene: Option<PathBuf>,
        /// Output folder (default: out/bench-<scene name>/).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Sample size (stratified by status and J_vol from a fast pre-pass).
        #[arg(long, default_value_t = 64)]
        cases: usize,
        /// cpu; gpu (GPU rows only); auto (CPU rows, and GPU rows where an adapter exists).
        #[arg(long, value_enum, default_value = "auto")]
        backend: BackendChoice,
        /// Two settings per method instead of the full ladder.
        #[arg(long)]
        quick: bool,
        /// Timed repetitions per configuration (best kept).
        #[arg(long, default_value_t = 1)]
        repeat: usize,
        /// Also run the peer baselines (numba, SciPy) on cases of the default scene.
        #[arg(long)]
        peers: bool,
        /// Folder of the peer scripts.
        #[arg(long, default_value = "../shared/baselines")]
        baselines: PathBuf,
        /// Cases for the numba baseline.
        #[arg(long, default_value_t = 50)]
        numba_cases: usize,
        /// Cases for the SciPy baseline (25-60 s a case on some; 0 skips it).
        #[arg(long, default_value_t = 3)]
        scipy_cases: usize,
        /// Wall-clock limit per peer run, s.
        #[arg(long, default_value_t = 600)]
        peer_timeout: u64,
        /// Override a scalar of the scene: key=value (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// No progress lines.
        #[arg(long, short)]
        quiet: bool,
    },
    /// Robustness of one design: J_vol over seeded valve-coefficient errors (the seed tunes
    /// its valves to 2 %) and its sensitivity dJ/dlnK; writes robust.csv and robust.json.
    Robust {
        /// Scene file (default: the embedded sweeps/paper-valves.toml; its base is Table IV's design).
        scene: Option<PathBuf>,
        /// Flat case of the scene's sweep (default: the scene's base values).
        #[arg(long)]
        case: Option<usize>,
        /// Override a scalar: key=value (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        sets: Vec<String>,
        /// Relative K error: half-width of the uniform band or the normal's standard deviation (2% or 0.02).
        #[arg(long, default_value = "2%", value_parser = softsweep::robust::parse_tolerance)]
        tolerance: f64,
        /// Draws.
        #[arg(long, default_value_t = 256)]
        draws: usize,
        /// Distribution of the relative errors.
        #[arg(long, value_enum, default_value = "uniform")]
        distribution: softsweep::robust::Distribution,
        /// Seed of the draws.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Valves perturbed, 1-based (default: all), e.g. --valves 2,3.
        #[arg(long, value_delimiter = ',')]
        valves: Vec<usize>,
        /// Rank the sweep's designs by a quantile of J_vol under the errors (rank.csv, rank.json).
        #[arg(long)]
        rank: bool,
        /// With --rank: the best N designs by nominal J_vol are drawn first.
        #[arg(long, default_value_t = 32)]
        top: usize,
        /// With --rank: the robust objective is this quantile of J_vol (0.05: p5).
        #[arg(long, default_value_t = 0.05)]
        quantile: f64,
        /// With --rank: at most this many designs drawn.
        #[arg(long, default_value_t = 4096)]
        max_candidates: usize,
        #[command(flatten)]
        engine: Engine,
        /// Output folder (default: out/<scene name>/robust/).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Fit bench data: an actuator's pressure-volume curve (eq. 3, order by eq. 5-6) or a
    /// valve's coefficient K (eq. 7-8).
    Fit {
        #[command(subcommand)]
        what: FitCmd,
    },
    /// List the GPU adapters wgpu finds, with f64 support and limits.
    Devices {
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Parse and validate a scene; print its case count and axes.
    Check {
        /// Scene file (default: the embedded sweeps/paper-valves.toml).
        scene: Option<PathBuf>,
    },
}

#[derive(Subcommand)]
enum FitCmd {
    /// Least-squares polynomial P = sum c_n (V - 1)^n; prints the residual per order, the
    /// selected order, monotonicity and a TOML snippet for a scene.
    Accumulator {
        /// CSV with a header: a volume-coefficient column (V = volume / Vref) and a pressure column.
        data: PathBuf,
        /// Volume column name (default: the first starting with `v`).
        #[arg(long)]
        volume_column: Option<String>,
        /// Pressure column name (default: the first starting with `p`).
        #[arg(long)]
        pressure_column: Option<String>,
        /// Pressure unit: Pa, kPa, 100kPa, bar, MPa, psi (or in the header: `pressure [kPa]`).
        #[arg(long)]
        unit: Option<String>,
        /// Relative residual change below which the order stops rising (eq. 5).
        #[arg(long, default_value_t = 0.025)]
        threshold: f64,
        /// Highest order tried.
        #[arg(long, default_value_t = 8)]
        max_order: usize,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Least-squares K of q = K sgn(dP) sqrt|dP| from time, pressure drop and flow (or piston
    /// position with --piston-area); prints K, the orifice area (eq. 8) and the fit error.
    Valve {
        /// CSV with a header: `time` (s), `dp` (pressure drop), `flow` (m^3/s) or `position` (m), optional `segment`.
        data: PathBuf,
        /// Pressure unit of dp (or in the header: `dp [kPa]`).
        #[arg(long)]
        unit: Option<String>,
        /// Piston area in m^2 (with a position column).
        #[arg(long)]
        piston_area: Option<f64>,
        /// Zero-phase 4th-order Butterworth low-pass cutoff in Hz (seed: 10).
        #[arg(long)]
        filter_hz: Option<f64>,
        /// Fraction of each stroke dropped at its start (seed: 1/3).
        #[arg(long, default_value_t = 1.0 / 3.0)]
        trim: f64,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
}

fn main() {
    let cli = Cli::parse();
    let r: Result<(), softsweep::error::Error> = (|| {
        match cli.cmd {
            Cmd::Merge { parts, out } => {
                let rep = app::merge(&parts, out.as_deref())?;
                let s = &rep.summary;
                println!("softsweep merge: {} parts, {} cases -> {}", parts.len(), s["cases"], rep.dir.display());
                println!("status: {}", s["status_counts"]);
                println!("best: {}", s["best"]);
            }
            Cmd::Run { scene, engine: Engine { backend, precision, accuracy }, out, sets, method, error_estimate, chunk, resume, shard, on_failure, keep_chunks, quiet } => {
                let sharded = shard.is_some();
                let rep = app::run(
                    scene.as_deref(),
                    &app::RunOptions { backend, precision, out, sets, method, quiet, accuracy, error_estimate, chunk, resume, shard, on_failure, keep_chunks },
                )?;
                let s = &rep.summary;
                if sharded {
                    println!("softsweep: shard {}: {} chunks, {} cases -> {} (combine the parts with `softsweep merge`)", s["shard"].as_str().unwrap_or(""), s["chunks"], s["cases"], rep.dir.display());
                    return Ok(());
                }
                println!(
                    "softsweep: {} cases in {:.3} s ({:.0} cases/s, {} {}) -> {}",
                    s["cases"],
                    s["elapsed_s"].as_f64().unwrap_or(0.0),
                    s["cases_per_s"].as_f64().unwrap_or(0.0),
                    s["backend"].as_str().unwrap_or(""),
                    s["precision"].as_str().unwrap_or(""),
                    rep.dir.display()
                );
                println!("status: {}", s["status_counts"]);
                println!("best: {}", s["best"]);
            }
            Cmd::Refine { scene, coarse, keep, metric, sets, engine: Engine { backend, precision, accuracy }, out } => {
                let opt = softsweep::refine::RefineOptions { coarse, keep, metric: metric.clone() };
                let (dir, r, js) = app::refine(scene.as_deref(), &opt, &sets, accuracy, backend, precision, out.as_deref())?;
                println!(
                    "softsweep refine: best {metric} {:.6} at case {} after {} evaluations ({:.1} % of the {}-case grid, {} levels) -> {}",
                    r.best, r.best_case, r.evaluations, 100.0 * r.evaluations as f64 / r.fine_cases as f64, r.fine_cases, r.levels.len(), dir.display()
                );
                println!("best: {}", js["best"]);
            }
            Cmd::Simulate { scene, sets, case, out, samples, all_cycles, precision, method } => {
                let (path, o) =
                    app::simulate(scene.as_deref(), &app::SimulateOptions { sets, case, out, samples, all_cycles, precision, method })?;
                println!(
                    "softsweep: {} -> j_vol {:.6} v_fwd {:.6} v_rev {:.6} t_b {:?} t_c {:?} t_e {:?} t_f {:?} cycles {} status {} steps {} rejected {} rhs {} jac {}",
                    path.display(),
                    o.j_vol,
                    o.v_fwd,
                    o.v_rev,
                    o.t_b,
                    o.t_c,
                    o.t_e,
                    o.t_f,
                    o.cycles,
                    o.status.as_str(),
                    o.stats.steps,
                    o.stats.rejected,
                    o.stats.rhs_evals,
                    o.stats.jac_evals
                );
            }
            Cmd::Bench { scene, out, cases, backend, quick, repeat, peers, baselines, numba_cases, scipy_cases, peer_timeout, sets, quiet } => {
                let dir = out.clone();
                let peers = peers.then(|| softsweep::bench::peers::PeerOptions {
                    dir: baselines,
                    numba_cases,
                    scipy_cases,
                    timeout_s: peer_timeout,
                    work: dir.clone().unwrap_or_else(|| PathBuf::from("out/bench-peers")).join("peers"),
                });
                let rep = softsweep::bench::run(scene.as_deref(), &softsweep::bench::BenchOptions { out, cases, backend, quick, repeat, peers, sets, quiet })?;
                println!("softsweep bench: {} configurations on {} cases -> {}", rep.rows.len(), rep.sample.len(), rep.dir.display());
                for n in &rep.notes {
                    println!("note: {n}");
                }
            }
            Cmd::Fit { what: FitCmd::Accumulator { data, volume_column, pressure_column, unit, threshold, max_order, json } } => {
                let t = softsweep::fit::Table::read(&data)?;
                let f = softsweep::fit::accumulator::fit(&t, &softsweep::fit::accumulator::AccumulatorFitOptions { volume_column, pressure_column, unit, threshold, max_order })?;
                if json {
                    println!("{}", serde_json::to_string_pretty(&f).unwrap_or_default());
                } else {
                    println!("{}: {} points, V in [{}, {}], pressure in {}", data.display(), f.points, f.v_range.0, f.v_range.1, f.unit);
                    for o in &f.orders {
                        println!("  order {}: res {:.4e} {}{}", o.order, o.residual, o.change.map(|e| format!("e {:.2} %", 100.0 * e)).unwrap_or_default(), if o.order == f.selected { "  <- selected" } else { "" });
                    }
                    println!("monotone over the data: {}", if f.monotone { "yes" } else { "NO (dP/dV <= 0 somewhere: the model's equilibria may not be unique)" });
                    print!("{}", f.toml());
                }
            }
            Cmd::Fit { what: FitCmd::Valve { data, unit, piston_area, filter_hz, trim, json } } => {
                let t = softsweep::fit::Table::read(&data)?;
                let o = softsweep::fit::valve::ValveFitOptions { unit, piston_area, filter_hz, trim, ..Default::default() };
                let f = softsweep::fit::valve::fit(&t, &o)?;
                if json {
                    println!("{}", serde_json::to_string_pretty(&f).unwrap_or_default());
                } else {
                    println!(
                        "{}: K = {:.5e} m^3 Pa^-1/2 s^-1, orifice area {:.5e} m^2 (Cd {}, rho {}), relative RMS residual {:.2} % over {} samples of {} strokes",
                        data.display(), f.k, f.area, o.cd, o.rho, 100.0 * f.relative_rms, f.samples, f.strokes
                    );
                    println!("[[valves]]\nk = {:.6e}", f.k);
                }
            }
            Cmd::Robust { scene, case, sets, tolerance, draws, distribution, seed, valves, rank, top, quantile, max_candidates, engine: Engine { backend, precision, accuracy }, out } => {
                if let Some(v) = valves.iter().find(|v| **v == 0) {
                    return Err(softsweep::error::Error::Override { arg: format!("--valves {v}"), message: "valves are numbered from 1".into() });
                }
                let study = softsweep::robust::RobustOptions { tolerance, draws, distribution, seed, valves: valves.iter().map(|v| v - 1).collect() };
                let ro = app::RobustRunOptions { case, sets, accuracy, study, backend, precision, out };
                if rank {
                    let rk = softsweep::robust::RankOptions { top, quantile, max_candidates };
                    let (dir, r, js) = app::robust_rank(scene.as_deref(), &ro, &rk)?;
                    let show = |k: &str| {
                        let d = &js[k];
                        format!("case {} (nominal J_vol {:.6}, rank {}; p{} {:.6})", d["case"], d["nominal_j_vol"].as_f64().unwrap_or(f64::NAN), d["nominal_rank"], 100.0 * quantile, d["score"].as_f64().unwrap_or(f64::NAN))
                    };
                    println!(
                        "softsweep robust --rank: {} designs drawn {} times each ({} evaluations) -> {}",
                        r.designs.len(), draws, r.evaluations, dir.display()
                    );
                    println!("robust best:  {}", show("robust_best"));
                    println!("nominal best: {}", show("nominal_best"));
                    if !r.complete {
                        println!("note: {} designs with nominal J_vol above the best score were not drawn (--max-candidates)", r.undrawn_above_best);
                    }
                    return Ok(());
                }
                let (dir, r, _) = app::robust(scene.as_deref(), &ro)?;
                let s = &r.j_vol;
                println!(
                    "softsweep robust: nominal J_vol {:.6} ({}); over {} draws of {:.2} % K error: mean {:.6}, std {:.2e}, p5 {:.6}, p50 {:.6}, p95 {:.6}, range [{:.6}, {:.6}] -> {}",
                    r.nominal, r.nominal_status.as_str(), s.n, 100.0 * tolerance, s.mean, s.std, s.p5, s.p50, s.p95, s.min, s.max, dir.display()
                );
                if let (Some(l0), Some(l)) = (r.nominal_locomotion_mm, &r.locomotion_mm) {
                    println!("locomotion: nominal {l0:.2} mm per cycle; mean {:.2}, p5 {:.2}, p50 {:.2}, p95 {:.2} mm", l.mean, l.p5, l.p50, l.p95);
                }
                println!("status: {:?}", r.status_counts);
                println!("dJ/dlnK: {}", r.sensitivity.iter().enumerate().map(|(i, v)| format!("K{} {v:.4e}", i + 1)).collect::<Vec<_>>().join(", "));
            }
            Cmd::Devices { json } => {
                let a = softsweep::backend::gpu::list_adapters();
                if json {
                    println!("{}", serde_json::to_string_pretty(&a).unwrap_or_default());
                } else if a.is_empty() {
                    println!("no GPU adapter found (on Linux without a GPU: apt-get install mesa-vulkan-drivers libvulkan1)");
                } else {
                    for d in &a {
                        println!(
                            "{} [{} {}] f64: {} | max storage binding {} MiB, max buffer {} MiB, {} workgroups/dim, {} invocations/workgroup | driver {}",
                            d.name, d.device_type, d.backend, if d.shader_f64 { "yes" } else { "no" },
                            d.max_storage_binding >> 20, d.max_buffer >> 20, d.max_workgroups_per_dim, d.max_invocations_per_workgroup, d.driver
                        );
                    }
                }
            }
            Cmd::Check { scene: Some(path) } if matches!(softsweep::scene::AnyScene::from_file(&path)?, softsweep::scene::AnyScene::Free(_)) => {
                let softsweep::scene::AnyScene::Free(s) = softsweep::scene::AnyScene::from_file(&path)? else { unreachable!() };
                println!("{}: FREE wrap-angle scene ({} fibers), {} cases", s.source, if s.spiral { 3 } else { 2 }, s.case_count());
                for a in &s.axes {
                    println!("  axis {} ({}): {} values in [{}, {}]", a.name, a.slot.unit(), a.values.len(),
                        a.values.iter().cloned().fold(f64::INFINITY, f64::min), a.values.iter().cloned().fold(f64::NEG_INFINITY, f64::max));
                }
            }
            Cmd::Check { scene } => {
                let s = app::load_scene(scene.as_deref())?;
                println!("{}: {} segments, {} cases", s.source, s.base.n(), s.case_count());
                for a in &s.axes {
                    println!("  axis {} ({}): {} values in [{}, {}]", a.name, a.key.canonical(), a.values.len(),
                        a.values.iter().cloned().fold(f64::INFINITY, f64::min), a.values.iter().cloned().fold(f64::NEG_INFINITY, f64::max));
                }
                if let Some(e) = s.base.extender() {
                    println!("  locomotion: extender {} / {} deg, length {} m (segment {})", e.alpha_deg, e.beta_deg, e.length, s.base.roles[1] + 1);
                }
            }
        }
        Ok(())
    })();
    if let Err(e) = r {
        eprintln!("softsweep: error: {e}");
        std::process::exit(2);
    }
}
