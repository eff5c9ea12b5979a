// Fixed-step RK4 integration of whole robot cases (seed 000 eq. 21), one invocation per case,
// state in registers: cycles of smooth input pieces (steps land on every input edge), cubic
// Hermite dense output, events located by Anderson-Bjorck regula falsi, range of each volume,
// steady-state residual. The same algorithm, step for step, as the CPU reference
// (ode::explicit::fixed_step + sim::run_n with accelerate = false). src/models/robot/gpu.rs
// writes the prelude: REAL, N_SEG, NC, NP (pieces per cycle), ROOT_TOL, the RK4 weights
// RK_* of ode::tableau::RK4, and the layouts IN (per-case input: model parameters, the
// solver block, NP pieces of layout PC), OUT (events, ranges, cycles, status, residual, steps)
// and ST (the state between dispatches); the event roles FRONT, EXT, REAR, MIN_CYCLES and
// STEP_BUDGET are pipeline overrides. Only + - * / sqrt are used.
//
// Output status: 0 ok/steady, 2 no steady state, 3 max steps, 5 non-finite.
// The CPU counterpart's cycle loop is unrolled into one loop over steps so that a dispatch can
// stop after STEP_BUDGET steps and the next one resume: each dispatch advances every unfinished
// case by at most STEP_BUDGET steps; the state lives in `st` between dispatches (lavapipe
// bounds shader loops, and desktop watchdogs reset long dispatches).

override FRONT: u32;
override EXT: u32;
override REAR: u32;
override MIN_CYCLES: u32;
override STEP_BUDGET: u32;

@group(0) @binding(0) var<storage, read> cases: array<REAL>;
@group(0) @binding(1) var<storage, read_write> outs: array<REAL>;

const N: u32 = N_SEG;

var<private> base: u32;

fn prm(k: u32) -> REAL {
    return cases[base + k];
}

// The case's model block, copied into private memory when the invocation starts (as in
// adaptive.wgsl: the right-hand side reads it at every evaluation).
var<private> model: array<REAL, IN_MODEL_LEN>;

fn mdl(k: u32) -> REAL {
    return model[k];
}


