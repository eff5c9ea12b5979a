//! The analysis of one response: the fit summary of every model order (Design-Expert's
//! "Sequential Model Sum of Squares" and "Model Summary Statistics"), the suggested model,
//! and for the chosen model the ANOVA, the coefficients in coded and actual units and, for a
//! one-factor polynomial, its turning points.

use super::data::FactorInfo;
use super::ols::{f_p, fit, poly_terms, terms, Fit, Order, Term};
use std::collections::BTreeMap;

/// One row of the sequential model sum of squares table: an [`AnovaRow`] whose F is taken
/// against the larger model's residual mean square, flagged when that model has aliased terms.
pub type SeqRow = AnovaRow;

/// Fit statistics of one model order.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ModelSummary {
    /// Order.
    pub order: Order,
    /// Terms fitted.
    pub terms: usize,
    /// Aliased terms left out.
    pub aliased: Vec<String>,
    /// Std. dev.
    pub std_dev: f64,
    /// R^2.
    pub r2: f64,
    /// Adjusted R^2.
    pub r2_adj: f64,
    /// Predicted R^2.
    pub r2_pred: f64,
    /// PRESS.
    pub press: f64,
}

/// One row of the ANOVA of the chosen model (or of the sequential table, [`SeqRow`]).
#[derive(Debug, Clone, serde::Serialize)]
pub struct AnovaRow {
    /// `Model`, a term, `Residual`, `Cor Total`.
    pub source: String,
    /// Sum of squares (a term's: partial, type III).
    pub ss: f64,
    /// Degrees of freedom.
    pub df: usize,
    /// Mean square.
    pub ms: f64,
    /// F (NaN for Residual and Cor Total).
    pub f: f64,
    /// p of F.
    pub p: f64,
    /// Sequential table: the larger model has aliased terms (false in an ANOVA).
    pub aliased: bool,
}

/// A coefficient in coded units.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Coefficient {
    /// Term name (A, AB, A^2, ...).
    pub term: String,
    /// Estimate.
    pub estimate: f64,
    /// Standard error.
    pub se: f64,
    /// t.
    pub t: f64,
    /// p.
    pub p: f64,
}

/// A coefficient in actual units (of X, or of ln X for a log-coded factor).
#[derive(Debug, Clone, serde::Serialize)]
pub struct ActualCoefficient {
    /// Term in factor names (`1`, `input.period`, `input.period^2`, `ln(valves.k3)`, ...).
    pub term: String,
    /// Estimate.
    pub estimate: f64,
    /// Standard error (from the coded fit's covariance).
    pub se: f64,
}

/// A turning point of a one-factor polynomial.
#[derive(Debug, Clone, serde::Serialize)]
pub struct TurningPoint {
    /// Factor value.
    pub at: f64,
    /// Fitted value there.
    pub value: f64,
    /// `maximum`, `minimum` or `inflection`.
    pub kind: String,
}

/// The analysis of one response.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Analysis {
    /// Response column.
    pub response: String,
    /// Rows fitted.
    pub n: usize,
    /// Rows left out (no finite value), by status.
    pub left_out: BTreeMap<String, usize>,
    /// Sequential model sum of squares (empty for a one-factor polynomial).
    pub sequential: Vec<SeqRow>,
    /// Fit statistics per order.
    pub summaries: Vec<ModelSummary>,
    /// The order the sequential table suggests, with the reason.
    pub suggested: Option<Order>,
    /// Why.
    pub suggestion: String,
    /// The model analysed (`linear`, ..., or `poly<d>`).
    pub model: String,
    /// Its ANOVA.
    pub anova: Vec<AnovaRow>,
    /// Lack of fit: only from real replicates.
    pub lack_of_fit: String,
    /// Coefficients in coded units.
    pub coded: Vec<Coefficient>,
    /// Coefficients in actual units.
    pub actual: Vec<ActualCoefficient>,
    /// R^2, adjusted, predicted, PRESS, std. dev., mean, C.V. %, Adeq Precision, F, p.
    pub statistics: BTreeMap<String, f64>,
    /// Aliased terms of the chosen model, left out of the fit.
    pub aliased: Vec<String>,
    /// Notes in words (exact interpolation, aliasing).
    pub notes: Vec<String>,
    /// One-factor polynomial: turning points in the factor's range.
    pub turning_points: Vec<TurningPoint>,
    /// One-factor polynomial: the largest fitted value in the range (factor value, value).
    pub maximum_in_range: Option<(f64, f64)>,
    /// The fit (for predictions and optima).
    #[serde(skip)]
    pub fit: Option<Fit>,
}

