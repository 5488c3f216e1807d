//! Integral action (docs/MODEL.md §8) through `harness run`: off it is the paper's law, on it
//! leaves the matched reach where it was and brings a mismatched arm's tip to its target.

use std::path::PathBuf;

mod support;

use support::{assert_ok, bundled_with, harness, out_dir, scenario_file, summary};

/// The paper's reach with `extra` (top-level keys and tables) before its phases; the tips at
/// the phases' ends (m) and the summary's `integral`.
fn reach(name: &str, extra: &str, mode: &str) -> (Vec<[f64; 2]>, serde_json::Value) {
    reach_with(name, extra, &["--mode", mode])
}

/// [`reach`] with `harness run`'s options `options`.
fn reach_with(name: &str, extra: &str, options: &[&str]) -> (Vec<[f64; 2]>, serde_json::Value) {
    let s = run_with("reach.toml", name, extra, options);
    let tips = s["phases"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| [0, 1].map(|i| p["final_tip"][i].as_f64().unwrap()))
        .collect();
    (tips, s["integral"].clone())
}

/// The summary of `scenarios/<file>` with `extra` (top-level keys and tables) added, run
/// with `harness run`'s options `options` in the test folder `name`.
fn run_with(file: &str, name: &str, extra: &str, options: &[&str]) -> serde_json::Value {
    let dir = out_dir(name);
    let text = bundled_with(file, &format!("{extra}\n"));
    let scenario = scenario_file(&dir, "scenario.toml", &text);
    let out: PathBuf = dir.join("out");
    let mut args = vec!["run", scenario.to_str().unwrap(), "--quiet"];
    args.extend_from_slice(options);
    args.extend_from_slice(&["--out", out.to_str().unwrap()]);
    let output = harness(&args);
    assert_ok(&output);
    summary(&out)
}

