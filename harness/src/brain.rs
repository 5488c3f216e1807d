//! The controller's side of the loop, the same in process and in the controller node: the
//! static designs of the scenario's phases (re-planned on board), and the law that answers
//! each state with activations.

use controller::ArmParams;
use controller::design::{self, Design, DesignSettings};
use controller::law::{Controller, LawSettings};
use controller::model::Model;

use crate::ELEMENTS;
use crate::scenario::Scenario;
use crate::wire::{ActuationMsg, StateMsg, status_code};

/// The arm's parameters a scenario implies.
pub fn arm(scenario: &Scenario) -> ArmParams {
    let mut arm = ArmParams::default();
    arm.muscles = arm.muscles.scaled(scenario.muscle_strength);
    arm.muscles.hill.enabled = scenario.hill;
    arm
}

/// The static design of every phase of `scenario`, on a grid of `N` elements.
pub fn designs<const N: usize>(scenario: &Scenario) -> Vec<Design<f64, N>> {
    let model = Model::<f64, N>::new(&arm(scenario)).expect("default arm is valid");
    (0..scenario.phases.len())
        .map(|p| design::design(&model, scenario.task(p), &DesignSettings::default()))
        .collect()
}

/// The controller on a grid of `N` elements (by default the plant's): the law with the
/// phase's target.
pub struct Brain<const N: usize = ELEMENTS> {
    scenario: Scenario,
    designs: Vec<Design<f64, N>>,
    law: Controller<f64, N>,
    phase: Option<usize>,
}

impl<const N: usize> Brain<N> {
    /// Designs the phases and builds the law.
    pub fn new(scenario: &Scenario) -> Self {
        Self::with_designs(scenario, designs(scenario))
    }

    /// Builds the law for designs already made (one per phase of `scenario`).
    pub fn with_designs(scenario: &Scenario, designs: Vec<Design<f64, N>>) -> Self {
        let settings = LawSettings {
            couple_weight: scenario.couple_weight,
            ..LawSettings::default()
        };
        let law = Controller::new(&arm(scenario), settings).expect("validated scenario");
        Self {
            designs,
            scenario: scenario.clone(),
            law,
            phase: None,
        }
    }

    /// The phases' designs.
    pub fn designs(&self) -> &[Design<f64, N>] {
        &self.designs
    }

    /// Answers one state (a non-finite state gets the last good activations and status 2).
    pub fn answer(&mut self, msg: &StateMsg<N>) -> ActuationMsg {
        let phase = if msg.time.is_finite() {
            self.scenario.phase_at(msg.time)
        } else {
            self.phase.unwrap_or(0)
        };
        if self.phase != Some(phase) {
            // A finite design always converts.
            let _ = self.law.set_target(&self.designs[phase].strains);
            self.phase = Some(phase);
        }
        // The state is read in place, in the controller's own layout.
        let act = self.law.step(&msg.state);
        ActuationMsg {
            seq: msg.seq,
            activations: act.activations,
            error_norm: act.error_norm,
            status: status_code(act.status),
            iterations: act.iterations,
            instructions: 0,
        }
    }
}
