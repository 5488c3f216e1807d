//! The plant against closed forms and invariants (issue: "a verified planar Cosserat plant").
//!
//! Each test states its analytic formula and tolerance. Statics are reached by running the
//! plant itself with damping until it settles; the equilibrium does not depend on the damping.

use std::f64::consts::PI;

use controller::ArmParams;
use plant::{Damping, PlantConfig, Rod, RodState};

/// The arm's material with a uniform radius `r` (m).
fn uniform_arm(r: f64) -> ArmParams {
    ArmParams {
        base_radius: r,
        tip_radius: r,
        ..ArmParams::default()
    }
}

fn second_moment(r: f64) -> f64 {
    PI * r.powi(4) / 4.0
}

/// Runs `config` for `duration` seconds and returns the settled rod.
fn settle(config: PlantConfig, duration: f64) -> Rod {
    let steps = (duration / config.dt).round() as u64;
    let mut rod = Rod::new(config).expect("valid configuration");
    rod.advance(steps).expect("stable run");
    rod
}

/// Uniform cantilever (r = 12 mm) under a small transverse tip load: tip deflection over the
/// Timoshenko-type closed form `δ = PL³/(3EI) + PL/(GA)` (our rod's shear has no correction
/// factor), minus one. The load keeps `δ/L ≈ 1e-4`, so geometric nonlinearity (O((δ/L)²)) is
/// far below the discretisation error.
fn cantilever_relative_error(n: usize) -> f64 {
    let r = 0.012;
    let arm = uniform_arm(r);
    let (l, ei, ga) = (
        arm.rest_length,
        arm.youngs_modulus * second_moment(r),
        arm.shear_modulus * PI * r * r,
    );
    let p = 1e-4 * l / (l.powi(3) / (3.0 * ei));
    let exact = p * l.powi(3) / (3.0 * ei) + p * l / ga;
    // First bending mode ω1 ≈ 2 rad/s: γ = 3 s⁻¹ decays every mode at ≥ 1.5 s⁻¹, so 15 s
    // leaves e^{-22} of the initial error.
    let rod = settle(
        PlantConfig {
            arm,
            elements: n,
            dt: 1e-4,
            damping: Damping::Uniform { rate: 3.0 },
            tip_force: [0.0, p],
            ..PlantConfig::default()
        },
        15.0,
    );
    let tip = rod.tip()[1];
    println!("N = {n:3}: tip deflection {tip:.6e} m, closed form {exact:.6e} m");
    tip / exact - 1.0
}

#[test]
fn cantilever_tip_load_matches_beam_theory() {
    let err = cantilever_relative_error(100);
    println!("relative error at N = 100: {err:.3e}");
    // The whole error is the clamp's second-order discretisation error, 5.0e-5 at N = 100 (the
    // convergence test below shows order 2.00 down to N = 200); 1e-4 lets through round-off,
    // not a regression of the clamp to first order (−1.5 %) or of the stiffnesses.
    assert!(err.abs() < 1e-4, "relative error {err}");
}

/// The clamp carries a half-length bending spring between the base frame and element 0, so
/// the bending domains cover [0, L − Δs/2] with midpoint quadrature: second order in Δs.
#[test]
fn cantilever_error_converges_at_second_order_in_n() {
    let ns = [25, 50, 100, 200];
    let errors: Vec<f64> = ns.iter().map(|&n| cantilever_relative_error(n)).collect();
    for (w, e) in ns.windows(2).zip(errors.windows(2)) {
        let order = (e[0].abs() / e[1].abs()).log2();
        println!(
            "N {} → {}: error {:.3e} → {:.3e}, observed order {order:.2}",
            w[0], w[1], e[0], e[1]
        );
        assert!(
            order > 1.8,
            "observed order {order} between N = {} and {}",
            w[0],
            w[1]
        );
    }
}

