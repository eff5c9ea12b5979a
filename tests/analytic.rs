//! Tests against analytic references: the single-segment closed form, the held-input steady
//! state, mass balance, and the convergence orders of every method.

mod common;
use common::*;
use softsweep::ode::{explicit, rosenbrock, tableau, Dense, Method, Observer, OdeSystem, Stats};
use softsweep::models::robot::{FlowLaw, Robot, RobotParams, WaveKind, Waveform};
use softsweep::model::Precision;
use softsweep::models::robot::sim::{run_case, run_record, Record, Status};

/// One segment, linear accumulator P = c x, held input u through the sqrt law:
/// g = u - c x obeys dg/dt = -(c K / Vref) sqrt(g), so sqrt(g) falls linearly,
/// sqrt(g(t)) = sqrt(u) - beta t with beta = c K / (2 Vref), and reaches 0 at t* = sqrt(u)/beta.
fn single(k: f64, c: f64, u: f64) -> RobotParams {
    RobotParams {
        k: vec![k],
        vref: vec![VREF],
        coeffs: vec![vec![c]],
        flow: FlowLaw::Sqrt,
        input: Waveform { kind: WaveKind::Square, low: 0.0, high: u, period: 2.0, duty: 0.5, rise: 0.0 },
    }
}

fn closed_form_x(k: f64, c: f64, u: f64, t: f64) -> f64 {
    let beta = c * k / (2.0 * VREF);
    let s = (u.sqrt() - beta * t).max(0.0);
    (u - s * s) / c
}

#[test]
fn single_segment_matches_closed_form_and_reaches_equilibrium_in_finite_time() {
    let (k, c, u): (f64, f64, f64) = (2.0e-7, 2.5e5, 83e3);
    let beta = c * k / (2.0 * VREF);
    let t_star = u.sqrt() / beta;
    assert!(t_star > 0.2 && t_star < 0.9, "t* = {t_star}");
    let p = single(k, c, u);
    for method in [rodas(1e-10), dopri(1e-10), Method::Rk4 { dt: 2e-5 }] {
        let mut s = solver(method);
        s.cycles = Some(1);
        let (_, samples) = run_record(&p, &events(1), &s, Precision::F64, Record::AllCycles { samples: 2000 });
        let mut worst_before = 0.0f64;
        let mut worst_after = 0.0f64;
        for smp in samples.iter().filter(|s| s.t <= 1.0) {
            let x = smp.v[0] - 1.0;
            let e = (x - closed_form_x(k, c, u, smp.t)).abs();
            if smp.t < 0.95 * t_star {
                worst_before = worst_before.max(e);
            } else if smp.t > 1.05 * t_star {
                worst_after = worst_after.max(e);
            }
        }
        let xeq = u / c;
        assert!(worst_before < 1e-7 * xeq, "{method:?}: worst error before t* = {worst_before:e}");
        assert!(worst_after < 1e-6 * xeq, "{method:?}: the state must stay at P = u after t*: {worst_after:e}");
    }
}

#[test]
fn event_times_match_the_closed_form() {
    let (k, c, u): (f64, f64, f64) = (2.0e-7, 2.5e5, 83e3);
    let beta = c * k / (2.0 * VREF);
    let t_level = |v: f64| (u.sqrt() - (u - c * (v - 1.0)).sqrt()) / beta;
    let p = single(k, c, u);
    let mut s = solver(rodas(1e-10));
    s.cycles = Some(1);
    let o = run_case(&p, &events(1), &s, Precision::F64);
    // Single segment: front = rear = 1, so t_B is the rise through V_a and t_C through V_c.
    let (tb, tc) = (o.t_b.unwrap(), o.t_c.unwrap());
    assert!((tb - t_level(1.30)).abs() < 1e-8, "t_B {tb} vs {}", t_level(1.30));
    assert!((tc - t_level(1.12)).abs() < 1e-8, "t_C {tc} vs {}", t_level(1.12));
}

#[test]
fn held_input_settles_at_p_equal_u_in_every_actuator() {
    let mut p = paper();
    // Constant input: low = high = 60 kPa.
    p.input = Waveform { kind: WaveKind::Square, low: 60e3, high: 60e3, period: 20.0, duty: 0.5, rise: 0.0 };
    for prec in [Precision::F64, Precision::F32] {
        let mut s = solver(rodas(1e-8));
        s.cycles = Some(1);
        let (_, samples) = run_record(&p, &events(3), &s, prec, Record::AllCycles { samples: 100 });
        let last = samples.last().unwrap_or_else(|| panic!("{prec:?}: no samples"));
        for (i, pi) in last.p.iter().enumerate() {
            let tol = if prec == Precision::F64 { 1e-3 } else { 5.0 };
            assert!((pi - 60e3).abs() < tol, "{prec:?}: P{} = {pi} Pa, expected 60 kPa", i + 1);
        }
    }
}

