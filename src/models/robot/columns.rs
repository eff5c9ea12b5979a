//! The robot's results columns, after `case` and the `i_<key>` axis indices: one per swept key
//! (named as written in the scene), `k1..kN` (effective valve coefficients, m^3 Pa^-1/2 s^-1),
//! `j_vol, v_fwd, v_rev` (eq. 24, 22, 23), `t_b, t_c, t_e, t_f` (s, empty when not found),
//! `v<i>_min, v<i>_max` per actuator, with a `[locomotion]` section `locomotion_fwd_mm,
//! locomotion_rev_mm, locomotion_mm, locomotion_status`, then `nonmonotone, cycles, status,
//! message`, with `output.work = true` the work counters `steps, rejected, rhs_evals,
//! jac_evals`, and with `output.error_estimate = true` (or `--error-estimate`) the per-case
//! accuracy estimate `j_vol_err, t_err` (empty where there is none; the message says why).

use super::scene::Params;
use super::schema::OutputSpec;
use super::sim::Outcome;
use super::Key;
use crate::output::table::{Cell, Column, Kind};
use crate::scene::Space;

/// The columns for a scene with `n` segments.
pub fn columns(space: &Space<Key>, base: &Params, out: &OutputSpec) -> Vec<Column> {
    let n = base.n();
    let mut h: Vec<Column> = space.swept().iter().map(|(name, _)| Column::new(*name, Kind::Float, true)).collect();
    h.extend((1..=n).map(|i| Column::new(format!("k{i}"), Kind::Float, true)));
    for c in ["j_vol", "v_fwd", "v_rev", "t_b", "t_c", "t_e", "t_f"] {
        h.push(Column::new(c, Kind::Float, true));
    }
    for i in 1..=n {
        h.push(Column::new(format!("v{i}_min"), Kind::Float, false));
        h.push(Column::new(format!("v{i}_max"), Kind::Float, false));
    }
    if base.locomotion.is_some() {
        for c in ["locomotion_fwd_mm", "locomotion_rev_mm", "locomotion_mm"] {
            h.push(Column::new(c, Kind::Float, true));
        }
        h.push(Column::new("locomotion_status", Kind::Text, true));
    }
    h.push(Column::new("nonmonotone", Kind::Int, false));
    h.push(Column::new("cycles", Kind::Int, true));
    h.push(Column::new("status", Kind::Text, true));
    h.push(Column::new("message", Kind::Text, false));
    if out.work {
        for c in ["steps", "rejected", "rhs_evals", "jac_evals"] {
            h.push(Column::new(c, Kind::Int, false));
        }
    }
    if out.error_estimate {
        h.push(Column::new("j_vol_err", Kind::Float, false));
        h.push(Column::new("t_err", Kind::Float, false));
    }
    h
}

/// The cells of one case with values `p` (swept values `values`) and outcome `o`.
pub fn row(values: &[f64], p: &Params, o: &Outcome, out: &OutputSpec, r: &mut Vec<Cell>) {
    r.extend(values.iter().map(|v| Cell::Float(*v)));
    r.extend((0..p.n()).map(|i| Cell::Float(p.k(i))));
    r.extend([o.j_vol, o.v_fwd, o.v_rev].map(Cell::Float));
    r.extend([o.t_b, o.t_c, o.t_e, o.t_f].map(Cell::opt));
    for i in 0..p.n() {
        r.push(Cell::Float(o.v_min[i]));
        r.push(Cell::Float(o.v_max[i]));
    }
    if p.locomotion.is_some() {
        let m = o.locomotion_or_failed();
        r.extend([m.fwd_mm, m.rev_mm, m.mm].map(Cell::Float));
        r.push(Cell::Str(m.status.as_str()));
    }
    r.push(Cell::Int(o.nonmonotone as i64));
    r.push(Cell::Int(o.cycles as i64));
    r.push(Cell::Str(o.status.as_str()));
    let note = o.estimate.as_ref().map(|e| e.note.as_str()).unwrap_or("");
    r.push(Cell::Text(match (o.message.is_empty(), note.is_empty()) {
        (_, true) => o.message.clone(),
        (true, false) => note.to_string(),
        (false, false) => format!("{}; {note}", o.message),
    }));
    if out.work {
        r.extend([o.stats.steps, o.stats.rejected, o.stats.rhs_evals, o.stats.jac_evals].map(|v| Cell::Int(v as i64)));
    }
    if out.error_estimate {
        r.push(Cell::opt(o.estimate.as_ref().and_then(|e| e.j_vol_err)));
        r.push(Cell::opt(o.estimate.as_ref().and_then(|e| e.t_err)));
    }
}
