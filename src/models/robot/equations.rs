//! Right-hand side and tridiagonal Jacobian of the serial robot (seed 000 eq. 1, 3, 7, 21).

use super::input::{Piece, Span, Waveform};
use crate::ode::{OdeSystem, Tridiag};
use crate::real::Real;

/// Highest polynomial order of an accumulator (eq. 3's n_f).
pub const MAX_ORDER: usize = 8;

/// Below this scaled pressure difference |dP| / p_ref the Jacobian of the pure sqrt law uses
/// the secant slope phi(d)/d = 1/sqrt|d| instead of the tangent 1/(2 sqrt|d|). The model (the
/// right-hand side) is unchanged. Near equilibrium the tangent of the sqrt law is unbounded and
/// a linearly implicit step overshoots to -d (Newton on sqrt), so the Rosenbrock method
/// chattered with steps of ~1e-5 s; the secant lands on the equilibrium instead. Measured on the
/// default sweep: 100x fewer steps on large-K cases, J_vol unchanged to 1e-9 (docs/MODEL.md).
pub const SECANT_BELOW: f64 = 1e-6;

/// The Jacobian's floor on |dP| (scaled) on a piece whose differences are formed from its
/// expansion (`Robot::expand_at`): f64's 1e3 u, whatever the precision.
pub const WIDE_JAC_FLOOR: f64 = 1e3 * f64::EPSILON / 2.0;

/// Orifice flow law.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(tag = "law", rename_all = "lowercase")]
pub enum FlowLaw {
    /// q = K sgn(dP) sqrt(|dP|) (seed 000 eq. 7): the paper's model.
    Sqrt,
    /// Laminar below `p_t` (q = K dP / sqrt(p_t), continuous at |dP| = p_t), sqrt above.
    Piecewise {
        /// Transition pressure in Pa.
        p_t: f64,
    },
    /// q = K dP / (dP^2 + p_t^2)^(1/4) (Simscape's fixed orifice, Modelica's regRoot):
    /// smooth, linear near 0, equal to the sqrt law for |dP| >> p_t.
    Smooth {
        /// Transition pressure in Pa.
        p_t: f64,
    },
}

/// Smallest transition pressure of a regularised orifice law, relative to the pressure scale
/// p_ref; below it the law is the sqrt law (seed 000 eq. 7), on every backend and precision.
pub const PT_NEGLIGIBLE: f64 = 1e-12;

/// One case of the robot in physical units (f64), as resolved from a scene.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RobotParams {
    /// Valve coefficients K_i in m^3 Pa^-1/2 s^-1 (valve i feeds actuator i).
    pub k: Vec<f64>,
    /// Reference volumes in m^3 (volume at V = 1).
    pub vref: Vec<f64>,
    /// Accumulator coefficients c_1..c_n in Pa (P = sum c_n (V-1)^n), stiffness scale applied.
    pub coeffs: Vec<Vec<f64>>,
    /// Orifice law.
    pub flow: FlowLaw,
    /// Input pressure.
    pub input: Waveform,
}

impl RobotParams {
    /// Number of segments.
    pub fn n(&self) -> usize {
        self.k.len()
    }
    /// Reference pressure used to scale the model (the input's largest level, or 1e5 Pa).
    pub fn p_ref(&self) -> f64 {
        let p = self.input.high.abs().max(self.input.low.abs());
        if p > 0.0 && p.is_finite() {
            p
        } else {
            1e5
        }
    }
    /// Accumulator pressure in Pa of actuator i at volume coefficient v.
    pub fn pressure(&self, i: usize, v: f64) -> f64 {
        let x = v - 1.0;
        self.coeffs[i].iter().rev().fold(0.0, |acc, c| (acc + c) * x)
    }
    /// dP/dV in Pa of actuator i at volume coefficient v.
    pub fn dpressure(&self, i: usize, v: f64) -> f64 {
        let x = v - 1.0;
        let c = &self.coeffs[i];
        let mut acc = 0.0;
        for n in (0..c.len()).rev() {
            acc = acc * x + (n as f64 + 1.0) * c[n];
        }
        acc
    }
}

