//! Our optimiser of α over `[0, 1]¹²`: a box-constrained Levenberg–Marquardt method, an
//! augmented Lagrangian for the grasp's no-penetration constraints, and a deterministic
//! multi-start.
//!
//! `J` is (nearly) a sum of squares: the stored energy `V = ½ Σ_p k_p (w_p − w_rest)²`
//! (`k = Δs EA` or `D EI`), the tip penalty `½ μ_tip |r_tip − r*|²` and the augmented-Lagrangian
//! terms `½ ρ max(0, c_j + λ_j/ρ)²`; only the grasp's distance term is not, and it is linear
//! where the constraints hold. Each iteration therefore takes the Gauss–Newton model
//! `m(d) = J + gᵀd + ½ dᵀ(H_GN + λ diag H_GN)d` with the exact gradient `g` and solves it over
//! the box `0 ≤ α + d ≤ 1` with our own QP ([`crate::qp`]); `λ` follows the ratio of actual to
//! predicted decrease (Nielsen's update). The stiff tip penalty (`μ_tip = 1e5`) makes `J`
//! ill-conditioned (cond ≈ 1e6), which this handles in a few iterations where a quasi-Newton
//! method creeps.
//!
//! Gradients are analytic: the matching condition's sensitivities `∂w^d/∂α_i` (one
//! tridiagonal solve each, [`matching::sensitivities`]) carried through the shooting
//! (`dθ_j = Σ_k D_k dκ_k`, `dr_j = dr_{j−1} + Δs(dν1_j a_j + ν1_j b_j dθ_j)`) into each term of
//! `J`. Every matching solve is warm-started from the last one. Every loop is bounded: inner
//! iterations, line-search halvings, outer (multiplier) updates and starts.

use nalgebra::{SMatrix, SVector};

use super::cost::{Evaluation, TaskCost, TaskWeights};
use super::matching;
use super::shooting;
use crate::Real;
use crate::math::{DIM, Rotation, Vector, WRENCH};
use crate::model::{Activations, ArmState, MUSCLES, Model, MuscleFields, Strains, strain};
use crate::qp::{BoxQp, QpSettings};

/// Relative predicted decrease of `J` below which a solve stops (at least `8ε`).
const FTOL: f64 = 1e-13;

/// How a design's optimisation ended, for its best start. Only [`DesignStatus::Converged`] is
/// a success; the others still return the best point found, finite and in the box.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DesignStatus {
    /// The stopping test held after an accepted step: a predicted decrease below `FTOL·J`
    /// (at least `8ε·J`) or a step below 1e-12, and for a grasp the constraints within
    /// [`DesignSettings::feasibility`].
    Converged,
    /// The iteration cap of one Levenberg–Marquardt solve was reached.
    IterationCap,
    /// No step decreased `J` although the model predicted one: the damping `λ` passed 1e16.
    NoDecrease,
    /// `J` or the model's predicted decrease was not finite.
    NonFinite,
    /// A grasp whose best point still penetrates the disc beyond the feasibility tolerance.
    Infeasible,
}

impl DesignStatus {
    /// Whether this is a success.
    pub fn converged(self) -> bool {
        self == Self::Converged
    }

    /// The status's name in CSV and JSON: `converged`, `iteration-cap`, `no-decrease`,
    /// `non-finite`, `infeasible`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Converged => "converged",
            Self::IterationCap => "iteration-cap",
            Self::NoDecrease => "no-decrease",
            Self::NonFinite => "non-finite",
            Self::Infeasible => "infeasible",
        }
    }
}

/// Settings of [`design`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DesignSettings {
    /// The weights of `J`.
    pub weights: TaskWeights,
    /// Iteration cap of one Levenberg–Marquardt solve. Default 200.
    pub max_iterations: u32,
    /// Starting points of the multi-start (1 to [`MAX_STARTS`]; more are taken as that
    /// many): 0.25 everywhere, the rest state, then seeded pseudo-random points. Default 4.
    pub starts: usize,
    /// Seed of the pseudo-random starts.
    pub seed: u64,
    /// Cap of the augmented-Lagrangian multiplier updates (grasp only). Default 12.
    pub outer_iterations: u32,
    /// Largest penetration accepted as feasible, m. Default 1e-6.
    pub feasibility: f64,
}

/// The most starting points a design takes ([`DesignSettings::starts`]).
pub const MAX_STARTS: usize = 16;

impl Default for DesignSettings {
    fn default() -> Self {
        Self {
            weights: TaskWeights::default(),
            max_iterations: 200,
            starts: 4,
            seed: 0x5eed,
            outer_iterations: 12,
            feasibility: 1e-6,
        }
    }
}

