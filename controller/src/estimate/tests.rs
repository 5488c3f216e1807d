//! The estimator against designed shapes of the controller's own grid: the readings are the
//! sensors' exact view of a shape the design's shooting made (docs/MODEL.md §4), so what is
//! tested is the fit's and the tracks' inversion of that view; the plant's readings of the
//! plant's rod are tested in the harness.

use super::*;
use crate::ArmParams;
use crate::design::{matching, shooting};
use crate::model::Activations;

const N: usize = 100;
const PERIOD: f64 = 1e-3;
/// Control periods per frame: 125 Hz, near the default 120 Hz, with frames on periods.
const EVERY: u32 = 8;
const ALPHA: Activations<f64> = [0.1, 0.7, 0.2, 0.0, 0.0, 0.3, 0.0, 0.4, 0.5, 0.0, 0.2, 0.6];

fn designed(alpha: &Activations<f64>) -> (Model<f64, N>, Strains<f64, N>, ArmState<f64, N>) {
    let model = Model::<f64, N>::new(&ArmParams::default()).unwrap();
    let mut w = Strains::rest();
    assert!(matching::solve(&model, alpha, &mut w).all_converged());
    let state = shooting::rest_state(&model, &w);
    (model, w, state)
}

/// `count` markers evenly spaced to the tip (on element ends: a marker there sits on the
/// chord the reading below interpolates).
fn markers(count: usize) -> Sensors<f64> {
    let mut places = [0.0; MAX_SENSORS];
    for (k, p) in places.iter_mut().enumerate().take(count) {
        *p = 0.2 * (k + 1) as f64 / count as f64;
    }
    Sensors {
        kind: SensorKind::Marker,
        count,
        places,
        second: false,
        noise: [1e-6, 1e-5],
    }
}

/// `count` strain sensors end to end over the arm.
fn strain_sensors(count: usize) -> Sensors<f64> {
    Sensors {
        kind: SensorKind::Strain,
        noise: [1e-3, 1e-5],
        ..markers(count)
    }
}

/// The sensors' exact reading of `state`, frame `frame`, every sensor present: a marker's
/// position interpolated along its element's chord; a strain sensor's angle change over its
/// span, the angle interpolated between element centres.
fn read(
    model: &Model<f64, N>,
    sensors: &Sensors<f64>,
    state: &ArmState<f64, N>,
    frame: u32,
) -> Reading<f64> {
    let mut r = Reading {
        frame,
        present: (1 << sensors.count) - 1,
        ..Reading::NONE
    };
    for k in 0..sensors.count {
        r.values[k] = match sensors.kind {
            SensorKind::Marker => {
                let (e, f) = shape::locate(model, sensors.places[k]);
                let a = if e == 0 {
                    [0.0, 0.0]
                } else {
                    state.positions[e - 1]
                };
                let b = state.positions[e];
                [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1]), 0.0]
            }
            SensorKind::Strain => {
                let (a, b) = shape::span(sensors, k);
                let theta = |s: f64| shape::at(&shape::angle_weights(model, s), &state.thetas);
                let start = if a > 0.0 { theta(a) } else { 0.0 };
                [(theta(b) - start) / (b - a), 1.0, 0.0]
            }
        };
    }
    r
}

/// The largest distance between the estimate's nodes and `state`'s, m.
fn worst(estimate: &ArmState<f64, N>, state: &ArmState<f64, N>) -> f64 {
    (0..N)
        .map(|j| {
            let (a, b) = (estimate.positions[j], state.positions[j]);
            (a[0] - b[0]).hypot(a[1] - b[1])
        })
        .fold(0.0, f64::max)
}

/// An estimator for `sensors`, with `design` its design, whose tracks follow exact frames
/// closely (a process noise of 1, against the default 1e-4 that smooths noisy ones) and
/// predict with a decaying rate (the model's motion is tested on its own, below).
fn estimator(
    model: &Model<f64, N>,
    sensors: &Sensors<f64>,
    design: &Strains<f64, N>,
) -> Estimator<f64, N> {
    moving(model, sensors, design, false)
}

/// [`estimator`], predicting with the model's motion if `motion`.
fn moving(
    model: &Model<f64, N>,
    sensors: &Sensors<f64>,
    design: &Strains<f64, N>,
    motion: bool,
) -> Estimator<f64, N> {
    let mut e = Estimator::<f64, N>::EMPTY;
    let settings = EstimatorSettings {
        acceleration: 1.0,
        motion,
        ..EstimatorSettings::new(PERIOD)
    };
    e.init(model, Some(sensors), settings).unwrap();
    e.set_design(model, design);
    e
}

