//! The shapes the estimated strains are a combination of, orthonormal in the rod's elastic
//! energy `⟨f, g⟩ = Σ_k D_k EI_k κ_f κ_g + Σ_j Δs EA_j (ν1_f − 1)(ν1_g − 1)` (J per unit
//! coefficient²), so that a coefficient's square is the energy its shape stores.
//!
//! The candidates, in order (each kept only where it is independent of those before):
//! 1. the design's curvature `κd`, the shape the closed loop settles to;
//! 2. the estimated curvature when the design was set: the shape a phase starts from, so that
//!    the estimate moves into the new shapes whole and the transient between the two designs
//!    is spanned;
//! 3. per muscle centre, the curl of a top muscle alone with Hill off, `φ_LM P(s)/EI` (eq. 18:
//!    every static shape with Hill off is a combination of these four and the stretches);
//! 4. the curvature of a load along the arm, `(1 − s/L0)³/EI` (a uniform load's moment, with
//!    the arm's taper): what is not a muscle, an inertia in a transient or a contact. A couple
//!    or a force at the tip (powers 0, 1) would bend the thin tip far more than any marker
//!    sees, and more such shapes take more of the sensors' noise into the law;
//! 5. the design's stretch `ν1d − 1`, and the estimated one when the design was set;
//! 6. the stretch of an axial load along the arm, `(1 − s/L0)/EA`.
//!
//! Where the sensors do not see the stretch, 5 and 6 are left out and every combination
//! carries the stretch the muscles hold instead ([`Basis::held`]).

use super::EstimatorSettings;
use super::shape;
use super::{BASIS, Track};
use crate::Real;
use crate::model::{ArmState, Model, Strains};

/// The first candidate of stretch alone (see the module).
const STRETCH: usize = 7;

/// The shapes, per point of the controller's grid.
#[derive(Clone, Debug)]
pub struct Basis<T, const N: usize> {
    /// How many shapes are in use: the first `count`.
    pub count: usize,
    /// The first shape of stretch alone: those before it are curvature alone.
    pub first_stretch: usize,
    /// Each shape's curvature per Voronoi point, m⁻¹ per unit coefficient.
    pub kappa: [[T; N]; BASIS],
    /// Each shape's stretch `ν1 − 1` per element, per unit coefficient.
    pub stretch: [[T; N]; BASIS],
    /// Each shape's angle per element, `Σ_{k ≤ j} D_k κ_k`, rad per unit coefficient.
    pub angle: [[T; N]; BASIS],
    /// The stretch `ν1 − 1` per element that every combination carries: the one the muscles
    /// hold ([`super::held`]) where no shape is of stretch, else zero.
    pub held: [T; N],
}

impl<T: Real, const N: usize> Basis<T, N> {
    /// No shapes.
    pub const EMPTY: Self = Self {
        count: 0,
        first_stretch: 0,
        kappa: [[T::ZERO; N]; BASIS],
        stretch: [[T::ZERO; N]; BASIS],
        angle: [[T::ZERO; N]; BASIS],
        held: [T::ZERO; N],
    };

    /// The shapes of `model` with `design` the design and `current` the estimated strains
    /// `(κ, ν1 − 1)` (see the module), orthonormalised; of curvature alone if `with_stretch` is
    /// false. [`Basis::held`] is kept.
    pub fn build(
        &mut self,
        model: &Model<T, N>,
        design: &Strains<T, N>,
        current: (&[T; N], &[T; N]),
        with_stretch: bool,
    ) {
        self.count = 0;
        let length = model.rest_length * T::lit(N as f64);
        let mut kappa = [T::zero(); N];
        let mut stretch = [T::zero(); N];
        for candidate in 0..BASIS {
            if candidate == STRETCH {
                self.first_stretch = self.count;
                if !with_stretch {
                    break;
                }
            }
            for k in 0..N {
                let v = &model.voronoi[k];
                let e = &model.elements[k];
                let along = T::one() - v.s / length;
                (kappa[k], stretch[k]) = match candidate {
                    0 => (design.kappa[k], T::zero()),
                    1 => (current.0[k], T::zero()),
                    c @ 2..=5 => (
                        v.muscle_lever * model.voronoi_profiles[k][c - 2] / v.bend_stiffness,
                        T::zero(),
                    ),
                    6 => (along * along * along / v.bend_stiffness, T::zero()),
                    STRETCH => (T::zero(), design.nu[k][0] - T::one()),
                    8 => (T::zero(), current.1[k]),
                    _ => (T::zero(), (T::one() - e.s / length) / e.axial_stiffness),
                };
            }
            self.add(model, &mut kappa, &mut stretch);
        }
        for i in 0..self.count {
            let mut theta = T::zero();
            for k in 0..N {
                theta += model.voronoi[k].length * self.kappa[i][k];
                self.angle[i][k] = theta;
            }
        }
    }

