//! The one scalar trait: `f32` on the microcontroller, `f64` on the host.
//!
//! The hot path of the control law needs `exp`, `tanh` and `sin_cos`. On a Cortex-M4F `libm`'s
//! `f32` versions compute in software `f64` (the README's Firmware section has their cost), so
//! the `f32` implementation uses the approximations of [`fast`] instead, whose error bounds a test
//! checks against `libm`. The `f64` implementation uses the double-precision versions of
//! [`fast`] for `exp` and `tanh` (within a few ulps, vectorisable, no calls: the plant evaluates
//! a thousand Hill factors a step) and `libm` for `sin_cos`.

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

/// `f32` approximations for a single-precision FPU: no `f64`, no tables, one division at most.
pub mod fast {
    /// [`super::dot`] for `f32`. On a hard-float Arm target (the Cortex-M4F) the whole of it is
    /// one `asm!` block (`dot_on_arm`): blocks of twelve by two multiple loads (`vldmia`)
    /// and twelve chained multiply-accumulates (`vmla.f32`, which rounds the product and then
    /// the sum, as `acc += x * y` does), 1.33 instructions a product where the compiler's loop
    /// takes 3.4, then the chunks of four, the single products and the accumulators' sum in
    /// [`super::dot`]'s order, so bit for bit its result. Elsewhere it is [`super::dot`].
    #[inline(always)]
    pub fn dot(a: &[f32], b: &[f32]) -> f32 {
        #[cfg(all(target_arch = "arm", target_abi = "eabihf"))]
        {
            let n = a.len().min(b.len());
            dot_on_arm(&a[..n], &b[..n])
        }
        #[cfg(not(all(target_arch = "arm", target_abi = "eabihf")))]
        {
            super::dot(a, b)
        }
    }

    /// [`super::axpy`] for `f32`: on a Cortex-M4F, blocks of eight in one loop of multiple
    /// loads and stores around eight chained multiply-accumulates (as [`dot`]), the rest in
    /// Rust.
    #[inline]
    pub fn axpy(a: f32, x: &[f32], y: &mut [f32]) {
        #[cfg(all(target_arch = "arm", target_abi = "eabihf"))]
        {
            let n = x.len().min(y.len());
            let blocks = n / 8;
            if blocks > 0 {
                axpy_eight_at_a_time(a, &x[..8 * blocks], &mut y[..8 * blocks]);
                super::axpy(a, &x[8 * blocks..n], &mut y[8 * blocks..n]);
                return;
            }
        }
        super::axpy(a, x, y);
    }

    /// `y += a·x` over `x` and `y`, whose equal length is a positive multiple of 8.
    #[cfg(all(target_arch = "arm", target_abi = "eabihf"))]
    #[inline(always)]
    fn axpy_eight_at_a_time(a: f32, x: &[f32], y: &mut [f32]) {
        // SAFETY: the loop reads and writes `y.len() / 8` blocks of eight words of `y` and
        // reads as many of `x`, all within them (equal lengths, a positive multiple of 8,
        // word-aligned); it touches only s0–s16, saved on the stack first and restored last,
        // and the core registers given; the flags are declared clobbered.
        #[allow(unsafe_code)]
        unsafe {
            core::arch::asm!(
                "vpush {{s0-s15}}",
                "vpush {{s16}}",
                "vmov s16, {a}",
                "2:",
                "vldmia {y}, {{s0-s7}}",
                "vldmia {x}!, {{s8-s15}}",
                "vmla.f32 s0, s16, s8",
                "vmla.f32 s1, s16, s9",
                "vmla.f32 s2, s16, s10",
                "vmla.f32 s3, s16, s11",
                "vmla.f32 s4, s16, s12",
                "vmla.f32 s5, s16, s13",
                "vmla.f32 s6, s16, s14",
                "vmla.f32 s7, s16, s15",
                "vstmia {y}!, {{s0-s7}}",
                "subs {n}, {n}, #1",
                "bne 2b",
                "vpop {{s16}}",
                "vpop {{s0-s15}}",
                a = in(reg) a.to_bits(),
                x = inout(reg) x.as_ptr() => _,
                y = inout(reg) y.as_mut_ptr() => _,
                n = inout(reg) y.len() / 8 => _,
            );
        }
    }

