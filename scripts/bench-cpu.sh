#!/usr/bin/env bash
# CPU benchmark of the default sweep (seed 000 Fig. 10, 13,924 cases) against a tight
# reference and the peer baselines in ../shared/baselines, all in one run on this machine.
# Results feed docs/PERFORMANCE.md. Usage: scripts/bench-cpu.sh [OUTDIR]
#   NUMBA_SAMPLE (default 200) and SCIPY_SAMPLE (default 5) set the peers' random samples;
#   SCIPY_TIMEOUT (default 900 s) bounds the SciPy run.
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-bench-out}
BASE=${BASELINES:-../shared/baselines}
mkdir -p "$OUT"
cargo build --release -q
B=target/release/softsweep
echo "# machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(nproc) cores, $(date -u +%F)"
wall() { python3 -c "import json,sys; s=json.load(open(sys.argv[1])); print(f\"{s['elapsed_s']:.3f} s, {s['cases_per_s']:.0f} cases/s, {s['threads']} threads\")" "$1/summary.json"; }

echo "## reference: rodas4 rtol 1e-10 (full grid)"
$B run -q --out "$OUT/reference" --set solver.rtol=1e-10 --set solver.atol=1e-12 --set solver.steady_tol=1e-11 >/dev/null
wall "$OUT/reference"

echo "## softsweep ladder (best of 3 wall times, 1 for rk4; error vs the reference)"
run_cfg() { # reps, name, args...
  local reps=$1 name=$2; shift 2
  for i in $(seq "$reps"); do $B run -q --out "$OUT/$name.$i" "$@" >/dev/null; done
  local best; best=$(for i in $(seq "$reps"); do python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['elapsed_s'])" "$OUT/$name.$i/summary.json"; done | sort -g | head -1)
  printf '%-28s %8.3f s  %7.0f cases/s  ' "$name" "$best" "$(python3 -c "print(13924/$best)")"
  python3 scripts/compare.py "$OUT/reference/results.csv" "$OUT/$name.1/results.csv"
}
run_cfg 3 default
run_cfg 3 rodas4-7e-8 --set solver.rtol=7e-8 --set solver.atol=7e-10
run_cfg 3 rodas4-1e-7 --set solver.rtol=1e-7 --set solver.atol=1e-9
run_cfg 3 rodas3-1e-7 --method rodas3 --set solver.rtol=1e-7 --set solver.atol=1e-9
run_cfg 3 rodas3-1e-6 --method rodas3 --set solver.rtol=1e-6 --set solver.atol=1e-8
run_cfg 1 rk4-2e-5-6cycles --method rk4 --set solver.dt=2e-5 --set solver.cycles=6

# f32 and dopri5 are slow on the large-K cases (docs/PERFORMANCE.md): time them on a 17 x 17
# sample of the same grid (every 7th area), compared with the full reference by area.
sed -e 's/^step = 5e-7/step = 3.5e-6/' -e 's/^name = .*/name = "sample"/' sweeps/paper-valves.toml > "$OUT/sample.toml"
sample_cfg() { # name, args...
  local name=$1; shift
  $B run "$OUT/sample.toml" -q --out "$OUT/$name" "$@" >/dev/null
  printf '%-28s %8.3f s  %7.0f cases/s  ' "$name (289)" "$(python3 -c "import json; print(json.load(open('$OUT/$name/summary.json'))['elapsed_s'])")" "$(python3 -c "import json; print(json.load(open('$OUT/$name/summary.json'))['cases_per_s'])")"
  python3 scripts/compare.py "$OUT/reference/results.csv" "$OUT/$name/results.csv" --on valves.area2,valves.area3
}
sample_cfg sample-default
sample_cfg sample-f32 --precision f32
sample_cfg sample-dopri5-1e-8 --method dopri5 --set solver.rtol=1e-8 --set solver.atol=1e-10

if python3 -c "import numba" 2>/dev/null; then
  echo "## numba RK4 baseline (dt 2e-5, 6 cycles, 1 core), random sample of ${NUMBA_SAMPLE:-200}"
  python3 "$BASE/valve_sweep_numba.py" --sample "${NUMBA_SAMPLE:-200}" --csv "$OUT/numba.csv"
  python3 scripts/compare.py "$OUT/reference/results.csv" "$OUT/numba.csv" --on k2,k3
else
  echo "## numba not installed (pip install numpy numba): skipped"
fi
if python3 -c "import scipy" 2>/dev/null; then
  echo "## SciPy solve_ivp LSODA baseline (rtol 1e-8, 6 cycles, 1 core), random sample of ${SCIPY_SAMPLE:-5}"
  timeout "${SCIPY_TIMEOUT:-900}" python3 "$BASE/valve_sweep_scipy.py" --sample "${SCIPY_SAMPLE:-5}" || echo "SciPy run stopped by the ${SCIPY_TIMEOUT:-900} s timeout"
else
  echo "## scipy not installed: skipped"
fi
