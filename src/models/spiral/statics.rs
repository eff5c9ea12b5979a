//! The quasi-static shape of the pressurised spiral (seed 001 section III's quasi-static
//! comparison of the three centrelines): the moment balance of [`super::section`] solved at
//! every node along the arc, the tangent angle and the centreline integrated over the arc, and
//! the pressure at which the unwinding reaches a target angle.
//!
//! ```text
//! q(s) = kappa0(s) - kappa(s) solves M_w(q; kappa0(s)) = P CS (TT + h_c / 2)
//! unwinding = integral_0^S q ds                 (the tip's rotation relative to rest)
//! psi(s) = psi0 + integral_0^s kappa ds,  (x, y)(s) = integral (cos psi, sin psi) ds
//! ```
//!
//! Readings (the seed leaves them open): the base (s = 0) is clamped at theta_start, the tip
//! is at s = S; the seed's "contact angle 270 deg" is read as an unwinding of 270 deg (the
//! tip's rotation from rest). Without gravity Simpson's rule over `nodes` (odd) samples of the arc;
//! with gravity a shooting method ([`Actuator::shape_with`]).

use super::geometry::Centreline;
use super::section::{curvature, Section};
use crate::real::Real;

/// A spiral actuator: centreline, section and Yeoh wall (consistent units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Actuator {
    /// The rest centreline.
    pub centreline: Centreline,
    /// The section.
    pub section: Section,
    /// Yeoh C10.
    pub c10: f64,
    /// Yeoh C20.
    pub c20: f64,
}

/// Why a static solve has no answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StaticError {
    /// The rest curvature times the section depth reaches 1 somewhere along the arc.
    TooCurved,
    /// The section's root was not found.
    NoSolution,
    /// The target unwinding is not reached below the pressure limit.
    NotReached,
}

/// The deformed shape at one pressure.
#[derive(Debug, Clone, PartialEq)]
pub struct Shape {
    /// Arc length of the nodes.
    pub s: Vec<f64>,
    /// Curvature at the nodes.
    pub kappa: Vec<f64>,
    /// integral (kappa0 - kappa) ds, rad.
    pub unwinding: f64,
    /// Tip position relative to the base, in the base's frame (x along the base tangent).
    pub tip: (f64, f64),
}

impl Actuator {
    /// The shape at pressure `p` with `nodes` (odd, >= 3) samples, in precision `T` for the
    /// section's root.
    pub fn shape<T: Real>(&self, p: f64, nodes: usize) -> Result<Shape, StaticError> {
        let n = nodes.max(3) | 1;
        let c = &self.centreline;
        let sec = &self.section;
        let depth = sec.depth();
        let qn = sec.nodes::<T>();
        let mp = T::c(p * sec.pressure_arm());
        let h = c.length / (n - 1) as f64;
        let s: Vec<f64> = (0..n).map(|i| i as f64 * h).collect();
        let mut kappa = Vec::with_capacity(n);
        let mut q = Vec::with_capacity(n);
        for &si in &s {
            let k0 = c.kappa0(si);
            if k0 * depth >= 1.0 {
                return Err(StaticError::TooCurved);
            }
            let k = curvature(&qn, T::c(k0), mp, T::c(self.c10), T::c(self.c20), T::c(depth)).ok_or(StaticError::NoSolution)?.f64();
            kappa.push(k);
            q.push(k0 - k);
        }
        let simpson = |f: &[f64]| -> f64 { f.iter().enumerate().map(|(i, v)| v * if i == 0 || i == n - 1 { 1.0 } else if i % 2 == 1 { 4.0 } else { 2.0 }).sum::<f64>() * h / 3.0 };
        // Tangent angle by the trapezoid rule node to node (second order), position by Simpson.
        let mut psi = vec![0.0; n];
        for i in 1..n {
            psi[i] = psi[i - 1] + 0.5 * h * (kappa[i - 1] + kappa[i]);
        }
        let xs: Vec<f64> = psi.iter().map(|a| a.cos()).collect();
        let ys: Vec<f64> = psi.iter().map(|a| a.sin()).collect();
        Ok(Shape { unwinding: simpson(&q), tip: (simpson(&xs), simpson(&ys)), s, kappa })
    }

