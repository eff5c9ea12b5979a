// Seed 001's spiral at rest under pressure: the quasi-static shape of
// src/models/spiral/statics.rs (`Actuator::shape`, `Actuator::pressure_for`) with the section
// root of src/models/spiral/section.rs (`curvature`, `moment`, `stress`), one invocation per
// case, f32 or f64, the same algorithm operation for operation:
//
//   q_i = kappa0_i - kappa_i, M_w(q_i; kappa0_i) = M_P at each of NODES arc nodes
//   unwinding = Simpson of q, psi by the trapezoid rule, tip = Simpson of (cos psi, sin psi)
//   the pressure for a target unwinding by Illinois false position on [0, pmax]
//
// src/models/spiral/gpu.rs writes the prelude: REAL, TINY, NODES, POINTS (section points),
// ROOT_TOL (16 U), TWO_OVER_PI, PIO2_HI + PIO2_LO (pi / 2 split so that k PIO2_HI is exact),
// and the layouts REC (kappa0 at every node, formed on the host in f64; the section's y and
// y w; depth, pressure arm, C10, C20, M_P = P arm, the arc step, the first node whose
// kappa0 H >= 1 in f64 (NODES if none), the target, pmax, the two Illinois tolerances and
// the probe's trip count 2), OUT, ST (per job: status, the committed slot, node roots per
// dispatch, two slots) and SL (a slot). Only + - * / and conversions are used (cos and sin
// by range reduction and Taylor series), so the f64 kernel runs on drivers without f64
// transcendentals.
//
// Time-sliced (GpuContext::run_sliced) as impact.wgsl: a dispatch does at most its budget of
// node roots; a dispatch whose loops the driver cut short is retried with half the budget.
// Statuses: 0 ok, 1 too curved, 2 no solution, 3 not reached, 4 no target asked, 5 a single
// node's root does not fit the driver's loop bound.


const ST_OK: u32 = 0u;
const ST_TOO_CURVED: u32 = 1u;
const ST_NO_SOLUTION: u32 = 2u;
const ST_NOT_REACHED: u32 = 3u;
const ST_NO_TARGET: u32 = 4u;
// A single node's root does not fit the driver's loop bound (the host refuses the result).

// Phases: the shape at the job's pressure, the shape at pmax (the search's f(b)), the
// search's shapes at c, done.
const PH_SHAPE: u32 = 0u;
const PH_UPPER: u32 = 1u;
const PH_SEARCH: u32 = 2u;
const PH_DONE: u32 = 3u;

// The slot's state (SL): phase, the node of the shape under way and its running sums
// (Simpson of q, psi, Simpson of cos psi and sin psi, the previous node's curvature), the
// Illinois state (bracket [a, b], f there, the side last moved, evaluations, the point c),
// and the results so far.
var<private> phase: u32;
var<private> node: u32;
var<private> acc: REAL;
var<private> psi: REAL;
var<private> ax: REAL;
var<private> ay: REAL;
var<private> kprev: REAL;
var<private> ia: REAL;
var<private> ib: REAL;
var<private> fa: REAL;
var<private> fb: REAL;
var<private> side: i32;
var<private> it: u32;
var<private> ic: REAL;
var<private> shape_status: u32;
var<private> unwinding: REAL;
var<private> tip_x: REAL;
var<private> tip_y: REAL;
var<private> target_status: u32;
var<private> pressure: REAL;


// M_w and dM_w/dq at unwinding q for rest curvature k0 (section::moment); ok = false where a
// fibre's stretch is not positive.
struct Mo { ok: bool, m: REAL, dm: REAL };

