//! Processor in the loop end to end: `harness run --mode pil`, the firmware
//! (`Controller<f32, 100>`) on QEMU's mps2-an386 behind the bridge, against the f64 HIL run of
//! the same scenario; and its faults (the emulator killed or stopped, the firmware
//! hard-faulting).
//!
//! Needs `qemu-system-arm` and the `thumbv7em-none-eabihf` target (`cargo xtask setup`); the
//! firmware is built by the run itself. The runs are serialised: each keeps both cores busy
//! (the emulator and the plant).

mod support;

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::Mutex;
use std::time::Duration;

use harness::figures::PERIOD_CYCLES_168MHZ as PERIOD_CYCLES;
use serde_json::Value;

use support::{
    Load, alive, assert_ok, bundled_with, flash_bytes, harness, out_dir, rows, run_in,
    scenario_file, signal, spawn_run, summary, wait_for,
};

static SERIAL: Mutex<()> = Mutex::new(());

/// 0.2 s of the reach, the second target from 0.1 s: two on-board re-designs, 200 steps.
const SHORT: &str = "name = \"pil-short\"\nduration = 0.2\nhill = true\n\
                     [[phases]]\nstart = 0.0\nreach = [0.10, 0.12]\n\
                     [[phases]]\nstart = 0.1\nreach = [0.00, 0.04]\n";

fn bundled(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../scenarios")
        .join(name)
}

fn tip(phase: &Value, key: &str) -> [f64; 2] {
    let v = &phase[key];
    [v[0].as_f64().unwrap(), v[1].as_f64().unwrap()]
}

fn distance(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

fn phases(s: &Value) -> &Vec<Value> {
    s["phases"].as_array().unwrap()
}

/// Per phase: the PIL tip's distance from the HIL tip, and from its own design's tip, m.
fn tip_gaps(pil: &Value, hil: &Value) -> Vec<(f64, f64)> {
    phases(pil)
        .iter()
        .zip(phases(hil))
        .map(|(p, h)| {
            let to_hil = distance(tip(p, "final_tip"), tip(h, "final_tip"));
            (to_hil, p["final_to_design_distance"].as_f64().unwrap())
        })
        .collect()
}

/// The instruction counts of the time series' last column.
fn instructions(dir: &Path) -> Vec<u64> {
    rows(dir)
        .iter()
        .map(|r| r.last().unwrap().parse().unwrap())
        .collect()
}

/// Two PIL runs of the short reach, the second beside two CPU-bound processes (as many as this
/// machine has cores), write the same time series, instruction counts included;
/// the counts are those of a control step (and the summary's distribution is theirs); the tip
/// follows the f64 HIL run's; the board reports its re-designs and memory.
#[test]
#[ignore = "slow: QEMU (cargo xtask test runs it)"]
fn a_short_pil_run_is_deterministic_and_tracks_hil() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let dir = out_dir("pil-short");
    let scenario = scenario_file(&dir, "short.toml", SHORT);
    let (a, b, hil) = (dir.join("a"), dir.join("b"), dir.join("hil"));
    let pil = run_in("pil", &scenario, &a);
    {
        let _load = Load::start(2);
        run_in("pil", &scenario, &b);
    }
    let h = run_in("hil", &scenario, &hil);
    let csv = |d: &Path| std::fs::read(d.join("timeseries.csv")).unwrap();
    assert!(csv(&a) == csv(&b), "two PIL runs differ");
    let header = std::fs::read_to_string(a.join("timeseries.csv")).unwrap();
    assert!(header.lines().next().unwrap().ends_with(",instructions"));
    assert!(a.join("instructions.png").is_file());

    let counts = instructions(&a);
    assert_eq!(counts.len(), 200);
    // A step is the Gram matrix, the forces and the QP: at least tens of thousands of
    // instructions, and (today) less than a 168 MHz period's worth more than once.
    assert!(counts.iter().all(|&n| n > 50_000 && n < 2 * PERIOD_CYCLES));
    assert_eq!(pil["mode"], "pil");
    let stats = &pil["instructions"];
    let (p50, p99, max) = (
        stats["p50"].as_u64().unwrap(),
        stats["p99"].as_u64().unwrap(),
        stats["max"].as_u64().unwrap(),
    );
    assert!(p50 <= p99 && p99 <= max);
    assert_eq!(max, *counts.iter().max().unwrap());
    let redesigns = pil["redesign_instructions"].as_array().unwrap();
    assert_eq!(redesigns.len(), 2);
    assert!(redesigns.iter().all(|r| r.as_u64().unwrap() > 1_000_000));
    let stack = pil["stack_high_water_bytes"].as_u64().unwrap();
    let ram = pil["ram_used_bytes"].as_u64().unwrap();
    assert!(
        stack > 1024 && ram > stack && ram <= 128 * 1024,
        "{stack} B, {ram} B"
    );

    // Measured 11.0 µm and 6.7 µm apart after 0.1 s of fast motion each (the tip moves tens
    // of mm; single precision and the board's cut profiles against the host's model): the
    // bound is 11× the worse, inside the 1 mm the full runs must meet.
    let gaps = tip_gaps(&pil, &h);
    for (p, (to_hil, _)) in gaps.iter().enumerate() {
        println!("phase {}: PIL tip {:.3} µm from HIL", p + 1, to_hil * 1e6);
    }
    for (p, (to_hil, _)) in gaps.iter().enumerate() {
        assert!(*to_hil < 1.2e-4, "phase {}: {to_hil:e} m from HIL", p + 1);
    }
}

