//! FREE kinematics and the three-fiber spiral actuator (seed 000 section II-D, eq. 9-20).
//!
//! A fiber-reinforced elastomer enclosure of rest radius `r` and length `L` carries fibers at
//! wrap angles alpha, beta (and gamma for a spiral). Fiber inextensibility in the squared form
//! (MODEL-NOTES section 2; the seed's eq. 9-11 lost the square):
//!
//! lambda1^2 cos^2(a) + lambda2^2 sin^2(a) ((theta + delta) / theta)^2 = 1,
//! theta = L tan(a) / r                                                      (eq. 9, 10)
//!
//! With `d = delta r / L` (twist over L/r) the bracket is `sin(a) + d cos(a)`, so eq. 9-10 are
//! linear in (lambda2, lambda2 d) given lambda1 and solve to
//!
//! lambda2 = (sgn(a) cos(b) S_a - sgn(b) cos(a) S_b) / sin(a - b)            (eq. 12)
//! d       = (sgn(b) sin(a) S_b - sgn(a) sin(b) S_a)
//!         / (sgn(a) cos(b) S_a - sgn(b) cos(a) S_b),  S_x = sqrt(1 - lambda1^2 cos^2 x)  (eq. 13)
//!
//! and lambda1 solves V = lambda1 lambda2^2 (eq. 14) by a safeguarded Newton iteration from
//! lambda1 = 1 ([`solve`]). The spiral ([`spiral`]) bends so that the inextensible gamma fiber,
//! on the inner side, keeps its length: on the unbent FREE it would need the stretch
//! `s = sqrt(lambda1^2 cos^2 g + lambda2^2 (sin g + d cos g)^2)` (eq. 11 unsquared), bending
//! to radius rho at distance lambda2 r shortens it by (1 - lambda2 r / rho), so
//! `rho = lambda2 r / (1 - 1/s)` (MODEL-NOTES reading of the rho "provided in [7]"). Then
//!
//! R   = rho / (1 + ((delta + psi) rho / L)^2),  psi = L tan(g) / r           (eq. 15)
//! phi = atan((delta + psi) rho / L)                                          (eq. 16)
//! lambda_x = lambda1 |sin(phi)|        (eq. 17 as read in MODEL-NOTES; the printed form is
//!                                       imaginary)
//! cost = Phi^T Q Phi,  Phi = [R^ - R, lambda_x^ - lambda_x, delta^ - delta]  (eq. 18-20)
//!
//! Everything here uses + - * / sqrt only (the trigonometry of the grid angles is done once,
//! in f64, by [`Fiber::from_deg`]), so that `shaders/free/free.wgsl` evaluates the same arithmetic
//! in f32 or f64 without the GPU's inaccurate or unreliable transcendentals. The code is
//! generic over [`Real`] so that a GPU mismatch can be split into rounding and bugs.

use crate::real::Real;

/// Outcome of one FREE case. Codes are shared with `shaders/free/free.wgsl`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// Solved.
    Ok = 0,
    /// The geometry is undefined: alpha = beta (sin(a - b) = 0), a wrap angle of 0 (its sign
    /// is undefined in eq. 12-13) or +-90 deg (theta = L tan(a) / r infinite), gamma = 0
    /// (psi = 0) or +-90 deg.
    Degenerate = 1,
    /// The volume is beyond what the fibers allow before geometric lock (no lambda1 on the
    /// branch from lambda1 = 1 reaches V).
    Locked = 2,
    /// Newton did not converge within the iteration cap.
    NoSolution = 3,
    /// A result (R, phi, cost, ...) is not finite.
    NonFinite = 4,
    /// The case's values violate a constraint (a design point outside the angles' range).
    Invalid = 5,
}

impl Status {
    /// All statuses, in code order.
    pub const ALL: [Status; 6] = [Status::Ok, Status::Degenerate, Status::Locked, Status::NoSolution, Status::NonFinite, Status::Invalid];
    /// Name written in the CSV files.
    pub fn as_str(&self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Degenerate => "degenerate",
            Status::Locked => "locked",
            Status::NoSolution => "no_solution",
            Status::NonFinite => "non_finite",
            Status::Invalid => "invalid",
        }
    }
    /// Status from its code (unknown codes read as non-finite).
    pub fn from_code(c: u32) -> Status {
        match c {
            0 => Status::Ok,
            1 => Status::Degenerate,
            2 => Status::Locked,
            3 => Status::NoSolution,
            5 => Status::Invalid,
            _ => Status::NonFinite,
        }
    }
}

