//! The arm's stiffness, muscle strength and damping as multiples of the model's, learnt from
//! what the frames correct (docs/MODEL.md §8.2): integral action where the controller sees the
//! arm only through its sensors.
//!
//! The tracks predict each frame with the model's motion on the curvature shapes, with the
//! scales: `M c̈ = a (−c) + b (−f) + d (−γ M ċ)` (the elastic, muscle and damping forces of
//! [`Forces`]). On an arm whose scales are `a*`, `b*` and `d*`, a frame finds the rates off by
//! what the forces' difference did since the last frame: over an interval `τ`, the correction
//! `δċ` of the rates measures the residual force, `M δċ / τ ≈ ε = (a* − a)(−c) + (b* − b)(−f) +
//! (d* − d)(−γ M ċ)` (in a steady state exactly: the rates stay put, so each correction makes
//! up what the interval's prediction missed). The scales follow it by a normalised gradient,
//!
//! `a ← a + k ⟨M δċ, −c⟩ / N`,  `b ← b + k ⟨M δċ, −f⟩ / N`,  `d ← d + k ⟨M δċ, −γ M ċ⟩ / N`,
//!
//! `N = |c|² + |f|² + |γ M ċ|²`: an integral of the frames' evidence at the rate `k` (s⁻¹,
//! [`Adaptation::new`]), which stops where the prediction is the arm's. At rest with a free
//! tip `c = −(b*/a*) f` and `ċ = 0`: the elastic and muscle regressors are parallel and only
//! the ratio `b/a` is learnt, all the statics need (the law's answers are then scaled by its
//! inverse, [`crate::integral::scale_answer`]; [`Scales::ratio`]). Bounded: a scale that is
//! not finite or leaves `[1/4, 4]` starts again at the model's, counted.

use super::basis::CURVATURES;
use super::motion::Forces;
use crate::Real;

/// The stiffness and the muscle strength of the arm, each as a multiple of the model's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Scales<T> {
    /// The bending (and axial) stiffness's multiple.
    pub stiffness: T,
    /// The muscles' strength's multiple.
    pub strength: T,
    /// The damping's multiple.
    pub damping: T,
}

impl<T: Real> Scales<T> {
    /// The model's own arm.
    pub const UNIT: Self = Self {
        stiffness: T::ONE,
        strength: T::ONE,
        damping: T::ONE,
    };

    /// Strength over stiffness: at rest the arm's shape under activations `u` is the model's
    /// under `ratio · u`.
    pub fn ratio(&self) -> T {
        self.strength / self.stiffness
    }

    /// Adds to the force the prediction takes what these scales add to the model's:
    /// `(a − 1)(−c) + (b − 1)(−f) + (d − 1)(−γ M ċ)` (nothing for the model's own scales).
    pub fn apply(&self, forces: &mut Forces<T>) {
        let more = [self.stiffness, self.strength, self.damping].map(|s| s - T::one());
        for (i, t) in forces.total.iter_mut().enumerate() {
            *t += more[0] * forces.elastic[i]
                + more[1] * forces.muscles[i]
                + more[2] * forces.damping[i];
        }
    }
}

/// The smallest and largest scale kept: past them the estimate is not an arm's.
const BOUNDS: [f64; 2] = [0.25, 4.0];

/// The scales and how they are learnt (see the module).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Adaptation<T> {
    /// Each scale less one (stiffness, strength, damping): all zero on the model's own arm, so
    /// that an estimator in static storage stays in `.bss`.
    offsets: [T; 3],
    /// The rate `k` at which the scales follow the frames' evidence, s⁻¹; zero keeps the
    /// model's.
    gain: T,
    /// Restarts at the model's scales.
    resets: u32,
}

impl<T: Real> Adaptation<T> {
    /// The model's scales, learnt at `gain` s⁻¹ (zero: never).
    pub const fn new(gain: T) -> Self {
        Self {
            offsets: [T::ZERO; 3],
            gain,
            resets: 0,
        }
    }

    /// Whether the scales are learnt.
    pub fn learns(&self) -> bool {
        self.gain > T::zero()
    }

    /// The scales now.
    pub fn scales(&self) -> Scales<T> {
        let [a, b, d] = self.offsets.map(|o| T::one() + o);
        Scales {
            stiffness: a,
            strength: b,
            damping: d,
        }
    }

    /// How many times they started again at the model's.
    pub fn resets(&self) -> u32 {
        self.resets
    }

