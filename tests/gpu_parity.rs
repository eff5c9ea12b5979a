//! The adaptive kernels (shaders/robot_adaptive.wgsl: RODAS4 and DOPRI5) against the CPU reference on 1,000 random
//! cases that include the extremes: K2, K3 from 1e-12 (valve nearly shut) to K1 (= 1.64e-6),
//! K2/K1 and K3/K2 over 6 decades, amplitudes 10 kPa - 1 MPa, periods 0.05 - 50 s, square and
//! trapezoid inputs, fixed cycles and steady-state mode, with and without Anderson
//! acceleration; many cases miss events. Skips only without an adapter and without
//! SOFTSWEEP_REQUIRE_GPU (CI sets it and runs this on lavapipe).

mod common;
use common::{gpu_context, Rng};
use softsweep::ode::Method;
use softsweep::models::robot::{FlowLaw, WaveKind, Waveform};
use softsweep::models::robot::Case;
use softsweep::model::Precision;
use softsweep::models::robot::sim::{run_case, Outcome, Status};

fn cases(n: usize, flow: FlowLaw, kind: WaveKind, seed: u64) -> Vec<Case> {
    cases_with(n, flow, kind, seed, Method::Rodas4 { rtol: 1e-9, atol: 1e-11 })
}

fn cases_with(n: usize, flow: FlowLaw, kind: WaveKind, seed: u64, method: Method) -> Vec<Case> {
    let mut r = Rng(seed);
    let k1 = 1.64e-6;
    (0..n)
        .map(|i| {
            let mut p = common::paper();
            // K2/K1 and K3/K2 log-uniform over 6 decades; every 10th case at an end.
            let (r2, r3) = match i % 10 {
                0 => (1e-6, 1e-6 * r.next()), // K3 down to 1e-12 and below
                1 => (1.0, 1.0),              // K2 = K3 = K1
                _ => (10f64.powf(-6.0 * r.next()), 10f64.powf(-6.0 * r.next())),
            };
            p.k = vec![k1, k1 * r2, (k1 * r2 * r3).max(1e-13)];
            let amp = 1e4 * 100f64.powf(r.next());
            let period = 0.05 * 1000f64.powf(r.next());
            p.input = match kind {
                WaveKind::Square => Waveform { kind, low: 0.0, high: amp, period, duty: 0.5, rise: 0.0 },
                _ => Waveform { kind, low: 0.0, high: amp, period, duty: 0.5, rise: 0.05 * period },
            };
            p.flow = flow;
            let mut solver = common::solver(method);
            solver.max_cycles = 30;
            solver.steady_tol = 1e-9;
            solver.cycles = if i % 5 == 0 { Some(3) } else { None };
            solver.accelerate = i % 2 == 0;
            Case { robot: p, events: common::events(3), solver }
        })
        .collect()
}

