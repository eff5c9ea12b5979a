//! The command model against a stand-in simulator (tests/fixtures/command/standin.py: a known
//! function of its parameters, with delays, failures, hangs, garbage or missing results on
//! the cases its plan names, and a log of every invocation).

mod common;

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::Command;

fn fixture(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/command").join(name).display().to_string()
}

/// The scene: parameters x, y; responses f, g, h; a 3 x 4 grid unless `sweep` replaces it.
fn scene(extra: &str, sweep: &str) -> String {
    let sweep = if sweep.is_empty() {
        "[sweep]\n[[sweep.axes]]\nkey = \"x\"\nvalues = [0.5, 1.0, 1.5]\n[[sweep.axes]]\nkey = \"y\"\nvalues = [0.0, 1.0, 2.0, 3.0]\n"
    } else {
        sweep
    };
    format!(
        r#"model = "command"
name = "standin"
[command]
run = ["python3", "{}", "{{parameters}}", "{{results}}"]
{extra}
[[command.parameters]]
name = "x"
unit = "mm"
[[command.parameters]]
name = "y"
unit = "kPa"
[[command.responses]]
name = "f"
[[command.responses]]
name = "g"
[[command.responses]]
name = "h"
goal = "minimize"
{sweep}"#,
        fixture("standin.py")
    )
}

struct Setup {
    _tmp: tempfile::TempDir,
    dir: PathBuf,
    scene: PathBuf,
    plan: PathBuf,
    log: PathBuf,
}

fn setup(scene_text: &str, plan: serde_json::Value) -> Setup {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().to_path_buf();
    let log = dir.join("invocations.log");
    let mut plan = plan;
    plan["log"] = serde_json::json!(log.display().to_string());
    let plan_path = dir.join("plan.json");
    std::fs::write(&plan_path, plan.to_string()).unwrap();
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, scene_text).unwrap();
    Setup { _tmp: tmp, dir, scene, plan: plan_path, log }
}

impl Setup {
    fn cmd(&self, args: &[&str]) -> Command {
        let mut c = Command::new(common::bin());
        c.args(args).env("STANDIN_PLAN", &self.plan).current_dir(&self.dir);
        c
    }
    fn run(&self, out: &str, more: &[&str]) -> std::process::Output {
        let mut args = vec!["run", self.scene.to_str().unwrap(), "--out", out, "-q"];
        args.extend_from_slice(more);
        self.cmd(&args).output().unwrap()
    }
    /// The log: (event, case, attempt, pid, time).
    fn events(&self) -> Vec<(String, usize, u32, u32, f64)> {
        let text = std::fs::read_to_string(&self.log).unwrap_or_default();
        text.lines()
            .map(|l| {
                let t: Vec<&str> = l.split_whitespace().collect();
                (t[0].to_string(), t[1].parse().unwrap(), t[2].parse().unwrap(), t[3].parse().unwrap(), t[4].parse().unwrap())
            })
            .collect()
    }
}

/// results.csv as rows of column -> text.
fn rows(path: &Path) -> Vec<BTreeMap<String, String>> {
    let mut r = csv::Reader::from_path(path).unwrap();
    let h: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    r.records().map(|rec| h.iter().cloned().zip(rec.unwrap().iter().map(String::from)).collect()).collect()
}

fn num(r: &BTreeMap<String, String>, k: &str) -> f64 {
    r[k].parse().unwrap_or_else(|_| panic!("{k} = {:?}", r[k]))
}

/// The stand-in's function.
fn known(x: f64, y: f64) -> [f64; 3] {
    [x + 2.0 * y, x * y, 1.0 + x - y + 0.5 * x * x - 0.25 * x * y + 2.0 * y * y]
}

/// Largest number of drivers alive at once, from start/end/term events.
fn max_concurrent(ev: &[(String, usize, u32, u32, f64)]) -> usize {
    let mut pts: Vec<(f64, i32)> = ev.iter().map(|e| (e.4, if e.0 == "start" { 1 } else { -1 })).collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let (mut cur, mut mx) = (0i32, 0i32);
    for (_, d) in pts {
        cur += d;
        mx = mx.max(cur);
    }
    mx as usize
}

