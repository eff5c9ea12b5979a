//! GPU adapter discovery. Skips only when no adapter exists and SOFTSWEEP_REQUIRE_GPU is unset
//! (CI sets it to 1 and installs Mesa's lavapipe).

mod common;
use softsweep::backend::gpu::list_adapters;

fn require_gpu() -> bool {
    std::env::var("SOFTSWEEP_REQUIRE_GPU").map(|v| v == "1").unwrap_or(false)
}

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
    use softsweep::backend::gpu::GpuContext;
    use softsweep::method::OdeSystem;
    use softsweep::model::{FlowLaw, Robot, RobotParams};

    fn params(flow: FlowLaw) -> RobotParams {
        RobotParams { flow, ..super::common::paper() }
    }

    /// The WGSL right-hand side matches the CPU reference in the same precision: f32 to a few
    /// ulps of the largest rate, f64 to 1e-13 relative.
    #[test]
    fn wgsl_rhs_matches_the_cpu_reference() {
        let ctx = match GpuContext::new() {
            Ok(c) => c,
            Err(e) => {
                assert!(!super::require_gpu(), "SOFTSWEEP_REQUIRE_GPU=1 but: {e}");
                eprintln!("SKIP: {e}");
                return;
            }
        };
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
            let g32 = ctx.robot_rhs(&gp, 3, order, law, &states, false).unwrap();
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
                let g64 = ctx.robot_rhs(&gp, 3, order, law, &states, true).unwrap();
                let worst = g64.iter().zip(&cpu64).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
                assert!(worst <= 1e-13 * scale, "{flow:?}: GPU f64 vs CPU f64 {worst:e}");
            }
        }
    }
}
