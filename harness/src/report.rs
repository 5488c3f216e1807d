//! What the harness reports and draws of each design task, in one place, so that the run's
//! summary and figures do not match on the task: a new task implements [`TaskReport`] (for
//! the `Task` enum, one more arm here).

use controller::design::{Grasp, Reach, Task};
use controller::math::Vector;

use crate::summary::{REACHED, Target};

/// The harness's view of a design task.
pub trait TaskReport {
    /// The task as `summary.json` writes it.
    fn target(&self) -> Target;

    /// How far a tip at `tip` is from the task's goal, m: the target (reach), the disc's
    /// boundary (grasp).
    fn tip_distance(&self, tip: Vector<f64>) -> f64;

    /// Whether a design that ends `design_distance` (m) from the goal reaches it; `None` where
    /// the question does not apply (a grasp is judged by its clearance and shape).
    fn reached(&self, design_distance: f64) -> Option<bool>;

    /// A point to mark in the arm figure, m.
    fn marker(&self) -> Option<Vector<f64>>;
}

impl TaskReport for Task<f64> {
    fn target(&self) -> Target {
        match *self {
            Task::Reach(Reach { target }) => Target::Reach(target),
            Task::Grasp(Grasp { centre, radius }) => Target::Grasp { centre, radius },
        }
    }

    fn tip_distance(&self, tip: Vector<f64>) -> f64 {
        match *self {
            Task::Reach(Reach { target }) => distance(tip, target),
            Task::Grasp(Grasp { centre, radius }) => (distance(tip, centre) - radius).abs(),
        }
    }

    fn reached(&self, design_distance: f64) -> Option<bool> {
        match self {
            Task::Reach(_) => Some(design_distance <= REACHED),
            Task::Grasp(_) => None,
        }
    }

    fn marker(&self) -> Option<Vector<f64>> {
        match *self {
            Task::Reach(Reach { target }) => Some(target),
            Task::Grasp(_) => None,
        }
    }
}

/// The distance between two points, m.
pub fn distance(a: Vector<f64>, b: Vector<f64>) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}
