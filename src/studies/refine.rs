//! Refinement of a sweep of any model: find the optimum of the scene's grid (its axes are the
//! fine grid) without evaluating every case.
//!
//! A multi-level grid over the axis indices. Level 0 evaluates a coarse grid: every S_d-th
//! index of axis d (S_d a power of two leaving about `coarse` points per axis) and the last
//! index. Each next level halves the strides and evaluates, around each of the `keep` best
//! cases so far, the points of the new stride within one old stride (5 per axis), skipping
//! cases already evaluated. At stride 1 a polish step evaluates the 3^D neighbours of the best
//! case until the best is a local optimum of the fine grid. Cases are evaluated a level at a
//! time in one batch on the chosen backend, and each keeps its flat index in the scene's sweep,
//! so the refined optimum is the same case `softsweep run` would report when the landscape is
//! unimodal at the coarse scale (a narrow peak between coarse points can be missed; `keep`
//! and `coarse` trade evaluations against that risk).

use crate::backend::Backend;
use crate::error::Error;
use crate::model::{Cases, Model, Sense};
use crate::sweep::Sweep;
use std::collections::BTreeMap;

/// Options of a refinement.
#[derive(Debug, Clone)]
pub struct RefineOptions {
    /// About this many points per axis on the coarse grid (at least 2).
    pub coarse: usize,
    /// Cases refined around at each level.
    pub keep: usize,
    /// Metric optimised (a metric of the model, e.g. j_vol or locomotion_mm; default: the
    /// model's objective).
    pub metric: Option<String>,
    /// Minimise instead of maximise (default: the objective's direction for its metric, else
    /// maximise).
    pub minimize: Option<bool>,
}

/// One level of a refinement.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Level {
    /// Stride per axis (in fine-grid cells); the polish level has stride 1.
    pub stride: Vec<usize>,
    /// New cases evaluated at this level.
    pub evaluated: usize,
    /// Best case after this level.
    pub best_case: usize,
    /// Its metric.
    pub best: f64,
}

/// The result of a refinement.
#[derive(Debug, Clone)]
pub struct Refined<O> {
    /// The metric optimised.
    pub metric: String,
    /// Its direction.
    pub sense: Sense,
    /// Best case (flat index of the scene's sweep).
    pub best_case: usize,
    /// Its metric.
    pub best: f64,
    /// Cases evaluated in all.
    pub evaluations: usize,
    /// Cases of the fine grid.
    pub fine_cases: usize,
    /// Levels, coarse first, the polish steps last.
    pub levels: Vec<Level>,
    /// Every evaluated case: (flat case, level, outcome), in evaluation order.
    pub evaluated: Vec<(usize, usize, O)>,
}

/// Flat index of axis indices `ix` (last axis fastest, as [`crate::scene::Space::indices`]).
fn flat(sizes: &[usize], ix: &[usize]) -> usize {
    ix.iter().zip(sizes).fold(0, |acc, (i, n)| acc * n + i)
}

/// Every combination of one index per axis (last axis fastest).
fn cartesian(axes: &[Vec<usize>]) -> Vec<Vec<usize>> {
    axes.iter().fold(vec![vec![]], |acc, axis| {
        acc.into_iter().flat_map(|p: Vec<usize>| axis.iter().map(move |&i| [p.clone(), vec![i]].concat())).collect()
    })
}

/// Coarse stride of an axis of `n` values for about `points` points: a power of two.
pub fn coarse_stride(n: usize, points: usize) -> usize {
    let cells = n.saturating_sub(1);
    let want = points.max(2) - 1;
    let mut s = 1;
    while cells / (2 * s) >= want {
        s *= 2;
    }
    s
}

