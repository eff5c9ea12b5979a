//! Equilibrium of a closed-end, incompressible thick tube with a Yeoh wall under internal
//! pressure (seed 002's actuator; readings in ../shared/SEED-MODELS.md, "Seed 002").
//!
//! Reference radii R in [A, B], deformed inner radius a, axial stretch lz, twist psi per unit
//! reference length (theta = Theta + psi Z). Incompressibility gives
//!
//! ```text
//! r(R)^2 = a^2 + (R^2 - A^2) / lz,      b = r(B),
//! I1 = (R / (r lz))^2 + (r / R)^2 + lz^2 + r^2 psi^2,
//! W = C10 (I1 - 3) + C20 (I1 - 3)^2 + C30 (I1 - 3)^3           (Yeoh),
//! ```
//!
//! and the total potential per 2 pi L (L the reference length; the pressure P works on the
//! enclosed volume pi a^2 lz L, closed ends included)
//!
//! ```text
//! Pi(a, lz) = integral_A^B W(R) R dR - P a^2 lz / 2,
//! ```
//!
//! stationary at equilibrium (Gauss-Legendre over the wall, Newton with exact derivatives by
//! [`Dual2`]). The fibre is taut and inextensible and lies on the outer surface at angle
//! alpha from the axis: one helical family fixes the twist,
//!
//! ```text
//! ((b/B) sin(alpha) + b psi cos(alpha))^2 + (lz cos(alpha))^2 = 1
//! => psi = s [sqrt(1 - lz^2 cos^2 alpha) - (b/B) sin alpha] / (b cos alpha),
//! ```
//!
//! hoop winding (alpha = 90 deg) keeps b = B, two balanced families +-alpha give psi = 0 and
//! b = B sqrt(1 - lz^2 cos^2 alpha) / sin alpha; a bare tube has psi = 0 and (a, lz) free.
//! The solution does not depend on L: the elongation (lz - 1) L is proportional to it.
//! Units: any consistent set (the tests use mm and MPa).

use super::dual::Dual2;
use crate::real::Real;

/// Gauss-Legendre nodes and weights on [-1, 1] with `n` points (Newton on the Legendre
/// polynomial P_n from the Chebyshev-like initial guesses; exact for degree 2n - 1).
pub fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let (mut x, mut w) = (vec![0.0; n], vec![0.0; n]);
    for i in 0..n {
        let mut z = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            // P_n(z) and P_n'(z) by the three-term recurrence.
            let (mut p0, mut p1) = (1.0, z);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * z * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            let pn = if n == 0 { 1.0 } else if n == 1 { z } else { p1 };
            let pm = if n == 1 { 1.0 } else { p0 };
            dp = n as f64 * (z * pn - pm) / (z * z - 1.0);
            let dz = pn / dp;
            z -= dz;
            if dz.abs() < 1e-16 {
                break;
            }
        }
        x[i] = z;
        w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
    }
    (x, w)
}

/// How the fibre is wound.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Winding {
    /// No fibre: the tube inflates and extends freely.
    Bare,
    /// One helical family at `alpha` (rad) from the axis; `hand` = +1 or -1 (the twist's sign).
    Helix {
        /// Angle from the axis, rad (seed 002's winding angle is 90 deg minus this).
        alpha: f64,
        /// Handedness.
        hand: f64,
    },
    /// Hoop winding (alpha = 90 deg): the outer radius stays B.
    Hoop,
    /// Two balanced families at +-`alpha` (rad): no twist.
    Balanced {
        /// Angle from the axis, rad.
        alpha: f64,
    },
}

/// One tube: reference radii, Yeoh coefficients and winding, in consistent units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tube {
    /// Reference inner radius A.
    pub inner: f64,
    /// Reference outer radius B.
    pub outer: f64,
    /// Yeoh C10, C20, C30.
    pub yeoh: [f64; 3],
    /// Winding.
    pub winding: Winding,
}

/// Outcome of a solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Converged to a stable equilibrium.
    Ok,
    /// Newton did not converge at some step of the pressure continuation.
    NoSolution,
    /// An equilibrium was found but it is not stable (the Hessian of Pi is not positive
    /// definite): past a limit point of the pressure-stretch curve.
    LimitPoint,
}

