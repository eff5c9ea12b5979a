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

/// Least squares P = X c with X_kj = x_k^(j+1), by SVD; returns (c, res).
fn lsq(x: &[f64], p: &[f64], order: usize) -> Option<(Vec<f64>, f64)> {
    let m = x.len();
    let a = DMatrix::from_fn(m, order, |k, j| x[k].powi(j as i32 + 1));
    let b = DVector::from_column_slice(p);
    let svd = a.clone().svd(true, true);
    let c = svd.solve(&b, 1e-12 * svd.singular_values.max()).ok()?;
    let r = (&a * &c - &b).norm();
    c.iter().all(|v| v.is_finite()).then(|| (c.iter().copied().collect(), r))
}

/// Fit a table.
pub fn fit(t: &Table, opt: &AccumulatorFitOptions) -> Result<AccumulatorFit, Error> {
    let (vk, _) = t.column(opt.volume_column.as_deref(), &["v"], "volume-coefficient")?;
    let (pk, unit_h) = t.column(opt.pressure_column.as_deref(), &["p"], "pressure")?;
    if vk == pk {
        return Err(err(&t.file, None, format!("the volume and pressure columns are both `{}`", t.names[vk])));
    }
    let (unit, _) = super::pressure_scale(&t.file, opt.unit.as_deref(), unit_h.as_deref())?;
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
    let x: Vec<f64> = v.iter().map(|v| v - 1.0).collect();
    // At most m - 1 coefficients (one degree of freedom left for the residual).
    let max_order = opt.max_order.min(m - 1).max(1);
    let mut orders: Vec<OrderFit> = vec![];
    for n in 1..=max_order {
        let Some((c, r)) = lsq(&x, p, n) else { break };
        let change = orders.last().map(|o: &OrderFit| if o.residual > 0.0 { (r - o.residual).abs() / o.residual } else { 0.0 });
        orders.push(OrderFit { order: n, coefficients: c, residual: r, change });
    }
    // The last order that still improved the residual by at least the threshold; an order
    // whose residual is at the rounding level of the data fits it exactly and ends the search
    // (beyond it e(n) compares rounding errors).
    let pnorm = p.iter().map(|v| v * v).sum::<f64>().sqrt();
    let exact = orders.iter().find(|o| o.residual <= 1e-12 * pnorm).map(|o| o.order);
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