    /// The shape at pressure `p` under the rod's own weight `w` per length (a vector in the
    /// base frame): a planar Kirchhoff rod shot from the clamp (seed 001's FEM loads the spiral
    /// with gravity). The weight beyond s is known, so the moment of gravity about x(s),
    /// M_g(s) = integral_s^S (x(s') - x(s)) x w ds', obeys
    ///
    /// ```text
    /// M_w(kappa0 - kappa; kappa0) = M_P - M_g(s)        (the section balance with the weight)
    /// x' = cos psi, y' = sin psi, psi' = kappa, u' = kappa0 - kappa
    /// M_g' = -(cos psi F_y - sin psi F_x),  F(s) = w (S - s)
    /// ```
    ///
    /// with one unknown, M_g(0), found so that M_g(S) = 0 (Illinois false position inside
    /// |M_g(0)| <= |w| S^2; RK4 over the `nodes` - 1 intervals of the arc).
    pub fn shape_with<T: Real>(&self, p: f64, nodes: usize, w: (f64, f64)) -> Result<Shape, StaticError> {
        if w.0 == 0.0 && w.1 == 0.0 {
            return self.shape::<T>(p, nodes);
        }
        let n = nodes.max(3) | 1;
        let c = &self.centreline;
        let sec = &self.section;
        let depth = sec.depth();
        let qn = sec.nodes::<T>();
        let mp = p * sec.pressure_arm();
        let len = c.length;
        let h = len / (n - 1) as f64;
        let k0: Vec<f64> = (0..2 * n - 1).map(|i| c.kappa0(0.5 * i as f64 * h)).collect();
        if k0.iter().any(|k| k * depth >= 1.0) {
            return Err(StaticError::TooCurved);
        }
        let kappa = |i2: usize, mg: f64| -> Result<f64, StaticError> {
            curvature(&qn, T::c(k0[i2]), T::c(mp - mg), T::c(self.c10), T::c(self.c20), T::c(depth)).map(|k| k.f64()).ok_or(StaticError::NoSolution)
        };
        // state: x, y, psi, M_g, u; i2 indexes half-steps along the arc.
        let rhs = |i2: usize, st: &[f64; 5]| -> Result<[f64; 5], StaticError> {
            let s = 0.5 * i2 as f64 * h;
            let k = kappa(i2, st[3])?;
            let (cs, sn) = (st[2].cos(), st[2].sin());
            let f = (w.0 * (len - s), w.1 * (len - s));
            Ok([cs, sn, k, -(cs * f.1 - sn * f.0), k0[i2] - k])
        };
        let shoot = |m0: f64, keep: Option<&mut Vec<f64>>| -> Result<[f64; 5], StaticError> {
            let mut st = [0.0, 0.0, 0.0, m0, 0.0];
            let mut ks = Vec::new();
            for i in 0..n - 1 {
                let add = |a: &[f64; 5], d: &[f64; 5], f: f64| -> [f64; 5] { std::array::from_fn(|j| a[j] + f * d[j]) };
                let k1 = rhs(2 * i, &st)?;
                if keep.is_some() {
                    ks.push(k1[2]);
                }
                let k2 = rhs(2 * i + 1, &add(&st, &k1, 0.5 * h))?;
                let k3 = rhs(2 * i + 1, &add(&st, &k2, 0.5 * h))?;
                let k4 = rhs(2 * i + 2, &add(&st, &k3, h))?;
                st = std::array::from_fn(|j| st[j] + h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]));
            }
            if let Some(v) = keep {
                ks.push(kappa(2 * (n - 1), st[3])?);
                *v = ks;
            }
            Ok(st)
        };
        let bound = (w.0.hypot(w.1)) * len * len;
        let end = |m0: f64| shoot(m0, None).map(|s| s[3]);
        // Ends of the bracket that integrate (a huge moment may have no section root).
        let grow = |sign: f64| -> Result<(f64, f64), StaticError> {
            let mut m = sign * bound;
            for _ in 0..60 {
                if let Ok(r) = end(m) {
                    return Ok((m, r));
                }
                m *= 0.5;
            }
            Err(StaticError::NoSolution)
        };
        let ((a, fa), (b, fb)) = (grow(-1.0)?, grow(1.0)?);
        if fa.signum() == fb.signum() {
            return Err(StaticError::NoSolution);
        }
        let tol = 64.0 * T::UNIT_ROUNDOFF * bound;
        let m0 = illinois(end, (a, fa), (b, fb), tol, tol)?;
        let mut ks = Vec::new();
        let st = shoot(m0, Some(&mut ks))?;
        Ok(Shape { s: (0..n).map(|i| i as f64 * h).collect(), kappa: ks, unwinding: st[4], tip: (st[0], st[1]) })
    }

    /// The pressure at which the unwinding reaches `target` (rad), below `max_pressure`
    /// (Illinois false position on the monotone unwinding(P)).
    pub fn pressure_for<T: Real>(&self, target: f64, max_pressure: f64, nodes: usize) -> Result<f64, StaticError> {
        self.pressure_for_with::<T>(target, max_pressure, nodes, (0.0, 0.0))
    }

    /// The same under the rod's weight `w` per length ([`Actuator::shape_with`]).
    pub fn pressure_for_with<T: Real>(&self, target: f64, max_pressure: f64, nodes: usize, w: (f64, f64)) -> Result<f64, StaticError> {
        let f = |p: f64| -> Result<f64, StaticError> { Ok(self.shape_with::<T>(p, nodes, w)?.unwinding - target) };
        let (a, b) = (0.0, max_pressure);
        let (fa, fb) = (if w == (0.0, 0.0) { -target } else { f(0.0)? }, f(b)?);
        if fa > 0.0 {
            return Ok(0.0);
        }
        if fb < 0.0 {
            return Err(StaticError::NotReached);
        }
        illinois(f, (a, fa), (b, fb), 16.0 * T::UNIT_ROUNDOFF * target, 64.0 * T::UNIT_ROUNDOFF * max_pressure)
    }
}

