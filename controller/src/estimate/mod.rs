//! The state the law needs, from what a real arm's sensors give (docs/MODEL.md §7): markers'
//! positions, or strain sensors' mean curvatures, in frames slower than the control period,
//! late, noisy and sometimes missing.
//!
//! - **In space** ([`basis`], [`fit`]): the strains are a combination of a few shapes, far
//!   fewer than the elements: the current design's, the four curls one muscle pair makes, and
//!   the curvatures of a load at the tip; orthonormal in the rod's elastic energy. Each frame is
//!   fitted by Gauss–Newton on the forward kinematics ([`shape`]), from the prediction, each
//!   value weighed by its noise and the shapes' own error, one observation of the frame a
//!   control period (an anytime fit: a period's work stays bounded, and the frame's answer is
//!   used, at the time the frame was taken, in the period the fit ends).
//! - **The stretch** ([`held`]): where no sensor reads it, the one the law's last activations
//!   hold on the estimated curvature ([`Estimator::actuated`]).
//! - **In time** ([`track`], [`motion`]): each coefficient is tracked by a Kalman filter whose
//!   prediction is the model's own motion of the shapes under the law's activations
//!   ([`EstimatorSettings::motion`]; otherwise a rate that decays), corrected with the frame's
//!   fit at the time the frame was taken and predicted to every control period in between,
//!   which gives the rates Hill's `Fv` needs.
//! - **The arm's scales** ([`scales`], with [`EstimatorSettings::adaptation`]): its stiffness,
//!   strength and damping as multiples of the model's, learnt from what the frames correct of
//!   that prediction, for the law's integral action on sensors (docs/MODEL.md §8.2).
//! - **Out:** the estimate as an [`ArmState`] on the controller's grid, the one the law reads,
//!   consistent with its strains by construction.
//!
//! **Bad readings** are refused and counted ([`Counts`]): a value that is not finite or a
//! marker outside the arm's reach drops that sensor from its frame; a frame that repeats or
//! precedes the last one, is older than [`EstimatorSettings::max_age`] or keeps fewer than
//! [`EstimatorSettings::min_sensors`] sensors is refused whole. A frame that comes while the
//! last is still being fitted waits for it, and is skipped if a newer one comes first. The
//! estimate predicts across refused and missing frames; after [`EstimatorSettings::timeout`]
//! without a fitted frame it is [`Health::Lost`], and the caller relaxes the muscles.

pub mod basis;
pub mod fit;
pub mod held;
pub mod motion;
#[cfg(feature = "integral")]
pub mod scales;
pub mod shape;
pub mod track;

use crate::Real;
use crate::groups::LONGITUDINAL;
use crate::model::{Activations, ArmState, Model, Strains};

use basis::Basis;
use fit::Place;
use motion::{Forces, Motion};
#[cfg(feature = "integral")]
use scales::{Adaptation, Scales};
use track::{Step, Track};

/// The most sensors a reading carries.
pub const MAX_SENSORS: usize = 16;

/// The most values one sensor gives: a marker's x, y and angle; a strain sensor's mean
/// curvature and mean stretch.
pub const SENSOR_VALUES: usize = 3;

/// The most shapes the strains are a combination of ([`basis`]).
pub const BASIS: usize = basis::CURVATURES + basis::STRETCHES;

/// What a sensor measures.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SensorKind {
    /// A marker on the centre line at a rest arclength: its position `(x, y)`, m, and, if
    /// [`Sensors::second`], the arm's angle there, rad.
    Marker,
    /// A strain sensor over a span of rest arclength: its mean curvature, m⁻¹, and, if
    /// [`Sensors::second`], its mean stretch.
    Strain,
}

/// The sensors as the controller knows them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sensors<T> {
    /// What they measure.
    pub kind: SensorKind,
    /// How many there are, at most [`MAX_SENSORS`].
    pub count: usize,
    /// Markers: each one's rest arclength, m, in `(0, L0]`. Strain sensors: each span's end,
    /// m, ascending; span `k` starts where span `k − 1` ends, the first at the base.
    pub places: [T; MAX_SENSORS],
    /// Whether each sensor's second value is read: a marker's angle, a strain sensor's stretch.
    pub second: bool,
    /// The noise σ of the first value (a marker's coordinates, m; a mean curvature, m⁻¹) and
    /// of the second (an angle, rad; a stretch).
    pub noise: [T; 2],
}

