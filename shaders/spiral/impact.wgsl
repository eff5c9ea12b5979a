// Seed 001's spiral striking a plate: the planar discrete inextensible rod of
// src/models/spiral/rod.rs (`simulate`), one invocation per whole case, f32 or f64, the same
// algorithm operation for operation: RATTLE with the segments e_j as the primary state, the
// position constraints by a chord iteration (the tridiagonal Jacobian factored once with
// reciprocal pivots, refactored on a stall) from the last step's multipliers, the velocity
// constraints by one tridiagonal solve, damping split off exactly, the step guard
// (halve dt while dt^2 omega_max^2 > 4 GUARD^2, K re-formed every GUARD_EVERY steps), the
// Winkler plate, the first crossing interpolated within the step and the peak contact force
// over the first episode.
//
// src/models/spiral/gpu.rs writes the prelude: REAL, MAX_REAL, SEGMENTS (N), POINTS (section
// points Q), CONSTRAINT_ITERATIONS, GUARD_EVERY, CONSTRAINT_TOL (CONSTRAINT_ULPS U),
// BENDING_BOUND, GUARD4 (4 GUARD^2), `expn` (exp: the builtin in f32, exp_neg below in f64)
// and the layouts REC (one case: rest nodes x0, joint k0 and 1 / l_i, the arms
// y / (1 - k0_i y) per joint and point, the weights y w, masses and inverse masses per node,
// h, h^2, C10, C20, the pressure arm, mu, h^4, k_c / mu, dt0, e^(-c dt0 / 2), supply, rise law
// and its parameter, gravity, the plate, t_max, max_steps in two 16-bit halves, whether the
// f64 step check already failed, and the probe's trip count 2), OUT, ST (per case: status,
// the committed slot, the steps per dispatch, two slots) and SL (a slot: the state a step
// carries to the next). f64 arithmetic is + - * / sqrt only.
//
// Time-sliced (GpuContext::run_sliced): each dispatch advances every case by at most its
// budget of steps from the committed slot into the other one, then commits. Results do not
// depend on the slicing (the state is carried in REAL exactly); a dispatch whose loops the
// driver cut short (lavapipe bounds the loop iterations of an invocation to 65,535 in all) is
// detected by `probe`, not committed, and retried with half the budget.
//
// Rise laws: 0 step, 1 ramp (param T), 2 exponential (param 1 / tau), 3 orifice (param k / 2).
// Statuses: 0 ok, 1 no contact, 2 step too small, 3 non-finite, 4 invalid, 5 a single step
// does not fit the driver's loop bound (the host refuses the result).


const RODNODES: u32 = SEGMENTS + 1u;

const ST_OK: u32 = 0u;
const ST_NO_CONTACT: u32 = 1u;
const ST_STEP_TOO_SMALL: u32 = 2u;
const ST_NON_FINITE: u32 = 3u;
const ST_INVALID: u32 = 4u;
// advance(): the step was taken / the run ended as the CPU's loop ends (t >= t_max or the
// first contact episode is over).
const RUNNING: u32 = 100u;
const FINISHED: u32 = 101u;
// ST status: not started, running (then a final status >= 0).
const NOT_STARTED: REAL = REAL(-2.0);
const RUNNING_ST: REAL = REAL(-1.0);

// Whether the run reached its loop (the initial checks passed).
var<private> ran: bool;
// Nodes, velocities, forces, positions before the step, constraint displacements.
var<private> xs: array<vec2<REAL>, RODNODES>;
var<private> xn: array<vec2<REAL>, RODNODES>;
var<private> vs: array<vec2<REAL>, RODNODES>;
var<private> fs: array<vec2<REAL>, RODNODES>;
var<private> ds: array<vec2<REAL>, RODNODES>;
// Segments (primary state), predicted then new segments, multipliers, tridiagonal system.
var<private> es: array<vec2<REAL>, SEGMENTS>;
var<private> ep: array<vec2<REAL>, SEGMENTS>;
var<private> lam: array<REAL, SEGMENTS>;
var<private> tsub: array<REAL, SEGMENTS>;
var<private> tdia: array<REAL, SEGMENTS>;
var<private> tsup: array<REAL, SEGMENTS>;
var<private> trhs: array<REAL, SEGMENTS>;
// The run's scalars.
var<private> t: REAL;
var<private> dt: REAL;
var<private> half_damp: REAL;
var<private> kmax: REAL;
var<private> steps: u32;
var<private> halvings: u32;
var<private> contact: bool;
var<private> peak: REAL;
var<private> first_time: REAL;
var<private> tip_speed: REAL;
var<private> contact_node: u32;