    /// Adds the candidate shape `(kappa, stretch)` if it is independent of the shapes in use
    /// (modified Gram–Schmidt in the energy; the candidate is overwritten).
    fn add(&mut self, model: &Model<T, N>, kappa: &mut [T; N], stretch: &mut [T; N]) {
        let own = energy(model, kappa, stretch, kappa, stretch);
        if !(own.is_finite() && own > T::zero()) {
            return;
        }
        for i in 0..self.count {
            let p = energy(model, kappa, stretch, &self.kappa[i], &self.stretch[i]);
            for k in 0..N {
                kappa[k] -= p * self.kappa[i][k];
                stretch[k] -= p * self.stretch[i][k];
            }
        }
        let left = energy(model, kappa, stretch, kappa, stretch);
        // Independent beyond round-off: more than a thousandth of its norm is new.
        if !left.is_finite() || left <= own * T::lit(1e-6) {
            return;
        }
        let scale = T::one() / left.fast_sqrt();
        let i = self.count;
        for k in 0..N {
            self.kappa[i][k] = kappa[k] * scale;
            self.stretch[i][k] = stretch[k] * scale;
        }
        self.count += 1;
    }

    /// Moves `tracks`, kept in `old`'s shapes, into these: each strain field (the values, the
    /// rates) projected onto the new shapes, each variance carried by the squares of the
    /// projection.
    pub fn carry_over(&self, model: &Model<T, N>, old: &Self, tracks: &mut [Track<T>; BASIS]) {
        let mut moved = [Track::ZERO; BASIS];
        for (i, m) in moved.iter_mut().enumerate().take(self.count) {
            for (j, t) in tracks.iter().enumerate().take(old.count) {
                let p = energy(
                    model,
                    &self.kappa[i],
                    &self.stretch[i],
                    &old.kappa[j],
                    &old.stretch[j],
                );
                m.value += p * t.value;
                m.rate += p * t.rate;
                for (a, b) in m.covariance.iter_mut().zip(&t.covariance) {
                    *a += p * p * *b;
                }
            }
        }
        *tracks = moved;
    }

    /// The coefficients of the strain field `(kappa, stretch)` (`ν1 − 1`) projected onto the
    /// shapes in the energy: the nearest combination of them.
    pub fn project(&self, model: &Model<T, N>, kappa: &[T; N], stretch: &[T; N]) -> [T; BASIS] {
        let mut c = [T::zero(); BASIS];
        for (i, ci) in c.iter_mut().enumerate().take(self.count) {
            *ci = energy(model, kappa, stretch, &self.kappa[i], &self.stretch[i]);
        }
        c
    }

    /// The strains of coefficients `c`: curvature per Voronoi point and stretch `ν1 − 1` per
    /// element ([`Basis::held`] among it), into `kappa` and `stretch`.
    pub fn strains(&self, c: &[T; BASIS], kappa: &mut [T; N], stretch: &mut [T; N]) {
        self.combine(c, kappa, stretch);
        for (s, &h) in stretch.iter_mut().zip(&self.held) {
            *s += h;
        }
    }

    /// `Σ c_i` times the shapes alone, into `kappa` and `stretch`: the strains' rates of
    /// coefficient rates `c`. (The shapes before [`Basis::first_stretch`] are curvature alone,
    /// the rest stretch alone, so that each sum takes only its own.)
    fn combine(&self, c: &[T; BASIS], kappa: &mut [T; N], stretch: &mut [T; N]) {
        *kappa = [T::zero(); N];
        *stretch = [T::zero(); N];
        let split = self.first_stretch.min(self.count);
        for (shape, &ci) in self.kappa[..split].iter().zip(&c[..split]) {
            for (k, &s) in kappa.iter_mut().zip(shape) {
                *k += ci * s;
            }
        }
        let (shapes, weights) = (&self.stretch[split..self.count], &c[split..self.count]);
        for (shape, &ci) in shapes.iter().zip(weights) {
            for (k, &s) in stretch.iter_mut().zip(shape) {
                *k += ci * s;
            }
        }
    }

    /// The state of `tracks` predicted `lead` s ahead, without changing them: the shape of
    /// their values, moving at their rates, into `out`.
    pub fn state(
        &self,
        model: &Model<T, N>,
        tracks: &[Track<T>; BASIS],
        lead: T,
        settings: &EstimatorSettings<T>,
        out: &mut ArmState<T, N>,
    ) {
        let mut values = [T::zero(); BASIS];
        let mut rates = [T::zero(); BASIS];
        for (i, t) in tracks.iter().enumerate() {
            (values[i], rates[i]) = t.ahead(lead, settings);
        }
        let (mut kappa, mut stretch) = ([T::zero(); N], [T::zero(); N]);
        let (mut kappa_rate, mut stretch_rate) = ([T::zero(); N], [T::zero(); N]);
        self.strains(&values, &mut kappa, &mut stretch);
        self.combine(&rates, &mut kappa_rate, &mut stretch_rate);
        shape::shoot(model, [&kappa, &stretch], [&kappa_rate, &stretch_rate], out);
    }
}

/// The energy product of two shapes (see the module), J.
fn energy<T: Real, const N: usize>(
    model: &Model<T, N>,
    kappa_a: &[T; N],
    stretch_a: &[T; N],
    kappa_b: &[T; N],
    stretch_b: &[T; N],
) -> T {
    let ds = model.rest_length;
    let mut sum = T::zero();
    for k in 0..N {
        let v = &model.voronoi[k];
        sum += v.length * v.bend_stiffness * kappa_a[k] * kappa_b[k];
        sum += ds * model.elements[k].axial_stiffness * stretch_a[k] * stretch_b[k];
    }
    sum
}
