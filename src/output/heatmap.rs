//! Heatmaps of a 2-D sweep: `heatmap-<metric>.csv` (first row the column-axis values, first
//! column the row-axis values, top-left cell `rows\columns`, NaN for failed cells; readable by
//! `pandas.read_csv(path, index_col=0)` and MATLAB `readmatrix`) and `heatmap-<metric>.png`.
//! Rows are the scene's first axis, columns its second.

use super::atomic::write_atomic;
use super::fmt_f64;
use super::plot::{heatmap, Heatmap};
use super::summary::best_case;
use crate::error::Error;
use crate::scene::Scene;
use crate::sim::Outcome;
use std::path::Path;

/// Metrics a heatmap can show.
pub const METRICS: &[&str] = &["j_vol", "v_fwd", "v_rev", "t_b", "t_c", "t_e", "t_f", "cycles", "locomotion_mm", "locomotion_fwd_mm", "locomotion_rev_mm"];

/// Whether `name` is a metric of `scene` (locomotion metrics need a `[locomotion]` section).
pub fn check_metric(scene_has_locomotion: bool, name: &str) -> Result<(), String> {
    if !METRICS.contains(&name) {
        return Err(format!("unknown metric `{name}`; expected one of {}", METRICS.join(", ")));
    }
    if name.starts_with("locomotion") && !scene_has_locomotion {
        return Err(format!("`{name}` needs a [locomotion] section (the extender's kinematics)"));
    }
    Ok(())
}

/// Value of a metric for one case (NaN when absent or failed).
pub fn metric(o: &Outcome, name: &str) -> f64 {
    let opt = |v: Option<f64>| v.unwrap_or(f64::NAN);
    if !o.status.has_objective() {
        return f64::NAN;
    }
    match name {
        "j_vol" => o.j_vol,
        "v_fwd" => o.v_fwd,
        "v_rev" => o.v_rev,
        "t_b" => opt(o.t_b),
        "t_c" => opt(o.t_c),
        "t_e" => opt(o.t_e),
        "t_f" => opt(o.t_f),
        "cycles" => o.cycles as f64,
        "locomotion_mm" => o.locomotion.map_or(f64::NAN, |m| m.mm),
        "locomotion_fwd_mm" => o.locomotion.map_or(f64::NAN, |m| m.fwd_mm),
        "locomotion_rev_mm" => o.locomotion.map_or(f64::NAN, |m| m.rev_mm),
        _ => f64::NAN,
    }
}

/// The rows x columns matrix of a metric (row-major: case order of a 2-axis scene).
pub fn matrix(outcomes: &[Outcome], name: &str) -> Vec<f64> {
    outcomes.iter().map(|o| metric(o, name)).collect()
}

/// The flat case of every cell of a 2-D slice (row-major over the rows axis `r` and the
/// columns axis `c`) of a sweep with `axes` (name, values; the last axis fastest). The other
/// axes sit at `fixed` (axis indices), or at the grid value nearest to `at[name]`; returns the
/// cases and a note naming the other axes' values.
pub fn slice_cells(axes: &[(&str, &[f64])], r: usize, c: usize, mut fixed: Vec<usize>, at: &std::collections::BTreeMap<String, f64>) -> (Vec<usize>, String) {
    let mut note = vec![];
    for (k, (name, values)) in axes.iter().enumerate() {
        if k == r || k == c {
            continue;
        }
        if let Some(want) = at.get(*name) {
            fixed[k] = values.iter().enumerate().min_by(|x, y| (x.1 - want).abs().total_cmp(&(y.1 - want).abs())).map(|(i, _)| i).unwrap_or(0);
        }
        note.push(format!("{name}={}", fmt_f64(values[fixed[k]])));
    }
    let (nr, nc) = (axes[r].1.len(), axes[c].1.len());
    let mut cases = Vec::with_capacity(nr * nc);
    for i in 0..nr {
        for j in 0..nc {
            let mut idx = fixed.clone();
            idx[r] = i;
            idx[c] = j;
            cases.push(idx.iter().zip(axes).fold(0usize, |acc, (ix, a)| acc * a.1.len() + ix));
        }
    }
    (cases, note.join(", "))
}

