#!/usr/bin/env python3
"""NumPy peer baseline for softsweep's tube model (seed 002: closed-end incompressible thick
tube, Yeoh wall, optional taut fibre, internal pressure), the peer of `softsweep run` on
sweeps/seed002-bench.toml.

Mirrors src/models/tube/equations.rs (scene readings: mod.rs, scene.rs, geometry.rs,
scene/axes.rs). Cases are nondimensional (lengths / A, stresses / C10); unknowns x = (u, e),
a = 1 + u, lz = 1 + e (bare, helix) or e alone (hoop, balanced); strains without cancellation
(d0 = a^2 - 1, e1 = e / lz, e2 = e (2 + e)); Pi = sum_i W(J(R_i)) R_i half w_i - p (1 + d0) lz / 2
on 12 Gauss-Legendre points (--points: 8, 12, 16 as softsweep's --accuracy fast, balanced, precise), with its exact gradient and Hessian from second-order dual numbers
(class D, each part an array over the cases, as Dual2). `newton` and `solve` follow the Rust
functions: Newton with backtracking inside pressure continuation from rest (tangent predictor,
step doubled or halved per case), the same tolerances and acceptance tests. Cases that stop
(limit point, no solution) or hold the fibre in compression (slack) are NaN, counted as failed.
A block of cases (default 8192: the temporaries stay in cache, ~3x faster than 200k) of one
winding mode is solved at once; Python loops only over blocks, continuation steps, Newton
iterations, halvings and quadrature nodes.

usage: python3 scripts/tube_numpy.py SCENE.toml [--limit N] [--csv OUT.csv] [--block 8192] [--points 12]
  --limit N: the first N cases of the grid (first axis slowest); --csv: case,elongation,twist,
  lz,a,b per case (scene units, twist in deg). Prints `tube_numpy: N cases in T s (R cases/s),
  numpy X.Y.Z, 1 thread; F failed` (T: the solve after the grid expansion) and the best case.
"""
import argparse, math, sys, time, tomllib
import numpy as np

U = 2.0 ** -53                                   # unit roundoff of f64
TOL = 1e3 * U                                    # TOL_ULPS u
GX, GW = np.polynomial.legendre.leggauss(12)   # --points; softsweep's default quadrature
PU = {"Pa": 1.0, "kPa": 1e3, "100kPa": 1e5, "bar": 1e5, "MPa": 1e6, "psi": 6894.757293168361}
SHAPES = {"circle": 0, "triangle": 3, "square": 4, "pentagon": 5, "hexagon": 6}
KEYS = ["tube.inner_radius", "tube.channel.area", "tube.channel.sides", "tube.wall", "tube.length",
        "tube.material.c10", "tube.material.c20", "tube.material.c30", "tube.fibre.winding_angle",
        "tube.fibre.angle_from_axis", "tube.fibre.families", "tube.fibre.diameter", "load.pressure"]
BARE, HELIX, HOOP, BALANCED = 0, 1, 2, 3


class D:
    """f(x0, x1) over arrays of cases: value v, gradient (g0, g1), Hessian (h0 = f_00,
    h1 = f_01, h2 = f_11). A plain array or number operand is a constant."""
    __slots__ = ("v", "g0", "g1", "h0", "h1", "h2")

    def __init__(s, *p): s.v, s.g0, s.g1, s.h0, s.h1, s.h2 = p
    def parts(s): return (s.v, s.g0, s.g1, s.h0, s.h1, s.h2)
    def __neg__(s): return D(*(-x for x in s.parts()))
    def __sub__(s, o): return s + (-o)
    def __rsub__(s, o): return (-s) + o
    def __truediv__(s, o): return s * o.recip()

    def __add__(s, o):
        if isinstance(o, D):
            return D(*(x + y for x, y in zip(s.parts(), o.parts())))
        return D(s.v + o, s.g0, s.g1, s.h0, s.h1, s.h2)
    __radd__ = __add__

    def __mul__(a, b):
        if not isinstance(b, D):
            return D(*(x * b for x in a.parts()))
        return D(a.v * b.v, a.v * b.g0 + b.v * a.g0, a.v * b.g1 + b.v * a.g1,
                 a.v * b.h0 + b.v * a.h0 + 2.0 * a.g0 * b.g0,
                 a.v * b.h1 + b.v * a.h1 + a.g0 * b.g1 + a.g1 * b.g0,
                 a.v * b.h2 + b.v * a.h2 + 2.0 * a.g1 * b.g1)
    __rmul__ = __mul__

    def chain(s, f, d1, d2):
        """f(s) from f, f' and f'' at s.v (the chain rule to second order)."""
        return D(f, d1 * s.g0, d1 * s.g1, d1 * s.h0 + d2 * s.g0 * s.g0,
                 d1 * s.h1 + d2 * s.g0 * s.g1, d1 * s.h2 + d2 * s.g1 * s.g1)

    def recip(s):
        r = 1.0 / s.v
        return s.chain(r, -r * r, 2.0 * r * r * r)

    def sqrt(s):
        q = np.sqrt(s.v)
        return s.chain(q, 0.5 / q, -0.25 / (q * s.v))


