//! The experiments' side of the stack: the compile-time arm size, the bridge from the plant's
//! state to the controller's, and the static-design command.

#![deny(missing_docs)]

pub mod design;
pub mod state;

/// Elements of the arm the harness runs (the controller's compile-time `N`, MODEL.md §1).
pub const ELEMENTS: usize = 100;
