//! The experiments' side of the stack: the static-design command, the closed loop in process
//! or as two processes over iceoryx2 shared memory, the firmware on an emulated board behind
//! a bridge (processor in the loop), the scenarios, and the outputs (CSV, `summary.json`,
//! figures).

#![deny(missing_docs)]

pub mod board;
pub mod brain;
pub mod design;
pub mod error;
pub mod figures;
pub mod grid;
pub mod hil;
pub mod link;
pub mod nodes;
pub mod options;
pub mod perturb;
pub mod pil;
pub mod record;
pub mod report;
pub mod request;
pub mod run;
pub mod scenario;
pub mod sensing;
pub mod setup;
pub mod shared_ram;
pub mod state;
pub mod summary;
pub mod sweep;
pub mod wire;

/// Elements of the plant's arm (docs/MODEL.md §1), and the controller's grid unless a
/// scenario's `controller_elements` says otherwise ([`grid`]).
pub use controller::ELEMENTS;
