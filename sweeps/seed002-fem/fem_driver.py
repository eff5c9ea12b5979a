#!/usr/bin/env python3
"""Seed 002's FEM case with free software: gmsh meshes, CalculiX solves, this driver reads.

    fem_driver.py params.json results.json

The analysis driver of sweeps/seed002-fem.toml (softsweep's command model runs it once per
case, in the case's work directory). Python's standard library only; `gmsh` (4.8) and `ccx`
(CalculiX 2.20) on PATH, or named by $GMSH and $CCX. Steps:

1. check the parameters (a bad one stops the case before any mesh or solve);
2. mesh the body: `gmsh -3 actuator.geo -setnumber ...` writes gmsh.inp (20-node hexahedra,
   `element_size` around and through the wall, `axial_size` along the axis);
3. find the cavity's element faces, the fixed and free end faces and the outer surface from
   the mesh's geometry, and lay the fibre on the outer surface: a helix of nodes, each tied
   to the surface element under it by linear equations (the element's own shape functions,
   so the tie is exact for the mesh), joined by axial springs of stiffness E A / l0
   (SPRINGA: a fibre that carries tension and compression but no bending, where the seed
   had B32 beams; a 0.5 mm Kevlar fibre's bending stiffness is negligible against the wall);
4. fill deck.inp and run `ccx -i actuator` (the command model's timeout kills it);
5. read actuator.dat at the last converged increment and write the responses:
   elongation   mean axial displacement of the free end's face (mm)
   twist        mean rotation of the free end's face about the axis (deg)
   radial_expansion  mean radial displacement of the outer surface at mid-length (mm)
   fibre_force  the fibre's largest axial force (N; 0 without a fibre)
   increments   ccx's converged increments
   ccx_seconds  ccx's wall time (s)
   nodes        nodes of the body mesh
A solve that does not reach the full pressure exits non-zero with ccx's last error, so the
case ends `failed` with that message (the seed's 0.3 mm fibre "did not converge").

Frames: z along the axis, the fixed end at z = 0; the helix angle theta_w is measured from the
cross-section plane (seed 002), so its pitch on the outer surface of radius B is
2 pi B tan(theta_w); handedness +1 winds counter-clockwise going up (a right-handed helix).
"""
import bisect
import json
import math
import os
import re
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))

# Parameters: name -> (default, check, what is expected). softsweep sends every parameter of
# the scene; a driver run by hand may leave any out.
PARAMETERS = {
    "channel_sides": (0, lambda v: v == 0 or (v == int(v) and 3 <= v <= 12), "0 (circle) or a whole number of sides 3..12"),
    "area": (132.665, lambda v: v > 0, "a channel area > 0 (mm^2)"),
    "winding_angle": (9.0, lambda v: 0 < v < 90, "a winding angle in (0, 90) deg from the cross-section plane"),
    "wall": (5.0, lambda v: v > 0, "a wall > 0 (mm)"),
    "length": (100.0, lambda v: v > 0, "a channel length > 0 (mm)"),
    "cap": (5.0, lambda v: v > 0, "an end-cap thickness > 0 (mm)"),
    "fibre_diameter": (0.5, lambda v: v >= 0, "a fibre diameter >= 0 (mm; 0: no fibre)"),
    "fibre_modulus": (6500.0, lambda v: v > 0, "a fibre modulus > 0 (MPa)"),
    "handedness": (1, lambda v: v in (1, -1), "+1 or -1"),
    "pressure": (60.0, lambda v: v >= 0, "a cavity pressure >= 0 (kPa)"),
    "c10": (0.11, lambda v: v > 0, "C10 > 0 (MPa)"),
    "c20": (0.02, lambda v: v >= 0, "C20 >= 0 (MPa)"),
    "d1": (0.01, lambda v: v > 0, "D1 > 0 (1/MPa)"),
    "element_size": (8.0, lambda v: v > 0, "an element size > 0 (mm)"),
    "axial_size": (1.5, lambda v: v >= 0, "an axial element size >= 0 (mm; 0: the element size)"),
    "fibre_spacing": (2.5, lambda v: v > 0, "a fibre node spacing > 0 (mm along the fibre)"),
    "max_increment": (0.05, lambda v: 0 < v <= 1, "a largest load increment in (0, 1]"),
    "min_increment": (1e-5, lambda v: 0 < v <= 1, "a smallest load increment in (0, 1]"),
}


