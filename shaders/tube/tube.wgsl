// Seed 002's fibre-wound tube (Rivlin inflation, extension and torsion of an incompressible
// Yeoh tube with a taut fibre), one invocation per case, f32 or f64. The same algorithm,
// operation for operation, as the CPU reference src/models/tube/equations.rs (Potential::eval,
// newton, solve_rule): second-order dual numbers in two unknowns, Gauss-Legendre on panels of
// equal steps in ln R over the wall, pressure continuation with a tangent predictor and a
// Newton corrector, the quadrature check at the solution. src/models/tube/gpu.rs writes the
// prelude: REAL, U_ROUND, MAX_REAL, QUADRATURE, NEWTON_MAX, BACKTRACK_MAX, MAX_ATTEMPTS,
// MIN_STEP, CORRECTOR_RATIO, LIMIT_EIGEN_RATIO, TOL_ULPS, STEP_FLOOR, QUAD_TOL, QUAD_FLOOR,
// ROUNDING_WALL_FACTOR and
// the layouts REC (one nondimensional case: B^2, B^2 - A^2, A^2, Yeoh k1..k3, mode, cos and
// sin of the fibre angle from the axis, P / C10, the wall rule's panels, ratio, mid and half
// and its check rule's ratio, mid and half, A) and OUT (status, a, lz, b, the twist of a
// right-handed fibre, lz - 1, b - B, residual, quadrature error estimate, iterations). The
// rule binding holds the Gauss-Legendre nodes then weights on [-1, 1]. Only + - * / sqrt are
// used. Modes: 0 bare, 1 helix, 2 hoop, 3 balanced (4: the helix off its constraint, for
// the fibre's multiplier). Statuses: 0 ok, 1 no solution, 2 limit point, 3 fibre slack,
// 5 inaccurate (quadrature).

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

// One case, as REC holds it; wfix is the helix's w in mode 4 (the helix off its constraint).
struct Pot { a0: REAL, b02: REAL, wall: REAL, a02: REAL, k1: REAL, k2: REAL, k3: REAL, mode: u32, c: REAL, s: REAL, wfix: REAL };

// A wall rule (equations.rs, WallRule): `panels` panels [A rho^k, A rho^(k+1)], each with the
// QUADRATURE-point rule of the binding: R = lo (mid + half x_i), weight R lo half w_i.
struct Rule { panels: u32, ratio: REAL, mid: REAL, half: REAL };

// The elastic energy e and the volume term v (Pi = e - p v); ok = false where the deformed
// state is not real.
// d0 = a^2 - A^2 and db2 = b^2 - B^2 for the error estimate of the radii.
struct En { ok: bool, e: D, v: D, d0: D, db2: D };

fn fail_en() -> En {
    return En(false, dc(REAL(0.0)), dc(REAL(0.0)), dc(REAL(0.0)), dc(REAL(0.0)));
}

fn pi_of(en: En, p: REAL) -> D {
    return dsub(en.e, dscale(en.v, p));
}

fn is_finite(x: REAL) -> bool {
    return abs(x) <= MAX_REAL;
}

fn unknowns(mode: u32) -> u32 {
    if (mode <= 1u || mode == 4u) {
        return 2u;
    }
    return 1u;
}

