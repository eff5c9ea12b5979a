//! Sensitivity and robustness of one robot design: seed 000 tunes its real valves to within
//! 2 % of the simulated K (Sec. III-B); how much does J_vol move under such errors?
//!
//! `softsweep robust` draws valve-coefficient perturbations K_i (1 + d_i) with d_i uniform in
//! [-tol, tol] or normal with standard deviation tol (seeded, reproducible), evaluates all
//! draws in one batch on the chosen backend, and reports the distribution of J_vol (mean,
//! standard deviation, p5, p50, p95, min, max, status counts), of locomotion_mm when the
//! scene has a `[locomotion]` section, and the local sensitivity dJ/dln K_i by central
//! differences at +-1 %.
//!
//! The draws come from splitmix64 and Box-Muller, written here rather than taken from `rand`:
//! `rand`'s seeded generators are not promised to give the same stream across its versions,
//! and a robustness study must give the same draws for the same seed in every softsweep build.

use crate::backend::Backend;
use crate::error::Error;
use crate::model::{Cases, Model};
use crate::models::robot::locomotion::LocoStatus;
use crate::models::robot::sim::{Outcome, Status};
use crate::models::robot::{Case, RobotModel};
use crate::sweep::Sweep;

/// Distribution of the relative K errors.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Distribution {
    /// d uniform in [-tol, tol] (a tuning band, as the seed's 2 %).
    Uniform,
    /// d normal with standard deviation tol.
    Normal,
}

/// Options of a robustness study.
#[derive(Debug, Clone)]
pub struct RobustOptions {
    /// Relative tolerance of every perturbed K (0.02 = 2 %).
    pub tolerance: f64,
    /// Number of draws.
    pub draws: usize,
    /// Distribution.
    pub distribution: Distribution,
    /// Seed.
    pub seed: u64,
    /// Valves perturbed (0-based); empty: all.
    pub valves: Vec<usize>,
}

impl RobustOptions {
    /// Check the options against a scene of `n` valves.
    pub fn check(&self, n: usize) -> Result<(), Error> {
        if let Some(v) = self.valves.iter().find(|v| **v >= n) {
            return Err(Error::Override { arg: format!("--valves {}", v + 1), message: format!("the scene has {n} valves") });
        }
        if !(self.tolerance >= 0.0 && self.tolerance < 1.0) {
            return Err(Error::Override { arg: format!("--tolerance {}", self.tolerance), message: "expected a fraction in [0, 1), e.g. 2% or 0.02".into() });
        }
        Ok(())
    }
}

pub use crate::rng::SplitMix;

/// Summary statistics of J_vol over the draws that have an objective.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SampleStats {
    /// Draws with an objective.
    pub n: usize,
    /// Mean.
    pub mean: f64,
    /// Standard deviation.
    pub std: f64,
    /// 5th percentile (nearest rank).
    pub p5: f64,
    /// Median.
    pub p50: f64,
    /// 95th percentile.
    pub p95: f64,
    /// Smallest.
    pub min: f64,
    /// Largest.
    pub max: f64,
}

/// Statistics of a sample (NaN fields when empty).
pub fn stats(v: &[f64]) -> SampleStats {
    let n = v.len();
    if n == 0 {
        return SampleStats { n, mean: f64::NAN, std: f64::NAN, p5: f64::NAN, p50: f64::NAN, p95: f64::NAN, min: f64::NAN, max: f64::NAN };
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    // Shifted by the smallest value: exact for a constant sample, and less cancellation.
    let mean = s[0] + s.iter().map(|x| x - s[0]).sum::<f64>() / n as f64;
    let var = s.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n.max(2) - 1) as f64;
    let q = |p: f64| s[((p * n as f64).ceil() as usize).clamp(1, n) - 1];
    SampleStats { n, mean, std: var.sqrt(), p5: q(0.05), p50: q(0.5), p95: q(0.95), min: s[0], max: s[n - 1] }
}

