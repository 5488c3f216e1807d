//! The benchmark state shared by `benches/control.rs` and `examples/icount.rs`.

use controller::design::{self, DesignSettings, Task, shooting};
use controller::law::{ArmState, Controller, LawSettings, Strains};
use controller::model::Model;
use controller::{ArmParams, Real};

/// Elements of the benchmarked arm.
pub const N: usize = controller::ELEMENTS;

/// A controller targeting the reach design, and a measured state near (not on) the design, in
/// motion (κ at 80 % of the design's, uniform ω), so that the QP has work to do.
pub fn setup<T: Real>() -> (Controller<T, N>, ArmState<T, N>) {
    let arm = ArmParams::default();
    let model = Model::<f64, N>::new(&arm).unwrap();
    let d = design::design(
        &model,
        Task::reach([0.10, 0.12]),
        &DesignSettings::default(),
    );
    let mut w = d.strains.clone();
    for k in w.kappa.iter_mut() {
        *k *= 0.8;
    }
    let s = shooting::rest_state(&model, &w);
    let cast = |x: f64| T::lit(x);
    let state = ArmState {
        positions: s.positions.map(|r| r.map(cast)),
        velocities: core::array::from_fn(|j| [cast(-0.01 * j as f64 / N as f64), cast(0.02)]),
        thetas: s.thetas.map(cast),
        omegas: [cast(0.5); N],
    };
    let mut c = Controller::<T, N>::new(&arm, LawSettings::default()).unwrap();
    c.set_target(&Strains {
        nu: d.strains.nu.map(|v| v.map(cast)),
        kappa: d.strains.kappa.map(cast),
    })
    .unwrap();
    c.step(&state);
    (c, state)
}
