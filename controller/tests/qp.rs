//! Our box-QP against Clarabel (an interior-point solver) on seeded random problems, and its
//! invariants under proptest.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus,
};
use controller::qp::{BoxQp, QpSettings, QpStatus};
use nalgebra::{SMatrix, SVector};
use proptest::prelude::*;

const M: usize = 12;

/// splitmix64: a seeded generator for reproducible problems.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (u, v) = (self.next().max(1e-300), self.next());
        (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
    }
}

/// H = Q diag(λ) Qᵀ with λ log-spaced over `cond`, a random rotation Q and a random scale;
/// z chosen so that the unconstrained minimiser is spread around the box.
fn random_problem(seed: u64, cond: f64) -> BoxQp<f64, M> {
    let mut rng = Rng(seed);
    let a = SMatrix::<f64, M, M>::from_fn(|_, _| rng.normal());
    let q = a.qr().q();
    let scale = 10f64.powf(4.0 * rng.next() - 2.0);
    let lambda = SVector::<f64, M>::from_fn(|i, _| scale * cond.powf(-(i as f64) / (M - 1) as f64));
    let h = q * SMatrix::from_diagonal(&lambda) * q.transpose();
    let h = (h + h.transpose()) * 0.5;
    let target = SVector::<f64, M>::from_fn(|_, _| 2.0 * rng.next() - 0.5);
    BoxQp {
        z: h * target,
        h,
        lo: SVector::zeros(),
        hi: SVector::repeat(1.0),
    }
}

fn clarabel_cost(p: &BoxQp<f64, M>) -> (f64, Vec<f64>) {
    let dense: Vec<Vec<f64>> = (0..M)
        .map(|i| {
            (0..M)
                .map(|j| if j >= i { p.h[(i, j)] } else { 0.0 })
                .collect()
        })
        .collect();
    let hp = CscMatrix::from(&dense);
    let mut a = vec![vec![0.0; M]; 2 * M];
    for i in 0..M {
        a[i][i] = 1.0;
        a[M + i][i] = -1.0;
    }
    let a = CscMatrix::from(&a);
    let b: Vec<f64> = (0..M)
        .map(|i| p.hi[i])
        .chain((0..M).map(|i| -p.lo[i]))
        .collect();
    let q: Vec<f64> = p.z.iter().map(|v| -v).collect();
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-14)
        .tol_gap_rel(1e-14)
        .tol_feas(1e-14)
        .max_iter(400)
        .build()
        .unwrap();
    let mut solver =
        DefaultSolver::new(&hp, &q, &a, &b, &[NonnegativeConeT(2 * M)], settings).unwrap();
    solver.solve();
    assert!(
        matches!(
            solver.solution.status,
            SolverStatus::Solved | SolverStatus::AlmostSolved
        ),
        "clarabel: {:?}",
        solver.solution.status
    );
    let x = solver.solution.x.clone();
    let mut xv = SVector::<f64, M>::from_column_slice(&x);
    for v in xv.iter_mut() {
        *v = v.clamp(0.0, 1.0);
    }
    (p.cost(&xv), x)
}

#[test]
fn matches_clarabel_in_f64_from_well_to_ill_conditioned() {
    let settings = QpSettings::<f64>::default();
    for (k, cond) in [1e0, 1e1, 1e2, 1e3, 1e4, 1e5].into_iter().enumerate() {
        for seed in 0..20u64 {
            let p = random_problem(1000 * k as u64 + seed, cond);
            let sol = p.solve(&[0.5; M], &settings);
            let (reference, _) = clarabel_cost(&p);
            let scale = reference
                .abs()
                .max(p.z.norm().powi(2) / p.h.norm())
                .max(1e-300);
            let rel = (sol.cost - reference) / scale;
            assert_eq!(sol.status, QpStatus::Converged, "cond {cond:e} seed {seed}");
            assert!(
                rel <= 1e-9,
                "cond {cond:e} seed {seed}: cost {} vs clarabel {reference} ({rel:e})",
                sol.cost
            );
            if seed == 0 {
                println!(
                    "cond {cond:7.0e}: iterations {:3}, KKT residual {:.1e}, cost − clarabel {:.1e} (rel)",
                    sol.iterations, sol.kkt_residual, rel
                );
            }
        }
    }
}

