//! A frame's fit: the coefficients whose shape best explains the frame's valid sensors,
//! `min Σ (y − h(c))²/σ² + λ|c − c⁻|²` by Gauss–Newton from the prediction `c⁻`, with
//! `h` the sensors' view of the shape ([`super::shape`]) and `λ` ([`EstimatorSettings::prior`]
//! times the data's mean weight) holding the shapes the frame does not see. Its answer is the
//! coefficients and their variances (the diagonal of the inverse normal matrix), which the
//! tracks weigh the fit by; it is computed one observation of the frame at a time ([`Fit`]),
//! so that a board spreads it over control periods.
//!
//! A marker's position is the sum over the elements before it of `Δs ν1_j a_j`, so its
//! Jacobian row is a running sum over the same elements of
//! `Δs (∂ν1_j/∂c_i a_j + ν1_j ∂θ_j/∂c_i b_j)`: one pass along the arm gives every marker's row,
//! the markers taken in the order of their elements. Strain sensors are linear in `c`.

use super::basis::Basis;
use super::shape::{self, at, mean_over};
use super::{BASIS, EstimatorSettings, MAX_SENSORS, Reading, SensorKind, Sensors};
use crate::Real;
use crate::math::{DIM, Rotation};
use crate::model::{Model, strain};

/// Where a sensor sits on the controller's grid, found once at set-up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Place<T> {
    /// A marker's element, and the fraction of it before the marker.
    pub element: usize,
    /// See [`Place::element`].
    pub fraction: T,
    /// The angle at the marker, or at a strain sensor's end ([`shape::angle_weights`]).
    pub angle: [(usize, T); 2],
    /// The angle at a strain sensor's start.
    pub start: [(usize, T); 2],
}

impl<T: Real> Place<T> {
    /// Nowhere (a placeholder).
    pub const NONE: Self = Self {
        element: 0,
        fraction: T::ZERO,
        angle: [(0, T::ZERO); 2],
        start: [(0, T::ZERO); 2],
    };

    /// Where sensor `k` of `sensors` sits on `model`'s grid.
    pub fn of<const N: usize>(model: &Model<T, N>, sensors: &Sensors<T>, k: usize) -> Self {
        let (a, b) = shape::span(sensors, k);
        let s = sensors.places[k];
        let (element, fraction) = shape::locate(model, s);
        Self {
            element,
            fraction,
            angle: shape::angle_weights(model, b),
            start: if a > T::zero() {
                shape::angle_weights(model, a)
            } else {
                [(0, T::zero()); 2]
            },
        }
    }
}

/// One frame as the fit sees it: the controller's grid, the shapes, the sensors and where
/// they sit, the reading, which of its sensors are valid (bit `k` for sensor `k`), and the
/// estimator's settings.
pub struct Frame<'a, T: Real, const N: usize> {
    /// The controller's model of the arm.
    pub model: &'a Model<T, N>,
    /// The shapes the strains are a combination of.
    pub basis: &'a Basis<T, N>,
    /// The sensors.
    pub sensors: &'a Sensors<T>,
    /// Where each sensor sits on the grid.
    pub places: &'a [Place<T>; MAX_SENSORS],
    /// The frame's values.
    pub reading: &'a Reading<T>,
    /// The sensors used, as a mask.
    pub valid: u32,
    /// The estimator's settings.
    pub settings: &'a EstimatorSettings<T>,
}

/// The normal equations of a fit, `A` (its lower triangle and mirror) and `g`, and the data
/// term of the cost, `Σ w e²`.
#[derive(Clone, Copy, Debug)]
pub(super) struct Normal<T> {
    pub(super) a: [[T; BASIS]; BASIS],
    pub(super) g: [T; BASIS],
    pub(super) cost: T,
    count: usize,
}

impl<T: Real> Normal<T> {
    const ZERO: Self = Self {
        a: [[T::ZERO; BASIS]; BASIS],
        g: [T::ZERO; BASIS],
        cost: T::ZERO,
        count: 0,
    };