// Inverse mass of node i (0 for the clamped base).
fn wt(i: u32) -> REAL {
    return rec[rb + REC_W + i];
}

fn finite(x: REAL) -> bool {
    return abs(x) <= MAX_REAL;
}

// exp(x) for x <= 0 with + - * / only (rod::exp_neg): halve until |x| <= 1/8, Taylor to
// degree 10, square back.
fn exp_neg(x: REAL) -> REAL {
    if (x < REAL(-700.0)) {
        return REAL(0.0);
    }
    var r = x;
    var m = 0u;
    while (r < REAL(-0.125)) {
        r *= REAL(0.5);
        m++;
    }
    var s = REAL(1.0);
    for (var k = 10u; k >= 1u; k--) {
        s = REAL(1.0) + s * r / REAL(k);
    }
    for (var i = 0u; i < m; i++) {
        s = s * s;
    }
    return s;
}

// S alone (section::stress_only).
fn stress_only(delta: REAL, c10: REAL, c20: REAL) -> REAL {
    let one = REAL(1.0);
    let two = REAL(2.0);
    let inv = one / (one + delta);
    let d = delta * (two + delta) * inv;
    let g = c10 + two * c20 * d * d;
    let a = delta * (REAL(4.0) + delta * (REAL(6.0) + delta * (REAL(4.0) + delta))) * inv * inv * inv;
    return two * a * g;
}

// The pressure at time t (Rise::pressure).
fn pressure(tt: REAL) -> REAL {
    let one = REAL(1.0);
    let ps = rc(REC_SUPPLY);
    let kind = u32(rc(REC_RISE));
    let a = rc(REC_RISE_PARAM);
    if (kind == 0u) {
        return ps;
    }
    if (kind == 1u) {
        return ps * min(tt / a, one);
    }
    if (kind == 2u) {
        return ps * (one - expn(-tt * a));
    }
    let root = sqrt(abs(ps));
    let u = a * tt;
    if (u >= root) {
        return ps;
    }
    let p = u * (root + root - u);
    if (ps < REAL(0.0)) {
        return -p;
    }
    return p;
}

// The plate (Slab): signed distance from the face's line, and the depth of a point (inside:
// behind the face, within the thickness and the half-width).
fn plate_on() -> bool {
    return rc(REC_PLATE) != REAL(0.0);
}

fn signed(p: vec2<REAL>) -> REAL {
    return (p.x - rc(REC_PX)) * rc(REC_NX) + (p.y - rc(REC_PY)) * rc(REC_NY);
}

struct Dp { inside: bool, s: REAL };

fn depth(p: vec2<REAL>) -> Dp {
    let s = signed(p);
    let u = -(p.x - rc(REC_PX)) * rc(REC_NY) + (p.y - rc(REC_PY)) * rc(REC_NX);
    return Dp(s < REAL(0.0) && s > -rc(REC_THICKNESS) && abs(u) <= rc(REC_HALF_WIDTH), s);
}

// The step bound omega_max^2 at stiffness k (simulate's `bound`).
fn bound(k: REAL) -> REAL {
    return BENDING_BOUND * k / (rc(REC_MU) * rc(REC_H4)) + rc(REC_KC_MU);
}

// Factor the tridiagonal matrix (tsub, tdia, tsup) in place (rod::factor): tsub becomes the
// elimination multipliers, tdia the pivots' reciprocals; false if a pivot vanishes.
fn factor() -> bool {
    for (var i = 0u; i < SEGMENTS; i++) {
        if (i > 0u) {
            tsub[i] *= tdia[i - 1u];
            tdia[i] -= tsub[i] * tsup[i - 1u];
        }
        if (tdia[i] == REAL(0.0)) {
            return false;
        }
        tdia[i] = REAL(1.0) / tdia[i];
    }
    return true;
}