/// The robot as an ODE system in precision `T` with `N` segments, on one smooth piece of the
/// input. State: x_i = V_i - 1. Pressures scaled by `p_ref`.
#[derive(Debug, Clone, Copy)]
pub struct Robot<T: Real, const N: usize> {
    /// Inflow rate scale a_i = K_i sqrt(p_ref) / Vref_i (1/s).
    a: [T; N],
    /// Outflow rate scale b_i = K_{i+1} sqrt(p_ref) / Vref_i (b_{N-1} = 0).
    b: [T; N],
    /// Scaled polynomial coefficients c_in / p_ref (index n-1), zero padded.
    c: [[T; MAX_ORDER]; N],
    /// Expansion point of each accumulator's pressure on the current piece: the equilibrium
    /// x*_i where P_i(x*_i) = u_ref, rounded to `T` (0 off a piece, or where the expansion is
    /// off).
    x0: [T; N],
    /// Coefficients of P_i(x) - u_ref in powers of (x - x0_i) (index k-1 for the power k; no
    /// constant term, so the pressure differences vanish exactly at the rounded equilibrium).
    d: [[T; MAX_ORDER]; N],
    /// The input level pressures are measured from on the current piece (scaled).
    u_ref: T,
    /// The pressure differences in f64 (set for f32 on the pure sqrt law): `d` and `x0` as
    /// f64 in `d64`, `x064`.
    wide: bool,
    d64: [[f64; MAX_ORDER]; N],
    x064: [f64; N],
    order: usize,
    /// 0 sqrt, 1 piecewise, 2 smooth.
    law: u8,
    /// Scaled transition pressure.
    pt: T,
    inv_sqrt_pt: T,
    /// Floor on |dP| in the Jacobian of the pure sqrt law (whose slope is unbounded at 0).
    jac_floor: T,
    /// Below this |dP| the Jacobian of the pure sqrt law uses the secant slope phi(d)/d.
    secant_below: T,
    /// Input on the current piece (scaled).
    piece: Piece<T>,
    p_ref: f64,
    kq: [f64; N],
}

#[inline(always)]
fn ssqrt<T: Real>(d: T) -> T {
    // Branch-free: the sign of a pressure difference is unpredictable near equilibrium.
    d.abs().sqrt().copysign(d)
}

impl<T: Real, const N: usize> Robot<T, N> {
    /// Build from physical parameters (N must equal `p.n()`).
    pub fn new(p: &RobotParams) -> Self {
        assert_eq!(p.n(), N, "segment count mismatch");
        let p_ref = p.p_ref();
        let sq = p_ref.sqrt();
        let mut a = [T::zero(); N];
        let mut b = [T::zero(); N];
        let mut kq = [0.0; N];
        let mut c = [[T::zero(); MAX_ORDER]; N];
        let mut order = 1;
        for i in 0..N {
            kq[i] = p.k[i] * sq;
            a[i] = T::c(p.k[i] * sq / p.vref[i]);
            b[i] = if i + 1 < N { T::c(p.k[i + 1] * sq / p.vref[i]) } else { T::zero() };
            for (n, &cn) in p.coeffs[i].iter().enumerate() {
                c[i][n] = T::c(cn / p_ref);
            }
            order = order.max(p.coeffs[i].len());
        }
        let (law, pt) = match p.flow {
            FlowLaw::Sqrt => (0u8, 0.0),
            FlowLaw::Piecewise { p_t } => (1, p_t / p_ref),
            FlowLaw::Smooth { p_t } => (2, p_t / p_ref),
        };
        // A transition pressure below PT_NEGLIGIBLE of the pressure scale is the sqrt law, its
        // limit: p_t^2 would underflow (f32 below 1e-19, f64 below 1e-154 relative) and
        // 1/sqrt(p_t) overflow, while the laws differ only where |dP| < p_t.
        let pt = if pt < PT_NEGLIGIBLE { 0.0 } else { pt };
        let pt_t = T::c(pt);
        Robot {
            a,
            b,
            c,
            x0: [T::zero(); N],
            d: c,
            u_ref: T::zero(),
            wide: false,
            d64: [[0.0; MAX_ORDER]; N],
            x064: [0.0; N],
            order,
            law: if pt > 0.0 { law } else { 0 },
            pt: pt_t,
            inv_sqrt_pt: if pt > 0.0 { T::one() / pt_t.sqrt() } else { T::zero() },
            jac_floor: T::c(1e3 * T::UNIT_ROUNDOFF),
            secant_below: T::c(SECANT_BELOW),
            piece: Piece::constant(T::zero()),
            p_ref,
            kq,
        }
    }

