//! The per-case accuracy estimate (results.csv `j_vol_err`, `t_err`; sim::estimate) against
//! the true error on held-out cases: random valve pairs, amplitudes and periods around the
//! paper's case, reference RODAS4 at rtol 1e-11. The design (second evaluation at rtol / 100,
//! safety factor 2) was chosen on other seeds: at rtol / 10, 2 of 120 balanced cases were not
//! bounded (the two settings agreed by chance, 1e-10 apart, with a true error of 4e-9);
//! these seeds were drawn afterwards and not looked at before the test ran.

mod common;
use common::*;
use softsweep::ode::Method;
use softsweep::models::robot::FlowLaw;
use softsweep::model::Accuracy;
use softsweep::models::robot::Case;
use softsweep::model::Precision;
use softsweep::models::robot::sim::{estimate, run_case, tighter};

fn holdout(n: usize, seed: u64, flow: FlowLaw, rtol: f64) -> Vec<Case> {
    let mut r = Rng(seed);
    (0..n)
        .map(|_| {
            let mut p = paper();
            let k1 = 1.64e-6;
            p.k = vec![k1, k1 * 10f64.powf(-2.0 * r.next()), k1 * 10f64.powf(-3.0 * r.next())];
            p.input.high = r.range(60e3, 110e3);
            p.input.period = 10f64.powf(r.range(-0.3, 0.7));
            p.flow = flow;
            let mut s = solver(Method::Rodas4 { rtol, atol: rtol * 1e-2 });
            s.steady_tol = 1e-8;
            Case { robot: p, events: events(3), solver: s }
        })
        .collect()
}

fn check(name: &str, cases: &[Case], precision: Precision) {
    use rayon::prelude::*;
    let rows: Vec<_> = cases
        .par_iter()
        .map(|c| {
            let nominal = run_case(&c.robot, &c.events, &c.solver, precision);
            let tight = run_case(&c.robot, &c.events, &tighter(&c.solver), Precision::F64);
            let mut rs = c.solver;
            rs.method = Method::Rodas4 { rtol: 1e-11, atol: 1e-13 };
            rs.steady_tol = 1e-10;
            rs.max_cycles = 2000;
            let reference = run_case(&c.robot, &c.events, &rs, Precision::F64);
            (nominal.clone(), estimate(&nominal, &tight), reference)
        })
        .collect();
    let (mut bounded, mut total, mut worst_ratio, mut t_bounded, mut t_total, mut capped) = (0, 0, 0.0f64, 0, 0, 0);
    let mut sharp = vec![];
    for (k, (o, e, r)) in rows.iter().enumerate() {
        assert!(r.status.has_objective(), "{name} case {k}: the reference ended {:?}: {}", r.status, r.message);
        if o.status != r.status {
            eprintln!("{name} case {k}: status {:?} vs reference {:?} ({} | {})", o.status, r.status, o.message, r.message);
        }
        // A case stopped by the cycle cap is flagged by its status: its distance to the steady
        // state (the reference runs 2,000 cycles) is not solver error, which is what the
        // estimate measures (the tighter evaluation has the same cap).
        if o.status == softsweep::models::robot::sim::Status::NoSteadyState {
            capped += 1;
            continue;
        }
        let Some(est) = e.j_vol_err else { continue };
        let truth = (o.j_vol - r.j_vol).abs();
        total += 1;
        if est >= truth {
            bounded += 1;
        } else {
            eprintln!("{name} case {k}: estimate {est:e} < true error {truth:e}");
        }
        if truth > 0.0 {
            worst_ratio = worst_ratio.max(truth / est.max(1e-300));
            sharp.push(est / truth);
        }
        if let Some(te) = e.t_err {
            for (a, b) in [(o.t_b, r.t_b), (o.t_c, r.t_c), (o.t_e, r.t_e), (o.t_f, r.t_f)] {
                if let (Some(a), Some(b)) = (a, b) {
                    t_total += 1;
                    if te >= (a - b).abs() {
                        t_bounded += 1;
                    }
                }
            }
        }
    }
    sharp.sort_by(f64::total_cmp);
    eprintln!(
        "{name}: j_vol_err >= |J - J_ref| in {bounded} of {total} cases (worst true/estimate {worst_ratio:.2}); estimate/true median {:.2}; t_err bounds {t_bounded} of {t_total} event times; {capped} cases at the cycle cap left out",
        sharp.get(sharp.len() / 2).copied().unwrap_or(f64::NAN)
    );
    assert_eq!(bounded, total, "{name}: the estimate must bound the true J error on every held-out case");
    assert!(t_bounded * 100 >= t_total * 99, "{name}: t_err bounds only {t_bounded} of {t_total} event times");
}

#[test]
fn error_estimate_bounds_the_true_error_at_the_presets_in_f64() {
    for a in [Accuracy::Fast, Accuracy::Balanced] {
        let (rtol, _, _) = softsweep::models::robot::scene::accuracy_settings(a);
        check(&format!("f64 {}", a.as_str()), &holdout(120, 1077 + (-rtol.log10()) as u64, FlowLaw::Sqrt, rtol), Precision::F64);
    }
}

#[test]
fn error_estimate_bounds_the_true_error_in_f32() {
    // f32 on the laminar-regularised law (p_t = 0.1 Pa; on the pure law f32 is slow, see
    // docs/PERFORMANCE.md); the reference and the tighter evaluation are f64 on the same law.
    check("f32 balanced", &holdout(60, 2091, FlowLaw::Piecewise { p_t: 0.1 }, 5e-8), Precision::F32);
}