    /// Empties the equations of `count` coefficients in place: the first `count` rows and
    /// the terms of `g` (the rest is never read).
    pub(super) fn reset(&mut self, count: usize) {
        for row in self.a.iter_mut().take(count) {
            row[..count].fill(T::zero());
        }
        self.g[..count].fill(T::zero());
        self.cost = T::zero();
        self.count = count;
    }

    /// Adds a measurement of Jacobian row `row`, residual `e` (measured − predicted) and
    /// weight `w`.
    fn add(&mut self, row: &[T; BASIS], e: T, w: T) {
        self.cost += w * e * e;
        let rows = self.a.iter_mut().zip(&mut self.g).zip(row);
        for (i, ((a, g), &r)) in rows.enumerate().take(self.count) {
            let wr = w * r;
            *g += wr * e;
            for (a, &rk) in a[..=i].iter_mut().zip(&row[..=i]) {
                *a += wr * rk;
            }
        }
    }
}

/// Halvings of a Gauss–Newton step before the fit stops where it is.
const HALVINGS: u32 = 4;

/// The fit ends where a step would lower the cost by less than this fraction of it (single
/// precision's round-off, 6e-8, times about 17).
const CONVERGED: f64 = 1e-6;

/// What a fit's coefficients and their variances are, when it ends.
pub type Fitted<T> = Option<([T; BASIS], [T; BASIS])>;

/// Where a fit stands after [`Fit::advance`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Progress<T> {
    /// More observations are needed.
    Working,
    /// The fit ended: its coefficients and variances, or `None` if a normal matrix was not
    /// positive definite or the answer not finite.
    Done(Fitted<T>),
}

/// The fit of a frame's valid sensors (see the module) from a prediction, as an anytime
/// computation of one observation of the frame ([`observe`]) a call: Gauss–Newton steps, each
/// halved until the cost falls, up to [`EstimatorSettings::iterations`]; the variances are
/// the diagonal of the inverse normal matrix at the answer. It does what one loop over the
/// same steps would, in the same order, so that spreading it over control periods changes
/// when its answer is used, never the answer. It works in place (a board's period has no
/// time for copies of its normal equations): two sets of them, the one at `c` and a spare
/// for a trial's or a Cholesky factor.
#[derive(Clone, Copy, Debug)]
pub struct Fit<T> {
    /// The prediction `c⁻`, where the fit starts and what its prior holds.
    prediction: [T; BASIS],
    /// The coefficients so far.
    c: [T; BASIS],
    /// The normal equations at `c` (once observed), `normals[at]`, and the spare.
    normals: [Normal<T>; 2],
    at: usize,
    /// The Gauss–Newton step from `c`, and the fraction of it to try next.
    step: [T; BASIS],
    fraction: T,
    /// Steps taken, and halvings of the one being tried.
    iterations: u32,
    halvings: u32,
    /// Whether `normals[at]` holds the observation of `c`.
    observed: bool,
}

impl<T: Real> Fit<T> {
    /// A placeholder, all zero (for static storage).
    pub const NONE: Self = Self {
        prediction: [T::ZERO; BASIS],
        c: [T::ZERO; BASIS],
        normals: [Normal::ZERO; 2],
        at: 0,
        step: [T::ZERO; BASIS],
        fraction: T::ZERO,
        iterations: 0,
        halvings: 0,
        observed: false,
    };

    /// Starts a fit from `prediction`, not yet observed, in place of any before.
    pub fn restart(&mut self, prediction: [T; BASIS]) {
        self.prediction = prediction;
        self.c = prediction;
        self.step = [T::zero(); BASIS];
        self.fraction = T::one();
        self.iterations = 0;
        self.halvings = 0;
        self.observed = false;
    }

