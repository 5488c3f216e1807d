//! Sensing and the estimator (docs/MODEL.md §7).
//!
//! - **The estimator on the plant's readings:** the plant's rod held in a designed shape, read
//!   by the plant-side sensors ([`harness::sensing`]) on the plant's grid, fitted by the
//!   controller's estimator on its grid, and compared with the plant's own strains
//!   (`plant::Rod::strains`): three independent computations of one shape.
//! - **The closed loop through `harness run`:** the first reach phase on noisy markers, the
//!   same stream over HIL as in process, and a reading that stays bad.

use controller::ArmParams;
use controller::design::{matching, shooting};
use controller::estimate::shape::{self, Strains};
use controller::estimate::{Estimator, Health};
use controller::law::Controller;
use controller::model::{Activations, Model};
use harness::scenario::Scenario;
use harness::sensing::SensorModel;
use harness::setup::{Sensing, Setup};
use plant::{PlantConfig, Rod, RodState};
use std::sync::Mutex;

mod support;

use support::{assert_ok, bundled_with, harness, out_dir, rows, scenario_file, summary};

static SERIAL: Mutex<()> = Mutex::new(());

const N: usize = 100;
const ALPHA: Activations<f64> = [0.1, 0.7, 0.2, 0.0, 0.0, 0.3, 0.0, 0.4, 0.5, 0.0, 0.2, 0.6];

/// The plant's rod at rest in the shape the design of `ALPHA` settles to, and the design.
fn held_rod() -> (Rod, controller::model::Strains<f64, N>) {
    let model = Model::<f64, N>::new(&ArmParams::default()).unwrap();
    let mut w = controller::model::Strains::rest();
    assert!(matching::solve(&model, &ALPHA, &mut w).all_converged());
    let state = shooting::rest_state(&model, &w);
    let mut rod = Rod::new(PlantConfig::default()).unwrap();
    rod.set_state(RodState {
        positions: state.positions.to_vec(),
        velocities: vec![[0.0; 2]; N],
        thetas: state.thetas.to_vec(),
        omegas: vec![0.0; N],
    })
    .unwrap();
    (rod, w)
}

/// The estimate after `periods` control periods of `sensing` (a `[sensing]` table's body) on
/// the held rod, its design the estimator's (as a phase's is) and its activations the ones
/// the estimator is told: the largest errors of its curvature (m⁻¹, over the Voronoi points)
/// and of its nodes (m) against the plant's.
fn fitted(sensing: &str, periods: u64) -> (f64, f64) {
    let text = format!(
        "name = \"e\"\nduration = 1.0\n[sensing]\n{sensing}\n[[phases]]\nstart = 0.0\nreach = [0.10, 0.12]\n"
    );
    let scenario = Scenario::parse(&text).unwrap();
    let setup = Setup::of(&scenario);
    let Sensing::Sensors(sensors, settings) = setup.controller.sensing else {
        panic!("a sensors' scenario");
    };
    let model = Model::<f64, N>::new(&setup.controller.arm).unwrap();
    let mut estimator = Box::new(Estimator::<f64, N>::EMPTY);
    estimator.init(&model, Some(&sensors), settings).unwrap();
    let (rod, design) = held_rod();
    estimator.set_design(&model, &design);
    let mut reader = SensorModel::new(&setup.sensing, &setup.plant.arm, scenario.control_period)
        .expect("sensors");
    let mut law =
        Box::new(Controller::<f64, N>::new(&setup.controller.arm, setup.controller.law).unwrap());
    for k in 0..periods {
        let reading = reader.read(k, rod.state());
        assert_ne!(estimator.update(&model, &reading), Health::Lost);
        // The activations that hold the rod, as the law's answer would be, and the law's
        // Hill factors at the estimate.
        law.step(estimator.estimate());
        estimator.actuated(&model, &ALPHA, law.muscle_couples());
    }
    let mut estimated = Strains::<f64, N>::ZERO;
    shape::strains_of(&model, estimator.estimate(), &mut estimated);
    let (_, kappa) = rod.strains();
    let curvature = (0..N)
        .map(|j| (estimated.kappa[j] - kappa[j]).abs())
        .fold(0.0, f64::max);
    let position = (0..N)
        .map(|j| {
            let (a, b) = (estimator.estimate().positions[j], rod.state().positions[j]);
            (a[0] - b[0]).hypot(a[1] - b[1])
        })
        .fold(0.0, f64::max);
    println!(
        "{}: curvature {curvature:.3e} m⁻¹, nodes {position:.3e} m",
        sensing.replace('\n', "; ")
    );
    (curvature, position)
}