/// The model a command line asks for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ModelChoice {
    /// The suggested order.
    Auto,
    /// This order.
    Order(Order),
    /// A polynomial of this degree in one factor.
    Poly(usize),
}

fn names(fit: &Fit, labels: &[String]) -> Vec<String> {
    fit.terms.iter().map(|t| t.name(labels)).collect()
}

/// Fit statistics as a map.
fn statistics(f: &Fit) -> BTreeMap<String, f64> {
    let (fv, fpv) = if f.p() > 1 { f.f_overall() } else { (f64::NAN, f64::NAN) };
    let mut m = BTreeMap::new();
    for (k, v) in [
        ("r2", f.r2()),
        ("r2_adj", f.r2_adj()),
        ("r2_pred", f.r2_pred()),
        ("press", f.press()),
        ("std_dev", f.std_dev()),
        ("mean", f.mean),
        ("cv_percent", 100.0 * f.std_dev() / f.mean.abs()),
        ("adeq_precision", f.adeq_precision()),
        ("f", fv),
        ("p", fpv),
        ("n", f.n as f64),
        ("terms", f.p() as f64),
        ("df_residual", f.df_res as f64),
        ("ss_residual", f.sse),
        ("ss_total", f.sst),
    ] {
        m.insert(k.to_string(), v);
    }
    m
}

/// Coefficients in actual units: each coded factor is x = (X - mid) / half (or in ln X), so a
/// coded term expands binomially into terms of X; the covariance maps the same way.
fn actual_coefficients(f: &Fit, factors: &[FactorInfo]) -> Vec<ActualCoefficient> {
    let k = factors.len();
    // Monomials of the actual variables, with their coefficient per coded term.
    let mut cols: BTreeMap<Vec<u8>, Vec<f64>> = BTreeMap::new();
    let p = f.p();
    for (j, t) in f.terms.iter().enumerate() {
        // Expand prod_i (a_i X_i + c_i)^{p_i}.
        let mut poly: BTreeMap<Vec<u8>, f64> = BTreeMap::from([(vec![0u8; k], 1.0)]);
        for (i, &pw) in t.0.iter().enumerate() {
            let (mid, half) = factors[i].coding();
            let (a, c) = (1.0 / half, -mid / half);
            for _ in 0..pw {
                let mut next: BTreeMap<Vec<u8>, f64> = BTreeMap::new();
                for (m, v) in &poly {
                    let mut up = m.clone();
                    up[i] += 1;
                    *next.entry(up).or_default() += v * a;
                    *next.entry(m.clone()).or_default() += v * c;
                }
                poly = next;
            }
        }
        for (m, v) in poly {
            cols.entry(m).or_insert_with(|| vec![0.0; p])[j] += v;
        }
    }
    // Order the monomials as the coded terms are ordered (degree, then the coded order).
    let mut mons: Vec<Vec<u8>> = cols.keys().cloned().collect();
    let pos = |m: &Vec<u8>| f.terms.iter().position(|t| &t.0 == m).unwrap_or(usize::MAX);
    mons.sort_by_key(|m| (m.iter().map(|&v| v as u32).sum::<u32>(), pos(m), m.clone()));
    // In units of y / scale (the standard errors are scaled back).
    let cov = &f.xtx_inv * f.mse_s();
    mons.iter()
        .map(|m| {
            let row = &cols[m];
            let est: f64 = row.iter().zip(&f.coef).map(|(a, b)| a * b).sum();
            let mut var = 0.0;
            for a in 0..p {
                for b in 0..p {
                    var += row[a] * cov[(a, b)] * row[b];
                }
            }
            let name = if m.iter().all(|&v| v == 0) {
                "1".to_string()
            } else {
                m.iter()
                    .enumerate()
                    .filter(|(_, &v)| v > 0)
                    .map(|(i, &v)| {
                        let base = if factors[i].log { format!("ln({})", factors[i].name) } else { factors[i].name.clone() };
                        if v == 1 {
                            base
                        } else {
                            format!("{base}^{v}")
                        }
                    })
                    .collect::<Vec<_>>()
                    .join(" * ")
            };
            ActualCoefficient { term: name, estimate: est, se: var.sqrt() * f.scale }
        })
        .collect()
}

