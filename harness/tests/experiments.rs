//! The paper's experiments end to end through `harness run`, and its faults.
//!
//! The runs are serialised (each HIL run keeps both cores busy in lock-step).

use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use serde_json::Value;

mod support;

use support::{
    alive, assert_ok, harness, out_dir, rows, run_in, scenario_file, signal, spawn_run, summary,
    wait_for,
};

static SERIAL: Mutex<()> = Mutex::new(());

fn scenario(name: &str) -> String {
    format!("{}/../scenarios/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// A 0.3 s reach of the first target, for tests that need a run but not the experiment.
const SHORT: &str =
    "name = \"short\"\nduration = 0.3\n[[phases]]\nstart = 0.0\nreach = [0.10, 0.12]\n";

/// Reach, HIL: at the end of each 2 s phase the tip is within 2 mm of the design's tip; the
/// normalised error decays after each switch; every activation is in [0, 1]; and the HIL
/// trajectory equals the in-process one bit for bit.
#[test]
#[ignore = "slow: a full-length run (cargo xtask test runs it)"]
fn reach_closed_loop_over_shared_memory() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let hil = out_dir("reach-hil");
    let out = harness(&[
        "run",
        "--quiet",
        "--deadline-ms",
        "1000",
        "--out",
        hil.to_str().unwrap(),
    ]);
    assert_ok(&out);
    let s = summary(&hil);
    assert_eq!(s["mode"], "hil");
    let phases = s["phases"].as_array().unwrap();
    assert_eq!(phases.len(), 2);
    for (i, p) in phases.iter().enumerate() {
        let to_design = p["final_to_design_distance"].as_f64().unwrap();
        println!(
            "phase {i}: tip to design {to_design:.2e} m, to target {:.2e} m (design {:.2e} m), error ratio {:.2e}",
            p["final_tip_distance"].as_f64().unwrap(),
            p["design_tip_distance"].as_f64().unwrap(),
            p["error_ratio_end"].as_f64().unwrap()
        );
        // Measured 0.13 mm and 0.03 mm: the arm still settling 2 s after a switch; 0.5 mm
        // is 4× the larger.
        assert!(
            to_design < 5e-4,
            "phase {i}: tip {to_design} m from the design"
        );
        // Measured 4.5e-4 and 1.6e-4; 2e-3 is 4× the larger.
        assert!(
            p["error_ratio_end"].as_f64().unwrap() < 2e-3,
            "phase {i}: the error did not decay"
        );
    }
    // Measured 0.13 mm (the design itself is 8e-8 m from the target).
    assert!(
        phases[0]["final_tip_distance"].as_f64().unwrap() < 5e-4,
        "the first target is reachable"
    );
    // Golden value: the design ends 30.7 mm from the mouth; 5 mm says only "out of reach".
    assert!(
        phases[1]["design_tip_distance"].as_f64().unwrap() > 5e-3,
        "the mouth is not"
    );
    assert_eq!(phases[0]["target_reached"], true);
    assert_eq!(phases[1]["target_reached"], false);
    for key in ["p50", "p99", "max"] {
        assert!(s["latency_us"][key].as_f64().unwrap() > 0.0);
    }
    assert_eq!(s["rejected_messages"], 0);

    let table = rows(&hil);
    assert_eq!(table.len(), 4000);
    let failed = table.iter().filter(|r| r[17] != "converged").count();
    assert_eq!(
        s["qp_failures"], failed,
        "qp_failures counts the CSV's other statuses"
    );
    for r in &table {
        for u in &r[3..15] {
            let u: f64 = u.parse().unwrap();
            assert!((0.0..=1.0).contains(&u));
        }
    }
    // The error decays after each switch: well below its start a quarter second in.
    let ratio = |t: f64| -> f64 {
        let r = table
            .iter()
            .find(|r| r[0].parse::<f64>().unwrap() >= t - 1e-9)
            .unwrap();
        r[15].parse().unwrap()
    };
    for start in [0.0, 2.0] {
        assert!(
            (ratio(start) - 1.0).abs() < 1e-12,
            "normalised to 1 at the switch"
        );
        assert!(ratio(start + 0.5) < 0.5 && ratio(start + 1.9) < ratio(start + 0.5));
    }
    for f in ["arm.png", "activations.png", "error.png"] {
        assert!(
            std::fs::metadata(hil.join(f)).unwrap().len() > 10_000,
            "{f}"
        );
    }

    let inproc = out_dir("reach-inproc");
    let out = harness(&[
        "run",
        "--quiet",
        "--mode",
        "in-process",
        "--out",
        inproc.to_str().unwrap(),
    ]);
    assert!(out.status.success());
    let (a, b) = (
        std::fs::read(hil.join("timeseries.csv")).unwrap(),
        std::fs::read(inproc.join("timeseries.csv")).unwrap(),
    );
    assert!(a == b, "HIL and in-process trajectories differ");
    println!(
        "wall: HIL {:.2} s, in-process {:.2} s",
        s["wall_s"].as_f64().unwrap(),
        summary(&inproc)["wall_s"].as_f64().unwrap()
    );
}

/// Grasp: no penetration beyond 10 µm; the settled distal arm within 5 µm of the design.
#[test]
#[ignore = "slow: a full-length run (cargo xtask test runs it)"]
fn grasp_wraps_the_disc() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let dir = out_dir("grasp");
    let out = harness(&[
        "run",
        &scenario("grasp.toml"),
        "--quiet",
        "--deadline-ms",
        "1000",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_ok(&out);
    let s = summary(&dir);
    let pen = s["max_penetration"].as_f64().unwrap();
    let distal = s["distal_to_design_max"].as_f64().unwrap();
    println!("grasp: max penetration {pen:.2e} m, distal arm to design {distal:.2e} m");
    // Measured 2.1 µm: the penalty contact's f/k overlap (k = 1e6 Pa); 10 µm is 5× that.
    assert!(pen < 1e-5, "penetration {pen} m");
    // Measured 0.57 µm after 4 s: the settled arm; 5 µm is 9× that.
    assert!(distal < 5e-6, "distal arm {distal} m from the design");
}

#[test]
fn a_malformed_scenario_is_a_clear_error() {
    let dir = out_dir("bad-scenario");
    std::fs::create_dir_all(&dir).unwrap();
    for (text, needle) in [
        (
            "duration = 4.0\n[[phases]]\nstart = 0.0\nreach = [0.1,",
            "malformed scenario",
        ),
        (
            "duration = 4.0\nwobble = 1\n[[phases]]\nstart = 0.0\nreach = [0.1, 0.1]",
            "unknown field",
        ),
        (
            "duration = 0.0\n[[phases]]\nstart = 0.0\nreach = [0.1, 0.1]",
            "duration",
        ),
        (
            "duration = 1e9\n[[phases]]\nstart = 0.0\nreach = [0.1, 0.1]",
            "limit of 600 s",
        ),
        (
            "duration = 4.0\n[[phases]]\nstart = 0.0\nreach = [1e308, -1e308]",
            "within 2 m of the base",
        ),
    ] {
        let path = dir.join("bad.toml");
        std::fs::write(&path, text).unwrap();
        let out = harness(&[
            "run",
            path.to_str().unwrap(),
            "--quiet",
            "--out",
            dir.join("o").to_str().unwrap(),
        ]);
        assert!(!out.status.success());
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains(needle), "{stderr}");
    }
    let out = harness(&["run", "/no/such/scenario.toml", "--quiet"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("cannot read scenario"));
    assert!(!dir.join("o").exists(), "a refused scenario wrote nothing");
}

/// A scenario name that climbs out of `out/` is refused, and nothing is written above it.
#[test]
fn a_scenario_name_cannot_escape_the_output_root() {
    let dir = out_dir("escape");
    let cwd = dir.join("a/b/c");
    std::fs::create_dir_all(&cwd).unwrap();
    let path = scenario_file(
        &dir,
        "escape.toml",
        &SHORT.replace("short", "../../../escaped"),
    );
    let out = Command::new(env!("CARGO_BIN_EXE_harness"))
        .args([
            "run",
            path.to_str().unwrap(),
            "--quiet",
            "--mode",
            "in-process",
        ])
        .current_dir(&cwd)
        .stdin(Stdio::null())
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("`name`"));
    assert!(!dir.join("a/escaped").exists() && !dir.join("escaped").exists());
    assert!(!cwd.join("out").exists());
}

/// A target outside the arm's reach runs to the end and is reported as unreachable, with
/// every number of the summary finite (none `null`).
#[test]
fn an_unreachable_target_runs_with_finite_numbers() {
    let dir = out_dir("far");
    let path = scenario_file(
        &dir,
        "far.toml",
        &SHORT.replace("[0.10, 0.12]", "[0.5, 0.5]"),
    );
    let o = dir.join("o");
    let out = harness(&[
        "run",
        path.to_str().unwrap(),
        "--quiet",
        "--mode",
        "in-process",
        "--out",
        o.to_str().unwrap(),
    ]);
    assert_ok(&out);
    let text = std::fs::read_to_string(o.join("summary.json")).unwrap();
    let s: Value = serde_json::from_str(&text).unwrap();
    let phase = &s["phases"][0];
    assert_eq!(phase["target_reached"], false);
    assert_eq!(phase["design_status"], "converged");
    // The arm is 0.2 m long and the target 0.71 m from its base.
    let d = phase["design_tip_distance"].as_f64().unwrap();
    assert!(d > 0.5 && d < 0.71, "design tip distance {d}");
    // The only documented null is a reach's design_min_clearance.
    assert_eq!(text.matches("null").count(), 1, "{text}");
    assert!(phase["design_min_clearance"].is_null());
}

/// `kill -9` of the controller mid-run: the plant notices at once, goes to safe activations,
/// ends with a clear error, and the data up to then are on disk.
#[test]
fn killing_the_controller_ends_the_run_cleanly() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let dir = out_dir("kill-controller");
    let (mut run, pid) = start_run(&[], &dir);
    let killed = Instant::now();
    signal("-9", &pid);
    let status = run.wait().unwrap();
    let reaction = killed.elapsed();
    let stderr = std::fs::read_to_string(dir.join("stderr")).unwrap();
    println!(
        "run ended {:.1} ms after the kill: {stderr}",
        reaction.as_secs_f64() * 1e3
    );
    assert!(!status.success());
    // Detected as a death (the child's exit status), not as a stall: the stall timeout is 1 s.
    assert!(stderr.contains("controller fault"), "{stderr}");
    assert!(stderr.contains("died"), "{stderr}");
    // The plant polls its child every 1 ms slice; the rest is process teardown. 250 ms leaves
    // room for a loaded machine and is 4× below the stall timeout, so a stall would fail it.
    assert!(
        reaction < Duration::from_millis(250),
        "the run took {reaction:?} to end"
    );
    assert!(stderr.contains("safe"), "{stderr}");
    let table = rows(&dir);
    assert!(
        !table.is_empty() && table.len() < 4000,
        "{} rows on disk",
        table.len()
    );
    assert_eq!(
        table.last().unwrap().len(),
        19,
        "the last row is complete (flushed)"
    );
    assert!(!dir.join("summary.json").exists());
}

