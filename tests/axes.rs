//! The axes the seed names as future work (input amplitude, frequency and duty cycle,
//! accumulator stiffness scale; issue 7, part 6) sweep like K: every case of a sweep equals the
//! same values given with --set, each axis changes the result, and the GPU agrees.

mod common;
use common::Scene;
use softsweep::model::Precision;

const AXES: &[(&str, [f64; 2])] = &[
    ("input.amplitude", [70.0, 96.0]),
    ("input.frequency", [0.4, 0.6]),
    ("input.duty", [0.4, 0.6]),
    ("accumulators.2.scale", [0.8, 1.25]),
    ("valves.k3", [4.3e-8, 6e-8]),
];

fn sweep() -> Scene {
    let text = include_str!("../sweeps/paper-valves.toml");
    let cut = text.find("[[sweep.axes]]").unwrap();
    let mut t = text[..cut].to_string();
    for (k, v) in AXES {
        t += &format!("[[sweep.axes]]\nkey = \"{k}\"\nvalues = [{:e}, {:e}]\n", v[0], v[1]);
    }
    Scene::parse(&t, "axes.toml", "axes").unwrap()
}

#[test]
fn future_work_axes_sweep_like_k() {
    let s = sweep();
    assert_eq!(s.count(), 32);
    let all: Vec<usize> = (0..32).collect();
    let out = s.evaluate_with(&all, Precision::F64, None).unwrap();
    assert!(out.iter().all(|o| o.status.has_objective()), "{:?}", out.iter().map(|o| o.status).collect::<Vec<_>>());
    // Each case equals the base scene with the case's values given by --set.
    for i in [0, 7, 19, 31] {
        let mut one = common::default_scene();
        let ix = s.space.indices(i);
        let mut sets: Vec<String> = vec!["valves.area2=1.0986e-5".into(), "valves.area3=1.5488e-6".into()];
        sets.extend(AXES.iter().zip(&ix).map(|((k, v), &j)| format!("{k}={:e}", v[j])));
        one.apply_overrides(&sets).unwrap();
        assert_eq!(one.count(), 1);
        let o = one.evaluate_with(&[0], Precision::F64, None).unwrap().remove(0);
        assert_eq!(o.j_vol, out[i].j_vol, "case {i}");
        assert_eq!(o.t_c, out[i].t_c, "case {i}");
    }
    // Every axis moves the result: the pairs of cases that differ in that axis alone differ in
    // J_vol or, where an event is missing at both (J_vol = 0, e.g. Act 1 short of V_a at 70
    // kPa), in the actuators' volume ranges or the event times.
    let differ = |a: &softsweep::models::robot::sim::Outcome, b: &softsweep::models::robot::sim::Outcome| {
        let near = |x: f64, y: f64| (x - y).abs() <= 1e-6;
        let t = |o: &softsweep::models::robot::sim::Outcome| [o.t_b, o.t_c, o.t_e, o.t_f].map(|t| t.unwrap_or(-1.0));
        !near(a.j_vol, b.j_vol)
            || a.v_max.iter().zip(&b.v_max).chain(a.v_min.iter().zip(&b.v_min)).any(|(x, y)| !near(*x, *y))
            || t(a).iter().zip(t(b)).any(|(x, y)| !near(*x, y))
    };
    for (a, (key, _)) in AXES.iter().enumerate() {
        let stride = 1 << (AXES.len() - 1 - a);
        let moved = (0..32).filter(|i| (i / stride) % 2 == 0).filter(|&i| differ(&out[i], &out[i + stride])).count();
        assert_eq!(moved, 16, "{key}: the result changed in {moved} of 16 pairs");
    }
    // Frequency sets the period: the evaluated events scale with it only through the dynamics,
    // but t_E (after the input falls at duty * period) moves with duty * period.
    let p = |i: usize| s.params(i);
    assert_eq!(p(0).period, 2.5);
    assert!((p(8).period - 1.0 / 0.6).abs() < 1e-15);
    for i in 0..32 {
        let fall = p(i).duty * p(i).period;
        let te = out[i].t_e.unwrap();
        assert!(te > fall && te < fall + 0.2, "case {i}: t_E {te} vs the fall at {fall}");
    }
}

#[test]
fn future_work_axes_agree_on_the_gpu() {
    let Some(ctx) = common::gpu_context() else { return };
    let s = sweep();
    let all: Vec<usize> = (0..32).collect();
    let cpu = s.evaluate_with(&all, Precision::F64, None).unwrap();
    let gpu = s.evaluate_with(&all, Precision::F64, Some(&ctx)).unwrap();
    for i in 0..32 {
        assert_eq!(cpu[i].status, gpu[i].status, "case {i}");
        assert!((cpu[i].j_vol - gpu[i].j_vol).abs() < 1e-6, "case {i}: {} vs {}", cpu[i].j_vol, gpu[i].j_vol);
    }
}
