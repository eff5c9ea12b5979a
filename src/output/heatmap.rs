//! Heatmap matrices of 2-D views of a sweep: `heatmap-<metric>.csv` (first row the
//! column-axis values, first column the row-axis values, top-left cell `rows\columns`, NaN for
//! failed cells; readable by `pandas.read_csv(path, index_col=0)` and MATLAB `readmatrix`), and
//! the cells of a slice through a grid.

use super::atomic::write_atomic;
use super::fmt_f64;
use crate::error::Error;
use std::path::Path;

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

