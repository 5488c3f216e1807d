//! The arm's own dynamics on the curvature shapes (docs/MODEL.md §7.3): the accelerations the
//! model gives the coefficients under the law's activations, for the tracks to predict with
//! between frames.
//!
//! With the curvature a combination `κ = Σ c_i φ_i` of shapes orthonormal in the bending
//! energy, the arm's equations projected onto them (Lagrange's equations in `c`, a Galerkin
//! reduction) are
//!
//! `M c̈ = −c − f − γ M ċ`,
//!
//! - `−c` the elastic force (the shapes store the energy `½|c|²`);
//! - `f_i = Σ_k D_k φ_ik m_k` the muscles' generalised force, `m_k` their couple at Voronoi
//!   point `k` under the activations with Hill's factors at the estimate's strains and rates
//!   (the law's, which it has just taken: `Controller::muscle_couples`), so that a design's
//!   coefficients are at rest under its α;
//! - `γ M ċ` the uniform damping, which the tracks apply as their rate's decay;
//! - `M_ij = Σ_n m_n (∂r_n/∂c_i)·(∂r_n/∂c_j) + J_n (∂θ_n/∂c_i)(∂θ_n/∂c_j)`, the nodes' lumped
//!   masses and the elements' inertias, `∂θ_n/∂c_i` the shape's angle and
//!   `∂r_n/∂c_i = Σ_{l ≤ n} Δs ν1_l b_l ∂θ_l/∂c_i` (`b_l` the element's normal).
//!
//! `M` changes with the shape slowly: it is factorised in the periods the fit takes no
//! observation in ([`Motion::linearise`]), so that a period that observes a frame does not
//! carry it too. The muscles' force is taken every period ([`Motion::accelerations`]): Hill's
//! `Fv` turns on the rates, and held between factorisations it let the predicted arm run away
//! (measured: the first reach 4–24 mm off on markers, where it ends within 0.4 mm).
//! The terms of `M`'s variation (velocity squared) are left out: the arm turns at about a
//! radian a second, where they are a few per cent of the elastic force. The stretch shapes
//! (fitted only where sensors see the stretch) are not driven.

use super::BASIS;
use super::basis::{Basis, CURVATURES};
use super::fit::{factorise, substitute};
use crate::Real;
use crate::groups::LONGITUDINAL;
use crate::math::{DIM, Vector};
use crate::model::{Activations, MUSCLES, Model, muscle};

/// The curvature shapes' equations of motion, linearised at a state (see the module).
#[derive(Clone, Copy, Debug)]
pub struct Motion<T, const N: usize> {
    /// How many curvature shapes (the first coefficients); zero until linearised.
    count: usize,
    /// The Cholesky factor `L` of `M` over its lower triangle (kg·m² per unit coefficient²).
    factor: [[T; CURVATURES]; CURVATURES],
    /// Per Voronoi point `k`, each shape's work per unit couple there, `D_k φ_ik` (J per N·m
    /// per unit coefficient).
    bending: [[T; CURVATURES]; N],
    /// `|c|²` of the larger shape one longitudinal group makes there at full activation
    /// (`c = −f`): beyond four times it the model is out of its range (Hill's law far from
    /// the muscles' lengths, where its own stiffness can outrun a period's step), and predicts
    /// nothing.
    reach: T,
}

/// The generalised forces on the curvature shapes at a state (see the module), per unit
/// coefficient: what [`Motion::accelerations`] solves for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Forces<T> {
    /// The force the prediction takes: the model's `−c − f`, summed as the elastic force less
    /// each Voronoi point's muscle couple in turn (with integral action on sensors, plus what
    /// the arm's learnt scales add: `super::scales`).
    pub total: [T; CURVATURES],
    /// The elastic force `−c`.
    #[cfg(feature = "integral")]
    pub elastic: [T; CURVATURES],
    /// The muscles' force `−f` under the law's activations.
    #[cfg(feature = "integral")]
    pub muscles: [T; CURVATURES],
    /// The damping's force `−γ M ċ` at the estimate's rates (the tracks apply it as their
    /// rates' decay), set by the estimator where it learns the scales.
    #[cfg(feature = "integral")]
    pub damping: [T; CURVATURES],
}

