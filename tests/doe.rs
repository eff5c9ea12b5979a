//! Designs of experiments against pyDOE3, scipy and SALib (fixtures written by
//! scripts/make_fixtures.py), Latin hypercube properties, and seed 001's Box-Behnken design.

use softsweep::scene::design::*;

fn fixture(name: &str) -> serde_json::Value {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/doe").join(name);
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

fn rows(v: &serde_json::Value) -> Vec<Vec<f64>> {
    v.as_array().unwrap().iter().map(|r| r.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()).collect()
}

/// Equal up to row order (each row matched once), to 1e-12.
fn same_rows(mut a: Vec<Vec<f64>>, mut b: Vec<Vec<f64>>) -> bool {
    let key = |r: &Vec<f64>| r.iter().map(|v| (v * 1e9).round() as i64).collect::<Vec<_>>();
    a.sort_by_key(key);
    b.sort_by_key(key);
    a.len() == b.len() && a.iter().zip(&b).all(|(x, y)| x.len() == y.len() && x.iter().zip(y).all(|(p, q)| (p - q).abs() < 1e-12))
}

#[test]
fn box_behnken_matches_pydoe3() {
    let f = fixture("designs.json");
    for k in [3, 4, 5] {
        let want = rows(&f[format!("bbdesign_{k}_c1")]);
        assert!(same_rows(box_behnken(k, 1), want), "k = {k}");
    }
}

#[test]
fn central_composite_matches_pydoe3_for_each_alpha() {
    let f = fixture("designs.json");
    assert!(same_rows(central_composite(3, ccd_alpha("face", 3).unwrap(), 1), rows(&f["ccdesign_3_faced_c1"])));
    assert!(same_rows(central_composite(4, ccd_alpha("face", 4).unwrap(), 1), rows(&f["ccdesign_4_faced_c1"])));
    assert!(same_rows(central_composite(3, ccd_alpha("rotatable", 3).unwrap(), 1), rows(&f["ccdesign_3_rotatable_c1"])));
    assert!(same_rows(central_composite(2, ccd_alpha("rotatable", 2).unwrap(), 1), rows(&f["ccdesign_2_rotatable_c1"])));
    // pyDOE3 has no spherical alpha: sqrt(k) puts the axial points on the corners' sphere.
    let a = ccd_alpha("spherical", 3).unwrap();
    let d = central_composite(3, a, 1);
    let radius = |p: &Vec<f64>| p.iter().map(|v| v * v).sum::<f64>().sqrt();
    assert!((radius(&d[0]) - radius(d.last().unwrap())).abs() < 1e-15);
}

#[test]
fn full_factorial_matches_pydoe3_in_its_order() {
    let f = fixture("designs.json");
    let want = rows(&f["fullfact_3_2_4"]);
    let levels = [3usize, 2, 4];
    let got = full_factorial(&levels);
    assert_eq!(got.len(), want.len());
    // pyDOE3 writes level indices 0..L-1; the design codes them evenly in [-1, 1]. Same order.
    for (g, w) in got.iter().zip(&want) {
        for ((gv, wv), l) in g.iter().zip(w).zip(levels) {
            assert!((gv - (-1.0 + 2.0 * wv / (l - 1) as f64)).abs() < 1e-15);
        }
    }
}

#[test]
fn latin_hypercube_rows_are_a_permutation_per_column() {
    for (n, k, seed) in [(10, 3, 1), (37, 5, 9), (200, 2, 4)] {
        let d = latin_hypercube(n, k, seed, true, 16);
        assert_eq!(d.len(), n);
        for j in 0..k {
            let mut strata: Vec<usize> = d.iter().map(|r| (((r[j] + 1.0) / 2.0 * n as f64).floor() as usize).min(n - 1)).collect();
            strata.sort();
            assert_eq!(strata, (0..n).collect::<Vec<_>>(), "column {j} of n = {n}");
        }
    }
}

#[test]
fn maximin_never_makes_the_minimum_distance_worse() {
    for seed in 1..=20 {
        let plain = latin_hypercube(20, 3, seed, false, 1);
        let best = latin_hypercube(20, 3, seed, true, 64);
        assert!(min_distance(&best) >= min_distance(&plain), "seed {seed}");
    }
    // And it does improve on a typical draw.
    let gains = (1..=20).filter(|&s| min_distance(&latin_hypercube(20, 3, s, true, 64)) > min_distance(&latin_hypercube(20, 3, s, false, 1))).count();
    assert!(gains >= 15, "{gains} of 20 seeds improved");
}

#[test]
fn sobol_points_match_scipy_joe_kuo() {
    let f = fixture("sobol.json");
    for (d, n) in [(2, 16), (6, 64), (20, 128), (64, 32)] {
        let want = rows(&f["points"][format!("d{d}_n{n}")]);
        let got = sobol_points(n, d);
        assert_eq!(got, want, "d = {d}, n = {n}");
    }
}

#[test]
fn saltelli_sample_matches_salib_row_for_row() {
    let f = fixture("sobol.json");
    for (second, name) in [(true, "second"), (false, "first")] {
        let want = rows(&f["saltelli_n16_skip16"][name]);
        let got = saltelli(16, 3, second, saltelli_skip(16));
        assert_eq!(got.len(), want.len());
        for (g, w) in got.iter().zip(&want) {
            for (a, b) in g.iter().zip(w) {
                assert!((a - b).abs() < 1e-15, "{g:?} vs {w:?}");
            }
        }
    }
}

#[test]
fn seed001_box_behnken_gives_table_iv_means_and_standard_deviations() {
    // Table IV: BT 1.5-3 mm, CS 40-88 mm^2, TT 2.5-5.5 mm; Design-Expert's 17 runs (5 centres).
    let ranges = [(1.5, 3.0), (40.0, 88.0), (2.5, 5.5)];
    let d = box_behnken(3, 5);
    assert_eq!(d.len(), 17);
    let want_mean = [2.25, 64.0, 4.0];
    let want_sd = [0.5303, 16.97, 1.06];
    for (j, &(lo, hi)) in ranges.iter().enumerate() {
        let x: Vec<f64> = d.iter().map(|r| lo + (r[j] + 1.0) / 2.0 * (hi - lo)).collect();
        let m = x.iter().sum::<f64>() / 17.0;
        let sd = (x.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / 16.0).sqrt();
        assert!((m - want_mean[j]).abs() < 1e-12, "mean {j}: {m}");
        // Table IV prints 0.5303, 16.97 and 1.06: equal to the printed digits.
        let decimals = [4, 2, 2][j];
        assert!((sd - want_sd[j]).abs() <= 0.5 * 10f64.powi(-decimals), "sd {j}: {sd}");
    }
}

// ---- designs as scenes: the engine runs them like grids ----

mod common;

fn softsweep(args: &[&str]) -> String {
    let o = std::process::Command::new(common::bin()).args(args).output().unwrap();
    assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn robot_scene(sweep: &str) -> String {
    format!("name = \"d\"\n{}[solver]\nmethod = \"rodas4\"\nrtol = 1e-6\nsteady_tol = 1e-6\n{sweep}", common::ROBOT)
}

fn results(dir: &std::path::Path) -> Vec<Vec<String>> {
    let mut rd = csv::Reader::from_path(dir.join("results.csv")).unwrap();
    let mut v = vec![rd.headers().unwrap().iter().map(String::from).collect::<Vec<_>>()];
    v.extend(rd.records().map(|r| r.unwrap().iter().map(String::from).collect()));
    v
}

fn col(t: &[Vec<String>], name: &str) -> Vec<String> {
    let c = t[0].iter().position(|h| h == name).unwrap_or_else(|| panic!("no column {name} in {:?}", t[0]));
    t[1..].iter().map(|r| r[c].clone()).collect()
}

const BBD5: &str = r#"
[sweep]
design = "box-behnken"
center_points = 5
order = "random"
seed = 7
[[sweep.factors]]
key = "input.amplitude"
low = 70.0
high = 90.0
[[sweep.factors]]
key = "input.period"
low = 1.5
high = 2.5
[[sweep.factors]]
key = "valves.k3"
low = 3e-8
high = 6e-8
log = true
"#;

#[test]
fn box_behnken_centre_replicates_are_one_evaluation_and_coded_columns_decode() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bbd.toml");
    std::fs::write(&path, robot_scene(BBD5)).unwrap();
    let out = dir.path().join("o");
    softsweep(&["run", path.to_str().unwrap(), "-q", "--out", out.to_str().unwrap()]);
    let t = results(&out);
    assert_eq!(t.len() - 1, 13, "17 runs, 13 distinct points");
    let reps: Vec<u32> = col(&t, "replicates").iter().map(|v| v.parse().unwrap()).collect();
    assert_eq!(reps.iter().sum::<u32>(), 17);
    assert_eq!(reps.iter().filter(|&&r| r == 5).count(), 1);
    let s: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!((s["design"]["rows"].as_u64(), s["design"]["points"].as_u64()), (Some(17), Some(13)));
    assert!(s["design"]["replicates_note"].as_str().unwrap().contains("4 replicate rows"));
    // `case` is the standard order; run_order a seeded permutation of 1..13.
    assert_eq!(col(&t, "case"), (0..13).map(|i| i.to_string()).collect::<Vec<_>>());
    let mut ro: Vec<usize> = col(&t, "run_order").iter().map(|v| v.parse().unwrap()).collect();
    assert_ne!(ro, (1..=13).collect::<Vec<_>>(), "a random order");
    ro.sort();
    assert_eq!(ro, (1..=13).collect::<Vec<_>>());
    // Coded columns decode to the actual values (ln coding for K3).
    let x: Vec<f64> = col(&t, "x_valves.k3").iter().map(|v| v.parse().unwrap()).collect();
    let k: Vec<f64> = col(&t, "valves.k3").iter().map(|v| v.parse().unwrap()).collect();
    for (xc, kv) in x.iter().zip(&k) {
        let want = (3e-8f64.ln() + (xc + 1.0) / 2.0 * (6e-8f64.ln() - 3e-8f64.ln())).exp();
        assert!((kv - want).abs() <= 1e-11 * want, "{kv} vs {want}");
    }
    // The same seed gives the same order; the check command shows the design.
    let out2 = dir.path().join("o2");
    softsweep(&["run", path.to_str().unwrap(), "-q", "--out", out2.to_str().unwrap()]);
    assert_eq!(col(&results(&out2), "run_order"), col(&t, "run_order"));
    let c = softsweep(&["check", path.to_str().unwrap()]);
    assert!(c.contains("box-behnken") && c.contains("13"), "{c}");
}

#[test]
fn a_latin_hypercube_shards_merges_and_resumes_like_one_run() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("lhs.toml");
    let sweep = "[sweep]\ndesign = \"latin-hypercube\"\nsamples = 40\nseed = 3\n[[sweep.factors]]\nkey = \"input.amplitude\"\nlow = 60.0\nhigh = 100.0\n[[sweep.factors]]\nkey = \"valves.k2\"\nlow = 1e-7\nhigh = 6e-7\nlog = true\n";
    std::fs::write(&path, robot_scene(sweep)).unwrap();
    let p = |n: &str| dir.path().join(n).to_str().unwrap().to_string();
    let sc = path.to_str().unwrap();
    softsweep(&["run", sc, "--chunk", "7", "-q", "--out", &p("whole")]);
    let whole = std::fs::read_to_string(dir.path().join("whole/results.csv")).unwrap();
    for k in 1..=3 {
        softsweep(&["run", sc, "--chunk", "7", "--shard", &format!("{k}/3"), "-q", "--out", &p(&format!("part{k}"))]);
    }
    softsweep(&["merge", &p("part1"), &p("part2"), &p("part3"), "--out", &p("merged")]);
    assert_eq!(std::fs::read_to_string(dir.path().join("merged/results.csv")).unwrap(), whole);
    // Resume after losing all but the first chunk.
    softsweep(&["run", sc, "--chunk", "7", "--keep-chunks", "-q", "--out", &p("res")]);
    let chunks = dir.path().join("res/chunks");
    let mut files: Vec<_> = std::fs::read_dir(&chunks).unwrap().map(|e| e.unwrap().path()).collect();
    files.sort();
    assert_eq!(files.len(), 6);
    for f in &files[1..] {
        std::fs::remove_file(f).unwrap();
    }
    softsweep(&["run", sc, "--chunk", "7", "--resume", "-q", "--out", &p("res")]);
    assert_eq!(std::fs::read_to_string(dir.path().join("res/results.csv")).unwrap(), whole);
    // A different seed is a different run: resume refuses to mix them.
    std::fs::write(&path, robot_scene(&sweep.replace("seed = 3", "seed = 4"))).unwrap();
    softsweep(&["run", sc, "--chunk", "7", "--keep-chunks", "-q", "--out", &p("mix")]);
    std::fs::write(&path, robot_scene(sweep)).unwrap();
    let o = std::process::Command::new(common::bin()).args(["run", sc, "--chunk", "7", "--resume", "-q", "--out", &p("mix")]).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("belongs to another run"), "{err}");
}

