//! `harness`: the CyberOctopus experiments from the command line. The clap types are
//! [`args`], what their options mean for a run is [`options`], and what a command prints is
//! [`print`]; each command's work is the `harness` library's.

mod args;
mod options;
mod print;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
use controller::design::Task;
use harness::options::Mode;
use harness::setup::Setup;
use harness::sweep::{self, SweepOptions, spec::Plan};
use harness::{design, nodes, pil, run};

use args::{
    BridgeArgs, Cli, Command, ControllerNodeArgs, DesignCommand, PlantNodeArgs, RunArgs, SweepArgs,
};
use options::Error;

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

fn run_experiment(args: RunArgs) -> Result<(), Error> {
    let mut scenario = options::scenario(args.scenario.as_ref())?;
    if let Some(nc) = args.controller_elements {
        harness::grid::check(nc).map_err(|e| format!("--controller-elements {e}, got {nc}"))?;
        scenario.controller_elements = nc;
    }
    let mut opts = options::run(&scenario, args.mode, args.out, &args.timing)?;
    opts.progress = !args.quiet;
    opts.firmware = args.firmware;
    opts.fault_at = args.pil_fault_at;
    let summary = run::run(&scenario, &opts)?;
    print::run(&summary, &opts.out)
}

fn plant_node(args: PlantNodeArgs) -> Result<(), Error> {
    let scenario = options::scenario(args.scenario.as_ref())?;
    let mode = if args.pil { Mode::Pil } else { Mode::Hil };
    let mut opts = options::run(&scenario, mode, args.out, &args.timing)?;
    opts.spawn = false;
    opts.prefix = Some(args.prefix);
    let summary = run::run(&scenario, &opts)?;
    print::run(&summary, &opts.out)
}

fn controller_node(args: ControllerNodeArgs) -> Result<(), Error> {
    let scenario = options::scenario(args.scenario.as_ref())?;
    nodes::controller_node(&args.prefix, &scenario)?;
    Ok(())
}

fn pil_bridge(args: BridgeArgs) -> Result<(), Error> {
    let scenario = options::scenario(args.scenario.as_ref())?;
    let opts = pil::BridgeOptions {
        firmware: pil::firmware(
            args.firmware.as_deref(),
            scenario.controller_elements,
            pil::Features::of(&Setup::of(&scenario).controller),
        )?,
        fault_at: args.fault_at,
    };
    pil::bridge(&args.prefix, &scenario, &opts)?;
    Ok(())
}

fn run_sweep(args: SweepArgs) -> Result<(), Error> {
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
        Some(summary) => print::sweep(summary, &out, &report.figures),
        None => {
            eprintln!(
                "wrote {} (runs.csv, wall.csv, shard.json, sweep.toml)",
                out.display()
            );
            Ok(())
        }
    }
}

fn sweep_merge(dirs: &[PathBuf], out: Option<PathBuf>) -> Result<(), Error> {
    let first = dirs.first().ok_or("sweep-merge: no folders given")?;
    let text = std::fs::read_to_string(first.join("sweep.toml"))
        .map_err(|e| format!("cannot read {}: {e}", first.join("sweep.toml").display()))?;
    let spec: sweep::spec::SweepSpec = toml::from_str(&text)?;
    spec.validate()?;
    let out = out.unwrap_or_else(|| PathBuf::from("out").join(&spec.name));
    let (summary, figures) = sweep::merge(dirs, &out)?;
    print::sweep(&summary, &out, &figures)
}

fn run_design(command: DesignCommand) -> Result<(), Error> {
    let (task, common) = match command {
        DesignCommand::Reach { target, common } => (Task::reach(target), common),
        DesignCommand::Grasp {
            center,
            radius,
            common,
        } => (Task::grasp(center, radius), common),
    };
    let (arm, settings) = options::design(&common)?;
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
