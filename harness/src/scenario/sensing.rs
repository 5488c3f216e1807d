//! `[sensing]`: what the controller is given of the plant (docs/MODEL.md §7). By default the
//! plant's state itself (`full`, today's loop, bit for bit); `markers` and `strain` send a
//! sensors' reading instead, which the controller's estimator turns into the state the law
//! needs.
//!
//! ```toml
//! [sensing]
//! model = "markers"        # "full" (default), "markers" or "strain"
//! count = 10               # sensors (at most 16)
//! position_noise = 1.5e-4  # σ of a marker's coordinates, m
//! rate = 120.0             # frames a second
//! ```
//!
//! The readings are made on the plant's side of the loop (seeded, [`crate::sensing`]), so that
//! an in-process, a HIL and a PIL run of one scenario see the same stream.

use serde::{Deserialize, Serialize};

use super::ScenarioError;
use super::validate::invalid;
use controller::estimate::{EstimatorSettings, MAX_SENSORS};

/// What the controller is given of the plant.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SensingModel {
    /// The plant's state (through `[sensor]`'s perturbations, if any).
    #[default]
    Full,
    /// Markers on the centre line at rest arclengths: positions, and angles if `angles`.
    Markers,
    /// Strain sensors over spans of the arm: mean curvatures, and stretches if `stretch`.
    Strain,
}

/// The `[sensing]` table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensingSpec {
    /// What the controller is given. Default `full`.
    pub model: SensingModel,
    /// `full`: the controller still fits the exact state onto its estimator's shapes (to
    /// measure what the shapes alone cost). Default false.
    pub estimate: bool,
    /// Sensors, 1 to 16. Default 10.
    pub count: usize,
    /// Markers: each one's rest arclength as a fraction of `L0`, in (0, 1]; strain sensors:
    /// each span's end, ascending, the first span starting at the base. Default `k/count`,
    /// `k = 1 … count` (the tip among the markers; spans tiling the arm).
    pub places: Vec<f64>,
    /// Markers also give the arm's angle where they sit. Default false.
    pub angles: bool,
    /// Strain sensors also give their span's mean stretch. Default false.
    pub stretch: bool,
    /// σ of a marker's coordinates, m.
    pub position_noise: f64,
    /// σ of a marker's angle, rad.
    pub angle_noise: f64,
    /// σ of a strain sensor's mean curvature, m⁻¹.
    pub curvature_noise: f64,
    /// σ of a strain sensor's mean stretch.
    pub stretch_noise: f64,
    /// Frames a second, at most one a control period. Default 120.
    pub rate: f64,
    /// From a frame being taken to the controller having it, s (rounded to control periods).
    /// Default 0.
    pub latency: f64,
    /// The probability that a sensor is missing from a frame. Default 0.
    pub dropout: f64,
    /// A window `[start, end)` of simulated time (s) in which the `occluded` sensors are
    /// missing. Default none.
    pub occlusion: Option<[f64; 2]>,
    /// The sensors an occlusion hides, by index. Default: all.
    pub occluded: Option<Vec<usize>>,
    /// How long the controller may go without an accepted frame before the run stops with
    /// the muscles relaxed, s. Default the estimator's (`EstimatorSettings::timeout`).
    pub timeout: f64,
    /// The estimator's process noise: the spectral density of its shapes' accelerations
    /// (coefficient² s⁻³). Smaller trusts the frames less and smooths more. Default the
    /// estimator's (`EstimatorSettings::acceleration`).
    pub acceleration: f64,
    /// Whether the estimator predicts between frames with the model's own motion of its
    /// shapes under the law's activations (`EstimatorSettings::motion`, docs/MODEL.md §7.3);
    /// false: a rate that only decays. Default true.
    pub motion: bool,
    /// What the estimator's shapes miss of a moving arm as a marker's coordinates see it, m,
    /// weighed with the noise in quadrature. Default the estimator's
    /// (`EstimatorSettings::shape_error`).
    pub position_shape_error: f64,
    /// The same as a strain sensor's mean curvature sees it, m⁻¹. Default the estimator's.
    pub curvature_shape_error: f64,
    /// Seed of the noise and the dropouts.
    pub seed: u64,
}

impl Default for SensingSpec {
    fn default() -> Self {
        // The estimator's own defaults; the period does not enter these.
        let estimator = EstimatorSettings::<f64>::new(1e-3);
        Self {
            model: SensingModel::Full,
            estimate: false,
            count: 10,
            places: Vec::new(),
            angles: false,
            stretch: false,
            position_noise: 0.0,
            angle_noise: 0.0,
            curvature_noise: 0.0,
            stretch_noise: 0.0,
            rate: 120.0,
            latency: 0.0,
            dropout: 0.0,
            occlusion: None,
            occluded: None,
            timeout: estimator.timeout,
            acceleration: estimator.acceleration,
            motion: estimator.motion,
            position_shape_error: estimator.shape_error[0],
            curvature_shape_error: estimator.shape_error[1],
            seed: 0,
        }
    }
}

