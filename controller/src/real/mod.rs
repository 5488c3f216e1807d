//! The one scalar trait: `f32` on the microcontroller, `f64` on the host.
//!
//! The hot path of the control law needs `exp`, `tanh` and `sin_cos`. On a Cortex-M4F `libm`'s
//! `f32` versions compute in software `f64` (docs/PIL.md has their cost), so the `f32`
//! implementation uses the approximations of [`fast::single`] instead, whose error bounds a
//! test checks against `libm`, and [`fast`]'s kernels for its dot products. The `f64`
//! implementation uses [`fast::double`] for `exp` and `tanh` (within a few ulps, vectorisable,
//! no calls: the plant evaluates a thousand Hill factors a step) and `libm` for `sin_cos`.
//!
//! The generic [`dot`], [`axpy`] and [`all_finite`] fix the order of operations every
//! implementation keeps, so that the board computes the host's bits.

pub mod fast;

use nalgebra::RealField;

/// A floating-point scalar the controller and the model compute in.
///
/// Blanket over `f32` and `f64` (in the manner of Clarabel's `FloatT`); the transcendental
/// functions come from [`RealField`], backed by `libm` without `std`.
pub trait Real: RealField + Copy {
    /// `0`, usable in constants (so that large structures can be initialised statically).
    const ZERO: Self;
    /// `1`.
    const ONE: Self;
    /// Converts an `f64` literal or parameter (rounding to nearest for `f32`).
    fn lit(x: f64) -> Self;
    /// Widens to `f64` (exact for both implementations).
    fn to_f64(self) -> f64;
    /// A count or an index `n` as a number (exact below 2²⁴ in `f32`).
    fn count(n: usize) -> Self;
    /// `m · 2⁻⁵³` for `m < 2⁵³`, a number in [0, 1), rounded to nearest once (in `f32` the
    /// same bits as the exact `f64` rounded, without `f64` arithmetic).
    fn of_53_bits(m: u64) -> Self;
    /// `e^x` where the model is built, once: `libm`'s for `f64` (the host's model), the hot
    /// path's [`fast::exp`] for `f32` (a board's, which then links no double-precision `exp`).
    fn model_exp(self) -> Self;
    /// `e^x` for the hot path (see [`fast::exp`] for the `f32` error bound).
    fn fast_exp(self) -> Self;
    /// `tanh x` for the hot path (see [`fast::tanh`]).
    fn fast_tanh(self) -> Self;
    /// `e^{−x²/2}`, Hill's force–length factor of a scaled stretch (see [`fast::gaussian`];
    /// for `f64`, `e^{(−x/2)·x}` with [`fast::exp_f64`]).
    fn fast_gaussian(self) -> Self;
    /// `e^{−z_g²/2}·(1 + tanh r_g)` of each `g`, bit for bit [`Real::fast_gaussian`] and
    /// [`Real::fast_tanh`] element by element; for `f32`, one range test for the block where
    /// every argument is small (see [`fast::hill_block`]).
    #[inline(always)]
    fn hill_block<const G: usize>(z: [Self; G], r: [Self; G]) -> [Self; G] {
        core::array::from_fn(|g| z[g].fast_gaussian() * (Self::one() + r[g].fast_tanh()))
    }
    /// `(sin x, cos x)` for the hot path (see [`fast::sin_cos`]).
    fn fast_sin_cos(self) -> (Self, Self);
    /// `√x`, correctly rounded like `libm`'s (see [`fast::sqrt`]: the FPU's instruction on a
    /// Cortex-M4F, where `libm`'s is integer arithmetic).
    fn fast_sqrt(self) -> Self;
    /// `a·b` over the shorter length in [`dot`]'s order of operations (a hand-written loop
    /// for `f32` on a Cortex-M4F, [`fast::dot`], with the same result bit for bit).
    fn dot(a: &[Self], b: &[Self]) -> Self;
    /// `y += a·x` over the shorter length, element by element (`y_k += a * x_k`; on a
    /// Cortex-M4F for `f32`, [`fast::axpy`], with the same result bit for bit).
    fn axpy(a: Self, x: &[Self], y: &mut [Self]);
    /// Whether every value is finite, as [`all_finite`] (on a Cortex-M4F for `f32`,
    /// [`fast::all_finite`]).
    fn all_finite(values: &[Self]) -> bool;
}

/// `y += a·x`, element by element: the operations of [`Real::axpy`].
#[inline]
pub fn axpy<T: Real>(a: T, x: &[T], y: &mut [T]) {
    for (yk, &xk) in y.iter_mut().zip(x) {
        *yk += a * xk;
    }
}

/// Whether every value is finite: a sum of `v·0`, which is 0 for a finite `v` and NaN
/// otherwise, so no branch a value: the operations of [`Real::all_finite`].
#[inline]
pub fn all_finite<T: Real>(values: &[T]) -> bool {
    let zero = T::zero();
    values.iter().fold(zero, |sum, &v| sum + v * zero) == zero
}

