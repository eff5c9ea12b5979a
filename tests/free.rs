//! FREE kinematics and the wrap-angle search (seed 000 eq. 9-20, Table I/II): the CPU
//! reference's physics, the scene, the outputs, and the GPU kernel against the CPU.

mod common;
use common::{gpu_context, Rng};
use softsweep::model::Precision;
use softsweep::models::free::kinematics::{self as free, Fiber, FreeOutcome, Status};

type FreeScene = softsweep::sweep::Sweep<softsweep::models::free::FreeModel>;

fn scene(text: &str) -> FreeScene {
    FreeScene::parse(text, "test.toml", "test").unwrap_or_else(|e| panic!("{e}"))
}

/// A scene whose axes hold the given values (a product design over random axis values).
fn values_scene(alpha: &[f64], beta: &[f64], gamma: &[f64], volume: &[f64]) -> FreeScene {
    let list = |v: &[f64]| v.iter().map(|x| format!("{x:?}")).collect::<Vec<_>>().join(", ");
    scene(&format!(
        r#"model = "free"
[free]
unit = "mm"
radius = 5.0
length = 300.0
[target]
tube_diameter = 19.0
[[sweep.axes]]
key = "alpha"
values = [{}]
[[sweep.axes]]
key = "beta"
values = [{}]
[[sweep.axes]]
key = "gamma"
values = [{}]
[[sweep.axes]]
key = "volume"
values = [{}]
"#,
        list(alpha),
        list(beta),
        list(gamma),
        list(volume)
    ))
}

/// Random extreme-inclusive values: uniform angles in (-90, 90) plus a few near 0, +-90 and
/// near each other's negatives.
fn random_cases_v(n_ab: usize, n_g: usize, n_v: usize, seed: u64, vol: &dyn Fn(usize, usize) -> f64) -> FreeScene {
    let mut r = Rng(seed);
    let mut ang = |n: usize| -> Vec<f64> {
        (0..n)
            .map(|i| match i % 10 {
                0 => r.range(-1.0, 1.0),                                   // near 0
                1 => 90.0 - r.range(0.0, 1.0) * r.range(0.0, 1.0),         // near +90
                2 => -90.0 + r.range(0.0, 1.0) * r.range(0.0, 1.0),        // near -90
                _ => r.range(-90.0, 90.0),
            })
            .collect()
    };
    let alpha = ang(n_ab);
    let beta = ang(n_ab);
    let gamma = ang(n_g);
    let volume: Vec<f64> = (0..n_v).map(|i| vol(i, n_v)).collect();
    values_scene(&alpha, &beta, &gamma, &volume)
}

/// Whether a case is well conditioned: wrap angles away from 0 and +-90 deg and from each
/// other (eq. 12-13 divide by sin(a - b) and the sign of 0 is undefined), gamma away from
/// +-90 deg (tan gamma enters R and phi), V >= 1.05.
fn well_conditioned(v: [f64; 4]) -> bool {
    let ok_angle = |x: f64| x.abs() >= 1.0 && x.abs() <= 89.0;
    ok_angle(v[0]) && ok_angle(v[1]) && (v[0] - v[1]).to_radians().sin().abs() >= 0.05 && v[2].abs() >= 1.0 && v[2].abs() <= 88.0 && v[3] >= 1.05
}

/// Errors of `b` against the reference `a`: relative lambda1, lambda2; absolute twist (rad);
/// R relative to max(R, r); cost relative to 1 + cost.
fn errors(a: &FreeOutcome, b: &FreeOutcome, r: f64) -> [f64; 5] {
    let rel = |x: f64, y: f64| (x - y).abs() / x.abs();
    [rel(a.lambda1, b.lambda1), rel(a.lambda2, b.lambda2), (a.twist - b.twist).abs(), (a.helix_radius - b.helix_radius).abs() / a.helix_radius.max(r), (a.cost - b.cost).abs() / (1.0 + a.cost)]
}

