//! Streamed, resumable and sharded runs (issue 8): kill and resume gives the uninterrupted
//! output byte for byte; 1 run == merge of 3 shards; merge refuses parts of other scenes,
//! overlapping and missing parts; --resume refuses chunks of another run; failure policies.

mod common;
use std::path::Path;
use std::process::Command;

/// 10 x 20 valve areas at the precise setting (about 2 ms a case), so a run lasts long
/// enough to be killed in the middle.
fn scene_text(name: &str, extra: &str) -> String {
    common::scene(
        name,
        &format!(
            r#"[solver]
rtol = 1e-10
[[sweep.axes]]
key = "valves.area2"
start = 5e-6
stop = 5e-5
count = 10
[[sweep.axes]]
key = "valves.area3"
start = 1e-6
stop = 2e-5
count = 20
{extra}"#
        ),
    )
}

fn run(args: &[&str]) -> (i32, String, String) {
    let r = Command::new(common::bin()).args(args).output().unwrap();
    (r.status.code().unwrap_or(-1), String::from_utf8_lossy(&r.stdout).into(), String::from_utf8_lossy(&r.stderr).into())
}

fn files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).filter(|n| n != "chunks" && n != "part.json").collect();
    v.sort();
    v
}

/// `softsweep merge` of `parts` into `out`, which must succeed.
fn merge_into(parts: &[String], out: &Path) {
    let mut args = vec!["merge"];
    args.extend(parts.iter().map(String::as_str));
    args.extend(["--out", out.to_str().unwrap()]);
    let (code, _, err) = run(&args);
    assert_eq!(code, 0, "{err}");
}

/// Every output file byte-identical, summary.json equal except timing fields.
fn same_outputs(a: &Path, b: &Path) {
    assert_eq!(files(a), files(b));
    for f in files(a) {
        // report.html names the command that made it (the run or the merge) and its times.
        if f == "report.html" {
            continue;
        }
        let (x, y) = (std::fs::read(a.join(&f)).unwrap(), std::fs::read(b.join(&f)).unwrap());
        if f == "summary.json" {
            let strip = |t: &[u8]| {
                let mut v: serde_json::Value = serde_json::from_slice(t).unwrap();
                for k in ["elapsed_s", "evaluation_s", "cases_per_s"] {
                    v.as_object_mut().unwrap().remove(k);
                }
                v
            };
            assert_eq!(strip(&x), strip(&y), "summary.json differs beyond timing fields");
        } else {
            assert!(x == y, "{f} differs between {} and {}", a.display(), b.display());
        }
    }
}

#[test]
fn a_run_killed_at_random_points_and_resumed_gives_the_uninterrupted_output() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("s.toml");
    std::fs::write(&scene, scene_text("s", "")).unwrap();
    let s = scene.to_str().unwrap();
    let whole = dir.path().join("whole");
    let (code, _, err) = run(&["run", s, "--chunk", "8", "--out", whole.to_str().unwrap(), "-q"]);
    assert_eq!(code, 0, "{err}");
    let t0 = std::time::Instant::now();
    let _ = run(&["run", s, "--chunk", "8", "--out", dir.path().join("timing").to_str().unwrap(), "-q"]);
    let full_ms = t0.elapsed().as_millis().max(50) as f64;
    let out = dir.path().join("killed");
    let o = out.to_str().unwrap();
    let mut rng = common::Rng(8);
    let mut partial = 0;
    for _ in 0..10 {
        let mut child = Command::new(common::bin()).args(["run", s, "--chunk", "8", "--resume", "--keep-chunks", "--out", o, "-q"]).spawn().unwrap();
        std::thread::sleep(std::time::Duration::from_millis((rng.range(0.03, 0.4) * full_ms) as u64));
        let _ = child.kill();
        let _ = child.wait();
        let n = std::fs::read_dir(out.join("chunks")).map(|d| d.filter(|e| e.as_ref().unwrap().file_name().to_string_lossy().starts_with("c-")).count()).unwrap_or(0);
        if n > 0 && n < 25 {
            partial += 1;
        }
    }
    assert!(partial >= 2, "the kills must land in the middle of runs ({partial} did)");
    let (code, _, err) = run(&["run", s, "--chunk", "8", "--resume", "--out", o, "-q"]);
    assert_eq!(code, 0, "{err}");
    same_outputs(&whole, &out);
    assert!(!out.join("chunks").exists(), "chunks are removed after a finished run");
    let r = std::fs::read_to_string(out.join("results.csv")).unwrap();
    assert_eq!(r.lines().count(), 201, "no case lost or duplicated");
}

