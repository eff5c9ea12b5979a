// Adaptive integration of whole robot cases (seed 000 eq. 21), one invocation per case, state in
// registers, time-sliced across dispatches: RODAS4 (METHOD 0: linearly implicit, the chain's
// tridiagonal Jacobian, Thomas LU with reciprocal pivots, I-controller with sqrt(sqrt(err)),
// cubic Hermite dense output) or DOPRI5 (METHOD 1: FSAL, PI controller with the dyadic exponents
// of method::Controller, Shampine's dense output). Each is the CPU reference operation for
// operation (method::rosenbrock::adaptive, method::explicit::adaptive), with Anderson-Bjorck
// event location and sim::run_n's steady-state rules (stall rule, Anderson(1) acceleration).
// src/backend/gpu.rs specialises it by text substitution: REAL, METHODu, N_SEG, ORDER, LAWu,
// N_PIECES, FRONTu, EXTu, REARu, MIN_CYCLESu, STEP_BUDGETu, ROOT_TOL, U_ROUND, JAC_FLOOR,
// SECANT_BELOW, GAMMA, EXPO_Nu, BETA_Nu, INIT_Nu, TINY, MAX_REAL, and the stage code of both
// methods generated from method::tableau (at the two placeholders in the step). Only
// + - * / sqrt are used.
//
// Per-case input (array<REAL>, stride IN_STRIDE):
//   a[N], b[N], c[N*ORDER], pt, 1/sqrt(pt), rtol, atol, cycles (0 = steady), steady_tol,
//   stall_tol, max_cycles, max_steps, x_anchor, x_contact, accelerate, spare, then per piece:
//   length, u0, slope, window (0 inflate).
// Per-case output (array<REAL>, stride OUT_STRIDE):
//   t_b, x_b, t_c, x_c, t_e, x_e, t_f, x_f (t < 0: not found), x_min[N], x_max[N], cycles,
//   status (0 ok, 1 ok by the stall rule, 2 no steady state, 3 max steps, 4 step too small,
//   5 non-finite), residual, accepted steps, rejected steps, attempts.
// State (stride ST_STRIDE): y[N], ys[N], xmin[N], xmax[N], ev[8], ax[N], afx[N] (Anderson's
//   previous pair), f0[N], then cycle, piece, t (< 0: piece not started), h, t_off, attempts,
//   accepted, rejected, status (-1 running), residual, last_rejected, have_prev, hist[3],
//   nhist, errold.

@group(0) @binding(0) var<storage, read> cases: array<REAL>;
@group(0) @binding(1) var<storage, read_write> outs: array<REAL>;
@group(0) @binding(2) var<storage, read_write> st: array<REAL>;

const METHOD: u32 = METHODu;
const N: u32 = N_SEGu;
const NC: u32 = ORDERu;
const NP: u32 = N_PIECESu;
const P_PT: u32 = 2u * N + N * NC;
const P_SOLVER: u32 = P_PT + 2u;
const P_PIECES: u32 = P_SOLVER + 11u;
const IN_STRIDE: u32 = P_PIECES + 4u * NP;
const OUT_STRIDE: u32 = 8u + 2u * N + 6u;
const ST_STRIDE: u32 = 7u * N + 8u + 17u;
const S_SCAL: u32 = 7u * N + 8u;

var<private> base: u32;
var<private> u0: REAL;
var<private> slope: REAL;

fn prm(k: u32) -> REAL {
    return cases[base + k];
}

fn is_finite(x: REAL) -> bool {
    return abs(x) <= REAL(MAX_REAL);
}

fn finite_vec(y: array<REAL, N_SEG>) -> bool {
    var ok = true;
    for (var i = 0u; i < N; i = i + 1u) {
        ok = ok && is_finite(y[i]);
    }
    return ok;
}

// Input on the current piece, piece-local time.
fn u_at(t: REAL) -> REAL {
    return u0 + slope * t;
}

