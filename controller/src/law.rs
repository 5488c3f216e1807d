//! The energy-shaping control law (MODEL.md §4, eqs. 15–17).
//!
//! Each step, from a measured state `q, p` and the desired strains `w^d`:
//!
//! - `G_i(q, p)`: muscle `i`'s stress at unit activation through the model's operator;
//! - `b = δV^d/δq − δV/δq`, the operator applied to the desired elastic stress
//!   `σ^d = (EA(ν1d − 1), GA ν2d, EI κd)`, so that `e(u) = Σ_i G_i u_i + b` (eq. 15);
//! - the box QP `min ½ uᵀĜu − zᵀu`, `u ∈ [0,1]¹²`, with `Ĝ_ij = ⟨G_i, G_j⟩`,
//!   `z_i = −⟨G_i, b⟩` (eqs. 16–17), solved by [`crate::qp`] warm-started from the last `u`;
//! - `‖e(u)‖`, computed from the residual itself (no cancellation).
//!
//! `⟨g, h⟩ = ∫ (g_x h_x + g_y h_y + w_θ g_θ h_θ) ds` over force densities (node force over its
//! arm length `ℓ_i`) and couple densities (element torque over `Δs`); `w_θ` in m⁻² (default
//! 1e4: equal weights in cm, MODEL.md §4). `‖e‖` is then in N/√m.
//!
//! Each muscle's force vanishes outside its profile's support ([`muscle::PROFILE_CUTOFF`]),
//! so `G_i` and the products are only formed on that window of segments.

use nalgebra::{SMatrix, SVector};

use crate::model::{MUSCLES, Model, muscle, operator, strain};
use crate::qp::{BoxQp, QpSettings, QpStatus};
use crate::{ArmParams, ParamError, Real};

/// A measured state of the arm (see the crate docs for the index spaces).
#[derive(Clone, Debug, PartialEq)]
pub struct ArmState<T, const N: usize> {
    /// Free-node positions, m (lab frame, base at the origin).
    pub positions: [[T; 2]; N],
    /// Free-node velocities, m/s.
    pub velocities: [[T; 2]; N],
    /// Element angles θ, rad (counter-clockwise from lab x).
    pub thetas: [T; N],
    /// Element angular velocities, rad/s.
    pub omegas: [T; N],
}

impl<T: Real, const N: usize> ArmState<T, N> {
    /// Whether every entry is finite.
    pub fn is_finite(&self) -> bool {
        self.positions
            .iter()
            .chain(&self.velocities)
            .flatten()
            .chain(&self.thetas)
            .chain(&self.omegas)
            .all(|v| v.is_finite())
    }
}

/// Desired strains `w^d`: `(ν1d, ν2d)` per element and `κd` (m⁻¹) per Voronoi point.
#[derive(Clone, Debug, PartialEq)]
pub struct Strains<T, const N: usize> {
    /// `(ν1, ν2)` per element.
    pub nu: [[T; 2]; N],
    /// `κ` per Voronoi point, m⁻¹.
    pub kappa: [T; N],
}

impl<T: Real, const N: usize> Strains<T, N> {
    /// The rest strains (straight, unstretched).
    pub fn rest() -> Self {
        Self {
            nu: [[T::one(), T::zero()]; N],
            kappa: [T::zero(); N],
        }
    }
}

/// Settings of the law.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LawSettings<T> {
    /// `w_θ`, the couple densities' weight in the L2 product, m⁻². Default 1e4.
    pub couple_weight: f64,
    /// The QP's settings.
    pub qp: QpSettings<T>,
}

impl<T: Real> Default for LawSettings<T> {
    fn default() -> Self {
        Self {
            couple_weight: 1e4,
            qp: QpSettings::for_precision(),
        }
    }
}

/// What one control step returns.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Actuation<T> {
    /// The activations, finite and in [0, 1].
    pub activations: [T; MUSCLES],
    /// `‖e(u)‖` at these activations, N/√m (the last good value if the input was bad).
    pub error_norm: T,
    /// The QP's status (`NonFiniteInput` if the state was not finite).
    pub status: QpStatus,
    /// The QP's iterations.
    pub iterations: u32,
}