#[test]
fn design_scene_errors_name_the_key() {
    let dir = tempfile::tempdir().unwrap();
    for (sweep, want) in [
        ("[sweep]\ndesign = \"box-behnken\"\n", "sweep.factors"),
        ("[sweep]\ndesign = \"box-behnken\"\nsamples = 3\n[[sweep.factors]]\nkey = \"input.period\"\nlow = 1.0\nhigh = 2.0\n", "sweep.samples"),
        ("[sweep]\ndesign = \"central-composite\"\nalpha = \"wide\"\n[[sweep.factors]]\nkey = \"input.period\"\nlow = 1.0\nhigh = 2.0\n", "alpha"),
        ("[sweep]\ndesign = \"sobol\"\n[[sweep.factors]]\nkey = \"input.period\"\nlow = 2.0\nhigh = 1.0\n", "sweep.factors[1].high"),
        ("[sweep]\ndesign = \"latin-hypercube\"\n[[sweep.factors]]\nkey = \"valves.k2\"\nlow = 0.0\nhigh = 1e-7\nlog = true\n", "sweep.factors[1].low"),
        ("[sweep]\ndesign = \"full-factorial\"\n[[sweep.factors]]\nkey = \"input.periodd\"\nlow = 1.0\nhigh = 2.0\n", "sweep.factors[1].key"),
        ("[sweep]\ndesign = \"taguchi\"\n", "taguchi"),
    ] {
        let path = dir.path().join("bad.toml");
        std::fs::write(&path, robot_scene(sweep)).unwrap();
        let o = std::process::Command::new(common::bin()).arg("check").arg(&path).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains("bad.toml") && err.contains(want), "{sweep}: {err}");
    }
}

