//! f32 on the paper's pure square-root law (issue 18, part 1): near equilibrium the sqrt law's
//! slope is unbounded, and the plain f32 pressure difference P_{i-1} - P_i leaves the rounding
//! of two O(1) numbers, which the law turns into flow noise of sqrt(u) ~ 2.4e-4: one
//! default-grid case took 576,714 f32 steps against 1,060 in f64. With the differences formed
//! around each piece's equilibrium (and in f64 where two accumulators sit at nearly equal
//! pressures) f32 must take at most 1.5x the f64 steps and give J_vol within 1e-5 of f64, with
//! the same status, on every case. The grid spans the default sweep's valve areas, corners
//! included (the large-K corner was the noise-bound one). The CPU's f32 robot and the GPU's f32
//! kernel are both held to it.

mod common;
use common::*;
use softsweep::model::Precision;
use softsweep::models::robot::sim::{run_case, Outcome};
use softsweep::models::robot::Case;
use softsweep::ode::Method;

/// The grid's cases, and each one's f64 outcome.
fn grid() -> Vec<(Case, Outcome)> {
    use rayon::prelude::*;
    // K = A * K1 / A1 (the scene's orifice law with the paper's Cd and rho).
    let per_area = 1.64e-6 / 5.907e-5;
    let areas = [1e-6, 5e-6, 1.3e-5, 3.5e-5, 5.9e-5];
    let cases: Vec<Case> = areas
        .iter()
        .flat_map(|a2| areas.iter().map(move |a3| (*a2, *a3)))
        .map(|(a2, a3)| {
            let mut robot = paper();
            robot.k = vec![1.64e-6, a2 * per_area, a3 * per_area];
            let mut solver = solver(Method::Rodas4 { rtol: 5e-8, atol: 5e-10 });
            solver.steady_tol = 1e-8;
            Case { robot, events: events(3), solver }
        })
        .collect();
    cases.into_par_iter().map(|c| {
        let d = run_case(&c.robot, &c.events, &c.solver, Precision::F64);
        (c, d)
    }).collect()
}

/// f32 outcomes against f64: same status, at most 1.5x the steps, J_vol within 1e-5.
fn check(what: &str, rows: &[(Case, Outcome)], f32s: &[Outcome]) {
    let mut worst = (0.0f64, 0.0f64);
    for ((c, d), f) in rows.iter().zip(f32s) {
        let (k2, k3) = (c.robot.k[1], c.robot.k[2]);
        assert_eq!(d.status, f.status, "{what}: K2 {k2:e}, K3 {k3:e}: {} | {}", d.message, f.message);
        let ratio = f.stats.steps as f64 / d.stats.steps as f64;
        let dj = (d.j_vol - f.j_vol).abs();
        worst = (worst.0.max(ratio), worst.1.max(dj));
        assert!(ratio <= 1.5, "{what}: K2 {k2:e}, K3 {k3:e}: f32 {} steps against f64 {}", f.stats.steps, d.stats.steps);
        assert!(dj <= 1e-5, "{what}: K2 {k2:e}, K3 {k3:e}: |dJ_vol| {dj:e}");
    }
    eprintln!("{what}: f32 / f64 steps at most {:.3}, max |dJ_vol| {:e} over {} cases", worst.0, worst.1, rows.len());
}

#[test]
fn f32_matches_f64_at_no_more_steps_on_the_pure_law() {
    use rayon::prelude::*;
    let rows = grid();
    let f32s: Vec<Outcome> = rows.par_iter().map(|(c, _)| run_case(&c.robot, &c.events, &c.solver, Precision::F32)).collect();
    check("cpu", &rows, &f32s);
}

/// The same on the GPU's f32 kernel (shaders/robot/diffs_wide.wgsl: the expansion and the
/// differences in double-f32); skips only without an adapter and SOFTSWEEP_REQUIRE_GPU.
#[test]
fn gpu_f32_matches_f64_at_no_more_steps_on_the_pure_law() {
    let Some(ctx) = gpu_context() else { return };
    let rows = grid();
    let cases: Vec<Case> = rows.iter().map(|(c, _)| c.clone()).collect();
    let f32s = softsweep::models::robot::gpu::run_rodas4(&ctx, &cases, false).unwrap();
    check("gpu", &rows, &f32s);
}
