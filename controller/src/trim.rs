//! The tip's trim (docs/MODEL.md §8.3): a task-space outer loop that continues the phase's
//! design on the arm as it is, until the arm's tip is at the target.
//!
//! The integral action of [`crate::integral`] brings the arm to the design's shape wherever the
//! arm can take it. Where it cannot (Hill's law otherwise than the model's, the model on a
//! coarser grid than the arm, a target the arm cannot reach), the shape it settles at puts the
//! tip elsewhere than the design's, and only the tip says where. The trim takes the design's
//! cost `J(α) = V(w^d(α)) + ½ μ_tip |r* − r_tip|²` (docs/MODEL.md §4) with the arm's tip in
//! place of the model's, `r_tip = r_model(α) + (r_arm − r_model(α))`, and follows its
//! Gauss–Newton step at the rate `k`:
//!
//! `α̇ = k Δα`,  `Δα` the design's box-constrained Gauss–Newton step for the target shifted by
//! `r_model(α) − r_arm` ([`crate::design::design_step`]),
//!
//! so that the model's design moves until the arm's tip is where the model's would be. On the
//! model's own arm `r_arm = r_model` and the design is the fixed point: the trim stays put,
//! unreachable targets included. On another arm the fixed point is the design the model's
//! sensitivities make for that arm's tip: at the target where the muscles can take it there,
//! and where they cannot, the energy and the miss balanced as the design balances them. `α`
//! stays in `[0, 1]¹²`, the state is bounded by construction (the anti-windup), and the law's
//! target is `w^d(α)`.
//!
//! **Which tip.** The arm's tip is measured only once it has settled; before, the trim uses
//! where the arm is going: the tip of the rest the law's forces take it to
//! ([`crate::law::Controller::rest_strains`]). Their blend and the rate are gated:
//!
//! - measured, weight `s = (1 − |v_tip|/V)(1 − |r* − r_tip|/E)` (zero past either): settled
//!   near the target;
//! - predicted, the rest, weight `1 − s`, trusted at `p = (1 − |v_tip|/V_p)(1 − |r_rest −
//!   r_tip|/D)`: the rest a short step away from a slow arm, where a first-order prediction
//!   holds and the arm's damping (which the rest has not) is small;
//! - the rate `k max(s, p)`: neither an arm still at rest at a phase's start nor one on its way
//!   there winds it up.

use crate::Real;
use crate::design::{DesignWorkspace, Reach, Task, design_step};
use crate::math::{DIM, Vector};
use crate::model::{Activations, MUSCLES, Model, MuscleFields};

/// `V`, m/s: the tip's speed below which the measured tip counts, as settled.
const SETTLED_SPEED: f64 = 5e-3;

/// `E`, m: the miss within which the measured tip counts (a miss that large is an arm on its
/// way, not one settled).
const SETTLED_MISS: f64 = 5e-2;

/// `V_p`, m/s: the tip's speed below which the prediction counts.
const PREDICTED_SPEED: f64 = 0.12;

/// `D`, m: the prediction's step (the rest's tip from the measured one) below which it counts.
const PREDICTED_STEP: f64 = 3e-2;

/// The control periods between two moves of the trim: a move is made from the state of every
/// tenth period, over that period's time, and its design put in effect at the next move, so
/// that a board may make it in the time ten periods leave (docs/MODEL.md §8.3 compares
/// other cadences; a board whose periods leave less moves less often, each move over the
/// periods since its last).
pub const PERIODS: u32 = 10;

/// The trim's state (see the module): its gain, the phase's target and design, and the
/// trimmed activations. The design at those, `w^d(α)`, is its caller's, in a
/// [`DesignWorkspace`] that [`TipTrim::update`] leaves it in (`Copy`: a board hands the state to
/// the context that makes the move).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TipTrim<T> {
    /// The gain `k`, s⁻¹.
    gain: T,
    /// The control period, s.
    period: T,
    /// The target `r*`, m.
    target: Vector<T>,
    /// The trimmed activations.
    alpha: Activations<T>,
    /// The design's own, where the phase started.
    designed: Activations<T>,
    /// Periods since the phase's start, modulo [`PERIODS`].
    count: u32,
    /// Whether a move's design awaits its turn.
    pending: bool,
}

impl<T: Real> TipTrim<T> {
    /// A trim of gain `gain` (s⁻¹) for a loop of control period `period` (s), with no phase
    /// yet; `const`, for static storage.
    pub const fn new(gain: T, period: T) -> Self {
        Self {
            gain,
            period,
            target: [T::ZERO; DIM],
            alpha: [T::ZERO; MUSCLES],
            designed: [T::ZERO; MUSCLES],
            count: 0,
            pending: false,
        }
    }

