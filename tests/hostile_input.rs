//! What hostile input and bad luck must not break (issue 20): one regression test per item of
//! the issue (`itemNN_...`), then fuzz-style properties over the scene parser, the command
//! line's numeric flags and the fit readers: exit 2 or success, never a panic (exit 101), and
//! never a NaN under a status that carries an objective.

mod common;
use proptest::prelude::*;
use std::path::{Path, PathBuf};
use std::process::Command;

fn run(args: &[&str]) -> (i32, String, String) {
    let r = Command::new(common::bin()).args(args).env("XDG_RUNTIME_DIR", std::env::temp_dir()).output().unwrap();
    (r.status.code().unwrap_or(-1), String::from_utf8_lossy(&r.stdout).into(), String::from_utf8_lossy(&r.stderr).into())
}

fn p(x: &Path) -> &str {
    x.to_str().unwrap()
}

/// The small 2 x 3 scene with `extra` appended, written to `dir/name.toml`.
fn scene(dir: &Path, name: &str, extra: &str) -> PathBuf {
    let f = dir.join(format!("{name}.toml"));
    std::fs::write(&f, common::small_scene(name, extra)).unwrap();
    f
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir).map(|r| r.map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect()).unwrap_or_default();
    v.sort();
    v
}

fn column(csv_path: &Path, name: &str) -> Vec<String> {
    let mut rd = csv::Reader::from_path(csv_path).unwrap();
    let k = rd.headers().unwrap().iter().position(|h| h == name).unwrap_or_else(|| panic!("no column {name}"));
    rd.records().map(|r| r.unwrap()[k].to_string()).collect()
}

#[test]
fn item01_a_run_removes_only_files_it_wrote() {
    let dir = tempfile::tempdir().unwrap();
    let s = scene(dir.path(), "s", "");
    let out = dir.path().join("d");
    std::fs::create_dir_all(out.join("chunks")).unwrap();
    for (f, text) in [("chunks/my-notes.txt", "x"), (".config.tmp-backup", "y"), ("notes.csv", "z"), ("chunks/.c-1.csv.tmp", "w")] {
        std::fs::write(out.join(f), text).unwrap();
    }
    for extra in [&[][..], &["--keep-chunks"][..], &["--chunk", "2"][..]] {
        let mut a = vec!["run", p(&s), "--out", p(&out), "-q"];
        a.extend_from_slice(extra);
        let (code, _, err) = run(&a);
        assert_eq!(code, 0, "{err}");
        for (f, text) in [("chunks/my-notes.txt", "x"), (".config.tmp-backup", "y"), ("notes.csv", "z"), ("chunks/.c-1.csv.tmp", "w")] {
            assert_eq!(std::fs::read_to_string(out.join(f)).unwrap(), text, "{f} after {extra:?}");
        }
    }
    // A user's file that happens to be named like a chunk is refused, not overwritten.
    std::fs::write(out.join("chunks/c-0000000000000.csv"), "mine").unwrap();
    let (code, _, err) = run(&["run", p(&s), "--out", p(&out), "-q"]);
    assert_eq!(code, 2);
    assert!(err.contains("c-0000000000000.csv") && err.contains("not one"), "{err}");
    assert_eq!(std::fs::read_to_string(out.join("chunks/c-0000000000000.csv")).unwrap(), "mine");
}

#[test]
fn item02_the_failure_policy_is_part_of_the_run_identity() {
    let dir = tempfile::tempdir().unwrap();
    // Every case fails (a step budget far too small), so record and retry differ.
    let text = common::small_scene("f", "").replace("rtol = 1e-7", "rtol = 1e-7\nmax_steps = 50");
    let s = dir.path().join("f.toml");
    std::fs::write(&s, text).unwrap();
    let out = dir.path().join("o");
    let (code, _, err) = run(&["run", p(&s), "--precision", "f32", "--chunk", "2", "--keep-chunks", "--out", p(&out), "-q"]);
    assert_eq!(code, 0, "{err}");
    let before = std::fs::read(out.join("results.csv")).unwrap();
    let (code, _, err) = run(&["run", p(&s), "--precision", "f32", "--chunk", "2", "--resume", "--on-failure", "retry", "--out", p(&out), "-q"]);
    assert_eq!(code, 2, "a resume under another policy must be refused");
    assert!(err.contains("another run") && err.contains("failure policy"), "{err}");
    assert_eq!(std::fs::read(out.join("results.csv")).unwrap(), before);
    // Shards written under two policies do not merge.
    let (a, b) = (dir.path().join("p1"), dir.path().join("p2"));
    assert_eq!(run(&["run", p(&s), "--precision", "f32", "--shard", "1/2", "--out", p(&a), "-q"]).0, 0);
    assert_eq!(run(&["run", p(&s), "--precision", "f32", "--shard", "2/2", "--on-failure", "retry", "--out", p(&b), "-q"]).0, 0);
    let m = dir.path().join("m");
    let (code, _, err) = run(&["merge", p(&a), p(&b), "--out", p(&m)]);
    assert_eq!(code, 2);
    assert!(err.contains("another run") && err.contains("failure policy"), "{err}");
    assert!(!m.exists(), "a refused merge leaves no folder");
}