/// The result of a robustness study of one case.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Robust {
    /// Nominal J_vol.
    pub nominal: f64,
    /// Nominal status.
    pub nominal_status: Status,
    /// J_vol over the draws.
    pub j_vol: SampleStats,
    /// Nominal locomotion per cycle in mm (when the scene asks for locomotion).
    pub nominal_locomotion_mm: Option<f64>,
    /// locomotion_mm over the draws whose locomotion status is ok.
    pub locomotion_mm: Option<SampleStats>,
    /// Draws per status.
    pub status_counts: std::collections::BTreeMap<String, usize>,
    /// dJ/dln K_i by central differences at +-1 % (NaN where a side has no objective).
    pub sensitivity: Vec<f64>,
    /// The draws' relative K errors (draw x valve) and outcomes.
    #[serde(skip)]
    pub draws: Vec<(Vec<f64>, Outcome)>,
}

/// locomotion_mm over the outcomes whose locomotion status is ok.
fn locomotion_stats<'a>(outcomes: impl Iterator<Item = &'a Outcome>) -> SampleStats {
    stats(&outcomes.filter_map(|o| o.locomotion.filter(|l| l.status == LocoStatus::Ok).map(|l| l.mm)).collect::<Vec<_>>())
}

/// The case with valve coefficients K_i (1 + d_i), or why the draw gives no valve: a normal
/// draw can reach d_i <= -1 (K <= 0) at a wide tolerance, and such a draw is `invalid`.
fn perturbed(case: &Case, d: &[f64]) -> Result<Case, String> {
    let mut c = case.clone();
    for (i, di) in d.iter().enumerate() {
        if !(1.0 + di > 0.0) {
            return Err(format!("the drawn error d{} = {di:.4} makes K{} = K (1 + d) <= 0 (no valve): the draw is invalid", i + 1, i + 1));
        }
        c.robot.k[i] *= 1.0 + di;
    }
    Ok(c)
}

/// Evaluate the valid draws in one batch; an invalid one gets the `invalid` status.
fn evaluate_draws(cases: &[Result<Case, String>], n: usize, backend: &Backend) -> Result<Vec<Outcome>, Error> {
    let ok: Vec<Case> = cases.iter().filter_map(|c| c.as_ref().ok().cloned()).collect();
    let mut got = RobotModel::evaluate_cases(&ok, &backend.eval(&|_| {}))?.into_iter();
    Ok(cases
        .iter()
        .map(|c| match c {
            Ok(_) => got.next().expect("one outcome per valid draw"),
            Err(m) => Outcome::invalid(n, m.clone()),
        })
        .collect())
}

/// Run the study on one resolved case.
pub fn study(case: &Case, opt: &RobustOptions, backend: &Backend) -> Result<Robust, Error> {
    let n = case.robot.n();
    opt.check(n)?;
    let rel = draw_errors(n, opt);
    let mut cases = vec![Ok(case.clone())];
    for d in &rel {
        cases.push(perturbed(case, d));
    }
    // Central differences at +-1 % for every valve.
    let h = 0.01;
    for i in 0..n {
        for s in [1.0 + h, 1.0 - h] {
            let mut c = case.clone();
            c.robot.k[i] *= s;
            cases.push(Ok(c));
        }
    }
    let out = evaluate_draws(&cases, n, backend)?;
    let nominal = &out[0];
    let draws: Vec<(Vec<f64>, Outcome)> = rel.into_iter().zip(out[1..=opt.draws].iter().cloned()).collect();
    let js: Vec<f64> = draws.iter().filter(|(_, o)| o.status.has_objective()).map(|(_, o)| o.j_vol).collect();
    let mut status_counts = std::collections::BTreeMap::new();
    for (_, o) in &draws {
        *status_counts.entry(o.status.as_str().to_string()).or_insert(0) += 1;
    }
    let fd = &out[opt.draws + 1..];
    let sensitivity = (0..n)
        .map(|i| {
            let (p, m) = (&fd[2 * i], &fd[2 * i + 1]);
            if p.status.has_objective() && m.status.has_objective() {
                (p.j_vol - m.j_vol) / ((1.0 + h).ln() - (1.0 - h).ln())
            } else {
                f64::NAN
            }
        })
        .collect();
    let locomotion_mm = case.events.locomotion.map(|_| locomotion_stats(draws.iter().map(|(_, o)| o)));
    Ok(Robust {
        nominal: nominal.j_vol,
        nominal_status: nominal.status,
        j_vol: stats(&js),
        nominal_locomotion_mm: nominal.locomotion.map(|l| l.mm),
        locomotion_mm,
        status_counts,
        sensitivity,
        draws,
    })
}