    /// The same robot on another piece of the input, in piece-local time (t = 0 at span.t0).
    pub fn on(&self, span: &Span) -> Self {
        let s = 1.0 / self.p_ref;
        let mut r = *self;
        if self.law == 0 && T::UNIT_ROUNDOFF > 1e-10 {
            r.expand_at(if span.kind == 0 { span.u_at(span.t0) * s } else { span.p[0] * s });
        }
        r.piece = Piece {
            kind: span.kind,
            p: if span.kind == 0 {
                // u0 + slope (t_abs - p2) = u0 + slope (t_local + t0 - p2)
                let u0 = span.u_at(span.t0);
                [T::c(u0 * s), T::c(span.p[1] * s), T::zero(), T::zero()]
            } else {
                let phase = (span.p[2] * span.t0).rem_euclid(2.0 * std::f64::consts::PI);
                [T::c(span.p[0] * s), T::c(span.p[1] * s), T::c(span.p[2]), T::c(phase)]
            },
        };
        r
    }

    /// Measure pressures on this piece from the level `u` (scaled): each accumulator's
    /// polynomial is re-expanded in f64 around its equilibrium x*_i (P_i(x*_i) = u) rounded to
    /// `T`, without its constant term. A pressure difference P_{i-1} - P_i (or u(t) - P_1) near
    /// equilibrium is then formed from small terms with their full relative precision, where
    /// the plain form subtracts two O(1) numbers and leaves their rounding, ~u_T, which the
    /// sqrt law turns into flow noise of sqrt(u_T) (f32: 576,714 steps for a case f64 does in
    /// 1,060, docs/PERFORMANCE.md). The model changes by moving the equilibrium onto the
    /// rounded x*_i: a pressure change below |P'| ulp(x*) (f32: ~1e-8 p_ref). An accumulator
    /// whose x* is not found keeps the plain form (u_ref = 0 for all then).
    fn expand_at(&mut self, u: f64) {
        let mut x0 = [0.0f64; N];
        let mut cs = [[0.0f64; MAX_ORDER]; N];
        for ((x, ci), c) in x0.iter_mut().zip(cs.iter_mut()).zip(&self.c) {
            for (to, from) in ci.iter_mut().zip(c) {
                *to = from.f64();
            }
            match solve_level(&ci[..self.order], u) {
                Some(r) => *x = T::c(r).f64(),
                None => return,
            }
        }
        self.u_ref = T::c(u);
        // Near the equilibrium the differences now carry their full relative precision, so the
        // Jacobian's floor on |dP| can be f64's: the secant slope keeps landing the steps on
        // the equilibrium down to ~1e-13 p_ref instead of stalling at 1e3 u_T ~ 6e-5 p_ref.
        self.jac_floor = T::c(WIDE_JAC_FLOOR);
        for (i, &xi) in x0.iter().enumerate() {
            // t[0] = P(x0) ~ u_ref is dropped: the equilibrium moves onto the rounded x0.
            let t = taylor(&cs[i][..self.order], xi);
            self.x0[i] = T::c(xi);
            self.x064[i] = xi;
            self.d[i] = [T::zero(); MAX_ORDER];
            self.d64[i] = [0.0; MAX_ORDER];
            for (k, &tk) in t.iter().enumerate().skip(1) {
                self.d[i][k - 1] = T::c(tk);
                self.d64[i][k - 1] = tk;
            }
        }
        self.wide = true;
    }

    /// The pressure differences across the valves, d_1 = u(t) - P_1(x_1) and
    /// d_i = P_{i-1}(x_{i-1}) - P_i(x_i), each rounded once to `T`. With `wide` the pressures
    /// and their differences are formed in f64 from the f64 expansion: two accumulators at
    /// nearly equal pressures away from the input level (a large valve between them) no longer
    /// leave the rounding of `T` (~6e-8 p_ref in f32) as their difference.
    #[inline(always)]
    pub fn diffs(&self, t: T, y: &[T; N]) -> [T; N] {
        let mut d = [T::zero(); N];
        if self.wide {
            let mut up = self.piece.u(t).f64() - self.u_ref.f64();
            for i in 0..N {
                let e = y[i].f64() - self.x064[i];
                let c = &self.d64[i];
                let mut acc = 0.0;
                for n in (0..self.order).rev() {
                    acc = (acc + c[n]) * e;
                }
                d[i] = T::c(up - acc);
                up = acc;
            }
        } else {
            let mut up = self.u(t);
            for i in 0..N {
                let pi = self.p(i, y[i]);
                d[i] = up - pi;
                up = pi;
            }
        }
        d
    }

    /// Scaled accumulator pressure of actuator i relative to the piece's level u_ref (eq. 3,
    /// Horner form in x - x0_i; u_ref = 0 and x0 = 0 give the plain polynomial).
    #[inline(always)]
    pub fn p(&self, i: usize, x: T) -> T {
        let c = &self.d[i];
        let e = x - self.x0[i];
        let mut acc = T::zero();
        for n in (0..self.order).rev() {
            acc = (acc + c[n]) * e;
        }
        acc
    }

