//! Sobol sensitivity indices of a Saltelli design (`softsweep sobol`), in SALib's conventions
//! (`SALib.analyze.sobol.analyze`): the output is standardised, first-order indices by Saltelli
//! et al. (2010, Comput. Phys. Commun. 181, 259, eq. (b) of Table 2), total indices by Jansen
//! (1999, same table, eq. (f)), second-order by Saltelli (2002, Comput. Phys. Commun. 145, 280),
//! each with a bootstrap confidence interval half-width Z_{(1+c)/2} x the standard deviation
//! (ddof 1) of the index over resamples of the N base points.

use crate::error::Error;
use crate::output::atomic::{write_atomic, write_json_atomic};
use crate::output::fmt_f64;
use crate::output::figure::{save, Bars, FigureFormat};
use crate::rng::SplitMix;
use crate::studies::rsm::data::Data;
use std::path::Path;

/// One factor's indices.
#[derive(Debug, Clone, serde::Serialize)]
pub struct FactorIndices {
    /// Factor.
    pub factor: String,
    /// First-order index.
    pub s1: f64,
    /// Half-width of its confidence interval.
    pub s1_conf: f64,
    /// Total index.
    pub st: f64,
    /// Half-width of its confidence interval.
    pub st_conf: f64,
}

/// A second-order index.
#[derive(Debug, Clone, serde::Serialize)]
pub struct PairIndex {
    /// First factor.
    pub a: String,
    /// Second factor.
    pub b: String,
    /// S_ab.
    pub s2: f64,
    /// Half-width of its confidence interval.
    pub s2_conf: f64,
}

/// Indices of one response.
#[derive(Debug, Clone, serde::Serialize)]
pub struct SobolIndices {
    /// Response.
    pub response: String,
    /// Base points used (N).
    pub n: usize,
    /// Base points dropped because a row of theirs has no value (by status).
    pub dropped: std::collections::BTreeMap<String, usize>,
    /// Per factor.
    pub first_and_total: Vec<FactorIndices>,
    /// Second order (with `second_order`).
    pub second: Vec<PairIndex>,
    /// Bootstrap resamples.
    pub resamples: usize,
    /// Confidence level.
    pub conf_level: f64,
    /// Seed of the resampling.
    pub seed: u64,
    /// What the numbers mean where base points were dropped.
    pub note: Option<String>,
}

/// Options of the estimate.
#[derive(Debug, Clone, Copy)]
pub struct SobolOptions {
    /// Bootstrap resamples (SALib's default 100).
    pub resamples: usize,
    /// Confidence level (0.95).
    pub conf_level: f64,
    /// Seed.
    pub seed: u64,
}

impl Default for SobolOptions {
    fn default() -> Self {
        SobolOptions { resamples: 100, conf_level: 0.95, seed: 1 }
    }
}

/// The blocks of one base point: A, AB_j, BA_j, B.
struct Blocks {
    a: Vec<f64>,
    b: Vec<f64>,
    ab: Vec<Vec<f64>>,
    ba: Vec<Vec<f64>>,
}

fn var_pop(v: &[f64]) -> f64 {
    let m = v.iter().sum::<f64>() / v.len() as f64;
    v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / v.len() as f64
}

fn mean(it: impl Iterator<Item = f64>, n: usize) -> f64 {
    it.sum::<f64>() / n as f64
}

/// Estimators over the base points `idx` (a bootstrap resample or 0..N).
fn estimate(bl: &Blocks, idx: &[usize], d: usize, second: bool) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let n = idx.len();
    let y: Vec<f64> = idx.iter().map(|&i| bl.a[i]).chain(idx.iter().map(|&i| bl.b[i])).collect();
    let var = var_pop(&y);
    let ok = var > f64::EPSILON;
    let div = |x: f64| if ok { x / var } else { 0.0 };
    let s1: Vec<f64> = (0..d).map(|j| div(mean(idx.iter().map(|&i| bl.b[i] * (bl.ab[j][i] - bl.a[i])), n))).collect();
    let st: Vec<f64> = (0..d).map(|j| div(0.5 * mean(idx.iter().map(|&i| (bl.a[i] - bl.ab[j][i]).powi(2)), n))).collect();
    let mut s2 = vec![];
    if second {
        for j in 0..d {
            for k in j + 1..d {
                let vjk = div(mean(idx.iter().map(|&i| bl.ba[j][i] * bl.ab[k][i] - bl.a[i] * bl.b[i]), n));
                s2.push(vjk - s1[j] - s1[k]);
            }
        }
    }
    (s1, st, s2)
}

fn sd1(v: &[f64]) -> f64 {
    let m = v.iter().sum::<f64>() / v.len() as f64;
    (v.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (v.len() as f64 - 1.0)).sqrt()
}

