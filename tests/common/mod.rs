#![allow(dead_code)]
use softsweep::ode::Method;
use softsweep::models::robot::{FlowLaw, RobotParams, WaveKind, Waveform};
use softsweep::models::robot::sim::{EventSpec, SolverSettings, Start};

pub const VREF: f64 = std::f64::consts::PI * 0.005 * 0.005 * 0.3;

/// Table III accumulators (coefficients in Pa), Table IV valves, 0/83 kPa square wave, 2 s.
pub fn paper() -> RobotParams {
    RobotParams {
        k: vec![1.64e-6, 3.05e-7, 4.3e-8],
        vref: vec![VREF; 3],
        coeffs: vec![
            vec![1.60e5, 5.92e5, -11.14e5, 7.18e5],
            vec![0.44e5, 6.64e5, -8.79e5, 4.28e5],
            vec![-0.28e5, 10.61e5, -12.39e5, 5.06e5],
        ],
        flow: FlowLaw::Sqrt,
        input: Waveform { kind: WaveKind::Square, low: 0.0, high: 83e3, period: 2.0, duty: 0.5, rise: 0.0 },
    }
}

pub fn events(n: usize) -> EventSpec {
    EventSpec { contact: 1.12, anchor: 1.30, front: 0, extender: 1.min(n - 1), rear: n - 1, weights: [1.0; 3], locomotion: None }
}

pub fn solver(method: Method) -> SolverSettings {
    // The reference runs of the tests: from rest, at least 2 cycles (the scene default is the
    // drained start with 1; tests/start.rs compares the two).
    SolverSettings { method, cycles: None, steady_tol: 1e-10, min_cycles: 2, max_cycles: 200, max_steps: 50_000_000, accelerate: true, start: Start::Rest, warp: 0.0 }
}

pub fn rodas(rtol: f64) -> Method {
    Method::Rodas3 { rtol, atol: rtol * 1e-2 }
}
pub fn dopri(rtol: f64) -> Method {
    Method::Dopri5 { rtol, atol: rtol * 1e-2 }
}

/// Path of the built binary.
pub fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_softsweep")
}

/// The robot and input part of the small test scenes (Table III accumulators, 0/83 kPa square
/// wave); test files append their own name, solver, sweep and output sections with `scene()`.
pub const ROBOT: &str = r#"[[accumulators]]
unit = "100kPa"
coefficients = [1.60, 5.92, -11.14, 7.18]
[[accumulators]]
unit = "100kPa"
coefficients = [0.44, 6.64, -8.79, 4.28]
[[accumulators]]
unit = "100kPa"
coefficients = [-0.28, 10.61, -12.39, 5.06]
[[valves]]
k = 1.64e-6
[[valves]]
area = 1.1e-5
[[valves]]
area = 1.5e-6
[input]
waveform = "square"
unit = "kPa"
amplitude = 83.0
period = 2.0
"#;

/// Solver and a 2 x 3 sweep over valve areas shared by the small test scenes.
pub const SWEEP_2X3: &str = r#"[solver]
rtol = 1e-7
[[sweep.axes]]
key = "valves.area2"
values = [1.0e-5, 1.2e-5]
[[sweep.axes]]
key = "valves.area3"
start = 1e-6
stop = 3e-6
step = 1e-6
"#;

/// The small 2 x 3 test scene, followed by `extra` (more tables).
pub fn small_scene(name: &str, extra: &str) -> String {
    scene(name, &format!("{SWEEP_2X3}{extra}"))
}

/// A scene text: `name = "<name>"`, the shared robot, then `rest`.
pub fn scene(name: &str, rest: &str) -> String {
    format!("name = \"{name}\"\n{ROBOT}{rest}")
}

/// Whether CI demands a GPU (SOFTSWEEP_REQUIRE_GPU=1).
pub fn require_gpu() -> bool {
    std::env::var("SOFTSWEEP_REQUIRE_GPU").map(|v| v == "1").unwrap_or(false)
}

/// The GPU context, or None (skip, said on stderr) when there is no adapter and
/// SOFTSWEEP_REQUIRE_GPU is unset.
pub fn gpu_context() -> Option<softsweep::gpu::GpuContext> {
    match softsweep::gpu::GpuContext::new() {
        Ok(c) => Some(c),
        Err(e) => {
            assert!(!require_gpu(), "SOFTSWEEP_REQUIRE_GPU=1 but: {e}");
            eprintln!("SKIP: {e}");
            None
        }
    }
}

/// The GPU context where it runs f64 shaders, else None (skip, said on stderr).
pub fn gpu_f64_context() -> Option<softsweep::gpu::GpuContext> {
    let ctx = gpu_context()?;
    if !ctx.f64 {
        eprintln!("SKIP: adapter {} has no f64", ctx.adapter);
        return None;
    }
    Some(ctx)
}

/// Deterministic pseudo-random numbers in [0, 1) (splitmix64), for generated test cases.
pub struct Rng(pub u64);
impl Rng {
    pub fn next(&mut self) -> f64 {
        let mut g = softsweep::studies::robust::SplitMix(self.0);
        let x = g.next_f64();
        self.0 = g.0;
        x
    }
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

/// A robot scene.
pub type Scene = softsweep::sweep::Sweep<softsweep::models::robot::RobotModel>;

/// The embedded default scene (the paper's valve sweep).
pub fn default_scene() -> Scene {
    Scene::load(None, "tests").expect("the embedded default scene is valid")
}

/// The CPU backend in `p`.
pub fn cpu(p: softsweep::model::Precision) -> softsweep::backend::Backend {
    softsweep::backend::Backend::cpu(p)
}

/// The GPU backend in `p` on `ctx`'s adapter (a context of its own).
pub fn gpu(p: softsweep::model::Precision) -> softsweep::backend::Backend {
    softsweep::backend::Backend { gpu: Some(softsweep::gpu::GpuContext::new().expect("a GPU adapter")), precision: p, note: None }
}
