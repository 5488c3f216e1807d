//! Our box-constrained QP solver: `min ½ xᵀHx − zᵀx` over `lo ≤ x ≤ hi`, for small dense `H`
//! (the control law's 12×12 Gram matrix), built for a bounded worst case on a microcontroller.
//!
//! 1. **Jacobi scaling** `x = D y`, `D = diag(H)^{-½}`, so that the scaled Hessian has a unit
//!    diagonal (the arm's Gram matrices span five decades on the diagonal).
//! 2. **FISTA with adaptive (gradient) restart** (O'Donoghue & Candès 2015) on the scaled
//!    problem, with the step `1/L` from the Gershgorin bound `L = max_i Σ_j |H'_ij| ≥ λmax`:
//!    safe, no power iteration needed. Warm start from the caller's point.
//! 3. **Stopping** on the scaled projected-gradient step `‖x − P(x − D²∇f)‖∞ ≤ tol` (in the
//!    units of `x`, activations here), checked every iteration; a hard iteration cap.
//! 4. **Active-set polish**: fix the variables at their bounds, solve the free set by Cholesky,
//!    then free or fix variables whose multiplier or bound is violated: all of them at once for
//!    the first three changes (block principal pivoting), then one at a time, at most
//!    `M + 2` solves in all; the polished point is kept only if it is feasible and no worse.
//!    This makes the answer exact to round-off whenever the active set was identified.
//!
//! **Bounded work.** A solve takes at most [`QpSettings::max_iterations`] accelerated
//! iterations (one product with `H` each) and at most [`QpSettings::max_factorizations`]
//! Cholesky factorisations over all its polishes (one per change of the active set); a polish
//! that would need more gives up, and the solve goes on from the accelerated iterates, which
//! are always inside the box. Its cost is therefore bounded by construction, whatever `H` and
//! `z`: about `(M + 2)` products for the set-up and the checks, plus the caps times a product
//! and a factorisation of the full free set. A solve that stops at either cap says so
//! ([`QpStatus::IterationCap`]).
//!
//! The result is always finite and inside the box, never worse than the (projected) start, and
//! carries a [`QpStatus`] instead of panicking.

use nalgebra::{SMatrix, SVector};

use crate::Real;

/// Active-set changes of the polish made as blocks (every violation at once) before it changes
/// one variable at a time, which cannot cycle as blocks can.
const BLOCK_PIVOTS: usize = 3;

/// Accelerated iterations between attempts at the active-set polish.
const POLISH_EVERY: u32 = 8;

/// How a solve ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum QpStatus {
    /// The scaled projected-gradient step is below the tolerance.
    Converged,
    /// The iteration cap or the factorisation cap was reached first; the best point found is
    /// returned.
    IterationCap,
    /// `H`, `z` or the bounds held a non-finite value (or the bounds cross); the projected
    /// start (or `lo` clamped to the box if the start is not finite) is returned.
    NonFiniteInput,
}

impl QpStatus {
    /// The status's name, as the harness's CSV and the firmware's report write it.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Converged => "converged",
            Self::IterationCap => "iteration_cap",
            Self::NonFiniteInput => "non_finite_input",
        }
    }
}

/// Settings of [`BoxQp::solve`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QpSettings<T> {
    /// Iteration cap of the accelerated phase. Default 500.
    pub max_iterations: u32,
    /// Tolerance on the scaled projected-gradient step, in the units of `x`. Default 10⁴
    /// machine epsilons: `2.2e-12` for `f64`, `1.2e-3` for `f32` (see
    /// [`QpSettings::for_precision`]); the polish then makes the answer exact to round-off
    /// whenever it has found the active set.
    pub tolerance: T,
    /// Run the active-set polish. Default on.
    pub polish: bool,
    /// Cap of the Cholesky factorisations over all of a solve's polishes. Default 500 (in
    /// effect no cap); the control law sets its own (`LawSettings`).
    pub max_factorizations: u32,
}

impl<T: Real> QpSettings<T> {
    /// Defaults for the precision `T`: a tolerance of about 1e4 machine epsilons.
    pub fn for_precision() -> Self {
        Self {
            max_iterations: 500,
            tolerance: T::default_epsilon() * T::lit(1e4),
            polish: true,
            max_factorizations: 500,
        }
    }
}

impl<T: Real> Default for QpSettings<T> {
    fn default() -> Self {
        Self::for_precision()
    }
}

