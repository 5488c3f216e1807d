//! The firmware's work, the same on every board and on the host: the controller
//! (`Controller<f32, 100>`, Hill on) stepped on arm states recorded from the plant during the
//! reach experiment, with one on-board re-design, every result one JSON line
//! ([`sequence`]); the recorded states ([`reach_states`]); and whole-line output for a
//! semihosting console ([`lines`]). A board crate (`firmware/<board>/`) adds its clock, its
//! instruction counter, its memory map and its output.
#![no_std]

pub mod lines;
#[rustfmt::skip]
pub mod reach_states;
pub mod sequence;
