//! Optima of fitted response surfaces within the factor box [-1, 1]^k (coded): one response
//! maximised or minimised, or the overall desirability of several (Derringer & Suich, J. Qual.
//! Technol. 12 (1980) 214-219, as Design-Expert and Minitab use it), found by bounded
//! multi-start Nelder-Mead (argmin's), with prediction intervals and the flatness of the
//! optimum.

use super::ols::Fit;
use crate::rng::SplitMix;
use argmin::core::{CostFunction, Executor};
use argmin::solver::neldermead::NelderMead;

/// What a response should do.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Goal {
    /// Larger is better: d = ((y - L) / (U - L))^s between L and U, 0 below, 1 above.
    Maximize,
    /// Smaller is better: d = ((U - y) / (U - L))^s between L and U, 1 below, 0 above.
    Minimize,
    /// Closest to T: ((y - L) / (T - L))^s below T, ((U - y) / (U - T))^t above, 0 outside.
    Target,
    /// Anywhere in [L, U]: d = 1 inside, 0 outside.
    Range,
}

/// One response's desirability.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Criterion {
    /// Response column.
    pub response: String,
    /// Goal.
    pub goal: Goal,
    /// L.
    pub lower: f64,
    /// U.
    pub upper: f64,
    /// T (goal = target).
    pub target: Option<f64>,
    /// Exponent s (below the target for a target goal).
    pub weight: f64,
    /// Exponent t above the target.
    pub weight_upper: f64,
    /// Importance r (1 to 5): D = (prod d_i^r_i)^(1 / sum r_i).
    pub importance: f64,
}

impl Criterion {
    /// The individual desirability d(y) in [0, 1].
    pub fn d(&self, y: f64) -> f64 {
        if !y.is_finite() {
            return 0.0;
        }
        let (l, u) = (self.lower, self.upper);
        match self.goal {
            Goal::Maximize => {
                if y <= l {
                    0.0
                } else if y >= u {
                    1.0
                } else {
                    ((y - l) / (u - l)).powf(self.weight)
                }
            }
            Goal::Minimize => {
                if y <= l {
                    1.0
                } else if y >= u {
                    0.0
                } else {
                    ((u - y) / (u - l)).powf(self.weight)
                }
            }
            Goal::Target => {
                let t = self.target.unwrap_or((l + u) / 2.0);
                if y < l || y > u {
                    0.0
                } else if y <= t {
                    if t > l {
                        ((y - l) / (t - l)).powf(self.weight)
                    } else {
                        1.0
                    }
                } else if u > t {
                    ((u - y) / (u - t)).powf(self.weight_upper)
                } else {
                    1.0
                }
            }
            Goal::Range => {
                if (l..=u).contains(&y) {
                    1.0
                } else {
                    0.0
                }
            }
        }
    }

    /// How far y is from the values with d > 0, in units of U - L (0 where d > 0): it leads
    /// the search out of regions where D = 0 and is flat.
    fn shortfall(&self, y: f64) -> f64 {
        let span = (self.upper - self.lower).abs().max(f64::MIN_POSITIVE);
        let (lo, hi) = match self.goal {
            Goal::Maximize => (self.lower, f64::INFINITY),
            Goal::Minimize => (f64::NEG_INFINITY, self.upper),
            Goal::Target | Goal::Range => (self.lower, self.upper),
        };
        if !y.is_finite() {
            return 1e6;
        }
        let dist = if y <= lo {
            lo - y
        } else if y >= hi {
            y - hi
        } else {
            0.0
        };
        // Right at L (maximize) d is 0 although y is "in": count a sliver so the search moves.
        dist / span + if self.d(y) == 0.0 { 1e-9 } else { 0.0 }
    }
}

/// Overall desirability D = (prod d_i^r_i)^(1 / sum r_i) of responses `ys`.
pub fn overall(criteria: &[Criterion], ys: &[f64]) -> f64 {
    let rsum: f64 = criteria.iter().map(|c| c.importance).sum();
    let mut log = 0.0;
    for (c, &y) in criteria.iter().zip(ys) {
        let d = c.d(y);
        if d <= 0.0 {
            return 0.0;
        }
        log += c.importance * d.ln();
    }
    (log / rsum).exp()
}