/// End couple M on a uniform cantilever: a circular arc of curvature κ = M/EI (exact in the
/// nonlinear theory, since n ≡ 0 and so ν = (1, 0)); tip at (sin κL, 1 − cos κL)/κ. κL = 1.
#[test]
fn end_couple_bends_into_the_circular_arc() {
    let r = 0.012;
    let arm = uniform_arm(r);
    let l = arm.rest_length;
    let ei = arm.youngs_modulus * second_moment(r);
    let kappa = 1.0 / l;
    let rod = settle(
        PlantConfig {
            arm,
            dt: 1e-4,
            damping: Damping::Uniform { rate: 3.0 },
            tip_couple: ei * kappa,
            ..PlantConfig::default()
        },
        15.0,
    );
    let exact = [(kappa * l).sin() / kappa, (1.0 - (kappa * l).cos()) / kappa];
    let tip = rod.tip();
    let miss = ((tip[0] - exact[0]).powi(2) + (tip[1] - exact[1]).powi(2)).sqrt();
    let rel = miss / exact[0].hypot(exact[1]);
    println!("tip {tip:?} m, arc tip {exact:?} m, relative miss {rel:.3e}");
    // Measured 4.2e-6: the O(Δs²) error of the discrete arc at N = 100; 2e-5 is 5× that.
    assert!(rel < 2e-5, "relative miss {rel}");
}

/// Axial tip force P on a uniform rod: every element has ν1 − 1 = P/EA (and ν2 = 0).
#[test]
fn axial_load_stretches_by_p_over_ea() {
    let r = 0.012;
    let arm = uniform_arm(r);
    let ea = arm.youngs_modulus * PI * r * r;
    let p = 1e-3 * ea;
    // Axial fundamental ≈ (π/2)√(E/ρ)/L ≈ 30 rad/s; γ = 20 s⁻¹ decays it at 10 s⁻¹.
    let rod = settle(
        PlantConfig {
            arm,
            dt: 1e-4,
            damping: Damping::Uniform { rate: 20.0 },
            tip_force: [p, 0.0],
            ..PlantConfig::default()
        },
        3.0,
    );
    let (nu, _) = rod.strains();
    let exact = p / ea;
    let worst = nu
        .iter()
        .map(|n| ((n[0] - 1.0) / exact - 1.0).abs())
        .fold(0.0, f64::max);
    println!(
        "ν1 − 1 = {:.9e} (tip element), P/EA = {exact:.9e}, worst rel {worst:.2e}",
        nu[99][0] - 1.0
    );
    // Measured 2.8e-10: what is left of the settling transient (the strain is exact in the
    // discrete model); 2e-9 is 7× that.
    assert!(worst < 2e-9, "worst relative strain error {worst}");
    assert!(nu.iter().all(|n| n[1].abs() < 1e-9));
}

