//! Outputs of a FREE wrap-angle sweep: best.csv (the k best designs), results.csv (every case,
//! only with `output.all = true`), one tidy CSV per 2-D slice with its heatmap matrices (CSV and
//! PNG), and the summary.json fields.
//!
//! Columns: `case`, `i_<key>` per axis, `alpha, beta, gamma` (deg), `volume`, `status`,
//! `lambda1, lambda2`, `twist` (delta, rad), `rho, helix_radius` (scene length unit),
//! `helix_angle` (phi, deg), `lambda_x`, `cost`. Without a gamma fiber the spiral columns are
//! empty-valued NaN. Failed cases keep their row with NaN values and the status.

use super::plot::{heatmap, Heatmap};
use super::{atomic::write_atomic, fmt_f64};
use crate::error::Error;
use crate::model::free::{FreeOutcome, Status};
use crate::scene::free::FreeScene;
use serde_json::{json, Map, Value};
use std::path::Path;

/// Header of best.csv / results.csv / slice tables (best.csv adds a leading `rank`).
pub fn header(scene: &FreeScene) -> Vec<String> {
    let mut h = vec!["case".to_string()];
    h.extend(scene.axes.iter().map(|a| format!("i_{}", a.name)));
    h.extend(
        ["alpha", "beta", "gamma", "volume", "status", "lambda1", "lambda2", "twist", "rho", "helix_radius", "helix_angle", "lambda_x", "cost"]
            .map(String::from),
    );
    h
}

/// One row.
pub fn row(scene: &FreeScene, idx: usize, o: &FreeOutcome) -> Vec<String> {
    let mut r = vec![idx.to_string()];
    r.extend(scene.indices(idx).into_iter().map(|i| i.to_string()));
    r.extend(scene.values(idx).map(fmt_f64));
    r.push(o.status.as_str().into());
    r.extend([o.lambda1, o.lambda2, o.twist, o.rho, o.helix_radius, o.helix_angle, o.lambda_x, o.cost].map(fmt_f64));
    r
}

/// A metric of an outcome by name (see [`crate::scene::free::FREE_METRICS`]).
pub fn metric(o: &FreeOutcome, name: &str) -> f64 {
    match name {
        "cost" => o.cost,
        "helix_radius" => o.helix_radius,
        "lambda_x" => o.lambda_x,
        "twist" => o.twist,
        "lambda1" => o.lambda1,
        "lambda2" => o.lambda2,
        "rho" => o.rho,
        "helix_angle" => o.helix_angle,
        _ => f64::NAN,
    }
}

/// Write best.csv: rank, then the row of each best case.
pub fn write_best(dir: &Path, scene: &FreeScene, best: &[(usize, FreeOutcome)]) -> Result<String, Error> {
    let name = "best.csv".to_string();
    write_atomic(&dir.join(&name), |w| {
        let mut cw = csv::Writer::from_writer(w);
        let mut h = vec!["rank".to_string()];
        h.extend(header(scene));
        cw.write_record(&h)?;
        for (k, (i, o)) in best.iter().enumerate() {
            let mut r = vec![(k + 1).to_string()];
            r.extend(row(scene, *i, o));
            cw.write_record(&r)?;
        }
        cw.flush()
    })?;
    Ok(name)
}

/// A 2-D slice of a FREE sweep: axis positions of rows and columns and every cell's case.
#[derive(Debug, Clone)]
pub struct Slice {
    /// Row axis position in `scene.axes`.
    pub rows: usize,
    /// Column axis position.
    pub cols: usize,
    /// Flat case of each cell, row-major.
    pub cases: Vec<usize>,
    /// File-name suffix ("" for the default slice).
    pub suffix: String,
    /// Values of the other axes, for titles.
    pub note: String,
}

/// The slices a scene asks for (default: first two axes at the best case), given the best case.
pub fn slices(scene: &FreeScene, best: Option<usize>) -> Vec<Slice> {
    let mut specs: Vec<(usize, usize, std::collections::BTreeMap<String, f64>, String)> = scene
        .output
        .slices
        .iter()
        .map(|s| {
            let r = scene.axes.iter().position(|a| a.name == s.rows).expect("validated");
            let c = scene.axes.iter().position(|a| a.name == s.columns).expect("validated");
            (r, c, s.at.clone(), format!("-{}-{}", s.rows, s.columns))
        })
        .collect();
    if specs.is_empty() && scene.axes.len() >= 2 {
        specs.push((0, 1, Default::default(), String::new()));
    }
    let bidx = best.map(|b| scene.indices(b)).unwrap_or_else(|| vec![0; scene.axes.len()]);
    specs
        .into_iter()
        .map(|(r, c, at, suffix)| {
            let axes: Vec<(&str, &[f64])> = scene.axes.iter().map(|a| (a.name.as_str(), a.values.as_slice())).collect();
            let (cases, note) = super::heatmap::slice_cells(&axes, r, c, bidx.clone(), &at);
            Slice { rows: r, cols: c, cases, suffix, note }
        })
        .collect()
}

