//! Integral action as a disturbance observer (docs/MODEL.md §8): what the arm's forces differ
//! from the model's, estimated from its momentum, for the law's muscles to cancel as well.
//!
//! The law cancels its model's elastic and muscle forces; on an arm stiffer, softer, stronger
//! or weaker than the model, or damped otherwise, the rest is a generalised force `d` the
//! shaped system does not have, and it moves the closed loop's equilibrium. Per segment `j`
//! (node `j + 1`'s force, element `j`'s couple) the arm's momentum `p = (m v, J ω)` obeys
//! `ṗ = F(q, u) − γ p + d`, `F` the model's elastic and muscle forces
//! ([`crate::law::Controller::model_force`]) and `γ` the damping rate it assumes. The
//! momentum observer
//!
//! `r(t) = K (p(t) − p(0) − ∫₀ᵗ (F(q, u) − γ p + r) dτ)`
//!
//! needs no acceleration: `ṙ = K (d − r)`, so `r` follows `d` through a first-order filter of
//! time constant `1/K` (De Luca and Mattone 2003; Chen, Ballance, Gawthrop and O'Reilly 2000).
//! The law then makes the muscles supply `−r` besides the shaped force
//! ([`crate::law::Controller::set_disturbance`]); where `r = d` the arm's forces are the shaped
//! system's, whose equilibrium is the design. On the model's own arm `d = 0` and `r` stays at
//! what the time discretisation misses. The integral is over control periods, the forces at
//! each period's start (the activations are held over it).

use crate::Real;
use crate::estimate::scales::Scales;
use crate::law::{Actuation, Controller};
use crate::math::{WRENCH, Wrench};
use crate::model::{ArmState, MUSCLES, Model, ModelStore};

/// The observer's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IntegralSettings<T> {
    /// The observer's gain `K`, s⁻¹: the rate at which `r` follows the disturbance.
    pub gain: T,
    /// The control period, s.
    pub period: T,
    /// The damping rate `γ` the model assumes, s⁻¹ (the scenario's nominal one).
    pub damping: T,
}

/// The momentum observer (see the module).
#[derive(Clone, Debug)]
pub struct Observer<T, const N: usize> {
    settings: IntegralSettings<T>,
    /// Whether `initial` holds the momentum the integral starts from.
    started: bool,
    initial: [Wrench<T>; N],
    /// `∫ (F − γ p + r)` so far, and the integrand of the period under way.
    sum: [Wrench<T>; N],
    rate: [Wrench<T>; N],
    /// The estimate `r` (N, N·m per segment).
    residual: [Wrench<T>; N],
    /// The runaway bounds of a force entry (N) and a couple entry (N·m), from the model at the
    /// start ([`limits`]).
    limits: [T; 2],
    /// Restarts on a non-finite or runaway estimate.
    resets: u32,
}

impl<T: Real, const N: usize> Observer<T, N> {
    /// An observer not yet started (it starts at the first state it is given); `const`, so
    /// that a board keeps one in static storage.
    pub const fn new(settings: IntegralSettings<T>) -> Self {
        Self {
            settings,
            started: false,
            initial: [[T::ZERO; WRENCH]; N],
            sum: [[T::ZERO; WRENCH]; N],
            rate: [[T::ZERO; WRENCH]; N],
            residual: [[T::ZERO; WRENCH]; N],
            limits: [T::ZERO; 2],
            resets: 0,
        }
    }

    /// One control period: `state` measured at its start and `force`, the model's force there
    /// under the activations the law answered; the estimate `r` the law is to cancel next.
    pub fn update(
        &mut self,
        model: &Model<T, N>,
        state: &ArmState<T, N>,
        force: &[Wrench<T>; N],
    ) -> &[Wrench<T>; N] {
        let p = momentum(model, state);
        if self.started {
            let (k, dt) = (self.settings.gain, self.settings.period);
            for j in 0..N {
                for c in 0..WRENCH {
                    self.sum[j][c] += dt * self.rate[j][c];
                    self.residual[j][c] = k * (p[j][c] - self.initial[j][c] - self.sum[j][c]);
                }
            }
        } else {
            self.initial = p;
            self.sum = [[T::zero(); WRENCH]; N];
            self.residual = [[T::zero(); WRENCH]; N];
            self.limits = limits(model);
            self.started = true;
        }
        let [largest_force, largest_couple] = self.limits;
        let bounded = |r: &Wrench<T>| {
            r[0].abs() <= largest_force
                && r[1].abs() <= largest_force
                && r[2].abs() <= largest_couple
        };
        // Written so that a NaN fails it too.
        if !self.residual.iter().all(bounded) {
            self.restart();
            return &self.residual;
        }
        let gamma = self.settings.damping;
        for j in 0..N {
            for c in 0..WRENCH {
                self.rate[j][c] = force[j][c] - gamma * p[j][c] + self.residual[j][c];
            }
        }
        &self.residual
    }

    /// The estimate's largest entry, N or N·m.
    pub fn largest(&self) -> T {
        largest(&self.residual)
    }

    /// How many times the observer restarted.
    pub fn resets(&self) -> u32 {
        self.resets
    }

