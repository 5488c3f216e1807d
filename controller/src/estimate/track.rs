//! One coefficient's Kalman filter: the coefficient `c` and its rate `ċ`, a constant-rate
//! model whose rate decays at [`EstimatorSettings::rate_decay`] between corrections (the arm
//! is damped: a shape does not keep moving unseen), driven by white acceleration of spectral
//! density [`EstimatorSettings::acceleration`], corrected by each frame's fit of `c`.

use super::EstimatorSettings;
use crate::Real;

/// A coefficient's estimate and its covariance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Track<T> {
    /// The coefficient.
    pub value: T,
    /// Its rate, per s.
    pub rate: T,
    /// The covariance of `(value, rate)`: `[var c, cov(c, ċ), var ċ]`.
    pub covariance: [T; 3],
}

impl<T: Real> Track<T> {
    /// Zero, and certain (a run starts at rest on the straight arm).
    pub const ZERO: Self = Self {
        value: T::ZERO,
        rate: T::ZERO,
        covariance: [T::ZERO; 3],
    };

    /// The transition over `dt` s: `c ← c + g ċ`, `ċ ← e ċ`, with `e = e^{−λ dt}` and
    /// `g = (1 − e)/λ` (`dt` as `λ → 0`).
    fn transition(dt: T, settings: &EstimatorSettings<T>) -> (T, T) {
        let decay = settings.rate_decay;
        let e = (-(decay * dt)).fast_exp();
        let g = if decay > T::zero() {
            (T::one() - e) / decay
        } else {
            dt
        };
        (g, e)
    }

    /// The value and rate `dt` s ahead, without process noise.
    pub fn ahead(&self, dt: T, settings: &EstimatorSettings<T>) -> (T, T) {
        let (g, e) = Self::transition(dt, settings);
        (self.value + g * self.rate, e * self.rate)
    }

    /// Moves the estimate `dt` s ahead, its covariance grown by the process noise.
    pub fn predict(&mut self, dt: T, settings: &EstimatorSettings<T>) {
        let (g, e) = Self::transition(dt, settings);
        (self.value, self.rate) = self.ahead(dt, settings);
        let [pcc, pcr, prr] = self.covariance;
        // F P Fᵀ with F = [[1, g], [0, e]], then the white-acceleration noise.
        let q = settings.acceleration;
        let (dt2, dt3) = (dt * dt, dt * dt * dt);
        self.covariance = [
            pcc + T::lit(2.0) * g * pcr + g * g * prr + q * dt3 / T::lit(3.0),
            e * (pcr + g * prr) + q * dt2 * T::lit(0.5),
            e * e * prr + q * dt,
        ];
    }

    /// Starts from a first measurement `z` of the value, of variance `r`, at rest: a frame
    /// says where the arm is, not how fast it moves.
    pub fn start(&mut self, z: T, r: T) {
        *self = Self {
            value: z,
            rate: T::zero(),
            covariance: [r, T::zero(), T::zero()],
        };
    }

    /// Corrects the estimate with a measurement `z` of the value of variance `r`.
    pub fn correct(&mut self, z: T, r: T) {
        let [pcc, pcr, prr] = self.covariance;
        let s = pcc + r;
        if !(s > T::zero() && s.is_finite() && z.is_finite()) {
            return;
        }
        let (kc, kr) = (pcc / s, pcr / s);
        let innovation = z - self.value;
        self.value += kc * innovation;
        self.rate += kr * innovation;
        self.covariance = [(T::one() - kc) * pcc, (T::one() - kc) * pcr, prr - kr * pcr];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings() -> EstimatorSettings<f64> {
        EstimatorSettings::new(1e-3)
    }

    /// A coefficient moving at a constant rate, measured exactly at 120 Hz, is followed: the
    /// filter's value and rate converge on the truth.
    #[test]
    fn a_constant_rate_is_followed() {
        let s = EstimatorSettings {
            rate_decay: 0.0,
            ..settings()
        };
        let mut t = Track::<f64>::ZERO;
        t.covariance = [1.0, 0.0, 100.0];
        let dt = 1.0 / 120.0;
        for k in 1..=240 {
            t.predict(dt, &s);
            t.correct(0.5 * k as f64 * dt, 1e-8);
        }
        assert!((t.value - 1.0).abs() < 1e-6, "{t:?}");
        // The rate's own error after 2 s of exact data: ≈ 1e-4 of it; 1e-3 is 10× that.
        assert!((t.rate - 0.5).abs() < 5e-4, "{t:?}");
    }

    /// Without corrections the rate decays at `rate_decay` and the value moves by its
    /// integral; the covariance only grows.
    #[test]
    fn a_prediction_decays_the_rate_and_grows_the_covariance() {
        let s = settings();
        let mut t = Track::<f64> {
            value: 0.0,
            rate: 1.0,
            covariance: [0.0; 3],
        };
        t.predict(0.125, &s);
        let e = (-1.0f64).exp();
        assert!((t.rate - e).abs() < 1e-15);
        assert!((t.value - (1.0 - e) / 8.0).abs() < 1e-15);
        assert!(t.covariance[0] > 0.0 && t.covariance[2] > 0.0);
    }
}
