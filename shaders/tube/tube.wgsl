// Seed 002's fibre-wound tube (Rivlin inflation, extension and torsion of an incompressible
// Yeoh tube with a taut fibre), one invocation per case, f32 or f64. The same algorithm,
// operation for operation, as the CPU reference src/models/tube/equations.rs (Potential::eval,
// newton, solve): second-order dual numbers in two unknowns, Gauss-Legendre over the wall,
// pressure continuation with a tangent predictor and a Newton corrector. src/models/tube/gpu.rs
// writes the prelude: REAL, U_ROUND, MAX_REAL, QUADRATURE, NEWTON_MAX, BACKTRACK_MAX,
// MAX_ATTEMPTS, MIN_STEP, CORRECTOR_RATIO, LIMIT_EIGEN_RATIO, TOL_ULPS, STEP_FLOOR and the layouts REC (one
// nondimensional case: B^2, B^2 - A^2, A^2, Yeoh k1..k3, mode, cos and sin of the fibre angle
// from the axis, P / C10, the wall's midpoint and half-width, A) and OUT (status, a, lz, b,
// the twist of a right-handed fibre, lz - 1, b - B, residual, iterations). The rule binding holds the
// Gauss-Legendre nodes then weights on [-1, 1]. Only + - * / sqrt are used.
// Modes: 0 bare, 1 helix, 2 hoop, 3 balanced. Statuses: 0 ok, 1 no solution, 2 limit point,
// 3 fibre slack.

@group(0) @binding(0) var<storage, read> rec: array<REAL>;
@group(0) @binding(1) var<storage, read> rule: array<REAL>;
@group(0) @binding(2) var<storage, read_write> outv: array<REAL>;

// f(x0, x1) with its gradient (g0, g1) and Hessian (h0 = f_00, h1 = f_01, h2 = f_11).
struct D { v: REAL, g0: REAL, g1: REAL, h0: REAL, h1: REAL, h2: REAL };

fn dc(v: REAL) -> D {
    let z = REAL(0.0);
    return D(v, z, z, z, z, z);
}

fn dvar(v: REAL, i: u32) -> D {
    let z = REAL(0.0);
    if (i == 0u) {
        return D(v, REAL(1.0), z, z, z, z);
    }
    return D(v, z, REAL(1.0), z, z, z);
}

fn dchain(a: D, f: REAL, d1: REAL, d2: REAL) -> D {
    return D(f, d1 * a.g0, d1 * a.g1, d1 * a.h0 + d2 * a.g0 * a.g0, d1 * a.h1 + d2 * a.g0 * a.g1, d1 * a.h2 + d2 * a.g1 * a.g1);
}

fn dsqrt(a: D) -> D {
    let s = sqrt(a.v);
    let two = REAL(2.0);
    return dchain(a, s, REAL(1.0) / (two * s), -REAL(1.0) / (two * two * s * a.v));
}

fn drecip(a: D) -> D {
    let r = REAL(1.0) / a.v;
    return dchain(a, r, -r * r, REAL(2.0) * r * r * r);
}

fn dscale(a: D, k: REAL) -> D {
    return D(a.v * k, a.g0 * k, a.g1 * k, a.h0 * k, a.h1 * k, a.h2 * k);
}

fn dadd(a: D, b: D) -> D {
    return D(a.v + b.v, a.g0 + b.g0, a.g1 + b.g1, a.h0 + b.h0, a.h1 + b.h1, a.h2 + b.h2);
}

fn dsub(a: D, b: D) -> D {
    return D(a.v - b.v, a.g0 - b.g0, a.g1 - b.g1, a.h0 - b.h0, a.h1 - b.h1, a.h2 - b.h2);
}

