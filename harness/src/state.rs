//! The plant's state as the controller measures it: the one conversion from the plant's
//! run-time-sized vectors to the controller's fixed-size layout.

use controller::law::ArmState;
use plant::RodState;

/// Copies a plant state of `N` elements into the controller's layout.
///
/// # Panics
/// If the plant's state does not have `N` elements (the harness builds both with
/// [`crate::ELEMENTS`]; [`measure`] checks first).
pub fn copy_into<const N: usize>(from: &RodState, to: &mut ArmState<f64, N>) {
    to.positions.copy_from_slice(&from.positions);
    to.velocities.copy_from_slice(&from.velocities);
    to.thetas.copy_from_slice(&from.thetas);
    to.omegas.copy_from_slice(&from.omegas);
}

/// The plant state of `N` elements in the controller's layout; `None` if the sizes differ.
pub fn measure<const N: usize>(from: &RodState) -> Option<ArmState<f64, N>> {
    let sizes = [
        from.positions.len(),
        from.velocities.len(),
        from.thetas.len(),
        from.omegas.len(),
    ];
    if sizes != [N; 4] {
        return None;
    }
    let mut to = ArmState::ZERO;
    copy_into(from, &mut to);
    Some(to)
}

/// `from` rounded to single precision into `to`, as a sensor with `f32` output (or a board's
/// bridge) gives it.
pub fn to_single<const N: usize>(from: &ArmState<f64, N>, to: &mut ArmState<f32, N>) {
    let round = |v: [f64; 2]| v.map(|x| x as f32);
    for (t, f) in to.positions.iter_mut().zip(&from.positions) {
        *t = round(*f);
    }
    for (t, f) in to.velocities.iter_mut().zip(&from.velocities) {
        *t = round(*f);
    }
    for (t, f) in to.thetas.iter_mut().zip(&from.thetas) {
        *t = *f as f32;
    }
    for (t, f) in to.omegas.iter_mut().zip(&from.omegas) {
        *t = *f as f32;
    }
}
