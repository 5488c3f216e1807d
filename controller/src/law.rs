//! The energy-shaping control law (docs/MODEL.md §4, eqs. 15–17).
//!
//! Each step, from a measured state `q, p` and the desired strains `w^d`:
//!
//! - `G_i(q, p)`: muscle `i`'s stress at unit activation through the model's operator;
//! - `b = δV^d/δq − δV/δq`, the operator applied to the desired elastic stress
//!   `σ^d = (EA(ν1d − 1), GA ν2d, EI κd)`, so that `e(u) = Σ_i G_i u_i + b` (eq. 15);
//! - the box QP `min ½ uᵀĜu − zᵀu`, `u ∈ [0,1]¹²`, with `Ĝ_ij = ⟨G_i, G_j⟩`,
//!   `z_i = −⟨G_i, b⟩` (eqs. 16–17), solved by [`crate::qp`] warm-started from the last `u`;
//! - `‖e(u)‖`, computed from the residual itself (no cancellation).
//!
//! `⟨g, h⟩ = ∫ (g_x h_x + g_y h_y + w_θ g_θ h_θ) ds` over force densities (node force over its
//! arm length `ℓ_i`) and couple densities (element torque over `Δs`); `w_θ` in m⁻² (default
//! 1e4: equal weights in cm, docs/MODEL.md §4). `‖e‖` is then in N/√m.
//!
//! Each muscle's force vanishes outside its profile's support
//! ([`MuscleParams::profile_cutoff`](crate::MuscleParams::profile_cutoff)),
//! so `G_i` and the products are only formed on that window of segments.

#[cfg(feature = "integral")]
mod compensation;
#[cfg(feature = "integral")]
mod rest;

use nalgebra::{ArrayStorage, SMatrix, SVector};

use crate::design::{self, DesignSettings, DesignSummary, DesignWorkspace, TaskCost};
use crate::groups::{GROUPS, Group, LONGITUDINAL};
use crate::math::{DIM, Rotation, Vector, WRENCH, Wrench};
use crate::model::{
    Activations, MUSCLES, Model, ModelStore, MuscleFields, muscle, operator, strain,
};
pub use crate::model::{ArmState, Strains};
use crate::qp::{BoxQp, QpSettings, QpStatus};
use crate::{ArmParams, ParamError, Real};

/// Settings of the law.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LawSettings<T> {
    /// `w_θ`, the couple densities' weight in the L2 product, m⁻². Default 1e4.
    pub couple_weight: f64,
    /// The QP's settings: by default with caps on its work, so that a step's worst case is
    /// bounded (see [`crate::qp`]).
    pub qp: QpSettings<T>,
}

impl<T> LawSettings<T> {
    /// Checks the settings: a positive, finite couple weight.
    pub fn validate(&self) -> Result<(), ParamError> {
        if self.couple_weight.is_finite() && self.couple_weight > 0.0 {
            Ok(())
        } else {
            Err(ParamError::NotPositive("couple_weight"))
        }
    }
}

impl<T: Real> Default for LawSettings<T> {
    /// `w_θ = 1e4`, and the QP with the law's real-time caps ([`QP_ITERATIONS`],
    /// [`QP_FACTORIZATIONS`]).
    fn default() -> Self {
        Self {
            couple_weight: 1e4,
            qp: QpSettings {
                max_iterations: QP_ITERATIONS,
                max_factorizations: QP_FACTORIZATIONS,
                ..QpSettings::for_precision()
            },
        }
    }
}

/// The law's cap of the QP's accelerated iterations a step. In the experiments a step takes
/// at most 8 (`tests/closed_loop.rs` checks that they stay below the cap, so that it never
/// changes a trajectory); the warm start's polish usually finishes at once.
pub const QP_ITERATIONS: u32 = 16;

/// The law's cap of the QP's Cholesky factorisations (active-set changes) a step; the
/// experiments need at most 8.
pub const QP_FACTORIZATIONS: u32 = 10;

/// The parts of a control step, in the order [`Controller::step_probed`] runs them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StepPart {
    /// Directors, strains and the offset `b` (the desired stress through the operator).
    Measure,
    /// Strain rates and Hill's factors (none with Hill off).
    Hill,
    /// The muscles' weighted generalised forces `G_i` on their windows.
    Forces,
    /// The Gram matrix `Ĝ` and the linear term `z`.
    Assemble,
    /// The box QP (and, with a disturbance set, its compensation).
    Qp,
    /// `‖e(u)‖` at the QP's answer.
    ErrorNorm,
}

impl StepPart {
    /// Every part, in order.
    pub const ALL: [Self; 6] = [
        Self::Measure,
        Self::Hill,
        Self::Forces,
        Self::Assemble,
        Self::Qp,
        Self::ErrorNorm,
    ];

    /// The part's name in reports: `measure`, `hill`, `forces`, `assemble`, `qp`,
    /// `error_norm`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Measure => "measure",
            Self::Hill => "hill",
            Self::Forces => "forces",
            Self::Assemble => "assemble",
            Self::Qp => "qp",
            Self::ErrorNorm => "error_norm",
        }
    }
}

/// What one control step returns.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Actuation<T> {
    /// The activations, finite and in [0, 1].
    pub activations: Activations<T>,
    /// `‖e(u)‖` at these activations, N/√m (the last good value if the input was bad).
    pub error_norm: T,
    /// The QP's status (`NonFiniteInput` if the state was not finite).
    pub status: QpStatus,
    /// The QP's iterations.
    pub iterations: u32,
    /// The QP's Cholesky factorisations (its active-set polish's changes).
    pub factorizations: u32,
}

impl<T: Real> Actuation<T> {
    /// No answer yet: zero activations and error.
    pub const NONE: Self = Self {
        activations: [T::ZERO; MUSCLES],
        error_norm: T::ZERO,
        status: QpStatus::Converged,
        iterations: 0,
        factorizations: 0,
    };
}

