//! Locomotion per cycle (issue 7, part 3): the extender's kinematics (Table II, 80 / -80 deg)
//! turn Act 2's volume change in the forward and reverse windows into strokes in mm.

mod common;
use softsweep::models::robot::locomotion::{Extender, LocoStatus};
use common::Scene;
use softsweep::model::Precision;
use softsweep::models::robot::sim::{run_case};

fn paper_with(sets: &[&str]) -> Scene {
    let mut s = common::default_scene();
    let mut all = vec!["valves.area2=1.0986e-5".to_string(), "valves.area3=1.5488e-6".to_string()];
    all.extend(sets.iter().map(|s| s.to_string()));
    s.apply_overrides(&all).unwrap();
    assert_eq!(s.count(), 1);
    s
}

fn outcome(s: &Scene) -> softsweep::models::robot::sim::Outcome {
    let c = s.params(0).resolve();
    run_case(&c.robot, &c.events, &c.solver, Precision::F64)
}

#[test]
fn strokes_are_the_extender_stretch_between_the_window_volumes() {
    let s = paper_with(&[]);
    let o = outcome(&s);
    let l = o.locomotion.expect("the default scene asks for locomotion");
    assert_eq!(l.status, LocoStatus::Ok);
    // The default length is Act 2's length (0.3 m); the strokes grow with V_fwd and V_rev.
    let e = Extender::paper(0.3);
    assert_eq!(s.params(0).resolve().events.locomotion, Some(e));
    // V_fwd = x_C - x_B: the forward stroke is at least L * V_fwd * min dlambda1/dV over the
    // window; dlambda1/dV > sin^2 a / (1 - 3 cos^2 a) ~ 1.066 near rest and grows with V.
    let slope0 = 80f64.to_radians().sin().powi(2) / (1.0 - 3.0 * 80f64.to_radians().cos().powi(2));
    assert!(l.fwd_mm > 300.0 * o.v_fwd * slope0 && l.fwd_mm < 300.0 * o.v_fwd * 1.5 * slope0, "{l:?} vs V_fwd {}", o.v_fwd);
    assert!(l.rev_mm > 300.0 * o.v_rev * slope0 && l.rev_mm < 300.0 * o.v_rev * 1.5 * slope0, "{l:?} vs V_rev {}", o.v_rev);
    assert_eq!(l.mm, l.fwd_mm.min(l.rev_mm));
    // The kinematic length scales the strokes and leaves the dynamics alone.
    let half = outcome(&paper_with(&["locomotion.length=0.15"]));
    assert_eq!(half.j_vol, o.j_vol);
    let h = half.locomotion.unwrap();
    assert!((h.fwd_mm - l.fwd_mm / 2.0).abs() < 1e-9 && (h.rev_mm - l.rev_mm / 2.0).abs() < 1e-9, "{h:?} {l:?}");
    // A FREE wound below 54.7 deg contracts as it fills: negative strokes, reported as such.
    let c = outcome(&paper_with(&["locomotion.alpha=20", "locomotion.beta=-20"])).locomotion.unwrap();
    assert!(c.status == LocoStatus::Ok && c.fwd_mm < 0.0 && c.rev_mm < 0.0, "{c:?}");
    // At 40 deg it reaches at most V = 1.22 (dV/dlambda1 = 0 at lambda1 = 1 / (sqrt(3) cos a)):
    // Act 2 passes V = 1.3, so the extender is locked there, and says so.
    let l40 = outcome(&paper_with(&["locomotion.alpha=40", "locomotion.beta=-40"])).locomotion.unwrap();
    assert_eq!(l40.status, LocoStatus::Locked);
    assert!(l40.mm.is_nan());
}

#[test]
fn the_papers_28_mm_per_cycle_needs_an_extender_of_about_11_cm() {
    // The paper predicts 28 mm per cycle and measured 27 +- 4 mm, without the extender's length.
    // With the dynamics tied to the length (Vref = pi r^2 L for Act 2), L = 0.11 m gives it.
    let o = outcome(&paper_with(&["accumulators.2.length=0.11"]));
    let l = o.locomotion.unwrap();
    assert!((l.mm - 28.0).abs() < 4.0, "{l:?}");
    // At 0.3 m (the reading of Vref for every actuator) it is about three times that.
    let l3 = outcome(&paper_with(&[])).locomotion.unwrap();
    assert!(l3.mm > 2.5 * 28.0, "{l3:?}");
}

