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
//! 5. the design's stretch `ν1d − 1`;
//! 6. per muscle, the stretch of its axial force alone, `P(s) Fl/EA` with Hill's static factor
//!    `Fl` at the design's strains (the top and the bottom longitudinal muscles apart, whose
//!    factors differ; with Hill off they are one): with a free tip and no load every static
//!    stretch at the design's strains is a combination of these, as item 3 is of the
//!    curvature with Hill off, and near them nearly.
//!
//! Where the sensors do not see the stretch, 5 and 6 are left out and every combination
//! carries the stretch the muscles hold instead ([`Basis::held`]). Items 5 and 6 are built only
//! with the crate's `stretch-shapes` feature; without it (a board's firmware) there are none,
//! and the estimator refuses what would fit them
//! ([`super::EstimatorError::NoStretchShapes`]). A shape is of curvature alone or of stretch
//! alone, so the two kinds are kept apart: shape `i` of the coefficients is curvature shape
//! `i` below [`Basis::first_stretch`] and stretch shape `i − first_stretch` from it.

use super::shape;
use super::{BASIS, Track};
use crate::Real;
use crate::groups::PER_GROUP;
use crate::model::{ArmState, Model, Strains, muscle};

/// The most shapes of curvature: items 1–4 of the module's candidates.
pub const CURVATURES: usize = 3 + PER_GROUP;

/// The most shapes of stretch: items 5 and 6, the design's and one per muscle.
#[cfg(feature = "stretch-shapes")]
pub const STRETCHES: usize = 1 + crate::groups::MUSCLES;

/// The most shapes of stretch: none, without the `stretch-shapes` feature.
#[cfg(not(feature = "stretch-shapes"))]
pub const STRETCHES: usize = 0;

/// The shapes, per point of the controller's grid.
#[derive(Clone, Debug)]
pub struct Basis<T, const N: usize> {
    /// How many shapes are in use: the first `count` coefficients.
    pub count: usize,
    /// How many shapes of curvature are in use: the coefficients before it are theirs, the
    /// rest (up to `count`) the stretch shapes'.
    pub first_stretch: usize,
    /// Each curvature shape's curvature per Voronoi point, m⁻¹ per unit coefficient.
    pub kappa: [[T; N]; CURVATURES],
    /// Each curvature shape's angle per element, `Σ_{k ≤ j} D_k κ_k`, rad per unit
    /// coefficient.
    pub angle: [[T; N]; CURVATURES],
    /// Each stretch shape's stretch `ν1 − 1` per element, per unit coefficient.
    pub stretch: [[T; N]; STRETCHES],
    /// The stretch `ν1 − 1` per element that every combination carries: the one the muscles
    /// hold ([`super::held`]) where no shape is of stretch, else zero.
    pub held: [T; N],
}

/// A basis's shapes alone, without their angles and the held stretch (which a build derives
/// anew): what [`Basis::carry_over`] reads of the basis a build replaces, so that a new
/// design's step holds half a basis on its stack, not a whole one.
#[derive(Clone, Debug)]
pub struct Shapes<T, const N: usize> {
    count: usize,
    first_stretch: usize,
    kappa: [[T; N]; CURVATURES],
    stretch: [[T; N]; STRETCHES],
}

impl<T: Real, const N: usize> Basis<T, N> {
    /// No shapes.
    pub const EMPTY: Self = Self {
        count: 0,
        first_stretch: 0,
        kappa: [[T::ZERO; N]; CURVATURES],
        angle: [[T::ZERO; N]; CURVATURES],
        stretch: [[T::ZERO; N]; STRETCHES],
        held: [T::ZERO; N],
    };

