//! One coefficient's Kalman filter: the coefficient `c` and its rate `ċ`, a model whose rate
//! decays at [`EstimatorSettings::rate_decay`] between corrections (the arm is damped: a shape
//! does not keep moving unseen) under a known acceleration `a` (the model's, [`super::motion`],
//! or none), driven by white acceleration of spectral density
//! [`EstimatorSettings::acceleration`], corrected by each frame's fit of `c`.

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

/// The transition over `dt` s of `c̈ = −λ ċ + a`: `c ← c + g ċ + h a`, `ċ ← e ċ + g a`, with
/// `e = e^{−λ dt}`, `g = (1 − e)/λ` and `h = (dt − g)/λ` (`dt` and `dt²/2` as `λ → 0`), `λ`
/// the tracks' [`EstimatorSettings::rate_decay`]: the same for every track over a period.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Step<T> {
    /// The step, s.
    pub dt: T,
    /// `(1 − e)/λ`, s.
    pub g: T,
    /// `e^{−λ dt}`.
    pub e: T,
    /// `(dt − g)/λ`, s².
    pub h: T,
}

impl<T: Real> Step<T> {
    /// The step of `dt` s.
    pub fn over(dt: T, settings: &EstimatorSettings<T>) -> Self {
        let decay = settings.rate_decay;
        let e = (-(decay * dt)).fast_exp();
        let (g, h) = if decay > T::zero() {
            let g = (T::one() - e) / decay;
            (g, (dt - g) / decay)
        } else {
            (dt, dt * dt * T::lit(0.5))
        };
        Self { dt, g, e, h }
    }
}

impl<T: Real> Track<T> {
    /// Zero, and certain (a run starts at rest on the straight arm).
    pub const ZERO: Self = Self {
        value: T::ZERO,
        rate: T::ZERO,
        covariance: [T::ZERO; 3],
    };

    /// The value and rate `dt` s ahead under a constant acceleration `a` (s⁻² per unit
    /// coefficient), without process noise.
    pub fn ahead(&self, dt: T, a: T, settings: &EstimatorSettings<T>) -> (T, T) {
        self.ahead_by(&Step::over(dt, settings), a)
    }

    /// [`Track::ahead`] by a step made once for many tracks.
    pub fn ahead_by(&self, step: &Step<T>, a: T) -> (T, T) {
        let Step { g, e, h, .. } = *step;
        (self.value + g * self.rate + h * a, e * self.rate + g * a)
    }

    /// Moves the estimate `dt` s ahead under a constant acceleration `a`, its covariance grown
    /// by the process noise (a known acceleration adds none).
    pub fn predict(&mut self, dt: T, a: T, settings: &EstimatorSettings<T>) {
        let step = Step::over(dt, settings);
        (self.value, self.rate) = self.ahead_by(&step, a);
        self.grow(&step, settings.acceleration);
    }

    /// [`Track::predict`] by symplectic Euler, by a step made once for many tracks: the rate
    /// first, then the value at the new rate, so that a stiff shape's oscillation under an
    /// acceleration taken at the step's start does not grow (stable for `ω dt < 2`; exact as
    /// `predict` is for `a = 0` in the rate, and within `g² − h` of it, `O(dt²)`, in the
    /// value).
    pub fn advance(&mut self, step: &Step<T>, a: T, settings: &EstimatorSettings<T>) {
        self.coast(step, a);
        self.grow(step, settings.acceleration);
    }

    /// [`Track::advance`] of the value and rate alone: how a correction moves on.
    pub fn coast(&mut self, step: &Step<T>, a: T) {
        self.rate = step.e * self.rate + step.g * a;
        self.value += step.g * self.rate;
    }

    /// The covariance a step ahead: `F P Fᵀ` with `F = [[1, g], [0, e]]`, then the
    /// white-acceleration noise of spectral density `q`.
    fn grow(&mut self, step: &Step<T>, q: T) {
        let Step { dt, g, e, .. } = *step;
        let [pcc, pcr, prr] = self.covariance;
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
            t.predict(dt, 0.0, &s);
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
        t.predict(0.125, 0.0, &s);
        let e = (-1.0f64).exp();
        assert!((t.rate - e).abs() < 1e-15);
        assert!((t.value - (1.0 - e) / 8.0).abs() < 1e-15);
        assert!(t.covariance[0] > 0.0 && t.covariance[2] > 0.0);
    }

    /// Under a constant acceleration the prediction is the exact solution of
    /// `c̈ = −λ ċ + a` (the rate tends to `a/λ`; without decay the value moves by `a t²/2`),
    /// and symplectic Euler's steps converge on it.
    #[test]
    fn a_known_acceleration_is_integrated_exactly() {
        let s = settings();
        let (a, dt) = (3.0, 0.25);
        let lambda = s.rate_decay;
        let rate = a / lambda * (1.0 - (-lambda * dt).exp());
        let value = a / lambda * (dt - (1.0 - (-lambda * dt).exp()) / lambda);
        let mut once = Track::<f64>::ZERO;
        once.predict(dt, a, &s);
        // Closed form: round-off of a few operations on values of 0.3.
        assert!((once.rate - rate).abs() < 1e-15 && (once.value - value).abs() < 1e-15);
        let mut steps = Track::<f64>::ZERO;
        let n = 1000;
        let step = Step::over(dt / n as f64, &s);
        for _ in 0..n {
            steps.advance(&step, a, &s);
        }
        // Symplectic Euler's rate is exact for a constant acceleration (measured 3.9e-15 off);
        // its value is first order in the step, measured 1.3e-5 off (below `a dt dt/n / 2` =
        // 9.4e-5, the bound without decay).
        assert!((steps.rate - rate).abs() < 4e-14, "{steps:?}");
        assert!((steps.value - value).abs() < 1e-4, "{steps:?} {value}");
        let free = EstimatorSettings {
            rate_decay: 0.0,
            ..s
        };
        let mut t = Track::<f64>::ZERO;
        t.predict(dt, a, &free);
        assert!((t.value - a * dt * dt / 2.0).abs() < 1e-15 && (t.rate - a * dt).abs() < 1e-15);
    }
}
