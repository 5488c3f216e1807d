//! `plant`: run the arm simulator from the command line.
//!
//! `plant simulate [options]` runs the rod with constant activations and prints one JSON
//! summary as its last line of output.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use clap::{Parser, Subcommand, ValueEnum};
use controller::math::Vector;
use controller::model::{Activations, MUSCLES};
use plant::args::{Switch, parse_list};
use plant::{Damping, Disc, PlantConfig, Rod};

#[derive(Parser)]
#[command(
    name = "plant",
    version,
    about = "Planar Cosserat rod simulator of the CyberOctopus arm"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Simulate the arm under constant activations (and an optional tip force or disc).
    Simulate(SimulateArgs),
}

#[derive(Clone, Copy, ValueEnum)]
enum DampingForm {
    /// `--damping` is the decay rate γ in s⁻¹ (docs/MODEL.md §5).
    Uniform,
    /// `--damping` is the paper's literal per-length coefficient (N·s/m² and N·s).
    PerLength,
}

#[derive(clap::Args)]
struct SimulateArgs {
    /// Number of elements N.
    #[arg(long, default_value_t = controller::ELEMENTS)]
    elements: usize,
    /// Simulated duration, s.
    #[arg(long, default_value_t = 1.0)]
    duration: f64,
    /// Time step, s.
    #[arg(long, default_value_t = PlantConfig::DT)]
    dt: f64,
    /// The twelve activations in [0, 1]: LMt×4, LMb×4, TM×4 (centres 0.2…0.8 L0).
    #[arg(long, value_parser = parse_activations, default_value = "0,0,0,0,0,0,0,0,0,0,0,0")]
    activations: Activations<f64>,
    /// Hill's force–length–velocity law.
    #[arg(long, value_enum, default_value_t = Switch::On)]
    hill: Switch,
    /// Damping: the decay rate γ in s⁻¹ (0 turns damping off).
    #[arg(long, default_value_t = Damping::DEFAULT_RATE)]
    damping: f64,
    /// How `--damping` is read.
    #[arg(long, value_enum, default_value_t = DampingForm::Uniform)]
    damping_form: DampingForm,
    /// External force on the tip, N, as FX,FY (lab frame, applied from t = 0).
    #[arg(long, value_parser = parse_list::<2>, default_value = "0,0")]
    tip_force: Vector<f64>,
    /// A rigid disc to touch, as X,Y,R in m.
    #[arg(long, value_parser = parse_list::<3>)]
    disc: Option<[f64; 3]>,
    /// Write a CSV: time, tip x, tip y, then x, y of every node (base first).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Write a CSV row every K steps.
    #[arg(long, default_value_t = 100)]
    every: u64,
}

fn parse_activations(text: &str) -> Result<Activations<f64>, String> {
    let u = parse_list::<MUSCLES>(text)?;
    match u.iter().position(|a| !(0.0..=1.0).contains(a)) {
        Some(i) => Err(format!(
            "activation {} is {}: it must be in [0, 1]",
            i + 1,
            u[i]
        )),
        None => Ok(u),
    }
}

fn main() -> ExitCode {
    let Command::Simulate(args) = Cli::parse().command;
    match simulate(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn simulate(args: &SimulateArgs) -> Result<(), Box<dyn std::error::Error>> {
    if !(args.duration.is_finite() && args.duration > 0.0) {
        return Err(format!("--duration must be positive, got {}", args.duration).into());
    }
    if args.every == 0 {
        return Err("--every must be at least 1".into());
    }
    let mut config = PlantConfig {
        elements: args.elements,
        dt: args.dt,
        damping: match args.damping_form {
            DampingForm::Uniform => Damping::Uniform { rate: args.damping },
            DampingForm::PerLength => Damping::PerLength {
                coefficient: args.damping,
            },
        },
        tip_force: args.tip_force,
        disc: args.disc.map(|[x, y, r]| Disc::new([x, y], r)),
        ..PlantConfig::default()
    };
    config.arm.muscles.hill.enabled = args.hill.is_on();
    let mut rod = Rod::new(config)?;
    rod.set_activations(args.activations)?;
    let steps = (args.duration / args.dt).round() as u64;

    let mut csv = match &args.out {
        Some(path) => {
            let file =
                File::create(path).map_err(|e| format!("cannot create {}: {e}", path.display()))?;
            let mut w = BufWriter::new(file);
            write!(w, "t,tip_x,tip_y")?;
            for i in 0..=rod.elements() {
                write!(w, ",x{i},y{i}")?;
            }
            writeln!(w)?;
            Some(w)
        }
        None => None,
    };

    let start = Instant::now();
    let mut result = Ok(());
    for k in 0..=steps {
        if let Some(w) = csv.as_mut().filter(|_| k % args.every == 0 || k == steps) {
            write_row(w, &rod)?;
        }
        if k < steps {
            if let Err(e) = rod.step() {
                result = Err(e);
                break;
            }
        }
    }
    let wall = start.elapsed().as_secs_f64();
    if let Some(mut w) = csv {
        w.flush()?;
    }
    result?;

    let tip = rod.tip();
    let summary = serde_json::json!({
        "steps": rod.steps(),
        "wall_s": wall,
        "steps_per_s": rod.steps() as f64 / wall,
        "tip": [tip[0], tip[1]],
        "energy": rod.energy().total(),
        "time": rod.time(),
        "max_penetration": rod.max_penetration(),
    });
    println!("{summary}");
    Ok(())
}

fn write_row(w: &mut impl Write, rod: &Rod) -> std::io::Result<()> {
    let tip = rod.tip();
    write!(w, "{},{},{},0,0", rod.time(), tip[0], tip[1])?;
    for r in &rod.state().positions {
        write!(w, ",{},{}", r[0], r[1])?;
    }
    writeln!(w)
}
