//! `run_file` and `run_json`: a scenario run in process, as `harness run --mode in-process`
//! runs it, returning its time series and its summary instead of writing them.

use std::path::PathBuf;

use harness::record::Series;
use harness::scenario::Scenario;
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays;
use crate::errors::{RunError, ScenarioError};

/// Runs the scenario file at `path`; returns `(series, summary_json)`.
#[pyfunction]
pub(crate) fn run_file<'py>(
    py: Python<'py>,
    path: PathBuf,
) -> PyResult<(Bound<'py, PyDict>, String)> {
    let scenario = Scenario::load(&path).map_err(|e| ScenarioError::new_err(e.to_string()))?;
    run(py, &scenario)
}

/// Runs the scenario given as JSON text with a scenario file's keys; returns
/// `(series, summary_json)`.
#[pyfunction]
pub(crate) fn run_json<'py>(py: Python<'py>, text: &str) -> PyResult<(Bound<'py, PyDict>, String)> {
    let scenario = Scenario::from_json(text).map_err(|e| ScenarioError::new_err(e.to_string()))?;
    run(py, &scenario)
}

/// Runs `scenario` with the GIL released.
fn run<'py>(py: Python<'py>, scenario: &Scenario) -> PyResult<(Bound<'py, PyDict>, String)> {
    let (summary, series) = py
        .detach(|| harness::run::in_memory_series(scenario))
        .map_err(|e| RunError::new_err(e.to_string()))?;
    let summary = serde_json::to_string(&summary).map_err(|e| RunError::new_err(e.to_string()))?;
    Ok((columns(py, &series)?, summary))
}

/// The series as a dict of arrays named as `timeseries.csv`'s columns: `t` (s), `tip`
/// (`(n, 2)`, m), `activations` (`(n, 12)`), `error_ratio`, `error_norm` (N/√m),
/// `qp_status` (names), `qp_iterations`.
fn columns<'py>(py: Python<'py>, s: &Series) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("t", arrays::row(py, &s.t))?;
    d.set_item("tip", arrays::table(py, &s.tip)?)?;
    d.set_item("activations", arrays::table(py, &s.activations)?)?;
    d.set_item("error_ratio", arrays::row(py, &s.error_ratio))?;
    d.set_item("error_norm", arrays::row(py, &s.error_norm))?;
    d.set_item("qp_status", s.qp_status.clone())?;
    d.set_item("qp_iterations", PyArray1::from_slice(py, &s.qp_iterations))?;
    Ok(d)
}