def fail(message):
    sys.stderr.write(message.rstrip() + "\n")
    sys.exit(1)


def read_parameters(path):
    try:
        given = json.load(open(path))
    except (OSError, ValueError) as e:
        fail(f"{path}: cannot read the parameters: {e}")
    p = {}
    for name, (default, ok, expected) in PARAMETERS.items():
        v = given.get(name, default)
        if not isinstance(v, (int, float)) or not math.isfinite(v) or not ok(v):
            fail(f"{path}: {name}: expected {expected}, got {v!r}")
        p[name] = float(v)
    unknown = sorted(set(given) - set(PARAMETERS))
    if unknown:
        fail(f"{path}: unknown parameter(s) {', '.join(unknown)}; this driver takes {', '.join(PARAMETERS)}")
    return p


def run(argv, log):
    """Runs a program, its output to `log`; returns its exit status (softsweep's timeout stops
    it and this driver)."""
    with open(log, "w") as out:
        try:
            return subprocess.run(argv, stdout=out, stderr=subprocess.STDOUT).returncode
        except FileNotFoundError:
            fail(f"{argv[0]}: not found (install it, or name it with ${'GMSH' if 'gmsh' in argv[0] else 'CCX'})")


# ---------------------------------------------------------------------------------------------
# The mesh.

def read_inp(path):
    """gmsh's Abaqus-format mesh: nodes {id: (x, y, z)} and 3D elements [(id, type, [nodes])]."""
    nodes, elements, mode, etype = {}, [], None, None
    with open(path) as f:
        lines = f.read().splitlines()
    i = 0
    while i < len(lines):
        line = lines[i].strip()
        i += 1
        if not line or line.startswith("**"):
            continue
        if line.startswith("*"):
            key = line.upper().replace(" ", "")
            if key.startswith("*NODE"):
                mode = "node"
            elif key.startswith("*ELEMENT"):
                etype = re.search(r"TYPE=([A-Z0-9]+)", key).group(1)
                mode = "element" if etype in ("C3D20", "C3D15") else "skip"
            else:
                mode = "skip"
            continue
        if mode == "node":
            f = line.split(",")
            nodes[int(f[0])] = (float(f[1]), float(f[2]), float(f[3]))
        elif mode == "element":
            want = 21 if etype == "C3D20" else 16
            fields = [x for x in line.split(",") if x.strip()]
            while len(fields) < want:  # an element's nodes run over several lines
                fields += [x for x in lines[i].split(",") if x.strip()]
                i += 1
            elements.append((int(fields[0]), etype, [int(x) for x in fields[1:]]))
    return nodes, elements


# Element faces by their corner nodes (1-based, as the Abaqus/CalculiX manuals number them).
FACES = {
    "C3D20": {1: (1, 2, 3, 4), 2: (5, 8, 7, 6), 3: (1, 5, 6, 2), 4: (2, 6, 7, 3), 5: (3, 7, 8, 4), 6: (4, 8, 5, 1)},
    "C3D15": {1: (1, 2, 3), 2: (4, 5, 6), 3: (1, 2, 5, 4), 4: (2, 3, 6, 5), 5: (3, 1, 4, 6)},
}
# The mid-side nodes of a 20-node hexahedron's faces (for the outer surface's 8-node faces).
HEX_EDGES = {(1, 2): 9, (2, 3): 10, (3, 4): 11, (4, 1): 12, (5, 6): 13, (6, 7): 14, (7, 8): 15, (8, 5): 16,
             (1, 5): 17, (2, 6): 18, (3, 7): 19, (4, 8): 20}


