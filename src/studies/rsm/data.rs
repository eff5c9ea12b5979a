//! The data a response surface is fitted to: a run folder (results.csv and summary.json, whose
//! `design.factors` give each factor's range and coding) or a CSV file with `--factors`.
//!
//! The values fitted are always the named factor columns (the as-built values a user may
//! have typed over a design's nominal ones). A factor's coding (low, high, X or ln X) comes
//! from, in this order: its `--factors` spec (`NAME=LOW..HIGH:log`), the design that made the
//! data (a run folder's summary.json, or the sidecar `softsweep design` writes beside its CSV:
//! `<stem>.json` or `design.json` in the CSV's folder), or else the column's smallest and
//! largest values, coded in X. A run folder's coded `x_<factor>` column is exact where the
//! actual column is rounded for display, so it is used where it agrees with the actual value
//! to the actual value's displayed digits; where it does not (the actual value was edited),
//! the actual value is coded. A CSV's `x_` columns are never used.

use crate::error::Error;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The `format` of the sidecar `softsweep design` writes beside its CSV.
pub const SIDECAR_FORMAT: &str = "softsweep-design";

/// A factor as `--factors` names it: `NAME`, `NAME:log`, `NAME=LOW..HIGH` or
/// `NAME=LOW..HIGH:log` (`:linear` states linear coding).
#[derive(Debug, Clone, PartialEq)]
pub struct FactorSpec {
    /// Column.
    pub name: String,
    /// Values at coded -1 and +1, when given.
    pub range: Option<(f64, f64)>,
    /// Coded in ln X (Some(true)), in X (Some(false)), or as the design says (None).
    pub log: Option<bool>,
}

impl FactorSpec {
    /// Parse a spec; a string that is a column's whole name is that column.
    pub fn parse(s: &str, columns: &[String]) -> Result<FactorSpec, String> {
        if columns.iter().any(|c| c == s) {
            return Ok(FactorSpec { name: s.to_string(), range: None, log: None });
        }
        let (rest, log) = match s.rsplit_once(':') {
            Some((r, "log")) => (r, Some(true)),
            Some((r, "linear" | "lin")) => (r, Some(false)),
            Some((_, c)) => return Err(format!("expected NAME, NAME:log or NAME=LOW..HIGH[:log], got the coding `{c}` (`log` or `linear`)")),
            None => (s, None),
        };
        let (name, range) = match rest.split_once('=') {
            None => (rest, None),
            Some((n, r)) => {
                let (lo, hi) = r.split_once("..").ok_or_else(|| format!("expected NAME=LOW..HIGH, got `{r}` after `=`"))?;
                let num = |t: &str| -> Result<f64, String> {
                    let v: f64 = t.trim().parse().map_err(|_| format!("expected a number, got `{t}`"))?;
                    if v.is_finite() {
                        Ok(v)
                    } else {
                        Err(format!("expected a finite number, got `{t}`"))
                    }
                };
                let (l, h) = (num(lo)?, num(hi)?);
                if !(l < h) {
                    return Err(format!("expected LOW < HIGH, got {lo}..{hi}"));
                }
                if log == Some(true) && l <= 0.0 {
                    return Err(format!("a log-coded factor needs LOW > 0, got {lo}"));
                }
                (n, Some((l, h)))
            }
        };
        let name = name.trim();
        if name.is_empty() {
            return Err("expected a column name before `=` or `:`".into());
        }
        Ok(FactorSpec { name: name.to_string(), range, log })
    }
}

/// Where lines end: each `\r\n`, lone `\n` and lone `\r` (CRLF, LF and old Mac files alike).
fn line_breaks(bytes: &[u8]) -> Vec<usize> {
    (0..bytes.len()).filter(|&i| bytes[i] == b'\r' || (bytes[i] == b'\n' && (i == 0 || bytes[i - 1] != b'\r'))).collect()
}

/// The 1-based line of the record the CSV reader places at byte `at`: the reader's position
/// is where it stopped after the previous record, before the rest of its line end and any
/// blank lines, so those are skipped; then the line breaks before it are counted. (The
/// reader's own line count counts only `\n` and so is off for CRLF and CR-only files.)
fn line_at(bytes: &[u8], breaks: &[usize], mut at: usize) -> usize {
    while at < bytes.len() && (bytes[at] == b'\r' || bytes[at] == b'\n') {
        at += 1;
    }
    1 + breaks.partition_point(|&b| b < at)
}

/// Half a unit in the last digit of a number as written (`2.25` -> 0.005, `1.5e-4` ->
/// 0.5e-5, `250` -> 0.5): how far the value it stands for may be from it.
pub fn display_half_unit(text: &str) -> f64 {
    let t = text.trim();
    let (mant, exp) = match t.find(['e', 'E']) {
        Some(i) => (&t[..i], t[i + 1..].parse::<i32>().unwrap_or(0)),
        None => (t, 0),
    };
    let decimals = mant.split_once('.').map(|(_, d)| d.len() as i32).unwrap_or(0);
    0.5 * 10f64.powi(exp - decimals)
}