/// The documented f32 error budget on well-conditioned cases (docs/MODEL.md, "f32 error
/// budget"): lambda1, lambda2 relative; twist absolute in rad; R relative to max(R, r); cost
/// relative to 1 + cost.
const F32_BOUND: [f64; 5] = [1e-5, 1e-5, 5e-4, 1e-4, 2e-4];
/// The same for the f64 kernel against the f64 reference.
const F64_BOUND: [f64; 5] = [1e-13, 1e-13, 1e-11, 1e-11, 1e-11];

#[test]
fn gpu_and_f32_agree_with_the_f64_reference_on_100k_random_cases() {
    // 50 x 50 x 8 x 5 = 100,000 cases; a tenth of the angles within 1 deg of 0, +90 and -90.
    let s = random_cases_v(50, 8, 5, 7, &|i, n| 1.0 + 1e-3 + 1.5 * (i as f64 / (n - 1) as f64));
    let n = s.count();
    assert_eq!(n, 100_000);
    let idx: Vec<usize> = (0..n).collect();
    let r64 = s.evaluate_with(&idx, Precision::F64, None).unwrap();
    let mut sets: Vec<(&str, Vec<FreeOutcome>, [f64; 5])> = vec![("cpu f32", s.evaluate_with(&idx, Precision::F32, None).unwrap(), F32_BOUND)];
    if let Some(ctx) = gpu_context() {
        sets.push(("gpu f32", s.evaluate_with(&idx, Precision::F32, Some(&ctx)).unwrap(), F32_BOUND));
        if ctx.f64 {
            sets.push(("gpu f64", s.evaluate_with(&idx, Precision::F64, Some(&ctx)).unwrap(), F64_BOUND));
        }
    }
    let counts = Status::ALL.map(|st| r64.iter().filter(|o| o.status == st).count());
    eprintln!("statuses (ok, degenerate, locked, no_solution, non_finite): {counts:?}");
    assert!(counts[0] > 20_000 && counts[2] > 20_000, "{counts:?}");
    for (name, out, bound) in &sets {
        let mut worst = [0.0f64; 5];
        let mut checked = 0;
        for (i, (a, b)) in r64.iter().zip(out).enumerate() {
            assert_eq!(a.status, b.status, "{name}: case {i} {:?}", s.params(i).fixed);
            if a.status != Status::Ok || !well_conditioned(s.params(i).fixed) {
                continue;
            }
            checked += 1;
            let e = errors(a, b, s.model.scene.base.radius);
            for k in 0..5 {
                worst[k] = worst[k].max(e[k]);
                assert!(e[k] <= bound[k], "{name}: case {i} {:?}: error {k} = {:e} > {:e}\n{a:?}\n{b:?}", s.params(i).fixed, e[k], bound[k]);
            }
        }
        eprintln!("{name}: {checked} well-conditioned ok cases; worst l1 {:.2e} l2 {:.2e} twist {:.2e} R {:.2e} cost {:.2e}", worst[0], worst[1], worst[2], worst[3], worst[4]);
        assert!(checked > 5_000, "{name}: {checked}");
    }
}


const PAPER: &str = include_str!("../sweeps/paper-free.toml");

fn grid_deg() -> Vec<f64> {
    (-90..=90).map(|d| d as f64).collect()
}

