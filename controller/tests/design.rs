//! The static design on the paper's tasks (docs/MODEL.md §4, §6): α, J, tip distance and clearance
//! are printed; our J is compared with a seeded random multi-start search.

use std::time::Instant;

use controller::ArmParams;
use controller::design::{self, Design, DesignSettings, Task, TaskCost, shooting};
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

/// J and the task's distances at `alpha`, through the public pieces: the matching condition
/// from rest, the shooting, the task's cost.
fn evaluate(model: &Model<f64, N>, task: Task<f64>, alpha: &[f64; 12]) -> (f64, [f64; N]) {
    let mut w = Strains::rest();
    design::matching::solve(model, alpha, &mut w);
    let state = shooting::rest_state(model, &w);
    let cost = task
        .evaluate(model, &DesignSettings::default().weights, &w, &state)
        .cost;
    let mut constraints = [0.0; N];
    task.constraints(model, &state, &mut constraints);
    (cost, constraints)
}

/// Central-difference derivatives at `alpha` of J and of the constraints (one-sided, second
/// order, at a bound, so that α stays in [0, 1]); step `h`.
fn derivatives(
    model: &Model<f64, N>,
    task: Task<f64>,
    alpha: &[f64; 12],
    h: f64,
) -> ([f64; 12], Vec<[f64; 12]>) {
    let mut g = [0.0; 12];
    let mut jac = vec![[0.0; 12]; N];
    for i in 0..12 {
        let at = |x: f64| {
            let mut a = *alpha;
            a[i] = x;
            evaluate(model, task, &a)
        };
        let x = alpha[i];
        let (d, dc): (f64, Vec<f64>) = if x - h < 0.0 || x + h > 1.0 {
            let s = if x - h < 0.0 { h } else { -h };
            let (f0, c0) = at(x);
            let (f1, c1) = at(x + s);
            let (f2, c2) = at(x + 2.0 * s);
            let d = |a: f64, b: f64, c: f64| (-3.0 * a + 4.0 * b - c) / (2.0 * s);
            (
                d(f0, f1, f2),
                (0..N).map(|j| d(c0[j], c1[j], c2[j])).collect(),
            )
        } else {
            let (fu, cu) = at(x + h);
            let (fd, cd) = at(x - h);
            (
                (fu - fd) / (2.0 * h),
                (0..N).map(|j| (cu[j] - cd[j]) / (2.0 * h)).collect(),
            )
        };
        g[i] = d;
        for j in 0..N {
            jac[j][i] = dc[j];
        }
    }
    (g, jac)
}

/// The largest KKT residual of `min J` over the box (and `c ≤ 0`, constraints `active`):
/// `‖g + Σ_j λ_j ∇c_j − μ_lo + μ_hi‖∞` minimised over multipliers `λ, μ ≥ 0` (μ only at the
/// bounds α sits on), by projected gradient on the non-negative least-squares problem.
/// Without active constraints this is the projected gradient's norm.
fn kkt_residual(alpha: &[f64; 12], g: &[f64; 12], active: &[[f64; 12]]) -> f64 {
    let mut columns: Vec<[f64; 12]> = active.to_vec();
    for i in 0..12 {
        let mut e = [0.0; 12];
        if alpha[i] <= 0.0 {
            e[i] = -1.0;
            columns.push(e);
        } else if alpha[i] >= 1.0 {
            e[i] = 1.0;
            columns.push(e);
        }
    }
    let residual = |z: &[f64]| -> [f64; 12] {
        core::array::from_fn(|i| g[i] + columns.iter().zip(z).map(|(c, zj)| c[i] * zj).sum::<f64>())
    };
    let lipschitz: f64 = columns
        .iter()
        .map(|c| c.iter().map(|v| v * v).sum::<f64>())
        .sum();
    let mut z = vec![0.0; columns.len()];
    for _ in 0..200_000 {
        let r = residual(&z);
        for (zj, c) in z.iter_mut().zip(&columns) {
            let grad: f64 = c.iter().zip(&r).map(|(a, b)| a * b).sum();
            *zj = (*zj - grad / lipschitz.max(1e-300)).max(0.0);
        }
    }
    residual(&z).iter().fold(0.0, |m, v| m.max(v.abs()))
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
        let task = Task::reach([0.10, 0.12]);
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
    let task = Task::reach([0.0, 0.04]);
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
    // Golden value: this design ends 30.7 mm from the mouth (Hill on, Table I as read in
    // docs/MODEL.md §3); 5 mm only says "clearly out of reach", not how far.
    assert!(
        d.evaluation.tip_distance > 0.005,
        "the mouth should be out of reach"
    );
    let saturated = d.alpha.iter().filter(|&&a| a == 0.0 || a == 1.0).count();
    println!("  saturated activations: {saturated} of 12");
    // Golden value, from this design's own output: it saturates more than four muscles.
    assert!(saturated >= 4);
    let random = random_search(&m, task, 2000);
    println!("  random search (2000 samples): J = {random:.6e}");
    assert!(d.evaluation.cost <= random);
}

