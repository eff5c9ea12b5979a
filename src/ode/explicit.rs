//! Explicit Runge-Kutta integrators driven by an [`ExplicitTableau`]: fixed step (RK4) and
//! adaptive embedded pairs (Dormand-Prince 5(4)).

use super::tableau::ExplicitTableau;
use super::{
    all_finite, error_norm, h_min, initial_step, Budget, Controller, Dense, Failure, Observer, OdeSystem, Stats,
};
use crate::real::Real;

const MAX_STAGES: usize = 7;

/// Stages of one step; returns (y1, k).
#[inline(always)]
fn stages<T: Real, const N: usize, S: OdeSystem<T, N>>(
    tab: &ExplicitTableau,
    sys: &S,
    t: T,
    y: &[T; N],
    f0: &[T; N],
    h: T,
    stats: &mut Stats,
) -> [[T; N]; MAX_STAGES] {
    let mut k = [[T::zero(); N]; MAX_STAGES];
    k[0] = *f0;
    for s in 1..tab.stages {
        let mut ys = *y;
        for (j, &a) in tab.a[s].iter().enumerate() {
            if a != 0.0 {
                let a = T::c(a) * h;
                for i in 0..N {
                    ys[i] += a * k[j][i];
                }
            }
        }
        k[s] = sys.rhs(t + T::c(tab.c[s]) * h, &ys);
        stats.rhs_evals += 1;
    }
    k
}

#[inline(always)]
fn combine<T: Real, const N: usize>(y: &[T; N], h: T, w: &[f64], k: &[[T; N]; MAX_STAGES]) -> [T; N] {
    let mut out = *y;
    for (s, &b) in w.iter().enumerate() {
        if b != 0.0 {
            let b = T::c(b) * h;
            for i in 0..N {
                out[i] += b * k[s][i];
            }
        }
    }
    out
}

/// Fixed-step integration from t0 to t1 with n = ceil((t1 - t0) / dt) equal steps, cubic
/// Hermite dense output (O(h^4), consistent with RK4).
#[allow(clippy::too_many_arguments)]
pub fn fixed_step<T: Real, const N: usize, S: OdeSystem<T, N>, O: Observer<T, N>>(
    tab: &ExplicitTableau,
    sys: &S,
    t0: T,
    t1: T,
    y0: [T; N],
    dt: T,
    obs: &mut O,
    stats: &mut Stats,
    budget: &mut Budget,
) -> Result<[T; N], Failure> {
    let span = t1 - t0;
    if span <= T::zero() {
        return Ok(y0);
    }
    let n = (span / dt - T::c(1e-9)).ceil().max(T::one());
    let n_steps = n.to_u64().unwrap_or(u64::MAX);
    if n_steps > budget.steps_left {
        return Err(Failure::MaxSteps);
    }
    let mut y = y0;
    let mut f0 = sys.rhs(t0, &y);
    stats.rhs_evals += 1;
    let mut ta = t0;
    for s in 0..n_steps {
        let tb = if s + 1 == n_steps { t1 } else { t0 + span * (T::c((s + 1) as f64) / n) };
        let h = tb - ta;
        let k = stages(tab, sys, ta, &y, &f0, h, stats);
        let y1 = combine(&y, h, tab.b, &k);
        let f1 = sys.rhs(tb, &y1);
        stats.rhs_evals += 1;
        stats.steps += 1;
        budget.steps_left -= 1;
        if !all_finite(&y1) || !all_finite(&f1) {
            return Err(Failure::NonFinite);
        }
        obs.step(&Dense::hermite(ta, h, &y, &f0, &y1, &f1));
        y = y1;
        f0 = f1;
        ta = tb;
    }
    Ok(y)
}

/// Adaptive integration from t0 to t1 with an embedded pair (error weights `tab.e`), PI step
/// control and the tableau's dense output (or cubic Hermite when it has none).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn adaptive<T: Real, const N: usize, S: OdeSystem<T, N>, O: Observer<T, N>>(
    tab: &ExplicitTableau,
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
    debug_assert!(tab.fsal && tab.e.len() == tab.stages);
    let mut y = y0;
    let mut f0 = sys.rhs(t0, &y);
    stats.rhs_evals += 1;
    if !all_finite(&f0) {
        return Err(Failure::NonFinite);
    }
    let mut h = initial_step(sys, t0, &y, &f0, tab.order, rtol, atol, span, stats);
    let mut ctrl = Controller::<T>::new(tab.order - 1, 0.04);
    let mut t = t0;
    let done_tol = h_min(t1, span);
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
        let k = stages(tab, sys, t, &y, &f0, h, stats);
        // FSAL: the last stage is evaluated at y1.
        let y1 = combine(&y, h, tab.b, &k);
        let mut e = [T::zero(); N];
        for (s, &w) in tab.e.iter().enumerate() {
            if w != 0.0 {
                let w = T::c(w) * h;
                for i in 0..N {
                    e[i] += w * k[s][i];
                }
            }
        }
        let f1 = k[tab.stages - 1];
        let finite = all_finite(&y1) && all_finite(&f1);
        let err = if finite { error_norm(&e, &y, &y1, rtol, atol) } else { T::infinity() };
        let (accept, hnew) = ctrl.decide(h, err);
        if accept {
            stats.steps += 1;
            let d = if tab.d.is_empty() {
                Dense::hermite(t, h, &y, &f0, &y1, &f1)
            } else {
                let mut dense = Dense::hermite(t, h, &y, &f0, &y1, &f1);
                let mut r4 = [T::zero(); N];
                for (s, &w) in tab.d.iter().enumerate() {
                    if w != 0.0 {
                        let w = T::c(w) * h;
                        for i in 0..N {
                            r4[i] += w * k[s][i];
                        }
                    }
                }
                dense.r[4] = r4;
                dense
            };
            obs.step(&d);
            t = if last { t1 } else { t + h };
            y = y1;
            f0 = f1;
            h = hnew;
        } else {
            stats.rejected += 1;
            h = hnew;
            if h < h_min(t, span * T::c(1e-6)) {
                return Err(if !finite { Failure::NonFinite } else { Failure::StepTooSmall });
            }
        }
    }
}