/// An equilibrium.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Solution {
    /// Deformed inner radius a.
    pub a: f64,
    /// Axial stretch lz.
    pub lz: f64,
    /// Deformed outer radius b.
    pub b: f64,
    /// Twist per unit reference length, rad.
    pub psi: f64,
    /// Newton iterations over the whole continuation.
    pub iterations: u32,
    /// Largest |gradient of Pi| at the solution, relative to the pressure work P A^2 / 2.
    pub residual: f64,
    /// Status.
    pub status: Status,
}

/// Pressure steps of the continuation from the undeformed state (fixed: the result of a case
/// never depends on its neighbours or on the chunking).
pub const CONTINUATION_STEPS: usize = 8;
/// Gauss-Legendre points over the wall.
pub const QUADRATURE: usize = 16;

/// The tube's potential with its exact derivatives in the unknowns, for one scalar type.
struct Potential<T> {
    tube: Tube,
    nodes: Vec<(T, T)>,
}

impl<T: Real> Potential<T> {
    fn new(tube: Tube) -> Self {
        let (x, w) = gauss_legendre(QUADRATURE);
        let (a0, b0) = (tube.inner, tube.outer);
        let (mid, half) = ((a0 + b0) / 2.0, (b0 - a0) / 2.0);
        let nodes = x.iter().zip(&w).map(|(x, w)| (T::c(mid + half * x), T::c(half * w))).collect();
        Potential { tube, nodes }
    }

    /// Whether the unknowns can be evaluated (a real deformed state).
    fn admissible(&self, x: [T; 2]) -> bool {
        let (a0, b0) = (T::c(self.tube.inner), T::c(self.tube.outer));
        let lz = self.lz_of(x);
        let a2 = self.a2_of(x);
        let ok = lz > T::zero() && a2.map(|a2| a2.v > T::zero()).unwrap_or(false) && (b0 * b0 - a0 * a0) > T::zero();
        ok && match self.tube.winding {
            Winding::Helix { alpha, .. } | Winding::Balanced { alpha } => T::one() - lz * lz * T::c(alpha.cos().powi(2)) > T::zero(),
            _ => true,
        }
    }

    /// Number of unknowns: 2 for a bare tube or a helix (a, lz), 1 for hoop and balanced (lz).
    fn unknowns(&self) -> usize {
        match self.tube.winding {
            Winding::Bare | Winding::Helix { .. } => 2,
            Winding::Hoop | Winding::Balanced { .. } => 1,
        }
    }

    fn lz_of(&self, x: [T; 2]) -> T {
        if self.unknowns() == 2 {
            x[1]
        } else {
            x[0]
        }
    }

    /// a^2 as a dual number of the unknowns (None outside the domain of a square root).
    fn a2_of(&self, x: [T; 2]) -> Option<Dual2<T>> {
        let (a0, b0) = (T::c(self.tube.inner), T::c(self.tube.outer));
        let wall = Dual2::c(b0 * b0 - a0 * a0);
        Some(match self.tube.winding {
            Winding::Bare | Winding::Helix { .. } => {
                let a = Dual2::var(x[0], 0);
                a * a
            }
            Winding::Hoop => Dual2::c(b0 * b0) - wall / Dual2::var(x[0], 0),
            Winding::Balanced { alpha } => {
                let lz = Dual2::var(x[0], 0);
                let (c, s) = (T::c(alpha.cos()), T::c(alpha.sin()));
                let q = Dual2::c(T::one()) - (lz * lz).scale(c * c);
                if q.v <= T::zero() {
                    return None;
                }
                (q.scale(b0 * b0 / (s * s))) - wall / lz
            }
        })
    }

