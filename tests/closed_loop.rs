//! The controller in closed loop with the plant, in process (Proposition 4.2 and the design's
//! exactness as a discrete equilibrium).

use controller::ArmParams;
use controller::design::{self, DesignSettings, Grasp, Reach, Task};
use controller::law::{Controller, LawSettings};
use controller::model::Model;
use controller::qp::QpStatus;
use harness::setup::Setup;
use harness::{ELEMENTS, state};
use plant::{PlantConfig, Rod, RodState};

/// Plant steps per control step (docs/MODEL.md §4: a 1 ms control period at Δt = 1e-5 s).
const HOLD: u64 = 100;

fn arm(hill: bool) -> ArmParams {
    let mut a = ArmParams::default();
    a.muscles.hill.enabled = hill;
    a
}

/// Runs `seconds` of closed loop of the controller (design and law) for the arm `law_arm` on
/// the plant `arm`, from the straight arm or from the design; returns the largest |u − α|
/// seen, the final tip and the design's tip.
fn run(
    arm: ArmParams,
    law_arm: ArmParams,
    seconds: f64,
    start_at_design: bool,
) -> (f64, [f64; 2], [f64; 2]) {
    let model = Model::<f64, ELEMENTS>::new(&law_arm).unwrap();
    let d = design::design(
        &model,
        Task::reach([0.10, 0.12]),
        &DesignSettings::default(),
    );
    let mut law = Controller::<f64, ELEMENTS>::new(&law_arm, LawSettings::default()).unwrap();
    law.set_target(&d.strains).unwrap();
    let mut rod = Rod::new(PlantConfig {
        arm,
        ..PlantConfig::default()
    })
    .unwrap();
    if start_at_design {
        rod.set_state(RodState {
            positions: d.shape.positions.to_vec(),
            velocities: vec![[0.0; 2]; ELEMENTS],
            thetas: d.shape.thetas.to_vec(),
            omegas: vec![0.0; ELEMENTS],
        })
        .unwrap();
    }
    let mut worst = 0.0f64;
    let periods = (seconds * 1e3).round() as u64;
    for _ in 0..periods {
        let measured = state::measure::<ELEMENTS>(rod.state()).unwrap();
        let act = law.step(&measured);
        assert_eq!(act.status, QpStatus::Converged);
        assert!(act.activations.iter().all(|u| (0.0..=1.0).contains(u)));
        let dev = act
            .activations
            .iter()
            .zip(&d.alpha)
            .map(|(u, a)| (u - a).abs())
            .fold(0.0, f64::max);
        worst = worst.max(dev);
        rod.set_activations(act.activations).unwrap();
        rod.advance(HOLD).unwrap();
    }
    (worst, rod.tip(), d.evaluation.tip)
}

/// Proposition 4.2: with Hill off, e ≡ 0 along the closed loop, so u(t) ≡ α from the straight
/// arm on; the arm settles on the design (docs/MODEL.md §5: within 2 mm by about 1.1 s, within
/// 1 mm at 2 s).
#[test]
fn hill_off_closed_loop_holds_u_at_alpha() {
    let (worst, tip, design_tip) = run(arm(false), arm(false), 2.0, false);
    let miss = (tip[0] - design_tip[0]).hypot(tip[1] - design_tip[1]);
    println!(
        "max |u − α| over 2 s: {worst:.2e}; tip {tip:?}, design {design_tip:?}, miss {miss:.2e} m"
    );
    // Measured 3.0e-15: e ≡ 0 exactly, so only the QP's round-off moves u; 3e-14 is 10× that.
    assert!(worst <= 3e-14, "u left α by {worst}");
    // Measured 0.14 mm: the damped transient still settling at 2 s; 1 mm is 7× that.
    assert!(miss < 1e-3, "tip {miss} m from the design after 2 s");
}

