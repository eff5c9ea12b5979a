//! Method layer: integrators, dense output, step control and event location. It knows
//! nothing of robots: it integrates any [`OdeSystem`] with a tridiagonal Jacobian over one
//! smooth interval of the input (the driver in [`crate::models::robot::sim`] splits a cycle at the input's
//! discontinuities, so no method ever steps across one).

pub mod explicit;
pub mod quadrature;
pub mod rosenbrock;
pub mod tableau;
pub mod tridiag;
pub mod warp;

use crate::real::Real;
pub use tridiag::Tridiag;

/// An ODE system y' = f(t, y) of fixed dimension `N` whose Jacobian is tridiagonal
/// (a serial chain: each state couples only to its neighbours).
pub trait OdeSystem<T: Real, const N: usize> {
    /// Right-hand side f(t, y).
    fn rhs(&self, t: T, y: &[T; N]) -> [T; N];
    /// Jacobian df/dy (tridiagonal).
    fn jacobian(&self, t: T, y: &[T; N]) -> Tridiag<T, N>;
    /// Partial time derivative df/dt (zero where the input is constant).
    fn dfdt(&self, t: T, y: &[T; N]) -> [T; N];
    /// f and df/dy at the same point (systems may share work between the two).
    #[inline]
    fn rhs_jac(&self, t: T, y: &[T; N]) -> ([T; N], Tridiag<T, N>) {
        (self.rhs(t, y), self.jacobian(t, y))
    }
    /// f, df/dy and df/dt at the same point: what a Rosenbrock method needs at the start of
    /// each step (a system may share work between them: [`warp::Warped`] takes its 2 f(t, y)
    /// term of df/ds from `rhs_jac` instead of evaluating f again).
    #[inline]
    fn rhs_jac_dfdt(&self, t: T, y: &[T; N]) -> ([T; N], Tridiag<T, N>, [T; N]) {
        let (f, j) = self.rhs_jac(t, y);
        (f, j, self.dfdt(t, y))
    }
}

/// Integration method and its accuracy setting.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Method {
    /// Classic RK4 with a fixed step `dt` (shortened so that every interval ends on a step).
    Rk4 {
        /// Step size in seconds.
        dt: f64,
    },
    /// Dormand-Prince 5(4), adaptive, with 4th-order dense output.
    Dopri5 {
        /// Relative tolerance.
        rtol: f64,
        /// Absolute tolerance (on V - 1).
        atol: f64,
    },
    /// RODAS3, L-stable Rosenbrock of order 3, adaptive, tridiagonal Jacobian, Hermite dense output.
    Rodas3 {
        /// Relative tolerance.
        rtol: f64,
        /// Absolute tolerance (on V - 1).
        atol: f64,
    },
    /// RODAS4, L-stable Rosenbrock of order 4 (6 stages), otherwise as RODAS3.
    Rodas4 {
        /// Relative tolerance.
        rtol: f64,
        /// Absolute tolerance (on V - 1).
        atol: f64,
    },
}

/// Which integration method, without its setting (scenes and `--method` name one).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MethodKind {
    /// Fixed-step RK4.
    Rk4,
    /// Dormand-Prince 5(4).
    Dopri5,
    /// RODAS3.
    Rodas3,
    /// RODAS4.
    Rodas4,
}

impl MethodKind {
    /// Every method.
    pub const ALL: [MethodKind; 4] = [MethodKind::Rk4, MethodKind::Dopri5, MethodKind::Rodas3, MethodKind::Rodas4];
    /// Short name (`rk4`, `dopri5`, `rodas3`, `rodas4`).
    pub fn as_str(&self) -> &'static str {
        match self {
            MethodKind::Rk4 => "rk4",
            MethodKind::Dopri5 => "dopri5",
            MethodKind::Rodas3 => "rodas3",
            MethodKind::Rodas4 => "rodas4",
        }
    }
    /// The method a name names.
    pub fn parse(s: &str) -> Result<MethodKind, String> {
        MethodKind::ALL.into_iter().find(|m| m.as_str() == s).ok_or_else(|| format!("expected rk4, dopri5, rodas3 or rodas4, got `{s}`"))
    }
    /// The method with its setting: `dt` for RK4, `rtol` and `atol` for the adaptive ones.
    pub fn with(&self, dt: f64, rtol: f64, atol: f64) -> Method {
        match self {
            MethodKind::Rk4 => Method::Rk4 { dt },
            MethodKind::Dopri5 => Method::Dopri5 { rtol, atol },
            MethodKind::Rodas3 => Method::Rodas3 { rtol, atol },
            MethodKind::Rodas4 => Method::Rodas4 { rtol, atol },
        }
    }
}