/// Exact readings of a shape the estimator's design holds, for 2 s: the first frame is fitted
/// on the stretch the activations hold on the straight arm, and the tracks average that frame
/// out, each frame weighed with the shapes' error (0.3 mm for a marker), the model's motion
/// holding the shape between frames. Measured 2.7e-10 m and 7.1e-7 m⁻¹ (with a rate that
/// only decays, 1.8e-8 m and 1.1e-5 m⁻¹); the bounds are 10× that.
#[test]
fn exact_markers_give_the_plants_shape() {
    let (curvature, position) = fitted("model = \"markers\"", 2000);
    assert!(position < 3e-9, "{position:e} m");
    assert!(curvature < 7e-6, "{curvature:e} m⁻¹");
}

/// Measured 6.5e-12 m and 9.1e-9 m⁻¹ (2.3e-11 m and 1.3e-8 m⁻¹ with a rate that only
/// decays); the bounds are 10× that.
#[test]
fn exact_strain_sensors_give_the_plants_shape() {
    let (curvature, position) = fitted("model = \"strain\"", 2000);
    assert!(position < 7e-11, "{position:e} m");
    assert!(curvature < 1e-7, "{curvature:e} m⁻¹");
}

/// 1 s of the still rod, 120 frames of σ = 0.15 mm: measured 0.70 mm at the worst node and
/// 0.29 m⁻¹ (seed 3; with a rate that only decays 0.39 mm and 0.52 m⁻¹, and seeds 1, 2, 4
/// and 5 0.18–2.4 mm and 0.32–1.4 m⁻¹). The bounds are 2.9× and 10×.
#[test]
fn noisy_markers_give_the_plants_shape_within_their_noise() {
    let (curvature, position) = fitted(
        "model = \"markers\"\nposition_noise = 1.5e-4\nseed = 3",
        1000,
    );
    assert!(position < 2e-3, "{position:e} m");
    assert!(curvature < 3.0, "{curvature:e} m⁻¹");
}

/// 1 s, 120 frames of σ = 0.5 m⁻¹: measured 1.8 mm and 0.54 m⁻¹ (seed 3: the curvature
/// carries the noise into the nodes; with a rate that only decays 2.0 mm and 1.4 m⁻¹);
/// bounds 2.2× and 9.3×.
#[test]
fn noisy_strain_sensors_give_the_plants_shape_within_their_noise() {
    let (curvature, position) = fitted("model = \"strain\"\ncurvature_noise = 0.5\nseed = 3", 1000);
    assert!(position < 4e-3, "{position:e} m");
    assert!(curvature < 5.0, "{curvature:e} m⁻¹");
}

/// The first reach phase with `[sensing]` `sensing` for `duration` s.
fn first_phase(duration: f64, sensing: &str) -> String {
    format!(
        "name = \"sensing\"\nduration = {duration}\n[sensing]\n{sensing}\n[[phases]]\nstart = 0.0\nreach = [0.10, 0.12]\n"
    )
}

/// Runs `text` in `mode`; the output folder and the process's output.
fn run(name: &str, text: &str, mode: &str) -> (std::path::PathBuf, std::process::Output) {
    let dir = out_dir(name);
    let file = scenario_file(&dir, "scenario.toml", text);
    let out_folder = dir.join("out");
    let out = harness(&[
        "run",
        file.to_str().unwrap(),
        "--mode",
        mode,
        "--quiet",
        "--deadline-ms",
        "1000",
        "--out",
        out_folder.to_str().unwrap(),
    ]);
    (out_folder, out)
}