#[test]
fn mckibben_has_zero_twist_and_the_magic_angle_is_stationary() {
    for al in [20.0, 40.0, 54.0, 56.0, 72.0, 80.0, 88.0] {
        for v in [1.05, 1.3] {
            let k = free::solve(&Fiber::from_deg(al), &Fiber::from_deg(-al), v);
            if k.status == Status::Ok {
                assert_eq!(k.d, 0.0, "alpha = -beta = {al}, V {v}: twist {}", k.d);
            }
        }
    }
    // 54.7356 deg = atan(sqrt 2): dV / dlambda1 = 0 at rest, so the FREE neither extends nor
    // contracts to first order; below it contracts, above it extends.
    let magic = 2f64.sqrt().atan().to_degrees();
    let (a, b) = (Fiber::from_deg(magic), Fiber::from_deg(-magic));
    let br = free::Branch::new(&a, &b);
    let p = br.at(br.p_rest, 1.0);
    assert!(p.dg.abs() < 1e-12, "dV/dp at rest {}", p.dg);
    let l1 = |d: f64| free::solve(&Fiber::from_deg(d), &Fiber::from_deg(-d), 1.001).lambda1;
    assert!(l1(magic - 2.0) < 1.0 && l1(magic + 2.0) > 1.0, "{} {}", l1(magic - 2.0), l1(magic + 2.0));
    // The extender of Table II (80 / -80 deg): for alpha = -beta eq. 12 and 14 reduce to
    // V = lambda1 (1 - lambda1^2 cos^2 a) / sin^2 a; it extends, more with more V.
    let e = |v| free::axial_stretch(80.0, -80.0, v).unwrap();
    let (c, s) = (80f64.to_radians().cos(), 80f64.to_radians().sin());
    for v in [1.1, 1.2, 1.3] {
        let l = e(v);
        assert!((l * (1.0 - l * l * c * c) / (s * s) - v).abs() < 1e-12, "V {v}: lambda1 {l}");
    }
    assert!(e(1.3) > e(1.2) && e(1.2) > 1.0);
}

#[test]
fn newton_solutions_satisfy_eq_9_10_14_and_stay_below_the_lock() {
    let g = grid_deg();
    let mut solved = 0;
    for v in [1.05, 1.3, 2.0] {
        for &al in &g {
            for &be in &g {
                let (a, b) = (Fiber::from_deg(al), Fiber::from_deg(be));
                let k = free::solve(&a, &b, v);
                if k.status != Status::Ok {
                    continue;
                }
                solved += 1;
                // Squared eq. 9 and 10 with (theta + delta) / theta = 1 + d cot(a).
                for f in [&a, &b] {
                    let res = k.lambda1.powi(2) * f.c * f.c + k.lambda2.powi(2) * (f.s + k.d * f.c).powi(2) - 1.0;
                    assert!(res.abs() < 1e-12, "({al}, {be}, V {v}): eq. 9/10 residual {res:e}");
                }
                let r14 = k.lambda1 * k.lambda2 * k.lambda2 - v;
                assert!(r14.abs() < 1e-12, "({al}, {be}, V {v}): eq. 14 residual {r14:e}");
                let lock = 1.0 / a.c.abs().max(b.c.abs());
                assert!(k.lambda1 <= lock && k.lambda2 > 0.0, "({al}, {be}): lambda1 {} lock {lock}", k.lambda1);
                assert!(k.iterations < free::MAX_NEWTON);
            }
        }
    }
    assert!(solved > 40_000, "{solved}");
}

#[test]
fn degenerate_and_locked_cases_get_a_status() {
    let obj = FreeScene::parse(PAPER, "p", "p").unwrap().model.scene.objective;
    let ev = |a: f64, b: f64, g: f64, v: f64| free::evaluate::<f64>(&Fiber::from_deg(a), &Fiber::from_deg(b), Some(&Fiber::from_deg(g)), v, 5.0, 300.0, &obj).status;
    assert_eq!(ev(30.0, 30.0, -14.0, 1.3), Status::Degenerate); // sin(a - b) = 0
    assert_eq!(ev(0.0, 60.0, -14.0, 1.3), Status::Degenerate); // sgn(0)
    assert_eq!(ev(90.0, -60.0, -14.0, 1.3), Status::Degenerate);
    assert_eq!(ev(72.0, -90.0, -14.0, 1.3), Status::Degenerate);
    assert_eq!(ev(72.0, -72.0, 0.0, 1.3), Status::Degenerate); // psi = 0
    assert_eq!(ev(72.0, -72.0, 90.0, 1.3), Status::Degenerate);
    assert_eq!(ev(72.0, -72.0, -14.0, 50.0), Status::Locked); // beyond the reachable volume
    assert_eq!(ev(72.0, -72.0, -14.0, 1.3), Status::Ok);
    // A failed case carries NaN values, never a NaN without its status.
    let o = free::evaluate::<f64>(&Fiber::from_deg(72.0), &Fiber::from_deg(-72.0), Some(&Fiber::from_deg(-14.0)), 50.0, 5.0, 300.0, &obj);
    assert!(o.cost.is_nan() && o.lambda1.is_nan());
}