fn count() -> usize {
    std::env::var("SOFTSWEEP_PARITY_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(500)
}

/// Compare outcomes: statuses identical, J within `tj` (absolute) or `rj` (relative), event
/// times within `tt`, except slow crossings: a nearly shut valve fills its actuator over
/// seconds, and the same state error then moves the crossing further; at most 1 % of the events
/// (at least one) may exceed `tt`, and none `slack tt` times the period (in s) for periods over 1 s. Returns the worst
/// J and event differences.
///
/// Statuses must be identical, except (f32 only, `borderline`) where one side ended at the
/// cycle cap with a residual within a factor 1.5 of the steady-state tolerance (then which
/// side of the threshold rounding puts the residual decides the status); at most 1 % of them.
///
/// With a `reference` (f32 on the pure law), a case whose two sides stopped their
/// steady-state iteration after different numbers of cycles is judged against the reference
/// (the CPU in f64 at the case's tolerance) instead, with the same tolerances, and counts
/// towards the same event tally; at most 2 % of the cases. The two runs then report
/// different cycles. In f32 the steady-state tolerance (64 u = 3.8e-6) is the size of the
/// integrator's own error per cycle (rtol 2e-6), so whether one cycle's change falls below it
/// depends on where each run's step sequence puts that error, which rounding decides (on 500
/// pure-law cases three stop one cycle apart: 2 | 3, 19 | 18, 21 | 22 cycles, GPU | CPU, with
/// last residuals from 0 to 3.7e-6). Their events then differ by how far one more
/// cycle moves them, not by the arithmetic this test checks. Statuses must still agree.
#[allow(clippy::too_many_arguments)]
fn compare(name: &str, cs: &[Case], gpu: &[Outcome], cpu: &[Outcome], tj: f64, rj: f64, tt: f64, slack: f64, steady_floor: f64, reference: Option<&dyn Fn(&Case) -> Outcome>) -> (f64, f64) {
    let (mut wj, mut wt) = (0.0f64, 0.0f64);
    let (mut events, mut beyond, mut borderline, mut other_cycle) = (0, 0, 0, 0);
    for (k, ((c, g), r)) in cs.iter().zip(gpu).zip(cpu).enumerate() {
        let what = || format!("{name} case {k}: K {:?} amp {:.0} Pa period {:.3} s cycles {:?}: gpu {:?} {} | cpu {:?} {}", c.robot.k, c.robot.input.high, c.robot.input.period, c.solver.cycles, g.status, g.message, r.status, r.message);
        if g.status != r.status {
            let tol = c.solver.steady_tol.max(steady_floor);
            let at_cap = |o: &Outcome| o.status == Status::NoSteadyState && o.cycle_residual <= 1.5 * tol;
            assert!(steady_floor > 1e-12 && (at_cap(g) || at_cap(r)), "{}", what());
            eprintln!("borderline: {}", what());
            borderline += 1;
            continue;
        }
        let reference_run;
        let r = match reference {
            Some(f) if g.cycles != r.cycles && c.solver.cycles.is_none() => {
                reference_run = f(c);
                eprintln!(
                    "other cycle: {} (cycles {} | {}, residuals {:.2e} | {:.2e}); f64: {:?} J {} t {:?} {:?} {:?} {:?}",
                    what(), g.cycles, r.cycles, g.cycle_residual, r.cycle_residual, reference_run.status, reference_run.j_vol,
                    reference_run.t_b, reference_run.t_c, reference_run.t_e, reference_run.t_f
                );
                other_cycle += 1;
                // Where f64 ends otherwise (f32's steady-state floor can decide a status, as
                // the laminar test allows), the two f32 runs are compared as before.
                if reference_run.status == g.status { &reference_run } else { r }
            }
            _ => r,
        };
        if r.status.has_objective() {
            let d = (g.j_vol - r.j_vol).abs();
            wj = wj.max(d);
            assert!(d <= tj.max(rj * r.j_vol.abs()), "J gpu {} cpu {} ({d:e}); {}", g.j_vol, r.j_vol, what());
            for (a, b) in [(g.t_b, r.t_b), (g.t_c, r.t_c), (g.t_e, r.t_e), (g.t_f, r.t_f)] {
                assert_eq!(a.is_some(), b.is_some(), "event presence; {}", what());
                if let (Some(a), Some(b)) = (a, b) {
                    wt = wt.max((a - b).abs());
                    events += 1;
                    if (a - b).abs() > tt {
                        beyond += 1;
                    }
                    assert!((a - b).abs() <= slack * tt * c.robot.input.period.max(1.0), "event {a} vs {b}; {}", what());
                }
            }
        }
    }
    assert!(beyond <= (events / 100).max(1), "{name}: {beyond} of {events} event times differ by more than {tt:e} s");
    assert!(borderline * 100 <= cs.len(), "{name}: {borderline} borderline status flips");
    assert!(other_cycle * 50 <= cs.len(), "{name}: {other_cycle} cases stopped after different cycle counts");
    eprintln!("{name}: {beyond} of {events} event times beyond {tt:e} s; {other_cycle} cases judged against f64 (other cycle count)");
    (wj, wt)
}

#[test]
fn rodas4_f64_kernel_matches_the_cpu_on_random_extreme_cases() {
    let Some(ctx) = common::gpu_f64_context() else { return };
    let n = count();
    let mut missing = 0;
    for (kind, seed) in [(WaveKind::Square, 1), (WaveKind::Trapezoid, 2)] {
        let cs = cases(n, FlowLaw::Sqrt, kind, seed);
        let gpu = softsweep::models::robot::gpu::run_rodas4(&ctx, &cs, true).unwrap();
        let cpu: Vec<Outcome> = cs.iter().map(|c| run_case(&c.robot, &c.events, &c.solver, Precision::F64)).collect();
        missing += cpu.iter().filter(|o| o.status == Status::EventMissing).count();
        let (wj, wt) = compare(&format!("f64 {kind:?}"), &cs, &gpu, &cpu, 1e-9, 0.0, 1e-8, 1.0, 0.0, None);
        eprintln!("f64 {kind:?}: {n} cases, worst |dJ| {wj:.2e}, worst |dt| {wt:.2e} s");
    }
    assert!(missing > n / 10, "the sample must include cases with missing events ({missing})");
}

#[test]
fn rodas4_f32_kernel_matches_the_cpu_on_random_extreme_cases() {
    let Some(ctx) = gpu_context() else { return };
    // The f32 kernel on the laminar-regularised law (p_t = 10 Pa), against the CPU in f32 and
    // in f64; the pure sqrt law in f32 (its own difference form) has the next test.
    let n = count();
    for (kind, seed) in [(WaveKind::Square, 3), (WaveKind::Trapezoid, 4)] {
        let cs = cases(n, FlowLaw::Piecewise { p_t: 10.0 }, kind, seed);
        let gpu = softsweep::models::robot::gpu::run_rodas4(&ctx, &cs, false).unwrap();
        let cpu32: Vec<Outcome> = cs.iter().map(|c| run_case(&c.robot, &c.events, &c.solver, Precision::F32)).collect();
        let cpu64: Vec<Outcome> = cs.iter().map(|c| run_case(&c.robot, &c.events, &c.solver, Precision::F64)).collect();
        // Against the CPU in f32 (same algorithm, same precision): statuses identical.
        let (wj32, wt32) = compare(&format!("f32 vs cpu f32 {kind:?}"), &cs, &gpu, &cpu32, 1e-6, 1e-3, 1e-4, 1.0, 64.0 * f32::EPSILON as f64 / 2.0, None);
        // Against the f64 reference, where both end with the same status (they need not: the
        // steady-state tolerance cannot be tighter than 64 u, 3.8e-6 in f32 against 1e-9 here):
        // J within 1e-3 relative or 1e-6 absolute; event times within 1e-4 s, except slow
        // crossings (a nearly shut valve fills its actuator over seconds, and an f32 state error
        // of 1e-6 moves such a crossing by more): at least 99 % of them, all within 1e-3 period.
        let mut worst = (0.0f64, 0.0f64);
        let (mut differ, mut events, mut slow) = (0, 0, 0);
        for ((g, r), c) in gpu.iter().zip(&cpu64).zip(&cs) {
            if g.status != r.status {
                differ += 1;
                continue;
            }
            if r.status.has_objective() {
                let d = (g.j_vol - r.j_vol).abs();
                worst.0 = worst.0.max(d);
                assert!(d <= 1e-6f64.max(1e-3 * r.j_vol.abs()), "f32 vs f64: J {} vs {} K {:?}", g.j_vol, r.j_vol, c.robot.k);
                for (a, b) in [(g.t_b, r.t_b), (g.t_c, r.t_c), (g.t_e, r.t_e), (g.t_f, r.t_f)] {
                    if let (Some(a), Some(b)) = (a, b) {
                        events += 1;
                        worst.1 = worst.1.max((a - b).abs());
                        if (a - b).abs() > 1e-4 {
                            slow += 1;
                        }
                        assert!((a - b).abs() <= 1e-3 * c.robot.input.period, "f32 vs f64 event {a} vs {b}, K {:?}, period {}", c.robot.k, c.robot.input.period);
                    }
                }
            }
        }
        assert!(slow * 100 <= events, "{slow} of {events} event times differ by more than 1e-4 s");
        assert!(differ * 4 <= n, "statuses differ from f64 in {differ} of {n} cases");
        eprintln!("f32 {kind:?}: {n} cases; vs cpu f32 worst |dJ| {wj32:.2e} |dt| {wt32:.2e} s; vs cpu f64 worst |dJ| {:.2e} |dt| {:.2e} s, statuses differ in {differ}, {slow} of {events} events beyond 1e-4 s", worst.0, worst.1);
    }
}

#[test]
fn rodas4_f32_kernel_on_the_pure_law_matches_the_cpu_on_random_extreme_cases() {
    let Some(ctx) = gpu_context() else { return };
    // The paper's sqrt law in f32: each piece's expansion and the double-f32 differences
    // (shaders/robot/diffs_wide.wgsl: compensated Horner, double-f32 sums) against the CPU's f32
    // robot, which forms them in f64.
    // Same algorithm, same precision: statuses identical (up to borderline residuals), J and
    // event times as the laminar f32 test allows; the step counts close too. A case still
    // drifting at the cycle cap (no_steady_state: narrow valves, f64 drifts alike, its state
    // changing by 1e-5 to 1e-2 per cycle) has no settled cycle whose events could agree to
    // rounding: there the status must agree. (Nor does its residual: one such case ends at
    // 3.3e-5 on the GPU and 2.3e-3 on the CPU without acceleration, the other way round with
    // it, and at 3.3e-5 on both with a 1e-3 Pa laminar region: the last cycle's change is not a
    // settled quantity either.) The 1 % of event times beyond 1e-4 s may reach 1e-3 s (slack
    // 10): on a 0.12 s trapezoid at 800 kPa through a 1.6e-12 valve, t_E differs by 5.1e-4 s,
    // and RODAS4 in f64 at f32's tolerance (rtol 2e-6) is itself 6.3e-4 s off its tight value
    // there (the sqrt law's singular start on the ramp), so the two f32 runs agree as closely
    // as the tolerance determines that crossing.
    let n = count() / 2;
    for (kind, seed) in [(WaveKind::Square, 7), (WaveKind::Trapezoid, 8)] {
        let all = cases(n, FlowLaw::Sqrt, kind, seed);
        let gpu_all = softsweep::models::robot::gpu::run_rodas4(&ctx, &all, false).unwrap();
        let cpu_all: Vec<Outcome> = all.iter().map(|c| run_case(&c.robot, &c.events, &c.solver, Precision::F32)).collect();
        let (mut cs, mut gpu, mut cpu) = (vec![], vec![], vec![]);
        let mut drifting = 0;
        for ((c, g), r) in all.iter().zip(gpu_all).zip(cpu_all) {
            if r.status == Status::NoSteadyState && g.status == Status::NoSteadyState {
                drifting += 1;
            } else {
                cs.push(c.clone());
                gpu.push(g);
                cpu.push(r);
            }
        }
        // The sample's narrow valves leave about half its cases drifting in f64 as well.
        assert!(cs.len() * 3 >= n, "only {} of {n} cases settle", cs.len());
        let f64_run = |c: &Case| run_case(&c.robot, &c.events, &c.solver, Precision::F64);
        let (wj, wt) = compare(&format!("pure law f32 vs cpu f32 {kind:?}"), &cs, &gpu, &cpu, 1e-6, 1e-3, 1e-4, 10.0, 64.0 * f32::EPSILON as f64 / 2.0, Some(&f64_run));
        let (g, c): (u64, u64) = gpu.iter().zip(&cpu).map(|(g, c)| (g.stats.steps, c.stats.steps)).fold((0, 0), |a, b| (a.0 + b.0, a.1 + b.1));
        let ratio = g as f64 / c as f64;
        eprintln!("pure law f32 {kind:?}: {n} cases ({drifting} drifting at the cap), worst |dJ| {wj:.2e}, worst |dt| {wt:.2e} s, steps gpu/cpu {ratio:.3}");
        assert!((0.9..=1.1).contains(&ratio), "{kind:?}: GPU f32 {g} steps against the CPU's {c}");
    }
}

#[test]
fn dopri5_kernel_matches_the_cpu_on_random_extreme_cases() {
    let Some(ctx) = gpu_context() else { return };
    // DOPRI5 is explicit: on the stiff sqrt law its steps are stability-bound (tens of thousands
    // a cycle for an open valve), so this runs fewer cases, on the laminar law (p_t = 100 Pa).
    let n = (count() / 25).max(10);
    for (kind, seed) in [(WaveKind::Square, 5), (WaveKind::Trapezoid, 6)] {
        let cs = cases_with(n, FlowLaw::Piecewise { p_t: 100.0 }, kind, seed, Method::Dopri5 { rtol: 1e-9, atol: 1e-11 });
        if ctx.f64 {
            let gpu = softsweep::models::robot::gpu::run_dopri5(&ctx, &cs, true).unwrap();
            let cpu: Vec<Outcome> = cs.iter().map(|c| run_case(&c.robot, &c.events, &c.solver, Precision::F64)).collect();
            let (wj, wt) = compare(&format!("dopri5 f64 {kind:?}"), &cs, &gpu, &cpu, 1e-9, 0.0, 1e-8, 1.0, 0.0, None);
            eprintln!("dopri5 f64 {kind:?}: {n} cases, worst |dJ| {wj:.2e}, worst |dt| {wt:.2e} s");
        }
        let gpu = softsweep::models::robot::gpu::run_dopri5(&ctx, &cs, false).unwrap();
        let cpu: Vec<Outcome> = cs.iter().map(|c| run_case(&c.robot, &c.events, &c.solver, Precision::F32)).collect();
        let (wj, wt) = compare(&format!("dopri5 f32 vs cpu f32 {kind:?}"), &cs, &gpu, &cpu, 1e-6, 1e-3, 1e-4, 1.0, 64.0 * f32::EPSILON as f64 / 2.0, None);
        eprintln!("dopri5 f32 {kind:?}: {n} cases, worst |dJ| {wj:.2e}, worst |dt| {wt:.2e} s");
    }
}