// Solve with the factored matrix (rod::solve_factored); trhs becomes x.
fn solve_factored() {
    for (var i = 1u; i < SEGMENTS; i++) {
        let r = trhs[i - 1u];
        trhs[i] -= tsub[i] * r;
    }
    let last = SEGMENTS - 1u;
    trhs[last] *= tdia[last];
    for (var k = 1u; k < SEGMENTS; k++) {
        let i = last - k;
        let r = trhs[i + 1u];
        trhs[i] = (trhs[i] - tsup[i] * r) * tdia[i];
    }
}

// Forces at (es, xs) into fs for pressure moment mp (rod::forces); ok = false where a fibre's
// stretch is not positive. kmax is formed only when `stiff`.
struct Fo { ok: bool, kmax: REAL, fc: REAL };

fn forces(mp: REAL, stiff: bool) -> Fo {
    let z = REAL(0.0);
    let one = REAL(1.0);
    let two = REAL(2.0);
    let h = rc(REC_H);
    let h2 = rc(REC_H2);
    let c10 = rc(REC_C10);
    let c20 = rc(REC_C20);
    let gx = rc(REC_GX);
    let gy = rc(REC_GY);
    for (var i = 1u; i <= SEGMENTS; i++) {
        let m = rec[rb + REC_M + i];
        fs[i] = vec2<REAL>(m * gx, m * gy);
    }
    var km = z;
    for (var i = 0u; i < SEGMENTS; i++) {
        var a = vec2<REAL>(h, z);
        if (i > 0u) {
            a = es[i - 1u];
        }
        let b = es[i];
        let den = h2 + a.x * b.x + a.y * b.y;
        let tau = (a.x * b.y - a.y * b.x) / den;
        let q = rec[rb + REC_K0 + i] - two * tau * rec[rb + REC_INV_LEN + i];
        var mw = z;
        var dm = z;
        for (var k = 0u; k < POINTS; k++) {
            let arm = rec[rb + REC_ARMS + i * POINTS + k];
            let yw = rec[rb + REC_YW + k];
            let delta = q * arm;
            if (!(delta > -one)) {
                return Fo(false, z, z);
            }
            if (stiff) {
                let s = stress(delta, c10, c20);
                mw += s.s * yw;
                dm += s.ds * arm * yw;
            } else {
                mw += stress_only(delta, c10, c20) * yw;
            }
        }
        km = max(km, dm);
        let c = two * (mw - mp) / den;
        // d tau / d b = (perp(a) - tau a) / den, d tau / d a = (-perp(b) - tau b) / den.
        let gb = vec2<REAL>(c * (-a.y - tau * a.x), c * (a.x - tau * a.y));
        fs[i + 1u] += gb;
        if (i > 0u) {
            let ga = vec2<REAL>(c * (b.y - tau * b.x), c * (-b.x - tau * b.y));
            fs[i] += ga - gb;
            if (i > 1u) {
                fs[i - 1u] -= ga;
            }
        }
    }
    var fc = z;
    if (plate_on()) {
        let kc = rc(REC_KC);
        let nx = rc(REC_NX);
        let ny = rc(REC_NY);
        for (var i = 1u; i <= SEGMENTS; i++) {
            let dp = depth(xs[i]);
            if (dp.inside) {
                var len = h;
                if (i == SEGMENTS) {
                    len = REAL(0.5) * h;
                }
                let push = -kc * dp.s * len;
                fs[i].x += push * nx;
                fs[i].y += push * ny;
                fc += push;
            }
        }
    }
    return Fo(true, km, fc);
}

// The constrained segment E_j = e~_j + lam_j (w_j + w_{j+1}) e_j - w_{j+1} lam_{j+1} e_{j+1}
// - w_j lam_{j-1} e_{j-1}.
fn seg(j: u32) -> vec2<REAL> {
    var s = ep[j];
    let c = lam[j] * (wt(j) + wt(j + 1u));
    s.x += c * es[j].x;
    s.y += c * es[j].y;
    if (j + 1u < SEGMENTS) {
        let c1 = wt(j + 1u) * lam[j + 1u];
        s.x -= c1 * es[j + 1u].x;
        s.y -= c1 * es[j + 1u].y;
    }
    if (j > 0u) {
        let c2 = wt(j) * lam[j - 1u];
        s.x -= c2 * es[j - 1u].x;
        s.y -= c2 * es[j - 1u].y;
    }
    return s;
}