#[test]
fn inflow_integral_equals_total_volume_gained() {
    let p = paper();
    let mut s = solver(rodas(1e-10));
    s.cycles = Some(1);
    let (_, samples) = run_record(&p, &events(3), &s, Precision::F64, Record::AllCycles { samples: 40000 });
    // Inflation half cycle [0, 1]: trapezoid rule on q1 against sum Vref_i (V_i(1) - V_i(0)).
    let half: Vec<_> = samples.iter().filter(|s| s.t <= 1.0).collect();
    assert!((half.last().unwrap().t - 1.0).abs() < 1e-12);
    let mut inflow = 0.0;
    for w in half.windows(2) {
        inflow += 0.5 * (w[0].q[0] + w[1].q[0]) * (w[1].t - w[0].t);
    }
    let gained: f64 = (0..3).map(|i| VREF * (half.last().unwrap().v[i] - half[0].v[i])).sum();
    assert!(gained > 1e-6);
    assert!((inflow - gained).abs() < 2e-4 * gained, "inflow {inflow:e} vs gained {gained:e}");
}

// ---- Convergence orders on the regularised (smooth) model --------------------------------

struct Last<const N: usize>(Vec<Dense<f64, N>>);
impl<const N: usize> Observer<f64, N> for Last<N> {
    fn step(&mut self, d: &Dense<f64, N>) {
        self.0.push(*d);
    }
}

fn smooth_robot() -> Robot<f64, 3> {
    let mut p = paper();
    p.flow = FlowLaw::Smooth { p_t: 2e4 };
    Robot::<f64, 3>::new(&p).on(&p.input.spans()[0])
}

const T_END: f64 = 0.25;

#[allow(dead_code)]
fn reference(sys: &Robot<f64, 3>) -> [f64; 3] {
    let mut st = Stats::default();
    let mut b = softsweep::ode::Budget { steps_left: u64::MAX };
    explicit::adaptive(&tableau::DOPRI5, sys, 0.0, T_END, [0.0; 3], 1e-14, 1e-16, &mut softsweep::ode::NoObserver, &mut st, &mut b).unwrap()
}

fn err(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    (0..3).map(|i| (a[i] - b[i]).abs()).fold(0.0, f64::max)
}

fn order_of(errors: &[f64]) -> Vec<f64> {
    errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
}

/// Error over a trajectory: the largest deviation at the checkpoints t = 0.05, 0.10, ... (a
/// single end time can hide the order when one component's error constant changes sign).
fn traj_err(method: &str, sys: &Robot<f64, 3>, h: f64, refs: &[[f64; 3]]) -> f64 {
    let mut y = [0.0; 3];
    let mut worst = 0.0f64;
    for (k, r) in refs.iter().enumerate() {
        y = fixed_from(method, sys, k as f64 * 0.05, (k + 1) as f64 * 0.05, y, h);
        worst = worst.max(err(&y, r));
    }
    worst
}

fn refs(sys: &Robot<f64, 3>) -> Vec<[f64; 3]> {
    (1..=5)
        .map(|k| {
            let mut st = Stats::default();
            let mut b = softsweep::ode::Budget { steps_left: u64::MAX };
            explicit::adaptive(&tableau::DOPRI5, sys, 0.0, k as f64 * 0.05, [0.0; 3], 1e-14, 1e-16, &mut softsweep::ode::NoObserver, &mut st, &mut b).unwrap()
        })
        .collect()
}

fn fixed_from(method: &str, sys: &Robot<f64, 3>, t0: f64, t1: f64, y0: [f64; 3], h: f64) -> [f64; 3] {
    let mut st = Stats::default();
    let mut b = softsweep::ode::Budget { steps_left: u64::MAX };
    let mut o = softsweep::ode::NoObserver;
    match method {
        "rk4" => explicit::fixed_step(&tableau::RK4, sys, t0, t1, y0, h, &mut o, &mut st, &mut b).unwrap(),
        "dopri5" => explicit::fixed_step(&tableau::DOPRI5, sys, t0, t1, y0, h, &mut o, &mut st, &mut b).unwrap(),
        "rodas4" => rosenbrock::fixed_step(&tableau::RODAS4, sys, t0, t1, y0, h, &mut o, &mut st).unwrap(),
        _ => rosenbrock::fixed_step(&tableau::RODAS3, sys, t0, t1, y0, h, &mut o, &mut st).unwrap(),
    }
}

