//! `softsweep run`.

use super::{model_options, EngineArgs};
use crate::error::Error;
use crate::scene::FailurePolicy;
use crate::sweep::{run_path, Job, RunOptions};
use std::path::PathBuf;

#[derive(clap::Args, Debug, Clone)]
pub struct Args {
    /// Scene file (default: the embedded sweeps/paper-valves.toml).
    scene: Option<PathBuf>,
    #[command(flatten)]
    engine: EngineArgs,
    /// Output folder (default: out/<scene name>/).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Override a scalar of the scene: key=value (repeatable; pins a swept key).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// Integration method (robot; overrides the scene's solver.method): rk4, dopri5, rodas3, rodas4.
    #[arg(long)]
    method: Option<String>,
    /// Add j_vol_err and t_err to results.csv from a second evaluation of every case at a
    /// tighter setting (robot; rtol/100 in f64; costs about 2.5-3.5x the run).
    #[arg(long)]
    error_estimate: bool,
    /// Cases per chunk (results are published chunk by chunk; default run.chunk, else 65536).
    #[arg(long, value_parser = super::args::count)]
    chunk: Option<usize>,
    /// Skip the chunks that an interrupted run of the same scene and settings finished.
    #[arg(long)]
    resume: bool,
    /// Evaluate shard K of N (K from 1; the cases are split evenly) into --out; combine the
    /// parts with `softsweep merge`.
    #[arg(long, value_name = "K/N")]
    shard: Option<String>,
    /// Failed evaluations: abort, record (status + NaN, the default) or retry (again on the
    /// CPU in f64). Overrides the scene's run.on_failure.
    #[arg(long, value_enum)]
    on_failure: Option<FailurePolicy>,
    /// Keep the chunk files after the outputs are written.
    #[arg(long)]
    keep_chunks: bool,
    /// Results table: csv, parquet (typed columns, a row group per chunk) or both (default:
    /// the scene's output.format, else csv).
    #[arg(long, value_enum)]
    format: Option<crate::scene::TableFormat>,
    /// Start a run that is estimated (from a timed sample of its cases) to take more than an
    /// hour; without it such a run is refused with the estimate.
    #[arg(long)]
    yes: bool,
    /// No progress output.
    #[arg(long, short)]
    quiet: bool,
}

/// Run the command.
pub fn run(a: Args) -> Result<(), Error> {
    let job = Job {
        options: model_options(a.engine.accuracy, a.method, a.error_estimate),
        sets: a.sets,
        backend: a.engine.backend,
        precision: a.engine.precision,
        run: RunOptions { out: a.out, chunk: a.chunk, resume: a.resume, shard: a.shard, on_failure: a.on_failure, keep_chunks: a.keep_chunks, format: a.format, quiet: a.quiet, yes: a.yes },
    };
    let rep = run_path(a.scene.as_deref(), &job)?;
    if let (Some(n), false) = (&rep.note, a.quiet) {
        eprintln!("softsweep: {n}");
    }
    let s = &rep.summary;
    if let Some((k, n)) = rep.shard {
        say!("softsweep: shard {k}/{n}: {} chunks, {} cases -> {} (combine the parts with `softsweep merge`)", s["chunks"], s["cases"], rep.dir.display());
        return Ok(());
    }
    let cases = s["cases"].as_u64().unwrap_or(0);
    say!(
        "softsweep: {cases} cases in {:.3} s ({:.0} cases/s, {} {}) -> {}",
        rep.elapsed_s,
        cases as f64 / rep.elapsed_s.max(1e-9),
        s["backend"].as_str().unwrap_or(""),
        s["precision"].as_str().unwrap_or(""),
        rep.dir.display()
    );
    say!("status: {}", s["status_counts"]);
    say!("best: {}", s["best"]);
    Ok(())
}
