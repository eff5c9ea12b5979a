//! `softsweep fit` (issue 7, parts 1-2): the accumulator fit recovers Table III's order and
//! coefficients from noisy synthetic data; the valve fit recovers K within 1 % from synthetic
//! bench data with acceleration transients, sensor noise and the seed's filtering; bad data
//! files give errors with the line number.

mod common;
use common::Rng;
use softsweep::fit::{accumulator, valve, Table};

const TABLE_III: [[f64; 4]; 3] = [[1.60, 5.92, -11.14, 7.18], [0.44, 6.64, -8.79, 4.28], [-0.28, 10.61, -12.39, 5.06]];

fn gauss(r: &mut Rng) -> f64 {
    // Box-Muller.
    let (u, v) = (r.next().max(1e-300), r.next());
    (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
}

fn pv_csv(c: &[f64; 4], noise_kpa: f64, seed: u64) -> String {
    let mut r = Rng(seed);
    let mut s = String::from("volume,pressure [kPa]\n");
    for k in 0..=60 {
        let v = 1.0 + 0.6 * k as f64 / 60.0;
        let x = v - 1.0;
        let p = 100.0 * (c[0] * x + c[1] * x * x + c[2] * x.powi(3) + c[3] * x.powi(4)) + noise_kpa * gauss(&mut r);
        s += &format!("{v},{p}\n");
    }
    s
}

#[test]
fn accumulator_fit_recovers_table_iii_order_and_coefficients_from_noisy_data() {
    for (i, c) in TABLE_III.iter().enumerate() {
        // 0.5 kPa noise on pressures up to ~ 150 kPa (0.3 %).
        let t = Table::parse(&pv_csv(c, 0.5, 10 + i as u64), "act.csv").unwrap();
        let f = accumulator::fit(&t, &Default::default()).unwrap();
        assert_eq!(f.selected, 4, "Act {}: orders {:?}", i + 1, f.orders.iter().map(|o| (o.order, o.residual, o.change)).collect::<Vec<_>>());
        assert_eq!(f.unit, "kPa");
        let got = &f.best().coefficients;
        // Bounds: the curve within 1 kPa (2 x noise) over the data; each coefficient within
        // 3 kPa x (1 + |c| / 100 kPa)... stated as 5 % of the largest coefficient.
        let cmax = c.iter().map(|v| v.abs() * 100.0).fold(0.0, f64::max);
        for (g, want) in got.iter().zip(c) {
            assert!((g - want * 100.0).abs() <= 0.05 * cmax, "Act {}: {got:?} vs {c:?} x 100", i + 1);
        }
        for k in 0..=60 {
            let x = 0.6 * k as f64 / 60.0;
            let p = |cc: &[f64]| cc.iter().enumerate().map(|(j, cj)| cj * x.powi(j as i32 + 1)).sum::<f64>();
            assert!((p(got) - p(&c.map(|v| v * 100.0))).abs() < 1.0, "Act {} at V = {}", i + 1, 1.0 + x);
        }
        // Act 3 has c1 < 0: not monotone just above V = 1; Acts 1 and 2 are.
        assert_eq!(f.monotone, i != 2, "Act {}", i + 1);
        let snippet = f.toml();
        assert!(snippet.starts_with("[[accumulators]]\nunit = \"kPa\"\ncoefficients = ["), "{snippet}");
        // The snippet parses as a scene's accumulator.
        let scene = common::scene("fit", "").replacen("[[accumulators]]\nunit = \"100kPa\"\ncoefficients = [1.60, 5.92, -11.14, 7.18]\n", &snippet, 1);
        common::Scene::parse(&scene, "fit.toml", "fit").unwrap();
    }
}

#[test]
fn accumulator_fit_selects_the_order_by_the_residual_change() {
    // Exact cubic data: res(3) ~ 0, so e(4) is 0 (or tiny) and order 3 is selected.
    let mut s = String::from("v,p\n");
    for k in 0..=30 {
        let x = 0.5 * k as f64 / 30.0;
        s += &format!("{},{}\n", 1.0 + x, 2.0 * x - x * x + 0.5 * x * x * x);
    }
    let t = Table::parse(&s, "cubic.csv").unwrap();
    let f = accumulator::fit(&t, &accumulator::AccumulatorFitOptions { unit: Some("bar".into()), ..Default::default() }).unwrap();
    assert_eq!(f.selected, 3, "{:?}", f.orders.iter().map(|o| o.residual).collect::<Vec<_>>());
    let c = &f.best().coefficients;
    assert!((c[0] - 2.0).abs() < 1e-9 && (c[1] + 1.0).abs() < 1e-8 && (c[2] - 0.5).abs() < 1e-8, "{c:?}");
}

/// Synthetic bench run: a cascade of voltage steps sets the pressure drop across the
/// restrictor; after each step the piston accelerates (first-order lag, 0.1 s) to the flow
/// K sqrt(dP) of that step, so during the transient the flow is below the orifice law's;
/// pressure (0.2 %) and position (2 um) carry sensor noise; 1 kHz sampling.
fn bench_csv(k: f64, seed: u64) -> String {
    let mut r = Rng(seed);
    let area = 2e-4; // m^2 piston
    let (fs, per_step) = (1000.0, 1.5);
    let mut s = String::from("time,dp [kPa],position,segment\n");
    let (mut x, mut q) = (0.0f64, 0.0f64);
    let mut t = 0.0;
    for (step, dp_kpa) in [5.0, 10.0, 20.0, 40.0, 60.0, 80.0].iter().enumerate() {
        let target = k * (dp_kpa * 1e3f64).sqrt();
        let n = (per_step * fs) as usize;
        for _ in 0..n {
            q += (target - q) * (1.0 / fs) / 0.1;
            x += q / area / fs;
            s += &format!("{t:.6},{},{},{step}\n", dp_kpa * (1.0 + 0.002 * gauss(&mut r)), x + 2e-6 * gauss(&mut r));
            t += 1.0 / fs;
        }
    }
    s
}

#[test]
fn valve_fit_recovers_k_within_one_percent_from_noisy_bench_data() {
    for (seed, k) in [(1u64, 3.05e-7), (2, 4.3e-8), (3, 1.64e-6)] {
        let t = Table::parse(&bench_csv(k, seed), "bench.csv").unwrap();
        let o = valve::ValveFitOptions { piston_area: Some(2e-4), filter_hz: Some(10.0), ..Default::default() };
        let f = valve::fit(&t, &o).unwrap();
        assert!((f.k / k - 1.0).abs() < 0.01, "K {:e} vs {k:e} ({f:?})", f.k);
        assert_eq!(f.strokes, 6);
        let want_area = softsweep::models::robot::constants::area_from_k(k, 0.62, 997.45);
        assert!((f.area / want_area - 1.0).abs() < 0.01);
        assert!(f.relative_rms < 0.05, "{f:?}");
        // Without trimming the acceleration transients, K comes out low by more.
        let untrimmed = valve::fit(&t, &valve::ValveFitOptions { trim: 0.0, ..o.clone() }).unwrap();
        assert!((untrimmed.k / k - 1.0).abs() > 2.0 * (f.k / k - 1.0).abs() && untrimmed.k < k, "trimmed {:e} untrimmed {:e} true {k:e}", f.k, untrimmed.k);
        eprintln!("K {k:e}: fit {:e} ({:+.3} %), untrimmed {:+.3} %", f.k, 100.0 * (f.k / k - 1.0), 100.0 * (untrimmed.k / k - 1.0));
    }
}

#[test]
fn bad_data_files_give_errors_with_the_line() {
    let msg = |text: &str| -> String {
        let t = match Table::parse(text, "bad.csv") {
            Err(e) => return e.to_string(),
            Ok(t) => t,
        };
        match accumulator::fit(&t, &accumulator::AccumulatorFitOptions { unit: Some("kPa".into()), ..Default::default() }) {
            Err(e) => e.to_string(),
            Ok(f) => panic!("accepted: {f:?}"),
        }
    };
    let e = msg("volume,pressure\n1.0,0\n1.1,abc\n1.2,3\n");
    assert!(e.starts_with("bad.csv:3:") && e.contains("`abc` is not a number"), "{e}");
    let e = msg("volume,pressure\n1.0,0\n1.1,1,7\n");
    assert!(e.starts_with("bad.csv:3:") && e.contains("3 cells"), "{e}");
    let e = msg("time,flow\n0,1\n1,2\n2,3\n");
    assert!(e.contains("no volume-coefficient column") && e.contains("`time`"), "{e}");
    let e = msg("volume,pressure\n1.0,0\n1.1,1\n");
    assert!(e.contains("2 data points"), "{e}");
    let e = msg("volume,pressure\n1.2,0\n1.2,1\n1.2,2\n");
    assert!(e.contains("constant"), "{e}");
    let e = msg("volume,pressure\n1.0,5\n1.1,5\n1.2,5\n");
    assert!(e.contains("constant"), "{e}");
    let e = msg("1.0,5\n1.1,5\n");
    assert!(e.starts_with("bad.csv:1:") && e.contains("header"), "{e}");
    // No unit anywhere.
    let t = Table::parse("volume,pressure\n1.0,0\n1.1,1\n1.2,3\n", "bad.csv").unwrap();
    let e = accumulator::fit(&t, &Default::default()).unwrap_err().to_string();
    assert!(e.contains("--unit"), "{e}");
    // Valve: position without a piston area; non-increasing time.
    let t = Table::parse(&bench_csv(3e-7, 1), "bench.csv").unwrap();
    let e = valve::fit(&t, &valve::ValveFitOptions::default()).unwrap_err().to_string();
    assert!(e.contains("--piston-area"), "{e}");
    let mut text = bench_csv(3e-7, 1);
    text = text.replacen("0.002000,", "0.000500,", 1);
    let t = Table::parse(&text, "bench.csv").unwrap();
    let e = valve::fit(&t, &valve::ValveFitOptions { piston_area: Some(2e-4), ..Default::default() }).unwrap_err().to_string();
    assert!(e.starts_with("bench.csv:4:") && e.contains("does not increase"), "{e}");
}

#[test]
fn fit_cli_prints_the_snippet() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("act1.csv");
    std::fs::write(&p, pv_csv(&TABLE_III[0], 0.5, 3)).unwrap();
    let r = std::process::Command::new(common::bin()).args(["fit", "accumulator", p.to_str().unwrap()]).output().unwrap();
    let out = String::from_utf8_lossy(&r.stdout);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(out.contains("<- selected") && out.contains("[[accumulators]]") && out.contains("monotone over the data: yes"), "{out}");
    let r = std::process::Command::new(common::bin()).args(["fit", "accumulator", dir.path().join("missing.csv").to_str().unwrap()]).output().unwrap();
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("missing.csv"));
}