/// A plant that dies makes the controller node exit cleanly.
#[test]
fn killing_the_plant_makes_the_controller_exit() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let dir = out_dir("kill-plant");
    let mut run = Command::new(env!("CARGO_BIN_EXE_harness"))
        .args(["run", "--quiet", "--out", dir.to_str().unwrap()])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let pid_file = dir.join("controller.pid");
    wait_for("the controller", Duration::from_secs(60), || {
        pid_file.exists()
    });
    std::thread::sleep(Duration::from_millis(300));
    let pid: u32 = std::fs::read_to_string(&pid_file)
        .unwrap()
        .trim()
        .parse()
        .unwrap();
    assert!(alive(pid));
    run.kill().unwrap();
    run.wait().unwrap();
    wait_for("the controller to exit", Duration::from_secs(5), || {
        !alive(pid)
    });
}

/// The two nodes started on their own (as with a bridge to a board in between) run the same
/// experiment: the plant node waits for the controller node, and both exit cleanly.
#[test]
fn nodes_started_on_their_own_run_the_experiment() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let dir = out_dir("separate-nodes");
    let short = scenario_file(&dir, "short.toml", SHORT);
    let prefix = format!("cyberoctopus-test/separate-{}", std::process::id());
    let mut controller = Command::new(env!("CARGO_BIN_EXE_harness"))
        .args([
            "controller-node",
            short.to_str().unwrap(),
            "--prefix",
            &prefix,
        ])
        .stdin(Stdio::null())
        .spawn()
        .unwrap();
    let out = harness(&[
        "plant-node",
        short.to_str().unwrap(),
        "--prefix",
        &prefix,
        "--deadline-ms",
        "1000",
        "--out",
        dir.join("o").to_str().unwrap(),
    ]);
    assert_ok(&out);
    let s = summary(&dir.join("o"));
    assert_eq!(s["control_steps"], 300);
    assert!(
        controller.wait().unwrap().success(),
        "the controller node exits cleanly"
    );
}