/// The full reach in PIL: at the end of each phase the tip is within 1 mm of the HIL run's
/// and within 2 mm of its own (on-board) design's tip, and the error decays as in HIL.
#[test]
#[ignore = "slow: QEMU (cargo xtask test runs it)"]
fn the_pil_reach_settles_with_hil() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let dir = out_dir("pil-reach");
    let scenario = bundled("reach.toml");
    let pil = run_in("pil", &scenario, &dir.join("pil"));
    let hil = run_in("hil", &scenario, &dir.join("hil"));
    for (p, ((to_hil, to_design), (pp, hp))) in tip_gaps(&pil, &hil)
        .into_iter()
        .zip(phases(&pil).iter().zip(phases(&hil)))
        .enumerate()
    {
        let (rp, rh) = (
            pp["error_ratio_end"].as_f64().unwrap(),
            hp["error_ratio_end"].as_f64().unwrap(),
        );
        println!(
            "phase {}: PIL tip {:.1} µm from HIL, {:.1} µm from its design; error ratio PIL \
             {rp:.2e}, HIL {rh:.2e}",
            p + 1,
            to_hil * 1e6,
            to_design * 1e6
        );
        // Measured 8.1 µm and 18.1 µm (the board's model and precision against the host's; the
        // second target's designs differ, as it is out of reach): 1 mm is the requirement,
        // 0.2 mm 11× the worst.
        assert!(to_hil < 2e-4, "phase {}: {to_hil:e} m from HIL", p + 1);
        // Measured 143 µm and 26 µm (HIL's 135 and 31): 2 mm required, 1.35 mm 9.5× the worst.
        assert!(
            to_design < 1.35e-3,
            "phase {}: {to_design:e} m from design",
            p + 1
        );
        // Measured 2.44e-3 and 1.86e-3 against HIL's 4.5e-4 and 1.6e-4: the floor of the
        // board's model error (its profiles cut at 4 widths, the plant's and the host's at 6);
        // 1e-2 is 4× the larger.
        assert!(rp < 1e-2, "phase {}: ratio {rp:e} (HIL {rh:e})", p + 1);
    }
    assert_step_floor(&pil, "reach");
}

/// The real-time floor at the plant's grid: over a full PIL run (N = 100, Hill on) no control
/// step takes more than 84,000 instructions, half a 1 ms period at 168 MHz. Measured 80,690
/// (reach) and 80,340 (grasp). Nor does any period, an anytime re-design's slice included.
fn assert_step_floor(pil: &Value, scenario: &str) {
    let max = pil["instructions"]["max"].as_u64().unwrap();
    assert!(
        max <= STEP_FLOOR,
        "{scenario}: a step took {max} instructions, above the floor of {STEP_FLOOR}"
    );
    let period = pil["period_instructions"]["max"].as_u64().unwrap();
    assert!(
        max <= period && period <= STEP_FLOOR,
        "{scenario}: a period took {period} instructions (its step {max})"
    );
}

/// Half a 1 ms control period at 168 MHz, in instructions (one a cycle at best).
const STEP_FLOOR: u64 = 84_000;

