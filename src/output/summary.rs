//! summary.json: what ran, on what, how long, how many cases per status, and the best case.

use crate::scene::Scene;
use crate::sim::{Outcome, Status};
use serde_json::{json, Map, Value};

/// How a sweep was run.
#[derive(Debug, Clone)]
pub struct RunInfo {
    /// "cpu".
    pub backend: String,
    /// "f64" / "f32".
    pub precision: String,
    /// Device or CPU description.
    pub device: String,
    /// Worker threads.
    pub threads: usize,
    /// Wall time of the evaluation in s.
    pub elapsed_s: f64,
    /// Files written besides summary.json.
    pub files: Vec<String>,
}

/// Index of the case with the largest J_vol among cases whose objective is defined
/// (lowest index on ties).
pub fn best_case(outcomes: &[Outcome]) -> Option<usize> {
    let mut best: Option<usize> = None;
    for (i, o) in outcomes.iter().enumerate() {
        if o.status.has_objective() && o.j_vol.is_finite() && best.is_none_or(|b| o.j_vol > outcomes[b].j_vol) {
            best = Some(i);
        }
    }
    best
}

fn num(v: f64) -> Value {
    if v.is_finite() {
        json!(v)
    } else {
        Value::Null
    }
}

/// The best case as a JSON object (swept keys, K, outputs).
pub fn case_json(scene: &Scene, idx: usize, o: &Outcome) -> Value {
    let p = scene.params(idx);
    let mut m = Map::new();
    m.insert("case".into(), json!(idx));
    for (a, v) in scene.axes.iter().zip(scene.values(idx)) {
        m.insert(a.name.clone(), num(v));
    }
    for i in 0..p.n() {
        m.insert(format!("k{}", i + 1), num(p.k(i)));
    }
    m.insert("j_vol".into(), num(o.j_vol));
    m.insert("v_fwd".into(), num(o.v_fwd));
    m.insert("v_rev".into(), num(o.v_rev));
    for (k, v) in [("t_b", o.t_b), ("t_c", o.t_c), ("t_e", o.t_e), ("t_f", o.t_f)] {
        m.insert(k.into(), v.map(num).unwrap_or(Value::Null));
    }
    if let Some(l) = o.locomotion {
        m.insert("locomotion_fwd_mm".into(), num(l.fwd_mm));
        m.insert("locomotion_rev_mm".into(), num(l.rev_mm));
        m.insert("locomotion_mm".into(), num(l.mm));
        m.insert("locomotion_status".into(), json!(l.status.as_str()));
    }
    m.insert("cycles".into(), json!(o.cycles));
    m.insert("status".into(), json!(o.status.as_str()));
    Value::Object(m)
}

/// Build summary.json from outcomes (a run held in memory).
pub fn summary(scene: &Scene, outcomes: &[Outcome], info: &RunInfo) -> Value {
    summary_from(scene, &crate::stream::Aggregate::of(scene, 0, outcomes, None, info.elapsed_s), info)
}

/// Build summary.json from a sweep's aggregate (streamed runs and merges).
pub fn summary_from(scene: &Scene, agg: &crate::stream::Aggregate, info: &RunInfo) -> Value {
    let mut counts = Map::new();
    for (k, s) in Status::ALL.iter().enumerate() {
        if agg.status_counts[k] > 0 {
            counts.insert(s.as_str().into(), json!(agg.status_counts[k]));
        }
    }
    let work = crate::method::Stats { steps: agg.work[0], rejected: agg.work[1], rhs_evals: agg.work[2], jac_evals: agg.work[3] };
    let b = &scene.base;
    let two_d = scene.axes.len() == 2;
    let axes: Vec<Value> = scene
        .axes
        .iter()
        .enumerate()
        .map(|(k, a)| {
            json!({
                "key": a.name, "canonical": a.key.canonical(), "unit": scene.unit_of(&a.key), "count": a.values.len(),
                "role": if two_d { if k == 0 { "rows" } else { "columns" } } else { "axis" },
                "index_column": format!("i_{}", a.name),
                "min": a.values.iter().cloned().fold(f64::INFINITY, f64::min),
                "max": a.values.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
                "log": a.log,
            })
        })
        .collect();
    json!({
        "tool": "softsweep",
        "version": env!("CARGO_PKG_VERSION"),
        "scene": { "name": scene.name, "source": scene.source, "sha256": scene.hash, "description": scene.description },
        "cases": agg.cases,
        "backend": info.backend,
        "precision": info.precision,
        "device": info.device,
        "threads": info.threads,
        "elapsed_s": info.elapsed_s,
        "cases_per_s": if info.elapsed_s > 0.0 { agg.cases as f64 / info.elapsed_s } else { 0.0 },
        "order": "row-major: the first axis varies slowest, the last fastest",
        "axes": axes,
        "solver": {
            "method": b.method, "rtol": b.rtol, "atol": b.atol, "dt": b.dt, "cycles": b.cycles,
            "steady_tol": b.steady_tol, "min_cycles": b.min_cycles, "max_cycles": b.max_cycles, "max_steps": b.max_steps,
        },
        "status_counts": counts,
        "nonmonotone_cases": agg.nonmonotone,
        "work": work,
        "best": agg.best_json.clone().unwrap_or(Value::Null),
        "resolved_scene": scene.base,
        "files": info.files,
    })
}
