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

pub use crate::ode::quadrature::{gauss_legendre, rule, MAX_QUADRATURE};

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

impl Winding {
    /// The fibre's angle from the axis (rad; 90 deg for hoop winding and a bare tube, whose
    /// potential does not use it).
    pub fn alpha(&self) -> f64 {
        match *self {
            Winding::Helix { alpha, .. } | Winding::Balanced { alpha } => alpha,
            _ => std::f64::consts::FRAC_PI_2,
        }
    }
    /// The sign of the twist: a helix's hand, +1 otherwise.
    pub fn hand(&self) -> f64 {
        match *self {
            Winding::Helix { hand, .. } => hand,
            _ => 1.0,
        }
    }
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

/// Outcome of a solve (results.csv's status column; index as in the model's STATUSES).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Converged to a stable equilibrium with the fibre in tension.
    Ok = 0,
    /// The continuation stopped without reaching the pressure and the tube was not near a
    /// loss of stability (Newton failed for another reason).
    NoSolution = 1,
    /// The loading path from rest reaches a pressure maximum (the Hessian of Pi turns
    /// singular) below the requested pressure: past the inflation limit point.
    LimitPoint = 2,
    /// The equilibrium holds the fibre in compression (its multiplier is negative): a real
    /// fibre would go slack, and this taut-fibre model does not apply.
    FibreSlack = 3,
    /// Converged, but the wall quadrature's error estimate at the solution (the rule against
    /// the same rule on panels split in two, [`quadrature_error`]) exceeds the accuracy the
    /// preset promises ([`quadrature_tolerance`]): the numbers are not given. (Code 5: 4 is the
    /// model's `invalid`.)
    Inaccurate = 5,
}

impl Status {
    /// From the kernel's code.
    pub fn from_code(c: u32) -> Status {
        match c {
            0 => Status::Ok,
            2 => Status::LimitPoint,
            3 => Status::FibreSlack,
            5 => Status::Inaccurate,
            _ => Status::NoSolution,
        }
    }
}

/// An equilibrium, in the units of the [`Tube`] given.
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
    /// Axial strain lz - 1 (as solved for: more digits than lz - 1 in f32).
    pub strain: f64,
    /// Radial expansion b - B.
    pub expansion: f64,
    /// Newton iterations over the whole continuation.
    pub iterations: u32,
    /// Largest |dPi/dx_k| at the solution in units of C10 A^2 (Pi per 2 pi L; x = a / A, lz;
    /// a helix's x = (w, lz), [`Potential`]).
    pub residual: f64,
    /// The error estimate of the wall quadrature ([`quadrature_error`], with the radii's
    /// share) and of f32's rounding on thick walls ([`ROUNDING_WALL_FACTOR`]); 0 at rest, NaN
    /// without a converged solution.
    pub quadrature_error: f64,
    /// Status.
    pub status: Status,
}

/// Gauss-Legendre points per panel of the wall by default (the `balanced` accuracy preset;
/// `fast` takes 8, `precise` 16). Measured on seed 002's winding scene against 24 points: 8
/// points 5.4e-10 relative in the elongation, 10 points 1.5e-12, 12 points 7.6e-15 (rounding).
pub const QUADRATURE: usize = 12;
/// Largest ratio of outer to inner radius of one panel of the wall rule. With s = R^2,
/// r^2 = s / lz + (a^2 - A^2 / lz), so I1 - 3 is a function of 1 / s (the bore's inflation,
/// decaying as 1 / R^2 into the wall) plus the twist's r^2 psi^2, a polynomial in s: the
/// integrand W R has its nearest singularities at R = 0 and r = 0, both at or inside the
/// bore. On a panel [R0, rho R0] the Gauss-Legendre error of such terms depends on rho only
/// (scale invariance; for R = 0 it falls as (rho_B)^-2n, rho_B = m + sqrt(m^2 - 1),
/// m = (rho + 1) / (rho - 1): rho = 3 gives 3.7^-24 = 2e-14 with 12 points, and one panel
/// over B / A = 155 gives 1.17^-24 = 0.02). So a wall of any thickness is split into equal
/// steps of ln R (panels of one ratio rho <= PANEL_RATIO, a rule in ln R) and keeps the
/// error the box B / A <= 3 was measured with; walls with B / A <= 3 keep one panel, the
/// rule they always had.
pub const PANEL_RATIO: f64 = 3.0;
/// Most panels of the wall rule (B / A up to 3^16 = 4.3e7 at the ratio PANEL_RATIO; thicker
/// walls take wider panels and the error check decides).
pub const MAX_PANELS: usize = 16;
/// Relative error each rule promises (`--accuracy` fast 8, balanced 12, precise 16 points
/// per panel; tests/tube.rs holds them on the random box against 32 points), and what rules
/// of fewer points are taken to promise.
pub const QUADRATURE_BOUNDS: [(usize, f64); 4] = [(16, 1e-12), (12, 1e-10), (8, 1e-6), (1, 1e-3)];
/// The quadrature check's tolerance is at least this many unit roundoffs (the error estimate
/// is a difference of two gradients and carries their rounding noise).
pub const QUADRATURE_TOL_ULPS: f64 = 1e3;
/// f32's share of the error estimate of a thick wall: ROUNDING_WALL_FACTOR u (B^2 - A^2) /
/// A^2. Newton resolves the axial strain e to about the gradient's rounding floor, absolute,
/// and the bore moves by (B^2 - A^2) de / (2 a): measured in f32 on B / A = 1541 (a helix at
/// 9 deg, 60 kPa), the bore was 6.3e-4 off, 4e-3 u (B / A)^2; the factor takes 25 times
/// that. In f32 walls with B / A above about 100 are `inaccurate`, in f64 above 3,000.
pub const ROUNDING_WALL_FACTOR: f64 = 0.1;
/// The quadrature check measures the unknowns relative to themselves or, where smaller, to
/// the load's strain scale max(|P| / C10, QUADRATURE_FLOOR) (their rounding noise is absolute).
pub const QUADRATURE_FLOOR: f64 = 1e-3;