fn dmul(a: D, b: D) -> D {
    let two = REAL(2.0);
    return D(
        a.v * b.v,
        a.v * b.g0 + b.v * a.g0,
        a.v * b.g1 + b.v * a.g1,
        a.v * b.h0 + b.v * a.h0 + two * a.g0 * b.g0,
        a.v * b.h1 + b.v * a.h1 + a.g0 * b.g1 + a.g1 * b.g0,
        a.v * b.h2 + b.v * a.h2 + two * a.g1 * b.g1,
    );
}

// One case, as REC holds it.
struct Pot { a0: REAL, b02: REAL, wall: REAL, a02: REAL, k1: REAL, k2: REAL, k3: REAL, mode: u32, c: REAL, s: REAL, mid: REAL, half: REAL };

// The elastic energy e and the volume term v (Pi = e - p v); ok = false where the deformed
// state is not real.
struct En { ok: bool, e: D, v: D };

fn fail_en() -> En {
    return En(false, dc(REAL(0.0)), dc(REAL(0.0)));
}

fn pi_of(en: En, p: REAL) -> D {
    return dsub(en.e, dscale(en.v, p));
}

fn is_finite(x: REAL) -> bool {
    return abs(x) <= MAX_REAL;
}

fn unknowns(mode: u32) -> u32 {
    if (mode <= 1u) {
        return 2u;
    }
    return 1u;
}

// The unknowns are displacements (u, e): a = A + u, lz = 1 + e (bare, helix) or (e) (hoop,
// balanced); strains are formed without subtracting numbers near 1 (equations.rs, Potential).
fn energy(P: Pot, mode: u32, x0: REAL, x1: REAL) -> En {
    let z = REAL(0.0);
    let one = dc(REAL(1.0));
    var e = dvar(x0, 0u);
    if (mode <= 1u) {
        e = dvar(x1, 1u);
    }
    let lz = dadd(one, e);
    if (lz.v <= z) {
        return fail_en();
    }
    let inv_lz = drecip(lz);
    let e2 = dmul(e, dadd(e, dc(REAL(2.0))));
    let e1 = dmul(e, inv_lz);
    let cc = P.c * P.c;
    var d0: D;
    if (mode <= 1u) {
        let u = dvar(x0, 0u);
        d0 = dmul(u, dadd(u, dc(P.a0 + P.a0)));
    } else if (mode == 2u) {
        d0 = dscale(e1, P.wall);
    } else {
        let q = dsub(one, dscale(dmul(lz, lz), cc));
        if (q.v <= z) {
            return fail_en();
        }
        d0 = dsub(dscale(e1, P.wall), dscale(e2, P.b02 * cc / (P.s * P.s)));
    }
    let a2 = dadd(d0, dc(P.a02));
    if (a2.v <= z) {
        return fail_en();
    }
    let db2 = dsub(d0, dscale(e1, P.wall));
    var psi2 = dc(z);
    if (mode == 1u) {
        let q = dsub(one, dscale(dmul(lz, lz), cc));
        let b2 = dadd(db2, dc(P.b02));
        if (q.v <= z || b2.v <= z) {
            return fail_en();
        }
        let b = dsqrt(b2);
        let inv_b0 = REAL(1.0) / sqrt(P.b02);
        let num = dadd(dscale(e2, cc), dscale(db2, P.s * P.s / P.b02));
        let den = dmul(dadd(dsqrt(q), dscale(b, P.s * inv_b0)), dscale(b, P.c));
        let psi = dmul(num, drecip(den));
        psi2 = dmul(psi, psi);
    }
    // (R^2 e2 + lz^2 d) / (r^2 lz^2) = (R^2 e2 / lz^2 + d) / r^2.
    let e2_lz2 = dmul(e2, drecip(dmul(lz, lz)));
    var en = dc(z);
    for (var i = 0u; i < QUADRATURE; i = i + 1u) {
        let rr = P.mid + P.half * rule[i];
        let rw = rr * P.half * rule[QUADRATURE + i];
        let rr2 = rr * rr;
        let d = dsub(d0, dscale(e1, rr2 - P.a02));
        let r2 = dadd(d, dc(rr2));
        if (r2.v <= z) {
            return fail_en();
        }
        var j = dsub(dadd(dscale(d, REAL(1.0) / rr2), e2), dmul(dadd(dscale(e2_lz2, rr2), d), drecip(r2)));
        if (mode == 1u) {
            j = dadd(j, dmul(r2, psi2));
        }
        let w = dmul(j, dadd(dc(P.k1), dmul(j, dadd(dc(P.k2), dscale(j, P.k3)))));
        en = dadd(en, dscale(w, rw));
    }
    return En(true, en, dscale(dmul(a2, lz), REAL(0.5)));
}

