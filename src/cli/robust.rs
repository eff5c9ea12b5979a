//! `softsweep robust` (robot scenes).

use super::{model_options, EngineArgs};
use crate::backend::Backend;
use crate::error::Error;
use crate::model::Model;
use crate::models::robot::RobotModel;
use crate::studies::robust::{self, Distribution, RankOptions, RobustOptions};
use crate::sweep::Sweep;
use std::path::PathBuf;

#[derive(clap::Args, Debug, Clone)]
pub struct Args {
    /// Scene file (default: the embedded sweeps/paper-valves.toml; its base is Table IV's design).
    scene: Option<PathBuf>,
    /// Flat case of the scene's sweep (default: the scene's base values).
    #[arg(long)]
    case: Option<usize>,
    /// Override a scalar: key=value (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// Relative K error: half-width of the uniform band or the normal's standard deviation (2% or 0.02).
    #[arg(long, default_value = "2%", value_parser = robust::parse_tolerance)]
    tolerance: f64,
    /// Draws.
    #[arg(long, default_value_t = 256, value_parser = super::args::draws)]
    draws: usize,
    /// Distribution of the relative errors.
    #[arg(long, value_enum, default_value = "uniform")]
    distribution: Distribution,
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
    #[arg(long, default_value_t = 32, value_parser = super::args::count)]
    top: usize,
    /// With --rank: the robust objective is this quantile of J_vol (0.05: p5).
    #[arg(long, default_value_t = 0.05, value_parser = super::args::open_fraction)]
    quantile: f64,
    /// With --rank: at most this many designs drawn.
    #[arg(long, default_value_t = 4096, value_parser = super::args::count)]
    max_candidates: usize,
    #[command(flatten)]
    engine: EngineArgs,
    /// Output folder (default: out/<scene name>/robust/).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Run the command.
pub fn run(a: Args) -> Result<(), Error> {
    if let Some(v) = a.valves.iter().find(|v| **v == 0) {
        return Err(Error::Override { arg: format!("--valves {v}"), message: "valves are numbered from 1".into() });
    }
    let mut sw = Sweep::<RobotModel>::load(a.scene.as_deref(), "softsweep robust")?;
    let study = RobustOptions { tolerance: a.tolerance, draws: a.draws, distribution: a.distribution, seed: a.seed, valves: a.valves.iter().map(|v| v - 1).collect() };
    let opts = model_options(a.engine.accuracy, None, false);
    if a.rank {
        if a.case.is_some() {
            return Err(Error::Override { arg: "--case".into(), message: "--rank ranks the whole sweep; leave --case out".into() });
        }
        sw.prepare(&opts, &a.sets)?;
        let backend = Backend::select(a.engine.backend, a.engine.precision, sw.model.gpu_support())?;
        let rk = RankOptions { top: a.top, quantile: a.quantile, max_candidates: a.max_candidates };
        let r = robust::rank(&sw, &study, &rk, &backend)?;
        let dir = a.out.clone().unwrap_or_else(|| sw.out_dir(None).join("robust"));
        let js = robust::write_rank(&sw, &study, &rk, &r, &backend, &dir)?;
        let show = |k: &str| {
            let d = &js[k];
            format!("case {} (nominal J_vol {:.6}, rank {}; p{} {:.6})", d["case"], d["nominal_j_vol"].as_f64().unwrap_or(f64::NAN), d["nominal_rank"], 100.0 * a.quantile, d["score"].as_f64().unwrap_or(f64::NAN))
        };
        say!("softsweep robust --rank: {} designs drawn {} times each ({} evaluations) -> {}", r.designs.len(), a.draws, r.evaluations, dir.display());
        say!("robust best:  {}", show("robust_best"));
        say!("nominal best: {}", show("nominal_best"));
        if !r.complete {
            say!("note: {} designs with nominal J_vol above the best score were not drawn (--max-candidates)", r.undrawn_above_best);
        }
        return Ok(());
    }
    // The case's values (or the base), then the command line's changes on top of them.
    if let Some(c) = a.case {
        if c >= sw.count() {
            return Err(Error::Override { arg: format!("--case {c}"), message: format!("the scene has {} cases", sw.count()) });
        }
        sw.model.base = sw.model.params_at(&sw.space, c);
    }
    sw.space.axes.clear();
    sw.prepare(&opts, &a.sets)?;
    let base = sw;
    let case = robust::design(&base)?;
    let backend = Backend::select(a.engine.backend, a.engine.precision, base.model.gpu_support())?;
    let r = robust::study(&case, &study, &backend)?;
    let dir = a.out.clone().unwrap_or_else(|| base.out_dir(None).join("robust"));
    robust::write_study(&base, &case, a.case, &study, &r, &backend, &dir)?;
    let s = &r.j_vol;
    say!(
        "softsweep robust: nominal J_vol {:.6} ({}); over {} draws of {:.2} % K error: mean {:.6}, std {:.2e}, p5 {:.6}, p50 {:.6}, p95 {:.6}, range [{:.6}, {:.6}] -> {}",
        r.nominal, r.nominal_status.as_str(), s.n, 100.0 * a.tolerance, s.mean, s.std, s.p5, s.p50, s.p95, s.min, s.max, dir.display()
    );
    if let (Some(l0), Some(l)) = (r.nominal_locomotion_mm, &r.locomotion_mm) {
        say!("locomotion: nominal {l0:.2} mm per cycle; mean {:.2}, p5 {:.2}, p50 {:.2}, p95 {:.2} mm", l.mean, l.p5, l.p50, l.p95);
    }
    say!("status: {:?}", r.status_counts);
    say!("dJ/dlnK: {}", r.sensitivity.iter().enumerate().map(|(i, v)| format!("K{} {v:.4e}", i + 1)).collect::<Vec<_>>().join(", "));
    Ok(())
}