/// The wall's quadrature: `panels` panels [A rho^k, A rho^(k+1)] (k = 0..panels), each with
/// the `n`-point Gauss-Legendre rule: node R = A rho^k (mid + half x_i) and weight
/// R A rho^k half w_i for the integrand W(R) (the R dR of integral W R dR), with
/// mid = (1 + rho) / 2 and half = (rho - 1) / 2 (a panel in units of its inner radius).
/// Written once here: the CPU's potential and the kernel's record read the same numbers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallRule {
    /// Gauss-Legendre points per panel.
    pub n: usize,
    /// Number of panels.
    pub panels: usize,
    /// Ratio rho of each panel's outer to inner radius, (B / A)^(1 / panels).
    pub ratio: f64,
    /// (1 + rho) / 2.
    pub mid: f64,
    /// (rho - 1) / 2.
    pub half: f64,
}

impl WallRule {
    /// The rule of `n` points per panel on `panels` equal steps of ln R over [A, B].
    pub fn with_panels(inner: f64, outer: f64, n: usize, panels: usize) -> WallRule {
        let panels = panels.max(1);
        let ratio = if panels == 1 { outer / inner } else { (outer / inner).powf(1.0 / panels as f64) };
        WallRule { n: n.clamp(1, MAX_QUADRATURE), panels, ratio, mid: (1.0 + ratio) / 2.0, half: (ratio - 1.0) / 2.0 }
    }
    /// The rule a wall gets: the fewest panels of ratio <= [`PANEL_RATIO`] (at most
    /// [`MAX_PANELS`]).
    pub fn of(inner: f64, outer: f64, n: usize) -> WallRule {
        let k = ((outer / inner).ln() / PANEL_RATIO.ln() * (1.0 - 1e-12)).ceil();
        let panels = if k.is_finite() { (k as usize).clamp(1, MAX_PANELS) } else { 1 };
        WallRule::with_panels(inner, outer, n, panels)
    }
    /// The check's rule: every panel split in two at its geometric mean.
    pub fn check(&self, inner: f64, outer: f64) -> WallRule {
        WallRule::with_panels(inner, outer, self.n, 2 * self.panels)
    }
    /// The nodes (R_j, R_j w_j) in f64, as the kernel forms them: lo = A, then lo *= rho.
    pub fn nodes(&self, inner: f64) -> Vec<(f64, f64)> {
        let (x, w) = rule(self.n);
        let mut out = Vec::with_capacity(self.n * self.panels);
        let mut lo = inner;
        for _ in 0..self.panels {
            let half = lo * self.half;
            for i in 0..self.n {
                let r = lo * self.mid + half * x[i];
                out.push((r, r * half * w[i]));
            }
            lo *= self.ratio;
        }
        out
    }
}

/// The relative error a rule of `n` points per panel promises ([`QUADRATURE_BOUNDS`]), and
/// the check's tolerance in a precision of unit roundoff `u`: the larger of that and
/// [`QUADRATURE_TOL_ULPS`] u.
pub fn quadrature_tolerance(n: usize, u: f64) -> f64 {
    let bound = QUADRATURE_BOUNDS.iter().find(|(k, _)| n >= *k).map(|b| b.1).unwrap_or(1e-3);
    bound.max(QUADRATURE_TOL_ULPS * u)
}
/// Newton iterations per continuation step before the step is refused.
pub const NEWTON_MAX: u32 = 16;
/// Halvings of a refused Newton step (backtracking into the domain).
pub const BACKTRACK_MAX: u32 = 30;
/// Continuation steps tried (accepted and refused) before a case gives up.
pub const MAX_ATTEMPTS: u32 = 64;
/// Smallest continuation step, as a fraction of the pressure: below it the path has stopped.
pub const MIN_STEP: f64 = 1e-6;
/// A corrector may move the predictor by at most this fraction of the predictor's step.
pub const CORRECTOR_RATIO: f64 = 0.5;
/// Below this fraction of its value at rest, the smallest eigenvalue of the Hessian of Pi
/// says the path stopped at a limit point (else: no solution).
pub const LIMIT_EIGEN_RATIO: f64 = 0.1;
/// Newton's step and the multiplier tests use TOL_ULPS unit roundoffs.
pub const TOL_ULPS: f64 = 1e3;
/// Newton's step sizes are measured as |step| / (|x| + STEP_FLOOR): the gradient's rounding
/// noise is absolute (about u C10 A^2, from the O(1) terms of dI1/dx that cancel), so the
/// unknowns are resolved to about u absolutely (u in units of A, and the axial strain).
pub const STEP_FLOOR: f64 = 1.0;


/// The kernel's mode code of a winding: 0 bare, 1 helix, 2 hoop, 3 balanced.
pub fn mode(w: &Winding) -> u32 {
    match w {
        Winding::Bare => 0,
        Winding::Helix { .. } => 1,
        Winding::Hoop => 2,
        Winding::Balanced { .. } => 3,
    }
}

/// The elastic energy and the pressure's volume term, both with derivatives in the unknowns:
/// Pi = e - p v.
#[derive(Debug, Clone, Copy)]
struct Energy<T> {
    e: Dual2<T>,
    v: Dual2<T>,
    /// a^2 - A^2 and b^2 - B^2 (for the error estimate of the radii).
    d0: Dual2<T>,
    db2: Dual2<T>,
}

impl<T: Real> Energy<T> {
    fn pi(&self, p: T) -> Dual2<T> {
        self.e - self.v.scale(p)
    }
}