/// The controller for an arm of `N` elements in precision `T`.
///
/// Holds every state-independent field (the model, the product weights, each muscle's window)
/// and its work arrays, so that [`Controller::step`] neither allocates nor copies large
/// matrices. Its size is about `(12·3 + 20)·N` scalars (≈ 23 KB for `f32`, `N = 100`).
#[derive(Clone, Debug)]
pub struct Controller<T: Real, const N: usize> {
    model: Model<T, N>,
    settings: LawSettings<T>,
    /// Square roots of the L2 product's weights per segment entry: `√(1/ℓ_j)` for the force
    /// components (m^-½), `√(w_θ/Δs)` for the torque (m^-3/2). The forces `G_i` and the offset
    /// `b` are stored scaled by them, so that every product is a plain dot product.
    sqrt_weights: [[T; 3]; N],
    /// Segments `[start, end)` where `G_i` may be non-zero.
    windows: [(usize, usize); MUSCLES],
    desired_stress: [[T; 2]; N],
    desired_couple: [T; N],
    directors: [[T; 2]; N],
    nu: [[T; 2]; N],
    kappa: [T; N],
    nu_rate: [[T; 2]; N],
    kappa_rate: [T; N],
    element_factors: [[T; 3]; N],
    voronoi_factors: [[T; 2]; N],
    stress: [[T; 2]; N],
    couple: [T; N],
    offset: [[T; 3]; N],
    forces: [[[T; 3]; N]; MUSCLES],
    qp: BoxQp<T, MUSCLES>,
    last: Actuation<T>,
}

impl<T: Real, const N: usize> Controller<T, N> {
    /// Builds the controller for validated parameters, with the rest strains as the target.
    pub fn new(params: &ArmParams, settings: LawSettings<T>) -> Result<Self, ParamError> {
        if !(settings.couple_weight.is_finite() && settings.couple_weight > 0.0) {
            return Err(ParamError::NotPositive("couple_weight"));
        }
        let model = Model::<T, N>::new(params)?;
        let windows = core::array::from_fn(|i| {
            let nonzero = |j: usize| {
                model.element_profiles[j][i] != T::zero()
                    || model.voronoi_profiles[j][i] != T::zero()
            };
            let first = (0..N).find(|&j| nonzero(j)).unwrap_or(0);
            let last = (0..N).rev().find(|&j| nonzero(j)).map_or(0, |j| j + 1);
            // The operator puts an element's force on the node before it, too.
            (first.saturating_sub(1), last)
        });
        let ds = model.rest_length;
        // The rest strains' elastic stress is zero: the initial target is the straight arm.
        Ok(Self {
            sqrt_weights: core::array::from_fn(|j| {
                let f = (T::one() / model.nodes[j].length).sqrt();
                [f, f, (T::lit(settings.couple_weight) / ds).sqrt()]
            }),
            windows,
            settings,
            desired_stress: [[T::zero(); 2]; N],
            desired_couple: [T::zero(); N],
            directors: [[T::one(), T::zero()]; N],
            nu: [[T::one(), T::zero()]; N],
            kappa: [T::zero(); N],
            nu_rate: [[T::zero(); 2]; N],
            kappa_rate: [T::zero(); N],
            element_factors: [[T::one(); 3]; N],
            voronoi_factors: [[T::one(); 2]; N],
            stress: [[T::zero(); 2]; N],
            couple: [T::zero(); N],
            offset: [[T::zero(); 3]; N],
            forces: [[[T::zero(); 3]; N]; MUSCLES],
            qp: BoxQp {
                h: SMatrix::zeros(),
                z: SVector::zeros(),
                lo: SVector::zeros(),
                hi: SVector::repeat(T::one()),
            },
            last: Actuation {
                activations: [T::zero(); MUSCLES],
                error_norm: T::zero(),
                status: QpStatus::Converged,
                iterations: 0,
            },
            model,
        })
    }

    /// The model the law evaluates.
    pub fn model(&self) -> &Model<T, N> {
        &self.model
    }

    /// Sets the desired strains `w^d` (from the static design). Non-finite entries are
    /// rejected and the previous target kept.
    pub fn set_target(&mut self, target: &Strains<T, N>) -> Result<(), QpStatus> {
        let finite = target
            .nu
            .iter()
            .flatten()
            .chain(&target.kappa)
            .all(|v| v.is_finite());
        if !finite {
            return Err(QpStatus::NonFiniteInput);
        }
        strain::elastic_stress(
            &self.model.elements,
            &self.model.voronoi,
            &target.nu,
            &target.kappa,
            &mut self.desired_stress,
            &mut self.desired_couple,
        );
        Ok(())
    }

    /// One control step. Never fails: a non-finite state returns the last good activations
    /// with status [`QpStatus::NonFiniteInput`].
    pub fn step(&mut self, state: &ArmState<T, N>) -> Actuation<T> {
        if !state.is_finite() {
            return Actuation {
                status: QpStatus::NonFiniteInput,
                iterations: 0,
                ..self.last
            };
        }
        self.measure(state);
        self.muscle_forces();
        self.assemble();
        let solution = self.qp.solve(&self.last.activations, &self.settings.qp);
        let error_norm = self.error_norm(&solution.x);
        let actuation = Actuation {
            activations: solution.x,
            error_norm: if error_norm.is_finite() {
                error_norm
            } else {
                self.last.error_norm
            },
            status: solution.status,
            iterations: solution.iterations,
        };
        if solution.status != QpStatus::NonFiniteInput {
            self.last = actuation;
        }
        actuation
    }

