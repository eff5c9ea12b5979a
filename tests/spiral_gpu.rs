//! The spiral's kernels against their CPU references: the impact kernel (shaders/spiral/
//! impact.wgsl) against `rod::simulate` and the static kernel (shaders/spiral/static.wgsl)
//! against `Actuator::shape` / `Actuator::pressure_for`, on random cases around seed 001's
//! ejector (f64 within 1e-9 relative with identical statuses and step counts, f32 against the
//! f32 CPU within 1e-3 with identical statuses); runs longer than a driver lets one
//! invocation loop (lavapipe: 65,535 loop iterations) and rods whose steps overflow a dispatch
//! end where the CPU ends; every specialisation validates with naga and uses every field its
//! layouts declare; bad batches are refused as errors. The GPU parts skip only without an
//! adapter and without SOFTSWEEP_REQUIRE_GPU.

mod common;
use common::{gpu_context, Rng};
use softsweep::gpu::{Kernel, Layout};
use softsweep::models::spiral::geometry::{Centreline, Spiral};
use softsweep::models::spiral::gpu::{self, StaticJob, StaticOut};
use softsweep::models::spiral::rod::{simulate, Drive, Impact, ImpactStatus, Plate, Rise, Rod};
use softsweep::models::spiral::section::Section;
use softsweep::models::spiral::statics::{Actuator, StaticError};
use std::collections::BTreeMap;
use std::time::Instant;

/// Seed 001's Yeoh ratio C20 / C10 (0.0095 / 0.096 MPa).
const C20: f64 = 0.0095 / 0.096;

/// The time unit of lengths in mm, stresses in C10 = 0.096 MPa and density 1070 kg/m^3 (s).
fn tu() -> f64 {
    1e-3 * (1070.0f64 / 0.096e6).sqrt()
}

/// Seed 001's logarithmic centreline from r = 20 mm.
fn seed_centreline() -> Centreline {
    Centreline { spiral: Spiral::Logarithmic { a: 3.2, b: 0.18 }, theta_start: (20.0f64 / 3.2).ln() / 0.18, length: 142.0 }
}