/// The grasp in PIL: the arm wraps the disc as in HIL, without penetrating it.
#[test]
#[ignore = "slow: QEMU (cargo xtask test runs it)"]
fn the_pil_grasp_wraps_the_disc_with_hil() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let dir = out_dir("pil-grasp");
    let scenario = bundled("grasp.toml");
    let pil = run_in("pil", &scenario, &dir.join("pil"));
    let hil = run_in("hil", &scenario, &dir.join("hil"));
    let (to_hil, to_design) = tip_gaps(&pil, &hil)[0];
    let penetration = pil["max_penetration"].as_f64().unwrap();
    let distal = pil["distal_to_design_max"].as_f64().unwrap();
    let ratio = phases(&pil)[0]["error_ratio_end"].as_f64().unwrap();
    println!(
        "PIL tip {:.2} µm from HIL, {:.2} µm from its design; penetration {:.2} µm; distal \
         {:.2} µm; error ratio {ratio:.2e}",
        to_hil * 1e6,
        to_design * 1e6,
        penetration * 1e6,
        distal * 1e6
    );
    // Measured 1.1 µm, 2.1 µm, 2.09 µm (as HIL), 2.1 µm and 1.7e-3 (the floor of the board's
    // model error, its profiles cut at 4 widths, the plant's and the host's at 6; HIL's is
    // 2.2e-6). The bounds are 4–10× those, the penetration's 5× (the HIL grasp test's bound).
    assert!(to_hil < 4e-6 && to_design < 2e-5);
    assert!(penetration < 1e-5);
    assert!(distal < 2e-5);
    assert!(ratio < 1e-2);
    assert_step_floor(&pil, "grasp");
}

/// 1 s of the reach on the firmware's default grid, the second target from 0.1 s: its design
/// made anytime on the board.
const ANYTIME: &str = "name = \"pil-anytime\"\nduration = 1.0\nhill = true\n\
                       controller_elements = 25\n\
                       [[phases]]\nstart = 0.0\nreach = [0.10, 0.12]\n\
                       [[phases]]\nstart = 0.1\nreach = [0.00, 0.04]\n";

/// The anytime re-design, twice (the second beside two CPU-bound processes): the same time
/// series, counts and latencies, as the slices are counted in instructions, never in wall
/// time; no period above its budget, the slices filling the periods while it runs; its first
/// design in effect after its first start, its last after all four; a run that ends before
/// the board has its last phase's design fails clearly; a firmware without it refuses a set-up
/// that asks for it.
#[test]
#[ignore = "slow: QEMU (cargo xtask test runs it)"]
fn an_anytime_redesign_keeps_the_loop_running_deterministically() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let dir = out_dir("pil-anytime");
    let scenario = scenario_file(&dir, "anytime.toml", ANYTIME);
    let pil = run_in("pil", &scenario, &dir.join("a"));
    {
        let _load = Load::start(2);
        let again = run_in("pil", &scenario, &dir.join("b"));
        assert_eq!(again["design_latency_s"], pil["design_latency_s"]);
        assert_eq!(again["redesign_instructions"], pil["redesign_instructions"]);
    }
    let csv = |d: &str| std::fs::read(dir.join(d).join("timeseries.csv")).unwrap();
    assert!(csv("a") == csv("b"), "two anytime PIL runs differ");
    assert_step_floor(&pil, "anytime");
    // While it runs, its slices fill each period to the budget less what closing the period
    // takes (the 2,000 instructions kept back).
    let period = pil["period_instructions"]["max"].as_u64().unwrap();
    assert!(period > STEP_FLOOR - 2_000, "{period}");
    let latency = |key: &str| -> Vec<f64> {
        let v = pil[key].as_array().unwrap();
        v.iter().map(|l| l.as_f64().unwrap()).collect()
    };
    let (first, last) = (
        latency("design_latency_s"),
        latency("final_design_latency_s"),
    );
    println!("designs in effect after {first:?} s, the last after {last:?} s");
    // The first phase's is made before the loop starts; the second's first start measured
    // in effect after 0.139 s, its last after 0.534 s (the floor is 1 s, the aim 0.2 s).
    assert_eq!((first[0], last[0]), (0.0, 0.0));
    assert!(first[1] > 0.0 && first[1] < last[1] && last[1] <= 1.0);
    assert_eq!(pil["designs_finished"], serde_json::json!([true, true]));
    // A run that ends before the board has a design for its last phase: a clear error, the
    // time series kept.
    let short = ANYTIME.replace("duration = 1.0", "duration = 0.15");
    let scenario_short = scenario_file(&dir, "short.toml", &short);
    let err = failing_pil(&scenario_short, &dir.join("short"), &[]);
    assert!(
        err.contains("phase 2: its anytime re-design was not in effect by the run's end"),
        "{err}"
    );
    assert!(dir.join("short/timeseries.csv").is_file());
    let plain = harness::pil::firmware(None, 25, harness::pil::Features::NONE).unwrap();
    let options = ["--firmware", plain.to_str().unwrap()];
    let err = failing_pil(&scenario, &dir.join("plain"), &options);
    assert!(
        err.contains("anytime re-designs asked of a firmware without them"),
        "{err}"
    );
}