impl<T> Sensors<T> {
    /// Whether the estimator fits the arm's stretch to these sensors: strain sensors that read
    /// it. Markers see a stretch only through the length of the centre line before them, a
    /// per cent over an element moving a marker by a fiftieth of a millimetre, while the law
    /// weighs a stretch error by the axial stiffness: fitted, it takes up what the shapes miss
    /// of the curvature. Elsewhere the stretch is the one the muscles hold ([`held`]).
    pub fn sees_stretch(&self) -> bool {
        self.kind == SensorKind::Strain && self.second
    }
}

/// One frame of the sensors as it reaches the controller, or none (`present == 0`).
/// `#[repr(C)]` of 32-bit words and `T`s only, no padding, so that a message carries it as
/// bytes.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct Reading<T> {
    /// The frame's number: the sensors number their frames 0, 1, 2, …
    pub frame: u32,
    /// Which sensors report in this frame, bit `k` for sensor `k`; 0 if no new frame reached
    /// the controller this period.
    pub present: u32,
    /// How long before this control period the frame was taken, s (its latency).
    pub age: T,
    /// Each sensor's values: a marker's `x`, `y` (m) and angle (rad); a strain sensor's mean
    /// curvature (m⁻¹) and mean stretch.
    pub values: [[T; SENSOR_VALUES]; MAX_SENSORS],
}

impl<T: Real> Reading<T> {
    /// No frame.
    pub const NONE: Self = Self {
        frame: 0,
        present: 0,
        age: T::ZERO,
        values: [[T::ZERO; SENSOR_VALUES]; MAX_SENSORS],
    };
}

/// Settings of the estimator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimatorSettings<T> {
    /// The control period, s: the estimator's clock advances by it at each update.
    pub period: T,
    /// Gauss–Newton iterations of a frame's fit. Default 3.
    pub iterations: u32,
    /// The spectral density of a coefficient's acceleration, the tracks' process noise
    /// (coefficient² s⁻³): smaller trusts the frames less and smooths more. Default 1e-4.
    pub acceleration: T,
    /// The rate at which a coefficient's rate decays when no frame corrects it, s⁻¹. Default 8
    /// (the arm's own damping rate).
    pub rate_decay: T,
    /// Whether the tracks predict with the model's motion of the curvature shapes under the
    /// law's activations ([`motion`]), rather than a rate that only decays. Default true.
    pub motion: bool,
    /// The rate at which the arm's stiffness and strength scales follow the frames'
    /// corrections, s⁻¹ ([`scales`], docs/MODEL.md §8.2); zero (the default) keeps the
    /// model's. Only with [`EstimatorSettings::motion`], and with the crate's `integral`
    /// feature (without it the scales are the model's).
    pub adaptation: T,
    /// The prediction's weight in a frame's fit, relative to the data's mean: it holds the
    /// shapes no sensor of the frame sees. Default 1e-6.
    pub prior: T,
    /// How long the estimate may go without an accepted frame before it is lost, s.
    /// Default 0.1.
    pub timeout: T,
    /// The oldest frame accepted, s. Default 0.05.
    pub max_age: T,
    /// The fewest valid sensors of an accepted frame. Default 3.
    pub min_sensors: usize,
    /// What the shapes miss of a moving arm, as the sensors' first value sees it: a marker's
    /// coordinate (m, default 3e-4) and a strain sensor's mean curvature (m⁻¹, default 0.5).
    /// The fit weighs a value by its noise and this in quadrature, so that exact readings do
    /// not pass the shapes' own error on to the law at the frames' rate.
    pub shape_error: [T; 2],
}

impl<T: Real> EstimatorSettings<T> {
    /// The defaults for a control period of `period` s.
    pub fn new(period: T) -> Self {
        Self {
            period,
            iterations: 3,
            acceleration: T::lit(1e-4),
            rate_decay: T::lit(8.0),
            motion: true,
            adaptation: T::zero(),
            prior: T::lit(1e-6),
            timeout: T::lit(0.1),
            max_age: T::lit(0.05),
            min_sensors: 3,
            shape_error: [T::lit(3e-4), T::lit(0.5)],
        }
    }
}

