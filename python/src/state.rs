//! `State`: an arm's dynamic state as numpy arrays, in the plant's index spaces (free node
//! `i` is node `i + 1`; element `j` joins nodes `j` and `j + 1`; the base node is clamped at
//! the origin and carries no state).

use controller::math::Vector;
use numpy::{PyArray1, PyArray2};
use plant::RodState;
use pyo3::prelude::*;

use crate::arrays;

/// An arm's state: positions and velocities of the `n` free nodes, angles and angular
/// velocities of the `n` elements. SI units: m, m/s, rad (counter-clockwise from lab x),
/// rad/s.
#[pyclass(module = "cyberoctopus._native", frozen)]
#[derive(Clone, Debug)]
pub struct State {
    pub(crate) inner: RodState,
}

#[pymethods]
impl State {
    /// A state from arrays: `positions` and `velocities` of shape `(n, 2)`, `thetas` and
    /// `omegas` of shape `(n,)`, all finite.
    #[new]
    fn new(
        positions: &Bound<'_, PyAny>,
        velocities: &Bound<'_, PyAny>,
        thetas: &Bound<'_, PyAny>,
        omegas: &Bound<'_, PyAny>,
    ) -> PyResult<Self> {
        let n = length(thetas)?;
        Ok(Self {
            inner: RodState {
                positions: arrays::vectors("positions", positions, n)?,
                velocities: arrays::vectors("velocities", velocities, n)?,
                thetas: arrays::real("thetas", thetas, &[n])?,
                omegas: arrays::real("omegas", omegas, &[n])?,
            },
        })
    }

    /// Number of elements `n`.
    #[getter]
    fn elements(&self) -> usize {
        self.inner.thetas.len()
    }

    /// Free-node positions, m, shape `(n, 2)` (a copy).
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        arrays::table(py, &self.inner.positions)
    }

    /// Free-node velocities, m/s, shape `(n, 2)` (a copy).
    #[getter]
    fn velocities<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        arrays::table(py, &self.inner.velocities)
    }

    /// Element angles θ, rad, shape `(n,)` (a copy).
    #[getter]
    fn thetas<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        arrays::row(py, &self.inner.thetas)
    }

    /// Element angular velocities ω, rad/s, shape `(n,)` (a copy).
    #[getter]
    fn omegas<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        arrays::row(py, &self.inner.omegas)
    }

    /// The tip (the last free node), m.
    #[getter]
    fn tip<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let tip: Vector<f64> = self.inner.positions.last().copied().unwrap_or([0.0; 2]);
        arrays::row(py, &tip)
    }

    fn __repr__(&self) -> String {
        format!("State(elements={})", self.elements())
    }
}

/// The length of `obj`'s first axis, for a `ValueError` rather than a `TypeError` on a
/// scalar.
fn length(obj: &Bound<'_, PyAny>) -> PyResult<usize> {
    obj.len().map_err(|_| {
        pyo3::exceptions::PyValueError::new_err("`thetas` must be a 1-D array of element angles")
    })
}
