//! The seed-002 comparison of docs/MODEL.md ("Tube"): elongation at 60 kPa over the winding
//! angle for the five equal-area channels (sweeps/seed002-winding.toml, both readings of the
//! outer surface) beside the seed's Abaqus values (Tables 1 and 2, and the circle at 9 deg).
//! Writes docs/img/seed002-winding.png and .svg and prints the table of model against FEM.
//! Run: `cargo run --release --example seed002_figure`.

use softsweep::model::{Model, Precision};
use softsweep::models::tube::geometry::{shape_name, Outer};
use softsweep::models::tube::{TubeKey, TubeModel};
use softsweep::output::figure::{save, FigureFormat, LinePlot, Marks, Series};

/// Seed 002 Tables 1 (triangle) and 2 (square): winding angle (deg), elongation (mm).
const FEM: &[(u32, [(f64, f64); 5])] = &[
    (3, [(3.0, 4.04), (6.0, 3.36), (9.0, 5.45), (12.0, 3.41), (15.0, 3.41)]),
    (4, [(3.0, 3.95), (6.0, 4.56), (9.0, 5.65), (12.0, 3.46), (15.0, 3.03)]),
];

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let text = std::fs::read_to_string("sweeps/seed002-winding.toml")?;
    let (mut model, _) = TubeModel::parse(&text, "sweeps/seed002-winding.toml", "seed002-winding")?;
    let elong = |m: &TubeModel, sides: f64, angle: f64| -> f64 {
        let mut p = m.base().clone();
        m.set(&mut p, TubeKey::Sides, sides);
        m.set(&mut p, TubeKey::WindingAngle, angle);
        m.validate(&p).expect("a valid case");
        let o = m.eval(&m.resolve(&p), Precision::F64);
        o.elongation
    };
    let angles: Vec<f64> = (0..=120).map(|i| 3.0 + 0.1 * i as f64).collect();
    let shapes = [3.0, 4.0, 5.0, 6.0, 0.0];
    let curves: Vec<Vec<f64>> = shapes.iter().map(|&n| angles.iter().map(|&a| elong(&model, n, a)).collect()).collect();
    let series = shapes.iter().zip(&curves).map(|(&n, y)| Series { label: format!("{} (model)", shape_name(n as u32)), x: &angles, y }).collect();
    let marks = vec![
        Marks { series: 0, label: "triangle FEM".into(), points: FEM[0].1.to_vec() },
        Marks { series: 1, label: "square FEM".into(), points: FEM[1].1.to_vec() },
        Marks { series: 4, label: "circle FEM".into(), points: vec![(9.0, 4.0)] },
    ];
    let lp = LinePlot {
        series,
        hlines: vec![],
        vlines: vec![],
        x_label: "winding angle from the cross-section (deg)".into(),
        y_label: "elongation at 60 kPa (mm)".into(),
        title: "seed 002: Rivlin tube model vs Abaqus".into(),
        points: vec![],
        points_label: String::new(),
        marks,
    };
    save(&lp, std::path::Path::new("docs/img"), "seed002-winding", &FigureFormat::ALL)?;
    // The table: model under both readings against the FEM, with the ratio.
    let circ = model.clone();
    model.scene.outer = Outer::Offset;
    println!("| shape | winding (deg) | FEM (mm) | model, circumscribed (mm) | ratio | model, offset (mm) | ratio |");
    println!("|---|---|---|---|---|---|---|");
    let mut rows: Vec<(u32, f64, f64)> = FEM.iter().flat_map(|(n, pts)| pts.iter().map(move |&(a, e)| (*n, a, e))).collect();
    rows.push((0, 9.0, 4.0));
    for (n, a, e) in rows {
        let (c, o) = (elong(&circ, n as f64, a), elong(&model, n as f64, a));
        println!("| {} | {a} | {e:.2} | {c:.2} | {:.2} | {o:.2} | {:.2} |", shape_name(n), c / e, o / e);
    }
    Ok(())
}
