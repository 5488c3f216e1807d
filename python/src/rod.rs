//! `Rod`: the plant, a planar Cosserat rod with its twelve muscles (docs/MODEL.md §2–§5).

use controller::model::MUSCLES;
use numpy::{PyArray1, PyArray2};
use plant::{Damping, Disc, PlantConfig};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::state::State;
use crate::{arrays, design, errors, view};

/// The simulated arm: `plant simulate`'s parameters, with its defaults (the Rust constants).
///
/// Time advances in steps of `dt`; the activations hold between calls of `set_activations`.
#[pyclass(module = "cyberoctopus._native")]
pub struct Rod {
    inner: plant::Rod,
}

impl Rod {
    /// The plant.
    pub(crate) fn inner(&self) -> &plant::Rod {
        &self.inner
    }
}

#[pymethods]
impl Rod {
    /// A straight rod at rest along +x.
    ///
    /// - `elements`: number of elements N;
    /// - `dt`: time step, s;
    /// - `hill`: Hill's force–length–velocity law;
    /// - `strength`: a uniform scale of both muscle groups' `n_max` (1: the paper's table);
    /// - `damping`: the decay rate γ in s⁻¹ (`damping_form="uniform"`), or the paper's
    ///   per-length coefficient (`"per_length"`, N·s/m² and N·s); 0 turns damping off;
    /// - `tip_force`: an external force on the tip, N (lab frame);
    /// - `disc`: a rigid disc `(x, y, r)` to touch, m.
    #[new]
    #[pyo3(signature = (
        *,
        elements = controller::ELEMENTS,
        dt = PlantConfig::DT,
        hill = true,
        strength = 1.0,
        damping = Damping::DEFAULT_RATE,
        damping_form = "uniform",
        tip_force = None,
        disc = None,
    ))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        elements: usize,
        dt: f64,
        hill: bool,
        strength: f64,
        damping: f64,
        damping_form: &str,
        tip_force: Option<&Bound<'_, PyAny>>,
        disc: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let damping = match damping_form {
            "uniform" => Damping::Uniform { rate: damping },
            "per_length" => Damping::PerLength {
                coefficient: damping,
            },
            other => {
                return Err(PyValueError::new_err(format!(
                    "`damping_form` must be \"uniform\" or \"per_length\", got {other:?}"
                )));
            }
        };
        let tip_force = match tip_force {
            Some(f) => arrays::fixed::<2>("tip_force", f)?,
            None => [0.0; 2],
        };
        let disc = disc
            .map(|d| arrays::fixed::<3>("disc", d))
            .transpose()?
            .map(|[x, y, r]| Disc::new([x, y], r));
        let config = PlantConfig {
            arm: design::arm(strength, hill)?,
            elements,
            dt,
            damping,
            tip_force,
            disc,
            ..PlantConfig::default()
        };
        let inner = plant::Rod::new(config).map_err(errors::plant)?;
        Ok(Self { inner })
    }

    /// Advances `n` time steps (`n·dt` seconds). A blow-up raises `PlantError`; the rod then
    /// holds the state of the failed step.
    #[pyo3(signature = (n = 1))]
    fn step(&mut self, n: u64) -> PyResult<()> {
        self.inner.advance(n).map_err(errors::plant)
    }

    /// Sets the twelve activations (LMt×4, LMb×4, TM×4; each in [0, 1]), held from now on.
    fn set_activations(&mut self, u: &Bound<'_, PyAny>) -> PyResult<()> {
        let u = arrays::fixed::<MUSCLES>("u", u)?;
        if let Some(i) = u.iter().position(|a| !(0.0..=1.0).contains(a)) {
            return Err(PyValueError::new_err(format!(
                "`u` must be in [0, 1]: activation {i} is {}",
                u[i]
            )));
        }
        self.inner.set_activations(u).map_err(errors::plant)
    }

    /// The activations in force, shape `(12,)`.
    #[getter]
    fn activations<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        arrays::row(py, &self.inner.activations())
    }

    /// The state (a copy): what `set_state` takes back.
    #[getter]
    fn state(&self) -> State {
        State {
            inner: self.inner.state().clone(),
        }
    }

    /// Replaces the state (of the same number of elements, finite).
    fn set_state(&mut self, state: &State) -> PyResult<()> {
        self.inner
            .set_state(state.inner.clone())
            .map_err(errors::plant)
    }

    /// Free-node positions, m, shape `(n, 2)`: a read-only view of the rod's own memory, no
    /// copy, that follows the rod as it steps (`state` is a copy; `set_state` writes).
    #[getter]
    fn positions<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        view::vectors(slf, |s| &s.positions)
    }

    /// Free-node velocities, m/s, shape `(n, 2)`: a read-only live view, as `positions`.
    #[getter]
    fn velocities<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        view::vectors(slf, |s| &s.velocities)
    }

    /// Element angles θ, rad, shape `(n,)`: a read-only live view, as `positions`.
    #[getter]
    fn thetas<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        view::scalars(slf, |s| &s.thetas)
    }

    /// Element angular velocities ω, rad/s, shape `(n,)`: a read-only live view.
    #[getter]
    fn omegas<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        view::scalars(slf, |s| &s.omegas)
    }

    /// The tip, m, shape `(2,)`.
    #[getter]
    fn tip<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        arrays::row(py, &self.inner.tip())
    }

    /// Simulated time, s.
    #[getter]
    fn time(&self) -> f64 {
        self.inner.time()
    }

    /// Number of elements N.
    #[getter]
    fn elements(&self) -> usize {
        self.inner.elements()
    }

    /// The time step, s.
    #[getter]
    fn dt(&self) -> f64 {
        self.inner.config().dt
    }

    /// The plant's estimate of its largest stable time step, s.
    #[getter]
    fn stable_dt(&self) -> f64 {
        self.inner.stable_dt()
    }

    /// The muscles' stress at the current state and activations, without the elastic one:
    /// `(tension, couple)`, the tension each element's muscles add along its director (N,
    /// shape `(n,)`, positive pulls) and the couple at each Voronoi point (N·m, shape `(n,)`,
    /// counter-clockwise positive; point 0 is the clamp, point k ≥ 1 node k). What drives
    /// another simulator's rod with this arm's muscles (`cyberoctopus.elastica`).
    fn muscle_stress<'py>(
        &mut self,
        py: Python<'py>,
    ) -> (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>) {
        let (tension, couple) = self.inner.muscle_stress();
        (arrays::row(py, &tension), arrays::row(py, &couple))
    }

    /// Kinetic and elastic energy, J, as `(kinetic, elastic)`.
    fn energy(&self) -> (f64, f64) {
        let e = self.inner.energy();
        (e.kinetic, e.elastic)
    }

    /// The deepest penetration of the disc so far, m (0 without a disc).
    #[getter]
    fn max_penetration(&self) -> f64 {
        self.inner.max_penetration()
    }

    fn __repr__(&self) -> String {
        format!(
            "Rod(elements={}, dt={}, time={})",
            self.inner.elements(),
            self.inner.config().dt,
            self.inner.time()
        )
    }
}