    /// Pi / (2 pi L) at the unknowns `x`, with its gradient and Hessian; pressure `p`.
    fn eval(&self, x: [T; 2], p: T) -> Option<Dual2<T>> {
        let (a0, b0) = (T::c(self.tube.inner), T::c(self.tube.outer));
        let a2 = self.a2_of(x)?;
        let lz = if self.unknowns() == 2 { Dual2::var(x[1], 1) } else { Dual2::var(x[0], 0) };
        let inv_lz = lz.recip();
        let b2 = a2 + inv_lz.scale(b0 * b0 - a0 * a0);
        let psi2 = match self.tube.winding {
            Winding::Helix { alpha, .. } => {
                let (c, s) = (T::c(alpha.cos()), T::c(alpha.sin()));
                let q = Dual2::c(T::one()) - (lz * lz).scale(c * c);
                if q.v <= T::zero() || b2.v <= T::zero() {
                    return None;
                }
                let b = b2.sqrt();
                let num = q.sqrt() - b.scale(s / b0);
                let psi = num / b.scale(c);
                psi * psi
            }
            _ => Dual2::c(T::zero()),
        };
        let [c10, c20, c30] = self.tube.yeoh.map(T::c);
        let three = T::c(3.0);
        let mut integral = Dual2::c(T::zero());
        for &(rr, w) in &self.nodes {
            let r2 = a2 + inv_lz.scale(rr * rr - a0 * a0);
            if r2.v <= T::zero() {
                return None;
            }
            let i1 = (r2 * lz * lz).recip().scale(rr * rr) + r2.scale(T::one() / (rr * rr)) + lz * lz + r2 * psi2;
            let j = i1 - Dual2::c(three);
            let wv = j * (Dual2::c(c10) + j * (Dual2::c(c20) + j.scale(c30)));
            integral = integral + wv.scale(w * rr);
        }
        Some(integral - (a2 * lz).scale(p / T::c(2.0)))
    }
}

/// Newton from `x` at pressure `p`: the converged unknowns, iterations, or None.
fn newton<T: Real>(pot: &Potential<T>, mut x: [T; 2], p: T) -> Option<([T; 2], u32, Dual2<T>)> {
    let m = pot.unknowns();
    let tol = T::c(1e3 * T::UNIT_ROUNDOFF);
    for it in 1..=60u32 {
        let f = pot.eval(x, p)?;
        let (g, h) = (f.g, f.h);
        let step = if m == 2 {
            let det = h[0] * h[2] - h[1] * h[1];
            if det == T::zero() || !det.is_finite() {
                return None;
            }
            [-(h[2] * g[0] - h[1] * g[1]) / det, -(h[0] * g[1] - h[1] * g[0]) / det]
        } else {
            if h[0] == T::zero() || !h[0].is_finite() {
                return None;
            }
            [-g[0] / h[0], T::zero()]
        };
        // A full step at the rounding level of the unknowns: converged.
        if (0..m).all(|k| step[k].abs() <= tol * (T::one() + x[k].abs())) {
            let y = [x[0] + step[0], x[1] + step[1]];
            let y = if pot.admissible(y) { y } else { x };
            let f = pot.eval(y, p)?;
            return Some((y, it, f));
        }
        // Backtrack into the domain and until the gradient's norm or the potential falls.
        let gn = g[0] * g[0] + g[1] * g[1];
        let mut t = T::one();
        let mut next = None;
        for _ in 0..40 {
            let y = [x[0] + t * step[0], x[1] + t * step[1]];
            if pot.admissible(y) {
                if let Some(fy) = pot.eval(y, p) {
                    let gy = fy.g[0] * fy.g[0] + fy.g[1] * fy.g[1];
                    if gy < gn || fy.v < f.v {
                        next = Some(y);
                        break;
                    }
                }
            }
            t *= T::c(0.5);
        }
        x = next?;
    }
    None
}

/// Solve a tube at pressure `p` by continuation from the undeformed state, in precision `T`.
pub fn solve<T: Real>(tube: &Tube, p: f64) -> Solution {
    let pot = Potential::<T>::new(*tube);
    let m = pot.unknowns();
    let mut x = if m == 2 { [T::c(tube.inner), T::one()] } else { [T::one(), T::zero()] };
    let mut iterations = 0;
    let fail = |status, iterations| Solution { a: f64::NAN, lz: f64::NAN, b: f64::NAN, psi: f64::NAN, iterations, residual: f64::NAN, status };
    let mut last = None;
    for k in 1..=CONTINUATION_STEPS {
        let pk = T::c(p * k as f64 / CONTINUATION_STEPS as f64);
        match newton(&pot, x, pk) {
            Some((y, it, f)) => {
                iterations += it;
                // A stable equilibrium: the Hessian is positive definite.
                let stable = if m == 2 { f.h[0] > T::zero() && f.h[0] * f.h[2] - f.h[1] * f.h[1] > T::zero() } else { f.h[0] > T::zero() };
                if !stable {
                    return fail(Status::LimitPoint, iterations);
                }
                x = y;
                last = Some(f);
            }
            None => return fail(Status::NoSolution, iterations),
        }
    }
    let f = last.expect("at least one continuation step");
    let a2 = pot.a2_of(x).map(|d| d.v.f64()).unwrap_or(f64::NAN);
    let lz = pot.lz_of(x).f64();
    let (a0, b0) = (tube.inner, tube.outer);
    let b = (a2 + (b0 * b0 - a0 * a0) / lz).sqrt();
    let psi = match tube.winding {
        Winding::Helix { alpha, hand } => hand * ((1.0 - lz * lz * alpha.cos().powi(2)).sqrt() - b / b0 * alpha.sin()) / (b * alpha.cos()),
        _ => 0.0,
    };
    let scale = (p * a0 * a0 / 2.0).abs().max(f64::MIN_POSITIVE);
    let residual = f.g[0].f64().abs().max(f.g[1].f64().abs()) * a0 / scale;
    Solution { a: a2.sqrt(), lz, b, psi, iterations, residual, status: Status::Ok }
}

