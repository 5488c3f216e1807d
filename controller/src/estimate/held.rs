//! The stretch the muscles hold, where no sensor sees it (docs/MODEL.md §7.2).
//!
//! Along an arm with a free tip and no load on it the internal axial force vanishes, so that at
//! element `j` the elastic and the muscles' axial stresses cancel:
//! `EA_j (ν1_j − 1) + n1_j(u) = 0`, with `n1_j(u)` the muscles' tension at activations `u`
//! (N, [`muscle::tension`], with Hill's static factors at the element's muscle stretches). The
//! axial modes are an order of magnitude faster than the bending ones, so that the arm's stretch
//! follows its activations while it bends, and the law's own last answer gives it.

use crate::Real;
use crate::model::{Activations, Model, muscle, strain};

/// Fixed-point passes on Hill's factors a period, from the last period's stretch: a pass cuts
/// the error about fivefold (`Fl` is flat near the muscles' rest stretch), and the stretch
/// changes little between periods.
const PASSES: usize = 2;

/// The stretch `ν1 − 1` per element the activations `u` hold on `model`'s arm of curvature
/// `kappa` (m⁻¹ per Voronoi point), into `stretch`, which holds the last stretch on entry
/// (where Hill's factors are first taken).
pub fn held_stretch<T: Real, const N: usize>(
    model: &Model<T, N>,
    u: &Activations<T>,
    kappa: &[T; N],
    stretch: &mut [T; N],
) {
    for j in 0..N {
        let e = &model.elements[j];
        let weights = muscle::group_weights(&model.element_profiles[j], u);
        let kbar = strain::kappa_at_element(kappa, j);
        for _ in 0..PASSES {
            let nu = [T::one() + stretch[j], T::zero()];
            let s = muscle::element_stretches(e.muscle_lever, nu, kbar);
            let factors = s.map(|s| model.hill.static_factor(s));
            stretch[j] = -muscle::tension(weights, factors) / e.axial_stiffness;
        }
    }
}
