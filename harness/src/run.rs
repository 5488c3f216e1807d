//! `harness run`: a scenario end to end — designs, the closed loop (in process, as two
//! processes over iceoryx2, or with the firmware on an emulated board behind a bridge), the
//! CSV time series, `summary.json` and the figures.
//!
//! **Time.** By default the loop runs in simulated time: the plant steps as fast as it can and
//! waits for each answer, so a run has no wall-clock deadline to keep. An answer that takes
//! longer than the deadline (`--deadline-ms`, default one control period) is counted as a
//! deadline miss; the run ends with a controller fault only when the controller is dead or has
//! not answered for the stall timeout (`--stall-timeout-ms`, default 1 s). With `--realtime`
//! the plant is paced to the wall clock, one control period of simulated time per period of
//! wall time, and the deadline is a real one: a miss is counted, or (`--on-miss stop`) ends the
//! run safely, the muscles relaxed and the data up to then written.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use controller::design::Design;
use controller::model::MUSCLES;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use plant::{Disc, PlantConfig, Rod};

use crate::ELEMENTS;
use crate::brain::{self, Brain};
use crate::figures;
use crate::hil::PlantLink;
use crate::link::{self, Ending, Link, LinkError, LinkReport};
use crate::perturb::{Actuator, Sensor};
use crate::pil;
use crate::record::Recorder;
use crate::scenario::Scenario;
use crate::summary::{self, Summary};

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
    /// The defaults for `scenario`: HIL, a spawned controller node, a deadline of one control
    /// period, a stall timeout of 1 s, simulated time, output to `out`.
    pub fn new(scenario: &Scenario, out: PathBuf) -> Self {
        Self {
            mode: Mode::Hil,
            out,
            deadline: Duration::from_secs_f64(scenario.control_period),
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
/// on-board re-design, seconds of emulated work (the README's PIL section has the figures).
pub const DEFAULT_PIL_STALL: Duration = Duration::from_secs(30);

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

pub(crate) fn io(what: &Path) -> impl Fn(std::io::Error) -> RunError + '_ {
    move |e| RunError::Io(format!("cannot write {}: {e}", what.display()))
}

/// The plant a scenario runs: its arm (the controller's model with the scenario's `[plant]`
/// factors), step, damping and disc, straight at rest.
pub fn plant(scenario: &Scenario) -> Result<Rod, plant::PlantError> {
    Rod::new(PlantConfig {
        arm: scenario.plant.arm(&brain::arm(scenario)),
        elements: ELEMENTS,
        dt: scenario.dt,
        damping: plant::Damping::Uniform {
            rate: scenario.damping * scenario.plant.damping,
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
pub fn run(scenario: &Scenario, opts: &RunOptions) -> Result<Summary, RunError> {
    controller::at_grid!(scenario.controller_elements, run_at(scenario, opts))
}

/// [`run`] with the controller on a grid of `N` elements.
fn run_at<const N: usize>(scenario: &Scenario, opts: &RunOptions) -> Result<Summary, RunError> {
    let started = Instant::now();
    let scenario_path = write_scenario(scenario, &opts.out)?;
    let pil = opts.mode == Mode::Pil;
    // A board in the loop makes its own designs, on board.
    let designs = if pil {
        Vec::new()
    } else {
        brain::designs::<N>(scenario)
    };
    warn_failed_designs(&designs);
    let mut rod = plant(scenario).map_err(RunError::Plant)?;
    let link = connect(scenario, opts, &designs, &scenario_path)?;
    let mut recorder = Recorder::create(scenario, Some(&opts.out), pil)?;
    let (mut summary, designs) = execute(scenario, opts, &mut rod, designs, link, &mut recorder)?;
    if pil {
        warn_failed_designs(&designs);
    }
    figures::draw(&opts.out, scenario, &designs, &recorder.trace)
        .map_err(|e| RunError::Io(format!("figures: {e}")))?;
    summary.total_wall_s = started.elapsed().as_secs_f64();
    finite(&summary)?;
    let path = opts.out.join("summary.json");
    let text = serde_json::to_string_pretty(&summary).map_err(|e| RunError::Io(e.to_string()))?;
    std::fs::write(&path, text).map_err(io(&path))?;
    Ok(summary)
}

/// Runs `scenario` in process, writing nothing: what a sweep does with each of its runs.
pub fn in_memory(scenario: &Scenario) -> Result<Summary, RunError> {
    controller::at_grid!(scenario.controller_elements, in_memory_at(scenario))
}

/// [`in_memory`] with the controller on a grid of `N` elements.
fn in_memory_at<const N: usize>(scenario: &Scenario) -> Result<Summary, RunError> {
    let started = Instant::now();
    let opts = RunOptions {
        mode: Mode::InProcess,
        ..RunOptions::new(scenario, PathBuf::new())
    };
    let designs = brain::designs::<N>(scenario);
    let mut rod = plant(scenario).map_err(RunError::Plant)?;
    // In process, the link needs no scenario file.
    let link = connect(scenario, &opts, &designs, Path::new(""))?;
    let mut recorder = Recorder::create(scenario, None, false)?;
    let (mut summary, _) = execute(scenario, &opts, &mut rod, designs, link, &mut recorder)?;
    summary.total_wall_s = started.elapsed().as_secs_f64();
    finite(&summary)?;
    Ok(summary)
}

/// The closed loop over `link`, its ending, and the summary of what `recorder` saw. Returns
/// the designs the phases ran (a board's, rebuilt from its report, in PIL).
fn execute<const N: usize>(
    scenario: &Scenario,
    opts: &RunOptions,
    rod: &mut Rod,
    designs: Vec<Design<f64, N>>,
    mut link: Box<dyn Link>,
    recorder: &mut Recorder,
) -> Result<(Summary, Vec<Design<f64, N>>), RunError> {
    let looped = closed_loop(scenario, opts, rod, link.as_mut(), recorder);
    let loop_wall = recorder.loop_start.elapsed().as_secs_f64();
    let ending = match looped {
        Ok(()) => Ending::Completed {
            state: rod.state(),
            seq: scenario.periods(),
            time: rod.time(),
        },
        Err(_) => Ending::Failed,
    };
    let report = link.close(ending);
    warn_rejections(&report);
    recorder.finish(rod)?;
    looped?;
    let (designs, board) = if opts.mode == Mode::Pil {
        let steps = &recorder.trace.instructions;
        let board = crate::board::collect(scenario, &report, steps).map_err(RunError::Setup)?;
        (board.designs, Some(board.summary))
    } else {
        (designs, None)
    };
    let mut summary = recorder.summarise(scenario, opts, &designs, rod, loop_wall, report.rejected);
    summary.board = board;
    Ok((summary, designs))
}

/// The summary's numbers all finite, or the keys that are not.
fn finite(summary: &Summary) -> Result<(), RunError> {
    let bad = summary::non_finite(summary);
    if bad.is_empty() {
        Ok(())
    } else {
        Err(RunError::NonFinite(bad))
    }
}

/// Says on standard error how many of the controller's answers the link rejected, and why
/// the last one was.
fn warn_rejections(report: &LinkReport) {
    if report.rejected > 0 {
        eprintln!(
            "warning: {} controller answers were rejected (last: {})",
            report.rejected,
            report
                .last_rejection
                .as_ref()
                .map(ToString::to_string)
                .unwrap_or_default()
        );
    }
}

/// Creates the output folder and writes the scenario that runs into it; returns its path.
fn write_scenario(scenario: &Scenario, out: &Path) -> Result<PathBuf, RunError> {
    std::fs::create_dir_all(out).map_err(io(out))?;
    let path = out.join("scenario.toml");
    let text = toml::to_string(scenario).map_err(|e| RunError::Io(e.to_string()))?;
    std::fs::write(&path, text).map_err(io(&path))?;
    Ok(path)
}

/// Says on standard error which phases' designs did not converge (they run all the same,
/// with the status in the summary).
fn warn_failed_designs<const N: usize>(designs: &[Design<f64, N>]) {
    for (p, d) in designs.iter().enumerate() {
        if !d.status.converged() {
            eprintln!(
                "warning: the design of phase {} did not converge ({}); it runs as found, \
                 {:.2} mm from its target",
                p + 1,
                d.status.name(),
                d.evaluation.tip_distance * 1e3
            );
        }
    }
}

/// Builds the link to the controller: in process (with the `designs` made already), or a
/// controller node over iceoryx2 (spawned by this run unless `opts.spawn` is off).
fn connect<const N: usize>(
    scenario: &Scenario,
    opts: &RunOptions,
    designs: &[Design<f64, N>],
    scenario_path: &Path,
) -> Result<Box<dyn Link>, RunError> {
    if opts.mode == Mode::InProcess {
        let brain = Brain::with_designs(scenario, designs.to_vec());
        return Ok(Box::new(link::InProcess::new(brain)));
    }
    let prefix = opts.prefix.clone().unwrap_or_else(fresh_prefix);
    let child = if opts.spawn {
        let exe = match &opts.controller_exe {
            Some(exe) => exe.clone(),
            None => std::env::current_exe().map_err(|e| RunError::Io(e.to_string()))?,
        };
        let mut command = Command::new(exe);
        if opts.mode == Mode::Pil {
            let firmware = pil::firmware(opts.firmware.as_deref(), N).map_err(RunError::Setup)?;
            command.arg("pil-bridge").arg("--firmware").arg(firmware);
            if let Some(k) = opts.fault_at {
                command.args(["--fault-at", &k.to_string()]);
            }
        } else {
            command.arg("controller-node");
        }
        let child = command
            .arg(scenario_path)
            .args(["--prefix", &prefix])
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .spawn()
            .map_err(|e| RunError::Io(format!("cannot start the controller node: {e}")))?;
        Some(child)
    } else {
        None
    };
    let link = PlantLink::<N>::connect(&prefix, child, opts.stall, Duration::from_secs(60))
        .map_err(|error| RunError::Link { time: 0.0, error })?;
    if let Some(pid) = link.child_id() {
        let path = opts.out.join("controller.pid");
        std::fs::write(&path, pid.to_string()).map_err(io(&path))?;
    }
    Ok(Box::new(link))
}

/// The lock-step loop over the scenario's control periods: the controller gets the state
/// through the scenario's sensors, the muscles its answer through the actuators (the CSV
/// records the answer). On a failure the muscles are relaxed and the error returned; what was
/// recorded stays with `recorder`.
fn closed_loop(
    scenario: &Scenario,
    opts: &RunOptions,
    rod: &mut Rod,
    link: &mut dyn Link,
    recorder: &mut Recorder,
) -> Result<(), RunError> {
    let periods = scenario.periods();
    let bar = progress_bar(scenario, opts, periods);
    let period = Duration::from_secs_f64(scenario.control_period);
    let mut pacer = opts.realtime.then(|| Pacer::new(period));
    let mut sensor = Sensor::new(&scenario.sensor);
    let mut actuator = Actuator::new(&scenario.actuator);
    for k in 0..periods {
        if let Some(p) = pacer.as_mut() {
            recorder.overruns += u64::from(p.wait(k));
        }
        let t = rod.time();
        recorder.phase_switch(scenario, rod);
        let sent = Instant::now();
        let act = match link.exchange(k, t, sensor.measure(rod.state())) {
            Ok(a) => a,
            Err(error) => return Err(relax(rod, RunError::Link { time: t, error })),
        };
        let latency = sent.elapsed();
        let late = recorder.answered(latency, opts.deadline);
        if late && opts.realtime && opts.on_miss == MissPolicy::Stop {
            return Err(relax(
                rod,
                RunError::DeadlineMiss {
                    time: t,
                    latency: latency.as_secs_f64(),
                    deadline: opts.deadline.as_secs_f64(),
                },
            ));
        }
        rod.set_activations(actuator.apply(act.activations))
            .map_err(RunError::Plant)?;
        recorder.record(k, rod, &act)?;
        rod.advance(scenario.hold()).map_err(RunError::Plant)?;
        bar.inc(1);
    }
    bar.finish_and_clear();
    Ok(())
}

/// Safe activations: the muscles relax. Returns `error` for the caller to report.
fn relax(rod: &mut Rod, error: RunError) -> RunError {
    let _ = rod.set_activations([0.0; MUSCLES]);
    error
}

fn progress_bar(scenario: &Scenario, opts: &RunOptions, periods: u64) -> ProgressBar {
    let bar = if opts.progress {
        ProgressBar::new(periods)
    } else {
        ProgressBar::with_draw_target(Some(periods), ProgressDrawTarget::hidden())
    };
    if let Ok(style) = ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} ms ({eta})") {
        bar.set_style(style.progress_chars("=> "));
    }
    let clock = if opts.realtime { ", realtime" } else { "" };
    bar.set_message(format!("{} ({}{clock})", scenario.name, opts.mode.name()));
    bar
}

/// Paces a realtime run: control period `k` starts `k` periods after the first.
struct Pacer {
    start: Instant,
    period: Duration,
}

impl Pacer {
    fn new(period: Duration) -> Self {
        Self {
            start: Instant::now(),
            period,
        }
    }

    /// Sleeps until period `k`'s slot; returns whether the slot had passed by more than a
    /// period already (the plant fell behind the wall clock).
    fn wait(&mut self, k: u64) -> bool {
        let slot = self.start + self.period.mul_f64(k as f64);
        let now = Instant::now();
        if now < slot {
            std::thread::sleep(slot - now);
            false
        } else {
            now - slot > self.period
        }
    }
}

/// A fresh service prefix for this run: process id and time, so that runs never cross-talk.
fn fresh_prefix() -> String {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos());
    format!("cyberoctopus/{}-{nanos}", std::process::id())
}