def state(c, x, mode):
    """Potential::eval: the elastic energy E and volume term V (Pi = E - p V) at x (2 x n) for
    the cases c (dict of arrays), stacked as 12 x n, and the mask of real states."""
    z, o = np.zeros_like(x[1]), np.ones_like(x[1])
    e = D(x[1], z, o, z, z, z)
    lz = e + 1.0
    L = lz.recip()
    e2, e1 = e * (e + 2.0), e * L
    Bn2, w2, cc, ss = c["Bn2"], c["w2"], c["c"] ** 2, c["s"] ** 2
    ok = lz.v > 0
    if mode in (BARE, HELIX):
        u = D(x[0], o, z, z, z, z)
        d0 = u * (u + 2.0)
    elif mode == HOOP:
        d0 = e1 * w2
    else:
        d0 = e1 * w2 - e2 * (Bn2 * cc / ss)
        ok &= 1.0 - lz.v ** 2 * cc > 0
    ok &= d0.v + 1.0 > 0
    psi2 = None
    if mode == HELIX:                                # psi from the inextensible fibre
        db2 = d0 - e1 * w2
        q = 1.0 - (lz * lz) * cc
        ok &= (q.v > 0) & (db2.v + Bn2 > 0)
        b = (db2 + Bn2).sqrt()
        psi = (e2 * cc + db2 * (ss / Bn2)) / ((q.sqrt() + b * (c["s"] / c["Bn"])) * (b * c["c"]))
        psi2 = psi * psi
    # At R: d = d0 - e1 (R^2 - 1) = D0 - e1 R^2, r^2 = R^2 + d = D0 + R^2 / lz, and
    # J = d / R^2 + e2 - (R^2 e2 + lz^2 d) / (r^2 lz^2) = D0 / R^2 + K - (F R^2 + D0) / r^2
    # (+ r^2 psi^2) with K = e2 - e1, F = e2 / lz^2 - e1 = e1 / lz: the same J, no cancellation.
    D0, K, F = d0 + e1, e2 - e1, e1 * L
    k2, k3 = c["k2"], c["k3"]
    en = 0.0
    for xi, wi in zip(GX, GW):
        R = c["mid"] + c["half"] * xi
        R2 = R * R
        r2 = D0 + L * R2
        ok &= r2.v > 0
        J = D0 * (1.0 / R2) + K - (F * R2 + D0) / r2
        if psi2 is not None:
            J = J + r2 * psi2
        j = J.v                                      # Yeoh: W = J + k2 J^2 + k3 J^3
        W = J.chain(j * (1.0 + j * (k2 + k3 * j)), 1.0 + j * (2.0 * k2 + 3.0 * k3 * j), 2.0 * k2 + 6.0 * k3 * j)
        en = W * (R * c["half"] * wi) + en
    V = (d0 + 1.0) * lz * 0.5
    return np.stack([*en.parts(), *V.parts()]), ok & np.isfinite(en.v)


def step_of(g0, g1, h0, h1, h2, m):
    """newton_step: -H^-1 g (NaN where H is singular); m unknowns (m = 1: e in slot 1)."""
    if m == 1:
        return np.zeros_like(g1), np.where(h2 != 0, -g1 / h2, np.nan)
    det = h0 * h2 - h1 * h1
    det = np.where(det != 0, det, np.nan)
    return -(h2 * g0 - h1 * g1) / det, -(h0 * g1 - h1 * g0) / det