/// Parse a tolerance: `2%` or `0.02`.
pub fn parse_tolerance(s: &str) -> Result<f64, String> {
    let t = s.trim();
    let v = match t.strip_suffix('%') {
        Some(p) => p.trim().parse::<f64>().map(|v| v / 100.0),
        None => t.parse::<f64>(),
    };
    v.map_err(|_| format!("`{s}`: expected a fraction (0.02) or a percentage (2%)"))
}

/// Options of a robust ranking of a sweep.
#[derive(Debug, Clone)]
pub struct RankOptions {
    /// Designs first drawn: the best `top` by nominal J_vol.
    pub top: usize,
    /// The robust objective is this quantile of J_vol over the draws (0.05: p5).
    pub quantile: f64,
    /// At most this many designs evaluated under draws in all.
    pub max_candidates: usize,
}

/// One design of a robust ranking.
#[derive(Debug, Clone, serde::Serialize)]
pub struct RankedDesign {
    /// Flat case of the sweep.
    pub case: usize,
    /// Nominal J_vol.
    pub nominal: f64,
    /// Rank by nominal J_vol (1 = the nominal optimum).
    pub nominal_rank: usize,
    /// The robust objective: the quantile of J_vol over the draws, a failed draw counting as
    /// -infinity (None when more than the quantile's share of draws failed).
    pub score: Option<f64>,
    /// J_vol over the draws that have an objective.
    pub j_vol: SampleStats,
    /// Draws without an objective.
    pub failed_draws: usize,
    /// locomotion_mm over the draws (when the scene asks for locomotion).
    pub locomotion_mm: Option<SampleStats>,
}

/// A robust ranking of a sweep's designs.
#[derive(Debug, Clone, serde::Serialize)]
pub struct RobustRanking {
    /// Designs evaluated under draws, best score first.
    pub designs: Vec<RankedDesign>,
    /// Cases of the sweep with a nominal objective.
    pub with_objective: usize,
    /// Whether every design whose nominal J_vol exceeds the best score was drawn (then no
    /// undrawn design can beat the winner unless its quantile exceeds its own nominal value).
    pub complete: bool,
    /// Designs with nominal J_vol above the best score that were not drawn (max_candidates).
    pub undrawn_above_best: usize,
    /// Evaluations: nominal sweep + draws.
    pub evaluations: usize,
}

/// Nearest-rank quantile of `v` (failed draws as -inf); None when it falls on a failed draw.
pub fn quantile_with_failures(js: &[f64], failed: usize, q: f64) -> Option<f64> {
    let n = js.len() + failed;
    if n == 0 {
        return None;
    }
    let r = ((q * n as f64).ceil() as usize).clamp(1, n);
    if r <= failed {
        return None;
    }
    let mut s = js.to_vec();
    s.sort_by(f64::total_cmp);
    Some(s[r - failed - 1])
}

/// The relative K errors of `draws` draws (draw x valve), as [`study`] draws them.
pub fn draw_errors(n: usize, opt: &RobustOptions) -> Vec<Vec<f64>> {
    let valves: Vec<usize> = if opt.valves.is_empty() { (0..n).collect() } else { opt.valves.clone() };
    let mut rng = SplitMix(opt.seed);
    (0..opt.draws)
        .map(|_| {
            let mut d = vec![0.0; n];
            for &i in &valves {
                d[i] = match opt.distribution {
                    Distribution::Uniform => opt.tolerance * (2.0 * rng.next_f64() - 1.0),
                    Distribution::Normal => opt.tolerance * rng.normal(),
                };
            }
            d
        })
        .collect()
}

