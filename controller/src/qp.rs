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
//!    then free or fix variables whose multiplier or bound is violated, at most `M + 2` times;
//!    the polished point is kept only if it is feasible and no worse. This makes the answer
//!    exact to round-off whenever the active set was identified.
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
    /// Tolerance on the scaled projected-gradient step, in the units of `x`. Default `1e-12`
    /// for `f64`, `1e-6` for `f32` (see [`QpSettings::for_precision`]).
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

fn project<T: Real, const M: usize>(x: &mut SVector<T, M>, lo: &SVector<T, M>, hi: &SVector<T, M>) {
    for ((xi, &l), &h) in x.iter_mut().zip(lo.iter()).zip(hi.iter()) {
        // `max`/`min` written out so that a NaN lands on a bound.
        *xi = if *xi > l { *xi } else { l };
        *xi = if *xi < h { *xi } else { h };
    }
}

/// `‖x − P(x − D²g)‖∞`: the projected-gradient step at `x` with gradient `g`, scaled by `D`.
fn step_of<T: Real, const M: usize>(
    x: &SVector<T, M>,
    g: &SVector<T, M>,
    d: &SVector<T, M>,
    lo: &SVector<T, M>,
    hi: &SVector<T, M>,
) -> T {
    let mut probe = x - g.component_mul(&d.component_mul(d));
    project(&mut probe, lo, hi);
    (x - probe).amax()
}

/// Solves `H_FF x = r` for the indices `free` of `h` by Cholesky (`r` packed in the order of
/// `free`); `None` unless `H_FF` is positive definite. The answer is packed likewise.
fn cholesky_solve<T: Real, const M: usize>(
    h: &SMatrix<T, M, M>,
    free: &[usize],
    r: &[T; M],
) -> Option<[T; M]> {
    let n = free.len().min(M);
    // H_FF gathered once (lower triangle), then factorised in place.
    let mut l = [[T::zero(); M]; M];
    for (i, &fi) in free[..n].iter().enumerate() {
        for (j, &fj) in free[..=i].iter().enumerate() {
            l[i][j] = h[(fi, fj)];
        }
    }
    // Row by row, each entry from the finished rows above (the sums run in order of k, over
    // slices, so without bounds checks).
    for i in 0..n {
        let (done, rest) = l.split_at_mut(i);
        let row = &mut rest[0];
        for j in 0..=i {
            let above = if j < i { &done[j] } else { &*row };
            let mut sum = row[j];
            for (a, b) in row[..j].iter().zip(&above[..j]) {
                sum -= *a * *b;
            }
            if i == j {
                // Not positive definite, or NaN.
                if sum.partial_cmp(&T::zero()) != Some(core::cmp::Ordering::Greater) {
                    return None;
                }
                row[i] = sum.fast_sqrt();
            } else {
                row[j] = sum / above[j];
            }
        }
    }
    let mut x = *r;
    for i in 0..n {
        let (solved, rest) = x.split_at_mut(i);
        let mut v = rest[0];
        for (a, b) in l[i][..i].iter().zip(solved.iter()) {
            v -= *a * *b;
        }
        rest[0] = v / l[i][i];
    }
    for i in (0..n).rev() {
        let (head, solved) = x.split_at_mut(i + 1);
        let mut v = head[i];
        for (row, b) in l[i + 1..n].iter().zip(solved.iter()) {
            v -= row[i] * *b;
        }
        head[i] = v / l[i][i];
    }
    Some(x)
}

impl<T: Real, const M: usize> BoxQp<T, M> {
    /// The objective at `x`.
    pub fn cost(&self, x: &SVector<T, M>) -> T {
        let mut hx = SVector::<T, M>::zeros();
        self.h.mul_to(x, &mut hx);
        T::lit(0.5) * x.dot(&hx) - self.z.dot(x)
    }

    /// `‖x − P(x − ∇f(x))‖∞`.
    pub fn kkt_residual(&self, x: &SVector<T, M>) -> T {
        self.kkt_residual_with(x, &self.gradient(x))
    }

    /// [`BoxQp::kkt_residual`] at `x` with its gradient `g` already known.
    fn kkt_residual_with(&self, x: &SVector<T, M>, g: &SVector<T, M>) -> T {
        step_of(x, g, &SVector::repeat(T::one()), &self.lo, &self.hi)
    }

    /// Whether `H`, `z` and the bounds are finite and the bounds do not cross. `v·0` is 0 for
    /// a finite `v` and NaN otherwise, so a sum of them is 0 exactly when every entry is
    /// finite: one multiply-add an entry, no branch (on a Cortex-M4F a branch an entry cost
    /// 2,500 instructions a step).
    fn finite(&self) -> bool {
        let zero = T::zero();
        let mut sum = zero;
        for &v in self.h.as_slice() {
            sum += v * zero;
        }
        for &v in self.z.as_slice() {
            sum += v * zero;
        }
        sum == zero
            && self
                .lo
                .iter()
                .zip(self.hi.iter())
                .all(|(l, h)| l.is_finite() && h.is_finite() && l <= h)
    }