fn rhs(t: REAL, y: array<REAL, N_SEG>) -> array<REAL, N_SEG> {
    var q: array<REAL, N_SEG>;
    var up = u_at(t);
    for (var i = 0u; i < N; i = i + 1u) {
        let p = pressure(i, y[i]);
        q[i] = phi(up - p);
        up = p;
    }
    var f: array<REAL, N_SEG>;
    for (var i = 0u; i < N; i = i + 1u) {
        var v = prm(i) * q[i];
        if (i + 1u < N) {
            v = v - prm(N + i) * q[i + 1u];
        }
        f[i] = v;
    }
    return f;
}

// phi and dphi/dd (model::robot::Robot::phi_dphi / dphi).
fn phi_dphi(d: REAL) -> vec2<REAL> {
    let pt = prm(P_PT);
    let ad = abs(d);
    if (LAWu == 0u) {
        let r = sqrt(ad);
        let q = select(r, -r, d < REAL(0.0));
        let jf = REAL(JAC_FLOOR);
        var rf = sqrt(jf);
        if (ad >= jf) {
            rf = r;
        }
        let adf = max(ad, jf);
        var g = REAL(0.5) / rf;
        if (adf < REAL(SECANT_BELOW)) {
            g = REAL(1.0) / rf;
        }
        return vec2<REAL>(q, g);
    }
    if (LAWu == 1u) {
        if (ad >= pt) {
            let r = sqrt(ad);
            return vec2<REAL>(select(r, -r, d < REAL(0.0)), REAL(0.5) / r);
        }
        return vec2<REAL>(d * prm(P_PT + 1u), prm(P_PT + 1u));
    }
    let s = d * d + pt * pt;
    let r = sqrt(sqrt(s));
    return vec2<REAL>(d / r, (REAL(0.5) * d * d + pt * pt) / (s * r));
}

// P and dP/dx of actuator i (model::robot::Robot::p_dp).
fn p_dp(i: u32, x: REAL) -> vec2<REAL> {
    var q = REAL(0.0);
    var dq = REAL(0.0);
    for (var n = i32(NC) - 1; n >= 0; n = n - 1) {
        dq = dq * x + q;
        q = q * x + prm(2u * N + i * NC + u32(n));
    }
    return vec2<REAL>(x * q, q + x * dq);
}

struct FJ {
    f: array<REAL, N_SEG>,
    sub: array<REAL, N_SEG>,
    diag: array<REAL, N_SEG>,
    sup: array<REAL, N_SEG>,
};

// f and its tridiagonal Jacobian at one point (model::robot::Robot::rhs_jac).
fn rhs_jac(t: REAL, y: array<REAL, N_SEG>) -> FJ {
    var p: array<REAL, N_SEG>;
    var dp: array<REAL, N_SEG>;
    for (var i = 0u; i < N; i = i + 1u) {
        let v = p_dp(i, y[i]);
        p[i] = v.x;
        dp[i] = v.y;
    }
    var q: array<REAL, N_SEG>;
    var g: array<REAL, N_SEG>;
    var up = u_at(t);
    for (var i = 0u; i < N; i = i + 1u) {
        let v = phi_dphi(up - p[i]);
        q[i] = v.x;
        g[i] = v.y;
        up = p[i];
    }
    var r: FJ;
    for (var i = 0u; i < N; i = i + 1u) {
        var out = REAL(0.0);
        var gout = REAL(0.0);
        if (i + 1u < N) {
            out = prm(N + i) * q[i + 1u];
            gout = g[i + 1u];
        }
        r.f[i] = prm(i) * q[i] - out;
        r.diag[i] = -(prm(i) * g[i] + prm(N + i) * gout) * dp[i];
        r.sub[i] = REAL(0.0);
        r.sup[i] = REAL(0.0);
        if (i > 0u) {
            r.sub[i] = prm(i) * g[i] * dp[i - 1u];
        }
        if (i + 1u < N) {
            r.sup[i] = prm(N + i) * gout * dp[i + 1u];
        }
    }
    return r;
}