fn run_paper(backend: softsweep::backend::BackendChoice, precision: softsweep::model::Precision) -> (tempfile::TempDir, serde_json::Value) {
    let dir = tempfile::tempdir().unwrap();
    let opt = softsweep::sweep::Job { backend, precision, run: softsweep::sweep::RunOptions { out: Some(dir.path().to_path_buf()), quiet: true, ..Default::default() }, ..Default::default() };
    let rep = softsweep::sweep::run_path(Some(std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/sweeps/paper-free.toml"))), &opt).unwrap();
    (dir, rep.summary)
}

fn assert_table_ii(s: &serde_json::Value) {
    let b = &s["best"];
    let d = (b["alpha"].as_f64().unwrap(), b["beta"].as_f64().unwrap(), b["gamma"].as_f64().unwrap());
    assert!(d == (72.0, -72.0, -14.0) || d == (-72.0, 72.0, -14.0), "best {d:?}: {b}");
    assert_eq!(s["cases"], 5_929_741);
    assert_eq!(s["best_ties"], 4, "(+-72, -+72, +-14) are one four-fold optimum");
    let c = b["cost"].as_f64().unwrap();
    assert!((c - 0.0164827).abs() < 2e-6, "{c}");
}

#[test]
fn table_ii_on_the_cpu() {
    use softsweep::backend::BackendChoice::Cpu;
    use softsweep::model::Precision::*;
    let (dir, s) = run_paper(Cpu, F64);
    assert_table_ii(&s);
    let counts = s["status_counts"].clone();
    let best = std::fs::read_to_string(dir.path().join("best.csv")).unwrap();
    assert_eq!(best.lines().count(), 11, "{best}");
    assert!(best.lines().nth(1).unwrap().starts_with("1,619096,18,162,76,-72,72,-14,1.3,ok,"), "{best}");
    let slice = std::fs::read_to_string(dir.path().join("slice-alpha-beta.csv")).unwrap();
    assert_eq!(slice.lines().count(), 181 * 181 + 1);
    assert!(slice.lines().all(|l| !l.contains(",NaN,") || l.contains(",degenerate,") || l.contains(",locked,")));
    let hm = std::fs::read_to_string(dir.path().join("heatmap-cost.csv")).unwrap();
    assert!(hm.starts_with("alpha\\beta,-90,-89,"), "{}", &hm[..40]);
    assert!(!dir.path().join("results.csv").exists(), "every row is not the default");
    let (_d2, s32) = run_paper(Cpu, F32);
    assert_table_ii(&s32);
    assert_eq!(s32["status_counts"], counts, "f32 and f64 statuses agree on the grid");
}

#[test]
fn table_ii_on_the_gpu() {
    use softsweep::backend::BackendChoice::{Cpu, Gpu};
    use softsweep::model::Precision::*;
    let Some(ctx) = gpu_context() else { return };
    let (_d, cpu) = run_paper(Cpu, F64);
    let mut precisions = vec![F32];
    if ctx.f64 {
        precisions.push(F64);
    }
    for p in precisions {
        let (_d, s) = run_paper(Gpu, p);
        assert_eq!(s["backend"], "gpu");
        assert_table_ii(&s);
        assert_eq!(s["status_counts"], cpu["status_counts"], "{p:?}");
    }
}

#[test]
fn all_rows_on_request_and_two_fiber_scenes() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("small.toml");
    std::fs::write(
        &path,
        r#"model = "free"
[free]
unit = "mm"
radius = 5.0
length = 300.0
volume = 1.3
[[sweep.axes]]
key = "alpha"
values = [60.0, 72.0, 80.0]
[[sweep.axes]]
key = "beta"
values = [-80.0, -72.0, 0.0]
[output]
all = true
"#,
    )
    .unwrap();
    let out = dir.path().join("out");
    let opt = softsweep::sweep::Job { backend: softsweep::backend::BackendChoice::Cpu, precision: softsweep::model::Precision::F64, run: softsweep::sweep::RunOptions { out: Some(out.clone()), quiet: true, ..Default::default() }, ..Default::default() };
    let rep = softsweep::sweep::run_path(Some(&path), &opt).unwrap();
    let res = std::fs::read_to_string(out.join("results.csv")).unwrap();
    assert_eq!(res.lines().count(), 10);
    assert!(res.lines().next().unwrap().starts_with("case,i_alpha,i_beta,alpha,beta,gamma,volume,status,lambda1"));
    // beta = 0 is degenerate; (80, -80) is the extender; no spiral columns without gamma.
    let row = |a: &str, b: &str| res.lines().find(|l| l.split(',').nth(3) == Some(a) && l.split(',').nth(4) == Some(b)).unwrap().to_string();
    assert!(row("60", "0").contains(",degenerate,"));
    let ext = row("80", "-80");
    let l1: f64 = ext.split(',').nth(8).unwrap().parse().unwrap();
    assert_eq!(l1, free::axial_stretch(80.0, -80.0, 1.3).unwrap());
    assert!(ext.ends_with(",NaN,NaN,NaN,NaN,NaN"), "{ext}");
    assert!(!out.join("best.csv").exists());
    assert_eq!(rep.summary["status_counts"]["degenerate"], 3);
}

#[test]
fn bad_free_scenes_are_refused_with_the_key_and_nothing_is_written() {
    let base = |extra: &str| format!("model = \"free\"\n[free]\nunit = \"mm\"\nradius = 5.0\nlength = 300.0\nvolume = 1.3\ngamma = -14.0\n{extra}");
    let cases = [
        (base("[[sweep.axes]]\nkey = \"alpha\"\nvalues = [95.0]\n[[sweep.axes]]\nkey = \"beta\"\nvalues = [1.0]\n"), "sweep.axes[1] value 1 (95)", "[-90, 90]"),
        (base("alpha = 10.0\nbeta = -91.0\n"), "free.beta", "[-90, 90]"),
        (base("alpha = 10.0\nbeta = 20.0\n").replace("radius = 5.0", "radius = 0.0"), "free.radius", "positive"),
        (base("alpha = 10.0\nbeta = 20.0\n").replace("volume = 1.3", "volume = 0.9"), "free.volume", "V >= 1"),
        (base("alpha = 10.0\nbeta = 20.0\n").replace("unit = \"mm\"", "unit = \"furlong\""), "free.unit", "expected one of m, cm, mm, in"),
        (base("beta = 20.0\n"), "free.alpha", "expected a value"),
        (
            base("[[sweep.axes]]\nkey = \"alpha\"\nstart = -90.0\nstop = 90.0\nstep = 0.001\n[[sweep.axes]]\nkey = \"beta\"\nstart = -90.0\nstop = 90.0\nstep = 0.001\n"),
            "sweep.axes",
            "more than the 4294967295",
        ),
        (base("alpha = 10.0\nbeta = 20.0\n[cost]\nq = [[1.0, 2.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]\n"), "cost.q", "symmetric"),
        (base("alpha = 10.0\nbeta = 20.0\n[cost]\nq = [1.0, -1.0, 1.0]\n"), "cost.q", "positive semidefinite"),
        (base("alpha = 10.0\nbeta = 20.0\n[output]\nheatmaps = [\"j_vol\"]\n"), "output.heatmaps[1]", "unknown metric"),
    ];
    for (text, key, msg) in cases {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bad.toml");
        std::fs::write(&path, &text).unwrap();
        let out = dir.path().join("out");
        let o = std::process::Command::new(common::bin()).arg("run").arg(&path).arg("--out").arg(&out).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{text}\n{err}");
        assert!(err.contains(&format!("`{key}`")) && err.contains(msg), "expected `{key}` and {msg:?} in: {err}");
        assert!(err.contains("bad.toml"), "{err}");
        assert!(!out.exists(), "nothing written for a bad scene");
    }
    // A syntax error names the line and column; an unknown key is refused.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.toml");
    std::fs::write(&path, base("alpha = 10.0\nbeta = 20.0\nwrap = 3\n")).unwrap();
    let o = std::process::Command::new(common::bin()).arg("run").arg(&path).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("bad.toml:10:1") && err.contains("unknown field `wrap`"), "{err}");
}

