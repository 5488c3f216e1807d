//! The controller on a grid coarser than the plant's (`controller_elements`,
//! `--controller-elements`): in process and in HIL alike, settling near its own design, and
//! refused where it cannot run.

mod support;

use support::{assert_ok, harness, out_dir, rows, run_in, scenario_file, summary};

const SHORT: &str = r#"name = "grid-short"
duration = 0.4
controller_elements = 20
[[phases]]
start = 0.0
reach = [0.10, 0.12]
[[phases]]
start = 0.2
reach = [0.00, 0.04]
"#;

#[test]
fn a_coarse_controller_runs_alike_in_process_and_in_hil() {
    let dir = out_dir("grid-modes");
    let scenario = scenario_file(&dir, "short.toml", SHORT);
    let a = run_in("in-process", &scenario, &dir.join("in-process"));
    let b = run_in("hil", &scenario, &dir.join("hil"));
    assert_eq!(rows(&dir.join("in-process")), rows(&dir.join("hil")));
    assert_eq!(a["phases"], b["phases"]);
    // The scenario key is written back with the run's scenario.
    let written = std::fs::read_to_string(dir.join("hil/scenario.toml")).unwrap();
    assert!(written.contains("controller_elements = 20"), "{written}");
    // A coarser grid is a different controller: its answers differ from the plant-grid one's.
    let fine = scenario_file(
        &dir,
        "fine.toml",
        &SHORT.replace("controller_elements = 20\n", ""),
    );
    run_in("in-process", &fine, &dir.join("fine"));
    assert_ne!(rows(&dir.join("fine")), rows(&dir.join("in-process")));
}

/// The 4 s reach at NC = 20 settles near its own design, not on it (README's grid table).
#[test]
fn a_coarse_controller_settles_near_its_design() {
    let dir = out_dir("grid-reach");
    let out = harness(&[
        "run",
        "--quiet",
        "--mode",
        "in-process",
        "--controller-elements",
        "20",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_ok(&out);
    let s = summary(&dir);
    let p = &s["phases"][0];
    let to_design = p["final_to_design_distance"].as_f64().unwrap();
    // Measured 1.51 mm (0.135 mm on the plant's grid): between 0.3 and 15 mm says "near,
    // not on" within 10× either way.
    assert!((3e-4..1.5e-2).contains(&to_design), "{to_design}");
    // The design on 20 elements still reaches the first target.
    assert!(p["design_tip_distance"].as_f64().unwrap() < 1e-6);
}

#[test]
fn grids_that_cannot_run_are_refused() {
    let dir = out_dir("grid-bad");
    let bad = scenario_file(&dir, "bad.toml", &SHORT.replace("= 20", "= 30"));
    let out = harness(&[
        "run",
        bad.to_str().unwrap(),
        "--out",
        dir.join("a").to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("`controller_elements` = 30 must be one of")
    );
    let out = harness(&[
        "run",
        "--controller-elements",
        "7",
        "--out",
        dir.join("b").to_str().unwrap(),
    ]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("--controller-elements must be one of"));
    let out = harness(&[
        "run",
        "--mode",
        "pil",
        "--controller-elements",
        "20",
        "--out",
        dir.join("c").to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("PIL runs the firmware's grid"));
    for d in ["a", "b", "c"] {
        assert!(!dir.join(d).exists(), "a refused run wrote {d}");
    }
}