/// The law's couples per unit weight (`Controller::muscle_couples`) at `state`, taken at
/// rest: Hill's static factors (these tests' arms are still).
fn couples_at(model: &Model<f64, N>, state: &ArmState<f64, N>) -> [[f64; LONGITUDINAL]; N] {
    let mut strains = shape::Strains::ZERO;
    shape::strains_of(model, state, &mut strains);
    let nu: [[f64; 2]; N] = core::array::from_fn(|j| [1.0 + strains.stretch[j], 0.0]);
    core::array::from_fn(|k| {
        let lever = model.voronoi[k].muscle_lever;
        let (_, f) =
            crate::model::muscle::voronoi_static(&model.hill, lever, &nu, &strains.kappa, k);
        [-lever * f[0], lever * f[1]]
    })
}

/// One control period as the loop runs it: the update, then the law's activations `alpha`
/// (those that hold the arm's stretch).
fn update(
    model: &Model<f64, N>,
    e: &mut Estimator<f64, N>,
    reading: &Reading<f64>,
    alpha: &Activations<f64>,
) -> Health {
    let health = e.update(model, reading);
    let couples = couples_at(model, e.estimate());
    e.actuated(model, alpha, &couples);
    health
}

/// The most control periods a frame's fit takes: one observation a period, the first at the
/// prediction, then up to four trials for each of the three Gauss–Newton steps.
const MOST_PERIODS: u32 = 1 + 3 * 4;

/// Periods without frames until no fit is under way; how many (at most [`MOST_PERIODS`] a
/// frame fitted).
fn settle(model: &Model<f64, N>, e: &mut Estimator<f64, N>, alpha: &Activations<f64>) -> u32 {
    let mut periods = 0;
    while e.fitting() {
        update(model, e, &Reading::NONE, alpha);
        periods += 1;
        assert!(periods <= 2 * MOST_PERIODS, "no fit ended");
    }
    periods
}

/// `reading` in one period, then periods without frames until its fit ends: how many periods
/// in all.
fn fit_frame(
    model: &Model<f64, N>,
    e: &mut Estimator<f64, N>,
    reading: &Reading<f64>,
    alpha: &Activations<f64>,
) -> u32 {
    update(model, e, reading, alpha);
    1 + settle(model, e, alpha)
}

/// Runs `periods` control periods on the still `state`, held by `alpha`, a frame every
/// [`EVERY`]; the last health.
fn hold(
    model: &Model<f64, N>,
    e: &mut Estimator<f64, N>,
    (sensors, alpha): (&Sensors<f64>, &Activations<f64>),
    state: &ArmState<f64, N>,
    periods: u32,
) -> Health {
    let mut health = Health::Predicted;
    for k in 0..periods {
        let r = if k % EVERY == 0 {
            read(model, sensors, state, k / EVERY)
        } else {
            Reading::NONE
        };
        health = update(model, e, &r, alpha);
    }
    health
}

/// With a rate that decays and with the model's motion alike: a design held by its
/// activations is at rest in the model too.
#[test]
fn exact_markers_of_a_design_give_its_shape() {
    let (model, w, state) = designed(&ALPHA);
    let sensors = markers(10);
    for motion in [false, true] {
        let mut e = moving(&model, &sensors, &w, motion);
        assert_ne!(
            hold(&model, &mut e, (&sensors, &ALPHA), &state, 320),
            Health::Lost
        );
        // The design is one of the shapes, and its activations hold its stretch: the first
        // frame is fitted on the straight arm's muscle stretches, which the later ones correct,
        // each weighed with the shapes' error of 0.3 mm. Measured 4.1e-9 m after 40 frames
        // (2.3e-10 m with the model's motion); 4e-8 is about 10× the larger.
        settle(&model, &mut e, &ALPHA);
        let error = worst(e.estimate(), &state);
        assert!(error < 4e-8, "{error:e} m with motion {motion}");
        assert_eq!((e.counts().frames, e.counts().skipped_frames), (40, 0));
    }
}