/// A static design without its strains and shape (which [`design_summary_in`] leaves in the
/// workspace).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DesignSummary<T> {
    /// The activations α.
    pub alpha: Activations<T>,
    /// `J` and the task's distances at α.
    pub evaluation: Evaluation<T>,
    /// Levenberg–Marquardt iterations over all starts and multiplier updates.
    pub iterations: u32,
    /// Evaluations of the matching condition.
    pub evaluations: u32,
    /// See [`Design::status`].
    pub status: DesignStatus,
    /// See [`Design::matching_converged`].
    pub matching_converged: bool,
}

/// A static design.
#[derive(Clone, Debug, PartialEq)]
pub struct Design<T, const N: usize> {
    /// The activations α.
    pub alpha: Activations<T>,
    /// The desired strains `w^d(α)`.
    pub strains: Strains<T, N>,
    /// The designed shape `q^d(α)`, at rest.
    pub shape: ArmState<T, N>,
    /// `J` and the task's distances at α.
    pub evaluation: Evaluation<T>,
    /// Levenberg–Marquardt iterations over all starts and multiplier updates.
    pub iterations: u32,
    /// Evaluations of the matching condition.
    pub evaluations: u32,
    /// How the best start's optimisation ended.
    pub status: DesignStatus,
    /// Whether the matching condition converged at every point of the final design.
    pub matching_converged: bool,
}

/// The design's work arrays besides the sensitivities (about `9·N` scalars, 4 KB for `f32`,
/// `N = 100`), for
/// [`design_in`]. A firmware keeps one in static storage ([`DesignWorkspace::EMPTY`]) so that
/// a re-design needs little stack.
#[derive(Clone, Debug)]
pub struct DesignWorkspace<T, const N: usize> {
    w: Strains<T, N>,
    state: ArmState<T, N>,
    constraints: [T; N],
    multipliers: [T; N],
    directors: [Rotation<T>; N],
}

impl<T: Real, const N: usize> DesignWorkspace<T, N> {
    /// The desired strains `w^d` of the last design.
    pub fn strains(&self) -> &Strains<T, N> {
        &self.w
    }

    /// The shape `q^d` of the last design, at rest.
    pub fn shape(&self) -> &ArmState<T, N> {
        &self.state
    }

    /// The strains to set before [`DesignWorkspace::shoot`]: the point [`design_step`]
    /// linearises at.
    pub fn strains_mut(&mut self) -> &mut Strains<T, N> {
        &mut self.w
    }

    /// Shoots the shape of the workspace's strains, and returns its tip, m.
    pub fn shoot(&mut self, model: &Model<T, N>) -> Vector<T> {
        let state = &mut self.state;
        shooting::shoot(model, &self.w, &mut state.positions, &mut state.thetas);
        state.positions[N - 1]
    }

    /// All zero.
    pub const EMPTY: Self = Self {
        w: Strains::ZERO,
        state: ArmState::ZERO,
        constraints: [T::ZERO; N],
        multipliers: [T::ZERO; N],
        directors: [[T::ZERO; DIM]; N],
    };
}

/// The objective with the augmented-Lagrangian terms, on a workspace.
struct Problem<'a, T: Real, K, const N: usize> {
    model: &'a Model<T, N>,
    task: K,
    weights: TaskWeights,
    penalty: T,
    evaluations: u32,
    ws: &'a mut DesignWorkspace<T, N>,
    /// Per muscle and point: `∂κ/∂α_i`, `∂ν1/∂α_i` and (constrained tasks) `∂c_j/∂α_i`.
    fields: &'a mut MuscleFields<T, N>,
}

