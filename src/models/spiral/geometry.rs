//! Seed 001's spiral centrelines in polar coordinates (r, theta) and their curvature along the
//! arc (../shared/SEED-MODELS.md, "Seed 001"; seed 001 section II-B):
//!
//! ```text
//! Archimedes   r = a theta              kappa = (theta^2 + 2) / (a (1 + theta^2)^(3/2))
//!                                        ds/dtheta = a sqrt(1 + theta^2)
//!                                        s(theta) = (a / 2) (theta sqrt(1 + theta^2) + asinh theta)
//! logarithmic  r = a e^(b theta)        kappa = 1 / (r sqrt(1 + b^2))
//!                                        s(theta1) - s(theta0) = sqrt(1 + b^2) / b (r1 - r0)
//! golden       r = a phi^(2 theta / pi)  a logarithmic spiral with b = 2 ln(phi) / pi = 0.30635
//! ```
//!
//! (general polar curvature (r^2 + 2 r'^2 - r r'') / (r^2 + r'^2)^(3/2)). The seed gives the
//! sweep (centreline) length, 142 mm, and a_l = 3.2, b_l = 0.18, a_g = 0.94; the Archimedes
//! coefficient is lost from its Table I and the start angle of the sweep is not given: a
//! centreline here is a spiral, the angle theta_start where it begins and its length, with
//! s = 0 at theta_start and theta growing along s.

/// The golden ratio.
pub const PHI: f64 = 1.618_033_988_749_895;

/// A spiral centreline family.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Spiral {
    /// r = a theta.
    Archimedes {
        /// Coefficient a (length per rad).
        a: f64,
    },
    /// r = a e^(b theta).
    Logarithmic {
        /// Coefficient a (length).
        a: f64,
        /// Growth rate b (per rad).
        b: f64,
    },
    /// r = a phi^(2 theta / pi).
    Golden {
        /// Coefficient a (length).
        a: f64,
    },
}

impl Spiral {
    /// The logarithmic growth rate (None for Archimedes): the golden spiral's is 2 ln(phi) / pi.
    pub fn growth(&self) -> Option<(f64, f64)> {
        match *self {
            Spiral::Archimedes { .. } => None,
            Spiral::Logarithmic { a, b } => Some((a, b)),
            Spiral::Golden { a } => Some((a, 2.0 * PHI.ln() / std::f64::consts::PI)),
        }
    }
    /// r(theta).
    pub fn radius(&self, theta: f64) -> f64 {
        match (*self, self.growth()) {
            (Spiral::Archimedes { a }, _) => a * theta,
            (_, Some((a, b))) => a * (b * theta).exp(),
            _ => unreachable!("a spiral is Archimedes or logarithmic"),
        }
    }
    /// Curvature kappa(theta) (closed forms).
    pub fn curvature(&self, theta: f64) -> f64 {
        match (*self, self.growth()) {
            (Spiral::Archimedes { a }, _) => (theta * theta + 2.0) / (a * (1.0 + theta * theta).powf(1.5)),
            (_, Some((_, b))) => 1.0 / (self.radius(theta) * (1.0 + b * b).sqrt()),
            _ => unreachable!("a spiral is Archimedes or logarithmic"),
        }
    }
    /// Arc length from theta0 to theta1 (closed forms).
    pub fn arc_length(&self, theta0: f64, theta1: f64) -> f64 {
        match (*self, self.growth()) {
            (Spiral::Archimedes { a }, _) => {
                let s = |t: f64| 0.5 * a * (t * (1.0 + t * t).sqrt() + t.asinh());
                s(theta1) - s(theta0)
            }
            (_, Some((_, b))) => (1.0 + b * b).sqrt() / b * (self.radius(theta1) - self.radius(theta0)),
            _ => unreachable!("a spiral is Archimedes or logarithmic"),
        }
    }
    /// The angle at arc length `s` from theta0 (closed form for logarithmic spirals, Newton on
    /// the monotone s(theta) for Archimedes).
    pub fn theta_at(&self, theta0: f64, s: f64) -> f64 {
        match (*self, self.growth()) {
            (Spiral::Archimedes { a }, _) => {
                let mut t = theta0 + s / (a * (1.0 + theta0 * theta0).sqrt());
                for _ in 0..60 {
                    let f = self.arc_length(theta0, t) - s;
                    let step = f / (a * (1.0 + t * t).sqrt());
                    t -= step;
                    if step.abs() <= 4.0 * f64::EPSILON * t.abs().max(1.0) {
                        break;
                    }
                }
                t
            }
            (_, Some((a, b))) => {
                let r = self.radius(theta0) + s * b / (1.0 + b * b).sqrt();
                (r / a).ln() / b
            }
            _ => unreachable!("a spiral is Archimedes or logarithmic"),
        }
    }
}

