//! The messages of the `wire` crate at the harness's arm size, and the one conversion from the
//! plant's state into them.

use controller::estimate::Reading;
use controller::model::ArmState;
use plant::RodState;

pub use wire::{
    ActuationMsg, BoardMsg, CountsMsg, IntegralMsg, LAYOUT_VERSION, Rejection, SENSING_LOST,
    status_code, status_name,
};

use crate::ELEMENTS;
use crate::state;

/// Plant → controller, for a controller of `N` elements (by default the plant's
/// [`ELEMENTS`]).
pub type StateMsg<const N: usize = ELEMENTS> = wire::StateMsg<N>;

/// What the controller is given of the plant in a control period.
#[derive(Clone, Copy, Debug)]
pub enum Measured<'a> {
    /// The plant's state (full sensing, after `[sensor]`'s perturbations).
    State(&'a RodState),
    /// A sensors' reading (the state is not sent).
    Reading(&'a Reading<f64>),
}

/// Filling a state message from the plant.
pub trait Fill {
    /// Fills the message in place: number `seq`, simulated time `time` (s), the stop flag, and
    /// the plant's `state` in the controller's layout at its grid ([`state::copy_into`]), no
    /// reading.
    fn fill(&mut self, seq: u64, time: f64, stop: bool, state: &RodState);

    /// Fills the message with what `measured` gives the controller: the state as
    /// [`Fill::fill`] does, or a reading with the state zero.
    fn fill_measured(&mut self, seq: u64, time: f64, stop: bool, measured: Measured<'_>);
}

impl<const N: usize> Fill for StateMsg<N> {
    fn fill(&mut self, seq: u64, time: f64, stop: bool, from: &RodState) {
        self.fill_measured(seq, time, stop, Measured::State(from));
    }

    fn fill_measured(&mut self, seq: u64, time: f64, stop: bool, measured: Measured<'_>) {
        self.seq = seq;
        self.time = time;
        self.stop = u32::from(stop);
        self.version = LAYOUT_VERSION;
        match measured {
            Measured::State(from) => {
                state::copy_into(from, &mut self.state);
                self.reading = Reading::NONE;
            }
            Measured::Reading(r) => {
                self.state = ArmState::ZERO;
                self.reading = *r;
            }
        }
    }
}