/// Indices of outputs `y` of a Saltelli design in SALib's row order (per base point A,
/// AB_1..AB_d, [BA_1..BA_d], B), with `status[i]` naming why row i has no value where it is
/// not finite. Base points with a missing row are dropped and counted.
pub fn indices(response: &str, factors: &[String], y: &[f64], status: &[String], second: bool, opt: SobolOptions) -> Result<SobolIndices, String> {
    let d = factors.len();
    let per = if second { 2 * d + 2 } else { d + 2 };
    if y.is_empty() || !y.len().is_multiple_of(per) {
        return Err(format!("{} rows are not a Saltelli design of {d} factors ({per} rows per base point{})", y.len(), if second { ", second order" } else { "" }));
    }
    let mut dropped = std::collections::BTreeMap::new();
    let mut keep: Vec<usize> = vec![];
    for p in 0..y.len() / per {
        match (p * per..(p + 1) * per).find(|&r| !y[r].is_finite()) {
            Some(r) => *dropped.entry(status.get(r).cloned().unwrap_or_else(|| "no value".into())).or_insert(0) += 1,
            None => keep.push(p),
        }
    }
    let n = keep.len();
    if n < 2 {
        return Err(format!("{n} complete base points; at least 2 are needed"));
    }
    // Standardise over the complete rows, as SALib does (population standard deviation).
    let rows: Vec<f64> = keep.iter().flat_map(|&p| y[p * per..(p + 1) * per].iter().copied()).collect();
    let m = rows.iter().sum::<f64>() / rows.len() as f64;
    let sd = var_pop(&rows).sqrt();
    let z = |v: f64| if sd > 0.0 { (v - m) / sd } else { 0.0 };
    let at = |p: usize, off: usize| z(y[keep[p] * per + off]);
    let bl = Blocks {
        a: (0..n).map(|p| at(p, 0)).collect(),
        b: (0..n).map(|p| at(p, per - 1)).collect(),
        ab: (0..d).map(|j| (0..n).map(|p| at(p, 1 + j)).collect()).collect(),
        ba: if second { (0..d).map(|j| (0..n).map(|p| at(p, 1 + d + j)).collect()).collect() } else { vec![] },
    };
    let all: Vec<usize> = (0..n).collect();
    let (s1, st, s2) = estimate(&bl, &all, d, second);
    let mut rng = SplitMix(opt.seed);
    let mut r1 = vec![vec![]; d];
    let mut rt = vec![vec![]; d];
    let mut r2 = vec![vec![]; s2.len()];
    for _ in 0..opt.resamples {
        let idx: Vec<usize> = (0..n).map(|_| ((rng.next_f64() * n as f64) as usize).min(n - 1)).collect();
        let (a, b, c) = estimate(&bl, &idx, d, second);
        for j in 0..d {
            r1[j].push(a[j]);
            rt[j].push(b[j]);
        }
        for (q, v) in c.into_iter().enumerate() {
            r2[q].push(v);
        }
    }
    let zq = statrs::distribution::ContinuousCDF::inverse_cdf(&statrs::distribution::Normal::standard(), 0.5 + opt.conf_level / 2.0);
    let conf = |v: &[f64]| if v.len() > 1 { zq * sd1(v) } else { f64::NAN };
    let first_and_total = (0..d).map(|j| FactorIndices { factor: factors[j].clone(), s1: s1[j], s1_conf: conf(&r1[j]), st: st[j], st_conf: conf(&rt[j]) }).collect();
    let mut second_idx = vec![];
    let mut q = 0;
    if second {
        for j in 0..d {
            for k in j + 1..d {
                second_idx.push(PairIndex { a: factors[j].clone(), b: factors[k].clone(), s2: s2[q], s2_conf: conf(&r2[q]) });
                q += 1;
            }
        }
    }
    let lost: usize = dropped.values().sum();
    let note = (lost > 0).then(|| {
        format!(
            "{lost} of {} base points were dropped (a run without a value): the indices are those of the response over the remaining {n}, which are not a uniform sample of the factor box where the failures cluster",
            lost + n
        )
    });
    Ok(SobolIndices { response: response.into(), n, dropped, first_and_total, second: second_idx, resamples: opt.resamples, conf_level: opt.conf_level, seed: opt.seed, note })
}

fn bad(file: &Path, message: String) -> Error {
    Error::Data { file: file.display().to_string(), line: None, message }
}