    /// `‖e(u)‖` at the state of the last step for activations `u`, N/√m.
    pub fn error_norm(&self, u: &[T; MUSCLES]) -> T {
        let mut e = self.offset;
        for ((g, &(a, b)), &ui) in self.forces.iter().zip(&self.windows).zip(u) {
            for (ej, gj) in e[a..b].iter_mut().zip(&g[a..b]) {
                ej[0] += ui * gj[0];
                ej[1] += ui * gj[1];
                ej[2] += ui * gj[2];
            }
        }
        let flat = e.as_flattened();
        dot(flat, flat).sqrt()
    }

    /// The Gram matrix `Ĝ` and linear term `z` of the last step's QP.
    pub fn qp(&self) -> &BoxQp<T, MUSCLES> {
        &self.qp
    }

    /// Directors, strains, rates and the offset `b = operator(σ^d)` at the state.
    fn measure(&mut self, state: &ArmState<T, N>) {
        let ds = self.model.rest_length;
        for (d, &theta) in self.directors.iter_mut().zip(&state.thetas) {
            let (s, c) = theta.fast_sin_cos();
            *d = [c, s];
        }
        strain::strains(
            ds,
            &self.model.voronoi,
            &state.positions,
            &self.directors,
            &state.thetas,
            &mut self.nu,
            &mut self.kappa,
        );
        operator::generalised_force(
            ds,
            &self.directors,
            &self.nu,
            &self.desired_stress,
            &self.desired_couple,
            &mut self.offset,
        );
        scale(&mut self.offset, &self.sqrt_weights);
        let hill = self.model.hill;
        if !hill.enabled {
            return;
        }
        strain::strain_rates(
            ds,
            &self.model.voronoi,
            &state.velocities,
            &self.directors,
            &state.omegas,
            &self.nu,
            &mut self.nu_rate,
            &mut self.kappa_rate,
        );
        for j in 0..N {
            let lever = self.model.elements[j].muscle_lever;
            let stretch = muscle::element_stretches(
                lever,
                self.nu[j],
                strain::kappa_at_element(&self.kappa, j),
            );
            let rate = muscle::element_stretch_rates(
                lever,
                self.nu[j],
                self.nu_rate[j],
                strain::kappa_at_element(&self.kappa_rate, j),
            );
            self.element_factors[j] = core::array::from_fn(|g| hill.factor(stretch[g], rate[g]));
            let lever = self.model.voronoi[j].muscle_lever;
            let stretch = muscle::voronoi_stretches(
                lever,
                strain::nu1_at_voronoi(&self.nu, j),
                self.kappa[j],
            );
            let rate = muscle::voronoi_stretches(
                lever,
                strain::nu1_at_voronoi(&self.nu_rate, j),
                self.kappa_rate[j],
            );
            self.voronoi_factors[j] = core::array::from_fn(|g| hill.factor(stretch[g], rate[g]));
        }
    }

    /// `G_i` of every muscle on its window.
    fn muscle_forces(&mut self) {
        let ds = self.model.rest_length;
        for i in 0..MUSCLES {
            let (a, b) = self.windows[i];
            let group = muscle::Group::of(i) as usize;
            let mut unit = [T::zero(); 3];
            unit[group] = T::one();
            for j in a..b {
                let ef = self.element_factors[j];
                let vf = self.voronoi_factors[j];
                let pe = self.model.element_profiles[j][i];
                let pv = self.model.voronoi_profiles[j][i];
                let w = [unit[0] * pe, unit[1] * pe, unit[2] * pe];
                self.stress[j] = [muscle::tension(w, ef), T::zero()];
                let w = [unit[0] * pv, unit[1] * pv, unit[2] * pv];
                self.couple[j] = muscle::couple(self.model.voronoi[j].muscle_lever, w, vf);
            }
            operator::generalised_force(
                ds,
                &self.directors[a..b],
                &self.nu[a..b],
                &self.stress[a..b],
                &self.couple[a..b],
                &mut self.forces[i][a..b],
            );
            scale(&mut self.forces[i][a..b], &self.sqrt_weights[a..b]);
        }
    }

    /// `Ĝ` and `z` from the (scaled) muscle forces and offset, on the windows' overlaps.
    fn assemble(&mut self) {
        for i in 0..MUSCLES {
            let (ai, bi) = self.windows[i];
            let gi = &self.forces[i];
            self.qp.z[i] = -dot(
                gi[ai..bi].as_flattened(),
                self.offset[ai..bi].as_flattened(),
            );
            for k in i..MUSCLES {
                let (ak, bk) = self.windows[k];
                let (lo, hi) = (ai.max(ak), bi.min(bk));
                let hik = if lo < hi {
                    dot(
                        gi[lo..hi].as_flattened(),
                        self.forces[k][lo..hi].as_flattened(),
                    )
                } else {
                    T::zero()
                };
                self.qp.h[(i, k)] = hik;
                self.qp.h[(k, i)] = hik;
            }
        }
    }
}