/// Newton iteration cap (bisection alone needs about 60 halvings in f64).
pub const MAX_NEWTON: u32 = 100;


/// A wrap angle's cosine, sine and sign, computed once per grid value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fiber<T> {
    /// cos(angle).
    pub c: T,
    /// sin(angle).
    pub s: T,
    /// sgn(angle): -1, 0 or 1.
    pub sign: T,
}

impl Fiber<f64> {
    /// From an angle in degrees; exact zeros at 0 and +-90 deg (so that degenerate angles are
    /// recognised exactly, in every precision).
    pub fn from_deg(deg: f64) -> Fiber<f64> {
        let r = deg.to_radians();
        let c = if deg.abs() == 90.0 { 0.0 } else { r.cos() };
        let s = if deg == 0.0 { 0.0 } else { r.sin() };
        let sign = if deg > 0.0 {
            1.0
        } else if deg < 0.0 {
            -1.0
        } else {
            0.0
        };
        Fiber { c, s, sign }
    }
    /// In another precision.
    pub fn to<T: Real>(&self) -> Fiber<T> {
        Fiber { c: T::c(self.c), s: T::c(self.s), sign: T::c(self.sign) }
    }
}

/// Solved two-fiber kinematics (eq. 12-14).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kinematics<T> {
    /// Outcome; the values are NaN unless `Ok`.
    pub status: Status,
    /// Axial stretch lambda1.
    pub lambda1: T,
    /// Radial stretch lambda2.
    pub lambda2: T,
    /// Twist in units of L / r: delta = (L / r) d (eq. 13).
    pub d: T,
    /// Newton iterations taken.
    pub iterations: u32,
}

impl<T: Real> Kinematics<T> {
    fn failed(status: Status, iterations: u32) -> Self {
        Kinematics { status, lambda1: T::nan(), lambda2: T::nan(), d: T::nan(), iterations }
    }
}

/// sin(a - b) from the fibers' cosines and sines.
#[inline(always)]
pub fn sin_diff<T: Real>(a: &Fiber<T>, b: &Fiber<T>) -> T {
    a.s * b.c - a.c * b.s
}

/// lambda2 and d at axial stretch `x` (eq. 12-13), straight from the seed's formulas (used by
/// tests; [`solve`] works on the lock variable of [`Branch`]).
pub fn stretch<T: Real>(x: T, a: &Fiber<T>, b: &Fiber<T>) -> (T, T) {
    let z = T::zero();
    let sab = sin_diff(a, b);
    let sa = (T::one() - x * x * a.c * a.c).max(z).sqrt();
    let sb = (T::one() - x * x * b.c * b.c).max(z).sqrt();
    let den = a.sign * b.c * sa - b.sign * a.c * sb;
    (den / sab, (b.sign * a.s * sb - a.sign * b.s * sa) / den)
}

/// The two-fiber kinematics on the branch from rest, parametrised for accuracy. With m the
/// fiber with the larger |cos| (the one that locks first), write
/// t = S_m = sqrt(1 - lambda1^2 cos^2 m) and w = lambda1 |cos m|, so t^2 + w^2 = 1, the lock is
/// t = 0 and for the other fiber o, S_o = sqrt(cos^2 m - cos^2 o + t^2 cos^2 o) / |cos m|.
///
/// Newton runs on p = t when t < w at rest (|m| < 45 deg) and on p = w otherwise, the other
/// one following as sqrt((1 - p)(1 + p)). In lambda1 itself the lock is a square-root
/// singularity (d lambda2 / d lambda1 is infinite) and a root within a few u of it cannot be
/// told from a locked case: in f32 that flipped 12 of the 32,761 (alpha, beta) pairs of the
/// 1 degree grid to `locked`. In t the lock is a smooth point with full relative precision; but
/// for nearly hoop-wound fibers (|cos m| small, t ~ 1 at rest) t = sqrt(1 - w^2) would lose
/// lambda1 = w / |cos m| to cancellation (a factor 1 / w^2 on u), hence w there.
#[derive(Debug, Clone, Copy)]
pub struct Branch<T> {
    a: Fiber<T>,
    b: Fiber<T>,
    sab: T,
    cm: T,
    co: T,
    dd: T,
    a_locks: bool,
    /// Newton variable is w (else t).
    on_w: bool,
    /// The Newton variable at rest (lambda1 = 1).
    pub p_rest: T,
}

