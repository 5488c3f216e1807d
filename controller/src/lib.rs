//! The no_std half of the CyberOctopus stack: the discrete arm model shared with the plant
//! simulator (geometry, strains, muscles and the one stress → generalised-force operator).
//!
//! Everything here runs without `std` and without an allocator. Sizes that the controller
//! carries are const generics; the physics kernels take slices, so that the host plant (with a
//! run-time element count) and the firmware (with a compile-time one) run the same code.
//!
//! # Index spaces
//! A rod of `n` elements of rest length `Δs = L0 / n` has
//! - `n` **free nodes**: free node `i` is node `i + 1`, at rest arclength `s = (i + 1)Δs`; node 0
//!   is clamped at the origin and carries no state;
//! - `n` **elements**: element `j` joins node `j` and node `j + 1`, centred at `s = (j + ½)Δs`;
//! - `n` **Voronoi points**: point `k ≥ 1` sits at node `k` between elements `k − 1` and `k`
//!   (domain length `Δs`); point `0` is the clamp, between the base frame (θ = 0) and element 0
//!   (domain length `Δs / 2`).
//!
//! Generalised forces live on `n` **segments**: segment `j` pairs free node `j` (node `j + 1`,
//! force in N along lab x and y) with element `j` (torque in N·m, counter-clockwise positive).
//!
//! Units are SI throughout (m, kg, s, N, Pa).
#![no_std]
#![deny(missing_docs)]
#![warn(clippy::std_instead_of_core, clippy::alloc_instead_of_core)]
// No panics on data: no unwrap, expect or explicit panics outside the tests.
#![cfg_attr(
    not(test),
    deny(
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::panic,
        clippy::todo,
        clippy::unimplemented,
        clippy::unreachable
    )
)]

#[cfg(test)]
#[macro_use]
extern crate std;

pub mod design;
pub mod estimate;
pub mod groups;
#[cfg(feature = "integral")]
pub mod integral;
pub mod law;
pub mod math;
pub mod model;
pub mod params;
pub mod qp;
pub mod real;
#[cfg(feature = "integral")]
pub mod trim;

pub use params::{
    ArmParams, BOARD_PROFILE_CUTOFF, HillParams, MuscleParams, PROFILE_CUTOFF, ParamError,
};

/// The arm's default number of elements N (docs/MODEL.md §1): the plant's default, the
/// harness's controller and the firmware's.
pub const ELEMENTS: usize = 100;

/// Defines [`GRIDS`] and [`at_grid!`] from one list of the grids below [`ELEMENTS`] (the
/// leading `$` lets the inner macro name its own metavariables).
macro_rules! grids {
    ($d:tt [$($g:literal),+]) => {
        /// The controller grids the stack builds: the divisors of [`ELEMENTS`] from 10 up, so
        /// that a controller of any of them sees the plant at plant nodes (the harness's
        /// `controller_elements`, the PIL firmware's `CYBEROCTOPUS_CONTROLLER_ELEMENTS`).
        pub const GRIDS: [usize; [$($g),+].len() + 1] = [$($g,)+ ELEMENTS];

        /// Calls the generic function `f::<NC>(args…)` with `NC` the run-time grid `nc`, one
        /// of [`GRIDS`](crate::GRIDS) (a caller checks it first; any other value gets
        /// [`ELEMENTS`](crate::ELEMENTS)): each grid is built in, since sizes are const
        /// generics.
        #[macro_export]
        macro_rules! at_grid {
            ($d nc:expr, $d f:ident ( $d ($d arg:expr),* $d (,)? )) => {
                match $d nc {
                    $($g => $d f::<$g>($d ($d arg),*),)+
                    _ => $d f::<{ $crate::ELEMENTS }>($d ($d arg),*),
                }
            };
        }
    };
}

grids!($ [10, 20, 25, 50]);

pub use real::Real;