/// The result of a solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QpSolution<T, const M: usize> {
    /// The minimiser found, inside the box.
    pub x: [T; M],
    /// How the solve ended.
    pub status: QpStatus,
    /// Accelerated iterations taken (the polish's Cholesky solves are not counted).
    pub iterations: u32,
    /// Cholesky factorisations taken, over all polishes.
    pub factorizations: u32,
    /// The KKT residual of a box QP, `‖x − P(x − ∇f(x))‖∞` (units of `x`).
    pub kkt_residual: T,
    /// The objective `½ xᵀHx − zᵀx` at `x`.
    pub cost: T,
}

/// A box-QP problem of `M` variables: `min ½ xᵀHx − zᵀx`, `lo ≤ x ≤ hi`. `H` must be symmetric
/// positive semi-definite (a Gram matrix); only finiteness is checked.
#[derive(Clone, Debug)]
pub struct BoxQp<T: Real, const M: usize> {
    /// The Hessian `H`.
    pub h: SMatrix<T, M, M>,
    /// The linear term `z`.
    pub z: SVector<T, M>,
    /// Lower bounds.
    pub lo: SVector<T, M>,
    /// Upper bounds.
    pub hi: SVector<T, M>,
}

/// A symmetric `M × M` matrix as its columns, which are also its rows: `h[i][j] = H_ij`
/// (nalgebra's column-major storage of a symmetric matrix).
type Symmetric<T, const M: usize> = [[T; M]; M];

/// The entries of a column vector, in order.
fn entries<T: Real, const M: usize>(v: &SVector<T, M>) -> &[T; M] {
    &v.data.0[0]
}

/// `a·b`, summed in order.
fn dot<T: Real, const M: usize>(a: &[T; M], b: &[T; M]) -> T {
    let mut sum = T::zero();
    for (x, y) in a.iter().zip(b) {
        sum += *x * *y;
    }
    sum
}

/// `H·x` for a symmetric `H`, row by row. Out of line: the solver's one matrix product, so that
/// it is compiled once, not at each of its uses (flash on a board).
#[inline(never)]
fn product<T: Real, const M: usize>(h: &Symmetric<T, M>, x: &[T; M]) -> [T; M] {
    let mut out = [T::zero(); M];
    for (o, row) in out.iter_mut().zip(h) {
        *o = dot(row, x);
    }
    out
}

/// `x` clamped to `[lo, hi]` entry by entry; a NaN lands on `lo`.
#[inline(never)]
fn project<T: Real, const M: usize>(x: &mut [T; M], lo: &[T; M], hi: &[T; M]) {
    for ((xi, &l), &h) in x.iter_mut().zip(lo).zip(hi) {
        // `max`/`min` written out (no `fmaxf` calls) so that a NaN lands on a bound.
        *xi = if *xi > l { *xi } else { l };
        *xi = if *xi < h { *xi } else { h };
    }
}

/// `max_i |v_i|` (0 for an empty or all-NaN `v`).
fn amax<T: Real>(v: impl IntoIterator<Item = T>) -> T {
    v.into_iter().fold(T::zero(), |m, x| {
        let a = x.abs();
        if a > m { a } else { m }
    })
}

/// `‖x − P(x − D²g)‖∞`: the projected-gradient step at `x` with gradient `g`, scaled by
/// `d = diag(D)` (the KKT residual for `d = 1`).
#[inline(never)]
fn step_of<T: Real, const M: usize>(
    x: &[T; M],
    g: &[T; M],
    d: &[T; M],
    lo: &[T; M],
    hi: &[T; M],
) -> T {
    let mut probe: [T; M] = core::array::from_fn(|i| x[i] - g[i] * (d[i] * d[i]));
    project(&mut probe, lo, hi);
    amax(x.iter().zip(&probe).map(|(&a, &b)| a - b))
}