/// Every output of a FREE run folder: file name -> bytes (summary.json without timing fields).
fn outputs(dir: &std::path::Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    let mut m = std::collections::BTreeMap::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        // report.html names the command that made it (run or merge) and its times.
        if p.is_dir() || name == "part.json" || name.ends_with(".png") || name == "report.html" {
            continue;
        }
        let mut bytes = std::fs::read(&p).unwrap();
        if name == "summary.json" {
            let mut v: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
            for k in ["elapsed_s", "evaluation_s", "cases_per_s"] {
                v.as_object_mut().unwrap().remove(k);
            }
            bytes = v.to_string().into_bytes();
        }
        m.insert(name, bytes);
    }
    m
}

fn softsweep(args: &[&str]) -> String {
    let o = std::process::Command::new(common::bin()).args(args).output().unwrap();
    assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn the_paper_grid_shards_merges_and_resumes_like_one_run() {
    let dir = tempfile::tempdir().unwrap();
    let paper = concat!(env!("CARGO_MANIFEST_DIR"), "/sweeps/paper-free.toml");
    let p = |n: &str| dir.path().join(n).to_str().unwrap().to_string();
    softsweep(&["run", paper, "--chunk", "500000", "-q", "--out", &p("whole")]);
    let whole = outputs(&dir.path().join("whole"));
    assert!(whole.contains_key("best.csv") && whole.contains_key("slice-alpha-beta.csv"), "{:?}", whole.keys());
    // Three shards (counted from 1) and their merge.
    for k in 1..=3 {
        let out = softsweep(&["run", paper, "--chunk", "500000", "--shard", &format!("{k}/3"), "-q", "--out", &p(&format!("part{k}"))]);
        assert!(out.contains(&format!("shard {k}/3")), "{out}");
    }
    softsweep(&["merge", &p("part1"), &p("part2"), &p("part3"), "--out", &p("merged")]);
    assert_eq!(outputs(&dir.path().join("merged")), whole, "the merge of three shards is the single run");
    // Resume: a run whose chunks were partly lost evaluates only those; the kept chunk is
    // reused (its footer's evaluation time is marked and shows in the summary).
    softsweep(&["run", paper, "--chunk", "500000", "--keep-chunks", "-q", "--out", &p("resumed")]);
    let chunks = dir.path().join("resumed").join("chunks");
    let mut files: Vec<_> = std::fs::read_dir(&chunks).unwrap().map(|e| e.unwrap().path()).collect();
    files.sort();
    assert_eq!(files.len(), 12);
    for f in &files[1..] {
        std::fs::remove_file(f).unwrap();
    }
    let text = std::fs::read_to_string(&files[0]).unwrap();
    let footer = text.lines().last().unwrap();
    let mut v: serde_json::Value = serde_json::from_str(footer.strip_prefix("# ").unwrap()).unwrap();
    v["elapsed_s"] = serde_json::json!(1000.0);
    // A chunk edited with its checksum brought up to date is trusted (one with a stale
    // checksum is evaluated again: tests/hostile_input.rs).
    let edited = text.replace(footer, &format!("# {v}"));
    let (head, body) = edited.split_once('\n').unwrap();
    let mut h: serde_json::Value = serde_json::from_str(head.strip_prefix("# ").unwrap()).unwrap();
    use sha2::Digest;
    h["sha256"] = serde_json::json!(sha2::Sha256::digest(body.as_bytes()).iter().map(|b| format!("{b:02x}")).collect::<String>());
    std::fs::write(&files[0], format!("# {h}\n{body}")).unwrap();
    softsweep(&["run", paper, "--chunk", "500000", "--resume", "-q", "--out", &p("resumed")]);
    let s: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.path().join("resumed").join("summary.json")).unwrap()).unwrap();
    assert!(s["evaluation_s"].as_f64().unwrap() > 1000.0, "the first chunk was reused, not evaluated again");
    assert_eq!(outputs(&dir.path().join("resumed")), whole);
    assert!(!chunks.exists(), "a finished run removes its chunks");
}

