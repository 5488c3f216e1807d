//! Damping (docs/MODEL.md §5), integrated exactly over a step: `v ← v·e^(−γ_i Δt)` per node and
//! `ω ← ω·e^(−γ_j Δt)` per element.

/// The dissipation model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Damping {
    /// A uniform decay rate `γ` (s⁻¹): a force `−γ ρA v` and a couple `−γ ρI ω` per unit
    /// length (PyElastica's `AnalyticalLinearDamper` with a uniform constant). Every
    /// underdamped mode decays at `γ/2`. `rate = 0` turns damping off. The default.
    Uniform {
        /// `γ`, s⁻¹.
        rate: f64,
    },
    /// The paper's `−γ M⁻¹ p` read literally in SI: a force `−c v` per unit length (c in
    /// N·s/m²) and a couple `−c ω` per unit length (c in N·s), so the decay rate is `c/(ρA)` on
    /// nodes and `c/(ρI)` on elements (the paper's `c = 0.02`).
    PerLength {
        /// `c`, N·s/m² for forces and N·s for couples.
        coefficient: f64,
    },
}

impl Default for Damping {
    /// A uniform decay rate of [`Damping::DEFAULT_RATE`].
    fn default() -> Self {
        Self::Uniform {
            rate: Self::DEFAULT_RATE,
        }
    }
}

impl Damping {
    /// The default's uniform decay rate `γ`, s⁻¹: the plant's, `plant simulate`'s and a
    /// scenario's.
    pub const DEFAULT_RATE: f64 = 8.0;

    /// Decay rate (s⁻¹) of a degree of freedom with inertia `inertia` (kg or kg·m²) standing
    /// for `length` (m) of arm.
    pub(crate) fn rate(&self, inertia: f64, length: f64) -> f64 {
        match *self {
            Self::Uniform { rate } => rate,
            Self::PerLength { coefficient } => coefficient * length / inertia,
        }
    }

    /// Whether the coefficient is finite and non-negative.
    pub(crate) fn is_valid(&self) -> bool {
        let x = match *self {
            Self::Uniform { rate } => rate,
            Self::PerLength { coefficient } => coefficient,
        };
        x.is_finite() && x >= 0.0
    }
}