/// The first reach phase for 2 s on `sensing` with seeds 1–3: the tip's distance to its
/// design at the end, m, each seed's run checked for its frames.
fn first_reach(name: &str, sensing: &str) -> Vec<f64> {
    (1..=3)
        .map(|seed| {
            let text = first_phase(2.0, &format!("{sensing}\nseed = {seed}"));
            let (out, output) = run(&format!("{name}-{seed}"), &text, "in-process");
            assert_ok(&output);
            let s = summary(&out);
            let counts = &s["sensing"];
            // 120 Hz for 2 s, a frame at t = 0 among them, none refused or lost.
            assert_eq!(counts["frames"], 240);
            assert_eq!(counts["rejected_frames"], 0);
            assert_eq!(counts["missed_frames"], 0);
            let to_design = s["phases"][0]["final_to_design_distance"].as_f64().unwrap();
            println!(
                "{name}, seed {seed}: tip {:.3} mm from the design",
                to_design * 1e3
            );
            to_design
        })
        .collect()
}

/// Ten markers at 120 Hz, σ = 0.15 mm: the tip ends the 2 s phase within the aim of
/// 0.5 mm from its design (its floor is 2 mm). Measured 0.17, 0.12 and 0.06 mm (seeds 1–3;
/// with a rate that only decays, 0.51, 0.01 and 0.12 mm).
#[test]
fn noisy_markers_reach_the_first_target() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let ends = first_reach("markers", "model = \"markers\"\nposition_noise = 1.5e-4");
    assert!(ends.iter().all(|&d| d < 0.5e-3), "{ends:?}");
}

/// Ten strain sensors over the arm at 120 Hz, σ = 0.5 m⁻¹: within 1 mm, half the 2 mm
/// floor. Measured 0.22, 0.02 and 0.02 mm (seeds 1–3; with a rate that only decays, 1.67,
/// 0.08 and 0.98 mm).
#[test]
fn noisy_strain_sensors_reach_the_first_target() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let ends = first_reach("strain", "model = \"strain\"\ncurvature_noise = 0.5");
    assert!(ends.iter().all(|&d| d < 1e-3), "{ends:?}");
}

/// The paper's grasp on ten markers at 120 Hz (σ = 0.15 mm, seed 1) holds the disc on both
/// grids: its arm touches the disc without sinking into it, and the distal arm ends near its
/// design. Measured: penetrations 2.59 µm (the plant's grid) and 14.5 µm (25 elements), the
/// distal arm 0.32 and 0.40 mm from its design; the bounds are 3–4× the penetrations and
/// 2.5–3× the distances.
#[test]
fn the_grasp_on_markers_holds_the_disc() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    for (elements, deepest) in [(100, 1e-5), (25, 5e-5)] {
        let keys = format!(
            "controller_elements = {elements}\n[sensing]\nmodel = \"markers\"\n\
             position_noise = 1.5e-4\nseed = 1\n"
        );
        let text = bundled_with("grasp.toml", &keys);
        let (out, output) = run(&format!("grasp-{elements}"), &text, "in-process");
        assert_ok(&output);
        let s = summary(&out);
        let penetration = s["max_penetration"].as_f64().unwrap();
        let distal = s["distal_to_design_max"].as_f64().unwrap();
        println!(
            "{elements} elements: penetration {:.2} µm, distal arm {:.3} mm from its design",
            penetration * 1e6,
            distal * 1e3
        );
        assert!(
            penetration > 0.0 && penetration < deepest,
            "{elements}: {penetration:e} m"
        );
        assert!(distal < 1e-3, "{elements}: {distal:e} m");
    }
}

/// The readings are drawn on the plant's side: a HIL run sees the stream an in-process run
/// does, and writes the same trajectory, bit for bit.
#[test]
fn markers_over_hil_equal_in_process() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let text = first_phase(
        0.3,
        "model = \"markers\"\nposition_noise = 1.5e-4\ndropout = 0.1\nseed = 5",
    );
    let (a, output) = run("stream-in-process", &text, "in-process");
    assert_ok(&output);
    let (b, output) = run("stream-hil", &text, "hil");
    assert_ok(&output);
    let read = |d: &std::path::Path| std::fs::read(d.join("timeseries.csv")).unwrap();
    assert_eq!(read(&a), read(&b));
    assert_eq!(summary(&a)["sensing"], summary(&b)["sensing"]);
}

