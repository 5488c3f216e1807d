//! The messages between the plant and a controller, the same for every transport and every
//! controller: the harness's controller node, a bridge, a board. `#![no_std]`, no allocator.
//!
//! Both are `#[repr(C)]` structs of plain numbers with a stable layout: a transport may copy
//! them as bytes or hand out a reference into shared memory, and a controller reads the state
//! in place (its [`ArmState`] is the controller's own type). The layout carries a version
//! ([`LAYOUT_VERSION`], in every [`StateMsg`]) and its size is fixed by construction
//! ([`StateMsg::SIZE`], [`ActuationMsg::SIZE`], checked at compile time). With the `iceoryx2`
//! feature both implement iceoryx2's zero-copy traits under stable type names.
//!
//! Units and index spaces are the controller's (SI; free nodes, elements; see the
//! `controller` crate).

#![no_std]

pub mod mailbox;

use controller::design::DesignStatus;
use controller::estimate::{Counts, Reading};
use controller::model::{Activations, ArmState, MUSCLES};
use controller::qp::QpStatus;
#[cfg(feature = "iceoryx2")]
use iceoryx2::prelude::{PlacementDefault, ZeroCopySend};

/// The version of these messages' layout: a peer that reads another version must refuse it.
pub const LAYOUT_VERSION: u32 = 9;

/// Plant → controller: what the controller is given of the plant at `time`, for an arm of `N`
/// elements: its state (full sensing), or a sensors' reading with the state left zero.
#[derive(Debug, Clone, PartialEq)]
#[repr(C)]
pub struct StateMsg<const N: usize> {
    /// Sequence number, 0, 1, 2, … one per control period.
    pub seq: u64,
    /// Simulated time of the state, s.
    pub time: f64,
    /// 1 on the last message of a run (the controller then exits), else 0.
    pub stop: u32,
    /// [`LAYOUT_VERSION`] of the sender.
    pub version: u32,
    /// The state, in the controller's layout: free-node positions (m) and velocities (m/s),
    /// element angles (rad) and angular velocities (rad/s). Zero when the controller is given
    /// a reading.
    pub state: ArmState<f64, N>,
    /// The sensors' reading of this period (none with full sensing, or when no frame arrived).
    pub reading: Reading<f64>,
}

impl<const N: usize> StateMsg<N> {
    /// Bytes of the message: the header, 6 numbers per element and the reading, no padding.
    pub const SIZE: usize = {
        let size = 24 + 6 * 8 * N + READING_SIZE;
        assert!(core::mem::size_of::<Self>() == size);
        size
    };

    /// All zero but the version: sequence 0 at t = 0, every node at the base, no reading.
    pub const ZERO: Self = Self {
        seq: 0,
        time: 0.0,
        stop: 0,
        version: LAYOUT_VERSION,
        state: ArmState::ZERO,
        reading: Reading::NONE,
    };

    /// Whether this is the last message of a run.
    pub fn is_stop(&self) -> bool {
        self.stop != 0
    }
}

/// Bytes of a double-precision reading: frame and presence, its age, three values for each of
/// its sensors.
const READING_SIZE: usize = {
    let size = 8 + 8 + 3 * 8 * controller::estimate::MAX_SENSORS;
    assert!(core::mem::size_of::<Reading<f64>>() == size);
    size
};

/// What an estimating controller refused and missed so far (all zero otherwise), as the
/// answers carry it.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
#[cfg_attr(feature = "iceoryx2", derive(ZeroCopySend, PlacementDefault))]
#[repr(C)]
pub struct CountsMsg {
    /// Frames fitted.
    pub frames: u32,
    /// Frames refused whole.
    pub rejected_frames: u32,
    /// Sensors dropped from their frames.
    pub rejected_values: u32,
    /// Frames that never arrived.
    pub missed_frames: u32,
    /// Frames accepted, then skipped for a newer one while an earlier one was fitted.
    pub skipped_frames: u32,
    /// Padding, 0.
    pub _pad: u32,
}

