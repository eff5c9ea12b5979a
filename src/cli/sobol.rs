//! `softsweep sobol`.

use crate::error::Error;
use crate::studies::sobol::{from_run, write, SobolOptions};
use std::path::PathBuf;

#[derive(clap::Args, Debug, Clone)]
pub struct Args {
    /// A run folder of a scene with `[sweep] design = "sobol"`.
    run: PathBuf,
    /// Response column (repeatable).
    #[arg(long = "response", value_name = "COLUMN", required = true)]
    responses: Vec<String>,
    /// Use rows of this status too (repeatable; by default a base point with a row whose status
    /// is not `ok` is dropped and counted).
    #[arg(long = "keep-status", value_name = "STATUS")]
    keep_status: Vec<String>,
    /// Bootstrap resamples (SALib's default), 2 to 100000.
    #[arg(long, default_value_t = 100, value_parser = resamples)]
    resamples: usize,
    /// Confidence level of the intervals.
    #[arg(long, default_value_t = 0.95, value_parser = super::args::open_fraction)]
    conf_level: f64,
    /// Seed of the resampling.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Output folder (default: <run folder>/sobol).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Most bootstrap resamples (each is a pass over the base points).
pub const MAX_RESAMPLES: usize = 100_000;

fn resamples(s: &str) -> Result<usize, String> {
    match s.trim().parse::<u128>() {
        Ok(r) if (2..=MAX_RESAMPLES as u128).contains(&r) => Ok(r as usize),
        _ => Err(format!("expected a whole number in 2..={MAX_RESAMPLES}, got `{s}`")),
    }
}

/// Run the command.
pub fn run(a: Args) -> Result<(), Error> {
    if !(a.conf_level > 0.0 && a.conf_level < 1.0) {
        return Err(Error::Override { arg: format!("--conf-level {}", a.conf_level), message: "expected a level between 0 and 1".into() });
    }
    if a.resamples < 2 {
        return Err(Error::Override { arg: format!("--resamples {}", a.resamples), message: "expected at least 2 resamples".into() });
    }
    let all = from_run(&a.run, &a.responses, &a.keep_status, SobolOptions { resamples: a.resamples, conf_level: a.conf_level, seed: a.seed })?;
    let out = a.out.clone().unwrap_or_else(|| a.run.join("sobol"));
    let files = write(&out, &all)?;
    for s in &all {
        say!("{} (N = {}{}):", s.response, s.n, if s.dropped.is_empty() { String::new() } else { format!(", dropped base points {:?}", s.dropped) });
        let w = s.second.iter().map(|p| p.a.len() + p.b.len() + 3).chain(s.first_and_total.iter().map(|f| f.factor.len())).max().unwrap_or(8);
        for f in &s.first_and_total {
            say!("  {:<w$}  S1 {:>8.4} ± {:.4}   ST {:>8.4} ± {:.4}", f.factor, f.s1, f.s1_conf, f.st, f.st_conf);
        }
        for p in &s.second {
            say!("  {:<w$}  S2 {:>8.4} ± {:.4}", format!("{} x {}", p.a, p.b), p.s2, p.s2_conf);
        }
        if let Some(n) = &s.note {
            say!("  note: {n}");
        }
    }
    say!("wrote {} files to {}", files.len(), out.display());
    Ok(())
}
