//! The tube model (seed 002): the WGSL kernel against the CPU reference on random cases of the
//! whole parameter box (f64 within 1e-10, f32 within 1e-4, statuses identical), and the model
//! through the command line: columns and statuses, dL proportional to L, results independent
//! of the chunking, the shipped scenes, and bad input refused with nothing written. The GPU
//! parts skip only without an adapter and without SOFTSWEEP_REQUIRE_GPU.

mod common;
use common::{gpu_context, Rng};
use softsweep::models::tube::equations::{self, Solution, Status, Tube, Winding};
use softsweep::models::tube::{gpu, TubeCase};

/// Random nondimensional cases over the whole box: channel and wall (B / A 1.1 - 3), Yeoh
/// C20 / C10 0 - 0.5 and C30 / C10 0 - 0.05 (every 7th case C20 = C30 = 0: neo-Hookean, with
/// its limit point), every winding (bare, hoop, helix of either hand, balanced) at angles
/// from the axis 1 - 89.9 deg, and P / C10 from -0.3 (suction: slack fibres) to 2.
fn cases(n: usize, seed: u64) -> Vec<TubeCase> {
    let mut r = Rng(seed);
    (0..n)
        .map(|i| {
            let outer = 1.1 + 1.9 * r.next();
            let neo = i % 7 == 0;
            let yeoh = [1.0, if neo { 0.0 } else { 0.5 * r.next() }, if neo { 0.0 } else { 0.05 * r.next() }];
            let alpha = (1.0 + 88.9 * r.next()).to_radians();
            let winding = match i % 5 {
                0 => Winding::Bare,
                1 => Winding::Hoop,
                2 => Winding::Helix { alpha, hand: 1.0 },
                3 => Winding::Helix { alpha, hand: -1.0 },
                _ => Winding::Balanced { alpha },
            };
            let p = if i % 11 == 0 { -0.3 * r.next() } else { 2.0 * r.next() * r.next() };
            TubeCase { tube: Tube { inner: 1.0, outer, yeoh, winding }, p, a0: 6.5, b0: 6.5 * outer, length: 100.0, pitch: f64::NAN, gap_ratio: f64::NAN, quadrature: equations::QUADRATURE }
        })
        .collect()
}

/// Worst relative difference of (a, lz, b, strain, expansion, psi) over the cases with
/// values; statuses equal.
fn compare(name: &str, cs: &[TubeCase], g: &[Solution], c: &[Solution], tol: f64) -> f64 {
    assert_eq!(g.len(), c.len());
    let mut worst: f64 = 0.0;
    let mut counts = std::collections::BTreeMap::new();
    for (k, (g, c)) in g.iter().zip(c).enumerate() {
        assert_eq!(g.status, c.status, "{name}: case {k} {:?} P {}: GPU {g:?} CPU {c:?}", cs[k].tube, cs[k].p);
        *counts.entry(format!("{:?}", c.status)).or_insert(0) += 1;
        if matches!(c.status, Status::Ok | Status::FibreSlack) {
            // Radii and the stretch (order one) relative to themselves; the strain, the radial
            // expansion and the twist relative to themselves or, where smaller, to the load's
            // strain scale |P| / C10, and at least to 1e-3 (0.1 % strain): the gradient's
            // rounding noise is absolute, so a strain far below that has only absolute digits.
            let scale = (cs[k].p.abs() / cs[k].tube.yeoh[0]).max(1e-3);
            for (x, y, floor) in [(g.a, c.a, 0.0), (g.lz, c.lz, 0.0), (g.b, c.b, 0.0), (g.strain, c.strain, scale), (g.expansion, c.expansion, scale), (g.psi, c.psi, scale)] {
                let d = if x == y { 0.0 } else { (x - y).abs() / y.abs().max(floor).max(f64::MIN_POSITIVE) };
                assert!(d <= tol, "{name}: case {k} {:?} P {}: GPU {g:?} CPU {c:?} (rel {d:e})", cs[k].tube, cs[k].p);
                worst = worst.max(d);
            }
        }
    }
    eprintln!("{name}: {} cases {counts:?}, worst relative difference {worst:e}", cs.len());
    // The box must exercise every status a case can end with.
    for s in ["Ok", "LimitPoint", "FibreSlack"] {
        assert!(counts.get(s).copied().unwrap_or(0) > 0, "{name}: no {s} case in the sample: {counts:?}");
    }
    worst
}