/// Why the sensors or the settings were refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EstimatorError {
    /// No sensor, or more than [`MAX_SENSORS`].
    Count,
    /// A place outside the arm, not increasing where it must be, or not finite.
    Place,
    /// A noise or a setting that is not positive and finite.
    Setting,
    /// Sensors that read the stretch, or an exact state to fit onto the shapes, on a build
    /// without the stretch shapes (the crate's `stretch-shapes` feature; a board's firmware).
    NoStretchShapes,
}

/// How the estimate stands after an update.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Health {
    /// A frame's fit ended this period and corrected the tracks.
    Updated,
    /// No fit ended this period: the estimate is predicted from the last fitted frame.
    Predicted,
    /// No frame fitted was taken within [`EstimatorSettings::timeout`] of now.
    Lost,
}

/// What the estimator refused and missed, since it was set up.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counts {
    /// Frames fitted: their answers corrected the tracks.
    pub frames: u32,
    /// Frames refused whole: repeated or out of order, too old, or with too few valid
    /// sensors; or whose fit failed.
    pub rejected_frames: u32,
    /// Sensors dropped from their frames: a value not finite, a marker out of the arm's reach.
    pub rejected_values: u32,
    /// Frames the sensors took that never reached the controller (gaps in the numbers).
    pub missed_frames: u32,
    /// Frames accepted but never fitted: each waited for the fit of an earlier one, and a
    /// newer frame took its place.
    pub skipped_frames: u32,
}

/// The estimator of an arm of `N` elements, in precision `T`.
#[derive(Clone, Debug)]
pub struct Estimator<T: Real, const N: usize> {
    sensors: Sensors<T>,
    settings: EstimatorSettings<T>,
    /// Where each sensor sits on the grid.
    places: [Place<T>; MAX_SENSORS],
    basis: Basis<T, N>,
    tracks: [Track<T>; BASIS],
    /// Time since the set-up, s.
    now: T,
    /// The time the tracks are at: the last fitted frame's, or now with
    /// [`EstimatorSettings::motion`], s.
    tracked: T,
    /// When the last fitted frame was taken, s.
    fitted_at: T,
    /// Whether a frame has been fitted (the tracks then have a start).
    fitted: bool,
    /// The last accepted frame's number, and when it was taken, s.
    last_frame: Option<(u32, T)>,
    /// The frame being fitted.
    pending: Slot<Pending<T>>,
    /// The accepted frame next to be fitted.
    waiting: Slot<Accepted<T>>,
    counts: Counts,
    /// The coefficients and their rates now, as the estimate has them.
    current: [[T; BASIS]; 2],
    /// The model's motion, its mass matrix factorised at the estimate of a period the fit did
    /// not work in (the last before now, or the first after the shapes changed).
    motion: Motion<T, N>,
    /// Whether the fit took an observation this period.
    observed: bool,
    /// Whether the shapes of a running estimate changed since the last activations
    /// ([`Estimator::set_design`]): that work takes the place of the period's observation and
    /// factorisation, so that a board adopting a design in a control step carries no more.
    reshaped: bool,
    /// The model's forces on the shapes at the estimate under the law's last activations.
    forces: Forces<T>,
    /// The arm's stiffness, strength and damping as the frames' corrections have them.
    #[cfg(feature = "integral")]
    adaptation: Adaptation<T>,
    /// The accelerations of the coefficients under `forces` on an arm of those scales, s⁻²
    /// (zero without [`EstimatorSettings::motion`]).
    accelerations: [T; BASIS],
    estimate: ArmState<T, N>,
}

/// A frame that passed the checks: its reading, its valid sensors (bit `k` for sensor `k`)
/// and when it was taken (s since the set-up).
#[derive(Clone, Copy, Debug)]
struct Accepted<T> {
    reading: Reading<T>,
    valid: u32,
    taken: T,
}