impl<T: Real> Forces<T> {
    /// None.
    pub const ZERO: Self = Self {
        total: [T::ZERO; CURVATURES],
        #[cfg(feature = "integral")]
        elastic: [T::ZERO; CURVATURES],
        #[cfg(feature = "integral")]
        muscles: [T::ZERO; CURVATURES],
        #[cfg(feature = "integral")]
        damping: [T::ZERO; CURVATURES],
    };
}

impl<T: Real, const N: usize> Motion<T, N> {
    /// Not linearised: no acceleration.
    pub const NONE: Self = Self {
        count: 0,
        factor: [[T::ZERO; CURVATURES]; CURVATURES],
        bending: [[T::ZERO; CURVATURES]; N],
        reach: T::ZERO,
    };

    /// Linearises at coefficients `values` (a shape in `basis`): the mass matrix factorised,
    /// the shapes' work per couple, the muscles' reach. Left [`Motion::NONE`] if the mass
    /// matrix is not positive definite, or if a period `dt` (s) of the tracks' symplectic steps
    /// could let its fastest shape grow: that needs `ω dt < 2`, and `ω² ≤ tr(M⁻¹)` (the shapes store `½|c|²`), so it is
    /// asked that `tr(M⁻¹) dt² < 4` (at the straight arm `ω` is at most about 300 s⁻¹, `ω dt`
    /// 0.3; a wild estimate, an arm shrunk to a point, is refused).
    pub fn linearise(
        &mut self,
        model: &Model<T, N>,
        basis: &Basis<T, N>,
        values: &[T; BASIS],
        dt: T,
    ) {
        *self = Self::NONE;
        let n = basis.first_stretch.min(CURVATURES);
        let (mut kappa, mut stretch) = ([T::zero(); N], [T::zero(); N]);
        basis.strains(values, &mut kappa, &mut stretch);
        let mut factor = mass_matrix(model, basis, n, &kappa, &stretch);
        // Written so that a NaN trace refuses it too.
        if !(factorise(&mut factor, n) && inverse_trace(&factor, n) * dt * dt < T::lit(4.0)) {
            return;
        }
        let nu: [Vector<T>; N] = core::array::from_fn(|j| [T::one() + stretch[j], T::zero()]);
        let mut full = [[T::zero(); CURVATURES]; LONGITUDINAL];
        for k in 0..N {
            let v = &model.voronoi[k];
            for i in 0..n {
                self.bending[k][i] = v.length * basis.kappa[i][k];
            }
            // The reach with this shape's `Fl` (static).
            let (_, fl) = muscle::voronoi_static(&model.hill, v.muscle_lever, &nu, &kappa, k);
            let group = muscle::group_weights(&model.voronoi_profiles[k], &[T::one(); MUSCLES]);
            for g in 0..LONGITUDINAL {
                let sign = if g == 0 { -T::one() } else { T::one() };
                let couple = sign * v.muscle_lever * fl[g] * group[g];
                for (f, &b) in full[g].iter_mut().zip(&self.bending[k]).take(n) {
                    *f += couple * b;
                }
            }
        }
        self.count = n;
        self.factor = factor;
        self.reach = full
            .iter()
            .map(|f| f.iter().fold(T::zero(), |s, x| s + *x * *x))
            .fold(T::zero(), T::max);
    }

    /// The model's generalised forces on the curvature shapes at `values` under activations
    /// `u`, without the damping (per unit coefficient): the elastic `−c` and the muscles' `−f`,
    /// from each longitudinal group's couple per unit weight at each Voronoi point `couples`
    /// (N·m, with Hill's factors at the estimate:
    /// [`crate::law::Controller::muscle_couples`]); zero before a linearisation or out of the
    /// model's range, where nothing is predicted.
    pub fn forces(
        &self,
        model: &Model<T, N>,
        values: &[T; BASIS],
        u: &Activations<T>,
        couples: &[[T; LONGITUDINAL]; N],
    ) -> Forces<T> {
        let n = self.count;
        let size = values[..n].iter().fold(T::zero(), |s, c| s + *c * *c);
        let mut forces = Forces::ZERO;
        // Written so that a NaN size predicts nothing too.
        if !(n > 0 && size <= T::lit(4.0) * self.reach) {
            return forces;
        }
        for (t, &c) in forces.total.iter_mut().zip(values).take(n) {
            *t = -c;
        }
        #[cfg(feature = "integral")]
        {
            forces.elastic = forces.total;
        }
        for (k, (shapes, unit)) in self.bending.iter().zip(couples).enumerate() {
            let weights = muscle::group_weights(&model.voronoi_profiles[k], u);
            let couple = weights[0] * unit[0] + weights[1] * unit[1];
            if couple != T::zero() {
                for (i, &f) in shapes.iter().enumerate().take(n) {
                    forces.total[i] -= couple * f;
                    #[cfg(feature = "integral")]
                    {
                        forces.muscles[i] -= couple * f;
                    }
                }
            }
        }
        forces
    }

