//! What a closed loop records as it runs: the time series (`timeseries.csv`, written as it
//! goes), the figures' trace, the answers' latencies and deadline misses, the QP's failures,
//! and the arm at each phase's end; and the summary made of them.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use controller::ArmParams;
use controller::design::{Design, Task, TaskWeights};
use controller::math::Vector;
use controller::model::Activations;
use controller::qp::QpStatus;
use plant::Rod;

use crate::error::{RunError, io};
use crate::figures::{self, Snapshot, Trace};
use crate::options::RunOptions;
use crate::report::{TaskReport, distance};
use crate::setup::{Clock, Schedule, Setup};
use crate::summary::{
    IntegralSummary, Latency, PhaseSummary, ScalesSummary, SensingSummary, Summary,
};
use crate::wire::{ActuationMsg, CountsMsg, IntegralMsg, status_code, status_name};

/// What the loop records: the CSV (written as it goes), the figures' trace, the latencies,
/// deadline misses and the arm at each phase's end.
pub(crate) struct Recorder {
    /// The time series, if the run writes files.
    csv: Option<Csv>,
    /// The time series in memory, if the caller asked for it.
    pub(crate) series: Option<Series>,
    /// What the figures draw.
    pub(crate) trace: Trace,
    latencies_us: Vec<f64>,
    /// PIL: whether the answers carry instruction counts (a CSV column, a figure).
    board: bool,
    /// PIL: the estimator's part of each step's instructions.
    pub(crate) estimator_instructions: Vec<u64>,
    /// PIL: each control period's instructions, an anytime re-design's slice included.
    pub(crate) period_instructions: Vec<u64>,
    misses: u64,
    /// Realtime runs: periods the plant started late (see `Summary::pacing_overruns`).
    pub(crate) overruns: u64,
    /// Steps whose QP did not converge.
    qp_failures: u64,
    /// What the controller's estimator refused and missed, as its last answer said.
    sensing: CountsMsg,
    /// The integral action's largest estimate so far and its last count of restarts.
    integral: IntegralMsg,
    phase_ends: Vec<PhaseEnd>,
    /// Per phase, the largest `IntegralMsg::trim_latency` answered in it, control periods.
    trim_latencies: Vec<u32>,
    /// The control period, s.
    period: f64,
    phase: usize,
    /// `‖e‖` of the phase's first step, N/√m (NaN before it).
    e0: f64,
    ratio: f64,
    snapshot_every: u64,
    /// When the loop started.
    pub(crate) loop_start: Instant,
}

/// The time series held in memory: `timeseries.csv`'s columns, a row per control step.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Series {
    /// Control times, s.
    pub t: Vec<f64>,
    /// The plant's tip when the state was sent, m (lab frame).
    pub tip: Vec<Vector<f64>>,
    /// The answered activations, in [0, 1] (LMt×4, LMb×4, TM×4).
    pub activations: Vec<Activations<f64>>,
    /// `‖e‖/‖e(0)‖` per phase.
    pub error_ratio: Vec<f64>,
    /// `‖e‖`, N/√m.
    pub error_norm: Vec<f64>,
    /// The QP's exit, by name (`converged`, …).
    pub qp_status: Vec<&'static str>,
    /// The QP's iterations.
    pub qp_iterations: Vec<u32>,
}

impl Series {
    fn push(&mut self, t: f64, tip: Vector<f64>, act: &ActuationMsg, ratio: f64) {
        self.t.push(t);
        self.tip.push(tip);
        self.activations.push(act.activations);
        self.error_ratio.push(ratio);
        self.error_norm.push(act.error_norm);
        self.qp_status.push(status_name(act.status));
        self.qp_iterations.push(act.iterations);
    }
}

/// The open time series and its path, for the error messages.
struct Csv {
    path: PathBuf,
    writer: BufWriter<File>,
}

impl Recorder {
    /// Opens `out/timeseries.csv` and writes its header (with the `instructions` column for
    /// a `board` in the loop); with no `out`, records in memory only.
    pub(crate) fn create(clock: &Clock, out: Option<&Path>, board: bool) -> Result<Self, RunError> {
        let csv = match out {
            Some(out) => {
                let path = out.join("timeseries.csv");
                let mut writer = BufWriter::new(File::create(&path).map_err(io(&path))?);
                write_header(&mut writer, board).map_err(io(&path))?;
                Some(Csv { path, writer })
            }
            None => None,
        };
        Ok(Self {
            csv,
            series: None,
            trace: Trace::default(),
            latencies_us: Vec::new(),
            board,
            estimator_instructions: Vec::new(),
            period_instructions: Vec::new(),
            misses: 0,
            overruns: 0,
            qp_failures: 0,
            sensing: CountsMsg::default(),
            integral: IntegralMsg::ZERO,
            phase_ends: Vec::new(),
            trim_latencies: Vec::new(),
            period: clock.control_period,
            phase: 0,
            e0: f64::NAN,
            ratio: 0.0,
            snapshot_every: (0.25 / clock.control_period).round().max(1.0) as u64,
            loop_start: Instant::now(),
        })
    }