/// First bending frequency of a uniform clamped–free rod, damping off:
/// `ω1 = 1.8751² √(EI/(ρA L⁴))`. Slender (r = 4 mm, L/r = 50) so shear and rotary inertia
/// shift it by ≪ 1 %. Started from the first mode's shape, released at rest; the period is
/// read from the zero crossings of the tip's y.
#[test]
fn first_bending_frequency_matches_euler_bernoulli() {
    let r = 0.004;
    let arm = uniform_arm(r);
    let n = 100;
    let l = arm.rest_length;
    let (ei, rho_a) = (
        arm.youngs_modulus * second_moment(r),
        arm.density * PI * r * r,
    );
    let omega = 1.8751f64.powi(2) * (ei / (rho_a * l.powi(4))).sqrt();
    let config = PlantConfig {
        arm,
        elements: n,
        dt: 1e-4,
        damping: Damping::Uniform { rate: 0.0 },
        ..PlantConfig::default()
    };
    let mut rod = Rod::new(config.clone()).unwrap();
    // The clamped–free first mode, y(s) = a φ(s)/φ(L) with
    // φ = cosh βs − cos βs − σ(sinh βs − sin βs), βL = 1.8751, σ = (cosh βL + cos βL)/(sinh βL
    // + sin βL): released at rest it excites no higher mode (a static tip-load shape would).
    let a = 1e-3;
    let beta = 1.875_104_068_711_961 / l;
    let sigma = ((beta * l).cosh() + (beta * l).cos()) / ((beta * l).sinh() + (beta * l).sin());
    let phi = |s: f64| {
        let b = beta * s;
        b.cosh() - b.cos() - sigma * (b.sinh() - b.sin())
    };
    let dphi = |s: f64| {
        let b = beta * s;
        beta * (b.sinh() + b.sin() - sigma * (b.cosh() - b.cos()))
    };
    let scale = a / phi(l);
    let mut state = RodState::straight(&config.arm, n);
    let ds = l / n as f64;
    for i in 0..n {
        let s = (i + 1) as f64 * ds;
        state.positions[i] = [s, scale * phi(s)];
        state.thetas[i] = (scale * dphi((i as f64 + 0.5) * ds)).atan();
    }
    rod.set_state(state).unwrap();
    let period = 2.0 * PI / omega;
    let mut crossings = Vec::new();
    let mut prev = rod.tip()[1];
    while rod.time() < 2.6 * period {
        rod.step().unwrap();
        let y = rod.tip()[1];
        if prev.signum() != y.signum() {
            // Linear interpolation between the two samples.
            crossings.push(rod.time() - config.dt * y / (y - prev));
        }
        prev = y;
    }
    assert!(crossings.len() >= 5, "{} crossings", crossings.len());
    let half_periods = (crossings.len() - 1) as f64;
    let measured = half_periods * PI / (crossings[crossings.len() - 1] - crossings[0]);
    let rel = measured / omega - 1.0;
    println!("ω1 measured {measured:.6} rad/s, Euler–Bernoulli {omega:.6} rad/s, rel {rel:.3e}");
    // Measured −6.9e-4: rotary inertia and shear (O((r/L)²) at L/r = 50) and the O(Δs²)
    // discretisation; 2e-3 is 3× that, and fails a start that excites higher modes (−4.7e-3).
    assert!(rel.abs() < 2e-3, "relative frequency error {rel}");
}

/// Damping off, no load, a smooth initial velocity field on the tapered arm: position Verlet
/// with forces that are exactly −∂V/∂q keeps the total energy within 5e-8 over 1e5 steps.
#[test]
fn energy_is_conserved_without_damping() {
    let config = PlantConfig {
        damping: Damping::Uniform { rate: 0.0 },
        ..PlantConfig::default()
    };
    let n = config.elements;
    let l = config.arm.rest_length;
    let mut rod = Rod::new(config.clone()).unwrap();
    let mut state = RodState::straight(&config.arm, n);
    let ds = l / n as f64;
    for i in 0..n {
        let s = (i + 1) as f64 * ds;
        state.velocities[i] = [0.01 * s / l, 0.05 * (s / l).powi(2)];
        let sc = (i as f64 + 0.5) * ds;
        state.omegas[i] = 0.1 * sc / (l * l);
    }
    rod.set_state(state).unwrap();
    let e0 = rod.energy().total();
    let mut worst = 0.0f64;
    for _ in 0..1000 {
        rod.advance(100).unwrap();
        worst = worst.max((rod.energy().total() / e0 - 1.0).abs());
    }
    let e = rod.energy();
    println!(
        "E0 = {e0:.6e} J; after 1e5 steps kinetic {:.3e} J, elastic {:.3e} J; max drift {worst:.2e}",
        e.kinetic, e.elastic
    );
    assert!(e.elastic > 0.1 * e0, "the field must deform the rod");
    // Measured 8.4e-9: position Verlet's bounded O(Δt²) energy error at Δt = 1e-5 s (no
    // secular drift); 5e-8 is 6× that.
    assert!(worst <= 5e-8, "relative energy drift {worst}");
}

/// Activations of the rest-shape tests: all three groups, some muscles at 0.6.
const REST_ALPHA: [f64; 12] = [0.0, 0.6, 0.3, 0.0, 0.0, 0.0, 0.0, 0.2, 0.3, 0.0, 0.0, 0.5];

