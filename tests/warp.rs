//! The warped time after each input edge (`solver.warp`, crate::ode::warp; issue 18 part 2):
//! the first seconds of a piece integrated in s with t = s^2. The same cyclic steady state as
//! without it (events inside the warped interval included), with a smaller error at the
//! default tolerance and fewer steps, the mass balance kept, and the GPU kernel warping as the
//! CPU does.

mod common;
use common::*;
use softsweep::model::Precision;
use softsweep::models::robot::sim::{run_case, run_case_checked, Outcome, SolverSettings, Start};
use softsweep::models::robot::Case;
use softsweep::ode::warp::{integrate_warped, warp_map};
use softsweep::ode::{integrate, Budget, Dense, Method, Observer, OdeSystem, Stats, Tridiag};

/// Cases of the default grid (areas in m^2 of valves 2 and 3) at the default start.
fn cases(areas: &[(f64, f64)], method: Method, warp: f64) -> Vec<Case> {
    let per_area = 1.64e-6 / 5.907e-5;
    areas
        .iter()
        .map(|&(a2, a3)| {
            let mut robot = paper();
            robot.k = vec![1.64e-6, a2 * per_area, a3 * per_area];
            let solver = SolverSettings { steady_tol: 1e-9, start: Start::Drained, min_cycles: 1, warp, ..solver(method) };
            Case { robot, events: events(3), solver }
        })
        .collect()
}

fn run(cases: &[Case]) -> Vec<Outcome> {
    use rayon::prelude::*;
    cases.par_iter().map(|c| run_case(&c.robot, &c.events, &c.solver, Precision::F64)).collect()
}

const GRID: [(f64, f64); 6] = [(1.3e-5, 2e-6), (5e-6, 5e-6), (1e-5, 1.5e-6), (3.5e-5, 1.3e-5), (5.9e-5, 5.9e-5), (2e-6, 3.5e-5)];

fn rodas4(rtol: f64) -> Method {
    Method::Rodas4 { rtol, atol: rtol * 1e-2 }
}

#[test]
fn dense_output_reads_warped_times() {
    // A warped step from s = 0.1 to 0.3: times 0.01 .. 0.09, theta_at inverts time.
    let mut d = Dense::<f64, 1>::hermite(0.1, 0.2, &[0.0], &[1.0], &[1.0], &[1.0]);
    d.warped = true;
    assert!((d.time(0.0) - 0.01).abs() < 1e-15 && (d.time(1.0) - 0.09).abs() < 1e-15);
    for th in [0.0, 0.25, 0.5, 0.9, 1.0] {
        assert!((d.theta_at(d.time(th)) - th).abs() < 1e-12);
        // dt/dtheta = h * 2 s.
        assert!((d.dtime(th) - 0.2 * 2.0 * (0.1 + th * 0.2)).abs() < 1e-15);
    }
    let (t, g) = warp_map(0.3f64);
    assert!((t - 0.09).abs() < 1e-16 && (g - 0.6).abs() < 1e-16);
}

/// y' = sqrt(t) (y = 2/3 t^(3/2), as V_2 after an edge): its derivatives are unbounded at
/// t = 0; in s (t = s^2) y = 2/3 s^3.
struct RootOfTime;
impl OdeSystem<f64, 1> for RootOfTime {
    fn rhs(&self, t: f64, _y: &[f64; 1]) -> [f64; 1] {
        [t.sqrt()]
    }
    fn jacobian(&self, _t: f64, _y: &[f64; 1]) -> Tridiag<f64, 1> {
        Tridiag::zero()
    }
    fn dfdt(&self, t: f64, _y: &[f64; 1]) -> [f64; 1] {
        [if t > 0.0 { 0.5 / t.sqrt() } else { 0.0 }]
    }
}