    /// [`dot`] over `a` and `b` of equal length on a Cortex-M4F: element `k` of each chunk of
    /// four into accumulator `k` (`s24`–`s27`; a block of twelve is three chunks), the last
    /// `len % 4` into the first, then `(acc₀ + acc₁) + (acc₂ + acc₃)`. Rust's `asm!` has no
    /// single-precision register class there, so the block saves and restores the `s`
    /// registers it uses.
    #[cfg(all(target_arch = "arm", target_abi = "eabihf"))]
    #[inline(always)]
    fn dot_on_arm(a: &[f32], b: &[f32]) -> f32 {
        let n = a.len().min(b.len());
        let bits: u32;
        // SAFETY: the loops read `n` words from each slice, in order from its start, all
        // within it (`n` is the shorter length; f32 slices are word-aligned): `n / 12` blocks
        // of twelve, `n % 12 / 4` chunks of four, `n % 4` singles. They touch only s0–s27,
        // saved on the stack first and restored last, and the core registers given; they write
        // no memory but their own stack slots, and the flags are declared clobbered (no
        // `preserves_flags`).
        #[allow(unsafe_code)]
        unsafe {
            core::arch::asm!(
                "vpush {{s0-s15}}",
                "vpush {{s16-s27}}",
                "vmov s24, {zero}",
                "vmov s25, {zero}",
                "vmov s26, {zero}",
                "vmov s27, {zero}",
                // `n` counts down by twelve, then by four, then by one; the flags of each
                // subtraction say whether a whole block was left.
                "subs {n}, {n}, #12",
                "blo 3f",
                "2:",
                "vldmia {a}!, {{s0-s11}}",
                "vldmia {b}!, {{s12-s23}}",
                "vmla.f32 s24, s0, s12",
                "vmla.f32 s25, s1, s13",
                "vmla.f32 s26, s2, s14",
                "vmla.f32 s27, s3, s15",
                "vmla.f32 s24, s4, s16",
                "vmla.f32 s25, s5, s17",
                "vmla.f32 s26, s6, s18",
                "vmla.f32 s27, s7, s19",
                "vmla.f32 s24, s8, s20",
                "vmla.f32 s25, s9, s21",
                "vmla.f32 s26, s10, s22",
                "vmla.f32 s27, s11, s23",
                "subs {n}, {n}, #12",
                "bhs 2b",
                "3:",
                // n = rest − 12 for the rest below twelve: now rest − 4, carry set if rest ≥ 4.
                "adds {n}, {n}, #8",
                "blo 5f",
                "4:",
                "vldmia {a}!, {{s0-s3}}",
                "vldmia {b}!, {{s12-s15}}",
                "vmla.f32 s24, s0, s12",
                "vmla.f32 s25, s1, s13",
                "vmla.f32 s26, s2, s14",
                "vmla.f32 s27, s3, s15",
                "subs {n}, {n}, #4",
                "bhs 4b",
                "5:",
                // n = rest − 4 for the rest below four: now that rest.
                "adds {n}, {n}, #4",
                "beq 7f",
                "6:",
                "vldmia {a}!, {{s0}}",
                "vldmia {b}!, {{s12}}",
                "vmla.f32 s24, s0, s12",
                "subs {n}, {n}, #1",
                "bne 6b",
                "7:",
                "vadd.f32 s24, s24, s25",
                "vadd.f32 s26, s26, s27",
                "vadd.f32 s24, s24, s26",
                "vmov {out}, s24",
                "vpop {{s16-s27}}",
                "vpop {{s0-s15}}",
                a = inout(reg) a.as_ptr() => _,
                b = inout(reg) b.as_ptr() => _,
                n = inout(reg) n => _,
                zero = in(reg) 0u32,
                out = lateout(reg) bits,
            );
        }
        f32::from_bits(bits)
    }