/// What to optimise.
#[derive(Debug, Clone)]
pub enum Aim {
    /// One response's fitted value, maximised (true) or minimised.
    Single {
        /// Response.
        response: String,
        /// Maximise.
        maximize: bool,
    },
    /// The overall desirability of these criteria.
    Desirability(Vec<Criterion>),
}

/// A response's prediction at the optimum.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Prediction {
    /// Response.
    pub response: String,
    /// Fitted value.
    pub value: f64,
    /// Standard error of the mean prediction.
    pub se_mean: f64,
    /// 95 % prediction interval, low (NaN without residual degrees of freedom).
    pub pi_low: f64,
    /// 95 % prediction interval, high.
    pub pi_high: f64,
    /// Individual desirability (desirability aims).
    pub d: Option<f64>,
}

/// A factor's range of values whose score is within 1 % of the best.
#[derive(Debug, Clone, serde::Serialize)]
pub struct FlatRange {
    /// Factor.
    pub factor: String,
    /// Smallest value (actual units).
    pub low: f64,
    /// Largest value.
    pub high: f64,
    /// The factor's own range, low.
    pub factor_low: f64,
    /// The factor's own range, high.
    pub factor_high: f64,
}

/// A local optimum found from one or more starts.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Local {
    /// Actual factor values.
    pub at: Vec<f64>,
    /// Score there.
    pub score: f64,
}

/// The optimum of an aim.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Optimum {
    /// `maximize <r>`, `minimize <r>` or `desirability`.
    pub aim: String,
    /// Coded factor values.
    pub coded: Vec<f64>,
    /// Actual factor values.
    pub actual: Vec<f64>,
    /// The score there: the fitted value (single) or D.
    pub score: f64,
    /// Predictions of every fitted response there.
    pub predictions: Vec<Prediction>,
    /// The criteria used (desirability aims).
    pub criteria: Vec<Criterion>,
    /// Per factor, the range of values whose score is within 1 % of the best (of |best|), from
    /// a dense sample of the box.
    pub flatness: Vec<FlatRange>,
    /// Points of the dense sample within 1 %.
    pub flat_points: usize,
    /// Points sampled.
    pub sampled_points: usize,
    /// Distinct end points of the Nelder-Mead starts (best first, at most 5; points closer
    /// than 0.05 in coded units are one): local optima, or the sign of a flat optimum.
    pub local_optima: Vec<Local>,
    /// Nelder-Mead starts.
    pub starts: usize,
}

/// The score of an aim at coded x: higher is better (a minimised response is negated).
/// For desirability, minus the shortfall where D = 0.
struct Scorer<'a> {
    fits: Vec<(&'a str, &'a Fit)>,
    aim: &'a Aim,
}

impl Scorer<'_> {
    fn fit_of(&self, r: &str) -> &Fit {
        self.fits.iter().find(|(n, _)| *n == r).map(|(_, f)| *f).expect("every aimed response is fitted")
    }
    fn score(&self, x: &[f64]) -> f64 {
        match self.aim {
            Aim::Single { response, maximize } => {
                let v = self.fit_of(response).value(x);
                if *maximize {
                    v
                } else {
                    -v
                }
            }
            Aim::Desirability(cs) => {
                let ys: Vec<f64> = cs.iter().map(|c| self.fit_of(&c.response).value(x)).collect();
                let d = overall(cs, &ys);
                if d > 0.0 {
                    d
                } else {
                    -cs.iter().zip(&ys).map(|(c, &y)| c.shortfall(y)).sum::<f64>()
                }
            }
        }
    }
    /// The score as the user reads it (the value itself for a minimised response; D >= 0).
    fn reported(&self, s: f64) -> f64 {
        match self.aim {
            Aim::Single { maximize: false, .. } => -s,
            Aim::Desirability(_) => s.max(0.0),
            _ => s,
        }
    }
}

/// Nelder-Mead's cost: minus the score at the point clamped into the box, plus a penalty on
/// the distance outside it (so the simplex stays near the box and the clamped point is the
/// answer).
struct Cost<'a, 'b>(&'a Scorer<'b>);

fn clamp(x: &[f64]) -> Vec<f64> {
    x.iter().map(|v| v.clamp(-1.0, 1.0)).collect()
}

