//! The spiral's dynamics (seed 001 section III-C's explicit FEM runs, as a reduced-order model):
//! a planar discrete rod whose centreline (the fabric) does not stretch, bent by the section
//! moment of [`super::section`] less the pressure's moment, pressurised from a supply through a
//! rise law, under gravity and mass-proportional damping, striking a rigid plate through a
//! penalty contact (../shared/SEED-MODELS.md, "Seed 001").
//!
//! ```text
//! nodes x_0 .. x_N, segments e_j = x_{j+1} - x_j with |e_j| = h = S / N (constraints)
//! x_0 clamped at the base, a ghost segment e_{-1} = (h, 0) along the base tangent
//! joint i = 0 .. N-1 between e_{i-1} and e_i, Voronoi length l_0 = h / 2, l_i = h
//! curvature  kappa_i = (2 / l_i) tau_i,  tau_i = cross(e_{i-1}, e_i) / (h^2 + e_{i-1} . e_i)
//!            (= 2 tan(phi_i / 2) / l_i, phi_i the turning angle: algebraic, no atan2)
//! rest       the segments along the spiral's tangent at their midpoints (j + 1/2) h, so
//!            kappa0_i is the same measure of the rest polygon
//! energy     E = sum_i l_i [U_i(kappa_i) + M_P(t) kappa_i] - sum_i m_i g . x_i
//!                + sum_i (k_c L_i / 2) s_i^2 over the nodes inside the plate
//!            (s_i = (x_i - p) . n < 0; k_c a Winkler stiffness, L_i = h, the tip's h / 2)
//!            U_i(kappa) = integral w (1 - kappa0_i y) Psi(lambda) dy,  dU_i/dkappa = -M_w
//! moment     m_i = M_w(kappa0_i - kappa_i; kappa0_i) - M_P(t),  M_P = P(t) CS (TT + h_c / 2)
//! forces     F = -dE/dx = sum_i 2 m_i d tau_i / dx + m g - k_c L_i s_i n
//! masses     m_i = mu h (mu = rho (W H - CS)), the tip mu h / 2
//! ```
//!
//! Time stepping: RATTLE (velocity Verlet with the segment-length constraints on positions and
//! velocities), symplectic and second order; each constraint solve is a tridiagonal system
//! (Newton on the positions, one linear solve on the velocities). Damping c (1/s, force
//! -c m v) is split off exactly: v *= exp(-c dt / 2) before and after each step. The step is
//! dt = courant * 2 / omega_max with omega_max^2 = 16 K / (mu h^4) + k_c / mu, K the
//! largest tangent bending stiffness dM_w/dq at rest (the highest frequency of a uniform
//! discrete beam, plus the contact spring on its node); if K grows (Yeoh stiffening) so that
//! dt omega_max(now) / 2 > 0.8 (K formed every 8 steps), dt is halved (each halving counted). The constraint
//! multipliers start from the previous step's. Pressure histories (closed forms, + - * / sqrt and exp only):
//! step P = P_s; ramp P = P_s min(t / T, 1); exponential P = P_s (1 - e^(-t / tau));
//! orifice dP/dt = k sqrt(P_s - P), i.e. P = u (2 sqrt(P_s) - u), u = min(k t / 2, sqrt(P_s)).
//!
//! Impact: the first time a node crosses the plate's line (interpolated within the step), the
//! tip's speed then, and the peak of the total contact force over the first contact episode
//! (until the force returns to zero, or t_max). Units: any consistent set (the model runs
//! with lengths in the scene unit, stresses in C10, density 1).

use super::section::{energy, stress, stress_only};
use crate::ode::tridiag::{factor, solve_factored, thomas};
use crate::real::Real;

/// The pressure's rise from 0 at t = 0 to the supply.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rise {
    /// P = P_s from t = 0.
    Step,
    /// Linear over `time`.
    Ramp {
        /// Ramp duration.
        time: f64,
    },
    /// First order with time constant `tau`.
    Exponential {
        /// Time constant.
        tau: f64,
    },
    /// An orifice into a chamber of constant compliance: dP/dt = k sqrt(P_s - P).
    Orifice {
        /// Valve coefficient k (pressure^(1/2) per time).
        k: f64,
    },
}

impl Rise {
    /// The pressure at time t for supply `ps` (`decay` = e^(-t / tau) for the exponential,
    /// formed by the caller: the kernel cannot call exp in f64).
    pub fn pressure<T: Real>(&self, ps: T, t: T, decay: T) -> T {
        match *self {
            Rise::Step => ps,
            Rise::Ramp { time } => ps * (t / T::c(time)).min(T::one()),
            Rise::Exponential { .. } => ps * (T::one() - decay),
            Rise::Orifice { k } => {
                let root = ps.abs().sqrt();
                let u = T::c(0.5 * k) * t;
                if u >= root {
                    return ps;
                }
                let p = u * (root + root - u);
                if ps < T::zero() {
                    -p
                } else {
                    p
                }
            }
        }
    }
    /// The time by which the pressure is within 1 % of the supply.
    pub fn settled(&self) -> f64 {
        match *self {
            Rise::Step => 0.0,
            Rise::Ramp { time } => time,
            Rise::Exponential { tau } => tau * 100f64.ln(),
            Rise::Orifice { .. } => f64::INFINITY,
        }
    }
}

/// exp(x) for x <= 0 with + - * / only (the f64 kernel's form, mirrored here): halve x until
/// |x| <= 1/8, Taylor to degree 10, square back.
pub fn exp_neg<T: Real>(x: T) -> T {
    if x < T::c(-700.0) {
        return T::zero();
    }
    let mut r = x;
    let mut m = 0;
    while r < T::c(-0.125) {
        r *= T::c(0.5);
        m += 1;
    }
    let mut s = T::one();
    for k in (1..=10).rev() {
        s = T::one() + s * r / T::c(k as f64);
    }
    for _ in 0..m {
        s = s * s;
    }
    s
}