/// Per group (LMt, LMb, TM), `Σ α_i A n_max g_i(s)` at arclength `s`: the muscles' full
/// tension there before Hill's factors, N. Written from docs/MODEL.md §3 independently of the
/// model code: Gaussian profiles of width 0.05 L0 (longitudinal) and 0.025 L0 (transverse)
/// centred at 0.2, 0.4, 0.6 and 0.8 L0, `A_m = A = πφ²`, n_max = 1 kPa and 1.5 kPa.
fn group_tensions(arm: &ArmParams, alpha: &[f64; 12], s: f64) -> [f64; 3] {
    let r = arm.radius_at(s);
    let area = PI * r * r;
    let mut out = [0.0; 3];
    for (i, &a) in alpha.iter().enumerate() {
        let c = [0.2, 0.4, 0.6, 0.8][i % 4] * arm.rest_length;
        let (nmax, sigma) = if i < 8 { (1e3, 0.05) } else { (1.5e3, 0.025) };
        let g = (-0.5 * ((s - c) / (sigma * arm.rest_length)).powi(2)).exp();
        out[i / 4] += a * area * nmax * g;
    }
    out
}

/// The tip `(x, y, θ)` of the curve with strains `(ν1, κ)(s)` from the clamp at the origin
/// (eq. 1: `x' = ν1 cos θ`, `y' = ν1 sin θ`, `θ' = κ`, ν2 = 0), by RK4 on 20 000 steps (its
/// error, O(h⁴), is far below a nanometre).
fn integrate(length: f64, strains: impl Fn(f64) -> (f64, f64)) -> [f64; 3] {
    let rhs = |s: f64, y: [f64; 3]| {
        let (nu1, kappa) = strains(s);
        [nu1 * y[2].cos(), nu1 * y[2].sin(), kappa]
    };
    let steps = 20_000;
    let h = length / steps as f64;
    let mut y = [0.0; 3];
    for i in 0..steps {
        let s = i as f64 * h;
        let add = |y: [f64; 3], k: [f64; 3], f: f64| core::array::from_fn(|c| y[c] + f * k[c]);
        let k1 = rhs(s, y);
        let k2 = rhs(s + 0.5 * h, add(y, k1, 0.5 * h));
        let k3 = rhs(s + 0.5 * h, add(y, k2, 0.5 * h));
        let k4 = rhs(s + h, add(y, k3, h));
        y = core::array::from_fn(|c| y[c] + h / 6.0 * (k1[c] + 2.0 * k2[c] + 2.0 * k3[c] + k4[c]));
    }
    y
}

/// The plant's tip (N elements) after holding `alpha` for 10 s (damped, Δt = 1e-4 s): settled.
fn settled_tip(arm: ArmParams, elements: usize, alpha: [f64; 12]) -> [f64; 2] {
    let config = PlantConfig {
        arm,
        elements,
        dt: 1e-4,
        damping: Damping::Uniform { rate: 6.0 },
        ..PlantConfig::default()
    };
    let mut rod = Rod::new(config).unwrap();
    rod.set_activations(alpha).unwrap();
    rod.advance(100_000).unwrap();
    rod.tip()
}

/// Hill off, constant activations held until the arm settles: the rest shape is eq. (1)
/// integrated from the clamp with the explicit strains of eq. (18),
/// `ν1 = 1 − Σ α_i n1_i/EA`, `ν2 = 0`, `κ = −Σ α_i m_i/EI`.
#[test]
fn activated_rest_shape_matches_the_matching_condition() {
    let mut arm = ArmParams::default();
    arm.muscles.hill.enabled = false;
    let y = integrate(arm.rest_length, |s| {
        let [top, bottom, transverse] = group_tensions(&arm, &REST_ALPHA, s);
        let r = arm.radius_at(s);
        let lever = 2.0 * r / 3.0;
        let ea = arm.youngs_modulus * PI * r * r;
        let ei = arm.youngs_modulus * PI * r.powi(4) / 4.0;
        let (n1, m) = (top + bottom - transverse, lever * (bottom - top));
        (1.0 - n1 / ea, -m / ei)
    });
    let tip = settled_tip(arm, 100, REST_ALPHA);
    let miss = (tip[0] - y[0]).hypot(tip[1] - y[1]);
    println!(
        "settled tip {tip:?} m, eq. (1)+(18) tip [{:.6}, {:.6}] m, miss {:.3e} m",
        y[0], y[1], miss
    );
    assert!(y[1] > 0.02, "the activation should bend the arm visibly");
    // Measured 2.7 µm: the discrete model's O(Δs²) strain-carrying and quadrature errors at
    // N = 100 over a 0.2 m arm; 10 µm is 4× that.
    assert!(miss < 1e-5, "tip {miss} m from the integrated rest shape");
}