#[test]
fn locomotion_columns_only_where_the_scene_asks_and_bad_angles_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let run = |name: &str, text: &str, extra: &[&str]| {
        let scene = dir.path().join(format!("{name}.toml"));
        std::fs::write(&scene, text).unwrap();
        let out = dir.path().join(name);
        let r = std::process::Command::new(common::bin())
            .args(["run", scene.to_str().unwrap(), "-q", "--out", out.to_str().unwrap()])
            .args(extra)
            .output()
            .unwrap();
        (r, out)
    };
    let (r, out) = run("none", &common::small_scene("none", ""), &[]);
    assert!(r.status.success());
    assert!(!std::fs::read_to_string(out.join("results.csv")).unwrap().contains("locomotion"));
    let (r, out) = run("loco", &common::small_scene("loco", "[locomotion]\nlength = 0.1\n[output]\nheatmaps = [\"locomotion_mm\"]\n"), &[]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let text = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let mut rd = csv::Reader::from_reader(text.as_bytes());
    let h = rd.headers().unwrap().clone();
    let col = |n: &str| h.iter().position(|x| x == n).unwrap();
    let mut statuses = vec![];
    for row in rd.records() {
        let row = row.unwrap();
        // Every case here has an objective, so every locomotion is computed; a missing event
        // (t_C when Act 3 never reaches V_c) zeroes its window, as in eq. 22-23.
        assert_eq!(&row[col("locomotion_status")], "ok");
        let mm: f64 = row[col("locomotion_mm")].parse().unwrap();
        let v_fwd: f64 = row[col("v_fwd")].parse().unwrap();
        assert!(mm.is_finite() && (mm > 0.0) == (v_fwd > 0.0), "{mm} {v_fwd}");
        statuses.push(row[col("status")].to_string());
    }
    assert!(statuses.contains(&"ok".to_string()) && statuses.contains(&"event_missing".to_string()), "{statuses:?}");
    assert!(out.join("heatmap-locomotion_mm.csv").exists());
    // --set locomotion.length asks for it on a scene without the section.
    let (r, out) = run("set", &common::small_scene("set", ""), &["--set", "locomotion.length=0.1"]);
    assert!(r.status.success());
    assert!(std::fs::read_to_string(out.join("results.csv")).unwrap().contains("locomotion_mm"));
    for (name, extra, want) in [
        ("big", "[locomotion]\nalpha = 95.0\n", "locomotion.alpha"),
        ("same", "[locomotion]\nalpha = 30.0\nbeta = 30.0\n", "degenerate"),
        ("magic", "[locomotion]\nalpha = 54.7356103172\nbeta = -54.7356103172\n", "does not change"),
        ("len", "[locomotion]\nlength = -0.1\n", "locomotion.length"),
        ("key", "[locomotion]\nlenght = 0.1\n", "unknown field `lenght`"),
        ("map", "[output]\nheatmaps = [\"locomotion_mm\"]\n", "needs a [locomotion] section"),
    ] {
        let (r, out) = run(name, &common::small_scene(name, extra), &[]);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{name}: {err}");
        assert!(err.contains(want), "{name}: `{err}` lacks `{want}`");
        assert!(!out.exists());
    }
}

#[test]
fn gpu_locomotion_matches_the_cpu() {
    let Some(ctx) = common::gpu_context() else { return };
    let mut s = common::default_scene();
    s.apply_overrides(&["valves.area2=1.0986e-5".into()]).unwrap();
    let idx: Vec<usize> = (0..s.count()).step_by(7).collect();
    let cpu = s.evaluate_with(&idx, Precision::F64, None).unwrap();
    let gpu = s.evaluate_with(&idx, Precision::F64, Some(&ctx)).unwrap();
    for (i, (c, g)) in cpu.iter().zip(&gpu).enumerate() {
        assert_eq!(c.status, g.status, "case {}", idx[i]);
        let (lc, lg) = (c.locomotion.unwrap(), g.locomotion.unwrap());
        assert_eq!(lc.status, lg.status);
        if lc.status == LocoStatus::Ok {
            assert!((lc.mm - lg.mm).abs() < 1e-4, "case {}: {lc:?} vs {lg:?}", idx[i]);
        }
    }
}
