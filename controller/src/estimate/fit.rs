//! A frame's fit: the coefficients whose shape best explains the frame's valid sensors,
//! `min Σ (y − h(c))²/σ² + λ|c − c⁻|²` by Gauss–Newton from the prediction `c⁻`, with
//! `h` the sensors' view of the shape ([`super::shape`]) and `λ` ([`EstimatorSettings::prior`]
//! times the data's mean weight) holding the shapes the frame does not see. Returns the
//! coefficients and their variances (the diagonal of the inverse normal matrix), which the
//! tracks weigh the fit by.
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
pub(super) struct Normal<T> {
    pub(super) a: [[T; BASIS]; BASIS],
    pub(super) g: [T; BASIS],
    pub(super) cost: T,
    count: usize,
}

impl<T: Real> Normal<T> {
    pub(super) fn new(count: usize) -> Self {
        Self {
            a: [[T::zero(); BASIS]; BASIS],
            g: [T::zero(); BASIS],
            cost: T::zero(),
            count,
        }
    }

    /// Adds a measurement of Jacobian row `row`, residual `e` (measured − predicted) and
    /// weight `w`.
    fn add(&mut self, row: &[T; BASIS], e: T, w: T) {
        self.cost += w * e * e;
        for i in 0..self.count {
            let wr = w * row[i];
            self.g[i] += wr * e;
            for k in 0..=i {
                self.a[i][k] += wr * row[k];
            }
        }
    }
}

/// Halvings of a Gauss–Newton step before the fit stops where it is.
const HALVINGS: u32 = 4;

/// The fit of `frame`'s valid sensors (see the module), from `prediction`: Gauss–Newton
/// steps, each halved until the cost falls; `None` if a normal matrix is not positive definite
/// or the answer not finite.
pub fn solve<T: Real, const N: usize>(
    frame: &Frame<'_, T, N>,
    prediction: &[T; BASIS],
) -> Option<([T; BASIS], [T; BASIS])> {
    let (basis, settings) = (frame.basis, frame.settings);
    let n = basis.count;
    let at = |c: &[T; BASIS]| {
        let mut normal = Normal::new(n);
        observe(frame, c, &mut normal);
        let trace = (0..n).fold(T::zero(), |s, i| s + normal.a[i][i]);
        let lambda = settings.prior * trace / T::lit(n.max(1) as f64);
        for i in 0..n {
            let d = prediction[i] - c[i];
            normal.a[i][i] += lambda;
            normal.g[i] += lambda * d;
            normal.cost += lambda * d * d;
        }
        normal
    };
    let mut c = *prediction;
    let mut normal = at(&c);
    for _ in 0..settings.iterations {
        let mut factor = normal.a;
        let step = cholesky(&mut factor, &normal.g, n)?;
        let mut t = T::one();
        let mut better = None;
        for _ in 0..HALVINGS {
            let trial: [T; BASIS] = core::array::from_fn(|i| c[i] + t * step[i]);
            let tried = at(&trial);
            if tried.cost <= normal.cost {
                better = Some((trial, tried));
                break;
            }
            t *= T::lit(0.5);
        }
        let Some((trial, tried)) = better else {
            break;
        };
        (c, normal) = (trial, tried);
    }
    let mut factor = normal.a;
    cholesky(&mut factor, &normal.g, n)?;
    let mut variances = [T::zero(); BASIS];
    for i in 0..n {
        let mut unit = [T::zero(); BASIS];
        unit[i] = T::one();
        variances[i] = substitute(&factor, &unit, n)[i];
    }
    c.iter().all(|v| v.is_finite()).then_some((c, variances))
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
                    let row = core::array::from_fn(|i| at(w, &basis.angle[i]));
                    normal.add(&row, reading.values[k][2] - at(w, &theta), w2);
                }
            }
        }
        SensorKind::Strain => {
            for k in valid_sensors {
                let p = &places[k];
                let (a, b) = shape::span(sensors, k);
                let inv = T::one() / (b - a);
                let row = core::array::from_fn(|i| {
                    (at(&p.angle, &basis.angle[i]) - at(&p.start, &basis.angle[i])) * inv
                });
                let predicted = (at(&p.angle, &theta) - at(&p.start, &theta)) * inv;
                normal.add(&row, reading.values[k][0] - predicted, w1);
                if sensors.second {
                    let row = core::array::from_fn(|i| mean_over(model, (a, b), &basis.stretch[i]));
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
    let mut sums = [[T::zero(); DIM]; BASIS];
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
        let mut terms = [[T::zero(); DIM]; BASIS];
        for i in 0..n {
            let (v, t) = (basis.stretch[i][j], nu1 * basis.angle[i][j]);
            terms[i] = [ds * (v * c - t * s), ds * (v * s + t * c)];
        }
        let carried = |k: &[T; N]| strain::kappa_at_element(k, j);
        let right = [s, -c];
        while next < count && places[order[next]].element == j {
            let k = order[next];
            let f = places[k].fraction;
            let sag = ds * ds * f * (T::one() - f) * T::lit(0.5);
            let kbar = carried(kappa);
            for d in 0..DIM {
                let row = core::array::from_fn(|i| {
                    sums[i][d] + f * terms[i][d] + sag * right[d] * carried(&basis.kappa[i])
                });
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

/// Solves `A x = r` for the symmetric `n × n` matrix `A` in `a` by Cholesky, `L` written over
/// its lower triangle; `None` unless positive definite.
fn cholesky<T: Real>(a: &mut [[T; BASIS]; BASIS], r: &[T; BASIS], n: usize) -> Option<[T; BASIS]> {
    for i in 0..n {
        for j in 0..=i {
            let mut sum = a[i][j];
            for k in 0..j {
                sum -= a[i][k] * a[j][k];
            }
            if i == j {
                if !sum.is_finite() || sum <= T::zero() {
                    return None;
                }
                a[i][i] = sum.fast_sqrt();
            } else {
                a[i][j] = sum / a[j][j];
            }
        }
    }
    Some(substitute(a, r, n))
}

/// `x` with `L Lᵀ x = r`, `L` the lower triangle of `l`.
fn substitute<T: Real>(l: &[[T; BASIS]; BASIS], r: &[T; BASIS], n: usize) -> [T; BASIS] {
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