/// Solves `A x = r` by Cholesky, `A = L Lᵀ`, for the symmetric `m × m` matrix `A` in the
/// leading block of `l` (its lower triangle read, `L` written over it) and the leading `m`
/// entries of `r`, into the leading `m` entries of the answer (the rest are `r`'s); `None`
/// unless `A` is positive definite (or NaN).
///
/// The polish passes its free variables' system packed into the leading block, in their
/// order, so that it costs `m³/6` multiply-adds, not `M³/6`. Rows 0–11 are expanded at compile
/// time, each with its loop lengths known (no index arithmetic, no bounds checks, which a
/// Cortex-M4F pays for in every entry of a factorisation with run-time loop bounds), and the
/// factorisation stops after row `m`. Divides by each diagonal entry once and multiplies
/// after.
#[inline(never)]
fn cholesky_solve<T: Real, const M: usize>(
    l: &mut Symmetric<T, M>,
    r: &[T; M],
    m: usize,
) -> Option<[T; M]> {
    let m = m.min(M);
    let mut inverse = [T::zero(); M];
    // Rows 0–11 with their lengths known at compile time, so that the compiler expands their
    // loops (the control law's QP has 12 variables); any further rows in a loop.
    macro_rules! rows {
        ($($i:literal)*) => {
            $(
                if $i < m && !factor_row::<T, M, $i>(l, &mut inverse) {
                    return None;
                }
            )*
        };
    }
    rows!(0 1 2 3 4 5 6 7 8 9 10 11);
    for i in 12..m {
        if !factor_row_at(l, &mut inverse, i) {
            return None;
        }
    }
    let mut x = *r;
    for i in 0..m {
        let mut v = x[i];
        for k in 0..i {
            v -= l[i][k] * x[k];
        }
        x[i] = v * inverse[i];
    }
    for i in (0..m).rev() {
        let mut v = x[i];
        for k in i + 1..m {
            v -= l[k][i] * x[k];
        }
        x[i] = v * inverse[i];
    }
    Some(x)
}

/// Row `I` of the Cholesky factor, from the rows above (see [`factor_row_at`]).
#[inline(always)]
fn factor_row<T: Real, const M: usize, const I: usize>(
    l: &mut Symmetric<T, M>,
    inverse: &mut [T; M],
) -> bool {
    factor_row_at(l, inverse, I)
}

/// Row `i` of `L` over row `i` of `A`'s lower triangle in `l`, from the finished rows above,
/// and the reciprocal of its diagonal entry into `inverse[i]`; false unless the pivot is
/// positive (not positive definite, or NaN).
#[inline(always)]
fn factor_row_at<T: Real, const M: usize>(
    l: &mut Symmetric<T, M>,
    inverse: &mut [T; M],
    i: usize,
) -> bool {
    let (done, rest) = l.split_at_mut(i);
    let row = &mut rest[0];
    for (j, above) in done.iter().enumerate() {
        let mut sum = row[j];
        for k in 0..j {
            sum -= row[k] * above[k];
        }
        row[j] = sum * inverse[j];
    }
    let mut sum = row[i];
    for k in 0..i {
        sum -= row[k] * row[k];
    }
    if sum.partial_cmp(&T::zero()) != Some(core::cmp::Ordering::Greater) {
        return false;
    }
    row[i] = sum.fast_sqrt();
    inverse[i] = T::one() / row[i];
    true
}

/// Where the active-set polish holds a variable.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Bound {
    /// Free: solved for.
    Free,
    /// Fixed at its lower bound.
    Lo,
    /// Fixed at its upper bound.
    Hi,
}

/// What the accelerated phase found: its last iterate, the iterations taken, whether they
/// converged, and the point a polish finished the solve at, if one did.
type Found<T, const M: usize> = ([T; M], u32, bool, Option<[T; M]>);

/// The state of one FISTA iteration, with its products by `H`.
struct Fista<T, const M: usize> {
    x: [T; M],
    hx: [T; M],
    y: [T; M],
    hy: [T; M],
    t: T,
}

impl<T: Real, const M: usize> BoxQp<T, M> {
    /// The objective at `x`.
    pub fn cost(&self, x: &SVector<T, M>) -> T {
        self.cost_at(entries(x))
    }

    /// `‖x − P(x − ∇f(x))‖∞`.
    pub fn kkt_residual(&self, x: &SVector<T, M>) -> T {
        self.kkt_residual_at(entries(x))
    }

    /// [`BoxQp::kkt_residual`] of an array.
    fn kkt_residual_at(&self, x: &[T; M]) -> T {
        self.kkt_residual_with(x, &self.gradient(x))
    }

    /// [`BoxQp::cost`] of an array.
    fn cost_at(&self, x: &[T; M]) -> T {
        let hx = product(&self.h.data.0, x);
        T::lit(0.5) * dot(x, &hx) - dot(entries(&self.z), x)
    }