/// Write a slice: the tidy table `slice-<rows>-<cols>.csv` and, per metric, the matrix
/// `heatmap-<metric><suffix>.csv` (first row column values, first column row values) and its PNG.
pub fn write_slice(dir: &Path, scene: &FreeScene, sl: &Slice, outcomes: &[FreeOutcome], best: Option<usize>) -> Result<Vec<String>, Error> {
    let (ya, xa) = (&scene.axes[sl.rows], &scene.axes[sl.cols]);
    let mut files = vec![];
    let tidy = format!("slice-{}-{}.csv", ya.name, xa.name);
    write_atomic(&dir.join(&tidy), |w| {
        let mut cw = csv::Writer::from_writer(w);
        cw.write_record(header(scene))?;
        for (i, o) in sl.cases.iter().zip(outcomes) {
            cw.write_record(row(scene, *i, o))?;
        }
        cw.flush()
    })?;
    files.push(tidy);
    let nc = xa.values.len();
    let optimum = best.and_then(|b| sl.cases.iter().position(|&c| c == b)).map(|k| (k / nc, k % nc));
    for name in &scene.heatmaps {
        let m: Vec<f64> = outcomes.iter().map(|o| metric(o, name)).collect();
        let csv_name = format!("heatmap-{name}{}.csv", sl.suffix);
        super::heatmap::write_matrix(&dir.join(&csv_name), (&ya.name, &ya.values), (&xa.name, &xa.values), &m)?;
        files.push(csv_name);
        // Costs span decades: draw log10(cost) so the valley around the optimum shows.
        let (shown, label) = if name == "cost" { (m.iter().map(|v| if *v > 0.0 { v.log10() } else { f64::NAN }).collect(), "log10 cost".to_string()) } else { (m.clone(), name.clone()) };
        let unit = |s: crate::scene::free::Slot| if s.unit() == "-" { String::new() } else { format!(" ({})", s.unit()) };
        let hm = Heatmap {
            values: &shown,
            xs: &xa.values,
            ys: &ya.values,
            x_label: format!("{}{}", xa.name, unit(xa.slot)),
            y_label: format!("{}{}", ya.name, unit(ya.slot)),
            title: if sl.note.is_empty() { format!("{label} - {}", scene.name) } else { format!("{label} at {}", sl.note) },
            optimum,
            optimum_label: "min cost".into(),
        };
        let png_name = format!("heatmap-{name}{}.png", sl.suffix);
        let cv = heatmap(&hm);
        write_atomic(&dir.join(&png_name), |w| cv.write_png(w))?;
        files.push(png_name);
    }
    Ok(files)
}

fn num(v: f64) -> Value {
    if v.is_finite() {
        json!(v)
    } else {
        Value::Null
    }
}

/// One case as JSON.
pub fn case_json(scene: &FreeScene, idx: usize, o: &FreeOutcome) -> Value {
    let mut m = Map::new();
    m.insert("case".into(), json!(idx));
    let v = scene.values(idx);
    for (k, name) in ["alpha", "beta", "gamma", "volume"].iter().enumerate() {
        m.insert((*name).into(), num(v[k]));
    }
    m.insert("status".into(), json!(o.status.as_str()));
    for (k, x) in [
        ("lambda1", o.lambda1),
        ("lambda2", o.lambda2),
        ("twist", o.twist),
        ("rho", o.rho),
        ("helix_radius", o.helix_radius),
        ("helix_angle", o.helix_angle),
        ("lambda_x", o.lambda_x),
        ("cost", o.cost),
    ] {
        m.insert(k.into(), num(x));
    }
    Value::Object(m)
}

/// Status counts as a JSON object (only non-zero ones).
pub fn counts_json(counts: &[u64; 5]) -> Value {
    let mut m = Map::new();
    for s in Status::ALL {
        if counts[s as usize] > 0 {
            m.insert(s.as_str().into(), json!(counts[s as usize]));
        }
    }
    Value::Object(m)
}
