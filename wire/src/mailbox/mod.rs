//! The mailbox a board shares with its host-side bridge, in memory both see: on QEMU's
//! `mps2-an386`, the board's PSRAM, which the host maps from a file (processor in the loop).
//! The layout is `#[repr(C)]` of fixed-size integers and `f32` only (no `usize`, no pointers),
//! so that the 32-bit board and the 64-bit host agree on every offset; it carries its own
//! version ([`MAILBOX_VERSION`]).
//!
//! **The exchange, lock-step.** The host writes a [`Request`] into [`Mailbox::request`]; the
//! board sees the slot's sequence number change, handles the request (a control step reads
//! the state in place) and writes its [`Answer`] into [`Mailbox::answer`], echoing the
//! request's `seq`; the host waits for that answer before it writes the next request. Each
//! slot is a seqlock ([`Slot`], in [`slot`]) with one writer, so that a reader never takes a
//! half-written value for a whole one, even if a peer broke the lock-step. The command, the
//! answer's code and the task's kind travel as `u32` ([`Command`], [`Code`], [`TaskKind`] and
//! their `TryFrom<u32>`).
//!
//! **Faults.** The board's HardFault handler writes a [`Fault`] record into
//! [`Mailbox::fault`] before it stops; the host reads it when the board goes away.
//!
//! (`heapless`'s lock-free queues would need the same layout on both sides, and their indices
//! are `usize`, whose size differs between the board and the host.)

use core::sync::atomic::{AtomicU32, Ordering};

use controller::estimate::Reading;
use controller::math::{DIM, Vector};
use controller::model::{Activations, ArmState, MUSCLES};
#[cfg(feature = "iceoryx2")]
use iceoryx2::prelude::{PlacementDefault, ZeroCopySend};

pub mod sensing;
pub mod slot;

pub use sensing::SensingMsg;
pub use slot::Slot;

use crate::{CountsMsg, IntegralMsg};

/// The version of this layout: a bridge that finds another one refuses the board.
pub const MAILBOX_VERSION: u32 = 10;

/// What a running board writes into [`Mailbox::ready`] (ASCII "OCTO").
pub const BOARD_READY: u32 = 0x4f43_544f;

