//! `harness`: the CyberOctopus experiments from the command line.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use controller::ArmParams;
use controller::design::{DesignSettings, MAX_STARTS, Task};
use controller::math::Vector;
use harness::run::{self, MissPolicy, Mode, RunOptions};
use harness::scenario::{MAX_STRENGTH, Scenario};
use harness::summary::Summary;
use harness::sweep::{self, SweepOptions, spec::Plan, stats::SweepSummary};
use harness::{design, nodes, pil};
use plant::args::{Switch, parse_list};
use std::time::Duration;

#[derive(Parser)]
#[command(name = "harness", version, about = "CyberOctopus experiments")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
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
struct RunArgs {
    /// A TOML scenario (default: scenarios/reach.toml, built in).
    scenario: Option<PathBuf>,
    /// Where the controller runs.
    #[arg(long, value_enum, default_value_t = Mode::Hil)]
    mode: Mode,
    /// Output folder (default: out/<scenario name>).
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    timing: TimingArgs,
    /// PIL: the firmware's ELF (default: built from this source tree).
    #[arg(long)]
    firmware: Option<PathBuf>,
    // The help lists the grids the stack builds.
    #[arg(long, value_name = "NC", help = format!(
        "The controller's grid (overrides the scenario's `controller_elements`): its model has \
         NC elements and sees the plant's state at NC + 1 nodes; one of {:?}",
        harness::grid::GRIDS
    ))]
    controller_elements: Option<usize>,
    /// PIL, for tests: the board faults on purpose at this state.
    #[arg(long, hide = true)]
    pil_fault_at: Option<u64>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

#[derive(clap::Args)]
struct SweepArgs {
    /// The sweep's TOML specification.
    spec: PathBuf,
    /// Output folder (default: out/<sweep name>, or out/<sweep name>/shard-K-of-N).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Run only the K-th of N equal shares of the runs (1 ≤ K ≤ N), for `sweep-merge`.
    #[arg(long)]
    shard: Option<sweep::Shard>,
    /// Worker threads (default: one per core).
    #[arg(long)]
    jobs: Option<usize>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

/// The plant's clock and its patience with the controller.
#[derive(clap::Args)]
struct TimingArgs {
    /// An answer later than this (wall time, ms) counts as a deadline miss in `summary.json`;
    /// with --realtime it is a real deadline (default: one control period).
    #[arg(long)]
    deadline_ms: Option<f64>,
    /// How long the plant waits for an answer before it ends the run as stalled, ms
    /// (default: 1000; PIL: 30000, for the on-board re-design at a phase switch).
    #[arg(long)]
    stall_timeout_ms: Option<f64>,
    /// Pace the plant to the wall clock: one control period of simulated time per period.
    #[arg(long)]
    realtime: bool,
    /// With --realtime: what a deadline miss does.
    #[arg(long, value_enum, default_value_t = MissPolicy::Count, requires = "realtime")]
    on_miss: MissPolicy,
}

#[derive(clap::Args)]
struct PlantNodeArgs {
    /// The TOML scenario (default: the reach experiment, built in).
    scenario: Option<PathBuf>,
    /// The service-name prefix both nodes share.
    #[arg(long)]
    prefix: String,
    /// Output folder (default: out/<scenario name>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// The clock and the stall timeout.
    #[command(flatten)]
    timing: TimingArgs,
    /// The controller is a board behind `harness pil-bridge` (its instruction counts go into
    /// the CSV and the summary).
    #[arg(long)]
    pil: bool,
}

#[derive(clap::Args)]
struct ControllerNodeArgs {
    /// The TOML scenario (default: the reach experiment, built in).
    scenario: Option<PathBuf>,
    /// The service-name prefix both nodes share.
    #[arg(long)]
    prefix: String,
}

#[derive(clap::Args)]
struct BridgeArgs {
    /// The TOML scenario (default: the reach experiment, built in).
    scenario: Option<PathBuf>,
    /// The service-name prefix the plant node uses.
    #[arg(long)]
    prefix: String,
    /// The firmware's ELF (default: built from this source tree).
    #[arg(long)]
    firmware: Option<PathBuf>,
    /// For tests: the board faults on purpose at this state.
    #[arg(long, hide = true)]
    fault_at: Option<u64>,
}

#[derive(Subcommand)]
enum DesignCommand {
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
struct Common {
    /// Hill's force–length law in the design.
    #[arg(long, value_enum, default_value_t = Switch::On)]
    hill: Switch,
    // Starting points of the multi-start.
    #[arg(long, default_value_t = DesignSettings::default().starts,
          help = format!("Starting points of the multi-start (1–{MAX_STARTS})"))]
    starts: usize,
    /// A uniform scale of both muscle groups' maximum stresses `n_max` (1: the paper's table).
    #[arg(long, default_value_t = 1.0)]
    strength: f64,
    /// Also write w^d(s) and q^d(s) to this JSON file.
    #[arg(long)]
    out: Option<PathBuf>,
}

