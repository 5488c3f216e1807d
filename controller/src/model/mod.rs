//! The discrete planar Cosserat arm (docs/MODEL.md §2–3), shared by the plant and the controller.
//!
//! - [`geometry`]: tapered sections, stiffnesses, masses and inertias on each index space;
//! - [`strain`]: strains and strain rates of a state, the elastic stress and energy;
//! - [`muscle`]: the twelve muscles, their profiles and Hill's law;
//! - [`operator`]: the one operator that turns a material-frame stress field into generalised
//!   forces.
//!
//! The kernels take slices (one entry per point of an index space, see the crate docs); the
//! const-generic [`Model`] holds the precomputed fields for a compile-time element count.

pub mod geometry;
pub mod muscle;
pub mod operator;
pub mod state;
pub mod strain;

pub use crate::groups::{Group, MUSCLES};
pub use geometry::{ElementProps, NodeProps, VoronoiProps};
pub use muscle::{Activations, Hill};
pub use state::{ArmState, Strains};

use crate::math::Wrench;
use crate::{ArmParams, ParamError, Real};

/// A wrench's three scalars per point for each of the twelve muscles: the law's weighted muscle
/// forces `G_i` per segment (`F_x`, `F_y`, `τ`), or the design's sensitivities per point in
/// the same slots (`∂κ/∂α_i`, `∂ν1/∂α_i` and a constrained task's `∂c_j/∂α_i`). One buffer
/// serves both on a board.
pub type MuscleFields<T, const N: usize> = [[Wrench<T>; N]; MUSCLES];

/// The precomputed arm of `N` elements in precision `T`: every field that does not depend on
/// the state (sections, stiffnesses, masses, muscle profiles).
#[derive(Clone, Debug)]
pub struct Model<T, const N: usize> {
    /// Element rest length `Δs = L0 / N`, m.
    pub rest_length: T,
    /// Properties of the free nodes (free node `i` is node `i + 1`).
    pub nodes: [NodeProps<T>; N],
    /// Properties of the elements.
    pub elements: [ElementProps<T>; N],
    /// Properties of the Voronoi points (point 0 is the clamp).
    pub voronoi: [VoronoiProps<T>; N],
    /// Muscle force magnitude at unit activation without Hill's factors, `A_m n_max g_i(s)`
    /// (N), at each element centre, muscle order LMt 0–3, LMb 0–3, TM 0–3.
    pub element_profiles: [[T; MUSCLES]; N],
    /// The same at each Voronoi point.
    pub voronoi_profiles: [[T; MUSCLES]; N],
    /// Hill's law in working precision.
    pub hill: Hill<T>,
}

impl<T: Real, const N: usize> Model<T, N> {
    /// All zero: a placeholder for static storage, to be filled by [`Model::init`].
    pub const EMPTY: Self = Self {
        rest_length: T::ZERO,
        nodes: [NodeProps::ZERO; N],
        elements: [ElementProps::ZERO; N],
        voronoi: [VoronoiProps::ZERO; N],
        element_profiles: [[T::ZERO; MUSCLES]; N],
        voronoi_profiles: [[T::ZERO; MUSCLES]; N],
        hill: Hill::OFF,
    };

    /// Validates the parameters and precomputes the model.
    pub fn new(params: &ArmParams) -> Result<Self, ParamError> {
        let mut model = Self::EMPTY;
        model.init(params)?;
        Ok(model)
    }

    /// Validates the parameters and precomputes the model in place (no large temporaries, for
    /// a model in static storage). On error `self` is left unchanged.
    pub fn init(&mut self, params: &ArmParams) -> Result<(), ParamError> {
        const { assert!(N >= 2, "a rod needs at least 2 elements") };
        params.validate()?;
        self.rest_length = geometry::rest_length(params, N);
        fill_fields(
            params,
            FieldsMut {
                nodes: &mut self.nodes,
                elements: &mut self.elements,
                voronoi: &mut self.voronoi,
                element_profiles: &mut self.element_profiles,
                voronoi_profiles: &mut self.voronoi_profiles,
            },
        );
        self.hill = Hill::new(&params.muscles.hill);
        Ok(())
    }
}

/// The model's per-point fields, borrowed for filling: a [`Model`]'s arrays, or the plant's
/// run-time-sized vectors. All slices have the rod's element count.
pub struct FieldsMut<'a, T> {
    /// Per free node.
    pub nodes: &'a mut [NodeProps<T>],
    /// Per element.
    pub elements: &'a mut [ElementProps<T>],
    /// Per Voronoi point.
    pub voronoi: &'a mut [VoronoiProps<T>],
    /// Muscle profiles at the element centres (see [`Model::element_profiles`]).
    pub element_profiles: &'a mut [[T; MUSCLES]],
    /// Muscle profiles at the Voronoi points.
    pub voronoi_profiles: &'a mut [[T; MUSCLES]],
}