/// A frame's fit is spread over periods, one observation a period, and its answer is used at
/// the frame's time: the same frame reaching the estimator five periods late (with its age)
/// leaves the estimate the same, to round-off, once both fits have ended. (On sensors that
/// read the stretch, which the estimator then fits: a held stretch follows the estimate
/// each period, so that it would differ in the periods between.)
#[test]
#[cfg(feature = "stretch-shapes")]
fn a_frames_answer_does_not_depend_on_when_its_fit_ends() {
    let (model, w, state) = designed(&ALPHA);
    let sensors = Sensors {
        second: true,
        ..strain_sensors(10)
    };
    let mut e = estimator(&model, &sensors, &w);
    // Three frames (periods 0, 8 and 16), and the periods their fits take.
    hold(&model, &mut e, (&sensors, &ALPHA), &state, 17);
    for _ in 0..MOST_PERIODS {
        update(&model, &mut e, &Reading::NONE, &ALPHA);
    }
    let mut late = e.clone();
    let frame = read(&model, &sensors, &state, 3);
    let periods = fit_frame(&model, &mut e, &frame, &ALPHA);
    // The fourth frame since the straight arm: more than one observation, fewer than the most.
    assert!((2..=MOST_PERIODS).contains(&periods), "{periods} periods");
    for _ in 0..5 {
        update(&model, &mut late, &Reading::NONE, &ALPHA);
    }
    let delayed = Reading {
        age: 5.0 * PERIOD,
        ..frame
    };
    assert_eq!(fit_frame(&model, &mut late, &delayed, &ALPHA), periods);
    for _ in 0..5 {
        update(&model, &mut e, &Reading::NONE, &ALPHA);
    }
    // The same to round-off: the late frame's time is `now − age`, the other's `now`, which
    // differ in their last bits. Measured 2.1e-17 m; 2e-16 is 10× that.
    let apart = worst(e.estimate(), late.estimate());
    assert!(apart < 2e-16, "{apart:e} m");
}

#[test]
fn exact_strain_sensors_of_a_design_give_its_shape() {
    let (model, w, state) = designed(&ALPHA);
    let sensors = strain_sensors(10);
    let mut e = estimator(&model, &sensors, &w);
    hold(&model, &mut e, (&sensors, &ALPHA), &state, 320);
    let error = worst(e.estimate(), &state);
    // Measured 1.1e-11 m; 1e-10 is 9× that.
    assert!(error < 1e-10, "{error:e} m");
}

/// The stretch the design's activations hold on its curvature is the design's: the matching
/// condition's Newton solve (an independent computation) meets the axial balance.
#[test]
fn the_design_activations_hold_the_design_stretch() {
    let (model, w, _) = designed(&ALPHA);
    let mut stretch = [0.0; N];
    // Six periods' passes from the unstretched arm, as the loop warms it.
    for _ in 0..6 {
        held::held_stretch(&model, &ALPHA, &w.kappa, &mut stretch);
    }
    let error = (0..N)
        .map(|j| (stretch[j] - (w.nu[j][0] - 1.0)).abs())
        .fold(0.0, f64::max);
    // Measured 4.9e-10 against stretches up to 8.5e-2 (the Hill factors' fixed point cuts the
    // error about fivefold a pass); 5e-9 is 10× that.
    assert!(error < 5e-9, "{error:e}");
}

