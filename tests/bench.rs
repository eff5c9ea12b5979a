//! `softsweep bench` end to end on a small scene (the full ladder on the default scene is a
//! benchmark: docs/PERFORMANCE.md), the stratified sample, presets and `--error-estimate`.

mod common;
use softsweep::studies::bench::{sample, stratified};
use std::process::Command;

fn run(args: &[&str]) -> (i32, String, String) {
    let r = Command::new(common::bin()).args(args).output().unwrap();
    (r.status.code().unwrap_or(-1), String::from_utf8_lossy(&r.stdout).into(), String::from_utf8_lossy(&r.stderr).into())
}

fn rows(path: &std::path::Path) -> Vec<std::collections::HashMap<String, String>> {
    let mut rd = csv::Reader::from_path(path).unwrap();
    let h: Vec<String> = rd.headers().unwrap().iter().map(String::from).collect();
    rd.records().map(|r| h.iter().cloned().zip(r.unwrap().iter().map(String::from)).collect()).collect()
}

#[test]
fn bench_writes_a_work_precision_study_whose_errors_fall_with_the_tolerance() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("small.toml");
    std::fs::write(&scene, common::small_scene("small", "")).unwrap();
    let out = dir.path().join("bench");
    let (code, stdout, stderr) = run(&["bench", scene.to_str().unwrap(), "--quick", "--cases", "4", "--backend", "cpu", "--out", out.to_str().unwrap(), "-q"]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("on 4 cases"), "{stdout}");
    let r = rows(&out.join("bench.csv"));
    let header: Vec<&str> = softsweep::studies::bench::report::HEADER.to_vec();
    assert_eq!(csv::Reader::from_path(out.join("bench.csv")).unwrap().headers().unwrap().iter().collect::<Vec<_>>(), header);
    // Quick ladder: two rungs each of rodas4, rodas3, dopri5, rk4, f32 (pure and laminar) and
    // the laminar model ladder.
    assert_eq!(r.len(), 14, "{r:?}");
    let num = |row: &std::collections::HashMap<String, String>, k: &str| row[k].parse::<f64>().unwrap();
    for row in &r {
        assert_eq!(row["cases"], "4");
        for k in ["wall_s", "s_per_case", "max_dj", "median_dj", "max_dt", "status_differ"] {
            let v = num(row, k);
            assert!(v.is_finite() && v >= 0.0, "{k} = {v} in {row:?}");
        }
    }
    // Per method, the tight rung is more accurate than the loose one (and costs more steps).
    for m in ["rodas4", "rodas3", "dopri5", "rk4"] {
        let f: Vec<_> = r.iter().filter(|x| x["method"] == m && x["precision"] == "f64" && x["kind"] == "solver").collect();
        assert_eq!(f.len(), 2, "{m}");
        assert!(num(f[1], "max_dj") < num(f[0], "max_dj"), "{m}: {} then {}", f[0]["max_dj"], f[1]["max_dj"]);
        assert!(num(f[1], "steps_per_case") > num(f[0], "steps_per_case"), "{m}");
    }
    // The model ladder: a larger transition pressure changes the model more.
    let lam: Vec<_> = r.iter().filter(|x| x["kind"] == "model").collect();
    assert_eq!(lam.len(), 2);
    assert!(num(lam[1], "max_dj") > num(lam[0], "max_dj"));
    let md = std::fs::read_to_string(out.join("bench.md")).unwrap();
    assert!(md.contains("| solver | rodas4 f64 cpu | rtol=1e-4 |"), "{md}");
    let png = std::fs::read(out.join("work-precision.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
}

#[test]
fn bench_rejects_bad_input_with_a_clear_error() {
    let (code, _, stderr) = run(&["bench", "/nonexistent/scene.toml", "--quick"]);
    assert_eq!(code, 2);
    assert!(stderr.contains("/nonexistent/scene.toml"), "{stderr}");
    let (code, _, stderr) = run(&["bench", "--quick", "--set", "input.period=-1"]);
    assert_eq!(code, 2);
    assert!(stderr.contains("input.period"), "{stderr}");
}

#[test]
fn bench_on_the_gpu_adds_gpu_rows_that_agree_with_the_reference() {
    let Some(ctx) = common::gpu_context() else { return };
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("small.toml");
    std::fs::write(&scene, common::small_scene("small", "")).unwrap();
    let out = dir.path().join("bench");
    let (code, _, stderr) = run(&["bench", scene.to_str().unwrap(), "--quick", "--cases", "3", "--backend", "gpu", "--out", out.to_str().unwrap(), "-q"]);
    assert_eq!(code, 0, "{stderr}");
    let r = rows(&out.join("bench.csv"));
    assert!(r.iter().all(|x| x["backend"] == "gpu"), "--backend gpu: GPU rows only");
    assert_eq!(r.len(), if ctx.f64 { 6 } else { 4 });
    for row in &r {
        assert_eq!(row["status_differ"], "0", "{row:?}");
        let dj: f64 = row["max_dj"].parse().unwrap();
        // Tight f64 rung: its solver error only; the f32 rungs (pure law) their tolerance's.
        let bound = if row["precision"] == "f64" && row["setting"] == "rtol=1e-9" { 1e-8 } else { 1e-3 };
        assert!(dj <= bound, "{row:?}");
    }
}

#[test]
fn samples_are_distinct_in_range_and_reach_the_objective() {
    let s = common::default_scene();
    let g = sample(&s, 64);
    assert_eq!(g.len(), 64);
    assert!(g.windows(2).all(|w| w[0] < w[1]) && *g.last().unwrap() < s.count());
    // Corners included: the grid sample spans every axis.
    assert_eq!((g[0], *g.last().unwrap()), (0, s.count() - 1));
    let st = stratified(&s, 32);
    assert_eq!(st.len(), 32);
    assert!(st.windows(2).all(|w| w[0] < w[1]) && *st.last().unwrap() < s.count());
    // Most of a 4 x 4 grid sample of the paper sweep has J = 0; the stratified one must reach
    // both J > 0 and J = 0 (the paper's optimum region is small valve 3 areas).
    let js: Vec<f64> = st.iter().map(|&i| s.evaluate_with(&[i], softsweep::model::Precision::F64, None).unwrap()[0].j_vol).collect();
    let pos = js.iter().filter(|j| **j > 0.0).count();
    assert!(pos >= 8 && pos < js.len(), "J > 0 in {pos} of {}", js.len());
}

#[test]
fn presets_order_speed_and_accuracy_and_the_error_estimate_lands_in_results() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("small.toml");
    std::fs::write(&scene, common::small_scene("small", "[output]\nwork = true\n")).unwrap();
    let mut steps = vec![];
    for a in ["fast", "balanced", "precise"] {
        let out = dir.path().join(a);
        let (code, _, stderr) = run(&["run", scene.to_str().unwrap(), "--accuracy", a, "--error-estimate", "--out", out.to_str().unwrap(), "-q"]);
        assert_eq!(code, 0, "{stderr}");
        let r = rows(&out.join("results.csv"));
        assert_eq!(r.len(), 6);
        let total: u64 = r.iter().map(|x| x["steps"].parse::<u64>().unwrap()).sum();
        steps.push(total);
        let errs: Vec<f64> = r.iter().map(|x| x["j_vol_err"].parse::<f64>().unwrap()).collect();
        assert!(errs.iter().all(|e| e.is_finite() && *e >= 0.0), "{errs:?}");
        let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
        assert_eq!(s["accuracy"], a);
        let max = s["error_estimate"]["max_j_vol_err"].as_f64().unwrap();
        assert_eq!(max, errs.iter().cloned().fold(0.0, f64::max));
        eprintln!("{a}: {total} steps, max j_vol_err {max:e}");
    }
    assert!(steps[0] < steps[1] && steps[1] < steps[2], "{steps:?}");
}