    /// Scaled P (relative to u_ref) and dP/dx of actuator i in one Horner pass.
    #[inline(always)]
    pub fn p_dp(&self, i: usize, x: T) -> (T, T) {
        let c = &self.d[i];
        let e = x - self.x0[i];
        // P(e) = e * Q(e), Q = d1 + d2 e + ...; P' = Q + e Q'.
        let mut q = T::zero();
        let mut dq = T::zero();
        for n in (0..self.order).rev() {
            dq = dq * e + q;
            q = q * e + c[n];
        }
        (e * q, q + e * dq)
    }

    /// phi(d) and dphi/dd together (the sqrt law shares one square root).
    #[inline(always)]
    pub fn phi_dphi(&self, d: T) -> (T, T) {
        if self.law == 0 {
            let ad = d.abs();
            let r = ad.sqrt();
            let q = r.copysign(d);
            let rf = if ad >= self.jac_floor { r } else { self.jac_floor.sqrt() };
            let adf = ad.max(self.jac_floor);
            let g = if adf < self.secant_below { T::one() / rf } else { T::c(0.5) / rf };
            (q, g)
        } else {
            (self.phi(d), self.dphi(d))
        }
    }

    /// Scaled dP/dx of actuator i.
    #[inline(always)]
    pub fn dp(&self, i: usize, x: T) -> T {
        let c = &self.d[i];
        let e = x - self.x0[i];
        let mut acc = T::zero();
        for n in (0..self.order).rev() {
            acc = acc * e + T::c(n as f64 + 1.0) * c[n];
        }
        acc
    }

    /// Flow law phi(d) (scaled pressure difference d).
    #[inline(always)]
    pub fn phi(&self, d: T) -> T {
        match self.law {
            0 => ssqrt(d),
            1 => {
                if d.abs() >= self.pt {
                    ssqrt(d)
                } else {
                    d * self.inv_sqrt_pt
                }
            }
            _ => d / (d * d + self.pt * self.pt).sqrt().sqrt(),
        }
    }

    /// dphi/dd.
    #[inline(always)]
    pub fn dphi(&self, d: T) -> T {
        let half = T::c(0.5);
        match self.law {
            // The secant rule lives in one place: phi_dphi.
            0 => self.phi_dphi(d).1,
            1 => {
                if d.abs() >= self.pt {
                    half / d.abs().sqrt()
                } else {
                    self.inv_sqrt_pt
                }
            }
            _ => {
                let s = d * d + self.pt * self.pt;
                let r = s.sqrt().sqrt(); // s^(1/4)
                (half * d * d + self.pt * self.pt) / (s * r)
            }
        }
    }

    /// Scaled input u(t) on the current piece, relative to the level u_ref pressures are
    /// measured from.
    #[inline(always)]
    pub fn u(&self, t: T) -> T {
        self.piece.u(t) - self.u_ref
    }

    /// Pressures in Pa of every actuator at state y.
    pub fn pressures_pa(&self, y: &[T; N]) -> [f64; N] {
        let mut out = [0.0; N];
        for i in 0..N {
            out[i] = (self.p(i, y[i]).f64() + self.u_ref.f64()) * self.p_ref;
        }
        out
    }

    /// Valve flows in m^3/s (q_i into actuator i) at time t and state y.
    pub fn flows(&self, t: T, y: &[T; N]) -> [f64; N] {
        let d = self.diffs(t, y);
        let mut out = [0.0; N];
        for i in 0..N {
            out[i] = self.kq[i] * self.phi(d[i]).f64();
        }
        out
    }

    /// Flat parameters for the GPU kernels (layout IN of src/models/robot/gpu.rs::rhs_input): a, b, scaled
    /// coefficients (N x order), p_t, 1/sqrt(p_t), and the input level at t = 0 of the piece.
    /// Returns (params, order, law).
    pub fn gpu_params(&self) -> (Vec<f64>, usize, u8) {
        let mut v: Vec<f64> = self.a.iter().chain(self.b.iter()).map(|x| x.f64()).collect();
        for i in 0..N {
            v.extend(self.c[i][..self.order].iter().map(|x| x.f64()));
        }
        v.push(self.pt.f64());
        v.push(self.inv_sqrt_pt.f64());
        v.push(self.piece.u(T::zero()).f64());
        v.push(self.piece.du(T::zero()).f64());
        (v, self.order, self.law)
    }

