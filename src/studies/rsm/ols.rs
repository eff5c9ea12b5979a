//! Polynomial response-surface models in coded factors, fitted by least squares (nalgebra's
//! SVD), with the statistics Design-Expert and statsmodels report: coefficients with standard
//! errors, t and p; R^2, adjusted and predicted R^2 (PRESS), std. dev., C.V. %, Adeq
//! Precision; the overall F; partial (type III) F per term; aliased terms detected and named.

use nalgebra::{DMatrix, DVector};
use statrs::distribution::{ContinuousCDF, FisherSnedecor, StudentsT};

/// The model orders of a response surface, in hierarchy order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Order {
    /// The intercept only.
    Mean,
    /// Main effects.
    Linear,
    /// Main effects and two-factor interactions.
    #[serde(rename = "2fi")]
    TwoFi,
    /// 2FI and pure squares.
    Quadratic,
    /// Every term up to degree 3.
    Cubic,
}

impl Order {
    /// Every order.
    pub const ALL: [Order; 5] = [Order::Mean, Order::Linear, Order::TwoFi, Order::Quadratic, Order::Cubic];
    /// Name as on the command line and in reports.
    pub fn as_str(&self) -> &'static str {
        match self {
            Order::Mean => "mean",
            Order::Linear => "linear",
            Order::TwoFi => "2fi",
            Order::Quadratic => "quadratic",
            Order::Cubic => "cubic",
        }
    }
    /// Name as Design-Expert's tables write it (`Mean`, `Linear`, `2FI`, `Quadratic`, `Cubic`).
    pub fn label(&self) -> &'static str {
        match self {
            Order::Mean => "Mean",
            Order::Linear => "Linear",
            Order::TwoFi => "2FI",
            Order::Quadratic => "Quadratic",
            Order::Cubic => "Cubic",
        }
    }
    /// The order a name names.
    pub fn parse(s: &str) -> Option<Order> {
        Order::ALL.into_iter().find(|o| o.as_str() == s)
    }
}

/// A term: the power of each factor (all zero: the intercept).
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
pub struct Term(pub Vec<u8>);

/// Design-Expert's factor letters: A, B, ... (J and beyond continue as K, L, ...; I is skipped
/// as it is).
pub fn letter(i: usize) -> String {
    const L: &[u8] = b"ABCDEFGHJKLMNOPQRSTUVWXYZ";
    if i < L.len() {
        (L[i] as char).to_string()
    } else {
        format!("X{}", i + 1)
    }
}

impl Term {
    /// Degree.
    pub fn degree(&self) -> u32 {
        self.0.iter().map(|&p| p as u32).sum()
    }
    /// The name from factor labels: `Intercept`, `A`, `AB`, `A^2`, `A^2B`.
    pub fn name(&self, labels: &[String]) -> String {
        if self.degree() == 0 {
            return "Intercept".into();
        }
        let mut s = String::new();
        for (i, &p) in self.0.iter().enumerate() {
            if p == 1 {
                s += &labels[i];
            } else if p > 1 {
                s += &format!("{}^{p}", labels[i]);
            }
        }
        s
    }
    /// The value at coded point x.
    pub fn eval(&self, x: &[f64]) -> f64 {
        self.0.iter().zip(x).map(|(&p, &v)| v.powi(p as i32)).product()
    }
}

/// The terms of a model of `order` in `k` factors: the intercept, main effects, two-factor
/// interactions (pairs in order), pure squares, then the other degree-3 terms (factor index
/// combinations with repetition, in lexicographic order).
pub fn terms(order: Order, k: usize) -> Vec<Term> {
    let unit = |idx: &[usize]| {
        let mut p = vec![0u8; k];
        for &i in idx {
            p[i] += 1;
        }
        Term(p)
    };
    let mut t = vec![Term(vec![0; k])];
    if order >= Order::Linear {
        t.extend((0..k).map(|i| unit(&[i])));
    }
    if order >= Order::TwoFi {
        for i in 0..k {
            for j in i + 1..k {
                t.push(unit(&[i, j]));
            }
        }
    }
    if order >= Order::Quadratic {
        t.extend((0..k).map(|i| unit(&[i, i])));
    }
    if order >= Order::Cubic {
        for i in 0..k {
            for j in i..k {
                for l in j..k {
                    t.push(unit(&[i, j, l]));
                }
            }
        }
    }
    t
}

