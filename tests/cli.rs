//! The CLI end to end on small scenes: results.csv columns and rows, summary.json,
//! trajectory.csv, and the non-monotone accumulator flag.

mod common;
use std::process::Command;

static SMALL: std::sync::LazyLock<String> = std::sync::LazyLock::new(|| common::small_scene("small", "[output]
work = true
"));

fn run(args: &[&str]) -> (i32, String, String) {
    let r = Command::new(common::bin()).args(args).output().unwrap();
    (r.status.code().unwrap_or(-1), String::from_utf8_lossy(&r.stdout).into(), String::from_utf8_lossy(&r.stderr).into())
}

#[test]
fn run_writes_results_and_summary() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("small.toml");
    std::fs::write(&scene, &*SMALL).unwrap();
    let out = dir.path().join("out");
    let (code, stdout, stderr) = run(&["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap(), "-q"]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("6 cases"), "{stdout}");
    let mut rd = csv::Reader::from_path(out.join("results.csv")).unwrap();
    let header: Vec<String> = rd.headers().unwrap().iter().map(String::from).collect();
    let expect: Vec<&str> = vec![
        "case", "i_valves.area2", "i_valves.area3", "valves.area2", "valves.area3", "k1", "k2", "k3", "j_vol", "v_fwd", "v_rev", "t_b", "t_c", "t_e", "t_f", "v1_min",
        "v1_max", "v2_min", "v2_max", "v3_min", "v3_max", "nonmonotone", "cycles", "status", "message", "steps", "rejected",
        "rhs_evals", "jac_evals",
    ];
    assert_eq!(header, expect);
    let rows: Vec<csv::StringRecord> = rd.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), 6);
    // Row-major: the last axis varies fastest.
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let a3: Vec<f64> = rows.iter().map(|r| r[col("valves.area3")].parse().unwrap()).collect();
    assert_eq!(a3, vec![1e-6, 2e-6, 3e-6, 1e-6, 2e-6, 3e-6]);
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r[0].parse::<usize>().unwrap(), i);
        // K from area by eq. 8.
        let a2: f64 = r[col("valves.area2")].parse().unwrap();
        let k2: f64 = r[col("k2")].parse().unwrap();
        assert!((k2 - 0.62 * a2 * (2.0f64 / 997.45).sqrt()).abs() < 1e-18);
        assert_eq!(r[col("k1")].parse::<f64>().unwrap(), 1.64e-6);
        assert!(!r[col("status")].is_empty());
        let j: f64 = r[col("j_vol")].parse().unwrap();
        assert!(j.is_finite());
    }
    let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["cases"], 6);
    assert_eq!(s["backend"], "cpu");
    assert_eq!(s["precision"], "f64");
    assert!(s["elapsed_s"].as_f64().unwrap() > 0.0);
    let best = &s["best"];
    let jmax = rows.iter().map(|r| r[col("j_vol")].parse::<f64>().unwrap()).fold(f64::MIN, f64::max);
    assert_eq!(best["j_vol"].as_f64().unwrap(), jmax);
    assert!(best["valves.area2"].is_number() && best["k3"].is_number());
    // No temporary files left behind: results, summary, report, 3 heatmaps x (csv, png, svg).
    let names: Vec<String> = std::fs::read_dir(&out).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert_eq!(names.len(), 12, "{names:?}");
    assert!(names.iter().all(|n| !n.starts_with('.')), "{names:?}");
}

#[test]
fn f32_run_agrees_with_f64() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("small.toml");
    std::fs::write(&scene, &*SMALL).unwrap();
    let read = |p: &str| {
        let out = dir.path().join(p);
        let (code, _, e) = run(&["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap(), "-q", "--precision", p]);
        assert_eq!(code, 0, "{e}");
        let mut rd = csv::Reader::from_path(out.join("results.csv")).unwrap();
        let h = rd.headers().unwrap().clone();
        let (j, st) = (h.iter().position(|c| c == "j_vol").unwrap(), h.iter().position(|c| c == "status").unwrap());
        rd.records().map(|r| (r.as_ref().unwrap()[j].parse::<f64>().unwrap(), r.unwrap()[st].to_string())).collect::<Vec<_>>()
    };
    let (a, b) = (read("f64"), read("f32"));
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.1, y.1);
        assert!((x.0 - y.0).abs() < 1e-4, "f64 {} vs f32 {}", x.0, y.0);
    }
}

