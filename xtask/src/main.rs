//! `cargo xtask`: the project's tasks, in Rust so that they run wherever cargo does.
//!
//! - `cargo xtask setup`: installs what the full test suite needs and is missing — the
//!   `thumbv7em-none-eabihf` target and the rustfmt, clippy and llvm-tools components (rustup),
//!   and QEMU's `qemu-system-arm`, valgrind, Slurm (`slurm-wlm`, `munge`) and, where
//!   `python3` cannot make a virtual environment, `python3-venv` (apt-get on Debian or
//!   Ubuntu, through `sudo` when not root).
//! - `cargo xtask test`: `setup`, then the whole suite as CI runs it: formatting, clippy on the
//!   host, on the firmware (also with its `integral` and `anytime` features) and on the
//!   `no_std` `wire` crate for the board, `cargo test --workspace -- --include-ignored` (the slow tests, marked
//!   `#[ignore = "slow: …"]`, among them: the firmware's QEMU check, the processor-in-the-loop
//!   runs and the full-length experiments), the board's integral action's unit test
//!   (`firmware-common --features integral`), the firmware as docs/PIL.md runs it, its flash
//!   and RAM sizes, and the
//!   Python package's tests (installed with pip into `target/python-venv`, then pytest).
//! - `cargo xtask test --quick`: formatting, clippy on the host, and `cargo test --workspace`
//!   without the slow tests: no set-up, no QEMU, no full-length run; for a change to be
//!   checked in minutes. CI runs the full suite.
//! - `cargo xtask grid-table`: docs/PIL.md's table of the controller's grids (PIL runs of the
//!   reach and the grasp at each; needs what `setup` installs).

mod grid_table;
mod python;

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

/// The firmware's target.
const THUMB: &str = "thumbv7em-none-eabihf";

/// The replay firmware's target folder: the one `firmware/stm32f405/tests/qemu.rs` builds it in.
const FIRMWARE_TARGET: &str = "target/firmware-test";

/// System commands the tests run, and the Debian package of each (Slurm's daemons for the
/// sweep's array under a real Slurm, `python/tests/test_slurm.py`).
const SYSTEM: [(&str, &str); 4] = [
    ("qemu-system-arm", "qemu-system-arm"),
    ("valgrind", "valgrind"),
    ("slurmctld", "slurm-wlm"),
    ("munged", "munge"),
];

type Result<T = ()> = std::result::Result<T, String>;

fn main() -> ExitCode {
    let task = std::env::args().nth(1);
    let result = match task.as_deref() {
        Some("setup") => setup(),
        Some("test") => match std::env::args().nth(2).as_deref() {
            None => setup().and_then(|()| test()),
            Some("--quick") => quick(),
            Some(other) => Err(format!(
                "unknown option {other} (the one option is --quick)"
            )),
        },
        Some("grid-table") => grid_table::grid_table(),
        _ => Err(
            "usage: cargo xtask setup | cargo xtask test [--quick] | cargo xtask grid-table".into(),
        ),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("xtask: {e}");
            ExitCode::FAILURE
        }
    }
}

/// The workspace root (this crate's parent folder).
fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map_or_else(|| PathBuf::from("."), Path::to_path_buf)
}

/// Runs `program args` in the workspace root; fails unless it succeeds.
fn run(program: &str, args: &[&str]) -> Result {
    run_with(program, args, &[])
}

/// [`run`] with the variables `env` set.
fn run_with(program: &str, args: &[&str], env: &[(&str, &Path)]) -> Result {
    eprintln!("xtask: {program} {}", args.join(" "));
    let status = Command::new(program)
        .args(args)
        .envs(env.iter().copied())
        .current_dir(root())
        .status()
        .map_err(|e| format!("cannot run {program}: {e}"))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("{program} {} failed ({status})", args.join(" ")))
    }
}

/// Whether `program` is on the PATH.
fn found(program: &str) -> bool {
    std::env::var_os("PATH")
        .is_some_and(|path| std::env::split_paths(&path).any(|dir| dir.join(program).is_file()))
}

/// Whether this process runs as root.
fn is_root() -> bool {
    Command::new("id")
        .arg("-u")
        .output()
        .is_ok_and(|o| o.stdout.starts_with(b"0\n"))
}