fn fixed(method: &str, sys: &Robot<f64, 3>, h: f64) -> [f64; 3] {
    let mut st = Stats::default();
    let mut b = softsweep::ode::Budget { steps_left: u64::MAX };
    let mut o = softsweep::ode::NoObserver;
    match method {
        "rk4" => explicit::fixed_step(&tableau::RK4, sys, 0.0, T_END, [0.0; 3], h, &mut o, &mut st, &mut b).unwrap(),
        "dopri5" => explicit::fixed_step(&tableau::DOPRI5, sys, 0.0, T_END, [0.0; 3], h, &mut o, &mut st, &mut b).unwrap(),
        _ => rosenbrock::fixed_step(&tableau::RODAS3, sys, 0.0, T_END, [0.0; 3], h, &mut o, &mut st).unwrap(),
    }
}

#[test]
fn every_method_shows_its_convergence_order_on_the_regularised_model() {
    let sys = smooth_robot();
    let r = refs(&sys);
    for (method, theory, hs) in <[(&str, f64, Vec<f64>); 4]>::from([
        ("rk4", 4.0, vec![1e-3, 5e-4, 2.5e-4, 1.25e-4]),
        ("dopri5", 5.0, vec![1e-2, 5e-3, 2.5e-3, 1.25e-3]),
        ("rodas3", 3.0, vec![1e-3, 5e-4, 2.5e-4, 1.25e-4]),
        ("rodas4", 4.0, vec![2e-3, 1e-3, 5e-4, 2.5e-4]),
    ]) {
        let errors: Vec<f64> = hs.iter().map(|&h| traj_err(method, &sys, h, &r)).collect();
        let orders = order_of(&errors);
        let last = *orders.last().unwrap();
        eprintln!("{method}: errors {errors:?}, orders {orders:?}");
        assert!((last - theory).abs() <= 0.2, "{method}: errors {errors:?}, orders {orders:?}, theory {theory}");
        assert!(errors.last().unwrap() > &1e-13, "{method}: errors reached roundoff, the test says nothing");
    }
}

#[test]
fn dense_output_converges_between_steps() {
    // Interpolate at the midpoint of every step and compare with a tight reference there.
    let sys = smooth_robot();
    let mut errs = vec![];
    for h in [2e-3, 1e-3, 5e-4] {
        let mut st = Stats::default();
        let mut b = softsweep::ode::Budget { steps_left: u64::MAX };
        let mut obs = Last::<3>(vec![]);
        explicit::fixed_step(&tableau::DOPRI5, &sys, 0.0, T_END, [0.0; 3], h, &mut obs, &mut st, &mut b).unwrap();
        // The DOPRI5 continuous extension needs its stage weights: use the adaptive driver's
        // dense output instead by re-running with a fixed step through adaptive() is not possible,
        // so check the Hermite interpolant of the fixed-step solution (order 4 locally).
        let mut worst = 0.0f64;
        for d in obs.0.iter().step_by(4) {
            let tm = d.t0 + 0.5 * d.h;
            let mut st2 = Stats::default();
            let mut b2 = softsweep::ode::Budget { steps_left: u64::MAX };
            let yr = explicit::adaptive(&tableau::DOPRI5, &sys, 0.0, tm, [0.0; 3], 1e-14, 1e-16, &mut softsweep::ode::NoObserver, &mut st2, &mut b2).unwrap();
            worst = worst.max(err(&d.at(tm), &yr));
        }
        errs.push(worst);
    }
    let orders = order_of(&errs);
    // Cubic Hermite: local error O(h^4).
    assert!(orders.iter().all(|o| *o > 3.7), "Hermite dense output errors {errs:?} orders {orders:?}");
}