#[test]
fn item03_a_failed_finish_never_leaves_one_runs_files_beside_anothers() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o");
    // Run A finishes (heatmaps of j_vol).
    let a = scene(dir.path(), "a", "[output]\nheatmaps = [\"j_vol\"]\n");
    assert_eq!(run(&["run", p(&a), "--out", p(&out), "-q"]).0, 0);
    assert!(out.join("heatmap-j_vol.png").exists() && out.join("summary.json").exists());
    // Run B (another scene, heatmaps of v_fwd) fails while publishing: a folder sits where its
    // figure goes.
    std::fs::create_dir_all(out.join("heatmap-v_fwd.png").join("blocker")).unwrap();
    let b = dir.path().join("b.toml");
    std::fs::write(&b, common::small_scene("b", "[output]\nheatmaps = [\"v_fwd\"]\n").replace("period = 2.0", "period = 3.0")).unwrap();
    let (code, _, err) = run(&["run", p(&b), "--out", p(&out), "-q"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("heatmap-v_fwd.png"), "{err}");
    // Nothing of A is left to be read as B's: A's summary and files went before B's first file.
    let left = names(&out);
    assert!(!left.contains(&"summary.json".to_string()), "{left:?}");
    assert!(!left.iter().any(|f| f.starts_with("heatmap-j_vol")), "{left:?}");
    // The results there are B's (period 3 s: its t_f differ from A's).
    let (code, _, err) = run(&["run", p(&a), "--out", p(&dir.path().join("a2")), "-q"]);
    assert_eq!(code, 0, "{err}");
    assert_ne!(std::fs::read(out.join("results.csv")).unwrap(), std::fs::read(dir.path().join("a2").join("results.csv")).unwrap());
    // With the blocker gone, B finishes and its outputs are complete.
    std::fs::remove_dir_all(out.join("heatmap-v_fwd.png")).unwrap();
    assert_eq!(run(&["run", p(&b), "--out", p(&out), "-q"]).0, 0);
    let sum: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(sum["scene"]["name"], "b");
    for f in sum["files"].as_array().unwrap() {
        assert!(out.join(f.as_str().unwrap()).exists(), "{f}");
    }
}

/// A CSV file in `dir`.
fn data(dir: &Path, name: &str, text: &str) -> String {
    let f = dir.join(name);
    std::fs::write(&f, text).unwrap();
    f.to_str().unwrap().to_string()
}

/// Table III's actuator 1 in kPa at V = 1.00 .. 1.45.
fn table3_csv() -> String {
    let mut s = String::from("V,pressure [kPa]\n");
    for i in 0..10 {
        let x = 0.05 * i as f64;
        let p = 100.0 * (1.60 * x + 5.92 * x * x - 11.14 * x.powi(3) + 7.18 * x.powi(4));
        s += &format!("{},{}\n", 1.0 + x, p);
    }
    s
}

