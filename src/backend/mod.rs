//! Backends evaluate many cases. `cpu` runs the f64/f32 reference on all cores (rayon); the
//! WGSL backend (issue 3) will sit beside it behind the same interface.

pub mod cpu;
pub mod gpu;

/// Which backend to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum BackendChoice {
    /// A GPU adapter when one exists, else the CPU.
    Auto,
    /// The CPU reference (rayon).
    Cpu,
    /// The WGSL kernels (not built yet).
    Gpu,
}