    /// Whether every value is finite ([`super::Real::all_finite`]). On a Cortex-M4F one `asm!` loop
    /// of a multiple load (`vldmia`) of twelve and twelve multiply-accumulates by zero into four
    /// accumulators (1.25 instructions a value; the compiler's loop took 2.8), the rest one by
    /// one; a sum of `v·0` in any order is 0 or NaN alike.
    #[inline]
    pub fn all_finite(values: &[f32]) -> bool {
        #[cfg(all(target_arch = "arm", target_abi = "eabihf"))]
        {
            let bits: u32;
            // SAFETY: the loops read `values.len()` words from the slice's start, in order,
            // all within it (f32 slices are word-aligned): `len / 12` blocks of twelve and
            // `len % 12` singles. They touch only s0–s16, saved on the stack first and
            // restored last, and the core registers given; they write no memory but their own
            // stack slots, and the flags are declared clobbered.
            #[allow(unsafe_code)]
            unsafe {
                core::arch::asm!(
                    "vpush {{s0-s15}}",
                    "vpush {{s16}}",
                    "vmov s16, {zero}",
                    "vmov s12, {zero}",
                    "vmov s13, {zero}",
                    "vmov s14, {zero}",
                    "vmov s15, {zero}",
                    "cmp {blocks}, #0",
                    "beq 3f",
                    "2:",
                    "vldmia {a}!, {{s0-s11}}",
                    "vmla.f32 s12, s0, s16",
                    "vmla.f32 s13, s1, s16",
                    "vmla.f32 s14, s2, s16",
                    "vmla.f32 s15, s3, s16",
                    "vmla.f32 s12, s4, s16",
                    "vmla.f32 s13, s5, s16",
                    "vmla.f32 s14, s6, s16",
                    "vmla.f32 s15, s7, s16",
                    "vmla.f32 s12, s8, s16",
                    "vmla.f32 s13, s9, s16",
                    "vmla.f32 s14, s10, s16",
                    "vmla.f32 s15, s11, s16",
                    "subs {blocks}, {blocks}, #1",
                    "bne 2b",
                    "3:",
                    "cmp {singles}, #0",
                    "beq 5f",
                    "4:",
                    "vldmia {a}!, {{s0}}",
                    "vmla.f32 s12, s0, s16",
                    "subs {singles}, {singles}, #1",
                    "bne 4b",
                    "5:",
                    "vadd.f32 s12, s12, s13",
                    "vadd.f32 s14, s14, s15",
                    "vadd.f32 s12, s12, s14",
                    "vmov {out}, s12",
                    "vpop {{s16}}",
                    "vpop {{s0-s15}}",
                    a = inout(reg) values.as_ptr() => _,
                    blocks = inout(reg) values.len() / 12 => _,
                    singles = inout(reg) values.len() % 12 => _,
                    zero = in(reg) 0u32,
                    out = lateout(reg) bits,
                );
            }
            f32::from_bits(bits) == 0.0
        }
        #[cfg(not(all(target_arch = "arm", target_abi = "eabihf")))]
        {
            super::all_finite(values)
        }
    }

    /// `√x`, correctly rounded (IEEE 754), so bit for bit `libm::sqrtf`.
    ///
    /// On a hard-float Arm target (the Cortex-M4F) this is the FPU's `vsqrt.f32`. Rust's `asm!`
    /// offers no single-precision register class without a double-precision FPU, so the value
    /// goes in and out through core registers and `s0` is saved and restored around the
    /// instruction. Elsewhere it is `libm::sqrtf`.
    #[inline(always)]
    pub fn sqrt(x: f32) -> f32 {
        #[cfg(all(target_arch = "arm", target_abi = "eabihf"))]
        {
            let bits: u32;
            // SAFETY: the instructions touch only `s0`, which they save on the stack first and
            // restore last, and the two core registers given; `vsqrt.f32` has no side effect
            // beyond the FPSCR's cumulative exception flags, which Rust does not observe.
            #[allow(unsafe_code)]
            unsafe {
                core::arch::asm!(
                    "vpush {{s0}}",
                    "vmov s0, {x}",
                    "vsqrt.f32 s0, s0",
                    "vmov {y}, s0",
                    "vpop {{s0}}",
                    x = in(reg) x.to_bits(),
                    y = lateout(reg) bits,
                    options(pure, nomem, preserves_flags),
                );
            }
            f32::from_bits(bits)
        }
        #[cfg(not(all(target_arch = "arm", target_abi = "eabihf")))]
        {
            libm::sqrtf(x)
        }
    }

    /// `e^x`, relative error ≤ 4e-7 (about 3 ulp) for `x ∈ [−87, 88]`; 0 below, `f32::MAX`
    /// above, NaN for NaN.
    ///
    /// `x = k ln 2 + r` with `|r| ≤ ln2/2` (two-part Cody–Waite `ln 2`), a degree-6 Taylor
    /// polynomial for `e^r` (truncation `(ln2/2)⁷/7! ≈ 1.2e-7`), and `2^k` from the exponent bits.
    #[inline]
    pub fn exp(x: f32) -> f32 {
        // |x| < 0.34 rounds to k = 0, where r = x and 2^k = 1 exactly: the same result without
        // the reduction (the Hill factors' arguments are mostly here, so this test comes
        // first; a NaN fails it).
        if x.abs() < 0.34 {
            return taylor6(x);
        }
        if x.is_nan() {
            return x;
        }
        if x < -87.0 {
            return 0.0;
        }
        if x > 88.0 {
            return f32::MAX;
        }
        const LOG2E: f32 = core::f32::consts::LOG2_E;
        // fdlibm's split: k·LN2_HI is exact for |k| ≤ 128.
        const LN2_HI: f32 = f32::from_bits(0x3f31_7200);
        const LN2_LO: f32 = f32::from_bits(0x35bf_be8e);
        let k = round(x * LOG2E);
        let r = (x - k * LN2_HI) - k * LN2_LO;
        // k ∈ [−126, 127] here, so the biased exponent is a normal number's.
        let scale = f32::from_bits(((k as i32 + 127) as u32) << 23);
        taylor6(r) * scale
    }

