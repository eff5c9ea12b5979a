//! One impact case over time (`softsweep simulate` on a spiral impact scene): the tip's path,
//! speed and the contact force sampled along the run, written as trajectory.csv with a figure of
//! the path and the plate (trajectory.png and .svg), the seed's Fig. 8.

use super::rod::{simulate, Impact};
use super::SpiralCase;
use crate::error::Error;
use crate::model::Precision;
use crate::output::atomic::write_atomic;
use crate::output::figure::{save, FigureFormat, LinePlot, Series};
use std::path::{Path, PathBuf};

/// One sample of a run (SI units: s, the scene's pressure unit is not used: MPa-free, Pa).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Time, s.
    pub t: f64,
    /// Chamber pressure, Pa.
    pub pressure: f64,
    /// Tip position in the base frame, scene length unit.
    pub tip: (f64, f64),
    /// Tip speed, m/s.
    pub speed: f64,
    /// Total contact force, N.
    pub force: f64,
}

/// A recorded run: its result, the samples and the rod's nodes at the first contact (at rest if
/// none).
pub type Recording = (Impact, Vec<Sample>, Vec<[f64; 2]>);

/// Run the case, keeping at most about `samples` evenly spaced samples (the stride doubles as
/// the run grows, so memory stays bounded whatever the step count) and the rod at impact.
pub fn record(case: &SpiralCase, precision: Precision, samples: usize) -> Result<Recording, String> {
    let ic = case.impact.as_ref().ok_or("the static analysis has no time history (softsweep run gives its shape)")?;
    let rod = ic.rod.as_ref().ok_or("the rest spiral is too curved for its section (kappa0 H >= 1): status invalid")?;
    let keep = samples.max(2);
    let (mut out, mut stride, mut count) = (Vec::with_capacity(2 * keep + 1), 1usize, 0usize);
    let mut at_impact: Vec<[f64; 2]> = rod.rest_nodes();
    let mut hit = false;
    let pa = case.c10_load_pa();
    let mut obs = |t: f64, p: f64, x: &[[f64; 2]], v: &[[f64; 2]]| {
        let force = ic.drive.plate.map_or(0.0, |pl| pl.force(rod, x)) * ic.force_unit;
        if force > 0.0 && !hit {
            hit = true;
            at_impact = x.to_vec();
        }
        if count.is_multiple_of(stride) {
            let tip = x[x.len() - 1];
            let w = v[v.len() - 1];
            out.push(Sample { t: t * ic.time_unit, pressure: p * pa, tip: (tip[0], tip[1]), speed: (w[0] * w[0] + w[1] * w[1]).sqrt() * ic.speed_unit, force });
            if out.len() > 2 * keep {
                // Keep every other sample and double the stride.
                let mut k = 0;
                out.retain(|_| {
                    k += 1;
                    k % 2 == 1
                });
                stride *= 2;
            }
        }
        count += 1;
    };
    let r = match precision {
        Precision::F64 => simulate::<f64>(rod, &ic.drive, None, Some(&mut obs)),
        Precision::F32 => simulate::<f32>(rod, &ic.drive, None, Some(&mut obs)),
    };
    Ok((r, out, at_impact))
}

/// Write trajectory.csv, trajectory.png and trajectory.svg into `dir`; returns the CSV's path.
pub fn write(dir: &Path, name: &str, case: &SpiralCase, samples: &[Sample], at_impact: &[[f64; 2]]) -> Result<PathBuf, Error> {
    std::fs::create_dir_all(dir).map_err(|source| Error::Output { path: dir.to_path_buf(), source })?;
    let path = dir.join("trajectory.csv");
    write_atomic(&path, |w| {
        writeln!(w, "t_s,pressure_pa,tip_x,tip_y,tip_speed_m_s,contact_force_n")?;
        for s in samples {
            writeln!(w, "{},{},{},{},{},{}", s.t, s.pressure, s.tip.0, s.tip.1, s.speed, s.force)?;
        }
        Ok(())
    })?;
    let xs: Vec<f64> = samples.iter().map(|s| s.tip.0).collect();
    let ys: Vec<f64> = samples.iter().map(|s| s.tip.1).collect();
    let (rx, ry): (Vec<f64>, Vec<f64>) = at_impact.iter().map(|p| (p[0], p[1])).unzip();
    let mut series = vec![Series { label: "tip path".into(), x: &xs, y: &ys }, Series { label: "rod at first contact".into(), x: &rx, y: &ry }];
    let face;
    if let Some(pl) = case.impact.as_ref().and_then(|ic| ic.drive.plate) {
        let (tx, ty) = (-pl.normal.1 * pl.half_width, pl.normal.0 * pl.half_width);
        face = (vec![pl.point.0 - tx, pl.point.0 + tx], vec![pl.point.1 - ty, pl.point.1 + ty]);
        series.push(Series { label: "plate".into(), x: &face.0, y: &face.1 });
    }
    let lp = LinePlot { series, hlines: vec![], vlines: vec![], x_label: "x along the base tangent".into(), y_label: "y".into(), title: format!("{name}: tip path"), points: vec![], points_label: String::new(), marks: vec![] };
    save(&lp, dir, "trajectory", &FigureFormat::ALL)?;
    Ok(path)
}
