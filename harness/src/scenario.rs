//! Experiment scenarios: TOML files with defaults, validated with clear errors.
//!
//! ```toml
//! name = "reach-two-targets"
//! duration = 4.0          # s
//! hill = true
//! [[phases]]
//! start = 0.0             # s
//! reach = [0.10, 0.12]    # m
//! ```
//!
//! A grasp scenario has a `[disc]` table (`centre`, `radius` in m) and phases with
//! `grasp = true`. Optional keys and their defaults: `dt` (1e-5 s), `control_period` (1e-3 s,
//! a whole number of steps), `damping` (8 s⁻¹), `couple_weight` (1e4 m⁻²), `contact_stiffness`
//! (1e6 Pa), `contact_damping` (10 N·s/m²), `muscle_strength` (1: a uniform scale of both
//! groups' `n_max`, in (0, [`MAX_STRENGTH`]]), `controller_elements` (the plant's 100: the
//! controller's grid, one of [`crate::grid::GRIDS`]). A `[plant]` table ([`PlantSpec`]) makes the
//! plant differ from the controller's model by factors of its parameters; `[sensor]`
//! ([`SensorSpec`]: noise, quantisation, delay) and `[actuator]` ([`ActuatorSpec`]: noise)
//! perturb the loop.
//!
//! Limits, checked before anything runs: `name` is 1–64 letters, digits, `-`, `_` or `.`, not
//! starting with `.` (it names the output folder, which stays inside the output root);
//! `duration` at most [`MAX_DURATION`] s and at least one control period; at most
//! [`MAX_PLANT_STEPS`] plant steps; targets and the disc's centre finite and within
//! 10 rest lengths of the base (a target merely out of reach is designed and reported as such).

use std::path::Path;

use controller::design::Task;
use controller::law::LawSettings;
use controller::math::Vector;
use plant::{Damping, Disc, PlantConfig};
use serde::{Deserialize, Serialize};

/// The reach experiment of docs/MODEL.md §6.1, the default of `harness run`.
pub const REACH: &str = include_str!("../../scenarios/reach.toml");

/// The longest scenario, s of simulated time: the run keeps its trace (about 120 bytes a
/// control period) for the figures, 72 MB at this length and a 1 ms period.
pub const MAX_DURATION: f64 = 600.0;

/// The most plant steps a scenario may take (`duration / dt`): about 6 minutes of wall time
/// for the plant at N = 100.
pub const MAX_PLANT_STEPS: f64 = 1e8;

/// The largest `muscle_strength`.
pub const MAX_STRENGTH: f64 = 10.0;

/// The longest scenario name (it names the output folder).
pub const MAX_NAME: usize = 64;

/// A rigid disc in the plane.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiscSpec {
    /// Centre, m.
    pub centre: Vector<f64>,
    /// Radius, m.
    pub radius: f64,
}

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

    fn validate(&self) -> Result<(), ScenarioError> {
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

    fn validate(&self) -> Result<(), ScenarioError> {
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

    fn validate(&self) -> Result<(), ScenarioError> {
        if !(self.noise.is_finite() && (0.0..=1.0).contains(&self.noise)) {
            return invalid(format!(
                "`actuator.noise` = {} must be in [0, 1]",
                self.noise
            ));
        }
        Ok(())
    }
}

/// One phase: from `start` on, the arm is controlled to one static design.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Phase {
    /// Start time, s.
    pub start: f64,
    /// A tip target, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reach: Option<Vector<f64>>,
    /// Grasp the scenario's disc.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grasp: Option<bool>,
}