#[test]
fn known_function_statuses_concurrency_and_work_directories() {
    let plan = serde_json::json!({ "delay": [0.05, 0.2], "fail": [2], "hang": [5], "garbage": [7], "missing": [8], "nonfinite": [9] });
    // A healthy case takes 0.05-0.2 s, the hang forever: a 3 s timeout tells them apart even
    // when a loaded 2-core machine delays a driver's start by a second (seen with 1 s).
    let s = setup(&scene("timeout = \"3s\"\njobs = 3", ""), plan);
    let out = s.run("out", &[]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let rs = rows(&s.dir.join("out/results.csv"));
    assert_eq!(rs.len(), 12);
    let expect: BTreeMap<usize, &str> = [(2, "failed"), (5, "timeout"), (7, "bad_results"), (8, "bad_results"), (9, "bad_results")].into_iter().collect();
    for r in &rs {
        let case: usize = r["case"].parse().unwrap();
        let status = expect.get(&case).copied().unwrap_or("ok");
        assert_eq!(r["status"], status, "case {case}: {r:?}");
        if status == "ok" {
            let k = known(num(r, "x"), num(r, "y"));
            for (name, v) in ["f", "g", "h"].iter().zip(k) {
                assert_eq!(num(r, name), v, "case {case} {name}");
            }
            assert_eq!(r["message"], "");
        } else {
            assert!(r["f"].is_empty(), "no value for a failed case");
        }
        assert_eq!(r["attempts"], "1");
    }
    let msg = |c: usize| rs[c]["message"].clone();
    assert!(msg(2).contains("exit code 3") && msg(2).contains("diverged at increment 7"), "{}", msg(2));
    assert!(msg(5).contains("timeout"), "{}", msg(5));
    assert!(msg(7).contains("not JSON"), "{}", msg(7));
    assert!(msg(8).contains("no results file"), "{}", msg(8));
    assert!(msg(9).contains("NaN"), "{}", msg(9));
    // Never more than `jobs` drivers at once, and the run did use them.
    let ev = s.events();
    assert_eq!(ev.iter().filter(|e| e.0 == "start").count(), 12, "each case ran once");
    let mx = max_concurrent(&ev);
    assert!((2..=3).contains(&mx), "at most 3 at once, and more than one: {mx}");
    // The hang got SIGTERM (its group was killed), so no driver is left.
    assert!(ev.iter().any(|e| e.0 == "term" && e.1 == 5));
    // keep = failed: the work directories of the failed cases stay, with the driver's files.
    for c in 0..12 {
        let w = s.dir.join(format!("out/cases/{c}"));
        assert_eq!(w.exists(), expect.contains_key(&c), "case {c}");
    }
    assert!(s.dir.join("out/cases/2/stderr.txt").exists() && s.dir.join("out/cases/2/params.json").exists());
    let p: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(s.dir.join("out/cases/2/params.json")).unwrap()).unwrap();
    assert_eq!((p["x"].as_f64(), p["y"].as_f64()), (Some(0.5), Some(2.0)));
    // The summary: statuses, timing per case, the best case by the goal (h minimised).
    let sum: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(s.dir.join("out/summary.json")).unwrap()).unwrap();
    assert_eq!(sum["status_counts"]["ok"], 7);
    let t = &sum["case_timing"];
    assert_eq!(t["cases"], 12);
    assert!(t["min_s"].as_f64().unwrap() >= 0.05 && t["max_s"].as_f64().unwrap() >= 1.0, "{t}");
    assert!(t["median_s"].as_f64().unwrap() <= t["max_s"].as_f64().unwrap());
    let best_h = rs.iter().filter(|r| r["status"] == "ok").map(|r| num(r, "h")).fold(f64::INFINITY, f64::min);
    assert_eq!(sum["best"]["h"].as_f64(), Some(best_h));
    // A run whose every chunk is kept is resumed without running anything, to the same outputs.
    assert!(s.run("kept", &["--keep-chunks"]).status.success());
    let n = s.events().len();
    assert!(s.run("kept", &["--keep-chunks", "--resume"]).status.success());
    assert_eq!(s.events().len(), n, "nothing ran again");
    assert_eq!(std::fs::read(s.dir.join("kept/results.csv")).unwrap(), std::fs::read(s.dir.join("out/results.csv")).unwrap());
    let again: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(s.dir.join("kept/summary.json")).unwrap()).unwrap();
    assert_eq!(again["status_counts"], sum["status_counts"]);
    assert_eq!(again["best"], sum["best"]);
}

#[test]
fn retries_and_the_failure_policies() {
    let one = "[sweep]\n[[sweep.axes]]\nkey = \"x\"\nvalues = [1.0, 2.0]\n[[sweep.axes]]\nkey = \"y\"\nvalues = [1.0]\n";
    let plan = serde_json::json!({ "flaky": [1] });
    // retries = 1: the flaky case is ok on its second attempt.
    let s = setup(&scene("retries = 1", one), plan.clone());
    assert!(s.run("a", &[]).status.success());
    let rs = rows(&s.dir.join("a/results.csv"));
    assert_eq!((rs[1]["status"].as_str(), rs[1]["attempts"].as_str(), rs[1]["message"].as_str()), ("ok", "2", "ok on attempt 2"));
    assert_eq!(num(&rs[1], "f"), 4.0);
    // No retries: record keeps the failure; retry runs it again once and says so.
    let s = setup(&scene("", one), plan.clone());
    assert!(s.run("rec", &[]).status.success());
    assert_eq!(rows(&s.dir.join("rec/results.csv"))[1]["status"], "failed");
    std::fs::remove_file(&s.log).unwrap();
    assert!(s.run("re", &["--on-failure", "retry"]).status.success());
    let rs = rows(&s.dir.join("re/results.csv"));
    assert_eq!(rs[1]["status"], "ok");
    assert!(rs[1]["message"].contains("run again after failed"), "{}", rs[1]["message"]);
    let sum: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(s.dir.join("re/summary.json")).unwrap()).unwrap();
    assert_eq!(sum["retried_cases"], 1);
    // abort: the run stops with an error naming the case; no results.csv.
    let out = s.run("ab", &["--on-failure", "abort"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("case 1 failed (failed)") && err.contains("exit code 3"), "{err}");
    assert!(!s.dir.join("ab/results.csv").exists());
}