/// A phase switch while the last phase's re-design runs ends that one after its start under
/// way (its phase keeps its best start, reported unfinished), and the new phase's starts at
/// once. Measured: the third phase's first and final designs in effect after 0.160 and
/// 0.409 s; with the stale re-design run to its end (measured with the model built in `f64`),
/// 0.51 and 0.845 s. The bounds sit between.
#[test]
#[ignore = "slow: QEMU (cargo xtask test runs it)"]
fn a_phase_switch_ends_the_running_redesign() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let dir = out_dir("pil-stale");
    let text = ANYTIME.replace("duration = 1.0", "duration = 1.6")
        + "[[phases]]\nstart = 0.45\nreach = [0.00, 0.05]\n";
    let scenario = scenario_file(&dir, "stale.toml", &text);
    let pil = run_in("pil", &scenario, &dir.join("pil"));
    println!(
        "designs in effect after {} s, the last after {} s, finished {}",
        pil["design_latency_s"], pil["final_design_latency_s"], pil["designs_finished"]
    );
    assert_eq!(
        pil["designs_finished"],
        serde_json::json!([true, false, true])
    );
    let first = pil["design_latency_s"][2].as_f64().unwrap();
    let last = pil["final_design_latency_s"][2].as_f64().unwrap();
    assert!(
        first <= 0.3 && last <= 0.65,
        "the third phase's designs after {first}, {last} s"
    );
    assert_step_floor(&pil, "stale");
}

/// A PIL run of `scenario` into `out`, with `options`, that must fail: its standard error.
fn failing_pil(scenario: &Path, out: &Path, options: &[&str]) -> String {
    let (scenario, out) = (scenario.to_str().unwrap(), out.to_str().unwrap());
    let args = [
        &["run", "--quiet", "--mode", "pil", scenario, "--out", out][..],
        options,
    ];
    let run = harness(&args.concat());
    assert!(!run.status.success());
    String::from_utf8_lossy(&run.stderr).into_owned()
}

/// `name` (a bundled scenario) with `extra` among its top-level keys, in PIL and in HIL under
/// `dir`: both summaries, after checking each phase's end tip of PIL within `bound` (m) of
/// HIL's.
fn pil_beside_hil(dir: &Path, name: &str, extra: &str, bound: f64) -> (Value, Value) {
    let scenario = scenario_file(dir, name, &bundled_with(name, extra));
    let pil = run_in("pil", &scenario, &dir.join(format!("pil-{name}")));
    let hil = run_in("hil", &scenario, &dir.join(format!("hil-{name}")));
    for (p, (to_hil, to_design)) in tip_gaps(&pil, &hil).into_iter().enumerate() {
        println!(
            "{name} phase {}: PIL tip {:.1} µm from HIL, {:.1} µm from its design",
            p + 1,
            to_hil * 1e6,
            to_design * 1e6
        );
        assert!(
            to_hil < bound,
            "{name} phase {}: {to_hil:e} m from HIL",
            p + 1
        );
    }
    (pil, hil)
}

/// The paper's reach and the grasp with ten markers at 120 Hz (σ = 0.15 mm, seed 1) on the
/// firmware's default grid (25 elements): the board's estimator (f32, the board's muscle
/// profiles) reads the same frames as the host's (f64) and the tips end each phase with HIL's;
/// the summary gives the estimator's part of the steps. The second phase is re-designed
/// anytime (the default at this grid): the step and every period keep their budget (at most
/// 84,000 instructions) and the design is in effect within 1 s of the switch; the RAM and
/// flash do not keep theirs (golden bounds; docs/SENSING.md says what they need).
#[test]
#[ignore = "slow: QEMU (cargo xtask test runs it)"]
fn with_markers_pil_tracks_hil() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let dir = out_dir("pil-markers");
    let sensing = "controller_elements = 25\n[sensing]\nmodel = \"markers\"\n\
                   position_noise = 1.5e-4\nseed = 1\n";
    for name in ["reach.toml", "grasp.toml"] {
        // Measured 17.6 µm and 13.7 µm (the reach, its mouth re-designed anytime on the board
        // and at once in HIL), 3.8 µm (the grasp): 1 mm is the requirement, 0.15 mm 8.5× the
        // worst.
        let (pil, hil) = pil_beside_hil(&dir, name, sensing, 1.5e-4);
        // Both estimators took every frame (4 s and 3 s at 120 Hz), but the board may end with
        // the last one's fit still under way: a re-design's adoption restarts the fit it
        // interrupts (`Estimator::set_design`), and the board adopts its anytime design some
        // periods after HIL's, which may shift the fits after it by one frame.
        let (board, host) = (&pil["sensing"], &hil["sensing"]);
        for key in [
            "model",
            "missed_frames",
            "rejected_frames",
            "rejected_values",
        ] {
            assert_eq!(board[key], host[key], "{name}: {key}");
        }
        assert_eq!(host["skipped_frames"], 0, "{name}");
        assert_eq!(board["skipped_frames"], 0, "{name}");
        let fitted = [&board["frames"], &host["frames"]].map(|v| v.as_i64().unwrap());
        assert!(
            (0..=1).contains(&(fitted[1] - fitted[0])),
            "{name}: {fitted:?}"
        );
        let (steps, estimator) = (&pil["instructions"], &pil["estimator_instructions"]);
        println!("{name}: steps {steps}, the estimator's part {estimator}");
        let part = estimator["max"].as_u64().unwrap();
        assert!(part > 0 && part < steps["max"].as_u64().unwrap(), "{name}");
        // Measured 80,008 (reach) and 73,532 (grasp), the estimator's part at most 45,183
        // (the firmware's basis has the curvature's 7 shapes alone).
        assert_step_floor(&pil, name);
        assert_designs_in_time(&pil, name);
        // Measured 33,044 B (the reach; 29,212 B the grasp, which re-designs at its set-up
        // only): 276 B over 32 KiB, the anytime re-design's arrays and stack beside the
        // estimator's. A golden bound, 3.8 % above.
        let ram = pil["ram_used_bytes"].as_u64().unwrap();
        println!("{name}: {ram} B of RAM");
        assert!(ram <= 34_300, "{name}: {ram} B of RAM");
    }
    // Measured 82,676 B, against 45,680 B without the estimator: over the 64 KiB budget
    // (docs/SENSING.md says what it needs). The bound is a golden value, 2.0 % above that
    // figure, so that the estimator's flash does not grow unseen.
    let flash = flash_at_the_default_grid(harness::pil::Features {
        estimator: true,
        integral: false,
        anytime: true,
        trim: false,
    });
    assert!(flash <= 84_300, "{flash} B of flash");
}