/// The kernel in `f64_` against the CPU reference in the same precision.
fn gpu_against_cpu(f64_: bool, seed: u64, tol: f64) {
    let Some(ctx) = gpu_context() else { return };
    let cs = cases(1200, seed);
    let refs: Vec<&TubeCase> = cs.iter().collect();
    let g = gpu::evaluate(&ctx, &refs, f64_, &|_| {}).unwrap();
    let c: Vec<Solution> = cs.iter().map(|c| if f64_ { equations::solve::<f64>(&c.tube, c.p) } else { equations::solve::<f32>(&c.tube, c.p) }).collect();
    compare(if f64_ { "f64" } else { "f32 against the f32 CPU" }, &cs, &g, &c, tol);
}

#[test]
fn the_f64_kernel_matches_the_cpu_on_random_cases_of_the_whole_box() {
    gpu_against_cpu(true, 2002, 1e-10);
}

#[test]
fn the_f32_kernel_matches_the_cpu_on_random_cases_of_the_whole_box() {
    gpu_against_cpu(false, 2003, 1e-4);
}

#[test]
fn the_f32_cpu_reference_is_within_1e_4_of_f64() {
    // Rounding, not a bug: the same algorithm in f32 against f64 on the same box.
    let cs = cases(1200, 2004);
    let a: Vec<Solution> = cs.iter().map(|c| equations::solve::<f32>(&c.tube, c.p)).collect();
    let b: Vec<Solution> = cs.iter().map(|c| equations::solve::<f64>(&c.tube, c.p)).collect();
    compare("f32 CPU against f64 CPU", &cs, &a, &b, 1e-4);
}

// ---- Through the command line.

const SCENE: &str = r#"model = "tube"
[tube]
unit = "mm"
channel = { shape = "square", area = 132.665 }
wall = 5.0
length = 100.0
[tube.material]
c10 = 0.11
c20 = 0.02
unit = "MPa"
[tube.fibre]
winding_angle = 9.0
diameter = 0.5
[load]
pressure = 60.0
unit = "kPa"
"#;

fn run(dir: &std::path::Path, text: &str, args: &[&str]) -> std::process::Output {
    let path = dir.join("scene.toml");
    std::fs::write(&path, text).unwrap();
    std::process::Command::new(common::bin()).arg("run").arg(&path).arg("--out").arg(dir.join("out")).args(args).env("XDG_RUNTIME_DIR", "/tmp").output().unwrap()
}

fn table(path: &std::path::Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let head = lines.next().unwrap().split(',').map(String::from).collect();
    (head, lines.map(|l| l.split(',').map(String::from).collect()).collect())
}

fn col(head: &[String], name: &str) -> usize {
    head.iter().position(|h| h == name).unwrap_or_else(|| panic!("no column {name} in {head:?}"))
}

