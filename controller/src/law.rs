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

use nalgebra::{ArrayStorage, SMatrix, SVector};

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
    /// All zero: every node at the base, at rest (a placeholder for static storage).
    pub const ZERO: Self = Self {
        positions: [[T::ZERO; 2]; N],
        velocities: [[T::ZERO; 2]; N],
        thetas: [T::ZERO; N],
        omegas: [T::ZERO; N],
    };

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
    /// All zero (a placeholder for static storage; not a physical state).
    pub const ZERO: Self = Self {
        nu: [[T::ZERO; 2]; N],
        kappa: [T::ZERO; N],
    };

    /// The rest strains (straight, unstretched).
    pub fn rest() -> Self {
        Self {
            nu: [[T::one(), T::zero()]; N],
            kappa: [T::zero(); N],
        }
    }

    /// Sets the rest strains in place.
    pub fn set_rest(&mut self) {
        self.nu.fill([T::one(), T::zero()]);
        self.kappa.fill(T::zero());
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
    /// Whether [`Controller::init`] has run.
    configured: bool,
    /// Square roots of the L2 product's weights per segment entry: `√(1/ℓ_j)` for the force
    /// components (m^-½), `√(w_θ/Δs)` for the torque (m^-3/2). The forces `G_i` and the offset
    /// `b` are stored scaled by them, so that every product is a plain dot product.
    sqrt_weights: [[T; 3]; N],
    /// Maximal runs of consecutive segments with the same muscles active (those whose `G_i`
    /// may be non-zero there: the profile's window and the segment before it, where the
    /// operator puts an element's force on the node before).
    runs: [Run; RUNS],
    /// Runs in use.
    run_count: usize,
    desired_stress: [[T; 2]; N],
    desired_couple: [T; N],
    directors: [[T; 2]; N],
    nu: [[T; 2]; N],
    kappa: [T; N],
    nu_rate: [[T; 2]; N],
    kappa_rate: [T; N],
    element_factors: [[T; 3]; N],
    voronoi_factors: [[T; 2]; N],
    offset: [[T; 3]; N],
    qp: BoxQp<T, MUSCLES>,
    last: Actuation<T>,
}

impl<T: Real, const N: usize> Controller<T, N> {
    /// An unconfigured controller, all zero: a placeholder for static storage, to be set up in
    /// place by [`Controller::init`] (so that a firmware needs no stack for a
    /// `Controller::new` temporary). Until then [`Controller::step`] answers zero activations
    /// with status [`QpStatus::NonFiniteInput`].
    pub const EMPTY: Self = Self {
        model: Model::EMPTY,
        settings: LawSettings {
            couple_weight: 0.0,
            qp: QpSettings {
                max_iterations: 0,
                tolerance: T::ZERO,
                polish: false,
            },
        },
        configured: false,
        sqrt_weights: [[T::ZERO; 3]; N],
        runs: [Run::EMPTY; RUNS],
        run_count: 0,
        desired_stress: [[T::ZERO; 2]; N],
        desired_couple: [T::ZERO; N],
        directors: [[T::ZERO; 2]; N],
        nu: [[T::ZERO; 2]; N],
        kappa: [T::ZERO; N],
        nu_rate: [[T::ZERO; 2]; N],
        kappa_rate: [T::ZERO; N],
        element_factors: [[T::ZERO; 3]; N],
        voronoi_factors: [[T::ZERO; 2]; N],
        offset: [[T::ZERO; 3]; N],
        qp: BoxQp {
            h: SMatrix::from_array_storage(ArrayStorage([[T::ZERO; MUSCLES]; MUSCLES])),
            z: SVector::from_array_storage(ArrayStorage([[T::ZERO; MUSCLES]])),
            lo: SVector::from_array_storage(ArrayStorage([[T::ZERO; MUSCLES]])),
            hi: SVector::from_array_storage(ArrayStorage([[T::ZERO; MUSCLES]])),
        },
        last: Actuation {
            activations: [T::ZERO; MUSCLES],
            error_norm: T::ZERO,
            status: QpStatus::Converged,
            iterations: 0,
        },
    };