/// Rank a sweep's designs by a robust objective: the `quantile` of J_vol under the K errors of
/// `opt`. Every design sees the same draws (common random numbers, so differences between
/// designs are not sampling noise). The nominal sweep is evaluated first; the best `top`
/// designs by nominal J_vol are drawn, then every further design whose nominal J_vol exceeds
/// the best score so far, until none is left or `max_candidates` is reached.
pub fn rank(
    scene: &Sweep<RobotModel>,
    opt: &RobustOptions,
    rk: &RankOptions,
    backend: &Backend,
) -> Result<RobustRanking, Error> {
    let bad = |arg: String, message: String| Err(Error::Override { arg, message });
    if !(rk.quantile > 0.0 && rk.quantile < 1.0) {
        return bad(format!("--quantile {}", rk.quantile), "expected a number in (0, 1), e.g. 0.05 for p5".into());
    }
    if rk.top == 0 || rk.max_candidates < rk.top {
        return bad(format!("--top {}", rk.top), format!("expected 1 <= top <= max candidates ({})", rk.max_candidates));
    }
    if opt.draws == 0 {
        return bad("--draws 0".into(), "a robust ranking needs draws".into());
    }
    let n_cases = scene.count();
    if n_cases > MAX_RANK_CASES {
        return bad(
            "--rank".into(),
            format!("the sweep has {n_cases} cases; a robust ranking holds the nominal sweep in memory (at most {MAX_RANK_CASES}): narrow the sweep"),
        );
    }
    let n = scene.model.base.n();
    opt.check(n)?;
    let all: Vec<usize> = (0..n_cases).collect();
    let nominal = scene.model.evaluate(&scene.space, Cases::List(&all), &backend.eval(&|_| {}))?;
    let mut order: Vec<usize> = all.into_iter().filter(|&i| nominal[i].status.has_objective() && nominal[i].j_vol.is_finite()).collect();
    order.sort_by(|&a, &b| nominal[b].j_vol.total_cmp(&nominal[a].j_vol).then(a.cmp(&b)));
    let errors = draw_errors(n, opt);
    let mut designs: Vec<RankedDesign> = vec![];
    let mut evaluations = n_cases;
    let mut next = 0;
    // At most MAX_RANK_BATCH evaluations held at once (a batch of designs x draws).
    let cap = (MAX_RANK_BATCH / opt.draws.max(1)).max(1);
    let mut batch = rk.top.min(order.len()).min(cap);
    loop {
        let chosen = &order[next..next + batch];
        let mut cases = vec![];
        for &c in chosen {
            let base = scene.model.params_at(&scene.space, c).resolve();
            for d in &errors {
                cases.push(perturbed(&base, d));
            }
        }
        let out = evaluate_draws(&cases, n, backend)?;
        evaluations += cases.len();
        for (j, &c) in chosen.iter().enumerate() {
            let o = &out[j * opt.draws..(j + 1) * opt.draws];
            let js: Vec<f64> = o.iter().filter(|o| o.status.has_objective()).map(|o| o.j_vol).collect();
            let failed = opt.draws - js.len();
            let locomotion_mm = scene.model.base.locomotion.map(|_| locomotion_stats(o.iter()));
            designs.push(RankedDesign {
                case: c,
                nominal: nominal[c].j_vol,
                nominal_rank: next + j + 1,
                score: quantile_with_failures(&js, failed, rk.quantile),
                j_vol: stats(&js),
                failed_draws: failed,
                locomotion_mm,
            });
        }
        next += batch;
        let best = designs.iter().filter_map(|d| d.score).fold(f64::NEG_INFINITY, f64::max);
        let above = order[next..].iter().take_while(|&&c| nominal[c].j_vol > best).count();
        let room = rk.max_candidates - next;
        if above == 0 || room == 0 {
            designs.sort_by(|a, b| match (a.score, b.score) {
                (Some(x), Some(y)) => y.total_cmp(&x),
                (Some(_), None) => std::cmp::Ordering::Less,
                (None, Some(_)) => std::cmp::Ordering::Greater,
                (None, None) => a.nominal_rank.cmp(&b.nominal_rank),
            }.then(a.nominal_rank.cmp(&b.nominal_rank)));
            return Ok(RobustRanking { designs, with_objective: order.len(), complete: above == 0, undrawn_above_best: above, evaluations });
        }
        batch = above.min(room).min(cap);
    }
}

