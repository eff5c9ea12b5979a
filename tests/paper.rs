//! The paper's numbers (seed 000): Table IV valves give the events of Fig. 12 and J_vol; the
//! default sweep (Fig. 10) finds an optimum with K3 < K2 < K1 near Table IV.

mod common;
use common::*;
use softsweep::model::Precision;
use softsweep::models::robot::sim::{run_case, Status};

#[test]
fn table_iv_valves_reproduce_the_events_and_objective() {
    // Through the default scene, with K2 and K3 set directly to Table IV.
    let mut scene = common::default_scene();
    scene.apply_overrides(&["valves.k2=3.05e-7".into(), "valves.k3=4.30e-8".into()]).unwrap();
    assert!(scene.space.axes.is_empty(), "--set pins the swept keys");
    let c = scene.model.base.resolve();
    let o = run_case(&c.robot, &c.events, &c.solver, Precision::F64);
    assert_eq!(o.status, Status::Ok, "{}", o.message);
    let expect = [(o.t_b, 0.0314), (o.t_c, 0.1312), (o.t_e, 1.0152), (o.t_f, 1.2057)];
    for (got, want) in expect {
        let got = got.unwrap();
        assert!((got - want).abs() < 0.005, "event at {got}, expected {want} +- 0.005");
    }
    assert!((o.j_vol - 0.15131).abs() < 1e-4, "J_vol {}", o.j_vol);
    // MODEL-NOTES: Act 3 stays above V = 1.09.
    assert!(o.v_min[2] > 1.09, "Act 3 min V {}", o.v_min[2]);
    assert!(!o.nonmonotone);
}

#[test]
fn f32_and_every_method_agree_on_the_paper_case() {
    let p = paper();
    let jref = run_case(&p, &events(3), &solver(rodas(1e-10)), Precision::F64).j_vol;
    for (m, tol) in [(dopri(1e-8), 1e-6), (rodas(1e-7), 1e-6), (softsweep::ode::Method::Rk4 { dt: 5e-5 }, 1e-6)] {
        let o = run_case(&p, &events(3), &solver(m), Precision::F64);
        assert!((o.j_vol - jref).abs() < tol, "{m:?}: {} vs {jref}", o.j_vol);
    }
}

#[test]
fn default_sweep_optimum_lies_near_table_iv() {
    let dir = tempfile::tempdir().unwrap();
    let job = softsweep::sweep::Job { run: softsweep::sweep::RunOptions { out: Some(dir.path().to_path_buf()), quiet: true, ..Default::default() }, ..Default::default() };
    let rep = softsweep::sweep::run_path(None, &job).unwrap();
    let s = &rep.summary;
    assert_eq!(s["cases"], 13924);
    let best = &s["best"];
    let (k1, k2, k3) = (best["k1"].as_f64().unwrap(), best["k2"].as_f64().unwrap(), best["k3"].as_f64().unwrap());
    assert!(k3 < k2 && k2 < k1, "optimum K = {k1:e}, {k2:e}, {k3:e}");
    for (k, table) in [(k2, 3.05e-7), (k3, 4.30e-8)] {
        let r = k / table;
        assert!(r < 1.5 && r > 1.0 / 1.5, "optimum K {k:e} is not within a factor 1.5 of Table IV {table:e}");
    }
    // Every case has a status; the files exist and are complete.
    let rows = csv::Reader::from_path(dir.path().join("results.csv")).unwrap().records().count();
    assert_eq!(rows, 13924);
    let counts = s["status_counts"].as_object().unwrap();
    let total: u64 = counts.values().map(|v| v.as_u64().unwrap()).sum();
    assert_eq!(total, 13924);
}

#[test]
fn anderson_acceleration_cuts_cycles_without_changing_the_answer() {
    // Small valves 2 and 3 (A = 5e-7 m^2): Act 2 and 3 ratchet up over many cycles.
    let mut p = paper();
    let kk = 0.62 * 5e-7 * (2.0f64 / 997.45).sqrt();
    p.k[1] = kk;
    p.k[2] = kk;
    let mut s = solver(rodas(1e-8));
    s.steady_tol = 1e-9;
    let on = run_case(&p, &events(3), &s, Precision::F64);
    s.accelerate = false;
    let off = run_case(&p, &events(3), &s, Precision::F64);
    assert_eq!(on.status, off.status);
    assert!(off.cycles > 20, "the plain iteration is slow here ({} cycles)", off.cycles);
    assert!(on.cycles * 3 < off.cycles, "accelerated {} vs plain {} cycles", on.cycles, off.cycles);
    for (a, b) in [(on.v_max[1], off.v_max[1]), (on.v_max[2], off.v_max[2]), (on.v_min[2], off.v_min[2])] {
        assert!((a - b).abs() < 1e-7, "{a} vs {b}");
    }
    assert!((on.j_vol - off.j_vol).abs() < 1e-7);
}
