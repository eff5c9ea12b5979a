//! Response surfaces and sensitivity: fits against statsmodels (fixtures of
//! scripts/make_fixtures.py), seed 002's polynomial regressions, desirability optima with known
//! answers, Sobol indices of the Ishigami function against SALib and the analytic values, and
//! a Box-Behnken design of the robot end to end on CPU and GPU.

mod common;
use softsweep::studies::rsm::analysis::ModelChoice;
use softsweep::studies::rsm::ols::{fit, Order, Term};
use softsweep::studies::rsm::optimize::Goal;
use softsweep::studies::rsm::{study, GoalArg, Request};
use std::path::{Path, PathBuf};

fn fixture(name: &str) -> serde_json::Value {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/doe").join(name);
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

fn vec_f(v: &serde_json::Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap_or(f64::NAN)).collect()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

#[test]
fn ols_matches_statsmodels_to_1e_9() {
    let f = fixture("ols.json");
    for c in f["cases"].as_array().unwrap() {
        let name = c["name"].as_str().unwrap();
        let x: Vec<Vec<f64>> = c["x"].as_array().unwrap().iter().map(vec_f).collect();
        let y = vec_f(&c["y"]);
        let terms: Vec<Term> = c["terms"].as_array().unwrap().iter().map(|t| Term(t.as_array().unwrap().iter().map(|p| p.as_u64().unwrap() as u8).collect())).collect();
        let r = fit(&x, &y, &terms).unwrap();
        assert!(r.aliased.is_empty(), "{name}");
        let check = |what: &str, got: &[f64], want: &[f64]| {
            assert_eq!(got.len(), want.len(), "{name} {what}");
            for (g, w) in got.iter().zip(want) {
                assert!(rel(*g, *w) < 1e-9 || (g - w).abs() < 1e-12, "{name} {what}: {g} vs {w}");
            }
        };
        check("params", &r.coef, &vec_f(&c["params"]));
        check("bse", &r.se(), &vec_f(&c["bse"]));
        check("tvalues", &r.t(), &vec_f(&c["tvalues"]));
        check("pvalues", &r.p_values(), &vec_f(&c["pvalues"]));
        let (fv, fp) = r.f_overall();
        check("scalars", &[r.r2(), r.r2_adj(), fv, fp, r.press(), r.mse()], &[
            c["rsquared"].as_f64().unwrap(),
            c["rsquared_adj"].as_f64().unwrap(),
            c["fvalue"].as_f64().unwrap(),
            c["f_pvalue"].as_f64().unwrap(),
            c["ess_press"].as_f64().unwrap(),
            c["mse_resid"].as_f64().unwrap(),
        ]);
        assert_eq!(r.df_res as f64, c["df_resid"].as_f64().unwrap());
    }
}

fn write_csv(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn request(source: PathBuf, responses: &[&str], model: ModelChoice, factors: &[&str], out: PathBuf) -> Request {
    Request {
        source,
        responses: responses.iter().map(|s| s.to_string()).collect(),
        model,
        factors: factors.iter().map(|s| s.to_string()).collect(),
        goals: vec![],
        desirability: None,
        accept_status: vec![],
        seed: 1,
        out,
    }
}

#[test]
fn seed002_quartics_are_exact_interpolants_with_numpy_turning_points() {
    let f = fixture("seed002_quartic.json");
    let dir = tempfile::tempdir().unwrap();
    let tables = [("triangle", "3,4.04\n6,3.36\n9,5.45\n12,3.41\n15,3.41\n"), ("square", "3,3.95\n6,4.56\n9,5.65\n12,3.46\n15,3.03\n")];
    for (shape, rows) in tables {
        let csv = write_csv(dir.path(), &format!("{shape}.csv"), &format!("theta_w_deg,elongation_mm\n{rows}"));
        let out = dir.path().join(shape);
        let s = study(&request(csv, &["elongation_mm"], ModelChoice::Poly(4), &["theta_w_deg"], out.clone())).unwrap();
        let a = &s.analyses[0];
        // Exact interpolation: said in words, R^2 = 1, no residual degrees of freedom.
        assert!(a.notes.iter().any(|n| n.contains("exact interpolant")), "{:?}", a.notes);
        assert!((a.statistics["r2"] - 1.0).abs() < 1e-12);
        assert_eq!(a.statistics["df_residual"], 0.0);
        assert!(a.coded.iter().all(|c| c.se.is_nan() && c.p.is_nan()), "no standard errors without residual df");
        // Turning points and maximum as numpy's polyfit + roots give them.
        let want_tp = vec_f(&f[shape]["turning_points"]);
        let got_tp: Vec<f64> = a.turning_points.iter().map(|t| t.at).collect();
        assert_eq!(got_tp.len(), want_tp.len(), "{shape}");
        for (g, w) in got_tp.iter().zip(&want_tp) {
            assert!((g - w).abs() < 1e-8, "{shape}: turning point {g} vs {w}");
        }
        assert_eq!(a.turning_points.iter().map(|t| t.kind.as_str()).collect::<Vec<_>>(), ["minimum", "maximum", "minimum"]);
        let (at, v) = a.maximum_in_range.unwrap();
        assert!((at - want_tp[1]).abs() < 1e-8 && (v - f[shape]["values"][1].as_f64().unwrap()).abs() < 1e-9, "{shape}: max {v} at {at}");
        // The actual-unit polynomial is numpy's (coefficients highest power first).
        let np = vec_f(&f[shape]["coefficients_high_first"]);
        for (i, c) in a.actual.iter().enumerate() {
            let want = np[np.len() - 1 - i];
            assert!(rel(c.estimate, want) < 1e-9, "{shape}: {} {} vs {want}", c.term, c.estimate);
        }
        assert!(out.join("rsm.md").exists() && out.join("fit-elongation_mm-theta_w_deg.png").exists());
        let md = std::fs::read_to_string(out.join("rsm.md")).unwrap();
        assert!(md.contains("exact interpolant") && md.contains("Turning points"));
    }
}

/// y1 = 1 + A and y2 = 1 - A on a 3 x 3 grid over A, B (exact linear data).
fn two_linear(dir: &Path) -> PathBuf {
    let mut t = String::from("A,B,y1,y2\n");
    for a in [-1.0, 0.0, 1.0] {
        for b in [-1.0, 0.0, 1.0] {
            t += &format!("{a},{b},{},{}\n", 1.0 + a, 1.0 - a);
        }
    }
    write_csv(dir, "lin.csv", &t)
}

#[test]
fn desirability_of_two_linear_responses_has_the_analytic_optimum() {
    let dir = tempfile::tempdir().unwrap();
    let csv = two_linear(dir.path());
    // Both maximised over their observed ranges [0, 2]: d1 = (1 + A) / 2, d2 = (1 - A) / 2,
    // D = sqrt(1 - A^2) / 2, largest (0.5) at A = 0 for every B; within 1 % of it where
    // sqrt(1 - A^2) >= 0.99, |A| <= 0.1411.
    let mut r = request(csv.clone(), &[], ModelChoice::Order(Order::Linear), &["A", "B"], dir.path().join("d1"));
    r.goals = vec![GoalArg::Maximize("y1".into()), GoalArg::Maximize("y2".into())];
    let s = study(&r).unwrap();
    let o = s.optimum.as_ref().unwrap();
    assert!(o.actual[0].abs() < 1e-6, "A = {}", o.actual[0]);
    assert!((o.score - 0.5).abs() < 1e-10);
    let a_half = (1.0f64 - 0.99 * 0.99).sqrt();
    // The dense sample's grid step is 2/200 = 0.01 in A.
    assert!((o.flatness[0].high - a_half).abs() < 0.011 && (o.flatness[0].low + a_half).abs() < 0.011, "{:?}", o.flatness[0]);
    assert!((o.flatness[1].low + 1.0).abs() < 1e-12 && (o.flatness[1].high - 1.0).abs() < 1e-12, "B does not matter: {:?}", o.flatness[1]);
    // Importances 1 and 3: maximise ln(1 + A) + 3 ln(1 - A): A = -1/2.
    let toml = r#"
[[goal]]
response = "y1"
goal = "maximize"
lower = 0.0
upper = 2.0
importance = 1
[[goal]]
response = "y2"
goal = "maximize"
importance = 3
"#;
    let dfile = write_csv(dir.path(), "d.toml", toml);
    let mut r = request(csv.clone(), &[], ModelChoice::Order(Order::Linear), &["A", "B"], dir.path().join("d2"));
    r.desirability = Some(dfile);
    let o = study(&r).unwrap().optimum.unwrap();
    assert!((o.actual[0] + 0.5).abs() < 1e-6, "A = {}", o.actual[0]);
    assert_eq!(o.criteria[1].goal, Goal::Maximize);
    // Weight 2 on y1: maximise 2 ln(1 + A) + ln(1 - A): A = 1/3.
    let toml = "[[goal]]\nresponse = \"y1\"\ngoal = \"maximize\"\nweight = 2\n[[goal]]\nresponse = \"y2\"\ngoal = \"maximize\"\n";
    let mut r = request(csv.clone(), &[], ModelChoice::Order(Order::Linear), &["A", "B"], dir.path().join("d3"));
    r.desirability = Some(write_csv(dir.path(), "w.toml", toml));
    let o = study(&r).unwrap().optimum.unwrap();
    assert!((o.actual[0] - 1.0 / 3.0).abs() < 1e-6, "A = {}", o.actual[0]);
    // A target: y1 = 1.5 at A = 0.5.
    let mut r = request(csv.clone(), &[], ModelChoice::Order(Order::Linear), &["A", "B"], dir.path().join("d4"));
    r.goals = vec![GoalArg::Target("y1".into(), 1.5), GoalArg::Maximize("y2".into())];
    let o = study(&r).unwrap().optimum.unwrap();
    // D = sqrt(d1 d2) with d1 = (1 + A) / 1.5 below the target and d2 = (1 - A) / 2: the
    // product (1 + A)(1 - A) grows towards A = 0, so the optimum is A = 0, below the target.
    assert!(o.actual[0].abs() < 1e-6, "A = {}", o.actual[0]);
    // One response maximised alone: a linear model's optimum is a corner (A = 1).
    let mut r = request(csv, &[], ModelChoice::Order(Order::Linear), &["A", "B"], dir.path().join("d5"));
    r.goals = vec![GoalArg::Maximize("y1".into())];
    let o = study(&r).unwrap().optimum.unwrap();
    assert_eq!(o.actual[0], 1.0);
    assert!((o.score - 2.0).abs() < 1e-12);
}

#[test]
fn desirability_file_errors_name_the_file_and_key() {
    let dir = tempfile::tempdir().unwrap();
    let csv = two_linear(dir.path());
    for (toml, want) in [
        ("[[goal]]\nresponse = \"y1\"\ngoal = \"maximise\"\n", ":3:8"),
        ("[[goal]]\nresponse = \"y1\"\ngoal = \"target\"\n", "goal[1].target"),
        ("[[goal]]\nresponse = \"y1\"\ngoal = \"maximize\"\nimportance = 9\n", "goal[1].importance"),
        ("[[goal]]\nresponse = \"y1\"\ngoal = \"maximize\"\nlower = 3\nupper = 1\n", "goal[1].upper"),
        ("[[goal]]\nresponse = \"y9\"\ngoal = \"maximize\"\n", "no response column `y9`"),
        ("[[goal]]\nresponse = \"y1\"\ngoal = \"maximize\"\ncolour = 1\n", "unknown field"),
    ] {
        let mut r = request(csv.clone(), &[], ModelChoice::Order(Order::Linear), &["A", "B"], dir.path().join("e"));
        r.desirability = Some(write_csv(dir.path(), "bad.toml", toml));
        let e = study(&r).unwrap_err().to_string();
        assert!(e.contains(want), "{toml}: {e}");
        assert!(e.contains("bad.toml") || e.contains("lin.csv"), "{e}");
    }
}

#[test]
fn rows_without_a_value_or_with_a_failed_status_are_left_out_and_counted() {
    let dir = tempfile::tempdir().unwrap();
    let mut t = String::from("A,B,y,status\n");
    for (i, a) in [-1.0, 0.0, 1.0].iter().enumerate() {
        for (j, b) in [-1.0, 0.0, 1.0].iter().enumerate() {
            let (y, st) = match (i, j) {
                (0, 0) => ("0".to_string(), "event_missing"),
                (2, 2) => ("NaN".to_string(), "max_steps"),
                _ => (format!("{}", 2.0 + a - 0.5 * b), "ok"),
            };
            t += &format!("{a},{b},{y},{st}\n");
        }
    }
    let csv = write_csv(dir.path(), "c.csv", &t);
    let s = study(&request(csv.clone(), &["y"], ModelChoice::Order(Order::Linear), &["A", "B"], dir.path().join("o"))).unwrap();
    let a = &s.analyses[0];
    assert_eq!(a.n, 7);
    assert_eq!(a.left_out.get("event_missing"), Some(&1));
    assert_eq!(a.left_out.get("max_steps"), Some(&1));
    // The 0 of the censored row was not fitted: the fit is exact.
    assert!((a.coded[1].estimate - 1.0).abs() < 1e-12 && (a.coded[2].estimate + 0.5).abs() < 1e-12);
    // --keep-status fits it (and the exact fit is gone).
    let mut r = request(csv, &["y"], ModelChoice::Order(Order::Linear), &["A", "B"], dir.path().join("o2"));
    r.accept_status = vec!["event_missing".into()];
    let s = study(&r).unwrap();
    assert_eq!(s.analyses[0].n, 8);
    assert!(s.analyses[0].statistics["ss_residual"] > 0.1);
}

#[test]
fn a_cubic_in_a_box_behnken_design_is_aliased_and_named() {
    let dir = tempfile::tempdir().unwrap();
    let d = softsweep::scene::design::box_behnken(3, 3);
    let mut t = String::from("A,B,C,y\n");
    for (i, p) in d.iter().enumerate() {
        let y = 1.0 + p[0] - 2.0 * p[1] * p[2] + 0.5 * p[0] * p[0] + 0.01 * (i as f64 * 1.7).sin();
        t += &format!("{},{},{},{y}\n", p[0], p[1], p[2]);
    }
    let csv = write_csv(dir.path(), "bbd.csv", &t);
    let s = study(&request(csv, &["y"], ModelChoice::Auto, &["A", "B", "C"], dir.path().join("o"))).unwrap();
    let a = &s.analyses[0];
    let cubic = a.summaries.iter().find(|m| m.order == Order::Cubic).unwrap();
    // In a Box-Behnken design A^3 = A (every level is -1, 0 or 1) and A^2B, ... are aliased.
    assert!(cubic.aliased.contains(&"A^3".to_string()), "{:?}", cubic.aliased);
    assert!(a.sequential.iter().any(|r| r.source == "Cubic vs Quadratic" && r.aliased));
    assert_eq!(a.suggested, Some(Order::Quadratic), "{}", a.suggestion);
    assert_eq!(a.model, "quadratic");
    // The sequential table's sums of squares add up to the total (uncorrected).
    let total: f64 = a.sequential.iter().filter(|r| r.source != "Residual").map(|r| r.ss).sum::<f64>() + a.sequential.last().unwrap().ss;
    let y2: f64 = t.lines().skip(1).map(|l| l.rsplit(',').next().unwrap().parse::<f64>().unwrap().powi(2)).sum();
    assert!(rel(total, y2) < 1e-10, "{total} vs {y2}");
}

fn ishigami(x: &[f64]) -> f64 {
    x[0].sin() + 7.0 * x[1].sin().powi(2) + 0.1 * x[2].powi(4) * x[0].sin()
}

fn ishigami_y(n: usize, second: bool) -> Vec<f64> {
    use softsweep::scene::design::{saltelli, saltelli_skip};
    let pi = std::f64::consts::PI;
    saltelli(n, 3, second, saltelli_skip(n)).iter().map(|p| ishigami(&p.iter().map(|c| c * pi).collect::<Vec<_>>())).collect()
}

#[test]
fn sobol_estimates_equal_salib_on_the_same_sample() {
    use softsweep::studies::sobol::{indices, SobolOptions};
    let f = fixture("sobol.json");
    let names: Vec<String> = ["x1", "x2", "x3"].iter().map(|s| s.to_string()).collect();
    for (second, key) in [(true, "second"), (false, "first")] {
        let want = &f["ishigami_salib"][key];
        let y = ishigami_y(256, second);
        let st = vec!["ok".to_string(); y.len()];
        let s = indices("y", &names, &y, &st, second, SobolOptions::default()).unwrap();
        for (j, fi) in s.first_and_total.iter().enumerate() {
            assert!((fi.s1 - want["S1"][j].as_f64().unwrap()).abs() < 1e-12, "{key} S1[{j}] {} vs {}", fi.s1, want["S1"][j]);
            assert!((fi.st - want["ST"][j].as_f64().unwrap()).abs() < 1e-12, "{key} ST[{j}]");
            // Bootstrap intervals draw other resamples than numpy's: same size, not the same digits.
            let (c, w) = (fi.s1_conf, want["S1_conf"][j].as_f64().unwrap());
            assert!(c > 0.5 * w && c < 2.0 * w, "{key} S1_conf[{j}] {c} vs SALib's {w}");
        }
        for (q, p) in s.second.iter().enumerate() {
            assert!((p.s2 - want["S2"][q].as_f64().unwrap()).abs() < 1e-12, "S2[{q}]");
        }
    }
}

#[test]
fn sobol_indices_of_ishigami_cover_the_analytic_values() {
    use softsweep::studies::sobol::{indices, SobolOptions};
    // Analytic (a = 7, b = 0.1): S1 = 0.3139, 0.4424, 0; ST = 0.5576, 0.4424, 0.2437.
    let s1 = [0.3139, 0.4424, 0.0];
    let st = [0.5576, 0.4424, 0.2437];
    let names: Vec<String> = ["x1", "x2", "x3"].iter().map(|s| s.to_string()).collect();
    let y = ishigami_y(4096, false);
    let status = vec!["ok".to_string(); y.len()];
    let s = indices("y", &names, &y, &status, false, SobolOptions { resamples: 200, conf_level: 0.95, seed: 1 }).unwrap();
    for (j, f) in s.first_and_total.iter().enumerate() {
        assert!((f.s1 - s1[j]).abs() <= f.s1_conf, "S1[{j}] = {} ± {} vs {}", f.s1, f.s1_conf, s1[j]);
        assert!((f.st - st[j]).abs() <= f.st_conf, "ST[{j}] = {} ± {} vs {}", f.st, f.st_conf, st[j]);
        assert!(f.s1_conf < 0.05 && f.st_conf < 0.05, "intervals of N = 4096 are narrow: {f:?}");
    }
    // A missing row drops its base point, counted by status.
    let mut y2 = y.clone();
    y2[7] = f64::NAN;
    let mut st2 = status.clone();
    st2[7] = "max_steps".into();
    let s = indices("y", &names, &y2, &st2, false, SobolOptions::default()).unwrap();
    assert_eq!((s.n, s.dropped.get("max_steps")), (4095, Some(&1)));
}

const BBD: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/sweeps/robot-bbd.toml");

fn run_bbd(backend: softsweep::backend::BackendChoice, out: &Path) -> Result<softsweep::sweep::RunReport, softsweep::error::Error> {
    let job = softsweep::sweep::Job { backend, run: softsweep::sweep::RunOptions { out: Some(out.to_path_buf()), quiet: true, ..Default::default() }, ..Default::default() };
    softsweep::sweep::run_path(Some(Path::new(BBD)), &job)
}

fn column(dir: &Path, name: &str) -> Vec<String> {
    let mut rd = csv::Reader::from_path(dir.join("results.csv")).unwrap();
    let c = rd.headers().unwrap().iter().position(|h| h == name).unwrap();
    rd.records().map(|r| r.unwrap()[c].to_string()).collect()
}

#[test]
fn robot_box_behnken_runs_end_to_end_with_a_surface() {
    let dir = tempfile::tempdir().unwrap();
    let cpu = dir.path().join("cpu");
    let rep = run_bbd(softsweep::backend::BackendChoice::Cpu, &cpu).unwrap();
    assert_eq!(rep.summary["cases"], 13);
    assert_eq!(rep.summary["design"]["kind"], "box-behnken");
    let out = dir.path().join("rsm");
    let mut r = request(cpu.clone(), &["j_vol"], ModelChoice::Auto, &[], out.clone());
    r.goals = vec![GoalArg::Maximize("j_vol".into())];
    let s = study(&r).unwrap();
    assert_eq!(s.data.factors.iter().map(|f| f.name.as_str()).collect::<Vec<_>>(), ["input.amplitude", "input.period", "valves.k3"]);
    assert!(s.data.factors[2].log);
    let a = &s.analyses[0];
    assert_eq!(a.n + a.left_out.values().sum::<usize>(), 13);
    let o = s.optimum.as_ref().unwrap();
    // The optimum is inside the box and its prediction is the fit's value there.
    for (v, f) in o.actual.iter().zip(&s.data.factors) {
        assert!(*v >= f.low - 1e-12 && *v <= f.high + 1e-12);
    }
    assert!(rel(o.predictions[0].value, o.score) < 1e-12);
    for name in ["rsm.md", "rsm.json", "coefficients.csv", "anova.csv", "surface-j_vol-input_amplitude-input_period.png", "surface-j_vol-input_amplitude-valves_k3.png", "surface-j_vol-input_period-valves_k3.png"] {
        assert!(out.join(name).exists(), "{name}");
    }
    // The GPU runs the same design: the same statuses and J_vol to the kernels' tolerance.
    let gpu = dir.path().join("gpu");
    match run_bbd(softsweep::backend::BackendChoice::Gpu, &gpu) {
        Ok(_) => {
            assert_eq!(column(&cpu, "status"), column(&gpu, "status"));
            assert_eq!(column(&cpu, "x_valves.k3"), column(&gpu, "x_valves.k3"));
            for (c, g) in column(&cpu, "j_vol").iter().zip(column(&gpu, "j_vol")) {
                let (c, g): (f64, f64) = (c.parse().unwrap(), g.parse().unwrap());
                assert!((c - g).abs() <= 1e-6 * c.abs().max(1e-3), "{c} vs {g}");
            }
            let s = study(&request(gpu.clone(), &["j_vol"], ModelChoice::Auto, &[], dir.path().join("rsm-gpu"))).unwrap();
            assert_eq!(s.analyses[0].model, a.model);
        }
        Err(e) => {
            assert!(!common::require_gpu(), "SOFTSWEEP_REQUIRE_GPU=1 but: {e}");
            eprintln!("SKIP (GPU half): {e}");
        }
    }
}

#[test]
fn sobol_and_rsm_commands_run_on_design_runs() {
    use std::process::Command;
    let dir = tempfile::tempdir().unwrap();
    let scene = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/sweeps/robot-sobol.toml")).unwrap().replace("samples = 1024", "samples = 16");
    let path = dir.path().join("s.toml");
    std::fs::write(&path, scene).unwrap();
    let run = dir.path().join("run");
    let o = Command::new(common::bin()).args(["run"]).arg(&path).arg("--out").arg(&run).arg("--quiet").output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = Command::new(common::bin()).arg("sobol").arg(&run).args(["--response", "j_vol"]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(run.join("sobol/sobol.json")).unwrap()).unwrap();
    let idx = &j["indices"][0];
    assert_eq!(idx["first_and_total"].as_array().unwrap().len(), 3);
    assert_eq!(idx["second"].as_array().unwrap().len(), 3);
    let dropped: u64 = idx["dropped"].as_object().unwrap().values().map(|v| v.as_u64().unwrap()).sum();
    assert_eq!(idx["n"].as_u64().unwrap() + dropped, 16);
    let csv = std::fs::read_to_string(run.join("sobol/sobol.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 3 * 2 + 3);
    // sobol on a run that is not a Sobol design, and rsm's argument errors, are clear.
    // Bad input: a clear message, exit 2, nothing written.
    std::fs::remove_dir_all(run.join("sobol")).unwrap();
    for (args, want) in [
        (vec!["sobol", "--response", "nope"], "no response column `nope`"),
        (vec!["rsm", "--response", "j_vol", "--model", "quartic"], "expected auto, linear, 2fi, quadratic or cubic"),
        (vec!["rsm", "--response", "j_vol", "--target", "j_vol"], "expected COLUMN=VALUE"),
        (vec!["rsm", "--response", "nope"], "no response column `nope`"),
        (vec!["rsm", "--response", "j_vol", "--degree", "3"], "a polynomial of degree 3 is a model in one factor"),
    ] {
        let o = Command::new(common::bin()).arg(args[0]).arg(&run).args(&args[1..]).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: {err}");
        assert!(!run.join("rsm").exists() && !run.join("sobol").exists(), "{args:?} wrote output");
    }
    // rsm on the Sobol run (a space-filling design fits as well as any).
    let o = Command::new(common::bin()).arg("rsm").arg(&run).args(["--response", "j_vol", "--model", "quadratic", "--maximize", "j_vol"]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("optimum (maximize j_vol)"));
    assert!(run.join("rsm/rsm.md").exists());
}

#[test]
fn seed001_study_design_file_to_desirability_optimum() {
    // The seed's workflow: the 17-run Box-Behnken of Table IV as a design file, one (here
    // synthetic) simulation per distinct run, then two responses to maximise together. Force
    // rises with CS and frequency falls with it, both linear: the desirability optimum is
    // inside the CS range (the seed's 62.455 mm^2 is such a flat maximum), at the corners of
    // BT and TT that both responses prefer.
    let dir = tempfile::tempdir().unwrap();
    let design = dir.path().join("design.csv");
    let o = std::process::Command::new(common::bin()).args(["design", concat!(env!("CARGO_MANIFEST_DIR"), "/sweeps/seed001-bbd.toml"), "--out"]).arg(&design).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("17 runs, 13 distinct points"));
    let text = std::fs::read_to_string(&design).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let c = |n: &str| head.iter().position(|h| *h == n).unwrap();
    let mut out = format!("{},force,frequency\n", head.join(","));
    let (mut sum, mut count) = ([0.0; 3], 0u32);
    let (mut fs, mut gs) = (vec![], vec![]);
    for l in lines {
        let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
        let (bt, cs, tt, reps) = (v[c("BT")], v[c("CS")], v[c("TT")], v[c("replicates")] as u32);
        for (s, x) in sum.iter_mut().zip([bt, cs, tt]) {
            *s += reps as f64 * x;
        }
        count += reps;
        let force = 1.0 + 0.02 * cs + 0.3 * bt - 0.1 * tt;
        let freq = 3.0 - 0.025 * cs + 0.2 * bt - 0.2 * tt;
        out += &format!("{l},{force},{freq}\n");
        fs.push(force);
        gs.push(freq);
    }
    // Table IV's means over the 17 runs.
    assert_eq!(count, 17);
    assert!((sum[0] / 17.0 - 2.25).abs() < 1e-12 && (sum[1] / 17.0 - 64.0).abs() < 1e-12 && (sum[2] / 17.0 - 4.0).abs() < 1e-12);
    let results = write_csv(dir.path(), "results.csv", &out);
    let mut r = request(results, &[], ModelChoice::Auto, &["BT", "CS", "TT"], dir.path().join("rsm"));
    r.goals = vec![GoalArg::Maximize("force".into()), GoalArg::Maximize("frequency".into())];
    let s = study(&r).unwrap();
    assert!(s.analyses.iter().all(|a| a.model == "linear"), "exact linear data: the linear model");
    let o = s.optimum.unwrap();
    assert_eq!((o.actual[0], o.actual[2]), (3.0, 2.5), "BT high and TT low suit both");
    // Analytic: L and U are the observed ranges (over the 13 runs, which hold no corner of the
    // box); at BT = 3, TT = 2.5 both responses may exceed U somewhere, where d clips at 1. Where
    // neither clips, D^2 = d1 d2 is proportional to (f - f_lo)(g - g_lo), a downward parabola
    // in CS.
    let f = |cs: f64| 1.0 + 0.02 * cs + 0.3 * 3.0 - 0.1 * 2.5;
    let g = |cs: f64| 3.0 - 0.025 * cs + 0.2 * 3.0 - 0.2 * 2.5;
    let mm = |v: &[f64]| v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
    let ((flo, fhi), (glo, ghi)) = (mm(&fs), mm(&gs));
    let (a1, b1) = (0.02, f(0.0) - flo);
    let (a2, b2) = (-0.025, g(0.0) - glo);
    let cs_opt = -(a1 * b2 + a2 * b1) / (2.0 * a1 * a2);
    assert!(cs_opt > 40.0 && cs_opt < 88.0 && f(cs_opt) < fhi && g(cs_opt) < ghi, "no clipping at the optimum");
    assert!((o.actual[1] - cs_opt).abs() < 1e-4, "CS = {} vs analytic {cs_opt}", o.actual[1]);
}

// ---- issue 34: hostile inputs ----

fn rsm_cli(args: &[&str]) -> std::process::Output {
    std::process::Command::new(common::bin()).arg("rsm").args(args).output().unwrap()
}

/// The design workflow of docs/RSM.md: `softsweep design` (a face-centred CCD in wall and a
/// log-coded k), the user types the as-built wall of the first run over the nominal one and
/// adds the FEM's y = 10 wall + 3 ln k. Returns the results CSV.
fn edited_ccd(dir: &Path) -> PathBuf {
    let toml = dir.join("d.toml");
    std::fs::write(&toml, "[sweep]\ndesign = \"central-composite\"\nalpha = \"face\"\n[[sweep.factors]]\nkey = \"wall\"\nlow = 4.0\nhigh = 6.0\n[[sweep.factors]]\nkey = \"k\"\nlow = 0.01\nhigh = 1.0\nlog = true\n").unwrap();
    let o = std::process::Command::new(common::bin()).arg("design").arg(&toml).arg("--out").arg(dir.join("design.csv")).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(dir.join("design.json").exists(), "the coding sidecar");
    let mut rd = csv::Reader::from_path(dir.join("design.csv")).unwrap();
    let head: Vec<String> = rd.headers().unwrap().iter().map(String::from).collect();
    let c = |n: &str| head.iter().position(|h| h == n).unwrap();
    let mut out = format!("{},y\n", head.join(","));
    for (i, r) in rd.records().enumerate() {
        let mut r: Vec<String> = r.unwrap().iter().map(String::from).collect();
        if i == 0 {
            r[c("wall")] = "4.1".into();
        }
        let (wall, k): (f64, f64) = (r[c("wall")].parse().unwrap(), r[c("k")].parse().unwrap());
        out += &format!("{},{}\n", r.join(","), 10.0 * wall + 3.0 * k.ln());
    }
    write_csv(dir, "results.csv", &out)
}

fn actual(a: &softsweep::studies::rsm::analysis::Analysis, term: &str) -> f64 {
    a.actual.iter().find(|c| c.term == term).unwrap_or_else(|| panic!("no term {term} in {:?}", a.actual.iter().map(|c| &c.term).collect::<Vec<_>>())).estimate
}

#[test]
fn edited_factor_values_are_fitted_with_the_design_coding() {
    let dir = tempfile::tempdir().unwrap();
    let results = edited_ccd(dir.path());
    // The sidecar gives k's log coding; the edited wall = 4.1 is fitted, not x_wall = -1.
    let s = study(&request(results.clone(), &["y"], ModelChoice::Order(Order::Linear), &["wall", "k"], dir.path().join("o1"))).unwrap();
    assert!(s.data.factors[1].log && s.data.factors[1].coding_from == "design.json", "{:?}", s.data.factors[1]);
    let a = &s.analyses[0];
    assert!((a.statistics["r2"] - 1.0).abs() < 1e-12, "R^2 {}", a.statistics["r2"]);
    assert!((actual(a, "wall") - 10.0).abs() < 1e-9, "wall {}", actual(a, "wall"));
    assert!((actual(a, "ln(k)") - 3.0).abs() < 1e-9, "ln k {}", actual(a, "ln(k)"));
    assert!(actual(a, "1").abs() < 1e-9);
    // Without the sidecar, the coding is stated on the command line ...
    std::fs::remove_file(dir.path().join("design.json")).unwrap();
    for spec in ["k=0.01..1:log", "k:log"] {
        let s = study(&request(results.clone(), &["y"], ModelChoice::Order(Order::Linear), &["wall", spec], dir.path().join("o2"))).unwrap();
        let a = &s.analyses[0];
        assert!((actual(a, "wall") - 10.0).abs() < 1e-9 && (actual(a, "ln(k)") - 3.0).abs() < 1e-9, "{spec}: {:?}", a.actual);
    }
    // ... and the optimum of a curved response lies where the fit in ln k puts it: y = -(ln k
    // - ln 0.0442)^2 is maximal at k = 0.0442.
    let mut t = std::fs::read_to_string(&results).unwrap();
    let head: Vec<String> = t.lines().next().unwrap().split(',').map(String::from).collect();
    let kc = head.iter().position(|h| h == "k").unwrap();
    t = t.lines().enumerate().map(|(i, l)| if i == 0 { format!("{l},z\n") } else { let k: f64 = l.split(',').nth(kc).unwrap().parse().unwrap(); format!("{l},{}\n", -(k.ln() - 0.0442f64.ln()).powi(2)) }).collect();
    let curved = write_csv(dir.path(), "curved.csv", &t);
    let mut r = request(curved, &["z"], ModelChoice::Order(Order::Quadratic), &["wall", "k=0.01..1:log"], dir.path().join("o3"));
    r.goals = vec![GoalArg::Maximize("z".into())];
    let o = study(&r).unwrap().optimum.unwrap();
    assert!((o.actual[1] - 0.0442).abs() < 1e-4, "k at the optimum {}", o.actual[1]);
    // Stated linear, the fit differs: the coding is part of the model.
    let s = study(&request(results, &["y"], ModelChoice::Order(Order::Linear), &["wall", "k:linear"], dir.path().join("o4"))).unwrap();
    assert!(s.analyses[0].statistics["r2"] < 0.99);
}

#[test]
fn a_run_folder_uses_its_coded_column_only_where_it_agrees() {
    // A run folder's summary.json defines the coding and results.csv has x_wall; the user
    // edited row 2's wall to an as-built 4.37 (x_wall still says -1).
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("run");
    std::fs::create_dir(&run).unwrap();
    std::fs::write(run.join("summary.json"), r#"{"design": {"kind": "full-factorial", "factors": [{"key": "wall", "low": 4.0, "high": 6.0, "log": false, "unit": "mm"}]}}"#).unwrap();
    // x_wall is exact; wall is rounded for display (5.33 for x = 1/3).
    let rows = [(-1.0, "4"), (-1.0, "4.37"), (1.0 / 3.0, "5.33"), (1.0, "6"), (0.0, "5")];
    let mut t = "case,x_wall,replicates,status,wall,y\n".to_string();
    for (i, (x, w)) in rows.iter().enumerate() {
        let wall: f64 = if *w == "5.33" { 5.0 + 1.0 / 3.0 } else { w.parse().unwrap() };
        t += &format!("{i},{x},1,ok,{w},{}\n", 2.0 * wall);
    }
    std::fs::write(run.join("results.csv"), t).unwrap();
    let s = study(&request(run.clone(), &["y"], ModelChoice::Order(Order::Linear), &[], dir.path().join("o"))).unwrap();
    assert_eq!(s.data.x.iter().map(|p| p[0]).collect::<Vec<_>>()[2], 1.0 / 3.0, "the exact coded value where the display rounds");
    assert!((s.data.x[1][0] - (2.0 * (4.37 - 4.0) / 2.0 - 1.0)).abs() < 1e-15, "the edited value: {}", s.data.x[1][0]);
    assert_eq!(s.data.edited.get("wall"), Some(&1));
    assert!((actual(&s.analyses[0], "wall") - 2.0).abs() < 1e-9);
    assert!((s.analyses[0].statistics["r2"] - 1.0).abs() < 1e-12);
}

#[test]
fn hostile_factor_cells_are_data_errors_with_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    for (cell, want) in [("NaN", "expected a finite number"), ("inf", "expected a finite number"), ("1e309", "expected a finite number"), ("-1e309", "expected a finite number"), ("x", "expected a number")] {
        let p = write_csv(dir.path(), "h.csv", &format!("a,y\n1,1\n2,3\n{cell},2\n4,5\n"));
        let o = rsm_cli(&[p.to_str().unwrap(), "--factors", "a", "--response", "y", "--out", dir.path().join("o").to_str().unwrap()]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{cell}: {err}");
        assert!(err.contains("h.csv:4:") && err.contains(want) && err.contains(&format!("`{cell}`")) && !err.contains("panicked"), "{cell}: {err}");
    }
    // Factor values near the top of floating point: fitted or refused, never a panic.
    for vals in [["1e307", "1.2e307", "1.5e307", "1.7e307"], ["-1.7e308", "-1e308", "1e308", "1.7e308"]] {
        let p = write_csv(dir.path(), "big.csv", &format!("a,y\n{},1\n{},3\n{},2\n{},5\n", vals[0], vals[1], vals[2], vals[3]));
        let o = rsm_cli(&[p.to_str().unwrap(), "--factors", "a", "--response", "y", "--out", dir.path().join("o").to_str().unwrap()]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(matches!(o.status.code(), Some(0) | Some(2)) && !err.contains("panicked"), "{vals:?}: {err}");
    }
    // Line numbers are the file's: a quoted cell over two lines, CRLF and CR-only line ends.
    for (name, nl) in [("lf.csv", "\n"), ("crlf.csv", "\r\n"), ("cr.csv", "\r")] {
        let text = ["a,y,note", "1,1,\"two\nlines\"", "2,3,x", "z,2,x", "4,5,x", ""].join(nl);
        let p = write_csv(dir.path(), name, &text);
        let o = rsm_cli(&[p.to_str().unwrap(), "--factors", "a", "--response", "y"]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(&format!("{name}:5:")), "{name}: {err}");
    }
}

#[test]
fn degree_is_bounded_and_needs_distinct_points() {
    let dir = tempfile::tempdir().unwrap();
    let p = write_csv(dir.path(), "d.csv", "a,y\n1,1\n2,3\n3,2\n4,5\n4,6\n");
    for d in ["18446744073709551615", "1000000000", "100000", "11", "0"] {
        let o = rsm_cli(&[p.to_str().unwrap(), "--factors", "a", "--response", "y", "--degree", d]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{d}: {err}");
        assert!(err.contains("1..=10") && !err.contains("panicked"), "{d}: {err}");
    }
    // Degree 4 has 5 terms and the data 4 distinct values of a (5 rows).
    let o = rsm_cli(&[p.to_str().unwrap(), "--factors", "a", "--response", "y", "--degree", "4", "--out", dir.path().join("o").to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("4 distinct values of `a`") && err.contains("at most degree 3"), "{err}");
    let s = study(&request(p, &["y"], ModelChoice::Poly(3), &["a"], dir.path().join("o"))).unwrap();
    assert_eq!(s.analyses[0].fit.as_ref().unwrap().p(), 4);
}

#[test]
fn constant_and_hugely_scaled_responses() {
    let dir = tempfile::tempdir().unwrap();
    let p = write_csv(dir.path(), "c.csv", "a,y\n1,2\n2,2\n3,2\n4,2\n");
    let e = study(&request(p, &["y"], ModelChoice::Auto, &["a"], dir.path().join("o"))).unwrap_err().to_string();
    assert!(e.contains("does not vary") && e.contains("value 2"), "{e}");
    // The same data at 1e300, 1e-300 and 1: the same R^2, F and p, finite standard errors.
    let base = [1.0, 3.0, 2.0, 5.0, 4.5, 7.0];
    let stats = |scale: f64| {
        let t: String = std::iter::once("a,y\n".to_string()).chain(base.iter().enumerate().map(|(i, v)| format!("{},{:e}\n", i + 1, v * scale))).collect();
        let p = write_csv(dir.path(), "s.csv", &t);
        let s = study(&request(p, &["y"], ModelChoice::Order(Order::Linear), &["a"], dir.path().join("o"))).unwrap();
        let a = &s.analyses[0];
        let f = a.fit.as_ref().unwrap();
        (a.statistics["r2"], a.statistics["r2_pred"], f.f_overall().0, f.p_values()[1], f.se()[1] / scale, a.suggested)
    };
    let want = stats(1.0);
    assert!(want.0 > 0.8 && want.0 < 1.0);
    for scale in [1e300, 1e-300, 1e200] {
        let got = stats(scale);
        for (g, w) in [(got.0, want.0), (got.1, want.1), (got.2, want.2), (got.3, want.3), (got.4, want.4)] {
            assert!(g.is_finite() && rel(g, w) < 1e-12, "scale {scale}: {g} vs {w}");
        }
        assert_eq!(got.5, want.5, "scale {scale}");
    }
}

#[test]
fn contradictory_goals_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let p = write_csv(dir.path(), "d.csv", "a,y\n1,1\n2,3\n3,2\n4,5\n");
    for goals in [vec![GoalArg::Maximize("y".into()), GoalArg::Minimize("y".into())], vec![GoalArg::Maximize("y".into()), GoalArg::Target("y".into(), 2.0)]] {
        let mut r = request(p.clone(), &[], ModelChoice::Auto, &["a"], dir.path().join("o"));
        r.goals = goals;
        let e = study(&r).unwrap_err().to_string();
        assert!(e.contains("two goals for the response `y`"), "{e}");
    }
    let f = dir.path().join("g.toml");
    std::fs::write(&f, "[[goal]]\nresponse = \"y\"\ngoal = \"maximize\"\n[[goal]]\nresponse = \"y\"\ngoal = \"minimize\"\n").unwrap();
    let mut r = request(p, &[], ModelChoice::Auto, &["a"], dir.path().join("o"));
    r.desirability = Some(f);
    let e = study(&r).unwrap_err().to_string();
    assert!(e.contains("g.toml") && e.contains("goal[2].response"), "{e}");
}

#[test]
fn sobol_resamples_are_bounded() {
    for r in ["1000000000", "100001", "1"] {
        let o = std::process::Command::new(common::bin()).args(["sobol", "nowhere", "--response", "y", "--resamples", r]).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{r}: {err}");
        assert!(err.contains("2..=100000"), "{r}: {err}");
    }
}