    /// The shapes of `model` with `design` the design and `current` the estimated curvature
    /// (m⁻¹ per Voronoi point; see the module), orthonormalised; of curvature alone if
    /// `with_stretch` is false. [`Basis::held`] is kept.
    pub fn build(
        &mut self,
        model: &Model<T, N>,
        design: &Strains<T, N>,
        current: &[T; N],
        with_stretch: bool,
    ) {
        let length = model.rest_length * T::lit(N as f64);
        let mut curvatures = 0;
        let mut shape = [T::zero(); N];
        for candidate in 0..CURVATURES {
            for (k, (v, value)) in model.voronoi.iter().zip(&mut shape).enumerate() {
                let along = T::one() - v.s / length;
                *value = match candidate {
                    0 => design.kappa[k],
                    1 => current[k],
                    6 => along * along * along / v.bend_stiffness,
                    c => v.muscle_lever * model.voronoi_profiles[k][c - 2] / v.bend_stiffness,
                };
            }
            curvatures += add(
                model,
                curvature_weight,
                &mut shape,
                &mut self.kappa,
                curvatures,
            );
        }
        let mut stretches = 0;
        let stretch_candidates = if with_stretch { STRETCHES } else { 0 };
        for candidate in 0..stretch_candidates {
            for (k, value) in shape.iter_mut().enumerate() {
                *value = match candidate {
                    0 => design.nu[k][0] - T::one(),
                    c => muscle_stretch(model, design, k, c - 1),
                };
            }
            stretches += add(
                model,
                stretch_weight,
                &mut shape,
                &mut self.stretch,
                stretches,
            );
        }
        self.first_stretch = curvatures;
        self.count = curvatures + stretches;
        for (shape, angle) in self.kappa.iter().zip(&mut self.angle).take(curvatures) {
            let mut theta = T::zero();
            for ((v, &kappa), a) in model.voronoi.iter().zip(shape).zip(angle) {
                theta += v.length * kappa;
                *a = theta;
            }
        }
    }

    /// A copy of the shapes, for [`Basis::carry_over`] once a build has replaced them.
    pub fn shapes(&self) -> Shapes<T, N> {
        Shapes {
            count: self.count,
            first_stretch: self.first_stretch,
            kappa: self.kappa,
            stretch: self.stretch,
        }
    }

    /// The curvature shapes in use.
    fn curvatures(&self) -> &[[T; N]] {
        &self.kappa[..self.first_stretch]
    }

    /// The stretch shapes in use.
    fn stretches(&self) -> &[[T; N]] {
        &self.stretch[..self.count - self.first_stretch]
    }

    /// The coefficients' row `f(angle)` of each curvature shape's angles, and `g(stretch)` of
    /// each stretch shape's stretch: a reading's derivative by the coefficients, where `f` and
    /// `g` are what the reading takes of an angle field and of a stretch field.
    pub fn row(&self, f: impl Fn(&[T; N]) -> T, g: impl Fn(&[T; N]) -> T) -> [T; BASIS] {
        let mut row = [T::zero(); BASIS];
        let (bent, stretched) = row.split_at_mut(self.first_stretch);
        for (r, angle) in bent.iter_mut().zip(&self.angle) {
            *r = f(angle);
        }
        for (r, stretch) in stretched.iter_mut().zip(self.stretches()) {
            *r = g(stretch);
        }
        row
    }

    /// Moves `tracks`, kept in the `old` shapes, into these: each strain field (the values, the
    /// rates) projected onto the new shapes, each variance carried by the squares of the
    /// projection.
    pub fn carry_over(
        &self,
        model: &Model<T, N>,
        old: &Shapes<T, N>,
        tracks: &mut [Track<T>; BASIS],
    ) {
        let mut moved = [Track::ZERO; BASIS];
        let (bent, stretched) = moved.split_at_mut(self.first_stretch);
        let (was_bent, was_stretched) = tracks.split_at(old.first_stretch);
        let curvatures = (self.curvatures(), &old.kappa[..old.first_stretch]);
        carry(model, curvature_weight, curvatures, was_bent, bent);
        let old_stretches = &old.stretch[..old.count - old.first_stretch];
        let stretches = (self.stretches(), old_stretches);
        carry(model, stretch_weight, stretches, was_stretched, stretched);
        *tracks = moved;
    }