impl<T: Real, K: TaskCost<T>, const N: usize> Problem<'_, T, K, N> {
    fn shape(&mut self, alpha: &Activations<T>) -> bool {
        self.evaluations += 1;
        let ok = matching::solve(self.model, alpha, &mut self.ws.w).all_converged();
        shooting::shoot(
            self.model,
            &self.ws.w,
            &mut self.ws.state.positions,
            &mut self.ws.state.thetas,
        );
        ok
    }

    fn value(&mut self, alpha: &Activations<T>) -> T {
        self.shape(alpha);
        let mut f = self
            .task
            .evaluate(self.model, &self.weights, &self.ws.w, &self.ws.state)
            .cost;
        if self.task.constrained() {
            self.task
                .constraints(self.model, &self.ws.state, &mut self.ws.constraints);
            let rho = self.penalty;
            for (&c, &l) in self.ws.constraints.iter().zip(&self.ws.multipliers) {
                let shifted = c + l / rho;
                let active = if shifted > T::zero() {
                    shifted
                } else {
                    T::zero()
                };
                f += T::lit(0.5) * rho * (active * active - (l / rho) * (l / rho));
            }
        }
        f
    }

    /// The gradient of [`Problem::value`] and its Gauss–Newton Hessian at the α of the last
    /// call.
    fn derivatives(
        &mut self,
        alpha: &Activations<T>,
    ) -> (SVector<T, MUSCLES>, SMatrix<T, MUSCLES, MUSCLES>) {
        let model = self.model;
        let ds = model.rest_length;
        matching::sensitivities(model, alpha, &self.ws.w, self.fields);
        strain::directors(&self.ws.state.thetas, &mut self.ws.directors);
        let tip = self.ws.state.positions[N - 1];
        let constrained = self.task.constrained();
        let mut g = SVector::<T, MUSCLES>::zeros();
        let mut dtip = [SVector::<T, MUSCLES>::zeros(); DIM];
        for (i, dw) in self.fields.iter_mut().enumerate() {
            let mut dtheta = T::zero();
            let mut dr = [T::zero(); DIM];
            let mut dj = T::zero();
            for j in 0..N {
                let (e, v) = (&model.elements[j], &model.voronoi[j]);
                let (nu1, kappa) = (self.ws.w.nu[j][0], self.ws.w.kappa[j]);
                let [dkappa, dnu1, _] = dw[j];
                dj += ds * e.axial_stiffness * (nu1 - T::one()) * dnu1
                    + v.length * v.bend_stiffness * kappa * dkappa;
                dtheta += v.length * dkappa;
                let [c, s] = self.ws.directors[j];
                dr[0] += ds * (dnu1 * c - nu1 * s * dtheta);
                dr[1] += ds * (dnu1 * s + nu1 * c * dtheta);
                let node = self.task.node_gradient(
                    model,
                    &self.weights,
                    j,
                    self.ws.state.positions[j],
                    dr,
                );
                if let Some(cost) = node.cost {
                    dj += cost;
                }
                if constrained {
                    dw[j][2] = node.constraint;
                    let shifted = self.ws.constraints[j] + self.ws.multipliers[j] / self.penalty;
                    if shifted > T::zero() {
                        dj += self.penalty * shifted * node.constraint;
                    }
                }
            }
            if let Some(tip_term) = self.task.tip_gradient(&self.weights, tip, dr) {
                dj += tip_term;
            }
            dtip[0][i] = dr[0];
            dtip[1][i] = dr[1];
            g[i] = dj;
        }
        // Gauss–Newton: the sum of k·(∂w/∂α)(∂w/∂α)ᵀ over the squares of J, on the lower
        // triangle, mirrored at the end.
        let mut h = [[T::zero(); MUSCLES]; MUSCLES];
        for j in 0..N {
            let ka = ds * model.elements[j].axial_stiffness;
            let kb = model.voronoi[j].length * model.voronoi[j].bend_stiffness;
            add_outer(&mut h, ka, &core::array::from_fn(|i| self.fields[i][j][1]));
            add_outer(&mut h, kb, &core::array::from_fn(|i| self.fields[i][j][0]));
            if constrained
                && self.ws.constraints[j] + self.ws.multipliers[j] / self.penalty > T::zero()
            {
                let dc = core::array::from_fn(|i| self.fields[i][j][2]);
                add_outer(&mut h, self.penalty, &dc);
            }
        }
        if let Some(mu) = self.task.tip_curvature(&self.weights) {
            add_outer(&mut h, mu, &dtip[0].into());
            add_outer(&mut h, mu, &dtip[1].into());
        }
        for j in 0..MUSCLES {
            for i in 0..j {
                h[j][i] = h[i][j];
            }
        }
        let h = SMatrix::from_array_storage(nalgebra::ArrayStorage(h));
        (g, h)
    }
}

/// `h += k·a·aᵀ` on the lower triangle of the column-major `h` (`h[j][i]`, `i ≥ j`), entry by
/// entry `h_ij + (k a_j) a_i` (as nalgebra's `ger`). Out of line: the design's one such update,
/// compiled once.
#[inline(never)]
fn add_outer<T: Real>(h: &mut [[T; MUSCLES]; MUSCLES], k: T, a: &[T; MUSCLES]) {
    for (j, column) in h.iter_mut().enumerate() {
        let kj = k * a[j];
        for (hij, &ai) in column[j..].iter_mut().zip(&a[j..]) {
            *hij += kj * ai;
        }
    }
}

fn project<T: Real>(x: &mut SVector<T, MUSCLES>) {
    for v in x.iter_mut() {
        *v = if *v > T::zero() { *v } else { T::zero() };
        *v = if *v < T::one() { *v } else { T::one() };
    }
}

/// The Levenberg–Marquardt damping a solve starts from (a share of the Hessian's diagonal).
const LM_DAMPING: f64 = 1e-3;

