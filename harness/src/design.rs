//! `harness design reach|grasp`: the static design of docs/MODEL.md §4 from the command line.

use std::time::Instant;

use controller::ArmParams;
use controller::design::{self, Design, DesignSettings, Task};
use controller::model::Model;
use serde_json::{Value, json};

use crate::ELEMENTS;
use controller::math::Vector;

/// Why a design request was refused.
#[derive(Debug, PartialEq)]
pub enum RequestError {
    /// The arm's parameters are invalid.
    Params(controller::ParamError),
    /// The disc's radius is not positive.
    Radius(f64),
    /// A target (or disc centre) that is not finite, or farther from the base than
    /// [`MAX_TARGET_LENGTHS`] rest lengths.
    Target {
        /// The point, m.
        point: Vector<f64>,
        /// The largest distance accepted, m.
        limit: f64,
    },
    /// The disc contains (or touches) the arm's clamped base.
    DiscContainsBase {
        /// Distance from the disc's centre to the base, m.
        distance: f64,
        /// The disc's radius plus the base radius, m.
        reach: f64,
    },
}

impl std::fmt::Display for RequestError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Params(e) => write!(f, "invalid arm parameters: {e}"),
            Self::Radius(r) => write!(f, "the disc radius must be positive, got {r} m"),
            Self::Target { point, limit } => write!(
                f,
                "the target {point:?} m must be finite and within {limit} m of the base \
                 ({MAX_TARGET_LENGTHS} rest lengths); a target merely out of the arm's reach \
                 is designed and reported as unreachable"
            ),
            Self::DiscContainsBase { distance, reach } => write!(
                f,
                "the disc contains the arm's base: its centre is {distance:.4} m from the base, \
                 closer than its radius plus the base radius ({reach:.4} m)"
            ),
        }
    }
}

impl std::error::Error for RequestError {}

/// The farthest target from the base a design accepts, in rest lengths `L0`. The arm reaches
/// at most about `L0`; beyond a few `L0` a target is a mistake rather than a task.
pub const MAX_TARGET_LENGTHS: f64 = 10.0;

/// Checks that `point` (a tip target or a disc's centre) is finite and within
/// [`MAX_TARGET_LENGTHS`] rest lengths of the base.
pub fn check_target(arm: &ArmParams, point: Vector<f64>) -> Result<(), RequestError> {
    let limit = MAX_TARGET_LENGTHS * arm.rest_length;
    if point[0].hypot(point[1]) <= limit {
        Ok(())
    } else {
        Err(RequestError::Target { point, limit })
    }
}

/// Checks a design task against the arm (see [`check_target`] and [`check_disc`]).
pub fn check_task(arm: &ArmParams, task: &Task<f64>) -> Result<(), RequestError> {
    match *task {
        Task::Reach { target } => check_target(arm, target),
        Task::Grasp { centre, radius } => check_disc(arm, centre, radius),
    }
}

/// Checks a grasp request against the arm.
pub fn check_disc(arm: &ArmParams, centre: Vector<f64>, radius: f64) -> Result<(), RequestError> {
    check_target(arm, centre)?;
    if !(radius > 0.0 && radius.is_finite()) {
        return Err(RequestError::Radius(radius));
    }
    let distance = centre[0].hypot(centre[1]);
    let reach = radius + arm.base_radius;
    if distance <= reach {
        return Err(RequestError::DiscContainsBase { distance, reach });
    }
    Ok(())
}

/// A finished design and its wall time.
pub struct Outcome {
    /// The design.
    pub design: Design<f64, ELEMENTS>,
    /// Wall time of the optimisation, s.
    pub wall_s: f64,
}

/// Runs the design of `task` for the arm `arm`.
pub fn run(
    arm: &ArmParams,
    task: Task<f64>,
    settings: &DesignSettings,
) -> Result<Outcome, RequestError> {
    check_task(arm, &task)?;
    let model = Model::<f64, ELEMENTS>::new(arm).map_err(RequestError::Params)?;
    let start = Instant::now();
    let design = design::design(&model, task, settings);
    Ok(Outcome {
        design,
        wall_s: start.elapsed().as_secs_f64(),
    })
}

/// The one-line summary: `alpha`, `cost`, `tip`, `tip_distance`, `min_clearance` (null for a
/// reach), `iterations`, `wall_s`, and `converged`, `status` (a `DesignStatus` name),
/// `matching_converged`, `evaluations`.
pub fn summary(outcome: &Outcome) -> Value {
    let d = &outcome.design;
    json!({
        "alpha": d.alpha,
        "cost": d.evaluation.cost,
        "tip": d.evaluation.tip,
        "tip_distance": d.evaluation.tip_distance,
        "min_clearance": d.evaluation.min_clearance,
        "iterations": d.iterations,
        "wall_s": outcome.wall_s,
        "converged": d.status.converged(),
        "status": d.status.name(),
        "matching_converged": d.matching_converged,
        "evaluations": d.evaluations,
    })
}

/// The summary plus the designed fields: `w^d(s)` (`nu1`, `nu2` at `s_elements`, `kappa` at
/// `s_voronoi`) and `q^d(s)` (`x`, `y` at `s_nodes`, base first; `theta` at `s_elements`).
pub fn fields(arm: &ArmParams, task: &Task<f64>, outcome: &Outcome) -> Value {
    let d = &outcome.design;
    let n = ELEMENTS;
    let ds = arm.rest_length / n as f64;
    let mut out = summary(outcome);
    let map = out.as_object_mut().expect("summary is an object");
    map.insert(
        "task".into(),
        match *task {
            Task::Reach { target } => json!({"reach": {"target": target}}),
            Task::Grasp { centre, radius } => {
                json!({"grasp": {"centre": centre, "radius": radius}})
            }
        },
    );
    let s_el: Vec<f64> = (0..n).map(|j| (j as f64 + 0.5) * ds).collect();
    let s_vo: Vec<f64> = (0..n).map(|k| k as f64 * ds).collect();
    let s_no: Vec<f64> = (0..=n).map(|i| i as f64 * ds).collect();
    let x: Vec<f64> = std::iter::once(0.0)
        .chain(d.shape.positions.iter().map(|r| r[0]))
        .collect();
    let y: Vec<f64> = std::iter::once(0.0)
        .chain(d.shape.positions.iter().map(|r| r[1]))
        .collect();
    map.insert("s_elements".into(), json!(s_el));
    map.insert(
        "nu1".into(),
        json!(d.strains.nu.iter().map(|v| v[0]).collect::<Vec<_>>()),
    );
    map.insert(
        "nu2".into(),
        json!(d.strains.nu.iter().map(|v| v[1]).collect::<Vec<_>>()),
    );
    map.insert("s_voronoi".into(), json!(s_vo));
    map.insert("kappa".into(), json!(d.strains.kappa.to_vec()));
    map.insert("s_nodes".into(), json!(s_no));
    map.insert("x".into(), json!(x));
    map.insert("y".into(), json!(y));
    map.insert("theta".into(), json!(d.shape.thetas.to_vec()));
    out
}