/// Random impact cases around the seed: thicknesses 1.5 - 3 (bottom) and 2.5 - 5.5 (top),
/// CS 40 - 88 mm^2, supply 0.3 - 0.7 MPa, the four rise laws, damping 0 - 20 1/s, gravity on
/// or off in a random direction, the plate at the static tip of a random unwinding of 240 -
/// 300 deg facing the tip's travel; some cases without a plate, with a plate out of reach, a
/// plate through the rest rod (invalid), too few steps allowed (at the start or after the
/// guard halves the step), and a supply far too high, at once (the rod folds: non-finite).
fn impact_cases(count: usize, segments: usize, seed: u64) -> Vec<(Rod, Drive)> {
    let mut r = Rng(seed);
    let tu = tu();
    let cl = seed_centreline();
    let mut out = Vec::with_capacity(count);
    let mut i = 0usize;
    while out.len() < count {
        i += 1;
        let section = Section { top: r.range(2.5, 5.5), side: 3.0, bottom: r.range(1.5, 3.0), chamber_area: r.range(40.0, 88.0), aspect: 1.0 };
        let act = Actuator { centreline: cl, section, c10: 1.0, c20: C20 };
        let target = r.range(240.0, 300.0).to_radians();
        let (Ok(p_t), Some(rod)) = (act.pressure_for::<f64>(target, 20.0, 129), Rod::new(|s| cl.turning_to(s), 142.0, segments, &section, 4, 1.0, C20, 1.0)) else { continue };
        let Ok(sh) = act.shape::<f64>(p_t, 129) else { continue };
        let psi_tip = cl.turning() - target;
        let normal = ((psi_tip + std::f64::consts::FRAC_PI_2).cos(), (psi_tip + std::f64::consts::FRAC_PI_2).sin());
        let w = section.chamber().0 + 2.0 * section.side;
        let mut plate = Some(Plate { point: sh.tip, normal, stiffness: 8.0 * w / section.depth(), half_width: 15.0, thickness: 10.0 });
        let mut supply = r.range(0.3, 0.7) / 0.096;
        let rise = match i % 4 {
            0 => Rise::Exponential { tau: r.range(0.005, 0.03) / tu },
            1 => Rise::Ramp { time: r.range(0.005, 0.04) / tu },
            2 => Rise::Orifice { k: 2.0 * supply.sqrt() / (r.range(0.01, 0.05) / tu) },
            _ => {
                if i % 8 == 3 {
                    Rise::Step
                } else {
                    Rise::Exponential { tau: 0.02 / tu }
                }
            }
        };
        let damping = r.range(0.0, 20.0) * tu;
        let gravity = if r.next() < 0.5 {
            let a = r.range(0.0, std::f64::consts::TAU);
            let g = 9.81e3 * tu * tu;
            (g * a.cos(), g * a.sin())
        } else {
            (0.0, 0.0)
        };
        let mut max_steps = 10_000_000;
        let mut t_max = 0.1 / tu;
        let mut rise = rise;
        match i % 25 {
            3 | 15 => {
                plate = None;
                t_max = 0.03 / tu;
            }
            7 | 20 => plate = plate.map(|p| Plate { point: (p.point.0 + 400.0 * p.normal.0, p.point.1 + 400.0 * p.normal.1), ..p }),
            11 => {
                let x = rod.rest_nodes()[segments];
                plate = Some(Plate { point: (x[0] + 0.5, x[1]), normal: (1.0, 0.0), stiffness: 10.0, half_width: 15.0, thickness: 10.0 });
            }
            13 => max_steps = 50,
            17 => {
                // Just enough steps for the initial step: the guard's halvings run out of them.
                let d = Drive { supply, rise, damping, gravity, plate, t_max, courant: 1.2, max_steps };
                max_steps = (t_max / rod.step(&d)).ceil() as u64 + 1;
            }
            19 => {
                // Folds at once (a longer run would be chaotic: no two roundings agree).
                supply *= 30.0;
                rise = Rise::Step;
            }
            _ => {}
        }
        let courant = if i % 25 == 17 { 1.2 } else { 0.7 };
        out.push((rod, Drive { supply, rise, damping, gravity, plate, t_max, courant, max_steps }));
    }
    out
}

/// |a - b| / max(|b|, floor): 0 when equal (both NaN counts as equal).
fn rel(a: f64, b: f64, floor: f64) -> f64 {
    if a == b || (a.is_nan() && b.is_nan()) {
        0.0
    } else {
        (a - b).abs() / b.abs().max(floor).max(f64::MIN_POSITIVE)
    }
}