    /// `e^r` for `|r| ≤ ln2/2`: the Taylor polynomial through `r⁶`.
    #[inline(always)]
    fn taylor6(r: f32) -> f32 {
        1.0 + r
            * (1.0
                + r * (0.5
                    + r * (1.0 / 6.0 + r * (1.0 / 24.0 + r * (1.0 / 120.0 + r * (1.0 / 720.0))))))
    }

    /// `tanh x`, absolute error ≤ 3e-7 everywhere (relative ≤ 1e-6 for `|x| < 0.5`).
    ///
    /// `|x| < 0.125`: `x·(1 + x²(T1 + T2 x²))` (fitted coefficients, relative error ≤ 1.5e-7);
    /// otherwise `1 − 2/(e^{2|x|} + 1)` with [`exp`], sign restored; ±1 past `|x| = 9`.
    #[inline]
    pub fn tanh(x: f32) -> f32 {
        let a = x.abs();
        if a < 0.125 {
            return tanh_series(x, x * x);
        }
        let t = if a > 9.0 {
            1.0
        } else {
            1.0 - 2.0 / (exp(2.0 * a) + 1.0)
        };
        if x < 0.0 { -t } else { t }
    }

    /// `tanh x` for `|x| < 0.125` from `x` and `x2 = x·x`: `x·(1 + x2·(T1 + T2·x2))`.
    #[inline(always)]
    fn tanh_series(x: f32, x2: f32) -> f32 {
        let [t1, t2] = TANH_COEFFICIENTS;
        x * (1.0 + x2 * (t1 + x2 * t2))
    }

    /// `T1, T2` of [`tanh`]'s series: `(tanh x/x − 1)/x²` interpolated by a line in `x²` at
    /// the two Chebyshev nodes of `[0, 0.125²]` (near `−1/3 + 2x²/15`), rounded to `f32`.
    const TANH_COEFFICIENTS: [f32; 2] = [f32::from_bits(0xbeaa_aa74), f32::from_bits(0x3e07_acb3)];

    /// `e^{−x²/2}` (Hill's force–length factor of the scaled stretch `x`), relative error
    /// ≤ 5e-7 for `x² < 0.68` and beyond ≤ `4e-7 + (x²/2)·6e-8` ([`exp`]'s, and `x²` rounded to
    /// `f32`); 0 for large `|x|`, NaN for NaN.
    ///
    /// `x² < 0.68` (`e^{−x²/2} > 0.71`, Hill's factors almost always): `1 + y(G1 + y(G2 + y(G3
    /// + G4 y)))` in `y = x²` (fitted coefficients), exactly 1 at `x = 0`; otherwise [`exp`]
    /// of `−y/2`.
    #[inline]
    pub fn gaussian(x: f32) -> f32 {
        let y = x * x;
        if y < GAUSSIAN_RANGE {
            gaussian_series(y)
        } else {
            exp(-0.5 * y)
        }
    }

    /// Where [`gaussian`] takes its series: `x² < 0.68`.
    const GAUSSIAN_RANGE: f32 = 0.68;

    /// `G1…G4` of [`gaussian`]'s series: `(e^{−y/2} − 1)/y` interpolated by a cubic at the
    /// four Chebyshev nodes of `[0, 0.68]`, rounded to `f32`.
    const GAUSSIAN_COEFFICIENTS: [f32; 4] = [
        f32::from_bits(0xbeff_fff3),
        f32::from_bits(0x3dff_f664),
        f32::from_bits(0xbca9_8d40),
        f32::from_bits(0x3b15_2a53),
    ];

    /// `e^{−y/2}` for `0 ≤ y < 0.68` by [`GAUSSIAN_COEFFICIENTS`].
    #[inline(always)]
    fn gaussian_series(y: f32) -> f32 {
        let [g1, g2, g3, g4] = GAUSSIAN_COEFFICIENTS;
        1.0 + y * (g1 + y * (g2 + y * (g3 + y * g4)))
    }

    /// `gaussian(z_g)·(1 + tanh(r_g))` of each `g`, bit for bit, with one range test for the
    /// tanh of the whole block: if `Σ r_g² < 0.125²`, every `|r_g| < 0.125` (the terms are
    /// non-negative and rounding is monotone, so a sum below a bound has every term below it; a
    /// NaN fails), and the block takes the series without a branch an element; otherwise each
    /// element takes [`tanh`]. (Hill's rate arguments are small, its stretches less so: a bent
    /// arm's five `z²` often sum past the series' 0.68 though each is within it, so each
    /// [`gaussian`] keeps its own test.) On a Cortex-M4F a test is three instructions (`vcmp`,
    /// `vmrs`, a branch) and a sum term one.
    #[inline(always)]
    pub fn hill_block<const G: usize>(z: [f32; G], r: [f32; G]) -> [f32; G] {
        let r2 = r.map(|v| v * v);
        if r2.iter().sum::<f32>() < 0.125 * 0.125 {
            core::array::from_fn(|g| gaussian(z[g]) * (1.0 + tanh_series(r[g], r2[g])))
        } else {
            hill_block_scalar(z, r)
        }
    }