#[test]
fn item04_fits_of_absurd_magnitudes_are_data_errors() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut huge_v = String::from("V,pressure [kPa]\n");
    let mut huge_p = String::from("V,pressure [kPa]\n");
    for i in 0..20 {
        huge_v += &format!("{:e},{}\n", 1e160 * (1.0 + i as f64 / 10.0), 10 * i);
        huge_p += &format!("{},{:e}\n", 1.0 + i as f64 / 20.0, 1e307 * (1.0 + i as f64 / 20.0));
    }
    for (name, text, line) in [("v.csv", huge_v, ":2:"), ("p.csv", huge_p, ":2:")] {
        let f = data(d, name, &text);
        let (code, _, err) = run(&["fit", "accumulator", &f]);
        assert_eq!(code, 2, "{name}: {err}");
        assert!(err.contains(&format!("{name}{line}")), "{err}");
    }
    // Pressure drops that overflow once in Pa: a data error, not `K = NaN`.
    let mut v = String::from("time,dp [MPa],flow\n");
    for i in 0..100 {
        v += &format!("{},{:e},{:e}\n", i as f64 * 0.01, if i % 20 < 10 { 1e305 } else { -1e305 }, 1e-6);
    }
    let f = data(d, "valve.csv", &v);
    let (code, out, err) = run(&["fit", "valve", &f]);
    assert_eq!(code, 2, "{out}{err}");
    assert!(err.contains("valve.csv:2") && !out.contains("NaN"), "{err}");
    // The library gives the same errors (no panic inside the SVD).
    let t = softsweep::fit::Table::parse(&format!("V,p\n{}\n{}\n{}\n", "1e200,1", "2e200,2", "3e200,3"), "x.csv").unwrap();
    assert!(softsweep::fit::accumulator::fit(&t, &softsweep::fit::accumulator::AccumulatorFitOptions { unit: Some("kPa".into()), ..Default::default() }).is_err());
}

#[test]
fn item05_combinations_of_swept_values_are_checked_as_a_whole() {
    let dir = tempfile::tempdir().unwrap();
    let axes = |c: &str, a: &str| format!("[events]\ncontact = 1.12\nanchor = 1.3\n[[sweep.axes]]\nkey = \"events.contact\"\nvalues = {c}\n[[sweep.axes]]\nkey = \"events.anchor\"\nvalues = {a}\n");
    // Every combination valid, though contact 1.4 > the base anchor 1.3.
    let s = scene(dir.path(), "all", &axes("[1.35, 1.4]", "[1.5, 1.6]"));
    let (code, out, err) = run(&["check", p(&s)]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("24 cases"), "{out}");
    // Some combinations invalid: those cases get `invalid`, the others are evaluated.
    let s = scene(dir.path(), "some", &axes("[1.2, 1.45]", "[1.3, 1.5]"));
    let o = dir.path().join("some-out");
    let (code, _, err) = run(&["run", p(&s), "--out", p(&o), "-q"]);
    assert_eq!(code, 0, "{err}");
    let st = column(&o.join("results.csv"), "status");
    let (c, a) = (column(&o.join("results.csv"), "events.contact"), column(&o.join("results.csv"), "events.anchor"));
    for k in 0..st.len() {
        let bad = c[k].parse::<f64>().unwrap() >= a[k].parse::<f64>().unwrap();
        assert_eq!(st[k] == "invalid", bad, "case {k}: contact {} anchor {} status {}", c[k], a[k], st[k]);
    }
    assert!(st.iter().filter(|s| *s == "invalid").count() == 6);
    // No valid case at all: refused, naming the key.
    let s = scene(dir.path(), "none", &axes("[1.2]", "[1.15]"));
    let (code, _, err) = run(&["check", p(&s)]);
    assert_eq!(code, 2);
    assert!(err.contains("events.anchor") && err.contains("no case"), "{err}");
    // A value that no combination makes valid is refused.
    let s = scene(dir.path(), "never", &axes("[1.2, 1.7]", "[1.3, 1.5]"));
    let (code, _, err) = run(&["check", p(&s)]);
    assert_eq!(code, 2);
    assert!(err.contains("sweep.axes[3] value 2 (1.7)"), "{err}");
    // rk4's step against the period, swept together.
    let rk = "[[sweep.axes]]\nkey = \"input.period\"\nvalues = [0.5, 4.0]\n[[sweep.axes]]\nkey = \"solver.dt\"\nvalues = [1e-3, 3.0]\n";
    let text = common::small_scene("rk", rk).replace("rtol = 1e-7", "method = \"rk4\"\ndt = 1e-3");
    let s = dir.path().join("rk.toml");
    std::fs::write(&s, text).unwrap();
    let (code, out, err) = run(&["check", p(&s)]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("24 cases"), "{out}");
}

