//! The arm's shape from its strains on the controller's grid, and what its sensors see of it.
//!
//! The shape is integrated from the clamp as the design's is (docs/MODEL.md §4), without shear:
//! `θ_j = θ_{j−1} + D_j κ_j`, `r_{j+1} = r_j + Δs ν1_j (cos θ_j, sin θ_j)`, and its rates
//! alike, so that the law's own strains of the estimate (node differences, docs/MODEL.md §2)
//! are the estimated ones. Sensors see it at a rest arclength `s` in the same way on the
//! plant's grid and on the controller's:
//! - a marker's position is on the element that holds `s`, at its fraction along it;
//! - the arm's angle at `s` is interpolated between the element centres, from θ = 0 at the
//!   clamp to the last element's at the tip;
//! - a strain sensor over `[a, b]` reads `(θ(b) − θ(a))/(b − a)` and the mean stretch
//!   `(1/(b − a)) ∫ ν1`.

use super::{MAX_SENSORS, Reading, SensorKind, Sensors};
use crate::Real;
use crate::math::{DIM, Rotation, Vector};
use crate::model::{ArmState, Model, strain};

/// The largest stretch a sensor may report: a marker farther from the base than this times
/// its rest arclength, or a strain sensor's stretch beyond it (or below its inverse), is not on
/// the arm.
pub const MAX_STRETCH: f64 = 1.5;

/// The largest mean curvature a strain sensor may report, m⁻¹ (a radius of a millimetre).
pub const MAX_CURVATURE: f64 = 1e3;

/// The shape of strains `[κ, ν1 − 1]` moving at rates `[κ̇, ν̇1]`, from the clamp, into `out`.
pub fn shoot<T: Real, const N: usize>(
    model: &Model<T, N>,
    [kappa, stretch]: [&[T; N]; 2],
    [kappa_rate, stretch_rate]: [&[T; N]; 2],
    out: &mut ArmState<T, N>,
) {
    let ds = model.rest_length;
    let (mut theta, mut omega) = (T::zero(), T::zero());
    let (mut r, mut v) = ([T::zero(); DIM], [T::zero(); DIM]);
    for j in 0..N {
        let d = model.voronoi[j].length;
        theta += d * kappa[j];
        omega += d * kappa_rate[j];
        let (s, c) = theta.fast_sin_cos();
        let nu1 = T::one() + stretch[j];
        // d/dt of Δs ν1 (cos θ, sin θ) = Δs (ν̇1 a + ν1 ω b), b = (−sin θ, cos θ).
        let (rate, turn) = (stretch_rate[j], nu1 * omega);
        r = [r[0] + ds * nu1 * c, r[1] + ds * nu1 * s];
        v = [
            v[0] + ds * (rate * c - turn * s),
            v[1] + ds * (rate * s + turn * c),
        ];
        out.positions[j] = r;
        out.velocities[j] = v;
        out.thetas[j] = theta;
        out.omegas[j] = omega;
    }
}

/// The strains the estimator keeps of a state, and their rates: curvature per Voronoi point
/// (m⁻¹), stretch `ν1 − 1` per element.
#[derive(Clone, Debug)]
pub struct Strains<T, const N: usize> {
    /// `κ`, m⁻¹.
    pub kappa: [T; N],
    /// `ν1 − 1`.
    pub stretch: [T; N],
    /// `κ̇`, m⁻¹ s⁻¹.
    pub kappa_rate: [T; N],
    /// `ν̇1`, s⁻¹.
    pub stretch_rate: [T; N],
}

impl<T: Real, const N: usize> Strains<T, N> {
    /// All zero.
    pub const ZERO: Self = Self {
        kappa: [T::ZERO; N],
        stretch: [T::ZERO; N],
        kappa_rate: [T::ZERO; N],
        stretch_rate: [T::ZERO; N],
    };
}

/// The strains of `state` and their rates, by the law's own kernels (node differences), into
/// `out`.
pub fn strains_of<T: Real, const N: usize>(
    model: &Model<T, N>,
    state: &ArmState<T, N>,
    out: &mut Strains<T, N>,
) {
    let mut directors: [Rotation<T>; N] = [[T::zero(); DIM]; N];
    let (mut nu, mut nu_rate) = ([[T::zero(); DIM]; N], [[T::zero(); DIM]; N]);
    strain::directors(&state.thetas, &mut directors);
    let ds = model.rest_length;
    strain::strains(
        ds,
        &model.voronoi,
        &state.positions,
        &directors,
        &state.thetas,
        &mut nu,
        &mut out.kappa,
    );
    strain::strain_rates(
        ds,
        &model.voronoi,
        &state.velocities,
        &directors,
        &state.omegas,
        &nu,
        &mut nu_rate,
        &mut out.kappa_rate,
    );
    for j in 0..N {
        out.stretch[j] = nu[j][0] - T::one();
        out.stretch_rate[j] = nu_rate[j][0];
    }
}