#[test]
fn a_free_design_runs_and_fits_like_a_robot_design() {
    // Designs belong to the engine: the FREE model takes them too (on the CPU, per case).
    let dir = tempfile::tempdir().unwrap();
    let scene = r#"model = "free"
name = "free-ccd"
[free]
unit = "mm"
radius = 5.0
length = 300.0
volume = 1.30
[sweep]
design = "central-composite"
alpha = "face"
[[sweep.factors]]
key = "alpha"
low = -85.0
high = -60.0
[[sweep.factors]]
key = "beta"
low = 60.0
high = 85.0
"#;
    let path = dir.path().join("f.toml");
    std::fs::write(&path, scene).unwrap();
    let out = dir.path().join("o");
    softsweep(&["run", path.to_str().unwrap(), "-q", "--out", out.to_str().unwrap()]);
    let t = results(&out);
    assert_eq!(t.len() - 1, 9, "2^2 corners + 4 face points + 1 centre");
    assert_eq!(col(&t, "x_alpha").iter().filter(|v| *v == "0").count(), 3);
    let s = softsweep(&["rsm", out.to_str().unwrap(), "--response", "lambda1", "--model", "linear"]);
    assert!(s.contains("lambda1: linear model"), "{s}");
    let o = std::process::Command::new(common::bin()).args(["run", path.to_str().unwrap(), "-q", "--backend", "gpu", "--out"]).arg(dir.path().join("g")).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{err}");
    // With an adapter (CI has lavapipe) the refusal names the reason; without, the adapter.
    assert!(err.contains("a FREE design runs on the CPU") || (!common::require_gpu() && err.contains("--backend gpu")), "{err}");
}

