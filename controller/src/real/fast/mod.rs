//! The functions of the hot path for [`super::Real`]'s two implementations:
//!
//! - [`single`] precision: approximations of `exp`, `tanh`, Hill's Gaussian and `sin_cos` for
//!   a single-precision FPU (the Cortex-M4F's), where `libm`'s compute in software `f64`;
//! - [`double`] precision: `exp` and `tanh` within a few ulps of `libm`, for the plant and the
//!   host's controller, with branch-free forms that the compiler vectorises;
//! - the kernels [`dot`], [`axpy`], [`all_finite`] and [`sqrt`] in `f32`: on a Cortex-M4F in
//!   `asm!` (`arm.rs`, the only file with `unsafe` code, compiled for that target
//!   alone), elsewhere the portable loops, bit for bit the same results.

pub mod double;
pub mod single;

#[cfg(all(target_arch = "arm", target_abi = "eabihf"))]
#[path = "arm.rs"]
mod kernels;
#[cfg(not(all(target_arch = "arm", target_abi = "eabihf")))]
#[path = "portable.rs"]
mod kernels;

pub use double::{exp_f64, exp_f64_small, tanh_f64, tanh_f64_small};
pub use single::{exp, gaussian, hill_block, sin_cos, tanh};

/// [`super::dot`] for `f32`. On a hard-float Arm target (the Cortex-M4F) the whole of it is
/// one `asm!` block (`dot_on_arm`): blocks of twelve by two multiple loads (`vldmia`)
/// and twelve chained multiply-accumulates (`vmla.f32`, which rounds the product and then
/// the sum, as `acc += x * y` does), 16 instructions a block of twelve products, then the
/// chunks of four, the single products and the accumulators' sum in
/// [`super::dot`]'s order, so bit for bit its result. Elsewhere it is [`super::dot`].
#[inline(always)]
pub fn dot(a: &[f32], b: &[f32]) -> f32 {
    kernels::dot(a, b)
}

/// [`super::axpy`] for `f32`: on a Cortex-M4F, blocks of eight in one loop of multiple
/// loads and stores around eight chained multiply-accumulates (as [`dot`]), the rest in
/// Rust.
#[inline(always)]
pub fn axpy(a: f32, x: &[f32], y: &mut [f32]) {
    kernels::axpy(a, x, y);
}

/// Whether every value is finite ([`super::Real::all_finite`]). On a Cortex-M4F one `asm!` loop
/// of a multiple load (`vldmia`) of twelve and twelve multiply-accumulates by zero into four
/// accumulators (15 instructions a block of twelve), the rest one by one; a sum of `v·0` in any
/// order is 0 or NaN alike.
#[inline(always)]
pub fn all_finite(values: &[f32]) -> bool {
    kernels::all_finite(values)
}

/// `√x`, correctly rounded (IEEE 754), so bit for bit `libm::sqrtf`.
///
/// On a hard-float Arm target (the Cortex-M4F) this is the FPU's `vsqrt.f32`. Rust's `asm!`
/// offers no single-precision register class without a double-precision FPU, so the value
/// goes in and out through core registers and `s0` is saved and restored around the
/// instruction. Elsewhere it is `libm::sqrtf`.
#[inline(always)]
pub fn sqrt(x: f32) -> f32 {
    kernels::sqrt(x)
}