/// Read a Sobol run folder and estimate the indices of each response. Rows whose status is
/// not `ok` (or one of `accept`) count as missing, as rows without a value do: a censored case
/// (J_vol = 0 for a robot that misses its events) is not an output of the model.
pub fn from_run(dir: &Path, responses: &[String], accept: &[String], opt: SobolOptions) -> Result<Vec<SobolIndices>, Error> {
    let sp = dir.join("summary.json");
    if !dir.is_dir() {
        return Err(bad(dir, "expected a run folder (results.csv and summary.json) of a scene with [sweep] design = \"sobol\"".into()));
    }
    let data = Data::read(dir, &[])?;
    let design = data.design.clone().unwrap_or_default();
    if design["kind"].as_str() != Some("sobol") {
        return Err(bad(&sp, format!("the run is not a Sobol design (design = {}); run a scene with [sweep] design = \"sobol\"", design["kind"].as_str().unwrap_or("grid"))));
    }
    let factors: Vec<String> = data.factors.iter().map(|f| f.name.clone()).collect();
    let second = design["second_order"].as_bool().unwrap_or(false);
    let rp = dir.join("results.csv");
    let case_c = data.columns.iter().position(|c| c == "case").ok_or_else(|| bad(&rp, "no `case` column".into()))?;
    let mut order: Vec<(usize, usize)> = vec![];
    for (i, r) in data.rows.iter().enumerate() {
        let case = r[case_c].parse::<usize>().map_err(|_| Error::Data { file: rp.display().to_string(), line: Some(i + 2), message: format!("case: expected an integer, got `{}`", r[case_c]) })?;
        order.push((case, i));
    }
    // The estimators need the design's standard order.
    order.sort();
    let expect = design["rows"].as_u64().unwrap_or(order.len() as u64) as usize;
    if order.len() != expect || order.iter().enumerate().any(|(i, r)| r.0 != i) {
        return Err(bad(&rp, format!("{} rows; a complete Sobol run has cases 0..{} (merge the shards first)", order.len(), expect)));
    }
    let mut out = vec![];
    for resp in responses {
        let vals = data.values(resp, accept)?;
        let (y, st): (Vec<f64>, Vec<String>) = order
            .iter()
            .map(|&(_, i)| match &vals[i] {
                Ok(v) => (*v, "ok".to_string()),
                Err(why) => (f64::NAN, why.clone()),
            })
            .unzip();
        out.push(indices(resp, &factors, &y, &st, second, opt).map_err(|m| bad(&rp, format!("response `{resp}`: {m}")))?);
    }
    Ok(out)
}

/// Write sobol.csv, sobol.json and sobol-<response>.png and .svg (bars of S1 and ST with their
/// intervals); returns the file names.
pub fn write(out: &Path, all: &[SobolIndices]) -> Result<Vec<String>, Error> {
    std::fs::create_dir_all(out).map_err(|source| Error::Output { path: out.to_path_buf(), source })?;
    let mut files = vec!["sobol.csv".to_string()];
    write_atomic(&out.join("sobol.csv"), |w| {
        writeln!(w, "response,index,factor,value,conf")?;
        for s in all {
            for f in &s.first_and_total {
                writeln!(w, "{},S1,{},{},{}", s.response, f.factor, fmt_f64(f.s1), fmt_f64(f.s1_conf))?;
                writeln!(w, "{},ST,{},{},{}", s.response, f.factor, fmt_f64(f.st), fmt_f64(f.st_conf))?;
            }
            for p in &s.second {
                writeln!(w, "{},S2,{}:{},{},{}", s.response, p.a, p.b, fmt_f64(p.s2), fmt_f64(p.s2_conf))?;
            }
        }
        Ok(())
    })?;
    for s in all {
        files.extend(save(&bars(s), out, &format!("sobol-{}", crate::output::file_safe(&s.response)), &FigureFormat::ALL)?);
    }
    files.push("sobol.json".into());
    write_json_atomic(&out.join("sobol.json"), &serde_json::json!({ "indices": all, "files": files, "conventions": "SALib.analyze.sobol: standardised output; S1 Saltelli 2010, ST Jansen 1999, S2 Saltelli 2002; conf = half-width Z * bootstrap sd (ddof 1)" }))?;
    Ok(files)
}

/// A bar chart of S1 and ST per factor with their intervals.
fn bars(s: &SobolIndices) -> Bars {
    Bars {
        groups: s.first_and_total.iter().map(|f| f.factor.clone()).collect(),
        measures: vec![("S1 (first order)".into(), [68, 119, 170]), ("ST (total)".into(), [238, 102, 119])],
        values: s.first_and_total.iter().map(|f| vec![(f.s1, f.s1_conf), (f.st, f.st_conf)]).collect(),
        y_label: "index".into(),
        title: format!("Sobol indices of {} (N = {}, {}% intervals)", s.response, s.n, (s.conf_level * 100.0).round()),
    }
}
