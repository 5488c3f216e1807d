//! The firmware example on QEMU's STM32F405 (`netduinoplus2`, Cortex-M4F) against the host.
//!
//! Builds `examples/firmware` for `thumbv7em-none-eabihf` (in its own target folder, so that it
//! never waits on the outer cargo's lock), runs it twice through the runner of
//! `.cargo/config.toml`, and checks that
//! - it exits 0, its summary says `ok` and carries the documented keys;
//! - it fits the budget: statics plus the stack's high-water mark use at most half of the
//!   STM32F405's 128 KiB of RAM;
//! - the two runs print the same lines, instruction counts included (QEMU's `-icount`);
//! - its activations, error norms, statuses, QP iterations and re-design equal those of the
//!   host's f32 controller on the same states, bit for bit. Both run the same IEEE-754 single
//!   precision operations in the same order (Rust never fuses `a·b + c` on its own, and the
//!   Cortex-M4F's FPU rounds to nearest with subnormals by default), so nothing is allowed to
//!   differ.
//!
//! Needs `qemu-system-arm` (Debian's package of that name; `cargo xtask setup` installs it) and the
//! `thumbv7em-none-eabihf` target (`rustup target add thumbv7em-none-eabihf`).

#[path = "../../../controller/tests/support/mod.rs"]
mod support;

use firmware_common::{reach_states, sequence};

use serde_json::Value;

/// The keys of the board's summary line that docs/PIL.md names.
const SUMMARY_KEYS: [&str; 5] = [
    "step_instructions",
    "qp_instructions",
    "redesign_instructions",
    "stack_high_water_bytes",
    "ok",
];

/// Keys that only the board fills in (the host's counter reads zero).
const BOARD_ONLY: [&str; 4] = [
    "step_instructions",
    "qp_instructions",
    "instructions",
    "parts",
];

fn run_on_qemu() -> Vec<Value> {
    let (mut cargo, _) = support::cargo(
        &[
            "run",
            "--release",
            "-q",
            "-p",
            "firmware-stm32f405",
            "--target",
            "thumbv7em-none-eabihf",
        ],
        "firmware-test",
    );
    let output = cargo.output().expect("cargo runs");
    let stdout = String::from_utf8_lossy(&output.stdout);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        output.status.success(),
        "the firmware failed ({}); is qemu-system-arm installed (apt-get install \
         qemu-system-arm)?\nstdout:\n{stdout}\nstderr:\n{stderr}",
        output.status
    );
    lines(&stdout)
}

fn lines(text: &str) -> Vec<Value> {
    text.lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("not JSON ({e}): {l}")))
        .collect()
}

fn without_board_counts(mut v: Value) -> Value {
    if let Some(o) = v.as_object_mut() {
        for key in BOARD_ONLY {
            o.remove(key);
        }
        if let Some(Value::Object(r)) = o.get_mut("redesign") {
            r.remove("instructions");
        }
    }
    v
}

#[test]
#[ignore = "slow: QEMU (cargo xtask test runs it)"]
fn firmware_on_qemu_matches_the_host_and_repeats_its_counts() {
    let first = run_on_qemu();
    let second = run_on_qemu();
    assert_eq!(
        first, second,
        "two runs differ (instruction counts included)"
    );

    let (summary, results) = first.split_last().expect("the firmware printed lines");
    for key in SUMMARY_KEYS {
        assert!(summary.get(key).is_some(), "summary lacks {key}: {summary}");
    }
    assert_eq!(summary["ok"], Value::Bool(true), "{summary}");
    assert_eq!(summary["steps"], reach_states::COUNT);
    for key in [
        "step_instructions",
        "qp_instructions",
        "redesign_instructions",
    ] {
        assert!(
            summary[key].as_u64().is_some_and(|n| n > 0),
            "{key}: {summary}"
        );
    }
    let ram = summary["ram_used_bytes"].as_u64().expect("ram_used_bytes");
    println!("{summary}");
    assert!(
        ram <= 64 * 1024,
        "statics + stack use {ram} B, more than half of the STM32F405's 128 KiB"
    );

    struct Zero;
    impl sequence::Counter for Zero {
        fn instructions(&mut self) -> u64 {
            0
        }
    }
    let mut law = Box::new(sequence::Law::EMPTY);
    let mut workspace = Box::new(sequence::Workspace::EMPTY);
    assert!(sequence::init(&mut law));
    let mut text = String::new();
    let host = sequence::run(&mut law, &mut workspace, &mut Zero, &mut text);
    assert!(host.ok);
    let host = lines(&text);
    assert_eq!(
        host.len(),
        results.len(),
        "one line per state and the re-design"
    );
    for (board, host) in results.iter().zip(host) {
        assert_eq!(
            without_board_counts(board.clone()),
            without_board_counts(host)
        );
    }
}
