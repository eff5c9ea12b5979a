//! Fits from bench data (seed 000 Sec. II-B and III-B): an actuator's
//! pressure-volume curve to eq. 3 with the order chosen by eq. 5-6 ([`accumulator`]), and a
//! valve's flow against its pressure drop to the orifice law, eq. 7-8 ([`valve`]).

pub mod accumulator;
pub mod valve;

use crate::error::Error;
use std::path::Path;

/// A numeric table read from a CSV file: header names and columns, with the file line of
/// every row (for error messages).
#[derive(Debug, Clone)]
pub struct Table {
    /// File name (for messages).
    pub file: String,
    /// Column names as written.
    pub names: Vec<String>,
    /// Columns.
    pub cols: Vec<Vec<f64>>,
    /// 1-based file line of each row.
    pub lines: Vec<usize>,
}

/// A number as people read it: plain in [1e-4, 1e15), else in scientific notation.
pub fn num(v: f64) -> String {
    if v == 0.0 || (1e-4..1e15).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

fn err(file: &str, line: Option<usize>, msg: String) -> Error {
    Error::Data { file: file.into(), line, message: msg }
}

impl Table {
    /// Read a CSV file with a header row; every cell must be a finite number. Lines starting
    /// with `#` and blank lines are skipped; a UTF-8 byte-order mark (Excel's "CSV UTF-8")
    /// and quoted cells (`"1.0"`) are read as spreadsheets write them.
    pub fn read(path: &Path) -> Result<Table, Error> {
        let file = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|e| err(&file, None, format!("cannot read: {e}")))?;
        let text = String::from_utf8(bytes).map_err(|e| err(&file, None, format!("not UTF-8 text (byte {}): save it as CSV UTF-8", e.utf8_error().valid_up_to())))?;
        Table::parse(&text, &file)
    }

    /// Parse CSV text (see [`Table::read`]).
    pub fn parse(text: &str, file: &str) -> Result<Table, Error> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let mut rd = csv::ReaderBuilder::new().has_headers(false).flexible(true).comment(Some(b'#')).trim(csv::Trim::All).from_reader(text.as_bytes());
        let mut names: Option<Vec<String>> = None;
        let (mut cols, mut lines): (Vec<Vec<f64>>, Vec<usize>) = (vec![], vec![]);
        for rec in rd.records() {
            let rec = rec.map_err(|e| err(file, e.position().map(|p| p.line() as usize), format!("unreadable CSV: {e}")))?;
            let line = rec.position().map(|p| p.line() as usize).unwrap_or(0);
            if rec.iter().all(|c| c.is_empty()) {
                continue;
            }
            match &names {
                None => {
                    if rec.iter().all(|c| c.parse::<f64>().is_ok()) {
                        return Err(err(file, Some(line), "expected a header row naming the columns first".into()));
                    }
                    cols = vec![vec![]; rec.len()];
                    names = Some(rec.iter().map(String::from).collect());
                }
                Some(n) => {
                    if rec.len() != n.len() {
                        return Err(err(file, Some(line), format!("{} cells, the header has {} columns", rec.len(), n.len())));
                    }
                    for (k, c) in rec.iter().enumerate() {
                        let v: f64 = c.parse().map_err(|_| err(file, Some(line), format!("column `{}`: `{c}` is not a number", n[k])))?;
                        if !v.is_finite() {
                            return Err(err(file, Some(line), format!("column `{}`: {v} is not finite", n[k])));
                        }
                        cols[k].push(v);
                    }
                    lines.push(line);
                }
            }
        }
        let names = names.ok_or_else(|| err(file, None, "no header row and no data".into()))?;
        Ok(Table { file: file.into(), names, cols, lines })
    }

    /// The column whose name (before any `[unit]` or `(unit)` suffix, case-insensitive) is
    /// `want` or, when `want` is None, the first that starts with one of `prefixes`.
    pub fn column(&self, want: Option<&str>, prefixes: &[&str], what: &str) -> Result<(usize, Option<String>), Error> {
        let base = |n: &str| n.split(['[', '(']).next().unwrap_or(n).trim().to_ascii_lowercase();
        let found = match want {
            Some(w) => self.names.iter().position(|n| base(n) == w.to_ascii_lowercase() || n == w),
            None => self.names.iter().position(|n| prefixes.iter().any(|p| base(n).starts_with(p))),
        };
        let k = found.ok_or_else(|| {
            err(
                &self.file,
                None,
                format!(
                    "no {what} column{}: the header has {}",
                    want.map(|w| format!(" named `{w}`")).unwrap_or_else(|| format!(" (a name starting with {})", prefixes.join(" or "))),
                    self.names.iter().map(|n| format!("`{n}`")).collect::<Vec<_>>().join(", ")
                ),
            )
        })?;
        // A unit in brackets: `pressure [kPa]` or `dp (kPa)`.
        let n = &self.names[k];
        let unit = n.find(['[', '(']).map(|i| n[i + 1..].trim_end_matches([']', ')']).trim().to_string());
        Ok((k, unit))
    }
}

/// A pressure unit from a flag or a header suffix (the flag wins; both must agree).
pub fn pressure_scale(file: &str, flag: Option<&str>, header: Option<&str>) -> Result<(String, f64), Error> {
    let name = match (flag, header) {
        (Some(f), Some(h)) if f != h => return Err(err(file, None, format!("--unit {f} but the header says [{h}]"))),
        (Some(f), _) => f.to_string(),
        (None, Some(h)) => h.to_string(),
        (None, None) => return Err(err(file, None, "no pressure unit: give --unit (Pa, kPa, 100kPa, bar, MPa, psi) or name it in the header, e.g. `pressure [kPa]`".into())),
    };
    let v = crate::scene::units::lookup(crate::scene::units::PRESSURE_UNITS, &name, "pressure").map_err(|m| err(file, None, m))?;
    Ok((name, v))
}
