// FREE kinematics, spiral and cost (seed 000 eq. 9-20), one invocation per
// (alpha, beta, gamma, V) case. The same arithmetic, operation for operation, as the CPU
// reference src/models/free/kinematics.rs (solve, spiral, cost). src/models/free/gpu.rs writes
// the prelude: REAL (f32 or f64), MAX_NEWTON, U_ROUND (unit roundoff), MAX_REAL, the uniform
// block `FreeUniform` (declared beside its Rust twin), and the layouts TAB (r, L, R^,
// lambda_x^, delta^, Q row-major; then per slot from U.off[slot] the alpha, beta, gamma values
// as (cos, sin, sign) triples and the volume values) and OUT (status, lambda1, lambda2, delta,
// rho, R, tan(phi), lambda_x, cost per case; rho < 0: straight actuator, rho = infinity).
// SPIRAL (1: a gamma fiber, spiral outputs and cost) is a pipeline override. Only
// + - * / sqrt are used: the grid angles' cos, sin and sign come from the host (f64), so f32
// keeps its accuracy and f64 avoids the drivers' unreliable transcendentals.
// Statuses: 0 ok, 1 degenerate, 2 locked, 3 no solution, 4 non-finite.

override SPIRAL: u32;

@group(0) @binding(0) var<uniform> U: FreeUniform;
@group(0) @binding(1) var<storage, read> tab: array<REAL>;
@group(0) @binding(2) var<storage, read> list: array<u32>;
@group(0) @binding(3) var<storage, read_write> outv: array<REAL>;


struct Fiber { c: REAL, s: REAL, sg: REAL };

struct Kin { status: u32, l1: REAL, l2: REAL, d: REAL };

fn fiber(slot: u32, i: u32) -> Fiber {
    let k = U.off[slot] + 3u * i;
    return Fiber(tab[k], tab[k + 1u], tab[k + 2u]);
}

fn is_finite(x: REAL) -> bool {
    // Implementations may assume no NaN/Inf: test by magnitude, so NaN fails too.
    return abs(x) <= REAL(MAX_REAL);
}

// The branch from rest (model::free::Branch): the fiber m with the larger |cos| locks at
// t = S_m = 0; w = lambda1 |cos m|, t^2 + w^2 = 1; Newton runs on p = t or p = w (the one
// smaller at rest).
struct Branch { a: Fiber, b: Fiber, sab: REAL, cm: REAL, co: REAL, dd: REAL, a_locks: bool, on_w: bool, p_rest: REAL };

// lambda1, g = lambda1 lambda2^2 - V, dg/dp, lambda2, d at p.
struct Point { l1: REAL, g: REAL, dg: REAL, l2: REAL, d: REAL };

fn branch(a: Fiber, b: Fiber) -> Branch {
    let ca = abs(a.c);
    let cb = abs(b.c);
    let a_locks = ca >= cb;
    var cm = cb;
    var co = ca;
    var t0 = abs(b.s);
    if (a_locks) {
        cm = ca;
        co = cb;
        t0 = abs(a.s);
    }
    let on_w = t0 > cm;
    var p0 = t0;
    if (on_w) {
        p0 = cm;
    }
    return Branch(a, b, a.s * b.c - a.c * b.s, cm, co, (cm - co) * (cm + co), a_locks, on_w, p0);
}

fn at(br: Branch, p: REAL, v: REAL) -> Point {
    let z = REAL(0.0);
    let one = REAL(1.0);
    let cm = br.cm;
    let co = br.co;
    let q = sqrt(max(z, (one - p) * (one + p)));
    var t = p;
    var w = q;
    var dt = one;
    var dw = -p / q;
    if (br.on_w) {
        t = q;
        w = p;
        dt = -p / q;
        dw = one;
    }
    let x = w / cm;
    let dx = dw / cm;
    var so = t * (co / cm);
    var dso = co / cm * dt;
    if (br.dd != z) {
        so = sqrt(br.dd + t * t * co * co) / cm;
        dso = t * co * co / (cm * cm * so) * dt;
    }
    var sa = so;
    var dsa = dso;
    var sb = t;
    var dsb = dt;
    if (br.a_locks) {
        sa = t;
        dsa = dt;
        sb = so;
        dsb = dso;
    }
    let a = br.a;
    let b = br.b;
    let den = a.sg * b.c * sa - b.sg * a.c * sb;
    let l2 = den / br.sab;
    let dl2 = (a.sg * b.c * dsa - b.sg * a.c * dsb) / br.sab;
    let d = (b.sg * a.s * sb - a.sg * b.s * sa) / den;
    return Point(x, x * l2 * l2 - v, dx * l2 * l2 + REAL(2.0) * x * l2 * dl2, l2, d);
}