/// The controller for an arm of `N` elements in precision `T`.
///
/// Holds every state-independent field (the model, the product weights, each muscle's window)
/// and its work arrays, so that [`Controller::step`] neither allocates nor copies large
/// matrices. Its size is about `(12·3 + 63)·N` scalars, the model's fields among them (the
/// firmware reports it as `controller_bytes`); [`Controller::EMPTY`] and [`Controller::init`]
/// keep it out of the stack on a board.
#[derive(Clone, Debug)]
pub struct Controller<T: Real, const N: usize, M = Model<T, N>> {
    model: M,
    settings: LawSettings<T>,
    /// Whether [`Controller::init`] has run.
    configured: bool,
    /// Square roots of the L2 product's weights: per segment `√(1/ℓ_j)` for both force
    /// components (m^-½). The forces `G_i` and the offset `b` are stored scaled by them and by
    /// `couple_weight`, so that every product is a plain dot product.
    force_weights: [T; N],
    /// `√(w_θ/Δs)` for every torque (m^-3/2).
    couple_weight: T,
    /// Segments `[start, end)` where `G_i` may be non-zero: the profile's window and the
    /// segment before it (the operator puts an element's force on the node before).
    windows: [(usize, usize); MUSCLES],
    desired_stress: [Vector<T>; N],
    desired_couple: [T; N],
    directors: [Rotation<T>; N],
    nu: [Vector<T>; N],
    kappa: [T; N],
    nu_rate: [Vector<T>; N],
    kappa_rate: [T; N],
    /// Per element, each group's tension `n1` per unit profile: Hill's factor, negated for
    /// the transverse group (top, bottom, transverse).
    unit_tensions: [[T; GROUPS]; N],
    /// Per Voronoi point, each longitudinal group's couple `m` per unit profile: `∓φ` times
    /// Hill's factor (top, bottom; the transverse muscles make none).
    unit_couples: [[T; LONGITUDINAL]; N],
    offset: [Wrench<T>; N],
    /// A generalised force the muscles are also to cancel (N, N·m per segment: an observer's
    /// estimate of what the model misses, [`Controller::set_disturbance`]); used only while
    /// `disturbed`.
    #[cfg(feature = "integral")]
    disturbance: [Wrench<T>; N],
    #[cfg(feature = "integral")]
    disturbed: bool,
    /// The last offset on the law's answer that cancels `disturbance` (its next solve's warm
    /// start; `compensation.rs`).
    #[cfg(feature = "integral")]
    compensation: Activations<T>,
    /// The compliance's square roots per segment (`compensation.rs`), from the model.
    #[cfg(feature = "integral")]
    compliance_roots: [[T; 2]; N],
    /// The largest entry of `σ^d` (N or N·m), set with it.
    #[cfg(feature = "integral")]
    largest_desired: T,
    /// The activations the last good step answered (the law's, or compensated).
    applied: Activations<T>,
    /// Each step, the weighted `G_i` on their windows; during a re-design, the design's
    /// sensitivities ([`Controller::redesign`]).
    fields: MuscleFields<T, N>,
    /// Whether `fields` holds the last step's forces.
    forces_current: bool,
    qp: BoxQp<T, MUSCLES>,
    last: Actuation<T>,
    /// The muscle pairs whose windows overlap, in the first `overlap_count` entries: the Gram
    /// matrix's only non-zero entries.
    overlaps: [Overlap; PAIRS],
    overlap_count: usize,
}

impl<T: Real, const N: usize> Controller<T, N> {
    /// An unconfigured controller, all zero: a placeholder for static storage, to be set up in
    /// place by [`Controller::init`] (so that a firmware needs no stack for a
    /// `Controller::new` temporary). Until then [`Controller::step`] answers zero activations
    /// with status [`QpStatus::NonFiniteInput`].
    pub const EMPTY: Self = Self::holding(Model::EMPTY);

    /// Builds the controller for validated parameters, with the rest strains as the target.
    pub fn new(params: &ArmParams, settings: LawSettings<T>) -> Result<Self, ParamError> {
        let mut controller = Self::EMPTY;
        controller.init(params, settings)?;
        Ok(controller)
    }

    /// Sets the controller up in place for validated parameters, with the rest strains as the
    /// target and zero activations as the last answer. On error it is left unchanged.
    pub fn init(&mut self, params: &ArmParams, settings: LawSettings<T>) -> Result<(), ParamError> {
        settings.validate()?;
        self.model.init(params)?;
        self.init_on_model(settings)
    }
}