/// Worst relative differences per output, over the cases.
#[derive(Default, Debug)]
struct Worst(BTreeMap<&'static str, f64>);

impl Worst {
    fn add(&mut self, k: &'static str, d: f64) {
        let e = self.0.entry(k).or_insert(0.0);
        *e = e.max(d);
    }
}

/// Compare GPU and CPU impacts: statuses equal; time, peak force and tip speed relative to
/// themselves, the tip relative to its distance from the base; with `exact_steps`, equal
/// steps, halvings and contact node. Returns the worst differences and the step mismatches.
fn compare_impacts(name: &str, cases: &[(Rod, Drive)], g: &[Impact], c: &[Impact], tol: f64, exact_steps: bool) -> Worst {
    assert_eq!(g.len(), c.len());
    let mut w = Worst::default();
    let mut counts: BTreeMap<String, usize> = BTreeMap::new();
    let mut step_mismatch = 0usize;
    for (k, (g, c)) in g.iter().zip(c).enumerate() {
        let what = || format!("{name}: case {k} {:?}\nGPU {g:?}\nCPU {c:?}", cases[k].1);
        assert_eq!(g.status, c.status, "{}", what());
        *counts.entry(format!("{:?}", c.status)).or_insert(0) += 1;
        for (key, a, b) in [("time", g.time, c.time), ("peak_force", g.peak_force, c.peak_force), ("tip_speed", g.tip_speed, c.tip_speed), ("dt", g.dt, c.dt)] {
            assert_eq!(a.is_nan(), b.is_nan(), "{key}: {}", what());
            let d = rel(a, b, 0.0);
            assert!(d <= tol, "{key} rel {d:e}: {}", what());
            w.add(key, d);
        }
        assert_eq!(g.tip.0.is_nan(), c.tip.0.is_nan(), "tip: {}", what());
        if !c.tip.0.is_nan() {
            let d = ((g.tip.0 - c.tip.0).hypot(g.tip.1 - c.tip.1)) / c.tip.0.hypot(c.tip.1);
            assert!(d <= tol, "tip rel {d:e}: {}", what());
            w.add("tip", d);
        }
        assert_eq!(g.contact_arc.is_nan(), c.contact_arc.is_nan(), "contact: {}", what());
        if exact_steps {
            assert_eq!((g.steps, g.halvings), (c.steps, c.halvings), "steps: {}", what());
            assert!(g.contact_arc == c.contact_arc || c.contact_arc.is_nan(), "contact node: {}", what());
        } else if g.steps != c.steps {
            step_mismatch += 1;
            w.add("steps", (g.steps as f64 - c.steps as f64).abs() / c.steps.max(1) as f64);
        }
    }
    eprintln!("{name}: {} cases {counts:?}; worst relative differences {:?}; step counts differing in {step_mismatch} cases", cases.len(), w.0);
    for s in ["Ok", "NoContact", "StepTooSmall", "Invalid"] {
        assert!(counts.get(s).copied().unwrap_or(0) > 0, "{name}: no {s} case in the sample: {counts:?}");
    }
    w
}

/// The impact kernel in `f64_` against `simulate` in the same precision, over `count` cases
/// per segment count (8 and 10).
fn impact_against_cpu(f64_: bool, count: usize, seed: u64, tol: f64) {
    let Some(ctx) = gpu_context() else { return };
    for segments in [8usize, 10] {
        let cases = impact_cases(count, segments, seed + segments as u64);
        let refs: Vec<(&Rod, &Drive)> = cases.iter().map(|(r, d)| (r, d)).collect();
        let t0 = Instant::now();
        gpu::evaluate_impact(&ctx, &refs[..1], f64_, &|_| {}).unwrap();
        let tfirst = t0.elapsed();
        let t0 = Instant::now();
        let g = gpu::evaluate_impact(&ctx, &refs, f64_, &|_| {}).unwrap();
        let tg = t0.elapsed();
        eprintln!("first call (compiles) {tfirst:?}");
        let t0 = Instant::now();
        let c: Vec<Impact> = cases.iter().map(|(r, d)| if f64_ { simulate::<f64>(r, d, None, None) } else { simulate::<f32>(r, d, None, None) }).collect();
        let tc = t0.elapsed();
        let steps: u64 = c.iter().map(|i| i.steps).sum();
        eprintln!("impact {} N {segments}: GPU {tg:?}, CPU {tc:?} ({steps} steps in all)", if f64_ { "f64" } else { "f32" });
        compare_impacts(if f64_ { "impact f64" } else { "impact f32 against the f32 CPU" }, &cases, &g, &c, tol, f64_);
    }
}

#[test]
fn the_f64_impact_kernel_matches_the_cpu_on_random_cases() {
    impact_against_cpu(true, 260, 1001, 1e-9);
}

#[test]
fn the_f32_impact_kernel_matches_the_f32_cpu_on_random_cases() {
    impact_against_cpu(false, 260, 1001, 1e-3);
}

/// An actuator, its pressure, and the target (unwinding, pressure limit) if any.
type StaticCase = (Actuator, f64, Option<(f64, f64)>);

/// Random static jobs: the three spiral families from a start radius of 12 - 35 mm (some
/// from 4 - 8 mm: too curved for the section), lengths 100 - 180 mm, random sections, P / C10
/// from -0.5 (suction) to 6 (some exactly 0), and targets of 150 - 330 deg with a pressure
/// limit of 1 - 20 (some out of reach; some targets below zero: P = 0).
fn static_actuators(count: usize, seed: u64) -> Vec<StaticCase> {
    let mut r = Rng(seed);
    (0..count)
        .map(|i| {
            let r0 = if i % 9 == 4 { r.range(4.0, 8.0) } else { r.range(12.0, 35.0) };
            let (spiral, theta_start) = match i % 3 {
                0 => {
                    let a = 0.18 * r0;
                    (Spiral::Archimedes { a }, r0 / a)
                }
                1 => (Spiral::Logarithmic { a: 3.2, b: 0.18 }, (r0 / 3.2).ln() / 0.18),
                _ => {
                    let g = Spiral::Golden { a: 0.94 };
                    (g, (r0 / 0.94).ln() / g.growth().unwrap().1)
                }
            };
            let section = Section { top: r.range(2.5, 5.5), side: r.range(2.0, 4.0), bottom: r.range(1.5, 3.0), chamber_area: r.range(40.0, 88.0), aspect: r.range(0.7, 1.4) };
            let act = Actuator { centreline: Centreline { spiral, theta_start, length: r.range(100.0, 180.0) }, section, c10: 1.0, c20: r.range(0.0, 0.3) };
            let p = match i % 11 {
                0 => 0.0,
                5 => -r.range(0.0, 0.5),
                _ => r.range(0.0, 6.0),
            };
            let goal = if i % 13 == 6 { -r.range(0.0, 30.0) } else { r.range(150.0, 330.0) }.to_radians();
            let target = if i % 5 == 2 { None } else { Some((goal, if i % 7 == 3 { r.range(0.05, 0.5) } else { r.range(1.0, 20.0) })) };
            (act, p, target)
        })
        .collect()
}

/// The CPU's static outcome for one job, in precision T.
fn static_cpu<T: softsweep::real::Real>(a: &Actuator, p: f64, target: Option<(f64, f64)>, nodes: usize) -> StaticOut {
    StaticOut { shape: a.shape::<T>(p, nodes).map(|s| (s.unwinding, s.tip)), target: target.map(|(t, pm)| a.pressure_for::<T>(t, pm, nodes)) }
}

/// The static kernel in `f64_` against the CPU in the same precision, statuses equal;
/// returns the worst relative differences of (unwinding, tip, target pressure).
fn static_against_cpu(f64_: bool, count: usize, nodes: usize, seed: u64, tol: f64, tol_target: f64) -> Option<Worst> {
    let ctx = gpu_context()?;
    let acts = static_actuators(count, seed);
    let jobs: Vec<StaticJob> = acts.iter().map(|(a, p, t)| StaticJob { actuator: a, p: *p, target: *t, nodes }).collect();
    let t0 = Instant::now();
    let g = gpu::evaluate_static(&ctx, &jobs, f64_, &|_| {}).unwrap();
    let tg = t0.elapsed();
    let t0 = Instant::now();
    let c: Vec<StaticOut> = acts.iter().map(|(a, p, t)| if f64_ { static_cpu::<f64>(a, *p, *t, nodes) } else { static_cpu::<f32>(a, *p, *t, nodes) }).collect();
    let tc = t0.elapsed();
    let name = if f64_ { "static f64" } else { "static f32 against the f32 CPU" };
    let mut w = Worst::default();
    let mut counts: BTreeMap<String, usize> = BTreeMap::new();
    let status = |r: &Result<f64, StaticError>| match r {
        Ok(_) => "Ok".to_string(),
        Err(e) => format!("{e:?}"),
    };
    for (k, (g, c)) in g.iter().zip(&c).enumerate() {
        let what = || format!("{name}: job {k} {:?} P {} target {:?}\nGPU {g:?}\nCPU {c:?}", acts[k].0, acts[k].1, acts[k].2);
        match (&g.shape, &c.shape) {
            (Ok((ug, tg)), Ok((uc, tc))) => {
                // The unwinding relative to itself, or where smaller to 0.1 % of the rest
                // turning: it is a difference of integrals of that size (the f32 CPU forms
                // q = kappa0 - kappa with kappa0 in f64, its f32 kernel with kappa0 in f32).
                let du = rel(*ug, *uc, 1e-3 * acts[k].0.centreline.turning());
                let dt = (tg.0 - tc.0).hypot(tg.1 - tc.1) / tc.0.hypot(tc.1);
                assert!(du <= tol && dt <= tol, "unwinding rel {du:e}, tip rel {dt:e}: {}", what());
                w.add("unwinding", du);
                w.add("tip", dt);
                *counts.entry("shape Ok".into()).or_insert(0) += 1;
            }
            (a, b) => {
                assert_eq!(a.map(|_| ()), b.map(|_| ()), "shape status: {}", what());
                *counts.entry(format!("shape {:?}", b.unwrap_err())).or_insert(0) += 1;
            }
        }
        match (&g.target, &c.target) {
            (None, None) => {}
            (Some(a), Some(b)) => {
                *counts.entry(format!("target {}", status(b))).or_insert(0) += 1;
                assert_eq!(status(a), status(b), "target status: {}", what());
                if b == &Ok(0.0) {
                    *counts.entry("target below zero: P = 0".into()).or_insert(0) += 1;
                }
                if let (Ok(pg), Ok(pc)) = (a, b) {
                    let d = rel(*pg, *pc, 0.0);
                    assert!(d <= tol_target, "target pressure rel {d:e}: {}", what());
                    w.add("target_pressure", d);
                }
            }
            _ => panic!("target asked on one side only: {}", what()),
        }
    }
    eprintln!("{name}: {count} jobs, {nodes} nodes: GPU {tg:?}, CPU {tc:?}; {counts:?}; worst relative differences {:?}", w.0);
    for s in ["shape Ok", "shape TooCurved", "target Ok", "target NotReached", "target TooCurved", "target below zero: P = 0"] {
        assert!(counts.get(s).copied().unwrap_or(0) > 0, "{name}: no `{s}` in the sample: {counts:?}");
    }
    Some(w)
}

#[test]
fn the_f64_static_kernel_matches_the_cpu_on_random_cases() {
    static_against_cpu(true, 520, 33, 4242, 1e-9, 1e-9);
}

#[test]
fn the_f32_static_kernel_matches_the_f32_cpu_on_random_cases() {
    // The f32 kernel also integrates the arc and runs the Illinois search in f32 (the CPU does
    // both in f64 around its f32 root); measured worst 1.2e-5 (unwinding), 2.3e-6 (tip) and
    // 2.0e-6 (target pressure) relative.
    static_against_cpu(false, 520, 33, 4242, 1e-3, 1e-3);
}

#[test]
fn the_f64_static_kernel_matches_the_cpu_at_the_seed_resolution() {
    // 129 nodes, as the seed's scenes; fewer jobs (each takes ~15 shapes of 129 roots).
    static_against_cpu(true, 78, 129, 77, 1e-9, 1e-9);
}

#[test]
fn bad_batches_are_refused_and_empty_ones_are_empty() {
    let Some(ctx) = gpu_context() else { return };
    let a = impact_cases(1, 8, 5);
    let b = impact_cases(1, 10, 5);
    let mixed = [(&a[0].0, &a[0].1), (&b[0].0, &b[0].1)];
    assert!(matches!(gpu::evaluate_impact(&ctx, &mixed, false, &|_| {}), Err(softsweep::gpu::GpuError::Validation(_))));
    let mut broken = a[0].0.clone();
    broken.k0.pop();
    assert!(matches!(gpu::evaluate_impact(&ctx, &[(&broken, &a[0].1)], false, &|_| {}), Err(softsweep::gpu::GpuError::Validation(_))));
    assert!(gpu::evaluate_impact(&ctx, &[], false, &|_| {}).unwrap().is_empty());
    let act = Actuator { centreline: seed_centreline(), section: Section { top: 4.0, side: 3.0, bottom: 1.6, chamber_area: 56.0, aspect: 1.0 }, c10: 1.0, c20: C20 };
    let jobs = [StaticJob { actuator: &act, p: 1.0, target: None, nodes: 33 }, StaticJob { actuator: &act, p: 1.0, target: None, nodes: 65 }];
    assert!(matches!(gpu::evaluate_static(&ctx, &jobs, false, &|_| {}), Err(softsweep::gpu::GpuError::Validation(_))));
    assert!(gpu::evaluate_static(&ctx, &[], false, &|_| {}).unwrap().is_empty());
    if !ctx.f64 {
        assert!(matches!(gpu::evaluate_static(&ctx, &jobs[..1], true, &|_| {}), Err(softsweep::gpu::GpuError::NoF64(_))));
    }
}

#[test]
fn the_seed_case_strikes_the_plate_as_on_the_cpu() {
    // Seed 001's ejector, 10 segments, 4 points per strip, the plate at the static tip of 270
    // deg unwinding: about 0.05 s to impact.
    let Some(ctx) = gpu_context() else { return };
    let tu = tu();
    let cl = seed_centreline();
    let section = Section { top: 4.0, side: 3.0, bottom: 1.6, chamber_area: 56.0, aspect: 1.0 };
    let act = Actuator { centreline: cl, section, c10: 1.0, c20: C20 };
    let target = 270f64.to_radians();
    let p270 = act.pressure_for::<f64>(target, 20.0, 129).unwrap();
    let tip = act.shape::<f64>(p270, 129).unwrap().tip;
    let psi = cl.turning() - target;
    let normal = ((psi + std::f64::consts::FRAC_PI_2).cos(), (psi + std::f64::consts::FRAC_PI_2).sin());
    let w = section.chamber().0 + 2.0 * section.side;
    let rod = Rod::new(|s| cl.turning_to(s), 142.0, 10, &section, 4, 1.0, C20, 1.0).unwrap();
    let drive = Drive {
        supply: 0.5 / 0.096,
        rise: Rise::Exponential { tau: 0.02 / tu },
        damping: 0.0,
        gravity: (0.0, 0.0),
        plate: Some(Plate { point: tip, normal, stiffness: 8.0 * w / section.depth(), half_width: 15.0, thickness: 10.0 }),
        t_max: 1.0 / tu,
        courant: 0.7,
        max_steps: 10_000_000,
    };
    let c = simulate::<f64>(&rod, &drive, None, None);
    assert_eq!(c.status, ImpactStatus::Ok);
    assert!((c.time * tu - 0.05).abs() < 0.005, "{c:?}");
    for f64_ in [true, false] {
        if f64_ && !ctx.f64 {
            continue;
        }
        let g = gpu::evaluate_impact(&ctx, &[(&rod, &drive)], f64_, &|_| {}).unwrap()[0];
        let tol = if f64_ { 1e-9 } else { 1e-3 };
        assert_eq!(g.status, c.status);
        for (a, b) in [(g.time, c.time), (g.peak_force, c.peak_force), (g.tip_speed, c.tip_speed)] {
            assert!(rel(a, b, 0.0) <= tol, "f64 {f64_}: GPU {g:?} CPU {c:?}");
        }
        if f64_ {
            assert_eq!((g.steps, g.halvings, g.contact_arc), (c.steps, c.halvings, c.contact_arc));
        }
    }
}

#[test]
fn a_long_run_is_not_cut_short_by_the_driver() {
    // No plate, 70,000 steps: more loop iterations than a driver may let one invocation run
    // (65,535 on lavapipe, steps and their inner loops together); the sliced kernel must take
    // every step the CPU takes and end where it ends.
    let Some(ctx) = gpu_context() else { return };
    let f64_ = ctx.f64;
    let cl = seed_centreline();
    let section = Section { top: 4.0, side: 3.0, bottom: 1.6, chamber_area: 56.0, aspect: 1.0 };
    let rod = Rod::new(|s| cl.turning_to(s), 142.0, 8, &section, 4, 1.0, C20, 1.0).unwrap();
    let mut drive = Drive { supply: 0.3 / 0.096, rise: Rise::Ramp { time: 0.01 / tu() }, damping: 30.0 * tu(), gravity: (0.0, -9.81e3 * tu() * tu()), plate: None, t_max: 0.0, courant: 0.7, max_steps: 10_000_000 };
    drive.t_max = 70_000.0 * rod.step(&drive);
    let c = if f64_ { simulate::<f64>(&rod, &drive, None, None) } else { simulate::<f32>(&rod, &drive, None, None) };
    let g = gpu::evaluate_impact(&ctx, &[(&rod, &drive)], f64_, &|_| {}).unwrap()[0];
    assert_eq!(g.status, ImpactStatus::NoContact);
    assert_eq!((g.status, g.steps, g.halvings), (c.status, c.steps, c.halvings), "GPU {g:?} CPU {c:?}");
    assert!(g.steps >= 70_000, "{g:?}");
    let d = (g.tip.0 - c.tip.0).hypot(g.tip.1 - c.tip.1) / c.tip.0.hypot(c.tip.1);
    assert!(d <= if f64_ { 1e-9 } else { 1e-3 }, "tip rel {d:e}: GPU {g:?} CPU {c:?}");
}

#[test]
fn a_rod_whose_steps_overflow_a_dispatch_still_matches_the_cpu() {
    // 64 segments and 8 points per strip: a few dozen steps spend lavapipe's 65,535 loop
    // iterations of an invocation, so the kernel must find its dispatches cut short, retry
    // them with smaller budgets and still take exactly the CPU's steps.
    let Some(ctx) = gpu_context() else { return };
    if !ctx.f64 {
        return;
    }
    let cl = seed_centreline();
    let section = Section { top: 4.0, side: 3.0, bottom: 1.6, chamber_area: 56.0, aspect: 1.0 };
    let rod = Rod::new(|s| cl.turning_to(s), 142.0, 64, &section, 8, 1.0, C20, 1.0).unwrap();
    let drives: Vec<Drive> = (0..6)
        .map(|k| Drive { supply: (0.3 + 0.05 * k as f64) / 0.096, rise: Rise::Step, damping: 0.0, gravity: (0.0, -9.81e3 * tu() * tu()), plate: None, t_max: 0.004 / tu(), courant: 0.7, max_steps: 10_000_000 })
        .collect();
    let cases: Vec<(&Rod, &Drive)> = drives.iter().map(|d| (&rod, d)).collect();
    let g = gpu::evaluate_impact(&ctx, &cases, true, &|_| {}).unwrap();
    for (g, d) in g.iter().zip(&drives) {
        let c = simulate::<f64>(&rod, d, None, None);
        assert_eq!((g.status, g.steps, g.halvings), (c.status, c.steps, c.halvings), "GPU {g:?} CPU {c:?}");
        let d = (g.tip.0 - c.tip.0).hypot(g.tip.1 - c.tip.1) / c.tip.0.hypot(c.tip.1);
        assert!(d <= 1e-9, "tip rel {d:e}: GPU {g:?} CPU {c:?}");
        assert!(c.steps > 200, "{c:?}");
    }
}

/// Parse and validate a kernel as wgpu does (naga), with its overrides processed.
fn compile(k: &Kernel) {
    let module = naga::front::wgsl::parse_str(&k.source).unwrap_or_else(|e| panic!("{}: {}", k.label, e.emit_to_string(&k.source)));
    let info = naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::all()).validate(&module).unwrap_or_else(|e| panic!("{}: {e:?}", k.label));
    naga::back::pipeline_constants::process_overrides(&module, &info, Some((naga::ShaderStage::Compute, "main")), &naga::back::PipelineConstants::default())
        .unwrap_or_else(|e| panic!("{}: the override pass fails: {e}", k.label));
    assert!(module.overrides.is_empty(), "{}: the spiral kernels take no overrides", k.label);
}

