//! Backends evaluate many cases. `cpu` runs the f64/f32 reference on all cores (rayon); `gpu`
//! runs the WGSL kernels through wgpu (fixed-step RK4 so far; the adaptive kernels are issue 3).

pub mod cpu;
pub mod gpu;

/// Which backend to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum BackendChoice {
    /// The GPU when an adapter exists and the method runs there, else the CPU.
    Auto,
    /// The CPU reference (rayon).
    Cpu,
    /// The WGSL kernels (scenes with method rk4 so far).
    Gpu,
}
