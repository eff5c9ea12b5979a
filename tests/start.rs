//! The first cycle's start (`solver.start`, issue 18 part 2): from the drained state (each
//! accumulator filled to its equilibrium at the high level, then drained to the low level),
//! most cases of the default grid are steady after one cycle, where from rest (min_cycles 2)
//! they needed two; the results are the same cyclic steady state: statuses identical, J_vol
//! within the default setting's own error. The GPU kernels start from the same state.

mod common;
use common::*;
use softsweep::model::Precision;
use softsweep::models::robot::sim::{run_case, Outcome, SolverSettings, Start};
use softsweep::models::robot::Case;
use softsweep::ode::Method;

/// The default grid's corners and interior (areas 1e-6 .. 5.9e-5 m^2), at the default setting.
fn grid(start: Start, min_cycles: u32) -> Vec<Case> {
    let per_area = 1.64e-6 / 5.907e-5;
    let areas = [1e-6, 5e-6, 1.3e-5, 3.5e-5, 5.9e-5];
    areas
        .iter()
        .flat_map(|a2| areas.iter().map(move |a3| (*a2, *a3)))
        .map(|(a2, a3)| {
            let mut robot = paper();
            robot.k = vec![1.64e-6, a2 * per_area, a3 * per_area];
            let solver = SolverSettings { steady_tol: 1e-8, start, min_cycles, ..solver(Method::Rodas4 { rtol: 5e-8, atol: 5e-10 }) };
            Case { robot, events: events(3), solver }
        })
        .collect()
}

fn run(cases: &[Case]) -> Vec<Outcome> {
    use rayon::prelude::*;
    cases.par_iter().map(|c| run_case(&c.robot, &c.events, &c.solver, Precision::F64)).collect()
}

#[test]
fn the_drained_start_reaches_the_same_steady_cycle_in_fewer_cycles() {
    let rest = run(&grid(Start::Rest, 2));
    let drained = run(&grid(Start::Drained, 1));
    let (mut one, mut steps_rest, mut steps_drained) = (0, 0, 0);
    for (r, d) in rest.iter().zip(&drained) {
        assert_eq!(r.status, d.status, "{} | {}", r.message, d.message);
        if r.status.has_objective() {
            assert!((r.j_vol - d.j_vol).abs() <= 1e-6, "J {} from rest, {} drained", r.j_vol, d.j_vol);
        }
        assert!(d.cycles <= r.cycles, "drained {} cycles, rest {}", d.cycles, r.cycles);
        one += usize::from(d.cycles == 1);
        steps_rest += r.stats.steps;
        steps_drained += d.stats.steps;
    }
    eprintln!("{one} of {} cases steady after one cycle; steps {steps_drained} drained, {steps_rest} from rest", rest.len());
    // 12 of these 25: the grid's rows and columns at the smallest valves drain over several
    // cycles (on the whole default grid 11,506 of 13,924 are steady after one).
    assert!(one * 5 >= rest.len() * 2, "only {one} cases steady after one cycle");
    assert!((steps_drained as f64) < 0.8 * steps_rest as f64, "steps {steps_drained} drained against {steps_rest} from rest");
}

#[test]
fn the_gpu_kernel_starts_drained_as_the_cpu_does() {
    let Some(ctx) = gpu_f64_context() else { return };
    let cases = grid(Start::Drained, 1);
    let cpu = run(&cases);
    let gpu = softsweep::models::robot::gpu::run_rodas4(&ctx, &cases, true).unwrap();
    // A case the CPU finds steady after its first cycle is so on the GPU too: from rest it
    // could not be (Act 3 ends the first cycle 0.027 above rest). Slowly converging cases may
    // take a different number of cycles (last-bit differences in the Anderson steps).
    let mut one = 0;
    for (c, g) in cpu.iter().zip(&gpu) {
        assert_eq!(c.status, g.status, "{} | {}", c.message, g.message);
        if c.cycles == 1 {
            assert_eq!(g.cycles, 1);
            one += 1;
        }
        if c.status.has_objective() {
            assert!((c.j_vol - g.j_vol).abs() <= 1e-6, "J cpu {} gpu {}", c.j_vol, g.j_vol);
        }
    }
    assert!(one > 0);
}
