//! Wall time of one plant step at N = 100 (f64), the speed target
//! (`cargo bench -p plant --bench step`).
//!
//! Each case starts from an arm already bent by 0.05 s of activation, so that the step does
//! the work of a real run, and goes back to that state every [`RESTART`] steps: a free arm
//! left to ring down for the millions of steps of a measurement decays into subnormal
//! numbers, whose arithmetic is many times slower, and the figure would depend on how long
//! criterion ran.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use plant::{PlantConfig, Rod};

/// Steps between returns to the bent state (0.1 s of simulated time).
const RESTART: u32 = 10_000;

fn bent_rod(hill: bool, activations: [f64; 12]) -> Rod {
    let mut config = PlantConfig::default();
    config.arm.muscles.hill.enabled = hill;
    let mut rod = Rod::new(config).unwrap();
    let mut u = [0.0; 12];
    u[1] = 0.8;
    u[6] = 0.3;
    u[9] = 0.5;
    rod.set_activations(u).unwrap();
    rod.advance(5_000).unwrap();
    rod.set_activations(activations).unwrap();
    rod
}

fn step(c: &mut Criterion) {
    let mut group = c.benchmark_group("plant_step_n100");
    let active = [0.0, 0.8, 0.0, 0.0, 0.0, 0.0, 0.3, 0.0, 0.0, 0.5, 0.0, 0.0];
    let cases = [
        ("passive", false, [0.0; 12]),
        ("muscles_hill_off", false, active),
        ("muscles_hill_on", true, active),
    ];
    for (name, hill, u) in cases {
        let mut rod = bent_rod(hill, u);
        let start = rod.state().clone();
        let mut steps = 0;
        group.bench_function(name, |b| {
            b.iter(|| {
                steps += 1;
                if steps == RESTART {
                    steps = 0;
                    rod.set_state(start.clone()).unwrap();
                }
                black_box(rod.step()).unwrap()
            })
        });
    }
    group.finish();
}

criterion_group!(benches, step);
criterion_main!(benches);
