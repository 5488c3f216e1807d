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

/// Makes the environment, installs the package into it, builds the commands the tests compare
/// with, and runs pytest.
pub(crate) fn test(cargo: &str) -> Result {
    let venv = root().join(VENV);
    let python = venv.join("bin/python");
    if !python.is_file() {
        run(PYTHON, &["-m", "venv", VENV])?;
    }
    let python = python.to_string_lossy().into_owned();
    run(&python, &["-m", "pip", "install", "-q", "./python[test]"])?;
    run(
        cargo,
        &["build", "--release", "-q", "-p", "harness", "-p", "plant"],
    )?;
    pytest(&python, &root().join("target/release"))
}

/// pytest on `python/tests`, with the Rust commands from `bin`.
fn pytest(python: &str, bin: &Path) -> Result {
    run_with(
        python,
        &["-m", "pytest", "-q", "-rs", "python/tests"],
        &[("CYBEROCTOPUS_BIN", bin)],
    )
}