#[test]
fn a_winding_sweep_writes_every_column_and_elongation_is_proportional_to_length() {
    let dir = tempfile::tempdir().unwrap();
    let text = format!(
        "{SCENE}[[sweep.axes]]\nkey = \"tube.length\"\nvalues = [80.0, 100.0, 120.0]\n[[sweep.axes]]\nkey = \"tube.fibre.winding_angle\"\nvalues = [0.0, 3.0, 9.0, 15.0]\n"
    )
    .replace("length = 100.0\n", "")
    .replace("winding_angle = 9.0\n", "");
    let o = run(dir.path(), &text, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (h, rows) = table(&dir.path().join("out/results.csv"));
    assert_eq!(rows.len(), 12);
    for c in ["shape", "bore_radius", "outer_radius", "status", "elongation", "twist", "radial_expansion", "lz", "a", "b", "pitch", "gap_ratio", "residual", "iterations"] {
        col(&h, c);
    }
    let (el, st, tw, pitch) = (col(&h, "elongation"), col(&h, "status"), col(&h, "twist"), col(&h, "pitch"));
    for r in &rows {
        assert_eq!(r[st], "ok");
        assert_eq!(r[col(&h, "shape")], "square");
    }
    // dL = (lz - 1) L: rows k (80 mm), k + 4 (100 mm), k + 8 (120 mm) share the angle.
    for k in 0..4 {
        let e: Vec<f64> = [0, 4, 8].iter().map(|d| rows[k + d][el].parse().unwrap()).collect();
        assert!((e[0] / 80.0 - e[1] / 100.0).abs() < 1e-12 && (e[2] / 120.0 - e[1] / 100.0).abs() < 1e-12, "{e:?}");
    }
    // Hoop winding: no twist, zero pitch; a helix twists and its pitch rises with the angle.
    assert_eq!(rows[0][tw], "0");
    assert_eq!(rows[0][pitch], "0");
    let p: Vec<f64> = (1..4).map(|k| rows[k][pitch].parse().unwrap()).collect();
    assert!(p[0] < p[1] && p[1] < p[2], "{p:?}");
    assert!(rows[1][tw].parse::<f64>().unwrap() != 0.0);
    assert!(dir.path().join("out/heatmap-elongation.png").exists());
}

#[test]
fn a_pressure_curve_does_not_depend_on_the_chunking() {
    let dir = tempfile::tempdir().unwrap();
    let text = format!("{SCENE}[[sweep.axes]]\nkey = \"load.pressure\"\nstart = 0.0\nstop = 120.0\nstep = 5.0\n").replace("pressure = 60.0\n", "");
    let a = run(dir.path(), &text, &[]);
    assert!(a.status.success(), "{}", String::from_utf8_lossy(&a.stderr));
    let whole = std::fs::read_to_string(dir.path().join("out/results.csv")).unwrap();
    let b = run(dir.path(), &text, &["--chunk", "1"]);
    assert!(b.status.success(), "{}", String::from_utf8_lossy(&b.stderr));
    let chunked = std::fs::read_to_string(dir.path().join("out/results.csv")).unwrap();
    assert_eq!(whole, chunked);
    // The curve rises with the pressure.
    let (h, rows) = table(&dir.path().join("out/results.csv"));
    let e: Vec<f64> = rows.iter().map(|r| r[col(&h, "elongation")].parse().unwrap()).collect();
    assert_eq!(e[0], 0.0);
    assert!(e.windows(2).all(|w| w[1] > w[0]), "{e:?}");
}

#[test]
fn a_bare_tube_past_its_limit_point_and_a_fibre_under_suction_get_their_statuses() {
    let dir = tempfile::tempdir().unwrap();
    // A thin neo-Hookean bare tube: its inflation maximum is near 24 kPa (the unit test's
    // displacement-controlled curve); the pressure axis crosses it.
    let bare = "model = \"tube\"\n[tube]\nunit = \"mm\"\ninner_radius = 6.5\nwall = 1.0\nlength = 100.0\n[tube.material]\nc10 = 0.11\nunit = \"MPa\"\n[load]\nunit = \"kPa\"\n[[sweep.axes]]\nkey = \"pressure\"\nvalues = [10.0, 20.0, 30.0, 60.0]\n";
    let o = run(dir.path(), bare, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (h, rows) = table(&dir.path().join("out/results.csv"));
    let st: Vec<&str> = rows.iter().map(|r| r[col(&h, "status")].as_str()).collect();
    assert_eq!(st, ["ok", "ok", "limit_point", "limit_point"]);
    // No value under a status without one, and no pitch without a fibre.
    assert_eq!(rows[2][col(&h, "elongation")], "NaN");
    assert_eq!(rows[0][col(&h, "pitch")], "");
    let wound = format!("{SCENE}[[sweep.axes]]\nkey = \"pressure\"\nvalues = [-20.0, 60.0]\n").replace("pressure = 60.0\n", "").replace("winding_angle = 9.0", "winding_angle = 0.0");
    let o = run(dir.path(), &wound, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (h, rows) = table(&dir.path().join("out/results.csv"));
    assert_eq!(rows[0][col(&h, "status")], "fibre_slack");
    assert_eq!(rows[1][col(&h, "status")], "ok");
}

#[test]
fn bad_tube_input_is_refused_with_its_key_and_nothing_is_written() {
    let bad = [
        (SCENE.replace("c10 = 0.11", "c10 = -0.11"), "tube.material.c10"),
        (SCENE.replace("wall = 5.0", "wall = 0.0"), "tube.wall"),
        (SCENE.replace("shape = \"square\"", "shape = \"star\""), "tube.channel.shape"),
        (SCENE.replace("unit = \"kPa\"", "unit = \"kpa\""), "load.unit"),
        (SCENE.replace("winding_angle = 9.0", "winding_angle = 90.0"), "tube.fibre.winding_angle"),
        (SCENE.replace("winding_angle = 9.0", "winding_angle = 9.0\nfamilies = 3"), "tube.fibre.families"),
        (format!("{SCENE}[[sweep.axes]]\nkey = \"tube.channel.sides\"\nvalues = [3, 4.5]\n").replace("shape = \"square\", ", ""), "tube.channel.sides"),
        (SCENE.replace("winding_angle = 9.0", "winding_angle = 9.0\nangle_from_axis = 81.0"), "tube.fibre"),
        (SCENE.replace("wall = 5.0", "wall = \"thick\""), "scene.toml:5:8"),
        (format!("{SCENE}[[sweep.axes]]\nkey = \"tube.fibre.pitch\"\nvalues = [1.0]\n"), "tube.fibre.pitch"),
        (format!("{SCENE}[[sweep.axes]]\nkey = \"wall\"\nvalues = [1.0]\n"), "tube.wall"),
    ];
    for (text, key) in bad {
        let dir = tempfile::tempdir().unwrap();
        let o = run(dir.path(), &text, &[]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{key}: {err}");
        assert!(err.contains("scene.toml") && err.contains(key), "{key}: {err}");
        assert!(!err.contains("panicked"), "{err}");
        assert!(!dir.path().join("out").exists(), "{key}: an output folder was written");
    }
}

#[test]
fn a_box_behnken_design_of_the_tube_runs_and_fits() {
    // The engine's designs and response surfaces on a tube scene: 13 runs over wall, winding
    // angle and pressure; elongation falls with the wall and the angle and rises with P.
    let dir = tempfile::tempdir().unwrap();
    let text = format!(
        "{}[sweep]\ndesign = \"box-behnken\"\ncenter_points = 1\n[[sweep.factors]]\nkey = \"tube.wall\"\nlow = 4.0\nhigh = 6.0\n[[sweep.factors]]\nkey = \"winding_angle\"\nlow = 3.0\nhigh = 15.0\n[[sweep.factors]]\nkey = \"pressure\"\nlow = 40.0\nhigh = 80.0\n",
        SCENE.replace("wall = 5.0\n", "").replace("winding_angle = 9.0\n", "").replace("pressure = 60.0\n", "")
    );
    let o = run(dir.path(), &text, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (_, rows) = table(&dir.path().join("out/results.csv"));
    assert_eq!(rows.len(), 13);
    let r = std::process::Command::new(common::bin()).arg("rsm").arg(dir.path().join("out")).args(["--response", "elongation", "--maximize", "elongation"]).output().unwrap();
    let text = String::from_utf8_lossy(&r.stdout).to_string() + &String::from_utf8_lossy(&r.stderr);
    assert!(r.status.success(), "{text}");
    assert!(text.contains("tube.wall = 4") && text.contains("winding_angle = 3") && text.contains("pressure = 80"), "{text}");
}

#[test]
fn the_quadrature_presets_hold_their_error_over_the_whole_box() {
    // --accuracy fast / balanced / precise = 8 / 12 / 16 Gauss-Legendre points, against 32, on
    // the random box (B / A up to 3, strains up to the inflation limit): statuses equal, values
    // within the bound each preset promises in docs/MODEL.md.
    let cs = cases(1200, 2005);
    let reference: Vec<Solution> = cs.iter().map(|c| equations::solve_with::<f64>(&c.tube, c.p, 32)).collect();
    for (n, bound) in [(8, 1e-6), (12, 1e-10), (16, 1e-12)] {
        let got: Vec<Solution> = cs.iter().map(|c| equations::solve_with::<f64>(&c.tube, c.p, n)).collect();
        let worst = compare(&format!("{n} points against 32"), &cs, &got, &reference, bound);
        eprintln!("{n} points: worst {worst:e}");
    }
}

#[path = "common/hostile.rs"]
mod hostile;

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig { cases: 64, .. proptest::prelude::ProptestConfig::default() })]

    /// Any hostile value in any numeric field of the winding scene: an error, or cases that end
    /// with a status and finite values under `ok`; arbitrary bytes never panic.
    #[test]
    fn tube_scene_fields_take_any_value_without_panic(field in 0usize..11, v in 0usize..hostile::HOSTILE.len(), bytes in proptest::collection::vec(proptest::prelude::any::<u8>(), 0..300)) {
        const FIELDS: [&str; 11] = ["area = 132.665", "wall = 5.0", "length = 100.0", "c10 = 0.11", "c20 = 0.02", "diameter = 0.5", "pressure = 60.0", "start = 3.0", "stop = 15.0", "step = 0.1", "families = 1"];
        let text = std::fs::read_to_string(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps/seed002-winding.toml")).unwrap();
        let r = hostile::check_field::<softsweep::models::tube::TubeModel>(&text, FIELDS[field], hostile::HOSTILE[v], "elongation");
        proptest::prop_assert!(r.is_ok(), "{}", r.unwrap_err());
        let _ = softsweep::sweep::Sweep::<softsweep::models::tube::TubeModel>::parse(&String::from_utf8_lossy(&bytes), "b.toml", "b");
    }
}
