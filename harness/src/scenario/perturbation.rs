//! What makes a run differ from the ideal loop: a plant that is not the controller's model
//! ([`PlantSpec`]), sensors between its state and the controller ([`SensorSpec`]) and noisy
//! muscles ([`ActuatorSpec`]); all off by default. They are applied in [`crate::setup`] and
//! [`crate::perturb`].

use serde::{Deserialize, Serialize};

use super::ScenarioError;
use super::validate::invalid;

/// The plant's parameters as factors of the controller's model (1: the same), so that the
/// controller runs against a plant that is not its model. The muscles' strength comes per
/// group of the model's parameters: the longitudinal muscles (top and bottom share one
/// `n_max`) and the transverse ones.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlantSpec {
    /// × Young's modulus E.
    pub youngs_modulus: f64,
    /// × the shear modulus G.
    pub shear_modulus: f64,
    /// × the density ρ.
    pub density: f64,
    /// × the damping rate γ.
    pub damping: f64,
    /// × both radii (base and tip).
    pub radii: f64,
    /// × the longitudinal muscles' `n_max`.
    pub longitudinal_strength: f64,
    /// × the transverse muscles' `n_max`.
    pub transverse_strength: f64,
    /// × Hill's force–length width σ.
    pub hill_width: f64,
}

impl Default for PlantSpec {
    fn default() -> Self {
        Self {
            youngs_modulus: 1.0,
            shear_modulus: 1.0,
            density: 1.0,
            damping: 1.0,
            radii: 1.0,
            longitudinal_strength: 1.0,
            transverse_strength: 1.0,
            hill_width: 1.0,
        }
    }
}

/// The range of a [`PlantSpec`] factor.
pub const PLANT_FACTORS: (f64, f64) = (0.1, 10.0);

impl PlantSpec {
    /// Whether every factor is 1.
    pub fn is_nominal(&self) -> bool {
        *self == Self::default()
    }

    /// The factors with their keys.
    fn factors(&self) -> [(&'static str, f64); 8] {
        [
            ("youngs_modulus", self.youngs_modulus),
            ("shear_modulus", self.shear_modulus),
            ("density", self.density),
            ("damping", self.damping),
            ("radii", self.radii),
            ("longitudinal_strength", self.longitudinal_strength),
            ("transverse_strength", self.transverse_strength),
            ("hill_width", self.hill_width),
        ]
    }

    /// The plant's arm: the controller's `model` with these factors applied.
    pub fn arm(&self, model: &controller::ArmParams) -> controller::ArmParams {
        let mut arm = *model;
        arm.youngs_modulus *= self.youngs_modulus;
        arm.shear_modulus *= self.shear_modulus;
        arm.density *= self.density;
        arm.base_radius *= self.radii;
        arm.tip_radius *= self.radii;
        arm.muscles.longitudinal_max_stress *= self.longitudinal_strength;
        arm.muscles.transverse_max_stress *= self.transverse_strength;
        arm.muscles.hill.width *= self.hill_width;
        arm
    }

    /// Checks every factor.
    pub(super) fn validate(&self) -> Result<(), ScenarioError> {
        let (lo, hi) = PLANT_FACTORS;
        for (key, v) in self.factors() {
            if !(v.is_finite() && (lo..=hi).contains(&v)) {
                return invalid(format!(
                    "`plant.{key}` = {v} must be a factor in [{lo}, {hi}]"
                ));
            }
        }
        Ok(())
    }
}

/// The sensors: Gaussian noise of a deviation per quantity, then quantisation to a step, and
/// a delay of whole control periods, all from one seed (see [`crate::perturb`]). Zero is off.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct SensorSpec {
    /// σ of the free-node positions, m.
    pub position_noise: f64,
    /// σ of the element angles, rad.
    pub angle_noise: f64,
    /// σ of the free-node velocities, m/s.
    pub velocity_noise: f64,
    /// σ of the element angular velocities, rad/s.
    pub angular_velocity_noise: f64,
    /// Quantisation step of the positions, m.
    pub position_step: f64,
    /// Quantisation step of the angles, rad.
    pub angle_step: f64,
    /// Control periods between a measurement and the answer that uses it.
    pub delay: u32,
    /// Seed of the noise.
    pub seed: u64,
}

/// The longest sensor delay, control periods.
pub const MAX_DELAY: u32 = 1000;

impl SensorSpec {
    /// Whether the sensors are ideal (no noise, no quantisation, no delay).
    pub fn is_ideal(&self) -> bool {
        Self { seed: 0, ..*self } == Self::default()
    }

    /// Checks every setting.
    pub(super) fn validate(&self) -> Result<(), ScenarioError> {
        for (key, v) in [
            ("position_noise", self.position_noise),
            ("angle_noise", self.angle_noise),
            ("velocity_noise", self.velocity_noise),
            ("angular_velocity_noise", self.angular_velocity_noise),
            ("position_step", self.position_step),
            ("angle_step", self.angle_step),
        ] {
            if !(v.is_finite() && (0.0..=1.0).contains(&v)) {
                return invalid(format!("`sensor.{key}` = {v} must be in [0, 1]"));
            }
        }
        if self.delay > MAX_DELAY {
            return invalid(format!(
                "`sensor.delay` = {} is more than {MAX_DELAY} control periods",
                self.delay
            ));
        }
        Ok(())
    }
}

/// The muscles' actuation: Gaussian noise on each applied activation (kept in [0, 1]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct ActuatorSpec {
    /// σ of each activation's noise.
    pub noise: f64,
    /// Seed of the noise.
    pub seed: u64,
}

impl ActuatorSpec {
    /// Whether the muscles get exactly the controller's activations.
    pub fn is_exact(&self) -> bool {
        self.noise == 0.0
    }

    /// Checks every setting.
    pub(super) fn validate(&self) -> Result<(), ScenarioError> {
        if !(self.noise.is_finite() && (0.0..=1.0).contains(&self.noise)) {
            return invalid(format!(
                "`actuator.noise` = {} must be in [0, 1]",
                self.noise
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    /// A `[plant]` table changes the plant's arm by its factors and nothing else; unset factors
    /// stay 1.
    #[test]
    fn plant_factors_apply_to_the_plant_s_arm() {
        let s = Scenario::parse(
            "duration = 1.0\n[plant]\nyoungs_modulus = 1.2\nhill_width = 0.5\n\
             [[phases]]\nstart = 0.0\nreach = [0.1, 0.1]",
        )
        .unwrap();
        let model = controller::ArmParams::default();
        let arm = s.plant.arm(&model);
        assert_eq!(arm.youngs_modulus, 1.2 * model.youngs_modulus);
        assert_eq!(arm.muscles.hill.width, 0.5 * model.muscles.hill.width);
        assert_eq!(arm.shear_modulus, model.shear_modulus);
        assert_eq!(
            arm.muscles.longitudinal_max_stress,
            model.muscles.longitudinal_max_stress
        );
        assert_eq!(PlantSpec::default().arm(&model), model);
    }
}
