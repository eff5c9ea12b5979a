//! The GPU layer, shared by every model's kernels and knowing none of them: the wgpu context
//! (created once, reused; faults and device loss as [`GpuError`]s), adapter discovery
//! (`softsweep devices`), kernel specialisation ([`Prelude`]: the Real alias, sizes, float
//! constants and generated code a kernel cannot take as WGSL `override`s; [`Kernel`]: the
//! source with its override constants), buffer layouts declared once in Rust and emitted
//! into the prelude ([`Layout`]), loops with fixed trip counts written out before the driver
//! sees them ([`unroll`]), a pipeline cache (one compilation per specialisation), and
//! two dispatch paths: one pass over a batch ([`GpuContext::run`]) and time-sliced passes
//! over a per-case state ([`GpuContext::run_sliced`]).

mod context;
pub mod ds;
mod layout;
mod pipeline;
pub mod unroll;

pub use context::GpuContext;
pub use layout::Layout;
pub use pipeline::{literal, Kernel, Prelude};

/// What an adapter offers, as `softsweep devices` reports it.
#[derive(Debug, Clone, serde::Serialize)]
pub struct AdapterReport {
    /// Adapter name (e.g. "llvmpipe (LLVM 15.0.6, 256 bits)").
    pub name: String,
    /// Device type (DiscreteGpu, Cpu, ...).
    pub device_type: String,
    /// Graphics backend (Vulkan, Metal, ...).
    pub backend: String,
    /// Driver name and info.
    pub driver: String,
    /// Whether WGSL f64 is available (SHADER_F64).
    pub shader_f64: bool,
    /// Largest storage buffer binding in bytes.
    pub max_storage_binding: u64,
    /// Largest buffer in bytes.
    pub max_buffer: u64,
    /// Workgroups per dispatch dimension.
    pub max_workgroups_per_dim: u32,
    /// Invocations per workgroup.
    pub max_invocations_per_workgroup: u32,
}

/// Enumerate the adapters wgpu finds on the primary backends (Vulkan, Metal, DX12, browser
/// WebGPU), or on those `WGPU_BACKEND` names.
pub fn list_adapters() -> Vec<AdapterReport> {
    let backends = wgpu::Backends::from_env().unwrap_or(wgpu::Backends::PRIMARY);
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
    desc.backends = backends;
    let instance = wgpu::Instance::new(desc);
    let adapters = pollster::block_on(instance.enumerate_adapters(backends));
    adapters
        .iter()
        .map(|a| {
            let info = a.get_info();
            let l = a.limits();
            AdapterReport {
                name: info.name.clone(),
                device_type: format!("{:?}", info.device_type),
                backend: format!("{:?}", info.backend),
                driver: format!("{} {}", info.driver, info.driver_info).trim().to_string(),
                shader_f64: a.features().contains(wgpu::Features::SHADER_F64),
                max_storage_binding: l.max_storage_buffer_binding_size,
                max_buffer: l.max_buffer_size,
                max_workgroups_per_dim: l.max_compute_workgroups_per_dimension,
                max_invocations_per_workgroup: l.max_compute_invocations_per_workgroup,
            }
        })
        .collect()
}

/// GPU failures, as values (never panics).
#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    /// No adapter was found.
    #[error("no GPU adapter found (on Linux without a GPU: apt-get install mesa-vulkan-drivers libvulkan1)")]
    NoAdapter,
    /// f64 was asked for but the adapter lacks SHADER_F64.
    #[error("adapter {0} has no SHADER_F64; use --precision f32")]
    NoF64(String),
    /// Device creation failed.
    #[error("cannot open the GPU device: {0}")]
    Device(String),
    /// Shader or pipeline validation failed.
    #[error("GPU validation error: {0}")]
    Validation(String),
    /// The driver cut a shader loop short (lavapipe bounds every loop to 65,535 iterations);
    /// detected from the step count, never returned as a result.
    #[error("case {case}: the GPU driver stopped the integration early ({steps} steps, {expected} expected); long cases need time-sliced dispatches")]
    Truncated {
        /// Case index in the batch.
        case: usize,
        /// Steps the kernel reports.
        steps: u64,
        /// Steps the completed cycles must have taken.
        expected: u64,
    },
    /// The cases cannot run on the GPU.
    #[error("not supported on the GPU: {0}")]
    Unsupported(String),
    /// Mapping the result buffer failed.
    #[error("GPU readback failed: {0}")]
    Readback(String),
    /// The driver reported an uncaptured error or lost the device (a reset, a watchdog, a
    /// removed GPU); the context cannot be used any more.
    #[error("{0}; no results from this run are used (rerun, or use --backend cpu)")]
    Lost(String),
}


impl From<GpuError> for crate::error::Error {
    fn from(e: GpuError) -> Self {
        crate::error::Error::Unsupported(format!("--backend gpu: {e}"))
    }
}

/// A buffer bound to a one-pass kernel ([`GpuContext::run`]), in binding order.
pub enum Binding<'a> {
    /// A uniform block (Pod bytes).
    Uniform(&'a [u8]),
    /// A read-only storage array of REAL (converted to the kernel's precision).
    Reals(&'a [f64]),
    /// A read-only storage array of u32.
    Words(&'a [u32]),
}

/// Values as the kernel's REAL (f64 or f32) bytes.
pub fn to_bytes(v: &[f64], f64_: bool) -> Vec<u8> {
    if f64_ {
        bytemuck::cast_slice(v).to_vec()
    } else {
        let f: Vec<f32> = v.iter().map(|x| *x as f32).collect();
        bytemuck::cast_slice(&f).to_vec()
    }
}

/// Unit roundoff of the kernel's REAL.
pub fn unit_roundoff(f64_: bool) -> f64 {
    if f64_ {
        f64::EPSILON / 2.0
    } else {
        f32::EPSILON as f64 / 2.0
    }
}
