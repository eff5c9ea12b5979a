//! f32 on the paper's pure square-root law (issue 18, part 1): near equilibrium the sqrt law's
//! slope is unbounded, and the plain f32 pressure difference P_{i-1} - P_i leaves the rounding
//! of two O(1) numbers, which the law turns into flow noise of sqrt(u) ~ 2.4e-4: one
//! default-grid case took 576,714 f32 steps against 1,060 in f64. With the differences formed
//! around each piece's equilibrium (and in f64 where two accumulators sit at nearly equal
//! pressures) f32 must take at most 1.5x the f64 steps and give J_vol within 1e-5 of f64, with
//! the same status, on every case. The grid spans the default sweep's valve areas, corners
//! included (the large-K corner was the noise-bound one).

mod common;
use common::*;
use softsweep::model::Precision;
use softsweep::models::robot::sim::run_case;
use softsweep::ode::Method;

#[test]
fn f32_matches_f64_at_no_more_steps_on_the_pure_law() {
    use rayon::prelude::*;
    // K = A * K1 / A1 (the scene's orifice law with the paper's Cd and rho).
    let per_area = 1.64e-6 / 5.907e-5;
    let areas = [1e-6, 5e-6, 1.3e-5, 3.5e-5, 5.9e-5];
    let cases: Vec<(f64, f64)> = areas.iter().flat_map(|a2| areas.iter().map(move |a3| (*a2, *a3))).collect();
    let rows: Vec<_> = cases
        .par_iter()
        .map(|&(a2, a3)| {
            let mut p = paper();
            p.k = vec![1.64e-6, a2 * per_area, a3 * per_area];
            let mut s = solver(Method::Rodas4 { rtol: 5e-8, atol: 5e-10 });
            s.steady_tol = 1e-8;
            let ev = events(3);
            (a2, a3, run_case(&p, &ev, &s, Precision::F64), run_case(&p, &ev, &s, Precision::F32))
        })
        .collect();
    let mut worst = (0.0f64, 0.0f64);
    for (a2, a3, d, f) in &rows {
        assert_eq!(d.status, f.status, "A2 {a2:e}, A3 {a3:e}: {} | {}", d.message, f.message);
        let ratio = f.stats.steps as f64 / d.stats.steps as f64;
        let dj = (d.j_vol - f.j_vol).abs();
        worst = (worst.0.max(ratio), worst.1.max(dj));
        assert!(ratio <= 1.5, "A2 {a2:e}, A3 {a3:e}: f32 {} steps against f64 {}", f.stats.steps, d.stats.steps);
        assert!(dj <= 1e-5, "A2 {a2:e}, A3 {a3:e}: |dJ_vol| {dj:e}");
    }
    eprintln!("f32 / f64 steps at most {:.3}, max |dJ_vol| {:e} over {} cases", worst.0, worst.1, rows.len());
}