/// One point of a [`Branch`].
#[derive(Debug, Clone, Copy)]
pub struct BranchPoint<T> {
    /// lambda1.
    pub lambda1: T,
    /// lambda1 lambda2^2 - V (eq. 14 residual).
    pub g: T,
    /// d g / d p.
    pub dg: T,
    /// lambda2 (eq. 12).
    pub lambda2: T,
    /// d = delta r / L (eq. 13).
    pub d: T,
}

impl<T: Real> Branch<T> {
    /// The branch of a non-degenerate pair.
    pub fn new(a: &Fiber<T>, b: &Fiber<T>) -> Self {
        let (ca, cb) = (a.c.abs(), b.c.abs());
        let a_locks = ca >= cb;
        let (cm, co) = if a_locks { (ca, cb) } else { (cb, ca) };
        let t_rest = if a_locks { a.s.abs() } else { b.s.abs() };
        let on_w = t_rest > cm;
        Branch { a: *a, b: *b, sab: sin_diff(a, b), cm, co, dd: (cm - co) * (cm + co), a_locks, on_w, p_rest: if on_w { cm } else { t_rest } }
    }
    /// Evaluate at p for volume coefficient v.
    #[inline(always)]
    pub fn at(&self, p: T, v: T) -> BranchPoint<T> {
        let (z, one, two) = (T::zero(), T::one(), T::c(2.0));
        let (a, b, cm, co) = (&self.a, &self.b, self.cm, self.co);
        let q = ((one - p) * (one + p)).max(z).sqrt();
        // (t, w) and their derivatives in p.
        let (t, w, dt, dw) = if self.on_w { (q, p, -p / q, one) } else { (p, q, one, -p / q) };
        let x = w / cm;
        let dx = dw / cm;
        let (so, dso) = if self.dd == z {
            (t * (co / cm), co / cm * dt)
        } else {
            let so = (self.dd + t * t * co * co).sqrt() / cm;
            (so, t * co * co / (cm * cm * so) * dt)
        };
        let (sa, dsa, sb, dsb) = if self.a_locks { (t, dt, so, dso) } else { (so, dso, t, dt) };
        let den = a.sign * b.c * sa - b.sign * a.c * sb;
        let l2 = den / self.sab;
        let dl2 = (a.sign * b.c * dsa - b.sign * a.c * dsb) / self.sab;
        let d = (b.sign * a.s * sb - a.sign * b.s * sa) / den;
        BranchPoint { lambda1: x, g: x * l2 * l2 - v, dg: dx * l2 * l2 + two * x * l2 * dl2, lambda2: l2, d }
    }
}

/// Whether the two-fiber geometry is defined (see [`Status::Degenerate`]).
pub fn degenerate_pair<T: Real>(a: &Fiber<T>, b: &Fiber<T>) -> bool {
    let z = T::zero();
    a.sign == z || b.sign == z || a.c == z || b.c == z || sin_diff(a, b) == z
}