impl SensingSpec {
    /// Whether this is today's loop: the state itself, not through the estimator.
    pub fn is_full(&self) -> bool {
        *self
            == Self {
                seed: self.seed,
                ..Self::default()
            }
    }

    /// Whether the controller gets a reading (markers or strain sensors).
    pub fn reads(&self) -> bool {
        self.model != SensingModel::Full
    }

    /// The sensors' places as fractions of `L0`: `places`, or `k/count`.
    pub fn fractions(&self) -> Vec<f64> {
        if self.places.is_empty() {
            (1..=self.count)
                .map(|k| k as f64 / self.count as f64)
                .collect()
        } else {
            self.places.clone()
        }
    }

    /// Checks every key; `control_period` bounds the rate.
    pub(super) fn validate(&self, control_period: f64) -> Result<(), ScenarioError> {
        if !(1..=MAX_SENSORS).contains(&self.count) {
            return invalid(format!(
                "`sensing.count` = {} must be 1 to {MAX_SENSORS}",
                self.count
            ));
        }
        self.validate_places()?;
        for (key, v) in [
            ("position_noise", self.position_noise),
            ("angle_noise", self.angle_noise),
            ("curvature_noise", self.curvature_noise),
            ("stretch_noise", self.stretch_noise),
        ] {
            if !(v.is_finite() && (0.0..=1e3).contains(&v)) {
                return invalid(format!("`sensing.{key}` = {v} must be in [0, 1000]"));
            }
        }
        let max_rate = 1.0 / control_period;
        if !(self.rate.is_finite() && self.rate > 0.0 && self.rate <= max_rate * (1.0 + 1e-9)) {
            return invalid(format!(
                "`sensing.rate` = {} must be positive and at most one frame a control period \
                 ({max_rate} Hz)",
                self.rate
            ));
        }
        if !(self.latency.is_finite() && (0.0..=1.0).contains(&self.latency)) {
            return invalid(format!(
                "`sensing.latency` = {} s must be in [0, 1]",
                self.latency
            ));
        }
        if !(self.dropout.is_finite() && (0.0..=1.0).contains(&self.dropout)) {
            return invalid(format!(
                "`sensing.dropout` = {} must be a probability",
                self.dropout
            ));
        }
        if !(self.acceleration.is_finite() && self.acceleration > 0.0) {
            return invalid(format!(
                "`sensing.acceleration` = {} must be positive",
                self.acceleration
            ));
        }
        let shape_errors = [
            ("position_shape_error", self.position_shape_error),
            ("curvature_shape_error", self.curvature_shape_error),
        ];
        for (key, e) in shape_errors {
            if !(e.is_finite() && e >= 0.0) {
                return invalid(format!(
                    "`sensing.{key}` = {e} must be finite and not negative"
                ));
            }
        }
        if !(self.timeout.is_finite() && self.timeout > 0.0 && self.timeout <= 10.0) {
            return invalid(format!(
                "`sensing.timeout` = {} s must be in (0, 10]",
                self.timeout
            ));
        }
        self.validate_occlusion()
    }

    /// The places: as many as the sensors, in (0, 1], ascending for strain spans.
    fn validate_places(&self) -> Result<(), ScenarioError> {
        let places = self.fractions();
        if places.len() != self.count {
            return invalid(format!(
                "`sensing.places` has {} entries for {} sensors",
                places.len(),
                self.count
            ));
        }
        let strain = self.model == SensingModel::Strain;
        let mut previous = 0.0;
        for &p in &places {
            if !(p.is_finite() && p > 0.0 && p <= 1.0) || (strain && p <= previous) {
                return invalid(format!(
                    "`sensing.places` must be fractions of the arm in (0, 1]{}, got {places:?}",
                    if strain { ", ascending" } else { "" }
                ));
            }
            previous = p;
        }
        Ok(())
    }

    /// The occlusion window and the sensors it hides.
    fn validate_occlusion(&self) -> Result<(), ScenarioError> {
        if let Some([start, end]) = self.occlusion {
            if !(start.is_finite() && end.is_finite() && 0.0 <= start && start < end) {
                return invalid(format!(
                    "`sensing.occlusion` = [{start}, {end}] must be a window of time"
                ));
            }
        }
        if let Some(hidden) = &self.occluded {
            if let Some(&k) = hidden.iter().find(|&&k| k >= self.count) {
                return invalid(format!(
                    "`sensing.occluded` names sensor {k} of {}",
                    self.count
                ));
            }
        }
        Ok(())
    }
}