def min_eig(h0, h1, h2, m):
    return h2 if m == 1 else 0.5 * (h0 + h2) - np.sqrt((0.5 * (h0 - h2)) ** 2 + h1 * h1)


def sub(c, i):
    return {k: v[i] for k, v in c.items()}


def newton(c, x, p, mode, m):
    """`newton` from x (2 x n) at the pressures p, all cases at once: (x, state, converged)."""
    st, ok = state(c, x, mode)
    done, last, act = np.zeros(len(p), bool), np.full(len(p), np.inf), np.flatnonzero(ok)
    for _ in range(16):
        if act.size == 0:
            break
        f = st[:6, act] - p[act] * st[6:, act]      # Pi = E - p V
        d, xa = np.array(step_of(*f[1:], m)), x[:, act]
        size = np.max(np.abs(d) / (np.abs(xa) + 1.0), axis=0)
        bad = ~np.isfinite(size)
        conv = ~bad & ((size <= 4 * U) | ((size <= TOL) & (size > 0.25 * last[act])))
        i, y = act[conv], xa[:, conv] + d[:, conv]  # converged: take the last step if real
        sy, oy = state(sub(c, i), y, mode)
        x[:, i[oy]], st[:, i[oy]], done[i] = y[:, oy], sy[:, oy], True
        last[act] = size
        rest = ~bad & ~conv
        act, d, xa, f = act[rest], d[:, rest], xa[:, rest], f[:, rest]
        gn, pend, t = f[1] ** 2 + f[2] ** 2, np.arange(act.size), 1.0
        for _ in range(30):                          # backtracking
            if pend.size == 0:
                break
            i, y = act[pend], xa[:, pend] + t * d[:, pend]
            sy, oy = state(sub(c, i), y, mode)
            fy = sy[:3] - p[i] * sy[6:9]
            acc = oy & ((fy[1] ** 2 + fy[2] ** 2 < gn[pend]) | (fy[0] < f[0, pend]))
            x[:, i[acc]], st[:, i[acc]] = y[:, acc], sy[:, acc]
            pend, t = pend[~acc], 0.5 * t
        act = np.delete(act, pend)                   # no acceptable step: not converged
    return x, st, done


def solve(c, mode):
    """`solve`'s pressure continuation for the cases c of one winding mode: (x, ok)."""
    n, m, p = len(c["p"]), 1 if mode in (HOOP, BALANCED) else 2, c["p"]
    x = np.zeros((2, n))
    st, good = state(c, x, mode)
    good &= min_eig(*st[3:6], m) > 0
    s, h = np.where(good & (p == 0), 1.0, 0.0), np.ones(n)
    act = np.flatnonzero(good & (p != 0))
    norm = (lambda d: np.abs(d).max(axis=0)) if m == 2 else (lambda d: np.abs(d[1]))
    for _ in range(64):                              # MAX_ATTEMPTS
        if act.size == 0:
            break
        sa, ha, pa = s[act], h[act], p[act]
        s1 = np.where(sa + ha < 1.0, sa + ha, 1.0)
        dp = (s1 - sa) * pa
        tan = -np.array(step_of(st[7, act], st[8, act], *(st[3:6, act] - sa * pa * st[9:12, act]), m))
        tan[:, ~np.isfinite(tan).all(axis=0)] = 0.0
        pred = x[:, act] + dp * tan
        y, sy, ok = newton(sub(c, act), pred.copy(), s1 * pa, mode, m)
        hy = sy[3:6] - s1 * pa * sy[9:12]
        acc = ok & (min_eig(*hy, m) > 0) & (norm(y - pred) <= 0.5 * norm(dp * tan) + TOL)
        i = act[acc]
        x[:, i], st[:, i], s[i] = y[:, acc], sy[:, acc], s1[acc]
        h[act] = np.where(acc, 2.0 * ha, 0.5 * ha)
        act = act[(s[act] < 1.0) & (h[act] >= 1e-6)]   # MIN_STEP
    return x, good & (s >= 1.0)