    /// Starts a phase from its design's activations `alpha`, for the tip's target `target`
    /// (m).
    pub fn start(&mut self, alpha: &Activations<T>, target: Vector<T>) {
        self.target = target;
        self.alpha = *alpha;
        self.designed = *alpha;
        self.count = 0;
        self.pending = false;
    }

    /// Counts a period; true on the periods a move is due ([`PERIODS`]), the first of a phase
    /// among them.
    pub fn due(&mut self) -> bool {
        let due = self.count == 0;
        self.count = (self.count + 1) % PERIODS;
        due
    }

    /// Whether the last move changed the design, once: its workspace's strains are then the
    /// law's target from now on.
    pub fn take(&mut self) -> bool {
        core::mem::replace(&mut self.pending, false)
    }

    /// One move, over `periods` control periods, with the tip measured at `tip` (m) moving at
    /// `velocity` (m/s), the law's forces taking the arm to rest at the strains `workspace`
    /// holds ([`DesignWorkspace::strains_mut`], [`crate::law::Controller::rest_strains`]):
    /// moves `α` and leaves its design `w^d(α)` in `workspace`, unless a gate is closed or a
    /// reading is not finite (then false, and `workspace` holds the rest, not a design).
    /// `fields` is work space for the sensitivities.
    pub fn update<const N: usize>(
        &mut self,
        model: &Model<T, N>,
        tip: Vector<T>,
        velocity: Vector<T>,
        periods: u32,
        workspace: &mut DesignWorkspace<T, N>,
        fields: &mut MuscleFields<T, N>,
    ) -> bool {
        let rest_tip = workspace.shoot(model);
        let miss = difference(self.target, tip);
        let settled = gate(velocity, SETTLED_SPEED) * gate(miss, SETTLED_MISS);
        let trusted =
            gate(velocity, PREDICTED_SPEED) * gate(difference(rest_tip, tip), PREDICTED_STEP);
        let dt = self.period * T::lit(f64::from(periods));
        let rate = self.gain * dt * if settled > trusted { settled } else { trusted };
        // The arm's tip: the measured one where settled, else the rest's.
        let arm = [
            rest_tip[0] + settled * (tip[0] - rest_tip[0]),
            rest_tip[1] + settled * (tip[1] - rest_tip[1]),
        ];
        if !(rate > T::zero() && arm[0].is_finite() && arm[1].is_finite()) {
            return false;
        }
        let rate = if rate < T::one() { rate } else { T::one() };
        // The design's cost on the rest's shape, its tip the arm's: the target shifted by what
        // the measured tip adds to the rest's.
        // As a `Task`, the re-design's instantiation: a board's flash holds its kernels once.
        let shifted = Task::Reach(Reach {
            target: [
                self.target[0] + rest_tip[0] - arm[0],
                self.target[1] + rest_tip[1] - arm[1],
            ],
        });
        self.alpha = design_step(model, shifted, &self.alpha, rate, workspace, fields);
        self.pending = true;
        true
    }

    /// The trimmed activations.
    pub fn alpha(&self) -> &Activations<T> {
        &self.alpha
    }

    /// Sets the trimmed activations to a move's made on a copy of this trim (a board's, in its
    /// background).
    pub fn set_alpha(&mut self, alpha: &Activations<T>) {
        self.alpha = *alpha;
    }

    /// The trim's largest change of an activation from the phase's design.
    pub fn largest(&self) -> T {
        self.alpha
            .iter()
            .zip(&self.designed)
            .fold(T::zero(), |m, (a, d)| m.max((*a - *d).abs()))
    }
}

/// `a − b`, m.
fn difference<T: Real>(a: Vector<T>, b: Vector<T>) -> Vector<T> {
    [a[0] - b[0], a[1] - b[1]]
}