    /// The current piece's expansion (set by [`Robot::on`] for f32 on the pure sqrt law), for
    /// the GPU kernels that form the differences as the CPU does (shaders/robot/diffs_wide.wgsl).
    pub fn expansion(&self) -> Option<Expansion> {
        self.wide.then(|| Expansion {
            u_ref: self.u_ref.f64(),
            x0: self.x064.to_vec(),
            d: self.d64.iter().map(|c| c[..self.order].to_vec()).collect(),
        })
    }

    /// Kind of the current input piece (0 linear, 1 sine).
    pub fn piece_kind(&self) -> u8 {
        self.piece.kind
    }

    /// Input pressure in Pa at t.
    pub fn u_pa(&self, t: T) -> f64 {
        self.piece.u(t).f64() * self.p_ref
    }
}

impl<T: Real, const N: usize> OdeSystem<T, N> for Robot<T, N> {
    #[inline(always)]
    fn rhs(&self, t: T, y: &[T; N]) -> [T; N] {
        let d = self.diffs(t, y);
        let mut q = [T::zero(); N];
        for i in 0..N {
            q[i] = self.phi(d[i]);
        }
        let mut f = [T::zero(); N];
        for i in 0..N {
            let out = if i + 1 < N { self.b[i] * q[i + 1] } else { T::zero() };
            f[i] = self.a[i] * q[i] - out;
        }
        f
    }

    fn jacobian(&self, t: T, y: &[T; N]) -> Tridiag<T, N> {
        self.rhs_jac(t, y).1
    }

    #[inline(always)]
    fn rhs_jac(&self, t: T, y: &[T; N]) -> ([T; N], Tridiag<T, N>) {
        let mut p = [T::zero(); N];
        let mut dp = [T::zero(); N];
        for i in 0..N {
            (p[i], dp[i]) = self.p_dp(i, y[i]);
        }
        // q_i = phi(P_{i-1} - P_i), g_i = phi'(P_{i-1} - P_i)
        let mut q = [T::zero(); N];
        let mut g = [T::zero(); N];
        if self.wide {
            let d = self.diffs(t, y);
            for i in 0..N {
                (q[i], g[i]) = self.phi_dphi(d[i]);
            }
        } else {
            let mut up = self.u(t);
            for i in 0..N {
                (q[i], g[i]) = self.phi_dphi(up - p[i]);
                up = p[i];
            }
        }
        let mut f = [T::zero(); N];
        for i in 0..N {
            let out = if i + 1 < N { self.b[i] * q[i + 1] } else { T::zero() };
            f[i] = self.a[i] * q[i] - out;
        }
        let mut j = Tridiag::zero();
        for i in 0..N {
            let gout = if i + 1 < N { g[i + 1] } else { T::zero() };
            j.diag[i] = -(self.a[i] * g[i] + self.b[i] * gout) * dp[i];
            if i > 0 {
                j.sub[i] = self.a[i] * g[i] * dp[i - 1];
            }
            if i + 1 < N {
                j.sup[i] = self.b[i] * gout * dp[i + 1];
            }
        }
        (f, j)
    }

    fn dfdt(&self, t: T, y: &[T; N]) -> [T; N] {
        let mut f = [T::zero(); N];
        let du = self.piece.du(t);
        if du != T::zero() {
            f[0] = self.a[0] * self.dphi(self.diffs(t, y)[0]) * du;
        }
        f
    }
}

/// The state a robot settles in when its input has stayed at `u_lo` after reaching `u_hi`:
/// each accumulator filled from rest to its equilibrium x_hi at u_hi (P_i(x_hi) = u_hi, the
/// first level crossing above 0), then drained to the first x below x_hi with P_i(x) = u_lo
/// (seed 000 eq. 3: an accumulator whose polynomial dips below u_lo near rest, as Table III's
/// Act 3, stops draining at that root, not at rest). This is the cyclic steady state's start
/// when every valve lets its actuator drain within the low phase. None where a level is not
/// crossed within 4 of where its scan starts.
pub fn drained_state(p: &RobotParams, u_hi: f64, u_lo: f64) -> Option<Vec<f64>> {
    // A sweep's cases mostly share their accumulators and input levels, and the scans cost
    // ~2,400 polynomial evaluations a case (3.5 % of the default sweep): each thread keeps its
    // last answer (the function is pure, so results do not depend on it).
    type Memo = Option<(Vec<Vec<f64>>, f64, f64, Option<Vec<f64>>)>;
    thread_local! {
        static LAST: std::cell::RefCell<Memo> = const { std::cell::RefCell::new(None) };
    }
    LAST.with(|m| {
        let mut m = m.borrow_mut();
        if let Some((c, hi, lo, x)) = m.as_ref() {
            if *c == p.coeffs && hi.to_bits() == u_hi.to_bits() && lo.to_bits() == u_lo.to_bits() {
                return x.clone();
            }
        }
        let x = drained_state_of(p, u_hi, u_lo);
        *m = Some((p.coeffs.clone(), u_hi, u_lo, x.clone()));
        x
    })
}

