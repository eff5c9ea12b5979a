//! Seed 001's Fig. 8 in the reduced model: the tip's path from pressurisation to the plate
//! for the centre design of sweeps/seed001-bbd.toml (BT 2.25 mm, CS 64 mm^2, TT 4 mm), with
//! the rod drawn at rest, at a third and two thirds of the time to impact and at impact, and
//! the plate's face. Writes docs/img/seed001-trajectory.png and .svg and prints the run.
//! Run: `cargo run --release --example seed001_trajectory`.

use softsweep::model::Model;
use softsweep::models::spiral::rod::simulate;
use softsweep::models::spiral::SpiralModel;
use softsweep::output::figure::{save, FigureFormat, LinePlot, Series};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let file = "sweeps/seed001-bbd.toml";
    let (model, _) = SpiralModel::parse(&std::fs::read_to_string(file)?, file, "seed001-bbd")?;
    let mut p = model.base().clone();
    for (k, v) in [("BT", 2.25), ("CS", 64.0), ("TT", 4.0)] {
        let key = model.parse_key(k)?;
        model.set(&mut p, key, v);
    }
    model.validate(&p).map_err(|e| format!("{e:?}"))?;
    let case = model.resolve(&p);
    let ic = case.impact.as_ref().ok_or("an impact scene")?;
    let rod = ic.rod.as_ref().ok_or("the rest rod is too curved")?;
    let mut tip: (Vec<f64>, Vec<f64>) = (vec![], vec![]);
    let mut frames: Vec<(f64, Vec<[f64; 2]>)> = vec![(0.0, rod.rest_nodes())];
    let mut obs = |t: f64, _p: f64, x: &[[f64; 2]], _v: &[[f64; 2]]| {
        tip.0.push(x[x.len() - 1][0]);
        tip.1.push(x[x.len() - 1][1]);
        frames.push((t, x.to_vec()));
    };
    let r = simulate::<f64>(rod, &ic.drive, None, Some(&mut obs));
    let t_hit = r.time;
    println!("status {:?}: time to impact {:.2} ms ({:.2} Hz), peak force {:.2} N, tip speed {:.2} m/s, first touch at s/S = {:.3}, {} steps", r.status, r.time * ic.time_unit * 1e3, 1.0 / (r.time * ic.time_unit), r.peak_force * ic.force_unit, r.tip_speed * ic.speed_unit, r.contact_arc, r.steps);
    // The rod at 0, 1/3, 2/3 and 1 of the time to impact.
    let pick = |f: f64| frames.iter().min_by(|a, b| (a.0 - f * t_hit).abs().total_cmp(&(b.0 - f * t_hit).abs())).map(|x| x.1.clone()).unwrap_or_default();
    let shapes: Vec<(String, Vec<f64>, Vec<f64>)> = [(0.0, "rest"), (1.0 / 3.0, "t/3"), (2.0 / 3.0, "2t/3"), (1.0, "impact")]
        .iter()
        .map(|&(f, name)| {
            let x = pick(f);
            let ms = f * t_hit * ic.time_unit * 1e3;
            (format!("{name} {ms:.0} ms"), x.iter().map(|q| q[0]).collect(), x.iter().map(|q| q[1]).collect())
        })
        .collect();
    let pl = ic.drive.plate.ok_or("a plate")?;
    let (tx, ty) = (-pl.normal.1 * pl.half_width, pl.normal.0 * pl.half_width);
    let face = (vec![pl.point.0 - tx, pl.point.0 + tx], vec![pl.point.1 - ty, pl.point.1 + ty]);
    let mut series = vec![Series { label: "tip path".into(), x: &tip.0, y: &tip.1 }];
    series.extend(shapes.iter().map(|(l, x, y)| Series { label: l.clone(), x, y }));
    series.push(Series { label: "plate".into(), x: &face.0, y: &face.1 });
    let lp = LinePlot {
        series,
        hlines: vec![],
        vlines: vec![],
        x_label: "x along the base tangent (mm)".into(),
        y_label: "y (mm)".into(),
        title: "seed 001: tip path to the plate".into(),
        points: vec![],
        points_label: String::new(),
        marks: vec![],
    };
    std::fs::create_dir_all("docs/img")?;
    save(&lp, std::path::Path::new("docs/img"), "seed001-trajectory", &FigureFormat::ALL)?;
    println!("wrote docs/img/seed001-trajectory.png and .svg");
    Ok(())
}