fn setup() -> Result {
    if found("rustup") {
        run("rustup", &["target", "add", THUMB])?;
        run(
            "rustup",
            &["component", "add", "rustfmt", "clippy", "llvm-tools"],
        )?;
    } else {
        eprintln!("xtask: no rustup; the {THUMB} target and llvm-tools must already be installed");
    }
    let mut missing: Vec<&str> = SYSTEM
        .iter()
        .filter(|(program, _)| !found(program))
        .map(|&(_, package)| package)
        .collect();
    if !python::ready() {
        missing.extend(["python3", "python3-venv"]);
    }
    if missing.is_empty() {
        return Ok(());
    }
    if !found("apt-get") {
        return Err(format!(
            "missing {}; install them with your system's package manager (no apt-get here)",
            missing.join(", ")
        ));
    }
    let sudo = !is_root();
    let apt = |args: &[&str]| -> Result {
        let mut full = vec!["apt-get"];
        full.extend_from_slice(args);
        if sudo {
            run("sudo", &full)
        } else {
            run(full[0], &full[1..])
        }
    };
    // A fresh machine's package lists may be empty or stale; an offline mirror may refuse the
    // update and still install.
    let _ = apt(&["update", "-qq"]);
    let mut install = vec![
        "install",
        "-y",
        "-qq",
        "--no-install-recommends",
        "-o",
        "DPkg::Lock::Timeout=120",
    ];
    install.extend(&missing);
    apt(&install)
}

/// The cargo that runs this task.
fn cargo() -> String {
    std::env::var("CARGO").unwrap_or_else(|_| "cargo".into())
}

/// Formatting and clippy on the host: the start of both tiers.
fn lint(cargo: &str) -> Result {
    run(cargo, &["fmt", "--all", "--check"])?;
    run(
        cargo,
        &[
            "clippy",
            "--workspace",
            "--all-targets",
            "--",
            "-D",
            "warnings",
        ],
    )
}

/// The quick tier: [`lint`], then the tests that are not marked slow.
fn quick() -> Result {
    let cargo = cargo();
    lint(&cargo)?;
    run(&cargo, &["test", "--workspace"])
}

fn test() -> Result {
    let cargo = cargo();
    let cargo = cargo.as_str();
    lint(cargo)?;
    // The firmware as the workspace builds it, then with the integral action, the anytime
    // re-design and the tip's trim it leaves off.
    let firmware = ["-p", "firmware-stm32f405", "-p", "firmware-mps2-an386"];
    let all = "firmware-mps2-an386/trim";
    for features in [&[][..], &["--features", all]] {
        let lints = ["--target", THUMB, "--", "-D", "warnings"];
        run(
            cargo,
            &[&["clippy"][..], &firmware, features, &lints].concat(),
        )?;
    }
    // The messages are no_std too: they build for the board.
    run(
        cargo,
        &[
            "clippy", "-p", "wire", "--target", THUMB, "--", "-D", "warnings",
        ],
    )?;
    run(cargo, &["test", "--workspace", "--", "--include-ignored"])?;
    // The board's integral action and its trim, features no workspace member turns on.
    for feature in ["integral", "trim"] {
        run(
            cargo,
            &["test", "-p", "firmware-common", "--features", feature],
        )?;
    }
    // In the folder the firmware's QEMU test built it in, so that it is not built twice.
    run(
        cargo,
        &[
            "run",
            "--release",
            "-p",
            "firmware-stm32f405",
            "--target",
            THUMB,
            "--target-dir",
            FIRMWARE_TARGET,
        ],
    )?;
    firmware_size()?;
    python::test(&root().join("target/debug"))
}

/// Prints the replay firmware's flash and RAM sections (llvm-size from rustup's llvm-tools);
/// the PIL firmware's are the PIL tests' build, in `target/pil`.
fn firmware_size() -> Result {
    let tool = llvm_size();
    let replay = format!("{FIRMWARE_TARGET}/{THUMB}/release/firmware-stm32f405");
    let pil = format!("target/pil/{THUMB}/firmware/firmware-mps2-an386");
    let firmware: Vec<&str> = [replay.as_str(), pil.as_str()]
        .into_iter()
        .filter(|f| Path::new(f).is_file())
        .collect();
    match tool {
        Some(tool) => run(&tool.to_string_lossy(), &firmware),
        None => {
            eprintln!("xtask: no llvm-size (rustup component add llvm-tools); size not shown");
            Ok(())
        }
    }
}

/// rustup's `llvm-size` (the llvm-tools component), if installed.
fn llvm_size() -> Option<PathBuf> {
    let sysroot = Command::new("rustc")
        .args(["--print", "sysroot"])
        .output()
        .ok()?;
    let sysroot = String::from_utf8_lossy(&sysroot.stdout).trim().to_owned();
    std::fs::read_dir(Path::new(&sysroot).join("lib/rustlib"))
        .ok()?
        .filter_map(|entry| entry.ok().map(|e| e.path().join("bin/llvm-size")))
        .find(|p| p.is_file())
}
