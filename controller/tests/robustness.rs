//! No panics on data, shown on the firmware's configuration (`f32`, `N = 100`, Hill on): the law
//! on arbitrary states (NaN, infinities, huge and tiny values, arbitrary shapes) and targets,
//! and the re-design on arbitrary tasks. Every answer is finite and inside [0, 1].
//!
//! (The controller's crate denies `unwrap`, `expect` and explicit panics by lint; its indexing
//! is into fixed-size arrays by counters bounded by their lengths. These properties check the
//! rest: that no data drives an index, a division or a loop bound out of its range.)

use controller::ArmParams;
use controller::design::{DesignSettings, DesignWorkspace, Task};
use controller::law::{ArmState, Controller, LawSettings, Strains};
use proptest::prelude::*;

const N: usize = 100;

/// Any f32, weighted towards the values that break arithmetic.
fn scalar() -> impl Strategy<Value = f32> {
    prop_oneof![
        4 => -1.0f32..1.0,
        1 => Just(f32::NAN),
        1 => Just(f32::INFINITY),
        1 => Just(f32::NEG_INFINITY),
        1 => Just(0.0f32),
        1 => prop::num::f32::ANY,
        1 => Just(1e30f32),
        1 => Just(1e-40f32),
    ]
}

fn law() -> Box<Controller<f32, N>> {
    let mut law = Box::new(Controller::EMPTY);
    law.init(&ArmParams::default(), LawSettings::default())
        .expect("default parameters are valid");
    law
}

fn in_unit_box(u: &[f32]) -> bool {
    u.iter().all(|v| v.is_finite() && (0.0..=1.0).contains(v))
}

/// A bent arm in motion, then `edits` entries overwritten with arbitrary values.
fn state(curvature: f32, edits: &[(usize, f32)]) -> ArmState<f32, N> {
    let ds = 0.2 / N as f32;
    let mut s = ArmState::ZERO;
    let (mut x, mut y, mut theta) = (0.0f32, 0.0f32, 0.0f32);
    for j in 0..N {
        theta += curvature * ds;
        x += ds * theta.cos();
        y += ds * theta.sin();
        s.positions[j] = [x, y];
        s.thetas[j] = theta;
        s.velocities[j] = [0.01 * j as f32, -0.02];
        s.omegas[j] = 0.3;
    }
    for &(at, v) in edits {
        let at = at % (6 * N);
        match at / N {
            0 => s.positions[at % N][0] = v,
            1 => s.positions[at % N][1] = v,
            2 => s.velocities[at % N][0] = v,
            3 => s.velocities[at % N][1] = v,
            4 => s.thetas[at % N] = v,
            _ => s.omegas[at % N] = v,
        }
    }
    s
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn law_answers_any_state_inside_the_box(
        curvature in -40.0f32..40.0,
        edits in prop::collection::vec((0usize..6 * N, scalar()), 0..8),
        scale in scalar(),
    ) {
        let mut law = law();
        let mut target = Strains::rest();
        for (j, k) in target.kappa.iter_mut().enumerate() {
            *k = if scale.is_finite() { scale * 10.0 * j as f32 / N as f32 } else { scale };
        }
        let _ = law.set_target(&target);
        for s in [state(curvature, &[]), state(curvature, &edits), state(curvature * 2.0, &[])] {
            let act = law.step(&s);
            prop_assert!(in_unit_box(&act.activations), "{:?}", act);
            prop_assert!(act.error_norm.is_finite(), "{:?}", act);
        }
    }

    #[test]
    fn redesign_answers_any_reach_inside_the_box(x in scalar(), y in scalar()) {
        let mut law = law();
        let mut workspace = Box::new(DesignWorkspace::EMPTY);
        let settings = DesignSettings { starts: 1, max_iterations: 30, ..DesignSettings::default() };
        let d = law.redesign(Task::reach([x, y]), &settings, &mut workspace);
        prop_assert!(in_unit_box(&d.alpha), "{:?}", d.alpha);
        let act = law.step(&state(10.0, &[]));
        prop_assert!(in_unit_box(&act.activations), "{:?}", act);
    }
}