/// The rigid plate: a rectangle whose face is centred on `point` with unit outward `normal`,
/// `half_width` either side along the face and `thickness` behind it; a node inside is pushed
/// out along the normal by a Winkler foundation: `stiffness` is force per rod length per
/// penetration (a stress), node i's spring is stiffness times its length (h, the tip h / 2), so
/// the contact converges as N grows whether the rod strikes with its tip or lands flat.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plate {
    /// The face's centre.
    pub point: (f64, f64),
    /// Unit normal of the face, pointing out of the plate.
    pub normal: (f64, f64),
    /// Winkler stiffness: force per rod length per penetration.
    pub stiffness: f64,
    /// Half the face's width.
    pub half_width: f64,
    /// Depth behind the face.
    pub thickness: f64,
}

impl Plate {
    /// The (negative) signed distance of a point inside the plate, None outside.
    pub fn depth(&self, x: [f64; 2]) -> Option<f64> {
        Slab { p: [self.point.0, self.point.1], n: [self.normal.0, self.normal.1], k: self.stiffness, half_width: self.half_width, thickness: self.thickness }.depth(&x)
    }
    /// The total contact force on the nodes `x` of `rod` (node 0 is the clamp).
    pub fn force(&self, rod: &Rod, x: &[[f64; 2]]) -> f64 {
        x.iter().enumerate().skip(1).filter_map(|(i, &xi)| self.depth(xi).map(|s| -self.stiffness * rod.contact_length(i) * s)).sum()
    }
}

/// A discrete spiral rod (consistent units).
#[derive(Debug, Clone, PartialEq)]
pub struct Rod {
    /// Segments N.
    pub segments: usize,
    /// Segment length h.
    pub h: f64,
    /// Rest angle of each segment (the base tangent is 0).
    pub rest: Vec<f64>,
    /// Rest curvature at each joint, in the kernel's measure (2 tan(phi / 2) / l).
    pub k0: Vec<f64>,
    /// Mass per length mu.
    pub mu: f64,
    /// Section quadrature (y, y w weight).
    pub nodes: Vec<(f64, f64)>,
    /// The pressure's moment per pressure, CS (TT + h_c / 2).
    pub arm: f64,
    /// Section depth H.
    pub depth: f64,
    /// Yeoh C10, C20.
    pub c10: f64,
    /// Yeoh C20.
    pub c20: f64,
}

/// The load and the run of a dynamic case.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drive {
    /// Supply pressure.
    pub supply: f64,
    /// Rise law.
    pub rise: Rise,
    /// Mass-proportional damping c (1 / time).
    pub damping: f64,
    /// Gravity vector in the base frame.
    pub gravity: (f64, f64),
    /// The plate (None: run to t_max, no contact).
    pub plate: Option<Plate>,
    /// End of the run.
    pub t_max: f64,
    /// Fraction of the stability bound the step uses.
    pub courant: f64,
    /// Most steps a run may take.
    pub max_steps: u64,
}

/// How a dynamic case ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImpactStatus {
    /// Contact found.
    Ok,
    /// The rod never reached the plate by t_max (or there is no plate).
    NoContact,
    /// The stable step would need more than max_steps steps to reach t_max.
    StepTooSmall,
    /// A value became non-finite, a fibre's stretch reached zero, or a constraint solve failed.
    NonFinite,
    /// The rest rod cannot be built (kappa0 H >= 1) or starts through the plate.
    Invalid,
}

/// The result of a dynamic case.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Impact {
    /// Status.
    pub status: ImpactStatus,
    /// Time of first contact.
    pub time: f64,
    /// Peak total contact force over the first contact episode.
    pub peak_force: f64,
    /// Tip speed at first contact.
    pub tip_speed: f64,
    /// s / S of the node that touched first.
    pub contact_arc: f64,
    /// Steps taken.
    pub steps: u64,
    /// The step at the end (after any halvings).
    pub dt: f64,
    /// Times the step was halved.
    pub halvings: u32,
    /// The tip at the end of the run.
    pub tip: (f64, f64),
}

/// The tangent stiffness for the step guard is formed every this many steps.
pub const GUARD_EVERY: u64 = 8;

/// Most Newton iterations of a position-constraint solve.
pub const CONSTRAINT_ITERATIONS: u32 = 24;
/// Constraint tolerance |e|^2 - h^2 in units of the unit roundoff times h^2.
pub const CONSTRAINT_ULPS: f64 = 16.0;
/// The stability-bound factor (see the module doc).
pub const BENDING_BOUND: f64 = 16.0;
/// The step is halved when dt omega_max(now) / 2 exceeds this (the runs blow up between 0.85
/// and 1.1 on the seed's spiral).
pub const GUARD: f64 = 0.8;

impl Rod {
    /// Build the rod of `segments` segments along a rest curve with tangent turning
    /// `turning(s)` (= integral_0^s kappa0), or None if a joint's kappa0 H reaches 1.
    #[allow(clippy::too_many_arguments)] // the rod's physical inputs, each a scene value
    pub fn new(turning: impl Fn(f64) -> f64, length: f64, segments: usize, section: &super::section::Section, points: usize, c10: f64, c20: f64, density: f64) -> Option<Rod> {
        let n = segments.max(2);
        let h = length / n as f64;
        let rest: Vec<f64> = (0..n).map(|j| turning((j as f64 + 0.5) * h)).collect();
        let depth = section.depth();
        let mut k0 = Vec::with_capacity(n);
        for i in 0..n {
            let (phi, l) = if i == 0 { (rest[0], 0.5 * h) } else { (rest[i] - rest[i - 1], h) };
            let k = 2.0 * (0.5 * phi).tan() / l;
            if (k * depth).is_nan() || k * depth >= 1.0 {
                return None;
            }
            k0.push(k);
        }
        let (wc, _) = section.chamber();
        let area = (wc + 2.0 * section.side) * depth - section.chamber_area;
        Some(Rod { segments: n, h, rest, k0, mu: density * area, nodes: section.nodes_with(points), arm: section.pressure_arm(), depth, c10, c20 })
    }