/// Most evaluations of a robust ranking held in memory at once (designs x draws of one
/// batch; about 1 GB of outcomes).
pub const MAX_RANK_BATCH: usize = 1 << 22;

/// Largest sweep a robust ranking evaluates (the nominal outcomes are held in memory).
pub const MAX_RANK_CASES: usize = 1 << 22;

/// The design a robustness study starts from: the scene's base values, validated and resolved.
pub fn design(scene: &Sweep<RobotModel>) -> Result<Case, Error> {
    let params = &scene.model.base;
    params.validate().map_err(|(key, message)| Error::Scene(crate::error::SceneError::Invalid { file: scene.env.source.clone(), key, message }))?;
    Ok(params.resolve())
}

/// Write robust.csv (one row per draw) and robust.json for a study of `case`.
pub fn write_study(scene: &Sweep<RobotModel>, case: &Case, at: Option<usize>, opt: &RobustOptions, r: &Robust, backend: &Backend, dir: &std::path::Path) -> Result<serde_json::Value, Error> {
    use crate::output::atomic::{write_atomic, write_json_atomic};
    use crate::output::fmt_f64;
    std::fs::create_dir_all(dir).map_err(|source| Error::Output { path: dir.to_path_buf(), source })?;
    let n = case.robot.n();
    write_atomic(&dir.join("robust.csv"), |w| {
        let mut cw = csv::Writer::from_writer(w);
        let mut h = vec!["draw".to_string()];
        h.extend((1..=n).map(|i| format!("dk{i}")));
        h.extend((1..=n).map(|i| format!("k{i}")));
        h.extend(["j_vol", "v_fwd", "v_rev"].map(String::from));
        if case.events.locomotion.is_some() {
            h.extend(["locomotion_mm", "locomotion_status"].map(String::from));
        }
        h.extend(["status", "message"].map(String::from));
        cw.write_record(&h)?;
        for (d, (rel, o)) in r.draws.iter().enumerate() {
            let mut row = vec![d.to_string()];
            row.extend(rel.iter().map(|v| fmt_f64(*v)));
            row.extend((0..n).map(|i| fmt_f64(case.robot.k[i] * (1.0 + rel[i]))));
            row.extend([o.j_vol, o.v_fwd, o.v_rev].map(fmt_f64));
            if case.events.locomotion.is_some() {
                let l = o.locomotion_or_failed();
                row.push(fmt_f64(l.mm));
                row.push(l.status.as_str().into());
            }
            row.push(o.status.as_str().into());
            row.push(o.message.clone());
            cw.write_record(&row)?;
        }
        cw.flush()
    })?;
    let js = serde_json::json!({
        "tool": "softsweep",
        "version": env!("CARGO_PKG_VERSION"),
        "scene": { "name": scene.env.name, "source": scene.env.source, "sha256": scene.env.hash },
        "case": at,
        "k": case.robot.k,
        "tolerance": opt.tolerance,
        "distribution": opt.distribution,
        "draws": opt.draws,
        "seed": opt.seed,
        "valves_perturbed": if opt.valves.is_empty() { (1..=n).collect::<Vec<_>>() } else { opt.valves.iter().map(|v| v + 1).collect() },
        "backend": backend.name(),
        "precision": backend.precision.as_str(),
        "nominal_j_vol": r.nominal,
        "nominal_status": r.nominal_status.as_str(),
        "j_vol": r.j_vol,
        "nominal_locomotion_mm": r.nominal_locomotion_mm,
        "locomotion_mm": r.locomotion_mm,
        "status_counts": r.status_counts,
        "sensitivity_dj_dlnk": r.sensitivity,
        "sensitivity_method": "central differences at K_i (1 +- 1 %)",
        "files": ["robust.csv", "robust.json"],
    });
    write_json_atomic(&dir.join("robust.json"), &js)?;
    Ok(js)
}