/// y' = -sqrt(t) y: f depends on t and y, so df/ds of the warped system has both terms.
struct Decay;
impl OdeSystem<f64, 1> for Decay {
    fn rhs(&self, t: f64, y: &[f64; 1]) -> [f64; 1] {
        [-t.sqrt() * y[0]]
    }
    fn jacobian(&self, t: f64, _y: &[f64; 1]) -> Tridiag<f64, 1> {
        let mut j = Tridiag::zero();
        j.diag[0] = -t.sqrt();
        j
    }
    fn dfdt(&self, t: f64, y: &[f64; 1]) -> [f64; 1] {
        [if t > 0.0 { -0.5 / t.sqrt() * y[0] } else { 0.0 }]
    }
}

#[test]
fn the_warped_system_takes_df_ds_from_the_same_point_as_f_and_j() {
    // Rosenbrock steps ask for f, J and df/ds at once (OdeSystem::rhs_jac_dfdt); the warped
    // system forms df/ds = 2 f + (2 s)^2 df/dt from the f of the inner rhs_jac instead of
    // evaluating f again. It must give what the separate calls give, and what d/ds of
    // 2 s f(s^2, y) is by a central difference.
    use softsweep::ode::warp::Warped;
    let w = Warped { sys: &Decay };
    for s in [0.0, 1e-3, 0.02, 0.3] {
        let y = [0.7];
        let (f, j, fs) = w.rhs_jac_dfdt(s, &y);
        let (f2, j2) = w.rhs_jac(s, &y);
        assert_eq!((f, j.diag, fs), (f2, j2.diag, w.dfdt(s, &y)), "s = {s}");
        if s > 0.0 {
            let h = 1e-6 * s;
            let fd = (w.rhs(s + h, &y)[0] - w.rhs(s - h, &y)[0]) / (2.0 * h);
            assert!((fs[0] - fd).abs() <= 1e-8 * fd.abs().max(1.0), "s = {s}: df/ds {} against {fd}", fs[0]);
        }
    }
}

struct Count(usize, Vec<(f64, f64)>);
impl Observer<f64, 1> for Count {
    fn step(&mut self, d: &Dense<f64, 1>) {
        self.0 += 1;
        // The interpolant at a time inside the step, against the exact 2/3 t^(3/2).
        let t = d.time(0.5);
        self.1.push((t, d.at(t)[0]));
    }
}

#[test]
fn a_root_of_time_is_integrated_in_a_few_warped_steps() {
    let m = rodas4(1e-8);
    let mut obs = Count(0, vec![]);
    let (mut st, mut b) = (Stats::default(), Budget { steps_left: 1_000_000 });
    let y = integrate_warped(&m, &RootOfTime, 0.01, [0.0], &mut obs, &mut st, &mut b).unwrap();
    let exact = |t: f64| 2.0 / 3.0 * t.powf(1.5);
    assert!((y[0] - exact(0.01)).abs() < 1e-15, "y(0.01) = {}", y[0]);
    assert!(obs.0 <= 6, "{} warped steps", obs.0);
    for (t, v) in &obs.1 {
        assert!((v - exact(*t)).abs() < 1e-15, "dense output {v} at t = {t}");
    }
    // In t the same interval needs many steps (the controller crowds them at t = 0).
    let mut plain = Count(0, vec![]);
    let (mut st, mut b) = (Stats::default(), Budget { steps_left: 1_000_000 });
    integrate(&m, &RootOfTime, 0.0, 0.01, [0.0], &mut plain, &mut st, &mut b).unwrap();
    eprintln!("{} steps in t, {} warped", plain.0, obs.0);
    assert!(plain.0 > 5 * obs.0, "{} steps in t, {} warped", plain.0, obs.0);
}

