// Shared model functions of the robot kernels (seed 000 eq. 3 and 7), appended to each robot
// kernel by src/models/robot/gpu.rs. The prelude declares REAL, N_SEG, NC (polynomial order)
// and the per-case input layout IN_*; the kernel defines prm(k) (its k-th input value), mdl(k)
// (the k-th value of the record's model block, IN_A to IN_MODEL_LEN) and N.
// LAW (0 sqrt, 1 piecewise laminar, 2 smooth) is a pipeline override. Only + - * / sqrt are
// used (f64 transcendentals are unreliable on some drivers).

override LAW: u32;

// Orifice law phi(dP) (scaled pressures): sqrt law, piecewise laminar or smooth.
fn phi(d: REAL) -> REAL {
    let pt = mdl(IN_PT);
    let ad = abs(d);
    if (LAW == 2u) {
        return d / sqrt(sqrt(d * d + pt * pt));
    }
    if (LAW == 1u && ad < pt) {
        return d * mdl(IN_PT_ISQRT);
    }
    let r = sqrt(ad);
    return select(r, -r, d < REAL(0.0));
}

// Accumulator pressure of actuator i (eq. 3, Horner form, scaled coefficients).
fn pressure(i: u32, x: REAL) -> REAL {
    var acc = REAL(0.0);
    for (var n = i32(NC) - 1; n >= 0; n = n - 1) {
        acc = (acc + mdl(IN_C + i * NC + u32(n))) * x;
    }
    return acc;
}

// Dense output of one step at theta in [0, 1] (method::Dense::comp): cubic Hermite when
// r4 = 0, Shampine's quartic for DOPRI5.
fn herm(r0: REAL, r1: REAL, r2: REAL, r3: REAL, r4: REAL, th: REAL) -> REAL {
    return r0 + th * (r1 + (REAL(1.0) - th) * (r2 + th * (r3 + (REAL(1.0) - th) * r4)));
}

// First crossing in (0, 1] of the dense output through `level` in direction `dir`, by
// Anderson-Bjorck regula falsi to `tol` (method::Dense::crossing); < 0: none.
fn crossing(r0: REAL, r1: REAL, r2: REAL, r3: REAL, r4: REAL, level: REAL, dir: REAL, tol: REAL) -> REAL {
    var a = REAL(0.0);
    var b = REAL(1.0);
    var ga = dir * (herm(r0, r1, r2, r3, r4, a) - level);
    var gb = dir * (herm(r0, r1, r2, r3, r4, b) - level);
    if (!(ga < REAL(0.0) && gb >= REAL(0.0))) {
        return REAL(-1.0);
    }
    if (gb == REAL(0.0)) {
        return b;
    }
    for (var it = 0; it < 100; it = it + 1) {
        var m = (a * gb - b * ga) / (gb - ga);
        if (!(m > a && m < b)) {
            m = (a + b) * REAL(0.5);
        }
        let gm = dir * (herm(r0, r1, r2, r3, r4, m) - level);
        if (gm == REAL(0.0)) {
            return m;
        }
        if (gm < REAL(0.0)) {
            let k = REAL(1.0) - gm / ga;
            gb = select(gb * REAL(0.5), gb * k, k > REAL(0.0));
            a = m;
            ga = gm;
        } else {
            let k = REAL(1.0) - gm / gb;
            ga = select(ga * REAL(0.5), ga * k, k > REAL(0.0));
            b = m;
            gb = gm;
        }
        if (b - a <= tol * (REAL(1.0) + b)) {
            break;
        }
    }
    return b;
}
