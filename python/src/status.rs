//! The Rust status enums as Python enum-like classes (`DesignStatus.CONVERGED`, …), with the
//! names the CLI and `summary.json` print as their `name`.

use pyo3::prelude::*;

/// How a static design's optimisation ended.
#[pyclass(
    module = "cyberoctopus._native",
    eq,
    eq_int,
    frozen,
    rename_all = "SCREAMING_SNAKE_CASE"
)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DesignStatus {
    /// The optimality test held.
    Converged,
    /// A Levenberg–Marquardt solve reached its iteration cap.
    IterationCap,
    /// No step decreased the cost although its model predicted one.
    NoDecrease,
    /// The cost or its predicted decrease was not finite.
    NonFinite,
    /// A grasp's best design penetrates the disc.
    Infeasible,
}

/// Each status beside the controller's.
const DESIGN_STATUSES: [(DesignStatus, controller::design::DesignStatus); 5] = {
    use controller::design::DesignStatus as S;
    [
        (DesignStatus::Converged, S::Converged),
        (DesignStatus::IterationCap, S::IterationCap),
        (DesignStatus::NoDecrease, S::NoDecrease),
        (DesignStatus::NonFinite, S::NonFinite),
        (DesignStatus::Infeasible, S::Infeasible),
    ]
};

impl From<controller::design::DesignStatus> for DesignStatus {
    fn from(s: controller::design::DesignStatus) -> Self {
        DESIGN_STATUSES
            .iter()
            .find(|(_, rust)| *rust == s)
            .map_or(Self::NonFinite, |(status, _)| *status)
    }
}

impl DesignStatus {
    fn rust(self) -> controller::design::DesignStatus {
        DESIGN_STATUSES
            .iter()
            .find(|(status, _)| *status == self)
            .map_or(controller::design::DesignStatus::NonFinite, |(_, rust)| {
                *rust
            })
    }
}

#[pymethods]
impl DesignStatus {
    /// The status as `harness design` and `summary.json` name it (`converged`, …).
    #[getter]
    fn label(&self) -> &'static str {
        self.rust().name()
    }

    /// Whether the design converged.
    #[getter]
    fn converged(&self) -> bool {
        self.rust().converged()
    }
}

/// How the law's box QP ended a control step.
#[pyclass(
    module = "cyberoctopus._native",
    eq,
    eq_int,
    frozen,
    rename_all = "SCREAMING_SNAKE_CASE"
)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum QpStatus {
    /// Converged.
    Converged,
    /// The step's work cap was reached; the answer is the best iterate, in the box.
    IterationCap,
    /// The state was not finite: the last good activations were returned.
    NonFiniteInput,
}

/// Each status beside the controller's.
const QP_STATUSES: [(QpStatus, controller::qp::QpStatus); 3] = {
    use controller::qp::QpStatus as S;
    [
        (QpStatus::Converged, S::Converged),
        (QpStatus::IterationCap, S::IterationCap),
        (QpStatus::NonFiniteInput, S::NonFiniteInput),
    ]
};

impl From<controller::qp::QpStatus> for QpStatus {
    fn from(s: controller::qp::QpStatus) -> Self {
        // `QpStatus` is non-exhaustive; the wire codes any other exit as non-finite input too.
        QP_STATUSES
            .iter()
            .find(|(_, rust)| *rust == s)
            .map_or(Self::NonFiniteInput, |(status, _)| *status)
    }
}

impl QpStatus {
    /// The controller's status.
    pub(crate) fn rust(self) -> controller::qp::QpStatus {
        QP_STATUSES
            .iter()
            .find(|(status, _)| *status == self)
            .map_or(controller::qp::QpStatus::NonFiniteInput, |(_, rust)| *rust)
    }
}

#[pymethods]
impl QpStatus {
    /// The status as `timeseries.csv` names it (`converged`, …).
    #[getter]
    fn label(&self) -> &'static str {
        self.rust().name()
    }
}
