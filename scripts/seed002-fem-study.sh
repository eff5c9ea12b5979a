#!/usr/bin/env bash
# Seed 002's FEM study (docs/FEM.md), run with softsweep's command model: the mesh study
# (sweeps/seed002-fem-mesh.toml, 12 cases), Tables 1-5 (sweeps/seed002-fem.toml, 25 cases) and
# the Box-Behnken over angle, wall and fibre (sweeps/seed002-fem-bbd.toml, 13 cases), the
# lengths of Table 7 (sweeps/seed002-fem-length.toml, 5 cases), then the
# three-way table against the seed and the reduced tube model, and the response surface. Needs gmsh, ccx and
# python3. Hours of CPU on 2 cores (a case takes 1-15 min of one core): not part of CI. The
# results are kept in docs/data/ (seed002-fem-mesh.csv, seed002-fem.csv, seed002-fem-table.md,
# seed002-fem-bbd.csv, seed002-fem-bbd-rsm.md, seed002-fem-length.csv).
# Usage: scripts/seed002-fem-study.sh [OUTDIR]; BIN=path/to/softsweep for a prebuilt binary.
# A stopped study continues with the same command (--resume).
set -euo pipefail
cd "$(dirname "$0")/.."
OUT=${1:-out/fem-study}
if [ -z "${BIN:-}" ]; then cargo build --release -q && BIN=target/release/softsweep; fi
command -v gmsh >/dev/null && command -v ccx >/dev/null || { echo "needs gmsh and ccx (Debian: gmsh calculix-ccx)" >&2; exit 1; }
echo "# machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(nproc) cores, $(date -u +%F); $(ccx -v 2>/dev/null | grep -i version | head -1 | xargs), gmsh $(gmsh -version 2>&1)"
for scene in seed002-fem-mesh seed002-fem seed002-fem-bbd seed002-fem-length; do
  resume=(); [ -d "$OUT/$scene/chunks" ] && resume=(--resume)
  "$BIN" run "sweeps/$scene.toml" --out "$OUT/$scene" "${resume[@]}"
done
"$BIN" run sweeps/seed002-winding.toml --out "$OUT/seed002-winding" -q
mkdir -p docs/data
cp "$OUT/seed002-fem-mesh/results.csv" docs/data/seed002-fem-mesh.csv
cp "$OUT/seed002-fem/results.csv" docs/data/seed002-fem.csv
cp "$OUT/seed002-fem-bbd/results.csv" docs/data/seed002-fem-bbd.csv
cp "$OUT/seed002-fem-length/results.csv" docs/data/seed002-fem-length.csv
"$BIN" rsm "$OUT/seed002-fem-bbd" --factors winding_angle,wall,fibre_diameter --response elongation --out "$OUT/rsm-bbd"
cp "$OUT/rsm-bbd/rsm.md" docs/data/seed002-fem-bbd-rsm.md
python3 scripts/seed002-fem-table.py docs/data/seed002-fem.csv "$OUT/seed002-winding/results.csv" > docs/data/seed002-fem-table.md
cat docs/data/seed002-fem-table.md