/// The ANOVA of a fit: the model, each term's partial (type III) sum of squares (t^2 MS_res
/// for a one-degree-of-freedom term), the residual and the corrected total.
fn anova(f: &Fit, labels: &[String]) -> Vec<AnovaRow> {
    let mse = f.mse();
    let mut rows = vec![];
    let ssm = f.sst - f.sse;
    let dfm = f.p() - 1;
    let (fm, pm) = if dfm > 0 { f.f_overall() } else { (f64::NAN, f64::NAN) };
    rows.push(AnovaRow { source: "Model".into(), ss: ssm, df: dfm, ms: ssm / dfm as f64, f: fm, p: pm, aliased: false });
    let t = f.t();
    let pv = f.p_values();
    for (j, name) in names(f, labels).iter().enumerate().skip(1) {
        let ss = t[j] * t[j] * mse;
        rows.push(AnovaRow { source: name.clone(), ss, df: 1, ms: ss, f: t[j] * t[j], p: pv[j], aliased: false });
    }
    rows.push(AnovaRow { source: "Residual".into(), ss: f.sse, df: f.df_res, ms: mse, f: f64::NAN, p: f64::NAN, aliased: false });
    rows.push(AnovaRow { source: "Cor Total".into(), ss: f.sst, df: f.n - 1, ms: f64::NAN, f: f64::NAN, p: f64::NAN, aliased: false });
    rows
}