#[test]
fn design_files_write_their_runs_and_name_bad_keys() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("d.toml");
    std::fs::write(&f, "[sweep]\ndesign = \"central-composite\"\nalpha = \"rotatable\"\norder = \"random\"\nseed = 2\n[[sweep.factors]]\nkey = \"wall_mm\"\nlow = 4.0\nhigh = 6.0\n[[sweep.factors]]\nkey = \"length_mm\"\nlow = 80.0\nhigh = 120.0\n").unwrap();
    softsweep(&["design", f.to_str().unwrap()]);
    let t = results_of(&dir.path().join("design.csv"));
    assert_eq!(t.len() - 1, 9, "4 corners + 4 axial + 1 centre");
    let a = (4f64).sqrt().sqrt();
    let x: Vec<f64> = col(&t, "x_wall_mm").iter().map(|v| v.parse().unwrap()).collect();
    assert!(x.iter().any(|v| (v - a).abs() < 1e-12), "axial points at +-{a}: {x:?}");
    // Rotatable axial points lie outside the factor range: actual = centre + alpha * half range.
    let w: Vec<f64> = col(&t, "wall_mm").iter().map(|v| v.parse().unwrap()).collect();
    assert!(w.iter().any(|v| (v - (5.0 + a)).abs() < 1e-9), "{w:?}");
    assert!(t[0].contains(&"run_order".to_string()));
    for (text, want) in [("[sweep]\n[[sweep.factors]]\nkey = \"a\"\nlow = 0.0\nhigh = 1.0\n", "sweep.factors"), ("[sweep]\ndesign = \"sobol\"\nfactors = 3\n", ":3:"), ("[sweep]\ndesign = \"box-behnken\"\n", "sweep.factors")] {
        std::fs::write(&f, text).unwrap();
        let o = std::process::Command::new(common::bin()).arg("design").arg(&f).arg("--out").arg(dir.path().join("x.csv")).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains("d.toml") && err.contains(want), "{text}: {err}");
        assert!(!dir.path().join("x.csv").exists(), "no partial output");
    }
}