impl CountsMsg {
    /// Nothing counted.
    pub const ZERO: Self = Self {
        frames: 0,
        rejected_frames: 0,
        rejected_values: 0,
        missed_frames: 0,
        skipped_frames: 0,
        _pad: 0,
    };
}

/// The integral action's state as the answers carry it (docs/MODEL.md §8; all zero without
/// one).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[cfg_attr(feature = "iceoryx2", derive(ZeroCopySend, PlacementDefault))]
#[repr(C)]
pub struct IntegralMsg {
    /// The estimate's largest entry now (the observer's, or what the learnt scales make of the
    /// model's forces), N or N·m.
    pub largest: f64,
    /// Restarts of the observer or of the scales on a non-finite or runaway estimate, over the
    /// run.
    pub resets: u32,
    /// The periods from the state the tip's trim's last move was made from to the step that
    /// put its design in effect ([`crate::mailbox`]'s board: the move's instructions in the
    /// time the steps leave; the host: `controller::trim::PERIODS`); 0 before a move.
    pub trim_latency: u32,
    /// On sensors, the arm's stiffness, strength and damping as multiples of the model's, as
    /// the estimator has learnt them (`controller::estimate::scales`); zero otherwise.
    pub scales: [f64; 3],
    /// The tip's trim's largest change of an activation from its phase's design now
    /// (`controller::trim`); zero without the trim.
    pub trim: f64,
}

impl IntegralMsg {
    /// No integral action.
    pub const ZERO: Self = Self {
        largest: 0.0,
        resets: 0,
        trim_latency: 0,
        scales: [0.0; 3],
        trim: 0.0,
    };
}

impl From<Counts> for CountsMsg {
    fn from(c: Counts) -> Self {
        Self {
            frames: c.frames,
            rejected_frames: c.rejected_frames,
            rejected_values: c.rejected_values,
            missed_frames: c.missed_frames,
            skipped_frames: c.skipped_frames,
            _pad: 0,
        }
    }
}

/// The status code of an answer whose controller has lost its estimate: no accepted frame for
/// longer than its timeout. Its activations are zero; the plant ends the run.
pub const SENSING_LOST: u32 = 3;

/// Controller → plant: the activations answering state `seq`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "iceoryx2", derive(ZeroCopySend, PlacementDefault))]
#[cfg_attr(feature = "iceoryx2", type_name("cyberoctopus::ActuationMsg"))]
#[repr(C)]
pub struct ActuationMsg {
    /// The sequence number of the state this answers.
    pub seq: u64,
    /// The twelve activations, in [0, 1].
    pub activations: Activations<f64>,
    /// `‖e(u)‖`, N/√m.
    pub error_norm: f64,
    /// The QP's status ([`status_code`]).
    pub status: u32,
    /// The QP's iterations.
    pub iterations: u32,
    /// The instructions the control step took on the processor that ran it, if it counts
    /// them (a board in the loop); 0 if not counted.
    pub instructions: u64,
    /// The estimator's part of `instructions` (0 if not counted or not estimating).
    pub estimator_instructions: u64,
    /// The whole control period's instructions on a board in the loop: the step's, then an
    /// anytime re-design's in the time the step leaves (`instructions` when none runs; 0 if
    /// not counted).
    pub period_instructions: u64,
    /// What the controller's estimator refused and missed so far.
    pub sensing: CountsMsg,
    /// The integral action's state (all zero without one).
    pub integral: IntegralMsg,
}

impl ActuationMsg {
    /// Bytes of the message.
    pub const SIZE: usize = {
        let size = 8 + 8 * MUSCLES + 8 + 8 + 8 + 8 + 8 + 24 + 48;
        assert!(core::mem::size_of::<Self>() == size);
        size
    };