/// The new phases' designs (all but the first, made before the loop) in effect within 1 s of
/// their switch, the floor.
fn assert_designs_in_time(pil: &Value, scenario: &str) {
    let latency = &pil["design_latency_s"];
    println!("{scenario}: designs in effect after {latency} s");
    let late = latency
        .as_array()
        .unwrap()
        .iter()
        .any(|l| l.as_f64().unwrap() > 1.0);
    assert!(!late, "{scenario}: designs in effect after {latency} s");
}

/// The paper's reach and the grasp on a plant 20 % softer than the model, with integral action,
/// on the firmware's default grid (25 elements), the second phase re-designed anytime: the
/// board's observer and cancellation (f32) end each phase with HIL's (f64), the step, its
/// observer included, and every period keep their budget, and the new design is in effect
/// within 1 s of the switch, within 32 KiB of RAM and 64 KiB of flash.
#[test]
#[ignore = "slow: QEMU (cargo xtask test runs it)"]
fn with_integral_action_pil_tracks_hil_on_a_softer_arm() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let dir = out_dir("pil-integral");
    let extra = "controller_elements = 25\n[plant]\nyoungs_modulus = 0.8\nshear_modulus = 0.8\n\
                 [integral]\nenabled = true\n";
    for name in ["reach.toml", "grasp.toml"] {
        // Measured 0.4 and 84.5 µm (the reach: its second design in effect 0.38 s after the
        // switch on the board, at once in HIL), 3.1 µm (the grasp); the issue asks 1 mm,
        // 0.5 mm is 5.9× the worst (the anytime design's moments move the mouth by tens of
        // µm).
        let (pil, _) = pil_beside_hil(&dir, name, extra, 5e-4);
        assert_eq!(pil["integral"]["resets"], 0, "{name}");
        let largest = pil["integral"]["largest"].as_f64().unwrap();
        println!(
            "{name}: steps {}, the observer's largest {largest:e}",
            pil["instructions"]
        );
        assert!(largest > 0.0, "{name}: the board's observer ran");
        // Measured 73,943 (reach) and 75,618 (grasp) instructions a step, 82,678 a period
        // with the re-design's slice.
        assert_step_floor(&pil, name);
        // The anytime re-design's second design: measured in effect after 0.378 s, its final
        // one after 1.52 s, within the 2 s phase (the step leaves the re-design 10–21 k
        // instructions a period); the floor is 1 s.
        let latency = &pil["design_latency_s"];
        println!("{name}: designs in effect after {latency} s");
        assert!(
            latency
                .as_array()
                .unwrap()
                .iter()
                .all(|l| l.as_f64().unwrap() <= 1.0)
        );
        // Measured 31,564 B (the reach; 26,148 B the grasp, which does not re-design in the
        // loop; the anytime re-design reads the law's model in place, and its work arrays
        // are 5.3 KB and its stack under the step's): the budget, 3.8 % above.
        let ram = pil["ram_used_bytes"].as_u64().unwrap();
        println!("{name}: {ram} B of RAM");
        assert!(ram <= 32 * 1024, "{name}: {ram} B of RAM");
    }
    // The budget: measured 51,472 B, against 45,680 B without the integral action (64,412 B
    // before the firmware was linked with LTO, 71,380 B before the set-up in single
    // precision and the QP's solve out of line).
    let flash = flash_at_the_default_grid(harness::pil::Features {
        estimator: false,
        integral: true,
        anytime: true,
        trim: false,
    });
    assert!(flash <= 64 * 1024, "{flash} B of flash");
}