    /// Voronoi length of joint i.
    pub fn joint_length(&self, i: usize) -> f64 {
        if i == 0 {
            0.5 * self.h
        } else {
            self.h
        }
    }

    /// Mass of node i (1 ..= N).
    pub fn mass(&self, i: usize) -> f64 {
        if i == self.segments {
            0.5 * self.mu * self.h
        } else {
            self.mu * self.h
        }
    }

    /// The rod length a node's contact spring stands for: h, the tip h / 2.
    pub fn contact_length(&self, i: usize) -> f64 {
        if i == self.segments {
            0.5 * self.h
        } else {
            self.h
        }
    }

    /// The rest nodes.
    pub fn rest_nodes(&self) -> Vec<[f64; 2]> {
        let mut x = vec![[0.0, 0.0]; self.segments + 1];
        for j in 0..self.segments {
            x[j + 1] = [x[j][0] + self.h * self.rest[j].cos(), x[j][1] + self.h * self.rest[j].sin()];
        }
        x
    }

    /// The tangent bending stiffness dM_w/dq at rest, largest over the joints.
    pub fn stiffness_at_rest(&self) -> f64 {
        (0..self.segments)
            .map(|i| self.nodes.iter().map(|&(y, yw)| 8.0 * self.c10 * yw * y / (1.0 - self.k0[i] * y)).sum::<f64>())
            .fold(0.0, f64::max)
    }

    /// The initial step: courant * 2 / omega_max (module doc).
    pub fn step(&self, drive: &Drive) -> f64 {
        let kc = drive.plate.map(|p| p.stiffness).unwrap_or(0.0);
        let w2 = BENDING_BOUND * self.stiffness_at_rest() / (self.mu * self.h.powi(4)) + kc / self.mu;
        drive.courant * 2.0 / w2.sqrt()
    }

    /// The discrete energy (f64; for checks): kinetic, bending and pressure, gravity, contact.
    pub fn energy(&self, drive: &Drive, p: f64, x: &[[f64; 2]], v: &[[f64; 2]]) -> f64 {
        let n = self.segments;
        let h2 = self.h * self.h;
        let mut e = 0.0;
        for i in 1..=n {
            let m = self.mass(i);
            e += 0.5 * m * (v[i][0] * v[i][0] + v[i][1] * v[i][1]) - m * (drive.gravity.0 * x[i][0] + drive.gravity.1 * x[i][1]);
            if let Some(s) = drive.plate.and_then(|pl| pl.depth(x[i])) {
                e += 0.5 * drive.plate.map_or(0.0, |pl| pl.stiffness) * self.contact_length(i) * s * s;
            }
        }
        for i in 0..n {
            let a = if i == 0 { [self.h, 0.0] } else { [x[i][0] - x[i - 1][0], x[i][1] - x[i - 1][1]] };
            let b = [x[i + 1][0] - x[i][0], x[i + 1][1] - x[i][1]];
            let l = self.joint_length(i);
            let kappa = 2.0 / l * (a[0] * b[1] - a[1] * b[0]) / (h2 + a[0] * b[0] + a[1] * b[1]);
            let q = self.k0[i] - kappa;
            let u: f64 = self.nodes.iter().map(|&(y, yw)| yw / y * (1.0 - self.k0[i] * y) * energy(q * y / (1.0 - self.k0[i] * y), self.c10, self.c20)).sum();
            e += l * (u + p * self.arm * kappa);
        }
        e
    }
}

/// Scratch of one run, in precision T.
struct State<T> {
    /// Node positions (prefix sums of the segments).
    x: Vec<[T; 2]>,
    v: Vec<[T; 2]>,
    f: Vec<[T; 2]>,
    /// Positions before the step.
    xn: Vec<[T; 2]>,
    /// Segments: the primary state (small numbers: f32 keeps its digits).
    e: Vec<[T; 2]>,
    /// Predicted, then new segments.
    ep: Vec<[T; 2]>,
    /// Constraint displacement per node.
    d: Vec<[T; 2]>,
    lam: Vec<T>,
    sub: Vec<T>,
    diag: Vec<T>,
    sup: Vec<T>,
    rhs: Vec<T>,
}

/// The rod in precision T.
struct Prepared<T> {
    n: usize,
    h: T,
    h2: T,
    k0: Vec<T>,
    inv_len: Vec<T>,
    /// y / (1 - kappa0_i y) per joint and section point.
    arms: Vec<T>,
    yw: Vec<T>,
    w: Vec<T>,
    m: Vec<T>,
    c10: T,
    c20: T,
}

/// The plate in precision T.
#[derive(Clone, Copy)]
struct Slab<T> {
    p: [T; 2],
    n: [T; 2],
    k: T,
    half_width: T,
    thickness: T,
}

impl<T: Real> Slab<T> {
    /// Signed distance from the face's line (positive outside).
    fn signed(&self, x: &[T; 2]) -> T {
        (x[0] - self.p[0]) * self.n[0] + (x[1] - self.p[1]) * self.n[1]
    }
    /// The (negative) signed distance of a point inside the plate, None outside.
    fn depth(&self, x: &[T; 2]) -> Option<T> {
        let s = self.signed(x);
        let u = -(x[0] - self.p[0]) * self.n[1] + (x[1] - self.p[1]) * self.n[0];
        (s < T::zero() && s > -self.thickness && u.abs() <= self.half_width).then_some(s)
    }
}