    /// Checks that this answers state `expected` with finite activations in [0, 1].
    pub fn check(&self, expected: u64) -> Result<(), Rejection> {
        if self.seq != expected {
            return Err(Rejection::Sequence {
                expected,
                got: self.seq,
            });
        }
        for (i, &u) in self.activations.iter().enumerate() {
            if !u.is_finite() {
                return Err(Rejection::NonFinite(i));
            }
            if !(0.0..=1.0).contains(&u) {
                return Err(Rejection::OutOfRange(i, u));
            }
        }
        Ok(())
    }
}

/// Bridge → plant: what a board in the loop reports beside its answers, on a service of its
/// own (a host controller sends none): a re-design it ran, the memory it used, or its fault.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "iceoryx2", derive(ZeroCopySend, PlacementDefault))]
#[cfg_attr(feature = "iceoryx2", type_name("cyberoctopus::BoardMsg"))]
#[repr(C)]
pub struct BoardMsg {
    /// [`BoardMsg::DESIGN`], [`BoardMsg::USAGE`] or [`BoardMsg::FAULT`].
    pub kind: u32,
    /// The scenario's phase of a re-design.
    pub phase: u32,
    /// The state whose step was the first on the design.
    pub seq: u64,
    /// [`BoardMsg::DESIGN`]: the re-design.
    pub design: mailbox::DesignMsg,
    /// [`BoardMsg::USAGE`]: the memory used.
    pub usage: mailbox::UsageMsg,
    /// [`BoardMsg::FAULT`]: the fault record.
    pub fault: mailbox::Fault,
}

impl BoardMsg {
    /// A design the board put in effect at the step of state `seq`.
    pub const DESIGN: u32 = 1;
    /// The memory used, at the end of a run.
    pub const USAGE: u32 = 2;
    /// The board hard-faulted.
    pub const FAULT: u32 = 3;

    /// A report of `kind` with everything else zero.
    pub const fn empty(kind: u32) -> Self {
        Self {
            kind,
            phase: 0,
            seq: 0,
            design: mailbox::DesignMsg::NONE,
            usage: mailbox::UsageMsg::NONE,
            fault: mailbox::Fault::NONE,
        }
    }
}

/// The wire code of a QP status: 0 converged, 1 iteration cap, 2 non-finite input
/// ([`SENSING_LOST`], 3, is not the QP's).
pub fn status_code(s: QpStatus) -> u32 {
    match s {
        QpStatus::Converged => 0,
        QpStatus::IterationCap => 1,
        _ => 2,
    }
}

/// The name of a wire status code, for the CSV.
pub fn status_name(code: u32) -> &'static str {
    match code {
        0 => QpStatus::Converged.name(),
        1 => QpStatus::IterationCap.name(),
        2 => QpStatus::NonFiniteInput.name(),
        SENSING_LOST => "sensing_lost",
        _ => "unknown",
    }
}

/// The wire code of a design status: its place in [`DesignStatus`]'s declaration (0
/// converged, 1 iteration cap, 2 no decrease, 3 non-finite, 4 infeasible).
pub fn design_status_code(s: DesignStatus) -> u32 {
    DESIGN_STATUSES.iter().position(|&d| d == s).unwrap_or(3) as u32
}

/// The design status of a wire code (non-finite for an unknown code).
pub fn design_status(code: u32) -> DesignStatus {
    DESIGN_STATUSES
        .get(code as usize)
        .copied()
        .unwrap_or(DesignStatus::NonFinite)
}

/// Every design status, in code order.
const DESIGN_STATUSES: [DesignStatus; 5] = [
    DesignStatus::Converged,
    DesignStatus::IterationCap,
    DesignStatus::NoDecrease,
    DesignStatus::NonFinite,
    DesignStatus::Infeasible,
];

/// Why an answer was rejected.
#[derive(Clone, Debug, PartialEq)]
pub enum Rejection {
    /// It answers another state.
    Sequence {
        /// The state it should answer.
        expected: u64,
        /// The one it answers.
        got: u64,
    },
    /// An activation is NaN or infinite.
    NonFinite(usize),
    /// An activation lies outside [0, 1].
    OutOfRange(usize, f64),
}