#[test]
fn simulate_writes_a_trajectory_of_the_steady_cycle() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sim");
    let (code, stdout, stderr) =
        run(&["simulate", "--set", "valves.k2=3.05e-7", "--set", "valves.k3=4.3e-8", "--samples", "400", "--out", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{stderr}");
    assert!(stdout.contains("status ok"), "{stdout}");
    let mut rd = csv::Reader::from_path(out.join("trajectory.csv")).unwrap();
    let h: Vec<String> = rd.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(h, ["t", "u", "v1", "v2", "v3", "p1", "p2", "p3", "q1", "q2", "q3"]);
    let rows: Vec<Vec<f64>> = rd.records().map(|r| r.unwrap().iter().map(|v| v.parse().unwrap()).collect()).collect();
    assert_eq!(rows.len(), 401);
    assert_eq!(rows[0][0], 0.0);
    assert!((rows[400][0] - 2.0).abs() < 1e-12);
    // High first: u = 83 kPa in the first half, 0 in the second.
    assert_eq!(rows[10][1], 83e3);
    assert_eq!(rows[300][1], 0.0);
    // Act 1 passes V_a = 1.30 during inflation (Fig. 12).
    assert!(rows.iter().take(200).any(|r| r[2] > 1.30));
}

#[test]
fn check_reports_the_default_scene() {
    let (code, stdout, _) = run(&["check"]);
    assert_eq!(code, 0);
    assert!(stdout.contains("13924 cases"), "{stdout}");
    assert!(stdout.contains("locomotion: extender 80 / -80 deg, length 0.3 m (segment 2)"), "{stdout}");
}

#[test]
fn cases_whose_cycle_enters_a_decreasing_accumulator_region_are_flagged() {
    // Table III's Act 3 polynomial decreases for V - 1 < 0.0132. Evaluating the first cycle
    // from rest (start = "rest", cycles = 1) visits V = 1; the steady cycle at 83 kPa stays
    // above V = 1.09.
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("low.toml");
    std::fs::write(&scene, SMALL.replace("rtol = 1e-7", "rtol = 1e-7\ncycles = 1\nstart = \"rest\"").replace("values = [1.0e-5, 1.2e-5]", "values = [1.0e-5]")).unwrap();
    let out = dir.path().join("low");
    let (code, _, e) = run(&["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap(), "-q"]);
    assert_eq!(code, 0, "{e}");
    let mut rd = csv::Reader::from_path(out.join("results.csv")).unwrap();
    let nm = rd.headers().unwrap().iter().position(|c| c == "nonmonotone").unwrap();
    let flags: Vec<String> = rd.records().map(|r| r.unwrap()[nm].to_string()).collect();
    assert!(flags.iter().all(|f| f == "1"), "{flags:?}");
    let scene2 = dir.path().join("high.toml");
    std::fs::write(&scene2, &*SMALL).unwrap();
    let out2 = dir.path().join("high");
    let (code, _, _) = run(&["run", scene2.to_str().unwrap(), "--out", out2.to_str().unwrap(), "-q"]);
    assert_eq!(code, 0);
    let mut rd = csv::Reader::from_path(out2.join("results.csv")).unwrap();
    let nm = rd.headers().unwrap().iter().position(|c| c == "nonmonotone").unwrap();
    assert!(rd.records().all(|r| &r.unwrap()[nm] == "0"));
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("small.toml");
    std::fs::write(&scene, &*SMALL).unwrap();
    let mut files = vec![];
    for threads in ["1", "2"] {
        let out = dir.path().join(format!("t{threads}"));
        let r = Command::new(common::bin())
            .env("RAYON_NUM_THREADS", threads)
            .args(["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap(), "-q"])
            .output()
            .unwrap();
        assert!(r.status.success());
        files.push(std::fs::read(out.join("results.csv")).unwrap());
    }
    assert_eq!(files[0], files[1], "results.csv must be byte-identical for 1 and 2 threads");
}