/// The paper's reach and the grasp on a plant 20 % softer than the model, with integral action
/// and the tip's trim, on the firmware's default grid: the board makes the trim's moves in the
/// time its steps leave (its `trim` firmware), and the phases end with HIL's, whose moves take
/// effect `trim::PERIODS` periods after their state. The step, every period, the RAM, the
/// flash and the design's latency keep their budgets.
#[test]
#[ignore = "slow: QEMU (cargo xtask test runs it)"]
fn with_the_trim_pil_tracks_hil_on_a_softer_arm() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let dir = out_dir("pil-trim");
    let extra = "controller_elements = 25\n[plant]\nyoungs_modulus = 0.8\nshear_modulus = 0.8\n\
                 [integral]\nenabled = true\ntip_gain = 12.0\n";
    for name in ["reach.toml", "grasp.toml"] {
        // Measured 6.5 µm and 47.0 µm (the reach: the board's moves every 14 periods,
        // HIL's every 10, and its mouth re-designed anytime), 3.1 µm (the grasp, which does
        // not trim); the issue asks 1 mm, 0.3 mm is 6.4× the worst.
        let (pil, hil) = pil_beside_hil(&dir, name, extra, 3e-4);
        assert_step_floor(&pil, name);
        assert_designs_in_time(&pil, name);
        let latency = &pil["integral"]["trim_latency_s"];
        println!(
            "{name}: steps {}, trim latency {latency} s (HIL {})",
            pil["instructions"], hil["integral"]["trim_latency_s"]
        );
        let ram = pil["ram_used_bytes"].as_u64().unwrap();
        println!("{name}: {ram} B of RAM");
        // Measured 31,996 B (the reach; the grasp 26,580 B): the budget, 2.4 % above.
        assert!(ram <= 32 * 1024, "{name}: {ram} B of RAM");
        if name == "reach.toml" {
            // Measured 0.014 and 0.014 s: a move takes the 10–21 k instructions a step leaves
            // over 14 periods. 0.05 s is about 3× that, and a twentieth of a settling time.
            let latency: Vec<f64> = serde_json::from_value(latency.clone()).unwrap();
            assert!(latency.iter().all(|&l| l > 0.0 && l <= 0.05), "{latency:?}");
            // The first target: measured 0.19 mm on the board, against 1.26 mm with the
            // observer alone; 0.5 mm (the aim) shows the trim acted.
            let first = pil["phases"][0]["final_tip_distance"].as_f64().unwrap();
            assert!(first < 5e-4, "{first:e} m");
        }
    }
    // The budget: measured 54,520 B, the `integral` firmware's 51,472 B and the trim's moves
    // (its rest strains, a Levenberg–Marquardt step, the board's schedule; 67,620 B before
    // the firmware was linked with LTO).
    let flash = flash_at_the_default_grid(harness::pil::Features {
        integral: true,
        anytime: true,
        trim: true,
        ..harness::pil::Features::NONE
    });
    assert!(flash <= 64 * 1024, "{flash} B of flash");
}

