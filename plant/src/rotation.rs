//! Rotation of element directors by small angles, without a call to `sin`/`cos` per element.

use controller::math::Rotation;
use multiversion::multiversion;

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
    if delta.abs() <= SMALL {
        rotate_small(d, delta)
    } else {
        let (s, c) = delta.sin_cos();
        turn(d, s, c)
    }
}

/// The largest angle that [`rotate`] takes by its series, rad.
const SMALL: f64 = 0.05;

/// [`rotate`] for `|δ| ≤ 0.05`: the series alone.
#[inline(always)]
fn rotate_small(d: Rotation<f64>, delta: f64) -> Rotation<f64> {
    // Horner in x = δ² with the factorials' reciprocals (multiplications, not divisions).
    let x = delta * delta;
    turn(d, delta * poly(x, &SIN), poly(x, &COS))
}

/// `d` turned by the angle of sine `s` and cosine `c`.
#[inline(always)]
fn turn(d: Rotation<f64>, s: f64, c: f64) -> Rotation<f64> {
    [d[0] * c - d[1] * s, d[0] * s + d[1] * c]
}

/// Rotates each director `d_j` by `dt ω_j`, bit for bit as [`rotate`] one by one. When every
/// angle is small (as in any run that is not blowing up) the loop has no branch and the
/// compiler vectorises it.
#[multiversion(targets("x86_64+avx2"))]
pub fn rotate_all(directors: &mut [Rotation<f64>], omegas: &[f64], dt: f64) {
    let small = omegas
        .iter()
        .fold(true, |small, &w| small & ((dt * w).abs() <= SMALL));
    for (d, &w) in directors.iter_mut().zip(omegas) {
        *d = if small {
            rotate_small(*d, dt * w)
        } else {
            rotate(*d, dt * w)
        };
    }
}

#[cfg(test)]
mod tests {
    use super::{rotate, rotate_all};

    #[test]
    fn rotate_all_is_rotate_bit_for_bit() {
        let dt = 1e-5;
        let start: Vec<[f64; 2]> = (0..37)
            .map(|j| [f64::cos(j as f64), f64::sin(j as f64)])
            .collect();
        // All small (the branch-free loop), then one past the series' range (the fallback).
        for big in [None, Some(11)] {
            let omegas: Vec<f64> = (0..37)
                .map(|j| {
                    if Some(j) == big {
                        9_000.0
                    } else {
                        (j as f64 - 18.0) * 250.0
                    }
                })
                .collect();
            let mut all = start.clone();
            rotate_all(&mut all, &omegas, dt);
            for ((d, &w), got) in start.iter().zip(&omegas).zip(&all) {
                let expect = rotate(*d, dt * w);
                assert_eq!(got.map(f64::to_bits), expect.map(f64::to_bits), "ω = {w}");
            }
        }
    }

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