fn main() -> ExitCode {
    let result = match Cli::parse().command {
        Command::Design(command) => run_design(command),
        Command::Run(args) => run_experiment(args),
        Command::PlantNode(args) => plant_node(args),
        Command::ControllerNode(args) => controller_node(args),
        Command::PilBridge(args) => pil_bridge(args),
        Command::Sweep(args) => run_sweep(args),
        Command::SweepMerge { dirs, out } => sweep_merge(&dirs, out),
        Command::LoopbackEcho {
            prefix,
            count_file,
            faulty,
        } => nodes::echo_node(&prefix, faulty)
            .map_err(Into::into)
            .and_then(|n| match count_file {
                Some(p) => std::fs::write(p, n.to_string()).map_err(Into::into),
                None => Ok(()),
            }),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn load(path: Option<&PathBuf>) -> Result<Scenario, Box<dyn std::error::Error>> {
    Ok(match path {
        Some(p) => Scenario::load(p)?,
        None => Scenario::reach(),
    })
}

fn options(
    scenario: &Scenario,
    mode: Mode,
    out: Option<PathBuf>,
    timing: &TimingArgs,
) -> Result<RunOptions, Box<dyn std::error::Error>> {
    let ms = |name: &str, v: f64| -> Result<Duration, Box<dyn std::error::Error>> {
        if v.is_finite() && v > 0.0 && v <= 3.6e6 {
            Ok(Duration::from_secs_f64(v * 1e-3))
        } else {
            Err(format!("--{name} must be positive and at most an hour, got {v}").into())
        }
    };
    let mut opts = RunOptions::new(
        scenario,
        out.unwrap_or_else(|| PathBuf::from("out").join(&scenario.name)),
    );
    opts.mode = mode;
    if let Some(d) = timing.deadline_ms {
        opts.deadline = ms("deadline-ms", d)?;
    }
    opts.stall = match timing.stall_timeout_ms {
        Some(v) => ms("stall-timeout-ms", v)?,
        None if mode == Mode::Pil => run::DEFAULT_PIL_STALL,
        None => run::DEFAULT_STALL,
    };
    opts.realtime = timing.realtime;
    opts.on_miss = timing.on_miss;
    opts.progress = true;
    Ok(opts)
}

fn report(summary: &Summary, out: &std::path::Path) -> Result<(), Box<dyn std::error::Error>> {
    for (i, p) in summary.phases.iter().enumerate() {
        let reach = match p.target_reached {
            Some(false) => ", out of reach",
            _ => "",
        };
        eprintln!(
            "phase {}: tip {:.2} mm from the target (design {:.2} mm{reach}), {:.3} mm from the \
             design's tip, error ratio {:.3}",
            i + 1,
            p.final_tip_distance * 1e3,
            p.design_tip_distance * 1e3,
            p.final_to_design_distance * 1e3,
            p.error_ratio_end,
        );
    }
    let l = &summary.latency_us;
    eprintln!(
        "latency p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs; {} answers later than {:.3} ms",
        l.p50, l.p99, l.max, summary.deadline_misses, summary.deadline_ms
    );
    let mut figures = "arm.png, activations.png, error.png".to_owned();
    if let Some(b) = &summary.board {
        let i = &b.instructions;
        eprintln!(
            "board: instructions per step p50 {}, p99 {}, max {}; re-designs {:?}; stack {} B, \
             RAM {} B",
            i.p50,
            i.p99,
            i.max,
            b.redesign_instructions,
            b.stack_high_water_bytes,
            b.ram_used_bytes
        );
        figures.push_str(", instructions.png");
    }
    eprintln!(
        "wrote {} (timeseries.csv, summary.json, {figures})",
        out.display()
    );
    println!("{}", serde_json::to_string(summary)?);
    Ok(())
}

fn run_experiment(args: RunArgs) -> Result<(), Box<dyn std::error::Error>> {
    let mut scenario = load(args.scenario.as_ref())?;
    if let Some(nc) = args.controller_elements {
        harness::grid::check(nc).map_err(|e| format!("--controller-elements {e}, got {nc}"))?;
        scenario.controller_elements = nc;
    }
    let mut opts = options(&scenario, args.mode, args.out, &args.timing)?;
    opts.progress = !args.quiet;
    opts.firmware = args.firmware;
    opts.fault_at = args.pil_fault_at;
    let summary = run::run(&scenario, &opts)?;
    report(&summary, &opts.out)
}

fn plant_node(args: PlantNodeArgs) -> Result<(), Box<dyn std::error::Error>> {
    let scenario = load(args.scenario.as_ref())?;
    let mode = if args.pil { Mode::Pil } else { Mode::Hil };
    let mut opts = options(&scenario, mode, args.out, &args.timing)?;
    opts.spawn = false;
    opts.prefix = Some(args.prefix);
    let summary = run::run(&scenario, &opts)?;
    report(&summary, &opts.out)
}

fn controller_node(args: ControllerNodeArgs) -> Result<(), Box<dyn std::error::Error>> {
    let scenario = load(args.scenario.as_ref())?;
    nodes::controller_node(&args.prefix, &scenario)?;
    Ok(())
}

fn pil_bridge(args: BridgeArgs) -> Result<(), Box<dyn std::error::Error>> {
    let scenario = load(args.scenario.as_ref())?;
    let opts = pil::BridgeOptions {
        firmware: pil::firmware(args.firmware.as_deref(), scenario.controller_elements)?,
        fault_at: args.fault_at,
    };
    pil::bridge(&args.prefix, &scenario, &opts)?;
    Ok(())
}

fn run_sweep(args: SweepArgs) -> Result<(), Box<dyn std::error::Error>> {
    let plan = Plan::load(&args.spec)?;
    if args.jobs == Some(0) {
        return Err("--jobs must be at least 1".into());
    }
    let out = args.out.unwrap_or_else(|| {
        let root = PathBuf::from("out").join(&plan.spec.name);
        match args.shard {
            Some(s) => root.join(format!("shard-{}-of-{}", s.k, s.n)),
            None => root,
        }
    });
    let opts = SweepOptions {
        out: out.clone(),
        shard: args.shard,
        jobs: args.jobs,
        progress: !args.quiet,
    };
    let report = sweep::run(&plan, &opts)?;
    eprintln!(
        "{} runs in {:.1} s ({:.1} runs per minute)",
        report.runs,
        report.wall_s,
        report.runs as f64 / report.wall_s.max(1e-9) * 60.0,
    );
    match &report.summary {
        Some(summary) => report_sweep(summary, &out, &report.figures),
        None => {
            eprintln!(
                "wrote {} (runs.csv, wall.csv, shard.json, sweep.toml)",
                out.display()
            );
            Ok(())
        }
    }
}

fn sweep_merge(dirs: &[PathBuf], out: Option<PathBuf>) -> Result<(), Box<dyn std::error::Error>> {
    let first = dirs.first().ok_or("sweep-merge: no folders given")?;
    let text = std::fs::read_to_string(first.join("sweep.toml"))
        .map_err(|e| format!("cannot read {}: {e}", first.join("sweep.toml").display()))?;
    let spec: sweep::spec::SweepSpec = toml::from_str(&text)?;
    spec.validate()?;
    let out = out.unwrap_or_else(|| PathBuf::from("out").join(&spec.name));
    let (summary, figures) = sweep::merge(dirs, &out)?;
    report_sweep(&summary, &out, &figures)
}

fn report_sweep(
    summary: &SweepSummary,
    out: &std::path::Path,
    figures: &[String],
) -> Result<(), Box<dyn std::error::Error>> {
    eprintln!(
        "{} of {} runs succeeded (tip within {:.3} mm of its design at every phase's end); {} \
         failed",
        summary.succeeded,
        summary.runs,
        summary.tolerance * 1e3,
        summary.runs - summary.completed
    );
    for (p, s) in summary.phases.iter().enumerate() {
        eprintln!(
            "phase {}: tip to design median {:.3} mm, p90 {:.3} mm, max {:.3} mm",
            p + 1,
            s.tip_to_design.median * 1e3,
            s.tip_to_design.p90 * 1e3,
            s.tip_to_design.max * 1e3
        );
    }
    eprintln!(
        "wrote {} (runs.csv, wall.csv, sweep.json, sweep.toml, scenario.toml{})",
        out.display(),
        figures.iter().map(|f| format!(", {f}")).collect::<String>()
    );
    println!("{}", serde_json::to_string(summary)?);
    Ok(())
}

fn run_design(command: DesignCommand) -> Result<(), Box<dyn std::error::Error>> {
    let (task, common) = match command {
        DesignCommand::Reach { target, common } => (Task::reach(target), common),
        DesignCommand::Grasp {
            center,
            radius,
            common,
        } => (Task::grasp(center, radius), common),
    };
    if !(1..=MAX_STARTS).contains(&common.starts) {
        return Err(format!(
            "--starts must be in 1..={MAX_STARTS}, got {}",
            common.starts
        )
        .into());
    }
    if !(common.strength.is_finite() && common.strength > 0.0 && common.strength <= MAX_STRENGTH) {
        return Err(format!(
            "--strength must be in (0, {MAX_STRENGTH}], got {}",
            common.strength
        )
        .into());
    }
    let mut arm = ArmParams::default();
    arm.muscles = arm.muscles.scaled(common.strength);
    arm.muscles.hill.enabled = common.hill.is_on();
    let settings = DesignSettings {
        starts: common.starts,
        ..DesignSettings::default()
    };
    let outcome = design::run(&arm, task, &settings)?;
    let status = outcome.design.status;
    if !status.converged() {
        eprintln!(
            "warning: the design did not converge ({}); the result is the best point found",
            status.name()
        );
    }
    if let Some(path) = &common.out {
        let text = serde_json::to_string_pretty(&design::fields(&arm, &task, &outcome))?;
        std::fs::write(path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    }
    println!("{}", design::summary(&outcome));
    Ok(())
}
