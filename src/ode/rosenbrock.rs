//! Adaptive Rosenbrock integration (linearly implicit, L-stable for RODAS3) using the
//! system's tridiagonal Jacobian: each stage is one O(N) tridiagonal solve. Dense output is
//! the cubic Hermite interpolant through both ends of the step.

use super::tableau::RosenbrockTableau;
use super::{all_finite, error_norm, h_min, initial_step, Budget, Controller, Dense, Failure, Observer, OdeSystem, Stats};
use super::tridiag::TridiagLu;
use crate::real::Real;

const MAX_STAGES: usize = 6;

/// Integrate from t0 to t1 (see [`RosenbrockTableau`] for the step formulas).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn adaptive<T: Real, const N: usize, S: OdeSystem<T, N>, O: Observer<T, N>>(
    tab: &RosenbrockTableau,
    sys: &S,
    t0: T,
    t1: T,
    y0: [T; N],
    rtol: T,
    atol: T,
    obs: &mut O,
    stats: &mut Stats,
    budget: &mut Budget,
) -> Result<[T; N], Failure> {
    let span = t1 - t0;
    if span <= T::zero() {
        return Ok(y0);
    }
    let mut y = y0;
    // f and J at the same point share their pressure evaluations (rhs_jac).
    let (mut f0, mut jac, mut ft) = sys.rhs_jac_dfdt(t0, &y);
    stats.rhs_evals += 1;
    stats.jac_evals += 1;
    if !all_finite(&f0) {
        return Err(Failure::NonFinite);
    }
    let mut h = initial_step(sys, t0, &y, &f0, tab.est_order + 1, rtol, atol, span, stats);
    let mut ctrl = Controller::<T>::new(tab.est_order, 0.0);
    let mut t = t0;
    let done_tol = h_min(t1, span);
    let gamma = T::c(tab.gamma);
    // The Jacobian and df/dt at (t, y) are reused across rejected steps.
    loop {
        let remaining = t1 - t;
        if remaining <= done_tol {
            return Ok(y);
        }
        let mut last = false;
        if t + h * T::c(1.01) >= t1 {
            h = remaining;
            last = true;
        }
        if budget.steps_left == 0 {
            return Err(Failure::MaxSteps);
        }
        budget.steps_left -= 1;
        let lu = match jac.factor_shifted(T::one() / (h * gamma)) {
            Some(lu) => lu,
            None => {
                stats.rejected += 1;
                h = h * T::c(0.25);
                if h < h_min(t, span * T::c(1e-6)) {
                    return Err(Failure::StepTooSmall);
                }
                continue;
            }
        };
        let (y1, e) = stage_solve(tab, sys, t, h, &y, &f0, &ft, &lu, stats);
        let finite = all_finite(&y1) && all_finite(&e);
        let err = if finite { error_norm(&e, &y, &y1, rtol, atol) } else { T::infinity() };
        let (accept, hnew) = ctrl.decide(h, err);
        if accept {
            let t_end = if last { t1 } else { t + h };
            let (f1, j1, ft1) = sys.rhs_jac_dfdt(t_end, &y1);
            stats.rhs_evals += 1;
            if !all_finite(&f1) {
                return Err(Failure::NonFinite);
            }
            stats.steps += 1;
            obs.step(&Dense::hermite(t, t_end - t, &y, &f0, &y1, &f1));
            t = t_end;
            y = y1;
            f0 = f1;
            h = hnew;
            if t < t1 {
                jac = j1;
                ft = ft1;
                stats.jac_evals += 1;
            }
        } else {
            stats.rejected += 1;
            h = hnew;
            if h < h_min(t, span * T::c(1e-6)) {
                return Err(if !finite { Failure::NonFinite } else { Failure::StepTooSmall });
            }
        }
    }
}

/// The stages of one step of size h from (t, y) with f0 = f(t, y), df/dt = ft and the factored
/// matrix `lu` = I/(h gamma) - J. Returns (y1, error estimate).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn stage_solve<T: Real, const N: usize, S: OdeSystem<T, N>>(
    tab: &RosenbrockTableau,
    sys: &S,
    t: T,
    h: T,
    y: &[T; N],
    f0: &[T; N],
    ft: &[T; N],
    lu: &TridiagLu<T, N>,
    stats: &mut Stats,
) -> ([T; N], [T; N]) {
    let y = *y;
    let f0 = *f0;
    let mut k = [[T::zero(); N]; MAX_STAGES];
    let mut fs = f0;
    let inv_h = T::one() / h;
    for s in 0..tab.stages {
        if s > 0 && tab.new_f[s] {
        let mut ys = y;
        for (j, &a) in tab.a[s].iter().enumerate() {
            if a != 0.0 {
            let a = T::c(a);
            for i in 0..N {
                ys[i] += a * k[j][i];
            }
            }
        }
        fs = sys.rhs(t + T::c(tab.alpha[s]) * h, &ys);
        stats.rhs_evals += 1;
        }
        let mut b = fs;
        for (j, &c) in tab.c[s].iter().enumerate() {
        if c != 0.0 {
            let c = T::c(c) * inv_h;
            for i in 0..N {
            b[i] += c * k[j][i];
            }
        }
        }
        if tab.gamma_i[s] != 0.0 {
        let g = T::c(tab.gamma_i[s]) * h;
        for i in 0..N {
            b[i] += g * ft[i];
        }
        }
        k[s] = lu.solve(&b);
    }
    let mut y1 = y;
    let mut e = [T::zero(); N];
    for s in 0..tab.stages {
        let (m, w) = (tab.m[s], tab.e[s]);
        for i in 0..N {
        if m != 0.0 {
            y1[i] += T::c(m) * k[s][i];
        }
        if w != 0.0 {
            e[i] += T::c(w) * k[s][i];
        }
        }
    }
    (y1, e)
}

/// Fixed-step integration (no error control), for convergence-order studies.
#[allow(clippy::too_many_arguments)]
pub fn fixed_step<T: Real, const N: usize, S: OdeSystem<T, N>, O: Observer<T, N>>(
    tab: &RosenbrockTableau,
    sys: &S,
    t0: T,
    t1: T,
    y0: [T; N],
    dt: T,
    obs: &mut O,
    stats: &mut Stats,
) -> Result<[T; N], Failure> {
    let span = t1 - t0;
    let n = (span / dt - T::c(1e-9)).ceil().max(T::one());
    let steps = n.to_u64().unwrap_or(u64::MAX);
    let mut y = y0;
    let mut f0 = sys.rhs(t0, &y);
    stats.rhs_evals += 1;
    let mut ta = t0;
    for s in 0..steps {
        let tb = if s + 1 == steps { t1 } else { t0 + span * (T::c((s + 1) as f64) / n) };
        let h = tb - ta;
        let jac = sys.jacobian(ta, &y);
        let ft = sys.dfdt(ta, &y);
        stats.jac_evals += 1;
        let lu = jac.factor_shifted(T::one() / (h * T::c(tab.gamma))).ok_or(Failure::NonFinite)?;
        let (y1, _) = stage_solve(tab, sys, ta, h, &y, &f0, &ft, &lu, stats);
        let f1 = sys.rhs(tb, &y1);
        stats.rhs_evals += 1;
        stats.steps += 1;
        if !all_finite(&y1) {
            return Err(Failure::NonFinite);
        }
        obs.step(&Dense::hermite(ta, h, &y, &f0, &y1, &f1));
        y = y1;
        f0 = f1;
        ta = tb;
    }
    Ok(y)
}
