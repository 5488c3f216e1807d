//! The CyberOctopus firmware's board-independent part: the controller
//! (`Controller<f32, 100>`, Hill on) stepped on arm states recorded from the plant during the
//! reach experiment, with one on-board re-design, every result one JSON line
//! ([`sequence`]); the recorded states ([`reach_states`]); whole-line output for a
//! semihosting console ([`lines`]); and, on bare-metal targets, what every Cortex-M board
//! shares ([`cortex`]: the instruction counter, RAM use, exit); the board's side of PIL runs
//! ([`pil`]), its anytime re-design ([`redesign`]) and tip's trim ([`trim`], with the
//! `trim` feature), and the model the law and that re-design share ([`shared_model`]). A board crate (`firmware/<board>/`) adds its clock, its memory
//! map and its main loop.
#![no_std]

#[cfg(target_os = "none")]
pub mod cortex;
pub mod lines;
pub mod pil;
#[rustfmt::skip]
pub mod reach_states;
pub mod redesign;
pub mod sequence;
pub mod shared_model;
#[cfg(feature = "trim")]
pub mod trim;
