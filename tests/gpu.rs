//! GPU adapter discovery. Skips only when no adapter exists and SOFTSWEEP_REQUIRE_GPU is unset
//! (CI sets it to 1 and installs Mesa's lavapipe).

mod common;
use softsweep::gpu::list_adapters;

use common::{gpu_context as context, require_gpu};

#[test]
fn an_adapter_is_found_with_sane_limits() {
    let a = list_adapters();
    if a.is_empty() {
        assert!(!require_gpu(), "SOFTSWEEP_REQUIRE_GPU=1 but wgpu found no adapter (install mesa-vulkan-drivers libvulkan1)");
        eprintln!("SKIP: no GPU adapter and SOFTSWEEP_REQUIRE_GPU is unset");
        return;
    }
    for d in &a {
        assert!(!d.name.is_empty());
        assert!(d.max_storage_binding >= 1 << 20, "{d:?}");
        assert!(d.max_workgroups_per_dim >= 1024, "{d:?}");
    }
    if require_gpu() {
        // CI's lavapipe (and Vulkan on NVIDIA) expose f64; the f64 kernels will need it.
        assert!(a.iter().any(|d| d.shader_f64), "no adapter with SHADER_F64: {a:?}");
    }
}

#[test]
fn devices_command_lists_adapters() {
    let r = std::process::Command::new(env!("CARGO_BIN_EXE_softsweep")).args(["devices", "--json"]).output().unwrap();
    assert!(r.status.success());
    let v: serde_json::Value = serde_json::from_slice(&r.stdout).unwrap();
    let n = v.as_array().unwrap().len();
    if require_gpu() {
        assert!(n >= 1);
    }
}

mod rhs {
    use softsweep::ode::OdeSystem;
    use softsweep::models::robot::{FlowLaw, Robot, RobotParams};

    fn params(flow: FlowLaw) -> RobotParams {
        RobotParams { flow, ..super::common::paper() }
    }

    /// The WGSL right-hand side matches the CPU reference in the same precision: f32 to a few
    /// ulps of the largest rate, f64 to 1e-13 relative.
    #[test]
    fn wgsl_rhs_matches_the_cpu_reference() {
        let Some(ctx) = super::context() else { return };
        // 1,000 states over and beyond the visited range, including equilibrium (dP = 0).
        let mut states = vec![];
        let mut s: u64 = 12345;
        for _ in 0..1000 {
            for _ in 0..3 {
                s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                states.push(-0.05 + 0.6 * ((s >> 11) as f64 / (1u64 << 53) as f64));
            }
        }
        for flow in [FlowLaw::Sqrt, FlowLaw::Piecewise { p_t: 500.0 }, FlowLaw::Smooth { p_t: 500.0 }] {
            let p = params(flow);
            let span = p.input.spans()[0];
            let r64 = Robot::<f64, 3>::new(&p).on(&span);
            let r32 = Robot::<f32, 3>::new(&p).on(&span);
            let (gp, order, law) = r64.gpu_params();
            let g32 = softsweep::models::robot::gpu::robot_rhs(&ctx, &gp, 3, order, law, &states, false).unwrap();
            let mut scale = 0.0f64;
            let mut worst32 = 0.0f64;
            let cpu64: Vec<f64> = states.chunks(3).flat_map(|x| r64.rhs(0.0, &[x[0], x[1], x[2]])).collect();
            for (k, x) in states.chunks(3).enumerate() {
                let y32 = r32.rhs(0.0, &[x[0] as f32, x[1] as f32, x[2] as f32]);
                for i in 0..3 {
                    scale = scale.max(cpu64[3 * k + i].abs());
                    worst32 = worst32.max((g32[3 * k + i] - y32[i] as f64).abs());
                }
            }
            assert!(worst32 <= 1e-5 * scale, "{flow:?}: GPU f32 vs CPU f32 {worst32:e} (scale {scale:e})");
            if ctx.f64 {
                let g64 = softsweep::models::robot::gpu::robot_rhs(&ctx, &gp, 3, order, law, &states, true).unwrap();
                let worst = g64.iter().zip(&cpu64).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
                assert!(worst <= 1e-13 * scale, "{flow:?}: GPU f64 vs CPU f64 {worst:e}");
            }
        }
    }
}

