//! `[integral]`: integral action (docs/MODEL.md §8), off by default (the paper's law, bit for
//! bit): on the state, a disturbance observer on the arm's momentum; on sensors, the arm's
//! stiffness, strength and damping scales learnt by the estimator.
//!
//! ```toml
//! [integral]
//! enabled = true
//! gain = 20.0      # s⁻¹
//! tip_gain = 6.0   # s⁻¹: the tip's trim (on the state; 0, the default, leaves it off)
//! ```

use serde::{Deserialize, Serialize};

use super::validate::invalid;
use super::{ScenarioError, SensingSpec};

/// The `[integral]` table.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IntegralSpec {
    /// Whether the law cancels the observer's estimate too. Default false.
    pub enabled: bool,
    /// The rate at which it follows the model's error, s⁻¹: on the state the observer's gain
    /// `K` (`controller::integral::IntegralSettings::gain`), on sensors the scales' `k`
    /// (`controller::estimate::EstimatorSettings::adaptation`). Default 20.
    pub gain: f64,
    /// The tip's trim's gain `k`, s⁻¹ (`controller::trim`): the rate at which the design's
    /// activations follow the tip's error in reach phases. 0 (the default) leaves it off.
    pub tip_gain: f64,
}

impl IntegralSpec {
    /// The largest gain, s⁻¹.
    pub const MAX_GAIN: f64 = 1e4;

    /// Whether the tip's trim runs: the integral action on, with a positive `tip_gain`.
    pub fn trims(&self) -> bool {
        self.enabled && self.tip_gain > 0.0
    }

    /// Whether the table is as if absent (nothing written back).
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }

    /// Checks the gain, and that the controller can run it: on the state (the observer on its
    /// momentum) or on sensors whose estimator predicts with the model's motion (the scales
    /// are learnt from that prediction's corrections); not on the exact state fitted through
    /// the shapes, which has neither (measured, the observer there ends the first target 150 mm
    /// off; docs/MODEL.md §8).
    pub(super) fn validate(&self, sensing: &SensingSpec) -> Result<(), ScenarioError> {
        if self.enabled && sensing.estimate && !sensing.reads() {
            return invalid(
                "`[integral]` does not run on `[sensing] estimate` (the exact state fitted \
                 through the shapes): it runs on the state itself or on sensors \
                 (docs/MODEL.md §8)"
                    .into(),
            );
        }
        if self.enabled && sensing.reads() && !sensing.motion {
            return invalid(
                "`[integral]` on sensors needs `[sensing] motion = true`: the arm's scales are \
                 learnt from what the frames correct of the model's motion (docs/MODEL.md §8.2)"
                    .into(),
            );
        }
        if !(self.gain.is_finite() && self.gain > 0.0 && self.gain <= Self::MAX_GAIN) {
            return invalid(format!(
                "`integral.gain` = {} s⁻¹ must be positive and at most {}",
                self.gain,
                Self::MAX_GAIN
            ));
        }
        if self.trims() && sensing.reads() {
            return invalid(
                "`integral.tip_gain`: the tip's trim runs on the arm's state, not yet on \
                 sensors (there the integral action is the estimator's scales, docs/MODEL.md \
                 §8.2); set it to 0"
                    .into(),
            );
        }
        if !(self.tip_gain.is_finite() && self.tip_gain >= 0.0 && self.tip_gain <= Self::MAX_GAIN) {
            return invalid(format!(
                "`integral.tip_gain` = {} s⁻¹ must be at least 0 and at most {}",
                self.tip_gain,
                Self::MAX_GAIN
            ));
        }
        Ok(())
    }
}

impl Default for IntegralSpec {
    fn default() -> Self {
        Self {
            enabled: false,
            gain: 20.0,
            tip_gain: 0.0,
        }
    }
}