    /// [`BoxQp::kkt_residual`] at `x` with its gradient `g` already known.
    fn kkt_residual_with(&self, x: &[T; M], g: &[T; M]) -> T {
        step_of(x, g, &[T::one(); M], entries(&self.lo), entries(&self.hi))
    }

    /// `∇f(x) = Hx − z`.
    fn gradient(&self, x: &[T; M]) -> [T; M] {
        let mut g = product(&self.h.data.0, x);
        for (gi, &zi) in g.iter_mut().zip(entries(&self.z)) {
            *gi -= zi;
        }
        g
    }

    /// The scaled projected-gradient step at `x` (see [`step_of`]).
    fn scaled_step(&self, x: &[T; M], d: &[T; M]) -> T {
        step_of(
            x,
            &self.gradient(x),
            d,
            entries(&self.lo),
            entries(&self.hi),
        )
    }

    /// Whether `H`, `z` and the bounds are finite and the bounds do not cross; `H` and `z` by
    /// [`Real::all_finite`], no test and branch an entry.
    fn finite(&self) -> bool {
        T::all_finite(self.h.as_slice())
            && T::all_finite(self.z.as_slice())
            && self
                .lo
                .iter()
                .zip(self.hi.iter())
                .all(|(l, h)| l.is_finite() && h.is_finite() && l <= h)
    }

    /// Solves from `start` (a warm start; projected onto the box first).
    // Out of line: on a board one copy serves the law's step, the compensation and the
    // re-design (3 KB of flash less than inlined copies, its frame then under its callers').
    #[inline(never)]
    pub fn solve(&self, start: &[T; M], settings: &QpSettings<T>) -> QpSolution<T, M> {
        let x0 = self.projected_start(start);
        if !self.finite() {
            return QpSolution {
                x: x0,
                status: QpStatus::NonFiniteInput,
                iterations: 0,
                factorizations: 0,
                kkt_residual: T::zero(),
                cost: T::zero(),
            };
        }
        let d = self.jacobi_scaling();
        // The polishes' factorisations left, and their factor's storage.
        let mut budget = settings.max_factorizations;
        let mut factor = [[T::zero(); M]; M];
        let used = |budget: u32| settings.max_factorizations - budget;
        // The warm start first: from the last answer's active set the polish is often exact
        // already, and then neither the scaling nor any iteration is needed.
        if settings.polish {
            if let Some((p, g)) =
                self.polish_with_gradient(&x0, (&d, settings.tolerance), &mut budget, &mut factor)
            {
                let g = g.unwrap_or_else(|| self.gradient(&p));
                let (lo, hi) = (entries(&self.lo), entries(&self.hi));
                if step_of(&p, &g, &d, lo, hi) <= settings.tolerance {
                    return QpSolution {
                        x: p,
                        status: QpStatus::Converged,
                        iterations: 0,
                        factorizations: used(budget),
                        kkt_residual: self.kkt_residual_with(&p, &g),
                        cost: T::lit(0.5) * (dot(&p, &g) - dot(entries(&self.z), &p)),
                    };
                }
            }
        }
        let found = self.accelerated(&x0, &d, settings, &mut budget, &mut factor);
        let (best, best_cost, converged) =
            self.best_of(&x0, &d, settings, found, &mut budget, &mut factor);
        QpSolution {
            x: best,
            status: if converged {
                QpStatus::Converged
            } else {
                QpStatus::IterationCap
            },
            iterations: found.1,
            factorizations: used(budget),
            kkt_residual: self.kkt_residual_at(&best),
            cost: best_cost,
        }
    }

    /// `start` projected onto the box, or `lo` if `start` is not finite.
    #[inline(always)]
    fn projected_start(&self, start: &[T; M]) -> [T; M] {
        let (lo, hi) = (entries(&self.lo), entries(&self.hi));
        let mut x0 = if start.iter().all(|v| v.is_finite()) {
            *start
        } else {
            *lo
        };
        project(&mut x0, lo, hi);
        x0
    }

    /// The Jacobi scaling `D = diag(H)^{-½}` (1 where `H_ii ≤ 0`), so that `D H D` has a unit
    /// diagonal.
    #[inline(always)]
    fn jacobi_scaling(&self) -> [T; M] {
        let h = &self.h.data.0;
        core::array::from_fn(|i| {
            if h[i][i] > T::zero() {
                T::one() / h[i][i].fast_sqrt()
            } else {
                T::one()
            }
        })
    }

