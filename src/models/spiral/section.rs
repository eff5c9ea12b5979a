//! The spiral actuator's section and its quasi-static moment balance (../shared/SEED-MODELS.md,
//! "Seed 001"; after Polygerinos et al., IEEE T-RO 31(3), 2015, for bending actuators).
//!
//! The section, from the convex side: an inextensible fabric at y = 0, a top strip [0, TT] of
//! full width W, the chamber (height h_c, width w_c, area CS = w_c h_c) between two side walls
//! of t_s each, and a bottom strip of thickness BT and width W, y measured from the fabric
//! towards the centre of curvature; depth H = TT + h_c + BT, W = w_c + 2 t_s. The chamber's
//! aspect ratio h_c / w_c is a reading (the seed gives its area only; default 1). Rings stop
//! lateral expansion and the fabric does not stretch, so a fibre at depth y of a rod with rest
//! curvature kappa0 and curvature kappa has
//!
//! ```text
//! lambda(y) = (1 - kappa y) / (1 - kappa0 y)          (lateral stretch 1, thickness 1 / lambda)
//! I1 - 3 = (lambda - 1 / lambda)^2
//! S(lambda) = 2 (lambda - lambda^-3) (C10 + 2 C20 (I1 - 3))   nominal stress (Yeoh)
//! M_w(kappa) = integral_0^H S(lambda(y)) y w(y) dy          about the fabric
//! M_P = P CS (TT + h_c / 2)                               the pressure's moment, the same
//!                                                        at every section
//! ```
//!
//! and the equilibrium curvature solves M_w(kappa) = M_P at every section (a scalar root:
//! M_w falls monotonically in kappa, M_w(kappa0) = 0, so kappa < kappa0 for P > 0: the spiral
//! unwinds). Small strain: S ~ 8 C10 (lambda - 1), so a straight rod bends by
//! kappa = -M_P / K, K = 8 C10 integral y^2 w dy. A case whose kappa0 H reaches 1 is invalid
//! (the inner fibres would have zero length).

use crate::ode::quadrature::rule;
use crate::real::Real;

/// Gauss-Legendre points per strip (each strip's integrand is smooth in y).
pub const POINTS: usize = 8;

/// The section, in consistent units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Section {
    /// Top strip thickness TT (fabric side).
    pub top: f64,
    /// Each side wall's thickness t_s.
    pub side: f64,
    /// Bottom strip thickness BT.
    pub bottom: f64,
    /// Chamber area CS.
    pub chamber_area: f64,
    /// Chamber aspect ratio h_c / w_c.
    pub aspect: f64,
}

impl Section {
    /// Chamber width and height.
    pub fn chamber(&self) -> (f64, f64) {
        let w = (self.chamber_area / self.aspect).sqrt();
        (w, self.aspect * w)
    }
    /// Depth H.
    pub fn depth(&self) -> f64 {
        self.top + self.chamber().1 + self.bottom
    }
    /// The strips as (y0, y1, width).
    pub fn strips(&self) -> [(f64, f64, f64); 3] {
        let (wc, hc) = self.chamber();
        let w = wc + 2.0 * self.side;
        let (a, b) = (self.top, self.top + hc);
        [(0.0, a, w), (a, b, 2.0 * self.side), (b, b + self.bottom, w)]
    }
    /// The pressure's moment per unit pressure, CS (TT + h_c / 2).
    pub fn pressure_arm(&self) -> f64 {
        self.chamber_area * (self.top + 0.5 * self.chamber().1)
    }
    /// Second moment about the fabric, integral y^2 w dy.
    pub fn second_moment(&self) -> f64 {
        self.strips().iter().map(|&(a, b, w)| w * (b * b * b - a * a * a) / 3.0).sum()
    }
    /// Quadrature nodes over the section: (y, y w(y) times the weight).
    pub fn nodes<T: Real>(&self) -> Vec<(T, T)> {
        self.nodes_with(POINTS)
    }
    /// The same with `points` Gauss-Legendre points per strip.
    pub fn nodes_with<T: Real>(&self, points: usize) -> Vec<(T, T)> {
        let (x, wt) = rule(points);
        let mut out = Vec::with_capacity(3 * points);
        for (a, b, w) in self.strips() {
            let (mid, half) = ((a + b) / 2.0, (b - a) / 2.0);
            for k in 0..points {
                let y = mid + half * x[k];
                out.push((T::c(y), T::c(y * w * half * wt[k])));
            }
        }
        out
    }
}