#[test]
fn item06_axis_values_that_would_collapse_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let bad = common::small_scene("c", "").replace("start = 1e-6\nstop = 3e-6\nstep = 1e-6", "start = 1e-6\nstop = 1.00000000001e-6\nstep = 1e-19");
    assert!(bad.contains("step = 1e-19"));
    let s = dir.path().join("c.toml");
    std::fs::write(&s, bad).unwrap();
    let (code, _, err) = run(&["check", p(&s)]);
    assert_eq!(code, 2);
    assert!(err.contains("sweep.axes[2].step") && err.contains("12 significant digits"), "{err}");
    // The smallest step that keeps 12 digits distinct still works.
    let ok = common::small_scene("c", "").replace("start = 1e-6\nstop = 3e-6\nstep = 1e-6", "start = 1e-6\nstop = 1.000000001e-6\nstep = 1e-16");
    std::fs::write(&s, ok).unwrap();
    let (code, out, err) = run(&["check", p(&s)]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("20 cases") || out.contains("22 cases"), "{out}");
}

#[test]
fn item07_zero_negative_and_nan_flags_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let s = scene(dir.path(), "z", "");
    let o = dir.path().join("o");
    let acc = data(dir.path(), "acc.csv", &table3_csv());
    let cases: Vec<Vec<&str>> = vec![
        vec!["run", p(&s), "--chunk", "0", "--out", p(&o)],
        vec!["run", p(&s), "--chunk", "-1", "--out", p(&o)],
        vec!["robust", p(&s), "--draws", "0", "--out", p(&o)],
        vec!["robust", p(&s), "--quantile", "NaN", "--rank", "--out", p(&o)],
        vec!["bench", p(&s), "--cases", "0", "--out", p(&o)],
        vec!["bench", p(&s), "--repeat", "0", "--out", p(&o)],
        vec!["fit", "accumulator", &acc, "--threshold", "NaN"],
        vec!["fit", "accumulator", &acc, "--threshold", "-1"],
        vec!["fit", "valve", &acc, "--trim", "NaN"],
        vec!["fit", "valve", &acc, "--trim", "-1"],
        vec!["refine", p(&s), "--coarse", "0", "--out", p(&o)],
        vec!["sobol", &acc, "--conf-level", "2"],
    ];
    for a in cases {
        let (code, _, err) = run(&a);
        assert_eq!(code, 2, "{a:?}: {err}");
        assert!(err.contains("expected"), "{a:?}: {err}");
        assert!(!o.exists(), "{a:?} wrote {o:?}");
    }
    // The scene key is refused as well.
    let s = scene(dir.path(), "zc", "[run]\nchunk = 0\n");
    assert_eq!(run(&["run", p(&s), "--out", p(&o), "-q"]).0, 2);
}

#[test]
fn item08_unbounded_requests_are_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let s = scene(dir.path(), "u", "");
    let o = dir.path().join("o");
    let acc = data(dir.path(), "acc.csv", &table3_csv());
    for a in [
        vec!["simulate", p(&s), "--samples", "100000000", "--out", p(&o)],
        vec!["robust", p(&s), "--draws", "100000000", "--out", p(&o)],
        vec!["fit", "accumulator", &acc, "--max-order", "1000"],
        vec!["simulate", p(&s), "--samples", "1000000", "--all-cycles", "--out", p(&o)],
    ] {
        let (code, _, err) = run(&a);
        assert_eq!(code, 2, "{a:?}: {err}");
        assert!(err.contains("at most") || err.contains("..="), "{a:?}: {err}");
        assert!(!o.exists());
    }
    // The order is also capped at what the data support: 4 points, at most 3 coefficients.
    let f = data(dir.path(), "few.csv", "V,p [kPa]\n1.0,0\n1.1,10\n1.2,25\n1.3,44\n");
    let (code, out, err) = run(&["fit", "accumulator", &f, "--max-order", "8", "--json"]);
    assert_eq!(code, 0, "{err}");
    let j: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(j["orders"].as_array().unwrap().len(), 3);
}

#[test]
fn item09_output_names_and_folders_are_checked_at_parse() {
    let dir = tempfile::tempdir().unwrap();
    for (text, key) in [
        (common::small_scene("x", "").replacen("name = \"x\"", "name = \"../../escaped\"", 1), "`name`"),
        (common::small_scene("x", "").replacen("name = \"x\"", "name = \"\"", 1), "`name`"),
        (common::small_scene("x", "[output]\ndir = \"\"\n"), "`output.dir`"),
    ] {
        assert!(!text.contains("name = \"x\"") || key == "`output.dir`", "the fixture names its scene");
        let s = dir.path().join("n.toml");
        std::fs::write(&s, &text).unwrap();
        let (code, _, err) = run(&["check", p(&s)]);
        assert_eq!(code, 2, "{text}");
        assert!(err.contains(key), "{err}");
    }
    assert!(!dir.path().join("escaped").exists());
}