/// Solve eq. 14, V = lambda1 lambda2(lambda1)^2, for lambda1 on the branch that starts at the
/// rest state lambda1 = 1 (V = 1).
///
/// Safeguarded Newton (Newton steps inside a shrinking bracket, bisection otherwise). Along
/// the branch V first moves toward the target and may turn back before the geometric lock
/// lambda1 = 1 / max(|cos a|, |cos b|) (or lambda1 -> 0 for a contracting FREE). The bracket
/// [lo, hi] always holds the first crossing: `lo` has not reached V and V still moves toward
/// it there; `hi` has passed V or V has turned back. A bracket that collapses without
/// reaching V means V is beyond the reachable volume: [`Status::Locked`].
pub fn solve<T: Real>(a: &Fiber<T>, b: &Fiber<T>, v: T) -> Kinematics<T> {
    if degenerate_pair(a, b) {
        return Kinematics::failed(Status::Degenerate, 0);
    }
    let (z, one) = (T::zero(), T::one());
    let br = Branch::new(a, b);
    let t0 = br.p_rest;
    let p0 = br.at(t0, v);
    let sig = if v > one {
        one
    } else if v < one {
        -one
    } else {
        return Kinematics { status: Status::Ok, lambda1: one, lambda2: p0.lambda2, d: p0.d, iterations: 0 };
    };
    if p0.dg == z || !p0.dg.is_finite() {
        // V is stationary at rest (the 54.7 deg McKibben): no first-order branch.
        return Kinematics::failed(Status::Locked, 0);
    }
    // Direction of p (t or w, both in [0, 1]) along which V moves toward the target; the
    // bracket's far end is 0 or 1 (the lock or lambda1 -> 0, whichever lies that way).
    let dir = if p0.dg * sig > z { one } else { -one };
    let u = T::c(T::UNIT_ROUNDOFF);
    let tol_t = T::c(4.0) * u;
    let tol_g = T::c(4.0) * u * v;
    let (mut lo, mut hi) = (t0, if dir > z { one } else { z });
    // Whether V at `hi` has passed the target (then the bracket holds a sign change).
    let mut hi_past = false;
    let (mut t, mut gt, mut dgt) = (t0, p0.g, p0.dg);
    for it in 1..=MAX_NEWTON {
        let newton = t - gt / dgt;
        let inside = (newton - lo) * (newton - hi) < z;
        let use_newton = inside && dgt * dir * sig > z;
        let tn = if use_newton { newton } else { (lo + hi) * T::c(0.5) };
        let p = br.at(tn, v);
        let past = if sig > z { p.g >= z } else { p.g <= z };
        let toward = p.dg * dir * sig > z;
        if past || !toward {
            hi = tn;
            hi_past = past;
        } else {
            lo = tn;
        }
        let step = (tn - t).abs();
        t = tn;
        gt = p.g;
        dgt = p.dg;
        // p lives in [0, 1]: an absolute bracket width resolves the ends.
        let collapsed = (hi - lo).abs() <= tol_t;
        if p.g.abs() <= tol_g || (use_newton && step <= tol_t * t.abs()) || (collapsed && hi_past) {
            if !(p.lambda2 > z) || !p.lambda2.is_finite() || !p.d.is_finite() || !(p.lambda1 > z) {
                return Kinematics::failed(Status::NonFinite, it);
            }
            return Kinematics { status: Status::Ok, lambda1: p.lambda1, lambda2: p.lambda2, d: p.d, iterations: it };
        }
        if collapsed {
            // V turned back (or reached the lock) before the target.
            return Kinematics::failed(Status::Locked, it);
        }
    }
    Kinematics::failed(Status::NoSolution, MAX_NEWTON)
}

/// The spiral's geometry (eq. 15-17) for the gamma fiber `g` on solved kinematics `k`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spiral<T> {
    /// Bending radius rho of the centerline (length unit of `r`); infinite when straight.
    pub rho: T,
    /// Helix radius R (eq. 15).
    pub helix_radius: T,
    /// tan(phi), phi the helix angle (eq. 16); infinite when straight.
    pub tan_phi: T,
    /// lambda_x = lambda1 |sin(phi)| (eq. 17 as read).
    pub lambda_x: T,
}

/// Whether the gamma fiber's geometry is defined (gamma = 0: psi = 0; +-90 deg: tan undefined).
pub fn degenerate_gamma<T: Real>(g: &Fiber<T>) -> bool {
    g.sign == T::zero() || g.c == T::zero()
}