#[test]
fn the_merge_of_three_shards_is_the_single_run() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("s.toml");
    std::fs::write(&scene, scene_text("s", "[output]\nerror_estimate = false\n")).unwrap();
    let s = scene.to_str().unwrap();
    let whole = dir.path().join("whole");
    assert_eq!(run(&["run", s, "--chunk", "16", "--out", whole.to_str().unwrap(), "-q"]).0, 0);
    let parts: Vec<String> = (0..3).map(|k| dir.path().join(format!("part{k}")).to_str().unwrap().to_string()).collect();
    for (k, p) in parts.iter().enumerate() {
        let k = k + 1;
        let (code, stdout, err) = run(&["run", s, "--chunk", "16", "--shard", &format!("{k}/3"), "--out", p, "-q"]);
        assert_eq!(code, 0, "{err}");
        assert!(stdout.contains(&format!("shard {k}/3")), "{stdout}");
        assert!(!Path::new(p).join("results.csv").exists(), "a part is not a finished run");
    }
    merge_into(&parts, &dir.path().join("merged"));
    same_outputs(&whole, &dir.path().join("merged"));

    // Refusals: overlapping parts, missing parts, parts of another scene.
    let (code, _, err) = run(&["merge", &parts[0], &parts[0], &parts[1], &parts[2], "--out", dir.path().join("x").to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("overlap") && err.contains("cases 0-15"), "{err}");
    let (code, _, err) = run(&["merge", &parts[0], &parts[2], "--out", dir.path().join("y").to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("incomplete") && err.contains("cases 66-132"), "{err}");
    let other = dir.path().join("other.toml");
    std::fs::write(&other, scene_text("s", "").replace("rtol = 1e-10", "rtol = 1e-9")).unwrap();
    let p1 = dir.path().join("other1");
    assert_eq!(run(&["run", other.to_str().unwrap(), "--chunk", "16", "--shard", "1/3", "--out", p1.to_str().unwrap(), "-q"]).0, 0);
    let (code, _, err) = run(&["merge", &parts[0], p1.to_str().unwrap(), &parts[2], "--out", dir.path().join("z").to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("another run"), "{err}");
    for d in ["x", "y", "z"] {
        assert!(!dir.path().join(d).join("results.csv").exists(), "a refused merge writes nothing");
    }
    let (code, _, err) = run(&["merge", dir.path().join("nothing").to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("part.json"), "{err}");
}

#[test]
fn resume_refuses_chunks_of_another_run() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("s.toml");
    std::fs::write(&scene, scene_text("s", "")).unwrap();
    let s = scene.to_str().unwrap();
    let out = dir.path().join("o");
    let o = out.to_str().unwrap();
    assert_eq!(run(&["run", s, "--chunk", "50", "--keep-chunks", "--out", o, "-q"]).0, 0);
    let before = std::fs::read(out.join("results.csv")).unwrap();
    let (code, _, err) = run(&["run", s, "--chunk", "50", "--resume", "--set", "input.period=3", "--out", o, "-q"]);
    assert_eq!(code, 2);
    assert!(err.contains("--resume") && err.contains("another run") && err.contains("c-0000000000000.csv"), "{err}");
    assert_eq!(std::fs::read(out.join("results.csv")).unwrap(), before, "a refused resume leaves the results alone");
    // The same run resumes from its chunks (all finished: nothing evaluated again).
    let (code, _, err) = run(&["run", s, "--chunk", "50", "--resume", "--out", o, "-q"]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(std::fs::read(out.join("results.csv")).unwrap(), before);
    // Temporary files of a writer killed while finishing are removed.
    std::fs::write(out.join(".heatmap-j_vol.png.softsweep-tmp-999999"), b"partial").unwrap();
    assert_eq!(run(&["run", s, "--chunk", "50", "--resume", "--keep-chunks", "--out", o, "-q"]).0, 0);
    assert!(!out.join(".heatmap-j_vol.png.softsweep-tmp-999999").exists());
    // A damaged chunk is evaluated again, not trusted.
    let (code, _, err) = run(&["run", s, "--chunk", "50", "--resume", "--keep-chunks", "--out", o, "-q"]);
    assert_eq!(code, 0, "{err}");
    let c = out.join("chunks").join("c-0000000000050.csv");
    let text = std::fs::read_to_string(&c).unwrap();
    std::fs::write(&c, &text[..text.len() / 2]).unwrap();
    let (code, _, err) = run(&["run", s, "--chunk", "50", "--resume", "--out", o, "-q"]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(std::fs::read(out.join("results.csv")).unwrap(), before);
}

#[test]
fn failure_policies_abort_record_and_retry() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("f.toml");
    // A step budget far too small: every case fails with max_steps.
    std::fs::write(&scene, common::small_scene("f", "").replace("rtol = 1e-7", "rtol = 1e-7\nmax_steps = 50")).unwrap();
    let s = scene.to_str().unwrap();
    let out = dir.path().join("a");
    let (code, _, err) = run(&["run", s, "--on-failure", "abort", "--out", out.to_str().unwrap(), "-q"]);
    assert_eq!(code, 2);
    assert!(err.contains("case 0 failed (max_steps)") && err.contains("abort"), "{err}");
    assert!(!out.join("results.csv").exists());
    let out = dir.path().join("r");
    assert_eq!(run(&["run", s, "--out", out.to_str().unwrap(), "-q"]).0, 0);
    let r = std::fs::read_to_string(out.join("results.csv")).unwrap();
    assert_eq!(r.matches(",max_steps,").count(), 6, "{r}");
    let sum: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(sum["on_failure"], "record");
    // retry: an f32 run's failures are evaluated again on the CPU in f64 (here they fail
    // there too, with the same budget, and the message says both).
    let out = dir.path().join("t");
    assert_eq!(run(&["run", s, "--precision", "f32", "--on-failure", "retry", "--out", out.to_str().unwrap(), "-q"]).0, 0);
    let r = std::fs::read_to_string(out.join("results.csv")).unwrap();
    assert_eq!(r.matches("retried on the CPU in f64 after max_steps").count(), 6, "{r}");
    // The scene key does the same as the flag; a bad value names the key.
    std::fs::write(&scene, common::small_scene("f", "[run]\non_failure = \"sometimes\"\n")).unwrap();
    let (code, _, err) = run(&["run", s, "--out", dir.path().join("b").to_str().unwrap(), "-q"]);
    assert_eq!(code, 2);
    assert!(err.contains("sometimes") && err.contains("abort"), "{err}");
}

#[test]
fn shards_count_from_one_and_every_shard_of_a_small_sweep_gets_work() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("s.toml");
    std::fs::write(&scene, common::small_scene("s", "")).unwrap();
    let s = scene.to_str().unwrap();
    let (code, _, err) = run(&["run", s, "--shard", "0/3", "--out", dir.path().join("z").to_str().unwrap(), "-q"]);
    assert_eq!(code, 2);
    assert!(err.contains("count from 1") && err.contains("1/N"), "{err}");
    assert!(!dir.path().join("z").join("part.json").exists());
    let whole = dir.path().join("whole");
    assert_eq!(run(&["run", s, "--out", whole.to_str().unwrap(), "-q"]).0, 0);
    // 6 cases in 3 shards with the default chunk size (65,536): 2 cases each.
    let parts: Vec<String> = (1..=3).map(|k| dir.path().join(format!("p{k}")).to_str().unwrap().to_string()).collect();
    for (k, p) in parts.iter().enumerate() {
        let (code, stdout, err) = run(&["run", s, "--shard", &format!("{}/3", k + 1), "--out", p, "-q"]);
        assert_eq!(code, 0, "{err}");
        assert!(stdout.contains("1 chunks, 2 cases"), "{stdout}");
    }
    merge_into(&parts, &dir.path().join("merged"));
    same_outputs(&whole, &dir.path().join("merged"));
}

#[test]
fn a_run_deletes_only_the_files_it_wrote() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("s.toml");
    std::fs::write(&scene, common::small_scene("s", "")).unwrap();
    let out = dir.path().join("d");
    std::fs::create_dir_all(out.join("chunks")).unwrap();
    std::fs::write(out.join("chunks").join("my-notes.txt"), "x").unwrap();
    std::fs::write(out.join(".config.tmp-backup"), "y").unwrap();
    let (code, _, err) = run(&["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap(), "-q"]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(std::fs::read_to_string(out.join("chunks").join("my-notes.txt")).unwrap(), "x");
    assert_eq!(std::fs::read_to_string(out.join(".config.tmp-backup")).unwrap(), "y");
    assert!(out.join("results.csv").exists());
}
