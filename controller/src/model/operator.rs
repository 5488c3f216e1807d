//! The one discrete operator from a material-frame stress field to generalised forces.
//!
//! For stresses `(n1_j, n2_j)` (N) on the elements and couples `m_k` (N·m) on the Voronoi
//! points, the generalised force is minus the derivative of the virtual work
//! `Σ_j Δs (n1_j ν1_j + n2_j ν2_j) + Σ_k D_k m_k κ_k` with the stresses held fixed:
//!
//! - on free node `i` (node `i + 1`): `n_{i+1} − n_i` with `n_j = n1_j a_j + n2_j b_j` the
//!   lab-frame force and `n_n = 0` past the tip (the discrete `∂s n`);
//! - on element `j`: `m_{j+1} − m_j + Δs(ν1_j n2_j − ν2_j n1_j)`, `m_n = 0` (the discrete
//!   `∂s m + ν1 n2 − ν2 n1`).
//!
//! Applied to the elastic stress this is exactly `−∂V/∂q` of the discrete energy
//! ([`super::strain::elastic_energy`]); the plant's elastic forces, the muscles' forces `G_i`
//! and the controller's `δV/δq − δV^d/δq` all go through it, so the discrete matching condition
//! holds exactly.

use crate::Real;
use crate::math::{Rotation, Vector, Wrench};

/// Writes the generalised force of the stress field into `out`, one `[Fx, Fy, τ]` per segment
/// (N, N, N·m; see the crate docs). `directors`, `nu` and `stress` are per element, `couple` per
/// Voronoi point; all slices have the rod's element count.
pub fn generalised_force<T: Real>(
    rest_length: T,
    directors: &[Rotation<T>],
    nu: &[Vector<T>],
    stress: &[Vector<T>],
    couple: &[T],
    out: &mut [Wrench<T>],
) {
    generalised_force_then(rest_length, directors, nu, stress, couple, out, |_, _| {});
}

/// [`generalised_force`], handing each segment `j`'s force to `finish(j, &mut f)` as soon as
/// it is complete (once element `j + 1`'s force is on it), in order, before it is stored in
/// `out[j]`, so that a caller can transform it in the same pass: the control law weights its
/// offset so.
#[inline(always)]
pub fn generalised_force_then<T: Real>(
    rest_length: T,
    directors: &[Rotation<T>],
    nu: &[Vector<T>],
    stress: &[Vector<T>],
    couple: &[T],
    out: &mut [Wrench<T>],
    mut finish: impl FnMut(usize, &mut Wrench<T>),
) {
    let n = shortest([
        out.len(),
        directors.len(),
        nu.len(),
        stress.len(),
        couple.len(),
    ]);
    // Element j's lab-frame force and torque, whose force also lands on segment j − 1.
    let (mut fx0, mut fy0, mut torque0) = (T::zero(), T::zero(), T::zero());
    for j in 0..n {
        let [c, s] = directors[j];
        let [n1, n2] = stress[j];
        let [nu1, nu2] = nu[j];
        let fx = n1 * c - n2 * s;
        let fy = n1 * s + n2 * c;
        let next = if j + 1 < n { couple[j + 1] } else { T::zero() };
        let torque = next - couple[j] + rest_length * (nu1 * n2 - nu2 * n1);
        if j > 0 {
            let mut f = [fx - fx0, fy - fy0, torque0];
            finish(j - 1, &mut f);
            out[j - 1] = f;
        }
        (fx0, fy0, torque0) = (fx, fy, torque);
    }
    if n > 0 {
        let mut f = [-fx0, -fy0, torque0];
        finish(n - 1, &mut f);
        out[n - 1] = f;
    }
}

/// The stress field whose generalised force is `force`: [`generalised_force`] inverted, by
/// summing from the free tip (the operator is a discrete `∂s`, with `n_n = m_n = 0` past the
/// tip). Element `j`'s lab-frame force is `−Σ_{k ≥ j} F_k`, resolved on its directors into
/// `(n1_j, n2_j)`, and Voronoi point `j`'s couple
/// `m_j = m_{j+1} + Δs(ν1_j n2_j − ν2_j n1_j) − τ_j`. Slices as in [`generalised_force`].
pub fn stress_of_force<T: Real>(
    rest_length: T,
    directors: &[Rotation<T>],
    nu: &[Vector<T>],
    force: &[Wrench<T>],
    stress: &mut [Vector<T>],
    couple: &mut [T],
) {
    let n = shortest([
        force.len(),
        directors.len(),
        nu.len(),
        stress.len(),
        couple.len(),
    ]);
    let (mut fx, mut fy, mut next) = (T::zero(), T::zero(), T::zero());
    for j in (0..n).rev() {
        let [c, s] = directors[j];
        let [nu1, nu2] = nu[j];
        fx -= force[j][0];
        fy -= force[j][1];
        let (n1, n2) = (fx * c + fy * s, fy * c - fx * s);
        next += rest_length * (nu1 * n2 - nu2 * n1) - force[j][2];
        stress[j] = [n1, n2];
        couple[j] = next;
    }
}

