//! `harness design reach|grasp`: the static design of docs/MODEL.md §4 from the command line.

use std::time::Instant;

use controller::ArmParams;
use controller::design::{self, Design, DesignSettings, Grasp, Reach, Task};
use controller::model::Model;
use serde_json::{Value, json};

use crate::ELEMENTS;
use crate::request::{RequestError, check_task};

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
            Task::Reach(Reach { target }) => json!({"reach": {"target": target}}),
            Task::Grasp(Grasp { centre, radius }) => {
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