fn moment(k0: REAL, q: REAL) -> Mo {
    let z = REAL(0.0);
    let one = REAL(1.0);
    let c10 = rc(REC_C10);
    let c20 = rc(REC_C20);
    var m = z;
    var dm = z;
    for (var k = 0u; k < POINTS; k++) {
        let y = rec[rb + REC_Y + k];
        let yw = rec[rb + REC_YW + k];
        let arm = y / (one - k0 * y);
        let delta = q * arm;
        if (delta <= -one) {
            return Mo(false, z, z);
        }
        let s = stress(delta, c10, c20);
        m += s.s * yw;
        dm += s.ds * arm * yw;
    }
    return Mo(true, m, dm);
}

// The curvature with M_w = mp (section::curvature): a bracket grown from q = 0, then
// safeguarded Newton from the small-strain answer; ok = false where the CPU returns None.
struct Cv { ok: bool, k: REAL };

fn curvature(k0: REAL, mp: REAL) -> Cv {
    let z = REAL(0.0);
    let one = REAL(1.0);
    let half = REAL(0.5);
    let depth = rc(REC_DEPTH);
    let c10 = rc(REC_C10);
    if (k0 * depth >= one) {
        return Cv(false, z);
    }
    if (mp == z) {
        return Cv(true, k0);
    }
    let limit = one / depth - k0;
    var lo = z;
    var hi = z;
    var found = false;
    if (mp > z) {
        var step = max(limit, abs(k0));
        for (var i = 0u; i < 200u; i++) {
            hi = step;
            let mo = moment(k0, hi);
            if (!mo.ok) {
                return Cv(false, z);
            }
            if (mo.m >= mp) {
                found = true;
                break;
            }
            step = step + step;
        }
    } else {
        var f = half;
        for (var i = 0u; i < 60u; i++) {
            lo = -limit * (one - f);
            let mo = moment(k0, lo);
            if (!mo.ok || mo.m <= mp) {
                found = true;
                break;
            }
            f *= half;
        }
    }
    if (!found) {
        return Cv(false, z);
    }
    // Start from the small-strain answer q = M_P / K.
    var k_lin = z;
    for (var k = 0u; k < POINTS; k++) {
        let y = rec[rb + REC_Y + k];
        let yw = rec[rb + REC_YW + k];
        k_lin = k_lin + REAL(8.0) * c10 * yw * y / (one - k0 * y);
    }
    var q = mp / k_lin;
    if (!(q > lo && q < hi)) {
        q = (lo + hi) * half;
    }
    for (var it = 0u; it < 100u; it++) {
        let mo = moment(k0, q);
        if (!mo.ok) {
            lo = q;
            q = (lo + hi) * half;
            continue;
        }
        let f = mo.m - mp;
        if (f > z) {
            hi = q;
        } else {
            lo = q;
        }
        let newton = q - f / mo.dm;
        var next = (lo + hi) * half;
        if (newton > lo && newton < hi && mo.dm > z) {
            next = newton;
        }
        if (abs(next - q) <= ROOT_TOL * max(abs(q), TINY)) {
            return Cv(true, k0 - next);
        }
        q = next;
    }
    return Cv(false, z);
}

// (cos x, sin x) with + - * / only: x = k pi / 2 + r (Cody-Waite, |r| <= pi / 4), then
// sin r = r (1 - r^2 / (2 3) (1 - r^2 / (4 5) (1 - ...))) and cos r likewise to r^20 (the
// first term left out is below 2^-70), rotated by k quarter turns.
fn cos_sin(x: REAL) -> vec2<REAL> {
    let z = REAL(0.0);
    let one = REAL(1.0);
    let kf = x * TWO_OVER_PI;
    var k = i32(kf + select(REAL(-0.5), REAL(0.5), kf >= z));
    let kr = REAL(k);
    let r = (x - kr * PIO2_HI) - kr * PIO2_LO;
    let r2 = r * r;
    var s = one;
    var c = one;
    for (var n = 10u; n >= 1u; n--) {
        let a = REAL(2u * n);
        s = one - r2 * s / (a * (a + one));
        c = one - r2 * c / ((a - one) * a);
    }
    s = r * s;
    switch (k & 3) {
        case 0: {
            return vec2<REAL>(c, s);
        }
        case 1: {
            return vec2<REAL>(-s, c);
        }
        case 2: {
            return vec2<REAL>(-c, -s);
        }
        default: {
            return vec2<REAL>(s, -c);
        }
    }
}