/// The design is an exact equilibrium of the discrete closed loop, Hill on: started on it, the
/// arm stays (tip within 1e-14 m after 0.5 s) and the law keeps returning α.
#[test]
fn hill_on_design_is_an_equilibrium_of_the_closed_loop() {
    let (worst, tip, design_tip) = run(arm(true), arm(true), 0.5, true);
    let miss = (tip[0] - design_tip[0]).hypot(tip[1] - design_tip[1]);
    println!("max |u − α| over 0.5 s: {worst:.2e}; tip moved {miss:.2e} m");
    // Measured 1.9e-12 and 8.9e-16 m: round-off of the plant's step accumulated over 5e4
    // steps, fed back through the law; 2e-11 and 1e-14 m are about 10× those.
    assert!(worst <= 2e-11, "u left α by {worst}");
    assert!(miss < 1e-14, "tip drifted {miss} m");
}

/// A board's controller cuts its muscle profiles at 4 widths, the plant at 6: started on the
/// board's design, the plant's arm settles a few micrometres away from it, and the law stays
/// near α.
#[test]
fn the_board_s_cut_profiles_move_its_equilibrium_by_micrometres() {
    let plant = arm(true);
    let (worst, tip, design_tip) = run(plant, plant.for_board(), 1.0, true);
    let miss = (tip[0] - design_tip[0]).hypot(tip[1] - design_tip[1]);
    println!(
        "max |u − α| over 1 s: {worst:.2e}; tip moved {:.2} µm",
        miss * 1e6
    );
    // Measured 3.1e-5 and 4.7 µm (the tails beyond 4 widths hold 6e-5 of each profile's
    // integral); the bounds are 10× those.
    assert!(worst <= 3e-4, "u left α by {worst}");
    assert!(miss < 5e-5, "tip moved {miss} m");
}

/// The experiments as the board runs them (`Controller<f32, 100>` of the board's model on the
/// plant's state rounded to single precision, re-designed for each phase with the host's
/// settings): the QP's work per
/// step stays well inside the law's caps, so the caps never change a trajectory; and every
/// step converges.
#[test]
#[ignore = "slow: a full-length run (cargo xtask test runs it)"]
fn the_board_s_experiments_stay_inside_the_qp_caps() {
    use harness::scenario::Scenario;
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
    let caps = LawSettings::<f32>::default().qp;
    for scenario in [
        Scenario::reach(),
        Scenario::load(&root.join("grasp.toml")).unwrap(),
    ] {
        let setup = Setup::of(&scenario);
        let mut rod = Rod::new(setup.plant.clone()).unwrap();
        let mut law = Box::new(
            Controller::<f32, ELEMENTS>::new(
                &setup.controller.arm.for_board(),
                LawSettings::default(),
            )
            .unwrap(),
        );
        let mut workspace = Box::new(design::DesignWorkspace::EMPTY);
        let mut single = Box::new(controller::model::ArmState::ZERO);
        let (mut phase, mut factorizations, mut iterations) = (None, 0, 0);
        for _ in 0..setup.clock.periods {
            let p = setup.schedule.phase_at(rod.time());
            if phase != Some(p) {
                let task = match setup.schedule.task(p) {
                    Task::Reach(Reach { target }) => Task::reach(target.map(|v| v as f32)),
                    Task::Grasp(Grasp { centre, radius }) => {
                        Task::grasp(centre.map(|v| v as f32), radius as f32)
                    }
                };
                law.redesign(task, &DesignSettings::default(), &mut workspace);
                phase = Some(p);
            }
            let measured = state::measure::<ELEMENTS>(rod.state()).unwrap();
            state::to_single(&measured, &mut single);
            let act = law.step(&single);
            assert_eq!(act.status, QpStatus::Converged, "at t = {}", rod.time());
            factorizations = factorizations.max(act.factorizations);
            iterations = iterations.max(act.iterations);
            rod.set_activations(act.activations.map(f64::from)).unwrap();
            rod.advance(setup.clock.hold).unwrap();
        }
        println!(
            "{}: at most {factorizations} factorisations and {iterations} iterations a step \
             (caps {} and {})",
            scenario.name, caps.max_factorizations, caps.max_iterations
        );
        assert!(factorizations < caps.max_factorizations && iterations < caps.max_iterations);
        // Measured 4 and 3 factorisations and no iteration: the warm-started polish finishes
        // every step (before its multiplier test matched the solve's scaled one, two reach
        // steps fell back to 4 and 8 accelerated iterations).
        assert_eq!(iterations, 0, "{}", scenario.name);
    }
}
