//! `harness run`: a scenario end to end — designs, the closed loop (in process, or as two
//! processes over iceoryx2), the CSV time series, `summary.json` and the figures.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use controller::design::{Design, Task};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use plant::{Disc, PlantConfig, Rod, RodState};
use serde_json::{Value, json};

use crate::ELEMENTS;
use crate::brain::{self, Brain};
use crate::figures::{self, Snapshot, Trace};
use crate::hil::{LinkError, PlantLink};
use crate::scenario::Scenario;
use crate::wire::{ActuationMsg, StateMsg, status_name};

/// Where the controller runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Mode {
    /// A separate process over iceoryx2 shared memory (hardware in the loop).
    Hil,
    /// In this process, called directly.
    InProcess,
}

/// How to run.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// Where the controller runs.
    pub mode: Mode,
    /// Output folder.
    pub out: PathBuf,
    /// How long the plant waits for an answer before it declares the controller stalled.
    pub deadline: Duration,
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
}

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
    /// The plant blew up.
    Plant(plant::PlantError),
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
            Self::Plant(e) => write!(f, "plant: {e}"),
        }
    }
}

impl std::error::Error for RunError {}

fn io(what: &Path) -> impl Fn(std::io::Error) -> RunError + '_ {
    move |e| RunError::Io(format!("cannot write {}: {e}", what.display()))
}

enum Link {
    InProcess(Box<Brain>, Box<StateMsg>),
    Hil(Box<PlantLink>),
}

impl Link {
    fn exchange(
        &mut self,
        seq: u64,
        time: f64,
        state: &RodState,
    ) -> Result<ActuationMsg, LinkError> {
        match self {
            Link::InProcess(brain, msg) => {
                msg.fill(seq, time, false, state);
                Ok(brain.answer(msg))
            }
            Link::Hil(link) => link.exchange(|m| m.fill(seq, time, false, state), seq),
        }
    }
}

/// The distance between two points, m.
fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// The plant a scenario runs: its arm, step, damping and disc, straight at rest.
pub fn plant(scenario: &Scenario) -> Result<Rod, plant::PlantError> {
    Rod::new(PlantConfig {
        arm: brain::arm(scenario),
        elements: ELEMENTS,
        dt: scenario.dt,
        damping: plant::Damping::Uniform {
            rate: scenario.damping,
        },
        disc: scenario.disc.map(|d| Disc {
            stiffness: scenario.contact_stiffness,
            damping: scenario.contact_damping,
            ..Disc::new(d.centre, d.radius)
        }),
        ..PlantConfig::default()
    })
}

