#![allow(dead_code)]
use softsweep::method::Method;
use softsweep::model::{FlowLaw, RobotParams, WaveKind, Waveform};
use softsweep::sim::{EventSpec, SolverSettings};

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
    EventSpec { contact: 1.12, anchor: 1.30, front: 0, extender: 1.min(n - 1), rear: n - 1, weights: [1.0; 3] }
}

pub fn solver(method: Method) -> SolverSettings {
    SolverSettings { method, cycles: None, steady_tol: 1e-10, min_cycles: 2, max_cycles: 200, max_steps: 50_000_000, accelerate: true }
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