impl<T: Real, const N: usize, M: ModelStore<T, N>> Controller<T, N, M> {
    /// An unconfigured controller on the model `model` holds, otherwise all zero (see
    /// [`Controller::EMPTY`]); set up by [`Controller::init_on_model`] once the model is
    /// built. A board whose background re-design reads the law's model holds it this way,
    /// shared.
    pub const fn holding(model: M) -> Self {
        Self {
            model,
            settings: LawSettings {
                couple_weight: 0.0,
                qp: QpSettings {
                    max_iterations: 0,
                    tolerance: T::ZERO,
                    polish: false,
                    max_factorizations: 0,
                },
            },
            configured: false,
            force_weights: [T::ZERO; N],
            couple_weight: T::ZERO,
            windows: [(0, 0); MUSCLES],
            desired_stress: [[T::ZERO; DIM]; N],
            desired_couple: [T::ZERO; N],
            directors: [[T::ZERO; DIM]; N],
            nu: [[T::ZERO; DIM]; N],
            kappa: [T::ZERO; N],
            nu_rate: [[T::ZERO; DIM]; N],
            kappa_rate: [T::ZERO; N],
            unit_tensions: [[T::ZERO; GROUPS]; N],
            unit_couples: [[T::ZERO; LONGITUDINAL]; N],
            offset: [[T::ZERO; WRENCH]; N],
            #[cfg(feature = "integral")]
            disturbance: [[T::ZERO; WRENCH]; N],
            #[cfg(feature = "integral")]
            disturbed: false,
            #[cfg(feature = "integral")]
            compensation: [T::ZERO; MUSCLES],
            #[cfg(feature = "integral")]
            compliance_roots: [[T::ZERO; 2]; N],
            #[cfg(feature = "integral")]
            largest_desired: T::ZERO,
            applied: [T::ZERO; MUSCLES],
            fields: [[[T::ZERO; WRENCH]; N]; MUSCLES],
            forces_current: false,
            qp: BoxQp {
                h: SMatrix::from_array_storage(ArrayStorage([[T::ZERO; MUSCLES]; MUSCLES])),
                z: SVector::from_array_storage(ArrayStorage([[T::ZERO; MUSCLES]])),
                lo: SVector::from_array_storage(ArrayStorage([[T::ZERO; MUSCLES]])),
                hi: SVector::from_array_storage(ArrayStorage([[T::ZERO; MUSCLES]])),
            },
            last: Actuation::NONE,
            overlaps: [Overlap::NONE; PAIRS],
            overlap_count: 0,
        }
    }

    /// Sets the controller up in place for the model its store holds, built already, with the
    /// rest strains as the target and zero activations as the last answer
    /// ([`Controller::init`] builds the model first). On error it is left unchanged.
    pub fn init_on_model(&mut self, settings: LawSettings<T>) -> Result<(), ParamError> {
        settings.validate()?;
        let model = self.model.get();
        for (i, window) in self.windows.iter_mut().enumerate() {
            let nonzero = |j: usize| {
                model.element_profiles[j][i] != T::zero()
                    || model.voronoi_profiles[j][i] != T::zero()
            };
            *window = match (0..N).find(|&j| nonzero(j)) {
                Some(first) => {
                    let last = (0..N).rev().find(|&j| nonzero(j)).map_or(first, |j| j + 1);
                    (first.saturating_sub(1), last)
                }
                None => (0, 0),
            };
        }
        self.couple_weight = (T::lit(settings.couple_weight) / model.rest_length).sqrt();
        for (w, node) in self.force_weights.iter_mut().zip(&model.nodes) {
            *w = (T::one() / node.length).sqrt();
        }
        self.find_overlaps();
        self.settings = settings;
        self.qp.hi = SVector::repeat(T::one());
        // Hill off: the factors stay 1.
        for j in 0..N {
            let lever = self.model.get().voronoi[j].muscle_lever;
            (self.unit_tensions[j], self.unit_couples[j]) =
                unit_stresses(lever, [T::one(); GROUPS], [T::one(); LONGITUDINAL]);
        }
        // The rest strains' elastic stress is zero: the initial target is the straight arm.
        self.desired_stress = [[T::zero(); DIM]; N];
        self.desired_couple = [T::zero(); N];
        self.last = Actuation::NONE;
        self.applied = self.last.activations;
        #[cfg(feature = "integral")]
        {
            self.disturbed = false;
            self.compensation = [T::zero(); MUSCLES];
            self.compliance_roots = compensation::compliance_roots(self.model.get());
            self.largest_desired = T::zero();
        }
        // The force buffer holds nothing of this model yet.
        self.forces_current = false;
        self.configured = true;
        Ok(())
    }

    /// Lists the muscle pairs whose windows overlap (each muscle's own window among them,
    /// unless empty) and zeroes the Gram matrix and `z`, whose other entries stay zero.
    fn find_overlaps(&mut self) {
        const {
            assert!(
                N <= u16::MAX as usize,
                "segment indices are stored in 16 bits"
            )
        };
        self.overlap_count = 0;
        for i in 0..MUSCLES {
            for k in i..MUSCLES {
                let ((ai, bi), (ak, bk)) = (self.windows[i], self.windows[k]);
                let (start, end) = (ai.max(ak), bi.min(bk));
                if start < end {
                    // Exact: `i, k < 12` and `start < end ≤ N < 2¹⁶` (asserted above).
                    let narrow = |v: usize| v as u16;
                    self.overlaps[self.overlap_count] = Overlap {
                        i: narrow(i),
                        k: narrow(k),
                        start: narrow(start),
                        end: narrow(end),
                    };
                    self.overlap_count += 1;
                }
            }
        }
        self.qp.h = SMatrix::zeros();
        self.qp.z = SVector::zeros();
    }

    /// The model the law evaluates.
    pub fn model(&self) -> &Model<T, N> {
        self.model.get()
    }

    /// Where the law keeps its model ([`Controller::holding`]).
    pub fn model_store(&self) -> &M {
        &self.model
    }

    /// Each longitudinal group's couple at each Voronoi point per unit weight of its muscles,
    /// with Hill's factors at the last step's state, `∓φ_LM Fl·Fv` (N·m; top, bottom): what a
    /// muscle `i` of the group puts there at activation `u_i` is `u_i` times its profile times
    /// this. Where the estimator's prediction takes the muscles' force at its own estimate.
    pub fn muscle_couples(&self) -> &[[T; LONGITUDINAL]; N] {
        &self.unit_couples
    }

