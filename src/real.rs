//! Scalar abstraction: the CPU reference is generic over `f32` and `f64`, so that a GPU
//! mismatch can be split into rounding (compare against the CPU in the same precision)
//! and a bug (compare against the CPU in f64).

use std::fmt::{Debug, Display};

/// A floating-point scalar the model and the integrators run on.
pub trait Real:
    num_traits::Float + Debug + Display + Default + Send + Sync + 'static + std::ops::AddAssign
    + std::ops::SubAssign + std::ops::MulAssign
{
    /// Unit roundoff of the type (2^-53 for f64, 2^-24 for f32).
    const UNIT_ROUNDOFF: f64;
    /// Name used in outputs (`"f64"` / `"f32"`).
    const NAME: &'static str;
    /// Convert an f64 constant (rounding to nearest).
    fn c(x: f64) -> Self;
    /// Widen to f64.
    fn f64(self) -> f64;
}

impl Real for f64 {
    const UNIT_ROUNDOFF: f64 = 1.1102230246251565e-16;
    const NAME: &'static str = "f64";
    #[inline(always)]
    fn c(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn f64(self) -> f64 {
        self
    }
}

impl Real for f32 {
    const UNIT_ROUNDOFF: f64 = 5.960464477539063e-8;
    const NAME: &'static str = "f32";
    #[inline(always)]
    fn c(x: f64) -> Self {
        x as f32
    }
    #[inline(always)]
    fn f64(self) -> f64 {
        self as f64
    }
}
