//! The plant's errors.

use std::fmt;

use controller::ParamError;

/// Why the plant could not be built or could not go on.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum PlantError {
    /// The arm's parameters were rejected.
    Params(ParamError),
    /// A simulation setting is invalid; the text names it.
    Config(String),
    /// Activation `index` is not a finite number in [0, 1].
    Activation {
        /// Muscle index (0–11).
        index: usize,
        /// The rejected value.
        value: f64,
    },
    /// A state handed to the plant has the wrong size or a non-finite entry.
    State(String),
    /// The state became non-finite or ran away; the step is the likely cause.
    BlowUp {
        /// Simulated time of the failed step, s.
        time: f64,
        /// The time step in use, s.
        dt: f64,
        /// The plant's estimate of the largest stable time step, s.
        stable_dt: f64,
    },
}

impl fmt::Display for PlantError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Params(e) => write!(f, "invalid arm parameters: {e}"),
            Self::Config(msg) => write!(f, "invalid simulation setting: {msg}"),
            Self::Activation { index, value } => {
                write!(
                    f,
                    "activation {index} is {value}: it must be a finite number in [0, 1]"
                )
            }
            Self::State(msg) => write!(f, "invalid state: {msg}"),
            Self::BlowUp {
                time,
                dt,
                stable_dt,
            } if dt > stable_dt => write!(
                f,
                "the simulation blew up at t = {time:.6} s (non-finite or runaway state): the time \
                 step Δt = {dt:e} s is likely too large for the stiffness (estimated stable \
                 Δt ≈ {stable_dt:.2e} s)"
            ),
            Self::BlowUp {
                time,
                dt,
                stable_dt,
            } => write!(
                f,
                "the simulation blew up at t = {time:.6} s (non-finite or runaway state) although \
                 the time step Δt = {dt:e} s is below the estimated stable Δt ≈ {stable_dt:.2e} s: \
                 the likely cause is a load, activation or contact beyond what the rod takes \
                 (its deformation ran past the model's range)"
            ),
        }
    }
}

impl std::error::Error for PlantError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Params(e) => Some(e),
            _ => None,
        }
    }
}

impl From<ParamError> for PlantError {
    fn from(e: ParamError) -> Self {
        Self::Params(e)
    }
}