/// `a·b` over the shorter length with four accumulators, so that the additions do not wait on
/// each other: element `k` of each chunk of four into accumulator `k`, the rest into the
/// first, then `(acc₀ + acc₁) + (acc₂ + acc₃)`. Every implementation of [`Real::dot`] keeps
/// this order.
#[inline]
pub fn dot<T: Real>(a: &[T], b: &[T]) -> T {
    let mut acc = [T::zero(); 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        acc[0] += x[0] * y[0];
        acc[1] += x[1] * y[1];
        acc[2] += x[2] * y[2];
        acc[3] += x[3] * y[3];
    }
    for (x, y) in ra.iter().zip(rb) {
        acc[0] += *x * *y;
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3])
}

impl Real for f32 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    #[inline(always)]
    fn lit(x: f64) -> Self {
        x as f32
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
    #[inline(always)]
    fn count(n: usize) -> Self {
        n as f32
    }
    #[inline(always)]
    fn of_53_bits(m: u64) -> Self {
        // `m as f32` rounds once; the power of two scales it exactly.
        m as f32 * (1.0 / (1u64 << 53) as f32)
    }
    #[inline(always)]
    fn model_exp(self) -> Self {
        fast::exp(self)
    }
    #[inline(always)]
    fn fast_exp(self) -> Self {
        fast::exp(self)
    }
    #[inline(always)]
    fn fast_tanh(self) -> Self {
        fast::tanh(self)
    }
    #[inline(always)]
    fn fast_gaussian(self) -> Self {
        fast::gaussian(self)
    }
    #[inline(always)]
    fn hill_block<const G: usize>(z: [Self; G], r: [Self; G]) -> [Self; G] {
        fast::hill_block(z, r)
    }
    #[inline(always)]
    fn fast_sin_cos(self) -> (Self, Self) {
        fast::sin_cos(self)
    }
    #[inline(always)]
    fn fast_sqrt(self) -> Self {
        fast::sqrt(self)
    }
    #[inline(always)]
    fn dot(a: &[Self], b: &[Self]) -> Self {
        fast::dot(a, b)
    }
    #[inline(always)]
    fn axpy(a: Self, x: &[Self], y: &mut [Self]) {
        fast::axpy(a, x, y);
    }
    #[inline(always)]
    fn all_finite(values: &[Self]) -> bool {
        fast::all_finite(values)
    }
}

impl Real for f64 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    #[inline(always)]
    fn lit(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self
    }
    #[inline(always)]
    fn count(n: usize) -> Self {
        n as f64
    }
    #[inline(always)]
    fn of_53_bits(m: u64) -> Self {
        // Exact: `m < 2⁵³`, and a power of two.
        m as f64 / (1u64 << 53) as f64
    }
    #[inline(always)]
    fn model_exp(self) -> Self {
        libm::exp(self)
    }
    #[inline(always)]
    fn fast_exp(self) -> Self {
        fast::exp_f64(self)
    }
    #[inline(always)]
    fn fast_tanh(self) -> Self {
        fast::tanh_f64(self)
    }
    #[inline(always)]
    fn fast_gaussian(self) -> Self {
        fast::exp_f64(-0.5 * self * self)
    }
    #[inline(always)]
    fn fast_sin_cos(self) -> (Self, Self) {
        libm::sincos(self)
    }
    #[inline(always)]
    fn fast_sqrt(self) -> Self {
        libm::sqrt(self)
    }
    #[inline(always)]
    fn dot(a: &[Self], b: &[Self]) -> Self {
        dot(a, b)
    }
    #[inline(always)]
    fn axpy(a: Self, x: &[Self], y: &mut [Self]) {
        axpy(a, x, y);
    }
    #[inline(always)]
    fn all_finite(values: &[Self]) -> bool {
        all_finite(values)
    }
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::Real;

    /// The exact `m·2⁻⁵³`, rounded to `f32` through `f64` (exact there: `m < 2⁵³`).
    fn through_f64(m: u64) -> f32 {
        (m as f64 / (1u64 << 53) as f64) as f32
    }

    #[test]
    fn the_53_bit_units_round_like_f64_at_their_ties_and_ends() {
        // Ties between two f32s (an odd bit just past the 24 kept), one either side of them,
        // and the ends of the range.
        let top = (1u64 << 53) - 1;
        for m in [
            0,
            1,
            2,
            top,
            top - 1,
            1 << 52,
            (1 << 29) | (1 << 28),
            3 << 28,
        ] {
            for m in [m, m.saturating_sub(1), (m + 1).min(top)] {
                assert_eq!(
                    f32::of_53_bits(m).to_bits(),
                    through_f64(m).to_bits(),
                    "{m}"
                );
            }
        }
    }

    proptest! {
        #[test]
        fn the_53_bit_units_are_the_exact_value_rounded(m in 0u64..(1u64 << 53)) {
            prop_assert_eq!(f32::of_53_bits(m).to_bits(), through_f64(m).to_bits());
            prop_assert!((0.0..1.0).contains(&f64::of_53_bits(m)));
        }
    }
}
