//! Chunk files: `chunks/c-<first case, 13 digits>.csv`, published atomically (temporary name,
//! fsync, rename). A first line `# {header JSON}` (format, run identity, case range), the
//! results rows of its cases (when the scene writes results), and a last line
//! `# {footer JSON}` (the chunk's [`Partial`]: status counts, the model's totals, its best
//! cases, evaluation time). The header carries the SHA-256 of every byte after it (rows and
//! footer), so a chunk whose rows were edited, replaced or cut is refused, not merged. Only files with this name pattern and a softsweep header are
//! ever read or removed as chunks; anything else in the folder is left alone.

use super::sink::Partial;
use crate::error::Error;
use crate::output::atomic::write_atomic;
use crate::output::table::Cell;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::io::BufRead;
use std::path::{Path, PathBuf};

/// File format of a chunk.
pub const FORMAT: &str = "softsweep-chunk-3";

/// First line of a chunk file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChunkHeader {
    /// File format.
    pub format: String,
    /// Run identity.
    pub identity: String,
    /// softsweep version that wrote it.
    pub version: String,
    /// Model.
    pub model: String,
    /// Scene source.
    pub scene: String,
    /// First case.
    pub first: usize,
    /// Cases in this chunk.
    pub count: usize,
    /// Cases in the whole sweep.
    pub total: usize,
    /// Whether the file holds the cases' rows.
    pub rows: bool,
    /// SHA-256 (hex) of the bytes after the header line: the rows and the footer line.
    /// Filled in by [`write`].
    #[serde(default)]
    pub sha256: String,
}

/// The folder of a run's chunk files.
pub fn dir_of(run: &Path) -> PathBuf {
    run.join("chunks")
}

/// The path of the chunk starting at case `first`.
pub fn path(run: &Path, first: usize) -> PathBuf {
    dir_of(run).join(format!("c-{first:013}.csv"))
}

/// Whether a file name is a chunk's.
pub fn is_chunk_name(name: &str) -> bool {
    name.len() == 19 && name.starts_with("c-") && name.ends_with(".csv") && name[2..15].bytes().all(|b| b.is_ascii_digit())
}

fn io_err(path: &Path, source: std::io::Error) -> Error {
    Error::Output { path: path.to_path_buf(), source }
}

fn bad(path: &Path, what: String) -> Error {
    Error::Chunk { path: path.to_path_buf(), message: what }
}

/// The chunk files in a run folder, sorted (none when it has no chunks folder).
pub fn list(run: &Path) -> Result<Vec<PathBuf>, Error> {
    let cdir = dir_of(run);
    if !cdir.is_dir() {
        return Ok(vec![]);
    }
    let rd = std::fs::read_dir(&cdir).map_err(|e| io_err(&cdir, e))?;
    let mut v: Vec<PathBuf> = rd.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| p.file_name().is_some_and(|n| is_chunk_name(&n.to_string_lossy()))).collect();
    v.sort();
    Ok(v)
}

/// Read a chunk's header (first line).
pub fn read_header(path: &Path) -> Result<ChunkHeader, Error> {
    let f = std::fs::File::open(path).map_err(|e| io_err(path, e))?;
    let mut line = String::new();
    std::io::BufReader::new(f).read_line(&mut line).map_err(|e| io_err(path, e))?;
    parse_header(path, &line)
}

/// A chunk's first line as its header.
fn parse_header(path: &Path, line: &str) -> Result<ChunkHeader, Error> {
    let json = line.strip_prefix("# ").ok_or_else(|| bad(path, "not a softsweep chunk (no `# {header}` first line)".into()))?;
    let h: ChunkHeader = serde_json::from_str(json.trim()).map_err(|e| bad(path, format!("unreadable chunk header: {e}")))?;
    if h.format != FORMAT {
        return Err(bad(path, format!("chunk format `{}`, expected `{FORMAT}`", h.format)));
    }
    Ok(h)
}

/// Read a whole chunk: header, rows (raw CSV lines, newline included, to `rows`) and footer;
/// an incomplete or inconsistent file is an error.
pub fn read<T: serde::de::DeserializeOwned>(path: &Path, rows: &mut dyn FnMut(&str) -> Result<(), Error>) -> Result<(ChunkHeader, Partial<T>), Error> {
    let f = std::fs::File::open(path).map_err(|e| io_err(path, e))?;
    let mut r = std::io::BufReader::new(f);
    let mut line = String::new();
    r.read_line(&mut line).map_err(|e| io_err(path, e))?;
    let h = parse_header(path, &line)?;
    let mut n = 0usize;
    let mut digest = Sha256::new();
    loop {
        line.clear();
        if r.read_line(&mut line).map_err(|e| io_err(path, e))? == 0 {
            return Err(bad(path, format!("incomplete chunk: {n} of {} rows and no footer", if h.rows { h.count } else { 0 })));
        }
        digest.update(line.as_bytes());
        if let Some(json) = line.strip_prefix("# ") {
            let mut rest = String::new();
            r.read_line(&mut rest).map_err(|e| io_err(path, e))?;
            if !rest.is_empty() {
                return Err(bad(path, "lines after the chunk's footer".into()));
            }
            let got = hex(&digest.finalize());
            if got != h.sha256 {
                return Err(bad(path, format!("checksum mismatch: the rows and footer hash to {}, the header says {}; the file was changed after softsweep wrote it (run its cases again: --resume re-evaluates it)", &got[..12], &h.sha256[..12.min(h.sha256.len())])));
            }
            let p: Partial<T> = serde_json::from_str(json.trim()).map_err(|e| bad(path, format!("unreadable chunk footer: {e}")))?;
            let want = if h.rows { h.count } else { 0 };
            if n != want || p.cases as usize != h.count {
                return Err(bad(path, format!("chunk holds {n} rows, its header says {want}")));
            }
            return Ok((h, p));
        }
        rows(&line)?;
        n += 1;
    }
}