/// Refine the scene's sweep to its optimum of the metric.
pub fn refine<M: Model>(scene: &Sweep<M>, opt: &RefineOptions, backend: &Backend) -> Result<Refined<M::Outcome>, Error> {
    let bad = |arg: String, message: String| Err(Error::Override { arg, message });
    let obj = scene.model.objective();
    let metric = opt.metric.clone().unwrap_or_else(|| obj.metric.clone());
    if let Err(m) = scene.model.check_metric(&metric) {
        return bad(format!("--metric {metric}"), m);
    }
    let sense = match opt.minimize {
        Some(true) => Sense::Minimize,
        Some(false) => Sense::Maximize,
        None if metric == obj.metric => obj.sense,
        None => Sense::Maximize,
    };
    if opt.coarse < 2 || opt.keep == 0 {
        return bad(format!("--coarse {} --keep {}", opt.coarse, opt.keep), "expected coarse >= 2 points per axis and keep >= 1".into());
    }
    if scene.space.axes.is_empty() {
        let what = if scene.space.design.is_some() { "its sweep is a design, not a grid (refine walks a grid; fit the design with softsweep rsm)" } else { "the scene has no sweep axes to refine" };
        return bad("refine".into(), format!("{}: {what}", scene.env.source));
    }
    let sizes: Vec<usize> = scene.space.axes.iter().map(|a| a.values.len()).collect();
    let d = sizes.len();
    let mut stride: Vec<usize> = sizes.iter().map(|&n| coarse_stride(n, opt.coarse)).collect();
    let mut seen: BTreeMap<usize, f64> = BTreeMap::new();
    let mut evaluated = vec![];
    let mut levels = vec![];
    // Scores are the metric with larger better (its negative when minimising).
    let value = |o: &M::Outcome| {
        let v = scene.model.metric(o, &metric);
        if !v.is_finite() {
            f64::NEG_INFINITY
        } else if sense == Sense::Minimize {
            -v
        } else {
            v
        }
    };
    // Evaluate the cases of `want` not seen yet, as one batch; record a level.
    let raw = |v: f64| if sense == Sense::Minimize { -v } else { v };
    #[allow(clippy::type_complexity)]
    let run = |want: Vec<usize>, stride: &[usize], seen: &mut BTreeMap<usize, f64>, evaluated: &mut Vec<(usize, usize, M::Outcome)>, levels: &mut Vec<Level>| -> Result<usize, Error> {
        let mut new: Vec<usize> = want.into_iter().filter(|c| !seen.contains_key(c)).collect();
        new.sort_unstable();
        new.dedup();
        let out = scene.model.evaluate(&scene.space, Cases::List(&new), &backend.eval(&|_| {}))?;
        let level = levels.len();
        for (&c, o) in new.iter().zip(out) {
            seen.insert(c, value(&o));
            evaluated.push((c, level, o));
        }
        let (best_case, best) = best_of(seen);
        levels.push(Level { stride: stride.to_vec(), evaluated: new.len(), best_case, best: raw(best) });
        Ok(new.len())
    };
    // Level 0: the coarse grid (every stride-th index and the last one).
    let axis_points = |n: usize, s: usize| -> Vec<usize> {
        let mut v: Vec<usize> = (0..n).step_by(s).collect();
        if *v.last().unwrap() != n - 1 {
            v.push(n - 1);
        }
        v
    };
    let grid = cartesian(&sizes.iter().zip(&stride).map(|(&n, &s)| axis_points(n, s)).collect::<Vec<_>>());
    run(grid.iter().map(|ix| flat(&sizes, ix)).collect(), &stride, &mut seen, &mut evaluated, &mut levels)?;
    // Around the `keep` best cases: offsets in -span..=span by `step` per axis.
    let around = |centres: &[usize], span: &[usize], step: &[usize]| -> Vec<usize> {
        let mut out = vec![];
        for &c in centres {
            let ix = scene.space.indices(c);
            let axes: Vec<Vec<usize>> = (0..d)
                .map(|k| {
                    let (centre, sp) = (ix[k] as isize, span[k] as isize);
                    (-sp..=sp).step_by(step[k].max(1)).map(|o| centre + o).filter(|&i| i >= 0 && (i as usize) < sizes[k]).map(|i| i as usize).collect()
                })
                .collect();
            out.extend(cartesian(&axes).iter().map(|p| flat(&sizes, p)));
        }
        out
    };
    while stride.iter().any(|&s| s > 1) {
        let prev = stride.clone();
        stride = stride.iter().map(|&s| (s / 2).max(1)).collect();
        let centres = top(&seen, opt.keep);
        run(around(&centres, &prev, &stride), &stride, &mut seen, &mut evaluated, &mut levels)?;
    }
    // Polish: the neighbours of the best until it is a local optimum of the fine grid.
    let ones = vec![1; d];
    loop {
        let (b, _) = best_of(&seen);
        let n = run(around(&[b], &ones, &ones), &ones, &mut seen, &mut evaluated, &mut levels)?;
        if n == 0 || best_of(&seen).0 == b {
            if n == 0 {
                levels.pop();
            }
            break;
        }
    }
    let (best_case, best) = best_of(&seen);
    Ok(Refined { metric, sense, best_case, best: raw(best), evaluations: seen.len(), fine_cases: scene.count(), levels, evaluated })
}

