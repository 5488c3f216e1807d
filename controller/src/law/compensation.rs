//! The integral action's cancellation (docs/MODEL.md §8): the activations that make the
//! muscles also supply an estimated disturbance, weighed by the strain it would leave.
//!
//! The observer ([`crate::integral`]) estimates a generalised force `d` the model misses. Summed
//! from the free tip ([`stress_of_force`]) it is a stress field `δσ = (δn1, δn2, δm)`: the stress
//! the arm carries that the model does not. The muscles cancel it where they can: the offset
//! `ξ` on the law's answer `u` minimises the strain the rest would leave,
//!
//! `½ (δσ + Σ_i ξ_i s_i)ᵀ C (δσ + Σ_i ξ_i s_i)`,  `0 ≤ u + ξ ≤ 1`,
//!
//! with `s_i` muscle `i`'s stress at unit activation (this step's Hill factors), `C` the
//! compliance (`Δs/EA` per element, `D/EI` per Voronoi point; the muscles make no shear, which
//! drops out) — a box QP of twelve variables, `M_ik = s_iᵀ C s_k`, `y_i = s_iᵀ C δσ`. Weighed
//! by the compliance rather than by the law's force metric, the stiff axial and shear
//! directions a coarse grid's chords corrupt count as the strain they are, not as the force.
//! The box is the anti-windup: no muscle is asked past its range, and what the saturated ones
//! cannot supply the free ones supply as the strain it leaves is least.

use nalgebra::{SMatrix, SVector};

use super::Controller;
use crate::Real;
use crate::groups::{GROUPS, Group, LONGITUDINAL};
use crate::math::Vector;
use crate::model::{Activations, MUSCLES, Model, ModelStore, operator};
use crate::qp::BoxQp;

/// `M`'s diagonal is raised by this share of its largest entry: a muscle pair with the same
/// stress up to a multiple (a transverse muscle against the two longitudinal ones at its centre,
/// in their axial stress) makes `M` singular, while `y` has no part along it.
const REGULARISATION: f64 = 1e-6;

/// Per segment, the square roots of the compliance: `√(Δs/EA)` of element `j` (m/√N) and
/// `√(D/EI)` of Voronoi point `j` (1/√(N·m)); the model's, set up once with the law.
pub(super) fn compliance_roots<T: Real, const N: usize>(model: &Model<T, N>) -> [[T; 2]; N] {
    let ds = model.rest_length;
    core::array::from_fn(|j| {
        let v = &model.voronoi[j];
        [
            (ds / model.elements[j].axial_stiffness).fast_sqrt(),
            (v.length / v.bend_stiffness).fast_sqrt(),
        ]
    })
}

impl<T: Real, const N: usize, M: ModelStore<T, N>> Controller<T, N, M> {
    /// The law's answer `paper` with the disturbance's offset `ξ` added (see the module), in
    /// [0, 1].
    #[inline(never)]
    pub(super) fn compensated(&mut self, paper: &Activations<T>) -> Activations<T> {
        let mut qp = BoxQp {
            h: SMatrix::zeros(),
            z: SVector::zeros(),
            lo: SVector::from_fn(|i, _| -paper[i]),
            hi: SVector::from_fn(|i, _| T::one() - paper[i]),
        };
        self.compliance_products(&mut qp.h, &mut qp.z);
        let largest = (0..MUSCLES).fold(T::zero(), |m, i| m.max(qp.h[(i, i)]));
        if !(largest > T::zero() && largest.is_finite()) {
            return *paper;
        }
        let scale = T::one() / largest;
        // `(M + r I) scale` and `−y scale`, in place: no matrix temporary on the period's stack.
        let ridge = T::lit(REGULARISATION) * largest;
        for i in 0..MUSCLES {
            qp.h[(i, i)] += ridge;
        }
        qp.h *= scale;
        qp.z *= -scale;
        let offset = qp.solve(&self.compensation, &self.settings.qp).x;
        self.compensation = offset;
        core::array::from_fn(|i| (paper[i] + offset[i]).max(T::zero()).min(T::one()))
    }

    /// The disturbance as a stress field on this step's state: `(δn1, δn2)` per element (N),
    /// `δm` per Voronoi point (N·m).
    pub(super) fn disturbance_stress(&self) -> ([Vector<T>; N], [T; N]) {
        let (mut stress, mut couple) = ([[T::zero(); 2]; N], [T::zero(); N]);
        operator::stress_of_force(
            self.model.get().rest_length,
            &self.directors,
            &self.nu,
            &self.disturbance,
            &mut stress,
            &mut couple,
        );
        (stress, couple)
    }

    /// `M = Sᵀ C S` and `y = Sᵀ C δσ` of the disturbance on this step's state, on the
    /// muscles' windows' overlaps, into `h` and `y` (zero on entry, and left so off them), as
    /// dot products of each muscle's stress scaled by the compliance's square root
    /// (`√(Δs/EA) n1`, `√(D/EI) m` per segment, [`compliance_roots`]), as the law forms its
    /// Gram matrix. Out of line: its fields (the disturbance's stress, each muscle's scaled
    /// one) take the period's stack only while it runs, not under the QP's solve.
    #[inline(never)]
    fn compliance_products(
        &self,
        h: &mut SMatrix<T, MUSCLES, MUSCLES>,
        y: &mut SVector<T, MUSCLES>,
    ) {
        let (stress, couple) = self.disturbance_stress();
        let root = &self.compliance_roots;
        let disturbance: [[T; 2]; N] =
            core::array::from_fn(|j| [root[j][0] * stress[j][0], root[j][1] * couple[j]]);
        let mut scaled = [[[T::zero(); 2]; N]; MUSCLES];
        for (i, field) in scaled.iter_mut().enumerate() {
            let (a, b) = self.windows[i];
            for j in a..b.min(N) {
                let (tension, couple) = self.unit_stress(i, j);
                field[j] = [root[j][0] * tension, root[j][1] * couple];
            }
        }
        for o in &self.overlaps[..self.overlap_count] {
            let [i, k, start, end] = [o.i, o.k, o.start, o.end].map(usize::from);
            let end = end.min(N);
            let si = scaled[i][start..end].as_flattened();
            let hik = T::dot(si, scaled[k][start..end].as_flattened());
            h[(i, k)] = hik;
            h[(k, i)] = hik;
            if i == k {
                y[i] = T::dot(si, disturbance[start..end].as_flattened());
            }
        }
    }

    /// Muscle `i`'s tension on element `j` (N) and couple at Voronoi point `j` (N·m) at unit
    /// activation, with this step's Hill factors: what [`super::MuscleKernel`] puts through
    /// the operator.
    fn unit_stress(&self, i: usize, j: usize) -> (T, T) {
        let (g, model) = (Group::index_of(i), self.model.get());
        let tension = model.element_profiles[j][i] * self.unit_tensions[j][g.min(GROUPS - 1)];
        let couple = if g < LONGITUDINAL {
            model.voronoi_profiles[j][i] * self.unit_couples[j][g]
        } else {
            T::zero()
        };
        (tension, couple)
    }
}