// Simpson weight of node i (1, 4, 2, ..., 4, 1).
fn simpson_w(i: u32) -> REAL {
    if (i == 0u || i == NODES - 1u) {
        return REAL(1.0);
    }
    if (i % 2u == 1u) {
        return REAL(4.0);
    }
    return REAL(2.0);
}

// Start a shape evaluation from the base.
fn reset_shape() {
    let z = REAL(0.0);
    node = 0u;
    acc = z;
    psi = z;
    ax = z;
    ay = z;
    kprev = z;
}

// The shape under way ended with `code` (Actuator::shape's result); move the job on:
// record the job's shape, or take the search's next step (Actuator::pressure_for).
fn finish_shape(code: u32) {
    let z = REAL(0.0);
    let half = REAL(0.5);
    let h = rc(REC_H);
    let unw = acc * h / REAL(3.0);
    let goal = rc(REC_TARGET);
    if (phase == PH_SHAPE) {
        shape_status = code;
        if (code == ST_OK) {
            unwinding = unw;
            tip_x = ax * h / REAL(3.0);
            tip_y = ay * h / REAL(3.0);
        }
        if (rc(REC_HAS_TARGET) != z) {
            phase = PH_UPPER;
        } else {
            target_status = ST_NO_TARGET;
            phase = PH_DONE;
        }
        reset_shape();
        return;
    }
    if (code != ST_OK) {
        target_status = code;
        phase = PH_DONE;
        return;
    }
    if (phase == PH_UPPER) {
        ia = z;
        ib = rc(REC_PMAX);
        fa = -goal;
        fb = unw - goal;
        if (fa > z) {
            // A target below the rest shape's (zero) unwinding: P = 0.
            target_status = ST_OK;
            pressure = z;
            phase = PH_DONE;
            return;
        }
        if (fb < z) {
            target_status = ST_NOT_REACHED;
            phase = PH_DONE;
            return;
        }
        side = 0;
        it = 0u;
    } else {
        let fc = unw - goal;
        if (abs(fc) <= rc(REC_TOL_F) || abs(ib - ia) <= rc(REC_TOL_P)) {
            target_status = ST_OK;
            pressure = ic;
            phase = PH_DONE;
            return;
        }
        if ((fc > z) == (fb > z)) {
            ib = ic;
            fb = fc;
            if (side == -1) {
                fa *= half;
            }
            side = -1;
        } else {
            ia = ic;
            fa = fc;
            if (side == 1) {
                fb *= half;
            }
            side = 1;
        }
        it++;
        if (it >= 200u) {
            target_status = ST_NO_SOLUTION;
            phase = PH_DONE;
            return;
        }
    }
    ic = (ia * fb - ib * fa) / (fb - fa);
    phase = PH_SEARCH;
    reset_shape();
}

// One unit of work: the root at the next node of the shape under way (its M_P: the job's,
// pmax's or c's, each P arm as the CPU forms it), accumulated into the Simpson sums and the
// trapezoid psi (the tip only for the job's own shape), or the end of the shape.
fn next_node() {
    var mp = rc(REC_MP);
    if (phase == PH_UPPER) {
        mp = rc(REC_PMAX) * rc(REC_ARM);
    } else if (phase == PH_SEARCH) {
        mp = ic * rc(REC_ARM);
    }
    if (node >= u32(rc(REC_BAD))) {
        finish_shape(ST_TOO_CURVED);
        return;
    }
    let k0 = rec[rb + REC_KAPPA0 + node];
    let cv = curvature(k0, mp);
    if (!cv.ok) {
        finish_shape(ST_NO_SOLUTION);
        return;
    }
    let w = simpson_w(node);
    acc = acc + (k0 - cv.k) * w;
    if (phase == PH_SHAPE) {
        // Tangent angle by the trapezoid rule node to node, position by Simpson.
        if (node > 0u) {
            psi = psi + REAL(0.5) * rc(REC_H) * (kprev + cv.k);
        }
        let cs = cos_sin(psi);
        ax = ax + cs.x * w;
        ay = ay + cs.y * w;
    }
    kprev = cv.k;
    node++;
    if (node == NODES) {
        finish_shape(ST_OK);
    }
}

