// The pressure differences across the valves (seed 000 eq. 21: d_1 = u - P_1(x_1),
// d_i = P_{i-1}(x_{i-1}) - P_i(x_i)) for f32 on the pure sqrt law, as the CPU's f32 robot
// forms them (model::robot::Robot::expand_at and diffs). Each input piece carries an expansion
// (layout PC, written by src/models/robot/gpu.rs from Robot::expansion): the level u_ref the
// pressures are measured from, each accumulator's equilibrium x0_i on that level (rounded to
// f32) and the coefficients of P_i(x) - u_ref in powers of (x - x0_i), as an f32 pair (dh, dl)
// of the f64 value. Each P_i - u_ref comes from the compensated Horner scheme (the f32 Horner
// value and the Horner sum of its rounding errors, src/gpu/ds.rs::comp_horner, the same
// operations in the same order) and the differences from a double-f32 sum, rounded once, so
// that near equilibrium, and between two accumulators at nearly equal pressures, they keep
// their relative precision where the plain f32 form leaves only rounding noise, which the sqrt
// law amplifies to sqrt(u) ~ 2.4e-4 of the flow (docs/PERFORMANCE.md, issue 18).
//
// The error-free transformations are shaders/ds.wgsl's. A piece without an expansion (no level
// found) uses the plain f32 differences, as the CPU does.

var<private> pexp: bool;

// The current piece's expansion (u_ref, x0, dh, dl: the tail of layout PC from PC_UREF),
// copied from the case record into private memory when the piece starts: every evaluation
// of the differences reads all of it, and from the storage buffer that was most of the f32
// kernel's time on lavapipe (one load per SIMD lane; with the model block copied the same way,
// adaptive.wgsl, 9.0 -> 5.2 s: docs/PERFORMANCE.md, twelfth session).
const PC_EXP_LEN: u32 = PC_STRIDE - PC_UREF;
var<private> pexpansion: array<REAL, PC_EXP_LEN>;

// Value `k` (a PC_* offset from PC_UREF on) of the current piece's expansion.
fn pcx(k: u32) -> REAL {
    return pexpansion[k - PC_UREF];
}

// The current input piece starts at `pc` in the case record.
fn set_piece(pc: u32) {
    DS_ONE = prm(IN_DS_ONE);
    pexp = prm(pc + PC_EXPANDED) != REAL(0.0);
    for (var k = 0u; k < PC_EXP_LEN; k = k + 1u) {
        pexpansion[k] = prm(pc + PC_UREF + k);
    }
}

// Whether the current piece's differences come from its expansion.
fn piece_expanded() -> bool {
    return pexp;
}

// Scaled P_i(x) - u_ref of actuator i in f32, Horner in x - x0_i (Robot::p).
fn pressure_rel(i: u32, x: REAL) -> REAL {
    let e = x - pcx(PC_X0 + i);
    var acc = REAL(0.0);
    for (var n = i32(NC) - 1; n >= 0; n = n - 1) {
        acc = (acc + pcx(PC_DH + i * NC + u32(n))) * e;
    }
    return acc;
}

fn diffs(u: REAL, y: array<REAL, N_SEG>) -> array<REAL, N_SEG> {
    var d: array<REAL, N_SEG>;
    let uref = pcx(PC_UREF);
    if (!pexp) {
        var up = u - uref;
        for (var i = 0u; i < N_SEG; i = i + 1u) {
            let p = pressure_rel(i, y[i]);
            d[i] = up - p;
            up = p;
        }
        return d;
    }
    var up = two_sum(u, -uref);
    for (var i = 0u; i < N_SEG; i = i + 1u) {
        let e = two_sum(y[i], -pcx(PC_X0 + i));
        // s: the f32 Horner value; r: the Horner sum of its rounding errors.
        let top = i * NC + NC - 1u;
        var s = pcx(PC_DH + top);
        var r = pcx(PC_DL + top);
        for (var n = i32(NC) - 2; n >= 0; n = n - 1) {
            let k = i * NC + u32(n);
            let p = two_prod(s, e.x);
            let q = two_sum(p.x, pcx(PC_DH + k));
            r = r * e.x + (((p.y + q.y) * DS_ONE + pcx(PC_DL + k)) * DS_ONE + s * e.y) * DS_ONE;
            s = q.x;
        }
        let p = two_prod(s, e.x);
        let acc = fast_two_sum(p.x, p.y + (r * e.x + s * e.y) * DS_ONE);
        d[i] = ds_add(up, -acc).x;
        up = acc;
    }
    return d;
}

// The differences where the Jacobian has the f32 pressures `p` of p_dp: formed again in
// double-f32 (Robot::rhs_jac takes them from Robot::diffs too), except on a piece without an
// expansion, where they are the plain f32 ones.
fn diffs_with(u: REAL, y: array<REAL, N_SEG>, p: array<REAL, N_SEG>) -> array<REAL, N_SEG> {
    if (pexp) {
        return diffs(u, y);
    }
    var d: array<REAL, N_SEG>;
    var up = u - pcx(PC_UREF);
    for (var i = 0u; i < N_SEG; i = i + 1u) {
        d[i] = up - p[i];
        up = p[i];
    }
    return d;
}

// P (relative to u_ref) and dP/dx of actuator i in f32 from the expansion (Robot::p_dp).
fn p_dp(i: u32, x: REAL) -> vec2<REAL> {
    let e = x - pcx(PC_X0 + i);
    var q = REAL(0.0);
    var dq = REAL(0.0);
    for (var n = i32(NC) - 1; n >= 0; n = n - 1) {
        dq = dq * e + q;
        q = q * e + pcx(PC_DH + i * NC + u32(n));
    }
    return vec2<REAL>(e * q, q + e * dq);
}