/// With Hill off, every static shape of the muscles is a combination of the shapes (eq. 18 and
/// the axial balance, module `basis`): the matching condition's Newton solve of other
/// activations (an independent computation) projects onto them to round-off; and the shapes
/// are orthonormal in the energy.
#[test]
#[cfg(feature = "stretch-shapes")]
fn with_hill_off_every_static_shape_is_in_the_shapes() {
    let mut params = ArmParams::default();
    params.muscles.hill.enabled = false;
    let model = Model::<f64, N>::new(&params).unwrap();
    let solved = |alpha: &Activations<f64>| {
        let mut w = Strains::rest();
        assert!(matching::solve(&model, alpha, &mut w).all_converged());
        w
    };
    let design = solved(&ALPHA);
    let mut basis = basis::Basis::EMPTY;
    basis.build(&model, &design, &[0.0; N], true);
    // With Hill off the design is a combination of the curls and of the stretch profiles, so
    // one of each is dropped, and the straight arm's curvature is none: 4 + 1 of curvature, 8 of
    // stretch.
    assert_eq!((basis.first_stretch, basis.count), (5, 5 + 8));
    let product = |weight: &[f64; N], a: &[f64; N], b: &[f64; N]| {
        (0..N).map(|k| weight[k] * a[k] * b[k]).sum::<f64>()
    };
    let bending =
        core::array::from_fn(|k| model.voronoi[k].length * model.voronoi[k].bend_stiffness);
    let axial = core::array::from_fn(|k| model.rest_length * model.elements[k].axial_stiffness);
    let kinds = [(&basis.kappa[..5], bending), (&basis.stretch[..8], axial)];
    for (shapes, weight) in kinds {
        for (i, a) in shapes.iter().enumerate() {
            for (j, b) in shapes.iter().enumerate() {
                let expected = if i == j { 1.0 } else { 0.0 };
                let p = product(&weight, a, b);
                // Modified Gram–Schmidt in f64: measured at most 1.9e-15; 2e-14 is 10× that.
                assert!((p - expected).abs() < 2e-14, "{i} {j}: {p:e}");
            }
        }
    }
    let beta = [0.5, 0.0, 0.3, 0.6, 0.0, 0.0, 0.2, 0.0, 0.9, 0.0, 0.4, 0.1];
    let other = solved(&beta);
    let stretch: [f64; N] = core::array::from_fn(|j| other.nu[j][0] - 1.0);
    let c = basis.project(&model, &other.kappa, &stretch);
    let (mut kappa, mut fitted) = ([0.0; N], [0.0; N]);
    basis.strains(&c, &mut kappa, &mut fitted);
    let worst = |a: &[f64; N], b: &[f64; N]| {
        let scale = b.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
        (0..N).map(|k| (a[k] - b[k]).abs()).fold(0.0, f64::max) / scale
    };
    let (kappa_error, stretch_error) = (worst(&kappa, &other.kappa), worst(&fitted, &stretch));
    // Measured 8.4e-16 and 1.5e-15 of the largest value; 1.5e-14 is 10× the larger. (The
    // design's stretch and an axial load's, the stretch shapes before the muscles' profiles,
    // missed this stretch by 77 % of its largest value.)
    assert!(kappa_error < 1.5e-14, "curvature {kappa_error:e}");
    assert!(stretch_error < 1.5e-14, "stretch {stretch_error:e}");
}

/// A shape outside the design (another design's) is fitted from the straight arm by the
/// muscles' curls it is a combination of (eq. 18 with Hill off; with Hill on, nearly).
#[test]
fn a_shape_other_than_the_design_is_fitted() {
    let (model, w, _) = designed(&ALPHA);
    let beta = [0.5, 0.0, 0.3, 0.6, 0.0, 0.0, 0.2, 0.0, 0.0, 0.0, 0.4, 0.0];
    let (_, _, other) = designed(&beta);
    let sensors = markers(10);
    let mut e = estimator(&model, &sensors, &w);
    hold(&model, &mut e, (&sensors, &beta), &other, 40);
    let error = worst(e.estimate(), &other);
    // Measured 0.11 mm: the shape's Hill part is not in the shapes; 1 mm is 9× that.
    assert!(error < 1e-3, "{error:e} m");
}

/// The arm curling into its design over 0.5 s and stopping there is followed between frames
/// (the tracks' rates) and settles on it.
#[test]
fn a_moving_arm_is_followed() {
    let (model, w, _) = designed(&ALPHA);
    let sensors = markers(10);
    let mut e = estimator(&model, &sensors, &w);
    let mut largest = 0.0f64;
    let mut end = f64::NAN;
    for k in 0..1000u32 {
        let a = ((k + 1) as f64 * PERIOD / 0.5).min(1.0);
        let mut now = Strains::rest();
        for j in 0..N {
            now.kappa[j] = a * w.kappa[j];
            now.nu[j][0] = 1.0 + a * (w.nu[j][0] - 1.0);
        }
        let state = shooting::rest_state(&model, &now);
        let r = if k % EVERY == 0 {
            read(&model, &sensors, &state, k / EVERY)
        } else {
            Reading::NONE
        };
        // The muscles ramp with the shape, so that they hold about its stretch.
        let u = ALPHA.map(|x| a * x);
        assert_ne!(update(&model, &mut e, &r, &u), Health::Lost);
        largest = largest.max(worst(e.estimate(), &state));

        end = worst(e.estimate(), &state);
    }
    // Measured 1.04 mm, as the motion stops (the tracks' rates decay over 1/8 s, and the
    // shapes' error of 0.3 mm weighs each exact frame less); 2 mm is 1.9× that. At rest again
    // the shape is the design's to round-off (measured 5.9e-14 m; 6e-13 is 10× that).
    assert!(largest < 2e-3, "{largest:e} m");
    assert!(end < 6e-13, "{end:e} m");
}