/// The tube's potential with its exact derivatives in the unknowns, for one scalar type.
///
/// The unknowns are displacements, x = (u, e) with a = A + u and lz = 1 + e (bare),
/// x = (w, e) (helix: w below) or x = (e) (hoop, balanced), and every strain measure is formed
/// from them without subtracting numbers near 1 (which would cost f32 its accuracy at the
/// seed's 5 % strains):
///
/// ```text
/// d0 = a^2 - A^2 = u (2 A + u)                           bare
///    = (B^2 - A^2) e / (1 + e) + (b^2 - B^2)             helix
///    = (B^2 - A^2) e / (1 + e)                            hoop (b = B)
///    = (B^2 - A^2) e / (1 + e) - B^2 cot^2(alpha) e (2 + e)   balanced
/// d(R) = r^2 - R^2 = d0 - (R^2 - A^2) e / (1 + e),        b^2 - B^2 = d(B)
/// I1 - 3 = d / R^2 + e (2 + e) - (R^2 e (2 + e) + lz^2 d) / (r^2 lz^2) + r^2 psi^2
/// ```
///
/// The helix: with X = b / B and Y = b psi (the fibre's hoop and shear stretches on the
/// outer surface), the constraint (X s + Y c)^2 + (lz c)^2 = 1 (c, s = cos, sin alpha) is the
/// line X s + Y c = sqrt(q), q = 1 - lz^2 c^2, in the (X, Y) plane for each lz; the unknown
/// w is the distance along it from its point nearest the rest state (unit direction
/// (-c, s)), so that
///
/// ```text
/// X - 1 = -s c^2 k - c w,   Y = -c^3 k + s w,   k = e (2 + e) / (sqrt(q) + s)
///       (sqrt(q) - s = -c^2 k: no cancellation),   b^2 - B^2 = B^2 (X - 1) (2 + X - 1),
/// ```
///
/// a rotation of (X, Y): the Hessian's conditioning does not depend on alpha. (The earlier
/// unknowns (u, e) with psi = (sqrt(q) - X s) / (b c) made the twist's term of order
/// (b - B)^2 / c^2: near hoop winding, c < 1e-4, f32 lost every digit and f64 failed to
/// converge below c = 1e-6; at c = 0 this form is hoop winding with a free twist, which
/// equilibrates at psi = 0, the smooth limit.) Mode 4 (internal) is the helix off its
/// constraint: x = (nu, e) with w fixed and (X, Y) moved by nu (s, c), the constraint's unit
/// normal, for the fibre's multiplier.
#[derive(Clone)]
struct Potential<T> {
    /// A, A^2, B^2, B^2 - A^2.
    a0: T,
    a02: T,
    b02: T,
    wall: T,
    yeoh: [T; 3],
    mode: u32,
    /// cos and sin of the fibre's angle from the axis.
    c: T,
    s: T,
    /// Mode 4: the helix's w.
    w_fixed: T,
    /// (R_j, R_j w_j) of the wall rule ([`WallRule::nodes`]).
    nodes: Vec<(T, T)>,
}

impl<T: Real> Potential<T> {
    fn new(tube: &Tube, rule: &WallRule) -> Self {
        let (a0, b0) = (tube.inner, tube.outer);
        let nodes = rule.nodes(a0).into_iter().map(|(r, w)| (T::c(r), T::c(w))).collect();
        let alpha = tube.winding.alpha();
        Potential {
            a0: T::c(a0),
            a02: T::c(a0 * a0),
            b02: T::c(b0 * b0),
            wall: T::c(b0 * b0 - a0 * a0),
            yeoh: tube.yeoh.map(T::c),
            mode: mode(&tube.winding),
            c: T::c(alpha.cos()),
            s: T::c(alpha.sin()),
            w_fixed: T::zero(),
            nodes,
        }
    }

    /// The same tube on another rule.
    fn with_rule(&self, tube: &Tube, rule: &WallRule) -> Self {
        Potential { nodes: rule.nodes(tube.inner).into_iter().map(|(r, w)| (T::c(r), T::c(w))).collect(), ..self.clone() }
    }

    /// Number of unknowns: 2 for a bare tube or a helix (u or w, e), 1 for hoop and balanced
    /// (e).
    fn unknowns(&self) -> usize {
        if self.mode <= 1 || self.mode == 4 {
            2
        } else {
            1
        }
    }

