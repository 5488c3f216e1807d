//! Shared by the tests that build a binary themselves (`controller/tests/icount.rs`,
//! `firmware/stm32f405/tests/qemu.rs`).

use std::path::PathBuf;
use std::process::Command;

/// `cargo args…` at the workspace root with its own target folder `target/<folder>`, so that
/// it never waits on the outer cargo's lock; returns the command and that folder.
pub fn cargo(args: &[&str], folder: &str) -> (Command, PathBuf) {
    // The workspace root: the nearest folder above the package that holds `Cargo.lock`.
    let package = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let root = package
        .ancestors()
        .find(|d| d.join("Cargo.lock").is_file())
        .unwrap_or(&package)
        .to_path_buf();
    let target_dir = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target"))
        .join(folder);
    let mut command = Command::new(std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into()));
    command
        .current_dir(&root)
        .args(args)
        .arg("--target-dir")
        .arg(&target_dir);
    (command, target_dir)
}
