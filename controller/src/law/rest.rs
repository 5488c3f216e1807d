//! Where the arm would come to rest under the last step's forces (docs/MODEL.md §8.3): the
//! tip's trim's prediction of the settled tip, before the arm has settled.
//!
//! At rest, with a free tip and no load, the arm carries no stress. The model's stress at the
//! measured strains under the applied activations, the observer's estimate included, is
//! `σ = σ_el(w) + Σ_i u_i s_i + δσ` (per element `(n1, n2)`, per Voronoi point `m`; `s_i` muscle
//! `i`'s stress at unit activation, `δσ` the estimate summed from the tip, as in
//! `compensation.rs`). Its derivative in the strains is the rod's stiffness `K` whatever the
//! muscles do: where the law is free it shapes the energy to `V^d`, whose stiffness is the
//! rod's, and where a muscle is saturated its activation stays put. One Newton step from the
//! measured strains, `w − K⁻¹ σ` (local: `n1/EA`, `n2/GA`, `m/EI`), is then the rest the
//! forces are taking the arm to, and its shape's tip the predicted one.

use super::Controller;
use crate::Real;
use crate::design::matching;
use crate::model::{ModelStore, Strains};

impl<T: Real, const N: usize, M: ModelStore<T, N>> Controller<T, N, M> {
    /// The strains of the rest the last step's forces take the arm to (see the module), into
    /// `rest`; false (and `rest` untouched) before the first step. The model's stress but the
    /// shear and the estimate is the matching condition's residual under the applied
    /// activations (`design::matching`), so that a board holds its kernel once. Out of line:
    /// a board runs it in its period's interrupt, whose frame it then leaves alone.
    #[inline(never)]
    pub fn rest_strains(&self, rest: &mut Strains<T, N>) -> bool {
        if !self.configured || !self.forces_current {
            return false;
        }
        let model = self.model.get();
        rest.nu = self.nu;
        rest.kappa = self.kappa;
        // Per point: `[φ R_k/EI_k, R_j/EA_j]`, the bending and the axial residual in strain.
        let mut scaled = [[T::zero(); 2]; N];
        matching::scaled_residual(model, &self.applied, rest, &mut scaled);
        let (ds, dm) = if self.disturbed {
            self.disturbance_stress()
        } else {
            ([[T::zero(); 2]; N], [T::zero(); N])
        };
        for j in 0..N {
            let (e, v) = (&model.elements[j], &model.voronoi[j]);
            rest.nu[j][0] -= scaled[j][1] + ds[j][0] / e.axial_stiffness;
            // The shear's stress is `GA ν2` and the estimate's: the muscles make none.
            rest.nu[j][1] = -ds[j][1] / e.shear_stiffness;
            rest.kappa[j] -= scaled[j][0] / v.muscle_lever + dm[j] / v.bend_stiffness;
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use crate::ArmParams;
    use crate::design::{matching, shooting};
    use crate::law::test_support::{ALPHA, at_design, entries, largest_gap};
    use crate::law::{Controller, LawSettings, Strains};

    const N: usize = 20;

    /// At the design's shape the matching condition balances the stress, so the rest is where
    /// the arm is.
    #[test]
    fn the_rest_of_a_balanced_arm_is_where_it_is() {
        let (mut law, state, alpha) = at_design::<f64, N>(true);
        let mut w = Strains::rest();
        matching::solve(law.model(), &alpha, &mut w);
        let act = law.step(&state);
        let mut rest = Strains::ZERO;
        assert!(law.rest_strains(&mut rest));
        let apart = largest_gap(entries(&rest), entries(&w));
        let answered = largest_gap(&act.activations, &alpha);
        println!("rest {apart:.2e} from the strains; the law answered α within {answered:.1e}");
        // Measured 3.2e-12 (the law's answer within 7e-14 of α, through the stiffnesses'
        // inverse); 3e-11 is about 10× that.
        assert!(apart < 3e-11, "{apart:e}");
    }

    /// Hill's law off, the muscles' stress does not depend on the strains and the rest is
    /// exact: from the design's shape of one α, under whatever the law answers for another's
    /// target, it is the matching condition's solution for that answer.
    #[test]
    fn without_hill_the_rest_is_the_answers_equilibrium() {
        let mut p = ArmParams::default();
        p.muscles.hill.enabled = false;
        let mut law = Controller::<f64, N>::new(&p, LawSettings::default()).unwrap();
        let alpha = ALPHA;
        let other = [0.3, 0.2, 0.0, 0.1, 0.4, 0.0, 0.2, 0.0, 0.1, 0.3, 0.0, 0.2];
        let (mut here, mut there) = (Strains::rest(), Strains::rest());
        matching::solve(law.model(), &alpha, &mut here);
        matching::solve(law.model(), &other, &mut there);
        law.set_target(&there).unwrap();
        let u = law
            .step(&shooting::rest_state(law.model(), &here))
            .activations;
        let mut expected = Strains::rest();
        matching::solve(law.model(), &u, &mut expected);
        let mut rest = Strains::ZERO;
        assert!(law.rest_strains(&mut rest));
        let apart = largest_gap(entries(&rest), entries(&expected));
        let moved = largest_gap(&here.kappa, &expected.kappa);
        println!("rest {apart:.2e} from the answer's equilibrium, {moved:.2e} 1/m from here");
        // Measured 3.6e-15: round-off of one linear solve; 4e-14 is about 10× that. The
        // equilibrium is far from where the arm is (curvatures tens of 1/m apart).
        assert!(moved > 1.0, "{moved:e}");
        assert!(apart < 4e-14, "{apart:e}");
    }
}