impl CostFunction for Cost<'_, '_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, x: &Vec<f64>) -> Result<f64, argmin::core::Error> {
        let c = clamp(x);
        let out: f64 = x.iter().zip(&c).map(|(a, b)| (a - b) * (a - b)).sum();
        let s = self.0.score(&c);
        Ok(-s + 1e3 * out.sqrt() * (1.0 + s.abs()))
    }
}

/// Nelder-Mead from `start`, restarted from its end point (up to 3 times) while that
/// improves: a simplex that collapses on a face of the box stops short otherwise.
fn nelder_mead(sc: &Scorer, start: &[f64]) -> (Vec<f64>, f64) {
    let (mut x, mut s) = nelder_mead_once(sc, start);
    for _ in 0..3 {
        let (y, t) = nelder_mead_once(sc, &x);
        if t <= s + 1e-14 * s.abs().max(1.0) {
            break;
        }
        x = y;
        s = t;
    }
    (x, s)
}

fn nelder_mead_once(sc: &Scorer, start: &[f64]) -> (Vec<f64>, f64) {
    let k = start.len();
    let mut simplex = vec![start.to_vec()];
    for i in 0..k {
        let mut p = start.to_vec();
        p[i] += if p[i] + 0.15 <= 1.0 { 0.15 } else { -0.15 };
        simplex.push(p);
    }
    let solver = match NelderMead::new(simplex).with_sd_tolerance(1e-12) {
        Ok(s) => s,
        Err(_) => return (start.to_vec(), sc.score(start)),
    };
    let best = Executor::new(Cost(sc), solver).configure(|st| st.max_iters(400 * (k as u64 + 1))).run().ok().and_then(|r| r.state.best_param);
    let mut x = clamp(&best.unwrap_or_else(|| start.to_vec()));
    let mut s = sc.score(&x);
    // An optimum on a face of the box: the simplex creeps towards it; snap a coordinate within
    // 1e-3 of a bound onto the bound when that is no worse.
    for i in 0..k {
        for b in [-1.0, 1.0] {
            if (x[i] - b).abs() < 1e-3 && x[i] != b {
                let mut y = x.clone();
                y[i] = b;
                let sy = sc.score(&y);
                if sy >= s {
                    x = y;
                    s = sy;
                }
            }
        }
    }
    // A start may be better than where the simplex went (a flat region).
    let s0 = sc.score(start);
    if s0 > s {
        (start.to_vec(), s0)
    } else {
        (x, s)
    }
}

/// Points of a dense sample of [-1, 1]^k: a grid for k <= 3, a Sobol sample beyond.
fn dense(k: usize) -> Vec<Vec<f64>> {
    let m = match k {
        1 => 2001,
        2 => 201,
        3 => 41,
        _ => 0,
    };
    if m > 0 {
        crate::scene::design::full_factorial(&vec![m; k])
    } else {
        let n = if k <= crate::scene::design::SOBOL_MAX_DIM { 1 << 16 } else { 0 };
        crate::scene::design::sobol_points(n, k).into_iter().map(|r| r.iter().map(|u| 2.0 * u - 1.0).collect()).collect()
    }
}

