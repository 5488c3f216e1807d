//! The sensors on the plant's side of the loop: from the plant's state at each control period,
//! the reading the controller gets ([`controller::estimate::Reading`]), as `[sensing]` says.
//!
//! - **What they see**, on the plant's own grid and by the definitions the estimator uses on
//!   its grid (`controller::estimate::shape`): a marker at rest arclength `s` sits on the
//!   element holding `s`, at its fraction along the element's chord; the arm's angle at `s`
//!   is interpolated between element centres from θ = 0 at the clamp; a strain sensor over
//!   `[a, b]` reads `(θ(b) − θ(a))/(b − a)` and the length of the chords between `a` and `b`
//!   over `b − a`. Each value then takes its Gaussian noise.
//! - **When:** frame `f` is taken at the first control period at or after `f/rate`, and
//!   reaches the controller `latency` later (rounded to periods), with its age. A sensor is
//!   missing from a frame with probability `dropout`, and the `occluded` ones during the
//!   `occlusion` window; a frame none of whose sensors is seen never arrives (the controller
//!   counts it missed).
//! - Everything from `seed`, so that every mode sees one stream.

use std::collections::VecDeque;

use controller::ArmParams;
use controller::estimate::{MAX_SENSORS, Reading, SENSOR_VALUES, SensorKind};
use plant::RodState;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Normal};

use crate::scenario::{SensingModel, SensingSpec};

/// The plant-side sensors of a run.
pub struct SensorModel {
    spec: SensingSpec,
    kind: SensorKind,
    /// Each sensor's place, m: a marker's arclength, a strain span's end.
    places: Vec<f64>,
    rest_length: f64,
    period: f64,
    rng: StdRng,
    /// The next frame's number, and the control period it is taken at.
    next: (u32, u64),
    /// Frames taken, not yet delivered: the period each reaches the controller, the one it
    /// was taken at, and it.
    pending: VecDeque<(u64, u64, Reading<f64>)>,
}

impl SensorModel {
    /// The sensors of `spec` (which reads: markers or strain) on `arm`, read every control
    /// period of `period` s; `None` for full sensing.
    pub fn new(spec: &SensingSpec, arm: &ArmParams, period: f64) -> Option<Self> {
        let kind = match spec.model {
            SensingModel::Full => return None,
            SensingModel::Markers => SensorKind::Marker,
            SensingModel::Strain => SensorKind::Strain,
        };
        Some(Self {
            spec: spec.clone(),
            kind,
            places: spec
                .fractions()
                .iter()
                .map(|f| f * arm.rest_length)
                .collect(),
            rest_length: arm.rest_length,
            period,
            rng: StdRng::seed_from_u64(spec.seed),
            next: (0, 0),
            pending: VecDeque::new(),
        })
    }

    /// The reading of control period `k` of the plant's `state`: the newest frame that has
    /// reached the controller since the last period, or none.
    pub fn read(&mut self, k: u64, state: &RodState) -> Reading<f64> {
        let (frame, at) = self.next;
        if at == k {
            let taken = self.take(frame, k, state);
            let delay = (self.spec.latency / self.period).round() as u64;
            if taken.present != 0 {
                self.pending.push_back((k + delay, k, taken));
            }
            let next = frame + 1;
            let time = f64::from(next) / self.spec.rate;
            self.next = (next, (time / self.period - 1e-9).ceil() as u64);
        }
        let mut out = Reading::NONE;
        while let Some(&(due, taken, reading)) = self.pending.front() {
            if due > k {
                break;
            }
            self.pending.pop_front();
            out = Reading {
                age: (k - taken) as f64 * self.period,
                ..reading
            };
        }
        out
    }

    /// Frame `frame`, taken at period `k`: each seen sensor's values, noisy.
    fn take(&mut self, frame: u32, k: u64, state: &RodState) -> Reading<f64> {
        let t = k as f64 * self.period;
        let mut r = Reading {
            frame,
            ..Reading::NONE
        };
        for i in 0..self.places.len().min(MAX_SENSORS) {
            let hidden = self.spec.occlusion.is_some_and(|[a, b]| a <= t && t < b)
                && self.spec.occluded.as_ref().is_none_or(|o| o.contains(&i));
            let dropped = self.spec.dropout > 0.0 && self.rng.random::<f64>() < self.spec.dropout;
            if hidden || dropped {
                continue;
            }
            r.values[i] = self.truth(i, state);
            self.noise(&mut r.values[i]);
            r.present |= 1 << i;
        }
        r
    }

    /// Sensor `i`'s exact values on `state` (see the module).
    fn truth(&self, i: usize, state: &RodState) -> [f64; SENSOR_VALUES] {
        let s = self.places[i];
        match self.kind {
            SensorKind::Marker => {
                let p = point(state, self.rest_length, s);
                [p[0], p[1], angle(state, self.rest_length, s)]
            }
            SensorKind::Strain => {
                let a = if i == 0 { 0.0 } else { self.places[i - 1] };
                let bend = (angle(state, self.rest_length, s) - angle(state, self.rest_length, a))
                    / (s - a);
                [
                    bend,
                    chord_length(state, self.rest_length, a, s) / (s - a),
                    0.0,
                ]
            }
        }
    }