#[test]
fn item10_spreadsheet_csv_with_a_bom_and_quoted_numbers_is_read() {
    let dir = tempfile::tempdir().unwrap();
    let plain = table3_csv();
    let mut excel = String::from("\u{feff}");
    for (i, l) in plain.lines().enumerate() {
        if i == 0 {
            excel += "\"V\",\"pressure [kPa]\"\n";
        } else {
            let (a, b) = l.split_once(',').unwrap();
            excel += &format!("\"{a}\",\"{b}\"\r\n");
        }
    }
    let a = data(dir.path(), "plain.csv", &plain);
    let b = data(dir.path(), "excel.csv", &excel);
    let (ca, oa, ea) = run(&["fit", "accumulator", &a, "--json"]);
    let (cb, ob, eb) = run(&["fit", "accumulator", &b, "--json"]);
    assert_eq!((ca, cb), (0, 0), "{ea}{eb}");
    let (ja, jb): (serde_json::Value, serde_json::Value) = (serde_json::from_str(&oa).unwrap(), serde_json::from_str(&ob).unwrap());
    assert_eq!(ja["orders"], jb["orders"]);
    assert_eq!(jb["selected"], 4);
}

#[test]
fn item11_a_file_cut_off_after_an_equals_sign_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let full = common::small_scene("cut", "");
    let at = full.find("waveform = ").unwrap() + "waveform = ".len();
    let s = dir.path().join("cut.toml");
    std::fs::write(&s, &full[..at]).unwrap();
    let (code, _, err) = run(&["check", p(&s)]);
    assert_eq!(code, 2);
    let msg = err.trim().rsplit(": ").next().unwrap();
    assert!(err.contains("cut.toml:") && msg.len() > 10 && err.contains("value"), "{err}");
}

#[test]
fn item12_errors_name_what_actually_failed() {
    let dir = tempfile::tempdir().unwrap();
    let s = scene(dir.path(), "w", "");
    // A shard killed before its part.json: the merge says the shard did not finish.
    let (a, b) = (dir.path().join("p1"), dir.path().join("p2"));
    assert_eq!(run(&["run", p(&s), "--shard", "1/2", "--out", p(&a), "-q"]).0, 0);
    assert_eq!(run(&["run", p(&s), "--shard", "2/2", "--out", p(&b), "-q"]).0, 0);
    std::fs::remove_file(b.join("part.json")).unwrap();
    let (code, _, err) = run(&["merge", p(&a), p(&b), "--out", p(&dir.path().join("m"))]);
    assert_eq!(code, 2);
    assert!(err.contains("did not finish") && err.contains("--resume") && !err.contains("not a part"), "{err}");
    // A failed write of results.csv names results.csv, not a chunk.
    let o = dir.path().join("o");
    std::fs::create_dir_all(o.join("results.csv").join("x")).unwrap();
    let (code, _, err) = run(&["run", p(&s), "--out", p(&o), "-q"]);
    assert_eq!(code, 2);
    assert!(err.contains("results.csv") && !err.contains("c-0000"), "{err}");
    // Chunks of another run appearing in a run's folder while it finishes (two runs into one
    // folder): a run's error, not a merge's.
    let (sa, sb) = (dir.path().join("sa"), dir.path().join("sb"));
    let t = common::small_scene("sa", "");
    std::fs::write(&sa, &t).unwrap();
    std::fs::write(&sb, t.replace("period = 2.0", "period = 3.0")).unwrap();
    let sw_b = softsweep::sweep::Sweep::<softsweep::models::robot::RobotModel>::parse(&std::fs::read_to_string(&sb).unwrap(), "sb", "sb").unwrap();
    let run_dir = dir.path().join("shared");
    assert_eq!(run(&["run", p(&sa), "--keep-chunks", "--out", p(&run_dir), "-q"]).0, 0);
    let fin = softsweep::sweep::finalize::Finish {
        dirs: vec![run_dir.clone()],
        chunk_size: 65_536,
        identity: "not-this-one".into(),
        backend: "cpu".into(),
        precision: softsweep::model::Precision::F64,
        device: "cpu".into(),
        threads: 1,
        on_failure: softsweep::scene::FailurePolicy::Record,
        gpu_kernel_s: None,
        gpu_pipeline_s: None,
        t0: std::time::Instant::now(),
        merging: false,
        format: softsweep::scene::TableFormat::Csv,
    };
    let e = softsweep::sweep::finalize::finalize(&sw_b, &fin, None, &run_dir, &softsweep::sweep::finalize::CellSource::Rows).unwrap_err().to_string();
    assert!(e.contains("two softsweep runs") && !e.contains("merge"), "{e}");
}

