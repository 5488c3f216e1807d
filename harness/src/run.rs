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
use plant::Rod;

use crate::brain::{self, Brain};
use crate::error::{RunError, io};
use crate::figures;
use crate::hil::PlantLink;
use crate::link::{self, Ending, Link, LinkReport};
use crate::options::{MissPolicy, Mode, RunOptions};
use crate::perturb::{Actuator, Sensor};
use crate::pil;
use crate::record::{Recorder, Series};
use crate::scenario::{Scenario, SensingModel};
use crate::sensing::SensorModel;
use crate::setup::Setup;
use crate::summary::{self, Summary};
use crate::wire::{Measured, SENSING_LOST};

/// Runs `scenario`; returns the summary (also written to `out/summary.json`).
pub fn run(scenario: &Scenario, opts: &RunOptions) -> Result<Summary, RunError> {
    let started = Instant::now();
    if opts.mode == Mode::Pil && !scenario.sensing.reads() && scenario.sensing.estimate {
        return Err(RunError::Setup(
            "`--mode pil` runs the board on the plant's state or on a sensors' reading; the \
             fit of the exact state onto the estimator's shapes (`[sensing] estimate = true` \
             with `model = \"full\"`) runs in process or over HIL"
                .into(),
        ));
    }
    if opts.mode == Mode::Pil
        && scenario.sensing.model == SensingModel::Strain
        && scenario.sensing.stretch
    {
        return Err(RunError::Setup(
            "`--mode pil`: the board's estimator fits the curvature alone (its firmware is built \
             without the stretch shapes, for its step and RAM); strain sensors that read the \
             stretch (`[sensing] stretch = true`) run in process or over HIL"
                .into(),
        ));
    }
    if opts.mode == Mode::Pil && scenario.integral.trims() && !scenario.anytime_redesign() {
        return Err(RunError::Setup(
            "`--mode pil`: the board makes the tip's trim's moves (`[integral] tip_gain`) in the \
             anytime re-design's background; `redesign = \"blocking\"` has none (set \
             `redesign = \"anytime\"`)"
                .into(),
        ));
    }
    let scenario_path = write_scenario(scenario, &opts.out)?;
    let setup = Setup::of(scenario);
    controller::at_grid!(
        setup.controller.grid,
        run_at(&setup, &scenario_path, opts, started)
    )
}

/// [`run`] with the controller on a grid of `N` elements, the scenario written to
/// `scenario_path` for a controller node.
fn run_at<const N: usize>(
    setup: &Setup,
    scenario_path: &Path,
    opts: &RunOptions,
    started: Instant,
) -> Result<Summary, RunError> {
    let pil = opts.mode == Mode::Pil;
    // A board in the loop makes its own designs, on board.
    let designs = if pil {
        Vec::new()
    } else {
        brain::designs::<N>(&setup.controller, &setup.schedule)
    };
    warn_failed_designs(&designs);
    let mut rod = Rod::new(setup.plant.clone()).map_err(RunError::Plant)?;
    let link = connect(setup, opts, &designs, scenario_path)?;
    let mut recorder = Recorder::create(&setup.clock, Some(&opts.out), pil)?;
    let (mut summary, designs) = execute(setup, opts, &mut rod, designs, link, &mut recorder)?;
    if pil {
        warn_failed_designs(&designs);
    }
    figures::draw(&opts.out, setup, &designs, &recorder.trace)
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
    in_memory_at_grid(scenario, false).map(|(summary, _)| summary)
}

/// [`in_memory`], keeping the time series: `timeseries.csv`'s columns, with the numbers of
/// `harness run --mode in-process` (what the Python package's `run` returns).
pub fn in_memory_series(scenario: &Scenario) -> Result<(Summary, Series), RunError> {
    in_memory_at_grid(scenario, true).map(|(summary, series)| (summary, series.unwrap_or_default()))
}

fn in_memory_at_grid(
    scenario: &Scenario,
    keep_series: bool,
) -> Result<(Summary, Option<Series>), RunError> {
    let started = Instant::now();
    let setup = Setup::of(scenario);
    controller::at_grid!(
        setup.controller.grid,
        in_memory_at(&setup, keep_series, started)
    )
}

/// [`in_memory`] with the controller on a grid of `N` elements, and the time series if
/// `keep_series`.
fn in_memory_at<const N: usize>(
    setup: &Setup,
    keep_series: bool,
    started: Instant,
) -> Result<(Summary, Option<Series>), RunError> {
    let opts = RunOptions {
        mode: Mode::InProcess,
        ..RunOptions::new(setup.clock.control_period, PathBuf::new())
    };
    let designs = brain::designs::<N>(&setup.controller, &setup.schedule);
    let mut rod = Rod::new(setup.plant.clone()).map_err(RunError::Plant)?;
    // In process, the link needs no scenario file.
    let link = connect(setup, &opts, &designs, Path::new(""))?;
    let mut recorder = Recorder::create(&setup.clock, None, false)?;
    recorder.series = keep_series.then(Series::default);
    let (mut summary, _) = execute(setup, &opts, &mut rod, designs, link, &mut recorder)?;
    summary.total_wall_s = started.elapsed().as_secs_f64();
    finite(&summary)?;
    Ok((summary, recorder.series.take()))
}