mod rk4_cases {
    use softsweep::ode::Method;
    use softsweep::models::robot::{FlowLaw, WaveKind, Waveform};
    use softsweep::models::robot::Case;
    use softsweep::model::Precision;
    use softsweep::models::robot::sim::{run_case};

    /// Random cases over wide ranges (K over 4 decades, 20 kPa - 1 MPa, 0.2 - 5 s, square and
    /// trapezoid, sqrt and laminar laws), fixed cycles and steady-state mode.
    fn cases() -> Vec<Case> {
        let mut s: u64 = 7;
        let mut rnd = || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut out = vec![];
        for k in 0..64 {
            let mut p = super::common::paper();
            p.k[1] = 10f64.powf(-9.5 + 4.0 * rnd());
            p.k[2] = 10f64.powf(-9.5 + 4.0 * rnd());
            let amp = 2e4 * 50f64.powf(rnd());
            let period = 0.2 * 25f64.powf(rnd());
            p.input = if k % 2 == 0 {
                Waveform { kind: WaveKind::Square, low: 0.0, high: amp, period, duty: 0.5, rise: 0.0 }
            } else {
                Waveform { kind: WaveKind::Trapezoid, low: 0.0, high: amp, period, duty: 0.5, rise: 0.05 * period }
            };
            p.flow = if k % 4 == 1 { FlowLaw::Piecewise { p_t: 200.0 } } else { FlowLaw::Sqrt };
            // 3,000 steps a cycle: most cases need more steps than one dispatch takes, so the
            // time slicing is exercised.
            let mut solver = super::common::solver(Method::Rk4 { dt: period / 3000.0 });
            solver.accelerate = false;
            solver.max_cycles = 12;
            solver.steady_tol = 1e-8;
            solver.cycles = if k % 3 == 0 { Some(3) } else { None };
            out.push(Case { robot: p, events: super::common::events(3), solver });
        }
        out
    }

    #[test]
    fn a_long_case_runs_to_the_end_across_dispatches() {
        let Some(ctx) = super::context() else { return };
        // 3 cycles of 8,000 steps: more than lavapipe lets one invocation run, and 12 dispatches.
        let mut c = cases().remove(0);
        c.solver.method = Method::Rk4 { dt: c.robot.input.period / 8000.0 };
        c.solver.cycles = Some(3);
        let cpu = run_case(&c.robot, &c.events, &c.solver, Precision::F64);
        let g = softsweep::models::robot::gpu::run_rk4(&ctx, std::slice::from_ref(&c), true).unwrap();
        assert_eq!(g[0].stats.steps, cpu.stats.steps);
        assert_eq!(g[0].status, cpu.status);
        assert!((g[0].j_vol - cpu.j_vol).abs() < 1e-12, "{} vs {}", g[0].j_vol, cpu.j_vol);
    }

    #[test]
    fn gpu_rk4_cases_match_the_cpu_reference() {
        let Some(ctx) = super::context() else { return };
        let cs = cases();
        // Batches must share the input shape: square and trapezoid separately, and the law kind.
        for (shape, law) in [(WaveKind::Square, false), (WaveKind::Square, true), (WaveKind::Trapezoid, false), (WaveKind::Trapezoid, true)] {
            let batch: Vec<Case> = cs.iter().filter(|c| c.robot.input.kind == shape && matches!(c.robot.flow, FlowLaw::Piecewise { .. }) == law).cloned().collect();
            if batch.is_empty() {
                continue;
            }
            for f64_ in [true, false] {
                if f64_ && !ctx.f64 {
                    continue;
                }
                let gpu = softsweep::models::robot::gpu::run_rk4(&ctx, &batch, f64_).unwrap();
                for (c, g) in batch.iter().zip(&gpu) {
                    let cpu = run_case(&c.robot, &c.events, &c.solver, if f64_ { Precision::F64 } else { Precision::F32 });
                    assert_eq!(g.status, cpu.status, "{:?} {}: {} vs {}", shape, f64_, g.message, cpu.message);
                    assert_eq!(g.cycles, cpu.cycles);
                    assert_eq!(g.stats.steps, cpu.stats.steps);
                    let (tj, tt) = if f64_ { (1e-12, 1e-10) } else { (1e-4, 1e-4) };
                    if g.j_vol.is_finite() || cpu.j_vol.is_finite() {
                        assert!((g.j_vol - cpu.j_vol).abs() <= tj, "{shape:?} f64={f64_}: J gpu {} cpu {}", g.j_vol, cpu.j_vol);
                    }
                    for (a, b) in [(g.t_b, cpu.t_b), (g.t_c, cpu.t_c), (g.t_e, cpu.t_e), (g.t_f, cpu.t_f)] {
                        assert_eq!(a.is_some(), b.is_some(), "event presence differs");
                        if let (Some(a), Some(b)) = (a, b) {
                            assert!((a - b).abs() <= tt, "{shape:?} f64={f64_}: event {a} vs {b}");
                        }
                    }
                }
            }
        }
    }
}