impl<T: Real> Accepted<T> {
    const NONE: Self = Self {
        reading: Reading::NONE,
        valid: 0,
        taken: T::ZERO,
    };
}

/// A frame being fitted: the frame, the tracks predicted to its time, the fit.
#[derive(Clone, Copy, Debug)]
struct Pending<T> {
    frame: Accepted<T>,
    predicted: [Track<T>; BASIS],
    fit: fit::Fit<T>,
}

/// An optional value whose emptiness is a flag, so that an empty one is all zero bits (an
/// estimator in static storage then stays in `.bss`, where an `Option`'s niche would move it
/// to `.data`, in flash).
#[derive(Clone, Copy, Debug)]
struct Slot<V> {
    full: bool,
    value: V,
}

impl<V: Copy> Slot<V> {
    const fn empty(value: V) -> Self {
        Self { full: false, value }
    }

    fn is_full(&self) -> bool {
        self.full
    }

    /// The value, leaving the slot empty.
    fn take(&mut self) -> Option<V> {
        let full = core::mem::replace(&mut self.full, false);
        full.then_some(self.value)
    }

    /// Empties the slot.
    fn clear(&mut self) {
        self.full = false;
    }

    /// The value to be written in place, the slot full: the caller writes what it needs.
    fn fill(&mut self) -> &mut V {
        self.full = true;
        &mut self.value
    }

    /// Puts `value` in; whether one was there.
    fn put(&mut self, value: V) -> bool {
        self.value = value;
        core::mem::replace(&mut self.full, true)
    }

    fn get_mut(&mut self) -> Option<&mut V> {
        if self.full {
            Some(&mut self.value)
        } else {
            None
        }
    }
}

impl<T: Real, const N: usize> Estimator<T, N> {
    /// Not set up: a placeholder for static storage, to be set up by [`Estimator::init`].
    pub const EMPTY: Self = Self {
        sensors: Sensors {
            kind: SensorKind::Marker,
            count: 0,
            places: [T::ZERO; MAX_SENSORS],
            second: false,
            noise: [T::ZERO; 2],
        },
        settings: EstimatorSettings {
            period: T::ZERO,
            iterations: 0,
            acceleration: T::ZERO,
            rate_decay: T::ZERO,
            motion: false,
            adaptation: T::ZERO,
            prior: T::ZERO,
            timeout: T::ZERO,
            max_age: T::ZERO,
            min_sensors: 0,
            shape_error: [T::ZERO; 2],
        },
        places: [Place::NONE; MAX_SENSORS],
        basis: Basis::EMPTY,
        tracks: [Track::ZERO; BASIS],
        now: T::ZERO,
        tracked: T::ZERO,
        fitted_at: T::ZERO,
        fitted: false,
        last_frame: None,
        pending: Slot::empty(Pending {
            frame: Accepted::NONE,
            predicted: [Track::ZERO; BASIS],
            fit: fit::Fit::NONE,
        }),
        waiting: Slot::empty(Accepted::NONE),
        counts: Counts {
            frames: 0,
            rejected_frames: 0,
            rejected_values: 0,
            missed_frames: 0,
            skipped_frames: 0,
        },
        current: [[T::ZERO; BASIS]; 2],
        motion: Motion::NONE,
        observed: false,
        reshaped: false,
        forces: Forces::ZERO,
        #[cfg(feature = "integral")]
        adaptation: Adaptation::new(T::ZERO),
        accelerations: [T::ZERO; BASIS],
        estimate: ArmState::ZERO,
    };