/// Forces at x (into st.f) for pressure moment `mp`; returns (largest tangent stiffness, total
/// contact force), or None where a fibre's stretch is not positive.
#[allow(clippy::too_many_arguments)] // the kernel's argument list, mirrored
fn forces<T: Real>(r: &Prepared<T>, e: &[[T; 2]], x: &[[T; 2]], f: &mut [[T; 2]], mp: T, g: [T; 2], plate: Option<Slab<T>>, stiffness: bool) -> Option<(T, T)> {
    let n = r.n;
    let two = T::c(2.0);
    for (fi, &m) in f.iter_mut().zip(&r.m).take(n + 1).skip(1) {
        *fi = [m * g[0], m * g[1]];
    }
    let mut kmax = T::zero();
    let q_pts = r.yw.len();
    for i in 0..n {
        let a = if i == 0 { [r.h, T::zero()] } else { e[i - 1] };
        let b = e[i];
        let den = r.h2 + a[0] * b[0] + a[1] * b[1];
        let tau = (a[0] * b[1] - a[1] * b[0]) / den;
        let q = r.k0[i] - two * tau * r.inv_len[i];
        let (mut mw, mut dm) = (T::zero(), T::zero());
        for k in 0..q_pts {
            let arm = r.arms[i * q_pts + k];
            let delta = q * arm;
            if delta.is_nan() || delta <= -T::one() {
                return None;
            }
            if stiffness {
                let (s, ds) = stress(delta, r.c10, r.c20);
                mw += s * r.yw[k];
                dm += ds * arm * r.yw[k];
            } else {
                mw += stress_only(delta, r.c10, r.c20) * r.yw[k];
            }
        }
        kmax = kmax.max(dm);
        let c = two * (mw - mp) / den;
        // d tau / d b = (perp(a) - tau a) / den, d tau / d a = (-perp(b) - tau b) / den.
        let gb = [c * (-a[1] - tau * a[0]), c * (a[0] - tau * a[1])];
        f[i + 1][0] += gb[0];
        f[i + 1][1] += gb[1];
        if i > 0 {
            let ga = [c * (b[1] - tau * b[0]), c * (-b[0] - tau * b[1])];
            f[i][0] += ga[0] - gb[0];
            f[i][1] += ga[1] - gb[1];
            if i > 1 {
                f[i - 1][0] -= ga[0];
                f[i - 1][1] -= ga[1];
            }
        }
    }
    let mut fc = T::zero();
    if let Some(sl) = plate {
        for (i, (fi, xi)) in f.iter_mut().zip(x.iter()).enumerate().take(n + 1).skip(1) {
            if let Some(s) = sl.depth(xi) {
                let push = -sl.k * s * if i == n { T::c(0.5) * r.h } else { r.h };
                fi[0] += push * sl.n[0];
                fi[1] += push * sl.n[1];
                fc += push;
            }
        }
    }
    Some((kmax, fc))
}

/// Project the predicted segments st.ep onto |e_j| = h with multipliers along the old
/// segments st.e (Newton, tridiagonal): st.ep becomes the new segments and st.d the
/// constraint displacement of each node; false on failure.
#[allow(clippy::neg_cmp_op_on_partial_ord)] // NaN must propagate into `worst`
fn project_positions<T: Real>(r: &Prepared<T>, st: &mut State<T>) -> bool {
    let n = r.n;
    let two = T::c(2.0);
    let tol = T::c(CONSTRAINT_ULPS * T::UNIT_ROUNDOFF) * r.h2;
    // E_j = e~_j + lam_j (w_j + w_{j+1}) e_j - w_{j+1} lam_{j+1} e_{j+1} - w_j lam_{j-1} e_{j-1}
    let seg = |ep: &[[T; 2]], lam: &[T], e: &[[T; 2]], j: usize| -> [T; 2] {
        let mut s = ep[j];
        let c = lam[j] * (r.w[j] + r.w[j + 1]);
        s[0] += c * e[j][0];
        s[1] += c * e[j][1];
        if j + 1 < n {
            let c = r.w[j + 1] * lam[j + 1];
            s[0] -= c * e[j + 1][0];
            s[1] -= c * e[j + 1][1];
        }
        if j > 0 {
            let c = r.w[j] * lam[j - 1];
            s[0] -= c * e[j - 1][0];
            s[1] -= c * e[j - 1][1];
        }
        s
    };
    // A chord iteration: the Jacobian formed and factored at the first iterate (the
    // multipliers start from the last step's, so it is close), refactored if it stalls.
    let mut converged = false;
    let mut factored = false;
    let mut last = T::infinity();
    for _ in 0..CONSTRAINT_ITERATIONS {
        let mut worst = T::zero();
        for j in 0..n {
            let s = seg(&st.ep, &st.lam, &st.e, j);
            let res = s[0] * s[0] + s[1] * s[1] - r.h2;
            // NaN propagates (f64::max would drop it, and WGSL's max leaves it unspecified).
            if !(res.abs() <= worst) {
                worst = res.abs();
            }
            st.rhs[j] = -res;
            if !factored {
                let dot = |u: [T; 2]| s[0] * u[0] + s[1] * u[1];
                st.diag[j] = two * (r.w[j] + r.w[j + 1]) * dot(st.e[j]);
                st.sup[j] = if j + 1 < n { -two * r.w[j + 1] * dot(st.e[j + 1]) } else { T::zero() };
                st.sub[j] = if j > 0 { -two * r.w[j] * dot(st.e[j - 1]) } else { T::zero() };
            }
        }
        if !worst.is_finite() {
            return false;
        }
        if worst <= tol {
            converged = true;
            break;
        }
        if factored && worst > T::c(0.25) * last {
            // Stalled: refactor at this iterate next time round.
            factored = false;
            last = worst;
            continue;
        }
        if !factored {
            if !factor(&mut st.sub, &mut st.diag, &st.sup) {
                return false;
            }
            factored = true;
        }
        last = worst;
        solve_factored(&st.sub, &st.diag, &st.sup, &mut st.rhs);
        for j in 0..n {
            st.lam[j] += st.rhs[j];
        }
    }
    if !converged {
        return false;
    }
    for j in 0..n {
        st.rhs[j] = T::zero();
    }
    // The new segments, then d_i = w_i (lam_{i-1} e_{i-1} - lam_i e_i).
    for j in 0..n {
        let s = seg(&st.ep, &st.lam, &st.e, j);
        st.rhs[j] = T::zero();
        st.d[j + 1] = [st.lam[j] * st.e[j][0], st.lam[j] * st.e[j][1]];
        st.ep[j] = s;
    }
    for i in 1..=n {
        if i < n {
            st.d[i][0] -= st.lam[i] * st.e[i][0];
            st.d[i][1] -= st.lam[i] * st.e[i][1];
        }
        st.d[i][0] *= r.w[i];
        st.d[i][1] *= r.w[i];
    }
    true
}