/// Illinois false position for a root of `f` between `a` and `b` (f(a), f(b) of opposite
/// signs): the first iterate with |f| <= `ftol` or a bracket no wider than `xtol`; NoSolution
/// after 200 iterations.
fn illinois(f: impl Fn(f64) -> Result<f64, StaticError>, (mut a, mut fa): (f64, f64), (mut b, mut fb): (f64, f64), ftol: f64, xtol: f64) -> Result<f64, StaticError> {
    let mut side = 0;
    for _ in 0..200 {
        let c = (a * fb - b * fa) / (fb - fa);
        let fc = f(c)?;
        if fc.abs() <= ftol || (b - a).abs() <= xtol {
            return Ok(c);
        }
        if (fc > 0.0) == (fb > 0.0) {
            b = c;
            fb = fc;
            if side == -1 {
                fa *= 0.5;
            }
            side = -1;
        } else {
            a = c;
            fa = fc;
            if side == 1 {
                fb *= 0.5;
            }
            side = 1;
        }
    }
    Err(StaticError::NoSolution)
}

#[cfg(test)]
mod tests {
    use super::super::geometry::Spiral;
    use super::*;

    /// Seed 001 Table I's section and silicone (mm, MPa), on a centreline from `theta_start`.
    fn actuator(spiral: Spiral, theta_start: f64) -> Actuator {
        Actuator {
            centreline: Centreline { spiral, theta_start, length: 142.0 },
            section: Section { top: 4.0, side: 3.0, bottom: 1.6, chamber_area: 56.0, aspect: 1.0 },
            c10: 0.096,
            c20: 0.0095,
        }
    }

