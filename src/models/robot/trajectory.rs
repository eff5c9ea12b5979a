//! One case's trajectory (`softsweep simulate`): time, input, V_i, P_i and q_i over the
//! evaluated steady cycle (or every cycle from rest) to trajectory.csv, and the volumes with
//! the events and the contact and anchoring volumes marked to trajectory.png and .svg (as seed 000
//! Fig. 12).

use super::scene::Params;
use super::sim::{run_record, Outcome, Record, Sample};
use crate::error::Error;
use crate::model::Precision;
use crate::output::figure::{self as plot, FigureFormat};
use crate::output::{atomic::write_atomic, fmt_f64};
use std::path::{Path, PathBuf};

/// Integrate the case `p` (validated) and record `samples` samples per cycle.
pub fn record(p: &Params, precision: Precision, samples: usize, all_cycles: bool) -> (Outcome, Vec<Sample>) {
    let case = p.resolve();
    let record = if all_cycles { Record::AllCycles { samples } } else { Record::SteadyCycle { samples } };
    run_record(&case.robot, &case.events, &case.solver, precision, record)
}

/// Write trajectory.csv, trajectory.png and trajectory.svg into `dir`; returns the CSV's path.
pub fn write(dir: &Path, scene_name: &str, p: &Params, o: &Outcome, samples: &[Sample], all_cycles: bool) -> Result<PathBuf, Error> {
    let n = p.n();
    std::fs::create_dir_all(dir).map_err(|source| Error::Output { path: dir.to_path_buf(), source })?;
    let path = dir.join("trajectory.csv");
    write_atomic(&path, |w| {
        let mut cw = csv::Writer::from_writer(w);
        let mut h = vec!["t".to_string(), "u".to_string()];
        h.extend((1..=n).map(|i| format!("v{i}")));
        h.extend((1..=n).map(|i| format!("p{i}")));
        h.extend((1..=n).map(|i| format!("q{i}")));
        cw.write_record(&h)?;
        for s in samples {
            let mut r = vec![fmt_f64(s.t), fmt_f64(s.u)];
            r.extend(s.v.iter().map(|v| fmt_f64(*v)));
            r.extend(s.p.iter().map(|v| fmt_f64(*v)));
            r.extend(s.q.iter().map(|v| fmt_f64(*v)));
            cw.write_record(&r)?;
        }
        cw.flush()
    })?;
    let t: Vec<f64> = samples.iter().map(|s| s.t).collect();
    let vs: Vec<Vec<f64>> = (0..n).map(|i| samples.iter().map(|s| s.v[i]).collect()).collect();
    // Legend labels: the accumulator's name up to any parenthesis ("Act 1 (front spiral)" -> "Act 1").
    let names: Vec<String> = p.accumulators.iter().map(|a| a.name.split(" (").next().unwrap_or(&a.name).to_string()).collect();
    let mut vlines = vec![];
    for (label, v) in [("t_B", o.t_b), ("t_C", o.t_c), ("t_E", o.t_e), ("t_F", o.t_f)] {
        if let Some(v) = v {
            vlines.push((v, label.to_string()));
        }
    }
    let lp = plot::LinePlot {
        series: (0..n).map(|i| plot::Series { label: names[i].clone(), x: &t, y: &vs[i] }).collect(),
        hlines: vec![(p.contact, format!("V_c {}", p.contact)), (p.anchor, format!("V_a {}", p.anchor))],
        vlines,
        x_label: if all_cycles { "t (s)".into() } else { "t in the steady cycle (s)".into() },
        y_label: "V (volume coefficient)".into(),
        title: format!("{scene_name}: J_vol {:.4}, {}", o.j_vol, o.status.as_str()),
        points: vec![],
        points_label: String::new(),
        marks: vec![],
    };
    plot::save(&lp, dir, "trajectory", &FigureFormat::ALL)?;
    Ok(path)
}