/// Remove the velocity components that would change a segment's length (one tridiagonal
/// solve, segments st.e at the new positions); false on a vanishing pivot.
fn project_velocities<T: Real>(r: &Prepared<T>, st: &mut State<T>) -> bool {
    let n = r.n;
    for j in 0..n {
        let e = st.e[j];
        let dot = |u: [T; 2]| e[0] * u[0] + e[1] * u[1];
        let dv = [st.v[j + 1][0] - st.v[j][0], st.v[j + 1][1] - st.v[j][1]];
        st.rhs[j] = -dot(dv);
        st.diag[j] = (r.w[j] + r.w[j + 1]) * dot(e);
        st.sup[j] = if j + 1 < n { -r.w[j + 1] * dot(st.e[j + 1]) } else { T::zero() };
        st.sub[j] = if j > 0 { -r.w[j] * dot(st.e[j - 1]) } else { T::zero() };
    }
    if !thomas(&mut st.sub, &mut st.diag, &st.sup, &mut st.rhs) {
        return false;
    }
    for i in 1..=n {
        let mut d = [st.rhs[i - 1] * st.e[i - 1][0], st.rhs[i - 1] * st.e[i - 1][1]];
        if i < n {
            d[0] -= st.rhs[i] * st.e[i][0];
            d[1] -= st.rhs[i] * st.e[i][1];
        }
        st.v[i][0] += r.w[i] * d[0];
        st.v[i][1] += r.w[i] * d[1];
    }
    true
}

/// What a run reports to an observer at every step: time, pressure, nodes, velocities.
pub type Observer<'a> = &'a mut dyn FnMut(f64, f64, &[[f64; 2]], &[[f64; 2]]);

/// A start state: node positions and velocities.
pub type Start<'a> = (&'a [[f64; 2]], &'a [[f64; 2]]);