mod cli {
    use std::process::Command;

    fn bin() -> &'static str {
        env!("CARGO_BIN_EXE_softsweep")
    }

    /// results.csv's (j_vol, status) of `scene` run with `--backend b`, and the summary.
    fn run(dir: &std::path::Path, scene: &std::path::Path, b: &str, extra: &[&str]) -> (Vec<(f64, String)>, serde_json::Value) {
        let out = dir.join(format!("{b}-{}", extra.join("")));
        let mut args = vec!["run", scene.to_str().unwrap(), "--backend", b, "-q", "--out", out.to_str().unwrap()];
        args.extend(extra);
        let r = Command::new(bin()).args(&args).output().unwrap();
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
        assert_eq!(s["backend"], b);
        let mut rd = csv::Reader::from_path(out.join("results.csv")).unwrap();
        let h = rd.headers().unwrap().clone();
        let (j, st) = (h.iter().position(|c| c == "j_vol").unwrap(), h.iter().position(|c| c == "status").unwrap());
        (rd.records().map(|r| { let r = r.unwrap(); (r[j].parse::<f64>().unwrap(), r[st].to_string()) }).collect(), s)
    }

    #[test]
    fn backend_gpu_runs_rk4_and_rodas4_scenes_like_the_cpu_and_refuses_other_methods() {
        if super::context().is_none() {
            return;
        }
        let dir = tempfile::tempdir().unwrap();
        let rk4 = dir.path().join("rk4.toml");
        let text = super::common::small_scene("rk4", "").replace("[solver]\nrtol = 1e-7", "[solver]\nmethod = \"rk4\"\ndt = 2e-4\naccelerate = false");
        std::fs::write(&rk4, text).unwrap();
        let rodas = dir.path().join("rodas.toml");
        std::fs::write(&rodas, super::common::small_scene("rodas", "")).unwrap();
        for (scene, tol) in [(&rk4, 1e-12), (&rodas, 1e-9)] {
            let (cpu, _) = run(dir.path(), scene, "cpu", &[]);
            let (gpu, s) = run(dir.path(), scene, "gpu", &[]);
            assert!(s["device"].as_str().is_some_and(|d| !d.is_empty()));
            assert_eq!(cpu.len(), 6);
            for (c, g) in cpu.iter().zip(&gpu) {
                assert_eq!(c.1, g.1);
                assert!((c.0 - g.0).abs() < tol, "{}: cpu {} gpu {}", scene.display(), c.0, g.0);
            }
            // f32 on the GPU: same statuses here, J to 1e-3 relative.
            let (g32, s32) = run(dir.path(), scene, "gpu", &["--precision", "f32"]);
            assert_eq!(s32["precision"], "f32");
            for (c, g) in cpu.iter().zip(&g32) {
                assert_eq!(c.1, g.1);
                assert!((c.0 - g.0).abs() <= 1e-6f64.max(1e-3 * c.0.abs()), "f32: cpu {} gpu {}", c.0, g.0);
            }
        }
        // rodas3 does not run on the GPU: a clear error, nothing written.
        let out = dir.path().join("refused");
        let r = Command::new(bin()).args(["run", "--backend", "gpu", "--method", "rodas3", "-q", "--out", out.to_str().unwrap()]).output().unwrap();
        assert_eq!(r.status.code(), Some(2));
        assert!(String::from_utf8_lossy(&r.stderr).contains("does not run on the GPU"), "{}", String::from_utf8_lossy(&r.stderr));
        assert!(!out.exists());
    }

}