#[test]
fn dopri5_continuous_extension_is_fourth_order_or_better() {
    // With adaptive control off (huge tolerance, capped step), compare the DOPRI5 dense output
    // at step midpoints with the reference.
    let sys = smooth_robot();
    let mut errs = vec![];
    for h in [8e-3, 4e-3, 2e-3] {
        let mut worst = 0.0f64;
        let mut t = 0.0;
        let mut y = [0.0; 3];
        while t < T_END - 1e-12 {
            let mut obs = Last::<3>(vec![]);
            let mut st = Stats::default();
            let mut b = softsweep::ode::Budget { steps_left: u64::MAX };
            // One adaptive call over exactly one step of size h (tolerances loose so it is accepted).
            explicit::adaptive(&tableau::DOPRI5, &sys, t, t + h, y, 1e3, 1e3, &mut obs, &mut st, &mut b).unwrap();
            for d in &obs.0 {
                let tm = d.t0 + 0.5 * d.h;
                let mut st2 = Stats::default();
                let mut b2 = softsweep::ode::Budget { steps_left: u64::MAX };
                let yr = explicit::adaptive(&tableau::DOPRI5, &sys, 0.0, tm, [0.0; 3], 1e-14, 1e-16, &mut softsweep::ode::NoObserver, &mut st2, &mut b2).unwrap();
                // Compare only the interpolation error: restart the reference from the step start.
                let mut st3 = Stats::default();
                let mut b3 = softsweep::ode::Budget { steps_left: u64::MAX };
                let ylocal = explicit::adaptive(&tableau::DOPRI5, &sys, d.t0, tm, d.y0(), 1e-14, 1e-16, &mut softsweep::ode::NoObserver, &mut st3, &mut b3).unwrap();
                let _ = yr;
                worst = worst.max(err(&d.at(tm), &ylocal));
                y = d.y1();
            }
            t += h;
        }
        errs.push(worst);
    }
    let orders = order_of(&errs);
    // Local interpolation error O(h^5) (4th-order continuous extension).
    assert!(orders.iter().all(|o| *o > 4.5), "DOPRI5 dense errors {errs:?} orders {orders:?}");
}

#[test]
fn adaptive_methods_are_tolerance_proportional() {
    let p = paper();
    let mut last = f64::INFINITY;
    let mut s_ref = solver(rodas(1e-11));
    s_ref.cycles = Some(3);
    let jref = run_case(&p, &events(3), &s_ref, Precision::F64).j_vol;
    for method in ["dopri5", "rodas3"] {
        last = f64::INFINITY;
        for tol in [1e-5, 1e-7, 1e-9] {
            let mut s = solver(if method == "dopri5" { dopri(tol) } else { rodas(tol) });
            s.cycles = Some(3);
            let o = run_case(&p, &events(3), &s, Precision::F64);
            assert_eq!(o.status, Status::Ok);
            let e = (o.j_vol - jref).abs();
            assert!(e < 100.0 * tol, "{method} tol {tol}: |dJ| = {e:e}");
            assert!(e < last || e < 1e-9, "{method}: error must fall with the tolerance ({e:e} after {last:e})");
            last = e;
        }
    }
    let _ = last;
}

#[test]
fn f32_reference_tracks_f64() {
    let p = paper();
    let s = solver(rodas(1e-6));
    let o64 = run_case(&p, &events(3), &s, Precision::F64);
    let o32 = run_case(&p, &events(3), &s, Precision::F32);
    assert_eq!(o32.status, o64.status);
    assert!((o32.j_vol - o64.j_vol).abs() < 1e-4, "f32 {} vs f64 {}", o32.j_vol, o64.j_vol);
    for (a, b) in [(o32.t_b, o64.t_b), (o32.t_c, o64.t_c), (o32.t_e, o64.t_e), (o32.t_f, o64.t_f)] {
        assert!((a.unwrap() - b.unwrap()).abs() < 1e-4);
    }
}

#[test]
fn jacobian_trait_is_used_consistently() {
    // The Rosenbrock method must see the same right-hand side as the explicit ones: on the
    // smooth model both converge to one answer.
    let sys = smooth_robot();
    let a = fixed("rodas3", &sys, 2.5e-4);
    let b = fixed("rk4", &sys, 2.5e-4);
    assert!(err(&a, &b) < 1e-7);
    let f = sys.rhs(0.0, &[0.0; 3]);
    assert!(f[0] > 0.0 && f[1] == 0.0 && f[2] == 0.0);
}

#[test]
fn time_dependent_inputs_agree_across_methods() {
    // Sine and trapezoid inputs exercise the Rosenbrock df/dt terms (h gamma_i df/dt) and the
    // extra breakpoints; explicit DOPRI5 needs neither, so agreement checks both.
    for input in [
        Waveform { kind: WaveKind::Sine, low: 0.0, high: 83e3, period: 2.0, duty: 0.5, rise: 0.0 },
        Waveform { kind: WaveKind::Trapezoid, low: 5e3, high: 83e3, period: 2.0, duty: 0.5, rise: 0.2 },
    ] {
        let mut p = paper();
        p.input = input;
        let mut res = vec![];
        for m in [dopri(1e-10), rodas(1e-10), Method::Rodas4 { rtol: 1e-10, atol: 1e-12 }] {
            let mut s = solver(m);
            s.cycles = Some(2);
            let o = run_case(&p, &events(3), &s, Precision::F64);
            assert!(o.status == Status::Ok || o.status == Status::EventMissing, "{:?}: {}", input.kind, o.message);
            res.push(o);
        }
        for o in &res[1..] {
            assert!((o.j_vol - res[0].j_vol).abs() < 1e-8, "{:?}: J {} vs {}", input.kind, o.j_vol, res[0].j_vol);
            for (a, b) in [(o.v_max[1], res[0].v_max[1]), (o.v_min[2], res[0].v_min[2])] {
                assert!((a - b).abs() < 1e-8, "{:?}: {a} vs {b}", input.kind);
            }
            assert_eq!(o.t_b.is_some(), res[0].t_b.is_some());
            if let (Some(a), Some(b)) = (o.t_b, res[0].t_b) {
                assert!((a - b).abs() < 1e-7);
            }
        }
    }
}