#[test]
fn refine_finds_table_ii_with_a_fine_enough_coarse_grid() {
    let dir = tempfile::tempdir().unwrap();
    let paper = concat!(env!("CARGO_MANIFEST_DIR"), "/sweeps/paper-free.toml");
    let out = dir.path().join("r");
    softsweep(&["refine", paper, "--coarse", "17", "--keep", "8", "--out", out.to_str().unwrap()]);
    let js: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("refine.json")).unwrap()).unwrap();
    assert_eq!(js["metric"], "cost");
    assert_eq!(js["sense"], "minimize");
    // The full sweep's best (the lowest-index member of the four-fold tie).
    assert_eq!(js["best"]["case"], 619096, "{}", js["best"]);
    assert!(js["evaluations"].as_u64().unwrap() < 30_000, "{}", js["evaluations"]);
    // The default coarse grid (9 points per axis) lands in a local optimum of this landscape:
    // recorded here so that a change in the refinement that fixes it shows.
    softsweep(&["refine", paper, "--out", out.to_str().unwrap()]);
    let js: serde_json::Value = serde_json::from_slice(&std::fs::read(out.join("refine.json")).unwrap()).unwrap();
    assert!(js["best"]["cost"].as_f64().unwrap() > 0.0165, "{}", js["best"]);
}