#[test]
fn a_non_finite_or_unreachable_marker_is_dropped_and_the_frame_kept() {
    let (model, w, state) = designed(&ALPHA);
    let sensors = markers(10);
    let mut e = estimator(&model, &sensors, &w);
    let mut r = read(&model, &sensors, &state, 0);
    r.values[3][1] = f64::NAN;
    // Farther from the base than the whole arm stretched by half.
    r.values[9] = [0.31, 0.0, 0.0];
    // The frame is the same as one without those two markers.
    let mut without = e.clone();
    let absent = Reading {
        present: r.present & !(1 << 3) & !(1 << 9),
        ..r
    };
    let periods = fit_frame(&model, &mut e, &r, &ALPHA);
    assert_eq!(fit_frame(&model, &mut without, &absent, &ALPHA), periods);
    let counts = e.counts();
    assert_eq!(
        (
            counts.frames,
            counts.rejected_values,
            counts.rejected_frames
        ),
        (1, 2, 0)
    );
    assert_eq!(e.estimate(), without.estimate());
}

#[test]
fn repeated_stale_and_thin_frames_are_refused() {
    let (model, w, state) = designed(&ALPHA);
    let sensors = markers(10);
    let mut e = estimator(&model, &sensors, &w);
    let good = read(&model, &sensors, &state, 3);
    fit_frame(&model, &mut e, &good, &ALPHA);
    // A twin that gets no frame where these are refused.
    let mut twin = e.clone();
    for _ in 0..4 {
        update(&model, &mut twin, &Reading::NONE, &ALPHA);
    }
    let periods = fit_frame(&model, &mut twin, &Reading { frame: 6, ..good }, &ALPHA);
    // The same frame again, and an earlier one.
    assert_eq!(update(&model, &mut e, &good, &ALPHA), Health::Predicted);
    assert_eq!(
        update(&model, &mut e, &Reading { frame: 2, ..good }, &ALPHA),
        Health::Predicted
    );
    // Older than `max_age`.
    assert_eq!(
        update(
            &model,
            &mut e,
            &Reading {
                frame: 4,
                age: 0.06,
                ..good
            },
            &ALPHA,
        ),
        Health::Predicted
    );
    // Two markers, fewer than `min_sensors`.
    assert_eq!(
        update(
            &model,
            &mut e,
            &Reading {
                frame: 5,
                present: 0b11,
                ..good
            },
            &ALPHA,
        ),
        Health::Predicted
    );
    // A later frame is taken again.
    assert_eq!(
        fit_frame(&model, &mut e, &Reading { frame: 6, ..good }, &ALPHA),
        periods
    );
    let counts = e.counts();
    assert_eq!((counts.rejected_frames, counts.frames), (4, 2));
    assert_eq!(e.estimate(), twin.estimate());
}

/// Without frames the estimate holds the still arm, and is lost past the timeout.
#[test]
fn the_estimate_holds_then_is_lost_after_the_timeout() {
    for motion in [false, true] {
        holds_then_is_lost(motion);
    }
}

/// [`the_estimate_holds_then_is_lost_after_the_timeout`], with the model's motion if `motion`
/// (whose tracks are kept at now, not at the last frame's time).
fn holds_then_is_lost(motion: bool) {
    let (model, w, state) = designed(&ALPHA);
    let sensors = markers(10);
    let mut e = moving(&model, &sensors, &w, motion);
    hold(&model, &mut e, (&sensors, &ALPHA), &state, 321);
    // The last frame was taken at period 320 (0-based), and its fit ends some periods later:
    // `timeout` after it was taken, less a period, the estimate is still held.
    let fitting = settle(&model, &mut e, &ALPHA);
    let timeout = EstimatorSettings::<f64>::new(PERIOD).timeout;
    let held = (timeout / PERIOD).round() as u32 - 1 - fitting;
    for _ in 0..held {
        assert_eq!(
            update(&model, &mut e, &Reading::NONE, &ALPHA),
            Health::Predicted
        );
    }
    // The still design predicted 0.1 s on: measured 1.2e-8 m (1.2e-9 m with the model's
    // motion); 1e-7 is about 10× the larger.
    assert!(worst(e.estimate(), &state) < 1e-7);
    let mut lost = false;
    for _ in 0..3 {
        lost |= update(&model, &mut e, &Reading::NONE, &ALPHA) == Health::Lost;
    }
    assert!(lost);
}