    /// Sets the desired strains `w^d` (from the static design). Non-finite entries are
    /// rejected and the previous target kept.
    pub fn set_target(&mut self, target: &Strains<T, N>) -> Result<(), QpStatus> {
        let finite = target
            .nu
            .iter()
            .flatten()
            .chain(&target.kappa)
            .all(|v| v.is_finite());
        if !finite {
            return Err(QpStatus::NonFiniteInput);
        }
        let model = self.model.get();
        strain::elastic_stress(
            &model.elements,
            &model.voronoi,
            &target.nu,
            &target.kappa,
            &mut self.desired_stress,
            &mut self.desired_couple,
        );
        #[cfg(feature = "integral")]
        {
            let stress = self.desired_stress.iter().flatten();
            let all = stress.chain(&self.desired_couple);
            self.largest_desired = all.fold(T::zero(), |m, v| m.max(v.abs()));
        }
        Ok(())
    }

    /// One control step. Never fails: a non-finite state (or a controller not yet set up by
    /// [`Controller::init`]) returns the last good activations, zero at first, with status
    /// [`QpStatus::NonFiniteInput`].
    pub fn step(&mut self, state: &ArmState<T, N>) -> Actuation<T> {
        self.step_probed(state, |_| {})
    }

    /// [`Controller::step`], calling `probe` after each of its parts (in [`StepPart`]'s order,
    /// all of them on a finite state, none otherwise): where a firmware reads its instruction
    /// counter to see where a step's time goes. With an empty `probe` it is `step`.
    #[inline(always)]
    pub fn step_probed(
        &mut self,
        state: &ArmState<T, N>,
        mut probe: impl FnMut(StepPart),
    ) -> Actuation<T> {
        if !self.configured || !state.is_finite() {
            return Actuation {
                activations: self.applied,
                status: QpStatus::NonFiniteInput,
                iterations: 0,
                factorizations: 0,
                ..self.last
            };
        }
        self.measure(state);
        probe(StepPart::Measure);
        self.hill_factors(state);
        probe(StepPart::Hill);
        self.muscle_forces();
        self.forces_current = true;
        probe(StepPart::Forces);
        self.assemble();
        probe(StepPart::Assemble);
        let solution = self.qp.solve(&self.last.activations, &self.settings.qp);
        #[cfg(feature = "integral")]
        let applied = if self.disturbed {
            self.compensated(&solution.x)
        } else {
            solution.x
        };
        #[cfg(not(feature = "integral"))]
        let applied = solution.x;
        probe(StepPart::Qp);
        let error_norm = self.error_norm(&solution.x);
        probe(StepPart::ErrorNorm);
        let actuation = Actuation {
            activations: solution.x,
            error_norm: if error_norm.is_finite() {
                error_norm
            } else {
                self.last.error_norm
            },
            status: solution.status,
            iterations: solution.iterations,
            factorizations: solution.factorizations,
        };
        if solution.status != QpStatus::NonFiniteInput {
            self.last = actuation;
            self.applied = applied;
        }
        Actuation {
            activations: applied,
            ..actuation
        }
    }

    /// `‖e(u)‖` at the state of the last step for activations `u`, N/√m: the weighted
    /// residual `b + Σ_i u_i G_i` itself (no cancellation). Muscles at zero activation add
    /// exactly nothing and are skipped.
    pub fn error_norm(&self, u: &Activations<T>) -> T {
        if !self.forces_current {
            return T::lit(f64::NAN);
        }
        let mut e = self.offset;
        for ((g, &(a, b)), &ui) in self.fields.iter().zip(&self.windows).zip(u) {
            if ui == T::zero() {
                continue;
            }
            T::axpy(ui, g[a..b].as_flattened(), e[a..b].as_flattened_mut());
        }
        let flat = e.as_flattened();
        T::dot(flat, flat).fast_sqrt()
    }

    /// Re-designs for `task` (docs/MODEL.md §4) on this controller's model and, if the design is
    /// finite, makes its desired strains the target; the strains and shape stay in
    /// `workspace` ([`DesignWorkspace::strains`], [`DesignWorkspace::shape`]).
    ///
    /// The design's sensitivities use the controller's muscle-force buffer, so a board needs
    /// no second one; [`Controller::error_norm`] reads NaN until the next step refills it.
    #[inline(never)]
    pub fn redesign<K: TaskCost<T>>(
        &mut self,
        task: K,
        settings: &DesignSettings,
        workspace: &mut DesignWorkspace<T, N>,
    ) -> DesignSummary<T> {
        self.forces_current = false;
        let d = design::design_summary_in(
            self.model.get(),
            task,
            settings,
            workspace,
            &mut self.fields,
        );
        let _ = self.set_target(workspace.strains());
        d
    }

    /// The law's QP answer of the last good step (zero before the first), before any
    /// disturbance's compensation: the next QP's warm start.
    pub fn last_activations(&self) -> Activations<T> {
        self.last.activations
    }

    /// Makes the muscles also cancel the generalised force `d` (N on node `j + 1`, N·m on
    /// element `j`, per segment `j`) from the next step on: the law's answer gets the offset
    /// within [0, 1] whose stress leaves the least strain of `d`'s (`compensation.rs`), so
    /// that the arm's forces are the shaped ones where the model misses `d`
    /// ([`crate::integral`]). The answer's `error_norm` stays the law's, before the offset.
    /// `None` (the default) leaves the paper's law, bit for bit.
    #[cfg(feature = "integral")]
    pub fn set_disturbance(&mut self, d: Option<&[Wrench<T>; N]>) {
        self.disturbed = d.is_some();
        if let Some(d) = d {
            self.disturbance = *d;
        }
    }