/// A factor of the data.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FactorInfo {
    /// Column of its actual values.
    pub name: String,
    /// Design-Expert letter (A, B, ...).
    pub label: String,
    /// Value at coded -1.
    pub low: f64,
    /// Value at coded +1.
    pub high: f64,
    /// Coded in log(X).
    pub log: bool,
    /// Unit, where known.
    pub unit: String,
    /// Where the coding comes from: `--factors`, the design's file, or `data` (the column's
    /// smallest and largest values).
    pub coding_from: String,
}

impl FactorInfo {
    /// Coded value of an actual value.
    pub fn encode(&self, v: f64) -> f64 {
        crate::scene::encode_coded(self.low, self.high, self.log, v)
    }
    /// Actual value of a coded value.
    pub fn decode(&self, x: f64) -> f64 {
        crate::scene::decode_coded(self.low, self.high, self.log, x)
    }
    /// (mid, half range) of the coding, in X or in ln X.
    pub fn coding(&self) -> (f64, f64) {
        let (a, b) = if self.log { (self.low.ln(), self.high.ln()) } else { (self.low, self.high) };
        (a / 2.0 + b / 2.0, b / 2.0 - a / 2.0)
    }
}

/// A response's rows: (row indices kept, their values, rows left out by reason).
pub type ResponseValues = (Vec<usize>, Vec<f64>, BTreeMap<String, usize>);

/// A table of runs: factor values (coded) and response columns.
#[derive(Debug, Clone)]
pub struct Data {
    /// Where it came from.
    pub source: String,
    /// The CSV file read.
    pub file: String,
    /// Factors.
    pub factors: Vec<FactorInfo>,
    /// Coded factor values, per row.
    pub x: Vec<Vec<f64>>,
    /// Every column's text, per row (responses are parsed on demand).
    pub columns: Vec<String>,
    /// Rows of text.
    pub rows: Vec<Vec<String>>,
    /// The file line where each row starts (1-based; the header is line 1).
    pub lines: Vec<usize>,
    /// The design from summary.json (or the design CSV's sidecar), when known.
    pub design: Option<serde_json::Value>,
    /// Rows whose `x_` column disagreed with the (edited) actual value, per factor: the
    /// actual value was coded.
    pub edited: BTreeMap<String, usize>,
}

fn bad(file: &str, line: Option<usize>, message: String) -> Error {
    Error::Data { file: file.to_string(), line, message }
}

/// The sidecar of a design CSV: `<stem>.json`, else `design.json` in its folder, when it is
/// one `softsweep design` wrote. (path, its `design` object.)
fn sidecar(csv: &Path) -> Result<Option<(PathBuf, serde_json::Value)>, Error> {
    let dir = csv.parent().unwrap_or(Path::new(""));
    let mut cands = vec![csv.with_extension("json")];
    if cands[0].file_name() != Some(std::ffi::OsStr::new("design.json")) {
        cands.push(dir.join("design.json"));
    }
    for p in cands {
        let Ok(text) = std::fs::read_to_string(&p) else { continue };
        let Ok(v) = serde_json::from_str::<serde_json::Value>(&text) else { continue };
        if v["format"].as_str() != Some(SIDECAR_FORMAT) {
            continue;
        }
        let d = v["design"].clone();
        if !d["factors"].is_array() {
            return Err(bad(&p.display().to_string(), None, "a softsweep design sidecar without `design.factors`".into()));
        }
        return Ok(Some((p, d)));
    }
    Ok(None)
}