    /// The energy at the unknowns `x` (None where the deformed state is not real: lz <= 0,
    /// a^2 <= 0, b <= 0, a fibre stretched at zero twist, a square root of a negative number).
    fn eval(&self, x: [T; 2]) -> Option<Energy<T>> {
        let zero = T::zero();
        let one = Dual2::c(T::one());
        let two = self.unknowns() == 2;
        let e = if two { Dual2::var(x[1], 1) } else { Dual2::var(x[0], 0) };
        let lz = one + e;
        if lz.v <= zero {
            return None;
        }
        let inv_lz = lz.recip();
        // e (2 + e) = lz^2 - 1 and e / (1 + e) = 1 - 1 / lz, without cancellation.
        let e2 = e * (e + Dual2::c(T::c(2.0)));
        let e1 = e * inv_lz;
        let cc = self.c * self.c;
        let mut psi2 = Dual2::c(zero);
        let d0 = match self.mode {
            0 => {
                let u = Dual2::var(x[0], 0);
                u * (u + Dual2::c(self.a0 + self.a0))
            }
            1 | 4 => {
                let q = one - (lz * lz).scale(cc);
                if q.v <= zero {
                    return None;
                }
                let k = e2 * (q.sqrt() + Dual2::c(self.s)).recip();
                let (w, nu) = if self.mode == 1 { (Dual2::var(x[0], 0), Dual2::c(zero)) } else { (Dual2::c(self.w_fixed), Dual2::var(x[0], 0)) };
                let dx = nu.scale(self.s) - k.scale(self.s * cc) - w.scale(self.c);
                let y = nu.scale(self.c) - k.scale(cc * self.c) + w.scale(self.s);
                let x_ = one + dx;
                if x_.v <= zero {
                    return None;
                }
                // psi^2 = Y^2 / b^2 = Y^2 / (B^2 X^2).
                let yx = y * x_.recip();
                psi2 = (yx * yx).scale(T::one() / self.b02);
                (dx * (dx + Dual2::c(T::c(2.0)))).scale(self.b02) + e1.scale(self.wall)
            }
            2 => e1.scale(self.wall),
            _ => {
                let q = one - (lz * lz).scale(cc);
                if q.v <= zero {
                    return None;
                }
                e1.scale(self.wall) - e2.scale(self.b02 * cc / (self.s * self.s))
            }
        };
        let a2 = d0 + Dual2::c(self.a02);
        if a2.v <= zero {
            return None;
        }
        let helix = self.mode == 1 || self.mode == 4;
        let [k1, k2, k3] = self.yeoh;
        // (R^2 e2 + lz^2 d) / (r^2 lz^2) = (R^2 e2 / lz^2 + d) / r^2.
        let e2_lz2 = e2 * (lz * lz).recip();
        let mut en = Dual2::c(zero);
        for &(rr, rw) in &self.nodes {
            let rr2 = rr * rr;
            let d = d0 - e1.scale(rr2 - self.a02);
            let r2 = d + Dual2::c(rr2);
            if r2.v <= zero {
                return None;
            }
            let mut j = d.scale(T::one() / rr2) + e2 - (e2_lz2.scale(rr2) + d) * r2.recip();
            if helix {
                j = j + r2 * psi2;
            }
            let w = j * (Dual2::c(k1) + j * (Dual2::c(k2) + j.scale(k3)));
            en = en + w.scale(rw);
        }
        Some(Energy { e: en, v: (a2 * lz).scale(T::c(0.5)), d0, db2: d0 - e1.scale(self.wall) })
    }
}

/// The helix's deformed state from (w, e): X - 1 = b / B - 1, Y = b psi and b^2 - B^2
/// ([`Potential`]'s formulas, without derivatives).
fn helix_state<T: Real>(pot: &Potential<T>, w: T, e: T) -> (T, T, T, T) {
    let lz = T::one() + e;
    let cc = pot.c * pot.c;
    let q = (T::one() - lz * lz * cc).sqrt();
    let k = e * (e + T::c(2.0)) / (q + pot.s);
    let dx = -(pot.s * cc) * k - pot.c * w;
    let y = -(cc * pot.c) * k + pot.s * w;
    (dx, y, pot.b02 * dx * (dx + T::c(2.0)), q)
}

/// The smallest eigenvalue of the Hessian (m unknowns).
fn min_eigen<T: Real>(h: [T; 3], m: usize) -> T {
    if m == 1 {
        return h[0];
    }
    let mean = (h[0] + h[2]) * T::c(0.5);
    let d = (h[0] - h[2]) * T::c(0.5);
    mean - (d * d + h[1] * h[1]).sqrt()
}

/// -H^-1 g (m unknowns); None when H is singular or not finite.
fn newton_step<T: Real>(g: [T; 2], h: [T; 3], m: usize) -> Option<[T; 2]> {
    if m == 2 {
        let det = h[0] * h[2] - h[1] * h[1];
        if det == T::zero() || !det.is_finite() {
            return None;
        }
        Some([-(h[2] * g[0] - h[1] * g[1]) / det, -(h[0] * g[1] - h[1] * g[0]) / det])
    } else {
        if h[0] == T::zero() || !h[0].is_finite() {
            return None;
        }
        Some([-g[0] / h[0], T::zero()])
    }
}

/// |dPi/da| A and |dPi/dlz| against C10 A^2 (Pi per 2 pi L).
fn residual_of<T: Real>(g: [T; 2], m: usize, tube: &Tube, u_scale: f64) -> f64 {
    let unit = (tube.yeoh[0] * tube.inner * tube.inner).abs().max(f64::MIN_POSITIVE);
    let r = if m == 2 { (g[0].f64().abs() * u_scale).max(g[1].f64().abs()) } else { g[0].f64().abs() };
    r / unit
}

/// A Newton step's size: the largest |step_k| / (|x_k| + floor).
fn step_size<T: Real>(step: [T; 2], x: [T; 2], m: usize, f: T) -> T {
    let s0 = step[0].abs() / (x[0].abs() + f);
    if m == 2 {
        s0.max(step[1].abs() / (x[1].abs() + f))
    } else {
        s0
    }
}

/// A converged Newton solve: the unknowns and the energy there.
type Converged<T> = ([T; 2], Energy<T>);

