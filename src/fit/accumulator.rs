//! Pressure-volume fit of an actuator (seed 000 eq. 3, 5, 6): P = sum_{n=1..n_f} c_n (V - 1)^n
//! by linear least squares (nalgebra SVD, no normal equations), the order raised until the
//! relative change of the residual, e(n) = |res(n) - res(n-1)| / res(n-1) (eq. 5, with
//! res = ||P - X c||_2, eq. 6), falls below a threshold (seed: 2.5 %).
//!
//! Reading of eq. 5-6 (the seed says "increased until a residual less than 2.5 % was
//! reached"): the order n_f is the last one that still improved the residual by at least the
//! threshold, i.e. the smallest n - 1 with e(n) < threshold; raising the order further would
//! only fit noise. Data generated from Table III (order 4) plus noise select order 4 this way.

use super::{err, Table};
use crate::error::Error;
use nalgebra::{DMatrix, DVector};

/// Largest volume coefficient V = volume / Vref taken (an actuator that grows a
/// million-fold is a unit mistake).
const MAX_V: f64 = 1e6;
/// Largest pressure taken, Pa (a million bar; far beyond any elastomer).
const MAX_PA: f64 = 1e11;

/// Options of `softsweep fit accumulator`.
#[derive(Debug, Clone)]
pub struct AccumulatorFitOptions {
    /// Volume-coefficient column (default: the first whose name starts with `v`).
    pub volume_column: Option<String>,
    /// Pressure column (default: the first whose name starts with `p`).
    pub pressure_column: Option<String>,
    /// Pressure unit of the data (else from the header, e.g. `pressure [kPa]`).
    pub unit: Option<String>,
    /// Relative residual change that stops raising the order (seed: 0.025).
    pub threshold: f64,
    /// Highest order tried.
    pub max_order: usize,
}

impl Default for AccumulatorFitOptions {
    fn default() -> Self {
        AccumulatorFitOptions { volume_column: None, pressure_column: None, unit: None, threshold: 0.025, max_order: 8 }
    }
}

/// One order's least-squares fit.
#[derive(Debug, Clone, serde::Serialize)]
pub struct OrderFit {
    /// Order n (number of coefficients).
    pub order: usize,
    /// c_1 .. c_n in the data's pressure unit.
    pub coefficients: Vec<f64>,
    /// res(n), eq. 6, in the data's unit.
    pub residual: f64,
    /// e(n), eq. 5 (None for the first order).
    pub change: Option<f64>,
}

/// The result of `softsweep fit accumulator`.
#[derive(Debug, Clone, serde::Serialize)]
pub struct AccumulatorFit {
    /// Data points.
    pub points: usize,
    /// Pressure unit of the coefficients.
    pub unit: String,
    /// Every order tried.
    pub orders: Vec<OrderFit>,
    /// The selected order.
    pub selected: usize,
    /// Whether the selected polynomial increases monotonically over the data's volume range
    /// (dP/dV > 0 at 1,001 points).
    pub monotone: bool,
    /// Volume range of the data.
    pub v_range: (f64, f64),
}

impl AccumulatorFit {
    /// The selected order's fit.
    pub fn best(&self) -> &OrderFit {
        &self.orders[self.selected - 1]
    }
    /// A `[[accumulators]]` table ready to paste into a scene.
    pub fn toml(&self) -> String {
        let c: Vec<String> = self.best().coefficients.iter().map(|c| format!("{c:.6e}")).collect();
        format!("[[accumulators]]\nunit = \"{}\"\ncoefficients = [{}]\n", self.unit, c.join(", "))
    }
}

/// Least squares P = X c with X_kj = x_k^(j+1), by SVD on scaled data (x / max|x| and
/// P / max|P|, so that no power over- or underflows whatever the data's magnitude); returns
/// (c, res) in the data's units, or None when this order's coefficients cannot be represented
/// in f64 (max|x|^order out of range).
fn lsq(x: &[f64], p: &[f64], order: usize) -> Option<(Vec<f64>, f64)> {
    let m = x.len();
    let xm = x.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let pm = p.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let span = xm.powi(order as i32);
    if !(xm > 0.0 && pm > 0.0 && span.is_finite() && span > 0.0) {
        return None;
    }
    let a = DMatrix::from_fn(m, order, |k, j| (x[k] / xm).powi(j as i32 + 1));
    let b = DVector::from_iterator(m, p.iter().map(|v| v / pm));
    let svd = a.clone().svd(true, true);
    let cs = svd.solve(&b, 1e-12 * svd.singular_values.max()).ok()?;
    let r = (&a * &cs - &b).norm() * pm;
    let c: Vec<f64> = cs.iter().enumerate().map(|(j, c)| c * pm / xm.powi(j as i32 + 1)).collect();
    (c.iter().zip(cs.iter()).all(|(c, s)| c.is_finite() && (*c != 0.0 || *s == 0.0)) && r.is_finite()).then_some((c, r))
}

