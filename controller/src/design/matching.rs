//! The matching condition (eq. 11) on the discrete points, static (`Fv = 1`):
//!
//! - element `j`: `R_j = EA_j(ν1_j − 1) + W_t Fl(ν1_j − φ κ̄_j) + W_b Fl(ν1_j + φ κ̄_j)
//!   − W_m Fl(1/ν1_j) = 0` (`ν2_j = 0`: the muscles make no shear);
//! - Voronoi point `k`: `R_k = EI_k κ_k + φ (W_b Fl(ν̄1_k + φ κ_k) − W_t Fl(ν̄1_k − φ κ_k)) = 0`,
//!
//! with `W_g` the α-weighted profiles of group `g` at the point, `φ = φ_LM` there, and `κ̄`, `ν̄1`
//! carried between index spaces exactly as in [`crate::model::strain`].
//!
//! Ordered as `x = (κ_0, ν1_0, κ_1, ν1_1, …)`, each equation involves only its neighbours in
//! `x`: the Jacobian is tridiagonal. It is also diagonally dominant (the muscles' slopes
//! `W·Fl'` are a fraction of `EA` and `EI/φ²`), so Newton's method with the Thomas algorithm
//! (no pivoting needed) and a backtracking line search on the scaled residual converges in a few
//! `O(N)` iterations. With Hill off (`Fl ≡ 1`) the system is diagonal and linear: one Newton step
//! from the rest strains is the explicit eq. (18) (Proposition 4.2).
//!
//! The same factorisation gives the design's sensitivities `∂w^d/∂α_i` (the implicit-function
//! theorem), used by the optimiser's gradients.

use crate::Real;
use crate::groups::{GROUPS, LONGITUDINAL};
use crate::model::Strains;
use crate::model::{Activations, Group, Model, MuscleFields, muscle};

/// A pair of the unknowns' ordering: `[κ_j, ν1_j]`, Voronoi point `j` then element `j` (rows
/// `2j` and `2j + 1`).
type Pair<T> = [T; 2];

/// A row of the tridiagonal Jacobian: `[sub, diag, super]`.
type Band<T> = [T; 3];

/// Iteration cap of Newton's method.
const MAX_ITERATIONS: u32 = 50;
/// Halvings of a Newton step before the line search gives up.
const MAX_HALVINGS: u32 = 40;

/// How the matching condition was solved.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MatchReport<const N: usize> {
    /// Newton iterations taken.
    pub iterations: u32,
    /// Per element: its scaled residual `|R_j|/EA_j` is below the tolerance.
    pub element_converged: [bool; N],
    /// Per Voronoi point: its scaled residual `φ|R_k|/EI_k` is below the tolerance.
    pub voronoi_converged: [bool; N],
}

impl<const N: usize> MatchReport<N> {
    /// Whether every point converged.
    pub fn all_converged(&self) -> bool {
        self.element_converged
            .iter()
            .chain(&self.voronoi_converged)
            .all(|&c| c)
    }
}

/// The tolerance on the scaled residuals (dimensionless): 64 machine epsilons.
fn tolerance<T: Real>() -> T {
    T::default_epsilon() * T::lit(64.0)
}

/// `dFl/dν` at `ν` given `Fl(ν)` (0 with Hill off).
fn slope<T: Real>(hill: &muscle::Hill<T>, stretch: T, factor: T) -> T {
    if hill.enabled {
        let x = (stretch - hill.rest_stretch) * hill.inv_width;
        -factor * x * hill.inv_width
    } else {
        T::zero()
    }
}