fn gap(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// On the model's own arm the observer sees only what the time discretisation misses: the
/// reach ends each phase where the paper's law does (the issue asks 0.2 mm; measured 1.13 and
/// 1.20 µm, so 3 µm), the summary reporting the observer.
#[test]
fn on_the_models_arm_the_reach_ends_where_it_did() {
    let (off, none) = reach("integral-off", "", "in-process");
    let (on, integral) = reach("integral-on", "[integral]\nenabled = true", "in-process");
    assert!(none.is_null(), "{none}");
    for (p, (a, b)) in off.iter().zip(&on).enumerate() {
        let g = gap(*a, *b);
        println!("phase {}: {:.2} µm", p + 1, g * 1e6);
        assert!(g < 3e-6, "phase {}: {g:e} m", p + 1);
    }
    assert_eq!(integral["resets"], 0);
    // Measured 1.9e-3 (N or N·m): the discretisation's, far below the muscles' forces.
    assert!(integral["largest"].as_f64().unwrap() < 2e-2, "{integral}");
}

const SOFTER: &str =
    "[plant]\nyoungs_modulus = 0.8\nshear_modulus = 0.8\n[integral]\nenabled = true";

/// A plant 20 % softer than the model: the first target ends 40.5 mm off without integral
/// action (docs/SWEEPS.md) and 0.028 mm off with it, so 0.3 mm (the floor is 2 mm).
#[test]
fn a_softer_arm_reaches_the_first_target() {
    let (tips, _) = reach("integral-softer", SOFTER, "in-process");
    let g = gap(tips[0], [0.10, 0.12]);
    println!("first target: {:.3} mm", g * 1e3);
    assert!(g < 3e-4, "{g:e} m");
}

/// The same on the board's default grid of 25 elements, where the model's force at the
/// measured state is far from the plant's (its chords): 40.7 mm off without integral action,
/// 1.26 mm with it; the bound is the floor, 2 mm.
#[test]
fn a_softer_arm_reaches_the_first_target_on_the_boards_grid() {
    let options = ["--mode", "in-process", "--controller-elements", "25"];
    let (tips, _) = reach_with("integral-softer-25", SOFTER, &options);
    let g = gap(tips[0], [0.10, 0.12]);
    println!("first target at 25 elements: {:.3} mm", g * 1e3);
    assert!(g < 2e-3, "{g:e} m");
}

/// Runs the scenario `text` with `options`, which must fail; the standard error and the
/// output folder asked for.
fn failing(name: &str, text: &str, options: &[&str]) -> (String, PathBuf) {
    let dir = out_dir(name);
    let scenario = scenario_file(&dir, "scenario.toml", text);
    let out = dir.join("out");
    let mut args = vec!["run", scenario.to_str().unwrap()];
    args.extend_from_slice(options);
    args.extend_from_slice(&["--out", out.to_str().unwrap()]);
    let output = harness(&args);
    assert!(!output.status.success());
    (String::from_utf8_lossy(&output.stderr).into_owned(), out)
}

/// [`failing`], refused up front: nothing written.
fn refused(name: &str, text: &str, options: &[&str]) -> String {
    let (stderr, out) = failing(name, text, options);
    assert!(!out.exists());
    stderr
}

/// A firmware built without the integral action refuses a set-up that asks for it, one without
/// the trim a set-up with the tip's trim, and the run ends with the board's reason.
#[test]
#[ignore = "slow: QEMU (cargo xtask test runs it)"]
fn a_firmware_without_the_integral_action_refuses_it() {
    let plain = harness::pil::firmware(None, 25, harness::pil::Features::NONE).unwrap();
    let text = "name = \"i\"\nduration = 0.1\ncontroller_elements = 25\n[integral]\n\
                enabled = true\n[[phases]]\nstart = 0.0\nreach = [0.10, 0.12]\n";
    let options = [
        "--mode",
        "pil",
        "--firmware",
        plain.to_str().unwrap(),
        "--quiet",
    ];
    // The board refuses it at its set-up, once the run has started.
    let (stderr, _) = failing("integral-pil-plain", text, &options);
    assert!(
        stderr.contains("integral action asked of a firmware without it"),
        "{stderr}"
    );
    // The `integral` firmware without the `trim` feature refuses the tip's trim.
    let features = harness::pil::Features {
        integral: true,
        anytime: true,
        ..harness::pil::Features::NONE
    };
    let integral = harness::pil::firmware(None, 25, features).unwrap();
    let trim = text.replace("enabled = true\n", "enabled = true\ntip_gain = 12.0\n");
    let options = [
        &options[..2],
        &["--firmware", integral.to_str().unwrap(), "--quiet"],
    ]
    .concat();
    let (stderr, _) = failing("trim-pil-integral", &trim, &options);
    assert!(
        stderr.contains("the tip's trim asked of a firmware without it"),
        "{stderr}"
    );
}

/// Ten markers at σ = 0.15 mm, seed 1.
const MARKERS: &str = "[sensing]\nmodel = \"markers\"\nposition_noise = 1.5e-4\nseed = 1\n";

/// On markers the estimator learns the arm's stiffness and strength scales (docs/MODEL.md
/// §8.2) and the law scales its answers by their ratio: a plant 20 % softer or 20 % weaker
/// reaches the first target (the floor on markers is 3 mm; without integral action
/// 35.9 and 31.6 mm off, measured 0.43 and 0.28 mm with it, so 1.5 mm), and the learnt ratio of
/// strength to stiffness is the plant's, 1/0.8 and 0.8 (measured 0.32 % and 0.76 % off at the
/// run's end; 2 %).
#[test]
fn on_markers_a_softer_or_a_weaker_arm_reaches_the_first_target() {
    let plants = [
        ("softer", "youngs_modulus = 0.8\nshear_modulus = 0.8", 1.25),
        (
            "weaker",
            "longitudinal_strength = 0.8\ntransverse_strength = 0.8",
            0.8,
        ),
    ];
    for (name, plant, ratio) in plants {
        let extra = format!("{MARKERS}[plant]\n{plant}\n[integral]\nenabled = true");
        let (tips, integral) = reach(&format!("integral-markers-{name}"), &extra, "in-process");
        let g = gap(tips[0], [0.10, 0.12]);
        let scales = &integral["scales"];
        let learnt = scales["strength"].as_f64().unwrap() / scales["stiffness"].as_f64().unwrap();
        println!("{name}: first target {:.3} mm, ratio {learnt:.4}", g * 1e3);
        assert!(g < 1.5e-3, "{name}: {g:e} m");
        assert!((learnt / ratio - 1.0).abs() < 0.02, "{name}: {scales}");
        assert_eq!(integral["resets"], 0, "{name}");
    }
}

/// On markers the disc's contact force is no scale, yet the scales the approach teaches make
/// the grasp of a plant 20 % softer end nearer its design (seed 1: the distal arm measured
/// 3.08 mm from it with integral action, 10.26 mm without; the bound asks at least half of
/// that gap closed).
#[test]
fn on_markers_a_softer_arm_grasps_nearer_its_design() {
    let plant = "[plant]\nyoungs_modulus = 0.8\nshear_modulus = 0.8\n";
    let distal = |name: &str, integral: &str| {
        let extra = format!("{MARKERS}{plant}{integral}");
        let s = run_with("grasp.toml", name, &extra, &["--mode", "in-process"]);
        s["phases"][0]["distal_to_design_max"].as_f64().unwrap()
    };
    let with = distal("grasp-markers-integral", "[integral]\nenabled = true\n");
    let without = distal("grasp-markers", "");
    println!(
        "distal arm to design: {:.2} mm, {:.2} without",
        with * 1e3,
        without * 1e3
    );
    assert!(with < 0.5 * without, "{with:e} m against {without:e} m");
}

/// The exact state fitted through the shapes has neither the momentum the observer needs nor
/// the tracks the scales are learnt from, and sensors without the model's motion have no
/// prediction to correct: both refused up front, naming the table.
#[test]
fn the_integral_action_without_a_state_or_the_models_motion_is_refused() {
    let phases = "[[phases]]\nstart = 0.0\nreach = [0.10, 0.12]\n";
    let integral = "[integral]\nenabled = true\n";
    let cases = [
        ("estimate = true", "does not run on `[sensing] estimate`"),
        (
            "model = \"markers\"\nmotion = false",
            "needs `[sensing] motion = true`",
        ),
    ];
    for (k, (sensing, says)) in cases.into_iter().enumerate() {
        let text =
            format!("name = \"i\"\nduration = 0.1\n[sensing]\n{sensing}\n{integral}{phases}");
        let stderr = refused(
            &format!("integral-refused-{k}"),
            &text,
            &["--mode", "in-process"],
        );
        assert!(stderr.contains(says), "{stderr}");
    }
}

/// The tip's trim (docs/MODEL.md §8.3) on the model's own arm ends no phase farther from its
/// target than the paper's law does (measured 0.06 against 0.13 mm at the first target, and
/// the mouth, out of reach at the table's strength, 30.72 mm for both; 0.02 mm allowed), the
/// mouth within its design's 30.69 mm plus the 1 mm.
#[test]
fn on_the_models_arm_the_trim_ends_no_farther_than_the_paper_law() {
    let targets = [[0.10, 0.12], [0.0, 0.04]];
    let (off, _) = reach("trim-off", "", "in-process");
    let trimmed = "[integral]\nenabled = true\ntip_gain = 12.0";
    let (on, integral) = reach("trim-on", trimmed, "in-process");
    for (p, ((a, b), t)) in off.iter().zip(&on).zip(targets).enumerate() {
        let (paper, trim) = (gap(*a, t), gap(*b, t));
        println!(
            "phase {}: {:.3} mm, the paper's law {:.3} mm",
            p + 1,
            trim * 1e3,
            paper * 1e3
        );
        assert!(
            trim < paper + 2e-5,
            "phase {}: {trim:e} against {paper:e} m",
            p + 1
        );
    }
    let mouth = gap(on[1], targets[1]);
    assert!(mouth < 0.03069 + 1e-3, "{mouth:e} m");
    let trim = integral["trim"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&trim), "{integral}");
}