#[test]
fn item13_merge_refuses_edited_chunks_and_leaves_no_folder() {
    let dir = tempfile::tempdir().unwrap();
    let s = scene(dir.path(), "m", "");
    let (a, b) = (dir.path().join("p1"), dir.path().join("p2"));
    assert_eq!(run(&["run", p(&s), "--shard", "1/2", "--out", p(&a), "-q"]).0, 0);
    assert_eq!(run(&["run", p(&s), "--shard", "2/2", "--out", p(&b), "-q"]).0, 0);
    let chunk = std::fs::read_dir(b.join("chunks")).unwrap().next().unwrap().unwrap().path();
    let text = std::fs::read_to_string(&chunk).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let mut edited: Vec<&str> = lines.clone();
    edited[1] = "garbage,row";
    std::fs::write(&chunk, edited.join("\n") + "\n").unwrap();
    let m = dir.path().join("merged");
    let (code, _, err) = run(&["merge", p(&a), p(&b), "--out", p(&m)]);
    assert_eq!(code, 2);
    assert!(err.contains("checksum") && err.contains(chunk.file_name().unwrap().to_str().unwrap()), "{err}");
    assert!(!m.exists(), "a failed merge leaves no folder: {:?}", names(&m));
    // Restored, the parts merge.
    std::fs::write(&chunk, &text).unwrap();
    let (code, _, err) = run(&["merge", p(&a), p(&b), "--out", p(&m)]);
    assert_eq!(code, 0, "{err}");
}

#[test]
fn item14_robust_normal_draws_with_no_valve_are_invalid() {
    let dir = tempfile::tempdir().unwrap();
    let s = scene(dir.path(), "r", "");
    let o = dir.path().join("o");
    let (code, _, err) = run(&["robust", p(&s), "--distribution", "normal", "--tolerance", "99%", "--draws", "48", "--out", p(&o)]);
    assert_eq!(code, 0, "{err}");
    let st = column(&o.join("robust.csv"), "status");
    let dk: Vec<Vec<f64>> = ["dk1", "dk2", "dk3"].iter().map(|c| column(&o.join("robust.csv"), c).iter().map(|v| v.parse().unwrap()).collect()).collect();
    assert!(!st.iter().any(|s| s == "non_finite"), "{st:?}");
    for k in 0..st.len() {
        let no_valve = (0..3).any(|i| dk[i][k] <= -1.0);
        assert_eq!(st[k] == "invalid", no_valve, "draw {k}: {} {:?}", st[k], (0..3).map(|i| dk[i][k]).collect::<Vec<_>>());
    }
    assert!(st.iter().any(|s| s == "invalid"), "99 % normal errors draw some K <= 0 in 48 draws");
}

#[test]
fn item15_a_negligible_laminar_pressure_is_the_sqrt_law() {
    let dir = tempfile::tempdir().unwrap();
    let sq = scene(dir.path(), "sq", "");
    let lam = scene(dir.path(), "lam", "[laminar]\npressure = 1e-300\nshape = \"smooth\"\n");
    for prec in ["f64", "f32"] {
        let (a, b) = (dir.path().join(format!("a{prec}")), dir.path().join(format!("b{prec}")));
        assert_eq!(run(&["run", p(&sq), "--precision", prec, "--out", p(&a), "-q"]).0, 0);
        assert_eq!(run(&["run", p(&lam), "--precision", prec, "--out", p(&b), "-q"]).0, 0);
        assert_eq!(column(&a.join("results.csv"), "status"), column(&b.join("results.csv"), "status"));
        assert_eq!(column(&a.join("results.csv"), "j_vol"), column(&b.join("results.csv"), "j_vol"), "{prec}");
        assert!(!column(&b.join("results.csv"), "status").iter().any(|s| s == "non_finite"));
    }
}