/// Where a controller keeps its [`Model`]: in place (the model itself, the default), or in
/// storage it shares with another reader, such as a board's background re-design, which then
/// needs no copy of it. The model is written only when the controller is set up.
pub trait ModelStore<T, const N: usize> {
    /// The model held.
    fn get(&self) -> &Model<T, N>;
}

impl<T, const N: usize> ModelStore<T, N> for Model<T, N> {
    #[inline(always)]
    fn get(&self) -> &Self {
        self
    }
}

/// Fills the per-point fields of a rod of `fields.nodes.len()` elements from validated
/// parameters: the one definition of the discrete arm, for the controller's model and the
/// plant alike.
pub fn fill_fields<T: Real>(params: &ArmParams, fields: FieldsMut<'_, T>) {
    let n = fields.nodes.len();
    for j in 0..n {
        fields.nodes[j] = geometry::node_props(params, n, j);
        fields.elements[j] = geometry::element_props(params, n, j);
        fields.voronoi[j] = geometry::voronoi_props(params, n, j);
        fields.element_profiles[j] = muscle::profile(params, geometry::element_s(params, n, j));
        fields.voronoi_profiles[j] = muscle::profile(params, geometry::voronoi_s(params, n, j));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The relative difference of a single-precision value from a non-zero double one.
    fn relative(x: f32, y: f64) -> f64 {
        ((f64::from(x) - y) / y).abs()
    }

    /// Muscle `i`'s profile at the element centres, then at the Voronoi points.
    fn profile_of<T: Real>(m: &Model<T, 25>, i: usize) -> std::vec::Vec<T> {
        let (e, v) = (&m.element_profiles, &m.voronoi_profiles);
        e.iter().chain(v).map(|g| g[i]).collect()
    }

    /// A board's model, built in single precision, is the host's `f64` model rounded to a few
    /// ulp: an independent check of the `f32` set-up against the `f64` one.
    #[test]
    fn the_single_precision_model_is_the_double_one_to_a_few_ulp() {
        for strength in [1.0, 1.5] {
            let p = ArmParams::nominal_in::<f32>(strength, true).for_board();
            let single = Model::<f32, 25>::new(&p).unwrap();
            let double = Model::<f64, 25>::new(&p).unwrap();
            let mut worst = relative(single.rest_length, double.rest_length);
            for j in 0..25 {
                let (e, f) = (single.elements[j], double.elements[j]);
                let (v, w) = (single.voronoi[j], double.voronoi[j]);
                let (n, m) = (single.nodes[j], double.nodes[j]);
                let pairs = [
                    (e.s, f.s),
                    (e.radius, f.radius),
                    (e.axial_stiffness, f.axial_stiffness),
                    (e.shear_stiffness, f.shear_stiffness),
                    (e.inertia, f.inertia),
                    (e.muscle_lever, f.muscle_lever),
                    (v.s, w.s),
                    (v.length, w.length),
                    (v.inv_length, w.inv_length),
                    (v.bend_stiffness, w.bend_stiffness),
                    (v.muscle_lever, w.muscle_lever),
                    (n.s, m.s),
                    (n.radius, m.radius),
                    (n.mass, m.mass),
                    (n.length, m.length),
                ];
                for (x, y) in pairs.into_iter().filter(|&(_, y)| y != 0.0) {
                    worst = worst.max(relative(x, y));
                }
            }
            // Each operation rounds once in f32 (2⁻²⁴ = 6e-8), but the radius near the tip is a
            // difference of numbers ten times larger (3 bits lost), and the stiffnesses and
            // inertias take its square and fourth power: measured 1.7e-6.
            std::println!("strength {strength}: the geometry {worst:e} apart");
            assert!(
                worst < 1e-5,
                "strength {strength}: the geometry {worst:e} apart"
            );
            let (mut worst, mut flips) = (0.0f64, 0);
            for i in 0..MUSCLES {
                let (x, y) = (profile_of(&single, i), profile_of(&double, i));
                let peak = y.iter().fold(0.0f64, |a, &b| a.max(b));
                for (&x, &y) in x.iter().zip(&y) {
                    if (x == 0.0) != (y == 0.0) {
                        // A point on the edge of the support, 4 widths out, where the two
                        // precisions round the distance to either side: e^{−8} ≈ 3.4e-4 of
                        // the peak, times the taper's area there (at most 1.5× the peak's).
                        flips += 1;
                        assert!(f64::from(x).max(y) < 1e-3 * peak, "muscle {i}: {x}, {y}");
                    } else if y != 0.0 {
                        worst = worst.max(relative(x, y));
                    }
                }
            }
            // The Gaussian's exponent amplifies the distance's rounding by z² (up to 16 at the
            // edge), the area carries the radius's, and the board's `exp` is within 3 ulp:
            // measured 6.4e-6, with 17 points on the supports' edges.
            std::println!("strength {strength}: profiles {worst:e} apart, {flips} edge points");
            assert!(
                worst < 2e-5,
                "strength {strength}: the profiles {worst:e} apart"
            );
        }
    }
}
