//! Outputs of `softsweep bench`: bench.csv (one row per configuration), bench.md (the same as
//! a markdown table, with the machine, the reference and the peers), work-precision.png and .svg
//! (log-log: max |dJ_vol| against wall time per case, one line per method / precision /
//! backend) and, with --peers, peers.csv.

use crate::output::atomic::write_atomic;
use crate::output::fmt_f64;
use super::BenchReport;
use crate::error::Error;
use std::io::Write;
use std::path::Path;

/// Header of bench.csv.
pub const HEADER: [&str; 18] = [
    "kind", "family", "method", "setting", "precision", "backend", "cases", "threads", "wall_s", "kernel_s", "s_per_case", "steps_per_case", "max_dj", "median_dj",
    "max_dt", "median_dt", "status_differ", "failed",
];

fn sci(v: f64) -> String {
    if v.is_nan() {
        "-".into()
    } else {
        format!("{v:.2e}")
    }
}

/// Write bench.csv, bench.md, work-precision.png and .svg (and peers.csv) into `dir`.
pub fn write_all(dir: &Path, r: &BenchReport, adapter: Option<&str>) -> Result<Vec<String>, Error> {
    std::fs::create_dir_all(dir).map_err(|source| Error::Output { path: dir.to_path_buf(), source })?;
    write_atomic(&dir.join("bench.csv"), |w| {
        let mut cw = csv::Writer::from_writer(w);
        cw.write_record(HEADER)?;
        for row in &r.rows {
            let e = &row.err;
            cw.write_record([
                row.kind.clone(),
                row.family.clone(),
                row.method.clone(),
                row.setting.clone(),
                row.precision.clone(),
                row.backend.clone(),
                row.cases.to_string(),
                row.threads.to_string(),
                fmt_f64(row.wall_s),
                row.kernel_s.map(fmt_f64).unwrap_or_default(),
                fmt_f64(row.s_per_case),
                fmt_f64(row.steps_per_case),
                fmt_f64(e.max_dj),
                fmt_f64(e.median_dj),
                fmt_f64(e.max_dt),
                fmt_f64(e.median_dt),
                fmt_f64(e.status_differ),
                e.failed.to_string(),
            ])?;
        }
        cw.flush()
    })?;
    let mut files = vec!["bench.csv".to_string(), "bench.md".to_string(), "work-precision.png".to_string(), "work-precision.svg".to_string()];
    write_atomic(&dir.join("bench.md"), |w| markdown(w, r, adapter))?;
    // Work-precision diagram: one series per family, points in ladder order.
    let mut fams: Vec<String> = vec![];
    for row in &r.rows {
        if !fams.contains(&row.family) {
            fams.push(row.family.clone());
        }
    }
    let data: Vec<(String, Vec<f64>, Vec<f64>)> = fams
        .iter()
        .map(|f| {
            let rows: Vec<_> = r.rows.iter().filter(|x| &x.family == f).collect();
            // Exact agreement (error 0) cannot be drawn on a log axis: drawn at 1e-16.
            (f.clone(), rows.iter().map(|x| if x.err.max_dj == 0.0 { 1e-16 } else { x.err.max_dj }).collect(), rows.iter().map(|x| x.s_per_case).collect())
        })
        .collect();
    use crate::output::figure;
    let plot = figure::LogLogPlot {
        series: data.iter().map(|(l, x, y)| figure::Series { label: l.clone(), x, y }).collect(),
        x_label: "max |ΔJ_vol| against the reference".into(),
        y_label: "wall time per case (s)".into(),
        title: format!("work-precision: {}, {} cases", r.name, r.sample.len()),
    };
    figure::save(&plot, dir, "work-precision", &figure::FigureFormat::ALL)?;
    if !r.peers.is_empty() {
        write_atomic(&dir.join("peers.csv"), |w| {
            let mut cw = csv::Writer::from_writer(w);
            cw.write_record(["peer", "cases", "peer_s_per_case", "softsweep_s_per_case", "softsweep_1t_s_per_case", "ratio", "ratio_per_core", "peer_max_dj", "softsweep_max_dj"])?;
            for p in &r.peers {
                cw.write_record([
                    p.peer.clone(),
                    p.cases.to_string(),
                    fmt_f64(p.peer_s_per_case),
                    fmt_f64(p.softsweep_s_per_case),
                    fmt_f64(p.softsweep_1t_s_per_case),
                    fmt_f64(p.ratio),
                    fmt_f64(p.ratio_per_core),
                    p.peer_max_dj.map(fmt_f64).unwrap_or_default(),
                    fmt_f64(p.softsweep_max_dj),
                ])?;
            }
            cw.flush()
        })?;
        files.push("peers.csv".into());
    }
    Ok(files)
}