// The unknowns are displacements: (u, e) with a = A + u, lz = 1 + e (bare), (w, e) (helix:
// (X, Y) = (b / B, b psi) moved along the constraint's line), (e) (hoop, balanced); strains
// are formed without subtracting numbers near 1 (equations.rs, Potential).
fn energy(P: Pot, Q: Rule, mode: u32, x0: REAL, x1: REAL) -> En {
    let z = REAL(0.0);
    let one = dc(REAL(1.0));
    let two = dc(REAL(2.0));
    var e = dvar(x0, 0u);
    if (unknowns(mode) == 2u) {
        e = dvar(x1, 1u);
    }
    let lz = dadd(one, e);
    if (lz.v <= z) {
        return fail_en();
    }
    let inv_lz = drecip(lz);
    let e2 = dmul(e, dadd(e, two));
    let e1 = dmul(e, inv_lz);
    let cc = P.c * P.c;
    var d0: D;
    var psi2 = dc(z);
    let helix = mode == 1u || mode == 4u;
    if (mode == 0u) {
        let u = dvar(x0, 0u);
        d0 = dmul(u, dadd(u, dc(P.a0 + P.a0)));
    } else if (helix) {
        let q = dsub(one, dscale(dmul(lz, lz), cc));
        if (q.v <= z) {
            return fail_en();
        }
        let k = dmul(e2, drecip(dadd(dsqrt(q), dc(P.s))));
        var w = dvar(x0, 0u);
        var nu = dc(z);
        if (mode == 4u) {
            w = dc(P.wfix);
            nu = dvar(x0, 0u);
        }
        let dx = dsub(dsub(dscale(nu, P.s), dscale(k, P.s * cc)), dscale(w, P.c));
        let y = dadd(dsub(dscale(nu, P.c), dscale(k, cc * P.c)), dscale(w, P.s));
        let xx = dadd(one, dx);
        if (xx.v <= z) {
            return fail_en();
        }
        let yx = dmul(y, drecip(xx));
        psi2 = dscale(dmul(yx, yx), REAL(1.0) / P.b02);
        d0 = dadd(dscale(dmul(dx, dadd(dx, two)), P.b02), dscale(e1, P.wall));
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
    // (R^2 e2 + lz^2 d) / (r^2 lz^2) = (R^2 e2 / lz^2 + d) / r^2.
    let e2_lz2 = dmul(e2, drecip(dmul(lz, lz)));
    var en = dc(z);
    var lo = P.a0;
    for (var k = 0u; k < Q.panels; k = k + 1u) {
        let half = lo * Q.half;
        for (var i = 0u; i < QUADRATURE; i = i + 1u) {
            let rr = lo * Q.mid + half * rule[i];
            let rw = rr * half * rule[QUADRATURE + i];
            let rr2 = rr * rr;
            let d = dsub(d0, dscale(e1, rr2 - P.a02));
            let r2 = dadd(d, dc(rr2));
            if (r2.v <= z) {
                return fail_en();
            }
            var j = dsub(dadd(dscale(d, REAL(1.0) / rr2), e2), dmul(dadd(dscale(e2_lz2, rr2), d), drecip(r2)));
            if (helix) {
                j = dadd(j, dmul(r2, psi2));
            }
            let w = dmul(j, dadd(dc(P.k1), dmul(j, dadd(dc(P.k2), dscale(j, P.k3)))));
            en = dadd(en, dscale(w, rw));
        }
        lo = lo * Q.ratio;
    }
    return En(true, en, dscale(dmul(a2, lz), REAL(0.5)), d0, dsub(d0, dscale(e1, P.wall)));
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

fn newton(P: Pot, Q: Rule, m: u32, x0_in: REAL, x1_in: REAL, p: REAL) -> Nr {
    let one = REAL(1.0);
    let tol = TOL_ULPS * U_ROUND;
    var x0 = x0_in;
    var x1 = x1_in;
    var en = energy(P, Q, P.mode, x0, x1);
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
            let ey = energy(P, Q, P.mode, y0, y1);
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
            let ey = energy(P, Q, P.mode, y0, y1);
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

// |dPi/da| A (bare; |dPi/dw| for a helix) and |dPi/dlz| against C10 A^2.
fn residual_of(f: D, m: u32, P: Pot, inner: REAL, u_scale: REAL) -> REAL {
    var r = abs(f.g0);
    if (m == 2u) {
        r = max(abs(f.g0) * u_scale, abs(f.g1));
    }
    return r / (P.k1 * inner * inner);
}

fn norm2(d0: REAL, d1: REAL, inv_u: REAL, m: u32) -> REAL {
    if (m == 2u) {
        return max(abs(d0 * inv_u), abs(d1));
    }
    return abs(d0);
}

// equations.rs, quadrature_error: max |dx_k| / max(|x_k|, f) (x_0 in units of u_scale).
fn quadrature_error(x0: REAL, x1: REAL, d0: REAL, d1: REAL, m: u32, u_scale: REAL, p: REAL, k1: REAL) -> REAL {
    let f = max(abs(p) / k1, QUAD_FLOOR);
    let r0 = abs(d0) / (max(abs(x0 / u_scale), f) * u_scale);
    if (m == 2u) {
        return max(r0, abs(d1) / max(abs(x1), f));
    }
    return r0;
}

fn write_out(o: u32, status: u32, a: REAL, lz: REAL, b: REAL, psi: REAL, strain: REAL, expansion: REAL, residual: REAL, quad: REAL, iterations: u32) {
    outv[o + OUT_STATUS] = REAL(status);
    outv[o + OUT_A] = a;
    outv[o + OUT_LZ] = lz;
    outv[o + OUT_B] = b;
    outv[o + OUT_PSI] = psi;
    outv[o + OUT_STRAIN] = strain;
    outv[o + OUT_EXPANSION] = expansion;
    outv[o + OUT_RESIDUAL] = residual;
    outv[o + OUT_QUADRATURE_ERROR] = quad;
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
    let z = REAL(0.0);
    let one = REAL(1.0);
    var P = Pot(rec[r + REC_INNER], rec[r + REC_B02], rec[r + REC_WALL], rec[r + REC_A02], rec[r + REC_K1], rec[r + REC_K2], rec[r + REC_K3], u32(rec[r + REC_MODE]), rec[r + REC_C], rec[r + REC_S], z);
    let panels = u32(rec[r + REC_PANELS]);
    let Q = Rule(panels, rec[r + REC_RATIO], rec[r + REC_MID], rec[r + REC_HALF]);
    let QC = Rule(2u * panels, rec[r + REC_CHECK_RATIO], rec[r + REC_CHECK_MID], rec[r + REC_CHECK_HALF]);
    let inner = rec[r + REC_INNER];
    let pt = rec[r + REC_P];
    let tol = TOL_ULPS * U_ROUND;
    let m = unknowns(P.mode);
    var u_scale = one;
    if (P.mode == 0u) {
        u_scale = inner;
    }
    var x0 = z;
    var x1 = z;
    var en = energy(P, Q, P.mode, x0, x1);
    if (!en.ok) {
        write_out(o, 1u, z, z, z, z, z, z, z, z, 0u);
        return;
    }
    if (pt == z) {
        // No load: the reference state, exactly.
        write_out(o, 0u, inner, one, sqrt(P.b02), z, z, z, residual_of(en.e, m, P, inner, u_scale), z, 0u);
        return;
    }
    let eig0 = min_eigen(en.e, m);
    if (!(eig0 > z)) {
        write_out(o, 1u, z, z, z, z, z, z, z, z, 0u);
        return;
    }
    let inv_u = one / u_scale;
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
        let nr = newton(P, Q, m, p0, p1, s1 * pt);
        iterations = iterations + nr.it;
        var accepted = false;
        if (nr.ok) {
            let stable = min_eigen(pi_of(nr.en, s1 * pt), m) > z;
            let close = norm2(nr.x0 - p0, nr.x1 - p1, inv_u, m) <= CORRECTOR_RATIO * norm2(dp * t0, dp * t1, inv_u, m) + tol;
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
        write_out(o, status, z, z, z, z, z, z, z, z, iterations);
        return;
    }
    let fp = pi_of(en, pt);
    let residual = residual_of(fp, m, P, inner, u_scale);
    // The quadrature check: one Newton correction towards the check rule's solution.
    var quad = MAX_REAL;
    let ec = energy(P, QC, P.mode, x0, x1);
    if (ec.ok) {
        let dq = newton_step(ec.e.g0 - en.e.g0, ec.e.g1 - en.e.g1, fp, m);
        if (dq.ok) {
            quad = quadrature_error(x0, x1, dq.d0, dq.d1, m, u_scale, pt, P.k1);
            // The radii's share: d(a^2 - A^2) = grad d0 . dx, da / a = that / (2 a^2).
            let ra = abs((en.d0.g0 * dq.d0 + en.d0.g1 * dq.d1) / (REAL(2.0) * (en.d0.v + P.a02)));
            let rb = abs((en.db2.g0 * dq.d0 + en.db2.g1 * dq.d1) / (REAL(2.0) * (en.db2.v + P.b02)));
            quad = max(quad, max(ra, rb));
        }
    }
    quad = max(quad, ROUNDING_WALL_FACTOR * U_ROUND * P.wall / P.a02);
    var e = x0;
    if (m == 2u) {
        e = x1;
    }
    let lz = one + e;
    let e1 = e / lz;
    let e2 = e * (e + REAL(2.0));
    let cc = P.c * P.c;
    let b0 = sqrt(P.b02);
    var d0 = z;
    var b = b0;
    var expansion = z;
    var psi = z;
    var mu = z;
    if (P.mode == 1u) {
        let q = sqrt(one - lz * lz * cc);
        let k = e2 / (q + P.s);
        let dx = -(P.s * cc) * k - P.c * x0;
        let y = -(cc * P.c) * k + P.s * x0;
        let db2 = P.b02 * dx * (dx + REAL(2.0));
        d0 = db2 + P.wall * e1;
        b = b0 * (one + dx);
        expansion = b0 * dx;
        psi = y / b;
        // The fibre's multiplier from the derivative along the constraint's normal.
        var PN = P;
        PN.mode = 4u;
        PN.wfix = x0;
        let en4 = energy(PN, Q, 4u, z, e);
        if (!en4.ok) {
            write_out(o, 1u, z, z, z, z, z, z, z, z, iterations);
            return;
        }
        mu = -pi_of(en4, pt).g0 / (REAL(2.0) * q);
    } else {
        if (P.mode == 0u) {
            d0 = x0 * (x0 + P.a0 + P.a0);
        } else if (P.mode == 2u) {
            d0 = P.wall * e1;
        } else {
            d0 = P.wall * e1 - P.b02 * cc / (P.s * P.s) * e2;
        }
        let db2 = d0 - P.wall * e1;
        b = sqrt(P.b02 + db2);
        expansion = db2 / (b + b0);
    }
    let a = sqrt(P.a02 + d0);
    if (P.mode >= 2u) {
        let u = d0 / (a + P.a0);
        let eb = energy(P, Q, 0u, u, e);
        if (!eb.ok) {
            write_out(o, 1u, z, z, z, z, z, z, z, z, iterations);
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
    } else if (!(quad <= QUAD_TOL)) {
        status = 5u;
    } else if (mu < -slack_tol) {
        status = 3u;
    }
    write_out(o, status, a, lz, b, psi, e, expansion, residual, quad, iterations);
}
