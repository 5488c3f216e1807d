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

use super::compensation::unit_stress;
use super::{Controller, unit_stresses};
use crate::Real;
use crate::groups::{GROUPS, LONGITUDINAL};
use crate::math::Vector as Pair;
use crate::model::{Model, ModelStore, Strains, muscle};

impl<T: Real, const N: usize, M: ModelStore<T, N>> Controller<T, N, M> {
    /// The strains of the rest the last step's forces take the arm to (see the module), into
    /// `rest`; false (and `rest` untouched) before the first step.
    pub fn rest_strains(&self, rest: &mut Strains<T, N>) -> bool {
        if !self.configured || !self.forces_current {
            return false;
        }
        let model = self.model.get();
        let (mut stress, mut couple) = self.elastic_stress();
        if self.disturbed {
            let (ds, dm) = self.disturbance_stress();
            for j in 0..N {
                stress[j][0] += ds[j][0];
                stress[j][1] += ds[j][1];
                couple[j] += dm[j];
            }
        }
        for j in 0..N {
            let (mut tension, mut torque) = (stress[j][0], couple[j]);
            let unit = static_unit_stresses(model, &self.nu, &self.kappa, j);
            for (i, &u) in self.applied.iter().enumerate() {
                let (t, c) = unit_stress(model, i, j, (&unit.0, &unit.1));
                tension += u * t;
                torque += u * c;
            }
            let e = &model.elements[j];
            rest.nu[j] = [
                self.nu[j][0] - tension / e.axial_stiffness,
                self.nu[j][1] - stress[j][1] / e.shear_stiffness,
            ];
            rest.kappa[j] = self.kappa[j] - torque / model.voronoi[j].bend_stiffness;
        }
        true
    }
}

/// The unit stresses per group at point `j` at rest (Hill's static factors, `Fv = 1`), as
/// the law's `unit_tensions` and `unit_couples` hold them; with Hill's law off, 1 and `∓φ`.
fn static_unit_stresses<T: Real, const N: usize>(
    model: &Model<T, N>,
    nu: &[Pair<T>; N],
    kappa: &[T; N],
    j: usize,
) -> ([T; GROUPS], [T; LONGITUDINAL]) {
    let hill = &model.hill;
    let lever = model.voronoi[j].muscle_lever;
    if !hill.enabled {
        return unit_stresses(lever, [T::one(); GROUPS], [T::one(); LONGITUDINAL]);
    }
    let (_, element) = muscle::element_static(hill, model.elements[j].muscle_lever, nu, kappa, j);
    let (_, voronoi) = muscle::voronoi_static(hill, lever, nu, kappa, j);
    unit_stresses(lever, element, voronoi)
}

#[cfg(test)]
mod tests {
    use crate::ArmParams;
    use crate::design::{matching, shooting};
    use crate::law::test_support::{ALPHA, at_design};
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
        let flat = |s: &Strains<f64, N>| {
            let (nu, kappa) = (s.nu.as_flattened().to_vec(), s.kappa.to_vec());
            [nu, kappa].concat()
        };
        let apart = flat(&rest)
            .iter()
            .zip(flat(&w))
            .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
        let answered = act
            .activations
            .iter()
            .zip(&alpha)
            .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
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
        let apart = rest
            .kappa
            .iter()
            .zip(&expected.kappa)
            .chain(
                rest.nu
                    .as_flattened()
                    .iter()
                    .zip(expected.nu.as_flattened()),
            )
            .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
        let moved = here
            .kappa
            .iter()
            .zip(&expected.kappa)
            .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
        println!("rest {apart:.2e} from the answer's equilibrium, {moved:.2e} 1/m from here");
        // Measured 3.6e-15: round-off of one linear solve; 4e-14 is about 10× that. The
        // equilibrium is far from where the arm is (curvatures tens of 1/m apart).
        assert!(moved > 1.0, "{moved:e}");
        assert!(apart < 4e-14, "{apart:e}");
    }
}