/// The paper's reach and the grasp on a plant 20 % softer than the model, through markers
/// (σ = 0.15 mm, seed 1), with integral action, on the firmware's default grid: the board's
/// estimator learns the arm's scales (f32) as HIL's does (f64), the law scales its answers by
/// them, and the phases end together. The step, the estimator included, and every period, the
/// anytime re-design's slices included, keep their budget of 84,000 instructions, and the new
/// design is in effect within 1 s; the RAM and flash do not keep their 32 and 64 KiB (golden
/// bounds, so that they do not grow unseen; docs/PIL.md says what they need).
#[test]
#[ignore = "slow: QEMU (cargo xtask test runs it)"]
fn with_markers_and_integral_action_pil_tracks_hil_on_a_softer_arm() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let dir = out_dir("pil-markers-integral");
    let extra = "controller_elements = 25\n[plant]\nyoungs_modulus = 0.8\nshear_modulus = 0.8\n\
                 [sensing]\nmodel = \"markers\"\nposition_noise = 1.5e-4\nseed = 1\n\
                 [integral]\nenabled = true\n";
    for name in ["reach.toml", "grasp.toml"] {
        // Measured 8.1 and 953 µm (the reach: its mouth re-designed anytime on the board, at
        // once in HIL, and the scales learnt on the way), 79.2 µm (the grasp). Over seeds 1–5
        // the mouth ends 0.73–1.27 mm from HIL (seed 4 over the 1 mm; with the firmware's
        // basis of 16 shapes 0.41–0.73 mm), and 26 µm with `redesign = "blocking"`: its best
        // start takes effect 1.75 s into the phase, and a hand-over one period earlier or later
        // moves its end by up to 0.5 mm (docs/PIL.md). The bound is the 1 mm, 1.05×
        // the measured.
        let (pil, hil) = pil_beside_hil(&dir, name, extra, 1e-3);
        let ratio = |s: &serde_json::Value| {
            let scales = &s["integral"]["scales"];
            scales["strength"].as_f64().unwrap() / scales["stiffness"].as_f64().unwrap()
        };
        let (board, host) = (ratio(&pil), ratio(&hil));
        let steps = &pil["instructions"];
        let ram = pil["ram_used_bytes"].as_u64().unwrap();
        println!("{name}: ratio {board:.4} (HIL {host:.4}), steps {steps}, {ram} B of RAM");
        // The board learnt what HIL learnt (the plant's is 1.25): measured 1.1e-2 apart at
        // most (the reach, 1.2513 against 1.2404; the grasp, 1.2333 against 1.2324; the reach
        // 2.0e-2 apart before the firmware was linked with LTO). The
        // scales are learnt along the way, and the way depends on when the board's anytime
        // design of the mouth takes effect (at once in HIL): with the design's step factored
        // out for the tip's trim its re-design took 57k fewer instructions, its final design
        // 3 periods later, and the reach's ratio went from 1.2467 to 1.2580 (1.2605 with the
        // board's trim in its code, one period later). 3e-2 is 1.5×.
        assert!(
            (board - host).abs() < 3e-2,
            "{name}: {board} against {host}"
        );
        // The budget, half the 1 ms period at 168 MHz, for every step and period (measured
        // 80,463 and 76,208; one period of the reach's mouth phase, a frame's fit finishing
        // while the law's QP changes its active set four times, took 83,442 with the model
        // built in `f64`).
        assert_step_floor(&pil, name);
        assert_designs_in_time(&pil, name);
        // Measured 35,344 B and 31,472 B: over 32 KiB with the anytime re-design. A golden
        // bound, 3.8 % above.
        assert!(ram <= 36_700, "{name}: {ram} B of RAM");
    }
    let flash = flash_at_the_default_grid(harness::pil::Features {
        estimator: true,
        integral: true,
        anytime: true,
        trim: false,
    });
    // Measured 91,188 B, against 82,676 B with the estimator alone (the law's compensation
    // is built in with the feature, unused on sensors). A golden bound, 2.0 % above.
    assert!(flash <= 93_000, "{flash} B of flash");
}

/// The flash of the PIL firmware with `features` at the default grid (25 elements), bytes:
/// the runs before built it, so this only finds and reads it.
fn flash_at_the_default_grid(features: harness::pil::Features) -> u64 {
    let elf = harness::pil::firmware(None, 25, features).unwrap();
    let flash = flash_bytes(&std::fs::read(&elf).unwrap());
    println!("{}: {flash} B of flash", elf.display());
    flash
}

/// Starts a PIL run of the reach in the background (standard error to `dir/stderr`), waits
/// until it has written part of its time series, and returns it with its emulator's pid.
fn start_pil(args: &[&str], dir: &Path) -> (Child, u32) {
    let run = spawn_run(&[&["--mode", "pil"], args].concat(), dir);
    let csv = dir.join("timeseries.csv");
    wait_for("the loop to run", Duration::from_secs(120), || {
        std::fs::read_to_string(&csv).is_ok_and(|t| t.lines().count() > 20)
    });
    let bridge: u32 = std::fs::read_to_string(dir.join("controller.pid"))
        .unwrap()
        .trim()
        .parse()
        .unwrap();
    let qemu = child_of(bridge).expect("the bridge's emulator");
    (run, qemu)
}

/// A child process of `parent`, from `/proc`.
fn child_of(parent: u32) -> Option<u32> {
    std::fs::read_dir("/proc").ok()?.flatten().find_map(|e| {
        let pid: u32 = e.file_name().to_str()?.parse().ok()?;
        let stat = std::fs::read_to_string(e.path().join("stat")).ok()?;
        // pid (comm) state ppid …; the name may hold spaces, so count from its end.
        let ppid: u32 = stat
            .rsplit(')')
            .next()?
            .split_whitespace()
            .nth(1)?
            .parse()
            .ok()?;
        (ppid == parent).then_some(pid)
    })
}