    /// The generalised force the model predicts at the last step's state under activations
    /// `u` (per segment, N and N·m): its elastic force and its muscles' `Σ u_i G_i`, without
    /// damping.
    #[cfg(feature = "integral")]
    pub fn model_force(&self, u: &Activations<T>, out: &mut [Wrench<T>; N]) {
        let (mut stress, mut couple) = ([[T::zero(); DIM]; N], [T::zero(); N]);
        let model = self.model.get();
        strain::elastic_stress(
            &model.elements,
            &model.voronoi,
            &self.nu,
            &self.kappa,
            &mut stress,
            &mut couple,
        );
        let ds = model.rest_length;
        operator::generalised_force(ds, &self.directors, &self.nu, &stress, &couple, out);
        if !self.forces_current {
            return;
        }
        for ((g, &(a, b)), &ui) in self.fields.iter().zip(&self.windows).zip(u) {
            for j in a..b.min(N) {
                let w = self.force_weights[j];
                out[j][0] += ui * g[j][0] / w;
                out[j][1] += ui * g[j][1] / w;
                out[j][2] += ui * g[j][2] / self.couple_weight;
            }
        }
    }

    /// One control period of the tip's trim `trim` ([`crate::trim`]), after a step, with the
    /// tip measured at `tip` (m) moving at `velocity` (m/s), the trim's design in `workspace`:
    /// where a move is due, the last move's design becomes the target and the trim moves again
    /// from this step's state and forces. The trim's sensitivities use the muscle-force buffer,
    /// as [`Controller::redesign`] does. Returns whether a move's design took effect.
    #[cfg(feature = "integral")]
    pub fn trim(
        &mut self,
        (trim, workspace): (&mut crate::trim::TipTrim<T>, &mut DesignWorkspace<T, N>),
        tip: Vector<T>,
        velocity: Vector<T>,
    ) -> bool {
        if !trim.due() {
            return false;
        }
        let taken = trim.take();
        if taken {
            // A design's strains are finite.
            let _ = self.set_target(workspace.strains());
        }
        if !self.rest_strains(workspace.strains_mut()) {
            return taken;
        }
        self.forces_current = false;
        let (model, periods) = (self.model.get(), crate::trim::PERIODS);
        trim.update(model, tip, velocity, periods, workspace, &mut self.fields);
        taken
    }

    /// The largest entry of the desired stress `σ^d` (N or N·m), the stress the law asks of
    /// its muscles at the design.
    #[cfg(feature = "integral")]
    pub fn largest_desired_stress(&self) -> T {
        self.largest_desired
    }

    /// The Gram matrix `Ĝ` and linear term `z` of the last step's QP.
    pub fn qp(&self) -> &BoxQp<T, MUSCLES> {
        &self.qp
    }

    /// Directors, strains and the offset `b = operator(σ^d)` at the state.
    // Kept out of `step` (as are the two below): inlined, the step costs more on the
    // Cortex-M4F, from register pressure (docs/PIL.md, "Where a step's time goes").
    #[inline(never)]
    fn measure(&mut self, state: &ArmState<T, N>) {
        let model = self.model.get();
        let ds = model.rest_length;
        strain::directors(&state.thetas, &mut self.directors);
        strain::strains(
            ds,
            &model.voronoi,
            &state.positions,
            &self.directors,
            &state.thetas,
            &mut self.nu,
            &mut self.kappa,
        );
        let (weights, couple) = (&self.force_weights, self.couple_weight);
        operator::generalised_force_then(
            ds,
            &self.directors,
            &self.nu,
            &self.desired_stress,
            &self.desired_couple,
            &mut self.offset,
            |j, f| {
                let w = weights[j];
                *f = [f[0] * w, f[1] * w, f[2] * couple];
            },
        );
    }

    /// Hill's factors of every group at every element and Voronoi point: the strain rates,
    /// then `Fl·Fv` (nothing with Hill off, where the factors stay 1).
    #[inline(never)]
    fn hill_factors(&mut self, state: &ArmState<T, N>) {
        let model = self.model.get();
        let hill = model.hill;
        if !hill.enabled {
            return;
        }
        strain::strain_rates(
            model.rest_length,
            &model.voronoi,
            &state.velocities,
            &self.directors,
            &state.omegas,
            &self.nu,
            &mut self.nu_rate,
            &mut self.kappa_rate,
        );
        let field = muscle::StrainField {
            nu: &self.nu,
            kappa: &self.kappa,
            nu_rate: &self.nu_rate,
            kappa_rate: &self.kappa_rate,
        };
        for j in 0..N {
            let levers = (
                model.elements[j].muscle_lever,
                model.voronoi[j].muscle_lever,
            );
            let (element, voronoi) = muscle::point_factors(&hill, levers, &field, j);
            (self.unit_tensions[j], self.unit_couples[j]) =
                unit_stresses(levers.1, element, voronoi);
        }
    }

    /// The weighted `G_i` of every muscle on its window, into `fields[i]`.
    ///
    /// This is [`operator::generalised_force`] for one muscle's stress at unit activation: its
    /// tension `n1` on elements `j`, `j + 1` and couple `m` on Voronoi points `j`, `j + 1`
    /// (muscles make no shear stress, `n2 = 0`) give on segment `j`
    /// `[n1_{j+1} a_{j+1} − n1_j a_j, m_{j+1} − m_j − Δs ν2_j n1_j]`, weighted. A muscle's `n1`
    /// and `m` are its profile times its group's unit stress; those of point `j + 1` carry over
    /// to the next segment, and past the tip both are zero.
    #[inline(never)]
    fn muscle_forces(&mut self) {
        for (i, field) in self.fields.iter_mut().enumerate() {
            let k = MuscleKernel {
                model: self.model.get(),
                force_weights: &self.force_weights,
                couple_weight: self.couple_weight,
                directors: &self.directors,
                nu: &self.nu,
            };
            let window = self.windows[i];
            let (tensions, couples) = (&self.unit_tensions, &self.unit_couples);
            // The longitudinal groups make a couple, the transverse one none.
            match Group::index_of(i) {
                g @ 0..LONGITUDINAL => k.fill::<true>(field, i, g, window, tensions, couples),
                g => k.fill::<false>(field, i, g, window, tensions, couples),
            }
        }
    }

