//! The command line's types (clap): the commands and their options. Defaults come from the
//! library's types; what the options mean for a run is [`super::options`].

use std::path::PathBuf;

use clap::{Parser, Subcommand};
use controller::design::{DesignSettings, MAX_STARTS};
use controller::math::Vector;
use harness::options::{MissPolicy, Mode};
use harness::sweep;
use plant::args::{Switch, parse_list};

#[derive(Parser)]
#[command(name = "harness", version, about = "CyberOctopus experiments")]
pub(crate) struct Cli {
    #[command(subcommand)]
    pub(crate) command: Command,
}

#[derive(Subcommand)]
pub(crate) enum Command {
    /// Run an experiment end to end (default: the paper's reach experiment).
    Run(RunArgs),
    /// Static design (docs/MODEL.md §4): the activations α for a task, and w^d, q^d.
    #[command(subcommand)]
    Design(DesignCommand),
    /// The plant side of a HIL run, waiting for a controller node started on its own.
    PlantNode(PlantNodeArgs),
    /// The controller side of a HIL run: answers the plant node's states.
    ControllerNode(ControllerNodeArgs),
    /// The controller side of a PIL run: the firmware on QEMU's mps2-an386, bridged to the
    /// plant node's services.
    PilBridge(BridgeArgs),
    /// Many independent in-process runs of perturbed scenarios, on every core: a grid, named
    /// cases or a seeded Monte Carlo (see scenarios/sweep-smoke.toml).
    Sweep(SweepArgs),
    /// Join the folders of a sharded sweep's shards into what the unsharded sweep writes.
    SweepMerge {
        /// The shards' output folders.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output folder (default: out/<sweep name>).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// A loopback peer for transport tests: echoes each state's sequence number.
    #[command(hide = true)]
    LoopbackEcho {
        /// The service-name prefix.
        #[arg(long)]
        prefix: String,
        /// Write the number of answered states here on exit.
        #[arg(long)]
        count_file: Option<PathBuf>,
        /// Answer every K-th state wrongly three times before the right answer (0: never).
        #[arg(long, default_value_t = 0)]
        faulty: u64,
    },
}

#[derive(clap::Args)]
pub(crate) struct RunArgs {
    /// A TOML scenario (default: scenarios/reach.toml, built in).
    pub(crate) scenario: Option<PathBuf>,
    /// Where the controller runs.
    #[arg(long, value_enum, default_value_t = Mode::Hil)]
    pub(crate) mode: Mode,
    /// Output folder (default: out/<scenario name>).
    #[arg(long)]
    pub(crate) out: Option<PathBuf>,
    #[command(flatten)]
    pub(crate) timing: TimingArgs,
    /// PIL: the firmware's ELF (default: built from this source tree).
    #[arg(long)]
    pub(crate) firmware: Option<PathBuf>,
    // The help lists the grids the stack builds.
    #[arg(long, value_name = "NC", help = format!(
        "The controller's grid (overrides the scenario's `controller_elements`): its model has \
         NC elements and sees the plant's state at NC + 1 nodes; one of {:?}",
        harness::grid::GRIDS
    ))]
    pub(crate) controller_elements: Option<usize>,
    /// PIL, for tests: the board faults on purpose at this state.
    #[arg(long, hide = true)]
    pub(crate) pil_fault_at: Option<u64>,
    /// No progress bar.
    #[arg(long)]
    pub(crate) quiet: bool,
}

#[derive(clap::Args)]
pub(crate) struct SweepArgs {
    /// The sweep's TOML specification.
    pub(crate) spec: PathBuf,
    /// Output folder (default: out/<sweep name>, or out/<sweep name>/shard-K-of-N).
    #[arg(long)]
    pub(crate) out: Option<PathBuf>,
    /// Run only the K-th of N equal shares of the runs (1 ≤ K ≤ N), for `sweep-merge`.
    #[arg(long)]
    pub(crate) shard: Option<sweep::Shard>,
    /// Worker threads (default: one per core).
    #[arg(long)]
    pub(crate) jobs: Option<usize>,
    /// No progress bar.
    #[arg(long)]
    pub(crate) quiet: bool,
}

