//! The static design (docs/MODEL.md §4): from activations α to the desired strains `w^d(α)` and the
//! shape `q^d(α)`, task costs `J(α)`, and our own optimiser of α over `[0, 1]¹²`.
//!
//! - [`matching`]: the matching condition (eq. 11) on the discretisation's own points, with
//!   the muscles' stretch carried between index spaces exactly as plant and law carry it, so
//!   that the design is an exact equilibrium of the discrete closed loop;
//! - [`shooting`]: eq. (1) integrated from the clamp on the discrete points.

pub mod cost;
pub mod grasp;
pub mod matching;
pub mod optimise;
pub mod reach;
pub mod shooting;
pub mod task;

pub use cost::{Evaluation, NodeGradient, TaskCost, TaskWeights};
pub use grasp::Grasp;
pub use optimise::{
    Anytime, Design, DesignSettings, DesignStatus, DesignSummary, DesignWorkspace, MAX_STARTS,
    design, design_anytime_in, design_at, design_in, design_step, design_summary_in,
};
pub use reach::Reach;
pub use task::Task;