// Safeguarded Newton for V = lambda1 lambda2^2 (eq. 14) from rest, in t; see
// model::free::solve for the bracket logic.
fn solve(a: Fiber, b: Fiber, v: REAL) -> Kin {
    let z = REAL(0.0);
    let one = REAL(1.0);
    if (a.sg == z || b.sg == z || a.c == z || b.c == z || a.s * b.c - a.c * b.s == z) {
        return Kin(1u, z, z, z);
    }
    let br = branch(a, b);
    let t0 = br.p_rest;
    let p0 = at(br, t0, v);
    var sig = z;
    if (v > one) {
        sig = one;
    } else if (v < one) {
        sig = -one;
    } else {
        return Kin(0u, one, p0.l2, p0.d);
    }
    if (p0.dg == z || !is_finite(p0.dg)) {
        return Kin(2u, z, z, z);
    }
    var dir = -one;
    if (p0.dg * sig > z) {
        dir = one;
    }
    let tol_t = REAL(4.0) * REAL(U_ROUND);
    let tol_g = REAL(4.0) * REAL(U_ROUND) * v;
    var lo = t0;
    var hi = z;
    if (dir > z) {
        hi = one;
    }
    var hi_past = false;
    var t = t0;
    var gt = p0.g;
    var dgt = p0.dg;
    for (var it = 1u; it <= MAX_NEWTON; it = it + 1u) {
        let newton = t - gt / dgt;
        let inside = (newton - lo) * (newton - hi) < z;
        let use_newton = inside && dgt * dir * sig > z;
        var tn = (lo + hi) * REAL(0.5);
        if (use_newton) {
            tn = newton;
        }
        let p = at(br, tn, v);
        var past = p.g <= z;
        if (sig > z) {
            past = p.g >= z;
        }
        let toward = p.dg * dir * sig > z;
        if (past || !toward) {
            hi = tn;
            hi_past = past;
        } else {
            lo = tn;
        }
        let step = abs(tn - t);
        t = tn;
        gt = p.g;
        dgt = p.dg;
        let collapsed = abs(hi - lo) <= tol_t;
        if (abs(p.g) <= tol_g || (use_newton && step <= tol_t * abs(t)) || (collapsed && hi_past)) {
            if (!(p.l2 > z) || !is_finite(p.l2) || !is_finite(p.d) || !(p.l1 > z)) {
                return Kin(4u, z, z, z);
            }
            return Kin(0u, p.l1, p.l2, p.d);
        }
        if (collapsed) {
            return Kin(2u, z, z, z);
        }
    }
    return Kin(3u, z, z, z);
}

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (gid.x >= U.count) {
        return;
    }
    var case_id = U.base + gid.x;
    if (U.list != 0u) {
        case_id = list[gid.x];
    }
    let ia = (case_id / U.stride.x) % U.len.x;
    let ib = (case_id / U.stride.y) % U.len.y;
    let ig = (case_id / U.stride.z) % U.len.z;
    let iv = (case_id / U.stride.w) % U.len.w;
    let a = fiber(0u, ia);
    let b = fiber(1u, ib);
    let v = tab[U.off.w + iv];
    let r = tab[TAB_R];
    let l = tab[TAB_L];
    let z = REAL(0.0);
    let one = REAL(1.0);
    let k = solve(a, b, v);
    var status = k.status;
    let delta = l / r * k.d;
    var rho = z;
    var rr = z;
    var tphi = z;
    var lx = z;
    var cost = z;
    if (status == 0u && SPIRAL == 1u) {
        let g = fiber(2u, ig);
        if (g.sg == z || g.c == z) {
            status = 1u;
        } else {
            let w = g.s + k.d * g.c;
            let s2 = k.l1 * k.l1 * g.c * g.c + k.l2 * k.l2 * w * w;
            if (s2 <= one) {
                rho = -one;
                rr = z;
                lx = k.l1;
            } else {
                let s = sqrt(s2);
                rho = k.l2 * r * s * (s + one) / (s2 - one);
                let kk = (k.d + g.s / g.c) * rho / r;
                let q = one + kk * kk;
                rr = rho / q;
                tphi = kk;
                lx = k.l1 * abs(kk) / sqrt(q);
            }
            let p = array<REAL, 3>(tab[TAB_HELIX_RADIUS] - rr, tab[TAB_LAMBDA_X] - lx, tab[TAB_TWIST] - delta);
            for (var i = 0u; i < 3u; i = i + 1u) {
                var row = z;
                for (var j = 0u; j < 3u; j = j + 1u) {
                    row = row + tab[TAB_Q + 3u * i + j] * p[j];
                }
                cost = cost + p[i] * row;
            }
            if (!is_finite(cost) || !is_finite(rr) || !is_finite(lx)) {
                status = 4u;
            }
        }
    }
    let o = OUT_STRIDE * gid.x;
    outv[o + OUT_STATUS] = REAL(status);
    outv[o + OUT_LAMBDA1] = k.l1;
    outv[o + OUT_LAMBDA2] = k.l2;
    outv[o + OUT_TWIST] = delta;
    outv[o + OUT_RHO] = rho;
    outv[o + OUT_HELIX_RADIUS] = rr;
    outv[o + OUT_TAN_PHI] = tphi;
    outv[o + OUT_LAMBDA_X] = lx;
    outv[o + OUT_COST] = cost;
}
