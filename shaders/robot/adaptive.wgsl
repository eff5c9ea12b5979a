// Adaptive integration of whole robot cases (seed 000 eq. 21), one invocation per case, state in
// registers, time-sliced across dispatches: RODAS4 (METHOD 0: linearly implicit, the chain's
// tridiagonal Jacobian, Thomas LU with reciprocal pivots, I-controller with sqrt(sqrt(err)),
// cubic Hermite dense output) or DOPRI5 (METHOD 1: FSAL, PI controller with the dyadic exponents
// of ode::Controller, Shampine's dense output). Each is the CPU reference operation for
// operation (ode::rosenbrock::adaptive, ode::explicit::adaptive), with Anderson-Bjorck
// event location and sim::run_n's steady-state rules (stall rule, Anderson(1) acceleration).
// A piece marked warped (the first solver.warp seconds after an input edge) is integrated in s
// with t = s^2 (ode::warp), so rhs, rhs_jac and dfdt below are those of dy/ds.
// src/models/robot/gpu.rs writes the prelude: REAL, N_SEG, NC, NP, the float constants
// (ROOT_TOL, JAC_FLOOR and JAC_FLOOR_WIDE with their square roots, SECANT_BELOW, GAMMA,
// U_ROUND, TINY, MAX_REAL; a constant argument of a math function would be folded by naga's
// override pass, which has no f64 math), the step functions
// rosenbrock_step and explicit_step generated from ode::tableau, and the layouts IN (model
// parameters, solver block, NP pieces of layout PC), OUT and ST; METHOD, the event roles FRONT,
// EXT, REAR, MIN_CYCLES, STEP_BUDGET and the dyadic exponents EXPO_N, BETA_N, INIT_N are
// pipeline overrides. Only + - * / sqrt are used.
//
// Output status: 0 ok, 1 ok by the stall rule, 2 no steady state, 3 max steps, 4 step too
// small, 5 non-finite.

override METHOD: u32;
override FRONT: u32;
override EXT: u32;
override REAR: u32;
override MIN_CYCLES: u32;
override STEP_BUDGET: u32;
override EXPO_N: u32;
override BETA_N: u32;
override INIT_N: u32;

@group(0) @binding(0) var<storage, read> cases: array<REAL>;
@group(0) @binding(1) var<storage, read_write> outs: array<REAL>;
@group(0) @binding(2) var<storage, read_write> st: array<REAL>;
// The cases still running (GpuContext::run_sliced): running[0] = their count, then their indices.
@group(0) @binding(3) var<storage, read> running: array<u32>;

const N: u32 = N_SEG;

var<private> base: u32;
var<private> u0: REAL;
var<private> slope: REAL;
// Whether the current piece is integrated in the warped time t = s^2 (ode::warp).
var<private> warped: bool;

fn prm(k: u32) -> REAL {
    return cases[base + k];
}

// The case's model block (a_i, b_i, the coefficients, p_t), copied from its record into
// private memory when the invocation starts: the right-hand side reads these values at every
// evaluation, and a storage-buffer load per value costs more than the arithmetic on lavapipe,
// which loads each SIMD lane's value separately (docs/PERFORMANCE.md, twelfth session: copying
// this block and the piece's expansion, diffs_wide.wgsl, took the f32 kernel from 9.0 to 5.2 s).
var<private> model: array<REAL, IN_MODEL_LEN>;