    /// Takes one frame's evidence: `impulse`, `M δċ`, what the correction of the rates says
    /// the prediction's forces missed since the last frame (`ε τ`), against the model's
    /// `forces` at the estimate.
    pub fn learn(&mut self, impulse: &[T; CURVATURES], forces: &Forces<T>) {
        let dot = |a: &[T; CURVATURES], b: &[T; CURVATURES]| {
            a.iter().zip(b).fold(T::zero(), |s, (x, y)| s + *x * *y)
        };
        let (elastic, muscles, damping) = (&forces.elastic, &forces.muscles, &forces.damping);
        let norm = dot(elastic, elastic) + dot(muscles, muscles) + dot(damping, damping);
        if !(self.learns() && norm > T::zero()) {
            return;
        }
        let step = self.gain / norm;
        let evidence = [elastic, muscles, damping].map(|f| dot(impulse, f));
        for (o, e) in self.offsets.iter_mut().zip(evidence) {
            *o += step * e;
        }
        let [low, high] = BOUNDS.map(|b| T::lit(b - 1.0));
        // Written so that a NaN fails it too.
        if !self.offsets.iter().all(|&o| o >= low && o <= high) {
            self.offsets = [T::zero(); 3];
            self.resets = self.resets.saturating_add(1);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The forces `(el, mu, damp)` and the impulse a frame sees on an arm of scales `truth`
    /// when the prediction's are `now`: `c ((a* − a) el + (b* − b) mu + (d* − d) damp)`, `c` the
    /// share of the interval the rates' correction carries (s).
    fn impulse(forces: &Forces<f64>, truth: &Scales<f64>, now: &Scales<f64>) -> [f64; CURVATURES] {
        let share = 1e-3;
        core::array::from_fn(|i| {
            share
                * ((truth.stiffness - now.stiffness) * forces.elastic[i]
                    + (truth.strength - now.strength) * forces.muscles[i]
                    + (truth.damping - now.damping) * forces.damping[i])
        })
    }

    fn forces(elastic: [f64; CURVATURES], muscles: [f64; CURVATURES]) -> Forces<f64> {
        Forces {
            total: core::array::from_fn(|i| elastic[i] + muscles[i]),
            elastic,
            muscles,
            damping: core::array::from_fn(|i| 0.3 * (i as f64 - 2.0)),
        }
    }

    /// Where the forces span the three scales (an arm in motion, its shape not the muscles'),
    /// the frames' evidence leads each scale to the arm's: the normalised gradient's fixed
    /// point, reached geometrically.
    #[test]
    fn moving_forces_lead_each_scale_to_the_arms() {
        let f = forces(
            [1.0, -0.5, 0.2, 0.0, 0.1, 0.0, 0.0],
            [-0.2, 0.9, 0.4, -0.3, 0.0, 0.1, 0.0],
        );
        let truth = Scales {
            stiffness: 0.8,
            strength: 1.2,
            damping: 0.5,
        };
        let mut a = Adaptation::new(20.0);
        for _ in 0..20_000 {
            let i = impulse(&f, &truth, &a.scales());
            a.learn(&i, &f);
        }
        let s = a.scales();
        // A contraction by at least 1 − k c λ_min a frame: after 20 000 frames what is left is
        // the round-off of the sums (measured 4.8e-14 off; 5e-13 is ten times that).
        for (got, want) in [(s.stiffness, 0.8), (s.strength, 1.2), (s.damping, 0.5)] {
            assert!((got - want).abs() < 5e-13, "{s:?}");
        }
        assert_eq!(a.resets(), 0);
    }

    /// At rest with a free tip the elastic force balances the muscles' on the arm
    /// (`a* (−c) + b* (−f) = 0`): the two regressors are parallel and only the ratio of
    /// strength to stiffness is learnt, which is the arm's.
    #[test]
    fn at_rest_the_ratio_is_learnt() {
        let shape = [0.7, -0.2, 0.1, 0.05, 0.0, 0.0, 0.0];
        let truth = Scales {
            stiffness: 0.8,
            strength: 1.0,
            damping: 1.0,
        };
        // The muscles' force at rest: `−f = −(a*/b*)(−c)`.
        let mut f = forces(shape, shape.map(|e| -e * truth.stiffness / truth.strength));
        f.damping = [0.0; CURVATURES];
        let mut a = Adaptation::new(20.0);
        for _ in 0..20_000 {
            let i = impulse(&f, &truth, &a.scales());
            a.learn(&i, &f);
        }
        // The ratio's error shrinks by a factor 1 − k c a frame to round-off (measured 6.4e-15
        // off; 6e-14 is ten times that).
        assert!(
            (a.scales().ratio() - 1.25).abs() < 6e-14,
            "{:?}",
            a.scales()
        );
    }

    /// A gain of zero learns nothing; a non-finite impulse, or one that takes a scale past
    /// its bounds, starts the scales again at the model's, counted.
    #[test]
    fn bad_evidence_restarts_the_scales() {
        let f = forces([1.0; CURVATURES], [0.5; CURVATURES]);
        let mut off = Adaptation::new(0.0);
        off.learn(&[1.0; CURVATURES], &f);
        assert_eq!(off.scales(), Scales::UNIT);
        assert!(!off.learns());
        let mut a = Adaptation::new(20.0);
        a.learn(&[1e-3; CURVATURES], &f);
        assert!(a.scales().stiffness > 1.0 && a.resets() == 0);
        a.learn(&[f64::NAN; CURVATURES], &f);
        assert_eq!((a.scales(), a.resets()), (Scales::UNIT, 1));
        // A step of k |impulse| / |forces| = 20 · 1 / 1.1: past four.
        a.learn(&[1.0; CURVATURES], &f);
        assert_eq!((a.scales(), a.resets()), (Scales::UNIT, 2));
    }
}