/// The closed loop over `link`, its ending, and the summary of what `recorder` saw. Returns
/// the designs the phases ran (a board's, rebuilt from its report, in PIL).
fn execute<const N: usize>(
    setup: &Setup,
    opts: &RunOptions,
    rod: &mut Rod,
    designs: Vec<Design<f64, N>>,
    mut link: Box<dyn Link>,
    recorder: &mut Recorder,
) -> Result<(Summary, Vec<Design<f64, N>>), RunError> {
    let looped = closed_loop(setup, opts, rod, link.as_mut(), recorder);
    let loop_wall = recorder.loop_start.elapsed().as_secs_f64();
    let ending = match looped {
        Ok(()) => Ending::Completed {
            seq: setup.clock.periods,
            time: rod.time(),
        },
        Err(_) => Ending::Failed,
    };
    let report = link.close(ending);
    warn_rejections(&report);
    recorder.finish(rod)?;
    looped?;
    let (designs, board) = if opts.mode == Mode::Pil {
        let steps = crate::board::Counts {
            steps: &recorder.trace.instructions,
            estimator: &recorder.estimator_instructions,
            periods: &recorder.period_instructions,
            control_period: setup.clock.control_period,
        };
        let board = crate::board::collect(&setup.controller, &setup.schedule, &report, steps)
            .map_err(RunError::Setup)?;
        (board.designs, Some(board.summary))
    } else {
        (designs, None)
    };
    let mut summary = recorder.summarise(setup, opts, &designs, rod, loop_wall, report.rejected);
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
    setup: &Setup,
    opts: &RunOptions,
    designs: &[Design<f64, N>],
    scenario_path: &Path,
) -> Result<Box<dyn Link>, RunError> {
    if opts.mode == Mode::InProcess {
        let brain = Brain::with_designs(&setup.controller, &setup.schedule, designs.to_vec());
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
            let features = pil::Features::of(&setup.controller);
            let firmware =
                pil::firmware(opts.firmware.as_deref(), N, features).map_err(RunError::Setup)?;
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
    setup: &Setup,
    opts: &RunOptions,
    rod: &mut Rod,
    link: &mut dyn Link,
    recorder: &mut Recorder,
) -> Result<(), RunError> {
    let clock = setup.clock;
    let bar = progress_bar(&setup.name, opts, clock.periods);
    let period = Duration::from_secs_f64(clock.control_period);
    let mut pacer = opts.realtime.then(|| Pacer::new(period));
    let mut sensor = Sensor::new(&setup.sensor);
    let mut sensing = SensorModel::new(&setup.sensing, &setup.plant.arm, clock.control_period);
    let mut actuator = Actuator::new(&setup.actuator);
    for k in 0..clock.periods {
        if let Some(p) = pacer.as_mut() {
            recorder.overruns += u64::from(p.wait(k));
        }
        let t = rod.time();
        recorder.phase_switch(&setup.schedule, rod);
        let sent = Instant::now();
        let reading;
        let measured = match sensing.as_mut() {
            Some(s) => {
                reading = s.read(k, rod.state());
                Measured::Reading(&reading)
            }
            None => Measured::State(sensor.measure(rod.state())),
        };
        let act = match link.exchange(k, t, measured) {
            Ok(a) => a,
            Err(error) => return Err(relax(rod, RunError::Link { time: t, error })),
        };
        if act.status == SENSING_LOST {
            recorder.sensing_lost(&act);
            let timeout = setup.sensing.timeout;
            return Err(relax(rod, RunError::SensingLost { time: t, timeout }));
        }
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
        rod.advance(clock.hold).map_err(RunError::Plant)?;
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

/// The loop's progress bar (hidden unless `opts.progress`), named after the scenario.
fn progress_bar(name: &str, opts: &RunOptions, periods: u64) -> ProgressBar {
    let bar = if opts.progress {
        ProgressBar::new(periods)
    } else {
        ProgressBar::with_draw_target(Some(periods), ProgressDrawTarget::hidden())
    };
    if let Ok(style) = ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} ms ({eta})") {
        bar.set_style(style.progress_chars("=> "));
    }
    let clock = if opts.realtime { ", realtime" } else { "" };
    bar.set_message(format!("{name} ({}{clock})", opts.mode.name()));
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
