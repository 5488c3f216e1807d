//! Zero-copy loopback between two real processes over iceoryx2: every state's answer comes
//! back with its sequence number and payload intact, and the counts on both sides match.

use std::process::{Command, Stdio};
use std::time::Duration;

use harness::hil::PlantLink;
use harness::wire::Fill;
use plant::RodState;

/// Starts `harness loopback-echo` under a fresh prefix named `tag`, with `args`, and connects
/// to it.
fn echo(tag: &str, args: &[&str]) -> PlantLink {
    let prefix = format!("cyberoctopus-test/{tag}-{}", std::process::id());
    let child = Command::new(env!("CARGO_BIN_EXE_harness"))
        .args(["loopback-echo", "--prefix", &prefix])
        .args(args)
        .stdin(Stdio::null())
        .spawn()
        .expect("start the echo node");
    PlantLink::connect(
        &prefix,
        Some(child),
        Duration::from_secs(2),
        Duration::from_secs(30),
    )
    .expect("connect")
}

#[test]
fn states_round_trip_between_two_processes() {
    let count_file = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("loopback-{}.count", std::process::id()));
    let mut link = echo("loopback", &["--count-file", count_file.to_str().unwrap()]);
    let arm = controller::ArmParams::default();
    let state = RodState::straight(&arm, harness::ELEMENTS);
    let trips = 20_000u64;
    let mut latencies = Vec::with_capacity(trips as usize);
    for seq in 0..trips {
        let start = std::time::Instant::now();
        let answer = link
            .exchange_with(|m| m.fill(seq, seq as f64 * 1e-3, false, &state), seq)
            .expect("an answer");
        latencies.push(start.elapsed().as_secs_f64() * 1e6);
        assert_eq!(answer.seq, seq);
        assert_eq!(answer.activations, [(seq % 1000) as f64 / 1000.0; 12]);
        assert_eq!(
            answer.error_norm,
            seq as f64 * 1e-3,
            "the echo read the state in place"
        );
    }
    assert_eq!(link.report.rejected, 0);
    link.finish(trips, 0.0);
    let answered: u64 = std::fs::read_to_string(&count_file)
        .expect("count file")
        .trim()
        .parse()
        .unwrap();
    std::fs::remove_file(&count_file).ok();
    assert_eq!(answered, trips, "both sides counted the same messages");
    latencies.sort_by(f64::total_cmp);
    println!(
        "{trips} round trips: p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs",
        latencies[latencies.len() / 2],
        latencies[latencies.len() * 99 / 100],
        latencies[latencies.len() - 1]
    );
}

/// Answers with a wrong sequence number, a NaN or an out-of-range activation are rejected and
/// counted; the right answer that follows is taken.
#[test]
fn bad_answers_are_rejected_and_reported() {
    let mut link = echo("faulty", &["--faulty", "10"]);
    let state = RodState::straight(&controller::ArmParams::default(), harness::ELEMENTS);
    for seq in 0..100u64 {
        let answer = link
            .exchange_with(|m| m.fill(seq, 0.0, false, &state), seq)
            .expect("an answer");
        assert_eq!(answer.seq, seq);
        assert!(answer.activations.iter().all(|u| (0.0..=1.0).contains(u)));
    }
    assert_eq!(
        link.report.rejected, 30,
        "three bad answers to every tenth state"
    );
    assert!(matches!(
        link.report.last_rejection,
        Some(harness::wire::Rejection::Sequence { .. })
    ));
    link.finish(100, 0.0);
}
