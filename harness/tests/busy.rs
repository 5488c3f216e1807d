//! The default run on a busy machine: with two CPU-bound processes beside it (as many as this
//! machine has cores), `harness run` in HIL finishes every time, with its results and the
//! count of answers that came later than one control period.

mod support;

use std::process::{Command, Stdio};

use serde_json::Value;

use support::Load;

/// Runs `harness run --quiet --out DIR` plus `args`; returns DIR.
fn run(name: &str, args: &[&str]) -> (std::path::PathBuf, std::process::Output) {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("cyberoctopus-busy-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = Command::new(env!("CARGO_BIN_EXE_harness"))
        .args(["run", "--quiet", "--out", dir.to_str().unwrap()])
        .args(args)
        .stdin(Stdio::null())
        .output()
        .expect("run harness");
    (dir, out)
}

#[test]
#[ignore = "slow: a full-length run (cargo xtask test runs it)"]
fn the_default_run_survives_a_busy_machine() {
    let (reference, out) = run("in-process", &["--mode", "in-process"]);
    assert!(out.status.success());
    let expected = std::fs::read(reference.join("timeseries.csv")).unwrap();
    let _load = Load::start(2);
    for i in 0..3 {
        let (dir, out) = run(&i.to_string(), &[]);
        assert!(
            out.status.success(),
            "run {i} failed under load: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let s: Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap())
                .unwrap();
        let misses = s["deadline_misses"].as_u64().expect("deadline_misses");
        let steps = s["control_steps"].as_u64().unwrap();
        let l = &s["latency_us"];
        println!(
            "run {i}: {misses} of {steps} answers later than {} ms; latency p50 {} µs, p99 {} µs, \
             max {} µs; wall {:.2} s",
            s["deadline_ms"], l["p50"], l["p99"], l["max"], s["wall_s"]
        );
        assert_eq!(steps, 4000);
        assert!(misses <= steps);
        assert_eq!(s["deadline_ms"], 1.0);
        // Simulated time: the load changes no number, so the trajectory is the in-process one.
        let csv = std::fs::read(dir.join("timeseries.csv")).unwrap();
        assert!(
            csv == expected,
            "run {i}: the trajectory differs from in-process"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