/// A `#[repr(u32)]` enum of the mailbox, with `TryFrom<u32>` (the value back, if it names no
/// variant) and `From<Self> for u32`, so that a field in shared memory stays a `u32` and any bit
/// pattern there is a value to refuse, never an invalid enum.
macro_rules! u32_enum {
    ($(#[$meta:meta])* pub enum $name:ident {
        $($(#[$variant_meta:meta])* $variant:ident = $value:literal,)+
    }) => {
        $(#[$meta])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        #[repr(u32)]
        pub enum $name {
            $($(#[$variant_meta])* $variant = $value,)+
        }

        impl TryFrom<u32> for $name {
            type Error = u32;

            fn try_from(value: u32) -> Result<Self, u32> {
                match value {
                    $($value => Ok(Self::$variant),)+
                    _ => Err(value),
                }
            }
        }

        impl From<$name> for u32 {
            fn from(value: $name) -> Self {
                value as u32
            }
        }
    };
}

u32_enum! {
    /// What the host asks of the board ([`Request::command`]).
    pub enum Command {
        /// Set the controller up: Hill's law, the couple weight and the sensing of
        /// [`Request::settings`].
        Configure = 1,
        /// One control step on [`Request::state`] or, with sensors, on the estimate after
        /// [`Request::reading`], after a re-design for [`Request::task`] if [`Request::phase`]
        /// is new.
        Step = 2,
        /// The run is over: report the memory used, then stop.
        Stop = 3,
        /// Fault on purpose (an undefined instruction), to test the fault path.
        Fault = 4,
        /// Answer at once, doing nothing: the transport's own round trip, for benchmarks.
        Echo = 5,
    }
}

u32_enum! {
    /// What the board answers ([`Answer::code`]).
    pub enum Code {
        /// Done.
        Ok = 0,
        /// The settings were refused (the controller is not set up).
        InvalidSettings = 1,
        /// The command is unknown, or a step came before the controller was set up.
        UnknownCommand = 2,
        /// The request changed while the board read it (a broken lock-step).
        Torn = 3,
        /// The set-up asks for sensors, and the firmware has no estimator.
        NoEstimator = 4,
        /// The set-up asks for integral action, and the firmware has none.
        NoIntegral = 5,
        /// The set-up asks for anytime re-designs, and the firmware has none.
        NoAnytime = 6,
        /// The set-up asks for the tip's trim, and the firmware has none.
        NoTrim = 7,
    }
}

impl Code {
    /// What the code means, for a host's error message.
    pub const fn meaning(self) -> &'static str {
        match self {
            Self::Ok => "done",
            Self::InvalidSettings => "invalid settings",
            Self::UnknownCommand => "unknown command, or a step before the set-up",
            Self::Torn => "the request changed while the board read it",
            Self::NoEstimator => "sensors asked of a firmware without the estimator",
            Self::NoIntegral => "integral action asked of a firmware without it",
            Self::NoAnytime => "anytime re-designs asked of a firmware without them",
            Self::NoTrim => "the tip's trim asked of a firmware without it",
        }
    }
}

u32_enum! {
    /// What a [`TaskMsg`] asks for ([`TaskMsg::kind`]).
    pub enum TaskKind {
        /// No task.
        None = 0,
        /// Reach [`TaskMsg::point`].
        Reach = 1,
        /// Grasp the disc of centre [`TaskMsg::point`] and radius [`TaskMsg::radius`].
        Grasp = 2,
    }
}

/// A design task as the board receives it.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct TaskMsg {
    /// A [`TaskKind`].
    pub kind: u32,
    /// The target or the disc's centre, m.
    pub point: Vector<f32>,
    /// The disc's radius, m (0 for a reach).
    pub radius: f32,
}

impl TaskMsg {
    /// No task.
    pub const NONE: Self = Self {
        kind: TaskKind::None as u32,
        point: [0.0; DIM],
        radius: 0.0,
    };
}

/// The controller's settings, for [`Command::Configure`].
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct SettingsMsg {
    /// 1: Hill's force–length law on; 0: off.
    pub hill: u32,
    /// 1: re-design a phase after the first anytime, in the time the periods leave (a board
    /// that can); 0: at once, the host waiting.
    pub anytime: u32,
    /// The couple weight of the law's error (see `LawSettings::couple_weight`), as the host
    /// has it.
    pub couple_weight: f64,
    /// The scale of both muscle groups' `n_max` (see `MuscleParams::scaled`).
    pub strength: f64,
    /// The integral action, if any.
    pub integral: IntegralSettingsMsg,
    /// What the controller sees of the arm.
    pub sensing: SensingMsg,
}

/// The integral action's settings (`controller::integral::IntegralSettings`), for
/// [`Command::Configure`]: off when `gain` is 0.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct IntegralSettingsMsg {
    /// The observer's gain, s⁻¹ (0: no integral action).
    pub gain: f64,
    /// The control period, s.
    pub period: f64,
    /// The damping rate the model assumes, s⁻¹.
    pub damping: f64,
    /// The tip's trim's gain, s⁻¹ (0: no trim; `controller::trim`).
    pub tip_gain: f64,
}

impl IntegralSettingsMsg {
    /// No integral action.
    pub const OFF: Self = Self {
        gain: 0.0,
        period: 0.0,
        damping: 0.0,
        tip_gain: 0.0,
    };
}

/// Host → board.
#[derive(Clone, Debug, PartialEq)]
#[repr(C)]
pub struct Request<const N: usize> {
    /// The number of the state (one per control period), echoed by the answer.
    pub seq: u64,
    /// A [`Command`].
    pub command: u32,
    /// The scenario's phase the state belongs to: when it changes, the board re-designs for
    /// `task` before the step.
    pub phase: u32,
    /// The phase's task.
    pub task: TaskMsg,
    /// [`Command::Configure`]'s settings.
    pub settings: SettingsMsg,
    /// The measured state, in the controller's layout and units, single precision (full
    /// sensing; zero with sensors).
    pub state: ArmState<f32, N>,
    /// The sensors' reading of this period, single precision (none with full sensing, or when
    /// no frame arrived).
    pub reading: Reading<f32>,
    /// Padding, 0.
    pub _pad: u32,
}

impl<const N: usize> Request<N> {
    /// Bytes of the request: 216 of header (with the settings' 32 of integral action and 128
    /// of sensing), the state's 6 numbers per element, then the reading's 204 and 4 of padding,
    /// no padding elsewhere (checked at compile time for each `N` used, on the board as on the
    /// host).
    pub const SIZE: usize = {
        let size = 216 + 6 * 4 * N + 208;
        assert!(core::mem::size_of::<Self>() == size);
        size
    };

    /// An empty request (command 0).
    pub const EMPTY: Self = Self {
        seq: 0,
        command: 0,
        phase: 0,
        task: TaskMsg::NONE,
        settings: SettingsMsg {
            hill: 0,
            anytime: 0,
            couple_weight: 0.0,
            strength: 0.0,
            integral: IntegralSettingsMsg::OFF,
            sensing: SensingMsg::STATE,
        },
        state: ArmState::ZERO,
        reading: Reading::NONE,
        _pad: 0,
    };
}

/// A re-design the board ran (all zero in an answer without one).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "iceoryx2", derive(ZeroCopySend, PlacementDefault))]
#[repr(C)]
pub struct DesignMsg {
    /// 1 if this answer's step is the first on this design, else 0.
    pub done: u32,
    /// The design's status code (`DesignStatus` in declaration order: 0 converged, 1
    /// iteration cap, 2 no decrease, 3 non-finite, 4 infeasible).
    pub status: u32,
    /// Its activations α.
    pub alpha: Activations<f32>,
    /// Its tip's distance from the task (see `Evaluation::tip_distance`), m.
    pub tip_distance: f32,
    /// Its Levenberg–Marquardt iterations.
    pub iterations: u32,
    /// The instructions it took (an anytime re-design's: so far, summed over the periods'
    /// slices).
    pub instructions: u32,
    /// The control periods from the phase's first step to this one, the first on this design:
    /// 0 for a design made before its phase's first step, which the plant waited for.
    pub latency: u32,
    /// 1 if the design is the re-design's last (its final result), else 0: an anytime
    /// re-design puts each better start in effect as it finds it.
    pub last: u32,
}

impl DesignMsg {
    /// No re-design.
    pub const NONE: Self = Self {
        done: 0,
        status: 0,
        alpha: [0.0; MUSCLES],
        tip_distance: 0.0,
        iterations: 0,
        instructions: 0,
        latency: 0,
        last: 0,
    };
}

/// The board's memory, measured when it stops.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "iceoryx2", derive(ZeroCopySend, PlacementDefault))]
#[repr(C)]
pub struct UsageMsg {
    /// The deepest the stack has been, bytes.
    pub stack_high_water_bytes: u32,
    /// The statics plus the stack's high-water mark, bytes.
    pub ram_used_bytes: u32,
}

impl UsageMsg {
    /// Not measured.
    pub const NONE: Self = Self {
        stack_high_water_bytes: 0,
        ram_used_bytes: 0,
    };
}

/// Board → host.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct Answer {
    /// The `seq` of the request answered.
    pub seq: u64,
    /// A [`Code`].
    pub code: u32,
    /// The QP's status, as [`crate::status_code`].
    pub status: u32,
    /// The activations, in [0, 1].
    pub activations: Activations<f32>,
    /// `‖e(u)‖`, N/√m.
    pub error_norm: f32,
    /// The QP's iterations.
    pub iterations: u32,
    /// The control step's instructions, the estimator's included.
    pub instructions: u32,
    /// The estimator's part of them (0 with full sensing).
    pub estimator_instructions: u32,
    /// What the estimator refused and missed so far (all zero with full sensing).
    pub sensing: CountsMsg,
    /// The re-design run before this step, if any.
    pub design: DesignMsg,
    /// [`Command::Stop`]: the memory used.
    pub usage: UsageMsg,
    /// A step's whole control period's instructions: the step's, then those of the anytime
    /// re-design running in the time the step leaves, up to the answer (the step's count
    /// when no re-design runs). A set-up's: the instructions it waited for a running
    /// re-design to end, which reads the model the set-up rebuilds (0 if none ran).
    pub period_instructions: u32,
    /// The integral action's state after this step (all zero without one).
    pub integral: IntegralMsg,
}

impl Answer {
    /// Bytes of the answer, the same on the board and on the host (checked at compile time).
    pub const SIZE: usize = {
        let size = 240;
        assert!(core::mem::size_of::<Self>() == size);
        size
    };

    /// An empty answer.
    pub const EMPTY: Self = Self {
        seq: 0,
        code: Code::Ok as u32,
        status: 0,
        activations: [0.0; MUSCLES],
        error_norm: 0.0,
        iterations: 0,
        instructions: 0,
        estimator_instructions: 0,
        sensing: CountsMsg::ZERO,
        design: DesignMsg::NONE,
        usage: UsageMsg::NONE,
        period_instructions: 0,
        integral: IntegralMsg::ZERO,
    };
}

/// What the board's HardFault handler saw: the stacked registers and the fault status.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "iceoryx2", derive(ZeroCopySend, PlacementDefault))]
#[repr(C)]
pub struct Fault {
    /// The faulting instruction's address.
    pub pc: u32,
    /// The link register at the fault.
    pub lr: u32,
    /// The program status register at the fault.
    pub xpsr: u32,
    /// The Configurable Fault Status Register (SCB `CFSR`).
    pub cfsr: u32,
    /// The HardFault Status Register (SCB `HFSR`).
    pub hfsr: u32,
}

impl Fault {
    /// No fault.
    pub const NONE: Self = Self {
        pc: 0,
        lr: 0,
        xpsr: 0,
        cfsr: 0,
        hfsr: 0,
    };
}

impl core::fmt::Display for Fault {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "the board hard-faulted at pc {:#010x} (lr {:#010x}, xpsr {:#010x}, CFSR {:#010x}, \
             HFSR {:#010x})",
            self.pc, self.lr, self.xpsr, self.cfsr, self.hfsr
        )
    }
}

