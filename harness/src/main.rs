//! `harness`: the CyberOctopus experiments from the command line.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use controller::ArmParams;
use controller::design::{DesignSettings, Task};
use harness::design;
use plant::args::{Switch, parse_list};

#[derive(Parser)]
#[command(name = "harness", version, about = "CyberOctopus experiments")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Static design (MODEL.md §4): the activations α for a task, and w^d, q^d.
    #[command(subcommand)]
    Design(DesignCommand),
}

#[derive(Subcommand)]
enum DesignCommand {
    /// Bring the tip to a target.
    Reach {
        /// The target, X,Y in m.
        #[arg(long, value_parser = parse_list::<2>)]
        target: [f64; 2],
        #[command(flatten)]
        common: Common,
    },
    /// Wrap the distal arm around a disc without penetrating it.
    Grasp {
        /// The disc's centre, X,Y in m.
        #[arg(long, value_parser = parse_list::<2>, default_value = "0.06,0.05")]
        center: [f64; 2],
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
    /// Starting points of the multi-start (1–16).
    #[arg(long, default_value_t = 4)]
    starts: usize,
    /// Also write w^d(s) and q^d(s) to this JSON file.
    #[arg(long)]
    out: Option<PathBuf>,
}

fn main() -> ExitCode {
    let Command::Design(command) = Cli::parse().command;
    match run_design(command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run_design(command: DesignCommand) -> Result<(), Box<dyn std::error::Error>> {
    let (task, common) = match command {
        DesignCommand::Reach { target, common } => (Task::Reach { target }, common),
        DesignCommand::Grasp {
            center,
            radius,
            common,
        } => {
            if !radius.is_finite() {
                return Err(format!("--radius must be finite, got {radius}").into());
            }
            (
                Task::Grasp {
                    centre: center,
                    radius,
                },
                common,
            )
        }
    };
    if !(1..=16).contains(&common.starts) {
        return Err(format!("--starts must be in 1..=16, got {}", common.starts).into());
    }
    let mut arm = ArmParams::default();
    arm.muscles.hill.enabled = common.hill.is_on();
    let settings = DesignSettings {
        starts: common.starts,
        ..DesignSettings::default()
    };
    let outcome = design::run(&arm, task, &settings)?;
    if let Some(path) = &common.out {
        let text = serde_json::to_string_pretty(&design::fields(&arm, &task, &outcome))?;
        std::fs::write(path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    }
    println!("{}", design::summary(&outcome));
    Ok(())
}