fn twist_stiffness(P: Pot, d0: REAL, e: REAL, psi2: REAL) -> REAL {
    let lz = REAL(1.0) + e;
    let e2 = e * (e + REAL(2.0));
    let e1 = e / lz;
    var sum = REAL(0.0);
    for (var i = 0u; i < QUADRATURE; i = i + 1u) {
        let rr = P.mid + P.half * rule[i];
        let rw = rr * P.half * rule[QUADRATURE + i];
        let rr2 = rr * rr;
        let d = d0 - e1 * (rr2 - P.a02);
        let r2 = d + rr2;
        let j = d / rr2 + e2 - (e2 * rr2 + lz * lz * d) / (r2 * lz * lz) + r2 * psi2;
        let dw = P.k1 + j * (REAL(2.0) * P.k2 + REAL(3.0) * P.k3 * j);
        sum = sum + dw * r2 * rw;
    }
    return sum;
}

fn min_eigen(h: D, m: u32) -> REAL {
    if (m == 1u) {
        return h.h0;
    }
    let mean = (h.h0 + h.h2) * REAL(0.5);
    let d = (h.h0 - h.h2) * REAL(0.5);
    return mean - sqrt(d * d + h.h1 * h.h1);
}

// -H^-1 g of f; ok = false when H is singular or not finite.
struct Step { ok: bool, d0: REAL, d1: REAL };

fn newton_step(g0: REAL, g1: REAL, f: D, m: u32) -> Step {
    let z = REAL(0.0);
    if (m == 2u) {
        let det = f.h0 * f.h2 - f.h1 * f.h1;
        if (det == z || !is_finite(det)) {
            return Step(false, z, z);
        }
        return Step(true, -(f.h2 * g0 - f.h1 * g1) / det, -(f.h0 * g1 - f.h1 * g0) / det);
    }
    if (f.h0 == z || !is_finite(f.h0)) {
        return Step(false, z, z);
    }
    return Step(true, -g0 / f.h0, z);
}

// The largest |step_k| / (|x_k| + floor).
fn step_size(st: Step, x0: REAL, x1: REAL, m: u32, f: REAL) -> REAL {
    let s0 = abs(st.d0) / (abs(x0) + f);
    if (m == 2u) {
        return max(s0, abs(st.d1) / (abs(x1) + f));
    }
    return s0;
}

struct Nr { ok: bool, x0: REAL, x1: REAL, en: En, it: u32 };