    /// [`hill_block`] element by element: its rare path, out of line and calling the scalar
    /// functions out of line (expanded in place, their range reductions doubled the law's
    /// Hill kernel on a Cortex-M4F).
    #[cold]
    #[inline(never)]
    fn hill_block_scalar<const G: usize>(z: [f32; G], r: [f32; G]) -> [f32; G] {
        core::array::from_fn(|g| gaussian_out_of_line(z[g]) * (1.0 + tanh_out_of_line(r[g])))
    }

    /// [`gaussian`], not inlined.
    #[inline(never)]
    fn gaussian_out_of_line(x: f32) -> f32 {
        gaussian(x)
    }

    /// [`tanh`], not inlined.
    #[inline(never)]
    fn tanh_out_of_line(x: f32) -> f32 {
        tanh(x)
    }

    /// `(sin x, cos x)`, absolute error ≤ 2e-7 for `|x| ≤ 1e3` rad (the reduction loses
    /// accuracy beyond, as any single-precision one does); NaN for non-finite `x`.
    ///
    /// `x = k π/2 + r` with `|r| ≤ π/4` (three-part Cody–Waite `π/2`), Taylor polynomials for
    /// `sin r` through `r⁹` and `cos r` through `r⁸` (truncation ≤ 2.5e-8), quadrant from `k`.
    /// `k` is `x·2/π` rounded by adding and subtracting `1.5·2²³` (exact for `|x·2/π| < 2²²`),
    /// whose sum's low bits are `k`'s; a non-finite `x` makes `r` NaN, so no test is needed.
    #[inline]
    pub fn sin_cos(x: f32) -> (f32, f32) {
        const TWO_OVER_PI: f32 = core::f32::consts::FRAC_2_PI;
        // π/2 = P1 + P2 + P3 with the low 12 bits of P1 and P2 zero: k·P1, k·P2 exact for
        // |k| < 4096.
        const P1: f32 = f32::from_bits(0x3fc9_0000);
        const P2: f32 = f32::from_bits(0x39fd_a000);
        const P3: f32 = f32::from_bits(0x33a2_2169);
        // 1.5·2²³: a sum with it in [2²³, 2²⁴) has unit spacing, so it is rounded to an integer
        // (ties to even), `2²² + k` in its mantissa.
        const SHIFT: f32 = 12_582_912.0;
        let shifted = x * TWO_OVER_PI + SHIFT;
        let k = shifted - SHIFT;
        let quadrant = shifted.to_bits() & 3;
        let r = ((x - k * P1) - k * P2) - k * P3;
        let r2 = r * r;
        let s = r
            * (1.0
                + r2 * (-1.0 / 6.0
                    + r2 * (1.0 / 120.0 + r2 * (-1.0 / 5040.0 + r2 * (1.0 / 362_880.0)))));
        let c = 1.0 + r2 * (-0.5 + r2 * (1.0 / 24.0 + r2 * (-1.0 / 720.0 + r2 * (1.0 / 40_320.0))));
        match quadrant {
            0 => (s, c),
            1 => (c, -s),
            2 => (-s, -c),
            _ => (-c, s),
        }
    }

    /// `e^x` in double precision, relative error ≤ 5e-16 for `x ∈ [−708, 709]`; 0 below,
    /// `f64::MAX` above, NaN for NaN.
    ///
    /// `x = k ln 2 + r` with `|r| ≤ ln2/2` (two-part Cody–Waite `ln 2`), the Taylor polynomial of
    /// `e^r` through `r¹³` (truncation `(ln2/2)¹⁴/14! ≈ 4e-18`), and `2^k` from the exponent bits;
    /// for `|x| < 0.04` (most of Hill's factors) the polynomial through `x⁸` alone (truncation
    /// below 1e-18). Inlined: the plant evaluates a thousand of these a step.
    #[inline(always)]
    pub fn exp_f64(x: f64) -> f64 {
        // Hill's factors' arguments are mostly small, so these come first (NaN fails them):
        // the Taylor polynomial through x⁸ for |x| < 0.04 (truncation 0.04⁹/9! < 1e-18), through
        // x¹⁰ for |x| < 0.12 (0.12¹¹/11! < 2e-18), and for |x| < 0.34, which rounds to k = 0
        // (r = x, 2^k = 1 exactly), the full polynomial without the reduction.
        let a = x.abs();
        if a < EXP_THROUGH_8 {
            return taylor(x, &TAYLOR[..9]);
        }
        if a < EXP_THROUGH_10 {
            return taylor(x, &TAYLOR[..11]);
        }
        if a < EXP_UNREDUCED {
            return taylor(x, &TAYLOR);
        }
        if x.is_nan() {
            return x;
        }
        if x < -708.0 {
            return 0.0;
        }
        if x > 709.0 {
            return f64::MAX;
        }
        // fdlibm's split: k·LN2_HI is exact for |k| < 2^20.
        const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
        const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
        // Round x·log2(e) to the nearest integer by adding 1.5·2⁵²: the sum's low mantissa bits
        // then hold k (two's complement), with no float-to-int conversion.
        const SHIFT: f64 = 6_755_399_441_055_744.0;
        let shifted = x * core::f64::consts::LOG2_E + SHIFT;
        let k = shifted - SHIFT;
        let ki = shifted.to_bits().wrapping_sub(SHIFT.to_bits()) as i64;
        let r = (x - k * LN2_HI) - k * LN2_LO;
        let p = taylor(r, &TAYLOR);
        // k ∈ [−1022, 1023] here, so the biased exponent is a normal number's.
        let scale = f64::from_bits(((ki + 1023) as u64) << 52);
        p * scale
    }

