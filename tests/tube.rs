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
/// values; statuses equal; the sample holds ok, limit_point and fibre_slack cases.
fn compare(name: &str, cs: &[TubeCase], g: &[Solution], c: &[Solution], tol: f64) -> f64 {
    compare_statuses(name, cs, g, c, tol, &["Ok", "LimitPoint", "FibreSlack"])
}

/// [`compare`] with the statuses the sample must hold.
fn compare_statuses(name: &str, cs: &[TubeCase], g: &[Solution], c: &[Solution], tol: f64, must: &[&str]) -> f64 {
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
    for s in must {
        assert!(counts.get(*s).copied().unwrap_or(0) > 0, "{name}: no {s} case in the sample: {counts:?}");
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

// ---- Thick walls (issue 34, item 6) and near-hoop helices (item 7).

/// Seed 002's silicone (C20 / C10 = 0.18) at 60 kPa, nondimensional (A = 1, C10 = 1).
const SEED_P: f64 = 0.06 / 0.11;

fn nd_tube(outer: f64, winding: Winding) -> Tube {
    Tube { inner: 1.0, outer, yeoh: [1.0, 0.02 / 0.11, 0.0], winding }
}

fn nd_case(tube: Tube, p: f64) -> TubeCase {
    TubeCase { tube, p, a0: 6.5, b0: 6.5 * tube.outer, length: 100.0, pitch: f64::NAN, gap_ratio: f64::NAN, quadrature: equations::QUADRATURE }
}

/// Thick walls of every winding: wall / bore 47, 155 and 1540 (B / A 48, 156, 1541).
fn thick_cases() -> Vec<TubeCase> {
    let alpha = 81f64.to_radians();
    let mut out = vec![];
    for ratio in [47.0, 155.0, 1540.0] {
        for w in [Winding::Helix { alpha, hand: 1.0 }, Winding::Helix { alpha: 60f64.to_radians(), hand: -1.0 }, Winding::Hoop, Winding::Bare, Winding::Balanced { alpha: 75f64.to_radians() }] {
            for p in [SEED_P, 0.1 * SEED_P] {
                out.push(nd_case(nd_tube(1.0 + ratio, w), p));
            }
        }
    }
    out
}

/// The relative difference the comparisons use: against the value or, where smaller, the
/// load's strain scale max(|P| / C10, 1e-3).
fn rel(x: f64, y: f64, scale: f64) -> f64 {
    if x == y {
        0.0
    } else {
        (x - y).abs() / y.abs().max(scale).max(f64::MIN_POSITIVE)
    }
}

#[test]
fn thick_walls_match_a_converged_reference_in_f64() {
    // The reference: the same potential on 64 panels of 32 points in equal steps of ln R
    // (converged: 128 panels change nothing beyond 1e-13). The default rule (12 points on
    // panels of ratio <= 3) promises 1e-10; before issue 34 the 12 points lay linearly on
    // [A, B] and wall / bore 47 was 3 % off, 155 39 %.
    let mut worst: f64 = 0.0;
    for c in thick_cases() {
        let t = &c.tube;
        let reference = equations::solve_rule::<f64>(t, c.p, &equations::WallRule::with_panels(t.inner, t.outer, 32, 64));
        let finer = equations::solve_rule::<f64>(t, c.p, &equations::WallRule::with_panels(t.inner, t.outer, 32, 128));
        let got = equations::solve::<f64>(t, c.p);
        // The reference's 32 points promise 1e-12, below the rounding share of B / A = 1541
        // (2.6e-11): it may say inaccurate, and carries its values either way.
        assert!(matches!(reference.status, Status::Ok | Status::Inaccurate), "{t:?} P {}: {reference:?}", c.p);
        assert_eq!(got.status, Status::Ok, "{t:?} P {}: {got:?}", c.p);
        // b - B relative to B times the load's strain scale (its rounding is u B).
        let scale = (c.p / t.yeoh[0]).max(1e-3);
        for (x, y, z, f) in [(got.strain, reference.strain, finer.strain, scale), (got.a, reference.a, finer.a, 0.0), (got.b, reference.b, finer.b, 0.0), (got.expansion, reference.expansion, finer.expansion, scale * t.outer), (got.psi, reference.psi, finer.psi, scale)] {
            assert!(rel(y, z, f) < 1e-13, "{t:?} P {}: the reference is not converged: {y} vs {z}", c.p);
            let d = rel(x, y, f);
            assert!(d < 1e-10, "{t:?} P {}: {x} against the reference {y} (rel {d:e})", c.p);
            worst = worst.max(d);
        }
        assert!(got.quadrature_error <= 1e-10, "{t:?}: estimate {}", got.quadrature_error);
    }
    eprintln!("thick walls, 12 points per panel against the converged reference: worst {worst:e}");
}

#[test]
fn a_wall_rule_too_coarse_for_the_wall_ends_inaccurate_not_ok() {
    // The rule issue 34 found (12 points linearly over [A, B], one panel) on the thick walls:
    // wrong by percent, and the check says so; its estimate is at least half the strain's
    // error (it also measures the radii, which move more).
    for c in thick_cases() {
        let t = &c.tube;
        let reference = equations::solve_rule::<f64>(t, c.p, &equations::WallRule::with_panels(t.inner, t.outer, 32, 64));
        for f32_ in [false, true] {
            let coarse = equations::WallRule::with_panels(t.inner, t.outer, 12, 1);
            let got = if f32_ { equations::solve_rule::<f32>(t, c.p, &coarse) } else { equations::solve_rule::<f64>(t, c.p, &coarse) };
            assert_ne!(got.status, Status::Ok, "{t:?} P {} f32 {f32_}: {got:?} against {reference:?}", c.p);
            if got.status == Status::Inaccurate && !f32_ {
                let scale = (c.p / t.yeoh[0]).max(1e-3);
                let err = rel(got.strain, reference.strain, scale);
                eprintln!("B/A {} {:?} P {}: one linear panel: error {err:e}, estimate {:e}", t.outer, t.winding, c.p, got.quadrature_error);
                assert!(got.quadrature_error > 1e-10 && (err > 0.05 || got.quadrature_error > 0.5 * err), "{t:?}: error {err:e}, estimate {:e}", got.quadrature_error);
            }
        }
    }
}

#[test]
fn thick_walls_in_f32_are_right_or_not_ok() {
    // f32 against the converged f64 reference: every ok row within the f32 promise (1e-4,
    // relative to the value or the load's strain scale); wall / bore 47 stays ok, 1540 does
    // not (the bore is f32's rounding of lz times (B / A)^2).
    for c in thick_cases() {
        let t = &c.tube;
        let reference = equations::solve_rule::<f64>(t, c.p, &equations::WallRule::with_panels(t.inner, t.outer, 32, 64));
        let got = equations::solve::<f32>(t, c.p);
        eprintln!("f32 B/A {} {:?} P {}: {:?} strain {} against {} (estimate {:e})", t.outer, t.winding, c.p, got.status, got.strain, reference.strain, got.quadrature_error);
        if t.outer > 1000.0 {
            assert_eq!(got.status, Status::Inaccurate, "{t:?} P {}: {got:?}", c.p);
        }
        if t.outer < 100.0 {
            assert_eq!(got.status, Status::Ok, "{t:?} P {}: {got:?}", c.p);
        }
        if got.status == Status::Ok {
            let scale = (c.p / t.yeoh[0]).max(1e-3);
            for (x, y, f) in [(got.strain, reference.strain, scale), (got.a, reference.a, 0.0), (got.b, reference.b, 0.0), (got.expansion, reference.expansion, scale * t.outer), (got.psi, reference.psi, scale)] {
                assert!(rel(x, y, f) < 1e-4, "{t:?} P {}: f32 {x} against {y}", c.p);
            }
        }
    }
}

/// Winding angles (deg from the cross-section plane) down to the hoop limit.
const TINY_ANGLES: [f64; 9] = [1e-7, 1e-6, 1e-5, 3e-5, 1e-4, 1e-3, 1e-2, 0.03, 0.1];

#[test]
fn near_hoop_helices_tend_smoothly_to_hoop_winding_in_f64_and_f32() {
    // Seed 002's circle (A = 6.5, t = 5 mm) at 60 kPa: the helix at a winding angle theta
    // against hoop winding (theta = 0), which it must approach smoothly (the difference is
    // O(theta^2): measured below); before issue 34, f32 gave 5.74 and 4.27 mm against
    // 7.87 mm near 0.01 deg and -2.8e-4 mm at 3e-5 deg, and f64 ended no_solution from 1e-7
    // to 3e-5 deg.
    let outer = 11.5 / 6.5;
    let hoop = equations::solve::<f64>(&nd_tube(outer, Winding::Hoop), SEED_P);
    assert_eq!(hoop.status, Status::Ok);
    for hand in [1.0, -1.0] {
        for theta in TINY_ANGLES {
            let t = nd_tube(outer, Winding::Helix { alpha: (90.0 - theta).to_radians(), hand });
            let c = theta.to_radians();
            let s64 = equations::solve::<f64>(&t, SEED_P);
            let s32 = equations::solve::<f32>(&t, SEED_P);
            eprintln!("theta {theta:e} deg: f64 {:?} strain {:e} (hoop {:e}), psi {:e}; f32 {:?} strain {:e}", s64.status, s64.strain, hoop.strain, s64.psi, s32.status, s32.strain);
            assert_eq!((s64.status, s32.status), (Status::Ok, Status::Ok), "theta {theta} deg: {s64:?} {s32:?}");
            // f64: within 1e-12 of hoop winding plus the O(theta^2) departure.
            let d = rel(s64.strain, hoop.strain, 0.0);
            assert!(d <= 1e-12 + 10.0 * c * c, "theta {theta} deg: f64 strain {} against hoop {} (rel {d:e})", s64.strain, hoop.strain);
            assert!((s64.b - hoop.b).abs() <= 1e-12 + 10.0 * c * c && (s64.a - hoop.a).abs() <= 1e-12 + 10.0 * c * c, "theta {theta} deg: {s64:?} against {hoop:?}");
            // The twist vanishes with the angle, with the hand's sign.
            assert!(s64.psi * hand < 0.0 && s64.psi.abs() <= 10.0 * c, "theta {theta} deg: psi {}", s64.psi);
            // f32: within its promise (1e-4) of the f64 values.
            for (x, y, f) in [(s32.strain, s64.strain, SEED_P), (s32.a, s64.a, 0.0), (s32.b, s64.b, 0.0), (s32.expansion, s64.expansion, SEED_P), (s32.psi, s64.psi, SEED_P)] {
                assert!(rel(x, y, f) < 1e-4, "theta {theta} deg: f32 {x} against f64 {y}");
            }
        }
    }
}

#[test]
fn the_kernels_match_the_cpu_on_thick_walls_and_near_hoop_helices() {
    let Some(ctx) = gpu_context() else { return };
    let mut cs = thick_cases();
    for theta in TINY_ANGLES {
        for outer in [11.5 / 6.5, 3.0] {
            cs.push(nd_case(nd_tube(outer, Winding::Helix { alpha: (90.0 - theta).to_radians(), hand: 1.0 }), SEED_P));
        }
    }
    let refs: Vec<&TubeCase> = cs.iter().collect();
    for (f64_, tol) in [(true, 1e-10), (false, 1e-4)] {
        let g = gpu::evaluate(&ctx, &refs, f64_, &|_| {}).unwrap();
        let c: Vec<Solution> = cs.iter().map(|c| if f64_ { equations::solve::<f64>(&c.tube, c.p) } else { equations::solve::<f32>(&c.tube, c.p) }).collect();
        compare_statuses(if f64_ { "thick and near-hoop, f64" } else { "thick and near-hoop, f32" }, &cs, &g, &c, tol, &["Ok"]);
    }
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
