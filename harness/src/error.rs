//! Why a run stopped early, and the one way a run names a file it could not write.

use std::path::Path;

use crate::link::LinkError;

/// Why a run stopped early. Whatever was recorded up to then is on disk.
#[derive(Debug)]
pub enum RunError {
    /// Files could not be written.
    Io(String),
    /// The controller link failed; the plant went to safe (zero) activations.
    Link {
        /// Simulated time of the failure, s.
        time: f64,
        /// What failed.
        error: LinkError,
    },
    /// A realtime run with `--on-miss stop` missed a deadline; the plant went to safe (zero)
    /// activations.
    DeadlineMiss {
        /// Simulated time of the state answered late, s.
        time: f64,
        /// How long the answer took, s.
        latency: f64,
        /// The deadline, s.
        deadline: f64,
    },
    /// The controller had no accepted sensor frame for longer than its timeout; the plant went
    /// to safe (zero) activations.
    SensingLost {
        /// Simulated time of the state answered as lost, s.
        time: f64,
        /// The timeout, s.
        timeout: f64,
    },
    /// The controller could not be set up (the firmware, the emulator).
    Setup(String),
    /// The plant blew up.
    Plant(plant::PlantError),
    /// The run's results hold non-finite numbers (the keys are named); nothing is reported.
    NonFinite(Vec<String>),
}

impl std::fmt::Display for RunError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Io(e) => write!(f, "{e}"),
            Self::Link { time, error } => write!(
                f,
                "controller fault at t = {time:.3} s: {error}; the plant switched to safe \
                 (zero) activations and the data up to then are written"
            ),
            Self::DeadlineMiss {
                time,
                latency,
                deadline,
            } => write!(
                f,
                "deadline miss at t = {time:.3} s: the answer took {:.3} ms, more than the \
                 {:.3} ms deadline (--on-miss stop); the plant switched to safe (zero) \
                 activations and the data up to then are written",
                latency * 1e3,
                deadline * 1e3
            ),
            Self::SensingLost { time, timeout } => write!(
                f,
                "the controller lost its estimate at t = {time:.3} s: no sensor frame accepted \
                 for more than {:.1} ms (`sensing.timeout`); the plant switched to safe (zero) \
                 activations and the data up to then are written",
                timeout * 1e3
            ),
            Self::Setup(e) => write!(f, "{e}"),
            Self::Plant(e) => write!(f, "plant: {e}"),
            Self::NonFinite(keys) => write!(
                f,
                "the run's results are not finite at {}: not reported",
                keys.join(", ")
            ),
        }
    }
}

impl std::error::Error for RunError {}

/// The error of writing the file `what`, for `map_err`.
pub(crate) fn io(what: &Path) -> impl Fn(std::io::Error) -> RunError + '_ {
    move |e| RunError::Io(format!("cannot write {}: {e}", what.display()))
}