/// Run a dynamic case in precision T from rest (or from `start`, positions and velocities),
/// calling `observe` after every step if given.
pub fn simulate<T: Real>(rod: &Rod, drive: &Drive, start: Option<Start>, mut observe: Option<Observer>) -> Impact {
    let n = rod.segments;
    let mut out = Impact { status: ImpactStatus::NoContact, time: f64::NAN, peak_force: f64::NAN, tip_speed: f64::NAN, contact_arc: f64::NAN, steps: 0, dt: f64::NAN, halvings: 0, tip: (f64::NAN, f64::NAN) };
    let q = rod.nodes.len();
    let mut arms = Vec::with_capacity(n * q);
    for i in 0..n {
        for &(y, _) in &rod.nodes {
            arms.push(T::c(y) / (T::one() - T::c(rod.k0[i]) * T::c(y)));
        }
    }
    let mut w = vec![T::zero(); n + 1];
    let mut m = vec![T::zero(); n + 1];
    for i in 1..=n {
        m[i] = T::c(rod.mass(i));
        w[i] = T::one() / m[i];
    }
    let r = Prepared {
        n,
        h: T::c(rod.h),
        h2: T::c(rod.h * rod.h),
        k0: rod.k0.iter().map(|&k| T::c(k)).collect(),
        inv_len: (0..n).map(|i| T::c(1.0 / rod.joint_length(i))).collect(),
        arms,
        yw: rod.nodes.iter().map(|&(_, yw)| T::c(yw)).collect(),
        w,
        m,
        c10: T::c(rod.c10),
        c20: T::c(rod.c20),
    };
    let rest = rod.rest_nodes();
    let (x0, v0): (Vec<[f64; 2]>, Vec<[f64; 2]>) = match start {
        Some((x, v)) => (x.to_vec(), v.to_vec()),
        None => (rest, vec![[0.0; 2]; n + 1]),
    };
    let conv = |a: &[[f64; 2]]| -> Vec<[T; 2]> { a.iter().map(|p| [T::c(p[0]), T::c(p[1])]).collect() };
    let zeros = vec![T::zero(); n];
    let x0t = conv(&x0);
    let e0: Vec<[T; 2]> = (0..n).map(|j| [x0t[j + 1][0] - x0t[j][0], x0t[j + 1][1] - x0t[j][1]]).collect();
    let mut st = State { x: x0t.clone(), v: conv(&v0), f: vec![[T::zero(); 2]; n + 1], xn: x0t, e: e0.clone(), ep: e0, d: vec![[T::zero(); 2]; n + 1], lam: zeros.clone(), sub: zeros.clone(), diag: zeros.clone(), sup: zeros.clone(), rhs: zeros };
    let plate = drive.plate.map(|p| Slab { p: [T::c(p.point.0), T::c(p.point.1)], n: [T::c(p.normal.0), T::c(p.normal.1)], k: T::c(p.stiffness), half_width: T::c(p.half_width), thickness: T::c(p.thickness) });
    let signed = |x: &[T; 2]| plate.map(|sl| sl.signed(x));
    if st.x.iter().any(|x| plate.is_some_and(|sl| sl.depth(x).is_some())) {
        out.status = ImpactStatus::Invalid;
        return out;
    }
    let dt64 = rod.step(drive);
    if dt64.is_nan() || dt64 <= 0.0 || drive.t_max / dt64 > drive.max_steps as f64 {
        out.status = ImpactStatus::StepTooSmall;
        out.dt = dt64;
        return out;
    }
    let ps = T::c(drive.supply);
    let g = [T::c(drive.gravity.0), T::c(drive.gravity.1)];
    let arm = T::c(rod.arm);
    let tau = match drive.rise {
        Rise::Exponential { tau } => tau,
        _ => f64::INFINITY,
    };
    // Factors formed once in f64 (the kernel gets them in its record), halved by sqrt.
    let mut dt = T::c(dt64);
    let mut half_damp = T::c((-0.5 * drive.damping * dt64).exp());
    let inv_tau = T::c(1.0 / tau);
    let decay = |t: T| (-t * inv_tau).exp();
    let mut t = T::zero();
    let t_max = T::c(drive.t_max);
    let half = T::c(0.5);
    let pressure = |t: T, decay: T| drive.rise.pressure(ps, t, decay);
    let Some((mut kmax, _)) = forces(&r, &st.e, &st.x, &mut st.f, pressure(t, decay(t)) * arm, g, plate, true) else {
        out.status = ImpactStatus::NonFinite;
        return out;
    };
    let bound = |k: T| -> T { T::c(BENDING_BOUND) * k / (T::c(rod.mu) * T::c(rod.h.powi(4))) + T::c(drive.plate.map(|p| p.stiffness).unwrap_or(0.0) / rod.mu) };
    let mut contact = false;
    let mut peak = T::zero();
    let mut steps = 0u64;
    let max_steps = drive.max_steps;
    let end = |st: &State<T>, out: &mut Impact, steps: u64, dt: T| {
        out.steps = steps;
        out.dt = dt.f64();
        out.tip = (st.x[n][0].f64(), st.x[n][1].f64());
    };
    while t < t_max {
        if steps >= max_steps {
            out.status = ImpactStatus::StepTooSmall;
            end(&st, &mut out, steps, dt);
            return out;
        }
        // Stability guard: halve the step while it exceeds the bound at the current stiffness.
        while dt * dt * bound(kmax) > T::c(4.0 * GUARD * GUARD) {
            dt *= half;
            half_damp = half_damp.sqrt();
            out.halvings += 1;
            if (t_max - t) / dt > T::c((max_steps - steps) as f64) {
                out.status = ImpactStatus::StepTooSmall;
                end(&st, &mut out, steps, dt);
                return out;
            }
        }
        let speed_before = (st.v[n][0] * st.v[n][0] + st.v[n][1] * st.v[n][1]).sqrt();
        for i in 1..=n {
            st.v[i][0] *= half_damp;
            st.v[i][1] *= half_damp;
            st.v[i][0] += half * dt * r.w[i] * st.f[i][0];
            st.v[i][1] += half * dt * r.w[i] * st.f[i][1];
        }
        // Predicted segments e~_j = e_j + dt (v_{j+1} - v_j), projected onto |e| = h.
        for j in 0..n {
            st.ep[j] = [st.e[j][0] + dt * (st.v[j + 1][0] - st.v[j][0]), st.e[j][1] + dt * (st.v[j + 1][1] - st.v[j][1])];
        }
        if !project_positions(&r, &mut st) {
            out.status = ImpactStatus::NonFinite;
            end(&st, &mut out, steps, dt);
            return out;
        }
        let inv_dt = T::one() / dt;
        for i in 1..=n {
            st.v[i][0] += st.d[i][0] * inv_dt;
            st.v[i][1] += st.d[i][1] * inv_dt;
        }
        std::mem::swap(&mut st.e, &mut st.ep);
        std::mem::swap(&mut st.x, &mut st.xn);
        for j in 0..n {
            st.x[j + 1] = [st.x[j][0] + st.e[j][0], st.x[j][1] + st.e[j][1]];
        }
        let t_new = t + dt;
        let Some((k, fc)) = forces(&r, &st.e, &st.x, &mut st.f, pressure(t_new, decay(t_new)) * arm, g, plate, (steps + 1).is_multiple_of(GUARD_EVERY)) else {
            out.status = ImpactStatus::NonFinite;
            end(&st, &mut out, steps, dt);
            return out;
        };
        if (steps + 1).is_multiple_of(GUARD_EVERY) {
            kmax = k;
        }
        for i in 1..=n {
            st.v[i][0] += half * dt * r.w[i] * st.f[i][0];
            st.v[i][1] += half * dt * r.w[i] * st.f[i][1];
        }
        if !project_velocities(&r, &mut st) {
            out.status = ImpactStatus::NonFinite;
            end(&st, &mut out, steps, dt);
            return out;
        }
        for i in 1..=n {
            st.v[i][0] *= half_damp;
            st.v[i][1] *= half_damp;
        }
        steps += 1;
        if !st.x[n][0].is_finite() || !st.x[n][1].is_finite() || !st.v[n][0].is_finite() || !st.v[n][1].is_finite() {
            out.status = ImpactStatus::NonFinite;
            end(&st, &mut out, steps, dt);
            return out;
        }
        if let Some(obs) = observe.as_mut() {
            let xs: Vec<[f64; 2]> = st.x.iter().map(|p| [p[0].f64(), p[1].f64()]).collect();
            let vs: Vec<[f64; 2]> = st.v.iter().map(|p| [p[0].f64(), p[1].f64()]).collect();
            obs(t_new.f64(), pressure(t_new, decay(t_new)).f64(), &xs, &vs);
        }
        if plate.is_some() {
            if !contact {
                // First crossing: the earliest interpolated time over the nodes that crossed.
                let mut best: Option<(T, usize)> = None;
                for i in 1..=n {
                    if let Some(b) = plate.and_then(|sl| sl.depth(&st.x[i])) {
                        let a = signed(&st.xn[i]).unwrap_or(T::zero());
                        let frac = if a > T::zero() { a / (a - b) } else { T::zero() };
                        if best.is_none_or(|(f, _)| frac < f) {
                            best = Some((frac, i));
                        }
                    }
                }
                if let Some((frac, i)) = best {
                    contact = true;
                    out.time = (t + frac * dt).f64();
                    let speed_after = (st.v[n][0] * st.v[n][0] + st.v[n][1] * st.v[n][1]).sqrt();
                    out.tip_speed = (speed_before + frac * (speed_after - speed_before)).f64();
                    out.contact_arc = i as f64 / n as f64;
                }
            }
            if contact {
                if fc > peak {
                    peak = fc;
                }
                if fc == T::zero() {
                    break;
                }
            }
        }
        t = t_new;
    }
    end(&st, &mut out, steps, dt);
    if contact {
        out.status = ImpactStatus::Ok;
        out.peak_force = peak.f64();
    }
    out
}