    /// Sets the estimator up in place for `sensors` on `model`, the arm straight and at rest
    /// (as a run starts) and the design the rest strains; with no sensors it only fits states
    /// onto its shapes ([`Estimator::fit_state`]). On error it is left unchanged.
    pub fn init(
        &mut self,
        model: &Model<T, N>,
        sensors: Option<&Sensors<T>>,
        settings: EstimatorSettings<T>,
    ) -> Result<(), EstimatorError> {
        check_settings(&settings)?;
        if let Some(sensors) = sensors {
            check_sensors(model, sensors)?;
        }
        if basis::STRETCHES == 0 && sensors.is_none_or(Sensors::sees_stretch) {
            return Err(EstimatorError::NoStretchShapes);
        }
        self.sensors = sensors.copied().unwrap_or(Self::EMPTY.sensors);
        self.settings = settings;
        for (k, p) in self.places.iter_mut().enumerate().take(self.sensors.count) {
            *p = Place::of(model, &self.sensors, k);
        }
        let zero = [T::zero(); N];
        self.basis.held = zero;
        self.basis
            .build(model, &Strains::rest(), &zero, self.fits_stretch());
        self.tracks = [Track::ZERO; BASIS];
        self.now = T::zero();
        self.tracked = T::zero();
        self.fitted_at = T::zero();
        self.fitted = false;
        self.last_frame = None;
        self.pending.clear();
        self.waiting.clear();
        self.counts = Counts::default();
        self.reshaped = false;
        #[cfg(feature = "integral")]
        {
            let gain = if settings.motion {
                settings.adaptation
            } else {
                T::zero()
            };
            self.adaptation = Adaptation::new(gain);
        }
        self.still();
        self.shape_ahead(model, T::zero());
        Ok(())
    }

    /// Makes `design` one of the shapes (a phase's new target), keeping the estimated strains
    /// and their rates. A fit under way starts again on the new shapes (unless a newer frame
    /// waits, which takes its place).
    pub fn set_design(&mut self, model: &Model<T, N>, design: &Strains<T, N>) {
        if let Some(pending) = self.pending.take() {
            if self.waiting.is_full() {
                self.counts.skipped_frames += 1;
            } else {
                self.waiting.put(pending.frame);
            }
        }
        let old = self.basis.shapes();
        let values: [T; BASIS] = core::array::from_fn(|i| self.tracks[i].value);
        let (mut kappa, mut stretch) = ([T::zero(); N], [T::zero(); N]);
        self.basis.strains(&values, &mut kappa, &mut stretch);
        self.basis.build(model, design, &kappa, self.fits_stretch());
        self.basis.carry_over(model, &old, &mut self.tracks);
        self.still();
        self.reshaped = self.fitted;
    }

    /// No motion until the next linearisation, in the next activations.
    fn still(&mut self) {
        self.motion = Motion::NONE;
        self.forces = Forces::ZERO;
        self.accelerations = [T::zero(); BASIS];
    }

    /// The activations the law answered, in force until the next update: where the stretch is
    /// not fitted, it becomes the one they hold on the estimated curvature ([`held`]).
    ///
    /// With [`EstimatorSettings::motion`] they also set the model's accelerations of the
    /// shapes until then ([`motion`]), its mass matrix factorised anew in each period the fit
    /// takes no observation in and the shapes did not change in (so that those periods carry
    /// no more; until then the shapes coast).
    ///
    /// `couples` are each longitudinal group's couple per unit weight at each Voronoi point at
    /// the estimate ([`crate::law::Controller::muscle_couples`], N·m): Hill's factors there,
    /// which the law has just taken.
    pub fn actuated(
        &mut self,
        model: &Model<T, N>,
        activations: &Activations<T>,
        couples: &[[T; LONGITUDINAL]; N],
    ) {
        if !self.fits_stretch() {
            let values: [T; BASIS] = core::array::from_fn(|i| self.tracks[i].value);
            let (mut kappa, mut stretch) = ([T::zero(); N], [T::zero(); N]);
            self.basis.strains(&values, &mut kappa, &mut stretch);
            held::held_stretch(
                model,
                &self.held_by(activations),
                &kappa,
                &mut self.basis.held,
            );
        }
        let reshaped = core::mem::replace(&mut self.reshaped, false);
        // Before the first fitted frame there is no estimate to move: the straight arm at rest
        // is all the estimator knows.
        if !(self.settings.motion && self.sensors.count > 0 && self.fitted) {
            return;
        }
        let [values, _] = &self.current;
        if !(self.observed || reshaped) {
            let period = self.settings.period;
            self.motion.linearise(model, &self.basis, values, period);
        }
        self.forces = self.motion.forces(model, values, activations, couples);
        #[cfg(feature = "integral")]
        self.scale_forces();
        self.accelerations = self.motion.accelerations(&self.forces);
    }

