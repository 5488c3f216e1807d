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
//! re-design: f32, one start, the mouth target); with `--features integral`, `trim-f32` (one
//! move of the tip's trim on the board's arm at 25 elements, a 20 % weaker arm's rest) and
//! `rest-f32` (the rest strains the trim's prediction starts from, same arm, after a step).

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
        #[cfg(feature = "integral")]
        "trim-f32" => board::trim_moves(count),
        #[cfg(feature = "integral")]
        "rest-f32" => board::rests(count),
        other => {
            eprintln!("unknown case {other}");
            std::process::exit(2);
        }
    }
}

/// The board's cases: its arm, in `f32`, at its default grid.
#[cfg(feature = "integral")]
mod board {
    use std::hint::black_box;

    use controller::ArmParams;
    use controller::design::{self, Design, DesignSettings, DesignWorkspace, Task};
    use controller::design::{matching, shooting};
    use controller::law::{Controller, LawSettings, Strains};
    use controller::model::{MUSCLES, Model};
    use controller::trim::{PERIODS, TipTrim};

    /// The board's default grid.
    const N: usize = 25;
    const TARGET: [f32; 2] = [0.10, 0.12];

    fn arm(strength: f64) -> ArmParams {
        ArmParams::nominal_in::<f32>(strength, true).for_board()
    }

    /// The model's reach design, and the strains of an arm 20 % weaker at rest under it.
    fn designed() -> (Model<f32, N>, Design<f32, N>, Strains<f32, N>) {
        let model = Model::<f32, N>::new(&arm(1.0)).unwrap();
        let weaker = Model::<f32, N>::new(&arm(0.8)).unwrap();
        let d = design::design(&model, Task::reach(TARGET), &DesignSettings::default());
        let mut w = Strains::rest();
        let _ = matching::solve(&weaker, &d.alpha, &mut w);
        (model, d, w)
    }

    pub fn trim_moves(count: usize) {
        let (model, d, w) = designed();
        let tip = shooting::rest_state(&model, &w).positions[N - 1];
        let mut fields = Box::new([[[0.0; 3]; N]; MUSCLES]);
        let mut ws = Box::new(DesignWorkspace::EMPTY);
        let mut trim = TipTrim::new(12.0, 1e-3);
        trim.start(&d.alpha, TARGET);
        for _ in 0..count {
            ws.strains_mut().clone_from(black_box(&w));
            trim.update(
                &model,
                black_box(tip),
                [0.0; 2],
                PERIODS,
                &mut ws,
                &mut fields,
            );
        }
        black_box(trim.largest());
    }

    pub fn rests(count: usize) {
        let (model, d, w) = designed();
        let mut law = Controller::<f32, N>::new(&arm(1.0), LawSettings::default()).unwrap();
        law.set_target(&d.strains).unwrap();
        law.step(&shooting::rest_state(&model, &w));
        let mut rest = Strains::ZERO;
        for _ in 0..count {
            black_box(law.rest_strains(black_box(&mut rest)));
        }
    }
}
