//! The plant: a planar Cosserat rod simulator of the CyberOctopus muscular arm
//! (docs/MODEL.md §2, §3 and §5).
//!
//! The rod's model (geometry, strains, muscles and the stress → generalised-force operator) is
//! the controller crate's [`controller::model`], so plant and controller evaluate the same
//! discrete physics. This crate adds what only a simulator needs: the state, position-Verlet
//! time stepping with exact-exponential damping, an external tip load, penalty contact with a
//! rigid disc and blow-up detection.
//!
//! ```
//! use plant::{PlantConfig, Rod};
//!
//! let mut rod = Rod::new(PlantConfig::default()).unwrap();
//! let mut u = [0.0; 12];
//! u[1] = 1.0; // LMt at 0.4 L0: the arm curls counter-clockwise
//! rod.set_activations(u).unwrap();
//! rod.advance(50_000).unwrap(); // 0.5 s
//! assert!(rod.tip()[1] > 0.0);
//! ```
#![deny(missing_docs)]

pub mod args;
pub mod contact;
pub mod damping;
pub mod error;
mod hill;
pub mod rod;
mod rotation;

pub use contact::Disc;
pub use damping::Damping;
pub use error::PlantError;
pub use rod::{Energy, PlantConfig, Rod, RodState};