/// Analyse one response of coded data `x`, `y`.
pub fn analyse(response: &str, factors: &[FactorInfo], x: &[Vec<f64>], y: &[f64], left_out: BTreeMap<String, usize>, choice: ModelChoice) -> Result<Analysis, String> {
    let k = factors.len();
    let labels: Vec<String> = factors.iter().map(|f| f.label.clone()).collect();
    let n = y.len();
    if n < 2 {
        let left: Vec<String> = left_out.iter().map(|(s, c)| format!("{c} {s}")).collect();
        return Err(format!("{n} rows with a value{}; a fit needs at least 2", if left.is_empty() { String::new() } else { format!(" (left out: {})", left.join(", ")) }));
    }
    if y.iter().all(|v| *v == y[0]) {
        return Err(format!("the response does not vary: all {n} rows fitted have the value {}", crate::output::fmt_f64(y[0])));
    }
    let mut notes = vec![];
    let mut sequential = vec![];
    let mut summaries = vec![];
    let mut suggested = None;
    let mut suggestion = String::new();
    let (model_terms, model_name): (Vec<Term>, String) = match choice {
        ModelChoice::Poly(d) => {
            if k != 1 {
                return Err(format!("a polynomial of degree {d} is a model in one factor; {k} factors given"));
            }
            let mut distinct: Vec<u64> = x.iter().map(|p| if p[0] == 0.0 { 0 } else { p[0].to_bits() }).collect();
            distinct.sort_unstable();
            distinct.dedup();
            if d + 1 > distinct.len() {
                return Err(format!(
                    "a polynomial of degree {d} has {} terms, more than the {} distinct values of `{}` the rows with a value have: at most degree {}",
                    d + 1,
                    distinct.len(),
                    factors[0].name,
                    distinct.len() - 1
                ));
            }
            (poly_terms(d), format!("poly{d}"))
        }
        _ => {
            // Every order that can be fitted, and the sequential table.
            let mut fits: Vec<(Order, Fit)> = vec![];
            let mut aliased_orders: Vec<(Order, Order)> = vec![];
            for o in Order::ALL {
                let t = terms(o, k);
                if let Ok(f) = fit(x, y, &t) {
                    if let Some((prev, g)) = fits.last() {
                        if f.terms.len() == g.terms.len() {
                            // Every added term is aliased: this order adds nothing.
                            summaries.push(summary(o, &f, &labels));
                            aliased_orders.push((o, *prev));
                            continue;
                        }
                    }
                    fits.push((o, f));
                }
            }
            let mean_ss = n as f64 * fits[0].1.mean * fits[0].1.mean;
            sequential.push(SeqRow { source: "Mean vs Total".into(), ss: mean_ss, df: 1, ms: mean_ss, f: f64::NAN, p: f64::NAN, aliased: false });
            for w in fits.windows(2) {
                let (small, big) = (&w[0].1, &w[1].1);
                let ss_s = small.sse_s - big.sse_s;
                let df = big.p() - small.p();
                let ss = ss_s * big.scale * big.scale;
                let ms = ss / df as f64;
                let fv = (ss_s / df as f64) / big.mse_s();
                let pv = f_p(fv, df, big.df_res);
                let aliased = !big.aliased.is_empty();
                sequential.push(SeqRow { source: format!("{} vs {}", w[1].0.label(), w[0].0.label()), ss, df, ms, f: fv, p: pv, aliased });
            }
            for (o, prev) in &aliased_orders {
                sequential.push(SeqRow { source: format!("{} vs {}", o.label(), prev.label()), ss: 0.0, df: 0, ms: f64::NAN, f: f64::NAN, p: f64::NAN, aliased: true });
            }
            if let Some((_, last)) = fits.last() {
                sequential.push(SeqRow { source: "Residual".into(), ss: last.sse, df: last.df_res, ms: last.mse(), f: f64::NAN, p: f64::NAN, aliased: false });
            }
            for (o, f) in &fits {
                if *o != Order::Mean {
                    summaries.push(summary(*o, f, &labels));
                }
            }
            summaries.sort_by_key(|s| s.order);
            // Suggested: the highest order whose added terms are significant (p < 0.05) and
            // whose model is not aliased.
            for (w, row) in fits.windows(2).zip(sequential.iter().skip(1)) {
                if row.p < 0.05 && !row.aliased {
                    suggested = Some(w[1].0);
                }
            }
            suggestion = match suggested {
                Some(o) => format!("{}: the highest order whose added terms are significant (p < 0.05) and not aliased", o.as_str()),
                None => "none: no order adds significant terms (p < 0.05); the mean describes the data as well as any model".into(),
            };
            let chosen = match choice {
                ModelChoice::Order(o) => o,
                _ => suggested.unwrap_or(Order::Linear),
            };
            (terms(chosen, k), chosen.as_str().to_string())
        }
    };
    let f = fit(x, y, &model_terms)?;
    let aliased: Vec<String> = f.aliased.iter().map(|t| t.name(&labels)).collect();
    if !aliased.is_empty() {
        notes.push(format!("aliased in this design and left out of the fit: {}", aliased.join(", ")));
    }
    if f.df_res == 0 {
        notes.push(format!(
            "the {} model has as many terms as the data has points ({}): it is an exact interpolant (R^2 = 1, no residual degrees of freedom), so it carries no statistical information (no standard errors, F or p)",
            model_name, n
        ));
    }
    let coded: Vec<Coefficient> = {
        let (se, t, p) = (f.se(), f.t(), f.p_values());
        names(&f, &labels).into_iter().enumerate().map(|(j, term)| Coefficient { term, estimate: f.coef[j], se: se[j], t: t[j], p: p[j] }).collect()
    };
    let actual = actual_coefficients(&f, factors);
    let (turning_points, maximum_in_range) = if matches!(choice, ModelChoice::Poly(_)) { turning(&f, &factors[0]) } else { (vec![], None) };
    Ok(Analysis {
        response: response.to_string(),
        n,
        left_out,
        sequential,
        summaries,
        suggested,
        suggestion,
        model: model_name,
        anova: anova(&f, &labels),
        lack_of_fit: "not computed: lack of fit needs real replicates, and the runs of a deterministic model have none (centre replicates are one evaluation)".into(),
        coded,
        actual,
        statistics: statistics(&f),
        aliased,
        notes,
        turning_points,
        maximum_in_range,
        fit: Some(f),
    })
}

