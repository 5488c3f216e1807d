//! `[integral]`: integral action, a disturbance observer on the arm's momentum (docs/MODEL.md
//! §8); off by default (the paper's law, bit for bit).
//!
//! ```toml
//! [integral]
//! enabled = true
//! gain = 20.0    # s⁻¹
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
    /// The observer's gain `K`, s⁻¹ (`controller::integral::IntegralSettings::gain`).
    pub gain: f64,
}

impl IntegralSpec {
    /// The largest gain, s⁻¹.
    pub const MAX_GAIN: f64 = 1e4;

    /// Whether the table is as if absent (nothing written back).
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }

    /// Checks the gain, and that the controller reads the state: the observer needs the
    /// arm's momentum, which the estimator's tracks do not give well enough yet (measured, on
    /// markers at σ = 0.15 mm a 20 % softer arm ends the first target 243 mm off with it and
    /// 42 mm without; docs/MODEL.md §8).
    pub(super) fn validate(&self, sensing: &SensingSpec) -> Result<(), ScenarioError> {
        if self.enabled && (sensing.reads() || sensing.estimate) {
            return invalid(
                "`[integral]` needs the plant's state: it does not run with `[sensing]` sensors \
                 or `estimate` yet (docs/MODEL.md §8)"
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
        Ok(())
    }
}

impl Default for IntegralSpec {
    fn default() -> Self {
        Self {
            enabled: false,
            gain: 20.0,
        }
    }
}
