#!/usr/bin/env python3
"""An analysis driver for softsweep's command model, and the shape of one for a real FEM.

    tube_driver.py params.json results.json

It stands in for an Abaqus run: it fills the solver's input (here a softsweep tube scene,
from the template tube.toml that softsweep copied into this case's work directory with the
case's values filled in), runs the solver ($SOFTSWEEP_BIN: the softsweep that runs this
case), reads the solver's output and writes the responses softsweep asks for as JSON.

An Abaqus user's driver has the same three steps, with the solver line replaced by, e.g.,
    subprocess.run(["abaqus", "job=tube", "input=tube.inp", "interactive"], check=True)
and the output read from the .odb by a post-processing script run with
    abaqus cae noGUI=extract.py -- params.json
(or the whole model built by `abaqus cae noGUI=driver.py -- params.json`).
"""
import csv, json, os, subprocess, sys

params_file, results_file = sys.argv[1], sys.argv[2]
params = json.load(open(params_file))  # {"wall": ..., "winding_angle": ...}; tube.toml already has them
solver = os.environ.get("SOFTSWEEP_BIN", "softsweep")
subprocess.run([solver, "run", "tube.toml", "--out", "tube", "-q"], check=True)
with open("tube/results.csv") as f:
    row = next(csv.DictReader(f))
if row["status"] != "ok":
    sys.exit(f"tube solve ended {row['status']} for {params}")
json.dump({"elongation": float(row["elongation"]), "twist": float(row["twist"])}, open(results_file, "w"))