    /// `Ĝ` and `z` from the weighted muscle forces and offset, on the windows' overlaps: `z_i`
    /// with `Ĝ_ii`, on muscle `i`'s whole window (the entries of muscles with empty windows,
    /// and `Ĝ`'s off the overlaps, are zero from [`Controller::init`]).
    #[inline(never)]
    fn assemble(&mut self) {
        for o in &self.overlaps[..self.overlap_count] {
            let [i, k, start, end] = [o.i, o.k, o.start, o.end].map(usize::from);
            let gi = self.fields[i][start..end].as_flattened();
            let hik = T::dot(gi, self.fields[k][start..end].as_flattened());
            self.qp.h[(i, k)] = hik;
            self.qp.h[(k, i)] = hik;
            if i == k {
                self.qp.z[i] = -T::dot(gi, self.offset[start..end].as_flattened());
            }
        }
    }
}

/// The muscle pairs `i ≤ k`, the Gram matrix's upper triangle.
const PAIRS: usize = MUSCLES * (MUSCLES + 1) / 2;

/// Muscles `i ≤ k` whose windows overlap on segments `[start, end)`, where `Ĝ_ik = ⟨G_i, G_k⟩`
/// is summed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Overlap {
    i: u16,
    k: u16,
    start: u16,
    end: u16,
}

impl Overlap {
    /// A placeholder.
    const NONE: Self = Self {
        i: 0,
        k: 0,
        start: 0,
        end: 0,
    };
}

/// What forming one muscle's `G_i` reads.
struct MuscleKernel<'a, T: Real, const N: usize> {
    model: &'a Model<T, N>,
    force_weights: &'a [T; N],
    couple_weight: T,
    directors: &'a [Rotation<T>; N],
    nu: &'a [Vector<T>; N],
}

impl<T: Real, const N: usize> MuscleKernel<'_, T, N> {
    /// Fills `field` on `window` for muscle `i` of group `g` (`COUPLE`: whether the group
    /// makes a couple), in one pass over the window's points: each segment takes its end
    /// point's `n1`, `m` and director from the segment before. Out of line: its loop keeps its
    /// pointers in registers whatever the caller's layout (inlined, the M4F build spilled them
    /// in some layouts); the group is an argument, not a constant, so that the two
    /// longitudinal groups share one copy.
    #[inline(never)]
    fn fill<const COUPLE: bool>(
        &self,
        field: &mut [Wrench<T>; N],
        i: usize,
        g: usize,
        (a, b): (usize, usize),
        tensions: &[[T; GROUPS]; N],
        couples: &[[T; LONGITUDINAL]; N],
    ) {
        let (model, i, ds) = (self.model, i % MUSCLES, self.model.rest_length);
        let b = b.min(N);
        if a >= b {
            return;
        }
        let zero = T::zero();
        let (g, gc) = (g.min(GROUPS - 1), g.min(LONGITUDINAL - 1));
        let stress =
            |pe: &[T; MUSCLES], pv: &[T; MUSCLES], n: &[T; GROUPS], c: &[T; LONGITUDINAL]| {
                let m = if COUPLE { pv[i] * c[gc] } else { zero };
                (pe[i] * n[g], m)
            };
        let (mut t0, mut m0) = stress(
            &model.element_profiles[a],
            &model.voronoi_profiles[a],
            &tensions[a],
            &couples[a],
        );
        let mut d0 = self.directors[a];
        // Segments whose end point is on the arm, then the tip's, whose end is past it.
        let inner = b.min(N - 1);
        let ends = model.element_profiles[a + 1..=inner]
            .iter()
            .zip(&model.voronoi_profiles[a + 1..=inner])
            .zip(tensions[a + 1..=inner].iter().zip(&couples[a + 1..=inner]))
            .zip(&self.directors[a + 1..=inner]);
        let segments = field[a..inner]
            .iter_mut()
            .zip(self.force_weights[a..inner].iter().zip(&self.nu[a..inner]));
        let couple = self.couple_weight;
        for ((f, (&w, nu)), (((pe, pv), (n, c)), &d1)) in segments.zip(ends) {
            let (t1, m1) = stress(pe, pv, n, c);
            let ([c0, s0], [c1, s1]) = (d0, d1);
            *f = [
                (t1 * c1 - t0 * c0) * w,
                (t1 * s1 - t0 * s0) * w,
                (m1 - m0 - ds * (nu[1] * t0)) * couple,
            ];
            (t0, m0, d0) = (t1, m1, d1);
        }
        if b == N {
            let (w, nu, [c0, s0]) = (self.force_weights[N - 1], self.nu[N - 1], d0);
            field[N - 1] = [
                (zero * zero - t0 * c0) * w,
                (zero * zero - t0 * s0) * w,
                (zero - m0 - ds * (nu[1] * t0)) * couple,
            ];
        }
    }
}

/// Each group's tension and couple per unit profile at a point, from Hill's factors at its
/// element and its Voronoi point, whose lever arm is `lever` (top: `+n`, `−φn`; bottom:
/// `+n`, `+φn`; transverse: `−n`, no couple).
#[inline(always)]
fn unit_stresses<T: Real>(
    lever: T,
    element: [T; GROUPS],
    voronoi: [T; LONGITUDINAL],
) -> ([T; GROUPS], [T; LONGITUDINAL]) {
    (
        [element[0], element[1], -element[2]],
        [-(lever * voronoi[0]), lever * voronoi[1]],
    )
}

/// What the law's tests and its neighbours' share.
#[cfg(test)]
pub(crate) mod test_support {
    use super::*;
    use crate::design::{matching, shooting};

    /// A design's activations, some muscles off.
    pub const ALPHA: Activations<f64> =
        [0.1, 0.7, 0.2, 0.0, 0.0, 0.3, 0.0, 0.4, 0.5, 0.0, 0.2, 0.6];