    /// The best point of a solve after its accelerated phase (`found`: the last iterate, the
    /// iterations, whether they converged, the point a polish finished the solve at): that
    /// point if there is one, else the iterate in the box or its polish if no worse; the start
    /// `x0` if the best is worse than it or not finite. Returns the point, its cost and
    /// whether the solve converged.
    #[inline(always)]
    fn best_of(
        &self,
        x0: &[T; M],
        d: &[T; M],
        settings: &QpSettings<T>,
        (x, _, mut converged, polished): Found<T, M>,
        budget: &mut u32,
        factor: &mut Symmetric<T, M>,
    ) -> ([T; M], T, bool) {
        let (lo, hi) = (entries(&self.lo), entries(&self.hi));
        let (mut best, mut best_cost) = match polished {
            Some(p) => (p, self.cost_at(&p)),
            None => {
                let mut best = x;
                project(&mut best, lo, hi);
                let mut best_cost = self.cost_at(&best);
                if settings.polish {
                    let tolerance = settings.tolerance;
                    if let Some((p, _)) =
                        self.polish_with_gradient(&best, (d, tolerance), budget, factor)
                    {
                        let cost = self.cost_at(&p);
                        if cost <= best_cost {
                            converged = converged || self.scaled_step(&p, d) <= tolerance;
                            (best, best_cost) = (p, cost);
                        }
                    }
                }
                (best, best_cost)
            }
        };
        if !best.iter().all(|v| v.is_finite()) || best_cost > self.cost_at(x0) {
            best = *x0;
            best_cost = self.cost_at(&best);
            converged = self.scaled_step(&best, d) <= settings.tolerance;
        }
        (best, best_cost, converged)
    }

    /// FISTA with gradient restart on the Jacobi-scaled problem from `x0`, trying the polish
    /// every [`POLISH_EVERY`] iterations: the last iterate, the iterations taken, whether they
    /// converged, and the polished point if a polish finished the solve. Out of line: a
    /// warm-started step rarely needs it.
    ///
    /// The iterations run in the unscaled variables with the scaling as a preconditioner:
    /// `x ← P(y − D²∇f(y)/L)` with `L = max_i Σ_j |d_i H_ij d_j|` (Gershgorin's bound on the
    /// scaled Hessian), the momentum restarted when `Σ (y − x⁺)(x⁺ − x)/d²` is positive; this
    /// is FISTA on the scaled problem `y = D⁻¹x` step for step, without forming it.
    #[inline(never)]
    fn accelerated(
        &self,
        x0: &[T; M],
        d: &[T; M],
        settings: &QpSettings<T>,
        budget: &mut u32,
        factor: &mut Symmetric<T, M>,
    ) -> Found<T, M> {
        let (h, z) = (&self.h.data.0, entries(&self.z));
        let (lo, hi) = (entries(&self.lo), entries(&self.hi));
        let lipschitz = amax(h.iter().zip(d).map(|(row, &di)| {
            di * row
                .iter()
                .zip(d)
                .fold(T::zero(), |s, (v, &dj)| s + v.abs() * dj)
        }));
        let step = if lipschitz > T::zero() {
            T::one() / lipschitz
        } else {
            T::one()
        };
        let d2: [T; M] = core::array::from_fn(|i| d[i] * d[i]);
        // One product with H per iteration: H·y follows from H·x and H·next by linearity.
        let hx = product(h, x0);
        let mut s = Fista {
            x: *x0,
            hx,
            y: *x0,
            hy: hx,
            t: T::one(),
        };
        let mut iterations = 0;
        while iterations < settings.max_iterations {
            // Stop on the scaled projected-gradient step at x.
            let g: [T; M] = core::array::from_fn(|i| s.hx[i] - z[i]);
            if step_of(&s.x, &g, d, lo, hi) <= settings.tolerance {
                return (s.x, iterations, true, None);
            }
            // Once the iterates have settled on an active set, the polish finishes exactly.
            if settings.polish && *budget > 0 && iterations > 0 && iterations % POLISH_EVERY == 0 {
                if let Some((p, _)) =
                    self.polish_with_gradient(&s.x, (d, settings.tolerance), budget, factor)
                {
                    if self.scaled_step(&p, d) <= settings.tolerance
                        && self.cost_at(&p) <= self.cost_at(&s.x)
                    {
                        return (s.x, iterations, true, Some(p));
                    }
                }
            }
            iterations += 1;
            let mut next: [T; M] =
                core::array::from_fn(|i| s.y[i] - (s.hy[i] - z[i]) * (step * d2[i]));
            project(&mut next, lo, hi);
            s.advance(next, product(h, &next), &d2);
        }
        (s.x, iterations, false, None)
    }