/// Runs `scenario`; returns the summary (also written to `out/summary.json`).
pub fn run(scenario: &Scenario, opts: &RunOptions) -> Result<Value, RunError> {
    let started = Instant::now();
    std::fs::create_dir_all(&opts.out).map_err(io(&opts.out))?;
    let scenario_path = opts.out.join("scenario.toml");
    let text = toml::to_string(scenario).map_err(|e| RunError::Io(e.to_string()))?;
    std::fs::write(&scenario_path, text).map_err(io(&scenario_path))?;

    let designs = brain::designs(scenario);
    let mut rod = plant(scenario).map_err(RunError::Plant)?;

    let mut link = match opts.mode {
        Mode::InProcess => Link::InProcess(
            Box::new(Brain::with_designs(scenario, designs.clone())),
            Box::new(StateMsg::ZERO),
        ),
        Mode::Hil => {
            let prefix = opts.prefix.clone().unwrap_or_else(fresh_prefix);
            let child = if opts.spawn {
                let exe = match &opts.controller_exe {
                    Some(exe) => exe.clone(),
                    None => std::env::current_exe().map_err(|e| RunError::Io(e.to_string()))?,
                };
                Some(
                    Command::new(exe)
                        .arg("controller-node")
                        .arg(&scenario_path)
                        .args(["--prefix", &prefix])
                        .stdin(Stdio::null())
                        .stdout(Stdio::null())
                        .spawn()
                        .map_err(|e| {
                            RunError::Io(format!("cannot start the controller node: {e}"))
                        })?,
                )
            } else {
                None
            };
            let link = PlantLink::connect(&prefix, child, opts.deadline, Duration::from_secs(60))
                .map_err(|error| RunError::Link { time: 0.0, error })?;
            if let Some(pid) = link.child_id() {
                std::fs::write(opts.out.join("controller.pid"), pid.to_string())
                    .map_err(io(&opts.out))?;
            }
            Link::Hil(Box::new(link))
        }
    };

    let csv_path = opts.out.join("timeseries.csv");
    let mut csv = BufWriter::new(File::create(&csv_path).map_err(io(&csv_path))?);
    write!(csv, "t,tip_x,tip_y").map_err(io(&csv_path))?;
    for name in figures::MUSCLE_NAMES {
        write!(csv, ",u_{name}").map_err(io(&csv_path))?;
    }
    writeln!(csv, ",error_ratio,error_norm,qp_status,qp_iterations").map_err(io(&csv_path))?;

    let periods = scenario.periods();
    let hold = scenario.hold();
    let bar = if opts.progress {
        ProgressBar::new(periods)
    } else {
        ProgressBar::with_draw_target(Some(periods), ProgressDrawTarget::hidden())
    };
    bar.set_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} ms ({eta})")
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar.set_message(format!("{} ({:?})", scenario.name, opts.mode));

    let mut trace = Trace::default();
    let mut phase_ends: Vec<PhaseEnd> = Vec::new();
    let mut latencies = Vec::with_capacity(periods as usize);
    let mut phase = 0;
    let mut e0 = f64::NAN;
    let mut ratio = f64::NAN;
    let snapshot_every = (0.25 / scenario.control_period).round().max(1.0) as u64;
    let loop_start = Instant::now();
    let mut failure = None;
    for k in 0..periods {
        let t = rod.time();
        let p = scenario.phase_at(t);
        if p != phase {
            phase_ends.push(PhaseEnd::at(&rod, ratio));
            trace
                .snapshots
                .push(Snapshot::of(&rod, phase, rod.activations()));
            phase = p;
            e0 = f64::NAN;
        }
        let sent = Instant::now();
        let act = match link.exchange(k, t, rod.state()) {
            Ok(a) => a,
            Err(error) => {
                // Safe activations: the muscles relax.
                let _ = rod.set_activations([0.0; 12]);
                failure = Some(RunError::Link { time: t, error });
                break;
            }
        };
        latencies.push(sent.elapsed().as_secs_f64() * 1e6);
        if !e0.is_finite() {
            e0 = act.error_norm;
        }
        ratio = if e0 > 0.0 { act.error_norm / e0 } else { 0.0 };
        if let Err(e) = rod.set_activations(act.activations) {
            failure = Some(RunError::Plant(e));
            break;
        }
        let tip = rod.tip();
        write!(csv, "{t},{},{}", tip[0], tip[1]).map_err(io(&csv_path))?;
        for u in act.activations {
            write!(csv, ",{u}").map_err(io(&csv_path))?;
        }
        writeln!(
            csv,
            ",{ratio},{},{},{}",
            act.error_norm,
            status_name(act.status),
            act.iterations
        )
        .map_err(io(&csv_path))?;
        trace.push(t, act.activations, ratio);
        if k % snapshot_every == 0 {
            trace
                .snapshots
                .push(Snapshot::of(&rod, phase, act.activations));
        }
        if let Err(e) = rod.advance(hold) {
            failure = Some(RunError::Plant(e));
            break;
        }
        bar.inc(1);
    }
    let loop_wall = loop_start.elapsed().as_secs_f64();
    bar.finish_and_clear();
    csv.flush().map_err(io(&csv_path))?;
    drop(csv);
    if let Link::Hil(l) = link {
        let rejected = (l.rejected, l.last_rejection.clone());
        if failure.is_none() {
            l.finish(rod.state(), periods, rod.time());
        }
        if rejected.0 > 0 {
            eprintln!(
                "warning: {} controller answers were rejected (last: {})",
                rejected.0,
                rejected.1.map(|r| r.to_string()).unwrap_or_default()
            );
        }
        trace.rejected = rejected.0;
    }
    if let Some(f) = failure {
        return Err(f);
    }
    phase_ends.push(PhaseEnd::at(&rod, ratio));
    trace
        .snapshots
        .push(Snapshot::of(&rod, phase, rod.activations()));

    let mut summary = summarise(
        scenario,
        opts,
        &designs,
        &phase_ends,
        &rod,
        &mut latencies,
        loop_wall,
        trace.rejected,
    );
    figures::draw(&opts.out, scenario, &designs, &trace)
        .map_err(|e| RunError::Io(format!("figures: {e}")))?;
    summary["total_wall_s"] = json!(started.elapsed().as_secs_f64());
    let path = opts.out.join("summary.json");
    std::fs::write(&path, serde_json::to_string_pretty(&summary).expect("JSON"))
        .map_err(io(&path))?;
    Ok(summary)
}

