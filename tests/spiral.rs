//! The spiral model's quasi-static analysis (seed 001) through the command line: the three
//! centrelines over a pressure axis (monotone unwinding, the pressure for 270 deg with
//! Archimedes highest), a rest curvature the section cannot take as a status, the GPU refused
//! with a reason, and bad input refused with its key and nothing written.

mod common;

fn run(dir: &std::path::Path, text: &str, args: &[&str]) -> std::process::Output {
    let path = dir.join("scene.toml");
    std::fs::write(&path, text).unwrap();
    std::process::Command::new(common::bin()).arg("run").arg(&path).arg("--out").arg(dir.join("out")).args(args).env("XDG_RUNTIME_DIR", "/tmp").output().unwrap()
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
    assert!(r[..75].iter().all(|x| x[st] == "too_curved"));
    assert!(r[75..].iter().all(|x| x[st] == "not_reached"));
    let g = run(tempfile::tempdir().unwrap().path(), &scene(), &["--backend", "gpu"]);
    assert_eq!(g.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&g.stderr).contains("no kernel yet"));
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
        (s.replace("[analysis]\n", "[analysis]\nkind = \"impact\"\n"), "analysis.kind"),
        (s.replace("unit = \"MPa\"\n\n[analysis]", "unit = \"GPa\"\n\n[analysis]"), "spiral.material.unit"),
    ];
    for (text, key) in bad {
        let dir = tempfile::tempdir().unwrap();
        let o = run(dir.path(), &text, &[]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{key}: {err}");
        assert!(err.contains(key) && err.contains("scene.toml"), "{key}: {err}");
        assert!(!dir.path().join("out").exists(), "{key}");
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
}