    /// Builds the controller for validated parameters, with the rest strains as the target.
    pub fn new(params: &ArmParams, settings: LawSettings<T>) -> Result<Self, ParamError> {
        let mut controller = Self::EMPTY;
        controller.init(params, settings)?;
        Ok(controller)
    }

    /// Sets the controller up in place for validated parameters, with the rest strains as the
    /// target and zero activations as the last answer. On error it is left unchanged.
    pub fn init(&mut self, params: &ArmParams, settings: LawSettings<T>) -> Result<(), ParamError> {
        if !(settings.couple_weight.is_finite() && settings.couple_weight > 0.0) {
            return Err(ParamError::NotPositive("couple_weight"));
        }
        self.model.init(params)?;
        let model = &self.model;
        let mut active = [0u16; N];
        for i in 0..MUSCLES {
            let nonzero = |j: usize| {
                model.element_profiles[j][i] != T::zero()
                    || model.voronoi_profiles[j][i] != T::zero()
            };
            let Some(first) = (0..N).find(|&j| nonzero(j)) else {
                continue;
            };
            let last = (0..N).rev().find(|&j| nonzero(j)).map_or(first, |j| j + 1);
            for mask in &mut active[first.saturating_sub(1)..last] {
                *mask |= 1 << i;
            }
        }
        // Each muscle's segments are contiguous, so there are at most 2·12 + 1 runs.
        self.run_count = 0;
        for (j, &mask) in active.iter().enumerate() {
            let same = self.run_count > 0 && self.runs[self.run_count - 1].mask == mask;
            if same {
                self.runs[self.run_count - 1].end = j + 1;
            } else if let Some(run) = self.runs.get_mut(self.run_count) {
                *run = Run::new(j, mask);
                self.run_count += 1;
            }
        }
        let couple = (T::lit(settings.couple_weight) / model.rest_length).sqrt();
        for (w, node) in self.sqrt_weights.iter_mut().zip(&model.nodes) {
            let f = (T::one() / node.length).sqrt();
            *w = [f, f, couple];
        }
        self.settings = settings;
        self.qp.hi = SVector::repeat(T::one());
        // Hill off: the factors stay 1.
        self.element_factors = [[T::one(); 3]; N];
        self.voronoi_factors = [[T::one(); 2]; N];
        // The rest strains' elastic stress is zero: the initial target is the straight arm.
        self.desired_stress = [[T::zero(); 2]; N];
        self.desired_couple = [T::zero(); N];
        self.last = Actuation {
            activations: [T::zero(); MUSCLES],
            error_norm: T::zero(),
            status: QpStatus::Converged,
            iterations: 0,
        };
        self.configured = true;
        Ok(())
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
        if !self.configured || !state.is_finite() {
            return Actuation {
                status: QpStatus::NonFiniteInput,
                iterations: 0,
                ..self.last
            };
        }
        self.measure(state);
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
    ///
    /// `e(u) = Σ_i G_i u_i + b` is the operator applied to the muscles' total stress at `u`
    /// (the operator is linear), plus the offset: one pass over the segments, as the plant
    /// forms its muscle forces.
    pub fn error_norm(&self, u: &[T; MUSCLES]) -> T {
        let model = &self.model;
        let mut stress = [[T::zero(); 2]; N];
        let mut couple = [T::zero(); N];
        for j in 0..N {
            let w = muscle::group_weights(&model.element_profiles[j], u);
            stress[j][0] = muscle::tension(w, self.element_factors[j]);
            let w = muscle::group_weights(&model.voronoi_profiles[j], u);
            couple[j] = muscle::couple(model.voronoi[j].muscle_lever, w, self.voronoi_factors[j]);
        }
        let mut e = [[T::zero(); 3]; N];
        operator::generalised_force(
            model.rest_length,
            &self.directors,
            &self.nu,
            &stress,
            &couple,
            &mut e,
        );
        let mut sum = T::zero();
        for ((e, w), b) in e.iter().zip(&self.sqrt_weights).zip(&self.offset) {
            let r = [e[0] * w[0] + b[0], e[1] * w[1] + b[1], e[2] * w[2] + b[2]];
            sum += r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
        }
        sum.fast_sqrt()
    }

    /// The activations of the last good step (zero before the first): the next QP's warm
    /// start.
    pub fn last_activations(&self) -> [T; MUSCLES] {
        self.last.activations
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

    /// The scaled `G_i` on segment `j` of the run's muscles, into `out[a]` for the run's
    /// `a`-th muscle.
    ///
    /// This is [`operator::generalised_force`] on one segment for one muscle's stress at unit
    /// activation: its tension `n1` on elements `j`, `j + 1` and couple `m` on Voronoi points
    /// `j`, `j + 1` (muscles make no shear stress, `n2 = 0`) give
    /// `[n1_{j+1} a_{j+1} − n1_j a_j, m_{j+1} − m_j − Δs ν2_j n1_j]`, weighted. A muscle's `n1`
    /// and `m` are its profile times its group's Hill factor (and lever arm, and sign), so the
    /// geometric and group factors are formed once per segment.
    #[inline(always)]
    fn segment_forces(&self, j: usize, run: &Run, out: &mut [[T; 3]; MUSCLES]) {
        let model = &self.model;
        let zero = T::zero();
        let w = self.sqrt_weights[j];
        let [c0, s0] = self.directors[j];
        let (ef0, vf0) = (self.element_factors[j], self.voronoi_factors[j]);
        let lever0 = model.voronoi[j].muscle_lever;
        let (pe0, pv0) = (&model.element_profiles[j], &model.voronoi_profiles[j]);
        let next = j + 1 < N;
        let k = if next { j + 1 } else { j };
        let ([c1, s1], ef1, vf1, lever1) = if next {
            (
                self.directors[k],
                self.element_factors[k],
                self.voronoi_factors[k],
                model.voronoi[k].muscle_lever,
            )
        } else {
            ([zero; 2], [zero; 3], [zero; 2], zero)
        };
        let (pe1, pv1) = (&model.element_profiles[k], &model.voronoi_profiles[k]);
        // Per group: tension per unit profile on elements j, j+1 and couple per unit profile
        // on Voronoi points j, j+1 (top: +n, −φn; bottom: +n, +φn; transverse: −n, 0).
        let groups = [
            [ef0[0], ef1[0], -(lever0 * vf0[0]), -(lever1 * vf1[0])],
            [ef0[1], ef1[1], lever0 * vf0[1], lever1 * vf1[1]],
            [-ef0[2], -ef1[2], zero, zero],
        ];
        let (a0, b0) = (c0 * w[0], s0 * w[1]);
        let (a1, b1) = (c1 * w[0], s1 * w[1]);
        let shear = model.rest_length * self.nu[j][1] * w[2];
        for ((g, &i), &group) in out.iter_mut().zip(&run.muscles).zip(&run.groups) {
            let Some(&[e0, e1, v0, v1]) = groups.get(usize::from(group)) else {
                break;
            };
            let i = usize::from(i);
            let (Some(&p0), Some(&p1), Some(&q0), Some(&q1)) =
                (pe0.get(i), pe1.get(i), pv0.get(i), pv1.get(i))
            else {
                break;
            };
            let t0 = p0 * e0;
            let m0 = q0 * v0;
            let (t1, m1) = if next {
                (p1 * e1, q1 * v1)
            } else {
                (zero, zero)
            };
            *g = [
                t1 * a1 - t0 * a0,
                t1 * b1 - t0 * b0,
                (m1 - m0) * w[2] - t0 * shear,
            ];
        }
    }

    /// `Ĝ` and `z` in one sweep over the segments, run by run: on each segment the run's
    /// muscles' forces and their products, summed over the run in a packed triangle and then
    /// added to `Ĝ`.
    fn assemble(&mut self) {
        let mut h = [[T::zero(); MUSCLES]; MUSCLES];
        let mut z = [T::zero(); MUSCLES];
        let mut g = [[T::zero(); 3]; MUSCLES];
        for run in &self.runs[..self.run_count.min(RUNS)] {
            let n = run.count.min(MUSCLES);
            if n == 0 {
                continue;
            }
            let mut tri = [[T::zero(); MUSCLES]; MUSCLES];
            let mut zr = [T::zero(); MUSCLES];
            for j in run.start..run.end.min(N) {
                self.segment_forces(j, run, &mut g);
                let b = self.offset[j];
                for a in 0..n {
                    let ga = g[a];
                    zr[a] -= ga[0] * b[0] + ga[1] * b[1] + ga[2] * b[2];
                    for (t, gc) in tri[a][a..n].iter_mut().zip(&g[a..n]) {
                        *t += ga[0] * gc[0] + ga[1] * gc[1] + ga[2] * gc[2];
                    }
                }
            }
            for a in 0..n {
                let i = usize::from(run.muscles[a]) % MUSCLES;
                z[i] += zr[a];
                for c in a..n {
                    let k = usize::from(run.muscles[c]) % MUSCLES;
                    h[i][k] += tri[a][c];
                }
            }
        }
        for i in 0..MUSCLES {
            self.qp.z[i] = z[i];
            for k in i..MUSCLES {
                self.qp.h[(i, k)] = h[i][k];
                self.qp.h[(k, i)] = h[i][k];
            }
        }
    }
}

/// Most runs of a sweep: each muscle's contiguous segments open and close at most one.
const RUNS: usize = 2 * MUSCLES + 1;

/// Consecutive segments `[start, end)` with the same active muscles.
#[derive(Clone, Copy, Debug)]
struct Run {
    start: usize,
    end: usize,
    mask: u16,
    /// The active muscles, ascending.
    muscles: [u8; MUSCLES],
    /// Their groups (0 top, 1 bottom, 2 transverse); past `count`, 3 (none).
    groups: [u8; MUSCLES],
    count: usize,
}

impl Run {
    const EMPTY: Self = Self {
        start: 0,
        end: 0,
        mask: 0,
        muscles: [0; MUSCLES],
        groups: [3; MUSCLES],
        count: 0,
    };

    fn new(start: usize, mask: u16) -> Self {
        let mut run = Self {
            start,
            end: start + 1,
            mask,
            ..Self::EMPTY
        };
        for i in 0..MUSCLES {
            if mask & (1 << i) != 0 {
                run.muscles[run.count] = i as u8;
                run.groups[run.count] = muscle::Group::of(i) as u8;
                run.count += 1;
            }
        }
        run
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

    /// An unconfigured controller answers zeros; set up in place, it answers as one built by
    /// `new` does, bit for bit.
    #[test]
    fn init_in_place_matches_new() {
        let (mut built, state, _) = at_design::<f32>(true);
        let mut placed = std::boxed::Box::new(Controller::<f32, N>::EMPTY);
        let idle = placed.step(&state);
        assert_eq!(idle.activations, [0.0; 12]);
        assert_eq!(idle.status, QpStatus::NonFiniteInput);
        let mut p = ArmParams::default();
        p.muscles.hill.enabled = true;
        placed.init(&p, LawSettings::default()).unwrap();
        let mut w = Strains::rest();
        assert!(matching::solve(placed.model(), &ALPHA.map(|a| a as f32), &mut w).all_converged());
        placed.set_target(&w).unwrap();
        assert_eq!(placed.step(&state), built.step(&state));
        let mut bad = p;
        bad.rest_length = -1.0;
        assert!(placed.init(&bad, LawSettings::default()).is_err());
        assert_eq!(
            placed.step(&state),
            built.step(&state),
            "a failed init changes nothing"
        );
    }
}
