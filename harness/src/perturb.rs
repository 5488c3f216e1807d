//! What stands between the plant and the controller in the loop itself, so that every mode
//! (in process, HIL, PIL) sees the same perturbed stream for the same seed: the sensors'
//! Gaussian noise, their quantisation and a delay of whole control periods on the measured
//! state ([`Sensor`]), and Gaussian noise on the applied activations ([`Actuator`]). With the
//! scenario's defaults both are off and pass the state and the activations through untouched.

use std::collections::VecDeque;

use controller::model::{Activations, MUSCLES};
use plant::RodState;
use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, Normal};

use crate::scenario::{ActuatorSpec, SensorSpec};

/// The measured state: the plant's, with noise (then quantisation) per quantity, delayed.
pub struct Sensor {
    spec: SensorSpec,
    rng: StdRng,
    /// The last `delay + 1` measurements, oldest first.
    line: VecDeque<RodState>,
}

impl Sensor {
    /// Sensors as `spec` says, their noise from its seed.
    pub fn new(spec: &SensorSpec) -> Self {
        Self {
            spec: *spec,
            rng: StdRng::seed_from_u64(spec.seed),
            line: VecDeque::new(),
        }
    }

    /// What the controller is given for the plant's state `truth` this period: `truth` itself
    /// with ideal sensors; otherwise the measurement of `delay` periods ago (the first one
    /// until there is such a period).
    pub fn measure<'a>(&'a mut self, truth: &'a RodState) -> &'a RodState {
        if self.spec.is_ideal() {
            return truth;
        }
        let mut measured = truth.clone();
        let s = self.spec;
        perturb(
            &mut self.rng,
            measured.positions.as_flattened_mut(),
            s.position_noise,
            s.position_step,
        );
        perturb(
            &mut self.rng,
            measured.velocities.as_flattened_mut(),
            s.velocity_noise,
            0.0,
        );
        perturb(
            &mut self.rng,
            &mut measured.thetas,
            s.angle_noise,
            s.angle_step,
        );
        perturb(
            &mut self.rng,
            &mut measured.omegas,
            s.angular_velocity_noise,
            0.0,
        );
        if self.line.len() > s.delay as usize {
            self.line.pop_front();
        }
        self.line.push_back(measured);
        &self.line[0]
    }
}

/// Adds Gaussian noise of deviation `sigma` to each of `values`, then rounds each to a
/// multiple of `step` (neither if zero).
fn perturb(rng: &mut StdRng, values: &mut [f64], sigma: f64, step: f64) {
    if let Some(noise) = normal(sigma) {
        for v in values.iter_mut() {
            *v += noise.sample(rng);
        }
    }
    if step > 0.0 {
        for v in values.iter_mut() {
            *v = (*v / step).round() * step;
        }
    }
}

/// Gaussian noise of deviation `sigma`; `None` for zero (no noise).
fn normal(sigma: f64) -> Option<Normal<f64>> {
    (sigma > 0.0)
        .then(|| Normal::new(0.0, sigma).ok())
        .flatten()
}

/// The applied activations: the controller's, with Gaussian noise, kept in [0, 1].
pub struct Actuator {
    noise: Option<Normal<f64>>,
    rng: StdRng,
}

impl Actuator {
    /// Actuators as `spec` says, their noise from its seed.
    pub fn new(spec: &ActuatorSpec) -> Self {
        Self {
            noise: normal(spec.noise),
            rng: StdRng::seed_from_u64(spec.seed),
        }
    }

    /// The activations the muscles get for the controller's `u`.
    pub fn apply(&mut self, u: Activations<f64>) -> Activations<f64> {
        let Some(noise) = self.noise else {
            return u;
        };
        core::array::from_fn::<f64, MUSCLES, _>(|i| {
            (u[i] + noise.sample(&mut self.rng)).clamp(0.0, 1.0)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state(x: f64) -> RodState {
        RodState {
            positions: vec![[x, 0.0]; 3],
            velocities: vec![[0.0; 2]; 3],
            thetas: vec![0.0; 3],
            omegas: vec![0.0; 3],
        }
    }

    #[test]
    fn ideal_sensors_pass_the_state_through() {
        let mut s = Sensor::new(&SensorSpec::default());
        let truth = state(0.3);
        assert!(std::ptr::eq(s.measure(&truth), &truth));
    }

    /// A delay of 2 periods gives the first state until period 2, then the state of two
    /// periods before; quantisation rounds to its step.
    #[test]
    fn the_delay_line_and_the_quantiser() {
        let spec = SensorSpec {
            delay: 2,
            position_step: 0.25,
            ..SensorSpec::default()
        };
        let mut s = Sensor::new(&spec);
        let seen: Vec<f64> = [0.1, 0.6, 1.1, 1.6, 2.1]
            .iter()
            .map(|&x| s.measure(&state(x)).positions[0][0])
            .collect();
        assert_eq!(seen, [0.0, 0.0, 0.0, 0.5, 1.0]);
    }

    /// Noise has the asked deviation, the same for the same seed and different for another.
    /// Over 30,000 samples the estimate of σ itself scatters by 1/√(2n) ≈ 0.4 %: the bound of
    /// 2 % is five of those.
    #[test]
    fn noise_is_seeded_and_of_the_asked_size() {
        let spec = |seed| SensorSpec {
            angle_noise: 1e-3,
            seed,
            ..SensorSpec::default()
        };
        let truth = RodState {
            thetas: vec![0.0; 30_000],
            ..state(0.0)
        };
        let (mut a, mut b, mut c) = (
            Sensor::new(&spec(1)),
            Sensor::new(&spec(1)),
            Sensor::new(&spec(2)),
        );
        let ta = a.measure(&truth).thetas.clone();
        assert_eq!(&ta, &b.measure(&truth).thetas);
        assert_ne!(&ta, &c.measure(&truth).thetas);
        let sd = (ta.iter().map(|v| v * v).sum::<f64>() / ta.len() as f64).sqrt();
        assert!((sd / 1e-3 - 1.0).abs() < 0.02, "{sd}");
    }

    #[test]
    fn actuator_noise_stays_in_the_box() {
        let mut a = Actuator::new(&ActuatorSpec {
            noise: 0.5,
            seed: 3,
        });
        for _ in 0..1000 {
            assert!(
                a.apply([0.0; MUSCLES])
                    .iter()
                    .all(|u| (0.0..=1.0).contains(u))
            );
        }
        let mut ideal = Actuator::new(&ActuatorSpec::default());
        assert_eq!(ideal.apply([0.3; MUSCLES]), [0.3; MUSCLES]);
    }
}