    /// Primal active-set iterations from `x`, one factorisation (into `factor`) each out of
    /// `budget`: returns a feasible point whose free variables solve their Newton system
    /// exactly, with its gradient if the iterations computed it (so that a caller need not),
    /// or `None` if a free-set system is singular or the budget runs out first.
    fn polish_with_gradient(
        &self,
        x: &[T; M],
        (d, tolerance): (&[T; M], T),
        budget: &mut u32,
        factor: &mut Symmetric<T, M>,
    ) -> Option<([T; M], Option<[T; M]>)> {
        let (lo, hi) = (entries(&self.lo), entries(&self.hi));
        let g = self.gradient(x);
        let mut at = self.active_set(x, &g);
        let wrong_sign = polish_tiny::<T>() * (T::one() + amax(entries(&self.z).iter().copied()));
        // The last feasible point and its gradient.
        let (mut current, mut current_gradient) = (*x, g);
        for pass in 0..M + 2 {
            let sol = self.newton_point(&at, budget, factor)?;
            let excess: [Option<T>; M] = core::array::from_fn(|i| {
                let e = if lo[i] - sol[i] > sol[i] - hi[i] {
                    lo[i] - sol[i]
                } else {
                    sol[i] - hi[i]
                };
                (at[i] == Bound::Free && e > T::zero()).then_some(e)
            });
            let g = self.gradient(&sol);
            if excess.iter().all(Option::is_none) {
                (current, current_gradient) = (sol, g);
            }
            let wrong = wrong_multipliers(&at, &g, d, tolerance, wrong_sign);
            if !pivot(pass, &mut at, &excess, &wrong, |i| sol[i] < lo[i]) {
                break;
            }
        }
        let polished = current;
        project(&mut current, lo, hi);
        // The projection leaves `polished` alone unless the iterations ended outside the box.
        let gradient = (current == polished).then_some(current_gradient);
        Some((current, gradient))
    }

    /// Which variables sit at a bound, from `x` and the sign of the gradient `g` there.
    #[inline(always)]
    fn active_set(&self, x: &[T; M], g: &[T; M]) -> [Bound; M] {
        let (lo, hi) = (entries(&self.lo), entries(&self.hi));
        let tiny = polish_tiny::<T>();
        let mut at = [Bound::Free; M];
        for i in 0..M {
            let span = hi[i] - lo[i];
            let span = if span > T::one() { span } else { T::one() };
            if x[i] - lo[i] <= tiny * span && g[i] >= T::zero() {
                at[i] = Bound::Lo;
            } else if hi[i] - x[i] <= tiny * span && g[i] <= T::zero() {
                at[i] = Bound::Hi;
            }
        }
        at
    }

    /// The point whose fixed variables sit at their bounds (`at`) and whose free ones solve
    /// their Newton system `H_FF x_F = z_F − H_FB x_B`, by one factorisation into `factor`
    /// out of `budget`; `None` if the budget is spent, the system is not positive definite or
    /// the point is not finite. The free variables' system is packed, in their order, into
    /// the leading block.
    #[inline(always)]
    fn newton_point(
        &self,
        at: &[Bound; M],
        budget: &mut u32,
        factor: &mut Symmetric<T, M>,
    ) -> Option<[T; M]> {
        let (h, z) = (&self.h.data.0, entries(&self.z));
        let (lo, hi) = (entries(&self.lo), entries(&self.hi));
        let mut bounds = [T::zero(); M];
        let (mut free, mut m) = ([0; M], 0);
        for (i, &a) in at.iter().enumerate() {
            match a {
                Bound::Lo => bounds[i] = lo[i],
                Bound::Hi => bounds[i] = hi[i],
                Bound::Free => {
                    free[m] = i;
                    m += 1;
                }
            }
        }
        let mut r = [T::zero(); M];
        for (row, &i) in free[..m].iter().enumerate() {
            for (c, &j) in free[..=row].iter().enumerate() {
                factor[row][c] = h[i][j];
            }
            // The free entries of `bounds` are 0.
            r[row] = z[i] - dot(&h[i], &bounds);
        }
        *budget = budget.checked_sub(1)?;
        let packed = cholesky_solve(factor, &r, m)?;
        let mut sol = bounds;
        for (&i, &v) in free[..m].iter().zip(&packed) {
            sol[i] = v;
        }
        sol.iter().all(|v| v.is_finite()).then_some(sol)
    }
}

