//! The messages of the `wire` crate at the harness's arm size, and the one conversion from the
//! plant's state into them.

use plant::RodState;

pub use wire::{ActuationMsg, BoardMsg, LAYOUT_VERSION, Rejection, status_code, status_name};

use crate::ELEMENTS;
use crate::state;

/// Plant → controller, for a controller of `N` elements (by default the plant's
/// [`ELEMENTS`]).
pub type StateMsg<const N: usize = ELEMENTS> = wire::StateMsg<N>;

/// Filling a state message from the plant.
pub trait Fill {
    /// Fills the message in place: number `seq`, simulated time `time` (s), the stop flag, and
    /// the plant's `state` in the controller's layout at its grid ([`state::copy_into`]).
    fn fill(&mut self, seq: u64, time: f64, stop: bool, state: &RodState);
}

impl<const N: usize> Fill for StateMsg<N> {
    fn fill(&mut self, seq: u64, time: f64, stop: bool, from: &RodState) {
        self.seq = seq;
        self.time = time;
        self.stop = u32::from(stop);
        self.version = LAYOUT_VERSION;
        state::copy_into(from, &mut self.state);
    }
}
