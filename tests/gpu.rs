//! GPU adapter discovery. Skips only when no adapter exists and SOFTSWEEP_REQUIRE_GPU is unset
//! (CI sets it to 1 and installs Mesa's lavapipe).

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