    /// The coefficients' accelerations under `forces`, s⁻² per unit coefficient:
    /// `M⁻¹ total`; zero for the stretch shapes.
    pub fn accelerations(&self, forces: &Forces<T>) -> [T; BASIS] {
        self.solved(&forces.total)
    }

    #[cfg(feature = "integral")]
    /// `M ċ`: the generalised force that changes the coefficients' rates by `rates` in a
    /// second (per unit coefficient); zero before a linearisation.
    pub fn force_of(&self, rates: &[T; BASIS]) -> [T; CURVATURES] {
        let n = self.count;
        let l = &self.factor;
        // Lᵀ ċ, then L of it.
        let mut half = [T::zero(); CURVATURES];
        for (i, h) in half.iter_mut().enumerate().take(n) {
            *h = (i..n).fold(T::zero(), |s, k| s + l[k][i] * rates[k]);
        }
        core::array::from_fn(|i| {
            if i < n {
                (0..=i).fold(T::zero(), |s, k| s + l[i][k] * half[k])
            } else {
                T::zero()
            }
        })
    }

    /// The accelerations of a small change `delta` of the coefficients from the elastic force
    /// alone, `−M⁻¹ δc`: how a correction moves on (the muscles' change with it left out).
    pub fn of_change(&self, delta: &[T; BASIS]) -> [T; BASIS] {
        let mut rhs = [T::zero(); CURVATURES];
        for (r, &d) in rhs.iter_mut().zip(delta).take(self.count) {
            *r = -d;
        }
        self.solved(&rhs)
    }

    /// `M⁻¹ rhs` over the curvature shapes, zero elsewhere, and everywhere if not finite (or
    /// before a linearisation).
    fn solved(&self, rhs: &[T; CURVATURES]) -> [T; BASIS] {
        let n = self.count;
        let mut out = [T::zero(); BASIS];
        let x = substitute(&self.factor, rhs, n);
        if x[..n].iter().all(|v| v.is_finite()) {
            out[..n].copy_from_slice(&x[..n]);
        }
        out
    }
}

/// `tr(M⁻¹) = ‖L⁻¹‖²_F` of the Cholesky factor `L` of `M` (its lower `n × n` triangle): with
/// the shapes' unit stiffness, `Σ_i ω_i²`, s⁻² (NaN or infinite if `L` is not finite).
fn inverse_trace<T: Real>(l: &[[T; CURVATURES]; CURVATURES], n: usize) -> T {
    let mut sum = T::zero();
    // Column j of L⁻¹ by forward substitution of e_j.
    for j in 0..n {
        let mut x = [T::zero(); CURVATURES];
        for i in j..n {
            let mut v = if i == j { T::one() } else { T::zero() };
            for k in j..i {
                v -= l[i][k] * x[k];
            }
            x[i] = v / l[i][i];
            sum += x[i] * x[i];
        }
    }
    sum
}

