//! The tasks this crate defines, as one value: [`Task`] holds a [`Reach`] or a [`Grasp`] and
//! is a [`TaskCost`] by handing each call to the task it holds.

use super::cost::{Evaluation, NodeGradient, TaskCost, TaskWeights};
use super::grasp::Grasp;
use super::reach::Reach;
use crate::Real;
use crate::math::Vector;
use crate::model::{ArmState, Model};

/// What the design is for: one of the tasks this crate defines (a new task implements
/// [`TaskCost`] and may join this enum).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Task<T> {
    /// Bring the tip to a target.
    Reach(Reach<T>),
    /// Wrap the distal arm around a disc without penetrating it.
    Grasp(Grasp<T>),
}

impl<T> Task<T> {
    /// Bring the tip to `target` (m).
    pub const fn reach(target: Vector<T>) -> Self {
        Self::Reach(Reach { target })
    }

    /// Grasp the disc of `centre` and `radius` (m).
    pub const fn grasp(centre: Vector<T>, radius: T) -> Self {
        Self::Grasp(Grasp { centre, radius })
    }
}

/// Evaluates `$call` with `$t` bound to the task's own value ([`Reach`] or [`Grasp`]).
macro_rules! dispatch {
    ($task:expr, $t:ident => $call:expr) => {
        match $task {
            Task::Reach($t) => $call,
            Task::Grasp($t) => $call,
        }
    };
}

impl<T: Real> TaskCost<T> for Task<T> {
    fn constrained(&self) -> bool {
        dispatch!(self, t => t.constrained())
    }

    fn assess<const N: usize>(
        &self,
        model: &Model<T, N>,
        weights: &TaskWeights,
        energy: T,
        state: &ArmState<T, N>,
    ) -> Evaluation<T> {
        dispatch!(self, t => t.assess(model, weights, energy, state))
    }

    fn constraints<const N: usize>(
        &self,
        model: &Model<T, N>,
        state: &ArmState<T, N>,
        out: &mut [T; N],
    ) {
        dispatch!(self, t => t.constraints(model, state, out));
    }

    fn node_gradient<const N: usize>(
        &self,
        model: &Model<T, N>,
        weights: &TaskWeights,
        j: usize,
        r: Vector<T>,
        dr: Vector<T>,
    ) -> NodeGradient<T> {
        dispatch!(self, t => t.node_gradient(model, weights, j, r, dr))
    }

    fn tip_gradient(&self, weights: &TaskWeights, tip: Vector<T>, dtip: Vector<T>) -> Option<T> {
        dispatch!(self, t => t.tip_gradient(weights, tip, dtip))
    }

    fn tip_curvature(&self, weights: &TaskWeights) -> Option<T> {
        dispatch!(self, t => t.tip_curvature(weights))
    }
}