/// Parameters x (swept) and y (= `y`), and the named responses.
fn inputs_outputs(y: f64, responses: &[&str]) -> String {
    let mut t = format!("[[command.parameters]]\nname = \"x\"\n[[command.parameters]]\nname = \"y\"\nvalue = {y:?}\n");
    for r in responses {
        t.push_str(&format!("[[command.responses]]\nname = \"{r}\"\n"));
    }
    t
}

#[test]
fn dakota_parameters_and_results_files() {
    let text = format!(
        r#"model = "command"
[command]
run = ["python3", "{}", "{{parameters}}", "{{results}}"]
parameters_format = "dakota"
results_format = "dakota"
keep = "all"
{}[sweep]
[[sweep.axes]]
key = "x"
values = [-1.5, 0.1, 3.0e-7]
"#,
        fixture("dakota_driver.py"),
        inputs_outputs(0.25, &["f", "g"])
    );
    let s = setup(&text, serde_json::json!({}));
    let out = s.run("d", &[]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let rs = rows(&s.dir.join("d/results.csv"));
    for r in &rs {
        assert_eq!(r["status"], "ok", "{r:?}");
        let x = num(r, "x");
        assert_eq!(num(r, "f"), x + 2.0 * 0.25);
        assert_eq!(num(r, "g"), x * 0.25);
    }
    let params = std::fs::read_to_string(s.dir.join("d/cases/2/params.in")).unwrap();
    assert!(params.contains("3.000000000000000e-07 x") && params.trim_end().ends_with("3 eval_id"), "{params}");
    assert!(std::fs::read_to_string(s.dir.join("d/cases/2/results.out")).unwrap().contains(" f\n"));
}

#[test]
fn templates_toml_parameters_and_a_shell_line() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    std::fs::write(d.join("model.inp"), "** wall = {{x}} mm\n*Pressure, {{ y }}\n** case {{case}}\n").unwrap();
    std::fs::write(d.join("driver.sh"), "#!/bin/sh\nset -e\nx=$(sed -n 's/^x = //p' params.toml)\ny=$(sed -n 's/^y = //p' params.toml)\ngrep -q \"case $SOFTSWEEP_CASE\" model.inp\necho \"{\\\"f\\\": $(python3 -c \"print($x + 2 * $y)\"), \\\"g\\\": 0, \\\"h\\\": 0}\" > \"$1\"\n").unwrap();
    let text = r#"model = "command"
[command]
run = "sh {scene_dir}/driver.sh {results} 2> err.txt"
shell = true
parameters_format = "toml"
files = ["model.inp"]
template = ["model.inp"]
work_directory = "runs/c{case}-x{x}"
keep = "all"
{}[sweep]
[[sweep.axes]]
key = "x"
values = [1.5, 4.0]
"#;
    std::fs::write(d.join("s.toml"), text.replace("{}", &inputs_outputs(2.0, &["f", "g", "h"]))).unwrap();
    let out = Command::new(common::bin()).args(["run", "s.toml", "--out", "o", "-q"]).current_dir(d).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let rs = rows(&d.join("o/results.csv"));
    assert_eq!(rs[0]["status"], "ok", "{:?}", rs[0]);
    assert_eq!(num(&rs[1], "f"), 8.0);
    let filled = std::fs::read_to_string(d.join("o/runs/c1-x4/model.inp")).unwrap();
    assert_eq!(filled, "** wall = 4 mm\n*Pressure, 2\n** case 1\n");
}

/// Cases recorded in a run folder's chunk files (one case per chunk).
fn recorded(dir: &Path) -> BTreeSet<usize> {
    std::fs::read_dir(dir.join("chunks"))
        .map(|rd| rd.filter_map(|e| e.ok()).filter_map(|e| e.file_name().to_str().and_then(|n| n.strip_prefix("c-")).and_then(|n| n.strip_suffix(".csv")).and_then(|n| n.parse().ok())).collect())
        .unwrap_or_default()
}

