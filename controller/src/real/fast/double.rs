//! Double-precision `exp` and `tanh` within a few ulps of `libm`, without calls and, in their
//! small-argument forms, without branches, so that the compiler vectorises the plant's loops
//! (it evaluates a thousand Hill factors a step).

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

#[cfg(test)]
mod tests {
    use super::*;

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
}