    /// Solves from `start` (a warm start; projected onto the box first).
    pub fn solve(&self, start: &[T; M], settings: &QpSettings<T>) -> QpSolution<T, M> {
        let mut x0 = SVector::<T, M>::from_column_slice(start);
        if !x0.iter().all(|v| v.is_finite()) {
            x0 = self.lo;
        }
        project(&mut x0, &self.lo, &self.hi);
        if !self.finite() {
            return QpSolution {
                x: x0.into(),
                status: QpStatus::NonFiniteInput,
                iterations: 0,
                factorizations: 0,
                kkt_residual: T::zero(),
                cost: T::zero(),
            };
        }

        // Jacobi scaling: H' = D H D with unit diagonal where H_ii > 0.
        let d = SVector::<T, M>::from_fn(|i, _| {
            let hii = self.h[(i, i)];
            if hii > T::zero() {
                T::one() / hii.fast_sqrt()
            } else {
                T::one()
            }
        });
        // The polish's factorisations left.
        let mut budget = settings.max_factorizations;
        // The warm start first: from the last answer's active set the polish is often exact
        // already, and then neither the scaling nor any iteration is needed.
        if settings.polish {
            if let Some((p, g)) = self.polish_with_gradient(&x0, &mut budget) {
                let g = g.unwrap_or_else(|| self.gradient(&p));
                if step_of(&p, &g, &d, &self.lo, &self.hi) <= settings.tolerance {
                    return QpSolution {
                        x: p.into(),
                        status: QpStatus::Converged,
                        iterations: 0,
                        factorizations: settings.max_factorizations - budget,
                        kkt_residual: self.kkt_residual_with(&p, &g),
                        cost: T::lit(0.5) * (p.dot(&g) - self.z.dot(&p)),
                    };
                }
            }
        }
        let hs = SMatrix::<T, M, M>::from_fn(|i, j| d[i] * self.h[(i, j)] * d[j]);
        let zs = self.z.component_mul(&d);
        let lo = self.lo.component_div(&d);
        let hi = self.hi.component_div(&d);
        let mut lipschitz = T::zero();
        for row in hs.row_iter() {
            let sum = row.iter().fold(T::zero(), |acc, v| acc + v.abs());
            lipschitz = if sum > lipschitz { sum } else { lipschitz };
        }
        let step = if lipschitz > T::zero() {
            T::one() / lipschitz
        } else {
            T::one()
        };

        // One product with H per iteration: H·y follows from H·x and H·next by linearity.
        let mut x = x0.component_div(&d);
        let mut hx = SVector::<T, M>::zeros();
        hs.mul_to(&x, &mut hx);
        let (mut y, mut hy) = (x, hx);
        let mut hnext = SVector::<T, M>::zeros();
        let mut t = T::one();
        let mut iterations = 0;
        let mut converged = false;
        let mut polished = None;
        while iterations < settings.max_iterations {
            // Stop on the projected-gradient step at x.
            let mut probe = x - (hx - zs);
            project(&mut probe, &lo, &hi);
            if (x - probe).component_mul(&d).amax() <= settings.tolerance {
                converged = true;
                break;
            }
            // Once the iterates have settled on an active set, the polish finishes exactly.
            if settings.polish && budget > 0 && iterations > 0 && iterations % POLISH_EVERY == 0 {
                let at = x.component_mul(&d);
                if let Some(p) = self.polish(&at, &mut budget) {
                    if self.scaled_step(&p, &d) <= settings.tolerance
                        && self.cost(&p) <= self.cost(&at)
                    {
                        polished = Some(p);
                        converged = true;
                        break;
                    }
                }
            }
            iterations += 1;
            let mut next = y - (hy - zs) * step;
            project(&mut next, &lo, &hi);
            hs.mul_to(&next, &mut hnext);
            if (y - next).dot(&(next - x)) > T::zero() {
                // Gradient restart: momentum points uphill.
                t = T::one();
                (y, hy) = (next, hnext);
            } else {
                let t_next =
                    (T::one() + (T::one() + T::lit(4.0) * t * t).fast_sqrt()) * T::lit(0.5);
                let beta = (t - T::one()) / t_next;
                y = next + (next - x) * beta;
                hy = hnext + (hnext - hx) * beta;
                t = t_next;
            }
            (x, hx) = (next, hnext);
        }
        let (mut best, mut best_cost) = match polished {
            Some(p) => (p, self.cost(&p)),
            None => {
                let mut best = x.component_mul(&d);
                project(&mut best, &self.lo, &self.hi);
                let mut best_cost = self.cost(&best);
                if settings.polish {
                    if let Some(p) = self.polish(&best, &mut budget) {
                        let cost = self.cost(&p);
                        if cost <= best_cost {
                            converged = converged || self.scaled_step(&p, &d) <= settings.tolerance;
                            (best, best_cost) = (p, cost);
                        }
                    }
                }
                (best, best_cost)
            }
        };
        if !best.iter().all(|v| v.is_finite()) || best_cost > self.cost(&x0) {
            best = x0;
            best_cost = self.cost(&best);
            converged = self.scaled_step(&best, &d) <= settings.tolerance;
        }
        QpSolution {
            x: best.into(),
            status: if converged {
                QpStatus::Converged
            } else {
                QpStatus::IterationCap
            },
            iterations,
            factorizations: settings.max_factorizations - budget,
            kkt_residual: self.kkt_residual(&best),
            cost: best_cost,
        }
    }