// Project ep onto |e_j| = h (rod::project_positions): ep becomes the new segments and ds the
// constraint displacement of each node; false on failure.
fn project_positions() -> bool {
    let z = REAL(0.0);
    let two = REAL(2.0);
    let h2 = rc(REC_H2);
    let tol = CONSTRAINT_TOL * h2;
    // A chord iteration: the Jacobian formed and factored at the first iterate, refactored
    // (at the next iterate) if it stalls.
    var converged = false;
    var factored = false;
    var last = MAX_REAL;
    for (var it = 0u; it < CONSTRAINT_ITERATIONS; it++) {
        var worst = z;
        for (var j = 0u; j < SEGMENTS; j++) {
            let s = seg(j);
            let res = s.x * s.x + s.y * s.y - h2;
            if (!(abs(res) <= worst)) {
                worst = abs(res);
            }
            trhs[j] = -res;
            if (!factored) {
                tdia[j] = two * (wt(j) + wt(j + 1u)) * (s.x * es[j].x + s.y * es[j].y);
                tsup[j] = z;
                if (j + 1u < SEGMENTS) {
                    tsup[j] = -two * wt(j + 1u) * (s.x * es[j + 1u].x + s.y * es[j + 1u].y);
                }
                tsub[j] = z;
                if (j > 0u) {
                    tsub[j] = -two * wt(j) * (s.x * es[j - 1u].x + s.y * es[j - 1u].y);
                }
            }
        }
        if (!finite(worst)) {
            return false;
        }
        if (worst <= tol) {
            converged = true;
            break;
        }
        if (factored && worst > REAL(0.25) * last) {
            factored = false;
            last = worst;
            continue;
        }
        if (!factored) {
            if (!factor()) {
                return false;
            }
            factored = true;
        }
        last = worst;
        solve_factored();
        for (var j = 0u; j < SEGMENTS; j++) {
            lam[j] += trhs[j];
        }
    }
    if (!converged) {
        return false;
    }
    // The new segments, then d_i = w_i (lam_{i-1} e_{i-1} - lam_i e_i).
    for (var j = 0u; j < SEGMENTS; j++) {
        let s = seg(j);
        ds[j + 1u] = vec2<REAL>(lam[j] * es[j].x, lam[j] * es[j].y);
        ep[j] = s;
    }
    for (var i = 1u; i <= SEGMENTS; i++) {
        if (i < SEGMENTS) {
            ds[i].x -= lam[i] * es[i].x;
            ds[i].y -= lam[i] * es[i].y;
        }
        ds[i].x *= wt(i);
        ds[i].y *= wt(i);
    }
    return true;
}

// Remove the velocity components that would change a segment's length
// (rod::project_velocities); false on a vanishing pivot.
fn project_velocities() -> bool {
    let z = REAL(0.0);
    for (var j = 0u; j < SEGMENTS; j++) {
        let e = es[j];
        let dv = vec2<REAL>(vs[j + 1u].x - vs[j].x, vs[j + 1u].y - vs[j].y);
        trhs[j] = -(e.x * dv.x + e.y * dv.y);
        tdia[j] = (wt(j) + wt(j + 1u)) * (e.x * e.x + e.y * e.y);
        tsup[j] = z;
        if (j + 1u < SEGMENTS) {
            tsup[j] = -wt(j + 1u) * (e.x * es[j + 1u].x + e.y * es[j + 1u].y);
        }
        tsub[j] = z;
        if (j > 0u) {
            tsub[j] = -wt(j) * (e.x * es[j - 1u].x + e.y * es[j - 1u].y);
        }
    }
    if (!factor()) {
        return false;
    }
    solve_factored();
    for (var i = 1u; i <= SEGMENTS; i++) {
        var d = vec2<REAL>(trhs[i - 1u] * es[i - 1u].x, trhs[i - 1u] * es[i - 1u].y);
        if (i < SEGMENTS) {
            d.x -= trhs[i] * es[i].x;
            d.y -= trhs[i] * es[i].y;
        }
        vs[i].x += wt(i) * d.x;
        vs[i].y += wt(i) * d.y;
    }
    return true;
}