    /// Closes the phase in force if `schedule` switches phase at the rod's time.
    pub(crate) fn phase_switch(&mut self, schedule: &Schedule, rod: &Rod) {
        let p = schedule.phase_at(rod.time());
        if p != self.phase {
            self.end_phase(rod);
            self.phase = p;
            self.e0 = f64::NAN;
        }
    }

    fn end_phase(&mut self, rod: &Rod) {
        self.phase_ends.push(PhaseEnd::at(rod, self.ratio));
        self.trace
            .snapshots
            .push(Snapshot::of(rod, self.phase, rod.activations()));
    }

    /// Records an answer's latency; returns whether it missed `deadline`.
    pub(crate) fn answered(&mut self, latency: Duration, deadline: Duration) -> bool {
        self.latencies_us.push(latency.as_secs_f64() * 1e6);
        let late = latency > deadline;
        self.misses += u64::from(late);
        late
    }

    /// Records control step `k`: the answer `act`, applied to `rod`.
    pub(crate) fn record(&mut self, k: u64, rod: &Rod, act: &ActuationMsg) -> Result<(), RunError> {
        if !self.e0.is_finite() {
            self.e0 = act.error_norm;
        }
        self.ratio = if self.e0 > 0.0 {
            act.error_norm / self.e0
        } else {
            0.0
        };
        let t = rod.time();
        let instructions = self.board.then_some(act.instructions);
        if self.board {
            self.estimator_instructions.push(act.estimator_instructions);
            self.period_instructions.push(act.period_instructions);
        }
        self.qp_failures += u64::from(act.status != status_code(QpStatus::Converged));
        self.sensing = act.sensing;
        if self.trim_latencies.len() <= self.phase {
            self.trim_latencies.resize(self.phase + 1, 0);
        }
        let latency = &mut self.trim_latencies[self.phase];
        *latency = (*latency).max(act.integral.trim_latency);
        self.integral = IntegralMsg {
            largest: self.integral.largest.max(act.integral.largest),
            trim: self.integral.trim.max(act.integral.trim),
            ..act.integral
        };
        if let Some(csv) = &mut self.csv {
            write_row(&mut csv.writer, t, rod.tip(), act, self.ratio, instructions)
                .map_err(io(&csv.path))?;
        }
        if let Some(series) = &mut self.series {
            series.push(t, rod.tip(), act, self.ratio);
        }
        self.trace
            .push(t, act.activations, self.ratio, instructions);
        if k % self.snapshot_every == 0 {
            self.trace
                .snapshots
                .push(Snapshot::of(rod, self.phase, act.activations));
        }
        Ok(())
    }

    /// Keeps the counts of the answer that said the controller lost its estimate (no row is
    /// recorded for it: the run ends there).
    pub(crate) fn sensing_lost(&mut self, act: &ActuationMsg) {
        self.sensing = act.sensing;
    }

    /// Flushes the CSV and closes the phase in force.
    pub(crate) fn finish(&mut self, rod: &Rod) -> Result<(), RunError> {
        if let Some(csv) = &mut self.csv {
            csv.writer.flush().map_err(io(&csv.path))?;
        }
        self.end_phase(rod);
        Ok(())
    }