/// Spiral geometry of an `Ok` kinematics `k` with gamma fiber `g` and rest radius `r`.
///
/// When the gamma fiber would not be stretched on the unbent FREE (s <= 1) it goes slack and
/// does not bend the actuator: rho is infinite, R = 0, phi = 90 deg, lambda_x = lambda1 (the
/// limits of eq. 15-17 as rho -> infinity).
#[inline(always)]
pub fn spiral<T: Real>(k: &Kinematics<T>, g: &Fiber<T>, r: T) -> Spiral<T> {
    let one = T::one();
    let w = g.s + k.d * g.c;
    let s2 = k.lambda1 * k.lambda1 * g.c * g.c + k.lambda2 * k.lambda2 * w * w;
    if s2 <= one {
        return Spiral { rho: T::infinity(), helix_radius: T::zero(), tan_phi: T::infinity(), lambda_x: k.lambda1 };
    }
    let s = s2.sqrt();
    // 1 - 1/s = (s^2 - 1) / (s (s + 1)): one subtraction, of the squares.
    let rho = k.lambda2 * r * s * (s + one) / (s2 - one);
    // (delta + psi) rho / L = (d + tan g) rho / r.
    let kk = (k.d + g.s / g.c) * rho / r;
    let q = one + kk * kk;
    Spiral { rho, helix_radius: rho / q, tan_phi: kk, lambda_x: k.lambda1 * kk.abs() / q.sqrt() }
}

/// Design targets and weights of the cost (eq. 18-20).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Objective<T> {
    /// Target helix radius R^ (length unit of the scene).
    pub helix_radius: T,
    /// Target lambda_x^.
    pub lambda_x: T,
    /// Target twist delta^ in rad.
    pub twist: T,
    /// Symmetric weight matrix Q, row-major.
    pub q: [T; 9],
}

impl Objective<f64> {
    /// In another precision.
    pub fn to<T: Real>(&self) -> Objective<T> {
        Objective {
            helix_radius: T::c(self.helix_radius),
            lambda_x: T::c(self.lambda_x),
            twist: T::c(self.twist),
            q: self.q.map(T::c),
        }
    }
}

/// Phi^T Q Phi (eq. 18-19) for a spiral and its twist delta (rad).
#[inline(always)]
pub fn cost<T: Real>(o: &Objective<T>, sp: &Spiral<T>, delta: T) -> T {
    let p = [o.helix_radius - sp.helix_radius, o.lambda_x - sp.lambda_x, o.twist - delta];
    let mut c = T::zero();
    for i in 0..3 {
        let mut row = T::zero();
        for j in 0..3 {
            row += o.q[3 * i + j] * p[j];
        }
        c += p[i] * row;
    }
    c
}

/// Everything one (alpha, beta, gamma, V) case produces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FreeOutcome {
    /// Outcome.
    pub status: Status,
    /// lambda1.
    pub lambda1: f64,
    /// lambda2.
    pub lambda2: f64,
    /// Twist delta in rad.
    pub twist: f64,
    /// Bending radius (length unit); NaN without gamma.
    pub rho: f64,
    /// Helix radius; NaN without gamma.
    pub helix_radius: f64,
    /// Helix angle in degrees; NaN without gamma.
    pub helix_angle: f64,
    /// lambda_x; NaN without gamma.
    pub lambda_x: f64,
    /// Cost; NaN without gamma.
    pub cost: f64,
}

impl FreeOutcome {
    /// A failed case: status and NaN values.
    pub fn failed(status: Status) -> Self {
        let n = f64::NAN;
        FreeOutcome { status, lambda1: n, lambda2: n, twist: n, rho: n, helix_radius: n, helix_angle: n, lambda_x: n, cost: n }
    }
    /// From the raw values (as the GPU returns them: tan phi rather than phi), checking that
    /// the wanted values are finite. `spiral` says whether the gamma outputs are wanted.
    #[allow(clippy::too_many_arguments)]
    pub fn from_raw(status: Status, l1: f64, l2: f64, twist: f64, rho: f64, r: f64, tan_phi: f64, lx: f64, cost: f64, spiral: bool) -> Self {
        if status != Status::Ok {
            return FreeOutcome::failed(status);
        }
        let n = f64::NAN;
        let mut o = FreeOutcome { status, lambda1: l1, lambda2: l2, twist, rho: n, helix_radius: n, helix_angle: n, lambda_x: n, cost: n };
        let mut fin = l1.is_finite() && l2.is_finite() && twist.is_finite();
        if spiral {
            o.rho = rho; // infinite for a straight (slack gamma) actuator
            o.helix_radius = r;
            o.helix_angle = tan_phi.atan().to_degrees();
            o.lambda_x = lx;
            o.cost = cost;
            fin = fin && !rho.is_nan() && r.is_finite() && !tan_phi.is_nan() && lx.is_finite() && cost.is_finite();
        }
        if fin {
            o
        } else {
            FreeOutcome::failed(Status::NonFinite)
        }
    }
}