impl Method {
    /// Which method this is.
    pub fn kind(&self) -> MethodKind {
        match self {
            Method::Rk4 { .. } => MethodKind::Rk4,
            Method::Dopri5 { .. } => MethodKind::Dopri5,
            Method::Rodas3 { .. } => MethodKind::Rodas3,
            Method::Rodas4 { .. } => MethodKind::Rodas4,
        }
    }
    /// Short name (`rk4`, `dopri5`, `rodas3`, `rodas4`).
    pub fn name(&self) -> &'static str {
        self.kind().as_str()
    }
    /// Relative tolerance of an adaptive method (None for fixed-step RK4).
    pub fn rtol(&self) -> Option<f64> {
        match *self {
            Method::Rk4 { .. } => None,
            Method::Dopri5 { rtol, .. } | Method::Rodas3 { rtol, .. } | Method::Rodas4 { rtol, .. } => Some(rtol),
        }
    }
}

/// Work counters of one case, so the speed-accuracy trade can be measured.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct Stats {
    /// Accepted steps.
    pub steps: u64,
    /// Rejected steps.
    pub rejected: u64,
    /// Right-hand-side evaluations.
    pub rhs_evals: u64,
    /// Jacobian evaluations.
    pub jac_evals: u64,
}

impl Stats {
    /// Add another counter set.
    pub fn add(&mut self, o: &Stats) {
        self.steps += o.steps;
        self.rejected += o.rejected;
        self.rhs_evals += o.rhs_evals;
        self.jac_evals += o.jac_evals;
    }
}

/// Why an integration stopped early.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Failure {
    /// The step budget was used up.
    MaxSteps,
    /// The step size fell below what the precision can resolve.
    StepTooSmall,
    /// A state or derivative became NaN or infinite.
    NonFinite,
}

/// Continuous extension of one accepted step, in the form of Hairer's `contd5`:
/// y(t0 + theta h) = r0 + theta (r1 + (1-theta) (r2 + theta (r3 + (1-theta) r4))).
/// With r4 = 0 this is the cubic Hermite interpolant through (y0, f0) and (y1, f1).
/// `t0` and `h` are in the integration variable; a step integrated in the warped variable of
/// [`warp`] (t = s^2) is `warped`, and its times are read with [`Dense::time`].
#[derive(Debug, Clone, Copy)]
pub struct Dense<T: Real, const N: usize> {
    /// Start of the step.
    pub t0: T,
    /// Step size.
    pub h: T,
    /// Coefficients r0..r4.
    pub r: [[T; N]; 5],
    /// Whether t0 and h are in the warped variable s (t = s^2).
    pub warped: bool,
}