/// A fresh service prefix for this run: process id and time, so that runs never cross-talk.
fn fresh_prefix() -> String {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    format!("cyberoctopus/{}-{nanos}", std::process::id())
}

/// The arm at the end of a phase.
struct PhaseEnd {
    tip: [f64; 2],
    positions: Vec<[f64; 2]>,
    error_ratio: f64,
}

impl PhaseEnd {
    fn at(rod: &Rod, error_ratio: f64) -> Self {
        Self {
            tip: rod.tip(),
            positions: rod.state().positions.clone(),
            error_ratio,
        }
    }
}

fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let i = ((sorted.len() - 1) as f64 * q).round() as usize;
    sorted[i]
}

#[allow(clippy::too_many_arguments)]
fn summarise(
    scenario: &Scenario,
    opts: &RunOptions,
    designs: &[Design<f64, ELEMENTS>],
    ends: &[PhaseEnd],
    rod: &Rod,
    latencies: &mut [f64],
    loop_wall: f64,
    rejected: u64,
) -> Value {
    let arm = brain::arm(scenario);
    let ds = arm.rest_length / ELEMENTS as f64;
    let phases: Vec<Value> = designs
        .iter()
        .zip(ends)
        .enumerate()
        .map(|(p, (d, end))| {
            let design_tip = d.evaluation.tip;
            let (target, final_tip_distance) = match scenario.task(p) {
                Task::Reach { target } => (json!(target), dist(end.tip, target)),
                Task::Grasp { centre, radius } => (
                    json!({"centre": centre, "radius": radius}),
                    (dist(end.tip, centre) - radius).abs(),
                ),
            };
            let distal_to_design_max = end
                .positions
                .iter()
                .zip(&d.shape.positions)
                .enumerate()
                .filter(|(i, _)| (i + 1) as f64 * ds >= 0.4 * arm.rest_length - 1e-12)
                .map(|(_, (r, q))| dist(*r, *q))
                .fold(0.0, f64::max);
            json!({
                "start": scenario.phases[p].start,
                "target": target,
                "alpha": d.alpha,
                "design_tip": design_tip,
                "design_tip_distance": d.evaluation.tip_distance,
                "design_min_clearance": d.evaluation.min_clearance,
                "final_tip": end.tip,
                "final_tip_distance": final_tip_distance,
                "final_to_design_distance": dist(end.tip, design_tip),
                "distal_to_design_max": distal_to_design_max,
                "error_ratio_end": end.error_ratio,
            })
        })
        .collect();
    latencies.sort_by(f64::total_cmp);
    let mut summary = json!({
        "scenario": scenario.name,
        "mode": match opts.mode { Mode::Hil => "hil", Mode::InProcess => "in-process" },
        "phases": phases,
        "wall_s": loop_wall,
        "simulated_s": rod.time(),
        "plant_steps": rod.steps(),
        "control_steps": latencies.len(),
        "latency_us": {
            "p50": percentile(latencies, 0.5),
            "p99": percentile(latencies, 0.99),
            "max": latencies.last().copied().unwrap_or(f64::NAN),
        },
        "rejected_messages": rejected,
    });
    if scenario.disc.is_some() {
        summary["max_penetration"] = json!(rod.max_penetration());
        let last = summary["phases"]
            .as_array()
            .and_then(|p| p.last())
            .cloned()
            .unwrap_or(Value::Null);
        summary["distal_to_design_max"] = last["distal_to_design_max"].clone();
    }
    summary
}
