//! Physical constants of seed 000, written once for every path.

/// Discharge coefficient of a sharp-edged orifice (seed 000, below eq. 8).
pub const CD: f64 = 0.62;
/// Density of water at 23 degC in kg/m^3 (seed 000, below eq. 8).
pub const RHO_WATER: f64 = 997.45;
/// Inner radius of the actuators in m (seed 000, Table I).
pub const ACTUATOR_RADIUS: f64 = 5e-3;
/// Length of the actuators in m (seed 000, Table I).
pub const ACTUATOR_LENGTH: f64 = 0.300;

/// Valve coefficient from orifice area (seed 000 eq. 8): K = Cd A sqrt(2 / rho).
///
/// Table IV's K1 = 1.64e-6 m^3 Pa^-1/2 s^-1 is an orifice of 5.907e-5 m^2:
/// ```
/// use softsweep::models::robot::constants::{area_from_k, k_from_area, CD, RHO_WATER};
/// let a1 = area_from_k(1.64e-6, CD, RHO_WATER);
/// assert!((a1 - 5.907e-5).abs() < 1e-8);
/// assert!((k_from_area(a1, CD, RHO_WATER) - 1.64e-6).abs() < 1e-18);
/// ```
pub fn k_from_area(area: f64, cd: f64, rho: f64) -> f64 {
    cd * area * (2.0 / rho).sqrt()
}

/// Orifice area from valve coefficient (inverse of eq. 8).
pub fn area_from_k(k: f64, cd: f64, rho: f64) -> f64 {
    k / (cd * (2.0 / rho).sqrt())
}

pub use crate::scene::units::PRESSURE_UNITS;
