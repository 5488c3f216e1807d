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

impl From<controller::design::DesignStatus> for DesignStatus {
    fn from(s: controller::design::DesignStatus) -> Self {
        use controller::design::DesignStatus as S;
        match s {
            S::Converged => Self::Converged,
            S::IterationCap => Self::IterationCap,
            S::NoDecrease => Self::NoDecrease,
            S::NonFinite => Self::NonFinite,
            S::Infeasible => Self::Infeasible,
        }
    }
}

impl DesignStatus {
    fn rust(self) -> controller::design::DesignStatus {
        use controller::design::DesignStatus as S;
        match self {
            Self::Converged => S::Converged,
            Self::IterationCap => S::IterationCap,
            Self::NoDecrease => S::NoDecrease,
            Self::NonFinite => S::NonFinite,
            Self::Infeasible => S::Infeasible,
        }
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

impl From<controller::qp::QpStatus> for QpStatus {
    fn from(s: controller::qp::QpStatus) -> Self {
        use controller::qp::QpStatus as S;
        match s {
            S::Converged => Self::Converged,
            S::IterationCap => Self::IterationCap,
            // `QpStatus` is non-exhaustive; the wire codes any other exit as this one too.
            _ => Self::NonFiniteInput,
        }
    }
}

impl QpStatus {
    /// The Rust status.
    pub(crate) fn rust(self) -> controller::qp::QpStatus {
        use controller::qp::QpStatus as S;
        match self {
            Self::Converged => S::Converged,
            Self::IterationCap => S::IterationCap,
            Self::NonFiniteInput => S::NonFiniteInput,
        }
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