/// The mass matrix of the first `n` curvature shapes at strains `[κ, ν1 − 1]` (see the
/// module), over its lower triangle.
fn mass_matrix<T: Real, const N: usize>(
    model: &Model<T, N>,
    basis: &Basis<T, N>,
    n: usize,
    kappa: &[T; N],
    stretch: &[T; N],
) -> [[T; CURVATURES]; CURVATURES] {
    let ds = model.rest_length;
    let mut mass = [[T::zero(); CURVATURES]; CURVATURES];
    // ∂r_j/∂c_i, summed from the clamp.
    let mut lever = [[T::zero(); DIM]; CURVATURES];
    let mut theta = T::zero();
    for j in 0..N {
        theta += model.voronoi[j].length * kappa[j];
        let (s, c) = theta.fast_sin_cos();
        let arm = ds * (T::one() + stretch[j]);
        for (l, angle) in lever.iter_mut().zip(&basis.angle).take(n) {
            let turn = arm * angle[j];
            *l = [l[0] - turn * s, l[1] + turn * c];
        }
        let (m, inertia) = (model.nodes[j].mass, model.elements[j].inertia);
        for i in 0..n {
            for k in 0..=i {
                let moving = lever[i][0] * lever[k][0] + lever[i][1] * lever[k][1];
                mass[i][k] += m * moving + inertia * basis.angle[i][j] * basis.angle[k][j];
            }
        }
    }
    mass
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ArmParams;
    use crate::design::matching;
    use crate::model::Strains;

    const N: usize = 100;
    const ALPHA: Activations<f64> = [0.1, 0.7, 0.2, 0.0, 0.0, 0.3, 0.0, 0.4, 0.5, 0.0, 0.2, 0.6];

    /// The law's couples per unit weight (`Controller::muscle_couples`) of an arm at rest
    /// with strains `w`: Hill's static factors.
    fn static_couples(model: &Model<f64, N>, w: &Strains<f64, N>) -> [[f64; LONGITUDINAL]; N] {
        core::array::from_fn(|k| {
            let lever = model.voronoi[k].muscle_lever;
            let (_, f) = muscle::voronoi_static(&model.hill, lever, &w.nu, &w.kappa, k);
            [-lever * f[0], lever * f[1]]
        })
    }

    /// The shapes of `model` around `design`, the stretch the design's.
    fn shapes(model: &Model<f64, N>, design: &Strains<f64, N>) -> Basis<f64, N> {
        let mut basis = Basis::EMPTY;
        basis.build(model, design, &[0.0; N], false);
        basis.held = core::array::from_fn(|j| design.nu[j][0] - 1.0);
        basis
    }

    /// The design of `ALPHA` on the default arm, and the motion linearised there.
    struct AtDesign {
        model: Model<f64, N>,
        /// The design's strains.
        strains: Strains<f64, N>,
        /// The shapes around them.
        basis: Basis<f64, N>,
        /// The design's coefficients.
        values: [f64; BASIS],
        motion: std::boxed::Box<Motion<f64, N>>,
    }

    fn at_the_design() -> AtDesign {
        let model = Model::<f64, N>::new(&ArmParams::default()).unwrap();
        let mut strains = Strains::rest();
        assert!(matching::solve(&model, &ALPHA, &mut strains).all_converged());
        let basis = shapes(&model, &strains);
        let values = basis.project(&model, &strains.kappa, &[0.0; N]);
        let mut motion = std::boxed::Box::new(Motion::<f64, N>::NONE);
        motion.linearise(&model, &basis, &values, 1e-3);
        AtDesign {
            model,
            strains,
            basis,
            values,
            motion,
        }
    }

    /// A design's shape is at rest under its activations: the matching condition is the
    /// reduced equations' equilibrium, Hill's law on.
    #[test]
    fn a_design_is_at_rest_under_its_activations() {
        let AtDesign {
            model,
            strains: w,
            basis,
            values: c,
            motion,
        } = at_the_design();
        // The design is among its own shapes: its coefficients give back its curvature.
        let (mut kappa, mut stretch) = ([0.0; N], [0.0; N]);
        basis.strains(&c, &mut kappa, &mut stretch);
        let size = w.kappa.iter().fold(0.0f64, |m, k| m.max(k.abs()));
        let off = kappa
            .iter()
            .zip(&w.kappa)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        // Round-off of the orthonormalisation: measured 1.1e-15 of the largest curvature;
        // 1e-14 is ten times that.
        assert!(off < 1e-14 * size, "{off:e} of {size:e}");
        let still = [0.0; BASIS];
        let couples = static_couples(&model, &w);
        let at_rest = motion.accelerations(&motion.forces(&model, &c, &ALPHA, &couples));
        // Straight under α, the arm starts toward the design: the design's coefficient first.
        let straight = motion.accelerations(&motion.forces(&model, &still, &ALPHA, &couples));
        let scale = straight.iter().fold(0.0f64, |m, a| m.max(a.abs()));
        assert!(straight[0] > 0.0 && scale > 1.0, "{straight:?}");
        // Round-off of the projection and the matching condition's tolerance: measured
        // 1.6e-15 of the straight arm's largest acceleration; 2e-14 is 12 times that.
        for a in at_rest {
            assert!(a.abs() < 2e-14 * scale, "{at_rest:?}");
        }
    }

    /// `M ċ` from the Cholesky factor is the mass matrix as summed from the nodes (its lower
    /// triangle, mirrored) times `ċ`.
    #[cfg(feature = "integral")]
    #[test]
    fn the_force_of_a_rate_is_the_mass_matrix_times_it() {
        let AtDesign {
            model,
            basis,
            values: c,
            motion,
            ..
        } = at_the_design();
        let n = motion.count;
        let (mut kappa, mut stretch) = ([0.0; N], [0.0; N]);
        basis.strains(&c, &mut kappa, &mut stretch);
        let mass = mass_matrix(&model, &basis, n, &kappa, &stretch);
        let rates: [f64; BASIS] = core::array::from_fn(|i| 0.3 - 0.1 * i as f64);
        let force = motion.force_of(&rates);
        let scale = force.iter().fold(0.0f64, |m, f| m.max(f.abs()));
        for (i, &f) in force.iter().enumerate().take(n) {
            let direct: f64 = (0..n).map(|k| mass[i.max(k)][i.min(k)] * rates[k]).sum();
            // Round-off of the factorisation and its product: measured 3.1e-16 of the largest
            // entry; 3e-15 is ten times that.
            assert!(
                (f - direct).abs() < 3e-15 * scale,
                "{i}: {f} against {direct}"
            );
        }
        assert!(scale > 0.0 && force[n..].iter().all(|&f| f == 0.0));
    }

    /// The lowest frequency of the reduced equations on a uniform arm, Hill off, is the
    /// cantilever's first bending mode `1.8751² √(EI/(ρA)) / L²` (Euler–Bernoulli): the shapes
    /// span it well (a Rayleigh–Ritz bound, from above), and the mass matrix is the arm's.
    #[test]
    fn a_uniform_arm_swings_at_the_cantilevers_first_mode() {
        let params = ArmParams {
            tip_radius: ArmParams::default().base_radius,
            ..ArmParams::default()
        };
        let model = Model::<f64, N>::new(&params).unwrap();
        let basis = shapes(&model, &Strains::rest());
        let mut motion = std::boxed::Box::new(Motion::<f64, N>::NONE);
        motion.linearise(&model, &basis, &[0.0; BASIS], 1e-3);
        let n = motion.count;
        // M = L Lᵀ; the frequencies are the square roots of the eigenvalues of M⁻¹ (K = I).
        let l = nalgebra::SMatrix::<f64, CURVATURES, CURVATURES>::from_fn(|i, j| {
            if i < n && j <= i {
                motion.factor[i][j]
            } else {
                0.0
            }
        });
        let mass = l * l.transpose();
        let eigen = mass.symmetric_eigen();
        let largest = eigen.eigenvalues.iter().copied().fold(0.0, f64::max);
        let lowest = (1.0 / largest).sqrt();
        let r = params.base_radius;
        let (area, second) = (
            core::f64::consts::PI * r * r,
            core::f64::consts::PI * r.powi(4) / 4.0,
        );
        let analytic = 1.8751f64.powi(2)
            * (params.youngs_modulus * second / (params.density * area)).sqrt()
            / params.rest_length.powi(2);
        let ratio = lowest / analytic;
        // From above (Rayleigh–Ritz: the shapes span the mode but not exactly), the grid's and
        // the elements' rotary inertia's effects below 0.2 %: measured 1.0048; the bounds are
        // 0.2 % below and 1.5 % above, three times the measured gap.
        assert!(
            ratio > 0.998 && ratio < 1.015,
            "{lowest} rad/s against {analytic}: {ratio}"
        );
    }
}