/// `1 − |v|/limit`, or 0 past `limit`.
fn gate<T: Real>(v: Vector<T>, limit: f64) -> T {
    let r = (v[0] * v[0] + v[1] * v[1]).fast_sqrt() / T::lit(limit);
    if r < T::one() {
        T::one() - r
    } else {
        T::zero()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ArmParams;
    use crate::design::{self, DesignSettings, matching, shooting};
    use crate::model::Strains;

    const N: usize = 20;
    const TARGET: Vector<f64> = [0.10, 0.12];
    /// The control period, s.
    const PERIOD: f64 = 1e-3;

    fn arm(strength: f64) -> Model<f64, N> {
        Model::new(&ArmParams::nominal(strength, true)).unwrap()
    }

    /// The strains and tip of `arm`'s equilibrium under `alpha`, at rest: the matching
    /// condition solved from rest and shot, independently of the trim's own design.
    fn rest_at(arm: &Model<f64, N>, alpha: &Activations<f64>) -> (Strains<f64, N>, Vector<f64>) {
        let mut w = Strains::rest();
        assert!(matching::solve(arm, alpha, &mut w).all_converged());
        let tip = shooting::rest_state(arm, &w).positions[N - 1];
        (w, tip)
    }

    fn distance(a: Vector<f64>, b: Vector<f64>) -> f64 {
        ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
    }

    /// The phase's design for `target` on `model`, and a trim of gain 5 s⁻¹ started on it.
    fn started(model: &Model<f64, N>, target: Vector<f64>) -> TipTrim<f64> {
        let d = design::design(model, Task::reach(target), &DesignSettings::default());
        let mut trim = TipTrim::new(5.0, PERIOD);
        trim.start(&d.alpha, target);
        trim
    }

    /// One move of `trim` from the rest `w`, with the tip at `tip` moving at `velocity`.
    fn update(
        trim: &mut TipTrim<f64>,
        model: &Model<f64, N>,
        (tip, velocity): (Vector<f64>, Vector<f64>),
        w: &Strains<f64, N>,
    ) -> bool {
        let mut ws = DesignWorkspace::EMPTY;
        let mut fields = [[[0.0; 3]; N]; MUSCLES];
        ws.strains_mut().clone_from(w);
        trim.update(model, tip, velocity, PERIODS, &mut ws, &mut fields)
    }

    /// `moves` moves of `trim` on `arm` held at rest at each move's equilibrium.
    fn settle(trim: &mut TipTrim<f64>, model: &Model<f64, N>, arm: &Model<f64, N>, moves: usize) {
        for _ in 0..moves {
            let (w, tip) = rest_at(arm, &trim.alpha);
            update(trim, model, (tip, [0.0; DIM]), &w);
            assert!(trim.alpha.iter().all(|a| (0.0..=1.0).contains(a)));
        }
    }

    /// On the model's own arm the design is the trim's fixed point, a target out of reach
    /// included (the mouth at the table's strength, which the design misses by 31 mm): the
    /// trim neither moves the design nor winds up.
    #[test]
    fn the_design_is_the_fixed_point_on_the_models_arm() {
        let model = arm(1.0);
        for target in [TARGET, [0.0, 0.04]] {
            let mut trim = started(&model, target);
            settle(&mut trim, &model, &model, 400);
            let (_, tip) = rest_at(&model, &trim.alpha);
            println!(
                "{target:?}: moved {:.1e}, tip {:.2e} m off",
                trim.largest(),
                distance(tip, target)
            );
            // Measured 3.6e-8 and 8.4e-8: the design's own convergence (its Gauss–Newton step
            // at the optimiser's tolerance); 1e-6 is about 12× the larger.
            assert!(trim.largest() < 1e-6, "{}", trim.largest());
        }
    }

    /// An arm 20 % weaker than the model: the design misses the target there by centimetres,
    /// the trim takes the arm's tip to it.
    #[test]
    fn the_trim_brings_a_weaker_arms_tip_to_the_target() {
        let (model, weaker) = (arm(1.0), arm(0.8));
        let mut trim = started(&model, TARGET);
        let before = distance(rest_at(&weaker, &trim.alpha).1, TARGET);
        settle(&mut trim, &model, &weaker, 400);
        let after = distance(rest_at(&weaker, &trim.alpha).1, TARGET);
        println!("{before:.2e} m before, {after:.2e} m after");
        // 4 s of moves at 5 s⁻¹. Measured 2.95e-2 m before and 1.8e-5 m after (the last
        // micrometres converge slowly: 2.5e-6 m after 16 s); 2e-4 is about 10× that.
        assert!(before > 1e-2, "{before:e}");
        assert!(after < 2e-4, "{after:e}");
    }

    /// A NaN tip and a fast one leave the trim as it was; a move is due every [`PERIODS`]
    /// periods, and its design is taken once.
    #[test]
    fn bad_tips_are_ignored_and_moves_come_on_schedule() {
        let model = arm(1.0);
        let mut trim = started(&model, TARGET);
        let (w, _) = rest_at(&model, &trim.alpha);
        let off = [TARGET[0] + 5e-3, TARGET[1]];
        assert!(!update(
            &mut trim,
            &model,
            ([f64::NAN, 0.0], [0.0; DIM]),
            &w
        ));
        let fast = [2.0 * PREDICTED_SPEED, 0.0];
        assert!(!update(&mut trim, &model, (off, fast), &w));
        assert!(!trim.take());
        assert_eq!(trim.largest(), 0.0);
        assert!(update(&mut trim, &model, (off, [0.0; DIM]), &w));
        assert!(trim.largest() > 0.0);
        assert!(trim.take() && !trim.take());
        let due: std::vec::Vec<bool> = (0..2 * PERIODS).map(|_| trim.due()).collect();
        let expected = |k: u32| k % PERIODS == 0;
        assert!(
            due.iter()
                .enumerate()
                .all(|(k, &d)| d == expected(k as u32))
        );
    }
}
