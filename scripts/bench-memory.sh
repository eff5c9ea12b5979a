#!/usr/bin/env bash
# Peak memory of streamed CPU runs: 10^6 and 10^7 cases of a cheap scene (valves
# nearly shut, one fixed cycle, the fast preset: a few steps a case), measured with
# /usr/bin/time -v. A flat peak across the two sizes shows that memory does not grow with the
# case count (one chunk of 65,536 cases is held at a time). Needs about 6 GB of disk for the
# 10^7-case results.csv and its chunks. Usage: scripts/bench-memory.sh [OUTDIR]
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-/tmp/softsweep-memory}
mkdir -p "$OUT"
cargo build --release -q
B=target/release/softsweep
echo "# machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(nproc) cores, $(date -u +%F)"
scene() { # name, amplitude count
  cat > "$OUT/$1.toml" <<SCENE
name = "$1"
[[accumulators]]
unit = "100kPa"
coefficients = [1.60, 5.92, -11.14, 7.18]
[[accumulators]]
unit = "100kPa"
coefficients = [0.44, 6.64, -8.79, 4.28]
[[accumulators]]
unit = "100kPa"
coefficients = [-0.28, 10.61, -12.39, 5.06]
[[valves]]
k = 1e-12
[[valves]]
k = 1e-12
[[valves]]
k = 1e-12
[input]
waveform = "square"
unit = "kPa"
amplitude = 83.0
period = 2.0
[solver]
rtol = 2e-7
cycles = 1
[[sweep.axes]]
key = "valves.k2"
start = 1e-13
stop = 1e-12
count = 100
log = true
[[sweep.axes]]
key = "valves.k3"
start = 1e-13
stop = 1e-12
count = 100
log = true
[[sweep.axes]]
key = "input.amplitude"
start = 80.0
stop = 90.0
count = $2
SCENE
}
for run in "one-million 100" "ten-million 1000"; do
  set -- $run
  scene "$1" "$2"
  /usr/bin/time -v "$B" run "$OUT/$1.toml" --out "$OUT/$1" -q > "$OUT/$1.stdout" 2> "$OUT/$1.time"
  rss=$(grep "Maximum resident set size" "$OUT/$1.time" | awk '{print $NF}')
  wall=$(grep "Elapsed (wall clock)" "$OUT/$1.time" | awk '{print $NF}')
  rows=$(($(wc -l < "$OUT/$1/results.csv") - 1))
  printf '%-12s %10d cases  peak RSS %6.1f MB  wall %s  results.csv %s\n' "$1" "$rows" "$(echo "$rss / 1024" | bc -l)" "$wall" "$(du -h "$OUT/$1/results.csv" | cut -f1)"
  python3 -c "import json,sys; s=json.load(open(sys.argv[1])); print('   ', s['status_counts'], f\"{s['cases_per_s']:.0f} cases/s\")" "$OUT/$1/summary.json"
done
