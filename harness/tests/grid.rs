//! The controller on a grid coarser than the plant's (`controller_elements`,
//! `--controller-elements`): in process, in HIL and on the emulated board alike, settling near
//! its own design, and refused where it cannot run.

mod support;

use support::{assert_ok, flash_bytes, harness, out_dir, rows, run_in, scenario_file, summary};

const SHORT: &str = r#"name = "grid-short"
duration = 0.4
controller_elements = 20
redesign = "blocking"
[[phases]]
start = 0.0
reach = [0.10, 0.12]
[[phases]]
start = 0.2
reach = [0.00, 0.04]
"#;

#[test]
#[ignore = "slow: a full-length run (cargo xtask test runs it)"]
fn a_coarse_controller_runs_alike_in_process_and_in_hil() {
    let dir = out_dir("grid-modes");
    for nc in harness::grid::GRIDS {
        let text = SHORT.replace("= 20", &format!("= {nc}"));
        let scenario = scenario_file(&dir, &format!("nc{nc}.toml"), &text);
        let (a, b) = (dir.join(format!("ip{nc}")), dir.join(format!("hil{nc}")));
        let (sa, sb) = (
            run_in("in-process", &scenario, &a),
            run_in("hil", &scenario, &b),
        );
        assert_eq!(rows(&a), rows(&b), "NC = {nc}");
        assert_eq!(sa["phases"], sb["phases"], "NC = {nc}");
    }
    let scenario = scenario_file(&dir, "short.toml", SHORT);
    run_in("in-process", &scenario, &dir.join("in-process"));
    run_in("hil", &scenario, &dir.join("hil"));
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

/// The 4 s reach at NC = 20 settles near its own design, not on it (docs/PIL.md's grid table).
#[test]
#[ignore = "slow: a full-length run (cargo xtask test runs it)"]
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
    // Measured 1.51 mm: 15 mm is 10× above it; 0.3 mm, 5× below, is clear of the plant
    // grid's 0.135 mm ("near, not on").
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
    for d in ["a", "b"] {
        assert!(!dir.join(d).exists(), "a refused run wrote {d}");
    }
}

/// The board on a coarse grid: the firmware built for it answers as the host's f64 law does
/// up to single precision (each design made at once, as the host's are, so that the short
/// second phase runs on its own design in both); a firmware of another grid is refused at boot.
#[test]
#[ignore = "slow: QEMU (cargo xtask test runs it)"]
fn a_coarse_controller_runs_on_the_board() {
    let dir = out_dir("grid-pil");
    let scenario = scenario_file(&dir, "short.toml", SHORT);
    let pil = run_in("pil", &scenario, &dir.join("pil"));
    let hil = run_in("hil", &scenario, &dir.join("hil"));
    for p in 0..2 {
        let tip = |s: &serde_json::Value| {
            let t = &s["phases"][p]["final_tip"];
            [t[0].as_f64().unwrap(), t[1].as_f64().unwrap()]
        };
        let (a, b) = (tip(&pil), tip(&hil));
        let apart = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
        // Measured 6.9 and 11.4 µm (single against double precision on 20 elements).
        assert!(apart < 1e-4, "phase {p}: PIL and HIL tips {apart} m apart");
    }
    // Fewer elements, less work: the full reach's median step is 30,000 instructions on 20
    // elements and 84,700 on 100 (docs/PIL.md's grid table); 60,000 is 2× the former.
    let p50 = pil["instructions"]["p50"].as_u64().unwrap();
    assert!(p50 > 0 && p50 < 60_000, "{p50}");

    let plant_grid =
        harness::pil::firmware(None, harness::ELEMENTS, harness::pil::Features::NONE).unwrap();
    let out = harness(&[
        "run",
        "--quiet",
        "--mode",
        "pil",
        scenario.to_str().unwrap(),
        "--firmware",
        plant_grid.to_str().unwrap(),
        "--out",
        dir.join("wrong").to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("the firmware's controller has 100 elements, the scenario's 20"),
        "{err}"
    );
}

/// The firmware's default grid keeps the issue's budgets over full PIL runs: at most 84,000
/// instructions a step and a period, the anytime re-design's slices included (half a 1 ms
/// period at 168 MHz), 32 KiB of RAM and 64 KiB of flash. Measured (reach / grasp) 39,738 /
/// 39,035 instructions a step, 82,673 a period; 27,824 B of RAM (the reach); 45,680 B of
/// flash (44,728 B without the anytime re-design).
#[test]
#[ignore = "slow: QEMU (cargo xtask test runs it)"]
fn the_default_grid_keeps_the_budgets() {
    let dir = out_dir("grid-budget");
    let root = format!("{}/../scenarios", env!("CARGO_MANIFEST_DIR"));
    for scenario in ["reach.toml", "grasp.toml"] {
        let out = dir.join(scenario);
        let run = harness(&[
            "run",
            "--quiet",
            "--mode",
            "pil",
            &format!("{root}/{scenario}"),
            "--controller-elements",
            "25",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_ok(&run);
        let s = summary(&out);
        let max = s["instructions"]["max"].as_u64().unwrap();
        assert!(max <= 84_000, "{scenario}: a step took {max} instructions");
        let period = s["period_instructions"]["max"].as_u64().unwrap();
        assert!(
            period <= 84_000,
            "{scenario}: a period took {period} instructions"
        );
        let ram = s["ram_used_bytes"].as_u64().unwrap();
        assert!(ram <= 32 * 1024, "{scenario}: {ram} B of RAM");
        // The reach's second design is made anytime: in effect within 1 s of the switch
        // (measured 0.132 s, and its last, the final one, 0.528 s).
        let finished = s["designs_finished"].as_array().unwrap();
        assert!(
            finished.iter().all(|f| f == true),
            "{scenario}: {finished:?}"
        );
        for key in ["design_latency_s", "final_design_latency_s"] {
            let latencies = s[key].as_array().unwrap();
            assert!(
                latencies.iter().all(|l| l.as_f64().unwrap() <= 1.0),
                "{key}"
            );
        }
    }
    // The runs built it (the anytime re-design's, the default at this grid); this returns its
    // path. The plain one (every design at once) too.
    let anytime = harness::pil::Features {
        anytime: true,
        ..harness::pil::Features::NONE
    };
    for features in [anytime, harness::pil::Features::NONE] {
        let elf = harness::pil::firmware(None, 25, features).unwrap();
        let flash = flash_bytes(&std::fs::read(&elf).unwrap());
        println!("{}: {flash} B of flash", elf.display());
        assert!(flash <= 64 * 1024, "{flash} B of flash");
    }
}