fn results_of(p: &std::path::Path) -> Vec<Vec<String>> {
    let mut rd = csv::Reader::from_path(p).unwrap();
    let mut v = vec![rd.headers().unwrap().iter().map(String::from).collect::<Vec<_>>()];
    v.extend(rd.records().map(|r| r.unwrap().iter().map(String::from).collect()));
    v
}

#[test]
fn every_file_in_sweeps_is_a_valid_scene_or_design_file() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps");
    let tmp = tempfile::tempdir().unwrap();
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().and_then(|x| x.to_str()) != Some("toml") {
            continue;
        }
        let text = std::fs::read_to_string(&p).unwrap();
        let t: toml::Table = toml::from_str(&text).unwrap();
        // A design file holds only a name and a [sweep] section; anything else is a scene.
        let design_only = t.keys().all(|k| ["name", "description", "sweep"].contains(&k.as_str()));
        if design_only {
            softsweep(&["design", p.to_str().unwrap(), "--out", tmp.path().join("d.csv").to_str().unwrap()]);
        } else {
            softsweep(&["check", p.to_str().unwrap()]);
        }
        n += 1;
    }
    assert!(n >= 6, "{n} files");
}

// ---- issue 34: hostile inputs ----

fn design_err(dir: &std::path::Path, text: &str) -> String {
    let f = dir.join("h.toml");
    std::fs::write(&f, text).unwrap();
    let o = std::process::Command::new(common::bin()).arg("design").arg(&f).arg("--out").arg(dir.join("h.csv")).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2), "{text}: {err}");
    assert!(!err.contains("panicked") && err.contains("h.toml"), "{err}");
    err
}

fn factors(k: usize) -> String {
    (0..k).map(|i| format!("[[sweep.factors]]\nkey = \"f{i}\"\nlow = 0.0\nhigh = 1.0\n")).collect()
}