    /// Whether the stretch is among the shapes: fitted to sensors that see it, or projected
    /// from an exact state (no sensors).
    fn fits_stretch(&self) -> bool {
        self.sensors.count == 0 || self.sensors.sees_stretch()
    }

    /// Whether a frame is being fitted or waits to be.
    pub fn fitting(&self) -> bool {
        self.pending.is_full() || self.waiting.is_full()
    }

    /// What was refused and missed so far.
    pub fn counts(&self) -> Counts {
        self.counts
    }

    /// The estimate of the last update.
    pub fn estimate(&self) -> &ArmState<T, N> {
        &self.estimate
    }

    /// The state fitted onto the shapes: its strains and their rates (the law's, from node
    /// differences) projected onto them in the energy, and the shape of the projection. For a
    /// controller given the exact state, it measures what the shapes alone cost.
    pub fn fit_state(&mut self, model: &Model<T, N>, state: &ArmState<T, N>) -> &ArmState<T, N> {
        let mut strains = shape::Strains::ZERO;
        shape::strains_of(model, state, &mut strains);
        let values = self.basis.project(model, &strains.kappa, &strains.stretch);
        let rates = self
            .basis
            .project(model, &strains.kappa_rate, &strains.stretch_rate);
        for (t, (&v, &r)) in self.tracks.iter_mut().zip(values.iter().zip(&rates)) {
            *t = Track {
                value: v,
                rate: r,
                covariance: [T::zero(); 3],
            };
        }
        self.tracked = self.now;
        self.shape_ahead(model, T::zero());
        &self.estimate
    }

    /// One control period: the clock advances, a new frame in `reading` (if any) is checked
    /// and queued, the fit under way takes one observation of its frame (its answer, when it
    /// ends, corrects the tracks at the frame's time), and the estimate is predicted to now.
    pub fn update(&mut self, model: &Model<T, N>, reading: &Reading<T>) -> Health {
        self.now += self.settings.period;
        self.observed = false;
        if reading.present != 0 {
            self.accept(reading);
        }
        // A period whose shapes changed takes no observation (nor a factorisation): the
        // change is its work.
        let updated = !self.reshaped && self.fit(model);
        if self.settings.motion && self.fitted {
            // The tracks are kept at now, a period at a time: over a frame's interval the
            // faster shapes turn many times under the model's forces.
            let step = Step::over(self.now - self.tracked, &self.settings);
            for (t, &a) in self.tracks.iter_mut().zip(&self.accelerations) {
                t.advance(&step, a, &self.settings);
            }
            self.tracked = self.now;
        }
        self.shape_ahead(model, self.now - self.tracked);
        if updated {
            Health::Updated
        } else if self.now - self.fitted_at > self.settings.timeout {
            Health::Lost
        } else {
            Health::Predicted
        }
    }

    /// Checks a frame and queues it to be fitted (in place of a waiting one, then skipped).
    fn accept(&mut self, reading: &Reading<T>) {
        let age = reading.age;
        let taken = self.now - age;
        let (last, last_taken) = match self.last_frame {
            Some((frame, at)) => (Some(frame), at),
            None => (None, self.tracked),
        };
        let repeated = last.is_some_and(|last| reading.frame <= last);
        let fresh = age >= T::zero() && age <= self.settings.max_age && taken >= last_taken;
        if repeated || !fresh {
            self.counts.rejected_frames += 1;
            return;
        }
        let (valid, dropped) = shape::valid_sensors(&self.sensors, reading);
        self.counts.rejected_values += dropped;
        if (valid.count_ones() as usize) < self.settings.min_sensors {
            self.counts.rejected_frames += 1;
            return;
        }
        // Saturating: the numbers are the sensors', and may jump by any amount.
        let missed = match last {
            Some(last) => reading.frame - last - 1,
            None => reading.frame,
        };
        self.counts.missed_frames = self.counts.missed_frames.saturating_add(missed);
        self.last_frame = Some((reading.frame, taken));
        let accepted = Accepted {
            reading: *reading,
            valid,
            taken,
        };
        if self.waiting.put(accepted) {
            self.counts.skipped_frames += 1;
        }
    }

