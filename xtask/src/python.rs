//! The Python package's tests: a virtual environment of its own under `target/`, the package
//! installed into it as a user installs it (`pip install ./python`, which builds it with
//! maturin), then pytest against the Rust commands it must agree with.

use std::path::Path;
use std::process::Command;

use crate::{Result, found, root, run, run_with};

/// The virtual environment the tests make and reuse.
const VENV: &str = "target/python-venv";

/// The interpreter the environment is made from.
const PYTHON: &str = "python3";

/// Whether `python3` can make a virtual environment with pip (Debian's needs `python3-venv`).
pub(crate) fn ready() -> bool {
    found(PYTHON)
        && Command::new(PYTHON)
            .args(["-c", "import ensurepip, venv"])
            .output()
            .is_ok_and(|o| o.status.success())
}

/// Makes the environment, installs the package into it, and runs pytest against the commands
/// in `bin`: the ones `cargo test --workspace` built and tested (its profile optimises as
/// release does, and no float operation differs), so that they are not built a second time.
pub(crate) fn test(bin: &Path) -> Result {
    let venv = root().join(VENV);
    let python = venv.join("bin/python");
    if !python.is_file() {
        run(PYTHON, &["-m", "venv", VENV])?;
    }
    let python = python.to_string_lossy().into_owned();
    run(&python, &["-m", "pip", "install", "-q", "./python[test]"])?;
    pytest(&python, bin)
}

/// pytest on `python/tests`, with the Rust commands from `bin`.
fn pytest(python: &str, bin: &Path) -> Result {
    run_with(
        python,
        &["-m", "pytest", "-q", "-rs", "python/tests"],
        &[("CYBEROCTOPUS_BIN", bin)],
    )
}