    /// The run's summary: each phase's design and end, the latencies and the counts (the
    /// caller adds a board's report and the command's wall time).
    pub(crate) fn summarise<const N: usize>(
        &mut self,
        setup: &Setup,
        opts: &RunOptions,
        designs: &[Design<f64, N>],
        rod: &Rod,
        loop_wall: f64,
        rejected: u64,
    ) -> Summary {
        let (schedule, arm) = (&setup.schedule, &setup.controller.arm);
        let phases: Vec<PhaseSummary> = designs
            .iter()
            .zip(&self.phase_ends)
            .enumerate()
            .map(|(p, (d, end))| phase_summary(schedule.start(p), schedule.task(p), d, end, arm))
            .collect();
        let disc = setup.disc.is_some();
        let distal = disc
            .then(|| phases.last().map(|p| p.distal_to_design_max))
            .flatten();
        Summary {
            scenario: setup.name.clone(),
            mode: opts.mode.name(),
            realtime: opts.realtime,
            phases,
            wall_s: loop_wall,
            simulated_s: rod.time(),
            plant_steps: rod.steps(),
            control_steps: self.latencies_us.len() as u64,
            latency_us: Latency::of(&mut self.latencies_us),
            deadline_misses: self.misses,
            deadline_ms: opts.deadline.as_secs_f64() * 1e3,
            pacing_overruns: self.overruns,
            rejected_messages: rejected,
            qp_failures: self.qp_failures,
            max_penetration: disc.then(|| rod.max_penetration()),
            sensing: SensingSummary::of(&setup.controller.sensing, &setup.sensing, self.sensing),
            integral: setup.controller.integral.map(|_| IntegralSummary {
                largest: self.integral.largest,
                resets: self.integral.resets.into(),
                trim: setup.controller.tip_gain.map(|_| self.integral.trim),
                trim_latency_s: setup.controller.tip_gain.map(|_| {
                    let mut periods = self.trim_latencies.clone();
                    periods.resize(designs.len(), 0);
                    periods
                        .iter()
                        .map(|&k| f64::from(k) * self.period)
                        .collect()
                }),
                scales: setup.controller.sensing.reads().then(|| {
                    let [stiffness, strength, damping] = self.integral.scales;
                    ScalesSummary {
                        stiffness,
                        strength,
                        damping,
                    }
                }),
            }),
            distal_to_design_max: distal,
            board: None,
            total_wall_s: 0.0,
        }
    }
}

/// The time series' header: `t`, the tip, one column per muscle, the error and the QP's exit;
/// with a `board` in the loop, the step's instructions last.
fn write_header(csv: &mut impl Write, board: bool) -> std::io::Result<()> {
    write!(csv, "t,tip_x,tip_y")?;
    for name in figures::MUSCLE_NAMES {
        write!(csv, ",u_{name}")?;
    }
    write!(csv, ",error_ratio,error_norm,qp_status,qp_iterations")?;
    writeln!(csv, "{}", if board { ",instructions" } else { "" })
}

/// One row of the time series: the answer `act` at time `t` (s), the tip (m), the error
/// ratio, and a board's instruction count.
fn write_row(
    csv: &mut impl Write,
    t: f64,
    tip: Vector<f64>,
    act: &ActuationMsg,
    ratio: f64,
    instructions: Option<u64>,
) -> std::io::Result<()> {
    write!(csv, "{t},{},{}", tip[0], tip[1])?;
    for u in act.activations {
        write!(csv, ",{u}")?;
    }
    write!(
        csv,
        ",{ratio},{},{},{}",
        act.error_norm,
        status_name(act.status),
        act.iterations
    )?;
    match instructions {
        Some(n) => writeln!(csv, ",{n}"),
        None => writeln!(csv),
    }
}

/// The arm at the end of a phase.
struct PhaseEnd {
    tip: Vector<f64>,
    positions: Vec<Vector<f64>>,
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

/// One phase's record: its design `d` (on the controller's grid of `N` elements) for `task`
/// and the arm at its end (on the plant's).
fn phase_summary<const N: usize>(
    start: f64,
    task: Task<f64>,
    d: &Design<f64, N>,
    end: &PhaseEnd,
    arm: &ArmParams,
) -> PhaseSummary {
    let design_tip = d.evaluation.tip;
    // Design node i + 1 is plant node (i + 1)·k, k plant elements to one of the controller's.
    let k = end.positions.len() / N;
    let ds = arm.rest_length / N as f64;
    // The distal arm: where the grasp's term counts.
    let from = TaskWeights::default().grasp_from * arm.rest_length;
    let distal_to_design_max = d
        .shape
        .positions
        .iter()
        .enumerate()
        .filter(|(i, _)| (i + 1) as f64 * ds >= from - 1e-12)
        .map(|(i, q)| distance(end.positions[(i + 1) * k - 1], *q))
        .fold(0.0, f64::max);
    PhaseSummary {
        start,
        target: task.target(),
        alpha: d.alpha,
        design_tip,
        design_tip_distance: d.evaluation.tip_distance,
        design_min_clearance: d.evaluation.min_clearance,
        design_converged: d.status.converged(),
        design_status: d.status.name(),
        target_reached: task.reached(d.evaluation.tip_distance),
        final_tip: end.tip,
        final_tip_distance: task.tip_distance(end.tip),
        final_to_design_distance: distance(end.tip, design_tip),
        distal_to_design_max,
        error_ratio_end: end.error_ratio,
    }
}
