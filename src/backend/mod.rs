//! Backends evaluate many cases. `cpu` runs the f64/f32 reference on all cores (rayon); `gpu`
//! runs the WGSL kernels through wgpu (robot cases with rk4 and rodas4; FREE geometry).

pub mod cpu;
pub mod gpu;

/// Which backend to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum BackendChoice {
    /// The GPU when an adapter exists and the method runs there, else the CPU.
    Auto,
    /// The CPU reference (rayon).
    Cpu,
    /// The WGSL kernels (robot scenes with method rk4 or rodas4, and FREE scenes).
    Gpu,
}
