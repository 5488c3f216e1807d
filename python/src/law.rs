//! `Controller` and `Step`: the energy-shaping law (docs/MODEL.md §5) on the plant's grid,
//! holding a design's strains.

use controller::integral::{IntegralSettings, Observer};
use controller::law::{self, LawSettings};
use controller::math::WRENCH;
use controller::model::ArmState;
use harness::ELEMENTS;
use numpy::PyArray1;
use plant::Damping;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::arrays;
use crate::design::Design;
use crate::state::State;
use crate::status::QpStatus;

/// The law for the design's arm, holding its strains `w^d`: `step(state)` answers a state of
/// `ELEMENTS` elements with activations, as the harness's controller does each control period.
#[pyclass(module = "cyberoctopus._native")]
pub struct Controller {
    law: Box<law::Controller<f64, ELEMENTS>>,
    state: Box<ArmState<f64, ELEMENTS>>,
    /// The integral action's observer, if it is on.
    observer: Option<Box<Observer<f64, ELEMENTS>>>,
}

#[pymethods]
impl Controller {
    /// The law for `design` (its arm: Hill on or off, its strength), with the couple
    /// densities' weight `couple_weight` (w_θ, 1/m²) in the L2 product.
    ///
    /// `integral`, a gain K in 1/s, turns on the integral action (docs/MODEL.md §8, a
    /// scenario's `[integral]`): a disturbance observer on the arm's momentum whose estimate
    /// the law cancels, for steps `period` s apart on an arm whose model damps at `damping`
    /// 1/s.
    #[new]
    #[pyo3(signature = (
        design,
        *,
        couple_weight = LawSettings::<f64>::default().couple_weight,
        integral = None,
        period = 1e-3,
        damping = Damping::DEFAULT_RATE,
    ))]
    fn new(
        design: &Design,
        couple_weight: f64,
        integral: Option<f64>,
        period: f64,
        damping: f64,
    ) -> PyResult<Self> {
        if !(couple_weight.is_finite() && couple_weight > 0.0) {
            return Err(PyValueError::new_err(format!(
                "`couple_weight` must be positive, got {couple_weight}"
            )));
        }
        let observer = integral
            .map(|gain| observer(gain, period, damping))
            .transpose()?;
        let settings = LawSettings {
            couple_weight,
            ..LawSettings::default()
        };
        let mut law = Box::new(
            law::Controller::new(&design.arm, settings)
                .map_err(|e| PyValueError::new_err(format!("invalid arm parameters: {e}")))?,
        );
        law.set_target(&design.inner.strains)
            .map_err(|_| PyValueError::new_err("the design's strains are not finite"))?;
        Ok(Self {
            law,
            state: Box::new(ArmState::ZERO),
            observer,
        })
    }

    /// Holds another design's strains from now on (the phase switch of a run).
    fn set_design(&mut self, design: &Design) -> PyResult<()> {
        self.law
            .set_target(&design.inner.strains)
            .map_err(|_| PyValueError::new_err("the design's strains are not finite"))
    }

    /// The integral action's estimate now, its largest entry (N or N·m), and how many times
    /// a NaN or a runaway restarted it: `(largest, resets)`, or `None` with it off.
    #[getter]
    fn integral(&self) -> Option<(f64, u32)> {
        self.observer.as_ref().map(|o| (o.largest(), o.resets()))
    }

    /// One control step: the activations for `state` (a `State` of `ELEMENTS` elements).
    fn step(&mut self, state: &State) -> PyResult<Step> {
        let s = &state.inner;
        if s.thetas.len() != ELEMENTS {
            return Err(PyValueError::new_err(format!(
                "`state` must have {ELEMENTS} elements (the controller's grid), got {}",
                s.thetas.len()
            )));
        }
        self.state.positions.copy_from_slice(&s.positions);
        self.state.velocities.copy_from_slice(&s.velocities);
        self.state.thetas.copy_from_slice(&s.thetas);
        self.state.omegas.copy_from_slice(&s.omegas);
        let act = self.law.step(&self.state);
        if let Some(observer) = &mut self.observer {
            let mut force = [[0.0; WRENCH]; ELEMENTS];
            self.law.model_force(&act.activations, &mut force);
            let r = observer.update(self.law.model(), &self.state, &force);
            self.law.set_disturbance(Some(r));
        }
        Ok(Step {
            activations: act.activations,
            error_norm: act.error_norm,
            status: act.status.into(),
            iterations: act.iterations,
        })
    }
}

/// The observer of gain `gain` (1/s), checked as a scenario's `[integral]` is.
fn observer(gain: f64, period: f64, damping: f64) -> PyResult<Box<Observer<f64, ELEMENTS>>> {
    let positive = |name: &str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(PyValueError::new_err(format!(
                "`{name}` must be positive, got {v}"
            )))
        }
    };
    let max = harness::scenario::IntegralSpec::MAX_GAIN;
    if gain > max {
        return Err(PyValueError::new_err(format!(
            "`integral` = {gain} 1/s must be at most {max}"
        )));
    }
    let settings = IntegralSettings {
        gain: positive("integral", gain)?,
        period: positive("period", period)?,
        damping: if damping.is_finite() && damping >= 0.0 {
            damping
        } else {
            return Err(PyValueError::new_err(format!(
                "`damping` must be at least 0, got {damping}"
            )));
        },
    };
    Ok(Box::new(Observer::new(settings)))
}

/// What one control step answered.
#[pyclass(module = "cyberoctopus._native", frozen)]
pub struct Step {
    activations: controller::model::Activations<f64>,
    /// `‖e(u)‖` at the answer, N/√m.
    #[pyo3(get)]
    error_norm: f64,
    /// How the QP ended.
    #[pyo3(get)]
    status: QpStatus,
    /// The QP's iterations.
    #[pyo3(get)]
    iterations: u32,
}

#[pymethods]
impl Step {
    /// The activations, shape `(12,)`, finite and in [0, 1].
    #[getter]
    fn activations<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        arrays::row(py, &self.activations)
    }

    fn __repr__(&self) -> String {
        format!(
            "Step(status={}, error_norm={:.4e})",
            self.status.rust().name(),
            self.error_norm
        )
    }
}