/// Every field constant of `l` and its stride appear in `wgsl` as whole words.
fn layout_used(l: &Layout, wgsl: &str, what: &str) {
    let mut names = l.constant_names();
    let prefix = names[0].split('_').next().unwrap().to_string();
    names.push(format!("{prefix}_STRIDE"));
    for name in names {
        let used = wgsl.match_indices(&name).any(|(i, _)| !wgsl[i + name.len()..].starts_with(|c: char| c.is_alphanumeric() || c == '_') && !wgsl[..i].ends_with(|c: char| c.is_alphanumeric() || c == '_'));
        assert!(used, "{what}: layout field {name} is declared in Rust but not used by the kernel");
    }
}

#[test]
fn every_spiral_kernel_specialisation_validates_and_uses_its_layouts() {
    for f64_ in [false, true] {
        for (n, q) in [(2, 3), (8, 12), (10, 12), (40, 24)] {
            compile(&gpu::impact_kernel(f64_, n, q));
        }
        for n in [3, 33, 129] {
            compile(&gpu::static_kernel(f64_, n, 24));
        }
    }
    // Each kernel is the shared file followed by its own.
    let (imp, sta) = (format!("{}{}", gpu::COMMON_WGSL, gpu::IMPACT_WGSL), format!("{}{}", gpu::COMMON_WGSL, gpu::STATIC_WGSL));
    layout_used(&gpu::impact_record_layout(8, 12), &imp, "impact record");
    layout_used(&gpu::impact_output_layout(), &imp, "impact output");
    layout_used(&gpu::static_record_layout(33, 24), &sta, "static record");
    layout_used(&gpu::static_output_layout(), &sta, "static output");
    layout_used(&gpu::impact_slot_layout(8), &imp, "impact slot");
    layout_used(&gpu::static_slot_layout(), &sta, "static slot");
    layout_used(&gpu::state_layout(10), &imp, "impact state");
    layout_used(&gpu::state_layout(10), &sta, "static state");
    // Offsets into the records come from the layouts: every index into rec / outv names a
    // layout constant.
    for (name, text) in [("common.wgsl", gpu::COMMON_WGSL), ("impact.wgsl", gpu::IMPACT_WGSL), ("static.wgsl", gpu::STATIC_WGSL)] {
        for (ln, line) in text.lines().enumerate() {
            let code = line.split("//").next().unwrap();
            if code.trim_start().starts_with("fn rc(") || code.contains("rec[rb + f]") {
                continue;
            }
            for pat in ["rec[", "outv[", "st[", "rc("] {
                for (i, _) in code.match_indices(pat) {
                    let inner = &code[i + pat.len()..];
                    let inner = &inner[..inner.find([']', ')']).unwrap_or(inner.len())];
                    assert!(inner.contains("REC_") || inner.contains("OUT_") || inner.contains("ST_") || inner.contains("SL_"), "{name}:{}: an offset written by hand: {line}", ln + 1);
                }
            }
        }
    }
}

