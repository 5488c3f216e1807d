//! The firmware's law (`Controller<f32, 100>`, Hill on) on 10⁵ seeded random states: realistic
//! shapes with perturbations of every scale, entries replaced by NaN, ±∞, huge and subnormal
//! values, and states of arbitrary magnitudes (`examples/fuzz/cases.rs`; the example runs 10⁶
//! and more). No panic; every activation finite and in [0, 1]; the QP within its cap.

#[path = "../examples/fuzz/cases.rs"]
mod cases;

#[test]
fn the_f32_law_survives_random_states() {
    let (mut law, targets) = cases::setup();
    let count = 100_000;
    let tally = cases::run(&mut law, &targets, 0x5eed, count);
    println!("{tally:?}");
    assert_eq!(tally.states.iter().sum::<u64>(), count);
    assert_eq!(
        tally.failures, 0,
        "first failure at state {:?}",
        tally.first_failure
    );
    // Every kind reached the QP's three exits' worth of cases: the special values must have
    // driven some answers through the non-finite path, and realistic states through the solve.
    assert!(tally.statuses[0] > count / 4, "{:?}", tally.statuses);
    assert!(tally.statuses[2] > 0, "{:?}", tally.statuses);
    assert!(tally.range[0] >= 0.0 && tally.range[1] <= 1.0);
}