def boundary_faces(elements):
    """The faces that belong to one element only: [(element, type, face number, corner ids)]."""
    seen = {}
    for eid, etype, conn in elements:
        for k, corners in FACES[etype].items():
            ids = tuple(conn[c - 1] for c in corners)
            seen.setdefault(frozenset(ids), []).append((eid, etype, k, ids, conn))
    return [v[0] for v in seen.values() if len(v) == 1]


def face_nodes(etype, k, conn):
    """All nodes of a hexahedron's face (corners then mid-sides), for shape functions."""
    corners = FACES[etype][k]
    mids = []
    for a, b in zip(corners, corners[1:] + corners[:1]):
        mids.append(conn[HEX_EDGES.get((a, b), HEX_EDGES.get((b, a))) - 1])
    return [conn[c - 1] for c in corners] + mids


def serendipity(xi, eta, xi_i, eta_i):
    """The 8-node quadrilateral's shape function of the node at (xi_i, eta_i), at (xi, eta)."""
    if xi_i != 0 and eta_i != 0:
        return 0.25 * (1 + xi * xi_i) * (1 + eta * eta_i) * (xi * xi_i + eta * eta_i - 1)
    if xi_i == 0:
        return 0.5 * (1 - xi * xi) * (1 + eta * eta_i)
    return 0.5 * (1 + xi * xi_i) * (1 - eta * eta)


# ---------------------------------------------------------------------------------------------
# The fibre.

def lay_fibre(p, nodes, outer, radius, z0, z1, first_node, first_element):
    """Fibre nodes on the outer surface along the helix, the equations tying each to its
    surface face, and the springs between them. Returns the include text and the fibre's
    (node ids, rest lengths, stiffness per segment)."""
    # Index the outer faces by height, then angle: each is [t0, t1] x [z0, z1] on the grid.
    layers = {}
    for eid, etype, k, ids, conn in outer:
        fn = face_nodes(etype, k, conn)
        pts = [nodes[n] for n in fn]
        t_ref = math.atan2(pts[0][1], pts[0][0])
        ts = [t_ref + math.remainder(math.atan2(y, x) - t_ref, 2 * math.pi) for x, y, _ in pts]
        zs = [q[2] for q in pts]
        layers.setdefault((round(min(zs), 6), round(max(zs), 6)), []).append((min(ts), max(ts), fn, ts, zs))
    bands = sorted(layers)
    lows = [b[0] for b in bands]
    tw = math.radians(p["winding_angle"])
    pitch = 2 * math.pi * radius * math.tan(tw)
    # Arc length along the helix: ds = dz / sin(theta_w).
    helix_length = (z1 - z0) / math.sin(tw)
    count = max(2, math.ceil(helix_length / p["fibre_spacing"])) + 1
    text, ids, coords = ["** The fibre: nodes on the outer surface, tied to it."], [], []
    equations = []
    for i in range(count):
        z = z0 + (z1 - z0) * i / (count - 1)
        theta = p["handedness"] * 2 * math.pi * (z - z0) / pitch
        j = max(0, min(len(bands) - 1, bisect.bisect_right(lows, z + 1e-9) - 1))
        lo, hi = bands[j]
        found = None
        for t0, t1, fn, ts, zs in layers[bands[j]]:
            th = t0 + ((theta - t0) % (2 * math.pi))
            if th <= t1 + 1e-9:
                found = (t0, t1, fn, ts, zs, th)
                break
        if found is None:
            fail(f"fibre node {i} at z = {z:.4f}, angle {math.degrees(theta):.2f} deg: no outer face under it")
        t0, t1, fn, ts, zs, th = found
        xi = 2 * (th - t0) / (t1 - t0) - 1
        eta = 2 * (z - lo) / (hi - lo) - 1
        weights = []
        for n, tn, zn in zip(fn, ts, zs):
            xi_i = round(2 * (tn - t0) / (t1 - t0) - 1)
            eta_i = round(2 * (zn - lo) / (hi - lo) - 1)
            weights.append((n, serendipity(xi, eta, xi_i, eta_i)))
        x = [sum(w * nodes[n][d] for n, w in weights) for d in range(3)]
        nid = first_node + i
        ids.append(nid)
        coords.append(x)
        equations.append((nid, [(n, w) for n, w in weights if abs(w) > 1e-12]))
    text.append("*NODE, NSET=FIBRE")
    text += [f"{n}, {x[0]:.10g}, {x[1]:.10g}, {x[2]:.10g}" for n, x in zip(ids, coords)]
    for nid, terms in equations:
        for dof in (1, 2, 3):
            entries = [(nid, dof, 1.0)] + [(n, dof, -w) for n, w in terms]
            text.append("*EQUATION")
            text.append(str(len(entries)))
            for k in range(0, len(entries), 4):  # at most four terms a line
                text.append(", ".join(f"{n}, {d}, {c:.12g}" for n, d, c in entries[k:k + 4]))
    # Springs: E A / l0 each, grouped by stiffness (5 significant digits).
    area = math.pi * p["fibre_diameter"] ** 2 / 4
    groups, rest = {}, []
    for i in range(count - 1):
        l0 = math.dist(coords[i], coords[i + 1])
        k = float(f"{p['fibre_modulus'] * area / l0:.5e}")
        rest.append((l0, k))
        groups.setdefault(k, []).append(i)
    for g, (k, segs) in enumerate(sorted(groups.items())):
        text.append(f"*ELEMENT, TYPE=SPRINGA, ELSET=FIBRE{g + 1}")
        text += [f"{first_element + i}, {ids[i]}, {ids[i + 1]}" for i in segs]
        text += [f"*SPRING, ELSET=FIBRE{g + 1}", "", f"{k:.6e}"]
    return "\n".join(text) + "\n", ids, coords, rest