/// Newton from `x` at pressure `p`: the converged unknowns, its iterations and the energy
/// there, or None (the iteration count is returned either way). Each iteration evaluates the
/// energy once (the accepted point of the line search is the next iterate's evaluation).
/// Converged: a step below 4 u of the displacement, or, once below TOL_ULPS u, a step that no
/// longer shrinks fourfold (the rounding floor of the gradient).
fn newton<T: Real>(pot: &Potential<T>, mut x: [T; 2], p: T) -> (Option<Converged<T>>, u32) {
    let m = pot.unknowns();
    let u = T::c(T::UNIT_ROUNDOFF);
    let tol = T::c(TOL_ULPS) * u;
    let Some(mut en) = pot.eval(x) else { return (None, 0) };
    let mut last = T::infinity();
    let floor = T::c(STEP_FLOOR);
    for it in 1..=NEWTON_MAX {
        let f = en.pi(p);
        let Some(step) = newton_step(f.g, f.h, m) else { return (None, it) };
        let size = step_size(step, x, m, floor);
        // Converged: the step is at 4 u; or Newton contracts quadratically and predicts the
        // next step below 4 u (size^3 / last^2); or, below TOL_ULPS u, the steps stopped
        // shrinking (the rounding floor).
        let quadratic = it > 1 && size < T::c(0.25) * last && size * size * size <= T::c(4.0) * u * last * last;
        if size <= T::c(4.0) * u || quadratic || (size <= tol && size > T::c(0.25) * last) {
            let y = [x[0] + step[0], x[1] + step[1]];
            return match pot.eval(y) {
                Some(ey) => (Some((y, ey)), it),
                None => (Some((x, en)), it),
            };
        }
        last = size;
        // Backtrack into the domain and until the gradient's norm or the potential falls.
        let gn = f.g[0] * f.g[0] + f.g[1] * f.g[1];
        let mut t = T::one();
        let mut next = None;
        for _ in 0..BACKTRACK_MAX {
            let y = [x[0] + t * step[0], x[1] + t * step[1]];
            if let Some(ey) = pot.eval(y) {
                let fy = ey.pi(p);
                if fy.g[0] * fy.g[0] + fy.g[1] * fy.g[1] < gn || fy.v < f.v {
                    next = Some((y, ey));
                    break;
                }
            }
            t *= T::c(0.5);
        }
        match next {
            Some((y, ey)) => {
                x = y;
                en = ey;
            }
            None => return (None, it),
        }
    }
    (None, NEWTON_MAX)
}

/// Solve a tube at pressure `p` in precision `T`: pressure continuation from rest with a
/// tangent predictor (dx/dP = H^-1 grad v) and a Newton corrector, the step doubled after an
/// accepted step and halved after a refused one. A step is refused when Newton fails, ends at
/// an unstable equilibrium, or moves the predictor by more than [`CORRECTOR_RATIO`] of the
/// predictor's own step (it jumped to another branch). Each case's path depends on its own
/// values only, never on its neighbours or the chunking.
///
/// When the steps shrink below [`MIN_STEP`] (or [`MAX_ATTEMPTS`] run out) the status is
/// `LimitPoint` if the Hessian's smallest eigenvalue has fallen below [`LIMIT_EIGEN_RATIO`]
/// of its value at rest (the path is at a pressure maximum), else `NoSolution`. A converged
/// equilibrium whose quadrature error estimate exceeds its tolerance is `Inaccurate`
/// ([`quadrature_error`]); one whose fibre multiplier is negative is `FibreSlack`:
///
/// ```text
/// helix:     mu = -dPi/dnu / dg/dnu = -dPi/dnu / (2 sqrt(1 - lz^2 cos^2 alpha)),
///            nu along the unit normal (sin alpha, cos alpha) of the constraint's line in
///            (X, Y) = (b / B, b psi), g = (X sin alpha + Y cos alpha)^2 + lz^2 cos^2 alpha - 1;
/// hoop:      mu = -(dPi/da)_bare / (2 a)             (g = b^2 - B^2);
/// balanced:  mu = -(dPi/da)_bare B^2 / (2 a sin^2 alpha)  (g = (b/B)^2 sin^2 alpha + lz^2 cos^2 alpha - 1),
/// ```
///
/// with (dPi/da)_bare the derivative of the fibre-less potential at the solution and dPi/dnu
/// that of the potential freed of its constraint (the helix's normal derivative is bounded at
/// every alpha; the earlier -dPi/dpsi / dg/dpsi divided by cos alpha); slack when
/// mu < -TOL_ULPS u (1 + |p| / C10).
pub fn solve<T: Real>(tube: &Tube, p: f64) -> Solution {
    solve_with::<T>(tube, p, QUADRATURE)
}

/// [`solve`] with `n` Gauss-Legendre points per panel of the wall ([`WallRule::of`]).
pub fn solve_with<T: Real>(tube: &Tube, p: f64, n: usize) -> Solution {
    solve_rule::<T>(tube, p, &WallRule::of(tube.inner, tube.outer, n))
}

/// The quadrature check of a converged solution x of a [`Potential`] on `rule`: the
/// correction dx = -H^-1 (grad e_check(x) - grad e(x)) that the check's rule (every panel
/// split in two, [`WallRule::check`]) would make (one Newton step; H the Hessian of Pi at x),
/// in the largest |dx_k| / max(|x_k|, f), f = max(|P| / C10, [`QUADRATURE_FLOOR`]) the load's
/// strain scale (u in units of A): the relative error of the unknowns the rule leaves, as
/// tests/tube.rs's comparisons measure it; [`solve_rule`] adds the radii's share,
/// |grad(a^2 - A^2) . dx| / (2 a^2) and the same for b (relative: the bore of a thick wall
/// with an outer fibre moves by (B^2 - A^2) de / (2 a), so its rounding in f32 shows here
/// as well: the estimate's dx carries the two gradients' rounding noise, which is the
/// solution's). The check's rule is far more accurate than the
/// rule (the error of a panel falls as rho^-2n with its ratio), so this is the rule's own
/// error, not a bound on it.
pub fn quadrature_error(x: [f64; 2], dx: [f64; 2], m: usize, u_scale: f64, p: f64, c10: f64) -> f64 {
    let f = (p.abs() / c10).max(QUADRATURE_FLOOR);
    let r0 = dx[0].abs() / ((x[0] / u_scale).abs().max(f) * u_scale);
    if m == 2 {
        r0.max(dx[1].abs() / x[1].abs().max(f))
    } else {
        r0
    }
}