fn summary(o: Order, f: &Fit, labels: &[String]) -> ModelSummary {
    ModelSummary {
        order: o,
        terms: f.p(),
        aliased: f.aliased.iter().map(|t| t.name(labels)).collect(),
        std_dev: f.std_dev(),
        r2: f.r2(),
        r2_adj: f.r2_adj(),
        r2_pred: f.r2_pred(),
        press: f.press(),
    }
}

/// Real roots in [-1, 1] of a polynomial with coefficients `c` (c[0] + c[1] x + ...): the
/// eigenvalues of its companion matrix.
pub fn real_roots_in_unit(c: &[f64]) -> Vec<f64> {
    let mut c = c.to_vec();
    while c.len() > 1 && c.last().is_some_and(|v| v.abs() <= 1e-14 * c.iter().fold(0.0f64, |a, b| a.max(b.abs()))) {
        c.pop();
    }
    let d = c.len() - 1;
    if d == 0 {
        return vec![];
    }
    let lead = c[d];
    let m = nalgebra::DMatrix::from_fn(d, d, |i, j| if j == d - 1 { -c[i] / lead } else if i == j + 1 { 1.0 } else { 0.0 });
    let mut roots: Vec<f64> = m
        .complex_eigenvalues()
        .iter()
        .filter(|z| z.im.abs() <= 1e-9 * (1.0 + z.re.abs()))
        .map(|z| z.re)
        .filter(|&r| (-1.0 - 1e-12..=1.0 + 1e-12).contains(&r))
        .collect();
    roots.sort_by(f64::total_cmp);
    roots
}

/// Turning points of a one-factor polynomial fit in the factor's range, and its largest value
/// there (at a turning point or an end).
fn turning(f: &Fit, factor: &FactorInfo) -> (Vec<TurningPoint>, Option<(f64, f64)>) {
    let deg = f.terms.iter().map(|t| t.0[0] as usize).max().unwrap_or(0);
    let mut c = vec![0.0; deg + 1];
    for (t, b) in f.terms.iter().zip(&f.coef) {
        c[t.0[0] as usize] = *b;
    }
    let dc: Vec<f64> = (1..=deg).map(|i| i as f64 * c[i]).collect();
    let d2: Vec<f64> = (1..dc.len()).map(|i| i as f64 * dc[i]).collect();
    let eval = |c: &[f64], x: f64| c.iter().rev().fold(0.0, |a, b| a * x + b);
    let mut tps = vec![];
    if !dc.is_empty() {
        for r in real_roots_in_unit(&dc) {
            let s = eval(&d2, r);
            let kind = if s < 0.0 { "maximum" } else if s > 0.0 { "minimum" } else { "inflection" };
            tps.push(TurningPoint { at: factor.decode(r), value: f.value(&[r]), kind: kind.into() });
        }
    }
    let mut best: Option<(f64, f64)> = None;
    for x in [-1.0, 1.0].into_iter().chain(tps.iter().map(|t| factor.encode(t.at))) {
        let v = f.value(&[x]);
        if best.is_none_or(|(_, b)| v > b) {
            best = Some((factor.decode(x), v));
        }
    }
    (tps, best)
}