fn load(b: u32) {
    phase = u32(st[b + SL_PHASE]);
    node = u32(st[b + SL_NODE]);
    acc = st[b + SL_ACC];
    psi = st[b + SL_PSI];
    ax = st[b + SL_AX];
    ay = st[b + SL_AY];
    kprev = st[b + SL_KPREV];
    ia = st[b + SL_A];
    ib = st[b + SL_B];
    fa = st[b + SL_FA];
    fb = st[b + SL_FB];
    side = i32(st[b + SL_SIDE]);
    it = u32(st[b + SL_IT]);
    ic = st[b + SL_C];
    shape_status = u32(st[b + SL_SHAPE_STATUS]);
    unwinding = st[b + SL_UNWINDING];
    tip_x = st[b + SL_TIP_X];
    tip_y = st[b + SL_TIP_Y];
    target_status = u32(st[b + SL_TARGET_STATUS]);
    pressure = st[b + SL_PRESSURE];
}

fn store(b: u32) {
    st[b + SL_PHASE] = REAL(phase);
    st[b + SL_NODE] = REAL(node);
    st[b + SL_ACC] = acc;
    st[b + SL_PSI] = psi;
    st[b + SL_AX] = ax;
    st[b + SL_AY] = ay;
    st[b + SL_KPREV] = kprev;
    st[b + SL_A] = ia;
    st[b + SL_B] = ib;
    st[b + SL_FA] = fa;
    st[b + SL_FB] = fb;
    st[b + SL_SIDE] = REAL(side);
    st[b + SL_IT] = REAL(it);
    st[b + SL_C] = ic;
    st[b + SL_SHAPE_STATUS] = REAL(shape_status);
    st[b + SL_UNWINDING] = unwinding;
    st[b + SL_TIP_X] = tip_x;
    st[b + SL_TIP_Y] = tip_y;
    st[b + SL_TARGET_STATUS] = REAL(target_status);
    st[b + SL_PRESSURE] = pressure;
}

// One dispatch of a job: resume from the committed slot, do at most ST_BUDGET node roots,
// write the other slot (and the outputs when the job is done), commit it only if the probe
// shows no loop was cut; else halve the budget and retry from the same slot.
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
    let cur = u32(st[sb + ST_CUR]);
    let budget = u32(st[sb + ST_BUDGET]);
    load(sb + ST_SLOTS + cur * SL_STRIDE);
    for (var k = 0u; k < budget; k++) {
        if (phase == PH_DONE) {
            break;
        }
        next_node();
    }
    let next = 1u - cur;
    store(sb + ST_SLOTS + next * SL_STRIDE);
    if (phase == PH_DONE) {
        outv[o + OUT_SHAPE_STATUS] = REAL(shape_status);
        outv[o + OUT_UNWINDING] = unwinding;
        outv[o + OUT_TIP_X] = tip_x;
        outv[o + OUT_TIP_Y] = tip_y;
        outv[o + OUT_TARGET_STATUS] = REAL(target_status);
        outv[o + OUT_PRESSURE] = pressure;
    }
    if (!commit(sb, next, budget, select(st[sb + ST_STATUS], REAL(0.0), phase == PH_DONE))) {
        outv[o + OUT_SHAPE_STATUS] = REAL(ST_CUT_SHORT);
    }
}
