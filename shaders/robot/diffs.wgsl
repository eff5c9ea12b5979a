// The pressure differences across the valves (seed 000 eq. 21: d_1 = u - P_1(x_1),
// d_i = P_{i-1}(x_{i-1}) - P_i(x_i)), plain form: each pressure is the accumulator's
// polynomial (eq. 3) in the kernel's precision, and the differences are taken in it
// (model::robot::Robot::diffs without an expansion). Every batch but f32 on the pure sqrt law
// uses this file; diffs_wide.wgsl is its counterpart there, with the same functions.

// The current input piece starts at `pc` in the case record (unused here: the plain form
// needs nothing of the piece).
fn set_piece(pc: u32) {
}

// Whether the current piece's differences come from its expansion (never here).
fn piece_expanded() -> bool {
    return false;
}

fn diffs(u: REAL, y: array<REAL, N_SEG>) -> array<REAL, N_SEG> {
    var d: array<REAL, N_SEG>;
    var up = u;
    for (var i = 0u; i < N_SEG; i = i + 1u) {
        let p = pressure(i, y[i]);
        d[i] = up - p;
        up = p;
    }
    return d;
}

// The differences from pressures `p` already evaluated by p_dp (the Jacobian has them).
fn diffs_with(u: REAL, y: array<REAL, N_SEG>, p: array<REAL, N_SEG>) -> array<REAL, N_SEG> {
    var d: array<REAL, N_SEG>;
    var up = u;
    for (var i = 0u; i < N_SEG; i = i + 1u) {
        d[i] = up - p[i];
        up = p[i];
    }
    return d;
}

// P and dP/dx of actuator i (model::robot::Robot::p_dp).
fn p_dp(i: u32, x: REAL) -> vec2<REAL> {
    var q = REAL(0.0);
    var dq = REAL(0.0);
    for (var n = i32(NC) - 1; n >= 0; n = n - 1) {
        dq = dq * x + q;
        q = q * x + mdl(IN_C + i * NC + u32(n));
    }
    return vec2<REAL>(x * q, q + x * dq);
}