/// Before its first frame the estimator knows only that the run starts on the straight arm at
/// rest: with the model's motion too, periods without frames (a sensor's latency, a first frame
/// lost) leave it there whatever the law's activations, in every period. (The model's motion
/// started from the straight arm before the first frame swung it to seven times the design's
/// curvature within three periods.)
#[test]
fn before_the_first_frame_the_estimate_stays_straight() {
    let (model, w, _) = designed(&ALPHA);
    for motion in [false, true] {
        let mut e = moving(&model, &markers(10), &w, motion);
        for k in 0..20 {
            let health = update(&model, &mut e, &Reading::NONE, &ALPHA);
            assert_eq!(health, Health::Predicted);
            // Only the stretch the activations hold moves the nodes, along the arm.
            let s = e.estimate();
            let bent = s.thetas.iter().chain(s.omegas.iter()).any(|&t| t != 0.0)
                || s.positions.iter().any(|p| p[1] != 0.0);
            assert!(!bent, "period {k}, motion {motion}");
        }
    }
}

/// A new design changes the shapes of a running estimate: the period it comes in takes no
/// observation (its frame is fitted from the next period on, the same frame's answer), so that
/// a board adopting a design in a control step carries the change alone; before the first
/// fitted frame a design takes nothing from the period.
#[test]
fn a_new_design_takes_the_place_of_the_periods_observation() {
    let (model, w, state) = designed(&ALPHA);
    let sensors = markers(10);
    let mut e = moving(&model, &sensors, &w, true);
    // Before the first frame: the frame in the design's period is observed at once.
    e.set_design(&model, &w);
    update(&model, &mut e, &read(&model, &sensors, &state, 0), &ALPHA);
    assert!(e.observed && e.fitting());
    settle(&model, &mut e, &ALPHA);
    assert_eq!(e.counts().frames, 1);
    // A running estimate: the design's period waits, the next observes.
    let (_, other, _) = designed(&[0.3, 0.1, 0.0, 0.2, 0.4, 0.0, 0.1, 0.0, 0.0, 0.5, 0.1, 0.2]);
    e.set_design(&model, &other);
    let health = update(&model, &mut e, &read(&model, &sensors, &state, 1), &ALPHA);
    assert_eq!(health, Health::Predicted);
    assert!(!e.observed && e.fitting());
    update(&model, &mut e, &Reading::NONE, &ALPHA);
    assert!(e.observed);
    let periods = 2 + settle(&model, &mut e, &ALPHA);
    assert_eq!(e.counts().frames, 2);
    // The frame's fit took a period more than a frame's at most.
    assert!(periods <= MOST_PERIODS + 1, "{periods}");
}

#[test]
fn missing_frames_are_counted() {
    let (model, w, state) = designed(&ALPHA);
    let sensors = markers(10);
    let mut e = estimator(&model, &sensors, &w);
    for frame in [0, 1, 4, 9] {
        fit_frame(
            &model,
            &mut e,
            &read(&model, &sensors, &state, frame),
            &ALPHA,
        );
    }
    assert_eq!(e.counts().missed_frames, 2 + 4);
}

#[test]
fn bad_sensors_and_settings_are_refused() {
    let (model, _, _) = designed(&ALPHA);
    let mut e = Estimator::<f64, N>::EMPTY;
    let settings = EstimatorSettings::new(PERIOD);
    let none = Sensors {
        count: 0,
        ..markers(10)
    };
    assert_eq!(
        e.init(&model, Some(&none), settings),
        Err(EstimatorError::Count)
    );
    let mut beyond = markers(10);
    beyond.places[2] = 0.25;
    assert_eq!(
        e.init(&model, Some(&beyond), settings),
        Err(EstimatorError::Place)
    );
    let mut unordered = strain_sensors(10);
    unordered.places.swap(2, 3);
    assert_eq!(
        e.init(&model, Some(&unordered), settings),
        Err(EstimatorError::Place)
    );
    let noiseless = Sensors {
        noise: [0.0, 0.0],
        ..markers(10)
    };
    assert_eq!(
        e.init(&model, Some(&noiseless), settings),
        Err(EstimatorError::Setting)
    );
    let never = EstimatorSettings {
        timeout: f64::NAN,
        ..settings
    };
    assert_eq!(
        e.init(&model, Some(&markers(10)), never),
        Err(EstimatorError::Setting)
    );
}
