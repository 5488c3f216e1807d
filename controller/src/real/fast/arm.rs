//! The Cortex-M4F's kernels (a hard-float Arm target): [`super::dot`], [`super::axpy`],
//! [`super::all_finite`] and [`super::sqrt`] in `asm!`, each doing the portable loop's
//! operations in its order, so that the board's results are the host's bit for bit (tested
//! under QEMU). The only `unsafe` code of the controller's arithmetic is here; each block says
//! what it reads, writes and clobbers.
//!
//! Rust's `asm!` has no single-precision register class on this target, so each block moves
//! its values through core registers and saves and restores the `s` registers it uses.

/// [`super::dot`] on the Cortex-M4F: [`dot_on_arm`] over the shorter length.
#[inline(always)]
pub(super) fn dot(a: &[f32], b: &[f32]) -> f32 {
    let n = a.len().min(b.len());
    dot_on_arm(&a[..n], &b[..n])
}

/// [`super::axpy`] on the Cortex-M4F: blocks of eight by [`axpy_eight_at_a_time`], the rest
/// in Rust.
#[inline]
pub(super) fn axpy(a: f32, x: &[f32], y: &mut [f32]) {
    let n = x.len().min(y.len());
    let blocks = n / 8;
    if blocks > 0 {
        axpy_eight_at_a_time(a, &x[..8 * blocks], &mut y[..8 * blocks]);
        crate::real::axpy(a, &x[8 * blocks..n], &mut y[8 * blocks..n]);
        return;
    }
    crate::real::axpy(a, x, y);
}

/// `y += a·x` over `x` and `y`, whose equal length is a positive multiple of 8.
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

/// [`super::all_finite`] on the Cortex-M4F: one loop of a multiple load of twelve and twelve
/// multiply-accumulates by zero into four accumulators, the rest one by one.
#[inline]
pub(super) fn all_finite(values: &[f32]) -> bool {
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

/// [`super::sqrt`] on the Cortex-M4F: the FPU's `vsqrt.f32`.
#[inline(always)]
pub(super) fn sqrt(x: f32) -> f32 {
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
