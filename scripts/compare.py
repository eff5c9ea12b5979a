#!/usr/bin/env python3
"""Compare two softsweep results.csv files case by case (same scene, same case ids).
Usage: compare.py REFERENCE.csv OTHER.csv
Prints max and median |dJ_vol|, max |dt| over the event times, and the fraction of cases
whose status differs. Standard library only."""
import csv, statistics, sys

def load(p):
    with open(p, newline="") as f:
        return {r["case"]: r for r in csv.DictReader(f)}

def num(s):
    try:
        return float(s)
    except ValueError:
        return None

ref, oth = load(sys.argv[1]), load(sys.argv[2])
common = sorted(set(ref) & set(oth), key=int)
dj, dt, diff = [], [], 0
for c in common:
    a, b = ref[c], oth[c]
    if a["status"] != b["status"]:
        diff += 1
    ja, jb = num(a["j_vol"]), num(b["j_vol"])
    if ja is not None and jb is not None and ja == ja and jb == jb:
        dj.append(abs(ja - jb))
    for k in ("t_b", "t_c", "t_e", "t_f"):
        ta, tb = num(a[k]), num(b[k])
        if ta is not None and tb is not None:
            dt.append(abs(ta - tb))
print(f"cases {len(common)}  max|dJ| {max(dj):.3e}  median|dJ| {statistics.median(dj):.3e}  "
      f"max|dt| {max(dt) if dt else 0:.3e} s  status differs {diff / len(common):.4f}")
