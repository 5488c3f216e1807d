//! The module's exceptions: each carries the Rust error's message.

use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

create_exception!(
    _native,
    PlantError,
    PyRuntimeError,
    "The plant refused a setting or state, or its simulation blew up."
);
create_exception!(
    _native,
    DesignError,
    PyRuntimeError,
    "A static design ended without converging; `status` names how it ended."
);
create_exception!(
    _native,
    ScenarioError,
    PyValueError,
    "A scenario was malformed, had unknown keys or an out-of-range value."
);
create_exception!(
    _native,
    RunError,
    PyRuntimeError,
    "A closed-loop run failed (a plant blow-up, a lost estimate, …)."
);

/// Adds the exceptions to the module.
pub(crate) fn add(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("PlantError", py.get_type::<PlantError>())?;
    m.add("DesignError", py.get_type::<DesignError>())?;
    m.add("ScenarioError", py.get_type::<ScenarioError>())?;
    m.add("RunError", py.get_type::<RunError>())?;
    Ok(())
}

/// A plant's error as a [`PlantError`].
pub(crate) fn plant(e: plant::PlantError) -> PyErr {
    PlantError::new_err(e.to_string())
}