fn max_steps_u() -> u32 {
    return u32(rc(REC_MAX_STEPS_HI)) * 65536u + u32(rc(REC_MAX_STEPS_LO));
}

// One pass of simulate's loop body: RUNNING after a step, FINISHED where the CPU's loop ends
// normally, else the status of an early return.
fn advance() -> u32 {
    let z = REAL(0.0);
    let half = REAL(0.5);
    let t_max = rc(REC_T_MAX);
    if (!(t < t_max)) {
        return FINISHED;
    }
    let max_steps = max_steps_u();
    if (steps >= max_steps) {
        return ST_STEP_TOO_SMALL;
    }
    // Stability guard: halve the step while it exceeds the bound at the current stiffness
    // (f64 leaves this loop within ~1100 halvings: the step-count test fires first).
    for (var g = 0u; g < 4096u; g++) {
        if (!(dt * dt * bound(kmax) > GUARD4)) {
            break;
        }
        dt *= half;
        half_damp = sqrt(half_damp);
        halvings++;
        let left = rc(REC_MAX_STEPS_HI) * REAL(65536.0) + rc(REC_MAX_STEPS_LO) - REAL(steps);
        if ((t_max - t) / dt > left) {
            return ST_STEP_TOO_SMALL;
        }
    }
    let vt = vs[SEGMENTS];
    let speed_before = sqrt(vt.x * vt.x + vt.y * vt.y);
    for (var i = 1u; i <= SEGMENTS; i++) {
        vs[i].x *= half_damp;
        vs[i].y *= half_damp;
        vs[i].x += half * dt * wt(i) * fs[i].x;
        vs[i].y += half * dt * wt(i) * fs[i].y;
    }
    // Predicted segments e~_j = e_j + dt (v_{j+1} - v_j), projected onto |e| = h.
    for (var j = 0u; j < SEGMENTS; j++) {
        ep[j] = vec2<REAL>(es[j].x + dt * (vs[j + 1u].x - vs[j].x), es[j].y + dt * (vs[j + 1u].y - vs[j].y));
    }
    if (!project_positions()) {
        return ST_NON_FINITE;
    }
    let inv_dt = REAL(1.0) / dt;
    for (var i = 1u; i <= SEGMENTS; i++) {
        vs[i].x += ds[i].x * inv_dt;
        vs[i].y += ds[i].y * inv_dt;
    }
    // The CPU swaps (e, ep) and (x, xn): the new segments, the old nodes kept, and
    // x_{j+1} = x_j + e_j from the clamped base.
    es = ep;
    xn = xs;
    for (var j = 0u; j < SEGMENTS; j++) {
        xs[j + 1u] = vec2<REAL>(xs[j].x + es[j].x, xs[j].y + es[j].y);
    }
    let t_new = t + dt;
    let stiff = (steps + 1u) % GUARD_EVERY == 0u;
    let fo = forces(pressure(t_new) * rc(REC_ARM), stiff);
    if (!fo.ok) {
        return ST_NON_FINITE;
    }
    if (stiff) {
        kmax = fo.kmax;
    }
    for (var i = 1u; i <= SEGMENTS; i++) {
        vs[i].x += half * dt * wt(i) * fs[i].x;
        vs[i].y += half * dt * wt(i) * fs[i].y;
    }
    if (!project_velocities()) {
        return ST_NON_FINITE;
    }
    for (var i = 1u; i <= SEGMENTS; i++) {
        vs[i].x *= half_damp;
        vs[i].y *= half_damp;
    }
    steps++;
    let xe = xs[SEGMENTS];
    let ve = vs[SEGMENTS];
    if (!finite(xe.x) || !finite(xe.y) || !finite(ve.x) || !finite(ve.y)) {
        return ST_NON_FINITE;
    }
    if (plate_on()) {
        if (!contact) {
            // First crossing: the earliest interpolated time over the nodes that crossed.
            var found = false;
            var best = z;
            var at = 0u;
            for (var i = 1u; i <= SEGMENTS; i++) {
                let dp = depth(xs[i]);
                if (dp.inside) {
                    let b = dp.s;
                    let a = signed(xn[i]);
                    var frac = z;
                    if (a > z) {
                        frac = a / (a - b);
                    }
                    if (!found || frac < best) {
                        found = true;
                        best = frac;
                        at = i;
                    }
                }
            }
            if (found) {
                contact = true;
                first_time = t + best * dt;
                let speed_after = sqrt(ve.x * ve.x + ve.y * ve.y);
                tip_speed = speed_before + best * (speed_after - speed_before);
                contact_node = at;
            }
        }
        if (contact) {
            if (fo.fc > peak) {
                peak = fo.fc;
            }
            if (fo.fc == z) {
                return FINISHED;
            }
        }
    }
    t = t_new;
    return RUNNING;
}