/// Box-constrained Levenberg–Marquardt from `x`; returns the point, its value, the iterations
/// and how it ended (see [`DesignStatus`]).
fn minimise<T: Real, K: TaskCost<T>, const N: usize>(
    p: &mut Problem<'_, T, K, N>,
    mut x: SVector<T, MUSCLES>,
    max_iterations: u32,
) -> (SVector<T, MUSCLES>, T, u32, DesignStatus) {
    project(&mut x);
    let mut f = p.value(&x.into());
    let (mut g, mut h) = p.derivatives(&x.into());
    let mut lambda = T::lit(LM_DAMPING);
    let qp_settings = QpSettings::for_precision();
    // In f32 a predicted decrease below a few ε·J is round-off: stop there, not at FTOL.
    let ftol = {
        let floor = T::default_epsilon() * T::lit(8.0);
        let f = T::lit(FTOL);
        if f > floor { f } else { floor }
    };
    for it in 0..max_iterations {
        let d = damped_step(&g, &h, &x, lambda, &qp_settings);
        let predicted = -(g.dot(&d) + T::lit(0.5) * d.dot(&(h * d)));
        if !(predicted.is_finite() && f.is_finite()) {
            return (x, f, it, DesignStatus::NonFinite);
        }
        if predicted <= ftol * f.abs() || d.amax() <= T::lit(1e-12) {
            return (x, f, it, DesignStatus::Converged);
        }
        let mut trial = x + d;
        project(&mut trial);
        let ft = p.value(&trial.into());
        let ratio = (f - ft) / predicted;
        if ratio > T::lit(1e-4) {
            x = trial;
            f = ft;
            (g, h) = p.derivatives(&x.into());
            let c = T::lit(2.0) * ratio - T::one();
            let shrink = T::one() - c * c * c;
            lambda *= if shrink > T::lit(1.0 / 3.0) {
                shrink
            } else {
                T::lit(1.0 / 3.0)
            };
        } else {
            // Rejected: restore the shape at x for the next derivatives, raise the damping.
            p.value(&x.into());
            lambda *= T::lit(4.0);
            if lambda > T::lit(1e16) {
                return (x, f, it + 1, DesignStatus::NoDecrease);
            }
        }
    }
    (x, f, max_iterations, DesignStatus::IterationCap)
}

/// The Levenberg–Marquardt step from `x` in the box: `d` minimising `gᵀd + ½ dᵀ(H + λ diag H)d`
/// with `0 ≤ x + d ≤ 1`, the diagonal raised by a round-off floor. Inlined into its two
/// callers: a frame of its own would hold its QP's 0.7 KB beneath the solve's on a board's
/// re-design, where inlined it shares the optimiser's.
#[inline(always)]
fn damped_step<T: Real>(
    g: &SVector<T, MUSCLES>,
    h: &SMatrix<T, MUSCLES, MUSCLES>,
    x: &SVector<T, MUSCLES>,
    lambda: T,
    settings: &QpSettings<T>,
) -> SVector<T, MUSCLES> {
    let mut model = BoxQp {
        h: *h,
        z: -g,
        lo: -x,
        hi: SVector::repeat(T::one()) - x,
    };
    let floor = (h.diagonal().amax() + T::one()) * T::default_epsilon();
    for i in 0..MUSCLES {
        model.h[(i, i)] += lambda * h[(i, i)] + floor;
    }
    SVector::from(model.solve(&[T::zero(); MUSCLES], settings).x)
}

/// One Gauss–Newton step of the design's cost for `task` from `alpha`, linearised at the
/// workspace's strains and shape (the design's `w^d(α)`, or an arm's shape near it, set with
/// [`DesignWorkspace::strains_mut`] and [`DesignWorkspace::shoot`]), of which the share `rate` (0 to 1) is taken, in the box:
/// the tip's trim's move ([`crate::trim`]), a design continued a little each period. A
/// converged design, linearised at its own strains, is its fixed point. The workspace is left
/// at the new activations' design (its strains solved from the linearisation's). Unconstrained
/// tasks only (the trim's is a reach).
pub fn design_step<T: Real, K: TaskCost<T>, const N: usize>(
    model: &Model<T, N>,
    task: K,
    alpha: &Activations<T>,
    rate: T,
    workspace: &mut DesignWorkspace<T, N>,
    fields: &mut MuscleFields<T, N>,
) -> Activations<T> {
    let mut p = Problem {
        model,
        task,
        weights: TaskWeights::default(),
        penalty: T::lit(1e6),
        evaluations: 0,
        ws: workspace,
        fields,
    };
    let x = SVector::from(*alpha);
    let (g, h) = p.derivatives(alpha);
    let d = damped_step(&g, &h, &x, T::lit(LM_DAMPING), &QpSettings::for_precision());
    let mut next = x + d * rate;
    project(&mut next);
    let next = next.into();
    p.shape(&next);
    next
}

