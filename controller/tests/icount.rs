//! The host's instruction counts repeat: `examples/icount` (what `scripts/icount.sh` measures)
//! run twice under valgrind's callgrind gives the same total, instruction for instruction, for
//! a control step and for the on-board re-design.
//!
//! Builds the example in its own target folder (so that it never waits on the outer cargo's
//! lock). Needs valgrind (Debian's `valgrind`; `.ci/run` installs it if missing).

use std::path::PathBuf;
use std::process::Command;

mod support;

fn icount_binary() -> PathBuf {
    let (mut cargo, target_dir) = support::cargo(
        &[
            "build",
            "--release",
            "-q",
            "-p",
            "controller",
            "--example",
            "icount",
        ],
        "icount-test",
    );
    assert!(
        cargo.status().expect("cargo runs").success(),
        "building examples/icount failed"
    );
    target_dir.join("release/examples/icount")
}

/// Total instructions of one run of `bin args` under callgrind.
fn collected(bin: &PathBuf, args: &[&str]) -> u64 {
    let out = Command::new("valgrind")
        .args(["--tool=callgrind", "--callgrind-out-file=/dev/null"])
        .arg(bin)
        .args(args)
        .output()
        .expect("valgrind runs (apt-get install valgrind)");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let log = String::from_utf8_lossy(&out.stderr);
    log.lines()
        .find_map(|l| l.split("Collected :").nth(1))
        .and_then(|n| n.trim().parse().ok())
        .unwrap_or_else(|| panic!("no total in valgrind's output:\n{log}"))
}

#[test]
#[ignore = "slow: valgrind (cargo xtask test runs it)"]
fn host_instruction_counts_repeat() {
    let bin = icount_binary();
    for args in [["step-f32", "20"], ["redesign-f32", "1"]] {
        let first = collected(&bin, &args);
        let second = collected(&bin, &args);
        println!("{args:?}: {first} and {second} instructions");
        assert!(first > 0);
        assert_eq!(first, second, "{args:?}: the two runs differ");
    }
}
