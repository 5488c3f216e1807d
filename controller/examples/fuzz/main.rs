//! Fuzzes the `f32` law as the firmware runs it (`Controller<f32, 100>`, Hill on) on seeded
//! random states (see `cases.rs`): no panic, every activation finite and in [0, 1], every error
//! norm finite, the QP within its iteration cap.
//!
//! ```sh
//! cargo run --release -p controller --example fuzz -- [STATES] [SEED]
//! ```
//!
//! Defaults: 10⁶ states, seed 1. Prints the tally and exits non-zero on any failure. The
//! work is split over the machine's cores (one controller each, each its own seed stream).

mod cases;

use std::time::Instant;

fn main() {
    let mut args = std::env::args().skip(1);
    let parse = |a: Option<String>, default: u64| match a {
        Some(a) => a.parse().unwrap_or_else(|_| {
            eprintln!("usage: fuzz [STATES] [SEED]  (whole numbers), got {a:?}");
            std::process::exit(2)
        }),
        None => default,
    };
    let count = parse(args.next(), 1_000_000);
    let seed = parse(args.next(), 1);
    let workers = std::thread::available_parallelism().map_or(1, |n| n.get()) as u64;
    let start = Instant::now();
    let tallies: Vec<cases::Tally> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..workers)
            .map(|w| {
                let share = count / workers + u64::from(w < count % workers);
                scope.spawn(move || {
                    let (mut law, targets) = cases::setup();
                    cases::run(&mut law, &targets, seed.wrapping_add(w << 32), share)
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("a fuzz worker panicked"))
            .collect()
    });
    let wall = start.elapsed().as_secs_f64();
    let mut total = cases::Tally {
        range: [f32::INFINITY, f32::NEG_INFINITY],
        ..cases::Tally::default()
    };
    for t in &tallies {
        for k in 0..3 {
            total.states[k] += t.states[k];
            total.statuses[k] += t.statuses[k];
        }
        total.max_iterations = total.max_iterations.max(t.max_iterations);
        total.range = [
            total.range[0].min(t.range[0]),
            total.range[1].max(t.range[1]),
        ];
        total.failures += t.failures;
    }
    let n: u64 = total.states.iter().sum();
    println!(
        "{n} states (realistic {}, special values {}, wild {}), seed {seed}, {workers} workers, \
         {wall:.1} s ({:.1} µs a state)",
        total.states[0],
        total.states[1],
        total.states[2],
        wall * 1e6 * workers as f64 / n.max(1) as f64
    );
    println!(
        "QP status: converged {}, iteration cap {}, non-finite input {}; most iterations {}; \
         activations in [{}, {}]",
        total.statuses[0],
        total.statuses[1],
        total.statuses[2],
        total.max_iterations,
        total.range[0],
        total.range[1]
    );
    println!("failures: {}", total.failures);
    if total.failures > 0 {
        std::process::exit(1);
    }
}