fn mdl(k: u32) -> REAL {
    return model[k];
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

fn rhs_t(t: REAL, y: array<REAL, N_SEG>) -> array<REAL, N_SEG> {
    var q: array<REAL, N_SEG>;
    let d = diffs(u_at(t), y);
    for (var i = 0u; i < N; i = i + 1u) {
        q[i] = phi(d[i]);
    }
    var f: array<REAL, N_SEG>;
    for (var i = 0u; i < N; i = i + 1u) {
        var v = mdl(IN_A + i) * q[i];
        if (i + 1u < N) {
            v = v - mdl(IN_B + i) * q[i + 1u];
        }
        f[i] = v;
    }
    return f;
}

// phi and dphi/dd (model::robot::Robot::phi_dphi / dphi).
fn phi_dphi(d: REAL) -> vec2<REAL> {
    let pt = mdl(IN_PT);
    let ad = abs(d);
    if (LAW == 0u) {
        let r = sqrt(ad);
        let q = select(r, -r, d < REAL(0.0));
        let wide = piece_expanded();
        let jf = select(REAL(JAC_FLOOR), REAL(JAC_FLOOR_WIDE), wide);
        var rf = select(SQRT_JAC_FLOOR, SQRT_JAC_FLOOR_WIDE, wide);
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
    if (LAW == 1u) {
        if (ad >= pt) {
            let r = sqrt(ad);
            return vec2<REAL>(select(r, -r, d < REAL(0.0)), REAL(0.5) / r);
        }
        return vec2<REAL>(d * mdl(IN_PT_ISQRT), mdl(IN_PT_ISQRT));
    }
    let s = d * d + pt * pt;
    let r = sqrt(sqrt(s));
    return vec2<REAL>(d / r, (REAL(0.5) * d * d + pt * pt) / (s * r));
}

struct FJ {
    f: array<REAL, N_SEG>,
    sub: array<REAL, N_SEG>,
    diag: array<REAL, N_SEG>,
    sup: array<REAL, N_SEG>,
    // f in t before the warp's factor 2 s (rhs_jac; dfdt takes it on a warped piece).
    ft: array<REAL, N_SEG>,
};

// f and its tridiagonal Jacobian at one point (model::robot::Robot::rhs_jac).
fn rhs_jac_t(t: REAL, y: array<REAL, N_SEG>) -> FJ {
    var p: array<REAL, N_SEG>;
    var dp: array<REAL, N_SEG>;
    for (var i = 0u; i < N; i = i + 1u) {
        let v = p_dp(i, y[i]);
        p[i] = v.x;
        dp[i] = v.y;
    }
    var q: array<REAL, N_SEG>;
    var g: array<REAL, N_SEG>;
    let d = diffs_with(u_at(t), y, p);
    for (var i = 0u; i < N; i = i + 1u) {
        let v = phi_dphi(d[i]);
        q[i] = v.x;
        g[i] = v.y;
    }
    var r: FJ;
    for (var i = 0u; i < N; i = i + 1u) {
        var out = REAL(0.0);
        var gout = REAL(0.0);
        if (i + 1u < N) {
            out = mdl(IN_B + i) * q[i + 1u];
            gout = g[i + 1u];
        }
        r.f[i] = mdl(IN_A + i) * q[i] - out;
        r.diag[i] = -(mdl(IN_A + i) * g[i] + mdl(IN_B + i) * gout) * dp[i];
        r.sub[i] = REAL(0.0);
        r.sup[i] = REAL(0.0);
        if (i > 0u) {
            r.sub[i] = mdl(IN_A + i) * g[i] * dp[i - 1u];
        }
        if (i + 1u < N) {
            r.sup[i] = mdl(IN_B + i) * gout * dp[i + 1u];
        }
    }
    return r;
}

// df/dt (only the source term of the first valve depends on t).
fn dfdt_t(t: REAL, y: array<REAL, N_SEG>) -> array<REAL, N_SEG> {
    var f: array<REAL, N_SEG>;
    for (var i = 0u; i < N; i = i + 1u) {
        f[i] = REAL(0.0);
    }
    if (slope != REAL(0.0)) {
        f[0] = mdl(IN_A) * phi_dphi(diffs(u_at(t), y)[0]).y * slope;
    }
    return f;
}

// Time t of the integration variable's value x on the current piece.
fn time_of(x: REAL) -> REAL {
    return select(x, x * x, warped);
}

// The system in the integration variable (ode::warp::Warped): on a warped piece
// dy/ds = 2 s f(s^2, y), its Jacobian 2 s J and d/ds = 2 f + (2 s)^2 df/dt; else f itself.
// rhs and rhs_jac select rather than branch, so that lanes on warped and plain pieces run
// one path (on lavapipe a branch here tripled the kernel's time).
fn rhs(s: REAL, y: array<REAL, N_SEG>) -> array<REAL, N_SEG> {
    var f = rhs_t(time_of(s), y);
    let g = select(REAL(1.0), REAL(2.0) * s, warped);
    for (var i = 0u; i < N; i = i + 1u) {
        f[i] = f[i] * g;
    }
    return f;
}

fn rhs_jac(s: REAL, y: array<REAL, N_SEG>) -> FJ {
    var r = rhs_jac_t(time_of(s), y);
    r.ft = r.f;
    let g = select(REAL(1.0), REAL(2.0) * s, warped);
    for (var i = 0u; i < N; i = i + 1u) {
        r.f[i] = r.f[i] * g;
        r.sub[i] = r.sub[i] * g;
        r.diag[i] = r.diag[i] * g;
        r.sup[i] = r.sup[i] * g;
    }
    return r;
}

// d/ds at (s, y), where rhs_jac gave `fj` (ode::OdeSystem::rhs_jac_dfdt: on a warped piece the
// f in t is rhs_jac's, not evaluated again).
fn dfdt(s: REAL, y: array<REAL, N_SEG>, fj: FJ) -> array<REAL, N_SEG> {
    if (!warped) {
        return dfdt_t(s, y);
    }
    let t = s * s;
    let g = REAL(2.0) * s;
    let f = fj.ft;
    let ft = dfdt_t(t, y);
    var o: array<REAL, N_SEG>;
    for (var i = 0u; i < N; i = i + 1u) {
        o[i] = REAL(2.0) * f[i] + g * g * ft[i];
    }
    return o;
}

// The piece's length in its integration variable (sqrt of its length in t when warped).
fn piece_len(pc: u32) -> REAL {
    let l = prm(pc + PC_LEN);
    return select(l, sqrt(l), warped);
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

// One step's result (rosenbrock_step and explicit_step, generated from ode::tableau into the
// prelude): the new state, the error estimate, the extra dense-output coefficient (DOPRI5; 0
// for RODAS4) and f at the new state (DOPRI5's FSAL stage).
struct StepOut {
    y1: array<REAL, N_SEG>,
    er: array<REAL, N_SEG>,
    r4: array<REAL, N_SEG>,
    f1: array<REAL, N_SEG>,
};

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
            h1 = dpow(REAL(0.01) / der12, INIT_N, 8u);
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
    if (gid.x >= running[0]) {
        return;
    }
    let kc = running[gid.x + 1u];
    if (kc >= arrayLength(&cases) / IN_STRIDE) {
        return;
    }
    base = kc * IN_STRIDE;
    for (var k = 0u; k < IN_MODEL_LEN; k = k + 1u) {
        model[k] = prm(k);
    }
    let sb = kc * ST_STRIDE;
    if (st[sb + ST_STATUS] >= REAL(0.0)) {
        return;
    }
    let ob = kc * OUT_STRIDE;
    let rtol = prm(IN_RTOL);
    let atol = prm(IN_ATOL);
    let fixed_cycles = u32(prm(IN_CYCLES));
    let steady_tol = prm(IN_STEADY_TOL);
    let stall_tol = prm(IN_STALL_TOL);
    let max_cycles = u32(prm(IN_MAX_CYCLES));
    let max_steps = prm(IN_MAX_STEPS);
    let xa = prm(IN_X_ANCHOR);
    let xc = prm(IN_X_CONTACT);
    let accelerate = prm(IN_ACCELERATE) != REAL(0.0) && fixed_cycles == 0u;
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
        y[i] = st[sb + ST_Y + i];
        ys[i] = st[sb + ST_YS + i];
        xmin[i] = st[sb + ST_XMIN + i];
        xmax[i] = st[sb + ST_XMAX + i];
        ax[i] = st[sb + ST_AX + i];
        afx[i] = st[sb + ST_AFX + i];
        f0[i] = st[sb + ST_F0 + i];
    }
    for (var e = 0u; e < 8u; e = e + 1u) {
        ev[e] = st[sb + ST_EV + e];
    }
    var cyc = u32(st[sb + ST_CYCLE]);
    var piece = u32(st[sb + ST_PIECE]);
    var t = st[sb + ST_T];
    var h = st[sb + ST_H];
    var t_off = st[sb + ST_T_OFF];
    var attempts = st[sb + ST_ATTEMPTS];
    var accepted = st[sb + ST_ACCEPTED];
    var rejected = st[sb + ST_REJECTED];
    var status = REAL(-1.0);
    var residual = st[sb + ST_RESIDUAL];
    var last_rejected = st[sb + ST_LAST_REJECTED] != REAL(0.0);
    var have_prev = st[sb + ST_HAVE_PREV] != REAL(0.0);
    var hist = array<REAL, 3>(st[sb + ST_HIST], st[sb + ST_HIST + 1u], st[sb + ST_HIST + 2u]);
    var nhist = u32(st[sb + ST_NHIST]);
    var errold = st[sb + ST_ERROLD];

    var pc = IN_PIECES + PC_STRIDE * piece;
    warped = prm(pc + PC_WARPED) != REAL(0.0);
    var len = piece_len(pc);
    u0 = prm(pc + PC_U0);
    slope = prm(pc + PC_SLOPE);
    set_piece(pc);
    var inflate = prm(pc + PC_WINDOW) == REAL(0.0);
    var fj: FJ;
    var ft: array<REAL, N_SEG>;
    // Resuming mid-piece: f, J and df/dt at (t, y) as the CPU holds them, formed at the top of
    // the loop where a new piece forms them too (one copy of rhs_jac in the kernel).
    var need_jac = METHOD == 0u && t >= REAL(0.0);
    var budget = STEP_BUDGET;
    loop {
        if (budget == 0u) {
            break;
        }
        budget = budget - 1u;
        var starting = false;
        if (t < REAL(0.0)) {
            // Start the piece.
            pc = IN_PIECES + PC_STRIDE * piece;
            warped = prm(pc + PC_WARPED) != REAL(0.0);
            len = piece_len(pc);
            u0 = prm(pc + PC_U0);
            slope = prm(pc + PC_SLOPE);
            set_piece(pc);
            inflate = prm(pc + PC_WINDOW) == REAL(0.0);
            t = REAL(0.0);
            starting = true;
            need_jac = METHOD == 0u;
            if (METHOD != 0u) {
                f0 = rhs(REAL(0.0), y);
            }
        }
        if (need_jac) {
            fj = rhs_jac(t, y);
            ft = dfdt(t, y, fj);
            f0 = fj.f;
            need_jac = false;
        }
        if (starting) {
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
                let step = rosenbrock_step(y, f0, ft, lu, h, inv_h, t);
                y1 = step.y1;
                er = step.er;
                finite = finite_vec(y1) && finite_vec(er);
                for (var i = 0u; i < N; i = i + 1u) {
                    r4[i] = REAL(0.0);
                }
            } else {
                let step = explicit_step(y, f0, h, t);
                y1 = step.y1;
                er = step.er;
                r4 = step.r4;
                f1 = step.f1;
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
                fac11 = dpow(e, EXPO_N, 7u);
            }
            if (err <= REAL(1.0)) {
                var fac = fac11;
                if (METHOD == 1u) {
                    fac = fac11 / dpow(errold, BETA_N, 7u);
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
                    var comp = FRONT;
                    var level = xa;
                    var dir = REAL(1.0);
                    if (ei == 1u) { comp = REAR; level = xc; }
                    if (ei == 2u) { comp = FRONT; level = xc; dir = REAL(-1.0); }
                    if (ei == 3u) { comp = REAR; level = xa; dir = REAL(-1.0); }
                    let d = y1[comp] - y[comp];
                    let r2 = hs * f0[comp] - d;
                    let r3 = d - hs * f1[comp] - r2;
                    let th = crossing(y[comp], d, r2, r3, r4[comp], level, dir, REAL(ROOT_TOL));
                    if (th >= REAL(0.0)) {
                        let de = y1[EXT] - y[EXT];
                        let e2 = hs * f0[EXT] - de;
                        let e3 = de - hs * f1[EXT] - e2;
                        ev[2u * ei] = t_off + time_of(t + th * hs);
                        ev[2u * ei + 1u] = herm(y[EXT], de, e2, e3, r4[EXT], th);
                    }
                }
                t = t_end;
                y = y1;
                h = hnew;
                f0 = f1;
                if (METHOD == 0u) {
                    fj = fj1;
                    if (t < len) {
                        ft = dfdt(t, y, fj);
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
            t_off = t_off + prm(pc + PC_LEN);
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
                let converged = fixed_cycles == 0u && cyc >= MIN_CYCLES && residual <= steady_tol;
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
        st[sb + ST_Y + i] = y[i];
        st[sb + ST_YS + i] = ys[i];
        st[sb + ST_XMIN + i] = xmin[i];
        st[sb + ST_XMAX + i] = xmax[i];
        st[sb + ST_AX + i] = ax[i];
        st[sb + ST_AFX + i] = afx[i];
        st[sb + ST_F0 + i] = f0[i];
    }
    for (var e = 0u; e < 8u; e = e + 1u) {
        st[sb + ST_EV + e] = ev[e];
    }
    st[sb + ST_CYCLE] = REAL(cyc);
    st[sb + ST_PIECE] = REAL(piece);
    st[sb + ST_T] = t;
    st[sb + ST_H] = h;
    st[sb + ST_T_OFF] = t_off;
    st[sb + ST_ATTEMPTS] = attempts;
    st[sb + ST_ACCEPTED] = accepted;
    st[sb + ST_REJECTED] = rejected;
    st[sb + ST_STATUS] = status;
    st[sb + ST_RESIDUAL] = residual;
    st[sb + ST_LAST_REJECTED] = select(REAL(0.0), REAL(1.0), last_rejected);
    st[sb + ST_HAVE_PREV] = select(REAL(0.0), REAL(1.0), have_prev);
    st[sb + ST_HIST] = hist[0];
    st[sb + ST_HIST + 1u] = hist[1];
    st[sb + ST_HIST + 2u] = hist[2];
    st[sb + ST_NHIST] = REAL(nhist);
    st[sb + ST_ERROLD] = errold;
    if (status >= REAL(0.0)) {
        for (var e = 0u; e < 8u; e = e + 1u) {
            outs[ob + OUT_EV + e] = ev[e];
        }
        for (var i = 0u; i < N; i = i + 1u) {
            outs[ob + OUT_XMIN + i] = xmin[i];
            outs[ob + OUT_XMAX + i] = xmax[i];
        }
        outs[ob + OUT_CYCLES] = REAL(cyc);
        outs[ob + OUT_STATUS] = status;
        outs[ob + OUT_RESIDUAL] = residual;
        outs[ob + OUT_STEPS] = accepted;
        outs[ob + OUT_REJECTED] = rejected;
        outs[ob + OUT_ATTEMPTS] = attempts;
    }
}
