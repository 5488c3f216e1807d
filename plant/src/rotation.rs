//! Rotation of element directors by small angles, without a call to `sin`/`cos` per element.

/// Rotates the director `d = (cos θ, sin θ)` by `delta` (rad): returns `(cos(θ+δ), sin(θ+δ))`.
///
/// For `|δ| ≤ 0.25` (every step of a stable run: `δ = ω Δt/2`) `cos δ` and `sin δ` come from
/// their Taylor series through `δ¹²` and `δ¹¹`, whose truncation error is below
/// `0.25¹³/13! ≈ 2.4e-18`, i.e. under an ulp; larger angles fall back to `sin_cos`.
#[inline(always)]
pub fn rotate(d: [f64; 2], delta: f64) -> [f64; 2] {
    let (s, c) = if delta.abs() <= 0.25 {
        let x = delta * delta;
        let s = delta
            * (1.0
                - x / 6.0
                    * (1.0 - x / 20.0 * (1.0 - x / 42.0 * (1.0 - x / 72.0 * (1.0 - x / 110.0)))));
        let c = 1.0
            - x / 2.0
                * (1.0
                    - x / 12.0
                        * (1.0
                            - x / 30.0 * (1.0 - x / 56.0 * (1.0 - x / 90.0 * (1.0 - x / 132.0)))));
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
            let delta = i as f64 * 3e-4;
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