/// Terms of degree up to `d` in one factor.
pub fn poly_terms(d: usize) -> Vec<Term> {
    (0..=d).map(|p| Term(vec![p as u8])).collect()
}

/// A least-squares fit.
#[derive(Debug, Clone)]
pub struct Fit {
    /// Terms fitted (aliased ones left out), in model order.
    pub terms: Vec<Term>,
    /// Terms that are linear combinations of earlier ones in this design.
    pub aliased: Vec<Term>,
    /// Coefficients (coded units).
    pub coef: Vec<f64>,
    /// (X^T X)^-1 of the fitted terms.
    pub xtx_inv: DMatrix<f64>,
    /// Observations.
    pub n: usize,
    /// Residual degrees of freedom.
    pub df_res: usize,
    /// Residual sum of squares (may overflow to inf for a hugely scaled response: the
    /// statistics come from `sse_s` and `sst_s`).
    pub sse: f64,
    /// Corrected total sum of squares (see `sse`).
    pub sst: f64,
    /// The power of two the response was divided by for the fit (1 unless its values are
    /// beyond 2^+-400, where squares would overflow or underflow).
    pub scale: f64,
    /// Residual sum of squares of y / scale.
    pub sse_s: f64,
    /// Corrected total sum of squares of y / scale.
    pub sst_s: f64,
    /// Mean of y.
    pub mean: f64,
    /// Fitted values.
    pub fitted: Vec<f64>,
    /// Residuals y - y hat.
    pub residuals: Vec<f64>,
    /// Leverages h_ii.
    pub leverage: Vec<f64>,
}

/// The relative tolerance below which a column adds no rank (aliasing).
const ALIAS_TOL: f64 = 1e-10;

fn design_matrix(x: &[Vec<f64>], terms: &[Term]) -> DMatrix<f64> {
    DMatrix::from_fn(x.len(), terms.len(), |i, j| terms[j].eval(&x[i]))
}