/// Best case so far (largest metric; ties to the lower case index, as the sweep's summary).
fn best_of(seen: &BTreeMap<usize, f64>) -> (usize, f64) {
    let mut best = (usize::MAX, f64::NEG_INFINITY);
    for (&c, &v) in seen {
        if best.0 == usize::MAX || v > best.1 {
            best = (c, v);
        }
    }
    best
}

/// The `k` best cases so far (finite metrics only; the best case whatever its value).
fn top(seen: &BTreeMap<usize, f64>, k: usize) -> Vec<usize> {
    let mut v: Vec<(usize, f64)> = seen.iter().map(|(&c, &x)| (c, x)).filter(|(_, x)| x.is_finite()).collect();
    v.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    let mut out: Vec<usize> = v.into_iter().take(k).map(|(c, _)| c).collect();
    if out.is_empty() {
        out.push(best_of(seen).0);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coarse_strides_are_powers_of_two_leaving_enough_points() {
        assert_eq!(coarse_stride(1, 9), 1);
        assert_eq!(coarse_stride(9, 9), 1);
        assert_eq!(coarse_stride(17, 9), 2);
        assert_eq!(coarse_stride(118, 9), 8);
        for n in 2..300 {
            let s = coarse_stride(n, 9);
            assert!(s.is_power_of_two());
            assert!((n - 1) / s + 1 >= 9.min(n), "{n}: {s}");
        }
    }

    #[test]
    fn cartesian_runs_the_last_axis_fastest() {
        assert_eq!(cartesian(&[vec![0, 1], vec![5, 6, 7]]), vec![vec![0, 5], vec![0, 6], vec![0, 7], vec![1, 5], vec![1, 6], vec![1, 7]]);
        assert_eq!(cartesian(&[vec![3], vec![]]), Vec::<Vec<usize>>::new());
    }

    #[test]
    fn flat_inverts_indices() {
        assert_eq!(flat(&[118, 118], &[25, 3]), 25 * 118 + 3);
        assert_eq!(flat(&[2, 3, 4], &[1, 2, 3]), 23);
    }
}

/// Write refine.csv (every evaluated case as results.csv writes it, with its level) and
/// refine.json into `dir`; returns refine.json's content.
pub fn write<M: Model>(scene: &Sweep<M>, opt: &RefineOptions, r: &Refined<M::Outcome>, backend: &Backend, dir: &std::path::Path) -> Result<serde_json::Value, Error> {
    use crate::output::atomic::{write_atomic, write_json_atomic};
    std::fs::create_dir_all(dir).map_err(|source| Error::Output { path: dir.to_path_buf(), source })?;
    write_atomic(&dir.join("refine.csv"), |w| {
        let mut cw = csv::Writer::from_writer(w);
        let mut h: Vec<String> = scene.header().into_iter().map(|c| c.name).collect();
        h.push("level".into());
        cw.write_record(&h)?;
        for (c, level, o) in &r.evaluated {
            let mut row: Vec<String> = scene.row(*c, o).iter().map(|x| x.text().into_owned()).collect();
            row.push(level.to_string());
            cw.write_record(&row)?;
        }
        cw.flush()
    })?;
    let best = r.evaluated.iter().find(|(c, _, _)| *c == r.best_case).map(|(c, _, o)| scene.row_json(&scene.row(*c, o)));
    let js = serde_json::json!({
        "tool": "softsweep",
        "version": env!("CARGO_PKG_VERSION"),
        "model": M::NAME,
        "scene": { "name": scene.env.name, "source": scene.env.source, "sha256": scene.env.hash },
        "metric": r.metric,
        "sense": r.sense,
        "coarse": opt.coarse,
        "keep": opt.keep,
        "backend": backend.name(),
        "precision": backend.precision.as_str(),
        "fine_cases": r.fine_cases,
        "evaluations": r.evaluations,
        "fraction_of_fine_grid": r.evaluations as f64 / r.fine_cases as f64,
        "levels": r.levels,
        "best": best,
        "files": ["refine.csv", "refine.json"],
    });
    write_json_atomic(&dir.join("refine.json"), &js)?;
    Ok(js)
}
