#!/usr/bin/env python3
"""Compare two results files case by case.
Usage: compare.py REFERENCE.csv OTHER.csv [--on k2,k3]
Without --on, rows are joined on the `case` column (same scene); with --on, on the rounded
values of the named columns (e.g. k2,k3 to compare with a peer baseline's CSV, or a sample
scene with a full sweep). Prints the number of matched cases, max and median |dJ_vol|, max
|dt| over the event times present in both, and the fraction of cases whose status differs
(when both files have one). Standard library only."""
import csv, statistics, sys

args = [a for a in sys.argv[1:]]
on = None
if "--on" in args:
    i = args.index("--on"); on = args[i + 1].split(","); del args[i:i + 2]

def key(r):
    return r["case"] if on is None else tuple(f"{float(r[c]):.9e}" for c in on)

def load(p):
    with open(p, newline="") as f:
        return {key(r): r for r in csv.DictReader(f)}

def num(s):
    try:
        v = float(s)
        return v if v == v else None
    except (ValueError, TypeError):
        return None

ref, oth = load(args[0]), load(args[1])
common = [k for k in oth if k in ref]
dj, dt, diff, both = [], [], 0, 0
for c in common:
    a, b = ref[c], oth[c]
    if "status" in a and "status" in b:
        both += 1
        diff += a["status"] != b["status"]
    ja, jb = num(a.get("j_vol")), num(b.get("j_vol"))
    if ja is not None and jb is not None:
        dj.append(abs(ja - jb))
    for k in ("t_b", "t_c", "t_e", "t_f"):
        ta, tb = num(a.get(k)), num(b.get(k))
        if ta is not None and tb is not None:
            dt.append(abs(ta - tb))
print(f"cases {len(common)}  max|dJ| {max(dj):.3e}  median|dJ| {statistics.median(dj):.3e}  "
      f"max|dt| {(max(dt) if dt else float('nan')):.3e} s  status differs {(diff / both if both else float('nan')):.4f}")