/// Fit the terms to (x coded, y); aliased terms are detected (a column adding no rank to the
/// earlier ones) and left out. Err when fewer observations than terms remain.
pub fn fit(x: &[Vec<f64>], y: &[f64], model: &[Term]) -> Result<Fit, String> {
    let n = y.len();
    if n == 0 || model.is_empty() {
        return Err("no rows with a value to fit".into());
    }
    if let Some(i) = y.iter().position(|v| !v.is_finite()) {
        return Err(format!("observation {} is not a finite number ({})", i + 1, y[i]));
    }
    if let Some(i) = x.iter().position(|r| r.iter().any(|v| !v.is_finite())) {
        return Err(format!("point {} has a coded factor value that is not a finite number ({:?})", i + 1, x[i]));
    }
    let scale = response_scale(y);
    let y_s: Vec<f64> = y.iter().map(|v| v / scale).collect();
    if model.iter().any(|t| design_matrix(x, std::slice::from_ref(t)).iter().any(|v| !v.is_finite())) {
        return Err("a term's column overflows floating point at these factor values".into());
    }
    // Keep terms in order while each adds rank (relative to the largest singular value).
    let mut kept: Vec<Term> = vec![];
    let mut aliased = vec![];
    for t in model {
        let mut cand = kept.clone();
        cand.push(t.clone());
        let m = design_matrix(x, &cand);
        let sv = m.clone().svd(false, false).singular_values;
        let max = sv.iter().cloned().fold(0.0, f64::max);
        let rank = sv.iter().filter(|&&s| s > ALIAS_TOL * max.max(1e-300)).count();
        if rank == cand.len() {
            kept = cand;
        } else {
            aliased.push(t.clone());
        }
    }
    let p = kept.len();
    if n < p {
        return Err(format!("{n} observations for {p} terms: the model cannot be fitted"));
    }
    let xm = design_matrix(x, &kept);
    let yv = DVector::from_column_slice(&y_s);
    let svd = xm.clone().svd(true, true);
    let u = svd.u.as_ref().expect("u computed");
    let vt = svd.v_t.as_ref().expect("v_t computed");
    let s = &svd.singular_values;
    // b = V S^-1 U^T y.
    let uty = u.transpose() * &yv;
    let mut w = DVector::zeros(p);
    for k in 0..p {
        w[k] = uty[k] / s[k];
    }
    let b = vt.transpose() * w;
    let fitted = &xm * &b;
    let res = &yv - &fitted;
    let sse_s = res.dot(&res);
    let mean_s = y_s.iter().sum::<f64>() / n as f64;
    let sst_s: f64 = y_s.iter().map(|v| (v - mean_s) * (v - mean_s)).sum();
    // (X^T X)^-1 = V S^-2 V^T; h_ii = sum_k U_ik^2.
    let mut s2 = DMatrix::zeros(p, p);
    for k in 0..p {
        s2[(k, k)] = 1.0 / (s[k] * s[k]);
    }
    let xtx_inv = vt.transpose() * s2 * vt;
    let leverage = (0..n).map(|i| (0..p).map(|k| u[(i, k)] * u[(i, k)]).sum()).collect();
    Ok(Fit {
        terms: kept,
        aliased,
        coef: b.iter().map(|v| v * scale).collect(),
        xtx_inv,
        n,
        df_res: n - p,
        sse: sse_s * scale * scale,
        sst: sst_s * scale * scale,
        scale,
        sse_s,
        sst_s,
        mean: mean_s * scale,
        fitted: fitted.iter().map(|v| v * scale).collect(),
        residuals: res.iter().map(|v| v * scale).collect(),
        leverage,
    })
}

/// The power of two a response is divided by for its fit: 1 where its largest magnitude is
/// within 2^+-400 (squares and their sums stay in range; the fit is then bit for bit the
/// unscaled one), else the power of two nearest it. Dividing by a power of two is exact.
pub fn response_scale(y: &[f64]) -> f64 {
    let m = y.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    if m == 0.0 || (2f64.powi(-400)..=2f64.powi(400)).contains(&m) {
        return 1.0;
    }
    let e = (m.log2().round() as i64).clamp(-1022, 1023);
    f64::from_bits(((e + 1023) as u64) << 52)
}

/// Two-sided p-value of a t statistic with `df` degrees of freedom.
pub fn t_p(t: f64, df: usize) -> f64 {
    if df == 0 || !t.is_finite() {
        return f64::NAN;
    }
    match StudentsT::new(0.0, 1.0, df as f64) {
        Ok(d) => 2.0 * (1.0 - d.cdf(t.abs())),
        Err(_) => f64::NAN,
    }
}

/// Upper-tail p-value of an F statistic.
pub fn f_p(f: f64, df1: usize, df2: usize) -> f64 {
    if df1 == 0 || df2 == 0 || !f.is_finite() || f < 0.0 {
        return f64::NAN;
    }
    match FisherSnedecor::new(df1 as f64, df2 as f64) {
        Ok(d) => 1.0 - d.cdf(f),
        Err(_) => f64::NAN,
    }
}

/// The two-sided 95 % quantile of Student's t.
pub fn t975(df: usize) -> f64 {
    if df == 0 {
        return f64::NAN;
    }
    StudentsT::new(0.0, 1.0, df as f64).map(|d| d.inverse_cdf(0.975)).unwrap_or(f64::NAN)
}