/// A scenario as read from TOML.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// A name for the outputs.
    #[serde(default = "default_name")]
    pub name: String,
    /// Simulated duration, s.
    pub duration: f64,
    /// Hill's law on or off (plant, law and design alike).
    #[serde(default = "default_true")]
    pub hill: bool,
    /// A uniform scale of both muscle groups' maximum stresses `n_max` (plant, law and design
    /// alike); 1, the default, is the paper's table.
    #[serde(default = "default_strength", skip_serializing_if = "is_one")]
    pub muscle_strength: f64,
    /// Plant time step, s.
    #[serde(default = "default_dt")]
    pub dt: f64,
    /// Control period, s (a whole number of plant steps).
    #[serde(default = "default_period")]
    pub control_period: f64,
    /// Uniform damping rate γ, s⁻¹.
    #[serde(default = "default_damping")]
    pub damping: f64,
    /// Elements of the controller's model (its grid, one of [`crate::grid::GRIDS`]): the
    /// plant's state reaches it at these many nodes, as from that many sensors; the plant
    /// keeps [`crate::ELEMENTS`]. Default: the plant's.
    #[serde(
        default = "default_controller_elements",
        skip_serializing_if = "is_plant_grid"
    )]
    pub controller_elements: usize,
    /// The law's couple weight `w_θ`, m⁻².
    #[serde(default = "default_couple_weight")]
    pub couple_weight: f64,
    /// Contact stiffness per unit length, Pa.
    #[serde(default = "default_contact_stiffness")]
    pub contact_stiffness: f64,
    /// Contact damping per unit length, N·s/m².
    #[serde(default = "default_contact_damping")]
    pub contact_damping: f64,
    /// The disc (grasp scenarios; the plant touches it).
    #[serde(default)]
    pub disc: Option<DiscSpec>,
    /// The plant's true parameters where they differ from the controller's model (which
    /// stays nominal): all factors 1 by default.
    #[serde(default, skip_serializing_if = "PlantSpec::is_nominal")]
    pub plant: PlantSpec,
    /// The sensors between the plant and the controller: ideal by default.
    #[serde(default, skip_serializing_if = "SensorSpec::is_ideal")]
    pub sensor: SensorSpec,
    /// The muscles' actuation: exact by default.
    #[serde(default, skip_serializing_if = "ActuatorSpec::is_exact")]
    pub actuator: ActuatorSpec,
    /// The phases, in order of `start`; the first starts at 0.
    pub phases: Vec<Phase>,
}

fn default_name() -> String {
    "scenario".into()
}
fn default_true() -> bool {
    true
}
fn default_strength() -> f64 {
    1.0
}
fn is_one(v: &f64) -> bool {
    *v == 1.0
}
fn default_controller_elements() -> usize {
    crate::ELEMENTS
}
fn is_plant_grid(n: &usize) -> bool {
    *n == crate::ELEMENTS
}
fn default_dt() -> f64 {
    PlantConfig::DT
}
fn default_period() -> f64 {
    1e-3
}
fn default_damping() -> f64 {
    Damping::DEFAULT_RATE
}
fn default_couple_weight() -> f64 {
    LawSettings::<f64>::default().couple_weight
}
fn default_contact_stiffness() -> f64 {
    Disc::STIFFNESS
}
fn default_contact_damping() -> f64 {
    Disc::DAMPING
}

/// Why a scenario was refused.
#[derive(Debug)]
pub enum ScenarioError {
    /// The file could not be read.
    Io(String, std::io::Error),
    /// The TOML is malformed or has unknown or mistyped keys.
    Parse(String),
    /// A value is out of range; the text names it.
    Invalid(String),
}

impl std::fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Io(path, e) => write!(f, "cannot read scenario {path}: {e}"),
            Self::Parse(msg) => write!(f, "malformed scenario: {msg}"),
            Self::Invalid(msg) => write!(f, "invalid scenario: {msg}"),
        }
    }
}

impl std::error::Error for ScenarioError {}