/// Starts `harness run` on `args` in the background, its standard error to `dir/stderr`
/// (a pipe would stay open while a stopped controller node holds it), waits for its
/// controller node, and returns the run and the node's process id.
fn start_run(args: &[&str], dir: &Path) -> (std::process::Child, String) {
    let run = spawn_run(args, dir);
    let pid_file = dir.join("controller.pid");
    wait_for("the controller", Duration::from_secs(60), || {
        pid_file.exists()
    });
    std::thread::sleep(Duration::from_millis(500));
    (run, std::fs::read_to_string(&pid_file).unwrap())
}

/// A controller that stops answering (SIGSTOP) but stays alive ends the run as stalled after
/// the stall timeout, not before, with the data up to then on disk.
#[test]
fn a_stalled_controller_ends_the_run_after_the_stall_timeout() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let dir = out_dir("stall-controller");
    let (mut run, pid) = start_run(&["--stall-timeout-ms", "300"], &dir);
    let stopped = Instant::now();
    signal("-STOP", &pid);
    let status = run.wait().unwrap();
    let reaction = stopped.elapsed();
    let stderr = std::fs::read_to_string(dir.join("stderr")).unwrap();
    println!(
        "run ended {:.1} ms after SIGSTOP",
        reaction.as_secs_f64() * 1e3
    );
    assert!(!status.success());
    // The run killed the node it had started.
    let pid: u32 = pid.trim().parse().unwrap();
    wait_for(
        "the controller to be killed",
        Duration::from_secs(5),
        || !alive(pid),
    );
    assert!(
        stderr.contains("within 300.0 ms") && stderr.contains("stalled"),
        "{stderr}"
    );
    assert!(stderr.contains("safe"), "{stderr}");
    // At least the timeout; at most the timeout plus a loaded machine's slack.
    assert!(
        reaction >= Duration::from_millis(300) && reaction < Duration::from_millis(1500),
        "the run took {reaction:?} to end"
    );
    let table = rows(&dir);
    assert!(!table.is_empty() && table.len() < 4000);
    assert!(!dir.join("summary.json").exists());
}