/// The shortest of the slices' lengths: the elements both operators run over.
fn shortest(lengths: [usize; 5]) -> usize {
    lengths.into_iter().min().unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::super::geometry::{element_props, voronoi_props};
    use super::super::strain::{directors, elastic_energy, elastic_stress, strains};
    use super::*;
    use crate::ArmParams;

    const N: usize = 8;

    /// A bent, stretched and sheared state.
    fn state(h: f64, which: Option<usize>) -> ([[f64; 2]; N], [f64; N]) {
        let mut pos = [[0.0; 2]; N];
        let mut th = [0.0; N];
        for i in 0..N {
            let s = (i + 1) as f64 * 0.025;
            pos[i] = [s * (1.0 + 0.01 * s), 0.3 * s * s + 0.01 * s];
            th[i] = 2.0 * s + 0.05;
        }
        match which {
            Some(w) if w < 2 * N => pos[w / 2][w % 2] += h,
            Some(w) => th[w - 2 * N] += h,
            None => {}
        }
        (pos, th)
    }

    fn energy(h: f64, which: usize) -> f64 {
        let p = ArmParams::default();
        let el: [_; N] = core::array::from_fn(|j| element_props::<f64>(&p, N, j));
        let vo: [_; N] = core::array::from_fn(|k| voronoi_props::<f64>(&p, N, k));
        let (pos, th) = state(h, Some(which));
        let mut d = [[0.0; 2]; N];
        directors(&th, &mut d);
        let (mut nu, mut kappa) = ([[0.0; 2]; N], [0.0; N]);
        strains(
            p.rest_length / N as f64,
            &vo,
            &pos,
            &d,
            &th,
            &mut nu,
            &mut kappa,
        );
        elastic_energy(p.rest_length / N as f64, &el, &vo, &nu, &kappa)
    }

    /// Per element: directors, or strains `(ν1, ν2)`.
    type PerElement = [[f64; 2]; N];

    /// `Δs` and the directors and strains of [`state`]'s unperturbed state.
    fn measured() -> (f64, PerElement, PerElement, [f64; N]) {
        let p = ArmParams::default();
        let ds = p.rest_length / N as f64;
        let vo: [_; N] = core::array::from_fn(|k| voronoi_props::<f64>(&p, N, k));
        let (pos, th) = state(0.0, None);
        let mut d = [[0.0; 2]; N];
        directors(&th, &mut d);
        let (mut nu, mut kappa) = ([[0.0; 2]; N], [0.0; N]);
        strains(ds, &vo, &pos, &d, &th, &mut nu, &mut kappa);
        (ds, d, nu, kappa)
    }

    /// The operator applied to the elastic stress is −∂V/∂q (central differences, 1e-6 rel).
    #[test]
    fn elastic_force_is_minus_the_energy_gradient() {
        let p = ArmParams::default();
        let el: [_; N] = core::array::from_fn(|j| element_props::<f64>(&p, N, j));
        let vo: [_; N] = core::array::from_fn(|k| voronoi_props::<f64>(&p, N, k));
        let (ds, d, nu, kappa) = measured();
        let (mut n, mut m) = ([[0.0; 2]; N], [0.0; N]);
        elastic_stress(&el, &vo, &nu, &kappa, &mut n, &mut m);
        let mut f = [[0.0; 3]; N];
        generalised_force(ds, &d, &nu, &n, &m, &mut f);
        let h = 1e-7;
        for which in 0..3 * N {
            let grad = (energy(h, which) - energy(-h, which)) / (2.0 * h);
            let got = if which < 2 * N {
                f[which / 2][which % 2]
            } else {
                f[which - 2 * N][2]
            };
            assert!(
                (got + grad).abs() <= 1e-6 * grad.abs().max(1e-6),
                "dof {which}: force {got}, -dV/dq {}",
                -grad
            );
        }
    }

    /// [`stress_of_force`] inverts [`generalised_force`]: a stress field through the operator
    /// and back is itself, to round-off.
    #[test]
    fn the_stress_of_a_force_inverts_the_operator() {
        let (ds, d, nu, _) = measured();
        // Stresses of the muscles' order (N) and couples (N·m) of a few per cent of them.
        let n: [[f64; 2]; N] =
            core::array::from_fn(|j| [1e-2 * (j as f64 - 3.0), 2e-3 * (0.7 * j as f64).sin()]);
        let m: [f64; N] = core::array::from_fn(|j| 1e-4 * (1.0 + (0.4 * j as f64).cos()));
        let mut f = [[0.0; 3]; N];
        generalised_force(ds, &d, &nu, &n, &m, &mut f);
        let (mut n2, mut m2) = ([[0.0; 2]; N], [0.0; N]);
        stress_of_force(ds, &d, &nu, &f, &mut n2, &mut m2);
        let worst = (0..N).fold(0.0_f64, |w, j| {
            w.max((n2[j][0] - n[j][0]).abs())
                .max((n2[j][1] - n[j][1]).abs())
                .max((m2[j] - m[j]).abs() * 1e2)
        });
        // Measured 9.5e-18 (N, couples weighed by 1e2 m⁻¹) against stresses up to 5e-2;
        // 1e-16 is 10× that.
        assert!(worst < 1e-16, "{worst:e}");
    }
}
