//! Warped time after a breakpoint of the input: the interval [0, tau] of a piece is integrated
//! in s with t = s^2 ([`warp_map`], [`unwarp`]), dy/ds = 2 s f(s^2, y).
//!
//! Why: right after a jump of the source pressure, a valve whose pressure difference was zero
//! starts to flow like a root of the elapsed time. In the serial chain of seed 000 (eq. 21,
//! q_i = K_i sgn(dP_i) sqrt(|dP_i|)) with the actuators drained, dP_1 jumps, so V_1 is smooth
//! in t; dP_2 = P_1 - P_2 grows like t, so q_2 ~ t^(1/2) and V_2 ~ t^(3/2); then
//! dP_3 ~ t^(3/2), q_3 ~ t^(3/4) and V_3 ~ t^(7/4). In t the embedded error estimate of a
//! Rosenbrock step sees the unbounded derivatives of t^(3/2) and the controller crowds steps at
//! every edge (docs/PERFORMANCE.md: a third of the steps sat in the first 10 ms after an edge,
//! and most of the default sweep's error in J_vol came from there). In s = t^(1/2) the leading
//! terms are V_1 ~ s^2, V_2 ~ s^3 (polynomials RODAS4's third-order estimate integrates
//! exactly) and V_3 ~ s^(7/2), whose fourth derivative grows only like s^(-1/2). t = s^4
//! would make the three-segment expansion analytic (s^4, s^6, s^7) but its terms of degree > 3
//! hold every step to the estimate: measured on the default sweep, 5.55 M steps with s^4 and
//! 4.96 M with s^2, the same J_vol error. A ramp's kink (dP_1 ~ t) or a longer chain leave
//! higher roots: the warp makes them smoother, not smooth.
//!
//! The integrators know nothing of this: [`Warped`] is an ordinary [`OdeSystem`] in s, and
//! [`WarpObserver`] marks each step's dense output, whose times observers read with
//! [`Dense::time`] and [`Dense::theta_at`]. The WGSL kernel (shaders/robot/adaptive.wgsl)
//! forms the same products.

use super::{integrate, Budget, Dense, Failure, Method, Observer, OdeSystem, Stats, Tridiag};
use crate::real::Real;

/// t = s^2 and dt/ds = 2 s (the one place, with [`unwarp`], that fixes the power).
#[inline(always)]
pub fn warp_map<T: Real>(s: T) -> (T, T) {
    (s * s, T::c(2.0) * s)
}

/// s of time t >= 0: the inverse of [`warp_map`].
#[inline(always)]
pub fn unwarp<T: Real>(t: T) -> T {
    t.max(T::zero()).sqrt()
}

/// The system y' = f(t, y) in the warped variable: dy/ds = 2 s f(s^2, y).
pub struct Warped<'a, S> {
    /// The system in t.
    pub sys: &'a S,
}

impl<T: Real, const N: usize, S: OdeSystem<T, N>> OdeSystem<T, N> for Warped<'_, S> {
    #[inline(always)]
    fn rhs(&self, s: T, y: &[T; N]) -> [T; N] {
        let (t, g) = warp_map(s);
        let mut f = self.sys.rhs(t, y);
        for v in f.iter_mut() {
            *v *= g;
        }
        f
    }
    fn jacobian(&self, s: T, y: &[T; N]) -> Tridiag<T, N> {
        self.rhs_jac(s, y).1
    }
    #[inline(always)]
    fn rhs_jac(&self, s: T, y: &[T; N]) -> ([T; N], Tridiag<T, N>) {
        let (t, g) = warp_map(s);
        let (mut f, mut j) = self.sys.rhs_jac(t, y);
        for v in f.iter_mut().chain(j.sub.iter_mut()).chain(j.diag.iter_mut()).chain(j.sup.iter_mut()) {
            *v *= g;
        }
        (f, j)
    }
    /// d/ds of 2 s f(s^2, y) at fixed y: 2 f + (2 s)^2 df/dt.
    fn dfdt(&self, s: T, y: &[T; N]) -> [T; N] {
        let (t, _) = warp_map(s);
        dfds(s, &self.sys.rhs(t, y), &self.sys.dfdt(t, y))
    }
    /// As [`Warped::rhs_jac`] and [`Warped::dfdt`], with the f of df/ds taken from the
    /// inner system's `rhs_jac` (one evaluation of f fewer per step; the WGSL kernel does the
    /// same).
    #[inline(always)]
    fn rhs_jac_dfdt(&self, s: T, y: &[T; N]) -> ([T; N], Tridiag<T, N>, [T; N]) {
        let (t, g) = warp_map(s);
        // f and df/dt of the system in t; then the warped system's f = 2 s f_t and J = 2 s J_t.
        let (f_t, mut j, dfdt_t) = self.sys.rhs_jac_dfdt(t, y);
        let o = dfds(s, &f_t, &dfdt_t);
        let mut f = f_t;
        for v in f.iter_mut().chain(j.sub.iter_mut()).chain(j.diag.iter_mut()).chain(j.sup.iter_mut()) {
            *v *= g;
        }
        (f, j, o)
    }
}

/// d/ds of 2 s f(s^2, y) from f and df/dt at t = s^2: 2 f + (2 s)^2 df/dt.
#[inline(always)]
fn dfds<T: Real, const N: usize>(s: T, f: &[T; N], ft: &[T; N]) -> [T; N] {
    let (_, g) = warp_map(s);
    let gp = T::c(2.0);
    let mut o = [T::zero(); N];
    for i in 0..N {
        o[i] = gp * f[i] + g * g * ft[i];
    }
    o
}

/// Forwards each step to `obs` with its dense output marked as warped.
pub struct WarpObserver<'a, O>(pub &'a mut O);

impl<T: Real, const N: usize, O: Observer<T, N>> Observer<T, N> for WarpObserver<'_, O> {
    #[inline]
    fn step(&mut self, d: &Dense<T, N>) {
        let mut w = *d;
        w.warped = true;
        self.0.step(&w);
    }
}

/// Integrate `sys` over t in [0, tau] in the warped variable s in [0, sqrt(tau)], reporting
/// each step to `obs` (whose dense output then reads t through [`Dense::time`]).
#[allow(clippy::too_many_arguments)]
pub fn integrate_warped<T: Real, const N: usize, S: OdeSystem<T, N>, O: Observer<T, N>>(
    method: &Method,
    sys: &S,
    tau: T,
    y0: [T; N],
    obs: &mut O,
    stats: &mut Stats,
    budget: &mut Budget,
) -> Result<[T; N], Failure> {
    let s1 = unwarp(tau);
    integrate(method, &Warped { sys }, T::zero(), s1, y0, &mut WarpObserver(obs), stats, budget)
}
