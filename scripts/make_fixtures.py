#!/usr/bin/env python3
"""Write the reference fixtures of tests/doe.rs and tests/rsm.rs (run once; the tests ship
their output in tests/fixtures/doe/). Needs: pip install pyDOE3 statsmodels SALib scipy numpy.

    python3 -m venv /tmp/venv && /tmp/venv/bin/pip install pyDOE3 statsmodels SALib scipy numpy
    /tmp/venv/bin/python scripts/make_fixtures.py

Versions used for the shipped fixtures are recorded in each file ("generator")."""
import json, os, itertools, math
import numpy as np
from pyDOE3 import bbdesign, ccdesign, fullfact
from scipy.stats import qmc
import statsmodels.api as sm
from SALib.sample import sobol as salib_sample
from SALib.analyze import sobol as salib_analyze

OUT = os.path.join(os.path.dirname(__file__), "..", "tests", "fixtures", "doe")
os.makedirs(OUT, exist_ok=True)
from importlib.metadata import version
GEN = {p: version(p) for p in ("pyDOE3", "scipy", "statsmodels", "SALib", "numpy")}

def dump(name, obj):
    obj["generator"] = GEN
    with open(os.path.join(OUT, name), "w") as f:
        json.dump(obj, f, indent=1)
        f.write("\n")

# Designs (coded), as pyDOE3 writes them.
designs = {
    "bbdesign_3_c1": bbdesign(3, center=1),
    "bbdesign_4_c1": bbdesign(4, center=1),
    "bbdesign_5_c1": bbdesign(5, center=1),
    "ccdesign_3_faced_c1": ccdesign(3, center=(0, 1), face="faced"),
    "ccdesign_3_rotatable_c1": ccdesign(3, center=(0, 1), alpha="rotatable", face="circumscribed"),
    "ccdesign_2_rotatable_c1": ccdesign(2, center=(0, 1), alpha="rotatable", face="circumscribed"),
    "ccdesign_4_faced_c1": ccdesign(4, center=(0, 1), face="faced"),
    "fullfact_3_2_4": fullfact([3, 2, 4]),
}
dump("designs.json", {k: v.tolist() for k, v in designs.items()})

# Unscrambled Sobol points (scipy's Joe-Kuo table) and a SALib Saltelli sample.
import warnings
warnings.simplefilter("ignore")
sob = {f"d{d}_n{n}": qmc.Sobol(d=d, scramble=False).random(n).tolist() for d, n in [(2, 16), (6, 64), (20, 128), (64, 32)]}
problem = {"num_vars": 3, "names": ["x1", "x2", "x3"], "bounds": [[-1, 1]] * 3}
sal = {}
for second in (True, False):
    X = salib_sample.sample(problem, 16, calc_second_order=second, scramble=False, skip_values=16)
    sal["second" if second else "first"] = X.tolist()
# SALib's estimates on the Ishigami function (a = 7, b = 0.1) over [-pi, pi]^3 from the same
# kind of sample; point estimates are deterministic given Y.
ish = {"num_vars": 3, "names": ["x1", "x2", "x3"], "bounds": [[-math.pi, math.pi]] * 3}
def ishigami(X):
    return np.sin(X[:, 0]) + 7 * np.sin(X[:, 1]) ** 2 + 0.1 * X[:, 2] ** 4 * np.sin(X[:, 0])
est = {}
for second in (True, False):
    X = salib_sample.sample(ish, 256, calc_second_order=second, scramble=False, skip_values=256)
    Y = ishigami(X)
    S = salib_analyze.analyze(ish, Y, calc_second_order=second, num_resamples=100, seed=1)
    est["second" if second else "first"] = {"N": 256, "S1": S["S1"].tolist(), "ST": S["ST"].tolist(),
        "S2": [S["S2"][0, 1], S["S2"][0, 2], S["S2"][1, 2]] if second else [],
        "S1_conf": S["S1_conf"].tolist(), "ST_conf": S["ST_conf"].tolist()}