/// The shared region, from its first byte.
#[repr(C)]
pub struct Mailbox<const N: usize> {
    /// [`BOARD_READY`] once the board runs and has written `version`.
    pub ready: AtomicU32,
    /// The board's [`MAILBOX_VERSION`].
    pub version: AtomicU32,
    /// The board's controller grid: the `N` its firmware was built with.
    pub elements: AtomicU32,
    /// Keeps the request at 8-byte alignment.
    pub _pad: AtomicU32,
    /// Host → board.
    pub request: Slot<Request<N>>,
    /// Board → host.
    pub answer: Slot<Answer>,
    /// Board → host, once, from the HardFault handler.
    pub fault: Slot<Fault>,
}

impl<const N: usize> Default for Mailbox<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> Mailbox<N> {
    /// All empty, no board yet (what an all-zero region reads as).
    pub const fn new() -> Self {
        Self {
            ready: AtomicU32::new(0),
            version: AtomicU32::new(0),
            elements: AtomicU32::new(0),
            _pad: AtomicU32::new(0),
            request: Slot::new(Request::EMPTY),
            answer: Slot::new(Answer::EMPTY),
            fault: Slot::new(Fault::NONE),
        }
    }

    /// The board says it runs (version and grid first, then the ready word).
    pub fn announce(&self) {
        self.version.store(MAILBOX_VERSION, Ordering::Relaxed);
        self.elements.store(N as u32, Ordering::Relaxed);
        self.ready.store(BOARD_READY, Ordering::Release);
    }

