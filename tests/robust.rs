//! `softsweep robust` (issue 7, part 4) on the paper's design (Table IV valves): zero
//! tolerance collapses to the nominal value; under the seed's 2 % tuning error the spread
//! agrees with the linearisation from the measured sensitivities; draws are reproducible.

mod common;
use softsweep::robust::{study, Distribution, RobustOptions};
use softsweep::scene::Scene;
use softsweep::sim::Precision;

fn paper_case() -> softsweep::scene::Case {
    Scene::default_scene().base.resolve()
}

fn opts(tol: f64, dist: Distribution, seed: u64, valves: Vec<usize>) -> RobustOptions {
    RobustOptions { tolerance: tol, draws: 200, distribution: dist, seed, valves }
}

#[test]
fn zero_tolerance_collapses_to_the_nominal_value() {
    let r = study(&paper_case(), &opts(0.0, Distribution::Uniform, 1, vec![]), Precision::F64, None).unwrap();
    assert_eq!(r.j_vol.n, 200);
    assert_eq!((r.j_vol.min, r.j_vol.max, r.j_vol.p5, r.j_vol.p95), (r.nominal, r.nominal, r.nominal, r.nominal));
    assert_eq!(r.j_vol.std, 0.0);
}

#[test]
fn two_percent_valve_error_spreads_j_as_the_sensitivities_predict() {
    let c = paper_case();
    let r = study(&c, &opts(0.02, Distribution::Uniform, 7, vec![]), Precision::F64, None).unwrap();
    assert_eq!(r.status_counts.get("ok"), Some(&200), "{:?}", r.status_counts);
    assert!((r.nominal - 0.15131).abs() < 1e-4, "Table IV design J {}", r.nominal);
    // Linearisation: d uniform in [-tol, tol] has sd tol / sqrt(3); J ~ J0 + sum s_i d_i.
    let lin = 0.02 / 3f64.sqrt() * r.sensitivity.iter().map(|s| s * s).sum::<f64>().sqrt();
    assert!((r.j_vol.std / lin - 1.0).abs() < 0.25, "std {} vs linearised {lin}", r.j_vol.std);
    assert!(r.j_vol.p5 < r.nominal && r.nominal < r.j_vol.p95);
    assert!(r.sensitivity.iter().all(|s| s.is_finite() && *s > 0.0), "{:?}", r.sensitivity);
    // Reproducible: the same seed gives the same draws; another seed others.
    let again = study(&c, &opts(0.02, Distribution::Uniform, 7, vec![]), Precision::F64, None).unwrap();
    assert_eq!(again.j_vol, r.j_vol);
    let other = study(&c, &opts(0.02, Distribution::Uniform, 8, vec![]), Precision::F64, None).unwrap();
    assert_ne!(other.j_vol.mean, r.j_vol.mean);
    // Only valve 2 perturbed, normally distributed: sd tol |s_2|.
    let v2 = study(&c, &opts(0.02, Distribution::Normal, 3, vec![1]), Precision::F64, None).unwrap();
    let lin2 = 0.02 * r.sensitivity[1].abs();
    assert!((v2.j_vol.std / lin2 - 1.0).abs() < 0.25, "std {} vs {lin2}", v2.j_vol.std);
    assert!(v2.draws.iter().all(|(d, _)| d[0] == 0.0 && d[2] == 0.0 && d[1] != 0.0));
}

#[test]
fn robust_cli_writes_its_files_and_refuses_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r");
    let r = std::process::Command::new(common::bin()).args(["robust", "--draws", "16", "--tolerance", "2%", "--out", out.to_str().unwrap()]).output().unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let rows = std::fs::read_to_string(out.join("robust.csv")).unwrap();
    assert_eq!(rows.lines().count(), 17);
    assert!(rows.starts_with("draw,dk1,dk2,dk3,k1,k2,k3,j_vol,v_fwd,v_rev,status,message"));
    let js: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("robust.json")).unwrap()).unwrap();
    assert_eq!(js["tolerance"], 0.02);
    assert_eq!(js["j_vol"]["n"], 16);
    for (args, want) in [(vec!["robust", "--tolerance", "two"], "expected a fraction"), (vec!["robust", "--valves", "4"], "3 valves"), (vec!["robust", "--case", "99999"], "13924 cases")] {
        let r = std::process::Command::new(common::bin()).args(&args).args(["--out", dir.path().join("x").to_str().unwrap()]).output().unwrap();
        assert_ne!(r.status.code(), Some(0));
        assert!(String::from_utf8_lossy(&r.stderr).contains(want), "{args:?}: {}", String::from_utf8_lossy(&r.stderr));
    }
}