fn drained_state_of(p: &RobotParams, u_hi: f64, u_lo: f64) -> Option<Vec<f64>> {
    (0..p.n())
        .map(|i| {
            let f = |x: f64| p.pressure(i, 1.0 + x);
            let x_hi = crossing(|x| f(x) - u_hi, 0.0, 1.0)?;
            crossing(|x| u_lo - f(x), x_hi, -1.0)
        })
        .collect()
}

/// The first x = from + dir s (s > 0) where g changes sign from its value at `from`: a scan in
/// steps of 1e-3 (a coarser or doubling scan can step over a narrow dip, such as Act 3's
/// negative pressures on 0 < V - 1 < 0.0267) up to s = 4, then bisection; `from` where
/// g(from) = 0.
fn crossing(g: impl Fn(f64) -> f64, from: f64, dir: f64) -> Option<f64> {
    const STEP: f64 = 1e-3;
    let g0 = g(from);
    if g0 == 0.0 {
        return Some(from);
    }
    let k = (1..=4000).find(|&k| g(from + dir * STEP * k as f64).signum() != g0.signum())?;
    let (_, hi) = bisect(|s| g(from + dir * s), g0.signum(), STEP * (k - 1) as f64, STEP * k as f64);
    Some(from + dir * hi)
}

/// Bisection of [lo, hi] (either order), where g has the sign `s0` at lo and not at hi, down
/// to adjacent floats; returns the final (lo, hi).
fn bisect(g: impl Fn(f64) -> f64, s0: f64, mut lo: f64, mut hi: f64) -> (f64, f64) {
    for _ in 0..200 {
        let m = 0.5 * (lo + hi);
        if m == lo || m == hi {
            break;
        }
        if g(m).signum() == s0 {
            lo = m;
        } else {
            hi = m;
        }
    }
    (lo, hi)
}

/// Taylor coefficients of the polynomial sum_n c[n-1] x^n around x0: t[k] = P^(k)(x0) / k!,
/// k = 0..=c.len().
pub fn taylor(c: &[f64], x0: f64) -> Vec<f64> {
    // Coefficients of P in powers of x (index = power), then repeated synthetic division.
    let mut a: Vec<f64> = std::iter::once(0.0).chain(c.iter().copied()).collect();
    let n = a.len();
    for k in 0..n {
        for j in (k + 1..n).rev() {
            a[j - 1] += x0 * a[j];
        }
    }
    a
}

/// The x with sum_n c[n-1] x^n = u nearest to 0 on the side of u's sign, by bisection on a
/// bracket found by doubling from 0 (|x| <= 64) and Newton's polish; None without a sign
/// change there.
pub fn solve_level(c: &[f64], u: f64) -> Option<f64> {
    let p = |x: f64| c.iter().rev().fold(0.0, |acc, cn| (acc + cn) * x) - u;
    if u == 0.0 {
        return Some(0.0);
    }
    let f0 = p(0.0);
    for dir in [1.0, -1.0] {
        let mut prev = 0.0;
        let mut step = 1e-3;
        while step <= 64.0 {
            let x = dir * step;
            if p(x).signum() != f0.signum() {
                let (lo, hi) = bisect(p, f0.signum(), prev, x);
                return Some(if p(lo).abs() <= p(hi).abs() { lo } else { hi });
            }
            prev = x;
            step *= 2.0;
        }
    }
    None
}

/// One piece's re-expansion of the accumulator pressures (see `Robot::expand_at`): the level
/// pressures are measured from, each accumulator's expansion point x0_i (rounded to f32) and
/// the f64 coefficients of P_i(x) - u_ref in powers of (x - x0_i) (index k-1 for the power k).
#[derive(Debug, Clone, PartialEq)]
pub struct Expansion {
    /// The level (scaled, rounded to f32).
    pub u_ref: f64,
    /// Expansion points.
    pub x0: Vec<f64>,
    /// Coefficients, one row per accumulator.
    pub d: Vec<Vec<f64>>,
}

