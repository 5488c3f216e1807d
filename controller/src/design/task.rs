//! Task costs `J(α)` (docs/MODEL.md §4, eq. 14), evaluated on the discrete design.
//!
//! `J = V(w^d) + Σ_i ℓ_i μ_grasp(s_i) Φ_grasp(r_i) + μ_tip Φ_tip(r_tip)` with
//! - reach: `Φ_tip = ½|r* − r_tip|²`, `μ_tip = 1e5` (J/m²), `μ_grasp = 0`;
//! - grasp a disc (centre `c`, radius `R`): `Φ_grasp = ||r − c| − R|` with `μ_grasp = 1e5`
//!   (J/m², per metre of arm) on `s ≥ 0.4 L0`, subject to no penetration at every free node,
//!   `R + φ_i − |r_i − c| ≤ 0` (m; docs/MODEL.md's `Ψ` in the form of a clearance).

use crate::Real;
use crate::model::{ArmState, Strains};
use crate::model::{Model, strain};

/// What the design is for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Task<T> {
    /// Bring the tip to `target` (m).
    Reach {
        /// The tip target, m.
        target: [T; 2],
    },
    /// Wrap the distal arm around a disc without penetrating it.
    Grasp {
        /// Disc centre, m.
        centre: [T; 2],
        /// Disc radius, m.
        radius: T,
    },
}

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
    pub tip: [T; 2],
    /// Reach: `|r* − r_tip|`; grasp: the tip's distance from the disc's boundary
    /// `||r_tip − c| − R|`; m.
    pub tip_distance: T,
    /// Grasp: the smallest clearance `|r_i − c| − R − φ_i` over the free nodes (negative inside
    /// the disc); reach: `None`. m.
    pub min_clearance: Option<T>,
}

impl<T: Real> Task<T> {
    /// Evaluates `J` for strains `w` with shape `state` (from [`super::shooting`]).
    pub fn evaluate<const N: usize>(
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
        let tip = state.positions[N - 1];
        match *self {
            Task::Reach { target } => {
                let d = [target[0] - tip[0], target[1] - tip[1]];
                let d2 = d[0] * d[0] + d[1] * d[1];
                Evaluation {
                    cost: energy + T::lit(0.5 * weights.tip) * d2,
                    energy,
                    tip,
                    tip_distance: d2.fast_sqrt(),
                    min_clearance: None,
                }
            }
            Task::Grasp { centre, radius } => {
                let from = T::lit(weights.grasp_from) * model.rest_length * T::lit(N as f64);
                let mut grasp = T::zero();
                let mut clearance = T::max_value().unwrap_or(T::lit(f64::MAX));
                for (r, node) in state.positions.iter().zip(&model.nodes) {
                    let d = distance(*r, centre);
                    if node.s >= from {
                        grasp += node.length * (d - radius).abs();
                    }
                    let c = d - radius - node.radius;
                    clearance = if c < clearance { c } else { clearance };
                }
                Evaluation {
                    cost: energy + T::lit(weights.grasp) * grasp,
                    energy,
                    tip,
                    tip_distance: (distance(tip, centre) - radius).abs(),
                    min_clearance: Some(clearance),
                }
            }
        }
    }

    /// The no-penetration constraints `R + φ_i − |r_i − c| ≤ 0` (m), one per free node, into
    /// `out`; all zero for a reach.
    pub fn constraints<const N: usize>(
        &self,
        model: &Model<T, N>,
        state: &ArmState<T, N>,
        out: &mut [T; N],
    ) {
        match *self {
            Task::Reach { .. } => *out = [T::zero(); N],
            Task::Grasp { centre, radius } => {
                for ((o, r), node) in out.iter_mut().zip(&state.positions).zip(&model.nodes) {
                    *o = radius + node.radius - distance(*r, centre);
                }
            }
        }
    }
}

fn distance<T: Real>(a: [T; 2], b: [T; 2]) -> T {
    let d = [a[0] - b[0], a[1] - b[1]];
    (d[0] * d[0] + d[1] * d[1]).fast_sqrt()
}