/// The continuum matching condition (eq. 11) with Hill's force–length law at rest (Fv = 1):
/// at each s, `(ν1, κ)` solves
/// `EA(ν1 − 1) + T_t Fl(ν1 − φ_LM κ) + T_b Fl(ν1 + φ_LM κ) − T_TM Fl(1/ν1) = 0` and
/// `EI κ − φ_LM T_t Fl(ν1 − φ_LM κ) + φ_LM T_b Fl(ν1 + φ_LM κ) = 0`, with the group tensions
/// `T` of [`group_tensions`] and `Fl(ν) = exp(−½((ν − 1)/0.2)²)`; by Newton's method with a
/// central-difference Jacobian, to 1e-14.
fn hill_strains(arm: &ArmParams, alpha: &[f64; 12], s: f64) -> (f64, f64) {
    let [top, bottom, transverse] = group_tensions(arm, alpha, s);
    let r = arm.radius_at(s);
    let lever = 2.0 * r / 3.0;
    let ea = arm.youngs_modulus * PI * r * r;
    let ei = arm.youngs_modulus * PI * r.powi(4) / 4.0;
    let fl = |nu: f64| (-0.5 * ((nu - 1.0) / 0.2).powi(2)).exp();
    // Residuals scaled to strains.
    let residual = |x: [f64; 2]| {
        let (ft, fb) = (fl(x[0] - lever * x[1]), fl(x[0] + lever * x[1]));
        [
            (ea * (x[0] - 1.0) + top * ft + bottom * fb - transverse * fl(1.0 / x[0])) / ea,
            (ei * x[1] - lever * top * ft + lever * bottom * fb) / ea,
        ]
    };
    let mut x = [1.0, 0.0];
    for _ in 0..50 {
        let f = residual(x);
        if f[0].abs().max(f[1].abs()) < 1e-14 {
            break;
        }
        let h = [1e-7, 1e-5];
        let col = |c: usize| {
            let (mut up, mut down) = (x, x);
            up[c] += h[c];
            down[c] -= h[c];
            let (fu, fd) = (residual(up), residual(down));
            [
                (fu[0] - fd[0]) / (2.0 * h[c]),
                (fu[1] - fd[1]) / (2.0 * h[c]),
            ]
        };
        let (j0, j1) = (col(0), col(1));
        let det = j0[0] * j1[1] - j1[0] * j0[1];
        x[0] -= (f[0] * j1[1] - j1[0] * f[1]) / det;
        x[1] -= (j0[0] * f[1] - f[0] * j0[1]) / det;
    }
    (x[0], x[1])
}