/// The residuals at `w`, scaled to strains (`R_j/EA_j`, `φ R_k/EI_k`), and, if asked, the
/// tridiagonal Jacobian of the unscaled residuals in the `x` ordering: for row `2j` (Voronoi
/// `j`) and `2j + 1` (element `j`), `[sub, diag, super]`.
fn residual<T: Real, const N: usize>(
    model: &Model<T, N>,
    alpha: &Activations<T>,
    w: &Strains<T, N>,
    scaled: &mut [Pair<T>; N],
    mut jacobian: Option<&mut [Pair<Band<T>>; N]>,
) -> T {
    let hill = model.hill;
    let half = T::lit(0.5);
    let mut merit = T::zero();
    for j in 0..N {
        // Voronoi point j: unknown κ_j, neighbours ν1_{j−1} and ν1_j through ν̄1_j.
        let v = &model.voronoi[j];
        let wv = muscle::group_weights(&model.voronoi_profiles[j], alpha);
        let lever = v.muscle_lever;
        let (s, f) = muscle::voronoi_static(&hill, lever, &w.nu, &w.kappa, j);
        let r = v.bend_stiffness * w.kappa[j] + muscle::couple(lever, wv, f);
        scaled[j][0] = r * lever / v.bend_stiffness;
        if let Some(jac) = jacobian.as_deref_mut() {
            let df = [slope(&hill, s[0], f[0]), slope(&hill, s[1], f[1])];
            let d_kappa = v.bend_stiffness + lever * lever * (wv[1] * df[1] + wv[0] * df[0]);
            let d_nubar = lever * (wv[1] * df[1] - wv[0] * df[0]);
            jac[j][0] = if j == 0 {
                [T::zero(), d_kappa, d_nubar]
            } else {
                [half * d_nubar, d_kappa, half * d_nubar]
            };
        }
        // Element j: unknown ν1_j, neighbours κ_j and κ_{j+1} through κ̄_j.
        let e = &model.elements[j];
        let we = muscle::group_weights(&model.element_profiles[j], alpha);
        let lever = e.muscle_lever;
        let nu1 = w.nu[j][0];
        // The design's shape has no shear (ν2 = 0, set by `solve`).
        let (s, f) = muscle::element_static(&hill, lever, &w.nu, &w.kappa, j);
        let r = e.axial_stiffness * (nu1 - T::one()) + muscle::tension(we, f);
        scaled[j][1] = r / e.axial_stiffness;
        if let Some(jac) = jacobian.as_deref_mut() {
            let df = [
                slope(&hill, s[0], f[0]),
                slope(&hill, s[1], f[1]),
                slope(&hill, s[2], f[2]),
            ];
            let d_nu =
                e.axial_stiffness + we[0] * df[0] + we[1] * df[1] + we[2] * df[2] / (nu1 * nu1);
            let d_kbar = lever * (we[1] * df[1] - we[0] * df[0]);
            jac[j][1] = if j + 1 < N {
                [half * d_kbar, d_nu, half * d_kbar]
            } else {
                [d_kbar, d_nu, T::zero()]
            };
        }
        merit += scaled[j][0] * scaled[j][0] + scaled[j][1] * scaled[j][1];
    }
    merit
}

/// The residuals at `w` under `alpha`, scaled to strains, into `scaled`: `[φ R_k/EI_k,
/// R_j/EA_j]` per point, Voronoi point then element, with `ν2` read as zero (the muscles make
/// no shear). Returns their sum of squares.
#[cfg(feature = "integral")]
pub(crate) fn scaled_residual<T: Real, const N: usize>(
    model: &Model<T, N>,
    alpha: &Activations<T>,
    w: &Strains<T, N>,
    scaled: &mut [Pair<T>; N],
) -> T {
    residual(model, alpha, w, scaled, None)
}

/// Solves the tridiagonal system `J x = rhs` in place (Thomas algorithm; `J` diagonally
/// dominant). Entry `[j][0]` is row `2j`, `[j][1]` row `2j + 1`.
fn solve_tridiagonal<T: Real, const N: usize>(jac: &[Pair<Band<T>>; N], rhs: &mut [Pair<T>; N]) {
    // Row `i` is `jac[i / 2][i % 2]`, indexed in place: a board compiles the re-design for
    // size, where a closure for it stays a call per row.
    let mut diag: [Pair<T>; N] = [[T::zero(); 2]; N];
    let mut prev_diag = T::one();
    let mut prev_super = T::zero();
    let mut prev_rhs = T::zero();
    for i in 0..2 * N {
        let [sub, d, sup] = jac[i / 2][i % 2];
        let m = if i == 0 { T::zero() } else { sub / prev_diag };
        let di = d - m * prev_super;
        let ri = rhs[i / 2][i % 2] - m * prev_rhs;
        diag[i / 2][i % 2] = di;
        rhs[i / 2][i % 2] = ri;
        prev_diag = di;
        prev_super = sup;
        prev_rhs = ri;
    }
    let mut next = T::zero();
    for i in (0..2 * N).rev() {
        let sup = jac[i / 2][i % 2][2];
        let x = (rhs[i / 2][i % 2] - sup * next) / diag[i / 2][i % 2];
        rhs[i / 2][i % 2] = x;
        next = x;
    }
}

