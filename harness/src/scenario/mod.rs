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
//! `grasp = true`. Optional keys and their defaults, each the default of the type that owns
//! it: `dt` ([`PlantConfig::DT`]), `control_period` (1e-3 s, a whole number of steps),
//! `damping` ([`Damping::DEFAULT_RATE`]), `couple_weight` ([`LawSettings`]'s),
//! `contact_stiffness` and `contact_damping` ([`Disc::STIFFNESS`], [`Disc::DAMPING`]),
//! `muscle_strength` (1: a uniform scale of both groups' `n_max`, in (0, [`MAX_STRENGTH`]]),
//! `controller_elements` (the plant's [`crate::ELEMENTS`]: the controller's grid, one of
//! [`crate::grid::GRIDS`]). The [`perturbation`] tables make the loop differ from the ideal:
//! `[plant]` ([`PlantSpec`]) makes the plant differ from the controller's model by factors of
//! its parameters; `[sensor]` ([`SensorSpec`]: noise, quantisation, delay) and `[actuator]`
//! ([`ActuatorSpec`]: noise) perturb the loop. `[sensing]` ([`sensing`]) gives the controller a
//! sensors' reading instead of the state; `[integral]` ([`integral`]) adds integral action to
//! the law. [`validate`] holds the checks.
//!
//! Limits, checked before anything runs: `name` is 1–64 letters, digits, `-`, `_` or `.`, not
//! starting with `.` (it names the output folder, which stays inside the output root);
//! `duration` at most [`MAX_DURATION`] s and at least one control period; at most
//! [`MAX_PLANT_STEPS`] plant steps; targets and the disc's centre finite and within
//! [`crate::request::MAX_TARGET_LENGTHS`] rest lengths of the base (a target merely out of
//! reach is designed and reported as such).

use std::path::Path;

use controller::law::LawSettings;
use controller::math::Vector;
use plant::{Damping, Disc, PlantConfig};
use serde::{Deserialize, Serialize};

pub mod integral;
pub mod perturbation;
pub mod sensing;
pub mod validate;

pub use integral::IntegralSpec;
pub use perturbation::{ActuatorSpec, MAX_DELAY, PLANT_FACTORS, PlantSpec, SensorSpec};
pub use sensing::{SensingModel, SensingSpec};
pub use validate::check_name;

/// The reach experiment of docs/MODEL.md §6.1, the default of `harness run`.
pub const REACH: &str = include_str!("../../../scenarios/reach.toml");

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
    /// What the controller is given of the plant: its state by default.
    #[serde(default, skip_serializing_if = "SensingSpec::is_full")]
    pub sensing: SensingSpec,
    /// Integral action (a disturbance observer): off by default.
    #[serde(default, skip_serializing_if = "IntegralSpec::is_default")]
    pub integral: IntegralSpec,
    /// PIL: how the board re-designs at a phase switch after the first (see [`Redesign`]);
    /// by default anytime on a grid of at most [`ANYTIME_GRID`] elements, blocking otherwise
    /// (see [`Scenario::anytime_redesign`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub redesign: Option<Redesign>,
    /// The phases, in order of `start`; the first starts at 0.
    pub phases: Vec<Phase>,
}

/// How a board in the loop (PIL) makes a phase's design after the first: in process and in
/// HIL the host designs every phase before the run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Redesign {
    /// In the time each control period leaves after the step (at most 84,000 instructions a
    /// period in all), while the law keeps the last design; each better start of the
    /// multi-start takes effect as it is found.
    Anytime,
    /// At once, before the phase's first step: the plant waits for it (no control meanwhile
    /// on a real arm).
    Blocking,
}

/// The finest grid whose re-design meets its floor in the time the step leaves (a first
/// design in effect within 1 s of the switch): the firmware's default, 25 elements. At 100
/// the step itself takes 71–81 k of the 84 k instructions.
pub const ANYTIME_GRID: usize = 25;

impl Scenario {
    /// Whether a board re-designs anytime ([`Scenario::redesign`], resolved): by default
    /// where it keeps the period's budget, at most [`ANYTIME_GRID`] elements, with sensors or
    /// without (their estimator takes a new design among its shapes in the step that adopts
    /// it, within the budget; docs/PIL.md).
    pub fn anytime_redesign(&self) -> bool {
        match self.redesign {
            Some(r) => r == Redesign::Anytime,
            None => self.controller_elements <= ANYTIME_GRID,
        }
    }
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

    /// Parses and validates a scenario given as JSON, with the TOML file's keys and tables (what
    /// the Python package's `run` makes of a dict).
    pub fn from_json(text: &str) -> Result<Self, ScenarioError> {
        let s: Self =
            serde_json::from_str(text).map_err(|e| ScenarioError::Parse(e.to_string()))?;
        s.validate()?;
        Ok(s)
    }

    /// The default scenario: the reach experiment.
    pub fn reach() -> Self {
        Self::parse(REACH).expect("the shipped reach scenario is valid")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_scenarios_are_valid() {
        let r = Scenario::reach();
        assert_eq!((r.duration, r.phases.len()), (4.0, 2));
        let g = Scenario::parse(include_str!("../../../scenarios/grasp.toml")).unwrap();
        assert!(g.disc.is_some() && g.phases[0].grasp == Some(true));
        let p = Scenario::parse(include_str!("../../../scenarios/reach-paper.toml")).unwrap();
        assert_eq!((r.muscle_strength, p.muscle_strength), (1.0, 1.5));
        let robust = Scenario::parse(include_str!("../../../scenarios/reach-robust.toml")).unwrap();
        assert!(robust.integral.enabled && !robust.plant.is_nominal());
        assert!(robust.sensing.reads());
        // The default strength and plant are not written out, so that a written scenario reads
        // as before.
        let written = toml::to_string(&r).unwrap();
        for table in ["muscle_strength", "[plant]", "[sensor]", "[actuator]"] {
            assert!(!written.contains(table), "{table}");
        }
        assert!(r.plant.is_nominal());
    }
}
