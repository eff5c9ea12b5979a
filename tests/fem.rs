//! Seed 002's FEM (sweeps/seed002-fem.toml: gmsh + CalculiX through the command model) on
//! coarse meshes: a bare circular tube against the reduced tube model where both must agree,
//! a solve past the inflation limit that ends `failed` with CalculiX's message, and bad
//! parameters refused before anything runs.
//!
//! Skips (saying so) where `gmsh` or `ccx` is not on PATH, unless SOFTSWEEP_REQUIRE_FEM=1
//! (CI sets it; .ci/run installs Debian's gmsh and calculix-ccx).

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn on_path(program: &str) -> bool {
    Command::new(program).arg("-v").output().is_ok() || Command::new(program).arg("--version").output().is_ok()
}

/// Whether the FEM tests can run here; panics where they must and cannot.
fn fem_available() -> bool {
    let missing: Vec<&str> = ["gmsh", "ccx"].into_iter().filter(|p| !on_path(p)).collect();
    if missing.is_empty() {
        return true;
    }
    let why = format!("{} not on PATH (Debian: gmsh, calculix-ccx)", missing.join(" and "));
    assert!(std::env::var("SOFTSWEEP_REQUIRE_FEM").map(|v| v != "1").unwrap_or(true), "SOFTSWEEP_REQUIRE_FEM=1 but {why}");
    eprintln!("SKIP: {why}");
    false
}

/// The coarse actuator every test starts from: the seed's circle, no fibre, 40 mm long,
/// 8 mm elements (about 1,200 nodes), large load increments.
const COARSE: &[&str] = &["channel_sides=0", "winding_angle=9", "fibre_diameter=0", "length=40", "element_size=8", "axial_size=0", "max_increment=0.25"];

/// Runs sweeps/seed002-fem.toml with `sets` into `out`; returns the exit status and stderr.
fn run_fem(out: &Path, sets: &[&str]) -> (bool, String) {
    let mut cmd = Command::new(common::bin());
    cmd.arg("run").arg(root().join("sweeps/seed002-fem.toml")).arg("--out").arg(out).arg("-q");
    for s in sets {
        cmd.arg("--set").arg(s);
    }
    let o = cmd.output().unwrap();
    (o.status.success(), String::from_utf8_lossy(&o.stderr).into_owned())
}

fn rows(path: &Path) -> Vec<BTreeMap<String, String>> {
    let mut r = csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let head = r.headers().unwrap().clone();
    r.records().map(|rec| head.iter().zip(rec.unwrap().iter()).map(|(h, v)| (h.to_string(), v.to_string())).collect()).collect()
}

fn num(row: &BTreeMap<String, String>, key: &str) -> f64 {
    row[key].parse().unwrap_or_else(|_| panic!("{key} = {:?} is not a number", row[key]))
}

/// The reduced tube model's bare tube (A = 6.5, t = 5 mm, Yeoh 0.11 / `c20` MPa) at `kpa`.
fn tube_model(dir: &Path, c20: f64, kpa: f64) -> BTreeMap<String, String> {
    let scene = dir.join("tube.toml");
    std::fs::write(
        &scene,
        format!(
            "model = \"tube\"\nname = \"bare\"\n[tube]\nunit = \"mm\"\ninner_radius = 6.5\nwall = 5.0\nlength = 40.0\n\
             [tube.material]\nc10 = 0.11\nc20 = {c20}\nunit = \"MPa\"\n[load]\npressure = {kpa}\nunit = \"kPa\"\n[output]\nheatmaps = []\n"
        ),
    )
    .unwrap();
    let o = Command::new(common::bin()).arg("run").arg(&scene).arg("--out").arg(dir.join("tube")).arg("-q").output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    rows(&dir.join("tube/results.csv")).remove(0)
}