/// Solves the matching condition for activations `alpha` into `out`, which is also the
/// starting guess (the rest strains, or a neighbouring design's).
pub fn solve<T: Real, const N: usize>(
    model: &Model<T, N>,
    alpha: &Activations<T>,
    out: &mut Strains<T, N>,
) -> MatchReport<N> {
    for nu in out.nu.iter_mut() {
        nu[1] = T::zero();
    }
    let mut scaled: [Pair<T>; N] = [[T::zero(); 2]; N];
    let mut jac: [Pair<Band<T>>; N] = [[[T::zero(); 3]; 2]; N];
    let mut trial = out.clone();
    let tol = tolerance::<T>();
    let mut iterations = 0;
    let mut merit = residual(model, alpha, out, &mut scaled, Some(&mut jac));
    while iterations < MAX_ITERATIONS && !scaled.iter().flatten().all(|r| r.abs() <= tol) {
        iterations += 1;
        // Newton step: J Δx = −R (unscaled residuals).
        let mut step: [Pair<T>; N] = [[T::zero(); 2]; N];
        for j in 0..N {
            step[j][0] =
                -scaled[j][0] * model.voronoi[j].bend_stiffness / model.voronoi[j].muscle_lever;
            step[j][1] = -scaled[j][1] * model.elements[j].axial_stiffness;
        }
        solve_tridiagonal(&jac, &mut step);
        let mut t = T::one();
        let mut accepted = false;
        for _ in 0..MAX_HALVINGS {
            for j in 0..N {
                trial.kappa[j] = out.kappa[j] + t * step[j][0];
                trial.nu[j][0] = out.nu[j][0] + t * step[j][1];
            }
            let m = residual(model, alpha, &trial, &mut scaled, None);
            if m <= (T::one() - T::lit(1e-4) * t) * merit || m <= tol * tol {
                accepted = true;
                break;
            }
            t *= T::lit(0.5);
        }
        if !accepted {
            break;
        }
        core::mem::swap(out, &mut trial);
        merit = residual(model, alpha, out, &mut scaled, Some(&mut jac));
    }
    residual(model, alpha, out, &mut scaled, None);
    MatchReport {
        iterations,
        element_converged: core::array::from_fn(|j| scaled[j][1].abs() <= tol),
        voronoi_converged: core::array::from_fn(|j| scaled[j][0].abs() <= tol),
    }
}