fn newton(P: Pot, m: u32, x0_in: REAL, x1_in: REAL, p: REAL) -> Nr {
    let one = REAL(1.0);
    let tol = TOL_ULPS * U_ROUND;
    var x0 = x0_in;
    var x1 = x1_in;
    var en = energy(P, P.mode, x0, x1);
    if (!en.ok) {
        return Nr(false, x0, x1, en, 0u);
    }
    var last = MAX_REAL;
    let floor = STEP_FLOOR;
    for (var it = 1u; it <= NEWTON_MAX; it = it + 1u) {
        let f = pi_of(en, p);
        let st = newton_step(f.g0, f.g1, f, m);
        if (!st.ok) {
            return Nr(false, x0, x1, en, it);
        }
        let size = step_size(st, x0, x1, m, floor);
        let quadratic = it > 1u && size < REAL(0.25) * last && size * size * size <= REAL(4.0) * U_ROUND * last * last;
        if (size <= REAL(4.0) * U_ROUND || quadratic || (size <= tol && size > REAL(0.25) * last)) {
            let y0 = x0 + st.d0;
            let y1 = x1 + st.d1;
            let ey = energy(P, P.mode, y0, y1);
            if (ey.ok) {
                return Nr(true, y0, y1, ey, it);
            }
            return Nr(true, x0, x1, en, it);
        }
        last = size;
        let gn = f.g0 * f.g0 + f.g1 * f.g1;
        var t = one;
        var found = false;
        for (var k = 0u; k < BACKTRACK_MAX; k = k + 1u) {
            let y0 = x0 + t * st.d0;
            let y1 = x1 + t * st.d1;
            let ey = energy(P, P.mode, y0, y1);
            if (ey.ok) {
                let fy = pi_of(ey, p);
                if (fy.g0 * fy.g0 + fy.g1 * fy.g1 < gn || fy.v < f.v) {
                    x0 = y0;
                    x1 = y1;
                    en = ey;
                    found = true;
                    break;
                }
            }
            t = t * REAL(0.5);
        }
        if (!found) {
            return Nr(false, x0, x1, en, it);
        }
    }
    return Nr(false, x0, x1, en, NEWTON_MAX);
}

// |dPi/da| A and |dPi/dlz| against C10 A^2.
fn residual_of(f: D, m: u32, P: Pot, inner: REAL) -> REAL {
    var r = abs(f.g0);
    if (m == 2u) {
        r = max(abs(f.g0) * inner, abs(f.g1));
    }
    return r / (P.k1 * inner * inner);
}

fn norm2(d0: REAL, d1: REAL, inv_a0: REAL, m: u32) -> REAL {
    if (m == 2u) {
        return max(abs(d0 * inv_a0), abs(d1));
    }
    return abs(d0);
}