/// Grasp the disc of docs/MODEL.md §6.2 (diameter 0.04 m at (0.06, 0.05) m): no penetration, the
/// distal arm hugging the disc where the muscles allow.
#[test]
fn grasp_the_disc_without_penetrating_it() {
    let m = model(true);
    let task = Task::grasp([0.06, 0.05], 0.02);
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
    // Golden value, from this design's own output (the muscles cannot wrap more of the arm
    // around this disc): at least five distal nodes touch.
    assert!(touching >= 5);
    let random = random_search(&m, task, 2000);
    println!("  random search (2000 feasible-filtered samples): J = {random:.6e}");
    assert!(d.evaluation.cost <= random);
}

/// The designs meet the first-order optimality conditions at the α they return: for the
/// reaches the projected gradient of J vanishes (a free α has ∂J/∂α_i = 0, one at a bound
/// points out of the box); for the grasp, with its active no-penetration constraints, the KKT
/// conditions hold with non-negative multipliers. Gradients by finite differences of the
/// public pieces, independent of the optimiser's analytic ones.
#[test]
fn designs_meet_the_first_order_conditions() {
    let m = model(true);
    // Each task with the largest KKT residual accepted, relative to |∂J/∂α|∞. Measured
    // 2.7e-6, 3.5e-7 and 2.8e-8: the optimiser's stopping test (a predicted decrease below
    // 1e-13 J) and the differences' O(h²) and round-off errors; each bound is 4–10× that.
    let cases = [
        (Task::reach([0.10, 0.12]), 1e-5),
        (Task::reach([0.0, 0.04]), 3e-6),
        (Task::grasp([0.06, 0.05], 0.02), 3e-7),
    ];
    for (task, tolerance) in cases {
        let d = design::design(&m, task, &DesignSettings::default());
        let (_, c) = evaluate(&m, task, &d.alpha);
        let (g, jac) = derivatives(&m, task, &d.alpha, 1e-6);
        // A reach has no constraints (all read zero); a grasp's active ones are those within
        // the design's feasibility tolerance of the disc.
        let grasp = matches!(task, Task::Grasp(_));
        let active: Vec<[f64; 12]> = (0..N)
            .filter(|&j| grasp && c[j] > -1e-6)
            .map(|j| jac[j])
            .collect();
        let scale = g.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let r = kkt_residual(&d.alpha, &g, &active);
        println!(
            "{task:?}: |∂J/∂α|∞ = {scale:.3e}, KKT residual {r:.3e} ({:.2e} relative), {} active \
             constraints, status {}",
            r / scale,
            active.len(),
            d.status.name()
        );
        assert!(d.status.converged());
        assert!(
            r <= tolerance * scale,
            "KKT residual {r} against |g| {scale}"
        );
    }
}