/// [`solve`] on a given wall rule.
pub fn solve_rule<T: Real>(tube: &Tube, p: f64, rule: &WallRule) -> Solution {
    let pot = Potential::<T>::new(tube, rule);
    let m = pot.unknowns();
    let zero = T::zero();
    let pt = T::c(p);
    let tol = T::c(TOL_ULPS * T::UNIT_ROUNDOFF);
    let mut x = [zero, zero];
    let mut iterations = 0u32;
    // x[0]'s unit: u in A (bare), w dimensionless (helix).
    let u_scale = if pot.mode == 0 { tube.inner } else { 1.0 };
    let fail = |status, iterations| Solution { a: f64::NAN, lz: f64::NAN, b: f64::NAN, psi: f64::NAN, strain: f64::NAN, expansion: f64::NAN, iterations, residual: f64::NAN, quadrature_error: f64::NAN, status };
    let Some(mut en) = pot.eval(x) else { return fail(Status::NoSolution, 0) };
    if p == 0.0 {
        // No load: the reference state, exactly.
        let (a, b) = (tube.inner, tube.outer);
        return Solution { a, lz: 1.0, b, psi: 0.0, strain: 0.0, expansion: 0.0, iterations: 0, residual: residual_of(en.e.g, m, tube, u_scale), quadrature_error: 0.0, status: Status::Ok };
    }
    let eig0 = min_eigen(en.e.h, m);
    if eig0 <= zero || eig0.is_nan() {
        return fail(Status::NoSolution, 0);
    }
    let inv_u = T::one() / T::c(u_scale);
    let (mut s, mut h) = (zero, T::one());
    let mut attempts = 0;
    while s < T::one() && attempts < MAX_ATTEMPTS && h >= T::c(MIN_STEP) {
        attempts += 1;
        let s1 = if s + h < T::one() { s + h } else { T::one() };
        let dp = (s1 - s) * pt;
        // Tangent: H dx/dP = grad v at the last equilibrium.
        let f = en.pi(s * pt);
        let tangent = newton_step(en.v.g, f.h, m).map(|t| [-t[0], -t[1]]).unwrap_or([zero, zero]);
        let pred = [x[0] + dp * tangent[0], x[1] + dp * tangent[1]];
        let (got, it) = newton(&pot, pred, s1 * pt);
        iterations += it;
        let accepted = got.filter(|(y, ey)| {
            let stable = min_eigen(ey.pi(s1 * pt).h, m) > zero;
            // In the max norm of (u / A or w, e): the corrector's move against the predictor's.
            let norm = |d: [T; 2]| if m == 2 { (d[0] * inv_u).abs().max(d[1].abs()) } else { d[0].abs() };
            let close = norm([y[0] - pred[0], y[1] - pred[1]]) <= T::c(CORRECTOR_RATIO) * norm([dp * tangent[0], dp * tangent[1]]) + tol;
            stable && close
        });
        match accepted {
            Some((y, ey)) => {
                x = y;
                en = ey;
                s = s1;
                h = h + h;
            }
            None => h *= T::c(0.5),
        }
    }
    if s < T::one() {
        let eig = min_eigen(en.pi(s * pt).h, m);
        let status = if eig < T::c(LIMIT_EIGEN_RATIO) * eig0 { Status::LimitPoint } else { Status::NoSolution };
        return fail(status, iterations);
    }
    let fp = en.pi(pt);
    let residual = residual_of(fp.g, m, tube, u_scale);
    // The quadrature check: one Newton correction towards the check rule's solution.
    let check = pot.with_rule(tube, &rule.check(tube.inner, tube.outer));
    let quad = match check.eval(x).and_then(|ec| newton_step([ec.e.g[0] - en.e.g[0], ec.e.g[1] - en.e.g[1]], fp.h, m)) {
        Some(dx) => {
            // The radii's share: d(a^2 - A^2) = grad d0 . dx, da / a = that / (2 a^2).
            let rad = |d: &Dual2<T>, r2: T| ((d.g[0] * dx[0] + d.g[1] * dx[1]) / (T::c(2.0) * r2)).f64().abs();
            let radii = rad(&en.d0, en.d0.v + pot.a02).max(rad(&en.db2, en.db2.v + pot.b02));
            quadrature_error([x[0].f64(), x[1].f64()], [dx[0].f64(), dx[1].f64()], m, u_scale, p, tube.yeoh[0]).max(radii)
        }
        None => f64::INFINITY,
    }
    .max(ROUNDING_WALL_FACTOR * T::UNIT_ROUNDOFF * (tube.outer * tube.outer - tube.inner * tube.inner) / (tube.inner * tube.inner));
    // The deformed state from the unknowns, without cancellation.
    let e = if m == 2 { x[1] } else { x[0] };
    let lz = T::one() + e;
    let e1 = e / lz;
    let e2 = e * (e + T::c(2.0));
    let cc = pot.c * pot.c;
    let b0 = pot.b02.sqrt();
    let (d0, b, expansion, psi_plus, mu) = match pot.mode {
        1 => {
            let (dx, y, db2, q) = helix_state(&pot, x[0], e);
            let b = b0 * (T::one() + dx);
            // The fibre's multiplier from the derivative along the constraint's normal.
            let normal = Potential::<T> { mode: 4, w_fixed: x[0], ..pot.clone() };
            let dn = normal.eval([zero, e]).map(|en| en.pi(pt).g[0]).unwrap_or(T::nan());
            (db2 + pot.wall * e1, b, b0 * dx, y / b, -dn / (T::c(2.0) * q))
        }
        _ => {
            let d0 = match pot.mode {
                0 => x[0] * (x[0] + pot.a0 + pot.a0),
                2 => pot.wall * e1,
                _ => pot.wall * e1 - pot.b02 * cc / (pot.s * pot.s) * e2,
            };
            let db2 = d0 - pot.wall * e1;
            let b = (pot.b02 + db2).sqrt();
            (d0, b, db2 / (b + b0), zero, zero)
        }
    };
    let a = (pot.a02 + d0).sqrt();
    let mu = if pot.mode >= 2 {
        let bare = Potential::<T> { mode: 0, ..pot.clone() };
        // u = a - A = d0 / (a + A).
        let u = d0 / (a + pot.a0);
        let da = bare.eval([u, e]).map(|en| en.pi(pt).g[0]).unwrap_or(T::nan());
        if pot.mode == 2 {
            -da / (T::c(2.0) * a)
        } else {
            -da * pot.b02 / (T::c(2.0) * a * pot.s * pot.s)
        }
    } else {
        mu
    };
    let hand = tube.winding.hand();
    let slack_tol = tol * (T::one() + pt.abs() / T::c(tube.yeoh[0]));
    let status = if !mu.is_finite() {
        Status::NoSolution
    } else if !(quad <= quadrature_tolerance(rule.n, T::UNIT_ROUNDOFF)) {
        Status::Inaccurate
    } else if mu < -slack_tol {
        Status::FibreSlack
    } else {
        Status::Ok
    };
    Solution { a: a.f64(), lz: lz.f64(), b: b.f64(), psi: hand * psi_plus.f64(), strain: e.f64(), expansion: expansion.f64(), iterations, residual, quadrature_error: quad, status }
}

