// Fixed-step RK4 integration of whole robot cases (seed 000 eq. 21), one invocation per case,
// state in registers: cycles of smooth input pieces (steps land on every input edge), cubic
// Hermite dense output, events located by Anderson-Bjorck regula falsi, range of each volume,
// steady-state residual. The same algorithm, step for step, as the CPU reference
// (method::explicit::fixed_step + sim::run_n with accelerate = false); src/backend/gpu.rs
// specialises it by text substitution: REAL, N_SEG, ORDER, LAW, N_PIECES, FRONT, EXT, REAR,
// and RK4 weights from method::tableau::RK4. Only + - * / sqrt are used.
//
// Per-case input (array<REAL>, stride IN_STRIDE):
//   a[N], b[N], c[N*ORDER], pt, 1/sqrt(pt), dt, cycles (0 = steady), steady_tol, max_cycles,
//   max_steps, x_anchor, x_contact, then per piece: length, u0, slope, window (0 inflate).
// Per-case output (array<REAL>, stride OUT_STRIDE):
//   t_b, x_b, t_c, x_c, t_e, x_e, t_f, x_f (t < 0: not found), x_min[N], x_max[N],
//   cycles, status (0 ok/steady, 2 no steady state, 3 max steps, 5 non-finite), residual, steps.
// The CPU counterpart's cycle loop is unrolled into one loop over steps so that a dispatch can
// stop after STEP_BUDGET steps and the next one resume.

@group(0) @binding(0) var<storage, read> cases: array<REAL>;
@group(0) @binding(1) var<storage, read_write> outs: array<REAL>;

const N: u32 = N_SEGu;
const NC: u32 = ORDERu;
const NP: u32 = N_PIECESu;
const IN_STRIDE: u32 = 2u * N + N * NC + 9u + 4u * NP;
const OUT_STRIDE: u32 = 8u + 2u * N + 4u;
const P_PT: u32 = 2u * N + N * NC;

var<private> base: u32;

fn prm(k: u32) -> REAL {
    return cases[base + k];
}


fn rhs(u: REAL, y: array<REAL, N_SEG>) -> array<REAL, N_SEG> {
    var q: array<REAL, N_SEG>;
    var up = u;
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

fn is_finite(x: REAL) -> bool {
    // Implementations may assume no NaN/Inf, so test by magnitude, written so NaN fails too.
    return abs(x) <= REAL(MAX_REAL);
}

// Time slicing: each dispatch advances every unfinished case by at most STEP_BUDGET steps;
// the state lives in `st` between dispatches (lavapipe bounds shader loops, and desktop
// watchdogs reset long dispatches). State layout per case (stride ST_STRIDE):
//   y[N], f0[N], ys[N] (cycle start), x_min[N], x_max[N], ev[8], then cycle, piece, step in
//   piece, t_off, steps, status (-1 running), residual, spare.
@group(0) @binding(2) var<storage, read_write> st: array<REAL>;
const ST_STRIDE: u32 = 5u * N + 16u;
const S_SCAL: u32 = 5u * N + 8u;

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let k = gid.x;
    if (k >= arrayLength(&cases) / IN_STRIDE) {
        return;
    }
    base = k * IN_STRIDE;
    let sb = k * ST_STRIDE;
    if (st[sb + S_SCAL + 5u] >= REAL(0.0)) {
        return;
    }
    let ob = k * OUT_STRIDE;
    let pc = P_PT + 2u;
    let dt = prm(pc);
    let fixed_cycles = u32(prm(pc + 1u));
    let steady_tol = prm(pc + 2u);
    let max_cycles = u32(prm(pc + 3u));
    let max_steps = prm(pc + 4u);
    let xa = prm(pc + 5u);
    let xc = prm(pc + 6u);
    let pp = pc + 7u;
    let ncyc = select(max_cycles, fixed_cycles, fixed_cycles > 0u);
    var y: array<REAL, N_SEG>;
    var f0: array<REAL, N_SEG>;
    var ys: array<REAL, N_SEG>;
    var xmin: array<REAL, N_SEG>;
    var xmax: array<REAL, N_SEG>;
    var ev: array<REAL, 8>;
    for (var i = 0u; i < N; i = i + 1u) {
        y[i] = st[sb + i];
        f0[i] = st[sb + N + i];
        ys[i] = st[sb + 2u * N + i];
        xmin[i] = st[sb + 3u * N + i];
        xmax[i] = st[sb + 4u * N + i];
    }
    for (var e = 0u; e < 8u; e = e + 1u) {
        ev[e] = st[sb + 5u * N + e];
    }
    var cyc = u32(st[sb + S_SCAL]);
    var piece = u32(st[sb + S_SCAL + 1u]);
    var s = u32(st[sb + S_SCAL + 2u]);
    var t_off = st[sb + S_SCAL + 3u];
    var steps = st[sb + S_SCAL + 4u];
    var status = REAL(-1.0);
    var residual = st[sb + S_SCAL + 6u];
    var budget = STEP_BUDGETu;
    loop {
        if (budget == 0u) {
            break;
        }
        let len = prm(pp + 4u * piece);
        let u0 = prm(pp + 4u * piece + 1u);
        let slope = prm(pp + 4u * piece + 2u);
        let inflate = prm(pp + 4u * piece + 3u) == REAL(0.0);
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
            var comp = FRONTu;
            var level = xa;
            var dir = REAL(1.0);
            if (e == 1u) { comp = REARu; level = xc; }
            if (e == 2u) { comp = FRONTu; level = xc; dir = REAL(-1.0); }
            if (e == 3u) { comp = REARu; level = xa; dir = REAL(-1.0); }
            let d = y1[comp] - y[comp];
            let r2 = h * f0[comp] - d;
            let r3 = d - h * f1[comp] - r2;
            let th = crossing(y[comp], d, r2, r3, REAL(0.0), level, dir, REAL(ROOT_TOL));
            if (th >= REAL(0.0)) {
                let de = y1[EXTu] - y[EXTu];
                let e2 = h * f0[EXTu] - de;
                let e3 = de - h * f1[EXTu] - e2;
                ev[2u * e] = t_off + (ta + th * h);
                ev[2u * e + 1u] = herm(y[EXTu], de, e2, e3, REAL(0.0), th);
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
                    done = cyc >= MIN_CYCLESu && residual <= steady_tol;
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
        st[sb + i] = y[i];
        st[sb + N + i] = f0[i];
        st[sb + 2u * N + i] = ys[i];
        st[sb + 3u * N + i] = xmin[i];
        st[sb + 4u * N + i] = xmax[i];
    }
    for (var e = 0u; e < 8u; e = e + 1u) {
        st[sb + 5u * N + e] = ev[e];
    }
    st[sb + S_SCAL] = REAL(cyc);
    st[sb + S_SCAL + 1u] = REAL(piece);
    st[sb + S_SCAL + 2u] = REAL(s);
    st[sb + S_SCAL + 3u] = t_off;
    st[sb + S_SCAL + 4u] = steps;
    st[sb + S_SCAL + 5u] = status;
    st[sb + S_SCAL + 6u] = residual;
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
        outs[ob + 11u + 2u * N] = steps;
    }
}