/// The sensitivities `∂w^d/∂α_i` at a solution `w` of [`solve`] (the implicit-function
/// theorem: `J ∂x/∂α_i = −∂R/∂α_i`): `out[i][j] = [∂κd_j/∂α_i, ∂ν1d_j/∂α_i, ·]` (m⁻¹, 1; κ on
/// the Voronoi points, ν1 on the elements; the third entry is left as it was). `∂ν2d/∂α_i ≡ 0`:
/// muscles make no shear.
pub fn sensitivities<T: Real, const N: usize>(
    model: &Model<T, N>,
    alpha: &Activations<T>,
    w: &Strains<T, N>,
    out: &mut MuscleFields<T, N>,
) {
    let mut scaled: [Pair<T>; N] = [[T::zero(); 2]; N];
    let mut jac: [Pair<Band<T>>; N] = [[[T::zero(); 3]; 2]; N];
    residual(model, alpha, w, &mut scaled, Some(&mut jac));
    // The static Hill factors depend on the group, not the muscle: once per point.
    let hill = model.hill;
    let mut voronoi_factors = [[T::zero(); LONGITUDINAL]; N];
    let mut element_factors = [[T::zero(); GROUPS]; N];
    for j in 0..N {
        let lever = model.voronoi[j].muscle_lever;
        let (_, f) = muscle::voronoi_static(&hill, lever, &w.nu, &w.kappa, j);
        voronoi_factors[j] = [lever * f[0], -lever * f[1]];
        let lever = model.elements[j].muscle_lever;
        let (_, f) = muscle::element_static(&hill, lever, &w.nu, &w.kappa, j);
        element_factors[j] = [-f[0], -f[1], f[2]];
    }
    for (i, d) in out.iter_mut().enumerate() {
        let g = Group::index_of(i);
        let mut rhs: [Pair<T>; N] = [[T::zero(); 2]; N];
        for (j, r) in rhs.iter_mut().enumerate() {
            let p = model.voronoi_profiles[j][i];
            r[0] = match voronoi_factors[j].get(g) {
                Some(&f) => f * p,
                None => T::zero(),
            };
            r[1] = model.element_profiles[j][i] * element_factors[j][g % GROUPS];
        }
        solve_tridiagonal(&jac, &mut rhs);
        for (dj, r) in d.iter_mut().zip(&rhs) {
            dj[0] = r[0];
            dj[1] = r[1];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ArmParams;
    use crate::model::{MUSCLES, strain};

    const N: usize = 50;
    const ALPHA: Activations<f64> = [0.1, 0.7, 0.2, 0.0, 0.0, 0.3, 0.0, 0.4, 0.5, 0.0, 0.2, 0.6];

    fn model(hill: bool) -> Model<f64, N> {
        let mut p = ArmParams::default();
        p.muscles.hill.enabled = hill;
        Model::new(&p).unwrap()
    }

    #[test]
    fn hill_off_is_the_explicit_eq_18() {
        let model = model(false);
        let mut w = Strains::rest();
        let report = solve(&model, &ALPHA, &mut w);
        assert!(report.all_converged());
        assert!(report.iterations <= 2);
        for j in 0..N {
            let g = muscle::group_weights(&model.element_profiles[j], &ALPHA);
            let expect = 1.0 - (g[0] + g[1] - g[2]) / model.elements[j].axial_stiffness;
            assert!((w.nu[j][0] - expect).abs() < 1e-15);
            let g = muscle::group_weights(&model.voronoi_profiles[j], &ALPHA);
            let v = &model.voronoi[j];
            let expect = -v.muscle_lever * (g[1] - g[0]) / v.bend_stiffness;
            assert!((w.kappa[j] - expect).abs() <= 1e-13 * expect.abs().max(1.0));
        }
    }

    #[test]
    fn hill_on_satisfies_every_points_equation() {
        let model = model(true);
        let mut w = Strains::rest();
        let report = solve(&model, &ALPHA, &mut w);
        println!("Hill on: {} Newton iterations", report.iterations);
        assert!(report.all_converged());
        assert!(report.iterations <= 10);
        let hill = model.hill;
        for j in 0..N {
            let e = &model.elements[j];
            let g = muscle::group_weights(&model.element_profiles[j], &ALPHA);
            let kbar = strain::kappa_at_element(&w.kappa, j);
            let s = muscle::element_stretches(e.muscle_lever, w.nu[j], kbar);
            let f = core::array::from_fn(|i| hill.static_factor(s[i]));
            let r = e.axial_stiffness * (w.nu[j][0] - 1.0) + muscle::tension(g, f);
            assert!(r.abs() <= 1e-13 * e.axial_stiffness, "element {j}: {r}");
            let v = &model.voronoi[j];
            let g = muscle::group_weights(&model.voronoi_profiles[j], &ALPHA);
            let s = muscle::longitudinal_stretches(
                v.muscle_lever,
                strain::nu1_at_voronoi(&w.nu, j),
                w.kappa[j],
            );
            let r = v.bend_stiffness * w.kappa[j]
                + muscle::couple(
                    v.muscle_lever,
                    g,
                    [hill.static_factor(s[0]), hill.static_factor(s[1])],
                );
            assert!(
                r.abs() * v.muscle_lever <= 1e-13 * v.bend_stiffness,
                "voronoi {j}: {r}"
            );
        }
        // Hill's Fl < 1 weakens the muscles: less bending than with Hill off.
        let mut w_off = Strains::rest();
        solve(&self::model(false), &ALPHA, &mut w_off);
        let total = |w: &Strains<f64, N>| w.kappa.iter().map(|k| k.abs()).sum::<f64>();
        assert!(total(&w) < total(&w_off));
    }

    /// The sensitivities match central differences of the solution.
    #[test]
    fn sensitivities_match_finite_differences() {
        for hill in [false, true] {
            let model = model(hill);
            let mut w = Strains::rest();
            solve(&model, &ALPHA, &mut w);
            let mut d = [[[0.0; 3]; N]; MUSCLES];
            sensitivities(&model, &ALPHA, &w, &mut d);
            let h = 1e-6;
            for i in 0..MUSCLES {
                let (mut up, mut down) = (ALPHA, ALPHA);
                up[i] += h;
                down[i] -= h;
                let (mut wu, mut wd) = (w.clone(), w.clone());
                solve(&model, &up, &mut wu);
                solve(&model, &down, &mut wd);
                for j in 0..N {
                    let fd = (wu.nu[j][0] - wd.nu[j][0]) / (2.0 * h);
                    assert!(
                        (fd - d[i][j][1]).abs() <= 1e-6 * (1e-3 + fd.abs()),
                        "hill {hill} α{i} ν1_{j}: {fd} vs {}",
                        d[i][j][1]
                    );
                    let fd = (wu.kappa[j] - wd.kappa[j]) / (2.0 * h);
                    assert!(
                        (fd - d[i][j][0]).abs() <= 1e-6 * (1.0 + fd.abs()),
                        "hill {hill} α{i} κ_{j}: {fd} vs {}",
                        d[i][j][0]
                    );
                }
            }
        }
    }
}