#[test]
fn hash_duplicate_removal_equals_the_linear_search() {
    let mut rows = central_composite(3, 1.0, 4);
    rows.extend(box_behnken(3, 3));
    rows.push(vec![-0.0, 0.0, 0.0]);
    let (pts, reps) = distinct(rows.clone());
    let (mut want, mut wreps): (Vec<Vec<f64>>, Vec<u32>) = (vec![], vec![]);
    for r in &rows {
        match want.iter().position(|p| p == r) {
            Some(j) => wreps[j] += 1,
            None => {
                want.push(r.clone());
                wreps.push(1);
            }
        }
    }
    assert_eq!((pts, reps), (want, wreps));
}

#[test]
fn a_large_latin_hypercube_builds_in_linear_time() {
    // All pairs of 100,000 points took 30-68 s; one draw needs no distances.
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("lhs.toml");
    std::fs::write(&f, format!("[sweep]\ndesign = \"latin-hypercube\"\nsamples = 100000\n{}", factors(2))).unwrap();
    let t = std::time::Instant::now();
    let out = softsweep(&["design", f.to_str().unwrap(), "--out", dir.path().join("d.csv").to_str().unwrap()]);
    let s = t.elapsed().as_secs_f64();
    assert!(s < 10.0, "{s} s");
    assert!(out.contains("100000 runs") && out.contains("one draw"), "{out}");
    // The same points as the design function gives (one plain draw of seed 1).
    let t = results_of(&dir.path().join("d.csv"));
    let want = latin_hypercube(100_000, 2, 1, false, 1);
    let x: Vec<f64> = col(&t, "x_f1").iter().map(|v| v.parse().unwrap()).collect();
    assert!(x.iter().zip(&want).all(|(a, w)| *a == w[1]));
}

#[test]
fn design_sizes_and_zero_samples_are_refused_before_allocating() {
    let dir = tempfile::tempdir().unwrap();
    let e = design_err(dir.path(), &format!("[sweep]\ndesign = \"box-behnken\"\ncenter_points = 4000000000\n{}", factors(3)));
    assert!(e.contains("sweep.center_points") && e.contains("values"), "{e}");
    let e = design_err(dir.path(), &format!("[sweep]\ndesign = \"latin-hypercube\"\nsamples = 16777216\n{}", factors(64)));
    assert!(e.contains("sweep.samples") && e.contains("1073741824 values"), "{e}");
    let e = design_err(dir.path(), &format!("[sweep]\ndesign = \"sobol\"\nsamples = 0\n{}", factors(2)));
    assert!(e.contains("sweep.samples") && e.contains("got 0"), "{e}");
    // Numbers as written, not as 309-digit decimals.
    let e = design_err(dir.path(), "[sweep]\ndesign = \"box-behnken\"\n[[sweep.factors]]\nkey = \"a\"\nlow = 1e308\nhigh = 1e307\n");
    assert!(e.contains("low = 1e308, high = 1e307") && !e.contains("000000000"), "{e}");
    assert!(!dir.path().join("h.csv").exists());
}

#[test]
fn design_csv_quotes_keys_and_writes_the_coding_sidecar() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("d.toml");
    std::fs::write(&f, "[sweep]\ndesign = \"full-factorial\"\nlevels = 2\n[[sweep.factors]]\nkey = \"wall, mm\"\nlow = 4.0\nhigh = 6.0\n[[sweep.factors]]\nkey = 'k \"valve\"'\nlow = 0.01\nhigh = 1.0\nlog = true\n").unwrap();
    softsweep(&["design", f.to_str().unwrap()]);
    let t = results_of(&dir.path().join("design.csv"));
    assert_eq!(t[0], ["case", "replicates", "x_wall, mm", "x_k \"valve\"", "wall, mm", "k \"valve\""]);
    assert!(t[1..].iter().all(|r| r.len() == 6));
    assert_eq!(col(&t, "k \"valve\""), ["0.01", "0.01", "1", "1"]);
    let side: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.path().join("design.json")).unwrap()).unwrap();
    assert_eq!(side["format"], "softsweep-design");
    let fs = side["design"]["factors"].as_array().unwrap();
    assert_eq!((fs[1]["key"].as_str(), fs[1]["log"].as_bool(), fs[1]["low"].as_f64()), (Some("k \"valve\""), Some(true), Some(0.01)));
    assert_eq!(fs[0]["log"].as_bool(), Some(false));
}