/// Pi / (2 pi L) at (a, lz) in f64, without derivatives (for checks).
pub fn potential(tube: &Tube, p: f64, a: f64, lz: f64) -> Option<f64> {
    let pot = Potential::<f64>::new(tube, &WallRule::of(tube.inner, tube.outer, QUADRATURE));
    let x = match pot.mode {
        0 => [a - tube.inner, lz - 1.0],
        1 => {
            // w = (-c, s) . ((X, Y) - (X, Y)(w = 0)), Y from the constraint.
            let (x0, y0, _, q) = helix_state(&pot, 0.0, lz - 1.0);
            let xx = (a * a + (tube.outer * tube.outer - tube.inner * tube.inner) / lz).sqrt() / tube.outer;
            let y = (q - xx * pot.s) / pot.c;
            [-pot.c * (xx - 1.0 - x0) + pot.s * (y - y0), lz - 1.0]
        }
        _ => [lz - 1.0, 0.0],
    };
    pot.eval(x).map(|d| d.pi(p).v)
}

/// The loading curve of a bare tube by displacement control: for each deformed inner radius
/// a, the stretch lz and pressure P with dPi/da = dPi/dlz = 0 (P eliminated:
/// P = de/da / (dv/da), then dPi/dlz = 0 solved for lz by Newton from the previous point).
/// The path passes a pressure maximum as an arc-length continuation does (a increases
/// monotonically through the fold of a bare tube); used to check the limit-point status.
pub fn bare_loading_curve(tube: &Tube, a_values: &[f64]) -> Vec<(f64, f64, f64)> {
    let pot = Potential::<f64>::new(&Tube { winding: Winding::Bare, ..*tube }, &WallRule::of(tube.inner, tube.outer, QUADRATURE));
    let mut lz = 1.0;
    let mut out = vec![];
    for &a in a_values {
        // r(lz) = e_lz - P v_lz with P = e_a / v_a; Newton on lz by a secant (one unknown).
        let res = |lz: f64| -> Option<(f64, f64)> {
            let en = pot.eval([a - tube.inner, lz - 1.0])?;
            let p = en.e.g[0] / en.v.g[0];
            Some((en.e.g[1] - p * en.v.g[1], p))
        };
        let (mut l0, mut l1) = (lz, lz * (1.0 + 1e-6));
        let Some((mut r0, _)) = res(l0) else { break };
        let mut ok = None;
        for _ in 0..100 {
            let Some((r1, p1)) = res(l1) else { break };
            if (l1 - l0).abs() < 1e-15 * l1 {
                ok = Some((l1, p1));
                break;
            }
            let l2 = l1 - r1 * (l1 - l0) / (r1 - r0);
            (l0, r0, l1) = (l1, r1, l2);
        }
        let Some((l, p)) = ok else { break };
        lz = l;
        out.push((a, lz, p));
    }
    out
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
        assert_eq!(rule(16), &(x.clone(), w.clone()));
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
            let pot = Potential::<f64>::new(&t, &WallRule::of(t.inner, t.outer, QUADRATURE));
            let d = |lz: f64| pot.eval([lz - 1.0, 0.0]).unwrap().pi(p).g[0];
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

    /// The first pressure maximum of a bare tube's loading curve (displacement control).
    fn first_maximum(t: &Tube) -> f64 {
        let a: Vec<f64> = (0..8000).map(|i| t.inner * (1.0 + 0.0005 * i as f64)).collect();
        let c = bare_loading_curve(t, &a);
        assert!(c.len() > 100, "the loading curve stopped after {} points", c.len());
        let mut best = 0.0;
        for &(_, _, p) in &c[1..] {
            if p > best {
                best = p;
            } else {
                return best;
            }
        }
        panic!("no pressure maximum on the curve");
    }

    #[test]
    fn a_bare_tube_reports_its_limit_point_where_the_loading_curve_peaks() {
        // Neo-Hookean (C20 = 0) and a weakly stiffening Yeoh wall, thick and thin: the
        // pressure-stretch curve has a maximum. Just below it the continuation reaches the
        // pressure; just above it the status is limit_point, in f64 and f32.
        for (c20, wall) in [(0.0, 5.0), (0.0, 1.0), (0.002, 1.0)] {
            let t = Tube { inner: 6.5, outer: 6.5 + wall, yeoh: [0.11, c20, 0.0], winding: Winding::Bare };
            let pmax = first_maximum(&t);
            for f in [0.99, 0.999] {
                let s = solve::<f64>(&t, f * pmax);
                assert_eq!(s.status, Status::Ok, "C20 {c20}, wall {wall}: {f} Pmax");
                assert!(s.residual < 1e-9);
                assert_eq!(solve::<f32>(&t, f * pmax).status, Status::Ok, "f32, C20 {c20}, wall {wall}: {f} Pmax");
            }
            for f in [1.001, 1.01, 1.5] {
                assert_eq!(solve::<f64>(&t, f * pmax).status, Status::LimitPoint, "C20 {c20}, wall {wall}: {f} Pmax");
                assert_eq!(solve::<f32>(&t, f * pmax).status, Status::LimitPoint, "f32, C20 {c20}, wall {wall}: {f} Pmax");
            }
        }
    }

    #[test]
    fn a_fibre_that_would_have_to_push_is_slack() {
        // Under suction the tube shrinks: a hoop, balanced or helical fibre would be
        // compressed. Under pressure it is in tension. A bare tube has no fibre to go slack.
        let deg = std::f64::consts::PI / 180.0;
        for w in [Winding::Hoop, Winding::Balanced { alpha: 75.0 * deg }, Winding::Helix { alpha: 81.0 * deg, hand: 1.0 }, Winding::Helix { alpha: 81.0 * deg, hand: -1.0 }] {
            assert_eq!(solve::<f64>(&tube(w), 0.06).status, Status::Ok, "{w:?}");
            assert_eq!(solve::<f64>(&tube(w), -0.02).status, Status::FibreSlack, "{w:?}");
            assert_eq!(solve::<f32>(&tube(w), -0.02).status, Status::FibreSlack, "f32 {w:?}");
        }
        let s = solve::<f64>(&tube(Winding::Bare), -0.02);
        assert_eq!(s.status, Status::Ok);
        // Closed ends, incompressible: the axial strain is second order in P (Lame), so only
        // the bore shrinks at first order.
        assert!(s.a < 6.5 && (s.lz - 1.0).abs() < 1e-2, "{s:?}");
    }

    #[test]
    fn the_fibre_multiplier_changes_sign_with_the_pressure() {
        // Bracket: the helix's slack/taut switch is at P = 0 (the unloaded tube), not elsewhere.
        let deg = std::f64::consts::PI / 180.0;
        let t = tube(Winding::Helix { alpha: 84.0 * deg, hand: 1.0 });
        for p in [1e-4, 1e-3, 0.01, 0.1] {
            assert_eq!(solve::<f64>(&t, p).status, Status::Ok, "P {p}");
            assert_eq!(solve::<f64>(&t, -p).status, Status::FibreSlack, "P -{p}");
        }
    }

    #[test]
    fn the_quadrature_and_the_displacement_form_agree_with_the_textbook_potential() {
        // Pi from the textbook formulas (I1 from the stretches, psi from the fibre's length)
        // by composite Simpson with 20,000 intervals, against the 16-point Gauss-Legendre
        // potential in displacement form, at deformed states near and far from rest.
        let deg = std::f64::consts::PI / 180.0;
        for w in [Winding::Bare, Winding::Helix { alpha: 81.0 * deg, hand: 1.0 }, Winding::Hoop, Winding::Balanced { alpha: 60.0 * deg }] {
            for t in [tube(w), Tube { inner: 6.5, outer: 7.5, yeoh: [0.11, 0.0, 0.003], winding: w }] {
                let (a0, b0) = (t.inner, t.outer);
                for (lz, a_free) in [(1.0001, 6.5013), (1.05, 7.2), (1.4, 9.0)] {
                    let a = match w {
                        Winding::Hoop => (b0 * b0 - (b0 * b0 - a0 * a0) / lz).sqrt(),
                        Winding::Balanced { alpha } => ((1.0 - lz * lz * alpha.cos().powi(2)) * b0 * b0 / alpha.sin().powi(2) - (b0 * b0 - a0 * a0) / lz).sqrt(),
                        _ => a_free,
                    };
                    assert!(a > 0.0, "{w:?} lz {lz}: no real deformed state");
                    let r2 = |rr: f64| a * a + (rr * rr - a0 * a0) / lz;
                    let b = r2(b0).sqrt();
                    let psi = match w {
                        Winding::Helix { alpha, .. } => ((1.0 - lz * lz * alpha.cos().powi(2)).sqrt() - b / b0 * alpha.sin()) / (b * alpha.cos()),
                        _ => 0.0,
                    };
                    let f = |rr: f64| {
                        let r2 = r2(rr);
                        let i1 = rr * rr / (r2 * lz * lz) + r2 / (rr * rr) + lz * lz + r2 * psi * psi;
                        let j = i1 - 3.0;
                        (t.yeoh[0] * j + t.yeoh[1] * j * j + t.yeoh[2] * j * j * j) * rr
                    };
                    let n = 20_000;
                    let h = (b0 - a0) / n as f64;
                    let simpson: f64 = (0..=n).map(|k| f(a0 + k as f64 * h) * if k == 0 || k == n { 1.0 } else if k % 2 == 1 { 4.0 } else { 2.0 }).sum::<f64>() * h / 3.0;
                    let p = 0.06;
                    let textbook = simpson - p * a * a * lz / 2.0;
                    let got = potential(&t, p, a, lz).unwrap();
                    let scale = simpson.abs() + p * a * a * lz / 2.0;
                    assert!((got - textbook).abs() < 1e-10 * scale, "{w:?} B {b0} lz {lz}: {got} vs {textbook}");
                }
            }
        }
    }
}