#[cfg(test)]
mod tests {
    use super::super::geometry::{Centreline, Spiral};
    use super::super::section::Section;
    use super::super::statics::Actuator;
    use super::*;

    /// Seed 001 Table I's section (mm).
    fn section() -> Section {
        Section { top: 4.0, side: 3.0, bottom: 1.6, chamber_area: 56.0, aspect: 1.0 }
    }
    /// The logarithmic spiral of Table I from r = 20 mm.
    fn spiral() -> Centreline {
        Centreline { spiral: Spiral::Logarithmic { a: 3.2, b: 0.18 }, theta_start: (20.0f64 / 3.2).ln() / 0.18, length: 142.0 }
    }
    const C20: f64 = 0.0095 / 0.096;
    fn rod(n: usize) -> Rod {
        let cl = spiral();
        Rod::new(|s| cl.turning_to(s), 142.0, n, &section(), 4, 1.0, C20, 1.0).unwrap()
    }
    fn free(supply: f64, t_max: f64, courant: f64) -> Drive {
        Drive { supply, rise: Rise::Step, damping: 0.0, gravity: (0.0, -1e-4), plate: None, t_max, courant, max_steps: 10_000_000 }
    }
    /// The seed case with a plate at the quasi-static tip for 270 deg (module doc of the test).
    fn seed_drive(rod: &Rod) -> Drive {
        let cl = spiral();
        let act = Actuator { centreline: cl, section: section(), c10: 1.0, c20: C20 };
        let p = act.pressure_for::<f64>(270f64.to_radians(), 20.0, 129).unwrap();
        let tip = act.shape::<f64>(p, 129).unwrap().tip;
        let psi = cl.turning() - 270f64.to_radians() + std::f64::consts::FRAC_PI_2;
        let s = section();
        let kc = 8.0 * (s.chamber().0 + 2.0 * s.side) / s.depth();
        let _ = rod;
        Drive { supply: 0.5 / 0.096, rise: Rise::Exponential { tau: 190.0 }, damping: 0.0, gravity: (0.0, 0.0), plate: Some(Plate { point: tip, normal: (psi.cos(), psi.sin()), stiffness: kc, half_width: 15.0, thickness: 10.0 }), t_max: 9000.0, courant: 0.7, max_steps: 10_000_000 }
    }

    #[test]
    fn exp_neg_matches_exp() {
        for x in [0.0, -1e-9, -0.1, -0.125, -1.0, -7.3, -50.0, -699.0] {
            let (a, b) = (exp_neg(x), f64::exp(x));
            assert!((a - b).abs() <= 1e-12 * b, "{x}: {a} vs {b}");
        }
        assert_eq!(exp_neg(-1000.0f64), 0.0);
    }

    #[test]
    fn the_pressure_histories_reach_the_supply() {
        let ps = 2.0f64;
        assert_eq!(Rise::Step.pressure(ps, 0.0, 1.0), ps);
        assert_eq!(Rise::Ramp { time: 4.0 }.pressure(ps, 1.0, 1.0), 0.5);
        assert_eq!(Rise::Ramp { time: 4.0 }.pressure(ps, 9.0, 1.0), ps);
        // The orifice law's closed form solves dP/dt = k sqrt(P_s - P).
        let o = Rise::Orifice { k: 0.7 };
        for t in [0.1, 1.0, 3.0] {
            let h = 1e-6;
            let d = (o.pressure(ps, t + h, 1.0) - o.pressure(ps, t - h, 1.0)) / (2.0 * h);
            assert!((d - 0.7 * (ps - o.pressure(ps, t, 1.0)).sqrt()).abs() < 1e-6, "t {t}");
        }
        assert_eq!(o.pressure(ps, 100.0, 1.0), ps);
        assert!((o.pressure(-ps, 1.0, 1.0) + o.pressure(ps, 1.0, 1.0)).abs() < 1e-15);
    }

    /// Energy with a constant pressure, gravity, no damping and no contact: the error is
    /// bounded and falls as dt^2 (RATTLE is second order).
    #[test]
    fn the_undamped_rod_conserves_energy_to_second_order() {
        let r = rod(12);
        let drift = |courant: f64| -> (f64, u32) {
            let d = free(0.05 / 0.096, 4000.0, courant);
            let (mut e0, mut worst, mut ke) = (f64::NAN, 0.0f64, 0.0f64);
            let mut obs = |_t: f64, p: f64, x: &[[f64; 2]], v: &[[f64; 2]]| {
                let e = r.energy(&d, p, x, v);
                if e0.is_nan() {
                    e0 = e;
                }
                worst = worst.max((e - e0).abs());
                ke = ke.max((1..x.len()).map(|i| 0.5 * r.mass(i) * (v[i][0] * v[i][0] + v[i][1] * v[i][1])).sum());
            };
            let out = simulate::<f64>(&r, &d, None, Some(&mut obs));
            assert_eq!(out.status, ImpactStatus::NoContact);
            (worst / ke, out.halvings)
        };
        let (a, ha) = drift(0.4);
        let (b, hb) = drift(0.2);
        let (c, hc) = drift(0.1);
        assert_eq!((ha, hb, hc), (0, 0, 0));
        assert!(a < 1e-2, "relative energy error {a}");
        let (o1, o2) = ((a / b).log2(), (b / c).log2());
        eprintln!("energy errors {a:e} {b:e} {c:e}: orders {o1} {o2}");
        assert!((1.6..2.4).contains(&o1) && (1.8..2.2).contains(&o2), "errors {a} {b} {c}: orders {o1} {o2}");
    }

