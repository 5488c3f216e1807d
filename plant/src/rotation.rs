//! Rotation of element directors by small angles, without a call to `sin`/`cos` per element.

use controller::math::Rotation;

/// Rotates the director `d = (cos θ, sin θ)` by `delta` (rad): returns `(cos(θ+δ), sin(θ+δ))`.
///
/// For `|δ| ≤ 0.05` (every element of a run at the default Δt = 1e-5 s up to ω = 5000 rad/s)
/// `cos δ` and `sin δ` come from their Taylor series through `δ⁸` and `δ⁷`, whose truncation
/// error is below `0.05⁹/9! ≈ 5e-18`, i.e. under an ulp; larger angles fall back to `sin_cos`.
/// `(−1)^k/(2k+1)!`, k = 0…3.
const SIN: [f64; 4] = [1.0, -1.0 / 6.0, 1.0 / 120.0, -1.0 / 5040.0];
/// `(−1)^k/(2k)!`, k = 0…4.
const COS: [f64; 5] = [1.0, -0.5, 1.0 / 24.0, -1.0 / 720.0, 1.0 / 40_320.0];

#[inline(always)]
fn poly<const K: usize>(x: f64, c: &[f64; K]) -> f64 {
    c.iter().rev().fold(0.0, |acc, &k| acc * x + k)
}

#[inline(always)]
pub fn rotate(d: Rotation<f64>, delta: f64) -> Rotation<f64> {
    let (s, c) = if delta.abs() <= 0.05 {
        // Horner in x = δ² with the factorials' reciprocals (multiplications, not divisions).
        let x = delta * delta;
        let s = delta * poly(x, &SIN);
        let c = poly(x, &COS);
        (s, c)
    } else {
        delta.sin_cos()
    };
    [d[0] * c - d[1] * s, d[0] * s + d[1] * c]
}

#[cfg(test)]
mod tests {
    use super::rotate;

    #[test]
    fn matches_sin_cos_to_round_off() {
        for i in -1000..=1000 {
            let delta = i as f64 * 1e-4;
            let theta = 0.7 + i as f64 * 1e-3;
            let (s0, c0) = theta.sin_cos();
            let [c, s] = rotate([c0, s0], delta);
            let (s1, c1) = (theta + delta).sin_cos();
            assert!(
                (c - c1).abs() < 4e-16 && (s - s1).abs() < 4e-16,
                "δ = {delta}"
            );
        }
    }
}
