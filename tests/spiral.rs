//! The spiral model (seed 001) through the command line. Quasi-static: the three centrelines
//! over a pressure axis (monotone unwinding, the pressure for 270 deg with Archimedes
//! highest), gravity, a rest curvature the section cannot take as a status. Impact: the seed's
//! Box-Behnken on a coarse rod (statuses, frequency = 1 / time, independent of chunking), and
//! bad input refused with its key and nothing written.

mod common;

fn run(dir: &std::path::Path, text: &str, args: &[&str]) -> std::process::Output {
    let path = dir.join("scene.toml");
    std::fs::write(&path, text).unwrap();
    std::process::Command::new(common::bin()).arg("run").arg(&path).arg("--out").arg(dir.join("out")).args(args).env("XDG_RUNTIME_DIR", "/tmp").output().unwrap()
}

/// The scene is refused (exit 2) naming `key` and the file, and nothing is written.
fn refused(text: &str, key: &str) {
    let dir = tempfile::tempdir().unwrap();
    let o = run(dir.path(), text, &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{key}: {err}");
    assert!(err.contains(key) && err.contains("scene.toml"), "{key}: {err}");
    assert!(!dir.path().join("out").exists(), "{key}");
}

fn scene() -> String {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps/seed001-spirals.toml");
    std::fs::read_to_string(path).unwrap()
}

fn rows(dir: &std::path::Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(dir.join("out/results.csv")).unwrap();
    let mut l = text.lines();
    let h = l.next().unwrap().split(',').map(String::from).collect();
    (h, l.map(|r| r.split(',').map(String::from).collect()).collect())
}

#[test]
fn the_three_spirals_unwind_with_pressure_and_archimedes_needs_the_most() {
    let dir = tempfile::tempdir().unwrap();
    let o = run(dir.path(), &scene(), &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (h, r) = rows(dir.path());
    let c = |n: &str| h.iter().position(|x| x == n).unwrap();
    assert_eq!(r.len(), 75);
    let mut p270 = vec![];
    for k in 0..3 {
        let block = &r[25 * k..25 * (k + 1)];
        assert!(block.iter().all(|x| x[c("status")] == "ok"));
        let u: Vec<f64> = block.iter().map(|x| x[c("unwinding")].parse().unwrap()).collect();
        assert_eq!(u[0], 0.0);
        assert!(u.windows(2).all(|w| w[1] > w[0]), "{u:?}");
        p270.push(block[0][c("pressure_to_target")].parse::<f64>().unwrap());
    }
    assert_eq!([r[0][c("centreline")].as_str(), r[25][c("centreline")].as_str(), r[50][c("centreline")].as_str()], ["archimedes", "logarithmic", "golden"]);
    assert!(p270[0] > p270[1] && p270[0] > p270[2], "{p270:?}");
}

#[test]
fn too_curved_not_reached_and_the_gpu_get_their_answers() {
    let dir = tempfile::tempdir().unwrap();
    // r0 = 5 mm: kappa0 H > 1 at the base; max_pressure 0.1 MPa is below the 270 deg pressure.
    let text = scene().replace("start_radius = 20.0", "start_radius = 20.0\n").replace("[[sweep.axes]]\nkey = \"spiral.centreline\"", "[[sweep.axes]]\nkey = \"spiral.start_radius\"\nvalues = [5.0, 20.0]\n[[sweep.axes]]\nkey = \"spiral.centreline\"").replace("start_radius = 20.0\n\n", "").replace("max_pressure = 1.0", "max_pressure = 0.1");
    let o = run(dir.path(), &text, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (h, r) = rows(dir.path());
    let st = h.iter().position(|x| x == "status").unwrap();
    assert!(r[..75].iter().all(|x| x[st] == "invalid"));
    assert!(r[75..].iter().all(|x| x[st] == "not_reached"));
    // Gravity in the static analysis is a CPU shooting method: the GPU is refused with why.
    let grav = scene().replace("nodes = 129\n", "nodes = 129\ngravity = { g = 9.81, angle = 90.0 }\n");
    let g = run(tempfile::tempdir().unwrap().path(), &grav, &["--backend", "gpu"]);
    assert_eq!(g.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&g.stderr).contains("runs on the CPU only"), "{}", String::from_utf8_lossy(&g.stderr));
}

#[test]
fn bad_spiral_input_is_refused_with_its_key_and_nothing_is_written() {
    let s = scene();
    let bad = [
        (s.replace("c10 = 0.096", "c10 = 0.0"), "spiral.material.c10"),
        (s.replace("top = 4.0", "top = -4.0"), "spiral.section.top"),
        (s.replace("golden = { a = 0.94 }", "golden = { a = -0.94 }"), "spiral.golden.a"),
        (s.replace("values = [0, 1, 2]", "values = [0, 1, 3]"), "spiral.centreline"),
        (s.replace("nodes = 129", "nodes = 128"), "analysis.nodes"),
        (s.replace("max_pressure = 1.0\n", ""), "analysis.max_pressure"),
        (s.replace("[analysis]\n", "[analysis]\nkind = \"dynamic\"\n"), "analysis.kind"),
        (s.replace("[analysis]\n", "[analysis]\nkind = \"impact\"\n"), "analysis.rise"),
        (s.replace("[analysis]\n", "[analysis]\nrise = \"step\"\n"), "analysis.rise"),
        (s.replace("unit = \"MPa\"\n\n[analysis]", "unit = \"GPa\"\n\n[analysis]"), "spiral.material.unit"),
    ];
    for (text, key) in bad {
        refused(&text, key);
    }
}

/// Seed 001's Box-Behnken scene on a coarse rod (8 segments) for speed.
fn impact_scene() -> String {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps/seed001-bbd.toml");
    std::fs::read_to_string(path).unwrap().replace("segments = 48", "segments = 8")
}

#[test]
fn the_seed_box_behnken_runs_with_a_status_per_case_and_chunking_changes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let o = run(dir.path(), &impact_scene(), &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (h, r) = rows(dir.path());
    let c = |n: &str| h.iter().position(|x| x == n).unwrap();
    assert_eq!(r.len(), 13);
    let mut seen = std::collections::BTreeSet::new();
    for x in &r {
        seen.insert(x[c("status")].clone());
        if x[c("status")] == "ok" {
            let (t, f, force) = (x[c("time_to_impact")].parse::<f64>().unwrap(), x[c("frequency")].parse::<f64>().unwrap(), x[c("peak_force")].parse::<f64>().unwrap());
            assert!((f * t - 1.0).abs() < 1e-12 && t > 0.0 && t < 0.5 && force > 0.0, "{x:?}");
        } else {
            // Censored: no values, never 0 N and 0 Hz.
            assert_eq!(x[c("status")], "no_contact");
            assert!(x[c("time_to_impact")].is_empty() && x[c("frequency")].is_empty() && x[c("peak_force")].is_empty(), "{x:?}");
        }
    }
    assert!(seen.contains("ok"), "{seen:?}");
    // The stiffest corner (BT 3, TT 5.5) does not reach the plate at 0.5 MPa.
    let stiff = r.iter().find(|x| x[c("BT")] == "3" && x[c("TT")] == "5.5").unwrap();
    assert_eq!(stiff[c("status")], "no_contact");
    let one = tempfile::tempdir().unwrap();
    let o = run(one.path(), &impact_scene(), &["--chunk", "1"]);
    assert!(o.status.success());
    assert_eq!(std::fs::read(dir.path().join("out/results.csv")).unwrap(), std::fs::read(one.path().join("out/results.csv")).unwrap());
    // And the response surfaces take it, the censored run left out and counted.
    let fit = std::process::Command::new(common::bin()).args(["rsm"]).arg(dir.path().join("out")).args(["--factors", "BT,CS,TT", "--response", "frequency", "--maximize", "frequency"]).output().unwrap();
    let text = String::from_utf8_lossy(&fit.stdout);
    let censored = r.iter().filter(|x| x[c("status")] == "no_contact").count();
    assert!(fit.status.success() && text.contains(&format!("n {}, left out {{\"no_contact\": {censored}}}", 13 - censored)), "{text}{}", String::from_utf8_lossy(&fit.stderr));
}

/// The same scenes on the GPU (both analyses, f64) give the CPU's statuses and values.
#[test]
fn the_gpu_gives_the_cpu_results_through_the_command_line() {
    if common::gpu_context().is_none() {
        return;
    }
    for text in [scene(), impact_scene()] {
        let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
        let oa = run(a.path(), &text, &[]);
        let ob = run(b.path(), &text, &["--backend", "gpu"]);
        assert!(oa.status.success() && ob.status.success(), "{}", String::from_utf8_lossy(&ob.stderr));
        let ((h, ra), (_, rb)) = (rows(a.path()), rows(b.path()));
        let st = h.iter().position(|x| x == "status").unwrap();
        assert_eq!(ra.len(), rb.len());
        for (x, y) in ra.iter().zip(&rb) {
            assert_eq!(x[st], y[st], "{x:?} vs {y:?}");
            for (u, v) in x.iter().zip(y).skip(st + 1) {
                if let (Ok(u), Ok(v)) = (u.parse::<f64>(), v.parse::<f64>()) {
                    assert!((u - v).abs() <= 1e-9 * u.abs().max(1e-6), "{x:?} vs {y:?}");
                }
            }
        }
    }
}

/// `softsweep simulate` on an impact case: the path over time, the contact, the same time to
/// impact as the sweep's row; the static analysis has no time history.
#[test]
fn simulate_writes_the_trajectory_of_one_impact_case() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("scene.toml");
    std::fs::write(&path, impact_scene()).unwrap();
    let sim = |args: &[&str]| std::process::Command::new(common::bin()).arg("simulate").arg(&path).args(args).output().unwrap();
    let o = sim(&["--case", "12", "--samples", "300", "--out", dir.path().join("sim").to_str().unwrap()]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(dir.path().join("sim/trajectory.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next().unwrap(), "t_s,pressure_pa,tip_x,tip_y,tip_speed_m_s,contact_force_n");
    let samples: Vec<Vec<f64>> = lines.map(|l| l.split(',').map(|x| x.parse().unwrap()).collect()).collect();
    assert!(samples.len() > 10 && samples.len() <= 601, "{} rows", samples.len());
    assert!(samples.windows(2).all(|w| w[1][0] > w[0][0]) && samples.iter().all(|r| r[1] >= 0.0 && r[1] <= 0.5e6 * (1.0 + 1e-12)));
    assert!(samples.iter().any(|r| r[5] > 0.0), "no contact in the samples");
    assert!(dir.path().join("sim/trajectory.png").exists());
    // The same case in the sweep.
    let r = run(dir.path(), &impact_scene(), &[]);
    assert!(r.status.success());
    let (h, res) = rows(dir.path());
    let t: f64 = res[12][h.iter().position(|x| x == "time_to_impact").unwrap()].parse().unwrap();
    assert!(text.contains(&format!("time_to_impact {t:.6} s")), "{text} vs {t}");
    let st = std::process::Command::new(common::bin()).arg("simulate").arg(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps/seed001-spirals.toml")).output().unwrap();
    assert_eq!(st.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&st.stderr).contains("no time history"));
}

#[test]
fn gravity_bends_the_quasi_static_spiral_one_way_or_the_other() {
    let p270 = |extra: &str| -> f64 {
        let dir = tempfile::tempdir().unwrap();
        let text = scene().replace("nodes = 129\n", &format!("nodes = 65\n{extra}")).replace("values = [0, 1, 2]", "values = [1]").replace("stop = 0.24", "stop = 0.0");
        let o = run(dir.path(), &text, &[]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let (h, r) = rows(dir.path());
        r[0][h.iter().position(|x| x == "pressure_to_target").unwrap()].parse().unwrap()
    };
    let (none, up, down) = (p270(""), p270("gravity = { g = 9.81, angle = 90.0 }\n"), p270("gravity = { g = 9.81, angle = -90.0 }\n"));
    assert!(up != none && down != none && (up - none).signum() != (down - none).signum(), "{none} {up} {down}");
}

#[test]
fn bad_impact_input_is_refused_with_its_key() {
    let s = impact_scene();
    let bad = [
        (s.replace("plate = { x = 128.39, y = 51.38, angle = 79.2, width = 30.0 }\n", ""), "analysis.plate.x"),
        (s.replace("rise = \"exponential\"\n", ""), "analysis.rise"),
        (s.replace("rise = \"exponential\"", "rise = \"linear\""), "analysis.rise"),
        (s.replace("rise_time = 0.02\n", ""), "analysis.rise_time"),
        (s.replace("rise = \"exponential\"", "rise = \"orifice\""), "analysis.valve"),
        (s.replace("damping = 5.0", "damping = -5.0"), "analysis.damping"),
        (s.replace("segments = 8", "segments = 1"), "analysis.segments"),
        (s.replace("t_max = 0.2", "t_max = 0.2\ncourant = 2.0"), "analysis.courant"),
        (s.replace("width = 30.0", "width = -30.0"), "analysis.plate.width"),
        (s.replace("density = 1070.0", "density = 0.0"), "spiral.material.density"),
        (s.replace("t_max = 0.2", "t_max = 0.2\ntarget_angle = 270.0"), "analysis.target_angle"),
    ];
    for (text, key) in bad {
        refused(&text, key);
    }
}

#[path = "common/hostile.rs"]
mod hostile;

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig { cases: 48, .. proptest::prelude::ProptestConfig::default() })]

    /// Any hostile value in any numeric field of the spirals scene: an error, or cases that end
    /// with a status and finite values where the status has them; arbitrary bytes never panic.
    #[test]
    fn spiral_scene_fields_take_any_value_without_panic(field in 0usize..14, v in 0usize..hostile::HOSTILE.len(), bytes in proptest::collection::vec(proptest::prelude::any::<u8>(), 0..300)) {
        const FIELDS: [&str; 14] = ["start_radius = 20.0", "length = 142.0", "top = 4.0", "side = 3.0", "bottom = 1.6", "chamber_area = 56.0", "aspect = 1.0", "c10 = 0.096", "c20 = 0.0095", "target_angle = 270.0", "max_pressure = 1.0", "nodes = 129", "stop = 0.24", "step = 0.01"];
        let r = hostile::check_field::<softsweep::models::spiral::SpiralModel>(&scene(), FIELDS[field], hostile::HOSTILE[v], "unwinding");
        proptest::prop_assert!(r.is_ok(), "{}", r.unwrap_err());
        let _ = softsweep::sweep::Sweep::<softsweep::models::spiral::SpiralModel>::parse(&String::from_utf8_lossy(&bytes), "b.toml", "b");
    }

    /// The same for the impact scene's fields (a 4-segment rod and a short run, for speed).
    #[test]
    fn impact_scene_fields_take_any_value_without_panic(field in 0usize..12, v in 0usize..hostile::HOSTILE.len()) {
        const FIELDS: [&str; 12] = ["start_radius = 20.0", "length = 142.0", "side = 3.0", "c10 = 0.096", "density = 1070.0", "rise_time = 0.02", "damping = 5.0", "t_max = 0.05", "x = 128.39", "angle = 79.2", "width = 30.0", "pressure = 0.5"];
        let text = impact_scene().replace("segments = 8", "segments = 4").replace("t_max = 0.2", "t_max = 0.05").replace("center_points = 5", "center_points = 1");
        let r = hostile::check_field::<softsweep::models::spiral::SpiralModel>(&text, FIELDS[field], hostile::HOSTILE[v], "frequency");
        proptest::prop_assert!(r.is_ok(), "{}", r.unwrap_err());
    }
}