/// Write rank.csv (one row per drawn design, best robust score first) and rank.json.
pub fn write_rank(scene: &Sweep<RobotModel>, opt: &RobustOptions, rk: &RankOptions, r: &RobustRanking, backend: &Backend, dir: &std::path::Path) -> Result<serde_json::Value, Error> {
    use crate::output::atomic::{write_atomic, write_json_atomic};
    use crate::output::fmt_f64;
    std::fs::create_dir_all(dir).map_err(|source| Error::Output { path: dir.to_path_buf(), source })?;
    let n = scene.model.base.n();
    let q = format!("p{}", fmt_f64(100.0 * rk.quantile));
    let loco = scene.model.base.locomotion.is_some();
    let swept = scene.space.swept();
    write_atomic(&dir.join("rank.csv"), |w| {
        let mut cw = csv::Writer::from_writer(w);
        let mut h = vec!["rank".to_string(), "case".into()];
        h.extend(swept.iter().map(|(name, _)| name.to_string()));
        h.extend((1..=n).map(|i| format!("k{i}")));
        h.extend(["nominal_j_vol", "nominal_rank", &format!("score_{q}"), "mean", "std", "p5", "p50", "p95", "failed_draws"].map(String::from));
        if loco {
            h.extend(["locomotion_p5_mm", "locomotion_p50_mm"].map(String::from));
        }
        h.push("status".into());
        cw.write_record(&h)?;
        for (j, d) in r.designs.iter().enumerate() {
            let p = scene.model.params_at(&scene.space, d.case);
            let mut row = vec![(j + 1).to_string(), d.case.to_string()];
            row.extend(scene.space.swept_values(d.case).into_iter().map(fmt_f64));
            row.extend((0..n).map(|i| fmt_f64(p.k(i))));
            row.push(fmt_f64(d.nominal));
            row.push(d.nominal_rank.to_string());
            row.push(d.score.map(fmt_f64).unwrap_or_default());
            row.extend([d.j_vol.mean, d.j_vol.std, d.j_vol.p5, d.j_vol.p50, d.j_vol.p95].map(fmt_f64));
            row.push(d.failed_draws.to_string());
            if loco {
                let l = d.locomotion_mm.as_ref();
                row.push(fmt_f64(l.map_or(f64::NAN, |l| l.p5)));
                row.push(fmt_f64(l.map_or(f64::NAN, |l| l.p50)));
            }
            // ok: a score; failed_draws: more than the quantile's share of draws failed.
            row.push(if d.score.is_some() { "ok" } else { "failed_draws" }.into());
            cw.write_record(&row)?;
        }
        cw.flush()
    })?;
    let design = |d: &RankedDesign| {
        let mut m = serde_json::Map::new();
        m.insert("case".into(), serde_json::json!(d.case));
        for ((name, _), v) in swept.iter().zip(scene.space.swept_values(d.case)) {
            m.insert(name.to_string(), serde_json::json!(v));
        }
        m.insert("nominal_j_vol".into(), serde_json::json!(d.nominal));
        m.insert("nominal_rank".into(), serde_json::json!(d.nominal_rank));
        m.insert("score".into(), serde_json::json!(d.score));
        m.insert("j_vol".into(), serde_json::json!(d.j_vol));
        m.insert("locomotion_mm".into(), serde_json::json!(d.locomotion_mm));
        serde_json::Value::Object(m)
    };
    let nominal_best = r.designs.iter().find(|d| d.nominal_rank == 1);
    let js = serde_json::json!({
        "tool": "softsweep",
        "version": env!("CARGO_PKG_VERSION"),
        "scene": { "name": scene.env.name, "source": scene.env.source, "sha256": scene.env.hash },
        "objective": format!("{q} of J_vol over the draws (a failed draw counts as -inf)"),
        "tolerance": opt.tolerance,
        "distribution": opt.distribution,
        "draws": opt.draws,
        "seed": opt.seed,
        "common_random_numbers": true,
        "backend": backend.name(),
        "precision": backend.precision.as_str(),
        "cases": scene.count(),
        "cases_with_objective": r.with_objective,
        "designs_drawn": r.designs.len(),
        "complete": r.complete,
        "undrawn_above_best": r.undrawn_above_best,
        "evaluations": r.evaluations,
        "robust_best": r.designs.first().map(design),
        "nominal_best": nominal_best.map(design),
        "files": ["rank.csv", "rank.json"],
    });
    write_json_atomic(&dir.join("rank.json"), &js)?;
    Ok(js)
}