/// Evaluate one case in precision `T`: kinematics from (a, b, v), then, with a gamma fiber,
/// the spiral and the cost. `r`, `l` in the scene's length unit.
pub fn evaluate<T: Real>(a: &Fiber<T>, b: &Fiber<T>, g: Option<&Fiber<T>>, v: T, r: T, l: T, obj: &Objective<T>) -> FreeOutcome {
    let k = solve(a, b, v);
    finish(&k, g, r, l, obj)
}

/// The per-gamma part of [`evaluate`] on already solved kinematics (the CPU sweep solves each
/// (alpha, beta, V) once and reuses it for every gamma).
#[inline(always)]
pub fn finish<T: Real>(k: &Kinematics<T>, g: Option<&Fiber<T>>, r: T, l: T, obj: &Objective<T>) -> FreeOutcome {
    if k.status != Status::Ok {
        return FreeOutcome::failed(k.status);
    }
    let delta = l / r * k.d;
    match g {
        None => FreeOutcome::from_raw(Status::Ok, k.lambda1.f64(), k.lambda2.f64(), delta.f64(), 0.0, 0.0, 0.0, 0.0, 0.0, false),
        Some(g) => {
            if degenerate_gamma(g) {
                return FreeOutcome::failed(Status::Degenerate);
            }
            let sp = spiral(k, g, r);
            let c = cost(obj, &sp, delta);
            FreeOutcome::from_raw(
                Status::Ok,
                k.lambda1.f64(),
                k.lambda2.f64(),
                delta.f64(),
                sp.rho.f64(),
                sp.helix_radius.f64(),
                sp.tan_phi.f64(),
                sp.lambda_x.f64(),
                c.f64(),
                true,
            )
        }
    }
}

/// Axial stretch lambda1(V) of a two-fiber FREE (the extender, Table II: 80 / -80 deg), for
/// converting an actuator's volume coefficient into extension. `None` when the angles are
/// degenerate or V is not reachable.
pub fn axial_stretch(alpha_deg: f64, beta_deg: f64, v: f64) -> Option<f64> {
    let k = solve(&Fiber::from_deg(alpha_deg), &Fiber::from_deg(beta_deg), v);
    (k.status == Status::Ok).then_some(k.lambda1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rest_state() {
        let (a, b) = (Fiber::from_deg(30.0), Fiber::from_deg(-50.0));
        let (l2, d) = stretch(1.0, &a, &b);
        assert!((l2 - 1.0).abs() < 1e-15 && d.abs() < 1e-15, "{l2} {d}");
        let p = Branch::new(&a, &b).at(Branch::new(&a, &b).p_rest, 1.0);
        assert!((p.lambda1 - 1.0).abs() < 1e-15 && (p.lambda2 - 1.0).abs() < 1e-15 && p.d.abs() < 1e-15, "{p:?}");
    }

    #[test]
    fn branch_matches_the_seed_formulas_and_its_derivative() {
        for (al, be) in [(70.0, -40.0), (-20.0, 65.0), (72.0, -72.0), (10.0, 30.0), (20.0, -30.0), (-35.0, 5.0)] {
            let (a, b) = (Fiber::from_deg(al), Fiber::from_deg(be));
            let br = Branch::new(&a, &b);
            for t in [0.05, 0.2, 0.5] {
                let p = br.at(t, 1.3);
                let (l2, d) = stretch(p.lambda1, &a, &b);
                assert!((p.lambda2 - l2).abs() < 1e-12 && (p.d - d).abs() < 1e-10, "{al} {be} {t}: {p:?} vs {l2} {d}");
                let h = 1e-6;
                let fd = (br.at(t + h, 1.3).g - br.at(t - h, 1.3).g) / (2.0 * h);
                assert!((p.dg - fd).abs() < 1e-7 * fd.abs().max(1.0), "{al} {be} {t}: {} vs {fd}", p.dg);
            }
        }
    }
}