#[test]
fn item16_a_run_of_a_trillion_cases_needs_yes_and_says_how_long() {
    let dir = tempfile::tempdir().unwrap();
    let big = "[[sweep.axes]]\nkey = \"valves.area2\"\nstart = 1e-6\nstop = 2e-6\ncount = 1000000\n[[sweep.axes]]\nkey = \"valves.area3\"\nstart = 1e-6\nstop = 2e-6\ncount = 1000000\n";
    let s = dir.path().join("big.toml");
    std::fs::write(&s, common::small_scene("big", "").split("[[sweep.axes]]").next().unwrap().to_string() + big).unwrap();
    // `check` takes both million-value axes (validated per value, in O(1) each).
    let (code, out, err) = run(&["check", p(&s)]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("1000000000000 cases"), "{out}");
    let o = dir.path().join("o");
    let (code, _, err) = run(&["run", p(&s), "--out", p(&o), "-q"]);
    assert_eq!(code, 2);
    assert!(err.contains("--yes") && err.contains("1000000000000 cases") && (err.contains("years") || err.contains("days")), "{err}");
    assert!(!o.exists(), "a refused run writes nothing");
    // The estimate is of what the command plans: a one-case shard of the sweep starts at once.
    let (code, _, err) = run(&["run", p(&s), "--set", "valves.area2=1.5e-6", "--shard", "1/1000000", "--out", p(&o), "-q"]);
    assert_eq!(code, 0, "{err}");
}

// ---- Issue 34 (the second hostile pass): each test failed on the code before its fix.

#[test]
fn item17_a_closed_stdout_ends_the_printing_not_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let s = scene(dir.path(), "s", "");
    let o = dir.path().join("o");
    for args in [vec!["run", p(&s), "--out", p(&o), "-q"], vec!["check", p(&s)]] {
        // A pipe whose reader is gone before softsweep writes (`softsweep run | head -0`).
        let (reader, writer) = std::io::pipe().unwrap();
        drop(reader);
        let r = Command::new(common::bin()).args(&args).stdout(writer).stderr(std::process::Stdio::piped()).output().unwrap();
        assert_eq!(r.status.code(), Some(0), "{args:?}: {}", String::from_utf8_lossy(&r.stderr));
        assert!(!String::from_utf8_lossy(&r.stderr).contains("panicked"));
    }
    assert!(o.join("results.csv").exists() && o.join("summary.json").exists(), "the run's files are whole");
}

#[test]
fn item18_non_finite_overrides_and_a_negative_amplitude_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let s = scene(dir.path(), "s", "");
    for set in ["input.period=nan", "input.period=inf", "valves.k2=-inf"] {
        let o = dir.path().join("o");
        let (code, _, err) = run(&["run", p(&s), "--set", set, "--out", p(&o), "-q"]);
        assert!(!o.exists(), "{set}: a refused run writes nothing");
        assert_eq!(code, 2, "{set}: {err}");
        assert!(err.contains(set) && err.contains("finite"), "{set}: {err}");
    }
    let text = std::fs::read_to_string(&s).unwrap();
    assert!(text.contains("amplitude = "), "the small scene sets the amplitude");
    let neg = dir.path().join("neg.toml");
    let line = text.lines().find(|l| l.trim_start().starts_with("amplitude = ")).unwrap();
    std::fs::write(&neg, text.replace(line, "amplitude = -83.0")).unwrap();
    let (code, _, err) = run(&["check", p(&neg)]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("input.amplitude") && err.contains(">= 0"), "{err}");
}

// ---- Fuzz-style properties.

/// Numbers a hostile user types.
fn hostile_number() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("1e308".to_string()),
        Just("-1e308".to_string()),
        Just("0".to_string()),
        Just("-1".to_string()),
        Just("1e-320".to_string()),
        (-1e6f64..1e6).prop_map(|v| format!("{v:e}")),
        Just("\"3\"".to_string()),
        Just("[]".to_string()),
    ]
}