/// Fit a table.
pub fn fit(t: &Table, opt: &AccumulatorFitOptions) -> Result<AccumulatorFit, Error> {
    if !(opt.threshold > 0.0 && opt.threshold < 1.0) {
        return Err(Error::Override { arg: format!("--threshold {}", opt.threshold), message: "expected a number in (0, 1)".into() });
    }
    let (vk, _) = t.column(opt.volume_column.as_deref(), &["v"], "volume-coefficient")?;
    let (pk, unit_h) = t.column(opt.pressure_column.as_deref(), &["p"], "pressure")?;
    if vk == pk {
        return Err(err(&t.file, None, format!("the volume and pressure columns are both `{}`", t.names[vk])));
    }
    let (unit, scale) = super::pressure_scale(&t.file, opt.unit.as_deref(), unit_h.as_deref())?;
    let (v, p) = (&t.cols[vk], &t.cols[pk]);
    let m = v.len();
    if m < 3 {
        return Err(err(&t.file, t.lines.last().copied(), format!("{m} data points; at least 3 are needed (order 2 and a residual)")));
    }
    let lo = v.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = v.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    if !(hi > lo) {
        return Err(err(&t.file, Some(t.lines[0]), format!("column `{}` is constant ({lo}): no curve to fit", t.names[vk])));
    }
    if p.iter().all(|x| *x == p[0]) {
        return Err(err(&t.file, Some(t.lines[0]), format!("column `{}` is constant ({}): no curve to fit", t.names[pk], p[0])));
    }
    if let Some(k) = v.iter().position(|x| *x <= 0.0) {
        return Err(err(&t.file, Some(t.lines[k]), format!("volume coefficient {} <= 0; expected V = volume / Vref > 0", v[k])));
    }
    if let Some(k) = v.iter().position(|x| *x > MAX_V) {
        return Err(err(&t.file, Some(t.lines[k]), format!("volume coefficient {} is not a volume ratio: expected V = volume / Vref in (0, {MAX_V:e}] (volumes in m^3 or ml? divide by the reference volume)", super::num(v[k]))));
    }
    if let Some(k) = p.iter().position(|x| !(x * scale).is_finite() || (x * scale).abs() > MAX_PA) {
        return Err(err(&t.file, Some(t.lines[k]), format!("pressure {} {unit} is {} Pa, out of range (at most {MAX_PA:e} Pa)", super::num(p[k]), super::num(p[k] * scale))));
    }
    let x: Vec<f64> = v.iter().map(|v| v - 1.0).collect();
    // At most m - 1 coefficients (one degree of freedom left for the residual), and at most
    // the order a scene takes.
    let max_order = opt.max_order.clamp(1, (m - 1).min(crate::models::robot::equations::MAX_ORDER));
    let mut orders: Vec<OrderFit> = vec![];
    for n in 1..=max_order {
        let Some((c, r)) = lsq(&x, p, n) else { break };
        let change = orders.last().map(|o: &OrderFit| if o.residual > 0.0 { (r - o.residual).abs() / o.residual } else { 0.0 });
        orders.push(OrderFit { order: n, coefficients: c, residual: r, change });
    }
    // The last order that still improved the residual by at least the threshold; an order
    // whose residual is at the rounding level of the data fits it exactly and ends the search
    // (beyond it e(n) compares rounding errors).
    let pm = p.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let pnorm = pm * p.iter().map(|v| (v / pm) * (v / pm)).sum::<f64>().sqrt();
    let exact = orders.iter().find(|o| o.residual <= 1e-12 * pnorm).map(|o| o.order);
    if orders.is_empty() {
        return Err(err(
            &t.file,
            None,
            format!("no polynomial in V - 1 can be represented in floating point for this data (|V - 1| up to {:e}); expected volume coefficients V = volume / Vref near 1", x.iter().fold(0.0f64, |a, v| a.max(v.abs()))),
        ));
    }
    let by_change = orders.iter().find(|o| o.change.is_some_and(|e| e < opt.threshold)).map(|o| o.order - 1);
    let selected = match (exact, by_change) {
        (Some(a), Some(b)) => a.min(b),
        (a, b) => a.or(b).unwrap_or(orders.len()),
    }
    .max(1);
    let c = &orders[selected - 1].coefficients;
    let monotone = (0..=1000).all(|k| {
        let xv = lo - 1.0 + (hi - lo) * k as f64 / 1000.0;
        let d: f64 = c.iter().enumerate().map(|(j, cj)| (j as f64 + 1.0) * cj * xv.powi(j as i32)).sum();
        d > 0.0
    });
    Ok(AccumulatorFit { points: m, unit, orders, selected, monotone, v_range: (lo, hi) })
}
