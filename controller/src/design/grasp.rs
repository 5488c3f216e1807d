//! Grasp a disc: `J = V + μ_grasp Σ_{s_i ≥ 0.4 L0} ℓ_i ||r_i − c| − R|` subject to no
//! penetration at every free node, `c_i = R + φ_i − |r_i − c| ≤ 0` (m; docs/MODEL.md §4, §6.2).

use super::cost::{Evaluation, NodeGradient, TaskCost, TaskWeights, distance};
use crate::Real;
use crate::math::Vector;
use crate::model::{ArmState, Model};

/// Wrap the distal arm around a disc without penetrating it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grasp<T> {
    /// Disc centre, m.
    pub centre: Vector<T>,
    /// Disc radius, m.
    pub radius: T,
}

impl<T: Real> Grasp<T> {
    /// The rest arclength from which the grasp term counts, m.
    fn from<const N: usize>(model: &Model<T, N>, weights: &TaskWeights) -> T {
        T::lit(weights.grasp_from) * model.rest_length * T::lit(N as f64)
    }
}

impl<T: Real> TaskCost<T> for Grasp<T> {
    fn constrained(&self) -> bool {
        true
    }

    fn assess<const N: usize>(
        &self,
        model: &Model<T, N>,
        weights: &TaskWeights,
        energy: T,
        state: &ArmState<T, N>,
    ) -> Evaluation<T> {
        let from = Self::from(model, weights);
        let mut grasp = T::zero();
        let mut clearance = T::max_value().unwrap_or(T::lit(f64::MAX));
        for (r, node) in state.positions.iter().zip(&model.nodes) {
            let d = distance(*r, self.centre);
            if node.s >= from {
                grasp += node.length * (d - self.radius).abs();
            }
            let c = d - self.radius - node.radius;
            clearance = if c < clearance { c } else { clearance };
        }
        let tip = state.positions[N - 1];
        Evaluation {
            cost: energy + T::lit(weights.grasp) * grasp,
            energy,
            tip,
            tip_distance: (distance(tip, self.centre) - self.radius).abs(),
            min_clearance: Some(clearance),
        }
    }

    fn constraints<const N: usize>(
        &self,
        model: &Model<T, N>,
        state: &ArmState<T, N>,
        out: &mut [T; N],
    ) {
        for ((o, r), node) in out.iter_mut().zip(&state.positions).zip(&model.nodes) {
            *o = self.radius + node.radius - distance(*r, self.centre);
        }
    }

    /// With `d = ∂|r_j − c|/∂α_i`: the grasp term's `μ_grasp ℓ_j sign(|r_j − c| − R) d` from
    /// 0.4 L0 on, and `∂c_j/∂α_i = −d`.
    fn node_gradient<const N: usize>(
        &self,
        model: &Model<T, N>,
        weights: &TaskWeights,
        j: usize,
        r: Vector<T>,
        dr: Vector<T>,
    ) -> NodeGradient<T> {
        let off = [r[0] - self.centre[0], r[1] - self.centre[1]];
        let dist = (off[0] * off[0] + off[1] * off[1]).fast_sqrt();
        let dd = (off[0] * dr[0] + off[1] * dr[1]) / dist;
        let node = &model.nodes[j];
        let cost = (node.s >= Self::from(model, weights)).then(|| {
            let sign = if dist >= self.radius {
                T::one()
            } else {
                -T::one()
            };
            T::lit(weights.grasp) * node.length * sign * dd
        });
        NodeGradient {
            cost,
            constraint: -dd,
        }
    }
}
