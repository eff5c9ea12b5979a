//! `softsweep merge`.

use crate::error::Error;
use std::path::PathBuf;

#[derive(clap::Args, Debug, Clone)]
pub struct Args {
    /// Part folders.
    #[arg(required = true)]
    parts: Vec<PathBuf>,
    /// Output folder (default: out/<scene name>/).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Results table: csv, parquet or both (default: the scene's output.format).
    #[arg(long, value_enum)]
    format: Option<crate::scene::TableFormat>,
}

/// Run the command.
pub fn run(a: Args) -> Result<(), Error> {
    let rep = crate::sweep::merge(&a.parts, a.out.as_deref(), a.format)?;
    let s = &rep.summary;
    say!("softsweep merge: {} parts, {} cases -> {}", a.parts.len(), s["cases"], rep.dir.display());
    say!("status: {}", s["status_counts"]);
    say!("best: {}", s["best"]);
    Ok(())
}