/// The numeric fields of the small scene, by their text.
const FIELDS: &[&str] = &["1.60", "5.92", "-11.14", "k = 1.64e-6", "area = 1.1e-5", "amplitude = 83.0", "period = 2.0", "rtol = 1e-7", "1.0e-5", "start = 1e-6", "stop = 3e-6", "step = 1e-6"];

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, .. ProptestConfig::default() })]

    /// Any value in any numeric field: the parse gives an error or a scene whose first case
    /// ends with a status, and a status with an objective has finite outputs.
    #[test]
    fn scene_fields_take_any_value_without_panic(field in 0usize..FIELDS.len(), v in hostile_number()) {
        let text = common::small_scene("fz", "");
        let f = FIELDS[field];
        let new = match f.split_once(" = ") {
            Some((k, _)) => format!("{k} = {v}"),
            None => v.clone(),
        };
        let text = text.replacen(f, &new, 1);
        if let Ok(mut sw) = softsweep::sweep::Sweep::<softsweep::models::robot::RobotModel>::parse(&text, "fz.toml", "fz") {
            if sw.prepare(&Default::default(), &["solver.max_steps=20000".into(), "solver.max_cycles=4".into()]).is_ok() {
                use softsweep::model::Model;
                let o = sw.model.eval_at(&sw.space, 0, softsweep::model::Precision::F64);
                if o.status.has_objective() {
                    prop_assert!(o.j_vol.is_finite() && o.v_fwd.is_finite() && o.v_rev.is_finite(), "{o:?}");
                } else {
                    prop_assert!(!o.message.is_empty());
                }
            }
        }
    }

    /// Arbitrary bytes as a scene: an error or a scene, never a panic.
    #[test]
    fn arbitrary_scene_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400), cut in 0usize..2000) {
        let text = String::from_utf8_lossy(&bytes).into_owned();
        let _ = softsweep::sweep::Sweep::<softsweep::models::robot::RobotModel>::parse(&text, "b.toml", "b");
        let _ = softsweep::sweep::Sweep::<softsweep::models::free::FreeModel>::parse(&text, "b.toml", "b");
        // A valid scene cut anywhere.
        let full = common::small_scene("cut", "");
        let at = (0..=cut.min(full.len())).rev().find(|&i| full.is_char_boundary(i)).unwrap_or(0);
        let _ = softsweep::sweep::Sweep::<softsweep::models::robot::RobotModel>::parse(&full[..at], "c.toml", "c");
    }

    /// Arbitrary CSV text through both fit readers: an error, or finite results.
    #[test]
    fn fit_readers_take_any_table(rows in proptest::collection::vec((hostile_number(), hostile_number(), hostile_number()), 0..40), bom in any::<bool>()) {
        let mut text = String::from(if bom { "\u{feff}time,dp [kPa],flow\n" } else { "time,dp [kPa],flow\n" });
        for (i, (a, b, c)) in rows.iter().enumerate() {
            let t = if a.starts_with('n') { a.clone() } else { format!("{}", i as f64 * 0.01) };
            text += &format!("{t},{b},{c}\n");
        }
        if let Ok(t) = softsweep::fit::Table::parse(&text, "f.csv") {
            if let Ok(f) = softsweep::fit::valve::fit(&t, &Default::default()) {
                prop_assert!(f.k.is_finite() && f.relative_rms.is_finite(), "{f:?}");
            }
            let acc = text.replacen("time,dp [kPa],flow", "v,p [kPa],flow", 1);
            if let Ok(t) = softsweep::fit::Table::parse(&acc, "a.csv") {
                if let Ok(f) = softsweep::fit::accumulator::fit(&t, &Default::default()) {
                    prop_assert!(f.orders.iter().all(|o| o.residual.is_finite() && o.coefficients.iter().all(|c| c.is_finite())), "{f:?}");
                }
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, .. ProptestConfig::default() })]

    /// Numeric flags of the command line with hostile values: exit 0 or 2, never a panic.
    #[test]
    fn numeric_flags_exit_0_or_2(flag in 0usize..8, v in hostile_number()) {
        let dir = tempfile::tempdir().unwrap();
        let s = scene(dir.path(), "fl", "");
        let acc = data(dir.path(), "acc.csv", &table3_csv());
        let o = dir.path().join("o");
        let v = v.trim_matches('"').to_string();
        let (contact, area) = (format!("events.contact={v}"), format!("valves.area2={v}"));
        let a: Vec<&str> = match flag {
            0 => vec!["run", p(&s), "--chunk", &v, "--out", p(&o), "-q"],
            1 => vec!["run", p(&s), "--shard", &v, "--out", p(&o), "-q"],
            2 => vec!["fit", "accumulator", &acc, "--threshold", &v],
            3 => vec!["fit", "accumulator", &acc, "--max-order", &v],
            4 => vec!["fit", "valve", &acc, "--trim", &v],
            5 => vec!["run", p(&s), "--set", &contact, "--out", p(&o), "-q"],
            6 => vec!["run", p(&s), "--set", &area, "--set", "solver.max_steps=20000", "--out", p(&o), "-q"],
            _ => vec!["robust", p(&s), "--draws", &v, "--tolerance", "2%", "--out", p(&o)],
        };
        let (code, _, err) = run(&a);
        prop_assert!(code == 0 || code == 2, "{a:?}: exit {code}: {err}");
        prop_assert!(!err.contains("panicked"), "{err}");
    }
}