// df/dt (only the source term of the first valve depends on t).
fn dfdt(t: REAL, y: array<REAL, N_SEG>) -> array<REAL, N_SEG> {
    var f: array<REAL, N_SEG>;
    for (var i = 0u; i < N; i = i + 1u) {
        f[i] = REAL(0.0);
    }
    if (slope != REAL(0.0)) {
        let p0 = pressure(0u, y[0]);
        f[0] = prm(0u) * phi_dphi(u_at(t) - p0).y * slope;
    }
    return f;
}

struct LU {
    m: array<REAL, N_SEG>,
    inv_w: array<REAL, N_SEG>,
    sup: array<REAL, N_SEG>,
    ok: bool,
};

// Factor shift I - J (method::tridiag::Tridiag::factor_shifted).
fn factor(j: FJ, shift: REAL) -> LU {
    var r: LU;
    var w: array<REAL, N_SEG>;
    for (var i = 0u; i < N; i = i + 1u) {
        r.sup[i] = -j.sup[i];
        r.m[i] = REAL(0.0);
    }
    r.ok = true;
    w[0] = shift - j.diag[0];
    let tiny = REAL(TINY);
    if (!(abs(w[0]) > tiny) || !is_finite(w[0])) {
        r.ok = false;
        return r;
    }
    for (var i = 1u; i < N; i = i + 1u) {
        r.m[i] = -j.sub[i] / w[i - 1u];
        w[i] = (shift - j.diag[i]) - r.m[i] * r.sup[i - 1u];
        if (!(abs(w[i]) > tiny) || !is_finite(w[i])) {
            r.ok = false;
            return r;
        }
    }
    for (var i = 0u; i < N; i = i + 1u) {
        r.inv_w[i] = REAL(1.0) / w[i];
    }
    return r;
}

fn solve(lu: LU, b: array<REAL, N_SEG>) -> array<REAL, N_SEG> {
    var z = b;
    for (var i = 1u; i < N; i = i + 1u) {
        z[i] = z[i] - lu.m[i] * z[i - 1u];
    }
    var x: array<REAL, N_SEG>;
    x[N - 1u] = z[N - 1u] * lu.inv_w[N - 1u];
    for (var ii = 1u; ii < N; ii = ii + 1u) {
        let i = N - 1u - ii;
        x[i] = (z[i] - lu.sup[i] * x[i + 1u]) * lu.inv_w[i];
    }
    return x;
}

fn h_min(t: REAL, span: REAL) -> REAL {
    return REAL(16.0) * REAL(U_ROUND) * (abs(t) + abs(span));
}

// x^(num / 2^bits) by square roots (method::dyadic_pow).
fn dpow(x: REAL, num: u32, bits: u32) -> REAL {
    var s = x;
    var r = REAL(1.0);
    for (var k = 1u; k <= bits; k = k + 1u) {
        s = sqrt(s);
        if (((num >> (bits - k)) & 1u) == 1u) {
            r = r * s;
        }
    }
    return r;
}

