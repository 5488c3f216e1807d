//! `reach`, `grasp` and `Design`: the static design of docs/MODEL.md §4 on the plant's grid,
//! as `harness design reach|grasp` makes it.

use controller::ArmParams;
use controller::design::{self as rust, DesignSettings, Grasp, MAX_STARTS, Reach, Task};
use controller::model::Model;
use harness::ELEMENTS;
use harness::report::TaskReport;
use harness::request::check_task;
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::arrays;
use crate::errors::DesignError;
use crate::state::State;
use crate::status::DesignStatus;

/// A static design on the plant's grid of `ELEMENTS` elements: the activations α, the strains
/// `w^d(α)` the law holds, the shape `q^d(α)` at rest, and how the optimisation ended.
#[pyclass(module = "cyberoctopus._native", frozen)]
pub struct Design {
    pub(crate) arm: ArmParams,
    task: Task<f64>,
    pub(crate) inner: rust::Design<f64, ELEMENTS>,
}

#[pymethods]
impl Design {
    /// The design's activations α, shape `(12,)`, in [0, 1].
    #[getter]
    fn alpha<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        arrays::row(py, &self.inner.alpha)
    }

    /// The designed tip, m, shape `(2,)`.
    #[getter]
    fn tip<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        arrays::row(py, &self.inner.evaluation.tip)
    }

    /// Reach: the designed tip's distance to the target; grasp: its distance to the disc's
    /// boundary. m.
    #[getter]
    fn tip_distance(&self) -> f64 {
        self.inner.evaluation.tip_distance
    }

    /// Grasp: the smallest clearance of the free nodes from the disc (negative inside), m;
    /// reach: `None`.
    #[getter]
    fn min_clearance(&self) -> Option<f64> {
        self.inner.evaluation.min_clearance
    }

    /// Reach: whether the designed tip is within 1 mm of the target (the mouth at the paper's
    /// strength is not: it is out of the muscles' reach, not a failed design); grasp: `None`.
    #[getter]
    fn reached(&self) -> Option<bool> {
        self.task.reached(self.inner.evaluation.tip_distance)
    }

    /// The cost `J` at α, J.
    #[getter]
    fn cost(&self) -> f64 {
        self.inner.evaluation.cost
    }

    /// How the optimisation ended.
    #[getter]
    fn status(&self) -> DesignStatus {
        self.inner.status.into()
    }

    /// Whether the optimisation converged.
    #[getter]
    fn converged(&self) -> bool {
        self.inner.status.converged()
    }

    /// Whether the matching condition converged at every point of the design.
    #[getter]
    fn matching_converged(&self) -> bool {
        self.inner.matching_converged
    }

    /// Levenberg–Marquardt iterations over all starts.
    #[getter]
    fn iterations(&self) -> u32 {
        self.inner.iterations
    }

    /// Evaluations of the matching condition.
    #[getter]
    fn evaluations(&self) -> u32 {
        self.inner.evaluations
    }

    /// The desired shear and stretch `(ν1, ν2)` per element, shape `(N, 2)`.
    #[getter]
    fn nu<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        arrays::table(py, &self.inner.strains.nu)
    }

    /// The desired curvature `κ` per Voronoi point, 1/m, shape `(N,)`.
    #[getter]
    fn kappa<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        arrays::row(py, &self.inner.strains.kappa)
    }

    /// The designed shape at rest.
    #[getter]
    fn shape(&self) -> State {
        let s = &self.inner.shape;
        State {
            inner: plant::RodState {
                positions: s.positions.to_vec(),
                velocities: s.velocities.to_vec(),
                thetas: s.thetas.to_vec(),
                omegas: s.omegas.to_vec(),
            },
        }
    }

    fn __repr__(&self) -> String {
        let tip = self.inner.evaluation.tip;
        format!(
            "Design(status={}, tip=({:.6}, {:.6}), tip_distance={:.3e})",
            self.inner.status.name(),
            tip[0],
            tip[1],
            self.inner.evaluation.tip_distance
        )
    }
}