/// A plant whose Hill's law is 20 % wider than the model's cannot take the mouth's designed
/// shape at reach-paper.toml's strength, yet a design for its own width reaches the mouth: the
/// observer alone ends it 5.44 mm off at 25 elements, the trim 0.17 mm (bound 1.7 mm, 10×),
/// the first target 0.04 mm (bound 0.4 mm).
#[test]
fn the_trim_brings_a_wider_hill_laws_tip_to_the_mouth() {
    let extra = "[plant]\nhill_width = 1.2\n[integral]\nenabled = true\ntip_gain = 12.0";
    let options = ["--mode", "in-process", "--controller-elements", "25"];
    let s = run_with("reach-paper.toml", "trim-hill", extra, &options);
    let tip = |p: usize| [0, 1].map(|i| s["phases"][p]["final_tip"][i].as_f64().unwrap());
    let (first, mouth) = (gap(tip(0), [0.10, 0.12]), gap(tip(1), [0.0, 0.04]));
    println!("first {:.3} mm, mouth {:.3} mm", first * 1e3, mouth * 1e3);
    assert!(first < 4e-4, "{first:e} m");
    assert!(mouth < 1.7e-3, "{mouth:e} m");
    let trim = s["integral"]["trim"].as_f64().unwrap();
    assert!(trim > 0.0 && trim <= 1.0, "{}", s["integral"]);
}