    /// [`exp_f64`]'s ranges, shared with [`exp_f64_small`]: below this `|x|` the series
    /// through `x⁸`, below the next through `x¹⁰`, and below [`EXP_UNREDUCED`] (which rounds
    /// to `k = 0`) through `x¹³` without the reduction.
    const EXP_THROUGH_8: f64 = 0.04;
    const EXP_THROUGH_10: f64 = 0.12;
    const EXP_UNREDUCED: f64 = 0.34;
    /// [`tanh_f64`]'s ranges, shared with [`tanh_f64_small`]: below this `|x|` the series
    /// through `x⁹`, below [`TANH_SERIES`] through `x¹³`.
    const TANH_THROUGH_9: f64 = 0.025;
    const TANH_SERIES: f64 = 0.0625;

    /// `1/i!`, the Taylor coefficients of `e^x` through `x¹³`.
    const TAYLOR: [f64; 14] = [
        1.0,
        1.0,
        1.0 / 2.0,
        1.0 / 6.0,
        1.0 / 24.0,
        1.0 / 120.0,
        1.0 / 720.0,
        1.0 / 5040.0,
        1.0 / 40_320.0,
        1.0 / 362_880.0,
        1.0 / 3_628_800.0,
        1.0 / 39_916_800.0,
        1.0 / 479_001_600.0,
        1.0 / 6_227_020_800.0,
    ];

    /// `Σ c_i x^i` by Horner's rule.
    #[inline(always)]
    fn taylor(x: f64, c: &[f64]) -> f64 {
        c.iter().rev().fold(0.0, |acc, &c| acc * x + c)
    }

    /// `tanh x` in double precision, absolute error ≤ 4e-16 everywhere (relative ≤ 4e-15 for
    /// `|x| < 0.5`, where `1 − 2/(e^{2|x|} + 1)` cancels just past the series' range).
    ///
    /// `|x| < 0.025`: the Taylor series through `x⁹`; `|x| < 0.0625`: through `x¹³` (truncation
    /// below `2e-18·|x|` for both); otherwise `1 − 2/(e^{2|x|} + 1)` with [`exp_f64`], sign restored; ±1 past `|x| = 20`.
    #[inline(always)]
    pub fn tanh_f64(x: f64) -> f64 {
        let a = x.abs();
        // Hill's rates are mostly small: |x| < 0.025 needs the series through x⁹ only
        // (truncation 1382/155925·x¹¹ < 1e-18·|x|), |x| < 0.0625 through x¹³.
        if a < TANH_THROUGH_9 {
            return x * taylor(x * x, &TANH_TAYLOR[..5]);
        }
        if a < TANH_SERIES {
            return x * taylor(x * x, &TANH_TAYLOR);
        }
        let t = if a > 20.0 {
            1.0
        } else {
            1.0 - 2.0 / (exp_f64(2.0 * a) + 1.0)
        };
        if x < 0.0 { -t } else { t }
    }

    /// The Taylor coefficients of `tanh x / x` in powers of `x²`, through `x¹²`.
    const TANH_TAYLOR: [f64; 7] = [
        1.0,
        -1.0 / 3.0,
        2.0 / 15.0,
        -17.0 / 315.0,
        62.0 / 2835.0,
        -1382.0 / 155_925.0,
        21_844.0 / 6_081_075.0,
    ];