/// The static design that brings the tip to `target` (m), as `harness design reach`.
///
/// A design that does not converge raises `DesignError` naming its status, unless `check` is
/// false.
#[pyfunction]
#[pyo3(signature = (target, *, hill = true, strength = 1.0, starts = DesignSettings::default().starts, check = true))]
pub(crate) fn reach(
    py: Python<'_>,
    target: &Bound<'_, PyAny>,
    hill: bool,
    strength: f64,
    starts: usize,
    check: bool,
) -> PyResult<Design> {
    let target = arrays::fixed::<2>("target", target)?;
    design(
        py,
        Task::Reach(Reach { target }),
        hill,
        strength,
        starts,
        check,
    )
}

/// The static design that wraps the distal arm around the disc of `centre` (m) and `radius`
/// (m) without penetrating it, as `harness design grasp`.
///
/// A design that does not converge raises `DesignError` naming its status, unless `check` is
/// false.
#[pyfunction]
#[pyo3(signature = (centre, radius, *, hill = true, strength = 1.0, starts = DesignSettings::default().starts, check = true))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn grasp(
    py: Python<'_>,
    centre: &Bound<'_, PyAny>,
    radius: f64,
    hill: bool,
    strength: f64,
    starts: usize,
    check: bool,
) -> PyResult<Design> {
    let centre = arrays::fixed::<2>("centre", centre)?;
    design(
        py,
        Task::Grasp(Grasp { centre, radius }),
        hill,
        strength,
        starts,
        check,
    )
}

/// Checks the request as the CLI does, designs it with the GIL released, and checks the
/// outcome if asked.
fn design(
    py: Python<'_>,
    task: Task<f64>,
    hill: bool,
    strength: f64,
    starts: usize,
    check: bool,
) -> PyResult<Design> {
    let arm = arm(strength, hill)?;
    if !(1..=MAX_STARTS).contains(&starts) {
        return Err(PyValueError::new_err(format!(
            "`starts` must be in 1..={MAX_STARTS}, got {starts}"
        )));
    }
    check_task(&arm, &task).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let model = Model::<f64, ELEMENTS>::new(&arm)
        .map_err(|e| PyValueError::new_err(format!("invalid arm parameters: {e}")))?;
    let settings = DesignSettings {
        starts,
        ..DesignSettings::default()
    };
    let inner = py.detach(|| rust::design(&model, task, &settings));
    if check && !inner.status.converged() {
        return Err(DesignError::new_err(format!(
            "the design did not converge: status {} ({:.3} mm from its target); pass \
             check=False to keep it",
            inner.status.name(),
            inner.evaluation.tip_distance * 1e3
        )));
    }
    Ok(Design { arm, task, inner })
}

/// The nominal arm of `strength` (in (0, `MAX_STRENGTH`]) with Hill's law on or off.
pub(crate) fn arm(strength: f64, hill: bool) -> PyResult<ArmParams> {
    let max = harness::scenario::MAX_STRENGTH;
    if strength.is_finite() && strength > 0.0 && strength <= max {
        Ok(ArmParams::nominal(strength, hill))
    } else {
        Err(PyValueError::new_err(format!(
            "`strength` must be in (0, {max}], got {strength}"
        )))
    }
}

/// The arm's geometry and material (docs/MODEL.md §1, Table I): `rest_length`, `base_radius`,
/// `tip_radius` (m), `youngs_modulus`, `shear_modulus` (Pa), `density` (kg/m³). What another
/// simulator's rod is built from.
#[pyfunction]
pub(crate) fn arm_parameters() -> Vec<(&'static str, f64)> {
    let a = ArmParams::default();
    vec![
        ("rest_length", a.rest_length),
        ("base_radius", a.base_radius),
        ("tip_radius", a.tip_radius),
        ("youngs_modulus", a.youngs_modulus),
        ("shear_modulus", a.shear_modulus),
        ("density", a.density),
    ]
}