    /// One observation of `frame`: at the prediction first, then at each trial step; a
    /// Cholesky solve for the next step, or the variances at the end, in the same call.
    pub fn advance<const N: usize>(&mut self, frame: &Frame<'_, T, N>) -> Progress<T> {
        if !self.observed {
            let c = self.c;
            self.observe_spare(frame, &c);
            self.at = 1 - self.at;
            self.observed = true;
            return self.next_step(frame);
        }
        let trial: [T; BASIS] = core::array::from_fn(|i| self.c[i] + self.fraction * self.step[i]);
        self.observe_spare(frame, &trial);
        if self.normals[1 - self.at].cost <= self.normals[self.at].cost {
            (self.c, self.at) = (trial, 1 - self.at);
            self.iterations += 1;
            return self.next_step(frame);
        }
        self.fraction *= T::lit(0.5);
        self.halvings += 1;
        if self.halvings == HALVINGS {
            self.finish(frame.basis.count)
        } else {
            Progress::Working
        }
    }

    /// The normal equations of `frame` at `c` into the spare, with the prior `λ|c − c⁻|²`
    /// (`λ` the settings' prior times the data's mean weight).
    fn observe_spare<const N: usize>(&mut self, frame: &Frame<'_, T, N>, c: &[T; BASIS]) {
        let n = frame.basis.count;
        let normal = &mut self.normals[1 - self.at];
        normal.reset(n);
        observe(frame, c, normal);
        let trace = (0..n).fold(T::zero(), |s, i| s + normal.a[i][i]);
        let lambda = frame.settings.prior * trace / T::lit(n.max(1) as f64);
        for i in 0..n {
            let d = self.prediction[i] - c[i];
            normal.a[i][i] += lambda;
            normal.g[i] += lambda * d;
            normal.cost += lambda * d * d;
        }
    }

    /// The next Gauss–Newton step from `c`, or the end once the iterations are done.
    fn next_step<const N: usize>(&mut self, frame: &Frame<'_, T, N>) -> Progress<T> {
        let n = frame.basis.count;
        if self.iterations == frame.settings.iterations {
            return self.finish(n);
        }
        if !self.factorise_spare(n) {
            return Progress::Done(None);
        }
        let (normal, factor) = (&self.normals[self.at], &self.normals[1 - self.at].a);
        let step = substitute(factor, &normal.g, n);
        // The step's decrease of the cost by the linearised model, `gᵀ Δ`: where it is below
        // [`CONVERGED`] of the cost, the fit is at its minimum to the precision's round-off,
        // and trying the step would spend observations on halvings that cannot lower it.
        let decrease = (0..n).fold(T::zero(), |s, i| s + normal.g[i] * step[i]);
        if decrease <= T::lit(CONVERGED) * normal.cost {
            return self.answer(factor, n);
        }
        (self.step, self.fraction, self.halvings) = (step, T::one(), 0);
        Progress::Working
    }

    /// The answer `c` with its variances, from the normal matrix at `c`.
    fn finish(&mut self, n: usize) -> Progress<T> {
        if !self.factorise_spare(n) {
            return Progress::Done(None);
        }
        self.answer(&self.normals[1 - self.at].a, n)
    }

    /// The Cholesky factor of the normal matrix at `c` into the spare's (its lower triangle);
    /// whether it is positive definite.
    fn factorise_spare(&mut self, n: usize) -> bool {
        let [first, second] = &mut self.normals;
        let (normal, spare) = if self.at == 0 {
            (&*first, second)
        } else {
            (&*second, first)
        };
        for (to, from) in spare.a.iter_mut().zip(&normal.a).take(n) {
            to[..n].copy_from_slice(&from[..n]);
        }
        factorise(&mut spare.a, n)
    }

    /// The answer `c` with its variances, from `factor`, the Cholesky factor of the normal
    /// matrix at `c`.
    fn answer(&self, factor: &[[T; BASIS]; BASIS], n: usize) -> Progress<T> {
        let mut variances = [T::zero(); BASIS];
        for (i, v) in variances.iter_mut().enumerate().take(n) {
            *v = inverse_diagonal(factor, i, n);
        }
        let finite = self.c.iter().all(|v| v.is_finite());
        Progress::Done(finite.then_some((self.c, variances)))
    }
}

