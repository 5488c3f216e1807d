//! Eq. (1) integrated from the clamp on the discrete points: the shape `q^d` whose discrete
//! strains are exactly `w^d`.
//!
//! `θ_j = θ_{j−1} + D_j κ_j` (θ_{−1} = 0, the base frame), and free node `j`
//! `r_j = r_{j−1} + Δs(ν1_j a_j + ν2_j b_j)` (r_{−1} = 0, the clamped node), the inverse of
//! [`crate::model::strain::strains`].

use crate::Real;
use crate::math::{DIM, Vector};
use crate::model::Model;
use crate::model::{ArmState, Strains};

/// Writes the shape of strains `w` into `positions` (free nodes, m) and `thetas` (rad).
pub fn shoot<T: Real, const N: usize>(
    model: &Model<T, N>,
    w: &Strains<T, N>,
    positions: &mut [Vector<T>; N],
    thetas: &mut [T; N],
) {
    let ds = model.rest_length;
    let mut theta = T::zero();
    let mut r = [T::zero(); DIM];
    for j in 0..N {
        theta += model.voronoi[j].length * w.kappa[j];
        let (s, c) = theta.fast_sin_cos();
        let [nu1, nu2] = w.nu[j];
        r[0] += ds * (nu1 * c - nu2 * s);
        r[1] += ds * (nu1 * s + nu2 * c);
        positions[j] = r;
        thetas[j] = theta;
    }
}

/// The shape of `w` as a state at rest.
pub fn rest_state<T: Real, const N: usize>(
    model: &Model<T, N>,
    w: &Strains<T, N>,
) -> ArmState<T, N> {
    let mut state = ArmState {
        positions: [[T::zero(); DIM]; N],
        velocities: [[T::zero(); DIM]; N],
        thetas: [T::zero(); N],
        omegas: [T::zero(); N],
    };
    shoot(model, w, &mut state.positions, &mut state.thetas);
    state
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ArmParams;
    use crate::model::strain;

    #[test]
    fn shooting_inverts_the_strain_kernel() {
        const N: usize = 20;
        let model = Model::<f64, N>::new(&ArmParams::default()).unwrap();
        let mut w = Strains::rest();
        for j in 0..N {
            w.nu[j] = [1.0 - 0.01 * j as f64, 0.001 * j as f64];
            w.kappa[j] = 5.0 - 0.5 * j as f64;
        }
        let state = rest_state(&model, &w);
        let mut d = [[0.0; 2]; N];
        strain::directors(&state.thetas, &mut d);
        let (mut nu, mut kappa) = ([[0.0; 2]; N], [0.0; N]);
        strain::strains(
            model.rest_length,
            &model.voronoi,
            &state.positions,
            &d,
            &state.thetas,
            &mut nu,
            &mut kappa,
        );
        for j in 0..N {
            assert!((nu[j][0] - w.nu[j][0]).abs() < 1e-13 && (nu[j][1] - w.nu[j][1]).abs() < 1e-13);
            assert!((kappa[j] - w.kappa[j]).abs() < 1e-9);
        }
    }
}
