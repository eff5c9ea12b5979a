//! `softsweep design`.

use crate::error::Error;
use crate::studies::plan;
use std::path::PathBuf;

#[derive(clap::Args, Debug, Clone)]
pub struct Args {
    /// A TOML file with a `[sweep]` design section and `[[sweep.factors]]` of any names.
    file: PathBuf,
    /// Output CSV (default: design.csv beside the file).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Run the command.
pub fn run(a: Args) -> Result<(), Error> {
    let d = plan::load(&a.file)?;
    let out = a.out.clone().unwrap_or_else(|| a.file.with_file_name("design.csv"));
    let side = plan::write(&out, &d)?;
    let reps: u32 = d.replicates.iter().map(|r| r - 1).sum();
    say!(
        "softsweep design: {} ({} factors): {} runs, {} distinct points{} -> {}",
        d.kind.as_str(),
        d.factors.len(),
        d.rows,
        d.points.len(),
        if reps > 0 { format!(" ({reps} replicate rows, counted in `replicates`)") } else { String::new() },
        out.display()
    );
    say!("  factor coding (read by `softsweep rsm` for a CSV in this folder) -> {}", side.display());
    if let Some(n) = d.info["note"].as_str() {
        say!("  note: {n}");
    }
    Ok(())
}