    /// The board's version and grid once it runs, else `None`. The grid means something
    /// only when the version is [`MAILBOX_VERSION`] (an older board has no such word).
    pub fn board_version(&self) -> Option<(u32, u32)> {
        (self.ready.load(Ordering::Acquire) == BOARD_READY).then(|| {
            (
                self.version.load(Ordering::Relaxed),
                self.elements.load(Ordering::Relaxed),
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The offsets the board and the host must agree on, whatever their pointer size: the
    /// header, then each slot at 8-byte alignment.
    /// Each command, code and task kind is its `u32` and back; every other value is refused.
    #[test]
    fn the_codes_round_trip_and_refuse_the_rest() {
        use Command::*;
        for c in [Configure, Step, Stop, Fault, Echo] {
            assert_eq!(Command::try_from(u32::from(c)), Ok(c));
        }
        for c in [
            Code::Ok,
            Code::InvalidSettings,
            Code::UnknownCommand,
            Code::Torn,
            Code::NoEstimator,
            Code::NoIntegral,
            Code::NoAnytime,
            Code::NoTrim,
        ] {
            assert_eq!(Code::try_from(u32::from(c)), Ok(c));
        }
        for k in [TaskKind::None, TaskKind::Reach, TaskKind::Grasp] {
            assert_eq!(TaskKind::try_from(u32::from(k)), Ok(k));
        }
        for bad in [8, 0x4f43_544f, u32::MAX] {
            assert_eq!(Command::try_from(bad), Err(bad));
            assert_eq!(Code::try_from(bad), Err(bad));
            assert_eq!(TaskKind::try_from(bad), Err(bad));
        }
        assert_eq!(Command::try_from(0), Err(0));
    }

    #[test]
    fn the_layout_is_fixed() {
        // seq, command, phase, task (16), settings (24, the integral action's 32 and the
        // sensing's 128), the state's 6 numbers per element, the reading (204) and 4 of
        // padding.
        assert_eq!(core::mem::size_of::<SensingMsg>(), 128);
        assert_eq!(core::mem::size_of::<IntegralSettingsMsg>(), 32);
        assert_eq!(
            core::mem::size_of::<Request<100>>(),
            216 + 6 * 4 * 100 + 208
        );
        // seq, code, status, 12 activations, error norm, iterations, the two instruction
        // counts, the sensing counts (24), the design (76), the usage (8), the period's
        // instructions, the integral action's (48).
        assert_eq!(core::mem::size_of::<Answer>(), 240);
        let m = Mailbox::<100>::new();
        let base = core::ptr::addr_of!(m) as usize;
        let at = |p: *const u8| p as usize - base;
        assert_eq!(at(core::ptr::addr_of!(m.elements).cast()), 8);
        assert_eq!(at(core::ptr::addr_of!(m.request).cast()), 16);
        let request = 16 + 8 + 2824;
        assert_eq!(at(core::ptr::addr_of!(m.answer).cast()), request);
        assert_eq!(at(core::ptr::addr_of!(m.fault).cast()), request + 8 + 240);
        assert_eq!(
            core::mem::size_of::<Mailbox<100>>(),
            request + 8 + 240 + 8 + 20 + 4
        );
    }
}
