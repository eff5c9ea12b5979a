#!/usr/bin/env python3
"""NumPy version of the seed-000 wrap-angle search (eq. 9-20), the peer baseline for
`softsweep run sweeps/paper-free.toml`. Same equations and readings as src/models/free/kinematics.rs
(squared eq. 9-11, rho from the inextensible gamma fiber on the inner side, lambda_x =
lambda1 |sin phi|), vectorised the way a NumPy user would write it: the lambda1 Newton solve
over the alpha x beta grid once (it does not depend on gamma), then one vectorised pass over
alpha x beta per gamma.

usage: free_numpy.py [--step 1] [--volume 1.3] [--per-gamma]
--per-gamma re-solves lambda1 over alpha x beta for every gamma (the loop structure the
seed describes: one vectorised alpha x beta evaluation per gamma), instead of once.
prints the best design, its cost, the wall time and cases/s.
"""
import argparse, time
import numpy as np

p = argparse.ArgumentParser()
p.add_argument("--step", type=float, default=1.0)
p.add_argument("--volume", type=float, default=1.30)
p.add_argument("--radius", type=float, default=5.0)
p.add_argument("--length", type=float, default=300.0)
p.add_argument("--target-r", type=float, default=9.5)
p.add_argument("--per-gamma", action="store_true")
a = p.parse_args()

t0 = time.perf_counter()
deg = np.arange(-90.0, 90.0 + a.step / 2, a.step)
n = len(deg)
rad = np.deg2rad(deg)
c, s = np.cos(rad), np.sin(rad)
c[np.abs(deg) == 90] = 0.0
s[deg == 0] = 0.0
sg = np.sign(deg)
V, r, L = a.volume, a.radius, a.length

# alpha along axis 0, beta along axis 1
ca, sa, sga = c[:, None], s[:, None], sg[:, None]
cb, sb, sgb = c[None, :], s[None, :], sg[None, :]
sab = sa * cb - ca * sb
degen = (deg[:, None] == deg[None, :]) | (sga == 0) | (sgb == 0) | (ca == 0) | (cb == 0)
with np.errstate(all="ignore"):
    lock = 1.0 / np.maximum(np.abs(ca), np.abs(cb))

    def l2d(x):
        Sa = np.sqrt(np.maximum(0.0, 1 - x * x * ca * ca))
        Sb = np.sqrt(np.maximum(0.0, 1 - x * x * cb * cb))
        den = sga * cb * Sa - sgb * ca * Sb
        l2 = den / sab
        dl2 = x * ca * cb * (sgb * cb / Sb - sga * ca / Sa) / sab
        d = (sgb * sa * Sb - sga * sb * Sa) / den
        return l2, dl2, d

    def g(x):
        l2, dl2, _ = l2d(x)
        return x * l2 * l2 - V, l2 * l2 + 2 * x * l2 * dl2

    sig = np.sign(V - 1.0)

    def newton():
        x = np.ones_like(sab)
        g0, dg0 = g(x)
        dirn = np.sign(dg0) * sig
        lo = np.ones_like(x)
        hi = np.where(dirn > 0, lock, 0.0)
        gx, dgx = g0, dg0
        done = degen | (sig == 0)
        for _ in range(80):
            xn = x - gx / dgx
            inside = (xn - lo) * (xn - hi) < 0
            good = inside & (dgx * dirn * sig > 0)
            xn = np.where(good, xn, 0.5 * (lo + hi))
            gn, dgn = g(xn)
            past = np.sign(gn) == sig
            rising = dgn * dirn * sig > 0
            hi = np.where(~done & (past | ~rising), xn, hi)
            lo = np.where(~done & ~past & rising, xn, lo)
            conv = (np.abs(gn) <= 4e-16 * V) | (np.abs(xn - x) <= 4e-16 * np.abs(xn))
            x = np.where(done, x, xn)
            gx = np.where(done, gx, gn)
            dgx = np.where(done, dgx, dgn)
            done = done | conv | (np.abs(hi - lo) <= 4e-16)
            if done.all():
                break
        return x, gx

    def kin():
        x, gx = newton()
        ok = ~degen & (np.abs(gx) <= 1e-9 * V)
        l2, _, d = l2d(x)
        return ok, x, l2, d

    if not a.per_gamma:
        ok, l1, l2, d = kin()
    best = (np.inf, None)
    for k, gdeg in enumerate(deg):
        if gdeg == 0 or abs(gdeg) == 90:
            continue
        if a.per_gamma:
            ok, l1, l2, d = kin()
        cg, sgm = c[k], s[k]
        tg = sgm / cg
        s2 = l1 * l1 * cg * cg + l2 * l2 * (sgm + d * cg) ** 2
        ss = np.sqrt(s2)
        bent = ss > 1
        rho = np.where(bent, l2 * r * ss * (ss + 1) / np.where(bent, s2 - 1, 1), np.inf)
        kk = (d + tg) * rho / r
        R = np.where(bent, rho / (1 + kk * kk), 0.0)
        lx = np.where(bent, l1 * np.abs(kk) / np.sqrt(1 + kk * kk), l1)
        delta = L / r * d
        cost = (a.target_r - R) ** 2 + (1 - lx) ** 2 + delta ** 2
        cost = np.where(ok, cost, np.inf)
        i = np.unravel_index(np.argmin(cost), cost.shape)
        if cost[i] < best[0]:
            best = (cost[i], (deg[i[0]], deg[i[1]], gdeg), R[i], lx[i], delta[i], l1[i])
t = time.perf_counter() - t0
cases = n ** 3
print(f"best alpha, beta, gamma = {best[1]} deg, cost {best[0]:.6g}, R {best[2]:.6g} mm, "
      f"lambda_x {best[3]:.6g}, delta {best[4]:.3g} rad, lambda1 {best[5]:.6g}")
print(f"{cases} cases in {t:.3f} s = {cases / t:.4g} cases/s (numpy {np.__version__})")