/// The normal equations of the valid sensors at coefficients `c`, into `normal`.
pub(super) fn observe<T: Real, const N: usize>(
    frame: &Frame<'_, T, N>,
    c: &[T; BASIS],
    normal: &mut Normal<T>,
) {
    let &Frame {
        model,
        basis,
        sensors,
        places,
        reading,
        valid,
        settings,
    } = frame;
    let (mut kappa, mut stretch) = ([T::zero(); N], [T::zero(); N]);
    basis.strains(c, &mut kappa, &mut stretch);
    let mut theta = [T::zero(); N];
    let mut angle = T::zero();
    for k in 0..N {
        angle += model.voronoi[k].length * kappa[k];
        theta[k] = angle;
    }
    let shape_error = match sensors.kind {
        SensorKind::Marker => settings.shape_error[0],
        SensorKind::Strain => settings.shape_error[1],
    };
    let [n1, n2] = sensors.noise;
    let (w1, w2) = (
        T::one() / (n1 * n1 + shape_error * shape_error),
        T::one() / (n2 * n2),
    );
    let valid_sensors = (0..sensors.count).filter(|&k| valid & (1 << k) != 0);
    match sensors.kind {
        SensorKind::Marker => {
            let strains = (&theta, &kappa, &stretch);
            markers(model, basis, places, reading, valid, strains, w1, normal);
            if sensors.second {
                for k in valid_sensors {
                    let w = &places[k].angle;
                    let row = basis.row(|angle| at(w, angle), |_| T::zero());
                    normal.add(&row, reading.values[k][2] - at(w, &theta), w2);
                }
            }
        }
        SensorKind::Strain => {
            for k in valid_sensors {
                let p = &places[k];
                let (a, b) = shape::span(sensors, k);
                let inv = T::one() / (b - a);
                let mean_curvature =
                    |angle: &[T; N]| (at(&p.angle, angle) - at(&p.start, angle)) * inv;
                let row = basis.row(mean_curvature, |_| T::zero());
                let predicted = (at(&p.angle, &theta) - at(&p.start, &theta)) * inv;
                normal.add(&row, reading.values[k][0] - predicted, w1);
                if sensors.second {
                    let row = basis.row(|_| T::zero(), |s| mean_over(model, (a, b), s));
                    let predicted = T::one() + mean_over(model, (a, b), &stretch);
                    normal.add(&row, reading.values[k][1] - predicted, w2);
                }
            }
        }
    }
    for i in 0..normal.count {
        for k in 0..i {
            normal.a[k][i] = normal.a[i][k];
        }
    }
}