#[test]
fn a_small_laminar_region_changes_the_objective_little_and_a_large_one_more() {
    let base = paper();
    let s = solver(rodas(1e-9));
    let j0 = run_case(&base, &events(3), &s, Precision::F64).j_vol;
    let mut dj = vec![];
    for pt in [1.0, 100.0, 10_000.0] {
        for flow in [FlowLaw::Piecewise { p_t: pt }, FlowLaw::Smooth { p_t: pt }] {
            let mut p = base.clone();
            p.flow = flow;
            let o = run_case(&p, &events(3), &s, Precision::F64);
            assert_eq!(o.status, Status::Ok);
            dj.push(((o.j_vol - j0).abs(), pt));
        }
    }
    // 1 Pa is below every pressure difference that matters here; 10 kPa is not.
    assert!(dj.iter().filter(|(_, pt)| *pt == 1.0).all(|(d, _)| *d < 1e-4), "{dj:?}");
    assert!(dj.iter().filter(|(_, pt)| *pt == 10_000.0).all(|(d, _)| *d > 1e-4), "{dj:?}");
}

/// On the paper's pure sqrt law the solution is not smooth where a valve's pressure drop
/// reaches zero (flows ~ sqrt(dP)), so fixed-step orders fall below theory: measured over the
/// first half cycle from rest (inflation to near equilibrium, t in [0, 1] s), reported in
/// docs/PERFORMANCE.md. Asserted: every method still converges (error falls with h) and
/// none keeps its smooth-model order.
#[test]
fn convergence_orders_on_the_pure_sqrt_law_are_measured_and_below_theory() {
    let p = paper();
    let sys = Robot::<f64, 3>::new(&p).on(&p.input.spans()[0]);
    let checkpoints: Vec<f64> = (1..=10).map(|k| k as f64 * 0.1).collect();
    let refs: Vec<[f64; 3]> = checkpoints
        .iter()
        .map(|&t| {
            let mut st = Stats::default();
            let mut b = softsweep::ode::Budget { steps_left: u64::MAX };
            rosenbrock::adaptive(&tableau::RODAS4, &sys, 0.0, t, [0.0; 3], 1e-13, 1e-15, &mut softsweep::ode::NoObserver, &mut st, &mut b).unwrap()
        })
        .collect();
    for (method, theory, hs) in <[(&str, f64, Vec<f64>); 4]>::from([
        ("rk4", 4.0, vec![4e-5, 2e-5, 1e-5, 5e-6]),
        ("dopri5", 5.0, vec![4e-5, 2e-5, 1e-5, 5e-6]),
        ("rodas3", 3.0, vec![1e-3, 5e-4, 2.5e-4, 1.25e-4]),
        ("rodas4", 4.0, vec![1e-3, 5e-4, 2.5e-4, 1.25e-4]),
    ]) {
        let errors: Vec<f64> = hs
            .iter()
            .map(|&h| {
                let mut y = [0.0; 3];
                let mut worst = 0.0f64;
                let mut t0 = 0.0;
                for (t1, r) in checkpoints.iter().zip(&refs) {
                    y = fixed_from(method, &sys, t0, *t1, y, h);
                    worst = worst.max(err(&y, r));
                    t0 = *t1;
                }
                worst
            })
            .collect();
        let orders = order_of(&errors);
        eprintln!("pure sqrt law, {method}: h {hs:?} errors {errors:?}, orders {orders:?} (smooth model: {theory})");
        assert!(errors.windows(2).all(|w| w[1] < w[0]), "{method}: no convergence {errors:?}");
        let mean = orders.iter().sum::<f64>() / orders.len() as f64;
        assert!(mean < theory - 0.5, "{method}: mean order {mean} on the pure law; expected a drop below {theory}");
    }
}
