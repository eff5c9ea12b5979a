//! results.csv: one row per case, in case order (row-major over the axes, last axis fastest).
//!
//! Columns: `case`, `i_<key>` (0-based index along each axis), one per swept key (named as
//! written in the scene), `k1..kN` (effective
//! valve coefficients), `j_vol, v_fwd, v_rev, t_b, t_c, t_e, t_f`, `v<i>_min, v<i>_max` per
//! actuator, with a `[locomotion]` section `locomotion_fwd_mm, locomotion_rev_mm,
//! locomotion_mm, locomotion_status`, then `nonmonotone, cycles, status, message`, and with `output.work = true` the work
//! counters `steps, rejected, rhs_evals, jac_evals`, and with `output.error_estimate = true`
//! (or `--error-estimate`) the per-case accuracy estimate `j_vol_err, t_err` (empty where
//! there is none; the message says why).

use super::{fmt_f64, fmt_opt};
use crate::scene::Scene;
use crate::sim::{ErrorEstimate, Outcome};
use std::io::Write;

/// Header row of results.csv for a scene.
pub fn header(scene: &Scene) -> Vec<String> {
    let n = scene.base.n();
    let mut h = vec!["case".to_string()];
    h.extend(scene.axes.iter().map(|a| format!("i_{}", a.name)));
    h.extend(scene.axes.iter().map(|a| a.name.clone()));
    h.extend((1..=n).map(|i| format!("k{i}")));
    h.extend(["j_vol", "v_fwd", "v_rev", "t_b", "t_c", "t_e", "t_f"].map(String::from));
    for i in 1..=n {
        h.push(format!("v{i}_min"));
        h.push(format!("v{i}_max"));
    }
    if scene.base.locomotion.is_some() {
        h.extend(["locomotion_fwd_mm", "locomotion_rev_mm", "locomotion_mm", "locomotion_status"].map(String::from));
    }
    h.extend(["nonmonotone", "cycles", "status", "message"].map(String::from));
    if scene.output.work {
        h.extend(["steps", "rejected", "rhs_evals", "jac_evals"].map(String::from));
    }
    if scene.output.error_estimate {
        h.extend(["j_vol_err", "t_err"].map(String::from));
    }
    h
}

/// One data row.
pub fn row(scene: &Scene, idx: usize, o: &Outcome, est: Option<&ErrorEstimate>) -> Vec<String> {
    let p = scene.params(idx);
    let mut r = vec![idx.to_string()];
    r.extend(scene.indices(idx).into_iter().map(|i| i.to_string()));
    r.extend(scene.values(idx).into_iter().map(fmt_f64));
    r.extend((0..p.n()).map(|i| fmt_f64(p.k(i))));
    r.extend([o.j_vol, o.v_fwd, o.v_rev].map(fmt_f64));
    r.extend([o.t_b, o.t_c, o.t_e, o.t_f].map(fmt_opt));
    for i in 0..p.n() {
        r.push(fmt_f64(o.v_min[i]));
        r.push(fmt_f64(o.v_max[i]));
    }
    if scene.base.locomotion.is_some() {
        let m = o.locomotion_or_failed();
        r.extend([m.fwd_mm, m.rev_mm, m.mm].map(fmt_f64));
        r.push(m.status.as_str().into());
    }
    r.push(if o.nonmonotone { "1" } else { "0" }.into());
    r.push(o.cycles.to_string());
    r.push(o.status.as_str().into());
    let note = est.map(|e| e.note.as_str()).unwrap_or("");
    r.push(match (o.message.is_empty(), note.is_empty()) {
        (_, true) => o.message.clone(),
        (true, false) => note.to_string(),
        (false, false) => format!("{}; {note}", o.message),
    });
    if scene.output.work {
        r.extend([o.stats.steps, o.stats.rejected, o.stats.rhs_evals, o.stats.jac_evals].map(|v| v.to_string()));
    }
    if scene.output.error_estimate {
        r.push(fmt_opt(est.and_then(|e| e.j_vol_err)));
        r.push(fmt_opt(est.and_then(|e| e.t_err)));
    }
    r
}

/// Write results.csv rows to `w`.
/// `est`, when the scene asks for the accuracy estimate, has one entry per case.
pub fn write(w: &mut dyn Write, scene: &Scene, outcomes: &[Outcome], est: Option<&[ErrorEstimate]>) -> std::io::Result<()> {
    let mut cw = csv::Writer::from_writer(w);
    cw.write_record(header(scene))?;
    for (i, o) in outcomes.iter().enumerate() {
        cw.write_record(row(scene, i, o, est.map(|e| &e[i])))?;
    }
    cw.flush()?;
    Ok(())
}
