//! Single-precision approximations for a single-precision FPU (the Cortex-M4F's): no `f64`,
//! no tables, one division at most, each within a bound of `libm` that its test checks.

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