/// Multiplies each segment's entries by its weights' square roots.
fn scale<T: Real>(values: &mut [[T; 3]], sqrt_weights: &[[T; 3]]) {
    for (v, w) in values.iter_mut().zip(sqrt_weights) {
        v[0] *= w[0];
        v[1] *= w[1];
        v[2] *= w[2];
    }
}

/// `a·b` with four accumulators, so that the additions do not wait on each other.
fn dot<T: Real>(a: &[T], b: &[T]) -> T {
    let mut acc = [T::zero(); 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        acc[0] += x[0] * y[0];
        acc[1] += x[1] * y[1];
        acc[2] += x[2] * y[2];
        acc[3] += x[3] * y[3];
    }
    for (x, y) in ra.iter().zip(rb) {
        acc[0] += *x * *y;
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::design::{matching, shooting};

    const N: usize = 100;

    /// `max_i |u_i − α_i|`.
    fn deviation<T: Real>(u: &[T; 12], alpha: &[T; 12]) -> T {
        u.iter()
            .zip(alpha)
            .fold(T::zero(), |m, (&u, &a)| m.max((u - a).abs()))
    }

    const ALPHA: [f64; 12] = [0.1, 0.7, 0.2, 0.0, 0.0, 0.3, 0.0, 0.4, 0.5, 0.0, 0.2, 0.6];

    fn at_design<T: Real>(hill: bool) -> (Controller<T, N>, ArmState<T, N>, [T; 12]) {
        let mut p = ArmParams::default();
        p.muscles.hill.enabled = hill;
        let mut c = Controller::<T, N>::new(&p, LawSettings::default()).unwrap();
        let alpha = ALPHA.map(T::lit);
        let mut w = Strains::rest();
        assert!(matching::solve(c.model(), &alpha, &mut w).all_converged());
        c.set_target(&w).unwrap();
        let state = shooting::rest_state(c.model(), &w);
        (c, state, alpha)
    }

    /// Proposition 4.2: at the designed equilibrium the law returns α (and e = 0). With Hill
    /// off this holds at any state; at rest it holds with Hill on too, since the design solved
    /// the matching condition with the same Fl at the same carried strains.
    #[test]
    fn law_at_the_designed_equilibrium_returns_alpha() {
        for hill in [false, true] {
            let (mut c, state, alpha) = at_design::<f64>(hill);
            let act = c.step(&state);
            assert_eq!(act.status, QpStatus::Converged);
            let worst = deviation(&act.activations, &alpha);
            let zero = c.error_norm(&[0.0; 12]);
            println!(
                "hill {hill}: max |u − α| = {worst:.2e}, ‖e‖ = {:.2e} (‖e(0)‖ = {zero:.2e})",
                act.error_norm
            );
            assert!(worst <= 1e-6, "hill {hill}: |u − α| = {worst}");
            assert!(act.error_norm <= 1e-9 * zero);
        }
    }

    #[test]
    fn law_in_f32_returns_alpha_to_single_precision() {
        let (mut c, state, alpha) = at_design::<f32>(true);
        let act = c.step(&state);
        let worst = deviation(&act.activations, &alpha);
        println!("f32: max |u − α| = {worst:.2e}, status {:?}", act.status);
        assert!(worst <= 1e-4, "|u − α| = {worst}");
    }

    #[test]
    fn non_finite_state_returns_the_last_good_activations() {
        let (mut c, mut state, _) = at_design::<f64>(true);
        let good = c.step(&state);
        state.omegas[17] = f64::NAN;
        let bad = c.step(&state);
        assert_eq!(bad.status, QpStatus::NonFiniteInput);
        assert_eq!(bad.activations, good.activations);
        assert!(bad.error_norm.is_finite());
        let mut w = Strains::rest();
        w.kappa[3] = f64::INFINITY;
        assert_eq!(c.set_target(&w), Err(QpStatus::NonFiniteInput));
    }

    /// With Hill off, e(α) ≡ 0 at every state (the muscles' stress does not depend on q).
    #[test]
    fn hill_off_law_returns_alpha_away_from_the_design() {
        let (mut c, mut state, alpha) = at_design::<f64>(false);
        for j in 0..N {
            state.positions[j][1] += 0.01 * (j as f64 / N as f64).powi(2);
            state.thetas[j] += 0.1 * j as f64 / N as f64;
            state.velocities[j] = [0.01, -0.02];
            state.omegas[j] = 0.3;
        }
        let act = c.step(&state);
        let worst = deviation(&act.activations, &alpha);
        assert!(worst <= 1e-6, "|u − α| = {worst}");
    }
}