/// The plant's clock and its patience with the controller.
#[derive(clap::Args)]
pub(crate) struct TimingArgs {
    /// An answer later than this (wall time, ms) counts as a deadline miss in `summary.json`;
    /// with --realtime it is a real deadline (default: one control period).
    #[arg(long)]
    pub(crate) deadline_ms: Option<f64>,
    /// How long the plant waits for an answer before it ends the run as stalled, ms
    /// (default: 1000; PIL: 30000, for the on-board re-design at a phase switch).
    #[arg(long)]
    pub(crate) stall_timeout_ms: Option<f64>,
    /// Pace the plant to the wall clock: one control period of simulated time per period.
    #[arg(long)]
    pub(crate) realtime: bool,
    /// With --realtime: what a deadline miss does.
    #[arg(long, value_enum, default_value_t = MissPolicy::Count, requires = "realtime")]
    pub(crate) on_miss: MissPolicy,
}

#[derive(clap::Args)]
pub(crate) struct PlantNodeArgs {
    /// The TOML scenario (default: the reach experiment, built in).
    pub(crate) scenario: Option<PathBuf>,
    /// The service-name prefix both nodes share.
    #[arg(long)]
    pub(crate) prefix: String,
    /// Output folder (default: out/<scenario name>).
    #[arg(long)]
    pub(crate) out: Option<PathBuf>,
    /// The clock and the stall timeout.
    #[command(flatten)]
    pub(crate) timing: TimingArgs,
    /// The controller is a board behind `harness pil-bridge` (its instruction counts go into
    /// the CSV and the summary).
    #[arg(long)]
    pub(crate) pil: bool,
}

#[derive(clap::Args)]
pub(crate) struct ControllerNodeArgs {
    /// The TOML scenario (default: the reach experiment, built in).
    pub(crate) scenario: Option<PathBuf>,
    /// The service-name prefix both nodes share.
    #[arg(long)]
    pub(crate) prefix: String,
}

#[derive(clap::Args)]
pub(crate) struct BridgeArgs {
    /// The TOML scenario (default: the reach experiment, built in).
    pub(crate) scenario: Option<PathBuf>,
    /// The service-name prefix the plant node uses.
    #[arg(long)]
    pub(crate) prefix: String,
    /// The firmware's ELF (default: built from this source tree).
    #[arg(long)]
    pub(crate) firmware: Option<PathBuf>,
    /// For tests: the board faults on purpose at this state.
    #[arg(long, hide = true)]
    pub(crate) fault_at: Option<u64>,
}

#[derive(Subcommand)]
pub(crate) enum DesignCommand {
    /// Bring the tip to a target.
    Reach {
        /// The target, X,Y in m.
        #[arg(long, value_parser = parse_list::<2>)]
        target: Vector<f64>,
        #[command(flatten)]
        common: Common,
    },
    /// Wrap the distal arm around a disc without penetrating it.
    Grasp {
        /// The disc's centre, X,Y in m.
        #[arg(long, value_parser = parse_list::<2>, default_value = "0.06,0.05")]
        center: Vector<f64>,
        /// The disc's radius, m.
        #[arg(long, default_value_t = 0.02)]
        radius: f64,
        #[command(flatten)]
        common: Common,
    },
}

#[derive(clap::Args)]
pub(crate) struct Common {
    /// Hill's force–length law in the design.
    #[arg(long, value_enum, default_value_t = Switch::On)]
    pub(crate) hill: Switch,
    // Starting points of the multi-start.
    #[arg(long, default_value_t = DesignSettings::default().starts,
          help = format!("Starting points of the multi-start (1–{MAX_STARTS})"))]
    pub(crate) starts: usize,
    /// A uniform scale of both muscle groups' maximum stresses `n_max` (1: the paper's table).
    #[arg(long, default_value_t = 1.0)]
    pub(crate) strength: f64,
    /// Also write w^d(s) and q^d(s) to this JSON file.
    #[arg(long)]
    pub(crate) out: Option<PathBuf>,
}