impl Scenario {
    /// Reads and validates a scenario file.
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| ScenarioError::Io(path.display().to_string(), e))?;
        Self::parse(&text)
    }

    /// Parses and validates scenario text.
    pub fn parse(text: &str) -> Result<Self, ScenarioError> {
        let s: Self = toml::from_str(text).map_err(|e| ScenarioError::Parse(e.to_string()))?;
        s.validate()?;
        Ok(s)
    }

    /// The default scenario: the reach experiment.
    pub fn reach() -> Self {
        Self::parse(REACH).expect("the shipped reach scenario is valid")
    }

    /// Plant steps per control period.
    pub fn hold(&self) -> u64 {
        (self.control_period / self.dt).round() as u64
    }

    /// Control periods in the run.
    pub fn periods(&self) -> u64 {
        (self.duration / self.control_period).round() as u64
    }

    /// The design task of phase `p`.
    pub fn task(&self, p: usize) -> Task<f64> {
        let phase = &self.phases[p];
        match (phase.reach, self.disc) {
            (Some(target), _) => Task::reach(target),
            (None, Some(d)) => Task::grasp(d.centre, d.radius),
            (None, None) => unreachable!("validated: a grasp phase has a disc"),
        }
    }

    /// The phase in force at time `t` (s).
    pub fn phase_at(&self, t: f64) -> usize {
        self.phases
            .iter()
            .rposition(|p| p.start <= t + 1e-12)
            .unwrap_or(0)
    }

    fn validate(&self) -> Result<(), ScenarioError> {
        check_name(&self.name)?;
        self.validate_numbers()?;
        self.validate_timing()?;
        self.validate_phases()
    }

    /// Every rate, weight and stiffness positive (or non-negative) and finite.
    fn validate_numbers(&self) -> Result<(), ScenarioError> {
        positive("duration", self.duration)?;
        positive("dt", self.dt)?;
        positive("control_period", self.control_period)?;
        positive("couple_weight", self.couple_weight)?;
        positive("muscle_strength", self.muscle_strength)?;
        if let Err(e) = crate::grid::check(self.controller_elements) {
            return invalid(format!(
                "`controller_elements` = {} {e}",
                self.controller_elements
            ));
        }
        self.plant.validate()?;
        self.sensor.validate()?;
        self.actuator.validate()?;
        if self.muscle_strength > MAX_STRENGTH {
            return invalid(format!(
                "`muscle_strength` = {} is more than {MAX_STRENGTH} times the table's muscles",
                self.muscle_strength
            ));
        }
        positive("contact_stiffness", self.contact_stiffness)?;
        non_negative("damping", self.damping)?;
        non_negative("contact_damping", self.contact_damping)
    }

    /// The run's length within its limits, and the control period a whole number of steps.
    fn validate_timing(&self) -> Result<(), ScenarioError> {
        if self.duration > MAX_DURATION {
            return invalid(format!(
                "`duration` = {} s is longer than the limit of {MAX_DURATION} s",
                self.duration
            ));
        }
        if self.duration / self.dt > MAX_PLANT_STEPS {
            return invalid(format!(
                "`duration` / `dt` = {:.3e} plant steps is more than the limit of \
                 {MAX_PLANT_STEPS:.0e}",
                self.duration / self.dt
            ));
        }
        if self.duration < self.control_period {
            return invalid(format!(
                "`duration` ({} s) must be at least one control period ({} s)",
                self.duration, self.control_period
            ));
        }
        let hold = self.control_period / self.dt;
        if (hold - hold.round()).abs() > 1e-6 * hold || hold.round() < 1.0 {
            return invalid(format!(
                "`control_period` ({} s) must be a whole number of time steps `dt` ({} s)",
                self.control_period, self.dt
            ));
        }
        Ok(())
    }

    /// The phases in order from 0, each with one task the arm can be asked for, and the disc.
    fn validate_phases(&self) -> Result<(), ScenarioError> {
        if self.phases.is_empty() {
            return invalid("at least one `[[phases]]` entry is needed".into());
        }
        if self.phases[0].start != 0.0 {
            return invalid("the first phase must start at 0".into());
        }
        let arm = controller::ArmParams::default();
        for (i, p) in self.phases.iter().enumerate() {
            if !(p.start.is_finite() && p.start >= 0.0 && p.start < self.duration) {
                return invalid(format!(
                    "phase {i}: `start` must lie in [0, duration), got {}",
                    p.start
                ));
            }
            if i > 0 && p.start < self.phases[i - 1].start + self.control_period {
                return invalid(format!(
                    "phase {i}: phases must start in increasing order, at least one control \
                     period apart"
                ));
            }
            match (p.reach, p.grasp) {
                (Some(t), None) => crate::request::check_target(&arm, t)
                    .map_err(|e| ScenarioError::Invalid(format!("phase {i}: {e}")))?,
                (None, Some(true)) if self.disc.is_some() => {}
                (None, Some(true)) => {
                    return invalid(format!("phase {i}: `grasp` needs a `[disc]`"));
                }
                _ => {
                    return invalid(format!(
                        "phase {i}: give exactly one of `reach = [x, y]` or `grasp = true`"
                    ));
                }
            }
        }
        if let Some(d) = self.disc {
            positive("disc.radius", d.radius)?;
            crate::request::check_disc(&arm, d.centre, d.radius)
                .map_err(|e| ScenarioError::Invalid(e.to_string()))?;
        }
        Ok(())
    }
}

