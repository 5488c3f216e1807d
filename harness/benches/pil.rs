//! Processor-in-the-loop benchmark (`cargo bench -p harness --bench pil`): the full reach and
//! grasp with the firmware on QEMU's mps2-an386, three runs each, after the mailbox's own round
//! trip (10,000 requests the board answers without work). Prints the wall time of the
//! closed loop and of the whole command (medians), and the board's figures, which are the same
//! in every run (instruction counts are deterministic): instructions per control step (p50,
//! p99, max), the on-board re-designs' instructions, the stack's high-water mark and the RAM
//! used. Needs `qemu-system-arm` and the `thumbv7em-none-eabihf` target.

use harness::options::{self, Mode, RunOptions};
use harness::run;
use harness::scenario::Scenario;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    // The transport alone: the mailbox's round trip to the emulated board, no step.
    let firmware = harness::pil::firmware(None, harness::ELEMENTS, harness::pil::Features::NONE)
        .expect("the firmware builds");
    let mut trips = harness::pil::echo_round_trips(&firmware, 10_000).expect("the board echoes");
    trips.sort_by(f64::total_cmp);
    let at = |q: f64| trips[((trips.len() - 1) as f64 * q).round() as usize] * 1e6;
    println!(
        "mailbox round trip (bridge ⇄ shared RAM ⇄ board, no step) over {} trips: p50 {:.1} µs, \
         p99 {:.1} µs, max {:.1} µs",
        trips.len(),
        at(0.5),
        at(0.99),
        at(1.0)
    );

    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
    for name in ["reach.toml", "grasp.toml"] {
        let scenario = Scenario::load(&root.join(name)).expect("a bundled scenario");
        let mut loops = Vec::new();
        let mut totals = Vec::new();
        let mut last = None;
        for i in 0..3 {
            let mut opts = RunOptions::new(
                scenario.control_period,
                std::env::temp_dir().join(format!("cyberoctopus-bench-pil-{name}-{i}")),
            );
            opts.mode = Mode::Pil;
            opts.stall = options::DEFAULT_PIL_STALL;
            opts.controller_exe = Some(env!("CARGO_BIN_EXE_harness").into());
            let summary = run::run(&scenario, &opts).expect("a PIL run");
            loops.push(summary.wall_s);
            totals.push(summary.total_wall_s);
            last = Some(summary);
        }
        let summary = last.expect("three runs");
        let board = summary
            .board
            .expect("a PIL summary has the board's figures");
        let i = board.instructions;
        println!(
            "{} (PIL, {:.1} s simulated): loop wall {:.2} s, command {:.2} s (medians of {loops:.2?}); \
             instructions per step p50 {}, p99 {}, max {}; re-designs {:?}; stack {} B; RAM {} B",
            scenario.name,
            summary.simulated_s,
            median(loops.clone()),
            median(totals),
            i.p50,
            i.p99,
            i.max,
            board.redesign_instructions,
            board.stack_high_water_bytes,
            board.ram_used_bytes
        );
    }
}