    /// The logarithmic spiral of Table I starting where its radius is 20 mm (kappa0 H = 0.64).
    fn log() -> Actuator {
        let sp = Spiral::Logarithmic { a: 3.2, b: 0.18 };
        actuator(sp, (20.0f64 / 3.2).ln() / 0.18)
    }

    #[test]
    fn a_straight_rod_at_small_pressure_rotates_its_tip_by_mp_s_over_k() {
        // kappa0 = 0: a logarithmic spiral of huge radius stands in for a straight rod.
        let a = Actuator { centreline: Centreline { spiral: Spiral::Logarithmic { a: 1e12, b: 0.18 }, theta_start: 0.0, length: 142.0 }, ..log() };
        let k = 8.0 * a.c10 * a.section.second_moment();
        let p = 1e-6;
        let sh = a.shape::<f64>(p, 65).unwrap();
        let expect = p * a.section.pressure_arm() / k * 142.0;
        assert!((sh.unwinding / expect - 1.0).abs() < 1e-3, "{} vs {expect}", sh.unwinding);
        // The tip of a uniformly bent rod: (sin(phi) / kappa, (1 - cos(phi)) / kappa), bending
        // away from the fabric.
        let kap = -expect / 142.0;
        let (x, y) = ((kap * 142.0).sin() / kap, (1.0 - (kap * 142.0).cos()) / kap);
        assert!((sh.tip.0 - x).abs() < 1e-6 && (sh.tip.1 - y).abs() < 1e-6, "{:?} vs {:?}", sh.tip, (x, y));
    }

    #[test]
    fn the_unwinding_rises_monotonically_with_pressure_for_each_spiral() {
        for sp in [Spiral::Archimedes { a: 0.18 * 20.0 }, Spiral::Logarithmic { a: 3.2, b: 0.18 }, Spiral::Golden { a: 0.94 }] {
            let start = match sp {
                Spiral::Archimedes { a } => 20.0 / a,
                _ => {
                    let (a, b) = sp.growth().unwrap();
                    (20.0f64 / a).ln() / b
                }
            };
            let act = actuator(sp, start);
            let mut last = 0.0;
            for p in [0.01, 0.03, 0.06, 0.12, 0.24] {
                let u = act.shape::<f64>(p, 129).unwrap().unwinding;
                assert!(u > last, "{sp:?} P {p}: {u} after {last}");
                last = u;
            }
        }
    }

    #[test]
    fn simpson_converges_and_f32_agrees() {
        let a = log();
        let fine = a.shape::<f64>(0.1, 1025).unwrap().unwinding;
        let coarse = a.shape::<f64>(0.1, 129).unwrap().unwinding;
        assert!((coarse - fine).abs() < 1e-8 * fine, "{coarse} vs {fine}");
        let f32_ = a.shape::<f32>(0.1, 129).unwrap().unwinding;
        assert!((f32_ - coarse).abs() < 1e-5 * coarse, "{f32_} vs {coarse}");
    }

    #[test]
    fn the_pressure_for_270_degrees_reaches_it() {
        let a = log();
        let target = 270f64.to_radians();
        let p = a.pressure_for::<f64>(target, 1.0, 129).unwrap();
        let u = a.shape::<f64>(p, 129).unwrap().unwinding;
        assert!((u - target).abs() < 1e-9, "P {p}: {u}");
        assert_eq!(a.pressure_for::<f64>(target, 0.5 * p, 129), Err(StaticError::NotReached));
    }

