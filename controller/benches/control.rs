//! Wall time of the controller's hot paths at N = 100 (`cargo bench -p controller`): the
//! control step (f64 and f32, Hill on, warm-started), the QP alone (cold and warm) and the
//! reach design.

use std::hint::black_box;

use controller::ArmParams;
use controller::design::{self, DesignSettings, Task};
use controller::model::Model;
use controller::qp::QpSettings;
use criterion::{Criterion, criterion_group, criterion_main};

#[path = "support/mod.rs"]
mod support;
use support::{N, setup};

fn control_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("control_step_n100_hill_on_warm");
    let (mut c64, s64) = setup::<f64>();
    group.bench_function("f64", |b| b.iter(|| black_box(c64.step(black_box(&s64)))));
    let (mut c32, s32) = setup::<f32>();
    group.bench_function("f32", |b| b.iter(|| black_box(c32.step(black_box(&s32)))));
    group.finish();
}

fn qp(c: &mut Criterion) {
    let (mut ctrl, state) = setup::<f64>();
    let warm = ctrl.step(&state).activations;
    let problem = ctrl.qp().clone();
    let settings = QpSettings::<f64>::default();
    let mut group = c.benchmark_group("qp_arm_gram_f64");
    group.bench_function("cold", |b| {
        b.iter(|| black_box(problem.solve(&[0.0; 12], &settings)))
    });
    group.bench_function("warm", |b| {
        b.iter(|| black_box(problem.solve(&warm, &settings)))
    });
    group.finish();
}

fn reach_design(c: &mut Criterion) {
    let model = Model::<f64, N>::new(&ArmParams::default()).unwrap();
    let mut group = c.benchmark_group("design_reach_n100_hill_on");
    group.sample_size(10);
    group.bench_function("4_starts", |b| {
        b.iter(|| {
            black_box(design::design(
                &model,
                Task::reach([0.10, 0.12]),
                &DesignSettings::default(),
            ))
        })
    });
    group.finish();
}

criterion_group!(benches, control_step, qp, reach_design);
criterion_main!(benches);
