//! The controller's side of the loop, the same in process and in the controller node: the
//! static designs of the scenario's phases (re-planned on board), and the law that answers
//! each state with activations.

use controller::design::{self, Design, DesignSettings};
use controller::law::Controller;
use controller::model::Model;

use crate::ELEMENTS;
use crate::setup::{ControllerSetup, Schedule};
use crate::wire::{ActuationMsg, StateMsg, status_code};

/// The static design of every phase of `schedule` for `controller`'s arm, on a grid of `N`
/// elements.
pub fn designs<const N: usize>(
    controller: &ControllerSetup,
    schedule: &Schedule,
) -> Vec<Design<f64, N>> {
    let model = Model::<f64, N>::new(&controller.arm).expect("a validated scenario's arm");
    (0..schedule.len())
        .map(|p| design::design(&model, schedule.task(p), &DesignSettings::default()))
        .collect()
}

/// The controller on a grid of `N` elements (by default the plant's): the law with the
/// phase's target.
pub struct Brain<const N: usize = ELEMENTS> {
    schedule: Schedule,
    designs: Vec<Design<f64, N>>,
    law: Controller<f64, N>,
    phase: Option<usize>,
}

impl<const N: usize> Brain<N> {
    /// Designs the phases and builds the law.
    pub fn new(controller: &ControllerSetup, schedule: &Schedule) -> Self {
        Self::with_designs(controller, schedule, designs(controller, schedule))
    }

    /// Builds the law for designs already made (one per phase of `schedule`).
    pub fn with_designs(
        controller: &ControllerSetup,
        schedule: &Schedule,
        designs: Vec<Design<f64, N>>,
    ) -> Self {
        let law = Controller::new(&controller.arm, controller.law).expect("validated scenario");
        Self {
            designs,
            schedule: schedule.clone(),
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
            self.schedule.phase_at(msg.time)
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