/// Nominal stress S and dS/dlambda of the Yeoh strip at lambda = 1 + `delta`, formed from
/// delta without cancellation (f32 keeps its digits at small strain):
/// lambda - lambda^-3 = delta (4 + 6 delta + 4 delta^2 + delta^3) / lambda^3,
/// lambda - 1 / lambda = delta (2 + delta) / lambda.
pub fn stress<T: Real>(delta: T, c10: T, c20: T) -> (T, T) {
    let two = T::c(2.0);
    let l = T::one() + delta;
    let inv = T::one() / l;
    let d = delta * (two + delta) * inv;
    let g = c10 + two * c20 * d * d;
    let a = delta * (T::c(4.0) + delta * (T::c(6.0) + delta * (T::c(4.0) + delta))) * inv * inv * inv;
    let da = T::one() + T::c(3.0) * inv * inv * inv * inv;
    let dg = T::c(4.0) * c20 * d * (T::one() + inv * inv);
    (two * a * g, two * (da * g + a * dg))
}

/// The nominal stress S of [`stress`] alone (no derivative), the same arithmetic.
pub fn stress_only<T: Real>(delta: T, c10: T, c20: T) -> T {
    let two = T::c(2.0);
    let inv = T::one() / (T::one() + delta);
    let d = delta * (two + delta) * inv;
    let g = c10 + two * c20 * d * d;
    let a = delta * (T::c(4.0) + delta * (T::c(6.0) + delta * (T::c(4.0) + delta))) * inv * inv * inv;
    two * a * g
}

/// Stored energy per reference volume of the Yeoh strip at lambda = 1 + `delta` (lateral
/// stretch 1): C10 d^2 + C20 d^4 with d = lambda - 1 / lambda (dPsi/dlambda = S).
pub fn energy<T: Real>(delta: T, c10: T, c20: T) -> T {
    let d = delta * (T::c(2.0) + delta) / (T::one() + delta);
    let d2 = d * d;
    c10 * d2 + c20 * d2 * d2
}

/// M_w and dM_w/dq at unwinding q = kappa0 - kappa over `nodes` for rest curvature `k0`
/// (lambda - 1 = q y / (1 - kappa0 y)); None where a fibre's stretch is not positive.
pub fn moment<T: Real>(nodes: &[(T, T)], k0: T, q: T, c10: T, c20: T) -> Option<(T, T)> {
    let (mut m, mut dm) = (T::zero(), T::zero());
    for &(y, yw) in nodes {
        let arm = y / (T::one() - k0 * y);
        let delta = q * arm;
        if delta <= -T::one() {
            return None;
        }
        let (s, ds) = stress(delta, c10, c20);
        m += s * yw;
        dm += ds * arm * yw;
    }
    Some((m, dm))
}