#[test]
fn the_warp_gives_the_same_steady_cycle_with_a_smaller_error_in_fewer_steps() {
    let reference = run(&cases(&GRID, rodas4(1e-10), 0.0));
    let plain = run(&cases(&GRID, rodas4(5e-7), 0.0));
    let warped = run(&cases(&GRID, rodas4(5e-7), 2e-3));
    let (mut e_plain, mut e_warped, mut s_plain, mut s_warped) = (0.0f64, 0.0f64, 0, 0);
    for ((r, p), w) in reference.iter().zip(&plain).zip(&warped) {
        assert_eq!(r.status, w.status, "{} | {}", r.message, w.message);
        if r.status.has_objective() {
            e_plain = e_plain.max((p.j_vol - r.j_vol).abs());
            e_warped = e_warped.max((w.j_vol - r.j_vol).abs());
        }
        s_plain += p.stats.steps;
        s_warped += w.stats.steps;
    }
    eprintln!("max |dJ| at rtol 5e-7: {e_plain:.2e} in t, {e_warped:.2e} warped; steps {s_plain} / {s_warped}");
    // Measured: 1.4e-5 in t, 3.9e-8 warped (the whole default grid: 2.0e-3 and 2.9e-7).
    assert!(e_warped <= 1e-6, "warped max |dJ| {e_warped:.2e}");
    assert!(e_warped * 20.0 < e_plain, "warped {e_warped:.2e}, in t {e_plain:.2e}");
    assert!(s_warped < s_plain, "steps {s_warped} warped, {s_plain} in t");
}

#[test]
fn events_inside_a_warped_interval_are_located_as_without_it() {
    // A 0.2 s warp holds t_B (the front anchor inflating, ~0.03 s) and t_E (deflation just
    // after the fall): the event times and J come from warped dense output.
    let areas = [(1.3e-5, 2e-6), (5.9e-5, 5.9e-5)];
    let reference = run(&cases(&areas, rodas4(1e-10), 0.0));
    let warped = run(&cases(&areas, rodas4(1e-9), 0.2));
    for (r, w) in reference.iter().zip(&warped) {
        assert_eq!(r.status, w.status, "{} | {}", r.message, w.message);
        assert!(r.t_b.unwrap() < 0.2 && (r.t_e.unwrap() - 1.0) < 0.2, "t_B {:?}, t_E {:?}", r.t_b, r.t_e);
        for (a, b) in [(r.t_b, w.t_b), (r.t_c, w.t_c), (r.t_e, w.t_e), (r.t_f, w.t_f)] {
            let (a, b) = (a.unwrap(), b.unwrap());
            assert!((a - b).abs() < 1e-7, "event at {a} in t, {b} warped");
        }
        assert!((r.j_vol - w.j_vol).abs() < 1e-7, "J {} in t, {} warped", r.j_vol, w.j_vol);
    }
}

#[test]
fn the_mass_balance_holds_across_warped_pieces() {
    for c in cases(&GRID, rodas4(5e-7), 0.2) {
        let (o, m) = run_case_checked(&c.robot, &c.events, &c.solver, Precision::F64);
        let m = m.expect("integrated");
        assert!(m.balanced(1e-6), "{}: stored {:.6e}, inflow {:.6e}, quadrature bound {:.2e}", o.message, m.stored, m.inflow, m.quadrature);
    }
}

#[test]
fn the_gpu_kernel_warps_as_the_cpu_does() {
    let Some(ctx) = gpu_f64_context() else { return };
    let cs = cases(&GRID, rodas4(5e-7), 0.2);
    let cpu = run(&cs);
    let gpu = softsweep::models::robot::gpu::run_rodas4(&ctx, &cs, true).unwrap();
    for (c, g) in cpu.iter().zip(&gpu) {
        assert_eq!(c.status, g.status, "{} | {}", c.message, g.message);
        assert_eq!(c.cycles, g.cycles);
        if c.status.has_objective() {
            assert!((c.j_vol - g.j_vol).abs() <= 1e-9, "J cpu {} gpu {}", c.j_vol, g.j_vol);
            for (a, b) in [(c.t_b, g.t_b), (c.t_e, g.t_e)] {
                assert!((a.unwrap() - b.unwrap()).abs() < 1e-9, "event cpu {a:?} gpu {b:?}");
            }
        }
        // Step counts agree to a few steps (last-bit differences can move a step).
        let (a, b) = (c.stats.steps as f64, g.stats.steps as f64);
        assert!((a - b).abs() <= 0.01 * a + 2.0, "steps cpu {a} gpu {b}");
    }
}