/// xorshift64*: the multi-start's deterministic pseudo-random points, in [0, 1).
fn next_unit<T: Real>(state: &mut u64) -> T {
    *state ^= *state >> 12;
    *state ^= *state << 25;
    *state ^= *state >> 27;
    T::of_53_bits(state.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11)
}

/// Designs α for `task` on `model` (docs/MODEL.md §4), with its work arrays on the stack (see
/// [`design_in`], and `Controller::redesign`, for static storage). An unreachable target is
/// not an error: the result gets as close as the muscles allow and reports the distance.
pub fn design<T: Real, K: TaskCost<T>, const N: usize>(
    model: &Model<T, N>,
    task: K,
    settings: &DesignSettings,
) -> Design<T, N> {
    let mut workspace = DesignWorkspace::EMPTY;
    let mut fields = [[[T::zero(); WRENCH]; N]; MUSCLES];
    design_in(model, task, settings, &mut workspace, &mut fields)
}

/// [`design`] on the caller's work arrays: the workspace and a muscle-field buffer for the
/// sensitivities (on a board, the controller's own, see `Controller::redesign`).
pub fn design_in<T: Real, K: TaskCost<T>, const N: usize>(
    model: &Model<T, N>,
    task: K,
    settings: &DesignSettings,
    workspace: &mut DesignWorkspace<T, N>,
    fields: &mut MuscleFields<T, N>,
) -> Design<T, N> {
    let s = design_summary_in(model, task, settings, workspace, fields);
    Design {
        alpha: s.alpha,
        strains: workspace.w.clone(),
        shape: workspace.state.clone(),
        evaluation: s.evaluation,
        iterations: s.iterations,
        evaluations: s.evaluations,
        status: s.status,
        matching_converged: s.matching_converged,
    }
}

/// The design at activations `alpha` made elsewhere (on a board, or in another precision):
/// its strains, shape and evaluation for `task` under `weights`, carrying the `status` and
/// `iterations` it was made with.
pub fn design_at<T: Real, K: TaskCost<T>, const N: usize>(
    model: &Model<T, N>,
    task: K,
    weights: &TaskWeights,
    alpha: Activations<T>,
    status: DesignStatus,
    iterations: u32,
) -> Design<T, N> {
    let mut ws = DesignWorkspace::EMPTY;
    let matching_converged = final_design(model, &alpha, &mut ws);
    let evaluation = task.evaluate(model, weights, &ws.w, &ws.state);
    Design {
        alpha,
        strains: ws.w,
        shape: ws.state,
        evaluation,
        iterations,
        evaluations: 1,
        status,
        matching_converged,
    }
}

/// [`design_in`] without copying the strains and shape out: they stay in the workspace
/// ([`DesignWorkspace::strains`], [`DesignWorkspace::shape`]), so that a board holds them once.
pub fn design_summary_in<T: Real, K: TaskCost<T>, const N: usize>(
    model: &Model<T, N>,
    task: K,
    settings: &DesignSettings,
    workspace: &mut DesignWorkspace<T, N>,
    fields: &mut MuscleFields<T, N>,
) -> DesignSummary<T> {
    design_anytime_in(model, task, settings, workspace, fields, &mut Quiet)
}

/// What an anytime design ([`design_anytime_in`]) tells its caller, and asks of it.
pub trait Anytime<T> {
    /// A start's result beat the best so far: `summary`, with its iterations and evaluations
    /// counted from the beginning and `matching_converged` not yet known (`false`).
    fn improved(&mut self, summary: &DesignSummary<T>);

    /// Whether to end before the next start, with the best so far (a re-design no longer
    /// wanted).
    fn cancelled(&mut self) -> bool;
}

/// An anytime design run at once: told nothing, never cancelled.
struct Quiet;

impl<T> Anytime<T> for Quiet {
    fn improved(&mut self, _: &DesignSummary<T>) {}

    fn cancelled(&mut self) -> bool {
        false
    }
}

