//! Shards and the chunk plan. `--shard K/N` counts from 1, as cargo-nextest's
//! `--partition count:K/N`, jest and playwright do: shard K of N holds the cases
//! [floor((K - 1) n / N), floor(K n / N)), so the cases are split evenly and every shard of a
//! sweep with at least N cases gets work. A shard's (or a whole run's) range is cut into
//! chunks of at most `chunk` cases; each chunk is one published file. A part's manifest
//! (`part.json`) says what `softsweep merge` needs to rebuild the run.

use crate::error::Error;
use crate::model::{ModelOptions, Precision};
use crate::scene::FailurePolicy;
use serde::{Deserialize, Serialize};
use std::ops::Range;
use std::path::Path;

/// Parse `K/N` with 1 <= K <= N.
pub fn parse_shard(s: &str) -> Result<(usize, usize), Error> {
    let e = |m: &str| Error::Override { arg: format!("--shard {s}"), message: m.into() };
    let (k, n) = s.split_once('/').ok_or_else(|| e("expected K/N, e.g. 1/3 for the first of three shards"))?;
    let (k, n): (usize, usize) = (
        k.trim().parse().map_err(|_| e("expected K/N with whole numbers, e.g. 1/3"))?,
        n.trim().parse().map_err(|_| e("expected K/N with whole numbers, e.g. 1/3"))?,
    );
    if n == 0 {
        return Err(e("expected at least one shard (N >= 1)"));
    }
    if k == 0 {
        return Err(e("shards count from 1 (as cargo-nextest, jest and playwright count them): the first of N is 1/N"));
    }
    if k > n {
        return Err(e(&format!("expected K <= N; the last of {n} shards is {n}/{n}")));
    }
    Ok((k, n))
}

/// The cases of shard `k` of `m` (1-based) of a sweep of `n` cases.
pub fn shard_range(n: usize, k: usize, m: usize) -> Range<usize> {
    let at = |j: usize| ((j as u128 * n as u128) / m as u128) as usize;
    at(k - 1)..at(k)
}

/// The chunks of a run: its cases (a shard's or all) cut into pieces of at most `chunk`.
pub fn chunks(n: usize, chunk: usize, shard: Option<(usize, usize)>) -> Vec<Range<usize>> {
    let r = match shard {
        Some((k, m)) => shard_range(n, k, m),
        None => 0..n,
    };
    let c = chunk.max(1);
    let mut out = vec![];
    let mut s = r.start;
    while s < r.end {
        let e = s.saturating_add(c).min(r.end);
        out.push(s..e);
        s = e;
    }
    out
}

/// A shard's manifest: what `softsweep merge` needs to rebuild and check the run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Part {
    /// Manifest format.
    pub format: String,
    /// Run identity.
    pub identity: String,
    /// Shard K of N (K from 1).
    pub shard: (usize, usize),
    /// Case ranges of this part's chunks (first, count).
    pub chunks: Vec<(usize, usize)>,
    /// Cases in the sweep.
    pub total: usize,
    /// Cases per chunk.
    pub chunk: usize,
    /// Scene source (file path or the embedded default's name).
    pub scene: String,
    /// Scene stem (its default name).
    pub stem: String,
    /// Scene text.
    pub scene_text: String,
    /// `--set` overrides.
    pub sets: Vec<String>,
    /// Model options (`--accuracy`, `--method`, `--error-estimate`).
    pub options: ModelOptions,
    /// Precision.
    pub precision: Precision,
    /// cpu / gpu.
    pub backend: String,
    /// Backend as in the identity (`cpu` or `gpu:<adapter>`).
    pub backend_id: String,
    /// Device description.
    pub device: String,
    /// Worker threads.
    pub threads: usize,
    /// Failure policy.
    pub on_failure: FailurePolicy,
}

/// Format of part.json.
pub const PART_FORMAT: &str = "softsweep-part-2";

/// Write `dir/part.json`.
pub fn write_part(dir: &Path, part: &Part) -> Result<(), Error> {
    crate::output::atomic::write_json_atomic(&dir.join("part.json"), part)
}

/// Remove the part.json of an earlier shard run in `dir` (one this tool wrote: its format is
/// [`PART_FORMAT`] or an older softsweep part's), so that a run of the whole sweep into that
/// folder does not leave a part manifest beside its outputs for `merge` to read.
pub fn retire_part(dir: &Path) -> Result<(), Error> {
    let p = dir.join("part.json");
    let Ok(text) = std::fs::read_to_string(&p) else { return Ok(()) };
    let ours = serde_json::from_str::<serde_json::Value>(&text).ok().and_then(|v| v["format"].as_str().map(|f| f.starts_with("softsweep-part"))).unwrap_or(false);
    if ours {
        std::fs::remove_file(&p).map_err(|source| Error::Output { path: p.clone(), source })?;
    }
    Ok(())
}

/// Read `dir/part.json`.
pub fn read_part(dir: &Path) -> Result<Part, Error> {
    let p = dir.join("part.json");
    let text = std::fs::read_to_string(&p).map_err(|e| {
        let chunks = super::chunk::list(dir).map(|v| v.len()).unwrap_or(0);
        if chunks > 0 && !dir.join("summary.json").exists() {
            return Error::Merge(format!(
                "{}: the shard in {} did not finish (no part.json; {chunks} chunk files are there): run the same `softsweep run --shard K/N --out {}` again with --resume, then merge",
                p.display(),
                dir.display(),
                dir.display()
            ));
        }
        let why = if dir.join("summary.json").exists() { "it holds a finished run, not a shard's part" } else { "write parts with `softsweep run --shard K/N`" };
        Error::Merge(format!("{}: not a part of a sharded run ({e}); {why}", p.display()))
    })?;
    let part: Part = serde_json::from_str(&text).map_err(|e| Error::Merge(format!("{}: unreadable part manifest: {e}", p.display())))?;
    if part.format != PART_FORMAT {
        return Err(Error::Merge(format!("{}: part format `{}`, expected `{PART_FORMAT}` (written by another softsweep version)", p.display(), part.format)));
    }
    Ok(part)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_count_from_one_and_split_evenly() {
        assert_eq!(parse_shard("1/3").unwrap(), (1, 3));
        assert!(parse_shard("0/3").unwrap_err().to_string().contains("count from 1"));
        assert!(parse_shard("4/3").is_err() && parse_shard("x/3").is_err() && parse_shard("1/0").is_err());
        // The default sweep in three shards: every shard gets about a third.
        let r: Vec<_> = (1..=3).map(|k| shard_range(13_924, k, 3)).collect();
        assert_eq!(r, vec![0..4641, 4641..9282, 9282..13_924]);
        for n in 0..50 {
            for m in 1..8 {
                let all: Vec<usize> = (1..=m).flat_map(|k| shard_range(n, k, m)).collect();
                assert_eq!(all, (0..n).collect::<Vec<_>>());
                if n >= m {
                    assert!((1..=m).all(|k| !shard_range(n, k, m).is_empty()));
                }
            }
        }
        assert_eq!(chunks(10, 4, None), vec![0..4, 4..8, 8..10]);
        assert_eq!(chunks(10, 4, Some((2, 2))), vec![5..9, 9..10]);
    }
}