/// `kill -9` of a controller node the plant did not start (so cannot reap): iceoryx2 reports
/// its node dead, and the plant ends the run within tens of milliseconds, not after the stall
/// timeout.
#[test]
fn killing_a_separately_started_controller_is_detected_fast() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let dir = out_dir("kill-separate");
    let prefix = format!("cyberoctopus-test/kill-separate-{}", std::process::id());
    let mut controller = Command::new(env!("CARGO_BIN_EXE_harness"))
        .args(["controller-node", "--prefix", &prefix])
        .stdin(Stdio::null())
        .spawn()
        .unwrap();
    let plant = Command::new(env!("CARGO_BIN_EXE_harness"))
        .args([
            "plant-node",
            "--prefix",
            &prefix,
            "--stall-timeout-ms",
            "5000",
        ])
        .args(["--out", dir.to_str().unwrap()])
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_for("the run to start", Duration::from_secs(60), || {
        rows_on_disk(&dir) > 0
    });
    let killed = Instant::now();
    controller.kill().unwrap();
    let _ = controller.wait();
    let out = plant.wait_with_output().unwrap();
    let reaction = killed.elapsed();
    let stderr = String::from_utf8_lossy(&out.stderr);
    println!(
        "plant node ended {:.1} ms after the kill: {stderr}",
        reaction.as_secs_f64() * 1e3
    );
    assert!(!out.status.success());
    assert!(
        stderr.contains("died") && stderr.contains("iceoryx2"),
        "{stderr}"
    );
    // Health checks every 20 ms; 500 ms allows a loaded machine and is 10× below the stall
    // timeout of this run.
    assert!(
        reaction < Duration::from_millis(500),
        "the plant took {reaction:?} to notice"
    );
}

/// Bytes of the time series written so far (0 before the file exists).
fn rows_on_disk(dir: &Path) -> u64 {
    std::fs::metadata(dir.join("timeseries.csv")).map_or(0, |m| m.len())
}

