//! The messages between the plant and the controller: fixed-size `#[repr(C)]` structs of
//! arrays with stable type names, written in place in iceoryx2's shared memory.
//!
//! Units and index spaces are the controller's (SI; free nodes, elements).

use controller::model::MUSCLES;
use controller::qp::QpStatus;
use iceoryx2::prelude::{PlacementDefault, ZeroCopySend};

use crate::ELEMENTS;

/// Plant → controller: the measured state at `time`.
#[derive(Debug, Clone, ZeroCopySend, PlacementDefault)]
#[repr(C)]
#[type_name("cyberoctopus::StateMsg")]
pub struct StateMsg {
    /// Sequence number, 0, 1, 2, … one per control period.
    pub seq: u64,
    /// Simulated time of the state, s.
    pub time: f64,
    /// 1 on the last message of a run (the controller then exits), else 0.
    pub stop: u32,
    /// Padding (keeps the layout explicit).
    pub reserved: u32,
    /// Free-node positions, m.
    pub positions: [[f64; 2]; ELEMENTS],
    /// Free-node velocities, m/s.
    pub velocities: [[f64; 2]; ELEMENTS],
    /// Element angles, rad.
    pub thetas: [f64; ELEMENTS],
    /// Element angular velocities, rad/s.
    pub omegas: [f64; ELEMENTS],
}

/// Controller → plant: the activations answering state `seq`.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, PlacementDefault)]
#[repr(C)]
#[type_name("cyberoctopus::ActuationMsg")]
pub struct ActuationMsg {
    /// The sequence number of the state this answers.
    pub seq: u64,
    /// The twelve activations, in [0, 1].
    pub activations: [f64; MUSCLES],
    /// `‖e(u)‖`, N/√m.
    pub error_norm: f64,
    /// The QP's status ([`status_code`]).
    pub status: u32,
    /// The QP's iterations.
    pub iterations: u32,
}

/// The wire code of a QP status: 0 converged, 1 iteration cap, 2 non-finite input.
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
        _ => "unknown",
    }
}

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

impl std::fmt::Display for Rejection {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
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

impl ActuationMsg {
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

impl StateMsg {
    /// All zero: sequence 0 at t = 0, every node at the base.
    pub const ZERO: Self = Self {
        seq: 0,
        time: 0.0,
        stop: 0,
        reserved: 0,
        positions: [[0.0; 2]; ELEMENTS],
        velocities: [[0.0; 2]; ELEMENTS],
        thetas: [0.0; ELEMENTS],
        omegas: [0.0; ELEMENTS],
    };

    /// Fills the message in place from a plant state.
    pub fn fill(&mut self, seq: u64, time: f64, stop: bool, state: &plant::RodState) {
        self.seq = seq;
        self.time = time;
        self.stop = u32::from(stop);
        self.reserved = 0;
        self.positions.copy_from_slice(&state.positions);
        self.velocities.copy_from_slice(&state.velocities);
        self.thetas.copy_from_slice(&state.thetas);
        self.omegas.copy_from_slice(&state.omegas);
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
}