/// Call `$f::<$T, N>(args)` with the const segment count N equal to the runtime `$n` (1..=8).
macro_rules! dispatch_n {
    ($n:expr, $T:ty, $f:ident, $($arg:expr),*) => {
        match $n {
            1 => $f::<$T, 1>($($arg),*),
            2 => $f::<$T, 2>($($arg),*),
            3 => $f::<$T, 3>($($arg),*),
            4 => $f::<$T, 4>($($arg),*),
            5 => $f::<$T, 5>($($arg),*),
            6 => $f::<$T, 6>($($arg),*),
            7 => $f::<$T, 7>($($arg),*),
            8 => $f::<$T, 8>($($arg),*),
            _ => unreachable!("segment count is validated to 1..=8"),
        }
    };
}
pub(crate) use dispatch_n;

fn expansion_n<T: Real, const N: usize>(p: &RobotParams, span: &Span) -> Option<Expansion> {
    Robot::<T, N>::new(p).on(span).expansion()
}

/// The expansion an f32 robot uses on one input piece ([`Robot::expansion`]) for a runtime
/// segment count; None where the plain differences are used (another law, or no level found).
pub fn f32_expansion_on(p: &RobotParams, span: &Span) -> Option<Expansion> {
    dispatch_n!(p.n(), f32, expansion_n, p, span)
}

fn gpu_params_n<T: Real, const N: usize>(p: &RobotParams, span: &Span) -> (Vec<f64>, usize, u8, u8) {
    let r = Robot::<T, N>::new(p).on(span);
    let (v, o, l) = r.gpu_params();
    (v, o, l, r.piece_kind())
}

/// [`Robot::gpu_params`] (f64) for a runtime segment count, on one input piece; also returns
/// the piece kind.
pub fn gpu_params_on(p: &RobotParams, span: &Span) -> (Vec<f64>, usize, u8, u8) {
    dispatch_n!(p.n(), f64, gpu_params_n, p, span)
}

#[cfg(test)]
mod tests {
    use super::*;
    use super::super::input::WaveKind;

    fn params(flow: FlowLaw) -> RobotParams {
        RobotParams {
            k: vec![1.64e-6, 3.05e-7, 4.3e-8],
            vref: vec![2.356e-5; 3],
            coeffs: vec![
                vec![1.60e5, 5.92e5, -11.14e5, 7.18e5],
                vec![0.44e5, 6.64e5, -8.79e5, 4.28e5],
                vec![-0.28e5, 10.61e5, -12.39e5, 5.06e5],
            ],
            flow,
            input: Waveform { kind: WaveKind::Square, low: 0.0, high: 83e3, period: 2.0, duty: 0.5, rise: 0.0 },
        }
    }

    /// The drained state of Table III's accumulators after 83 kPa: Acts 1 and 2 back at rest
    /// (their polynomials rise from 0), Act 3 stopped at its root P_3 = 0 above rest (its
    /// polynomial is negative on 0 < V - 1 < 0.0267), where it is rising again.
    #[test]
    fn drained_state_stops_at_the_first_root_below_the_high_level() {
        let p = params(FlowLaw::Sqrt);
        let x = drained_state(&p, 83e3, 0.0).unwrap();
        assert!(x[0].abs() < 1e-12 && x[1].abs() < 1e-12, "{x:?}");
        assert!((0.02..0.03).contains(&x[2]), "{x:?}");
        assert!(p.pressure(2, 1.0 + x[2]).abs() < 1e-6 && p.dpressure(2, 1.0 + x[2]) > 0.0);
        // A level above every accumulator's reach is not crossed.
        assert_eq!(drained_state(&p, 1e12, 0.0), None);
    }

    /// The analytic Jacobian matches central differences of the right-hand side.
    #[test]
    fn jacobian_matches_finite_differences() {
        for flow in [FlowLaw::Sqrt, FlowLaw::Piecewise { p_t: 500.0 }, FlowLaw::Smooth { p_t: 500.0 }] {
            let p = params(flow);
            let r = Robot::<f64, 3>::new(&p).on(&p.input.spans()[0]);
            let y = [0.21, 0.15, 0.07];
            let j = r.jacobian(0.1, &y);
            for col in 0..3 {
                let h = 1e-7;
                let mut yp = y;
                let mut ym = y;
                yp[col] += h;
                ym[col] -= h;
                let (fp, fm) = (r.rhs(0.1, &yp), r.rhs(0.1, &ym));
                for row in 0..3 {
                    let fd = (fp[row] - fm[row]) / (2.0 * h);
                    let an = if row == col {
                        j.diag[row]
                    } else if row == col + 1 {
                        j.sub[row]
                    } else if col == row + 1 {
                        j.sup[row]
                    } else {
                        0.0
                    };
                    assert!((fd - an).abs() <= 1e-5 * (1.0 + fd.abs()), "{flow:?} J[{row}][{col}] fd {fd} an {an}");
                }
            }
        }
    }