/// The trim runs on the arm's state: sensors refuse it, and so does a board that re-designs at
/// once (its moves run in the anytime re-design's background), up front, saying so.
#[test]
fn the_trim_on_sensors_or_on_a_blocking_board_is_refused() {
    let phases = "[[phases]]\nstart = 0.0\nreach = [0.10, 0.12]\n";
    let integral = "[integral]\nenabled = true\ntip_gain = 12.0\n";
    let markers =
        format!("name = \"t\"\nduration = 0.1\n[sensing]\nmodel = \"markers\"\n{integral}{phases}");
    let stderr = refused("trim-refused-markers", &markers, &["--mode", "in-process"]);
    assert!(
        stderr.contains("the tip's trim runs on the arm's state"),
        "{stderr}"
    );
    // The plant's grid re-designs at once by default.
    let state = format!("name = \"t\"\nduration = 0.1\n{integral}{phases}");
    let stderr = refused("trim-refused-pil", &state, &["--mode", "pil"]);
    assert!(
        stderr.contains("`redesign = \"blocking\"` has none"),
        "{stderr}"
    );
}

/// The trim runs in the controller's brain, the same in process and in the controller node:
/// over HIL the reach with it writes the in-process run's time series, bit for bit, and the
/// same `integral` summary.
#[test]
fn the_trim_over_hil_equals_in_process() {
    let extra = "controller_elements = 25\n[plant]\nhill_width = 1.2\n\
                 [integral]\nenabled = true\ntip_gain = 12.0\n";
    let dir = out_dir("trim-modes");
    let scenario = scenario_file(
        &dir,
        "scenario.toml",
        &bundled_with("reach-paper.toml", extra),
    );
    let run = |mode: &str| {
        let out = dir.join(mode);
        let output = harness(&[
            "run",
            scenario.to_str().unwrap(),
            "--quiet",
            "--mode",
            mode,
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_ok(&output);
        (
            std::fs::read(out.join("timeseries.csv")).unwrap(),
            summary(&out),
        )
    };
    let (a, sa) = run("in-process");
    let (b, sb) = run("hil");
    assert!(a == b, "the time series differ");
    assert_eq!(sa["integral"], sb["integral"]);
    assert!(
        sa["integral"]["trim"].as_f64().unwrap() > 0.0,
        "{}",
        sa["integral"]
    );
}