#[test]
fn a_lost_device_is_an_error_not_a_panic() {
    let Some(ctx) = context() else { return };
    ctx.destroy();
    let mut c = common::default_scene().params(0).resolve();
    c.solver.cycles = Some(1);
    let e = softsweep::models::robot::gpu::run_rodas4(&ctx, std::slice::from_ref(&c), false).unwrap_err();
    assert!(e.to_string().contains("lost") || e.to_string().contains("destroyed"), "{e}");
    let fs = softsweep::sweep::Sweep::<softsweep::models::free::FreeModel>::parse(include_str!("../sweeps/paper-free.toml"), "p", "p").unwrap();
    assert!(fs.evaluate_with(&[0, 1], softsweep::model::Precision::F32, Some(&ctx)).is_err());
}

#[test]
fn default_scene_on_the_gpu_finds_the_cpu_optimum() {
    if context().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let mut best = vec![];
    for b in ["cpu", "gpu"] {
        let out = dir.path().join(b);
        let r = std::process::Command::new(env!("CARGO_BIN_EXE_softsweep")).args(["run", "--backend", b, "-q", "--out", out.to_str().unwrap()]).output().unwrap();
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
        assert_eq!(s["backend"], b);
        best.push(s);
    }
    assert_eq!(best[0]["best"]["case"], best[1]["best"]["case"], "optimum: cpu {} gpu {}", best[0]["best"], best[1]["best"]);
    let (a, b) = (best[0]["best"]["j_vol"].as_f64().unwrap(), best[1]["best"]["j_vol"].as_f64().unwrap());
    assert!((a - b).abs() < 1e-9, "{a} vs {b}");
    assert_eq!(best[0]["status_counts"], best[1]["status_counts"]);
}

#[test]
fn dispatches_are_timed_where_the_adapter_has_timestamps() {
    let Some(ctx) = context() else { return };
    assert_eq!(ctx.kernel_seconds().unwrap_or(0.0), 0.0);
    let fs = softsweep::sweep::Sweep::<softsweep::models::free::FreeModel>::parse(include_str!("../sweeps/paper-free.toml"), "p", "p").unwrap();
    let idx: Vec<usize> = (0..100_000).collect();
    fs.evaluate_with(&idx, softsweep::model::Precision::F32, Some(&ctx)).unwrap();
    match ctx.kernel_seconds() {
        Some(k) => assert!(k > 0.0 && k < 60.0, "{k}"),
        None => eprintln!("adapter {} has no TIMESTAMP_QUERY: no kernel time", ctx.adapter),
    }
}

#[test]
fn pipelines_are_compiled_once_per_specialisation() {
    let Some(ctx) = context() else { return };
    let mut c = common::default_scene().params(0).resolve();
    c.solver.cycles = Some(1);
    let cases = vec![c.clone(), c.clone()];
    assert_eq!(ctx.pipelines_compiled(), 0);
    let a = softsweep::models::robot::gpu::run_rodas4(&ctx, &cases, false).unwrap();
    // The kernel, the running-flags pass for its state layout, and once per context the
    // double-f32 check the kernel relies on (f32, sqrt law).
    assert_eq!(ctx.pipelines_compiled(), 3);
    // Another batch of the same shape reuses the pipelines (and the check's result).
    let b = softsweep::models::robot::gpu::run_rodas4(&ctx, &cases[..1], false).unwrap();
    assert_eq!(ctx.pipelines_compiled(), 3);
    assert_eq!(a[0].j_vol, b[0].j_vol);
    let mut d = c.clone();
    d.solver.method = softsweep::ode::Method::Dopri5 { rtol: 1e-6, atol: 1e-8 };
    softsweep::models::robot::gpu::run_dopri5(&ctx, &[d], false).unwrap();
    assert_eq!(ctx.pipelines_compiled(), 4, "another METHOD override is another pipeline (same state layout, same flags pass)");
}

/// The double-f32 arithmetic of the f32 pure-law kernels (shaders/ds.wgsl) is error-free on
/// this adapter: TwoSum and Dekker's product exact on every input, pair sums and products
/// within 2^-40 of f64.
#[test]
fn double_f32_is_error_free_on_the_adapter() {
    let Some(ctx) = context() else { return };
    let inputs = softsweep::gpu::ds::check_inputs();
    let c = softsweep::gpu::ds::check(&ctx, &inputs).unwrap();
    assert_eq!(c.items, inputs.len());
    assert!(c.ok(), "{}: {c:?}", ctx.adapter);
}