/// The curvature with M_w = `mp` (safeguarded Newton on the unwinding q = kappa0 - kappa
/// inside a bracket grown from 0); None if no bracket is found or a rest fibre has no length
/// (kappa0 H >= 1).
pub fn curvature<T: Real>(nodes: &[(T, T)], k0: T, mp: T, c10: T, c20: T, depth: T) -> Option<T> {
    if k0 * depth >= T::one() {
        return None;
    }
    if mp == T::zero() {
        return Some(k0);
    }
    // M_w rises with q: for mp > 0 the root is at q > 0 (kappa may go negative); for mp < 0
    // at q < 0, above -(1 / H - kappa0) (the innermost fibre's stretch reaches 0 there).
    let limit = T::one() / depth - k0;
    let (mut lo, mut hi) = (T::zero(), T::zero());
    let mut found = false;
    if mp > T::zero() {
        let mut step = limit.max(k0.abs());
        for _ in 0..200 {
            hi = step;
            if moment(nodes, k0, hi, c10, c20)?.0 >= mp {
                found = true;
                break;
            }
            step = step + step;
        }
    } else {
        let mut f = T::c(0.5);
        for _ in 0..60 {
            lo = -limit * (T::one() - f);
            if moment(nodes, k0, lo, c10, c20).map(|m| m.0 <= mp).unwrap_or(true) {
                found = true;
                break;
            }
            f *= T::c(0.5);
        }
    }
    if !found {
        return None;
    }
    // Start from the small-strain answer q = M_P / K.
    let k_lin: T = nodes.iter().fold(T::zero(), |acc, &(y, yw)| acc + T::c(8.0) * c10 * yw * y / (T::one() - k0 * y));
    let mut q = mp / k_lin;
    if !(q > lo && q < hi) {
        q = (lo + hi) * T::c(0.5);
    }
    let tol = T::c(16.0 * T::UNIT_ROUNDOFF);
    for _ in 0..100 {
        let Some((m, dm)) = moment(nodes, k0, q, c10, c20) else {
            lo = q;
            q = (lo + hi) * T::c(0.5);
            continue;
        };
        let f = m - mp;
        if f > T::zero() {
            hi = q;
        } else {
            lo = q;
        }
        let newton = q - f / dm;
        let next = if newton > lo && newton < hi && dm > T::zero() { newton } else { (lo + hi) * T::c(0.5) };
        if (next - q).abs() <= tol * q.abs().max(T::min_positive_value()) {
            return Some(k0 - next);
        }
        q = next;
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Seed 001 Table I's section (mm): top 4, side 3, bottom 1.6, chamber 56 mm^2, square.
    fn section() -> Section {
        Section { top: 4.0, side: 3.0, bottom: 1.6, chamber_area: 56.0, aspect: 1.0 }
    }

    #[test]
    fn the_stress_derivative_and_the_small_strain_modulus() {
        let (c10, c20): (f64, f64) = (0.096, 0.0095);
        for d in [-0.3f64, 0.0, 0.3, 1.0] {
            let h = 1e-6;
            let fd = (stress(d + h, c10, c20).0 - stress(d - h, c10, c20).0) / (2.0 * h);
            assert!((fd - stress(d, c10, c20).1).abs() < 1e-7, "lambda {}", 1.0 + d);
            // Against the textbook form in lambda.
            let l = 1.0 + d;
            let i1 = l * l + 1.0 + 1.0 / (l * l);
            let textbook = 2.0 * (l - l.powi(-3)) * (c10 + 2.0 * c20 * (i1 - 3.0));
            assert!((stress(d, c10, c20).0 - textbook).abs() < 1e-14, "lambda {l}");
        }
        assert!((stress(0.0f64, c10, c20).1 - 8.0 * c10).abs() < 1e-15);
    }

    #[test]
    fn a_straight_rod_at_small_pressure_bends_by_mp_over_k() {
        let s = section();
        let nodes = s.nodes::<f64>();
        let c10 = 0.096;
        let k = 8.0 * c10 * s.second_moment();
        for p in [1e-7, 1e-6] {
            let mp = p * s.pressure_arm();
            let kappa = curvature(&nodes, 0.0, mp, c10, 0.0095, s.depth()).unwrap();
            let ratio = -kappa / (mp / k);
            // The nonlinearity is of the order of the strain, kappa H.
            assert!((ratio - 1.0).abs() < 10.0 * (kappa * s.depth()).abs(), "P {p}: ratio {ratio}");
        }
    }

    #[test]
    fn the_root_balances_the_moment_and_f32_agrees() {
        let s = section();
        let (c10, c20) = (0.096, 0.0095);
        // kappa0 below 1 / H = 0.076 / mm (the inner fibres need a length).
        for k0 in [0.0, 0.03, 0.06] {
            for p in [0.01, 0.05, 0.1, 0.24] {
                let mp = p * s.pressure_arm();
                let n64 = s.nodes::<f64>();
                let k = curvature(&n64, k0, mp, c10, c20, s.depth()).unwrap();
                let (m, _) = moment(&n64, k0, k0 - k, c10, c20).unwrap();
                assert!((m - mp).abs() < 1e-12 * mp, "k0 {k0} P {p}: {m} vs {mp}");
                assert!(k < k0);
                let n32 = s.nodes::<f32>();
                let k32 = curvature(&n32, k0 as f32, mp as f32, c10 as f32, c20 as f32, s.depth() as f32).unwrap();
                assert!((k32 as f64 - k).abs() < 1e-4 * (k0 - k).abs(), "f32 {k32} vs {k}");
            }
        }
    }

    #[test]
    fn suction_curls_the_rod_and_an_impossible_rest_curvature_has_no_root() {
        let s = section();
        let nodes = s.nodes::<f64>();
        let k = curvature(&nodes, 0.03, -0.01 * s.pressure_arm(), 0.096, 0.0095, s.depth()).unwrap();
        assert!(k > 0.03 && k < 1.0 / s.depth(), "{k}");
        let (m, _) = moment(&nodes, 0.03, 0.03 - k, 0.096, 0.0095).unwrap();
        assert!((m + 0.01 * s.pressure_arm()).abs() < 1e-12 * 0.01 * s.pressure_arm());
        assert_eq!(curvature(&nodes, 0.1, 0.01 * s.pressure_arm(), 0.096, 0.0095, s.depth()), None);
    }

    #[test]
    fn the_curvature_falls_monotonically_with_pressure() {
        let s = section();
        let nodes = s.nodes::<f64>();
        let mut last = 0.06;
        for p in [0.02, 0.04, 0.08, 0.16, 0.24] {
            let k = curvature(&nodes, 0.06, p * s.pressure_arm(), 0.096, 0.0095, s.depth()).unwrap();
            assert!(k < last, "P {p}: {k} not below {last}");
            last = k;
        }
    }
}