#[test]
fn five_kills_and_resume_run_no_finished_case_again() {
    let grid = "[sweep]\n[[sweep.axes]]\nkey = \"x\"\nvalues = [0.5, 1.0, 1.5, 2.0, 2.5, 3.0]\n[[sweep.axes]]\nkey = \"y\"\nvalues = [0.0, 1.0, 2.0, 3.0]\n";
    let plan = serde_json::json!({ "delay": [0.02, 0.12], "fail": [3], "garbage": [11] });
    let s = setup(&scene("jobs = 2", grid), plan);
    // The reference: one uninterrupted run.
    assert!(s.run("ref", &[]).status.success());
    std::fs::remove_file(&s.log).unwrap();
    let mut rng = softsweep::rng::SplitMix(7);
    let mut seen: BTreeSet<usize> = BTreeSet::new();
    let mut kills = 0;
    for round in 0..5 {
        let before = s.events().len();
        let mut child = s.cmd(&["run", s.scene.to_str().unwrap(), "--out", "cut", "-q", "--resume"]).spawn().unwrap();
        std::thread::sleep(std::time::Duration::from_millis(150 + (rng.next_f64() * 250.0) as u64));
        if child.try_wait().unwrap().is_none() {
            child.kill().unwrap();
            kills += 1;
        }
        child.wait().unwrap();
        // The drivers die with softsweep (parent-death signal): give them a moment.
        std::thread::sleep(std::time::Duration::from_millis(100));
        let ev = s.events();
        // No case recorded by an earlier round was started in this one.
        for e in &ev[before..] {
            if e.0 == "start" {
                assert!(!seen.contains(&e.1), "round {round}: case {} was recorded before and ran again", e.1);
            }
        }
        seen = recorded(&s.dir.join("cut"));
    }
    assert!(kills >= 3, "the run should still be going at most kills ({kills})");
    let out = s.run("cut", &["--resume"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let ev = s.events();
    // Every case that started more than once was cut by a kill on all but its last start.
    let mut starts: BTreeMap<usize, usize> = BTreeMap::new();
    let mut ends: BTreeMap<usize, usize> = BTreeMap::new();
    for e in &ev {
        *(if e.0 == "start" { &mut starts } else { &mut ends }).entry(e.1).or_default() += 1;
    }
    assert_eq!(starts.len(), 24, "every case ran");
    let again: Vec<usize> = starts.iter().filter(|(_, n)| **n > 1).map(|(c, _)| *c).collect();
    assert!(again.len() <= 2 * kills, "cases started again: {again:?} (at most the running ones per kill)");
    assert_eq!(std::fs::read(s.dir.join("cut/results.csv")).unwrap(), std::fs::read(s.dir.join("ref/results.csv")).unwrap(), "results.csv after kills and --resume equals the uninterrupted run byte for byte");
}

#[test]
fn sigint_stops_the_cases_and_resume_finishes() {
    let grid = "[sweep]\n[[sweep.axes]]\nkey = \"x\"\nvalues = [1.0, 2.0, 3.0]\n[[sweep.axes]]\nkey = \"y\"\nvalues = [1.0]\n";
    let s = setup(&scene("jobs = 2", grid), serde_json::json!({ "delay": [1.5, 1.5] }));
    let child = s.cmd(&["run", s.scene.to_str().unwrap(), "--out", "o", "-q"]).stderr(std::process::Stdio::piped()).spawn().unwrap();
    // Interrupt once both drivers have started (each runs 1.5 s); on a loaded machine a fixed
    // 0.5 s wait sometimes came before either had.
    let t = std::time::Instant::now();
    while s.events().iter().filter(|e| e.0 == "start").count() < 2 && t.elapsed().as_secs() < 20 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    std::thread::sleep(std::time::Duration::from_millis(100));
    // SAFETY: kill(2) on our own child.
    unsafe { libc::kill(child.id() as i32, libc::SIGINT) };
    let t = std::time::Instant::now();
    let out = child.wait_with_output().unwrap();
    assert!(t.elapsed().as_secs_f64() < 4.0, "the stop took {:?}", t.elapsed());
    assert_eq!(out.status.code(), Some(130));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("interrupted") && err.contains("--resume"), "{err}");
    let ev = s.events();
    let started: Vec<usize> = ev.iter().filter(|e| e.0 == "start").map(|e| e.1).collect();
    assert_eq!(started.len(), 2, "two jobs were running: {ev:?}");
    assert_eq!(ev.iter().filter(|e| e.0 == "term").count(), 2, "both got SIGTERM: {ev:?}");
    assert!(!s.dir.join("o/results.csv").exists());
    assert!(recorded(&s.dir.join("o")).is_empty());
    // Nothing was recorded yet: let one case finish, then a changed scene is refused by --resume.
    let child = s.cmd(&["run", s.scene.to_str().unwrap(), "--out", "o", "-q", "--resume"]).stderr(std::process::Stdio::piped()).spawn().unwrap();
    let t = std::time::Instant::now();
    while recorded(&s.dir.join("o")).is_empty() && t.elapsed().as_secs() < 20 {
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    // SAFETY: kill(2) on our own child.
    unsafe { libc::kill(child.id() as i32, libc::SIGTERM) };
    assert_eq!(child.wait_with_output().unwrap().status.code(), Some(130), "SIGTERM stops the run as Ctrl-C does");
    assert!(!recorded(&s.dir.join("o")).is_empty());
    let original = std::fs::read_to_string(&s.scene).unwrap();
    std::fs::write(&s.scene, original.replace("jobs = 2", "jobs = 2\ntimeout = \"30s\"")).unwrap();
    let out = s.run("o", &["--resume"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("belongs to another run"), "{}", String::from_utf8_lossy(&out.stderr));
    // More jobs (a bigger node) is the same run: --resume continues it.
    std::fs::write(&s.scene, original.replace("jobs = 2", "jobs = 3")).unwrap();
    let out = s.run("o", &["--resume"]);
    assert!(out.status.success());
    assert_eq!(rows(&s.dir.join("o/results.csv")).iter().filter(|r| r["status"] == "ok").count(), 3);
}

#[test]
fn a_box_behnken_design_over_the_stand_in_goes_through_rsm() {
    let design = r#"[sweep]
design = "box-behnken"
[[sweep.factors]]
key = "x"
low = 0.0
high = 2.0
[[sweep.factors]]
key = "y"
low = -1.0
high = 1.0
[[sweep.factors]]
key = "z"
low = 0.0
high = 1.0
"#;
    let text = scene("jobs = 2", design).replace("[[command.responses]]\nname = \"f\"", "[[command.parameters]]\nname = \"z\"\n[[command.responses]]\nname = \"f\"");
    let s = setup(&text, serde_json::json!({}));
    let out = s.run("bbd", &[]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(rows(&s.dir.join("bbd/results.csv")).len(), 13);
    let out = s.cmd(&["rsm", "bbd", "--response", "h", "--model", "quadratic"]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let j: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(s.dir.join("bbd/rsm/rsm.json")).unwrap()).unwrap();
    let text = j.to_string();
    // h is a quadratic in x, y, z: the quadratic model fits it exactly.
    let r2 = find_number(&j, "r2").expect("an R^2 in rsm.json");
    assert!((r2 - 1.0).abs() < 1e-9, "R^2 = {r2}: {text:.400}");
}

/// The first number under a key named `key` anywhere in `v`.
fn find_number(v: &serde_json::Value, key: &str) -> Option<f64> {
    match v {
        serde_json::Value::Object(m) => m.get(key).and_then(|x| x.as_f64()).or_else(|| m.values().find_map(|x| find_number(x, key))),
        serde_json::Value::Array(a) => a.iter().find_map(|x| find_number(x, key)),
        _ => None,
    }
}

#[test]
fn bad_command_scenes_name_the_key() {
    let cases: &[(&str, &str, &str)] = &[
        ("run = [\"python3\", \"x.py\", \"{params}\"]", "command.run[3]", "unknown placeholder `{params}`"),
        ("run = [\"no-such-program-here\"]", "command.run[1]", "not found"),
        ("run = \"python3 x.py\"", "command.run", "shell = true"),
        ("run = [\"true\"]\nwork_directory = \"../{case}\"", "command.work_directory", "inside the run's folder"),
        ("run = [\"true\"]\nwork_directory = \"cases/all\"", "command.work_directory", "{case}"),
        ("run = [\"true\"]\nresults_format = \"yaml\"", "command.results_format", "expected \"json\" or \"dakota\""),
        ("run = [\"true\"]\ntimeout = \"5 days\"", "command.timeout", "unknown time unit"),
        ("run = [\"true\"]\nfiles = [\"missing.inp\"]", "command.files[1]", "cannot read"),
        ("run = [\"true\"]\njobs = 0", "command.jobs", "expected 1 to 4096"),
    ];
    for (cmd, key, msg) in cases {
        let text = format!("model = \"command\"\n[command]\n{cmd}\n[[command.parameters]]\nname = \"x\"\nvalue = 1.0\n[[command.responses]]\nname = \"f\"\n");
        let s = setup(&text, serde_json::json!({}));
        let out = s.run("o", &[]);
        assert_eq!(out.status.code(), Some(2), "{cmd}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("scene.toml") && err.contains(&format!("`{key}`")) && err.contains(msg), "{cmd}: {err}");
        assert!(!s.dir.join("o").exists(), "{cmd}: no output folder for a refused scene");
    }
    // A template field that names no parameter: file, line and column.
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("t.inp"), "line one\n  wall = {{wal}}\n").unwrap();
    let text = "model = \"command\"\n[command]\nrun = [\"true\"]\nfiles = [\"t.inp\"]\ntemplate = [\"t.inp\"]\n[[command.parameters]]\nname = \"wall\"\nvalue = 1.0\n[[command.responses]]\nname = \"f\"\n";
    std::fs::write(tmp.path().join("s.toml"), text).unwrap();
    let out = Command::new(common::bin()).args(["check", "s.toml"]).current_dir(tmp.path()).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("t.inp:2:10") && err.contains("{{wal}}"), "{err}");
}

#[test]
fn the_worked_example_equals_the_tube_model_run_directly() {
    let tmp = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let out = Command::new(common::bin()).args(["run", root.join("sweeps/seed002-command.toml").to_str().unwrap(), "--out", "cmd", "-q"]).current_dir(tmp.path()).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    // The same grid as a tube scene, from the example's own template.
    let template = std::fs::read_to_string(root.join("sweeps/seed002-command/tube.toml")).unwrap();
    let direct = template.replace("wall = {{wall}}", "").replace("winding_angle = {{winding_angle}}", "")
        + "[[sweep.axes]]\nkey = \"tube.wall\"\nvalues = [3.0, 5.0, 7.0]\n[[sweep.axes]]\nkey = \"tube.fibre.winding_angle\"\nvalues = [3.0, 9.0, 15.0]\n";
    std::fs::write(tmp.path().join("direct.toml"), direct).unwrap();
    let out = Command::new(common::bin()).args(["run", "direct.toml", "--out", "direct", "-q"]).current_dir(tmp.path()).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let a = rows(&tmp.path().join("cmd/results.csv"));
    let b = rows(&tmp.path().join("direct/results.csv"));
    assert_eq!(a.len(), 9);
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x["status"], "ok");
        assert_eq!((num(x, "wall"), num(x, "winding_angle")), (num(y, "tube.wall"), num(y, "tube.fibre.winding_angle")));
        assert_eq!(x["elongation"], y["elongation"], "the driver passes the tube model's numbers through exactly");
        assert_eq!(x["twist"], y["twist"]);
    }
}

// ---- Hostile input and bad luck (issue 34): each test failed on the code before its fix. ----

/// A scene over one parameter `x` (values `xs`) whose driver is the shell line `line`
/// (placeholders shell-quoted); responses f, g, h.
fn shell_scene(line: &str, extra: &str, xs: &str) -> String {
    format!(
        "model = \"command\"\nname = \"sh\"\n[command]\nshell = true\nrun = {line:?}\n{extra}\n[[command.parameters]]\nname = \"x\"\n[[command.parameters]]\nname = \"y\"\nvalue = 1.0\n[[command.responses]]\nname = \"f\"\n[[command.responses]]\nname = \"g\"\n[[command.responses]]\nname = \"h\"\n[sweep]\n[[sweep.axes]]\nkey = \"x\"\nvalues = {xs}\n"
    )
}

/// Whether a process is alive (and not a zombie).
fn alive(pid: i32) -> bool {
    // SAFETY: signal 0 only checks that the process exists.
    let exists = unsafe { libc::kill(pid, 0) == 0 };
    exists && !std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default().contains(") Z")
}

#[test]
fn a_folder_softsweep_did_not_make_is_never_removed() {
    let s = setup(&scene("jobs = 1", ""), serde_json::json!({}));
    // The user's own cases/0 with their mesh, where case 0's work directory would be.
    let mine = s.dir.join("o/cases/0");
    std::fs::create_dir_all(&mine).unwrap();
    std::fs::write(mine.join("model.inp"), "*NODE\n1, 0, 0, 0\n").unwrap();
    let out = s.run("o", &[]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("cases/0") && err.contains("did not make"), "{err}");
    assert_eq!(std::fs::read_to_string(mine.join("model.inp")).unwrap(), "*NODE\n1, 0, 0, 0\n", "the user's file is kept");
    assert!(!s.dir.join("o/results.csv").exists());
    // A file there is refused as well.
    std::fs::remove_dir_all(&mine).unwrap();
    std::fs::write(&mine, "notes").unwrap();
    let out = s.run("o", &[]);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(std::fs::read_to_string(&mine).unwrap(), "notes");
    // Folders softsweep made (keep = "all") are replaced by the next run: same results.
    std::fs::remove_file(&mine).unwrap();
    let s2 = setup(&scene("keep = \"all\"", ""), serde_json::json!({}));
    assert!(s2.run("o", &[]).status.success());
    assert!(s2.dir.join("o/cases/0/.softsweep-work.json").is_file());
    let out = s2.run("o", &[]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn work_directories_never_leave_the_run_folder_through_a_link() {
    let s = setup(&scene("jobs = 1", ""), serde_json::json!({}));
    let outside = s.dir.join("outside");
    std::fs::create_dir_all(outside.join("3")).unwrap();
    std::fs::write(outside.join("3/data.txt"), "precious").unwrap();
    std::fs::create_dir_all(s.dir.join("o")).unwrap();
    std::os::unix::fs::symlink("../outside", s.dir.join("o/cases")).unwrap();
    let out = s.run("o", &[]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("symbolic link"), "{err}");
    assert_eq!(std::fs::read_to_string(outside.join("3/data.txt")).unwrap(), "precious");
    assert_eq!(std::fs::read_dir(&outside).unwrap().count(), 1, "no driver ran outside --out");
    assert!(s.events().is_empty(), "no driver started");
}

#[test]
fn binary_files_and_the_driver_are_part_of_the_run_identity() {
    let s = setup(&scene("files = [\"mesh.bin\"]\njobs = 1", ""), serde_json::json!({}));
    // Two binary files that are equal after lossy UTF-8 decoding (both invalid bytes -> U+FFFD).
    std::fs::write(s.dir.join("mesh.bin"), [0u8, 0xff, 1, 2]).unwrap();
    assert!(s.run("o", &["--keep-chunks"]).status.success());
    std::fs::write(s.dir.join("mesh.bin"), [0u8, 0xfe, 1, 2]).unwrap();
    let out = s.run("o", &["--resume"]);
    assert_eq!(out.status.code(), Some(2), "an edited binary file is another run");
    assert!(String::from_utf8_lossy(&out.stderr).contains("belongs to another run"), "{}", String::from_utf8_lossy(&out.stderr));
    // The driver script named by `run` (a copy in the scene's folder, named from it).
    std::fs::write(s.dir.join("mesh.bin"), [0u8, 0xff, 1, 2]).unwrap();
    std::fs::copy(fixture("standin.py"), s.dir.join("driver.py")).unwrap();
    let text = std::fs::read_to_string(&s.scene).unwrap().replace(&fixture("standin.py"), "{scene_dir}/driver.py");
    std::fs::write(&s.scene, text).unwrap();
    assert!(s.run("d", &["--keep-chunks"]).status.success());
    assert!(s.run("d", &["--resume", "--keep-chunks"]).status.success(), "unchanged: resumes");
    let mut drv = std::fs::read_to_string(s.dir.join("driver.py")).unwrap();
    drv.push_str("\n# edited\n");
    std::fs::write(s.dir.join("driver.py"), drv).unwrap();
    let out = s.run("d", &["--resume"]);
    assert_eq!(out.status.code(), Some(2), "an edited driver is another run: {}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn a_moved_scene_folder_resumes_its_run() {
    let s = setup(&scene("files = [\"mesh.bin\"]\njobs = 1", ""), serde_json::json!({}));
    std::fs::write(s.dir.join("mesh.bin"), [1u8, 2, 3]).unwrap();
    let out_dir = s.dir.join("runs/o");
    assert!(s.run(out_dir.to_str().unwrap(), &["--keep-chunks"]).status.success());
    let moved = s.dir.join("moved");
    std::fs::create_dir_all(&moved).unwrap();
    std::fs::copy(&s.scene, moved.join("scene.toml")).unwrap();
    std::fs::copy(s.dir.join("mesh.bin"), moved.join("mesh.bin")).unwrap();
    std::fs::remove_file(&s.log).unwrap();
    let out = s.cmd(&["run", moved.join("scene.toml").to_str().unwrap(), "--out", out_dir.to_str().unwrap(), "-q", "--resume"]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(s.events().is_empty(), "every case was resumed, none ran again");
}

#[test]
fn an_orphaned_solver_is_killed_before_its_case_runs_again() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    // First attempt: start a "solver" in a session of its own (setsid: out of the driver's
    // process group), record its pid, and hang; the solver writes a wrong result after 2 s.
    // Later attempts: write the right result after 2.5 s.
    // (`{{` and `}}` are literal braces of a command line.)
    let line = r#"if [ -e FLAG ]; then sleep 2.5; printf '{{"f": 1, "g": 2, "h": 3}}' > results.json; else touch FLAG; setsid sh -c 'echo $$ > PIDF; sleep 2; printf "{{\"f\": 999, \"g\": 2, \"h\": 3}}" > results.json; sleep 30' & sleep 60; fi"#
        .replace("FLAG", &t.join("first").display().to_string())
        .replace("PIDF", &t.join("orphan.pid").display().to_string());
    let s = setup(&shell_scene(&line, "jobs = 1", "[1.0]"), serde_json::json!({}));
    let mut child = s.cmd(&["run", s.scene.to_str().unwrap(), "--out", "o", "-q"]).spawn().unwrap();
    let t0 = std::time::Instant::now();
    while !t.join("orphan.pid").exists() && t0.elapsed().as_secs() < 20 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    std::thread::sleep(std::time::Duration::from_millis(200));
    child.kill().unwrap(); // SIGKILL: no chance to clean up
    child.wait().unwrap();
    let orphan: i32 = std::fs::read_to_string(t.join("orphan.pid")).unwrap().trim().parse().unwrap();
    assert!(alive(orphan), "the solver outlived softsweep (the situation under test)");
    let out = s.run("o", &["--resume"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    std::thread::sleep(std::time::Duration::from_millis(100));
    assert!(!alive(orphan), "the orphan was killed before the case ran again");
    let r = rows(&s.dir.join("o/results.csv"));
    assert_eq!(r[0]["f"], "1", "the case's result is the new attempt's, not the orphan's: {r:?}");
}

#[test]
fn a_timeout_kills_what_left_the_process_group() {
    let tmp = tempfile::tempdir().unwrap();
    let pidf = tmp.path().join("escaped.pid");
    let line = format!("setsid sh -c 'echo $$ > {}; sleep 60' & sleep 60", pidf.display());
    let s = setup(&shell_scene(&line, "timeout = \"1s\"\njobs = 1", "[1.0]"), serde_json::json!({}));
    let out = s.run("o", &[]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(rows(&s.dir.join("o/results.csv"))[0]["status"], "timeout");
    let pid: i32 = std::fs::read_to_string(&pidf).unwrap().trim().parse().unwrap();
    std::thread::sleep(std::time::Duration::from_millis(100));
    assert!(!alive(pid), "the setsid escape was killed with its attempt");
}

#[test]
fn names_of_the_engine_columns_are_refused() {
    let cases: &[(&str, &str, &str)] = &[
        ("[[command.parameters]]\nname = \"status\"\nvalue = 1.0", "command.parameters[2].name", "a column results.csv already has"),
        ("[[command.parameters]]\nname = \"replicates\"\nvalue = 1.0", "command.parameters[2].name", "a column"),
        ("[[command.parameters]]\nname = \"x_x\"\nvalue = 1.0", "command.parameters[2].name", "coded value"),
        ("[[command.responses]]\nname = \"x_x\"", "command.responses[2].name", "coded value"),
        ("[[command.responses]]\nname = \"i_x\"", "command.responses[2].name", "grid index"),
        ("[[command.responses]]\nname = \"run_order\"", "command.responses[2].name", "already a column"),
    ];
    for (extra, key, msg) in cases {
        let text = format!("model = \"command\"\n[command]\nrun = [\"true\"]\n[[command.parameters]]\nname = \"x\"\nvalue = 1.0\n[[command.responses]]\nname = \"f\"\n{extra}\n");
        let s = setup(&text, serde_json::json!({}));
        let out = s.cmd(&["check", "scene.toml"]).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{extra}: {err}");
        assert!(err.contains(&format!("`{key}`")) && err.contains(msg), "{extra}: {err}");
    }
    // Settings that would be silently wrong or ignored.
    let base = "model = \"command\"\n[command]\nrun = [\"true\"]\n{X}\n[[command.parameters]]\nname = \"x\"\nvalue = 1.0\n[[command.responses]]\nname = \"f\"\n";
    for (x, key, msg) in [
        ("parameters_file = \"stdout.txt\"", "command.parameters_file", "softsweep writes"),
        ("results_file = \".softsweep-work.json\"", "command.results_file", "softsweep writes"),
        ("run = [\"{scene_dir}/no-such-driver\"]", "command.run[1]", "not found"),
        ("timeout = \"1e9 h\"", "command.timeout", "at most a year"),
        // A device is no file to hash or copy (reading /dev/zero never ended).
        ("files = [\"/dev/zero\"]", "command.files[1]", "not a regular file"),
    ] {
        let text = base.replace("{X}", x).replace("run = [\"true\"]\nrun", "run");
        let s = setup(&text, serde_json::json!({}));
        let out = s.cmd(&["check", "scene.toml"]).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{x}: {err}");
        assert!(err.contains(&format!("`{key}`")) && err.contains(msg), "{x}: {err}");
    }
    // "1e3ms" is a second.
    let s = setup(&base.replace("{X}", "timeout = \"1e3ms\""), serde_json::json!({}));
    let out = s.cmd(&["check", "scene.toml"]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    // --precision f32 and --set x=nan are refused, not ignored.
    let s = setup(&base.replace("{X}", ""), serde_json::json!({}));
    for (args, msg) in [(vec!["--precision", "f32"], "--precision f32"), (vec!["--set", "x=nan"], "finite")] {
        let out = s.run("o", &args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(msg), "{args:?}: {err}");
    }
}

#[test]
fn one_output_folder_takes_one_run_at_a_time() {
    let grid = "[sweep]\n[[sweep.axes]]\nkey = \"x\"\nvalues = [1.0, 2.0]\n[[sweep.axes]]\nkey = \"y\"\nvalues = [1.0]\n";
    let s = setup(&scene("jobs = 2", grid), serde_json::json!({ "delay": [1.5, 1.5] }));
    let mut first = s.cmd(&["run", s.scene.to_str().unwrap(), "--out", "o", "-q"]).stdout(std::process::Stdio::null()).spawn().unwrap();
    let t = std::time::Instant::now();
    while s.events().is_empty() && t.elapsed().as_secs() < 20 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let out = s.run("o", &[]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("another softsweep run"), "{err}");
    assert!(first.wait().unwrap().success());
    let r = rows(&s.dir.join("o/results.csv"));
    assert_eq!(r.iter().filter(|r| r["status"] == "ok").count(), 2, "the first run is whole: {r:?}");
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(s.dir.join("o/summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status_counts"]["ok"], 2, "{summary}");
}

#[test]
fn a_shard_into_a_finished_run_retires_it() {
    let s = setup(&scene("jobs = 2", ""), serde_json::json!({}));
    assert!(s.run("o", &[]).status.success());
    assert!(s.dir.join("o/results.csv").exists());
    let out = s.run("o", &["--shard", "1/2"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    for f in ["results.csv", "summary.json", "best.csv", "report.html"] {
        assert!(!s.dir.join("o").join(f).exists(), "{f} of the finished run was left beside the part");
    }
    assert!(s.dir.join("o/part.json").exists());
    // And a whole run into the shard's folder leaves no part.json for merge to read.
    assert!(s.run("o", &[]).status.success());
    assert!(!s.dir.join("o/part.json").exists());
}

#[test]
fn too_few_file_descriptors_stop_the_run_without_recording_cases() {
    let s = setup(&scene("jobs = 200", ""), serde_json::json!({}));
    let cmd = format!("ulimit -S -n 100; ulimit -H -n 100; exec {} run {} --out o -q", common::bin(), s.scene.display());
    let out = Command::new("sh").args(["-c", &cmd]).env("STANDIN_PLAN", &s.plan).current_dir(&s.dir).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("file descriptors") && err.contains("command.jobs"), "{err}");
    assert!(recorded(&s.dir.join("o")).is_empty(), "no case recorded as failed");
}

#[test]
fn a_file_edited_during_the_run_stops_it_before_the_next_case_uses_it() {
    // The first case's driver edits the scene's input file (as a user editing a mesh while a
    // long study runs would); the next case would copy the edited file into a run whose
    // identity holds the old one's hash.
    let line = "echo edited >> {scene_dir}/input.txt; printf '{{\"f\": 1, \"g\": 2, \"h\": 3}}' > {results}";
    let s = setup(&shell_scene(line, "files = [\"input.txt\"]\njobs = 1", "[1.0, 2.0, 3.0]"), serde_json::json!({}));
    std::fs::write(s.dir.join("input.txt"), "mesh\n").unwrap();
    let out = s.run("o", &[]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("input.txt") && err.contains("changed since this run started"), "{err}");
    assert!(!s.dir.join("o/results.csv").exists(), "no results of a mixed run");
    // The edited driver is caught the same way.
    let drv = s.dir.join("driver.sh");
    std::fs::write(&drv, "echo '# edited' >> \"$0\"\nprintf '{\"f\": 1, \"g\": 2, \"h\": 3}' > \"$1\"\n").unwrap();
    let s2 = setup(&shell_scene("sh {scene_dir}/driver.sh {results}", "jobs = 1", "[1.0, 2.0, 3.0]"), serde_json::json!({}));
    std::fs::copy(&drv, s2.dir.join("driver.sh")).unwrap();
    let out = s2.run("o", &[]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("driver.sh") && err.contains("changed since this run started"), "{err}");
}