    /// Adds each value's Gaussian noise.
    fn noise(&mut self, values: &mut [f64; SENSOR_VALUES]) {
        let sigmas = match self.kind {
            SensorKind::Marker => [
                self.spec.position_noise,
                self.spec.position_noise,
                self.spec.angle_noise,
            ],
            SensorKind::Strain => [self.spec.curvature_noise, self.spec.stretch_noise, 0.0],
        };
        for (v, sigma) in values.iter_mut().zip(sigmas) {
            if let Some(n) = (sigma > 0.0)
                .then(|| Normal::new(0.0, sigma).ok())
                .flatten()
            {
                *v += n.sample(&mut self.rng);
            }
        }
    }
}

/// Node `i`'s position (node 0, the clamp, at the origin).
fn node(state: &RodState, i: usize) -> [f64; 2] {
    if i == 0 {
        [0.0, 0.0]
    } else {
        state.positions[i - 1]
    }
}

/// The element holding rest arclength `s` of a rod of rest length `length` and the fraction
/// of it before `s`.
fn locate(state: &RodState, length: f64, s: f64) -> (usize, f64) {
    let n = state.thetas.len();
    let x = s / length * n as f64;
    let e = (x.floor() as usize).min(n - 1);
    (e, x - e as f64)
}

/// The point at rest arclength `s` on the chords between nodes.
fn point(state: &RodState, length: f64, s: f64) -> [f64; 2] {
    let (e, f) = locate(state, length, s);
    let (a, b) = (node(state, e), node(state, e + 1));
    [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])]
}

/// The angle at rest arclength `s`, between element centres (θ = 0 at the clamp).
fn angle(state: &RodState, length: f64, s: f64) -> f64 {
    let n = state.thetas.len();
    let x = s / length * n as f64 - 0.5;
    if x <= 0.0 {
        return (x + 0.5) * 2.0 * state.thetas[0];
    }
    let j = x.floor() as usize;
    if j + 1 >= n {
        return state.thetas[n - 1];
    }
    let w = x - j as f64;
    (1.0 - w) * state.thetas[j] + w * state.thetas[j + 1]
}

/// The length of the centre line's chords between rest arclengths `a` and `b`.
fn chord_length(state: &RodState, length: f64, a: f64, b: f64) -> f64 {
    let n = state.thetas.len();
    let ds = length / n as f64;
    (0..n)
        .map(|j| {
            let (lo, hi) = (j as f64 * ds, (j + 1) as f64 * ds);
            let overlap = (b.min(hi) - a.max(lo)).max(0.0);
            let (p, q) = (node(state, j), node(state, j + 1));
            overlap / ds * (q[0] - p[0]).hypot(q[1] - p[1])
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A straight rod at rest along x: markers read their arclengths on the x axis and zero
    /// angles, strain sensors zero curvature and unit stretch.
    #[test]
    fn a_straight_rod_reads_as_straight() {
        let arm = ArmParams::default();
        let state = RodState::straight(&arm, 100);
        for (model, expect) in [(SensingModel::Markers, 0), (SensingModel::Strain, 1)] {
            let spec = SensingSpec {
                model,
                ..SensingSpec::default()
            };
            let mut m = SensorModel::new(&spec, &arm, 1e-3).unwrap();
            let r = m.read(0, &state);
            assert_eq!((r.frame, r.present, r.age), (0, (1 << 10) - 1, 0.0));
            for k in 0..10 {
                let v = r.values[k];
                if expect == 0 {
                    let s = (k + 1) as f64 * 0.02;
                    assert!(
                        (v[0] - s).abs() < 1e-15 && v[1] == 0.0 && v[2] == 0.0,
                        "{v:?}"
                    );
                } else {
                    assert!(v[0].abs() < 1e-15 && (v[1] - 1.0).abs() < 1e-12, "{v:?}");
                }
            }
        }
    }

    /// At 120 Hz with a 1 ms period frames are taken at periods 0, 9, 17, 25, …; a 5 ms
    /// latency delivers each 5 periods later with that age; a frame is missing while all its
    /// sensors are occluded.
    #[test]
    fn frames_come_at_their_rate_late_and_occluded() {
        let arm = ArmParams::default();
        let state = RodState::straight(&arm, 100);
        let spec = SensingSpec {
            model: SensingModel::Markers,
            latency: 5e-3,
            occlusion: Some([0.02, 0.03]),
            ..SensingSpec::default()
        };
        let mut m = SensorModel::new(&spec, &arm, 1e-3).unwrap();
        let arrived: Vec<(u64, u32, f64)> = (0..60)
            .filter_map(|k| {
                let r = m.read(k, &state);
                (r.present != 0).then_some((k, r.frame, r.age))
            })
            .collect();
        let expect = [(5, 0), (14, 1), (22, 2), (39, 4), (47, 5), (55, 6)];
        assert_eq!(arrived.len(), expect.len(), "{arrived:?}");
        for (&(k, frame, age), &(ek, ef)) in arrived.iter().zip(&expect) {
            assert_eq!((k, frame), (ek, ef));
            assert!((age - 5e-3).abs() < 1e-12);
        }
    }
}