/// Write a chunk file atomically from its rows' CSV text ([`encode_rows`]); the header's
/// checksum is computed here.
pub fn write<T: Serialize>(path: &Path, header: &ChunkHeader, rows: Vec<u8>, footer: &Partial<T>) -> Result<(), Error> {
    let mut body = rows;
    let foot = serde_json::to_string(footer).map_err(|e| bad(path, e.to_string()))?;
    body.extend_from_slice(format!("# {foot}\n").as_bytes());
    let mut h = header.clone();
    h.sha256 = hex(&Sha256::digest(&body));
    write_atomic(path, |w| {
        writeln!(w, "# {}", serde_json::to_string(&h).map_err(std::io::Error::other)?)?;
        w.write_all(&body)
    })
}

/// The CSV text of a chunk's rows (no header line), as [`write`] takes it: encoded in
/// parallel, a block of rows per task, each field straight from its cell (on the default sweep
/// 460,000 fields: one `String` each and one writer took 50 ms on one thread after the cases).
/// The bytes are those of one writer over all rows: a CSV writer's quoting is per field.
pub fn encode_rows(rows: &[Vec<Cell>]) -> Result<Vec<u8>, String> {
    struct Field<'a>(std::borrow::Cow<'a, str>);
    impl AsRef<[u8]> for Field<'_> {
        fn as_ref(&self) -> &[u8] {
            self.0.as_bytes()
        }
    }
    let blocks: Vec<Result<Vec<u8>, String>> = rows
        .par_chunks(256)
        .map(|block| {
            let mut buf = Vec::with_capacity(block.len() * 256);
            {
                let mut cw = csv::WriterBuilder::new().has_headers(false).from_writer(&mut buf);
                for r in block {
                    cw.write_record(r.iter().map(|c| Field(c.text()))).map_err(|e| e.to_string())?;
                }
                cw.flush().map_err(|e| e.to_string())?;
            }
            Ok(buf)
        })
        .collect();
    let mut out = Vec::with_capacity(blocks.iter().map(|b| b.as_ref().map_or(0, |b| b.len())).sum());
    for b in blocks {
        out.extend_from_slice(&b?);
    }
    Ok(out)
}

fn hex(b: &[u8]) -> String {
    b.iter().map(|b| format!("{b:02x}")).collect()
}

/// Remove a run folder's chunk files (those with a softsweep header), then the folder if
/// nothing else is in it.
pub fn remove_all(run: &Path) {
    if let Ok(v) = list(run) {
        for p in v {
            if read_header(&p).is_ok() {
                let _ = std::fs::remove_file(&p);
            }
        }
    }
    let _ = std::fs::remove_dir(dir_of(run));
}

/// Remove the temporary files that a killed writer of softsweep left in `dir`.
pub fn remove_temporaries(dir: &Path) -> Result<(), Error> {
    if !dir.is_dir() {
        return Ok(());
    }
    for e in std::fs::read_dir(dir).map_err(|e| io_err(dir, e))? {
        let p = e.map_err(|e| io_err(dir, e))?.path();
        let name = p.file_name().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        if crate::output::atomic::is_temporary(&name) && p.is_file() {
            std::fs::remove_file(&p).map_err(|e| io_err(&p, e))?;
        }
    }
    Ok(())
}


#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_encoded_in_blocks_equal_one_writer_over_all_rows() {
        // More rows than one block, and fields that need quoting, on both sides of a boundary.
        let rows: Vec<Vec<Cell>> = (0..700)
            .map(|i| {
                vec![
                    Cell::Int(i),
                    Cell::Float(i as f64 * 1.5e-4),
                    Cell::Text(format!("a,b \"{i}\"\nline")),
                    Cell::Str("ok"),
                    Cell::Empty,
                    Cell::Float(f64::NAN),
                ]
            })
            .collect();
        let mut one = vec![];
        {
            let mut cw = csv::WriterBuilder::new().has_headers(false).from_writer(&mut one);
            for r in &rows {
                cw.write_record(r.iter().map(|c| c.text().into_owned())).unwrap();
            }
            cw.flush().unwrap();
        }
        assert_eq!(encode_rows(&rows).unwrap(), one);
        assert!(encode_rows(&[]).unwrap().is_empty());
    }
}
