#!/usr/bin/env python3
"""The three-way table of docs/FEM.md: seed 002's Abaqus | softsweep's CalculiX FEM | the
reduced tube model, per channel shape and winding angle.

    scripts/seed002-fem-table.py FEM_RESULTS.csv TUBE_RESULTS.csv > table.md

FEM_RESULTS.csv: results.csv of `softsweep run sweeps/seed002-fem.toml` (docs/data/ keeps one);
TUBE_RESULTS.csv: results.csv of `softsweep run sweeps/seed002-winding.toml` (the same
actuator, 0.1 deg steps; the rows at the FEM's angles are used). Standard library only.
"""
import csv
import sys

SHAPES = {3: "triangle", 4: "square", 5: "pentagon", 6: "hexagon", 0: "circle"}
# Seed 002's Tables 1 and 2 (elongation mm, Abaqus seconds) and its mesh study's mean for the
# circle at 9 deg (Table 10: 4.01 mm, no time given); ../shared/SEED-MODELS.md.
SEED = {
    ("triangle", 3): (4.04, 237), ("triangle", 6): (3.36, 56), ("triangle", 9): (5.45, 88),
    ("triangle", 12): (3.41, 62), ("triangle", 15): (3.41, 84),
    ("square", 3): (3.95, 1136), ("square", 6): (4.56, 116), ("square", 9): (5.65, 56),
    ("square", 12): (3.46, 34), ("square", 15): (3.03, 80),
    ("circle", 9): (4.01, None),
}


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    fem = {}
    for r in csv.DictReader(open(sys.argv[1])):
        key = (SHAPES[int(float(r["channel_sides"]))], round(float(r["winding_angle"]), 6))
        fem[key] = r
    tube = {}
    for r in csv.DictReader(open(sys.argv[2])):
        tube[(r["shape"], round(float(r["tube.fibre.winding_angle"]), 6))] = r
    print("| shape | winding (deg) | seed, Abaqus (mm) | CalculiX (mm) | tube model (mm) | tube / CalculiX | seed / CalculiX | "
          "radial, CalculiX / tube (mm) | twist, CalculiX / tube (deg) | CalculiX s | seed s |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for shape in ["triangle", "square", "pentagon", "hexagon", "circle"]:
        for angle in [3, 6, 9, 12, 15]:
            f = fem.get((shape, float(angle)))
            t = tube.get((shape, float(angle)))
            seed = SEED.get((shape, angle))
            if f is None:
                continue
            ok = f["status"] == "ok"
            e_f = float(f["elongation"]) if ok else None
            e_t = float(t["elongation"]) if t and t["status"] == "ok" else None
            cells = [shape, str(angle), f"{seed[0]:.2f}" if seed else "-"]
            cells.append(f"{e_f:.2f}" if ok else f"{f['status']}: {f['message'][:60]}")
            cells.append(f"{e_t:.2f}" if e_t is not None else (t["status"] if t else "-"))
            cells.append(f"{e_t / e_f:.2f}" if ok and e_t is not None else "-")
            cells.append(f"{seed[0] / e_f:.2f}" if ok and seed else "-")
            cells.append(f"{float(f['radial_expansion']):.3f} / {float(t['radial_expansion']):.3f}" if ok and e_t is not None else "-")
            cells.append(f"{float(f['twist']):.1f} / {float(t['twist']):.1f}" if ok and e_t is not None else "-")
            cells.append(f"{float(f['ccx_seconds']):.0f}" if ok else "-")
            cells.append(f"{seed[1]}" if seed and seed[1] else "-")
            print("| " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
