//! Deterministic instruction counts of the controller's hot paths, under valgrind:
//!
//! ```sh
//! cargo build --release -p controller --example icount
//! valgrind --tool=callgrind --callgrind-out-file=/dev/null target/release/examples/icount step-f32 0
//! valgrind --tool=callgrind --callgrind-out-file=/dev/null target/release/examples/icount step-f32 1000
//! ```
//!
//! The difference of the two totals over 1000 is the instructions of one control step (the
//! set-up, identical in both runs, cancels). `scripts/icount.sh` does this for every case.
//! Cases: `step-f64`, `step-f32` (N = 100, Hill on, warm start), `qp-cold`, `qp-warm`,
//! `design` (one reach design, f64, 4 starts), `redesign-f32` (the firmware's on-board
//! re-design: f32, one start, the mouth target).

use std::hint::black_box;

use controller::ArmParams;
use controller::Real;
use controller::design::{self, DesignSettings, Task};
use controller::model::Model;
use controller::qp::QpSettings;

#[path = "../benches/support/mod.rs"]
mod support;
use support::{N, setup};

fn steps<T: Real>(count: usize) {
    let (mut c, s) = setup::<T>();
    for _ in 0..count {
        black_box(c.step(black_box(&s)));
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (case, count) = match args.as_slice() {
        [_, case, count] => (case.as_str(), count.parse::<usize>().expect("a count")),
        _ => {
            eprintln!("usage: icount step-f64|step-f32|qp-cold|qp-warm|design|redesign-f32 COUNT");
            std::process::exit(2);
        }
    };
    match case {
        "step-f64" => steps::<f64>(count),
        "step-f32" => steps::<f32>(count),
        "qp-cold" | "qp-warm" => {
            let (mut c, s) = setup::<f64>();
            let warm = c.step(&s).activations;
            let start = if case == "qp-warm" { warm } else { [0.0; 12] };
            let problem = c.qp().clone();
            let settings = QpSettings::<f64>::default();
            for _ in 0..count {
                black_box(problem.solve(black_box(&start), &settings));
            }
        }
        "design" => {
            let model = Model::<f64, N>::new(&ArmParams::default()).unwrap();
            for _ in 0..count {
                black_box(design::design(
                    &model,
                    Task::reach([0.10, 0.12]),
                    &DesignSettings::default(),
                ));
            }
        }
        "redesign-f32" => {
            let model = Model::<f32, N>::new(&ArmParams::default()).unwrap();
            let settings = DesignSettings {
                starts: 1,
                ..DesignSettings::default()
            };
            for _ in 0..count {
                black_box(design::design(&model, Task::reach([0.0, 0.04]), &settings));
            }
        }
        other => {
            eprintln!("unknown case {other}");
            std::process::exit(2);
        }
    }
}