    /// The coefficients of the strain field `(kappa, stretch)` (`ν1 − 1`) projected onto the
    /// shapes in the energy: the nearest combination of them.
    pub fn project(&self, model: &Model<T, N>, kappa: &[T; N], stretch: &[T; N]) -> [T; BASIS] {
        let mut c = [T::zero(); BASIS];
        let (bent, stretched) = c.split_at_mut(self.first_stretch);
        for (ci, shape) in bent.iter_mut().zip(self.curvatures()) {
            *ci = product(model, curvature_weight, kappa, shape);
        }
        for (ci, shape) in stretched.iter_mut().zip(self.stretches()) {
            *ci = product(model, stretch_weight, stretch, shape);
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
        for (shape, &ci) in self.curvatures().iter().zip(c) {
            for (k, &s) in kappa.iter_mut().zip(shape) {
                *k += ci * s;
            }
        }
        for (shape, &ci) in self.stretches().iter().zip(&c[self.first_stretch..]) {
            for (k, &s) in stretch.iter_mut().zip(shape) {
                *k += ci * s;
            }
        }
    }

    /// The shape of coefficients `values` moving at `rates`, into `out`.
    pub fn state(
        &self,
        model: &Model<T, N>,
        values: &[T; BASIS],
        rates: &[T; BASIS],
        out: &mut ArmState<T, N>,
    ) {
        let (mut kappa, mut stretch) = ([T::zero(); N], [T::zero(); N]);
        let (mut kappa_rate, mut stretch_rate) = ([T::zero(); N], [T::zero(); N]);
        self.strains(values, &mut kappa, &mut stretch);
        self.combine(rates, &mut kappa_rate, &mut stretch_rate);
        shape::shoot(model, [&kappa, &stretch], [&kappa_rate, &stretch_rate], out);
    }
}

/// A point's or an element's weight in the energy product (see the module): `D_k EI_k` for a
/// curvature at Voronoi point `k`, `Δs EA_k` for a stretch of element `k`, J per unit strain².
/// One kind's tracks `was`, kept in the old shapes, projected onto the new ones into `moved`
/// (`(new, old)` shapes of that kind, weighed by `weight`): see [`Basis::carry_over`].
fn carry<T: Real, const N: usize>(
    model: &Model<T, N>,
    weight: impl Fn(&Model<T, N>, usize) -> T + Copy,
    (new, old): (&[[T; N]], &[[T; N]]),
    was: &[Track<T>],
    moved: &mut [Track<T>],
) {
    for (m, shape) in moved.iter_mut().zip(new) {
        for (t, other) in was.iter().zip(old) {
            let p = product(model, weight, shape, other);
            m.value += p * t.value;
            m.rate += p * t.rate;
            for (a, b) in m.covariance.iter_mut().zip(&t.covariance) {
                *a += p * p * *b;
            }
        }
    }
}

fn curvature_weight<T: Real, const N: usize>(model: &Model<T, N>, k: usize) -> T {
    model.voronoi[k].length * model.voronoi[k].bend_stiffness
}

fn stretch_weight<T: Real, const N: usize>(model: &Model<T, N>, k: usize) -> T {
    model.rest_length * model.elements[k].axial_stiffness
}

/// The energy product of two strain fields of one kind, weighed by `weight`, J.
fn product<T: Real, const N: usize>(
    model: &Model<T, N>,
    weight: impl Fn(&Model<T, N>, usize) -> T,
    a: &[T; N],
    b: &[T; N],
) -> T {
    let mut sum = T::zero();
    for k in 0..N {
        sum += weight(model, k) * a[k] * b[k];
    }
    sum
}

/// Adds `candidate` to `shapes` as shape `count` if it is independent of the first `count`
/// (modified Gram–Schmidt in the energy; the candidate is overwritten); 1 if added, else 0.
fn add<T: Real, const N: usize, const M: usize>(
    model: &Model<T, N>,
    weight: impl Fn(&Model<T, N>, usize) -> T + Copy,
    candidate: &mut [T; N],
    shapes: &mut [[T; N]; M],
    count: usize,
) -> usize {
    let own = product(model, weight, candidate, candidate);
    if count == M || !(own.is_finite() && own > T::zero()) {
        return 0;
    }
    for shape in &shapes[..count] {
        let p = product(model, weight, candidate, shape);
        for (c, &s) in candidate.iter_mut().zip(shape) {
            *c -= p * s;
        }
    }
    let left = product(model, weight, candidate, candidate);
    // Independent beyond round-off: more than a thousandth of its norm is new.
    if !left.is_finite() || left <= own * T::lit(1e-6) {
        return 0;
    }
    let scale = T::one() / left.fast_sqrt();
    for (s, &c) in shapes[count].iter_mut().zip(candidate.iter()) {
        *s = c * scale;
    }
    1
}

/// Muscle `i`'s stretch candidate at element `k`: its axial force at unit activation over the
/// element's axial stiffness, `P_i Fl/EA`, with Hill's static factor of its group at the
/// design's strains (docs/MODEL.md §7.2).
fn muscle_stretch<T: Real, const N: usize>(
    model: &Model<T, N>,
    design: &Strains<T, N>,
    k: usize,
    i: usize,
) -> T {
    let e = &model.elements[k];
    let (_, factors) =
        muscle::element_static(&model.hill, e.muscle_lever, &design.nu, &design.kappa, k);
    model.element_profiles[k][i] * factors[i / PER_GROUP] / e.axial_stiffness
}