impl<T: Real, const N: usize> Dense<T, N> {
    /// Cubic Hermite interpolant from both ends' values and slopes.
    pub fn hermite(t0: T, h: T, y0: &[T; N], f0: &[T; N], y1: &[T; N], f1: &[T; N]) -> Self {
        let mut r = [[T::zero(); N]; 5];
        for i in 0..N {
            let d = y1[i] - y0[i];
            r[0][i] = y0[i];
            r[1][i] = d;
            r[2][i] = h * f0[i] - d;
            r[3][i] = d - h * f1[i] - r[2][i];
        }
        Dense { t0, h, r, warped: false }
    }
    /// The time t at normalised step position theta (t0 + theta h, or its warp).
    #[inline]
    pub fn time(&self, theta: T) -> T {
        let s = self.t0 + theta * self.h;
        if self.warped {
            warp::warp_map(s).0
        } else {
            s
        }
    }
    /// dt/dtheta at theta (h, or h dt/ds on a warped step).
    #[inline]
    pub fn dtime(&self, theta: T) -> T {
        if self.warped {
            self.h * warp::warp_map(self.t0 + theta * self.h).1
        } else {
            self.h
        }
    }
    /// The normalised step position of time t (the inverse of [`Dense::time`]).
    #[inline]
    pub fn theta_at(&self, t: T) -> T {
        let s = if self.warped { warp::unwarp(t) } else { t };
        (s - self.t0) / self.h
    }
    /// Component `i` at normalised time theta in [0, 1].
    #[inline]
    pub fn comp(&self, i: usize, theta: T) -> T {
        let one = T::one();
        let r = &self.r;
        r[0][i] + theta * (r[1][i] + (one - theta) * (r[2][i] + theta * (r[3][i] + (one - theta) * r[4][i])))
    }
    /// The whole state at normalised time theta.
    pub fn at_theta(&self, theta: T) -> [T; N] {
        let mut y = [T::zero(); N];
        for (i, v) in y.iter_mut().enumerate() {
            *v = self.comp(i, theta);
        }
        y
    }
    /// The whole state at time t (inside the step).
    pub fn at(&self, t: T) -> [T; N] {
        self.at_theta(self.theta_at(t))
    }
    /// State at the start of the step.
    pub fn y0(&self) -> [T; N] {
        self.r[0]
    }
    /// State at the end of the step.
    pub fn y1(&self) -> [T; N] {
        let mut y = self.r[0];
        for i in 0..N {
            y[i] += self.r[1][i];
        }
        y
    }
    /// End of the step in the integration variable.
    pub fn t1(&self) -> T {
        self.t0 + self.h
    }

    /// First root in (0, 1] of component `i` crossing `level` in direction `dir` (+1 rising
    /// from below, -1 falling from above), located on the interpolant by the
    /// Anderson-Bjorck variant of regula falsi to the precision of `T`. Returns theta.
    pub fn crossing(&self, i: usize, level: T, dir: i32) -> Option<T> {
        let s = if dir >= 0 { T::one() } else { -T::one() };
        let g = |th: T| s * (self.comp(i, th) - level);
        let (mut a, mut b) = (T::zero(), T::one());
        let (mut ga, mut gb) = (g(a), g(b));
        if !(ga < T::zero() && gb >= T::zero()) {
            return None;
        }
        if gb == T::zero() {
            // Exactly on the level at the end: accept the end point.
            return Some(b);
        }
        let tol = T::c(4.0 * T::UNIT_ROUNDOFF);
        for _ in 0..100 {
            let m = (a * gb - b * ga) / (gb - ga);
            let m = if m > a && m < b { m } else { (a + b) * T::c(0.5) };
            let gm = g(m);
            if gm == T::zero() {
                return Some(m);
            }
            if gm < T::zero() {
                // Root in (m, b]; keep b, scale its value (Anderson-Bjorck).
                let k = T::one() - gm / ga;
                gb = if k > T::zero() { gb * k } else { gb * T::c(0.5) };
                a = m;
                ga = gm;
            } else {
                let k = T::one() - gm / gb;
                ga = if k > T::zero() { ga * k } else { ga * T::c(0.5) };
                b = m;
                gb = gm;
            }
            if b - a <= tol * (T::one() + b) {
                break;
            }
        }
        // The sign change lies in [a, b]; b is on the far side of the level.
        Some(b)
    }
}

/// Receives every accepted step of an integration.
pub trait Observer<T: Real, const N: usize> {
    /// Called once per accepted step with its dense output.
    fn step(&mut self, d: &Dense<T, N>);
}

/// An observer that does nothing (warm-up cycles need no events).
pub struct NoObserver;
impl<T: Real, const N: usize> Observer<T, N> for NoObserver {
    #[inline]
    fn step(&mut self, _d: &Dense<T, N>) {}
}

/// Limits shared by all methods.
#[derive(Debug, Clone, Copy)]
pub struct Budget {
    /// Accepted plus rejected steps still allowed.
    pub steps_left: u64,
}