    /// [`exp_f64`] of a small argument without a branch, for loops the compiler vectorises:
    /// `(e^x, false)` bit for bit [`exp_f64`]'s where `|x| < 0.34`, and `(_, true)` elsewhere
    /// and for NaN, where the caller must call [`exp_f64`].
    ///
    /// It runs the longest of [`exp_f64`]'s small-argument polynomials (through `x¹³`) with its
    /// leading coefficients replaced by zero where [`exp_f64`] takes a shorter one: the zero
    /// terms keep Horner's sum exactly 0 up to the shorter polynomial's first coefficient, and
    /// from there the operations are the same.
    #[inline(always)]
    pub fn exp_f64_small(x: f64) -> (f64, bool) {
        let a = x.abs();
        let degree = if a < EXP_THROUGH_8 {
            8
        } else if a < EXP_THROUGH_10 {
            10
        } else {
            13
        };
        (
            masked_taylor(x, &TAYLOR, degree),
            a.is_nan() || a >= EXP_UNREDUCED,
        )
    }

    /// [`tanh_f64`] of a small argument without a branch, as [`exp_f64_small`]: `(tanh x,
    /// false)` bit for bit [`tanh_f64`]'s where `|x| < 0.0625`, `(_, true)` elsewhere and for
    /// NaN.
    #[inline(always)]
    pub fn tanh_f64_small(x: f64) -> (f64, bool) {
        let a = x.abs();
        let degree = if a < TANH_THROUGH_9 { 4 } else { 6 };
        (
            x * masked_taylor(x * x, &TANH_TAYLOR, degree),
            a.is_nan() || a >= TANH_SERIES,
        )
    }

    /// `Σ_{i ≤ degree} c_i x^i` by Horner's rule over all of `c`, the terms above `degree`
    /// taken as zero: bit for bit `taylor(x, &c[..=degree])` for finite `x`.
    #[inline(always)]
    fn masked_taylor(x: f64, c: &[f64], degree: usize) -> f64 {
        c.iter().enumerate().rev().fold(0.0, |acc, (i, &c)| {
            acc * x + if i > degree { 0.0 } else { c }
        })
    }

    /// Round half away from zero without `libm` (exact for `|x| < 2²³`, which the callers'
    /// ranges guarantee).
    #[inline(always)]
    fn round(x: f32) -> f32 {
        let t = x + if x < 0.0 { -0.5 } else { 0.5 };
        t as i32 as f32
    }

    #[cfg(test)]
    mod tests {
        use super::*;

        #[test]
        fn exp_is_within_its_bound_of_libm() {
            let mut worst = 0.0f64;
            for i in 0..=200_000 {
                let x = -87.0 + 175.0 * i as f32 / 200_000.0;
                let exact = libm::exp(f64::from(x));
                let rel = ((f64::from(exp(x)) - exact) / exact).abs();
                worst = worst.max(rel);
            }
            assert!(worst <= 4e-7, "worst relative error {worst:e}");
            assert_eq!(exp(-100.0), 0.0);
            assert_eq!(exp(100.0), f32::MAX);
            assert!(exp(f32::NAN).is_nan());
        }

        #[test]
        fn double_precision_exp_and_tanh_are_within_their_bounds_of_libm() {
            let mut worst = 0.0f64;
            for i in 0..=1_000_000 {
                let x = -708.0 + 1417.0 * i as f64 / 1e6;
                let exact = libm::exp(x);
                worst = worst.max(((exp_f64(x) - exact) / exact).abs());
            }
            assert!(worst <= 5e-16, "exp: worst relative error {worst:e}");
            let (mut abs, mut rel) = (0.0f64, 0.0f64);
            for i in -400_000..=400_000 {
                let x = i as f64 * 5e-5;
                let exact = libm::tanh(x);
                let err = (tanh_f64(x) - exact).abs();
                abs = abs.max(err);
                if x.abs() < 0.5 && x != 0.0 {
                    rel = rel.max(err / exact.abs());
                }
            }
            assert!(abs <= 4e-16, "tanh: worst absolute error {abs:e}");
            assert!(
                rel <= 4e-15,
                "tanh: worst relative error below 0.5: {rel:e}"
            );
            assert_eq!(exp_f64(-1000.0), 0.0);
            assert_eq!(tanh_f64(-30.0), -1.0);
        }

        #[test]
        fn the_branch_free_small_arguments_are_the_scalar_ones_bit_for_bit() {
            // Every range boundary from both sides, then a dense sweep past the ranges.
            let edges = [
                0.0,
                TANH_THROUGH_9,
                EXP_THROUGH_8,
                TANH_SERIES,
                EXP_THROUGH_10,
                EXP_UNREDUCED,
            ];
            let near = edges.iter().flat_map(|&e: &f64| {
                [
                    e,
                    f64::from_bits(e.to_bits().wrapping_sub(1)),
                    f64::from_bits(e.to_bits() + 1),
                ]
            });
            let sweep = (-40_000..=40_000).map(|i| f64::from(i) * 1e-5);
            for x in near.chain(sweep).flat_map(|x| [x, -x]) {
                let (e, outside) = exp_f64_small(x);
                assert_eq!(outside, x.is_nan() || x.abs() >= EXP_UNREDUCED, "{x}");
                if !outside {
                    assert_eq!(e.to_bits(), exp_f64(x).to_bits(), "exp({x})");
                }
                let (t, outside) = tanh_f64_small(x);
                assert_eq!(outside, x.is_nan() || x.abs() >= TANH_SERIES, "{x}");
                if !outside {
                    assert_eq!(t.to_bits(), tanh_f64(x).to_bits(), "tanh({x})");
                }
            }
            assert!(exp_f64_small(f64::NAN).1 && tanh_f64_small(f64::NAN).1);
        }