impl Data {
    /// Read a run folder or a CSV file; `factors` names the factor columns as `--factors`
    /// does ([`FactorSpec`]; default: the design's factors).
    pub fn read(path: &Path, factors: &[String]) -> Result<Data, Error> {
        let (csv_path, summary): (PathBuf, Option<serde_json::Value>) = if path.is_dir() {
            let s = path.join("summary.json");
            let text = std::fs::read_to_string(&s).map_err(|e| bad(&s.display().to_string(), None, format!("cannot read the run's summary: {e}")))?;
            let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| bad(&s.display().to_string(), None, format!("unreadable summary: {e}")))?;
            (path.join("results.csv"), Some(v))
        } else {
            (path.to_path_buf(), None)
        };
        let file = csv_path.display().to_string();
        let bytes = std::fs::read(&csv_path).map_err(|e| bad(&file, None, format!("cannot read: {e}")))?;
        let mut rd = csv::ReaderBuilder::new().flexible(false).from_reader(&bytes[..]);
        let breaks = line_breaks(&bytes);
        let pos_line = |p: Option<&csv::Position>| p.map(|p| line_at(&bytes, &breaks, p.byte() as usize));
        let columns: Vec<String> = rd.headers().map_err(|e| bad(&file, pos_line(e.position()).or(Some(1)), e.to_string()))?.iter().map(|h| h.trim_start_matches('\u{feff}').to_string()).collect();
        let mut rows = vec![];
        let mut lines = vec![];
        for r in rd.records() {
            let r = r.map_err(|e| bad(&file, pos_line(e.position()), e.to_string()))?;
            lines.push(pos_line(r.position()).unwrap_or(0));
            rows.push(r.iter().map(String::from).collect::<Vec<_>>());
        }
        if rows.is_empty() {
            return Err(bad(&file, None, "no rows".into()));
        }
        let col = |name: &str| columns.iter().position(|c| c == name);
        // Where the coding is defined: summary.json for a run folder, the sidecar for a CSV.
        let (design, design_file, run_folder): (Option<serde_json::Value>, String, bool) = match &summary {
            Some(s) => (s.get("design").cloned().filter(|d| !d.is_null()), "summary.json".to_string(), true),
            None => match sidecar(&csv_path)? {
                Some((p, d)) => (Some(d), p.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default(), false),
                None => (None, String::new(), false),
            },
        };
        let specs: Vec<FactorSpec> = if !factors.is_empty() {
            factors.iter().map(|s| FactorSpec::parse(s, &columns).map_err(|message| Error::Override { arg: format!("--factors {s}"), message })).collect::<Result<_, _>>()?
        } else if let Some(d) = &design {
            d["factors"].as_array().map(|a| a.iter().filter_map(|f| f["key"].as_str().map(|k| FactorSpec { name: k.to_string(), range: None, log: None })).collect()).unwrap_or_default()
        } else {
            return Err(bad(&file, None, "which columns are the factors? give --factors a,b (the run is not a design whose summary names them)".into()));
        };
        if specs.is_empty() {
            return Err(bad(&file, None, "the design names no factors; give --factors a,b".into()));
        }
        for (i, s) in specs.iter().enumerate() {
            if specs[..i].iter().any(|t| t.name == s.name) {
                return Err(Error::Override { arg: format!("--factors {}", s.name), message: "the factor is named twice".into() });
            }
        }
        // Every factor value: a finite number.
        let mut values: Vec<Vec<f64>> = vec![];
        let mut idx = vec![];
        for s in &specs {
            let c = col(&s.name).ok_or_else(|| bad(&file, Some(1), format!("no column `{}`; the columns are {}", s.name, columns.join(", "))))?;
            let mut v = Vec::with_capacity(rows.len());
            for (r, &line) in rows.iter().zip(&lines) {
                let t = r[c].trim().trim_matches('"');
                match t.parse::<f64>() {
                    Ok(x) if x.is_finite() => v.push(x),
                    Ok(_) => return Err(bad(&file, Some(line), format!("factor `{}`: expected a finite number, got `{}`", s.name, r[c]))),
                    Err(_) => return Err(bad(&file, Some(line), format!("factor `{}`: expected a number, got `{}`", s.name, r[c]))),
                }
            }
            values.push(v);
            idx.push(c);
        }
        let mut infos: Vec<FactorInfo> = vec![];
        for (i, s) in specs.iter().enumerate() {
            let from_design = design.as_ref().and_then(|d| d["factors"].as_array().and_then(|a| a.iter().find(|f| f["key"].as_str() == Some(s.name.as_str())).cloned()));
            let (lo_i, hi_i) = (0..rows.len()).fold((0, 0), |(a, b), j| (if values[i][j] < values[i][a] { j } else { a }, if values[i][j] > values[i][b] { j } else { b }));
            let (dlo, dhi) = (values[i][lo_i], values[i][hi_i]);
            let unit = from_design.as_ref().and_then(|f| f["unit"].as_str()).unwrap_or("").to_string();
            let (low, high, log, coding_from) = match (s.range, &from_design) {
                (Some((l, h)), _) => (l, h, s.log.unwrap_or(false), "--factors".to_string()),
                (None, Some(f)) => {
                    let (l, h) = (f["low"].as_f64().unwrap_or(f64::NAN), f["high"].as_f64().unwrap_or(f64::NAN));
                    let log = s.log.unwrap_or(f["log"].as_bool().unwrap_or(false));
                    if !(l.is_finite() && h.is_finite() && l < h) {
                        return Err(bad(&design_file, None, format!("factor `{}`: expected finite low < high", s.name)));
                    }
                    (l, h, log, if s.log.is_some() { format!("{design_file}, coding from --factors") } else { design_file.clone() })
                }
                (None, None) => {
                    if !(dhi > dlo) {
                        return Err(bad(&file, None, format!("factor `{}` does not vary (every row has {})", s.name, rows[0][idx[i]].trim())));
                    }
                    (dlo, dhi, s.log.unwrap_or(false), "data".to_string())
                }
            };
            if log && dlo <= 0.0 {
                return Err(bad(&file, Some(lines[lo_i]), format!("factor `{}` is coded in ln X but has the value `{}`: expected values > 0", s.name, rows[lo_i][idx[i]].trim())));
            }
            if log && low <= 0.0 {
                return Err(Error::Override { arg: format!("--factors {}", s.name), message: format!("a log-coded factor needs low > 0, got {low}") });
            }
            let info = FactorInfo { name: s.name.clone(), label: super::ols::letter(i), low, high, log, unit, coding_from };
            let (mid, half) = info.coding();
            if !(mid.is_finite() && half.is_finite() && half > 0.0) {
                return Err(bad(&file, None, format!("factor `{}`: its range [{}, {}] is too wide to code in floating point", s.name, crate::output::fmt_f64(low), crate::output::fmt_f64(high))));
            }
            infos.push(info);
        }
        let mut edited: BTreeMap<String, usize> = BTreeMap::new();
        let mut x = Vec::with_capacity(rows.len());
        for (j, (r, &line)) in rows.iter().zip(&lines).enumerate() {
            let mut p = Vec::with_capacity(infos.len());
            for (i, f) in infos.iter().enumerate() {
                let actual = values[i][j];
                let mut v = f.encode(actual);
                // A run's coded column is exact where the actual one is rounded for display.
                if run_folder && f.coding_from == design_file {
                    if let Some(coded) = col(&format!("x_{}", f.name)).and_then(|cc| r[cc].trim().parse::<f64>().ok()).filter(|v| v.is_finite()) {
                        let tol = display_half_unit(&r[idx[i]]) * (1.0 + 1e-9) + 4.0 * f64::EPSILON * actual.abs();
                        if (f.decode(coded) - actual).abs() <= tol {
                            v = coded;
                        } else {
                            *edited.entry(f.name.clone()).or_default() += 1;
                        }
                    }
                }
                if !v.is_finite() {
                    return Err(bad(&file, Some(line), format!("factor `{}`: `{}` cannot be coded in its range [{}, {}]", f.name, r[idx[i]].trim(), crate::output::fmt_f64(f.low), crate::output::fmt_f64(f.high))));
                }
                p.push(v);
            }
            x.push(p);
        }
        Ok(Data { source: path.display().to_string(), file, factors: infos, x, columns, rows, lines, design, edited })
    }
    /// A response's values and the rows that have one: rows whose status (where the data has
    /// a `status` column) is not `ok` or one of `accept`, and rows whose value is not a finite
    /// number, are left out and counted by their status (or by the text of the value). A
    /// censored case (a robot that never reaches its events scores J_vol = 0) is a status,
    /// never a 0 fed to the regression.
    pub fn response(&self, name: &str) -> Result<ResponseValues, Error> {
        self.response_with(name, &[])
    }

    /// [`Data::response`] accepting the statuses `accept` besides `ok`.
    pub fn response_with(&self, name: &str, accept: &[String]) -> Result<ResponseValues, Error> {
        let (mut keep, mut y, mut left) = (vec![], vec![], BTreeMap::new());
        for (i, v) in self.values(name, accept)?.into_iter().enumerate() {
            match v {
                Ok(v) => {
                    keep.push(i);
                    y.push(v);
                }
                Err(why) => *left.entry(why).or_insert(0) += 1,
            }
        }
        Ok((keep, y, left))
    }

    /// Every row's value of column `name`: the number, or why the row has none (its status
    /// where that is not `ok` or one of `accept`; else the cell's text).
    pub fn values(&self, name: &str, accept: &[String]) -> Result<Vec<Result<f64, String>>, Error> {
        let c = self.columns.iter().position(|h| h == name).ok_or_else(|| bad(&self.source, None, format!("no response column `{name}`; the columns are {}", self.columns.join(", "))))?;
        let status = self.columns.iter().position(|h| h == "status");
        Ok(self
            .rows
            .iter()
            .map(|r| {
                let accepted = status.is_none_or(|s| r[s] == "ok" || accept.iter().any(|a| *a == r[s]));
                match r[c].trim().parse::<f64>() {
                    Ok(v) if v.is_finite() && accepted => Ok(v),
                    _ => {
                        let text = if r[c].is_empty() { "empty".to_string() } else { r[c].clone() };
                        // A failed status names the row; an accepted one with no value says so.
                        Err(match status {
                            Some(s) if !accepted => r[s].clone(),
                            Some(s) => format!("{} with {name} = {text}", r[s]),
                            None => text,
                        })
                    }
                }
            })
            .collect())
    }
}