/// Integrate `sys` from (t0, y0) to t1 with `method`, reporting each accepted step to `obs`.
/// `t1` is reached exactly (the last step is shortened onto it).
pub fn integrate<T: Real, const N: usize, S: OdeSystem<T, N>, O: Observer<T, N>>(
    method: &Method,
    sys: &S,
    t0: T,
    t1: T,
    y0: [T; N],
    obs: &mut O,
    stats: &mut Stats,
    budget: &mut Budget,
) -> Result<[T; N], Failure> {
    match *method {
        Method::Rk4 { dt } => explicit::fixed_step(&tableau::RK4, sys, t0, t1, y0, T::c(dt), obs, stats, budget),
        Method::Dopri5 { rtol, atol } => {
            explicit::adaptive(&tableau::DOPRI5, sys, t0, t1, y0, T::c(rtol), T::c(atol), obs, stats, budget)
        }
        Method::Rodas3 { rtol, atol } => {
            rosenbrock::adaptive(&tableau::RODAS3, sys, t0, t1, y0, T::c(rtol), T::c(atol), obs, stats, budget)
        }
        Method::Rodas4 { rtol, atol } => {
            rosenbrock::adaptive(&tableau::RODAS4, sys, t0, t1, y0, T::c(rtol), T::c(atol), obs, stats, budget)
        }
    }
}

/// True when every component is finite.
#[inline]
pub fn all_finite<T: Real, const N: usize>(y: &[T; N]) -> bool {
    y.iter().all(|v| v.is_finite())
}

/// Weighted RMS norm of an error vector: sqrt(mean((e_i / (atol + rtol max(|y0_i|, |y1_i|)))^2)).
#[inline]
pub fn error_norm<T: Real, const N: usize>(e: &[T; N], y0: &[T; N], y1: &[T; N], rtol: T, atol: T) -> T {
    let mut s = T::zero();
    for i in 0..N {
        let sc = atol + rtol * y0[i].abs().max(y1[i].abs());
        let r = e[i] / sc;
        s += r * r;
    }
    (s / T::c(N as f64)).sqrt()
}

/// Initial step size (Hairer, Norsett & Wanner, Solving ODEs I, sec. II.4), bounded by `hmax`.
/// Costs one right-hand-side evaluation.
pub fn initial_step<T: Real, const N: usize, S: OdeSystem<T, N>>(
    sys: &S,
    t0: T,
    y0: &[T; N],
    f0: &[T; N],
    order: u32,
    rtol: T,
    atol: T,
    hmax: T,
    stats: &mut Stats,
) -> T {
    let mut dnf = T::zero();
    let mut dny = T::zero();
    for i in 0..N {
        let sk = atol + rtol * y0[i].abs();
        dnf += (f0[i] / sk) * (f0[i] / sk);
        dny += (y0[i] / sk) * (y0[i] / sk);
    }
    let small = T::c(1e-10);
    let mut h = if dnf <= small || dny <= small { T::c(1e-6) } else { (dny / dnf).sqrt() * T::c(0.01) };
    h = h.min(hmax);
    let mut y1 = *y0;
    for i in 0..N {
        y1[i] += h * f0[i];
    }
    let f1 = sys.rhs(t0 + h, &y1);
    stats.rhs_evals += 1;
    let mut der2 = T::zero();
    for i in 0..N {
        let sk = atol + rtol * y0[i].abs();
        let d = (f1[i] - f0[i]) / sk;
        der2 += d * d;
    }
    let der2 = der2.sqrt() / h;
    let der12 = der2.abs().max(dnf.sqrt());
    let h1 = if der12 <= T::c(1e-15) {
        T::c(1e-6).max(h.abs() * T::c(1e-3))
    } else {
        let x = T::c(0.01) / der12;
        // Order 4 (rodas4) as sqrt(sqrt(x)): the GPU kernel can only use + - * / sqrt, and
        // the same operations on both sides keep f64 results identical.
        match order {
            4 => x.sqrt().sqrt(),
            // dopri5: 1/5 as 51/256 (the GPU kernel computes the same).
            5 => dyadic_pow(x, dyadic(0.2, 8), 8),
            _ => x.powf(T::one() / T::c(order as f64)),
        }
    };
    let h = (T::c(100.0) * h).min(h1).min(hmax);
    if h.is_finite() && h > T::zero() {
        h
    } else {
        hmax.min(T::c(1e-6))
    }
}