/// The polish's round-off scale: 64 machine epsilons.
#[inline(always)]
fn polish_tiny<T: Real>() -> T {
    T::default_epsilon() * T::lit(64.0)
}

/// The fixed variables' wrong multipliers at a polish's point of gradient `g` (at `lo` the
/// gradient must be ≥ 0, at `hi` ≤ 0): each violation, where it is beyond round-off
/// (`wrong_sign`) or large enough in the scaled step (scaling `d`) for the solve's test
/// (`tolerance`); `None` for the free variables and the right ones.
#[inline(always)]
fn wrong_multipliers<T: Real, const M: usize>(
    at: &[Bound; M],
    g: &[T; M],
    d: &[T; M],
    tolerance: T,
    wrong_sign: T,
) -> [Option<T>; M] {
    core::array::from_fn(|i| {
        let violation = match at[i] {
            Bound::Lo => -g[i],
            Bound::Hi => g[i],
            Bound::Free => return None,
        };
        let absolute = violation - wrong_sign;
        let scaled = violation * (d[i] * d[i]) - tolerance * T::lit(0.5);
        (absolute > T::zero() || scaled > T::zero()).then_some(violation)
    })
}

/// Changes the active set `at` after polish pass `pass`, from the free variables outside the
/// box (`excess`, and `below(i)`: whether variable `i` passed its lower bound) and the wrong
/// multipliers: for the first [`BLOCK_PIVOTS`] passes every one at once (Júdice and Pires'
/// block principal pivoting), then one at a time, the free variable that leaves the box
/// furthest first, else the most wrong multiplier. Returns whether anything changed (if not,
/// the polish is done).
#[inline(always)]
fn pivot<T: Real, const M: usize>(
    pass: usize,
    at: &mut [Bound; M],
    excess: &[Option<T>; M],
    wrong: &[Option<T>; M],
    below: impl Fn(usize) -> bool,
) -> bool {
    // A free variable outside the box is fixed at the bound it passed.
    let passed = |i: usize| if below(i) { Bound::Lo } else { Bound::Hi };
    if pass < BLOCK_PIVOTS {
        let mut changed = false;
        for i in 0..M {
            if excess[i].is_some() {
                at[i] = passed(i);
                changed = true;
            } else if wrong[i].is_some() {
                at[i] = Bound::Free;
                changed = true;
            }
        }
        return changed;
    }
    if let Some(i) = worst(excess) {
        at[i] = passed(i);
    } else if let Some(i) = worst(wrong) {
        at[i] = Bound::Free;
    } else {
        return false;
    }
    true
}

impl<T: Real, const M: usize> Fista<T, M> {
    /// Moves to the projected step `next` (with `H·next`): a gradient restart if the momentum
    /// points uphill in the scaled variables (`d2` the scaling's squares), else Nesterov's
    /// extrapolation.
    #[inline(never)]
    fn advance(&mut self, next: [T; M], hnext: [T; M], d2: &[T; M]) {
        let uphill = (0..M).fold(T::zero(), |s, i| {
            s + (self.y[i] - next[i]) * (next[i] - self.x[i]) / d2[i]
        });
        if uphill > T::zero() {
            self.t = T::one();
            (self.y, self.hy) = (next, hnext);
        } else {
            let t_next =
                (T::one() + (T::one() + T::lit(4.0) * self.t * self.t).fast_sqrt()) * T::lit(0.5);
            let beta = (self.t - T::one()) / t_next;
            for i in 0..M {
                self.y[i] = next[i] + (next[i] - self.x[i]) * beta;
                self.hy[i] = hnext[i] + (hnext[i] - self.hx[i]) * beta;
            }
            self.t = t_next;
        }
        (self.x, self.hx) = (next, hnext);
    }
}

/// The index of the largest of the `Some` entries, or `None` if there are none; the first of
/// equals.
fn worst<T: Real, const M: usize>(measure: &[Option<T>; M]) -> Option<usize> {
    let mut best: Option<(usize, T)> = None;
    for (i, v) in measure.iter().enumerate() {
        if let Some(v) = *v {
            if best.is_none_or(|(_, b)| v > b) {
                best = Some((i, v));
            }
        }
    }
    best.map(|(i, _)| i)
}
