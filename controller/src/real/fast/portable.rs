//! The kernels of [`super`] on every target but the Cortex-M4F: the portable loops of
//! [`crate::real`] and `libm`'s correctly rounded square root.

/// [`super::dot`]: [`crate::real::dot`].
#[inline(always)]
pub(super) fn dot(a: &[f32], b: &[f32]) -> f32 {
    crate::real::dot(a, b)
}

/// [`super::axpy`]: [`crate::real::axpy`].
#[inline]
pub(super) fn axpy(a: f32, x: &[f32], y: &mut [f32]) {
    crate::real::axpy(a, x, y);
}

/// [`super::all_finite`]: [`crate::real::all_finite`].
#[inline]
pub(super) fn all_finite(values: &[f32]) -> bool {
    crate::real::all_finite(values)
}

/// [`super::sqrt`]: `libm::sqrtf`.
#[inline(always)]
pub(super) fn sqrt(x: f32) -> f32 {
    libm::sqrtf(x)
}