/// A centreline: a spiral from `theta_start` over `length` of arc.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Centreline {
    /// The spiral.
    pub spiral: Spiral,
    /// Where the centreline begins (rad).
    pub theta_start: f64,
    /// Arc length.
    pub length: f64,
}

impl Centreline {
    /// The rest curvature kappa0 at arc length s.
    pub fn kappa0(&self, s: f64) -> f64 {
        self.spiral.curvature(self.spiral.theta_at(self.theta_start, s))
    }
    /// The total turning of the rest centreline, integral of kappa0 ds (rad): the angle the
    /// tangent turns through from base to tip.
    pub fn turning(&self) -> f64 {
        self.turning_to(self.length)
    }
    /// The rest tangent's turning from the base to arc length `s`, integral_0^s kappa0 ds
    /// (rad): the tangent angle of a polar curve is theta + atan(r / r'), closed form per
    /// family.
    pub fn turning_to(&self, s: f64) -> f64 {
        let t1 = self.spiral.theta_at(self.theta_start, s);
        let tangent = |t: f64| match (self.spiral, self.spiral.growth()) {
            (Spiral::Archimedes { .. }, _) => t + t.atan(),
            (_, Some((_, b))) => t + (1.0 / b).atan(),
            _ => unreachable!("a spiral is Archimedes or logarithmic"),
        };
        tangent(t1) - tangent(self.theta_start)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SPIRALS: [Spiral; 3] = [Spiral::Archimedes { a: 2.0 }, Spiral::Logarithmic { a: 3.2, b: 0.18 }, Spiral::Golden { a: 0.94 }];

    #[test]
    fn curvature_matches_finite_differences_of_the_polar_curve() {
        for sp in SPIRALS {
            for theta in [1.0, 3.0, 7.5, 12.0] {
                let h = 1e-4;
                let xy = |t: f64| (sp.radius(t) * t.cos(), sp.radius(t) * t.sin());
                let ((x0, y0), (x1, y1), (x2, y2)) = (xy(theta - h), xy(theta), xy(theta + h));
                let (dx, dy) = ((x2 - x0) / (2.0 * h), (y2 - y0) / (2.0 * h));
                let (ddx, ddy) = ((x2 - 2.0 * x1 + x0) / (h * h), (y2 - 2.0 * y1 + y0) / (h * h));
                let k = (dx * ddy - dy * ddx) / (dx * dx + dy * dy).powf(1.5);
                let c = sp.curvature(theta);
                assert!((k - c).abs() < 1e-6 * c, "{sp:?} theta {theta}: {k} vs {c}");
            }
        }
    }

    #[test]
    fn the_golden_spiral_is_logarithmic_with_b_2_ln_phi_over_pi() {
        let g = Spiral::Golden { a: 0.94 };
        let l = Spiral::Logarithmic { a: 0.94, b: 0.306_348_962_530_033_6 };
        for t in [0.0, 1.0, 5.0, 11.0] {
            assert!((g.radius(t) - 0.94 * PHI.powf(2.0 * t / std::f64::consts::PI)).abs() < 1e-12 * g.radius(t));
            assert!((g.radius(t) - l.radius(t)).abs() < 1e-12 * g.radius(t));
            assert!((g.curvature(t) - l.curvature(t)).abs() < 1e-12 * g.curvature(t));
        }
    }

    #[test]
    fn arc_lengths_match_quadrature_and_invert() {
        for sp in SPIRALS {
            let (t0, t1) = (2.0, 9.0);
            // Composite Simpson of sqrt(r^2 + r'^2) dtheta, r' by central differences.
            let n = 20_000;
            let h = (t1 - t0) / n as f64;
            let speed = |t: f64| {
                let d = (sp.radius(t + 1e-6) - sp.radius(t - 1e-6)) / 2e-6;
                (sp.radius(t).powi(2) + d * d).sqrt()
            };
            let q: f64 = (0..=n).map(|k| speed(t0 + k as f64 * h) * if k == 0 || k == n { 1.0 } else if k % 2 == 1 { 4.0 } else { 2.0 }).sum::<f64>() * h / 3.0;
            let s = sp.arc_length(t0, t1);
            assert!((q - s).abs() < 1e-8 * s, "{sp:?}: {q} vs {s}");
            assert!((sp.theta_at(t0, s) - t1).abs() < 1e-10, "{sp:?}");
        }
    }

    #[test]
    fn the_turning_is_the_integral_of_the_curvature() {
        for sp in SPIRALS {
            let c = Centreline { spiral: sp, theta_start: 2.0, length: 142.0 };
            let n = 20_000;
            let h = c.length / n as f64;
            let q: f64 = (0..=n).map(|k| c.kappa0(k as f64 * h) * if k == 0 || k == n { 1.0 } else if k % 2 == 1 { 4.0 } else { 2.0 }).sum::<f64>() * h / 3.0;
            assert!((q - c.turning()).abs() < 1e-8 * q, "{sp:?}: {q} vs {}", c.turning());
        }
    }
}