/// Find the optimum of `aim` over the fits (response name, fit), factor decoders `decode`
/// (coded -> actual per factor), starting from `design_points` (coded) and seeded random
/// points.
pub fn optimize(
    fits: &[(&str, &Fit)],
    factor_names: &[String],
    decode: &dyn Fn(usize, f64) -> f64,
    aim: &Aim,
    design_points: &[Vec<f64>],
    seed: u64,
) -> Optimum {
    let k = factor_names.len();
    let sc = Scorer { fits: fits.to_vec(), aim };
    let mut starts: Vec<Vec<f64>> = vec![vec![0.0; k]];
    for p in design_points.iter().take(200) {
        if !starts.contains(p) {
            starts.push(p.clone());
        }
    }
    let mut rng = SplitMix(seed);
    for _ in 0..32 {
        starts.push((0..k).map(|_| 2.0 * rng.next_f64() - 1.0).collect());
    }
    let mut found: Vec<(Vec<f64>, f64)> = starts.iter().map(|s| nelder_mead(&sc, s)).collect();
    found.sort_by(|a, b| b.1.total_cmp(&a.1));
    let mut locals: Vec<(Vec<f64>, f64)> = vec![];
    for (x, s) in &found {
        let near = locals.iter().any(|(y, _)| x.iter().zip(y).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt() < 0.05);
        if !near && locals.len() < 5 {
            locals.push((x.clone(), *s));
        }
    }
    let (best_x, best_s) = found[0].clone();
    // Flatness: the dense sample's points within 1 % of the best (in the score as reported).
    let rep_best = sc.reported(best_s);
    let tol = 0.01 * rep_best.abs();
    let pts = dense(k);
    let mut lo = best_x.clone();
    let mut hi = best_x.clone();
    let mut flat = 0;
    for p in &pts {
        let r = sc.reported(sc.score(p));
        if (r - rep_best).abs() <= tol {
            flat += 1;
            for i in 0..k {
                lo[i] = lo[i].min(p[i]);
                hi[i] = hi[i].max(p[i]);
            }
        }
    }
    let flatness = (0..k)
        .map(|i| FlatRange { factor: factor_names[i].clone(), low: decode(i, lo[i]), high: decode(i, hi[i]), factor_low: decode(i, -1.0), factor_high: decode(i, 1.0) })
        .collect();
    let criteria = match aim {
        Aim::Desirability(c) => c.clone(),
        _ => vec![],
    };
    let predictions = fits
        .iter()
        .map(|(name, f)| {
            let (v, se, (a, b)) = f.predict(&best_x);
            let d = criteria.iter().find(|c| c.response == *name).map(|c| c.d(v));
            Prediction { response: name.to_string(), value: v, se_mean: se, pi_low: a, pi_high: b, d }
        })
        .collect();
    Optimum {
        aim: match aim {
            Aim::Single { response, maximize: true } => format!("maximize {response}"),
            Aim::Single { response, maximize: false } => format!("minimize {response}"),
            Aim::Desirability(_) => "desirability".into(),
        },
        actual: (0..k).map(|i| decode(i, best_x[i])).collect(),
        coded: best_x,
        score: rep_best,
        predictions,
        criteria,
        flatness,
        flat_points: flat,
        sampled_points: pts.len(),
        local_optima: locals.iter().map(|(x, s)| Local { at: (0..k).map(|i| decode(i, x[i])).collect(), score: sc.reported(*s) }).collect(),
        starts: starts.len(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn crit(goal: Goal, l: f64, u: f64, t: Option<f64>) -> Criterion {
        Criterion { response: "y".into(), goal, lower: l, upper: u, target: t, weight: 1.0, weight_upper: 1.0, importance: 3.0 }
    }

    #[test]
    fn individual_desirabilities_follow_derringer_suich() {
        let c = crit(Goal::Maximize, 0.0, 10.0, None);
        assert_eq!((c.d(-1.0), c.d(5.0), c.d(11.0)), (0.0, 0.5, 1.0));
        let c = crit(Goal::Minimize, 0.0, 10.0, None);
        assert_eq!((c.d(-1.0), c.d(2.5), c.d(11.0)), (1.0, 0.75, 0.0));
        let c = crit(Goal::Target, 0.0, 10.0, Some(4.0));
        assert_eq!((c.d(2.0), c.d(4.0), c.d(7.0), c.d(10.5)), (0.5, 1.0, 0.5, 0.0));
        let mut c = crit(Goal::Maximize, 0.0, 10.0, None);
        c.weight = 2.0;
        assert!((c.d(5.0) - 0.25).abs() < 1e-15);
        let c = crit(Goal::Range, 1.0, 2.0, None);
        assert_eq!((c.d(0.5), c.d(1.5)), (0.0, 1.0));
    }

    #[test]
    fn overall_is_the_importance_weighted_geometric_mean() {
        let mut a = crit(Goal::Maximize, 0.0, 1.0, None);
        let mut b = a.clone();
        a.importance = 1.0;
        b.importance = 3.0;
        let d = overall(&[a, b], &[0.25, 0.5]);
        assert!((d - (0.25f64 * 0.5f64.powi(3)).powf(0.25)).abs() < 1e-15);
    }
}