/// [`design_summary_in`] as an anytime computation: `progress` is told after each start
/// whose result beats the best so far (so first after the first start), and asked before each
/// start whether to go on. Every α in the box is a design (the matching condition holds at
/// any α), so a caller may put each such result in effect at once, as a board does while it
/// re-designs in the time its control periods leave; the last one told is the returned one.
/// Not cancelled, the result is [`design_summary_in`]'s, bit for bit; cancelled, it is the
/// best of the starts made (none before the first: α = 0, [`DesignStatus::IterationCap`]).
/// (`progress` is a trait object so that a firmware with both holds one copy of the
/// optimiser.)
pub fn design_anytime_in<T: Real, K: TaskCost<T>, const N: usize>(
    model: &Model<T, N>,
    task: K,
    settings: &DesignSettings,
    workspace: &mut DesignWorkspace<T, N>,
    fields: &mut MuscleFields<T, N>,
    progress: &mut dyn Anytime<T>,
) -> DesignSummary<T> {
    workspace.w.set_rest();
    let mut p = Problem {
        model,
        task,
        weights: settings.weights,
        penalty: T::lit(1e6),
        evaluations: 0,
        ws: workspace,
        fields,
    };
    let mut seed = settings.seed | 1;
    let feasibility = T::lit(settings.feasibility);
    let mut best: Option<(SVector<T, MUSCLES>, Evaluation<T>, DesignStatus)> = None;
    let mut iterations = 0;
    for start in 0..settings.starts.clamp(1, MAX_STARTS) {
        if progress.cancelled() {
            break;
        }
        let x0 = match start {
            0 => SVector::<T, MUSCLES>::repeat(T::lit(0.25)),
            1 => SVector::zeros(),
            _ => SVector::from_fn(|_, _| next_unit(&mut seed)),
        };
        p.ws.multipliers = [T::zero(); N];
        p.penalty = T::lit(1e6);
        let (mut x, _, it, mut status) = minimise(&mut p, x0, settings.max_iterations);
        iterations += it;
        if p.task.constrained() {
            (x, status) = enforce_constraints(&mut p, x, status, settings, &mut iterations);
        }
        p.shape(&x.into());
        let eval = p
            .task
            .evaluate(model, &settings.weights, &p.ws.w, &p.ws.state);
        let feasible = eval.min_clearance.is_none_or(|c| c >= -feasibility);
        if better_than(&best, &eval, feasible, feasibility) {
            let status = match status {
                DesignStatus::Converged if !feasible => DesignStatus::Infeasible,
                s => s,
            };
            best = Some((x, eval, status));
            progress.improved(&DesignSummary {
                alpha: x.into(),
                evaluation: eval,
                iterations,
                evaluations: p.evaluations,
                status,
                matching_converged: false,
            });
        }
    }
    let (x, evaluation, status) = best.unwrap_or((
        SVector::zeros(),
        p.task
            .evaluate(model, &settings.weights, &p.ws.w, &p.ws.state),
        DesignStatus::IterationCap,
    ));
    let alpha: Activations<T> = x.into();
    let evaluations = p.evaluations;
    let matching_converged = final_design(model, &alpha, p.ws);
    DesignSummary {
        alpha,
        evaluation,
        iterations,
        evaluations,
        status,
        matching_converged,
    }
}

/// The augmented Lagrangian's outer loop from `x`: multiplier updates, the penalty raised
/// when the violation does not fall fast enough, a solve after each; until the constraints
/// hold to the feasibility tolerance or the cap of outer iterations. Returns the point and the
/// last solve's status; adds the solves' iterations to `iterations`.
fn enforce_constraints<T: Real, K: TaskCost<T>, const N: usize>(
    p: &mut Problem<'_, T, K, N>,
    mut x: SVector<T, MUSCLES>,
    mut status: DesignStatus,
    settings: &DesignSettings,
    iterations: &mut u32,
) -> (SVector<T, MUSCLES>, DesignStatus) {
    let feasibility = T::lit(settings.feasibility);
    let mut previous = T::max_value().unwrap_or(T::lit(f64::MAX));
    for _ in 0..settings.outer_iterations {
        p.shape(&x.into());
        p.task
            .constraints(p.model, &p.ws.state, &mut p.ws.constraints);
        let violation =
            p.ws.constraints
                .iter()
                .fold(T::zero(), |m, &c| if c > m { c } else { m });
        for (l, &c) in p.ws.multipliers.iter_mut().zip(&p.ws.constraints) {
            let next = *l + p.penalty * c;
            *l = if next > T::zero() { next } else { T::zero() };
        }
        if violation <= feasibility {
            break;
        }
        if violation > T::lit(0.25) * previous && p.penalty < T::lit(1e12) {
            p.penalty *= T::lit(10.0);
        }
        previous = violation;
        let (nx, _, it, c) = minimise(p, x, settings.max_iterations);
        *iterations += it;
        x = nx;
        status = c;
    }
    (x, status)
}