/// A refusal with `msg`.
fn invalid(msg: String) -> Result<(), ScenarioError> {
    Err(ScenarioError::Invalid(msg))
}

/// Checks that `x` is finite and positive.
fn positive(name: &str, x: f64) -> Result<(), ScenarioError> {
    if x.is_finite() && x > 0.0 {
        Ok(())
    } else {
        invalid(format!("`{name}` must be positive, got {x}"))
    }
}

/// Checks that `x` is finite and not negative.
fn non_negative(name: &str, x: f64) -> Result<(), ScenarioError> {
    if x.is_finite() && x >= 0.0 {
        Ok(())
    } else {
        invalid(format!("`{name}` must be non-negative, got {x}"))
    }
}

/// Checks that `name` can name a folder inside the output root (see the module's limits).
pub(crate) fn check_name(name: &str) -> Result<(), ScenarioError> {
    let allowed = |c: char| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.');
    if !name.is_empty()
        && name.len() <= MAX_NAME
        && !name.starts_with('.')
        && name.chars().all(allowed)
    {
        Ok(())
    } else {
        Err(ScenarioError::Invalid(format!(
            "`name` = {name:?} must be 1 to {MAX_NAME} letters, digits, `-`, `_` or `.`, not \
             starting with `.` (it names the output folder)"
        )))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_scenarios_are_valid() {
        let r = Scenario::reach();
        assert_eq!((r.periods(), r.hold()), (4000, 100));
        assert_eq!(r.phase_at(1.999), 0);
        assert_eq!(r.phase_at(2.0), 1);
        let g = Scenario::parse(include_str!("../../scenarios/grasp.toml")).unwrap();
        assert!(matches!(g.task(0), Task::Grasp(_)));
        let p = Scenario::parse(include_str!("../../scenarios/reach-paper.toml")).unwrap();
        assert_eq!((r.muscle_strength, p.muscle_strength), (1.0, 1.5));
        // The default strength and plant are not written out, so that a written scenario reads
        // as before.
        let written = toml::to_string(&r).unwrap();
        for table in ["muscle_strength", "[plant]", "[sensor]", "[actuator]"] {
            assert!(!written.contains(table), "{table}");
        }
        assert!(r.plant.is_nominal());
    }

    #[test]
    fn bad_scenarios_say_what_is_wrong() {
        let cases = [
            (
                "duration = 1.0\n[[phases]]\nstart = 0.0\nreach = [0.1",
                "malformed",
            ),
            (
                "duration = 1.0\nspeed = 3\n[[phases]]\nstart = 0.0\nreach = [0.1, 0.1]",
                "unknown field",
            ),
            (
                "duration = -1.0\n[[phases]]\nstart = 0.0\nreach = [0.1, 0.1]",
                "duration",
            ),
            ("duration = 1.0\nphases = []", "at least one"),
            (
                "duration = 1.0\n[[phases]]\nstart = 0.5\nreach = [0.1, 0.1]",
                "start at 0",
            ),
            (
                "duration = 1.0\n[[phases]]\nstart = 0.0\ngrasp = true",
                "needs a `[disc]`",
            ),
            (
                "duration = 1.0\ncontrol_period = 1.5e-5\n[[phases]]\nstart = 0.0\nreach = [0.1, 0.1]",
                "whole number",
            ),
            (
                "duration = 1.0\n[disc]\ncentre = [0.0, 0.0]\nradius = 0.02\n[[phases]]\nstart = 0.0\ngrasp = true",
                "contains the arm's base",
            ),
            (
                "duration = 1e9\n[[phases]]\nstart = 0.0\nreach = [0.1, 0.1]",
                "longer than the limit of 600 s",
            ),
            (
                "duration = 10.0\ndt = 1e-8\ncontrol_period = 1e-3\n[[phases]]\nstart = 0.0\nreach = [0.1, 0.1]",
                "plant steps",
            ),
            (
                "duration = 1e-4\n[[phases]]\nstart = 0.0\nreach = [0.1, 0.1]",
                "at least one control period",
            ),
            (
                "duration = 1.0\n[[phases]]\nstart = 0.0\nreach = [1e308, -1e308]",
                "within 2 m of the base",
            ),
            (
                "duration = 1.0\n[[phases]]\nstart = 0.0\nreach = [nan, 0.1]",
                "must be finite",
            ),
            (
                "duration = 1.0\nmuscle_strength = 0.0\n[[phases]]\nstart = 0.0\nreach = [0.1, 0.1]",
                "muscle_strength",
            ),
            (
                "duration = 1.0\nmuscle_strength = 11.0\n[[phases]]\nstart = 0.0\nreach = [0.1, 0.1]",
                "more than 10 times",
            ),
            (
                "duration = 1.0\nmuscle_strength = nan\n[[phases]]\nstart = 0.0\nreach = [0.1, 0.1]",
                "muscle_strength",
            ),
            (
                "duration = 1.0\n[plant]\nyoungs_modulus = 0.0\n[[phases]]\nstart = 0.0\nreach = [0.1, 0.1]",
                "`plant.youngs_modulus` = 0 must be a factor in [0.1, 10]",
            ),
            (
                "duration = 1.0\n[plant]\nradii = inf\n[[phases]]\nstart = 0.0\nreach = [0.1, 0.1]",
                "`plant.radii`",
            ),
            (
                "duration = 1.0\n[plant]\nstiffness = 1.2\n[[phases]]\nstart = 0.0\nreach = [0.1, 0.1]",
                "unknown field",
            ),
            (
                "duration = 1.0\n[sensor]\nangle_noise = -1e-3\n[[phases]]\nstart = 0.0\nreach = [0.1, 0.1]",
                "`sensor.angle_noise` = -0.001 must be in [0, 1]",
            ),
            (
                "duration = 1.0\n[sensor]\ndelay = 5000\n[[phases]]\nstart = 0.0\nreach = [0.1, 0.1]",
                "more than 1000 control periods",
            ),
            (
                "duration = 1.0\n[actuator]\nnoise = nan\n[[phases]]\nstart = 0.0\nreach = [0.1, 0.1]",
                "`actuator.noise`",
            ),
            (
                "duration = 1.0\n[disc]\ncentre = [inf, 0.0]\nradius = 0.02\n[[phases]]\nstart = 0.0\ngrasp = true",
                "must be finite",
            ),
        ];
        for (text, needle) in cases {
            let err = Scenario::parse(text).unwrap_err().to_string();
            assert!(err.contains(needle), "{text:?}: {err}");
        }
    }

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

    /// A name that would lead the output folder out of the output root is refused.
    #[test]
    fn names_stay_inside_the_output_root() {
        let with = |name: &str| {
            format!("name = {name:?}\nduration = 1.0\n[[phases]]\nstart = 0.0\nreach = [0.1, 0.1]")
        };
        for name in [
            "../../../escaped",
            "a/b",
            "a\\b",
            "..",
            ".hidden",
            "",
            "/etc",
        ] {
            let err = Scenario::parse(&with(name)).unwrap_err().to_string();
            assert!(err.contains("`name`"), "{name:?}: {err}");
        }
        for name in ["reach-two-targets", "grasp_1", "v1.2"] {
            assert!(Scenario::parse(&with(name)).is_ok(), "{name:?}");
        }
    }
}