    /// The straight cantilever's first mode: f = 0.5596 sqrt(K / (mu L^4)), K = 8 C10 I.
    #[test]
    fn the_straight_cantilever_rings_at_its_first_natural_frequency() {
        let s = section();
        let l = 142.0;
        let error = |n: usize| -> f64 {
            let r = Rod::new(|_| 0.0, l, n, &s, 4, 1.0, C20, 1.0).unwrap();
            let f = 0.5596 * (r.stiffness_at_rest() / (r.mu * l.powi(4))).sqrt();
            // Start in the first mode's shape (small slope), at rest.
            let (beta, sigma) = (1.875_104_068_7 / l, 0.734_095_514_1);
            let slope = |x: f64| beta * ((beta * x).sinh() + (beta * x).sin() - sigma * ((beta * x).cosh() - (beta * x).cos()));
            let eps = 1e-4 / slope(l);
            let mut x = vec![[0.0, 0.0]; n + 1];
            for j in 0..n {
                let th = eps * slope((j as f64 + 0.5) * r.h);
                x[j + 1] = [x[j][0] + r.h * th.cos(), x[j][1] + r.h * th.sin()];
            }
            let v = vec![[0.0, 0.0]; n + 1];
            let d = Drive { gravity: (0.0, 0.0), ..free(0.0, 3.2 / f, 0.5) };
            let (mut last, mut crossings) = ((0.0, x[n][1]), Vec::new());
            let mut obs = |t: f64, _p: f64, x: &[[f64; 2]], _v: &[[f64; 2]]| {
                let y = x[x.len() - 1][1];
                if (y < 0.0) != (last.1 < 0.0) {
                    crossings.push(last.0 + (t - last.0) * last.1 / (last.1 - y));
                }
                last = (t, y);
            };
            simulate::<f64>(&r, &d, Some((&x, &v)), Some(&mut obs));
            assert!(crossings.len() >= 5, "{crossings:?}");
            let period = 2.0 * (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
            (1.0 / period / f - 1.0).abs()
        };
        let (e16, e32) = (error(16), error(32));
        eprintln!("cantilever frequency errors: N 16 {e16:e}, N 32 {e32:e}");
        assert!(e32 < 2e-3, "N 32: relative frequency error {e32}");
        assert!(e32 < e16, "N 16 {e16}, N 32 {e32}");
    }

    /// A slow, damped ramp ends at the quasi-static shape, closer as N grows.
    #[test]
    fn a_slow_ramp_reproduces_the_quasi_static_tip() {
        let cl = spiral();
        let act = Actuator { centreline: cl, section: section(), c10: 1.0, c20: C20 };
        let p = 0.1 / 0.096;
        let tip = act.shape::<f64>(p, 257).unwrap().tip;
        let miss = |n: usize| -> f64 {
            let r = rod(n);
            let f = 0.5596 * (r.stiffness_at_rest() / (r.mu * 142f64.powi(4))).sqrt();
            let period = 1.0 / f;
            let d = Drive { rise: Rise::Ramp { time: 8.0 * period }, damping: 2.0 * 0.7 * 2.0 * std::f64::consts::PI * f, gravity: (0.0, 0.0), ..free(p, 14.0 * period, 0.7) };
            let out = simulate::<f64>(&r, &d, None, None);
            ((out.tip.0 - tip.0).powi(2) + (out.tip.1 - tip.1).powi(2)).sqrt()
        };
        let (m12, m24) = (miss(12), miss(24));
        eprintln!("slow ramp: the tip misses the static tip by {m12} (N 12), {m24} (N 24) mm");
        assert!(m24 < 0.005 * 142.0, "N 24: the tip misses the static one by {m24} mm");
        assert!(m24 < 0.5 * m12, "N 12 {m12}, N 24 {m24}");
    }

    #[test]
    fn the_time_to_impact_converges_in_n_and_dt_and_f32_agrees() {
        let t = |n: usize, courant: f64| {
            let r = rod(n);
            let d = Drive { courant, ..seed_drive(&r) };
            let o = simulate::<f64>(&r, &d, None, None);
            assert_eq!(o.status, ImpactStatus::Ok);
            o.time
        };
        // Measured (nondimensional): 472.67, 473.18, 474.23, 474.52, 474.62 for N = 8 .. 128:
        // irregular while a node of the coarse polygon decides the first touch, then order ~1.6.
        let (t16, t32, t64) = (t(16, 0.7), t(32, 0.7), t(64, 0.7));
        assert!((t64 - t32).abs() < 0.5 * (t32 - t16).abs(), "{t16} {t32} {t64}");
        let (a, b, c) = (t(12, 0.7), t(12, 0.35), t(12, 0.175));
        assert!((c - b).abs() <= (b - a).abs(), "{a} {b} {c}");
        let r = rod(16);
        let d = seed_drive(&r);
        let (o64, o32) = (simulate::<f64>(&r, &d, None, None), simulate::<f32>(&r, &d, None, None));
        assert_eq!(o32.status, o64.status);
        for (a, b) in [(o32.time, o64.time), (o32.peak_force, o64.peak_force), (o32.tip_speed, o64.tip_speed)] {
            assert!((a - b).abs() < 1e-3 * b.abs(), "f32 {a} vs f64 {b}");
        }
    }

    #[test]
    fn a_plate_through_the_rest_spiral_is_invalid_and_a_far_plate_is_not_reached() {
        let r = rod(8);
        let mut d = seed_drive(&r);
        d.plate = d.plate.map(|p| Plate { point: (0.0, 10.0), normal: (0.0, 1.0), half_width: 200.0, ..p });
        assert_eq!(simulate::<f64>(&r, &d, None, None).status, ImpactStatus::Invalid);
        let mut d = seed_drive(&r);
        d.plate = d.plate.map(|p| Plate { point: (1000.0, 0.0), ..p });
        d.t_max = 2000.0;
        assert_eq!(simulate::<f64>(&r, &d, None, None).status, ImpactStatus::NoContact);
        let mut d = seed_drive(&r);
        d.max_steps = 10;
        assert_eq!(simulate::<f64>(&r, &d, None, None).status, ImpactStatus::StepTooSmall);
    }
}