    /// The law on the default arm (Hill's law `hill`) with the design of [`ALPHA`] as its
    /// target, that design's shape at rest, and α.
    pub fn at_design<T: Real, const N: usize>(
        hill: bool,
    ) -> (Controller<T, N>, ArmState<T, N>, Activations<T>) {
        let mut p = ArmParams::default();
        p.muscles.hill.enabled = hill;
        let mut c = Controller::<T, N>::new(&p, LawSettings::default()).unwrap();
        let alpha = ALPHA.map(T::lit);
        let mut w = Strains::rest();
        assert!(matching::solve(c.model(), &alpha, &mut w).all_converged());
        c.set_target(&w).unwrap();
        let state = shooting::rest_state(c.model(), &w);
        (c, state, alpha)
    }

    /// The largest `|a_k − b_k|` of two sequences, pairwise.
    pub fn largest_gap<'a>(
        a: impl IntoIterator<Item = &'a f64>,
        b: impl IntoIterator<Item = &'a f64>,
    ) -> f64 {
        a.into_iter()
            .zip(b)
            .fold(0.0, |m, (x, y)| m.max((x - y).abs()))
    }

    /// A strain field's entries: `(ν1, ν2)` per element, then `κ` per Voronoi point.
    pub fn entries<const N: usize>(s: &Strains<f64, N>) -> impl Iterator<Item = &f64> {
        s.nu.as_flattened().iter().chain(&s.kappa)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::design::matching;

    const N: usize = 100;

    /// `max_i |u_i − α_i|`.
    fn deviation<T: Real>(u: &Activations<T>, alpha: &Activations<T>) -> T {
        u.iter()
            .zip(alpha)
            .fold(T::zero(), |m, (&u, &a)| m.max((u - a).abs()))
    }

    use super::test_support::{ALPHA, at_design};

    /// Proposition 4.2: at the designed equilibrium the law returns α (and e = 0). With Hill
    /// off this holds at any state; at rest it holds with Hill on too, since the design solved
    /// the matching condition with the same Fl at the same carried strains.
    #[test]
    fn law_at_the_designed_equilibrium_returns_alpha() {
        for hill in [false, true] {
            let (mut c, state, alpha) = at_design::<f64, N>(hill);
            let act = c.step(&state);
            assert_eq!(act.status, QpStatus::Converged);
            let worst = deviation(&act.activations, &alpha);
            let zero = c.error_norm(&[0.0; MUSCLES]);
            println!(
                "hill {hill}: max |u − α| = {worst:.2e}, ‖e‖ = {:.2e} (‖e(0)‖ = {zero:.2e})",
                act.error_norm
            );
            // Measured 1.4e-15 (Hill off) and 4.3e-15 (on): the QP's round-off at e = 0;
            // 3e-14 is 7× the larger.
            assert!(worst <= 3e-14, "hill {hill}: |u − α| = {worst}");
            assert!(act.error_norm <= 1e-9 * zero);
        }
    }

    #[test]
    fn law_in_f32_returns_alpha_to_single_precision() {
        let (mut c, state, alpha) = at_design::<f32, N>(true);
        let act = c.step(&state);
        let worst = deviation(&act.activations, &alpha);
        println!("f32: max |u − α| = {worst:.2e}, status {:?}", act.status);
        // Measured 2.3e-6: the polished answer's round-off over single-precision forces (the
        // f32 QP's stopping tolerance, 1.2e-3, is not what limits it); 1e-5 is 4× that.
        assert!(worst <= 1e-5, "|u − α| = {worst}");
    }

    #[test]
    fn non_finite_state_returns_the_last_good_activations() {
        let (mut c, mut state, _) = at_design::<f64, N>(true);
        let good = c.step(&state);
        state.omegas[17] = f64::NAN;
        let bad = c.step(&state);
        assert_eq!(bad.status, QpStatus::NonFiniteInput);
        assert_eq!(bad.activations, good.activations);
        assert!(bad.error_norm.is_finite());
        let mut w = Strains::rest();
        w.kappa[3] = f64::INFINITY;
        assert_eq!(c.set_target(&w), Err(QpStatus::NonFiniteInput));
    }

    /// With Hill off, e(α) ≡ 0 at every state (the muscles' stress does not depend on q).
    #[test]
    fn hill_off_law_returns_alpha_away_from_the_design() {
        let (mut c, mut state, alpha) = at_design::<f64, N>(false);
        for j in 0..N {
            state.positions[j][1] += 0.01 * (j as f64 / N as f64).powi(2);
            state.thetas[j] += 0.1 * j as f64 / N as f64;
            state.velocities[j] = [0.01, -0.02];
            state.omegas[j] = 0.3;
        }
        let act = c.step(&state);
        let worst = deviation(&act.activations, &alpha);
        assert!(worst <= 1e-6, "|u − α| = {worst}");
    }

    /// An unconfigured controller answers zeros; set up in place, it answers as one built by
    /// `new` does, bit for bit.
    #[test]
    fn init_in_place_matches_new() {
        let (mut built, state, _) = at_design::<f32, N>(true);
        let mut placed = std::boxed::Box::new(Controller::<f32, N>::EMPTY);
        let idle = placed.step(&state);
        assert_eq!(idle.activations, [0.0; MUSCLES]);
        assert_eq!(idle.status, QpStatus::NonFiniteInput);
        let mut p = ArmParams::default();
        p.muscles.hill.enabled = true;
        placed.init(&p, LawSettings::default()).unwrap();
        let mut w = Strains::rest();
        assert!(matching::solve(placed.model(), &ALPHA.map(|a| a as f32), &mut w).all_converged());
        placed.set_target(&w).unwrap();
        assert_eq!(placed.step(&state), built.step(&state));
        let mut bad = p;
        bad.rest_length = -1.0;
        assert!(placed.init(&bad, LawSettings::default()).is_err());
        assert_eq!(
            placed.step(&state),
            built.step(&state),
            "a failed init changes nothing"
        );
    }

    /// The compensation of a disturbance (`compensation.rs`).
    #[cfg(feature = "integral")]
    mod compensation {
        use super::*;

        /// The stress of activations `v` at Hill off, from the model's muscle functions (not the
        /// law's unit stresses): tension per element (N), couple per Voronoi point (N·m).
        fn muscle_stress(
            model: &Model<f64, N>,
            v: &Activations<f64>,
        ) -> ([Vector<f64>; N], [f64; N]) {
            let ones = [1.0; GROUPS];
            let stress = core::array::from_fn(|j| {
                let w = muscle::group_weights(&model.element_profiles[j], v);
                [muscle::tension(w, ones), 0.0]
            });
            let couple = core::array::from_fn(|j| {
                let w = muscle::group_weights(&model.voronoi_profiles[j], v);
                muscle::couple(model.voronoi[j].muscle_lever, w, [1.0; LONGITUDINAL])
            });
            (stress, couple)
        }

        /// `(σ_a − σ_b)ᵀ C (σ_a − σ_b)`: the strain energy of a stress difference (J).
        fn strain_energy(
            model: &Model<f64, N>,
            a: &([Vector<f64>; N], [f64; N]),
            b: &([Vector<f64>; N], [f64; N]),
        ) -> f64 {
            let ds = model.rest_length;
            (0..N)
                .map(|j| {
                    let (dn, dm) = (a.0[j][0] - b.0[j][0], a.1[j] - b.1[j]);
                    ds * dn * dn / model.elements[j].axial_stiffness
                        + model.voronoi[j].length * dm * dm / model.voronoi[j].bend_stiffness
                })
                .sum()
        }

        /// The generalised force of a stress field at `state`.
        fn force_of(
            c: &Controller<f64, N>,
            state: &ArmState<f64, N>,
            (stress, couple): &([Vector<f64>; N], [f64; N]),
        ) -> [Wrench<f64>; N] {
            let ds = c.model().rest_length;
            let (mut d, mut nu, mut kappa) = ([[0.0; 2]; N], [[0.0; 2]; N], [0.0; N]);
            strain::directors(&state.thetas, &mut d);
            let voronoi = &c.model().voronoi;
            strain::strains(
                ds,
                voronoi,
                &state.positions,
                &d,
                &state.thetas,
                &mut nu,
                &mut kappa,
            );
            let mut f = [[0.0; WRENCH]; N];
            operator::generalised_force(ds, &d, &nu, stress, couple, &mut f);
            f
        }

        /// A disturbance that is the stress of activations `c` is cancelled by the offset `−c`:
        /// the stress of the answer's change from α meets the disturbance's, where the muscles
        /// can make it (Hill off, at the design, where the law answers α).
        #[test]
        fn a_disturbance_the_muscles_can_make_is_cancelled() {
            let (mut c, state, alpha) = at_design::<f64, N>(false);
            // Within the box around α: raise the idle muscles, lower the others.
            let v: Activations<f64> = core::array::from_fn(|i| {
                if alpha[i] == 0.0 {
                    -0.1
                } else {
                    0.05 + 0.01 * i as f64
                }
            });
            let disturbance = muscle_stress(c.model(), &v);
            c.set_disturbance(Some(&force_of(&c, &state, &disturbance)));
            let u = c.step(&state).activations;
            let change: Activations<f64> = core::array::from_fn(|i| alpha[i] - u[i]);
            let left = strain_energy(c.model(), &muscle_stress(c.model(), &change), &disturbance);
            let zero = muscle_stress(c.model(), &[0.0; MUSCLES]);
            let whole = strain_energy(c.model(), &zero, &disturbance);
            // Measured 7.7e-11 of the disturbance's strain energy, a stress left of about 1e-5 of
            // it: the regularisation, 1e-6 of M's largest entry, on its weakest directions (the
            // transverse muscles against the longitudinal ones at their centres); 8e-10 is 10×.
            assert!(left < 8e-10 * whole, "{:e} of {whole:e} J", left / whole);
            assert!(deviation(&u, &alpha) > 0.09, "{u:?}");
            // The paper's law's answer is still what the next QP starts from.
            assert!(deviation(&c.last_activations(), &alpha) < 1e-9);
        }

        /// A disturbance past the muscles' range leaves the activations in [0, 1], the offset
        /// taking what the box allows: less strain is left than without it, and no more than with
        /// every muscle at full activation (measured 5.4e-3 J against 1.39e-2 and 7.6e-3).
        #[test]
        fn a_disturbance_past_the_muscles_range_saturates_them() {
            let (mut c, state, alpha) = at_design::<f64, N>(false);
            let disturbance = muscle_stress(c.model(), &[-3.0; MUSCLES]);
            c.set_disturbance(Some(&force_of(&c, &state, &disturbance)));
            let u = c.step(&state).activations;
            assert!(u.iter().all(|&v| (0.0..=1.0).contains(&v)), "{u:?}");
            let change = |u: &Activations<f64>| -> Activations<f64> {
                core::array::from_fn(|i| alpha[i] - u[i])
            };
            let left = strain_energy(
                c.model(),
                &muscle_stress(c.model(), &change(&u)),
                &disturbance,
            );
            let none = strain_energy(
                c.model(),
                &muscle_stress(c.model(), &change(&alpha)),
                &disturbance,
            );
            let full = strain_energy(
                c.model(),
                &muscle_stress(c.model(), &change(&[1.0; MUSCLES])),
                &disturbance,
            );
            assert!(
                left <= full * (1.0 + 1e-9) && left < none,
                "{left:e} {full:e} {none:e}"
            );
        }
    }
}
