//! The one scalar trait: `f32` on the microcontroller, `f64` on the host.

use nalgebra::RealField;

/// A floating-point scalar the controller and the model compute in.
///
/// Blanket over `f32` and `f64` (in the manner of Clarabel's `FloatT`); the transcendental
/// functions come from [`RealField`], backed by `libm` without `std`.
pub trait Real: RealField + Copy {
    /// Converts an `f64` literal or parameter (rounding to nearest for `f32`).
    fn lit(x: f64) -> Self;
    /// Widens to `f64` (exact for both implementations).
    fn to_f64(self) -> f64;
}

impl Real for f32 {
    #[inline(always)]
    fn lit(x: f64) -> Self {
        x as f32
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
}

impl Real for f64 {
    #[inline(always)]
    fn lit(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self
    }
}
