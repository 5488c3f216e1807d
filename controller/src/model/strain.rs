//! Strains and strain rates of a state, and the elastic stress and energy (docs/MODEL.md §2).
//!
//! For element `j` with edge `e_j = r_{j+1} − r_j` (node 0 at the origin) and director
//! `a_j = (cos θ_j, sin θ_j)`, `b_j = (−sin θ_j, cos θ_j)`:
//! `ν1 = a·e/Δs`, `ν2 = b·e/Δs` (dimensionless; rest 1 and 0). At Voronoi point `k`:
//! `κ_k = (θ_k − θ_{k−1})/D_k` in m⁻¹, with `θ_{−1} = 0` the clamped base frame.
//!
//! How one space's strain is carried to the other (used by the muscles' stretch, by the plant,
//! the controller and the static design alike): `κ̄_j = (κ_j + κ_{j+1})/2` at element `j`
//! (`κ̄_{n−1} = κ_{n−1}`), and `ν̄1_k = (ν1_{k−1} + ν1_k)/2` at Voronoi point `k`
//! (`ν̄1_0 = ν1_0`).

use super::{ElementProps, VoronoiProps};
use crate::Real;
use crate::math::{DIM, Rotation, Vector};

/// Directors `(cos θ, sin θ)` of each element from its angle `θ` (rad, counter-clockwise from
/// lab x).
pub fn directors<T: Real>(thetas: &[T], out: &mut [Rotation<T>]) {
    for (d, &theta) in out.iter_mut().zip(thetas) {
        let (s, c) = theta.fast_sin_cos();
        *d = [c, s];
    }
}

/// Strains of a state: `nu[j] = (ν1, ν2)` per element and `kappa[k]` (m⁻¹) per Voronoi point,
/// from free-node positions (m), element directors and angles (rad).
pub fn strains<T: Real>(
    rest_length: T,
    voronoi: &[VoronoiProps<T>],
    positions: &[Vector<T>],
    directors: &[Rotation<T>],
    thetas: &[T],
    nu: &mut [Vector<T>],
    kappa: &mut [T],
) {
    let inv_ds = T::one() / rest_length;
    let mut prev = [T::zero(); DIM];
    let mut prev_theta = T::zero();
    let it = positions.iter().zip(directors).zip(thetas).zip(voronoi);
    for ((((&r, &[c, s]), &theta), v), (nu, kappa)) in it.zip(nu.iter_mut().zip(kappa)) {
        let e = [r[0] - prev[0], r[1] - prev[1]];
        *nu = [
            (c * e[0] + s * e[1]) * inv_ds,
            (c * e[1] - s * e[0]) * inv_ds,
        ];
        *kappa = (theta - prev_theta) * v.inv_length;
        prev = r;
        prev_theta = theta;
    }
}

/// Strain rates of a state: `nu_rate[j] = (ν̇1, ν̇2)` (s⁻¹) per element and `kappa_rate[k]`
/// (m⁻¹ s⁻¹) per Voronoi point, from velocities (m/s), angular velocities (rad/s) and the
/// strains of [`strains`]: `ν̇1 = a·ė/Δs + ω ν2`, `ν̇2 = b·ė/Δs − ω ν1`.
#[allow(clippy::too_many_arguments)]
pub fn strain_rates<T: Real>(
    rest_length: T,
    voronoi: &[VoronoiProps<T>],
    velocities: &[Vector<T>],
    directors: &[Rotation<T>],
    omegas: &[T],
    nu: &[Vector<T>],
    nu_rate: &mut [Vector<T>],
    kappa_rate: &mut [T],
) {
    let inv_ds = T::one() / rest_length;
    let mut prev = [T::zero(); DIM];
    let mut prev_omega = T::zero();
    let it = velocities
        .iter()
        .zip(directors)
        .zip(omegas)
        .zip(voronoi)
        .zip(nu);
    for (((((&v, &[c, s]), &omega), vor), &[nu1, nu2]), (rate, krate)) in
        it.zip(nu_rate.iter_mut().zip(kappa_rate))
    {
        let de = [v[0] - prev[0], v[1] - prev[1]];
        *rate = [
            (c * de[0] + s * de[1]) * inv_ds + omega * nu2,
            (c * de[1] - s * de[0]) * inv_ds - omega * nu1,
        ];
        *krate = (omega - prev_omega) * vor.inv_length;
        prev = v;
        prev_omega = omega;
    }
}

/// A value carried between two neighbouring points, `(a + b)/2`: [`kappa_at_element`] and
/// [`nu1_at_voronoi`] away from the ends.
#[inline(always)]
pub fn carried<T: Real>(a: T, b: T) -> T {
    T::lit(0.5) * (a + b)
}

/// Curvature carried to element `j`: `κ̄_j = (κ_j + κ_{j+1})/2`, `κ̄_{n−1} = κ_{n−1}`.
#[inline]
pub fn kappa_at_element<T: Real>(kappa: &[T], j: usize) -> T {
    match (kappa.get(j), kappa.get(j + 1)) {
        (Some(&a), Some(&b)) => carried(a, b),
        (Some(&a), None) => a,
        _ => T::zero(),
    }
}

/// Axial strain carried to Voronoi point `k`: `ν̄1_k = (ν1_{k−1} + ν1_k)/2`, `ν̄1_0 = ν1_0`.
#[inline]
pub fn nu1_at_voronoi<T: Real>(nu: &[Vector<T>], k: usize) -> T {
    match (k.checked_sub(1).and_then(|p| nu.get(p)), nu.get(k)) {
        (Some(a), Some(b)) => carried(a[0], b[0]),
        (None, Some(b)) => b[0],
        _ => T::one(),
    }
}

/// The elastic stress of strains: `n = (EA(ν1 − 1), GA ν2)` (N) per element and `m = EI κ`
/// (N·m) per Voronoi point.
pub fn elastic_stress<T: Real>(
    elements: &[ElementProps<T>],
    voronoi: &[VoronoiProps<T>],
    nu: &[Vector<T>],
    kappa: &[T],
    stress: &mut [Vector<T>],
    couple: &mut [T],
) {
    for ((n, e), &[nu1, nu2]) in stress.iter_mut().zip(elements).zip(nu) {
        *n = [
            e.axial_stiffness * (nu1 - T::one()),
            e.shear_stiffness * nu2,
        ];
    }
    for ((m, v), &k) in couple.iter_mut().zip(voronoi).zip(kappa) {
        *m = v.bend_stiffness * k;
    }
}

/// Stored elastic energy `V = Σ_j Δs ½(EA(ν1−1)² + GA ν2²) + Σ_k D_k ½ EI κ²`, J.
pub fn elastic_energy<T: Real>(
    rest_length: T,
    elements: &[ElementProps<T>],
    voronoi: &[VoronoiProps<T>],
    nu: &[Vector<T>],
    kappa: &[T],
) -> T {
    let half = T::lit(0.5);
    let mut stretch_shear = T::zero();
    for (e, &[nu1, nu2]) in elements.iter().zip(nu) {
        let d = nu1 - T::one();
        stretch_shear += e.axial_stiffness * d * d + e.shear_stiffness * nu2 * nu2;
    }
    let mut bend = T::zero();
    for (v, &k) in voronoi.iter().zip(kappa) {
        bend += v.length * v.bend_stiffness * k * k;
    }
    half * (rest_length * stretch_shear + bend)
}