#[test]
fn outcomes_do_not_depend_on_how_the_cases_are_cut() {
    // The CPU path walks ranges by an odometer and keeps the last kinematics per split; a
    // list, a whole range and ranges cut anywhere must give the same outcomes.
    let s = random_cases_v(12, 7, 3, 11, &|i, n| 1.0 + 0.6 * i as f64 / n as f64);
    let n = s.count();
    let idx: Vec<usize> = (0..n).collect();
    let list = s.evaluate_with(&idx, Precision::F64, None).unwrap();
    let b = common::cpu(Precision::F64);
    let ev = b.eval(&|_| {});
    // Bit for bit (NaN fields included).
    let bits = |v: &[FreeOutcome]| -> Vec<(Status, [u64; 8])> {
        v.iter().map(|o| (o.status, [o.lambda1, o.lambda2, o.twist, o.rho, o.helix_radius, o.helix_angle, o.lambda_x, o.cost].map(f64::to_bits))).collect()
    };
    let want = bits(&list);
    let whole = softsweep::model::Model::evaluate(&s.model, &s.space, softsweep::model::Cases::Range(0..n), &ev).unwrap();
    assert!(bits(&whole) == want, "a whole range differs from the list");
    let mut rng = Rng(5);
    let mut at = 0;
    while at < n {
        let len = (rng.range(1.0, 700.0) as usize).min(n - at);
        let part = softsweep::model::Model::evaluate(&s.model, &s.space, softsweep::model::Cases::Range(at..at + len), &ev).unwrap();
        assert!(bits(&part)[..] == want[at..at + len], "cases {at}..{}", at + len);
        at += len;
    }
}