    #[test]
    fn fused_evaluations_match_the_separate_ones() {
        for flow in [FlowLaw::Sqrt, FlowLaw::Piecewise { p_t: 500.0 }, FlowLaw::Smooth { p_t: 500.0 }] {
            let r = Robot::<f64, 3>::new(&params(flow));
            for &x in &[0.0, 1e-3, 0.013, 0.2, 0.45] {
                for i in 0..3 {
                    let (p, dp) = r.p_dp(i, x);
                    assert!((p - r.p(i, x)).abs() <= 1e-15 && (dp - r.dp(i, x)).abs() <= 1e-14);
                }
            }
            for &d in &[-0.3, -1e-5, -1e-9, 0.0, 1e-12, 1e-7, 2e-6, 0.01, 0.7] {
                let (q, g) = r.phi_dphi(d);
                assert_eq!(q, r.phi(d), "{flow:?} phi({d})");
                assert!((g - r.dphi(d)).abs() <= 1e-12 * g.abs(), "{flow:?} dphi({d}): {g} vs {}", r.dphi(d));
            }
            let y = [0.2, 0.1, 0.05];
            let (f, j) = r.rhs_jac(0.0, &y);
            assert_eq!(f, r.rhs(0.0, &y));
            assert_eq!(j.diag, r.jacobian(0.0, &y).diag);
        }
    }

    #[test]
    fn expansions_around_the_equilibrium_are_the_same_polynomial() {
        let c = [1.60e5 / 83e3, 5.92e5 / 83e3, -11.14e5 / 83e3, 7.18e5 / 83e3];
        let p = |x: f64| c.iter().rev().fold(0.0, |acc, cn| (acc + cn) * x);
        let x0 = solve_level(&c, 1.0).unwrap();
        assert!((p(x0) - 1.0).abs() < 1e-14 && x0 > 0.0 && x0 < 1.0, "x0 {x0}");
        let t = taylor(&c, x0);
        for &x in &[0.0, 0.1, x0, 0.37, 0.9] {
            let e: f64 = x - x0;
            let q = t.iter().rev().fold(0.0, |acc, tk| acc * e + tk);
            assert!((q - p(x)).abs() < 1e-13, "x {x}: {q} vs {}", p(x));
        }
        assert_eq!(solve_level(&c, 0.0), Some(0.0));
        assert_eq!(solve_level(&[1.0], -1e9), None, "no root within |x| <= 64");
    }

    /// In f32 the pressure differences vanish exactly at the piece's rounded equilibrium, and
    /// near it they keep their relative precision (the plain form leaves ~1e-7 of noise).
    #[test]
    fn f32_differences_vanish_at_the_rounded_equilibrium() {
        let p = params(FlowLaw::Sqrt);
        let high = p.input.spans()[0];
        let r = Robot::<f32, 3>::new(&p).on(&high);
        let y = r.x0;
        assert_eq!(r.diffs(0.0, &y), [0.0; 3]);
        assert_eq!(r.rhs(0.0, &y), [0.0; 3]);
        // One ulp off in actuator 1: d_1 = -P_1'(x*) ulp to a few digits, not rounding noise.
        let mut y1 = y;
        y1[0] = f32::from_bits(y[0].to_bits() + 1);
        let d = r.diffs(0.0, &y1);
        let want = -r.dp(0, y[0]) as f64 * (y1[0] as f64 - y[0] as f64);
        assert!(((d[0] as f64) - want).abs() <= 1e-3 * want.abs(), "{} vs {want}", d[0]);
        // Pressures in Pa are absolute again (the level added back).
        let pa = r.pressures_pa(&y);
        assert!((pa[0] - 83e3).abs() < 0.1, "{}", pa[0]);
    }

    #[test]
    fn regularised_laws_are_continuous_and_match_sqrt_far_out() {
        let p = params(FlowLaw::Piecewise { p_t: 1000.0 });
        let r = Robot::<f64, 3>::new(&p);
        let pt = 1000.0 / p.p_ref();
        let (below, above) = (r.phi(pt * (1.0 - 1e-12)), r.phi(pt));
        assert!((below - above).abs() < 1e-9);
        let s = Robot::<f64, 3>::new(&params(FlowLaw::Smooth { p_t: 1000.0 }));
        let d = 0.5;
        assert!((s.phi(d) - d.sqrt()).abs() / d.sqrt() < 1e-3);
    }
}