/// Whether a start's result (`eval`, feasible or not) beats the best so far: a feasible one
/// beats an infeasible one, then the lower `J` wins.
fn better_than<T: Real>(
    best: &Option<(SVector<T, MUSCLES>, Evaluation<T>, DesignStatus)>,
    eval: &Evaluation<T>,
    feasible: bool,
    feasibility: T,
) -> bool {
    match best {
        None => true,
        Some((_, b, _)) => {
            let b_feasible = b.min_clearance.is_none_or(|c| c >= -feasibility);
            (feasible && !b_feasible) || (feasible == b_feasible && eval.cost < b.cost)
        }
    }
}

/// The final design at `alpha`, from rest, into the workspace (so that the result is the only
/// copy): its strains and its shape at rest. Returns whether the matching condition converged
/// at every point.
fn final_design<T: Real, const N: usize>(
    model: &Model<T, N>,
    alpha: &Activations<T>,
    ws: &mut DesignWorkspace<T, N>,
) -> bool {
    ws.w.set_rest();
    let matching_converged = matching::solve(model, alpha, &mut ws.w).all_converged();
    shooting::shoot(model, &ws.w, &mut ws.state.positions, &mut ws.state.thetas);
    ws.state.velocities.fill([T::zero(); DIM]);
    ws.state.omegas.fill(T::zero());
    matching_converged
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ArmParams;
    use crate::design::Task;

    const N: usize = 40;

    /// A design rebuilt from its activations is the design: the same strains and shape, bit
    /// for bit (the same kernels on the same α from the rest state). Its evaluation matches to
    /// rounding: the optimiser evaluates the shape its last matching solve reached from the
    /// previous point, not from rest. Measured: tips 8.4e-16 m apart, costs 9.6e-16 relative;
    /// the bounds are about 10× that.
    #[test]
    fn a_design_is_rebuilt_from_its_activations() {
        let model = Model::<f64, N>::new(&ArmParams::default()).unwrap();
        let task = Task::reach([0.1, 0.1]);
        let settings = DesignSettings {
            starts: 1,
            ..DesignSettings::default()
        };
        let d = design(&model, task, &settings);
        let again = design_at(
            &model,
            task,
            &settings.weights,
            d.alpha,
            d.status,
            d.iterations,
        );
        assert_eq!(again.strains, d.strains);
        assert_eq!(again.shape, d.shape);
        let tip = distance_between(again.evaluation.tip, d.evaluation.tip);
        let cost = (again.evaluation.cost - d.evaluation.cost).abs() / d.evaluation.cost;
        assert!(tip < 1e-14, "tips {tip:e} m apart");
        assert!(cost < 1e-14, "costs {cost:e} apart, relative");
    }

    fn distance_between(a: [f64; 2], b: [f64; 2]) -> f64 {
        (a[0] - b[0]).hypot(a[1] - b[1])
    }

    /// The analytic gradient matches central differences of the objective, for both tasks,
    /// Hill on, with active augmented-Lagrangian terms.
    #[test]
    fn gradient_matches_finite_differences() {
        let model = Model::<f64, N>::new(&ArmParams::default()).unwrap();
        let alpha = [0.3, 0.6, 0.5, 0.2, 0.05, 0.1, 0.0, 0.2, 0.3, 0.4, 0.2, 0.1];
        let tasks = [Task::reach([0.1, 0.12]), Task::grasp([0.12, 0.06], 0.03)];
        for task in tasks {
            let mut ws = DesignWorkspace::EMPTY;
            ws.w.set_rest();
            ws.multipliers = [50.0; N];
            let mut fields = [[[0.0; 3]; N]; MUSCLES];
            let mut p = Problem {
                model: &model,
                task,
                weights: TaskWeights::default(),
                penalty: 1e4,
                evaluations: 0,
                ws: &mut ws,
                fields: &mut fields,
            };
            p.value(&alpha);
            let (g, _) = p.derivatives(&alpha);
            let h = 1e-6;
            // Central differences carry the matching solve's round-off, 64ε·J/h.
            let noise = 1e-5 * g.amax();
            for i in 0..MUSCLES {
                let (mut up, mut down) = (alpha, alpha);
                up[i] += h;
                down[i] -= h;
                let fd = (p.value(&up) - p.value(&down)) / (2.0 * h);
                assert!(
                    (fd - g[i]).abs() <= 1e-5 * fd.abs() + noise,
                    "{task:?} α{i}: analytic {} vs {fd}",
                    g[i]
                );
            }
        }
    }

    /// A task whose cost is not finite (a target at 1e308 m, which the harness refuses before
    /// designing) ends as `NonFinite`, not as converged; the point returned is still in the box.
    #[test]
    fn a_non_finite_cost_is_a_failure() {
        let model = Model::<f64, N>::new(&ArmParams::default()).unwrap();
        let task = Task::reach([1e308, -1e308]);
        let d = design(&model, task, &DesignSettings::default());
        assert_eq!(d.status, DesignStatus::NonFinite);
        assert!(!d.status.converged());
        assert!(d.alpha.iter().all(|a| (0.0..=1.0).contains(a)));
    }

    /// One iteration is not enough for the reach: the design says it hit the cap.
    #[test]
    fn the_iteration_cap_is_reported() {
        let model = Model::<f64, N>::new(&ArmParams::default()).unwrap();
        let settings = DesignSettings {
            max_iterations: 1,
            starts: 1,
            ..DesignSettings::default()
        };
        let task = Task::reach([0.1, 0.12]);
        assert_eq!(
            design(&model, task, &settings).status,
            DesignStatus::IterationCap
        );
        assert_eq!(
            design(&model, task, &DesignSettings::default()).status,
            DesignStatus::Converged
        );
    }

    /// Records what an anytime design tells, and cancels it before start `stop_at` (counted
    /// from 0), if set.
    #[derive(Default)]
    struct Told {
        reports: std::vec::Vec<DesignSummary<f32>>,
        asked: usize,
        stop_at: Option<usize>,
    }

    impl Anytime<f32> for Told {
        fn improved(&mut self, summary: &DesignSummary<f32>) {
            self.reports.push(*summary);
        }

        fn cancelled(&mut self) -> bool {
            self.asked += 1;
            self.stop_at.is_some_and(|k| self.asked > k)
        }
    }

    /// An anytime design cancelled before its third start returns what a design of two
    /// starts does, bit for bit (the same starts in the same order), having told only those;
    /// cancelled before the first it returns α = 0 at the iteration cap, having told nothing.
    #[test]
    fn a_cancelled_anytime_design_is_the_best_of_its_starts() {
        const NC: usize = 25;
        let model = Model::<f32, NC>::new(&ArmParams::nominal(1.0, true).for_board()).unwrap();
        let task = Task::reach([0.10, 0.12]);
        let mut fields = [[[0.0; WRENCH]; NC]; MUSCLES];
        let mut ws = DesignWorkspace::EMPTY;
        let two = DesignSettings {
            starts: 2,
            ..DesignSettings::default()
        };
        let plain = design_summary_in(&model, task, &two, &mut ws, &mut fields);
        let settings = DesignSettings::default();
        let mut told = Told {
            stop_at: Some(2),
            ..Told::default()
        };
        let cancelled = design_anytime_in(&model, task, &settings, &mut ws, &mut fields, &mut told);
        assert_eq!(cancelled, plain);
        assert_eq!(told.asked, 3);
        assert!(!told.reports.is_empty() && told.reports.len() <= 2);
        let mut none = Told {
            stop_at: Some(0),
            ..Told::default()
        };
        let nothing = design_anytime_in(&model, task, &settings, &mut ws, &mut fields, &mut none);
        assert!(none.reports.is_empty());
        assert_eq!(nothing.alpha, [0.0; MUSCLES]);
        assert_eq!(nothing.status, DesignStatus::IterationCap);
    }

    /// The anytime design calls back with each start that beats the best so far: first after
    /// the first start, each with a lower `J` and more work counted, the last with the α it
    /// returns; and it returns what the plain design does, bit for bit (the callback changes no
    /// arithmetic). On the board's grid in f32, where the redundant muscles let later starts
    /// win by round-off, as on a board.
    #[test]
    fn an_anytime_design_reports_each_better_start() {
        const NC: usize = 25;
        let arm = ArmParams::nominal(1.0, true).for_board();
        let model = Model::<f32, NC>::new(&arm).unwrap();
        let task = Task::reach([0.10, 0.12]);
        let settings = DesignSettings::default();
        let mut fields = [[[0.0; WRENCH]; NC]; MUSCLES];
        let mut ws = DesignWorkspace::EMPTY;
        let plain = design_summary_in(&model, task, &settings, &mut ws, &mut fields);
        let mut told = Told::default();
        let anytime = design_anytime_in(&model, task, &settings, &mut ws, &mut fields, &mut told);
        let reports = told.reports;
        assert_eq!(anytime, plain);
        assert!(!reports.is_empty() && reports.len() <= settings.starts);
        for pair in reports.windows(2) {
            assert!(pair[1].evaluation.cost < pair[0].evaluation.cost);
            assert!(pair[1].iterations > pair[0].iterations);
            assert!(pair[1].evaluations > pair[0].evaluations);
        }
        let last = reports.last().unwrap();
        assert_eq!(last.alpha, plain.alpha);
        assert_eq!(last.evaluation, plain.evaluation);
        // The first start alone does a fraction of the work: what a board puts in effect
        // first.
        assert!(reports[0].evaluations < plain.evaluations);
    }
}
