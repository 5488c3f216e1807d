//! The plant's state as the controller measures it.

use controller::law::ArmState;
use plant::RodState;

/// Copies a plant state of `N` elements into the controller's fixed-size state; `None` if the
/// sizes differ.
pub fn measure<const N: usize>(state: &RodState) -> Option<ArmState<f64, N>> {
    Some(ArmState {
        positions: state.positions.as_slice().try_into().ok()?,
        velocities: state.velocities.as_slice().try_into().ok()?,
        thetas: state.thetas.as_slice().try_into().ok()?,
        omegas: state.omegas.as_slice().try_into().ok()?,
    })
}