/// The valid markers' positions (weight `w`) into `normal`, in one pass along the arm (see the
/// module), from the shape's angles, curvatures and stretches. A marker inside an element sits
/// off its chord, on the arc of the element's carried curvature `κ̄` (the plant's finer
/// elements follow it): by `Δs² f(1 − f) κ̄ / 2` to the element's right, at fraction `f`.
#[allow(clippy::too_many_arguments)]
fn markers<T: Real, const N: usize>(
    model: &Model<T, N>,
    basis: &Basis<T, N>,
    places: &[Place<T>; MAX_SENSORS],
    reading: &Reading<T>,
    valid: u32,
    (theta, kappa, stretch): (&[T; N], &[T; N], &[T; N]),
    w: T,
    normal: &mut Normal<T>,
) {
    // The valid markers by element.
    let mut order = [0usize; MAX_SENSORS];
    let mut count = 0;
    for k in 0..MAX_SENSORS {
        if valid & (1 << k) != 0 {
            order[count] = k;
            count += 1;
        }
    }
    order[..count].sort_unstable_by_key(|&k| places[k].element);
    let ds = model.rest_length;
    let n = basis.count;
    let split = basis.first_stretch.min(n);
    // Per coefficient (the first `n` used): the nodes' derivatives so far, the element's, a
    // marker's sag's and its row.
    let mut sums = [[T::zero(); DIM]; BASIS];
    let mut terms = [[T::zero(); DIM]; BASIS];
    let mut bent = [T::zero(); BASIS];
    let mut row = [T::zero(); BASIS];
    let mut node = [T::zero(); DIM];
    let mut next = 0;
    for j in 0..N {
        if next == count {
            break;
        }
        let (s, c) = theta[j].fast_sin_cos();
        let direction: Rotation<T> = [c, s];
        let nu1 = T::one() + stretch[j];
        let step = [ds * nu1 * direction[0], ds * nu1 * direction[1]];
        // A shape of curvature turns the element (`∂θ_j`), one of stretch lengthens it.
        for i in 0..split {
            let t = ds * nu1 * basis.angle[i][j];
            terms[i] = [-t * s, t * c];
        }
        for i in split..n {
            let v = ds * basis.stretch[i - split][j];
            terms[i] = [v * c, v * s];
        }
        let carried = |k: &[T; N]| strain::kappa_at_element(k, j);
        let right = [s, -c];
        while next < count && places[order[next]].element == j {
            let k = order[next];
            let f = places[k].fraction;
            let sag = ds * ds * f * (T::one() - f) * T::lit(0.5);
            let kbar = carried(kappa);
            for i in 0..split {
                bent[i] = sag * carried(&basis.kappa[i]);
            }
            for d in 0..DIM {
                for i in 0..n {
                    row[i] = sums[i][d] + f * terms[i][d] + right[d] * bent[i];
                }
                let predicted = node[d] + f * step[d] + sag * right[d] * kbar;
                normal.add(&row, reading.values[k][d] - predicted, w);
            }
            next += 1;
        }
        for i in 0..n {
            for d in 0..DIM {
                sums[i][d] += terms[i][d];
            }
        }
        node = [node[0] + step[0], node[1] + step[1]];
    }
}

/// Cholesky's `L` of the symmetric `n × n` matrix in `a`, over its lower triangle; whether it
/// is positive definite.
pub(super) fn factorise<T: Real, const M: usize>(a: &mut [[T; M]; M], n: usize) -> bool {
    for i in 0..n {
        for j in 0..=i {
            let mut sum = a[i][j];
            for k in 0..j {
                sum -= a[i][k] * a[j][k];
            }
            if i == j {
                if !sum.is_finite() || sum <= T::zero() {
                    return false;
                }
                a[i][i] = sum.fast_sqrt();
            } else {
                a[i][j] = sum / a[j][j];
            }
        }
    }
    true
}

/// Entry `(i, i)` of `(L Lᵀ)⁻¹`, `L` the lower `n × n` triangle of `l`: [`substitute`] of the
/// unit vector `e_i`, taking only what its entry `i` needs. The forward substitution starts at
/// row `i` (the rows before it give zero, exactly), and the backward one stops there.
fn inverse_diagonal<T: Real, const M: usize>(l: &[[T; M]; M], i: usize, n: usize) -> T {
    let mut x = [T::zero(); M];
    x[i] = T::one();
    for r in i..n {
        let mut v = x[r];
        for k in i..r {
            v -= l[r][k] * x[k];
        }
        x[r] = v / l[r][r];
    }
    for r in (i..n).rev() {
        let mut v = x[r];
        for k in r + 1..n {
            v -= l[k][r] * x[k];
        }
        x[r] = v / l[r][r];
    }
    x[i]
}

/// `x` with `L Lᵀ x = r`, `L` the lower triangle of `l`.
pub(super) fn substitute<T: Real, const M: usize>(l: &[[T; M]; M], r: &[T; M], n: usize) -> [T; M] {
    let mut x = *r;
    for i in 0..n {
        let mut v = x[i];
        for k in 0..i {
            v -= l[i][k] * x[k];
        }
        x[i] = v / l[i][i];
    }
    for i in (0..n).rev() {
        let mut v = x[i];
        for k in i + 1..n {
            v -= l[k][i] * x[k];
        }
        x[i] = v / l[i][i];
    }
    x
}
