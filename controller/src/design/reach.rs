//! Reach: bring the tip to a target, `J = V + ½ μ_tip |r* − r_tip|²` (docs/MODEL.md §4).

use super::cost::{Evaluation, TaskCost, TaskWeights};
use crate::Real;
use crate::math::Vector;
use crate::model::{ArmState, Model};

/// Bring the tip to `target`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reach<T> {
    /// The tip target, m.
    pub target: Vector<T>,
}

impl<T: Real> TaskCost<T> for Reach<T> {
    fn assess<const N: usize>(
        &self,
        _model: &Model<T, N>,
        weights: &TaskWeights,
        energy: T,
        state: &ArmState<T, N>,
    ) -> Evaluation<T> {
        let tip = state.positions[N - 1];
        let d = [self.target[0] - tip[0], self.target[1] - tip[1]];
        let d2 = d[0] * d[0] + d[1] * d[1];
        Evaluation {
            // Halved in `T`, exactly: the same bits as halving in `f64` first.
            cost: energy + T::lit(0.5) * T::lit(weights.tip) * d2,
            energy,
            tip,
            tip_distance: d2.fast_sqrt(),
            min_clearance: None,
        }
    }

    /// `−μ_tip (r* − r_tip)·∂r_tip/∂α_i`.
    fn tip_gradient(&self, weights: &TaskWeights, tip: Vector<T>, dtip: Vector<T>) -> Option<T> {
        let t = self.target;
        Some(-(T::lit(weights.tip) * ((t[0] - tip[0]) * dtip[0] + (t[1] - tip[1]) * dtip[1])))
    }

    fn tip_curvature(&self, weights: &TaskWeights) -> Option<T> {
        Some(T::lit(weights.tip))
    }
}
