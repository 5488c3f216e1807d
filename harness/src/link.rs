//! The lock-step exchange between the plant and a controller, whatever carries it: the plant
//! sends a state and waits for its answer, once per control period, and closes the link with a
//! report at the end. [`InProcess`] calls the controller directly; [`crate::hil::PlantLink`]
//! reaches a controller node over iceoryx2 shared memory. A new transport is one more
//! implementation; a board is not one: its bridge ([`crate::pil`]) is a controller node on
//! the far side of a [`crate::hil::PlantLink`].

use crate::ELEMENTS;
use crate::brain::Brain;
use crate::wire::{ActuationMsg, BoardMsg, Fill, Measured, Rejection, StateMsg};
use wire::mailbox::Fault;

/// One end of the exchange, on the plant's side.
pub trait Link {
    /// Sends what the controller is given of period `seq` (simulated time `time`, s) and
    /// returns the controller's answer to it; answers that fail [`ActuationMsg::check`] are
    /// counted and skipped.
    fn exchange(
        &mut self,
        seq: u64,
        time: f64,
        measured: Measured<'_>,
    ) -> Result<ActuationMsg, LinkError>;

    /// Ends the link. After a completed run the controller is told to stop (the last state,
    /// numbered `seq`, goes with the stop flag); after a failure a controller this link
    /// started is stopped by force.
    fn close(self: Box<Self>, ending: Ending) -> LinkReport;
}

/// How a run ended, for [`Link::close`].
#[derive(Clone, Copy, Debug)]
pub enum Ending {
    /// Every period was exchanged; the stop message's number and time (s).
    Completed {
        /// The number the stop message carries (the count of periods).
        seq: u64,
        /// Simulated time, s.
        time: f64,
    },
    /// The run stopped early.
    Failed,
}

/// What a link saw of the controller's answers.
#[derive(Clone, Debug, Default)]
pub struct LinkReport {
    /// Answers rejected (wrong sequence number, non-finite or out-of-range activations).
    pub rejected: u64,
    /// The last rejection's reason.
    pub last_rejection: Option<Rejection>,
    /// What a board in the loop reported (its re-designs, its memory, a fault), in order.
    pub board: Vec<BoardMsg>,
}

impl LinkReport {
    /// Counts one rejected answer.
    pub fn reject(&mut self, why: Rejection) {
        self.rejected += 1;
        self.last_rejection = Some(why);
    }

    /// The board's fault record, if it reported one.
    pub fn fault(&self) -> Option<Fault> {
        self.board
            .iter()
            .find(|m| m.kind == BoardMsg::FAULT)
            .map(|m| m.fault)
    }
}

/// A transport failure.
#[derive(Debug)]
pub enum LinkError {
    /// The transport refused an operation.
    Ipc(String),
    /// The controller did not answer within the stall timeout.
    Stalled {
        /// The state that went unanswered.
        seq: u64,
        /// The stall timeout, s.
        after: f64,
    },
    /// The controller died.
    PeerDied(String),
}

impl std::fmt::Display for LinkError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Ipc(e) => write!(f, "shared-memory transport: {e}"),
            Self::Stalled { seq, after } => write!(
                f,
                "the controller did not answer state {seq} within {:.1} ms (the stall \
                 timeout, --stall-timeout-ms): it stalled",
                after * 1e3
            ),
            Self::PeerDied(status) => write!(f, "the controller process died ({status})"),
        }
    }
}

impl std::error::Error for LinkError {}

/// The controller in this process, called directly (the message is filled as the transport
/// would fill it, so that both paths compute the same bits).
pub struct InProcess<const N: usize = ELEMENTS> {
    brain: Box<Brain<N>>,
    msg: Box<StateMsg<N>>,
}

impl<const N: usize> InProcess<N> {
    /// A link to `brain`.
    pub fn new(brain: Brain<N>) -> Self {
        Self {
            brain: Box::new(brain),
            msg: Box::new(StateMsg::ZERO),
        }
    }
}

impl<const N: usize> Link for InProcess<N> {
    fn exchange(
        &mut self,
        seq: u64,
        time: f64,
        measured: Measured<'_>,
    ) -> Result<ActuationMsg, LinkError> {
        self.msg.fill_measured(seq, time, false, measured);
        Ok(self.brain.answer(&self.msg))
    }

    fn close(self: Box<Self>, _: Ending) -> LinkReport {
        LinkReport::default()
    }
}