fn markdown(w: &mut dyn Write, r: &BenchReport, adapter: Option<&str>) -> std::io::Result<()> {
    writeln!(w, "# softsweep bench: {}\n", r.scene)?;
    writeln!(w, "Machine: {}{}. softsweep {}.", r.machine, adapter.map(|a| format!("; GPU adapter {a}")).unwrap_or_default(), env!("CARGO_PKG_VERSION"))?;
    writeln!(
        w,
        "{} cases (stratified by status and J_vol > 0, evenly spread in J_vol within each stratum). Reference: rodas4 f64, rtol 1e-11, steady_tol 1e-10 ({:.2} s); its own uncertainty (max |dJ| against rtol 1e-10): {}.\n",
        r.sample.len(),
        r.reference_s,
        sci(r.reference_dj)
    )?;
    writeln!(w, "Adaptive settings use atol = rtol / 100 and steady_tol = rtol / 5. Kind `model`: the laminar law at the default setting, so its error is the model change. Rows with `p_t` run on the laminar law and include that change (about 2e-7 at 0.1 Pa).\n")?;
    writeln!(w, "| kind | method / precision / backend | setting | wall (s) | s per case | steps per case | max \\|dJ\\| | median \\|dJ\\| (J != 0) | max \\|dt\\| (s) | statuses differ | failed |")?;
    writeln!(w, "| --- | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")?;
    for row in &r.rows {
        let e = &row.err;
        writeln!(
            w,
            "| {} | {} | {} | {:.4}{} | {} | {:.0} | {} | {} | {} | {:.1} % | {} |",
            row.kind,
            row.family,
            row.setting,
            row.wall_s,
            row.kernel_s.map(|k| format!(" (kernel {k:.4})")).unwrap_or_default(),
            sci(row.s_per_case),
            row.steps_per_case,
            sci(e.max_dj),
            sci(e.median_dj),
            sci(e.max_dt),
            100.0 * e.status_differ,
            e.failed
        )?;
    }
    if !r.peers.is_empty() {
        writeln!(w, "\n## Peers (same cases of the default scene, same run)\n")?;
        writeln!(w, "| peer | cases | peer s per case | softsweep s per case (all threads / 1 thread) | ratio (per core) | peer max \\|dJ\\| | softsweep max \\|dJ\\| |")?;
        writeln!(w, "| --- | ---: | ---: | ---: | ---: | ---: | ---: |")?;
        for p in &r.peers {
            writeln!(
                w,
                "| {} | {} | {} | {} / {} | {:.0}x ({:.0}x) | {} | {} |",
                p.peer,
                p.cases,
                sci(p.peer_s_per_case),
                sci(p.softsweep_s_per_case),
                sci(p.softsweep_1t_s_per_case),
                p.ratio,
                p.ratio_per_core,
                p.peer_max_dj.map(sci).unwrap_or_else(|| "not written by the script".into()),
                sci(p.softsweep_max_dj)
            )?;
        }
    }
    if !r.notes.is_empty() {
        writeln!(w, "\nNotes:\n")?;
        for n in &r.notes {
            writeln!(w, "- {n}")?;
        }
    }
    Ok(())
}
