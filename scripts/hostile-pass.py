#!/usr/bin/env python3
"""A hostile user's pass over every softsweep command (issue 34's "hunt for the rest").

    scripts/hostile-pass.py [BINARY] [--keep DIR]

Runs each command with inputs that have broken CLIs elsewhere (numbers at the edges of f64
and of the integers, NaN and infinities where numbers go, empty, binary, CRLF and CR-only
files, folders where files go, symbolic links, absurd sizes), each under a time limit, and
judges the outcome: an exit status of 0 or 2 (130 for an interruption), no panic (exit 101,
"panicked" on stderr), no hang (the limit), no NaN written under an `ok` status, and a
refused command leaves no output folder behind. It prints one line per finding and the
counts; the cases it found broken are kept as regression tests in tests/hostile_input.rs
(`item17_...` onwards) and tests/command.rs.
"""
import csv
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BIN = Path(sys.argv[1]) if len(sys.argv) > 1 and not sys.argv[1].startswith("--") else ROOT / "target/release/softsweep"
LIMIT = 120

NUMBERS = ["nan", "NaN", "inf", "-inf", "1e309", "-1e309", "1e308", "-1e308", "0", "-0", "-1", "1e-320",
           "18446744073709551615", "18446744073709551616", "9223372036854775807", "-9223372036854775808",
           "1e9", "0.5", "", "x", "1,2", "0x10", " 3 ", "1e3ms"]

results = {"ok": 0, "refused": 0, "finding": 0}
findings = []


def judge(name, args, cwd, expect_out=None, stdin=None):
    """Run one case; classify it."""
    try:
        r = subprocess.run([str(BIN)] + args, cwd=cwd, capture_output=True, timeout=LIMIT, input=stdin)
    except subprocess.TimeoutExpired:
        findings.append(f"HANG  {name}: {' '.join(args)}")
        results["finding"] += 1
        return None
    err = r.stderr.decode("utf-8", "replace")
    code = r.returncode
    bad = None
    if code not in (0, 2, 130):
        bad = f"exit {code}"
    elif "panicked" in err or "RUST_BACKTRACE" in err:
        bad = "panic text"
    elif code == 2 and "error:" not in err:
        bad = "exit 2 without an error message"
    elif code == 2 and expect_out and Path(cwd, expect_out).exists() and not any(Path(cwd, expect_out).iterdir()):
        bad = "a refused command left an empty output folder"
    if bad is None and code == 0 and expect_out:
        res = Path(cwd, expect_out, "results.csv")
        if res.exists():
            with open(res, newline="") as f:
                rd = csv.DictReader(f)
                for row in rd:
                    if row.get("status") == "ok" and any(v.lower() in ("nan", "inf", "-inf") for v in row.values()):
                        bad = f"NaN/inf under status ok in results.csv (case {row.get('case')})"
                        break
    if bad:
        findings.append(f"FAIL  {name}: {' '.join(args)} -> {bad}: {err.strip()[-300:]}")
        results["finding"] += 1
    else:
        results["ok" if code == 0 else "refused"] += 1
    return r


