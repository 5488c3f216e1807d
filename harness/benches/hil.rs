//! HIL benchmarks (`cargo bench -p harness --bench hil`): the round-trip latency distribution
//! over 100,000 zero-copy trips between two processes, and the reach experiment's wall time in
//! HIL and in-process mode. Prints medians and percentiles (a distribution, not a mean).

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use harness::ELEMENTS;
use harness::hil::PlantLink;
use harness::options::{Mode, RunOptions};
use harness::run;
use harness::scenario::Scenario;
use harness::wire::Fill;

fn percentiles(mut v: Vec<f64>) -> (f64, f64, f64, f64) {
    v.sort_by(f64::total_cmp);
    let at = |q: f64| v[((v.len() - 1) as f64 * q).round() as usize];
    (at(0.5), at(0.99), at(0.999), v[v.len() - 1])
}

fn main() {
    // Round trips against the loopback echo node.
    let prefix = format!("cyberoctopus-bench/{}", std::process::id());
    let child = Command::new(env!("CARGO_BIN_EXE_harness"))
        .args(["loopback-echo", "--prefix", &prefix])
        .stdin(Stdio::null())
        .spawn()
        .expect("start the echo node");
    let mut link = PlantLink::<ELEMENTS>::connect(
        &prefix,
        Some(child),
        Duration::from_secs(1),
        Duration::from_secs(30),
    )
    .unwrap();
    let state = plant::RodState::straight(&controller::ArmParams::default(), harness::ELEMENTS);
    let trips = 100_000u64;
    let mut lat = Vec::with_capacity(trips as usize);
    for seq in 0..trips {
        let t = Instant::now();
        link.exchange_with(|m| m.fill(seq, 0.0, false, &state), seq)
            .unwrap();
        lat.push(t.elapsed().as_secs_f64() * 1e6);
    }
    link.finish(trips, 0.0);
    let (p50, p99, p999, max) = percentiles(lat);
    println!(
        "round trip over {trips} trips: p50 {p50:.2} µs, p99 {p99:.2} µs, p99.9 {p999:.2} µs, max {max:.1} µs"
    );

    // The reach experiment, three runs each way.
    let scenario = Scenario::reach();
    for mode in [Mode::InProcess, Mode::Hil] {
        let walls: Vec<f64> = (0..3)
            .map(|i| {
                let mut opts = RunOptions::new(
                    scenario.control_period,
                    std::env::temp_dir().join(format!("cyberoctopus-bench-{mode:?}-{i}")),
                );
                opts.mode = mode;
                opts.controller_exe = Some(env!("CARGO_BIN_EXE_harness").into());
                run::run(&scenario, &opts).unwrap().wall_s
            })
            .collect();
        let (median, ..) = percentiles(walls.clone());
        println!(
            "reach experiment (4 s simulated), {mode:?}: median wall {median:.3} s over {walls:?}"
        );
    }
}
