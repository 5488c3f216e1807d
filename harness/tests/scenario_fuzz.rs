//! The scenario parser on random mutations of the shipped scenarios: every mutant is either
//! refused with a clear error (one of the documented kinds, with a message) or valid, and a
//! valid one builds its plant, designs every phase and runs its first control periods with
//! finite activations in [0, 1]. Never a panic.

use std::collections::HashSet;

use harness::ELEMENTS;
use harness::brain::Brain;
use harness::scenario::{Scenario, ScenarioError};
use harness::setup::Setup;
use harness::wire::{Fill, StateMsg};
use plant::Rod;

const SHIPPED: [&str; 2] = [
    include_str!("../../scenarios/reach.toml"),
    include_str!("../../scenarios/grasp.toml"),
];

/// Replacements for a value: extremes, wrong types, malformed syntax.
const VALUES: [&str; 16] = [
    "0",
    "-1",
    "1e308",
    "-1e308",
    "nan",
    "inf",
    "-0.0",
    "1e-300",
    "\"x\"",
    "[]",
    "true",
    "[1.0]",
    "[0.1, 0.2, 0.3]",
    "{}",
    "0x10",
    "1_000",
];

/// xorshift64: the mutations are reproducible.
struct Rng(u64);

impl Rng {
    fn below(&mut self, n: usize) -> usize {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 % n as u64) as usize
    }
}

/// One random edit of `text`: a value replaced, a line deleted, duplicated or swapped, a
/// character inserted, or a span deleted.
fn mutate(text: &str, rng: &mut Rng) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    let i = rng.below(lines.len());
    match rng.below(6) {
        0 => {
            if let Some(eq) = lines[i].find('=') {
                let value = VALUES[rng.below(VALUES.len())];
                lines[i] = format!("{}= {value}", &lines[i][..eq]);
            }
        }
        1 => {
            lines.remove(i);
        }
        2 => {
            let line = lines[i].clone();
            lines.insert(i, line);
        }
        3 => {
            let j = rng.below(lines.len());
            lines.swap(i, j);
        }
        4 => {
            let chars: Vec<char> = lines[i].chars().collect();
            let at = rng.below(chars.len() + 1);
            let c = ['[', ']', '"', '=', '#', '.', '-', 'e', '9', ',', '\n', '{'][rng.below(12)];
            lines[i] = chars[..at].iter().chain([&c]).chain(&chars[at..]).collect();
        }
        _ => {
            let chars: Vec<char> = lines[i].chars().collect();
            let a = rng.below(chars.len() + 1);
            let b = a + rng.below(chars.len() + 1 - a);
            lines[i] = chars[..a].iter().chain(&chars[b..]).collect();
        }
    }
    lines.join("\n")
}

/// A valid scenario's first `periods` control periods, in process: finite activations in the
/// box, or a clear plant error.
fn first_periods(scenario: &Scenario, periods: u64) {
    let setup = Setup::of(scenario);
    let mut rod = match Rod::new(setup.plant.clone()) {
        Ok(rod) => rod,
        Err(e) => {
            assert!(!e.to_string().is_empty());
            return;
        }
    };
    let mut brain = Brain::<ELEMENTS>::new(&setup.controller, &setup.schedule);
    let mut msg = Box::new(StateMsg::ZERO);
    for k in 0..periods.min(setup.clock.periods) {
        msg.fill(k, rod.time(), false, rod.state());
        let act = brain.answer(&msg);
        assert!(
            act.activations
                .iter()
                .all(|u| u.is_finite() && (0.0..=1.0).contains(u)),
            "{scenario:?}: {act:?}"
        );
        rod.set_activations(act.activations).unwrap();
        if let Err(e) = rod.advance(setup.clock.hold) {
            assert!(!e.to_string().is_empty());
            return;
        }
    }
}

#[test]
fn mutated_scenarios_are_refused_clearly_or_run() {
    let mut rng = Rng(0x5ca1_ab1e);
    let mut valid = HashSet::new();
    let (mut refused, mut ran) = (0, 0);
    for k in 0..4000 {
        let mut text = SHIPPED[k % 2].to_owned();
        for _ in 0..1 + rng.below(3) {
            text = mutate(&text, &mut rng);
        }
        match Scenario::parse(&text) {
            Err(e) => {
                refused += 1;
                let message = e.to_string();
                assert!(
                    matches!(e, ScenarioError::Parse(_) | ScenarioError::Invalid(_))
                        && message.len() > 20,
                    "{text:?}: {message}"
                );
            }
            // Running takes designs; one run for each distinct valid scenario, at most 40.
            Ok(s) if valid.len() < 40 && valid.insert(format!("{s:?}")) => {
                first_periods(&s, 20);
                ran += 1;
            }
            Ok(_) => {}
        }
    }
    println!("4000 mutants: {refused} refused, {ran} distinct valid ones run");
    assert!(refused > 1000 && ran > 10, "{refused} refused, {ran} run");
}
