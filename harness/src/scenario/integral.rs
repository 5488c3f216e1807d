//! `[integral]`: integral action, a disturbance observer on the arm's momentum (docs/MODEL.md
//! §8); off by default (the paper's law, bit for bit).
//!
//! ```toml
//! [integral]
//! enabled = true
//! gain = 50.0    # s⁻¹
//! ```

use serde::{Deserialize, Serialize};

use super::ScenarioError;
use super::validate::invalid;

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

    /// Checks the gain.
    pub(super) fn validate(&self) -> Result<(), ScenarioError> {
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
            gain: 50.0,
        }
    }
}