/// Pi / (2 pi L) at (a, lz) in f64, without derivatives (for checks).
pub fn potential(tube: &Tube, p: f64, a: f64, lz: f64) -> Option<f64> {
    let pot = Potential::<f64>::new(*tube);
    let x = if pot.unknowns() == 2 { [a, lz] } else { [lz, 0.0] };
    pot.eval(x, p).map(|d| d.v)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Seed 002's silicone and a 6.5 mm channel in a 5 mm wall (mm, MPa).
    fn tube(winding: Winding) -> Tube {
        Tube { inner: 6.5, outer: 11.5, yeoh: [0.11, 0.02, 0.0], winding }
    }

    #[test]
    fn gauss_legendre_integrates_polynomials_exactly() {
        let (x, w) = gauss_legendre(16);
        assert!((w.iter().sum::<f64>() - 2.0).abs() < 1e-14);
        for k in 0..32 {
            let exact = if k % 2 == 1 { 0.0 } else { 2.0 / (k as f64 + 1.0) };
            let q: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(k)).sum();
            assert!((q - exact).abs() < 1e-13, "x^{k}: {q} vs {exact}");
        }
    }

    #[test]
    fn hoop_winding_at_small_pressure_matches_the_linear_limit() {
        let t = tube(Winding::Hoop);
        let mu = 2.0 * 0.11;
        let (a, b) = (t.inner, t.outer);
        for p in [1e-5, 1e-4] {
            let s = solve::<f64>(&t, p);
            assert_eq!(s.status, Status::Ok);
            let lin = p * a * a * b * b / (mu * (b * b + 3.0 * a * a) * (b * b - a * a));
            let ratio = (s.lz - 1.0) / lin;
            assert!((ratio - 1.0).abs() < 20.0 * p / mu, "P {p}: ratio {ratio}");
            assert!((s.b - b).abs() < 1e-12 && s.psi == 0.0);
        }
    }

    #[test]
    fn a_bare_tube_at_small_pressure_is_lame() {
        let t = tube(Winding::Bare);
        let mu = 2.0 * 0.11;
        let (a, b) = (t.inner, t.outer);
        let p = 1e-5;
        let s = solve::<f64>(&t, p);
        assert_eq!(s.status, Status::Ok);
        let lin = p / (2.0 * mu * (1.0 - a * a / (b * b)));
        let ratio = ((s.a - a) / a) / lin;
        assert!((ratio - 1.0).abs() < 1e-3, "u(a)/a ratio {ratio}");
        // The axial strain is second order in P.
        assert!((s.lz - 1.0).abs() < 50.0 * (p / mu).powi(2), "lz - 1 = {}", s.lz - 1.0);
    }

    #[test]
    fn balanced_families_do_not_extend_at_the_magic_angle() {
        let magic = 2f64.sqrt().atan();
        for p in [0.01, 0.03, 0.06] {
            let s = solve::<f64>(&tube(Winding::Balanced { alpha: magic }), p);
            assert_eq!(s.status, Status::Ok);
            assert!((s.lz - 1.0).abs() < 1e-9, "P {p}: lz - 1 = {}", s.lz - 1.0);
            let lo = solve::<f64>(&tube(Winding::Balanced { alpha: magic - 0.05 }), p).lz - 1.0;
            let hi = solve::<f64>(&tube(Winding::Balanced { alpha: magic + 0.05 }), p).lz - 1.0;
            assert!(lo < 0.0 && hi > 0.0, "P {p}: {lo} {hi}");
        }
    }

    #[test]
    fn the_potential_is_stationary_at_every_returned_solution() {
        let deg = std::f64::consts::PI / 180.0;
        for w in [Winding::Bare, Winding::Hoop, Winding::Helix { alpha: 81.0 * deg, hand: 1.0 }, Winding::Helix { alpha: 87.0 * deg, hand: -1.0 }, Winding::Balanced { alpha: 75.0 * deg }] {
            let t = tube(w);
            let p = 0.06;
            let s = solve::<f64>(&t, p);
            assert_eq!(s.status, Status::Ok, "{w:?}");
            assert!(s.residual < 1e-9, "{w:?}: residual {}", s.residual);
            // Central differences of Pi along the free unknowns.
            let h = 1e-6;
            let pi = |a: f64, lz: f64| potential(&t, p, a, lz).unwrap();
            let dl = (pi(s.a, s.lz + h) - pi(s.a, s.lz - h)) / (2.0 * h);
            let scale = p * t.inner * t.inner;
            assert!(dl.abs() < 1e-6 * scale, "{w:?}: dPi/dlz = {dl}");
            if matches!(w, Winding::Bare | Winding::Helix { .. }) {
                let da = (pi(s.a + h, s.lz) - pi(s.a - h, s.lz)) / (2.0 * h);
                assert!(da.abs() < 1e-6 * scale, "{w:?}: dPi/da = {da}");
            }
        }
    }

    #[test]
    fn newton_agrees_with_bisection_on_the_one_unknown_variants() {
        for w in [Winding::Hoop, Winding::Balanced { alpha: 1.2 }] {
            let t = tube(w);
            let p = 0.06;
            let s = solve::<f64>(&t, p);
            let pot = Potential::<f64>::new(t);
            let d = |lz: f64| pot.eval([lz, 0.0], p).unwrap().g[0];
            let (mut lo, mut hi) = (0.999, 1.5);
            assert!(d(lo) < 0.0 && d(hi) > 0.0);
            for _ in 0..200 {
                let m = 0.5 * (lo + hi);
                if d(m) < 0.0 {
                    lo = m
                } else {
                    hi = m
                }
            }
            assert!((s.lz - lo).abs() < 1e-11, "{w:?}: Newton {} bisection {lo}", s.lz);
        }
    }

    #[test]
    fn a_helix_extends_and_twists_and_f32_agrees_with_f64() {
        let deg = std::f64::consts::PI / 180.0;
        let t = tube(Winding::Helix { alpha: 81.0 * deg, hand: 1.0 });
        let (s64, s32) = (solve::<f64>(&t, 0.06), solve::<f32>(&t, 0.06));
        assert_eq!((s64.status, s32.status), (Status::Ok, Status::Ok));
        assert!(s64.lz > 1.0 && s64.psi != 0.0, "{s64:?}");
        for (x, y) in [(s64.lz - 1.0, s32.lz - 1.0), (s64.a, s32.a), (s64.psi, s32.psi)] {
            assert!((x - y).abs() <= 1e-3 * x.abs(), "{x} vs {y}");
        }
        // The other hand twists the other way by the same amount.
        let m = solve::<f64>(&tube(Winding::Helix { alpha: 81.0 * deg, hand: -1.0 }), 0.06);
        assert!((m.psi + s64.psi).abs() < 1e-12 && (m.lz - s64.lz).abs() < 1e-12);
    }

    #[test]
    fn a_bare_yeoh_tube_keeps_inflating_with_rising_pressure() {
        // With C20 / C10 = 0.18 and this thick wall, the pressure-stretch curve has no maximum
        // up to 0.5 MPa (the Yeoh term stiffens it): a and lz rise with P, every step stable.
        let t = tube(Winding::Bare);
        let mut last = (t.inner, 1.0);
        for p in [0.02, 0.06, 0.1, 0.2, 0.5] {
            let s = solve::<f64>(&t, p);
            assert_eq!(s.status, Status::Ok, "P {p}");
            assert!(s.a > last.0 && s.lz > last.1, "P {p}: {s:?}");
            last = (s.a, s.lz);
        }
    }
}