/// Every marker hidden from 0.1 s on: the estimate predicts for the timeout, then is lost;
/// the run ends with the error, the muscles relaxed, and its data up to then written.
#[test]
fn a_reading_that_stays_bad_ends_the_run_relaxed() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let text = first_phase(
        0.5,
        "model = \"markers\"\nocclusion = [0.1, 1.0]\ntimeout = 0.05",
    );
    let (out, output) = run("lost", &text, "in-process");
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("lost its estimate"), "{stderr}");
    let table = rows(&out);
    let last = table.last().unwrap();
    let t: f64 = last[0].parse().unwrap();
    // The last frame is taken at or before 0.1 s; lost past 0.05 s later.
    assert!((0.14..0.17).contains(&t), "ended at {t} s");
    // The lost answer is not a row: the plant took zero activations instead (`run::relax`,
    // as for a deadline miss with `--on-miss stop`).
    assert!(stderr.contains("safe (zero)"), "{stderr}");
}

/// PIL's board reads the state or a reading, and does not fit an exact state onto the shapes:
/// `full` sensing with `estimate` is refused up front, and nothing is written. (The board's
/// estimator on markers: `tests/pil.rs`.)
#[test]
fn pil_refuses_the_shapes_fit_of_an_exact_state() {
    let (out, output) = run("pil", &first_phase(0.1, "estimate = true"), "pil");
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("--mode pil"), "{stderr}");
    assert!(!out.exists());
}

/// Strain sensors that read the stretch are refused in PIL before the board is started: its
/// firmware has no stretch shapes to fit them onto.
#[test]
fn pil_refuses_strain_sensors_that_read_the_stretch() {
    let sensing = "model = \"strain\"\nstretch = true\nstretch_noise = 1e-3";
    let (out, output) = run("pil-stretch", &first_phase(0.1, sensing), "pil");
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("stretch shapes"), "{stderr}");
    assert!(!out.exists());
}

/// The exact state fitted onto the estimator's shapes (`full` with `estimate`) leaves the
/// paper's reach where the state itself does, at each phase's end: what the shapes alone cost
/// (docs/SENSING.md's table). On the plant's grid within 0.05 mm (measured 0.001 and 0.006 mm;
/// 8× the larger); on the board's 25 elements within the 0.2 mm (measured 0.106 and
/// 0.141 mm, 1.4× the larger: the mouth's saturated design at that grid moves 0.6–2.3 mm for
/// a few tenths of a per cent of stretch, docs/SENSING.md).
#[test]
fn the_shapes_fit_of_an_exact_state_keeps_the_reach() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let cases: [(usize, &[f64]); 2] = [(100, &[5e-5, 5e-5]), (25, &[2e-4, 2e-4])];
    for (elements, bounds) in cases {
        let tips = |estimate: bool| {
            let keys =
                format!("controller_elements = {elements}\n[sensing]\nestimate = {estimate}\n");
            let text = bundled_with("reach.toml", &keys);
            let (out, output) = run(
                &format!("shapes-{elements}-{estimate}"),
                &text,
                "in-process",
            );
            assert_ok(&output);
            let s = summary(&out);
            let phases = s["phases"].as_array().unwrap().clone();
            phases
                .iter()
                .map(|p| {
                    let tip = &p["final_tip"];
                    [tip[0].as_f64().unwrap(), tip[1].as_f64().unwrap()]
                })
                .collect::<Vec<_>>()
        };
        let (state, shapes) = (tips(false), tips(true));
        for (p, ((a, b), &bound)) in state.iter().zip(&shapes).zip(bounds).enumerate() {
            let gap = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
            println!("{elements} elements, phase {}: {:.3} mm", p + 1, gap * 1e3);
            assert!(
                gap < bound,
                "{elements} elements, phase {}: {gap:e} m",
                p + 1
            );
        }
    }
}