impl Fit {
    /// Terms fitted.
    pub fn p(&self) -> usize {
        self.terms.len()
    }
    /// Residual mean square (NaN without residual degrees of freedom).
    pub fn mse(&self) -> f64 {
        self.mse_s() * self.scale * self.scale
    }
    /// Residual mean square of y / scale.
    pub fn mse_s(&self) -> f64 {
        if self.df_res == 0 {
            f64::NAN
        } else {
            self.sse_s / self.df_res as f64
        }
    }
    /// Standard errors of the coefficients.
    pub fn se(&self) -> Vec<f64> {
        (0..self.p()).map(|j| (self.mse_s() * self.xtx_inv[(j, j)]).sqrt() * self.scale).collect()
    }
    /// t statistics.
    pub fn t(&self) -> Vec<f64> {
        self.coef.iter().zip(self.se()).map(|(b, s)| b / s).collect()
    }
    /// p-values of the t statistics.
    pub fn p_values(&self) -> Vec<f64> {
        self.t().iter().map(|&t| t_p(t, self.df_res)).collect()
    }
    /// R^2.
    pub fn r2(&self) -> f64 {
        1.0 - self.sse_s / self.sst_s
    }
    /// Adjusted R^2.
    pub fn r2_adj(&self) -> f64 {
        if self.df_res == 0 {
            return f64::NAN;
        }
        1.0 - (1.0 - self.r2()) * (self.n - 1) as f64 / self.df_res as f64
    }
    /// PRESS = sum (e_i / (1 - h_ii))^2 (NaN when a point has leverage 1: the fit passes
    /// through it whatever its value).
    pub fn press(&self) -> f64 {
        self.press_s() * self.scale * self.scale
    }
    /// PRESS of y / scale.
    pub fn press_s(&self) -> f64 {
        let mut s = 0.0;
        for (e, h) in self.residuals.iter().zip(&self.leverage) {
            if 1.0 - h <= 1e-10 {
                return f64::NAN;
            }
            s += (e / self.scale / (1.0 - h)).powi(2);
        }
        s
    }
    /// Predicted R^2 = 1 - PRESS / SS_total.
    pub fn r2_pred(&self) -> f64 {
        1.0 - self.press_s() / self.sst_s
    }
    /// Std. dev. = sqrt(MS_residual).
    pub fn std_dev(&self) -> f64 {
        self.mse_s().sqrt() * self.scale
    }
    /// Adeq Precision: the range of the fitted values over the average standard error of a
    /// prediction, sqrt(p MS_res / n) (> 4 is adequate, Design-Expert).
    pub fn adeq_precision(&self) -> f64 {
        let (lo, hi) = self.fitted.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
        (hi - lo) / self.scale / (self.p() as f64 * self.mse_s() / self.n as f64).sqrt()
    }
    /// Overall F of the model against the mean, and its p.
    pub fn f_overall(&self) -> (f64, f64) {
        let df1 = self.p() - 1;
        let f = ((self.sst_s - self.sse_s) / df1 as f64) / self.mse_s();
        (f, f_p(f, df1, self.df_res))
    }
    /// Prediction at coded x: (y hat, standard error of the mean, 95 % prediction interval).
    pub fn predict(&self, x: &[f64]) -> (f64, f64, (f64, f64)) {
        let f = DVector::from_iterator(self.p(), self.terms.iter().map(|t| t.eval(x)));
        let yhat = f.iter().zip(&self.coef).map(|(a, b)| a * b).sum::<f64>();
        let q = (f.transpose() * &self.xtx_inv * &f)[(0, 0)];
        let se_mean = (self.mse_s() * q).sqrt() * self.scale;
        let half = t975(self.df_res) * (self.mse_s() * (1.0 + q)).sqrt() * self.scale;
        (yhat, se_mean, (yhat - half, yhat + half))
    }
    /// The fitted value at coded x.
    pub fn value(&self, x: &[f64]) -> f64 {
        self.terms.iter().zip(&self.coef).map(|(t, b)| b * t.eval(x)).sum()
    }
}
