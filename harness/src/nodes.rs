//! The peers a plant talks to over a transport, apart from the transport itself: the
//! controller node, and a loopback echo node for transport tests and latency benchmarks.

use controller::model::MUSCLES;

use crate::brain::Brain;
use crate::hil;
use crate::link::LinkError;
use crate::scenario::Scenario;
use crate::setup::{ControllerSetup, Schedule, Setup};
use crate::wire::{ActuationMsg, CountsMsg, IntegralMsg, StateMsg};

/// The controller node: designs the scenario's phases, then answers states under `prefix`
/// until the plant sends its last one or goes away (it exits cleanly, with `Ok`, in both
/// cases); returns the number of states answered.
pub fn controller_node(prefix: &str, scenario: &Scenario) -> Result<u64, LinkError> {
    let Setup {
        controller,
        schedule,
        ..
    } = Setup::of(scenario);
    controller::at_grid!(controller.grid, serve_at(prefix, &controller, &schedule))
}

/// The controller node on a grid of `N` elements.
fn serve_at<const N: usize>(
    prefix: &str,
    controller: &ControllerSetup,
    schedule: &Schedule,
) -> Result<u64, LinkError> {
    let mut brain = Brain::<N>::new(controller, schedule);
    hil::serve(prefix, |msg| [brain.answer(msg)])
}

/// A loopback peer: answers each state `seq` with every activation set to
/// `(seq mod 1000)/1000` (and the state's time as `error_norm`). With `faulty = K > 0`, every
/// K-th state is first answered wrongly three times — a NaN activation, an activation of 2,
/// and the previous state's sequence number — before the right answer, so that the plant's
/// rejection of bad messages can be tested.
pub fn echo_node(prefix: &str, faulty: u64) -> Result<u64, LinkError> {
    hil::serve(prefix, |msg| echo(msg, faulty))
}

/// The echo node's answers to `msg`.
fn echo(msg: &StateMsg, faulty: u64) -> Vec<ActuationMsg> {
    let good = ActuationMsg {
        seq: msg.seq,
        activations: [(msg.seq % 1000) as f64 / 1000.0; MUSCLES],
        error_norm: msg.time,
        status: 0,
        iterations: 0,
        instructions: 0,
        estimator_instructions: 0,
        period_instructions: 0,
        sensing: CountsMsg::default(),
        integral: IntegralMsg::ZERO,
    };
    if faulty == 0 || msg.seq % faulty != faulty - 1 {
        return vec![good];
    }
    let mut nan = good;
    nan.activations[5] = f64::NAN;
    let mut high = good;
    high.activations[0] = 2.0;
    let stale = ActuationMsg {
        seq: msg.seq.wrapping_sub(1),
        ..good
    };
    vec![nan, high, stale, good]
}