#[test]
fn matches_clarabel_in_f32() {
    let settings = QpSettings::<f32>::default();
    for (k, cond) in [1e0, 1e2, 1e4, 1e5].into_iter().enumerate() {
        for seed in 0..20u64 {
            let p = random_problem(7000 + 100 * k as u64 + seed, cond);
            let p32 = BoxQp::<f32, M> {
                h: p.h.map(|v| v as f32),
                z: p.z.map(|v| v as f32),
                lo: SVector::zeros(),
                hi: SVector::repeat(1.0),
            };
            let sol = p32.solve(&[0.5; M], &settings);
            let x = SVector::<f64, M>::from_fn(|i, _| f64::from(sol.x[i]));
            let (reference, _) = clarabel_cost(&p);
            let scale = reference.abs().max(p.z.norm().powi(2) / p.h.norm());
            let rel = (p.cost(&x) - reference) / scale;
            assert!(
                rel <= 1e-5,
                "cond {cond:e} seed {seed}: rel {rel:e}, status {:?}",
                sol.status
            );
        }
    }
}

#[test]
fn non_finite_input_is_reported_not_propagated() {
    let mut p = random_problem(1, 10.0);
    p.z[3] = f64::NAN;
    let sol = p.solve(&[0.25; M], &QpSettings::default());
    assert_eq!(sol.status, QpStatus::NonFiniteInput);
    assert_eq!(sol.x, [0.25; M]);
    let p = random_problem(2, 10.0);
    let sol = p.solve(&[f64::NAN; M], &QpSettings::default());
    assert!(
        sol.x
            .iter()
            .all(|v| v.is_finite() && (0.0..=1.0).contains(v))
    );
}

#[test]
fn iteration_cap_still_returns_a_point_in_the_box() {
    let p = random_problem(3, 1e5);
    let settings = QpSettings {
        max_iterations: 2,
        polish: false,
        ..QpSettings::default()
    };
    let sol = p.solve(&[0.5; M], &settings);
    assert_eq!(sol.status, QpStatus::IterationCap);
    assert!(sol.x.iter().all(|v| (0.0..=1.0).contains(v)));
    assert!(sol.cost <= p.cost(&SVector::repeat(0.5)));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn invariants(seed in any::<u64>(), log_cond in 0.0f64..5.0, start in prop::array::uniform12(-0.5f64..1.5)) {
        let p = random_problem(seed, 10f64.powf(log_cond));
        let settings = QpSettings::<f64>::default();
        let sol = p.solve(&start, &settings);
        // Inside the box.
        prop_assert!(sol.x.iter().all(|v| (0.0..=1.0).contains(v)));
        // Never worse than the projected start.
        let mut x0 = SVector::<f64, M>::from_column_slice(&start);
        for v in x0.iter_mut() { *v = v.clamp(0.0, 1.0); }
        prop_assert!(sol.cost <= p.cost(&x0));
        // A warm start from the solution returns it.
        let again = p.solve(&sol.x, &settings);
        prop_assert_eq!(again.status, QpStatus::Converged);
        prop_assert_eq!(again.iterations, 0);
        for (a, b) in again.x.iter().zip(&sol.x) {
            prop_assert!((a - b).abs() <= 1e-12);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(500))]

    /// The law's caps bound every solve, whatever the problem (condition numbers to 1e6, cold
    /// starts anywhere): no more factorisations or iterations than the caps, the answer in the
    /// box and no worse than the start, in both precisions.
    #[test]
    fn the_law_s_caps_bound_every_solve(
        seed in any::<u64>(),
        log_cond in 0.0f64..6.0,
        start in prop::array::uniform12(-0.5f64..1.5),
    ) {
        use controller::law::{LawSettings, QP_FACTORIZATIONS, QP_ITERATIONS};
        let p = random_problem(seed, 10f64.powf(log_cond));
        let mut x0 = SVector::<f64, M>::from_column_slice(&start);
        for v in x0.iter_mut() { *v = v.clamp(0.0, 1.0); }
        let sol = p.solve(&start, &LawSettings::<f64>::default().qp);
        prop_assert!(sol.factorizations <= QP_FACTORIZATIONS && sol.iterations <= QP_ITERATIONS);
        prop_assert!(sol.x.iter().all(|v| (0.0..=1.0).contains(v)));
        prop_assert!(sol.cost <= p.cost(&x0));
        let single = BoxQp::<f32, M> {
            h: p.h.map(|v| v as f32),
            z: p.z.map(|v| v as f32),
            lo: p.lo.map(|v| v as f32),
            hi: p.hi.map(|v| v as f32),
        };
        let sol = single.solve(&start.map(|v| v as f32), &LawSettings::<f32>::default().qp);
        prop_assert!(sol.factorizations <= QP_FACTORIZATIONS && sol.iterations <= QP_ITERATIONS);
        prop_assert!(sol.x.iter().all(|v| (0.0..=1.0).contains(v)));
        prop_assert!(sol.cost <= single.cost(&x0.map(|v| v as f32)));
    }
}