// method::initial_step: order 4 (rodas4) with the power 1/4 as sqrt(sqrt), order 5 (dopri5)
// with 1/5 as 51/256.
fn initial_step(y0: array<REAL, N_SEG>, f0: array<REAL, N_SEG>, rtol: REAL, atol: REAL, hmax: REAL) -> REAL {
    var dnf = REAL(0.0);
    var dny = REAL(0.0);
    for (var i = 0u; i < N; i = i + 1u) {
        let sk = atol + rtol * abs(y0[i]);
        dnf = dnf + (f0[i] / sk) * (f0[i] / sk);
        dny = dny + (y0[i] / sk) * (y0[i] / sk);
    }
    let small = REAL(1e-10);
    var h = REAL(1e-6);
    if (!(dnf <= small || dny <= small)) {
        h = sqrt(dny / dnf) * REAL(0.01);
    }
    h = min(h, hmax);
    var y1 = y0;
    for (var i = 0u; i < N; i = i + 1u) {
        y1[i] = y1[i] + h * f0[i];
    }
    let f1 = rhs(h, y1);
    var der2 = REAL(0.0);
    for (var i = 0u; i < N; i = i + 1u) {
        let sk = atol + rtol * abs(y0[i]);
        let d = (f1[i] - f0[i]) / sk;
        der2 = der2 + d * d;
    }
    der2 = sqrt(der2) / h;
    let der12 = max(abs(der2), sqrt(dnf));
    var h1 = max(REAL(1e-6), abs(h) * REAL(1e-3));
    if (!(der12 <= REAL(1e-15))) {
        if (METHOD == 0u) {
            h1 = sqrt(sqrt(REAL(0.01) / der12));
        } else {
            h1 = dpow(REAL(0.01) / der12, INIT_Nu, 8u);
        }
    }
    let hh = min(min(REAL(100.0) * h, h1), hmax);
    if (is_finite(hh) && hh > REAL(0.0)) {
        return hh;
    }
    return min(hmax, REAL(1e-6));
}

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let kc = gid.x;
    if (kc >= arrayLength(&cases) / IN_STRIDE) {
        return;
    }
    base = kc * IN_STRIDE;
    let sb = kc * ST_STRIDE;
    if (st[sb + S_SCAL + 8u] >= REAL(0.0)) {
        return;
    }
    let ob = kc * OUT_STRIDE;
    let rtol = prm(P_SOLVER);
    let atol = prm(P_SOLVER + 1u);
    let fixed_cycles = u32(prm(P_SOLVER + 2u));
    let steady_tol = prm(P_SOLVER + 3u);
    let stall_tol = prm(P_SOLVER + 4u);
    let max_cycles = u32(prm(P_SOLVER + 5u));
    let max_steps = prm(P_SOLVER + 6u);
    let xa = prm(P_SOLVER + 7u);
    let xc = prm(P_SOLVER + 8u);
    let accelerate = prm(P_SOLVER + 9u) != REAL(0.0) && fixed_cycles == 0u;
    let ncyc = select(max_cycles, fixed_cycles, fixed_cycles > 0u);
    let gamma = REAL(GAMMA);
    var f0: array<REAL, N_SEG>;
    var y: array<REAL, N_SEG>;
    var ys: array<REAL, N_SEG>;
    var xmin: array<REAL, N_SEG>;
    var xmax: array<REAL, N_SEG>;
    var ax: array<REAL, N_SEG>;
    var afx: array<REAL, N_SEG>;
    var ev: array<REAL, 8>;
    for (var i = 0u; i < N; i = i + 1u) {
        y[i] = st[sb + i];
        ys[i] = st[sb + N + i];
        xmin[i] = st[sb + 2u * N + i];
        xmax[i] = st[sb + 3u * N + i];
        ax[i] = st[sb + 4u * N + 8u + i];
        afx[i] = st[sb + 5u * N + 8u + i];
        f0[i] = st[sb + 6u * N + 8u + i];
    }
    for (var e = 0u; e < 8u; e = e + 1u) {
        ev[e] = st[sb + 4u * N + e];
    }
    var cyc = u32(st[sb + S_SCAL]);
    var piece = u32(st[sb + S_SCAL + 1u]);
    var t = st[sb + S_SCAL + 2u];
    var h = st[sb + S_SCAL + 3u];
    var t_off = st[sb + S_SCAL + 4u];
    var attempts = st[sb + S_SCAL + 5u];
    var accepted = st[sb + S_SCAL + 6u];
    var rejected = st[sb + S_SCAL + 7u];
    var status = REAL(-1.0);
    var residual = st[sb + S_SCAL + 9u];
    var last_rejected = st[sb + S_SCAL + 10u] != REAL(0.0);
    var have_prev = st[sb + S_SCAL + 11u] != REAL(0.0);
    var hist = array<REAL, 3>(st[sb + S_SCAL + 12u], st[sb + S_SCAL + 13u], st[sb + S_SCAL + 14u]);
    var nhist = u32(st[sb + S_SCAL + 15u]);
    var errold = st[sb + S_SCAL + 16u];

    var len = prm(P_PIECES + 4u * piece);
    u0 = prm(P_PIECES + 4u * piece + 1u);
    slope = prm(P_PIECES + 4u * piece + 2u);
    var inflate = prm(P_PIECES + 4u * piece + 3u) == REAL(0.0);
    var fj: FJ;
    var ft: array<REAL, N_SEG>;
    if (METHOD == 0u && t >= REAL(0.0)) {
        // Resume mid-piece: f, J and df/dt at (t, y) as the CPU holds them.
        fj = rhs_jac(t, y);
        ft = dfdt(t, y);
        f0 = fj.f;
    }
    var budget = STEP_BUDGETu;
    loop {
        if (budget == 0u) {
            break;
        }
        budget = budget - 1u;
        if (t < REAL(0.0)) {
            // Start the piece.
            len = prm(P_PIECES + 4u * piece);
            u0 = prm(P_PIECES + 4u * piece + 1u);
            slope = prm(P_PIECES + 4u * piece + 2u);
            inflate = prm(P_PIECES + 4u * piece + 3u) == REAL(0.0);
            t = REAL(0.0);
            if (METHOD == 0u) {
                fj = rhs_jac(REAL(0.0), y);
                ft = dfdt(REAL(0.0), y);
                f0 = fj.f;
            } else {
                f0 = rhs(REAL(0.0), y);
            }
            if (!finite_vec(f0)) {
                status = REAL(5.0);
                break;
            }
            h = initial_step(y, f0, rtol, atol, len);
            last_rejected = false;
            errold = REAL(1e-4);
        }
        var piece_done = len - t <= h_min(len, len);
        if (!piece_done) {
            let remaining = len - t;
            var last = false;
            if (t + h * REAL(1.01) >= len) {
                h = remaining;
                last = true;
            }
            if (attempts >= max_steps) {
                status = REAL(3.0);
                break;
            }
            attempts = attempts + REAL(1.0);
            var y1: array<REAL, N_SEG>;
            var er: array<REAL, N_SEG>;
            var r4: array<REAL, N_SEG>;
            var f1: array<REAL, N_SEG>;
            var finite = true;
            if (METHOD == 0u) {
                let lu = factor(fj, REAL(1.0) / (h * gamma));
                if (!lu.ok) {
                    rejected = rejected + REAL(1.0);
                    h = h * REAL(0.25);
                    if (h < h_min(t, len * REAL(1e-6))) {
                        status = REAL(4.0);
                        break;
                    }
                    continue;
                }
                let inv_h = REAL(1.0) / h;
                var yt: array<REAL, N_SEG>;
                var fs: array<REAL, N_SEG>;
                var bb: array<REAL, N_SEG>;
__ROSENBROCK_STAGES__
                finite = finite_vec(y1) && finite_vec(er);
                for (var i = 0u; i < N; i = i + 1u) {
                    r4[i] = REAL(0.0);
                }
            } else {
                var yt: array<REAL, N_SEG>;
__EXPLICIT_STAGES__
                f1 = k6;
                finite = finite_vec(y1) && finite_vec(f1);
            }
            var err = REAL(1e10);
            if (finite) {
                var s2 = REAL(0.0);
                for (var i = 0u; i < N; i = i + 1u) {
                    let sc = atol + rtol * max(abs(y[i]), abs(y1[i]));
                    let r = er[i] / sc;
                    s2 = s2 + r * r;
                }
                err = sqrt(s2 / REAL(N));
                if (!is_finite(err)) {
                    err = REAL(1e10);
                }
            }
            // Step control (method::Controller): RODAS4 an I-controller (est_order 3, beta 0),
            // DOPRI5 a PI controller (est_order 4, beta 0.04, dyadic exponents).
            let e = max(err, REAL(1e-16));
            var fac11 = sqrt(sqrt(e));
            if (METHOD == 1u) {
                fac11 = dpow(e, EXPO_Nu, 7u);
            }
            if (err <= REAL(1.0)) {
                var fac = fac11;
                if (METHOD == 1u) {
                    fac = fac11 / dpow(errold, BETA_Nu, 7u);
                }
                var hnew = h * max(min(REAL(0.9) / fac, REAL(10.0)), REAL(0.2));
                if (last_rejected) {
                    hnew = min(hnew, h);
                }
                if (METHOD == 1u) {
                    errold = max(err, REAL(1e-4));
                }
                last_rejected = false;
                var t_end = t + h;
                if (last) {
                    t_end = len;
                }
                // The step's span for the dense output: RODAS4 t_end - t, DOPRI5 h.
                var hs = h;
                var fj1: FJ;
                if (METHOD == 0u) {
                    fj1 = rhs_jac(t_end, y1);
                    if (!finite_vec(fj1.f)) {
                        status = REAL(5.0);
                        break;
                    }
                    f1 = fj1.f;
                    hs = t_end - t;
                }
                accepted = accepted + REAL(1.0);
                // Range and events on the step's Hermite interpolant (d.y1() = y + (y1 - y)).
                for (var i = 0u; i < N; i = i + 1u) {
                    let ye = y[i] + (y1[i] - y[i]);
                    xmin[i] = min(xmin[i], ye);
                    xmax[i] = max(xmax[i], ye);
                }
                for (var ei = 0u; ei < 4u; ei = ei + 1u) {
                    let in_win = (ei < 2u) == inflate;
                    if (!in_win || ev[2u * ei] >= REAL(0.0)) {
                        continue;
                    }
                    var comp = FRONTu;
                    var level = xa;
                    var dir = REAL(1.0);
                    if (ei == 1u) { comp = REARu; level = xc; }
                    if (ei == 2u) { comp = FRONTu; level = xc; dir = REAL(-1.0); }
                    if (ei == 3u) { comp = REARu; level = xa; dir = REAL(-1.0); }
                    let d = y1[comp] - y[comp];
                    let r2 = hs * f0[comp] - d;
                    let r3 = d - hs * f1[comp] - r2;
                    let th = crossing(y[comp], d, r2, r3, r4[comp], level, dir, REAL(ROOT_TOL));
                    if (th >= REAL(0.0)) {
                        let de = y1[EXTu] - y[EXTu];
                        let e2 = hs * f0[EXTu] - de;
                        let e3 = de - hs * f1[EXTu] - e2;
                        ev[2u * ei] = t_off + (t + th * hs);
                        ev[2u * ei + 1u] = herm(y[EXTu], de, e2, e3, r4[EXTu], th);
                    }
                }
                t = t_end;
                y = y1;
                h = hnew;
                f0 = f1;
                if (METHOD == 0u) {
                    fj = fj1;
                    if (t < len) {
                        ft = dfdt(t, y);
                    }
                }
            } else {
                last_rejected = true;
                rejected = rejected + REAL(1.0);
                h = h * min(max(REAL(0.9) / fac11, REAL(0.2)), REAL(1.0));
                if (h < h_min(t, len * REAL(1e-6))) {
                    if (!finite) {
                        status = REAL(5.0);
                    } else {
                        status = REAL(4.0);
                    }
                    break;
                }
            }
            piece_done = len - t <= h_min(len, len);
        }
        if (piece_done) {
            t = REAL(-1.0);
            t_off = t_off + len;
            piece = piece + 1u;
            if (piece == NP) {
                residual = REAL(0.0);
                for (var i = 0u; i < N; i = i + 1u) {
                    residual = max(residual, abs(y[i] - ys[i]));
                }
                // Residual history for the stall rule (the last 4 residuals).
                var back3 = REAL(-1.0);
                if (nhist >= 3u) {
                    back3 = hist[0];
                }
                hist[0] = hist[1];
                hist[1] = hist[2];
                hist[2] = residual;
                nhist = min(nhist + 1u, 3u);
                let converged = fixed_cycles == 0u && cyc >= MIN_CYCLESu && residual <= steady_tol;
                let stalled = fixed_cycles == 0u && back3 >= REAL(0.0) && residual <= stall_tol && residual > REAL(0.5) * back3;
                if ((fixed_cycles > 0u && cyc == fixed_cycles) || converged) {
                    status = REAL(0.0);
                    break;
                }
                if (stalled) {
                    status = REAL(1.0);
                    break;
                }
                if (cyc == ncyc) {
                    status = REAL(2.0);
                    break;
                }
                // Next cycle; Anderson(1) moves its start (sim::anderson_step).
                var next = y;
                if (accelerate && have_prev) {
                    var num = REAL(0.0);
                    var den = REAL(0.0);
                    for (var i = 0u; i < N; i = i + 1u) {
                        let r = y[i] - ys[i];
                        let dr = r - (afx[i] - ax[i]);
                        num = num + r * dr;
                        den = den + dr * dr;
                    }
                    if (den > REAL(0.0)) {
                        let g = num / den;
                        if (is_finite(g) && abs(g) <= REAL(4.0)) {
                            var ok = true;
                            for (var i = 0u; i < N; i = i + 1u) {
                                next[i] = y[i] - g * (y[i] - afx[i]);
                                ok = ok && is_finite(next[i]);
                            }
                            if (!ok) {
                                next = y;
                            }
                        }
                    }
                }
                if (accelerate) {
                    ax = ys;
                    afx = y;
                    have_prev = true;
                }
                y = next;
                cyc = cyc + 1u;
                piece = 0u;
                t_off = REAL(0.0);
                ys = y;
                xmin = y;
                xmax = y;
                for (var e = 0u; e < 8u; e = e + 1u) {
                    ev[e] = REAL(-1.0);
                }
            }
        }
    }
    for (var i = 0u; i < N; i = i + 1u) {
        st[sb + i] = y[i];
        st[sb + N + i] = ys[i];
        st[sb + 2u * N + i] = xmin[i];
        st[sb + 3u * N + i] = xmax[i];
        st[sb + 4u * N + 8u + i] = ax[i];
        st[sb + 5u * N + 8u + i] = afx[i];
        st[sb + 6u * N + 8u + i] = f0[i];
    }
    for (var e = 0u; e < 8u; e = e + 1u) {
        st[sb + 4u * N + e] = ev[e];
    }
    st[sb + S_SCAL] = REAL(cyc);
    st[sb + S_SCAL + 1u] = REAL(piece);
    st[sb + S_SCAL + 2u] = t;
    st[sb + S_SCAL + 3u] = h;
    st[sb + S_SCAL + 4u] = t_off;
    st[sb + S_SCAL + 5u] = attempts;
    st[sb + S_SCAL + 6u] = accepted;
    st[sb + S_SCAL + 7u] = rejected;
    st[sb + S_SCAL + 8u] = status;
    st[sb + S_SCAL + 9u] = residual;
    st[sb + S_SCAL + 10u] = select(REAL(0.0), REAL(1.0), last_rejected);
    st[sb + S_SCAL + 11u] = select(REAL(0.0), REAL(1.0), have_prev);
    st[sb + S_SCAL + 12u] = hist[0];
    st[sb + S_SCAL + 13u] = hist[1];
    st[sb + S_SCAL + 14u] = hist[2];
    st[sb + S_SCAL + 15u] = REAL(nhist);
    st[sb + S_SCAL + 16u] = errold;
    if (status >= REAL(0.0)) {
        for (var e = 0u; e < 8u; e = e + 1u) {
            outs[ob + e] = ev[e];
        }
        for (var i = 0u; i < N; i = i + 1u) {
            outs[ob + 8u + i] = xmin[i];
            outs[ob + 8u + N + i] = xmax[i];
        }
        outs[ob + 8u + 2u * N] = REAL(cyc);
        outs[ob + 9u + 2u * N] = status;
        outs[ob + 10u + 2u * N] = residual;
        outs[ob + 11u + 2u * N] = accepted;
        outs[ob + 12u + 2u * N] = rejected;
        outs[ob + 13u + 2u * N] = attempts;
    }
}