dump("sobol.json", {"points": sob, "saltelli_n16_skip16": sal, "ishigami_salib": est})

# OLS fits (statsmodels) with X columns given as exponent tuples (the test builds the same
# terms), on data with deterministic "noise".
def terms_upto(k, order):
    out = [tuple([0] * k)]
    out += [tuple(1 if i == j else 0 for i in range(k)) for j in range(k)]
    if order >= 2:
        out += [tuple(1 if i in (a, b) else 0 for i in range(k)) for a, b in itertools.combinations(range(k), 2)]
    if order >= 3:
        out += [tuple(2 if i == j else 0 for i in range(k)) for j in range(k)]
    if order >= 4:
        for c in itertools.combinations_with_replacement(range(k), 3):
            out.append(tuple(c.count(i) for i in range(k)))
    return out

def fit_case(name, X, y, terms):
    M = np.column_stack([np.prod([X[:, i] ** t[i] for i in range(X.shape[1])], axis=0) for t in terms])
    r = sm.OLS(y, M).fit()
    infl = r.get_influence()
    return {"name": name, "x": X.tolist(), "y": y.tolist(), "terms": [list(t) for t in terms],
            "params": r.params.tolist(), "bse": r.bse.tolist(), "tvalues": r.tvalues.tolist(),
            "pvalues": r.pvalues.tolist(), "rsquared": r.rsquared, "rsquared_adj": r.rsquared_adj,
            "fvalue": r.fvalue, "f_pvalue": r.f_pvalue, "ess_press": infl.ess_press,
            "mse_resid": r.mse_resid, "df_resid": r.df_resid}

cases = []
X = bbdesign(3, center=3)
y = 10 + 2 * X[:, 0] - 3 * X[:, 1] + 0.5 * X[:, 2] + 1.5 * X[:, 0] * X[:, 1] - 2 * X[:, 0] ** 2 + 0.7 * X[:, 2] ** 2 + 0.3 * np.sin(7 * np.arange(len(X)))
cases.append(fit_case("bbd3_quadratic", X, y, terms_upto(3, 3)))
X = ccdesign(2, center=(0, 3), face="faced")
y = 5 - X[:, 0] + 2 * X[:, 1] + 0.8 * X[:, 0] * X[:, 1] + 0.2 * np.cos(5 * np.arange(len(X)))
cases.append(fit_case("ccf2_2fi", X, y, terms_upto(2, 2)))
X = qmc.LatinHypercube(d=2, seed=3).random(24) * 2 - 1
y = 1 + X[:, 0] ** 3 - 0.5 * X[:, 0] * X[:, 1] ** 2 + 0.1 * np.sin(11 * np.arange(len(X)))
cases.append(fit_case("lhs2_cubic", X, y, terms_upto(2, 4)))
X = bbdesign(3, center=1)
y = 3 + X[:, 0] + 0.1 * np.sin(3 * np.arange(len(X)))
cases.append(fit_case("bbd3_linear", X, y, terms_upto(3, 1)))
dump("ols.json", {"cases": cases})

# Seed 002 Tables 1 and 2: the quartic interpolant, its turning points and maximum in [3, 15].
t = np.array([3, 6, 9, 12, 15.0])
tabs = {"triangle": [4.04, 3.36, 5.45, 3.41, 3.41], "square": [3.95, 4.56, 5.65, 3.46, 3.03]}
poly = {}
for shape, e in tabs.items():
    c = np.polyfit(t, e, 4)
    d = np.polyder(c)
    roots = sorted(r.real for r in np.roots(d) if abs(r.imag) < 1e-9 and 3 <= r.real <= 15)
    xs = np.linspace(3, 15, 120001)
    vals = np.polyval(c, xs)
    poly[shape] = {"coefficients_high_first": c.tolist(), "turning_points": roots,
                   "values": [float(np.polyval(c, r)) for r in roots],
                   "max_at": float(xs[np.argmax(vals)]), "max": float(vals.max())}
dump("seed002_quartic.json", poly)
print("wrote", OUT)