    /// Back to no estimate, the integral to start again at the next state.
    fn restart(&mut self) {
        self.started = false;
        self.residual = [[T::zero(); WRENCH]; N];
        self.resets = self.resets.saturating_add(1);
    }
}

/// Makes the law's answer `act` shape the energy of an arm whose stiffness and muscle strength
/// are `scales` times the model's: its activations times `a/b`, each at most 1. Integral action
/// on sensors (docs/MODEL.md §8.2): the estimator learns the scales
/// ([`crate::estimate::scales`]). The muscles' force is linear in the activation, Hill's law
/// included, so that on such an arm they make `a` times the stress the law asked of the
/// model's, and the arm's own elastic energy `a V` is shaped to `a V^d`, whose equilibrium is
/// the design. A muscle the scale would take past 1 stays there, the others keep theirs; the
/// law's own answer, its next step's warm start, and `act`'s `error_norm` are the law's.
/// Returns the largest entry of the stress the scale adds at the design, `|a/b − 1| σ^d`, N or
/// N·m (zero, and `act` as it was, for a ratio that is not finite and positive).
pub fn scale_answer<T: Real, const N: usize, M: ModelStore<T, N>>(
    law: &Controller<T, N, M>,
    scales: &Scales<T>,
    act: &mut Actuation<T>,
) -> T {
    let scale = scales.stiffness / scales.strength;
    if !(scale > T::zero() && scale.is_finite()) {
        return T::zero();
    }
    for u in &mut act.activations {
        // A comparison, not `min`: on the Cortex-M4F `min` is a call (`fminf`).
        let v = *u * scale;
        *u = if v > T::one() { T::one() } else { v };
    }
    (scale - T::one()).abs() * law.largest_desired_stress()
}

/// The largest entry of a generalised force, N or N·m.
fn largest<T: Real, const N: usize>(r: &[Wrench<T>; N]) -> T {
    r.iter().flatten().fold(T::zero(), |m, v| m.max(v.abs()))
}

/// The runaway bounds (N, N·m): twice what all the muscles at full activation could put on a
/// segment, their summed largest tensions and those tensions on the largest lever arm. An
/// estimate past them is not a force the arm has (the muscles could not cancel it anyway).
fn limits<T: Real, const N: usize>(model: &Model<T, N>) -> [T; 2] {
    let largest = |i: usize| {
        model
            .element_profiles
            .iter()
            .fold(T::zero(), |m, p| m.max(p[i].abs()))
    };
    let tension = (0..MUSCLES).fold(T::zero(), |s, i| s + largest(i));
    let lever = model
        .voronoi
        .iter()
        .fold(T::zero(), |m, v| m.max(v.muscle_lever));
    let two = T::one() + T::one();
    [two * tension, two * tension * lever]
}