/// x^(num / 2^bits) for x > 0 with square roots and products only: s_k = x^(1/2^k) by repeated
/// square roots, multiplied for the set bits of `num` from the most significant down. The
/// GPU kernels have no reliable pow in f64, so the step controllers' fractional powers are
/// written in this form on both paths (shaders/robot/adaptive.wgsl has the same loop).
#[inline]
pub fn dyadic_pow<T: Real>(x: T, num: u32, bits: u32) -> T {
    let mut s = x;
    let mut r = T::one();
    for k in 1..=bits {
        s = s.sqrt();
        if (num >> (bits - k)) & 1 == 1 {
            r *= s;
        }
    }
    r
}

/// Bits of the dyadic exponents of [`Controller`] (x^(n / 128)).
pub const DYADIC_BITS: u32 = 7;

/// A fractional exponent as the nearest n / 2^bits.
pub fn dyadic(p: f64, bits: u32) -> u32 {
    (p * (1u64 << bits) as f64).round() as u32
}

/// PI step-size controller (Gustafsson; constants as in Hairer's DOPRI5, the exponents
/// rounded to multiples of 1/128 so that they need square roots only: 0.17 -> 22/128 =
/// 0.171875, 0.04 -> 5/128 = 0.0390625).
#[derive(Debug, Clone, Copy)]
pub struct Controller<T: Real> {
    beta: T,
    safe: T,
    facmin: T,
    facmax: T,
    errold: T,
    last_rejected: bool,
    /// err^(1/root) computed without powf for root 3 and 4 (0: the dyadic exponents).
    root: u8,
    /// expo and beta as n / 128.
    expo_n: u32,
    beta_n: u32,
}

impl<T: Real> Controller<T> {
    /// Controller for an error estimate of local order `est_order + 1`; `beta` = 0 gives the
    /// classic I controller.
    pub fn new(est_order: u32, beta: f64) -> Self {
        let k = 1.0 / (est_order as f64 + 1.0);
        Controller {
            beta: T::c(beta),
            safe: T::c(0.9),
            facmin: T::c(0.2),
            facmax: T::c(10.0),
            errold: T::c(1e-4),
            last_rejected: false,
            root: if beta == 0.0 && (est_order == 2 || est_order == 3) { est_order as u8 + 1 } else { 0 },
            expo_n: dyadic(k - 0.75 * beta, DYADIC_BITS),
            beta_n: dyadic(beta, DYADIC_BITS),
        }
    }
    /// Given the error norm of a step of size h, decide acceptance and propose the next h.
    #[inline(always)]
    pub fn decide(&mut self, h: T, err: T) -> (bool, T) {
        let err = if err.is_finite() { err } else { T::c(1e10) };
        let e = err.max(T::c(1e-16));
        let fac11 = match self.root {
            3 => e.cbrt(),
            4 => e.sqrt().sqrt(),
            _ => dyadic_pow(e, self.expo_n, DYADIC_BITS),
        };
        if err <= T::one() {
            let fac = if self.beta == T::zero() { fac11 } else { fac11 / dyadic_pow(self.errold, self.beta_n, DYADIC_BITS) };
            let fac = (self.safe / fac).min(self.facmax).max(self.facmin);
            let mut hnew = h * fac;
            if self.last_rejected {
                hnew = hnew.min(h);
            }
            self.errold = err.max(T::c(1e-4));
            self.last_rejected = false;
            (true, hnew)
        } else {
            let fac = (self.safe / fac11).max(self.facmin);
            self.last_rejected = true;
            (false, h * fac.min(T::one()))
        }
    }
}

/// Smallest step allowed at time t: below it the step no longer changes t in precision `T`.
#[inline]
pub fn h_min<T: Real>(t: T, span: T) -> T {
    T::c(16.0 * T::UNIT_ROUNDOFF) * (t.abs() + span.abs())
}