    /// One observation of the fit under way, started from the waiting frame if there is none;
    /// whether a fit ended and corrected the tracks.
    fn fit(&mut self, model: &Model<T, N>) -> bool {
        if !self.pending.is_full() {
            let Some(frame) = self.waiting.take() else {
                return false;
            };
            // Back in time (a late frame, the tracks at now) without the process noise.
            let since = frame.taken - self.tracked;
            let pending = self.pending.fill();
            pending.frame = frame;
            pending.predicted = self.tracks;
            for (t, &a) in pending.predicted.iter_mut().zip(&self.accelerations) {
                if since >= T::zero() {
                    t.predict(since, a, &self.settings);
                } else {
                    (t.value, t.rate) = t.ahead(since, a, &self.settings);
                }
            }
            let prediction = core::array::from_fn(|i| pending.predicted[i].value);
            pending.fit.restart(prediction);
        }
        let Some(pending) = self.pending.get_mut() else {
            return false;
        };
        self.observed = true;
        let frame = fit::Frame {
            model,
            basis: &self.basis,
            sensors: &self.sensors,
            places: &self.places,
            reading: &pending.frame.reading,
            valid: pending.frame.valid,
            settings: &self.settings,
        };
        let fit::Progress::Done(answer) = pending.fit.advance(&frame) else {
            return false;
        };
        let (predicted, taken) = (pending.predicted, pending.frame.taken);
        self.pending.clear();
        self.correct(answer, predicted, taken)
    }

    /// A fit's answer into the tracks `predicted` to the time its frame was `taken`; whether
    /// it had one.
    fn correct(&mut self, answer: fit::Fitted<T>, predicted: [Track<T>; BASIS], taken: T) -> bool {
        let Some((values, variances)) = answer else {
            self.counts.rejected_frames += 1;
            return false;
        };
        let mut corrected = predicted;
        for ((t, &z), &r) in corrected.iter_mut().zip(&values).zip(&variances) {
            if self.fitted {
                t.correct(z, r);
            } else {
                t.start(z, r);
            }
        }
        if self.settings.motion && self.fitted {
            #[cfg(feature = "integral")]
            self.learn(&corrected, &predicted);
            self.carry_correction(&corrected, &predicted, taken);
        } else {
            self.tracks = corrected;
            self.tracked = taken;
        }
        self.fitted = true;
        self.fitted_at = taken;
        self.counts.frames += 1;
        true
    }
}

impl<T: Real, const N: usize> Estimator<T, N> {
    /// The tracks kept at now take the correction a frame taken at `taken` made (from
    /// `predicted` to `corrected`), carried from then to now through the model's motion, a
    /// period at a time: a correction of a fast shape is a quarter of its swing old after
    /// four periods, and added as it was it pumps the swing up.
    fn carry_correction(
        &mut self,
        corrected: &[Track<T>; BASIS],
        predicted: &[Track<T>; BASIS],
        taken: T,
    ) {
        let mut change = [Track::ZERO; BASIS];
        for ((d, c), p) in change.iter_mut().zip(corrected).zip(predicted) {
            d.value = c.value - p.value;
            d.rate = c.rate - p.rate;
        }
        let period = self.settings.period;
        let step = Step::over(period, &self.settings);
        let mut left = self.now - taken;
        while left > period * T::lit(0.5) {
            let values = core::array::from_fn(|i| change[i].value);
            let a = self.motion.of_change(&values);
            for (d, &a) in change.iter_mut().zip(&a) {
                d.coast(&step, a);
            }
            left -= period;
        }
        for ((t, d), c) in self.tracks.iter_mut().zip(&change).zip(corrected) {
            t.value += d.value;
            t.rate += d.rate;
            t.covariance = c.covariance;
        }
    }

    /// The estimate: the tracks' shape `lead` s past the last accepted frame.
    fn shape_ahead(&mut self, model: &Model<T, N>, lead: T) {
        let [values, rates] = &mut self.current;
        let step = Step::over(lead, &self.settings);
        for (i, (t, &a)) in self.tracks.iter().zip(&self.accelerations).enumerate() {
            (values[i], rates[i]) = t.ahead_by(&step, a);
        }
        self.basis.state(model, values, rates, &mut self.estimate);
    }
}

