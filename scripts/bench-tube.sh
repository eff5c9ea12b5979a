#!/usr/bin/env bash
# Benchmark of the seed-002 tube model (sweeps/seed002-bench.toml, 1,017,005 cases) on this
# machine: softsweep's CPU path in f64 and f32 (best of 3; the sweep time is summary.json's
# elapsed_s), the GPU path when an adapter exists (on lavapipe this measures nothing about
# GPUs), and the NumPy version of the same equations (scripts/tube_numpy.py, vectorised over
# all cases, 1 thread) in the same run, with the ratio. Usage: scripts/bench-tube.sh [OUTDIR];
# BIN=path/to/softsweep for a prebuilt binary; GPU=0 to skip the GPU runs.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-bench-out/tube}
mkdir -p "$OUT"
if [ -z "${BIN:-}" ]; then cargo build --release -q && BIN=target/release/softsweep; fi
S=sweeps/seed002-bench.toml
echo "# machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(nproc) cores, $(date -u +%F)"
best_of() { # reps name args...
  local reps=$1 name=$2; shift 2
  local times=()
  for i in $(seq "$reps"); do
    "$BIN" run "$S" -q --yes --out "$OUT/$name" "$@" >/dev/null 2>&1
    times+=("$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['elapsed_s'])" "$OUT/$name/summary.json")")
  done
  local t; t=$(printf '%s\n' "${times[@]}" | sort -g | head -1)
  printf '%-12s %9.3f s %10.0f cases/s  %s\n' "$name" "$t" "$(python3 -c "print(1017005/$t)")" \
    "$(python3 -c "import json,sys; s=json.load(open(sys.argv[1])); print(s['device'], s['status_counts'], 'best elongation', s['best']['elongation'])" "$OUT/$name/summary.json")"
  echo "$t" > "$OUT/$name.time"
}
best_of 3 cpu-f64 --backend cpu --precision f64
best_of 3 cpu-f32 --backend cpu --precision f32
best_of 3 cpu-f64-precise --backend cpu --precision f64 --accuracy precise
if [ "${GPU:-1}" != 0 ] && "$BIN" devices 2>/dev/null | grep -qi "adapter\|f64"; then
  best_of 1 gpu-f32 --backend gpu --precision f32 || true
  best_of 1 gpu-f64 --backend gpu --precision f64 || true
fi
if python3 -c "import numpy" 2>/dev/null; then
  # The same equations at the same quadrature: 12 points (softsweep's default) and 16 (precise).
  python3 scripts/tube_numpy.py "$S" --points 12 | tee "$OUT/numpy.txt"
  python3 scripts/tube_numpy.py "$S" --points 16 | tee "$OUT/numpy-16.txt"
  n=$(grep -o 'in [0-9.]* s' "$OUT/numpy.txt" | head -1 | awk '{print $2}')
  n16=$(grep -o 'in [0-9.]* s' "$OUT/numpy-16.txt" | head -1 | awk '{print $2}')
  for f in cpu-f64 cpu-f32; do
    t=$(cat "$OUT/$f.time")
    printf 'softsweep %-16s vs numpy (12 points): %6.1fx (%s s vs %s s)\n' "$f" "$(python3 -c "print($n/$t)")" "$t" "$n"
  done
  t=$(cat "$OUT/cpu-f64-precise.time")
  printf 'softsweep %-16s vs numpy (16 points): %6.1fx (%s s vs %s s)\n' cpu-f64-precise "$(python3 -c "print($n16/$t)")" "$t" "$n16"
else
  echo "numpy not found (pip install numpy): no peer comparison"
fi