/// The generalised momentum per segment: node `j + 1`'s `m v` (kg·m/s) and element `j`'s
/// `J ω` (kg·m²/s).
fn momentum<T: Real, const N: usize>(
    model: &Model<T, N>,
    state: &ArmState<T, N>,
) -> [Wrench<T>; N] {
    core::array::from_fn(|j| {
        let (m, v) = (model.nodes[j].mass, state.velocities[j]);
        [
            m * v[0],
            m * v[1],
            model.elements[j].inertia * state.omegas[j],
        ]
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ArmParams;
    use crate::model::Activations;

    const N: usize = 10;

    fn observer(gain: f64) -> (Model<f64, N>, Observer<f64, N>) {
        let model = Model::<f64, N>::new(&ArmParams::default()).unwrap();
        let settings = IntegralSettings {
            gain,
            period: 1e-3,
            damping: 8.0,
        };
        (model, Observer::new(settings))
    }

    /// An arm held at rest against the model's force `F` by a constant disturbance `d = −F`:
    /// the discrete observer is the first-order filter `r_k = d (1 − (1 − K T)^k)`, its closed
    /// form.
    #[test]
    fn a_constant_disturbance_is_followed_as_a_first_order_filter() {
        let (model, mut o) = observer(50.0);
        let rest = ArmState::<f64, N>::ZERO;
        let force: [Wrench<f64>; N] = core::array::from_fn(|j| [0.01 * j as f64, -0.02, 1e-4]);
        let mut worst: f64 = 0.0;
        for k in 0..200 {
            let r = *o.update(&model, &rest, &force);
            let filtered = 1.0 - (1.0 - 50.0 * 1e-3_f64).powi(k);
            for (rj, fj) in r.iter().zip(&force) {
                for (rc, fc) in rj.iter().zip(fj) {
                    worst = worst.max((rc + fc * filtered).abs());
                }
            }
        }
        // Measured 3.5e-17 N against forces up to 0.09 N (round-off of the running sum);
        // 3e-16 is 9× that.
        assert!(worst < 3e-16, "{worst:e}");
        assert_eq!(o.resets(), 0);
    }

    /// A force past the runaway bound restarts the observer too, and a force within it does
    /// not.
    #[test]
    fn a_runaway_estimate_restarts_the_observer() {
        let (model, mut o) = observer(50.0);
        let rest = ArmState::<f64, N>::ZERO;
        let [bound, _] = limits(&model);
        // The estimate after two periods is K T of the force (−F): within, then past the bound.
        for (scale, resets) in [(0.5, 0), (2.0, 1)] {
            let force = [[scale * bound / (50.0 * 1e-3), 0.0, 0.0]; N];
            o.update(&model, &rest, &force);
            o.update(&model, &rest, &force);
            assert_eq!(o.resets(), resets, "{scale}");
        }
    }

    /// Integral action on sensors ([`scale_answer`], docs/MODEL.md §8.2). On an arm `a` times
    /// as stiff and `b` times as strong as the model, the model's equilibrium under α is the
    /// arm's under `(a/b) α`, Hill's law included: the matching condition solved on each, an
    /// independent check of the claim the scale rests on. The law's answer at the design then
    /// becomes `(a/b) α`, a muscle the scale takes past 1 held at 1, a ratio that is not finite
    /// and positive changes nothing, and the stress reported is `|a/b − 1|` of the design's
    /// largest elastic stress, taken here from the design's strains.
    #[test]
    fn scaled_answers_hold_the_design_on_a_scaled_arm() {
        use crate::design::matching;
        use crate::law::Strains;
        use crate::law::test_support::{at_design, largest_gap};

        let (mut law, state, alpha) = at_design::<f64, N>(true);
        let mut p = ArmParams::default();
        p.muscles.hill.enabled = true;
        let mut w = Strains::rest();
        matching::solve(law.model(), &alpha, &mut w);

        let (a, b) = (0.8, 1.1);
        let mut arm = p;
        arm.youngs_modulus *= a;
        arm.shear_modulus *= a;
        arm.muscles = arm.muscles.scaled(b);
        let arm = Model::<f64, N>::new(&arm).unwrap();
        let scaled = alpha.map(|u| u * a / b);
        let mut on_arm = Strains::rest();
        assert!(matching::solve(&arm, &scaled, &mut on_arm).all_converged());
        let apart = largest_gap(&on_arm.kappa, &w.kappa);
        println!("curvatures apart {apart:.2e} 1/m");
        // Measured 3.6e-15 1/m: the two solves' round-off; 4e-14 is 11× that.
        assert!(apart < 4e-14, "{apart:e}");

        let paper = law.step(&state);
        let deviation = |u: &Activations<f64>, v: &Activations<f64>| {
            u.iter()
                .zip(v)
                .fold(0.0_f64, |m, (x, y)| m.max((x - y).abs()))
        };
        let scales = |stiffness, strength| Scales {
            stiffness,
            strength,
            damping: 1.0,
        };
        let mut act = paper;
        let added = scale_answer(&law, &scales(a, b), &mut act);
        // Measured 7.3e-14: the QP's round-off at its design (ten elements); 5e-13 is 7× that.
        assert!(deviation(&act.activations, &scaled) < 5e-13);
        assert_eq!(act.error_norm, paper.error_norm);
        let m = law.model();
        let largest = (0..N)
            .flat_map(|j| {
                let (e, v) = (&m.elements[j], &m.voronoi[j]);
                [
                    e.axial_stiffness * (w.nu[j][0] - 1.0),
                    e.shear_stiffness * w.nu[j][1],
                    v.bend_stiffness * w.kappa[j],
                ]
            })
            .fold(0.0_f64, |m, v| m.max(v.abs()));
        assert!((added - (1.0 - a / b) * largest).abs() <= 1e-12 * largest);

        let mut doubled = paper;
        scale_answer(&law, &scales(1.0, 0.5), &mut doubled);
        let clamped = alpha.map(|u| (2.0 * u).min(1.0));
        assert!(deviation(&doubled.activations, &clamped) < 1e-12);
        for ratio in [f64::NAN, f64::INFINITY, 0.0, -1.0] {
            let mut same = paper;
            assert_eq!(scale_answer(&law, &scales(ratio, 1.0), &mut same), 0.0);
            assert_eq!(same, paper);
        }
        // The law's own answer is left as it was: its next step is the paper's.
        assert_eq!(law.last_activations(), paper.activations);
    }

    /// A non-finite force restarts the observer (counted) with no estimate, and it starts again
    /// from the next state.
    #[test]
    fn a_non_finite_estimate_restarts_the_observer() {
        let (model, mut o) = observer(50.0);
        let rest = ArmState::<f64, N>::ZERO;
        let force = [[0.01, 0.0, 0.0]; N];
        o.update(&model, &rest, &force);
        let mut bad = force;
        bad[3][1] = f64::NAN;
        o.update(&model, &rest, &bad);
        let r = *o.update(&model, &rest, &force);
        assert!(r.iter().flatten().all(|v| v.is_finite()));
        assert_eq!(o.resets(), 1);
        assert_eq!(o.largest(), 0.0);
        // It starts again at the next state, and estimates from the one after.
        assert_eq!(o.update(&model, &rest, &force)[0][0], 0.0);
        assert!(o.update(&model, &rest, &force)[0][0] != 0.0);
    }
}