/// Integral action on sensors: the arm's scales (docs/MODEL.md §8.2).
#[cfg(feature = "integral")]
impl<T: Real, const N: usize> Estimator<T, N> {
    /// The arm's stiffness and strength as multiples of the model's, as learnt so far
    /// ([`EstimatorSettings::adaptation`]; the model's own without it).
    pub fn scales(&self) -> Scales<T> {
        self.adaptation.scales()
    }

    /// How many times the scales started again at the model's (not finite, or out of bounds).
    pub fn scale_resets(&self) -> u32 {
        self.adaptation.resets()
    }

    /// The activations whose stretch on the model is the arm's under `u`: `u` times the
    /// learnt ratio of strength to stiffness (the axial balance scales as the bending one).
    fn held_by(&self, u: &Activations<T>) -> Activations<T> {
        let ratio = self.scales().ratio();
        u.map(|u| u * ratio)
    }

    /// Where the scales are learnt: the damping's force at the estimate's rates, and what the
    /// scales add to the prediction's force.
    fn scale_forces(&mut self) {
        if !self.adaptation.learns() {
            return;
        }
        let [_, rates] = &self.current;
        let gamma = self.settings.rate_decay;
        for (d, m) in self
            .forces
            .damping
            .iter_mut()
            .zip(self.motion.force_of(rates))
        {
            *d = -gamma * m;
        }
        self.scales().apply(&mut self.forces);
    }

    /// The scales take the evidence of a frame's correction of the rates (from `predicted` to
    /// `corrected`): the force it took, `M δċ` ([`scales`]).
    fn learn(&mut self, corrected: &[Track<T>; BASIS], predicted: &[Track<T>; BASIS]) {
        if !self.adaptation.learns() {
            return;
        }
        let change = core::array::from_fn(|i| corrected[i].rate - predicted[i].rate);
        let impulse = self.motion.force_of(&change);
        self.adaptation.learn(&impulse, &self.forces);
    }
}

/// Without integral action the model's own arm.
#[cfg(not(feature = "integral"))]
impl<T: Real, const N: usize> Estimator<T, N> {
    /// The activations themselves: the model's stretch is the arm's.
    fn held_by(&self, u: &Activations<T>) -> Activations<T> {
        *u
    }
}

/// Whether `v` is positive and finite.
fn positive<T: Real>(v: T) -> bool {
    v.is_finite() && v > T::zero()
}

/// Checks sensors against the arm of `model`: their count, their places on the arm, their
/// noises.
fn check_sensors<T: Real, const N: usize>(
    model: &Model<T, N>,
    sensors: &Sensors<T>,
) -> Result<(), EstimatorError> {
    if sensors.count == 0 || sensors.count > MAX_SENSORS {
        return Err(EstimatorError::Count);
    }
    let length = model.rest_length * T::lit(N as f64);
    let mut previous = T::zero();
    for &s in &sensors.places[..sensors.count] {
        let increasing = sensors.kind == SensorKind::Marker || s > previous;
        if !(s.is_finite() && s > T::zero() && s <= length && increasing) {
            return Err(EstimatorError::Place);
        }
        previous = s;
    }
    if !(positive(sensors.noise[0]) && (!sensors.second || positive(sensors.noise[1]))) {
        return Err(EstimatorError::Setting);
    }
    Ok(())
}

/// Checks the settings: times and weights positive, rates and shape errors not negative, an
/// iteration at least.
fn check_settings<T: Real>(settings: &EstimatorSettings<T>) -> Result<(), EstimatorError> {
    let timing = [
        settings.period,
        settings.timeout,
        settings.max_age,
        settings.prior,
    ];
    let rates = [
        settings.acceleration,
        settings.rate_decay,
        settings.shape_error[0],
        settings.shape_error[1],
    ];
    if !(timing.into_iter().all(positive)
        && rates.into_iter().all(|r| r.is_finite() && r >= T::zero())
        && settings.iterations > 0)
    {
        return Err(EstimatorError::Setting);
    }
    Ok(())
}

#[cfg(test)]
mod tests;