// The outputs; `ran` says whether the run reached its loop (dt and the tip are then set).
fn write_out(o: u32, status: u32) {
    let z = REAL(0.0);
    outv[o + OUT_STATUS] = REAL(status);
    outv[o + OUT_TIME] = first_time;
    outv[o + OUT_PEAK_FORCE] = peak;
    outv[o + OUT_TIP_SPEED] = tip_speed;
    outv[o + OUT_CONTACT_NODE] = REAL(contact_node);
    outv[o + OUT_STEPS_LO] = REAL(steps & 65535u);
    outv[o + OUT_STEPS_HI] = REAL(steps >> 16u);
    outv[o + OUT_HALVINGS] = REAL(halvings);
    if (ran) {
        outv[o + OUT_RAN] = REAL(1.0);
        outv[o + OUT_DT] = dt;
        outv[o + OUT_TIP_X] = xs[SEGMENTS].x;
        outv[o + OUT_TIP_Y] = xs[SEGMENTS].y;
    } else {
        outv[o + OUT_RAN] = z;
        outv[o + OUT_DT] = z;
        outv[o + OUT_TIP_X] = z;
        outv[o + OUT_TIP_Y] = z;
    }
}

// The start of simulate: the rest state, the plate check, the f64 step check and the forces
// at t = 0; RUNNING, or the status of an early return (`ran` false).
fn start() -> u32 {
    let z = REAL(0.0);
    t = z;
    dt = rc(REC_DT0);
    half_damp = rc(REC_HALF_DAMP);
    kmax = z;
    steps = 0u;
    halvings = 0u;
    contact = false;
    peak = z;
    first_time = z;
    tip_speed = z;
    contact_node = 0u;
    ran = false;
    // From rest: the record's nodes in REAL, segments their differences.
    for (var i = 0u; i <= SEGMENTS; i++) {
        xs[i] = vec2<REAL>(rec[rb + REC_X0 + 2u * i], rec[rb + REC_X0 + 2u * i + 1u]);
        vs[i] = vec2<REAL>(z, z);
        fs[i] = vec2<REAL>(z, z);
    }
    for (var j = 0u; j < SEGMENTS; j++) {
        es[j] = vec2<REAL>(xs[j + 1u].x - xs[j].x, xs[j + 1u].y - xs[j].y);
        lam[j] = z;
    }
    if (plate_on()) {
        for (var i = 0u; i <= SEGMENTS; i++) {
            if (depth(xs[i]).inside) {
                return ST_INVALID;
            }
        }
    }
    if (rc(REC_TOO_SMALL) != z) {
        return ST_STEP_TOO_SMALL;
    }
    let f0 = forces(pressure(t) * rc(REC_ARM), true);
    if (!f0.ok) {
        return ST_NON_FINITE;
    }
    kmax = f0.kmax;
    ran = true;
    return RUNNING;
}