/// Hill on, an independent check of the plant's muscles: held constant activations, the arm
/// settles to the continuum matching condition with Hill's law ([`hill_strains`]), integrated
/// by RK4 on a grid 200× finer than the plant's. The miss is the discretisation's: it falls
/// as Δs² from N = 50 to N = 100. Hill's law moves the tip by centimetres here, so a plant
/// that dropped or misplaced a factor would miss by far more.
#[test]
fn hill_on_rest_shape_matches_the_continuum_matching_condition() {
    let arm = ArmParams::default();
    let alpha = REST_ALPHA.map(|a| a * 1.5);
    let y = integrate(arm.rest_length, |s| hill_strains(&arm, &alpha, s));
    let y_off = integrate(arm.rest_length, |s| {
        let [top, bottom, transverse] = group_tensions(&arm, &alpha, s);
        let r = arm.radius_at(s);
        let ea = arm.youngs_modulus * PI * r * r;
        let ei = arm.youngs_modulus * PI * r.powi(4) / 4.0;
        let lever = 2.0 * r / 3.0;
        (
            1.0 - (top + bottom - transverse) / ea,
            -lever * (bottom - top) / ei,
        )
    });
    let misses = [50, 100].map(|n| {
        let tip = settled_tip(arm, n, alpha);
        (tip[0] - y[0]).hypot(tip[1] - y[1])
    });
    let hill_effect = (y[0] - y_off[0]).hypot(y[1] - y_off[1]);
    let order = (misses[0] / misses[1]).log2();
    println!(
        "continuum (Hill) tip [{:.6}, {:.6}] m; plant misses it by {:.3e} m (N = 50), {:.3e} m \
         (N = 100): order {order:.2}; Hill moves the continuum tip by {hill_effect:.3e} m",
        y[0], y[1], misses[0], misses[1]
    );
    assert!(hill_effect > 1e-2, "Hill's law should matter here");
    // Second order, as the strain carrying and midpoint quadrature are: a wrong Hill factor
    // would leave an error that does not fall with Δs.
    assert!((1.8..2.2).contains(&order), "order {order}");
    // Measured 11 µm at N = 100; 30 µm is 3× that and 1/800 of Hill's effect.
    assert!(
        misses[1] < 3e-5,
        "tip {} m from the continuum rest shape",
        misses[1]
    );
}

/// Too large a step: the plant stops with a blow-up error that names Δt, not NaNs.
#[test]
fn too_large_a_time_step_is_reported_as_a_blow_up() {
    let config = PlantConfig {
        dt: 2e-3,
        ..PlantConfig::default()
    };
    let mut rod = Rod::new(config).unwrap();
    let mut u = [0.0; 12];
    u[0] = 1.0;
    rod.set_activations(u).unwrap();
    let err = rod.advance(100_000).unwrap_err();
    let msg = err.to_string();
    println!("{msg}");
    assert!(matches!(err, plant::PlantError::BlowUp { .. }));
    assert!(msg.contains("time step") && msg.contains("too large"));
    assert!(rod.stable_dt() < 2e-3 && rod.stable_dt() > 1e-5);
}

/// A tip load presses the arm onto a disc below it: the disc stops the arm, and the penalty
/// contact keeps the overlap small: settled, `δ ≈ f/k` (a few µm here, asserted < 0.01 mm);
/// at the impact, while the arm swings onto the disc, below 0.1 mm.
#[test]
fn disc_contact_stops_the_arm_with_small_penetration() {
    let arm = ArmParams::default();
    let s = 0.15;
    let radius = 0.02;
    let gap = 0.002;
    let centre = [s, -(radius + arm.radius_at(s) + gap)];
    let run = |disc: Option<plant::Disc>| {
        let config = PlantConfig {
            dt: 5e-5,
            tip_force: [0.0, -0.01],
            disc,
            ..PlantConfig::default()
        };
        settle(config, 1.0)
    };
    let free = run(None);
    let held = run(Some(plant::Disc::new(centre, radius)));
    let disc = plant::Disc::new(centre, radius);
    let worst_now = held
        .state()
        .positions
        .iter()
        .enumerate()
        .map(|(i, &r)| disc.penetration(r, arm.radius_at((i + 1) as f64 * 0.002)).0)
        .fold(f64::MIN, f64::max);
    println!(
        "tip y: free {:.4} m, on the disc {:.4} m; max penetration {:.3e} m (now {:.3e} m)",
        free.tip()[1],
        held.tip()[1],
        held.max_penetration(),
        worst_now
    );
    assert!(
        free.tip()[1] < -0.05,
        "without the disc the load bends the arm far down"
    );
    assert!(
        held.tip()[1] > free.tip()[1] + 0.02,
        "the disc holds the arm up"
    );
    assert!(held.max_penetration() > 0.0, "the arm touched the disc");
    assert!(
        held.max_penetration() < 1e-4,
        "penetration {}",
        held.max_penetration()
    );
    assert!(worst_now < 1e-5, "settled penetration {worst_now}");
}
