//! `softsweep bench` (robot scenes).

use crate::backend::BackendChoice;
use crate::error::Error;
use crate::studies::bench::{self, peers::PeerOptions, BenchOptions};
use std::path::PathBuf;

#[derive(clap::Args, Debug, Clone)]
pub struct Args {
    /// Scene file (default: the embedded sweeps/paper-valves.toml).
    scene: Option<PathBuf>,
    /// Output folder (default: out/bench-<scene name>/).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Sample size (stratified by status and J_vol from a fast pre-pass).
    #[arg(long, default_value_t = 64, value_parser = super::args::bench_cases)]
    cases: usize,
    /// cpu; gpu (GPU rows only); auto (CPU rows, and GPU rows where an adapter exists).
    #[arg(long, value_enum, default_value = "auto")]
    backend: BackendChoice,
    /// Two settings per method instead of the full ladder.
    #[arg(long)]
    quick: bool,
    /// Timed repetitions per configuration (best kept).
    #[arg(long, default_value_t = 1, value_parser = super::args::repeat)]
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
}

/// Run the command.
pub fn run(a: Args) -> Result<(), Error> {
    let peers = a.peers.then(|| PeerOptions {
        dir: a.baselines.clone(),
        numba_cases: a.numba_cases,
        scipy_cases: a.scipy_cases,
        timeout_s: a.peer_timeout,
        work: a.out.clone().unwrap_or_else(|| PathBuf::from("out/bench-peers")).join("peers"),
    });
    let opt = BenchOptions { out: a.out, cases: a.cases, backend: a.backend, quick: a.quick, repeat: a.repeat, peers, sets: a.sets, quiet: a.quiet };
    let rep = bench::run(a.scene.as_deref(), &opt)?;
    say!("softsweep bench: {} configurations on {} cases -> {}", rep.rows.len(), rep.sample.len(), rep.dir.display());
    for n in &rep.notes {
        say!("note: {n}");
    }
    Ok(())
}