def outputs(c, x, mode):
    """(elongation, twist, lz, a, b) in the scene's units, NaN where the fibre's multiplier mu
    is negative (slack) or not finite."""
    e, p, k2, k3 = x[1], c["p"], c["k2"], c["k3"]
    lz = 1.0 + e
    e1, e2, cc, ss = e / lz, e * (e + 2.0), c["c"] ** 2, c["s"] ** 2
    if mode in (BARE, HELIX):
        d0 = x[0] * (x[0] + 2.0)
    else:
        d0 = c["w2"] * e1 - (c["Bn2"] * cc / ss * e2 if mode == BALANCED else 0.0)
    db2 = d0 - c["w2"] * e1
    b, a = np.sqrt(c["Bn2"] + db2), np.sqrt(1.0 + d0)
    psi, mu = np.zeros_like(e), np.zeros_like(e)
    if mode == HELIX:                                # mu = -psi J / (q b c), J = twist_stiffness
        q = np.sqrt(1.0 - lz * lz * cc)
        psi = -(cc * e2 + ss * db2 / c["Bn2"]) / ((q + b * c["s"] / c["Bn"]) * b * c["c"])
        jt = 0.0
        for xi, wi in zip(GX, GW):
            R = c["mid"] + c["half"] * xi
            d = d0 - e1 * (R * R - 1.0)
            r2 = d + R * R
            j = d / (R * R) + e2 - (e2 * R * R + lz * lz * d) / (r2 * lz * lz) + r2 * psi * psi
            jt = jt + (1.0 + j * (2.0 * k2 + 3.0 * k3 * j)) * r2 * R * c["half"] * wi
        mu = -psi * jt / (q * b * c["c"])
    elif mode in (HOOP, BALANCED):                   # from dPi/da of the bare tube
        st, _ = state(c, np.array([d0 / (a + 1.0), e]), BARE)
        da = st[1] - p * st[7]
        mu = -da / (2.0 * a) if mode == HOOP else -da * c["Bn2"] / (2.0 * a * ss)
    A, L = c["A"], c["L"]
    res = np.array([e * L, np.degrees(c["hand"] * psi / A * L) + 0.0, lz, a * A, b * A])
    res[:, ~(mu >= -TOL * (1.0 + np.abs(p)))] = np.nan
    return res


def axis_values(a):
    """scene/axes.rs: values, or start/stop with step or count (12 significant digits)."""
    snap = lambda v: float(f"{v:.11e}") if v != 0 and math.isfinite(v) else v
    if "values" in a:
        return np.array(a["values"], float)
    s, e = float(a["start"]), float(a["stop"])
    if "step" in a:
        n = int(math.floor((e - s) / a["step"] * (1 + 1e-12) + 1e-9)) + 1
        return np.array([snap(s + i * a["step"]) for i in range(n)])
    n = int(a["count"])
    if n == 1:
        return np.array([s])
    if a.get("log"):
        v = [math.exp(math.log(s) + (math.log(e) - math.log(s)) * i / (n - 1)) for i in range(n)]
    else:
        v = [snap(s + (e - s) * i / (n - 1)) for i in range(n)]
    return np.array(v[:-1] + [e])


def canonical(k):
    for c in KEYS:
        if k in (c, c.rsplit(".", 1)[1], c.removeprefix("tube.")):
            return c
    sys.exit(f"tube_numpy: unknown axis key `{k}`")