/// Gram matrices of real arm states (the control law's QPs near the reach design, in motion,
/// Hill on): our solve matches Clarabel's cost within 1e-9.
#[test]
fn matches_clarabel_on_arm_gram_matrices() {
    use controller::ArmParams;
    use controller::design::{matching, shooting};
    use controller::law::{ArmState, Controller, LawSettings, Strains};
    const N: usize = 100;
    let arm = ArmParams::default();
    let mut c = Controller::<f64, N>::new(&arm, LawSettings::default()).unwrap();
    let mut rng = Rng(42);
    let mut worst_cond = 0.0f64;
    for case in 0..12 {
        let alpha: [f64; M] = core::array::from_fn(|_| rng.next());
        let mut target = Strains::rest();
        matching::solve(c.model(), &alpha, &mut target);
        c.set_target(&target).unwrap();
        // Measure a different shape, in motion.
        let beta: [f64; M] =
            core::array::from_fn(|i| (alpha[i] + 0.3 * rng.normal()).clamp(0.0, 1.0));
        let mut w = Strains::rest();
        matching::solve(c.model(), &beta, &mut w);
        let s = shooting::rest_state(c.model(), &w);
        let state = ArmState {
            positions: s.positions,
            velocities: core::array::from_fn(|j| {
                [
                    0.02 * rng.normal(),
                    0.05 * (j as f64 / N as f64) * rng.normal(),
                ]
            }),
            thetas: s.thetas,
            omegas: core::array::from_fn(|_| 0.5 * rng.normal()),
        };
        c.step(&state);
        let p = c.qp().clone();
        let eig = p.h.symmetric_eigenvalues();
        let cond = eig.max() / eig.min().max(1e-300);
        worst_cond = worst_cond.max(cond);
        let sol = p.solve(&[0.5; M], &QpSettings::default());
        let (reference, _) = clarabel_cost(&p);
        let scale = reference.abs().max(p.z.norm().powi(2) / p.h.norm());
        let rel = (sol.cost - reference) / scale;
        println!(
            "arm case {case}: cond {cond:.1e}, iterations {}, KKT {:.1e}, rel {rel:.1e}",
            sol.iterations, sol.kkt_residual
        );
        assert_eq!(sol.status, QpStatus::Converged);
        assert!(rel <= 1e-9, "case {case}: rel {rel:e}");
    }
    println!("worst Gram condition number: {worst_cond:.1e}");
}

/// The accelerated phase alone (no polish), the fallback of a polish that fails, converges to
/// Clarabel's cost on problems of condition numbers 1–100.
#[test]
fn the_accelerated_phase_alone_matches_clarabel() {
    let settings = QpSettings {
        polish: false,
        max_iterations: 20_000,
        ..QpSettings::<f64>::default()
    };
    let (mut most, mut worst) = (0, 0.0f64);
    for (k, cond) in [1e0, 1e1, 1e2].into_iter().enumerate() {
        for seed in 0..10u64 {
            let p = random_problem(9000 + 100 * k as u64 + seed, cond);
            let sol = p.solve(&[0.5; M], &settings);
            let (reference, _) = clarabel_cost(&p);
            let scale = reference.abs().max(p.z.norm().powi(2) / p.h.norm());
            let rel = (sol.cost - reference) / scale;
            assert_eq!(sol.status, QpStatus::Converged, "cond {cond:e} seed {seed}");
            // Measured at most 4.2e-16 above Clarabel's cost (round-off); 4e-15 is 10× that.
            assert!(rel <= 4e-15, "cond {cond:e} seed {seed}: {rel:e}");
            most = most.max(sol.iterations);
            worst = worst.max(rel);
        }
    }
    println!("at most {most} accelerated iterations, cost − Clarabel's at most {worst:.1e}");
}