        #[test]
        fn gaussian_is_within_its_bound_of_libm() {
            let (mut series, mut beyond) = (0.0f64, 0.0f64);
            for i in -400_000..=400_000 {
                let x = i as f32 * 3e-5;
                let (x, y) = (f64::from(x), f64::from(x * x));
                let exact = libm::exp(-0.5 * x * x);
                let rel = ((f64::from(gaussian(x as f32)) - exact) / exact).abs();
                if y < 0.68 {
                    series = series.max(rel);
                } else {
                    // Beyond the series, `x²` rounded to f32 costs up to `(x²/2)·6e-8` (the
                    // condition of e^{−y/2}), on top of exp's 4e-7.
                    beyond = beyond.max(rel / (4e-7 + 0.5 * y * 6e-8));
                }
            }
            // Measured 4.3e-7 (the interpolation's error at the series' end); 5e-7 documented.
            assert!(
                series <= 5e-7,
                "worst relative error in the series {series:e}"
            );
            assert!(beyond <= 1.0, "beyond the series: {beyond} of the bound");
            assert_eq!(gaussian(0.0), 1.0);
            assert_eq!(gaussian(20.0), 0.0);
            assert!(gaussian(f32::NAN).is_nan());
        }

        /// The block is the scalar functions element by element, bit for bit, on both of its
        /// paths: rates all small (the series), one past 0.125 (each element's own tanh), and
        /// stretches on either side of the Gaussian's series.
        #[test]
        fn hill_block_is_the_scalar_functions_bit_for_bit() {
            let mut seed = 0x9e37_79b9_u32;
            let mut uniform = move || {
                seed ^= seed << 13;
                seed ^= seed >> 17;
                seed ^= seed << 5;
                seed as f32 / u32::MAX as f32
            };
            for case in 0..20_000 {
                let spread = [0.05, 0.3, 2.0][case % 3];
                let z: [f32; 5] = core::array::from_fn(|_| 2.5 * (2.0 * uniform() - 1.0));
                let r: [f32; 5] = core::array::from_fn(|_| spread * (2.0 * uniform() - 1.0));
                let block = hill_block(z, r);
                for g in 0..5 {
                    let scalar = gaussian(z[g]) * (1.0 + tanh(r[g]));
                    assert_eq!(block[g].to_bits(), scalar.to_bits(), "{z:?} {r:?}");
                }
            }
            let nan = hill_block([0.1, f32::NAN], [f32::NAN, 0.01]);
            assert!(nan[0].is_nan() && nan[1].is_nan());
        }

        #[test]
        fn tanh_is_within_its_bound_of_libm() {
            let (mut abs, mut rel) = (0.0f64, 0.0f64);
            for i in -200_000..=200_000 {
                let x = i as f32 * 1e-4;
                let exact = libm::tanh(f64::from(x));
                let err = (f64::from(tanh(x)) - exact).abs();
                abs = abs.max(err);
                if x.abs() < 0.5 && x != 0.0 {
                    rel = rel.max(err / exact.abs());
                }
            }
            assert!(abs <= 3e-7, "worst absolute error {abs:e}");
            assert!(rel <= 1e-6, "worst relative error below 0.5: {rel:e}");
            assert_eq!(tanh(50.0), 1.0);
            assert_eq!(tanh(-50.0), -1.0);
        }

        #[test]
        fn sin_cos_is_within_its_bound_of_libm() {
            let mut worst = 0.0f64;
            for i in -200_000..=200_000 {
                let x = i as f32 * 5e-3;
                let (s, c) = sin_cos(x);
                let (es, ec) = libm::sincos(f64::from(x));
                worst = worst
                    .max((f64::from(s) - es).abs())
                    .max((f64::from(c) - ec).abs());
            }
            assert!(worst <= 2e-7, "worst absolute error {worst:e}");
            for bad in [f32::INFINITY, f32::NEG_INFINITY, f32::NAN] {
                let (s, c) = sin_cos(bad);
                assert!(s.is_nan() && c.is_nan(), "sin_cos({bad}) = ({s}, {c})");
            }
        }
    }
}