/// `--realtime`: the loop takes at least the simulated time in wall time; with
/// `--on-miss stop` and a deadline no answer can meet, the first answer ends the run safely.
#[test]
fn realtime_runs_are_paced_and_can_stop_at_a_miss() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let dir = out_dir("realtime");
    let short = scenario_file(&dir, "short.toml", SHORT);
    let paced = dir.join("paced");
    let out = harness(&[
        "run",
        short.to_str().unwrap(),
        "--quiet",
        "--realtime",
        "--out",
        paced.to_str().unwrap(),
    ]);
    assert_ok(&out);
    let s = summary(&paced);
    let wall = s["wall_s"].as_f64().unwrap();
    println!(
        "realtime: wall {wall:.3} s, misses {}, overruns {}, latency {}",
        s["deadline_misses"], s["pacing_overruns"], s["latency_us"]
    );
    assert_eq!(s["realtime"], true);
    // 300 periods of 1 ms, the last one started at 299 ms.
    assert!(wall >= 0.299, "the loop took {wall} s for 0.3 s");
    assert!(s["deadline_misses"].as_u64().is_some());

    let stopped = dir.join("stopped");
    let out = harness(&[
        "run",
        short.to_str().unwrap(),
        "--quiet",
        "--realtime",
        "--on-miss",
        "stop",
        "--deadline-ms",
        "0.000001",
        "--out",
        stopped.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(stderr.contains("deadline miss at t = 0.000 s"), "{stderr}");
    assert!(stderr.contains("safe"), "{stderr}");
    assert!(stopped.join("timeseries.csv").exists());
    assert!(!stopped.join("summary.json").exists());
}

/// `scenarios/reach-paper.toml` (the table's muscles × 1.5): both of Fig. 2a's targets are
/// designed within 1 mm and reached in closed loop (measured: 0.13 mm and 0.04 mm from them at
/// the phases' ends, the first phase not quite settled after 2 s).
#[test]
#[ignore = "slow: a full-length run (cargo xtask test runs it)"]
fn the_paper_s_reach_gets_both_targets_with_stronger_muscles() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let dir = out_dir("reach-paper");
    let s = run_in("hil", Path::new(&scenario("reach-paper.toml")), &dir);
    for p in s["phases"].as_array().unwrap() {
        assert_eq!(p["target_reached"], true, "{p}");
        assert!(p["final_tip_distance"].as_f64().unwrap() < 1e-3, "{p}");
    }
}

/// A plant that is not the controller's model (`[plant]`): with E and G 20 % off, the reach of
/// the first target settles tens of millimetres from its design, where the matched plant
/// settles within 0.2 mm. The controller's design stays the nominal one. The distances are
/// golden values of this code (29.6 mm for a stiffer plant, 40.5 mm for a softer one,
/// in-process, 2 s), held to 10 %.
#[test]
#[ignore = "slow: a full-length run (cargo xtask test runs it)"]
fn a_plant_unlike_the_model_settles_away_from_the_design() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let dir = out_dir("mismatch");
    let mut nominal_alpha = None;
    for (factor, expected) in [(1.0, 0.135e-3), (1.2, 29.58e-3), (0.8, 40.46e-3)] {
        let text = format!(
            "name = \"mismatch\"\nduration = 2.0\n[plant]\nyoungs_modulus = {factor}\n\
             shear_modulus = {factor}\n[[phases]]\nstart = 0.0\nreach = [0.10, 0.12]\n"
        );
        let path = scenario_file(&dir, &format!("e{factor}.toml"), &text);
        let s = run_in("in-process", &path, &dir.join(format!("e{factor}")));
        let phase = &s["phases"][0];
        let d = phase["final_to_design_distance"].as_f64().unwrap();
        println!("E, G × {factor}: {:.3} mm from the design", d * 1e3);
        assert!((d - expected).abs() < 0.1 * expected, "× {factor}: {d}");
        // The controller's design is its model's, whatever the plant.
        let alpha = phase["alpha"].clone();
        assert_eq!(nominal_alpha.get_or_insert(alpha.clone()), &alpha);
    }
}

/// Noisy, quantised, delayed sensors and noisy actuators are applied in the loop itself: an
/// in-process and a HIL run of the same seeds write the same time series, byte for byte; other
/// seeds another one; and the activations stay in [0, 1].
#[test]
fn perturbations_are_the_same_stream_in_every_mode() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let dir = out_dir("perturbed");
    let text = |seed: u64| {
        format!(
            "name = \"perturbed\"\nduration = 0.3\n[sensor]\nposition_noise = 1e-4\n\
             angle_noise = 1e-3\nvelocity_noise = 1e-3\nangular_velocity_noise = 1e-2\n\
             position_step = 1e-5\ndelay = 2\nseed = {seed}\n[actuator]\nnoise = 0.01\n\
             seed = {seed}\n[[phases]]\nstart = 0.0\nreach = [0.10, 0.12]\n"
        )
    };
    let run = |file: &str, seed: u64, mode: &str| {
        let path = scenario_file(&dir, file, &text(seed));
        let out_path = dir.join(format!("{mode}-{seed}"));
        run_in(mode, &path, &out_path);
        std::fs::read(out_path.join("timeseries.csv")).unwrap()
    };
    let in_process = run("a.toml", 1, "in-process");
    assert!(in_process == run("a.toml", 1, "hil"));
    assert!(in_process != run("b.toml", 2, "in-process"));
    for row in rows(&dir.join("hil-1")) {
        for u in &row[3..15] {
            assert!((0.0..=1.0).contains(&u.parse::<f64>().unwrap()));
        }
    }
}
