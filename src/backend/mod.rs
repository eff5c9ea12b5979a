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

/// Evaluate resolved cases in one batch on the CPU (all threads) or on `gpu` (RODAS4, DOPRI5
/// or RK4 as the cases say).
pub fn evaluate_cases(
    cases: &[crate::scene::Case],
    precision: crate::sim::Precision,
    gpu: Option<&gpu::GpuContext>,
) -> Result<Vec<crate::sim::Outcome>, crate::error::Error> {
    let backend = if gpu.is_some() { "gpu" } else { "cpu" };
    crate::bench::evaluate(cases, precision, backend, gpu).map(|r| r.0)
}

/// Evaluate the cases of `scene` at flat indices `idx` in one batch on the CPU (all threads)
/// or on `gpu`; a case whose swept values fail validation gets an `invalid` outcome.
pub fn evaluate_indices(
    scene: &crate::scene::Scene,
    idx: &[usize],
    precision: crate::sim::Precision,
    gpu: Option<&gpu::GpuContext>,
) -> Result<Vec<crate::sim::Outcome>, crate::error::Error> {
    let mut out: Vec<Option<crate::sim::Outcome>> = vec![None; idx.len()];
    let mut cases = vec![];
    let mut at = vec![];
    for (j, &i) in idx.iter().enumerate() {
        let p = scene.params(i);
        match p.validate() {
            Err((k, m)) => out[j] = Some(crate::sim::Outcome::invalid(p.n(), format!("{k}: {m}"))),
            Ok(()) => {
                cases.push(p.resolve());
                at.push(j);
            }
        }
    }
    let r = evaluate_cases(&cases, precision, gpu)?;
    for (j, o) in at.into_iter().zip(r) {
        out[j] = Some(o);
    }
    Ok(out.into_iter().map(|o| o.expect("every index evaluated")).collect())
}
