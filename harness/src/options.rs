//! How to run a scenario: where the controller runs, the clock, the patience with the
//! controller, and the outputs ([`RunOptions`]).

use std::path::PathBuf;
use std::time::Duration;

/// Where the controller runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Mode {
    /// A separate process over iceoryx2 shared memory (hardware in the loop).
    Hil,
    /// In this process, called directly.
    InProcess,
    /// The firmware on QEMU's emulated Cortex-M4F, behind a bridge process (processor in the
    /// loop).
    Pil,
}

impl Mode {
    /// The mode's name in `summary.json`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Hil => "hil",
            Self::InProcess => "in-process",
            Self::Pil => "pil",
        }
    }
}

/// What a realtime run does when an answer misses its deadline.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum MissPolicy {
    /// Count the miss, use the late answer and go on.
    Count,
    /// Relax the muscles and end the run with an error (the data up to then are written).
    Stop,
}

/// How to run.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Where the controller runs.
    pub mode: Mode,
    /// Output folder.
    pub out: PathBuf,
    /// An answer later than this (wall time from sending the state) is a deadline miss.
    pub deadline: Duration,
    /// How long the plant waits for an answer before it declares the controller stalled.
    pub stall: Duration,
    /// Pace the plant to the wall clock (one control period per period of wall time).
    pub realtime: bool,
    /// Realtime runs: what a deadline miss does.
    pub on_miss: MissPolicy,
    /// Show a progress bar on standard error.
    pub progress: bool,
    /// HIL: start the controller node as a child process (otherwise one is expected to be
    /// started on its own under `prefix`).
    pub spawn: bool,
    /// HIL: the service-name prefix (a fresh per-run one if `None`).
    pub prefix: Option<String>,
    /// HIL: the `harness` executable to start as the controller node (this executable if
    /// `None`, which is right for the `harness` command itself; a library user must name it).
    pub controller_exe: Option<PathBuf>,
    /// PIL: the firmware's ELF (built from this source tree if `None`).
    pub firmware: Option<PathBuf>,
    /// PIL, for tests: the state of this number makes the board fault on purpose.
    pub fault_at: Option<u64>,
}

impl RunOptions {
    /// The defaults for a scenario of control period `control_period` (s): HIL, a spawned
    /// controller node, a deadline of one control period, a stall timeout of 1 s, simulated
    /// time, output to `out`.
    pub fn new(control_period: f64, out: PathBuf) -> Self {
        Self {
            mode: Mode::Hil,
            out,
            deadline: Duration::from_secs_f64(control_period),
            stall: DEFAULT_STALL,
            realtime: false,
            on_miss: MissPolicy::Count,
            progress: false,
            spawn: true,
            prefix: None,
            controller_exe: None,
            firmware: None,
            fault_at: None,
        }
    }
}

/// The default stall timeout: far above any scheduling delay of a loaded desktop, and short
/// enough that a hung controller ends the run promptly.
pub const DEFAULT_STALL: Duration = Duration::from_secs(1);

/// The default stall timeout of a PIL run: its answer at a phase switch includes the
/// on-board re-design, seconds of emulated work (docs/PIL.md has the figures).
pub const DEFAULT_PIL_STALL: Duration = Duration::from_secs(30);