fn rhs(u: REAL, y: array<REAL, N_SEG>) -> array<REAL, N_SEG> {
    var q: array<REAL, N_SEG>;
    let d = diffs(u, y);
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

fn is_finite(x: REAL) -> bool {
    // Implementations may assume no NaN/Inf, so test by magnitude, written so NaN fails too.
    return abs(x) <= REAL(MAX_REAL);
}

@group(0) @binding(2) var<storage, read_write> st: array<REAL>;
// The cases still running (GpuContext::run_sliced): running[0] = their count, then their indices.
@group(0) @binding(3) var<storage, read> running: array<u32>;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x >= running[0]) {
        return;
    }
    let k = running[gid.x + 1u];
    if (k >= arrayLength(&cases) / IN_STRIDE) {
        return;
    }
    base = k * IN_STRIDE;
    for (var j = 0u; j < IN_MODEL_LEN; j = j + 1u) {
        model[j] = prm(j);
    }
    let sb = k * ST_STRIDE;
    if (st[sb + ST_STATUS] >= REAL(0.0)) {
        return;
    }
    let ob = k * OUT_STRIDE;
    let dt = prm(IN_DT);
    let fixed_cycles = u32(prm(IN_CYCLES));
    let steady_tol = prm(IN_STEADY_TOL);
    let max_cycles = u32(prm(IN_MAX_CYCLES));
    let max_steps = prm(IN_MAX_STEPS);
    let xa = prm(IN_X_ANCHOR);
    let xc = prm(IN_X_CONTACT);
    let ncyc = select(max_cycles, fixed_cycles, fixed_cycles > 0u);
    var y: array<REAL, N_SEG>;
    var f0: array<REAL, N_SEG>;
    var ys: array<REAL, N_SEG>;
    var xmin: array<REAL, N_SEG>;
    var xmax: array<REAL, N_SEG>;
    var ev: array<REAL, 8>;
    for (var i = 0u; i < N; i = i + 1u) {
        y[i] = st[sb + ST_Y + i];
        f0[i] = st[sb + ST_F0 + i];
        ys[i] = st[sb + ST_YS + i];
        xmin[i] = st[sb + ST_XMIN + i];
        xmax[i] = st[sb + ST_XMAX + i];
    }
    for (var e = 0u; e < 8u; e = e + 1u) {
        ev[e] = st[sb + ST_EV + e];
    }
    var cyc = u32(st[sb + ST_CYCLE]);
    var piece = u32(st[sb + ST_PIECE]);
    var s = u32(st[sb + ST_STEP]);
    var t_off = st[sb + ST_T_OFF];
    var steps = st[sb + ST_STEPS];
    var status = REAL(-1.0);
    var residual = st[sb + ST_RESIDUAL];
    var budget = STEP_BUDGET;
    loop {
        if (budget == 0u) {
            break;
        }
        let pc = IN_PIECES + PC_STRIDE * piece;
        let len = prm(pc + PC_LEN);
        let u0 = prm(pc + PC_U0);
        let slope = prm(pc + PC_SLOPE);
        set_piece(pc);
        let inflate = prm(pc + PC_WINDOW) == REAL(0.0);
        let nn = max(ceil(len / dt - REAL(1e-9)), REAL(1.0));
        let ns = u32(nn);
        if (s == 0u) {
            if (steps + nn > max_steps) {
                status = REAL(3.0);
                break;
            }
            f0 = rhs(u0, y);
        }
        let ta = len * (REAL(s) / nn);
        var tb = len * (REAL(s + 1u) / nn);
        if (s + 1u == ns) {
            tb = len;
        }
        let h = tb - ta;
        // RK4 stages.
        let k1 = f0;
        var yt: array<REAL, N_SEG>;
        for (var i = 0u; i < N; i = i + 1u) { yt[i] = y[i] + (REAL(RK_A21) * h) * k1[i]; }
        let k2 = rhs(u0 + slope * (ta + REAL(RK_C2) * h), yt);
        for (var i = 0u; i < N; i = i + 1u) { yt[i] = y[i] + (REAL(RK_A32) * h) * k2[i]; }
        let k3 = rhs(u0 + slope * (ta + REAL(RK_C3) * h), yt);
        for (var i = 0u; i < N; i = i + 1u) { yt[i] = y[i] + (REAL(RK_A43) * h) * k3[i]; }
        let k4 = rhs(u0 + slope * (ta + REAL(RK_C4) * h), yt);
        var y1: array<REAL, N_SEG>;
        for (var i = 0u; i < N; i = i + 1u) {
            var v = y[i];
            v = v + (REAL(RK_B1) * h) * k1[i];
            v = v + (REAL(RK_B2) * h) * k2[i];
            v = v + (REAL(RK_B3) * h) * k3[i];
            v = v + (REAL(RK_B4) * h) * k4[i];
            y1[i] = v;
        }
        let f1 = rhs(u0 + slope * tb, y1);
        steps = steps + REAL(1.0);
        budget = budget - 1u;
        var fin = true;
        for (var i = 0u; i < N; i = i + 1u) {
            fin = fin && is_finite(y1[i]) && is_finite(f1[i]);
        }
        if (!fin) {
            status = REAL(5.0);
            break;
        }
        for (var i = 0u; i < N; i = i + 1u) {
            xmin[i] = min(xmin[i], y1[i]);
            xmax[i] = max(xmax[i], y1[i]);
        }
        // Events on the Hermite interpolant of this step.
        for (var e = 0u; e < 4u; e = e + 1u) {
            let in_win = (e < 2u) == inflate;
            if (!in_win || ev[2u * e] >= REAL(0.0)) {
                continue;
            }
            var comp = FRONT;
            var level = xa;
            var dir = REAL(1.0);
            if (e == 1u) { comp = REAR; level = xc; }
            if (e == 2u) { comp = FRONT; level = xc; dir = REAL(-1.0); }
            if (e == 3u) { comp = REAR; level = xa; dir = REAL(-1.0); }
            let d = y1[comp] - y[comp];
            let r2 = h * f0[comp] - d;
            let r3 = d - h * f1[comp] - r2;
            let th = crossing(y[comp], d, r2, r3, REAL(0.0), level, dir, REAL(ROOT_TOL));
            if (th >= REAL(0.0)) {
                let de = y1[EXT] - y[EXT];
                let e2 = h * f0[EXT] - de;
                let e3 = de - h * f1[EXT] - e2;
                ev[2u * e] = t_off + (ta + th * h);
                ev[2u * e + 1u] = herm(y[EXT], de, e2, e3, REAL(0.0), th);
            }
        }
        y = y1;
        f0 = f1;
        s = s + 1u;
        if (s == ns) {
            s = 0u;
            t_off = t_off + len;
            piece = piece + 1u;
            if (piece == NP) {
                residual = REAL(0.0);
                for (var i = 0u; i < N; i = i + 1u) {
                    residual = max(residual, abs(y[i] - ys[i]));
                }
                var done = false;
                if (fixed_cycles > 0u) {
                    done = cyc == fixed_cycles;
                } else {
                    done = cyc >= MIN_CYCLES && residual <= steady_tol;
                }
                if (done) {
                    status = REAL(0.0);
                    break;
                }
                if (cyc == ncyc) {
                    status = REAL(2.0);
                    break;
                }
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
        st[sb + ST_F0 + i] = f0[i];
        st[sb + ST_YS + i] = ys[i];
        st[sb + ST_XMIN + i] = xmin[i];
        st[sb + ST_XMAX + i] = xmax[i];
    }
    for (var e = 0u; e < 8u; e = e + 1u) {
        st[sb + ST_EV + e] = ev[e];
    }
    st[sb + ST_CYCLE] = REAL(cyc);
    st[sb + ST_PIECE] = REAL(piece);
    st[sb + ST_STEP] = REAL(s);
    st[sb + ST_T_OFF] = t_off;
    st[sb + ST_STEPS] = steps;
    st[sb + ST_STATUS] = status;
    st[sb + ST_RESIDUAL] = residual;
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
        outs[ob + OUT_STEPS] = steps;
    }
}