fn write_out(o: u32, status: u32, a: REAL, lz: REAL, b: REAL, psi: REAL, strain: REAL, expansion: REAL, residual: REAL, iterations: u32) {
    outv[o + OUT_STATUS] = REAL(status);
    outv[o + OUT_A] = a;
    outv[o + OUT_LZ] = lz;
    outv[o + OUT_B] = b;
    outv[o + OUT_PSI] = psi;
    outv[o + OUT_STRAIN] = strain;
    outv[o + OUT_EXPANSION] = expansion;
    outv[o + OUT_RESIDUAL] = residual;
    outv[o + OUT_ITERATIONS] = REAL(iterations);
}

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let n = arrayLength(&outv) / OUT_STRIDE;
    if (gid.x >= n) {
        return;
    }
    let r = gid.x * REC_STRIDE;
    let o = gid.x * OUT_STRIDE;
    let P = Pot(rec[r + REC_INNER], rec[r + REC_B02], rec[r + REC_WALL], rec[r + REC_A02], rec[r + REC_K1], rec[r + REC_K2], rec[r + REC_K3], u32(rec[r + REC_MODE]), rec[r + REC_C], rec[r + REC_S], rec[r + REC_MID], rec[r + REC_HALF]);
    let inner = rec[r + REC_INNER];
    let pt = rec[r + REC_P];
    let z = REAL(0.0);
    let one = REAL(1.0);
    let tol = TOL_ULPS * U_ROUND;
    let m = unknowns(P.mode);
    var x0 = z;
    var x1 = z;
    var en = energy(P, P.mode, x0, x1);
    if (!en.ok) {
        write_out(o, 1u, z, z, z, z, z, z, z, 0u);
        return;
    }
    if (pt == z) {
        // No load: the reference state, exactly.
        write_out(o, 0u, inner, one, sqrt(P.b02), z, z, z, residual_of(en.e, m, P, inner), 0u);
        return;
    }
    let eig0 = min_eigen(en.e, m);
    if (!(eig0 > z)) {
        write_out(o, 1u, z, z, z, z, z, z, z, 0u);
        return;
    }
    let inv_a0 = one / inner;
    var s = z;
    var h = one;
    var attempts = 0u;
    var iterations = 0u;
    while (s < one && attempts < MAX_ATTEMPTS && h >= MIN_STEP) {
        attempts = attempts + 1u;
        var s1 = one;
        if (s + h < one) {
            s1 = s + h;
        }
        let dp = (s1 - s) * pt;
        let f = pi_of(en, s * pt);
        let tg = newton_step(en.v.g0, en.v.g1, f, m);
        var t0 = z;
        var t1 = z;
        if (tg.ok) {
            t0 = -tg.d0;
            t1 = -tg.d1;
        }
        let p0 = x0 + dp * t0;
        let p1 = x1 + dp * t1;
        let nr = newton(P, m, p0, p1, s1 * pt);
        iterations = iterations + nr.it;
        var accepted = false;
        if (nr.ok) {
            let stable = min_eigen(pi_of(nr.en, s1 * pt), m) > z;
            let close = norm2(nr.x0 - p0, nr.x1 - p1, inv_a0, m) <= CORRECTOR_RATIO * norm2(dp * t0, dp * t1, inv_a0, m) + tol;
            accepted = stable && close;
        }
        if (accepted) {
            x0 = nr.x0;
            x1 = nr.x1;
            en = nr.en;
            s = s1;
            h = h + h;
        } else {
            h = h * REAL(0.5);
        }
    }
    if (s < one) {
        let eig = min_eigen(pi_of(en, s * pt), m);
        var status = 1u;
        if (eig < LIMIT_EIGEN_RATIO * eig0) {
            status = 2u;
        }
        write_out(o, status, z, z, z, z, z, z, z, iterations);
        return;
    }
    let residual = residual_of(pi_of(en, pt), m, P, inner);
    var e = x0;
    if (m == 2u) {
        e = x1;
    }
    let lz = one + e;
    let e1 = e / lz;
    let e2 = e * (e + REAL(2.0));
    let cc = P.c * P.c;
    var d0 = z;
    if (P.mode <= 1u) {
        d0 = x0 * (x0 + P.a0 + P.a0);
    } else if (P.mode == 2u) {
        d0 = P.wall * e1;
    } else {
        d0 = P.wall * e1 - P.b02 * cc / (P.s * P.s) * e2;
    }
    let db2 = d0 - P.wall * e1;
    let b0 = sqrt(P.b02);
    let b = sqrt(P.b02 + db2);
    let a = sqrt(P.a02 + d0);
    var psi = z;
    var mu = z;
    if (P.mode == 1u) {
        let q = sqrt(one - lz * lz * cc);
        psi = -(cc * e2 + P.s * P.s * db2 / P.b02) / ((q + b * P.s / b0) * b * P.c);
        let j = twist_stiffness(P, d0, e, psi * psi);
        mu = -psi * j / (q * b * P.c);
    } else if (P.mode >= 2u) {
        let u = d0 / (a + P.a0);
        let eb = energy(P, 0u, u, e);
        if (!eb.ok) {
            write_out(o, 1u, z, z, z, z, z, z, z, iterations);
            return;
        }
        let da = pi_of(eb, pt).g0;
        if (P.mode == 2u) {
            mu = -da / (REAL(2.0) * a);
        } else {
            mu = -da * P.b02 / (REAL(2.0) * a * P.s * P.s);
        }
    }
    let slack_tol = tol * (one + abs(pt) / P.k1);
    var status = 0u;
    if (!is_finite(mu)) {
        status = 1u;
    } else if (mu < -slack_tol) {
        status = 3u;
    }
    write_out(o, status, a, lz, b, psi, e, db2 / (b + b0), residual, iterations);
}
