//! `summary.json`: what a run reports, as typed records. Every number is finite (a run whose
//! numbers are not finite has failed and says so before this is written); distances are in
//! metres, times in seconds unless a key says otherwise.

use controller::math::Vector;
use controller::model::Activations;
use serde::Serialize;

use crate::scenario::{SensingModel, SensingSpec};
use crate::setup::Sensing;
use crate::wire::CountsMsg;

/// The whole run.
#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    /// The scenario's name.
    pub scenario: String,
    /// `hil`, `in-process` or `pil`.
    pub mode: &'static str,
    /// Whether the plant was paced to the wall clock (`--realtime`).
    pub realtime: bool,
    /// One record per phase, in order.
    pub phases: Vec<PhaseSummary>,
    /// Wall time of the closed loop, s.
    pub wall_s: f64,
    /// Simulated time, s.
    pub simulated_s: f64,
    /// Plant steps taken.
    pub plant_steps: u64,
    /// Control steps (exchanges) taken.
    pub control_steps: u64,
    /// Wall time from sending a state to receiving its answer, µs.
    pub latency_us: Latency,
    /// Answers that came later than the deadline (`--deadline-ms`, default one control
    /// period of wall time).
    pub deadline_misses: u64,
    /// The deadline the misses are counted against, ms.
    pub deadline_ms: f64,
    /// Realtime runs: control periods whose state went out more than one period after its
    /// wall-clock slot, because the plant itself fell behind (0 otherwise).
    pub pacing_overruns: u64,
    /// Answers the plant rejected (wrong sequence number, non-finite or out-of-range
    /// activations).
    pub rejected_messages: u64,
    /// Control steps whose QP stopped at a cap or met a non-finite input, rather than
    /// converging (the step's answer is then the best point in the box found).
    pub qp_failures: u64,
    /// Grasp: the largest penetration of the arm into the disc over the run, m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_penetration: Option<f64>,
    /// Grasp: the last phase's [`PhaseSummary::distal_to_design_max`], m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub distal_to_design_max: Option<f64>,
    /// An estimating controller's frames (absent when it reads the state).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sensing: Option<SensingSummary>,
    /// The integral action's state (absent when `[integral]` is off).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub integral: Option<IntegralSummary>,
    /// PIL: what the board measured of itself (absent in other modes).
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub board: Option<BoardSummary>,
    /// Wall time of the whole command (designs, loop, figures), s.
    pub total_wall_s: f64,
}

/// What the integral action held (docs/MODEL.md §8): the observer's estimate, or on sensors
/// the force the learnt scales make.
#[derive(Clone, Debug, Serialize)]
pub struct IntegralSummary {
    /// The largest entry of its estimate over the run, N or N·m (the observer's state,
    /// bounded by the arm's forces).
    pub largest: f64,
    /// Its restarts on a non-finite estimate.
    pub resets: u64,
    /// The tip's trim's largest change of an activation from its phase's design over the run
    /// (absent without the trim; bounded by 1, the activations' box).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub trim: Option<f64>,
    /// Per phase, the tip's trim's largest latency, s: from the state a move was made from to
    /// the step that put its design in effect (`controller::trim::PERIODS` periods on the host;
    /// on the board the periods its instructions took in the time the steps leave); 0 in a
    /// phase without a move (absent without the trim).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub trim_latency_s: Option<Vec<f64>>,
    /// On sensors, the arm's scales the estimator learnt, at the run's end (absent on the
    /// state, where the observer runs).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub scales: Option<ScalesSummary>,
}

/// The arm as the estimator learnt it (docs/MODEL.md §8.2), each a multiple of the model's.
#[derive(Clone, Debug, Serialize)]
pub struct ScalesSummary {
    /// The stiffness's.
    pub stiffness: f64,
    /// The muscles' strength's.
    pub strength: f64,
    /// The damping's.
    pub damping: f64,
}

/// What an estimating controller was given and what it made of it.
#[derive(Clone, Debug, Serialize)]
pub struct SensingSummary {
    /// `markers`, `strain`, or `full` (the state fitted onto the estimator's shapes).
    pub model: &'static str,
    /// Frames the controller fitted.
    pub frames: u64,
    /// Frames it refused whole: repeated or out of order, too old, too few valid sensors.
    pub rejected_frames: u64,
    /// Sensors it dropped from their frames: a value not finite, a marker off the arm.
    pub rejected_values: u64,
    /// Frames the sensors took that never reached it.
    pub missed_frames: u64,
    /// Frames it accepted but skipped: each waited for the fit of an earlier one, and a newer
    /// frame took its place.
    pub skipped_frames: u64,
}

impl SensingSummary {
    /// The summary of a run whose controller sees the arm as `sensing` with the plant-side
    /// `spec`, from its last `counts`; `None` when it reads the state.
    pub fn of(sensing: &Sensing, spec: &SensingSpec, counts: CountsMsg) -> Option<Self> {
        let model = match (sensing, spec.model) {
            (Sensing::State, _) => return None,
            (_, SensingModel::Full) => "full",
            (_, SensingModel::Markers) => "markers",
            (_, SensingModel::Strain) => "strain",
        };
        Some(Self {
            model,
            frames: counts.frames.into(),
            rejected_frames: counts.rejected_frames.into(),
            rejected_values: counts.rejected_values.into(),
            missed_frames: counts.missed_frames.into(),
            skipped_frames: counts.skipped_frames.into(),
        })
    }
}