def main():
    keep = None
    if "--keep" in sys.argv:
        keep = Path(sys.argv[sys.argv.index("--keep") + 1])
    tmp = Path(keep or tempfile.mkdtemp(prefix="softsweep-hostile-"))
    tmp.mkdir(parents=True, exist_ok=True)
    small = (ROOT / "tests/common/mod.rs").read_text()
    # The shipped scenes, as they are and with hostile values in their numeric fields.
    scenes = sorted((ROOT / "sweeps").glob("*.toml"))
    for s in scenes:
        judge(f"check {s.name}", ["check", str(s)], tmp)
        text = s.read_text()
        lines = text.splitlines()
        numeric = [i for i, l in enumerate(lines) if "=" in l and not l.strip().startswith("#")
                   and l.split("=", 1)[1].strip()[:1] in "-0123456789." and l.split("=", 1)[1].strip()]
        for i in numeric[:12]:
            for v in ["nan", "inf", "-1", "0", "1e308", "1e-320"]:
                k = lines[i].split("=", 1)[0]
                mut = lines[:]
                mut[i] = f"{k}= {v}"
                f = tmp / f"m-{s.stem}-{i}-{v}.toml"
                f.write_text("\n".join(mut) + "\n")
                judge(f"check {s.name} line {i + 1} = {v}", ["check", str(f)], tmp)
    # Scene files that are not scenes.
    for name, data in [("empty", b""), ("binary", bytes(range(256))), ("crlf", b"model = \"free\"\r\n[free]\r\nunit = 1\r\n"),
                       ("cr", b"model = \"free\"\r[free]\runit = \"mm\"\r"), ("bom", "\ufeffmodel = \"robot\"\n".encode()),
                       ("deep", b"a = " + b"[" * 100000 + b"]" * 100000), ("long", b"# " + b"x" * 10_000_000 + b"\n")]:
        f = tmp / f"{name}.toml"
        f.write_bytes(data)
        judge(f"check {name} file", ["check", str(f)], tmp)
        judge(f"run {name} file", ["run", str(f), "--out", str(tmp / f"o-{name}"), "-q"], tmp, expect_out=f"o-{name}")
    d = tmp / "a-folder.toml"
    d.mkdir(exist_ok=True)
    judge("check a folder", ["check", str(d)], tmp)
    judge("check a missing file", ["check", str(tmp / "missing.toml")], tmp)
    # Numeric flags of run.
    free = ROOT / "sweeps/paper-free.toml"
    valves = ROOT / "sweeps/paper-valves.toml"
    for flag in ["--chunk", "--shard"]:
        for v in NUMBERS + ["1/0", "0/1", "2/1", "1/18446744073709551615", "18446744073709551615/18446744073709551615"]:
            out = f"o-{flag[2:]}-{abs(hash(v))}"
            judge(f"run {flag} {v}", ["run", str(valves), flag, v, "--out", out, "-q", "--set", "valves.k2=3.05e-7", "--set", "valves.k3=4.3e-8"], tmp, expect_out=out)
    for v in NUMBERS:
        out = f"o-set-{abs(hash(v))}"
        judge(f"run --set input.period={v}", ["run", str(valves), "--set", f"input.period={v}", "--set", "valves.k2=3.05e-7", "--set", "valves.k3=4.3e-8", "--out", out, "-q"], tmp, expect_out=out)
    for prec in ["f32", "f16", ""]:
        judge(f"run --precision {prec}", ["run", str(valves), "--precision", prec, "--set", "valves.k2=3.05e-7", "--set", "valves.k3=4.3e-8", "--out", "o-prec", "-q"], tmp)
    # design, rsm, sobol on hostile data.
    dspec = tmp / "d.toml"
    dspec.write_text("[sweep]\ndesign = \"box-behnken\"\n[[sweep.factors]]\nkey = \"a\"\nlow = 1\nhigh = 2\n[[sweep.factors]]\nkey = \"b\"\nlow = 1\nhigh = 2\n[[sweep.factors]]\nkey = \"c\"\nlow = 0.01\nhigh = 1\nlog = true\n")
    judge("design box-behnken", ["design", str(dspec), "--out", str(tmp / "d.csv")], tmp)
    for n in ["0", "1", "-1", "1e6", "18446744073709551615", "nan"]:
        f = tmp / f"lhs-{n}.toml"
        f.write_text(f"[sweep]\ndesign = \"latin-hypercube\"\nsamples = {n}\n[[sweep.factors]]\nkey = \"a\"\nlow = 1\nhigh = 2\n")
        judge(f"design lhs samples={n}", ["design", str(f), "--out", str(tmp / f"lhs-{n}.csv")], tmp)
    base = "a,b,c,y\n" + "".join(f"{a},{b},{c},{a + 2 * b - c + a * b}\n" for a in (1, 1.5, 2) for b in (1, 1.5, 2) for c in (0.01, 0.1, 1))
    for name, text in [("plain", base), ("crlf", base.replace("\n", "\r\n")), ("cr", base.replace("\n", "\r")),
                       ("nan-factor", base.replace("1.5,1.5", "nan,1.5", 1)), ("inf-factor", base.replace("1.5,1.5", "inf,1.5", 1)),
                       ("huge-factor", base.replace("1.5,1.5", "1e309,1.5", 1)), ("near-max", base.replace("2,", "1e307,")),
                       ("constant-y", "a,b,y\n" + "".join(f"{a},{b},5\n" for a in (1, 2, 3) for b in (1, 2, 3))),
                       ("text-y", base.replace(",", ",", 1) + "1,1,1,abc\n"), ("ragged", base + "1,2\n"), ("header-only", "a,b,c,y\n"),
                       ("dup-header", "a,a,y\n1,2,3\n2,3,4\n3,4,5\n")]:
        f = tmp / f"rsm-{name}.csv"
        f.write_text(text)
        for extra in [[], ["--degree", "18446744073709551615"], ["--degree", "100000"], ["--maximize", "y", "--minimize", "y"]]:
            out = f"rsm-{name}-{len(extra)}"
            judge(f"rsm {name} {' '.join(extra)}", ["rsm", str(f), "--response", "y", "--factors", "a,b" + (",c" if "c," in text[:8] else ""), "--out", out] + extra, tmp)
    # sobol / merge / simulate / refine / robust / fit / bench on missing or hostile inputs.
    judge("sobol missing run", ["sobol", str(tmp / "nope"), "--response", "y"], tmp)
    judge("sobol resamples huge", ["sobol", str(tmp / "nope"), "--response", "y", "--resamples", "18446744073709551615"], tmp)
    judge("merge nothing", ["merge"], tmp)
    judge("merge missing", ["merge", str(tmp / "nope"), "--out", "m"], tmp, expect_out="m")
    judge("merge a finished run", ["merge", str(tmp / "o-prec"), "--out", "m2"], tmp, expect_out="m2")
    for v in ["nan", "-1", "1e309", "18446744073709551615"]:
        judge(f"simulate --set valves.k2={v}", ["simulate", "--set", f"valves.k2={v}", "--out", f"sim-{v}"], tmp, expect_out=f"sim-{v}")
    for what in ["valve", "accumulator"]:
        for name, text in [("empty", ""), ("crlf", "a,b\r\n1,2\r\n"), ("neg", "pressure,flow\n1000,-1\n2000,-2\n4000,-3\n"), ("nan", "pressure,flow\nnan,1\n1,2\n")]:
            f = tmp / f"fit-{what}-{name}.csv"
            f.write_text(text)
            judge(f"fit {what} {name}", ["fit", what, str(f)], tmp)
    judge("devices", ["devices"], tmp)
    # Command scenes (see tests/command.rs for the work-directory and process cases).
    cmd = tmp / "cmd.toml"
    for run_line, extra in [('["true"]', ""), ('["sh", "-c", "exit 3"]', ""), ('["true"]', 'jobs = 0'), ('["true"]', 'timeout = "1e400s"'),
                            ('["true"]', 'timeout = "-1s"'), ('["true"]', 'retries = 4294967295'), ('["true"]', 'jobs = 18446744073709551615'),
                            ('["true"]', 'parameters_file = "../x"'), ('["true"]', 'work_directory = "/tmp/{case}"'),
                            ('["{x}"]', ""), ('["true"]', 'files = ["/dev/zero"]')]:
        cmd.write_text(f"model = \"command\"\n[command]\nrun = {run_line}\n{extra}\n[[command.parameters]]\nname = \"x\"\nvalue = 1.0\n[[command.responses]]\nname = \"f\"\n")
        out = f"cmd-{abs(hash(run_line + extra))}"
        judge(f"command {run_line} {extra}", ["run", str(cmd), "--out", out, "-q"], tmp, expect_out=out)
    for f in findings:
        print(f)
    total = sum(results.values())
    print(f"hostile pass: {total} inputs: {results['ok']} ran, {results['refused']} refused with an error, {results['finding']} findings")
    return 1 if findings else 0


if __name__ == "__main__":
    sys.exit(main())
