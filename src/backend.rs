//! Where cases run: the CPU reference (all cores, rayon) or a model's GPU kernels. The choice
//! (`--backend cpu|gpu|auto`, with the precision and what the scene's model supports) is made
//! here, once, for every command.

use crate::error::Error;
use crate::gpu::GpuContext;
use crate::model::{Eval, Precision};

/// Which backend to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum BackendChoice {
    /// The GPU when an adapter exists and the scene runs there, else the CPU.
    Auto,
    /// The CPU reference (rayon).
    Cpu,
    /// The model's WGSL kernels.
    Gpu,
}

/// Cases per chunk on the CPU unless `--chunk` says otherwise.
pub const DEFAULT_CHUNK: usize = 65_536;
/// Cases per chunk on the GPU (its time slices wait for the slowest case of a batch, so it
/// wants large batches).
pub const DEFAULT_GPU_CHUNK: usize = 262_144;

/// The chosen backend.
pub struct Backend {
    /// The GPU context, when the cases run there.
    pub gpu: Option<GpuContext>,
    /// Precision.
    pub precision: Precision,
    /// What `auto` chose and why (for the command to print).
    pub note: Option<String>,
}

impl Backend {
    /// The CPU in `precision`.
    pub fn cpu(precision: Precision) -> Backend {
        Backend { gpu: None, precision, note: None }
    }

    /// Choose: `support` says whether the scene can run on the GPU (Err: why not).
    pub fn select(choice: BackendChoice, precision: Precision, support: Result<(), String>) -> Result<Backend, Error> {
        let f64_ = precision == Precision::F64;
        match choice {
            BackendChoice::Cpu => Ok(Backend::cpu(precision)),
            BackendChoice::Gpu => {
                support.map_err(|why| Error::Unsupported(format!("--backend gpu: {why}; use --backend cpu")))?;
                let ctx = GpuContext::new()?;
                if f64_ && !ctx.f64 {
                    return Err(Error::Unsupported(format!("--backend gpu: adapter {} has no f64 shaders; use --precision f32", ctx.adapter)));
                }
                Ok(Backend { gpu: Some(ctx), precision, note: None })
            }
            BackendChoice::Auto => {
                let (gpu, note) = match support {
                    Err(why) => (None, format!("backend auto -> cpu ({why})")),
                    Ok(()) => match GpuContext::new() {
                        Ok(c) if f64_ && !c.f64 => (None, format!("backend auto -> cpu (adapter {} has no f64 shaders)", c.adapter)),
                        Ok(c) => {
                            let n = format!("backend auto -> gpu ({})", c.adapter);
                            (Some(c), n)
                        }
                        Err(_) => (None, "backend auto -> cpu (no usable GPU adapter)".to_string()),
                    },
                };
                Ok(Backend { gpu, precision, note: Some(note) })
            }
        }
    }

    /// The evaluation context, reporting progress to `progress`.
    pub fn eval<'a>(&'a self, progress: &'a (dyn Fn(usize) + Sync)) -> Eval<'a> {
        Eval { precision: self.precision, gpu: self.gpu.as_ref(), progress }
    }

    /// "cpu" or "gpu".
    pub fn name(&self) -> &'static str {
        if self.gpu.is_some() {
            "gpu"
        } else {
            "cpu"
        }
    }

    /// The backend as the run identity records it: `cpu` or `gpu:<adapter>`.
    pub fn id(&self) -> String {
        match &self.gpu {
            Some(g) => format!("gpu:{}", g.adapter),
            None => "cpu".into(),
        }
    }

    /// The device: the adapter's name, or the CPU's model name.
    pub fn device(&self) -> String {
        self.gpu.as_ref().map(|g| g.adapter.clone()).unwrap_or_else(cpu_name)
    }

    /// Cases per chunk unless the run says otherwise.
    pub fn default_chunk(&self) -> usize {
        if self.gpu.is_some() {
            DEFAULT_GPU_CHUNK
        } else {
            DEFAULT_CHUNK
        }
    }

    /// GPU time of the dispatches so far (timestamp queries), where measured.
    pub fn kernel_seconds(&self) -> Option<f64> {
        self.gpu.as_ref().and_then(|g| g.kernel_seconds())
    }

    /// Wall time spent building GPU pipelines so far; None on the CPU.
    pub fn pipeline_seconds(&self) -> Option<f64> {
        self.gpu.as_ref().map(|g| g.pipeline_seconds())
    }
}

/// The CPU's model name (from /proc/cpuinfo where present).
pub fn cpu_name() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| s.lines().find(|l| l.starts_with("model name")).map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string()))
        .unwrap_or_else(|| std::env::consts::ARCH.to_string())
}