#[test]
fn a_coarse_bare_tube_expands_at_mid_length_as_the_tube_model_says() {
    if !fem_available() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let (ok, err) = run_fem(&tmp.path().join("fem"), COARSE);
    assert!(ok, "{err}");
    let fem = rows(&tmp.path().join("fem/results.csv"));
    assert_eq!(fem.len(), 1);
    let fem = &fem[0];
    assert_eq!(fem["status"], "ok", "{fem:?}");
    let tube = tube_model(tmp.path(), 0.02, 60.0);
    assert_eq!(tube["status"], "ok");
    // Away from the caps a closed-end tube is the Rivlin tube: the FEM's mid-length radial
    // expansion (slightly compressible, D1 = 0.01 1/MPa; measured 1.033 mm here against
    // 1.028 mm, docs/FEM.md) within 2 % of the incompressible model's.
    let (r_fem, r_tube) = (num(fem, "radial_expansion"), num(&tube, "radial_expansion"));
    assert!(((r_fem - r_tube) / r_tube).abs() < 0.02, "radial expansion: FEM {r_fem} mm, tube model {r_tube} mm");
    // No fibre, no twist (by symmetry; the mesh is not quite symmetric, so to 0.01 deg).
    assert!(num(fem, "twist").abs() < 0.01, "twist {}", num(fem, "twist"));
    // The caps bulge, so the FEM's tube lengthens more than the reduced model's plane ends.
    let (e_fem, e_tube) = (num(fem, "elongation"), num(&tube, "elongation"));
    assert!(e_fem > e_tube && e_fem < 2.0 * e_tube, "elongation: FEM {e_fem} mm, tube model {e_tube} mm");
    assert_eq!(num(fem, "fibre_force"), 0.0);
    assert!(num(fem, "increments") >= 4.0 && num(fem, "nodes") > 500.0, "{fem:?}");
    // keep = "failed": an ok case leaves no work directory behind.
    assert!(!tmp.path().join("fem/cases/0").exists());
}

#[test]
fn a_solve_past_the_inflation_limit_ends_failed_with_calculix_message() {
    if !fem_available() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    // A neo-Hookean bare tube has an inflation limit below 100 kPa (the tube model says
    // `limit_point` at 150 kPa): CalculiX cuts its increments down to the smallest allowed.
    let tube = tube_model(tmp.path(), 0.0, 150.0);
    assert_eq!(tube["status"], "limit_point");
    let mut sets = COARSE.to_vec();
    sets.extend(["c20=0", "pressure=150", "max_increment=0.5", "min_increment=0.02"]);
    let (ok, err) = run_fem(&tmp.path().join("fem"), &sets);
    assert!(ok, "a failed case is a result, not a failed run: {err}");
    let fem = rows(&tmp.path().join("fem/results.csv"));
    let fem = &fem[0];
    assert_eq!(fem["status"], "failed", "{fem:?}");
    assert!(fem["message"].contains("did not reach the full pressure") && fem["message"].contains("*ERROR"), "{:?}", fem["message"]);
    assert!(fem["elongation"] == "NaN" || fem["elongation"].is_empty(), "{fem:?}");
    // The failed case's work directory stays, with CalculiX's files to look at.
    assert!(tmp.path().join("fem/cases/0/actuator.inp").exists() && tmp.path().join("fem/cases/0/ccx.log").exists());
}

#[test]
fn bad_parameters_are_refused_before_anything_runs() {
    // No FEM needed: the scene is refused at parse, naming the file and the key.
    let tmp = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(root().join("sweeps/seed002-fem.toml")).unwrap();
    // The scene beside a copy of its driver's folder (the parse hashes the driver and files).
    std::fs::create_dir(tmp.path().join("seed002-fem")).unwrap();
    for f in ["fem_driver.py", "actuator.geo", "deck.inp"] {
        std::fs::copy(root().join("sweeps/seed002-fem").join(f), tmp.path().join("seed002-fem").join(f)).unwrap();
    }
    for (from, to, key, expect) in [
        ("name = \"wall\"\nunit = \"mm\"\nvalue = 5.0", "name = \"wall\"\nunit = \"mm\"\nvalue = -1.0", "command.parameters[3].value", "expected a value in [0.1, inf], got -1"),
        ("values = [3, 4, 5, 6, 0]", "values = [3, 4, 2, 0]", "sweep.axes[1].values", "channel_sides: expected one of 0, 3, 4"),
        ("values = [3.0, 6.0, 9.0, 12.0, 15.0]", "values = [3.0, 90.0]", "sweep.axes[2].values", "winding_angle: expected a value in [0.5, 89.5], got 90"),
    ] {
        assert!(text.contains(from), "{from}");
        let scene = tmp.path().join("seed002-fem.toml");
        std::fs::write(&scene, text.replace(from, to)).unwrap();
        let out = tmp.path().join("out");
        let o = Command::new(common::bin()).arg("run").arg(&scene).arg("--out").arg(&out).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{to}: {err}");
        assert!(err.contains(&*scene.display().to_string()) && err.contains(key) && err.contains(expect), "{to}: {err}");
        assert!(!out.exists(), "{to}: the refused run made {}", out.display());
    }
    // --set is checked the same way, naming the option.
    let (ok, err) = run_fem(&tmp.path().join("out"), &["channel_sides=2"]);
    assert!(!ok && err.contains("--set channel_sides=2") && err.contains("expected one of 0, 3"), "{err}");
    assert!(!tmp.path().join("out").exists());
}
