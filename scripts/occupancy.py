#!/usr/bin/env python3
"""Batch occupancy of the GPU's time-sliced robot kernels (issue 18, part 3), from the per-case
work counts of a run with `[output] work = true` (results.csv: steps, rejected, cycles).

Occupancy = attempts done / lane-time paid, where one invocation runs one case, a workgroup of
LANES invocations lasts as long as its busiest lane in each dispatch, a dispatch advances each
running case by at most BUDGET attempts (src/models/robot/gpu.rs: RODAS_BUDGET), and every
PER_CHECK dispatches the running cases are compacted into the first invocations
(src/gpu/context.rs: GpuContext::run_sliced). A piece start or end costs the kernel one
attempt slot: 2 per cycle for a square wave. `static` is the issue's measure without slicing
(each workgroup held by its slowest case). Needs numpy and pandas.

Usage: scripts/occupancy.py RESULTS.csv [RESULTS.csv ...] [--budget 512] [--per-check 1] [--lanes 64]
"""
import argparse

import numpy as np
import pandas as pd


def attempts(path):
    d = pd.read_csv(path, usecols=["steps", "rejected", "cycles"])
    return (d.steps + d.rejected + 2 * d.cycles).to_numpy(dtype=np.int64)


def static(att, lanes):
    pad = (-len(att)) % lanes
    a = np.concatenate([att, np.zeros(pad, np.int64)]).reshape(-1, lanes)
    return att.sum() / (a.max(1) * lanes).sum()


def sliced(att, budget, per_check, lanes):
    rem = att.copy()
    idx = np.arange(len(rem))
    paid = 0
    while len(idx):
        for _ in range(per_check):
            r = rem[idx]
            do = np.minimum(budget, r)
            pad = (-len(do)) % lanes
            paid += (np.concatenate([do, np.zeros(pad, np.int64)]).reshape(-1, lanes).max(1) * lanes).sum()
            rem[idx] = r - do
        idx = idx[rem[idx] > 0]
    return att.sum() / paid


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("results", nargs="+")
    p.add_argument("--budget", type=int, default=512)
    p.add_argument("--per-check", type=int, default=1)
    p.add_argument("--lanes", type=int, default=64)
    a = p.parse_args()
    for f in a.results:
        att = attempts(f)
        print(f"{f}: {len(att)} cases, attempts min {att.min()} median {int(np.median(att))} max {att.max()}; "
              f"occupancy static {static(att, a.lanes):.3f}, sliced (budget {a.budget}, compaction every {a.per_check}) "
              f"{sliced(att, a.budget, a.per_check, a.lanes):.3f}")


if __name__ == "__main__":
    main()
