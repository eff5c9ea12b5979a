//! The data a response surface is fitted to: a run folder (results.csv and summary.json, whose
//! `design.factors` give each factor's range and coding) or a CSV file with `--factors`
//! (coded from each factor column's smallest and largest values).

use crate::error::Error;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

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
        ((a + b) / 2.0, (b - a) / 2.0)
    }
}

/// A response's rows: (row indices kept, their values, rows left out by reason).
pub type ResponseValues = (Vec<usize>, Vec<f64>, BTreeMap<String, usize>);

/// A table of runs: factor values (coded) and response columns.
#[derive(Debug, Clone)]
pub struct Data {
    /// Where it came from.
    pub source: String,
    /// Factors.
    pub factors: Vec<FactorInfo>,
    /// Coded factor values, per row.
    pub x: Vec<Vec<f64>>,
    /// Every column's text, per row (responses are parsed on demand).
    pub columns: Vec<String>,
    /// Rows of text.
    pub rows: Vec<Vec<String>>,
    /// The design kind from summary.json, when known.
    pub design: Option<serde_json::Value>,
}

fn bad(file: &str, line: Option<usize>, message: String) -> Error {
    Error::Data { file: file.to_string(), line, message }
}

impl Data {
    /// Read a run folder or a CSV file; `factors` names the factor columns (default: the
    /// design's factors from the folder's summary.json).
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
        let mut rd = csv::ReaderBuilder::new().flexible(false).from_path(&csv_path).map_err(|e| bad(&file, None, format!("cannot read: {e}")))?;
        let columns: Vec<String> = rd.headers().map_err(|e| bad(&file, Some(1), e.to_string()))?.iter().map(|h| h.trim_start_matches('\u{feff}').to_string()).collect();
        let mut rows = vec![];
        for (i, r) in rd.records().enumerate() {
            let r = r.map_err(|e| bad(&file, Some(i + 2), e.to_string()))?;
            rows.push(r.iter().map(String::from).collect::<Vec<_>>());
        }
        if rows.is_empty() {
            return Err(bad(&file, None, "no rows".into()));
        }
        let col = |name: &str| columns.iter().position(|c| c == name);
        let num = |row: &[String], c: usize, line: usize, what: &str| -> Result<f64, Error> {
            row[c].trim().trim_matches('"').parse::<f64>().map_err(|_| bad(&file, Some(line), format!("{what}: expected a number, got `{}`", row[c])))
        };
        let design = summary.as_ref().and_then(|s| s.get("design").cloned()).filter(|d| !d.is_null());
        let mut infos: Vec<FactorInfo> = vec![];
        let named: Vec<String> = if !factors.is_empty() {
            factors.to_vec()
        } else if let Some(d) = &design {
            d["factors"].as_array().map(|a| a.iter().filter_map(|f| f["key"].as_str().map(String::from)).collect()).unwrap_or_default()
        } else {
            return Err(bad(&file, None, "which columns are the factors? give --factors a,b (the run is not a design whose summary names them)".into()));
        };
        for (i, name) in named.iter().enumerate() {
            let c = col(name).ok_or_else(|| bad(&file, Some(1), format!("no column `{name}`; the columns are {}", columns.join(", "))))?;
            let from_design = design.as_ref().and_then(|d| d["factors"].as_array().and_then(|a| a.iter().find(|f| f["key"].as_str() == Some(name.as_str())).cloned()));
            let info = match from_design {
                Some(f) => FactorInfo {
                    name: name.clone(),
                    label: super::ols::letter(i),
                    low: f["low"].as_f64().unwrap_or(f64::NAN),
                    high: f["high"].as_f64().unwrap_or(f64::NAN),
                    log: f["log"].as_bool().unwrap_or(false),
                    unit: f["unit"].as_str().unwrap_or("").to_string(),
                },
                None => {
                    let mut lo = f64::INFINITY;
                    let mut hi = f64::NEG_INFINITY;
                    for (j, r) in rows.iter().enumerate() {
                        let v = num(r, c, j + 2, name)?;
                        lo = lo.min(v);
                        hi = hi.max(v);
                    }
                    if !(hi > lo) {
                        return Err(bad(&file, None, format!("factor `{name}` does not vary (every row has {lo})")));
                    }
                    FactorInfo { name: name.clone(), label: super::ols::letter(i), low: lo, high: hi, log: false, unit: String::new() }
                }
            };
            infos.push(info);
        }
        let idx: Vec<usize> = infos.iter().map(|f| col(&f.name).expect("checked")).collect();
        let mut x = vec![];
        for (j, r) in rows.iter().enumerate() {
            let mut p = vec![];
            for (f, &c) in infos.iter().zip(&idx) {
                // A design's coded column is exact; actual values are rounded for display.
                let coded = col(&format!("x_{}", f.name)).and_then(|cc| r[cc].parse::<f64>().ok());
                p.push(match coded {
                    Some(v) => v,
                    None => f.encode(num(r, c, j + 2, &f.name)?),
                });
            }
            x.push(p);
        }
        Ok(Data { source: path.display().to_string(), factors: infos, x, columns, rows, design })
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