# ---------------------------------------------------------------------------------------------
# CalculiX's output.

def read_dat(path):
    """The displacement blocks of a .dat file: [(set name, time, {node: (ux, uy, uz)})]."""
    blocks, cur = [], None
    with open(path) as f:
        for line in f:
            m = re.match(r"\s*displacements \(vx,vy,vz\) for set (\S+) and time\s+(\S+)", line)
            if m:
                cur = (m.group(1), float(m.group(2)), {})
                blocks.append(cur)
                continue
            fields = line.split()
            if cur is not None and len(fields) == 4:
                try:
                    cur[2][int(fields[0])] = tuple(float(v) for v in fields[1:])
                except ValueError:
                    cur = None
            elif fields:
                cur = None
    return blocks


def last_error(log):
    """CalculiX's last *ERROR message (and the line after it), or its last line."""
    try:
        lines = [ln.rstrip() for ln in open(log, errors="replace")]
    except OSError:
        return "no ccx output"
    for i in range(len(lines) - 1, -1, -1):
        if "*ERROR" in lines[i]:
            msg = " ".join(x.strip() for x in lines[i:i + 3] if x.strip())
            return msg
    tail = [ln for ln in lines if ln.strip()]
    return tail[-1].strip() if tail else "ccx printed nothing"


def main():
    if len(sys.argv) != 3:
        fail("usage: fem_driver.py params.json results.json")
    params_file, results_file = sys.argv[1], sys.argv[2]
    p = read_parameters(params_file)
    gmsh = os.environ.get("GMSH", "gmsh")
    ccx = os.environ.get("CCX", "ccx")
    # The geometry and the deck template: the copies softsweep put in the work directory
    # (`files` of the scene, part of the run's identity), else those beside this driver.
    geo, template = [f if os.path.exists(f) else os.path.join(HERE, f) for f in ("actuator.geo", "deck.inp")]
    sides, wall, length, cap = int(p["channel_sides"]), p["wall"], p["length"], p["cap"]

    # 1. The mesh.
    argv = [gmsh, "-3", geo, "-format", "inp", "-o", "gmsh.inp"]
    for name, key in [("sides", "channel_sides"), ("area", "area"), ("wall", "wall"), ("length", "length"),
                      ("cap", "cap"), ("element_size", "element_size"), ("axial_size", "axial_size")]:
        argv += ["-setnumber", name, repr(p[key])]
    status = run(argv, "gmsh.log")
    errors = [ln.strip() for ln in open("gmsh.log", errors="replace") if ln.startswith("Error")]
    if status != 0 or errors or not os.path.exists("gmsh.inp"):
        fail("gmsh: " + (errors[-1] if errors else f"exit status {status}, see gmsh.log"))
    nodes, elements = read_inp("gmsh.inp")
    if not elements:
        fail("gmsh.inp: no 3D elements")
    rc = math.sqrt(p["area"] / math.pi) if sides == 0 else math.sqrt(2 * p["area"] / (sides * math.sin(2 * math.pi / sides)))
    radius = rc + wall
    z_top = 2 * cap + length
    tol = 1e-6 * max(radius, z_top)

    # 2. Sets and faces from the geometry.
    faces = boundary_faces(elements)
    used_set = {n for _, _, conn in elements for n in conn}
    used = sorted(used_set)

    def on(cond, ids):
        return all(cond(nodes[n]) for n in ids)

    r_of = lambda q: math.hypot(q[0], q[1])
    fixed = [n for n in used if abs(nodes[n][2]) < tol]
    free = [n for n in used if abs(nodes[n][2] - z_top) < tol]
    outer, cavity = [], []
    for f in faces:
        ids = f[3]
        if on(lambda q: abs(q[2]) < tol, ids) or on(lambda q: abs(q[2] - z_top) < tol, ids):
            continue
        if on(lambda q: abs(r_of(q) - radius) < 1e-4 * radius, ids):
            if on(lambda q: cap - tol <= q[2] <= cap + length + tol, ids):
                outer.append(f)
            continue
        cavity.append(f)
    z_mid = cap + length / 2
    outer_nodes = sorted({n for n in used if abs(r_of(nodes[n]) - radius) < 1e-4 * radius})
    z_near = min((abs(nodes[n][2] - z_mid), nodes[n][2]) for n in outer_nodes)[1]
    mid = [n for n in outer_nodes if abs(nodes[n][2] - z_near) < tol]
    if not fixed or not free or not cavity or not mid:
        fail(f"gmsh.inp: the mesh has no {'fixed end' if not fixed else 'free end' if not free else 'cavity' if not cavity else 'mid-length'} faces")
    with open("mesh.inp", "w") as out:
        out.write("** The body's mesh: gmsh's nodes and elements, as CalculiX reads them.\n*NODE, NSET=NALL\n")
        out.writelines(f"{n}, {x:.12g}, {y:.12g}, {z:.12g}\n" for n, (x, y, z) in sorted(nodes.items()) if n in used_set)
        for etype in ("C3D20", "C3D15"):
            group = [e for e in elements if e[1] == etype]
            if not group:
                continue
            out.write(f"*ELEMENT, TYPE={'C3D20R' if etype == 'C3D20' else etype}, ELSET=BODY\n")
            for eid, _, conn in group:
                for k in range(0, len(conn), 15):  # at most 16 entries a line
                    lead = f"{eid}, " if k == 0 else ""
                    tail = "," if k + 15 < len(conn) else ""
                    out.write(lead + ", ".join(map(str, conn[k:k + 15])) + tail + "\n")

    def nset(name, ids):
        lines = [f"*NSET, NSET={name}"]
        lines += [", ".join(map(str, ids[k:k + 16])) for k in range(0, len(ids), 16)]
        return "\n".join(lines) + "\n"

    with open("sets.inp", "w") as out:
        out.write(nset("FIXED", fixed) + nset("FREE", free) + nset("MID", mid))
    pressure_mpa = p["pressure"] / 1000.0
    with open("pressure.inp", "w") as out:
        out.writelines(f"{eid}, P{k}, {pressure_mpa:.10g}\n" for eid, _, k, _, _ in sorted(cavity))

    # 3. The fibre.
    fibre = p["fibre_diameter"] > 0
    if fibre:
        text, fibre_ids, fibre_xyz, rest = lay_fibre(p, nodes, outer, radius, cap, cap + length,
                                                     max(nodes) + 1, max(e[0] for e in elements) + 1)
    else:
        text, fibre_ids, fibre_xyz, rest = "** No fibre.\n", [], [], []
    open("fibre.inp", "w").write(text)
    open("fibre_output.inp", "w").write("*NODE PRINT, NSET=FIBRE\nU\n" if fibre else "** No fibre.\n")

    # 4. The deck and the solve.
    values = {
        "case_line": " ".join(f"{k}={p[k]:g}" for k in PARAMETERS),
        "c10": f"{p['c10']:.10g}", "c20": f"{p['c20']:.10g}", "d1": f"{p['d1']:.10g}",
        "pressure_mpa": f"{pressure_mpa:.10g}", "first_increment": f"{p['max_increment']:g}", "min_increment": f"{min(p['min_increment'], p['max_increment']):g}",
        "max_increments": "1000", "max_increment": f"{p['max_increment']:g}",
    }
    deck = open(template).read()
    deck = re.sub(r"\{\{(\w+)\}\}", lambda m: values[m.group(1)], deck)
    open("actuator.inp", "w").write(deck)
    # One thread per case unless told: softsweep runs `jobs` cases side by side.
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    started = time.time()
    start = time.monotonic()
    status = run([ccx, "-i", "actuator"], "ccx.log")
    seconds = time.monotonic() - start

    # 5. The responses at the last converged increment.
    # Only a .dat this solve wrote (an earlier attempt's is left as it is, and not read).
    fresh = os.path.exists("actuator.dat") and os.path.getmtime("actuator.dat") >= started - 1.0
    blocks = read_dat("actuator.dat") if fresh else []
    final = {}
    for name, t, values_ in blocks:
        final[name] = (t, values_)
    reached = final.get("FREE", (0.0, {}))[0]
    log_text = open("ccx.log", errors="replace").read()
    if status != 0 or "*ERROR" in log_text or abs(reached - 1.0) > 1e-6:
        fail(f"ccx did not reach the full pressure (load factor {reached:g}): {last_error('ccx.log')}")
    u_free = final["FREE"][1]
    elongation = sum(u[2] for u in u_free.values()) / len(u_free)
    rot = []
    for n, u in u_free.items():
        x, y, _ = nodes[n]
        if math.hypot(x, y) > 0.5 * radius:
            rot.append(math.remainder(math.atan2(y + u[1], x + u[0]) - math.atan2(y, x), 2 * math.pi))
    twist = math.degrees(sum(rot) / len(rot))
    u_mid = final["MID"][1]
    radial = sum(math.hypot(nodes[n][0] + u[0], nodes[n][1] + u[1]) - math.hypot(nodes[n][0], nodes[n][1])
                 for n, u in u_mid.items()) / len(u_mid)
    force = 0.0
    if fibre:
        u_f = final["FIBRE"][1]
        for i, (l0, k) in enumerate(rest):
            a = [fibre_xyz[i][d] + u_f[fibre_ids[i]][d] for d in range(3)]
            b = [fibre_xyz[i + 1][d] + u_f[fibre_ids[i + 1]][d] for d in range(3)]
            force = max(force, k * (math.dist(a, b) - l0))
    increments = len([1 for name, _, _ in blocks if name == "FREE"])
    results = {
        "elongation": elongation, "twist": twist, "radial_expansion": radial, "fibre_force": force,
        "increments": increments, "ccx_seconds": seconds, "nodes": len(used),
    }
    with open(results_file + ".tmp", "w") as out:
        json.dump(results, out)
    os.replace(results_file + ".tmp", results_file)


if __name__ == "__main__":
    main()