    #[test]
    fn a_straight_cantilever_sags_by_w_l4_over_8k_and_no_weight_is_the_plain_shape() {
        let a = Actuator { centreline: Centreline { spiral: Spiral::Logarithmic { a: 1e12, b: 0.18 }, theta_start: 0.0, length: 142.0 }, ..log() };
        let k = 8.0 * a.c10 * a.section.second_moment();
        let w = 1e-6;
        let sh = a.shape_with::<f64>(0.0, 65, (0.0, -w)).unwrap();
        let expect = -w * 142f64.powi(4) / (8.0 * k);
        assert!((sh.tip.1 / expect - 1.0).abs() < 1e-3, "tip {} vs {expect}", sh.tip.1);
        // A vanishing weight gives the gravity-free shape (RK4 against Simpson).
        let sp = log();
        let (g, plain) = (sp.shape_with::<f64>(0.1, 129, (0.0, -1e-12)).unwrap(), sp.shape::<f64>(0.1, 129).unwrap());
        assert!((g.unwinding - plain.unwinding).abs() < 1e-8 * plain.unwinding, "{} vs {}", g.unwinding, plain.unwinding);
        // The plain shape integrates psi by the trapezoid rule (second order): 2.8e-3 mm from
        // the RK4 tip at 129 nodes, a quarter of that at 257.
        let gap = |n: usize| {
            let (g, p) = (sp.shape_with::<f64>(0.1, n, (0.0, -1e-12)).unwrap(), sp.shape::<f64>(0.1, n).unwrap());
            (g.tip.0 - p.tip.0).hypot(g.tip.1 - p.tip.1)
        };
        let (d1, d2) = (gap(129), gap(257));
        assert!(d1 < 5e-3 && d2 < 0.3 * d1, "{d1} {d2}");
        // Weight towards the centre of curvature winds the spiral back: a larger target pressure.
        let p0 = sp.pressure_for::<f64>(270f64.to_radians(), 5.0, 129).unwrap();
        let p1 = sp.pressure_for_with::<f64>(270f64.to_radians(), 5.0, 129, (0.0, 0.01)).unwrap();
        let p2 = sp.pressure_for_with::<f64>(270f64.to_radians(), 5.0, 129, (0.0, -0.01)).unwrap();
        assert!(p1 != p0 && p2 != p0 && (p1 - p0).signum() != (p2 - p0).signum(), "{p0} {p1} {p2}");
    }

    #[test]
    fn a_rest_curvature_the_section_cannot_take_is_refused() {
        // r = 3.2 mm at theta = 0: kappa0 H = 4 > 1.
        let a = actuator(Spiral::Logarithmic { a: 3.2, b: 0.18 }, 0.0);
        assert_eq!(a.shape::<f64>(0.1, 65), Err(StaticError::TooCurved));
    }

    #[test]
    fn of_three_spirals_from_the_same_start_radius_archimedes_needs_the_most_pressure() {
        // Same start radius r0, length 142 mm and section. Reading for the Archimedes
        // coefficient (lost from Table I): a = b_l r0, so that it leaves r0 growing as fast per
        // radian as the logarithmic spiral does. Measured: at r0 = 20 mm, P(270 deg) = 0.417
        // (Archimedes), 0.397 (logarithmic), 0.364 MPa (golden).
        for r0 in [15.0f64, 20.0, 30.0] {
            let gb = Spiral::Golden { a: 0.94 }.growth().unwrap().1;
            let arch = actuator(Spiral::Archimedes { a: 0.18 * r0 }, 1.0 / 0.18);
            let log = actuator(Spiral::Logarithmic { a: 3.2, b: 0.18 }, (r0 / 3.2).ln() / 0.18);
            let gold = actuator(Spiral::Golden { a: 0.94 }, (r0 / 0.94).ln() / gb);
            let p = |a: &Actuator| a.pressure_for::<f64>(270f64.to_radians(), 5.0, 129).unwrap();
            let (pa, pl, pg) = (p(&arch), p(&log), p(&gold));
            assert!(pa > pl && pa > pg, "r0 {r0}: Archimedes {pa}, logarithmic {pl}, golden {pg}");
        }
    }
}
