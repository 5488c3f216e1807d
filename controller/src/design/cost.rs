//! Task costs `J(α)` (docs/MODEL.md §4, eq. 14), evaluated on the discrete design, and the
//! trait through which the optimiser sees a task ([`TaskCost`]; one file per task:
//! [`super::reach`], [`super::grasp`]; [`super::task::Task`] holds either).
//!
//! `J = V(w^d) + Σ_i ℓ_i μ_grasp(s_i) Φ_grasp(r_i) + μ_tip Φ_tip(r_tip)` with
//! - reach: `Φ_tip = ½|r* − r_tip|²`, `μ_tip = 1e5` (J/m²), `μ_grasp = 0`;
//! - grasp a disc (centre `c`, radius `R`): `Φ_grasp = ||r − c| − R|` with `μ_grasp = 1e5`
//!   (J/m², per metre of arm) on `s ≥ 0.4 L0`, subject to no penetration at every free node,
//!   `R + φ_i − |r_i − c| ≤ 0` (m; docs/MODEL.md's `Ψ` in the form of a clearance).

use crate::Real;
use crate::math::Vector;
use crate::model::{ArmState, Model, Strains, strain};

/// The weights of eq. (14).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaskWeights {
    /// `μ_tip`, J/m². Default 1e5.
    pub tip: f64,
    /// `μ_grasp`, J/m² (per metre of arm). Default 1e5.
    pub grasp: f64,
    /// Where `μ_grasp` starts, as a fraction of `L0`. Default 0.4.
    pub grasp_from: f64,
}

impl Default for TaskWeights {
    fn default() -> Self {
        Self {
            tip: 1e5,
            grasp: 1e5,
            grasp_from: 0.4,
        }
    }
}

/// A design evaluated against its task.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Evaluation<T> {
    /// `J`, J.
    pub cost: T,
    /// The stored energy `V(w^d)`, J.
    pub energy: T,
    /// The designed tip, m.
    pub tip: Vector<T>,
    /// Reach: `|r* − r_tip|`; grasp: the tip's distance from the disc's boundary
    /// `||r_tip − c| − R|`; m.
    pub tip_distance: T,
    /// Grasp: the smallest clearance `|r_i − c| − R − φ_i` over the free nodes (negative inside
    /// the disc); reach: `None`. m.
    pub min_clearance: Option<T>,
}

/// A design task as the optimiser sees it: the part of `J` beyond the stored energy, its
/// report, its share of the gradient and of the Gauss–Newton model, and optional inequality
/// constraints `c_j ≤ 0` (m, one per free node) that the augmented Lagrangian enforces.
pub trait TaskCost<T: Real> {
    /// Whether the task has constraints (the augmented Lagrangian runs only then).
    fn constrained(&self) -> bool {
        false
    }

    /// `J = energy + ` the task's term, and the task's distances, at the shape `state`.
    fn assess<const N: usize>(
        &self,
        model: &Model<T, N>,
        weights: &TaskWeights,
        energy: T,
        state: &ArmState<T, N>,
    ) -> Evaluation<T>;

    /// The constraints at `state` into `out` (all zero without constraints).
    fn constraints<const N: usize>(
        &self,
        _model: &Model<T, N>,
        _state: &ArmState<T, N>,
        out: &mut [T; N],
    ) {
        *out = [T::zero(); N];
    }

    /// Free node `j`'s share of `∂J/∂α_i`, given its position `r` and `dr = ∂r/∂α_i`, and
    /// `∂c_j/∂α_i` (zero without constraints).
    fn node_gradient<const N: usize>(
        &self,
        _model: &Model<T, N>,
        _weights: &TaskWeights,
        _j: usize,
        _r: Vector<T>,
        _dr: Vector<T>,
    ) -> NodeGradient<T> {
        NodeGradient {
            cost: None,
            constraint: T::zero(),
        }
    }

    /// The tip's share of `∂J/∂α_i`, given the tip `tip` and `dtip = ∂r_tip/∂α_i`.
    fn tip_gradient(&self, _weights: &TaskWeights, _tip: Vector<T>, _dtip: Vector<T>) -> Option<T> {
        None
    }

    /// The weight `μ` of a Gauss–Newton term `μ (∂r_tip/∂α)(∂r_tip/∂α)ᵀ`, if the task's term
    /// is a square of the tip's position.
    fn tip_curvature(&self, _weights: &TaskWeights) -> Option<T> {
        None
    }

    /// Evaluates `J` for strains `w` with shape `state` (from [`super::shooting`]).
    fn evaluate<const N: usize>(
        &self,
        model: &Model<T, N>,
        weights: &TaskWeights,
        w: &Strains<T, N>,
        state: &ArmState<T, N>,
    ) -> Evaluation<T> {
        let energy = strain::elastic_energy(
            model.rest_length,
            &model.elements,
            &model.voronoi,
            &w.nu,
            &w.kappa,
        );
        self.assess(model, weights, energy, state)
    }
}

/// A free node's share of the gradient: of the task's own term (`None` where it has none) and
/// of the node's constraint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NodeGradient<T> {
    /// `∂(task term)/∂α_i` at this node.
    pub cost: Option<T>,
    /// `∂c_j/∂α_i`, m.
    pub constraint: T,
}

/// The distance between two points, m.
pub(super) fn distance<T: Real>(a: Vector<T>, b: Vector<T>) -> T {
    let d = [a[0] - b[0], a[1] - b[1]];
    (d[0] * d[0] + d[1] * d[1]).fast_sqrt()
}