/// PIL: the board's costs, in the summary's top level.
#[derive(Clone, Debug, Serialize)]
pub struct BoardSummary {
    /// Instructions per control step over the run, the estimator's included.
    pub instructions: Instructions,
    /// With sensors: the estimator's part of each step's instructions (the update on the
    /// reading and the stretch the activations hold).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub estimator_instructions: Option<Instructions>,
    /// Instructions per control period: the step's, then an anytime re-design's in the time
    /// the step leaves.
    pub period_instructions: Instructions,
    /// Instructions of each on-board re-design, one per phase, in order.
    pub redesign_instructions: Vec<u64>,
    /// Per phase, s: from the phase's first step to the first step on a design of its own
    /// (0 for a design made before its phase began, the first phase's; the anytime re-design
    /// puts its first start's result in effect as soon as it has it).
    pub design_latency_s: Vec<f64>,
    /// Per phase, s: from the phase's first step to the first step on its last design, the
    /// final one where [`BoardSummary::designs_finished`] says so.
    pub final_design_latency_s: Vec<f64>,
    /// Per phase: whether its design was finished before the run or the phase ended (an
    /// anytime re-design cut short runs the phase on its best start so far; a design made at
    /// once is always finished).
    pub designs_finished: Vec<bool>,
    /// The deepest the board's stack has been, bytes.
    pub stack_high_water_bytes: u32,
    /// The board's statics plus its stack's high-water mark, bytes.
    pub ram_used_bytes: u32,
}

/// A distribution of instruction counts.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Instructions {
    /// Median.
    pub p50: u64,
    /// 99th percentile.
    pub p99: u64,
    /// Largest.
    pub max: u64,
}

impl Instructions {
    /// The distribution of `samples` (sorted in place); all zero for no samples.
    pub fn of(samples: &mut [u64]) -> Self {
        samples.sort_unstable();
        Self {
            p50: quantile(samples, 0.5),
            p99: quantile(samples, 0.99),
            max: quantile(samples, 1.0),
        }
    }
}

/// The `q`-quantile of `sorted` (the sample nearest rank `q·(n − 1)`); zero if empty.
pub(crate) fn quantile<T: Copy + Default>(sorted: &[T], q: f64) -> T {
    let last = sorted.len().saturating_sub(1);
    sorted
        .get((last as f64 * q).round() as usize)
        .copied()
        .unwrap_or_default()
}

/// The answer latencies' distribution, µs.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Latency {
    /// Median.
    pub p50: f64,
    /// 99th percentile.
    pub p99: f64,
    /// Largest.
    pub max: f64,
}

impl Latency {
    /// The distribution of `samples` (sorted in place); all zero for no samples.
    pub fn of(samples: &mut [f64]) -> Self {
        samples.sort_by(f64::total_cmp);
        Self {
            p50: quantile(samples, 0.5),
            p99: quantile(samples, 0.99),
            max: quantile(samples, 1.0),
        }
    }
}

/// A phase's task, as the scenario gave it.
#[derive(Clone, Copy, Debug, Serialize)]
#[serde(untagged)]
pub enum Target {
    /// A tip target `[x, y]`, m.
    Reach(Vector<f64>),
    /// The disc to grasp.
    Grasp {
        /// Centre, m.
        centre: Vector<f64>,
        /// Radius, m.
        radius: f64,
    },
}

/// One phase: its design and where the arm ended.
#[derive(Clone, Debug, Serialize)]
pub struct PhaseSummary {
    /// Start time, s.
    pub start: f64,
    /// The task.
    pub target: Target,
    /// The design's activations α.
    pub alpha: Activations<f64>,
    /// The designed tip, m.
    pub design_tip: Vector<f64>,
    /// The design's distance from the target (reach) or from the disc's boundary (grasp), m.
    pub design_tip_distance: f64,
    /// Grasp: the design's smallest clearance from the disc, m; `null` for a reach.
    pub design_min_clearance: Option<f64>,
    /// Whether the design's optimiser met its stopping test (see `design_status`).
    pub design_converged: bool,
    /// The design's exit: `converged`, `iteration-cap`, `no-decrease`, `non-finite` or
    /// `infeasible`.
    pub design_status: &'static str,
    /// Reach: whether the design brings the tip within [`REACHED`] of the target (absent for
    /// a grasp).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub target_reached: Option<bool>,
    /// The tip at the end of the phase, m.
    pub final_tip: Vector<f64>,
    /// As `design_tip_distance`, for the arm at the end of the phase, m.
    pub final_tip_distance: f64,
    /// The tip's distance from the design's tip at the end of the phase, m.
    pub final_to_design_distance: f64,
    /// The largest distance of a node beyond 0.4 L0 from its designed place, m.
    pub distal_to_design_max: f64,
    /// `‖e‖/‖e(0)‖` at the end of the phase.
    pub error_ratio_end: f64,
}

/// The design-to-target distance under which a reach target counts as reached, m.
pub const REACHED: f64 = 1e-3;

/// The keys of `summary` whose numbers are not finite (serde would write them as `null`).
pub fn non_finite(summary: &Summary) -> Vec<String> {
    let value = serde_json::to_value(summary).unwrap_or_default();
    let mut bad = Vec::new();
    walk(&value, "", &mut bad);
    bad
}

/// Collects the paths of `null`s under `value`, except the documented ones.
fn walk(value: &serde_json::Value, path: &str, bad: &mut Vec<String>) {
    match value {
        serde_json::Value::Null if !path.ends_with("design_min_clearance") => {
            bad.push(path.to_owned());
        }
        serde_json::Value::Array(items) => {
            for (i, v) in items.iter().enumerate() {
                walk(v, &format!("{path}[{i}]"), bad);
            }
        }
        serde_json::Value::Object(map) => {
            for (k, v) in map {
                walk(v, &format!("{path}.{k}"), bad);
            }
        }
        _ => {}
    }
}