    fn scaled_step(&self, x: &SVector<T, M>, d: &SVector<T, M>) -> T {
        step_of(x, &self.gradient(x), d, &self.lo, &self.hi)
    }

    /// `∇f(x) = Hx − z`.
    fn gradient(&self, x: &SVector<T, M>) -> SVector<T, M> {
        let mut g = SVector::<T, M>::zeros();
        self.h.mul_to(x, &mut g);
        g -= &self.z;
        g
    }

    /// [`BoxQp::polish_with_gradient`] without the gradient.
    fn polish(&self, x: &SVector<T, M>, budget: &mut u32) -> Option<SVector<T, M>> {
        self.polish_with_gradient(x, budget).map(|(p, _)| p)
    }

    /// Primal active-set iterations from `x`, one factorisation each out of `budget`: returns
    /// a feasible point whose free variables solve their Newton system exactly, with its
    /// gradient if the iterations computed it (so that a caller need not), or `None` if a
    /// free-set system is singular or the budget runs out first.
    fn polish_with_gradient(
        &self,
        x: &SVector<T, M>,
        budget: &mut u32,
    ) -> Option<(SVector<T, M>, Option<SVector<T, M>>)> {
        let mut g = SVector::<T, M>::zeros();
        self.h.mul_to(x, &mut g);
        g -= &self.z;
        // Which variables sit at a bound, from x and the sign of the gradient.
        let tiny = T::default_epsilon() * T::lit(64.0);
        let mut at: [Option<T>; M] = [None; M];
        for i in 0..M {
            let span = (self.hi[i] - self.lo[i]).max(T::one());
            if x[i] - self.lo[i] <= tiny * span && g[i] >= T::zero() {
                at[i] = Some(self.lo[i]);
            } else if self.hi[i] - x[i] <= tiny * span && g[i] <= T::zero() {
                at[i] = Some(self.hi[i]);
            }
        }
        let mut current = *x;
        for _ in 0..M + 2 {
            // The free variables' Newton system H_FF x_F = z_F − H_FB x_B, by Cholesky on the
            // free set only.
            let mut free = [0usize; M];
            let mut n = 0;
            let mut sol = SVector::<T, M>::zeros();
            for i in 0..M {
                match at[i] {
                    Some(v) => sol[i] = v,
                    None => {
                        free[n] = i;
                        n += 1;
                    }
                }
            }
            // The fixed variables, in order, with their values.
            let mut fixed = [(0usize, T::zero()); M];
            let mut nf = 0;
            for (j, b) in at.iter().enumerate() {
                if let Some(b) = b {
                    fixed[nf] = (j, *b);
                    nf += 1;
                }
            }
            let mut r = [T::zero(); M];
            for (ra, &i) in r.iter_mut().zip(&free[..n]) {
                let mut v = self.z[i];
                for &(j, b) in &fixed[..nf] {
                    v -= self.h[(i, j)] * b;
                }
                *ra = v;
            }
            *budget = budget.checked_sub(1)?;
            let x = cholesky_solve(&self.h, &free[..n], &r)?;
            for (&i, &v) in free[..n].iter().zip(&x) {
                sol[i] = v;
            }
            if !sol.iter().all(|v| v.is_finite()) {
                return None;
            }
            // Fix the free variable that leaves the box furthest; else free a wrong multiplier.
            let mut worst: Option<(usize, T)> = None;
            for i in 0..M {
                if at[i].is_none() {
                    let excess = (self.lo[i] - sol[i]).max(sol[i] - self.hi[i]);
                    if excess > T::zero() && worst.is_none_or(|(_, e)| excess > e) {
                        worst = Some((i, excess));
                    }
                }
            }
            if let Some((i, _)) = worst {
                at[i] = Some(if sol[i] < self.lo[i] {
                    self.lo[i]
                } else {
                    self.hi[i]
                });
                continue;
            }
            current = sol;
            self.h.mul_to(&current, &mut g);
            g -= &self.z;
            let mut wrong: Option<(usize, T)> = None;
            for i in 0..M {
                if let Some(v) = at[i] {
                    // At lo the gradient must be ≥ 0, at hi ≤ 0.
                    let violation = if v == self.lo[i] { -g[i] } else { g[i] };
                    if violation > tiny * (T::one() + self.z.amax())
                        && wrong.is_none_or(|(_, w)| violation > w)
                    {
                        wrong = Some((i, violation));
                    }
                }
            }
            match wrong {
                Some((i, _)) => at[i] = None,
                None => break,
            }
        }
        let polished = current;
        project(&mut current, &self.lo, &self.hi);
        // `g` is the gradient at `polished`, which the projection leaves alone unless the
        // iterations ended outside the box.
        let gradient = (current == polished).then_some(g);
        Some((current, gradient))
    }
}