/// `kill -9` of QEMU mid-run: the plant relaxes the muscles and ends with a clear error that
/// names the emulator, the data up to then on disk.
#[test]
#[ignore = "slow: QEMU (cargo xtask test runs it)"]
fn a_killed_emulator_ends_the_run_safely() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let dir = out_dir("pil-kill");
    let (mut run, qemu) = start_pil(&[], &dir);
    signal("-KILL", &qemu.to_string());
    let status = run.wait().unwrap();
    let stderr = std::fs::read_to_string(dir.join("stderr")).unwrap();
    assert!(!status.success());
    assert!(
        stderr.contains("qemu-system-arm exited: signal: 9") && stderr.contains("safe (zero)"),
        "{stderr}"
    );
    let table = rows(&dir);
    assert!(table.len() > 20 && table.len() < 4000);
    assert!(!dir.join("summary.json").exists());
}

/// A hard fault on the board (an undefined instruction, injected at state 30): the fault
/// record reaches the plant's error, and the 30 states before it are on disk, then the
/// relaxed muscles at the fault.
#[test]
#[ignore = "slow: QEMU (cargo xtask test runs it)"]
fn a_hard_fault_is_reported() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let dir = out_dir("pil-fault");
    let scenario = scenario_file(&dir, "short.toml", SHORT);
    let out = harness(&[
        "run",
        "--quiet",
        "--mode",
        "pil",
        scenario.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--pil-fault-at",
        "30",
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    // CFSR bit 16: UNDEFINSTR, the usage fault of an undefined instruction.
    assert!(
        stderr.contains("the board hard-faulted at pc 0x") && stderr.contains("CFSR 0x00010000"),
        "{stderr}"
    );
    assert!(stderr.contains("safe (zero)"), "{stderr}");
    let table = rows(&dir);
    assert_eq!(table.len(), 31, "{stderr}");
    assert!(table[30][3..15].iter().all(|u| u == "0"));
}

/// A board that stops answering (QEMU stopped with SIGSTOP) ends the run as stalled after the
/// stall timeout; the bridge is killed, and the emulator dies with it.
#[test]
#[ignore = "slow: QEMU (cargo xtask test runs it)"]
fn a_stalled_board_ends_the_run_after_the_stall_timeout() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let dir = out_dir("pil-stall");
    // The first answer includes the on-board design, usually under 0.5 s of wall time but
    // once 0.5 s on a loaded CI machine: 3 s leaves room for it, and the stall still ends the
    // run within seconds.
    let (mut run, qemu) = start_pil(&["--stall-timeout-ms", "3000"], &dir);
    signal("-STOP", &qemu.to_string());
    let status = run.wait().unwrap();
    let stderr = std::fs::read_to_string(dir.join("stderr")).unwrap();
    assert!(!status.success());
    assert!(
        stderr.contains("within 3000.0 ms") && stderr.contains("stalled"),
        "{stderr}"
    );
    wait_for("the emulator to die", Duration::from_secs(5), || {
        !alive(qemu)
    });
}

/// The plant node serves a bridge started on its own as it serves a controller node: the
/// time series equals `harness run --mode pil`'s, byte for byte.
#[test]
#[ignore = "slow: QEMU (cargo xtask test runs it)"]
fn a_bridge_started_on_its_own_serves_the_plant_node() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let dir = out_dir("pil-nodes");
    let scenario = scenario_file(&dir, "short.toml", SHORT);
    let scenario = scenario.to_str().unwrap();
    let prefix = format!("cyberoctopus-test/pil-nodes-{}", std::process::id());
    let mut bridge = Command::new(env!("CARGO_BIN_EXE_harness"))
        .args(["pil-bridge", scenario, "--prefix", &prefix])
        .stdin(Stdio::null())
        .spawn()
        .unwrap();
    let nodes = dir.join("nodes");
    let plant = harness(&[
        "plant-node",
        scenario,
        "--prefix",
        &prefix,
        "--pil",
        "--out",
        nodes.to_str().unwrap(),
    ]);
    assert_ok(&plant);
    assert!(bridge.wait().unwrap().success());
    let together = dir.join("run");
    run_in("pil", Path::new(scenario), &together);
    let csv = |d: &Path| std::fs::read(d.join("timeseries.csv")).unwrap();
    assert!(csv(&nodes) == csv(&together));
    assert!(summary(&nodes)["ram_used_bytes"].as_u64().unwrap() > 0);
}
