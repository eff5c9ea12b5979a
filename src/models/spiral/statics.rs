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
//! tip's rotation from rest). Gravity is not in this step. Simpson's rule over `nodes`
//! (odd) samples of the arc.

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

    /// The pressure at which the unwinding reaches `target` (rad), below `max_pressure`
    /// (Illinois false position on the monotone unwinding(P)).
    pub fn pressure_for<T: Real>(&self, target: f64, max_pressure: f64, nodes: usize) -> Result<f64, StaticError> {
        let f = |p: f64| -> Result<f64, StaticError> { Ok(self.shape::<T>(p, nodes)?.unwinding - target) };
        let (mut a, mut b) = (0.0, max_pressure);
        let (mut fa, mut fb) = (-target, f(b)?);
        if fb < 0.0 {
            return Err(StaticError::NotReached);
        }
        let tol = 64.0 * T::UNIT_ROUNDOFF * max_pressure;
        let mut side = 0;
        for _ in 0..200 {
            let c = (a * fb - b * fa) / (fb - fa);
            let fc = f(c)?;
            if fc.abs() <= 16.0 * T::UNIT_ROUNDOFF * target || (b - a).abs() <= tol {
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
