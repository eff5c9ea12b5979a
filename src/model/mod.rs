//! The serial robot model (seed 000): N accumulators (FREE actuators) filled one after another
//! through orifice valves from one pressure source.
//!
//! Seed 000 eq. 1 / 21, generalised to N segments, with x_i = V_i - 1 as the state:
//!
//! dx_i/dt = (q_i - q_{i+1}) / Vref_i,  q_i = K_i phi(P_{i-1} - P_i),  P_0 = u(t),  q_{N+1} = 0,
//!
//! where phi(dP) = sgn(dP) sqrt(|dP|) is the orifice law (eq. 7), K_i = Cd A_i sqrt(2/rho)
//! (eq. 8) and P_i(x) = sum_n c_n x^n is the accumulator polynomial (eq. 3-4).
//! Internally pressures are scaled by a reference pressure `p_ref` (the input's largest level)
//! so that f32 keeps its digits; flows stay in m^3/s.

pub mod constants;
pub mod free;
pub mod input;
pub mod locomotion;
pub mod robot;

pub use input::{Piece, Waveform, WaveKind, Window};
pub use robot::{FlowLaw, Robot, RobotParams};