/// Write a heatmap matrix CSV: top-left `rows\columns`, first row the column values, first
/// column the row values, `m` row-major (NaN for failed cells).
pub fn write_matrix(path: &Path, rows: (&str, &[f64]), cols: (&str, &[f64]), m: &[f64]) -> Result<(), Error> {
    let nc = cols.1.len();
    write_atomic(path, |w| {
        let mut cw = csv::Writer::from_writer(w);
        let mut head = vec![format!("{}\\{}", rows.0, cols.0)];
        head.extend(cols.1.iter().map(|v| fmt_f64(*v)));
        cw.write_record(&head)?;
        for (r, y) in rows.1.iter().enumerate() {
            let mut row = vec![fmt_f64(*y)];
            row.extend(m[r * nc..(r + 1) * nc].iter().map(|v| fmt_f64(*v)));
            cw.write_record(&row)?;
        }
        cw.flush()
    })
}

/// One 2-D view of a sweep: row axis, column axis and the flat case index of every cell.
#[derive(Debug, Clone)]
pub struct View {
    /// Row axis.
    pub rows: usize,
    /// Column axis.
    pub cols: usize,
    /// Flat case of every cell, row-major.
    pub cases: Vec<usize>,
    /// File name suffix (`-<rows>-<columns>` for a slice).
    pub suffix: String,
    /// The other axes' values.
    pub note: String,
}

/// The views of a scene: the whole sweep when it has two axes, and every `output.slices`
/// (other axes at `at`, or at the best case's values).
pub fn views(scene: &Scene, best_idx: Option<usize>) -> Vec<View> {
    let mut v = vec![];
    if scene.axes.len() == 2 {
        v.push(View { rows: 0, cols: 1, cases: (0..scene.case_count()).collect(), suffix: String::new(), note: String::new() });
    }
    let best = best_idx.map(|i| scene.indices(i));
    for sl in &scene.output.slices {
        let r = scene.axes.iter().position(|a| a.name == sl.rows).unwrap();
        let c = scene.axes.iter().position(|a| a.name == sl.columns).unwrap();
        let axes: Vec<(&str, &[f64])> = scene.axes.iter().map(|a| (a.name.as_str(), a.values.as_slice())).collect();
        let (cases, note) = slice_cells(&axes, r, c, best.clone().unwrap_or_else(|| vec![0; axes.len()]), &sl.at);
        v.push(View { rows: r, cols: c, cases, suffix: format!("-{}-{}", sl.rows, sl.columns), note });
    }
    v
}

/// Write the heatmap CSV and PNG of every metric the scene asks for, for a 2-D sweep and for
/// every slice in `output.slices`; returns the file names.
pub fn write_all(dir: &Path, scene: &Scene, outcomes: &[Outcome]) -> Result<Vec<String>, Error> {
    let mut files = vec![];
    let best_idx = best_case(outcomes);
    let lookup = |cases: &[usize], name: &str| cases.iter().map(|&c| metric(&outcomes[c], name)).collect::<Vec<f64>>();
    for view in views(scene, best_idx) {
        files.extend(write_view(dir, scene, &lookup, &view, best_idx)?);
    }
    Ok(files)
}

/// Write one view's heatmaps; `values(cases, metric)` gives the metric of those cases (NaN
/// where failed).
pub fn write_view(dir: &Path, scene: &Scene, values: &dyn Fn(&[usize], &str) -> Vec<f64>, view: &View, best_idx: Option<usize>) -> Result<Vec<String>, Error> {
    let (ya, xa) = (&scene.axes[view.rows], &scene.axes[view.cols]);
    let best = best_idx.and_then(|b| view.cases.iter().position(|&c| c == b)).map(|k| (k / xa.values.len(), k % xa.values.len()));
    let mut files = vec![];
    for name in &scene.output.heatmaps {
        let m = values(&view.cases, name);
        let csv_name = format!("heatmap-{name}{}.csv", view.suffix);
        write_matrix(&dir.join(&csv_name), (&ya.name, &ya.values), (&xa.name, &xa.values), &m)?;
        files.push(csv_name);
        let png_name = format!("heatmap-{name}{}.png", view.suffix);
        let hm = Heatmap {
            values: &m,
            xs: &xa.values,
            ys: &ya.values,
            x_label: format!("{} ({})", xa.name, scene.unit_of(&xa.key)),
            y_label: format!("{} ({})", ya.name, scene.unit_of(&ya.key)),
            title: if view.note.is_empty() { format!("{name} - {}", scene.name) } else { format!("{name} at {}", view.note) },
            optimum: best,
            optimum_label: "max j_vol".into(),
        };
        let cv = heatmap(&hm);
        write_atomic(&dir.join(&png_name), |w| cv.write_png(w))?;
        files.push(png_name);
    }
    Ok(files)
}