impl core::fmt::Display for Rejection {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Sequence { expected, got } => {
                write!(
                    f,
                    "answer to state {got} while waiting for state {expected}"
                )
            }
            Self::NonFinite(i) => write!(f, "activation {i} is not finite"),
            Self::OutOfRange(i, v) => write!(f, "activation {i} = {v} lies outside [0, 1]"),
        }
    }
}

#[cfg(feature = "iceoryx2")]
mod zero_copy {
    //! iceoryx2's traits for [`StateMsg`], by hand: its state is the controller's type, which
    //! knows nothing of iceoryx2.

    use super::{PlacementDefault, StateMsg, ZeroCopySend};

    // SAFETY: `StateMsg` is `#[repr(C)]` with a fixed size (`StateMsg::SIZE`), and holds only
    // integers and floats (its `ArmState` is `#[repr(C)]` arrays of `f64`, its `Reading`
    // `#[repr(C)]` words and `f64`s): no pointers, no references, nothing that depends on the
    // process. Its type name is stable.
    #[allow(unsafe_code)]
    unsafe impl<const N: usize> ZeroCopySend for StateMsg<N> {
        unsafe fn type_name() -> &'static str {
            "cyberoctopus::StateMsg"
        }
    }

    impl<const N: usize> PlacementDefault for StateMsg<N> {
        #[allow(unsafe_code)]
        unsafe fn placement_default(ptr: *mut Self) {
            // SAFETY: the caller guarantees that `ptr` is valid and aligned for a `StateMsg`;
            // writing a whole value initialises it.
            unsafe { ptr.write(Self::ZERO) };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn answers_are_checked() {
        let ok = ActuationMsg {
            seq: 7,
            activations: [0.5; MUSCLES],
            error_norm: 1.0,
            status: 0,
            iterations: 3,
            instructions: 0,
            estimator_instructions: 0,
            period_instructions: 0,
            sensing: CountsMsg::default(),
            integral: IntegralMsg::ZERO,
        };
        assert_eq!(ok.check(7), Ok(()));
        assert_eq!(
            ok.check(8),
            Err(Rejection::Sequence {
                expected: 8,
                got: 7
            })
        );
        let mut bad = ok;
        bad.activations[3] = f64::NAN;
        assert_eq!(bad.check(7), Err(Rejection::NonFinite(3)));
        bad.activations[3] = 1.5;
        assert_eq!(bad.check(7), Err(Rejection::OutOfRange(3, 1.5)));
    }

    #[test]
    fn design_statuses_round_trip() {
        for (i, s) in DESIGN_STATUSES.iter().enumerate() {
            assert_eq!(design_status_code(*s), i as u32);
            assert_eq!(design_status(i as u32), *s);
        }
        assert_eq!(design_status(99), DesignStatus::NonFinite);
    }

    /// The layout is what the version promises: the header, then the state's four arrays in
    /// order, with no padding anywhere.
    #[test]
    fn the_layout_is_fixed() {
        assert_eq!(StateMsg::<100>::SIZE, 4824 + 400);
        assert_eq!(ActuationMsg::SIZE, 216);
        let m = StateMsg::<100>::ZERO;
        let base = core::ptr::addr_of!(m) as usize;
        let at = |p: *const u8| p as usize - base;
        assert_eq!(at(core::ptr::addr_of!(m.version).cast()), 20);
        assert_eq!(at(core::ptr::addr_of!(m.state.positions).cast()), 24);
        assert_eq!(
            at(core::ptr::addr_of!(m.state.velocities).cast()),
            24 + 1600
        );
        assert_eq!(at(core::ptr::addr_of!(m.state.thetas).cast()), 24 + 3200);
        assert_eq!(at(core::ptr::addr_of!(m.state.omegas).cast()), 24 + 4000);
        assert_eq!(at(core::ptr::addr_of!(m.reading).cast()), 24 + 4800);
        assert_eq!(m.version, LAYOUT_VERSION);
    }
}