/// The element holding rest arclength `s` (m) and the fraction of it before `s`.
pub fn locate<T: Real, const N: usize>(model: &Model<T, N>, s: T) -> (usize, T) {
    let x = s / model.rest_length;
    let mut e = 0;
    while e + 1 < N && T::lit((e + 1) as f64) <= x {
        e += 1;
    }
    (e, x - T::lit(e as f64))
}

/// The angle at rest arclength `s` (m) as a combination of element angles: `θ(s) = w0 θ_j0 +
/// w1 θ_j1` (see the module; before the first centre `θ_j1` weighs nothing and the clamp's
/// zero angle the rest).
pub fn angle_weights<T: Real, const N: usize>(model: &Model<T, N>, s: T) -> [(usize, T); 2] {
    let x = s / model.rest_length - T::lit(0.5);
    if x <= T::zero() {
        // Between the clamp (θ = 0, s = 0) and the first centre.
        return [(0, (x + T::lit(0.5)) * T::lit(2.0)), (0, T::zero())];
    }
    let (e, w) = locate::<T, N>(model, x * model.rest_length);
    if e + 1 >= N {
        return [(N - 1, T::one()), (N - 1, T::zero())];
    }
    let w = if w > T::one() { T::one() } else { w };
    [(e, T::one() - w), (e + 1, w)]
}

/// The weighted sum `Σ w v_j` of [`angle_weights`].
pub fn at<T: Real>(weights: &[(usize, T); 2], values: &[T]) -> T {
    weights[0].1 * values[weights[0].0] + weights[1].1 * values[weights[1].0]
}

/// The span `[a, b]` (m) of strain sensor `k`.
pub fn span<T: Real>(sensors: &Sensors<T>, k: usize) -> (T, T) {
    let a = if k == 0 {
        T::zero()
    } else {
        sensors.places[k - 1]
    };
    (a, sensors.places[k])
}

/// How much of each element lies in `[a, b]`, as `Σ overlap_j v_j / (b − a)`: the mean of a
/// per-element quantity over the span.
pub fn mean_over<T: Real, const N: usize>(model: &Model<T, N>, (a, b): (T, T), values: &[T]) -> T {
    let ds = model.rest_length;
    let mut sum = T::zero();
    for (j, &v) in values.iter().enumerate().take(N) {
        let (lo, hi) = (ds * T::lit(j as f64), ds * T::lit((j + 1) as f64));
        let from = if a > lo { a } else { lo };
        let to = if b < hi { b } else { hi };
        if to > from {
            sum += (to - from) * v;
        }
    }
    sum / (b - a)
}

/// Which sensors of `reading` are usable, as a mask, and how many present ones were dropped:
/// a value not finite, a marker farther from the base than [`MAX_STRETCH`] times its rest
/// arclength, a curvature beyond [`MAX_CURVATURE`] or a stretch beyond [`MAX_STRETCH`].
pub fn valid_sensors<T: Real>(sensors: &Sensors<T>, reading: &Reading<T>) -> (u32, u32) {
    let (mut valid, mut dropped) = (0u32, 0u32);
    let stretch = T::lit(MAX_STRETCH);
    for k in 0..sensors.count.min(MAX_SENSORS) {
        if reading.present & (1 << k) == 0 {
            continue;
        }
        let v = reading.values[k];
        let used = match (sensors.kind, sensors.second) {
            (SensorKind::Marker, false) | (SensorKind::Strain, true) => 2,
            (SensorKind::Marker, true) => 3,
            (SensorKind::Strain, false) => 1,
        };
        let finite = v[..used].iter().all(|x| x.is_finite());
        let inside = finite
            && match sensors.kind {
                SensorKind::Marker => {
                    let p: Vector<T> = [v[0], v[1]];
                    (p[0] * p[0] + p[1] * p[1]).fast_sqrt() <= stretch * sensors.places[k]
                }
                SensorKind::Strain => {
                    v[0].abs() <= T::lit(MAX_CURVATURE)
                        && (!sensors.second || (v[1] <= stretch && v[1] * stretch >= T::one()))
                }
            };
        if inside {
            valid |= 1 << k;
        } else {
            dropped += 1;
        }
    }
    (valid, dropped)
}
