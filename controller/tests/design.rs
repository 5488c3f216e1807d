//! The static design on the paper's tasks (MODEL.md §4, §6): α, J, tip distance and clearance
//! are printed; our J is compared with a seeded random multi-start search.

use std::time::Instant;

use controller::ArmParams;
use controller::design::{self, Design, DesignSettings, Task, shooting};
use controller::law::Strains;
use controller::model::Model;

const N: usize = 100;

fn model(hill: bool) -> Model<f64, N> {
    let mut p = ArmParams::default();
    p.muscles.hill.enabled = hill;
    Model::new(&p).unwrap()
}

fn report(name: &str, d: &Design<f64, N>, wall: f64) {
    println!(
        "{name}: α = {:?}\n  J = {:.6e}, tip = [{:.5}, {:.5}] m, tip distance = {:.3e} m, min clearance = {:?}, \
         iterations = {}, evaluations = {}, status = {}, wall = {wall:.3} s",
        d.alpha.map(|a| (a * 1e4).round() / 1e4),
        d.evaluation.cost,
        d.evaluation.tip[0],
        d.evaluation.tip[1],
        d.evaluation.tip_distance,
        d.evaluation.min_clearance,
        d.iterations,
        d.evaluations,
        d.status.name()
    );
}

/// The best J over `samples` seeded uniform random α.
fn random_search(model: &Model<f64, N>, task: Task<f64>, samples: usize) -> f64 {
    let mut seed = 0x1234_5678_9abc_def1u64;
    let mut unit = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let weights = DesignSettings::default().weights;
    let mut best = f64::INFINITY;
    for _ in 0..samples {
        let alpha: [f64; 12] = core::array::from_fn(|_| unit());
        let mut w = Strains::rest();
        design::matching::solve(model, &alpha, &mut w);
        let state = shooting::rest_state(model, &w);
        let eval = task.evaluate(model, &weights, &w, &state);
        if eval.min_clearance.is_none_or(|c| c >= 0.0) {
            best = best.min(eval.cost);
        }
    }
    best
}

#[test]
fn reach_the_first_target_exactly() {
    for hill in [true, false] {
        let m = model(hill);
        let task = Task::Reach {
            target: [0.10, 0.12],
        };
        let start = Instant::now();
        let d = design::design(&m, task, &DesignSettings::default());
        report(
            &format!("reach (0.10, 0.12), hill {hill}"),
            &d,
            start.elapsed().as_secs_f64(),
        );
        assert!(d.matching_converged);
        assert!(
            d.evaluation.tip_distance < 1e-3,
            "tip {} m from the target",
            d.evaluation.tip_distance
        );
        assert!(d.alpha.iter().all(|a| (0.0..=1.0).contains(a)));
        let random = random_search(&m, task, 2000);
        println!("  random search (2000 samples): J = {random:.6e}");
        assert!(d.evaluation.cost <= random);
    }
}

/// The second target is not reachable under the muscle limits: the design gets as close as
/// it can (centimetres away, activations saturated) and says so; no error.
#[test]
fn reach_the_unreachable_mouth_as_close_as_the_muscles_allow() {
    let m = model(true);
    let task = Task::Reach {
        target: [0.0, 0.04],
    };
    let start = Instant::now();
    let d = design::design(&m, task, &DesignSettings::default());
    report(
        "reach (0.00, 0.04), hill true",
        &d,
        start.elapsed().as_secs_f64(),
    );
    assert!(
        d.matching_converged && d.status.converged(),
        "{:?}",
        d.status
    );
    assert!(
        d.evaluation.tip_distance > 0.005,
        "the mouth should be out of reach"
    );
    let saturated = d.alpha.iter().filter(|&&a| a == 0.0 || a == 1.0).count();
    println!("  saturated activations: {saturated} of 12");
    assert!(saturated >= 4);
    let random = random_search(&m, task, 2000);
    println!("  random search (2000 samples): J = {random:.6e}");
    assert!(d.evaluation.cost <= random);
}

/// Grasp the disc of MODEL.md §6.2 (diameter 0.04 m at (0.06, 0.05) m): no penetration, the
/// distal arm hugging the disc where the muscles allow.
#[test]
fn grasp_the_disc_without_penetrating_it() {
    let m = model(true);
    let task = Task::Grasp {
        centre: [0.06, 0.05],
        radius: 0.02,
    };
    let start = Instant::now();
    let d = design::design(&m, task, &DesignSettings::default());
    report(
        "grasp (0.06, 0.05) r 0.02, hill true",
        &d,
        start.elapsed().as_secs_f64(),
    );
    let clearance = d.evaluation.min_clearance.unwrap();
    assert!(clearance >= -1e-6, "penetration {clearance} m");
    // How much of the distal arm touches (within 1 mm of the disc's surface).
    let touching = d
        .shape
        .positions
        .iter()
        .zip(&m.nodes)
        .filter(|(r, n)| {
            n.s >= 0.08 && ((r[0] - 0.06).hypot(r[1] - 0.05) - 0.02 - n.radius).abs() < 1e-3
        })
        .count();
    println!("  distal nodes within 1 mm of the disc: {touching} of 60");
    assert!(touching >= 5);
    let random = random_search(&m, task, 2000);
    println!("  random search (2000 feasible-filtered samples): J = {random:.6e}");
    assert!(d.evaluation.cost <= random);
}