// The run's state to and from a slot of ST (what a step carries to the next: nodes,
// velocities, forces, segments, multipliers and the scalars).
fn load(b: u32) {
    for (var i = 0u; i <= SEGMENTS; i++) {
        xs[i] = vec2<REAL>(st[b + SL_X + 2u * i], st[b + SL_X + 2u * i + 1u]);
        vs[i] = vec2<REAL>(st[b + SL_V + 2u * i], st[b + SL_V + 2u * i + 1u]);
        fs[i] = vec2<REAL>(st[b + SL_F + 2u * i], st[b + SL_F + 2u * i + 1u]);
    }
    for (var j = 0u; j < SEGMENTS; j++) {
        es[j] = vec2<REAL>(st[b + SL_E + 2u * j], st[b + SL_E + 2u * j + 1u]);
        lam[j] = st[b + SL_LAM + j];
    }
    t = st[b + SL_T];
    dt = st[b + SL_DT];
    half_damp = st[b + SL_HALF_DAMP];
    kmax = st[b + SL_KMAX];
    steps = u32(st[b + SL_STEPS_HI]) * 65536u + u32(st[b + SL_STEPS_LO]);
    halvings = u32(st[b + SL_HALVINGS]);
    contact = st[b + SL_CONTACT] != REAL(0.0);
    peak = st[b + SL_PEAK];
    first_time = st[b + SL_TIME];
    tip_speed = st[b + SL_TIP_SPEED];
    contact_node = u32(st[b + SL_CONTACT_NODE]);
    ran = true;
}

fn store(b: u32) {
    for (var i = 0u; i <= SEGMENTS; i++) {
        st[b + SL_X + 2u * i] = xs[i].x;
        st[b + SL_X + 2u * i + 1u] = xs[i].y;
        st[b + SL_V + 2u * i] = vs[i].x;
        st[b + SL_V + 2u * i + 1u] = vs[i].y;
        st[b + SL_F + 2u * i] = fs[i].x;
        st[b + SL_F + 2u * i + 1u] = fs[i].y;
    }
    for (var j = 0u; j < SEGMENTS; j++) {
        st[b + SL_E + 2u * j] = es[j].x;
        st[b + SL_E + 2u * j + 1u] = es[j].y;
        st[b + SL_LAM + j] = lam[j];
    }
    st[b + SL_T] = t;
    st[b + SL_DT] = dt;
    st[b + SL_HALF_DAMP] = half_damp;
    st[b + SL_KMAX] = kmax;
    st[b + SL_STEPS_LO] = REAL(steps & 65535u);
    st[b + SL_STEPS_HI] = REAL(steps >> 16u);
    st[b + SL_HALVINGS] = REAL(halvings);
    st[b + SL_CONTACT] = select(REAL(0.0), REAL(1.0), contact);
    st[b + SL_PEAK] = peak;
    st[b + SL_TIME] = first_time;
    st[b + SL_TIP_SPEED] = tip_speed;
    st[b + SL_CONTACT_NODE] = REAL(contact_node);
}

// One dispatch of a case: resume from the committed slot, take at most ST_BUDGET steps,
// write the other slot (and the outputs when the run is over), then commit it only if the
// probe shows no loop was cut; else halve the budget and retry from the same slot next
// dispatch (a step that does not fit alone ends the case with status 5).
@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x >= running[0]) {
        return;
    }
    let kc = running[gid.x + 1u];
    if (!running_case(kc)) {
        return;
    }
    let sb = kc * ST_STRIDE;
    let o = kc * OUT_STRIDE;
    let status = st[sb + ST_STATUS];
    let cur = u32(st[sb + ST_CUR]);
    let budget = u32(st[sb + ST_BUDGET]);
    var code = RUNNING;
    if (status == NOT_STARTED) {
        code = start();
    } else {
        load(sb + ST_SLOTS + cur * SL_STRIDE);
    }
    if (code == RUNNING) {
        for (var k = 0u; k < budget; k++) {
            code = advance();
            if (code != RUNNING) {
                break;
            }
        }
    }
    var fin = code;
    if (code == FINISHED) {
        fin = select(ST_NO_CONTACT, ST_OK, contact);
    }
    let next = 1u - cur;
    store(sb + ST_SLOTS + next * SL_STRIDE);
    if (fin != RUNNING) {
        write_out(o, fin);
    }
    if (!commit(sb, next, budget, select(REAL(fin), RUNNING_ST, fin == RUNNING))) {
        outv[o + OUT_STATUS] = REAL(ST_CUT_SHORT);
    }
}