def main():
    ap = argparse.ArgumentParser(description="NumPy baseline for softsweep tube scenes")
    ap.add_argument("scene")
    ap.add_argument("--limit", type=int)
    ap.add_argument("--csv")
    ap.add_argument("--block", type=int, default=8192, help="cases per vectorised block")
    ap.add_argument("--points", type=int, default=12,
                    help="Gauss-Legendre points (softsweep: 12 by default, --accuracy fast 8, precise 16)")
    a = ap.parse_args()
    global GX, GW
    GX, GW = np.polynomial.legendre.leggauss(a.points)
    sc = tomllib.load(open(a.scene, "rb"))
    t, m, ld, fib = sc["tube"], sc["tube"]["material"], sc["load"], sc["tube"].get("fibre")
    ch = t.get("channel", {})
    wa = None if fib is None else fib.get("winding_angle", 90.0 - fib["angle_from_axis"] if "angle_from_axis" in fib else None)
    base = {"tube.channel.area": ch.get("area", math.pi * t["inner_radius"] ** 2 if "inner_radius" in t else None),
            "tube.channel.sides": SHAPES[ch["shape"]] if "shape" in ch else ch.get("sides", 0),
            "tube.wall": t.get("wall"), "tube.length": t.get("length"), "tube.material.c10": m.get("c10"),
            "tube.material.c20": m.get("c20", 0.0), "tube.material.c30": m.get("c30", 0.0),
            "tube.fibre.winding_angle": wa, "tube.fibre.families": (fib or {}).get("families", 1.0),
            "load.pressure": ld.get("pressure")}
    axes = [(ax["key"], canonical(ax["key"]), axis_values(ax)) for ax in sc.get("sweep", {}).get("axes", [])]
    shape = [len(v) for _, _, v in axes]
    n = int(np.prod(shape)) if a.limit is None else min(a.limit, int(np.prod(shape)))
    idx = np.unravel_index(np.arange(n), shape) if axes else ()
    P = {k: np.full(n, np.nan if v is None else float(v)) for k, v in base.items()}
    for (_, k, v), ix in zip(axes, idx):
        if k == "tube.inner_radius":
            P["tube.channel.area"] = math.pi * v[ix] ** 2
        elif k == "tube.fibre.angle_from_axis":
            P["tube.fibre.winding_angle"] = 90.0 - v[ix]
        elif k in P:                                 # (tube.fibre.diameter: no effect)
            P[k] = v[ix]
    hand = -1.0 if fib is not None and fib.get("hand") == "left" else 1.0

    t0 = time.perf_counter()
    S, ns, wall, c10 = P["tube.channel.area"], P["tube.channel.sides"], P["tube.wall"], P["tube.material.c10"]
    A = np.sqrt(S / math.pi)
    with np.errstate(all="ignore"):                  # geometry.rs: radii
        Rc = np.sqrt(2 * S / (ns * np.sin(2 * math.pi / ns)))
        if t.get("outer", "circumscribed") == "offset":
            B = np.sqrt((S + 2 * ns * Rc * np.sin(math.pi / ns) * wall + ns * wall ** 2 * np.tan(math.pi / ns)) / math.pi)
        else:
            B = Rc + wall
    B = np.where(ns == 0, A + wall, B)
    wa = P["tube.fibre.winding_angle"]
    mode = np.full(n, BARE) if fib is None else np.where(wa == 0, HOOP, np.where(P["tube.fibre.families"] == 2, BALANCED, HELIX))
    alpha = np.radians(90.0 - np.where(mode == BARE, 0.0, wa))
    Bn = B / A
    cs = {"Bn": Bn, "Bn2": Bn * Bn, "w2": Bn * Bn - 1.0, "mid": (1 + Bn) / 2, "half": (Bn - 1) / 2,
          "k2": P["tube.material.c20"] / c10, "k3": P["tube.material.c30"] / c10,
          "p": P["load.pressure"] * PU[ld["unit"]] / (c10 * PU[m["unit"]]),
          "c": np.cos(alpha), "s": np.sin(alpha), "A": A, "L": P["tube.length"], "hand": np.full(n, hand)}
    out = np.full((5, n), np.nan)
    with np.errstate(all="ignore"):
        for lo in range(0, n, a.block):
            blk = np.arange(lo, min(n, lo + a.block))
            for md in np.unique(mode[blk]):
                i = blk[mode[blk] == md]
                ci = sub(cs, i)
                x, ok = solve(ci, md)
                res = outputs(ci, x, md)
                res[:, ~ok] = np.nan
                out[:, i] = res
    dt = time.perf_counter() - t0

    fails = int(np.isnan(out[0]).sum())
    print(f"tube_numpy: {n} cases in {dt:.3f} s ({n / dt:.0f} cases/s), numpy {np.__version__}, 1 thread; {fails} failed")
    if fails < n:
        k = int(np.nanargmax(out[0]))
        vals = ", ".join(f"{key} = {v[ix[k]]:g}" for (key, _, v), ix in zip(axes, idx))
        print(f"best: case {k}: {vals}: elongation {out[0, k]:.6f}, twist {out[1, k]:.6f} deg, lz {out[2, k]:.9f}")
    if a.csv:
        np.savetxt(a.csv, np.column_stack([np.arange(n), out.T]), fmt=["%d"] + ["%.17g"] * 5,
                   delimiter=",", header="case,elongation,twist,lz,a,b", comments="")


if __name__ == "__main__":
    main()
