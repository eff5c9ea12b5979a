// Shared model functions of the robot kernels (seed 000 eq. 3 and 7), prepended to each
// kernel by src/backend/gpu.rs. The kernel defines prm(k) (its k-th parameter), N, NC, P_PT
// and LAW; only + - * / sqrt are used.

// Orifice law phi(dP) (scaled pressures): sqrt law, piecewise laminar or smooth.
fn phi(d: REAL) -> REAL {
    let pt = prm(P_PT);
    let ad = abs(d);
    if (LAWu == 2u) {
        return d / sqrt(sqrt(d * d + pt * pt));
    }
    if (LAWu == 1u && ad < pt) {
        return d * prm(P_PT + 1u);
    }
    let r = sqrt(ad);
    return select(r, -r, d < REAL(0.0));
}

// Accumulator pressure of actuator i (eq. 3, Horner form, scaled coefficients).
fn pressure(i: u32, x: REAL) -> REAL {
    var acc = REAL(0.0);
    for (var n = i32(NC) - 1; n >= 0; n = n - 1) {
        acc = (acc + prm(2u * N + i * NC + u32(n))) * x;
    }
    return acc;
}
