#!/usr/bin/env bash
# Benchmark of the seed-000 wrap-angle search (sweeps/paper-free.toml, 181^3 = 5,929,741
# cases) on this machine: softsweep's CPU path in f64 and f32 (best of 5; the sweep time is
# summary.json's elapsed_s, the whole command's wall time includes the slice, best.csv and the
# PNGs), the GPU path when an adapter exists (on lavapipe this measures nothing about GPUs),
# and the NumPy version (scripts/free_numpy.py) both ways: lambda1 solved once over
# alpha x beta, and re-solved per gamma. Usage: scripts/bench-free.sh [OUTDIR]
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-bench-out/free}
mkdir -p "$OUT"
cargo build --release -q
B=target/release/softsweep
S=sweeps/paper-free.toml
echo "# machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(nproc) cores, $(date -u +%F)"
best_of() { # reps name args...
  local reps=$1 name=$2; shift 2
  local times=() walls=()
  for i in $(seq "$reps"); do
    local t0 t1; t0=$(date +%s.%N)
    $B run "$S" -q --out "$OUT/$name" "$@" >/dev/null 2>&1
    t1=$(date +%s.%N)
    times+=("$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['elapsed_s'])" "$OUT/$name/summary.json")")
    walls+=("$(python3 -c "print($t1 - $t0)")")
  done
  local t w; t=$(printf '%s\n' "${times[@]}" | sort -g | head -1); w=$(printf '%s\n' "${walls[@]}" | sort -g | head -1)
  printf '%-22s sweep %7.3f s (%6.1f M cases/s)  command %6.3f s  best %s\n' "$name" "$t" "$(python3 -c "print(5929741/$t/1e6)")" "$w" \
    "$(python3 -c "import json,sys; b=json.load(open(sys.argv[1]))['best']; print((b['alpha'], b['beta'], b['gamma']), round(b['cost'], 7))" "$OUT/$name/summary.json")"
  echo "$t" > "$OUT/$name.time"
}
best_of 5 cpu-f64 --backend cpu --precision f64
best_of 5 cpu-f32 --backend cpu --precision f32
if $B devices | grep -q "f64"; then
  best_of 3 gpu-f32 --backend gpu --precision f32
  best_of 3 gpu-f64 --backend gpu --precision f64 || true
fi
if python3 -c "import numpy" 2>/dev/null; then
  python3 scripts/free_numpy.py | tee "$OUT/numpy.txt"
  python3 scripts/free_numpy.py --per-gamma | tee "$OUT/numpy-per-gamma.txt"
  t=$(cat "$OUT/cpu-f64.time")
  for f in numpy numpy-per-gamma; do
    n=$(grep -o 'in [0-9.]* s' "$OUT/$f.txt" | awk '{print $2}')
    printf 'softsweep cpu f64 vs %-16s %6.1fx (%s s vs %s s)\n' "$f:" "$(python3 -c "print($n/$t)")" "$n" "$t"
  done
else
  echo "numpy not found: no peer comparison"
fi
