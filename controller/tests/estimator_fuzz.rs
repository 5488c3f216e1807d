//! The board's estimator (`Estimator<f32, 25>`, on markers and on strain sensors) on seeded
//! random readings: frame numbers, presence masks and ages of any value, sensor values of
//! every scale with NaN, ±∞, huge and subnormal ones among plausible ones, and activations
//! anywhere in [0, 1], with a phase switch midway. No panic; the estimate finite after every
//! period; every frame presented is accounted for (fitted, refused, skipped, or still being
//! fitted), and some are fitted.

use controller::ArmParams;
use controller::estimate::{
    Estimator, EstimatorSettings, MAX_SENSORS, Reading, SensorKind, Sensors, basis,
};
use controller::law::{Controller, LawSettings};
use controller::model::{Model, Strains};
use proptest::prelude::*;

const N: usize = 25;

/// A small seeded generator (xorshift64*), so that a case's readings follow from its seed.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    /// Uniform in [0, 1).
    fn unit(&mut self) -> f32 {
        (self.next() >> 40) as f32 / (1u64 << 24) as f32
    }

    /// A value a sensor might send: `plausible` moved by up to `spread` most often, else one
    /// of the special or extreme ones.
    fn value(&mut self, plausible: f32, spread: f32) -> f32 {
        match self.next() % 32 {
            0 => f32::NAN,
            1 => f32::INFINITY,
            2 => f32::NEG_INFINITY,
            3 => f32::MAX,
            4 => f32::MIN_POSITIVE / 4.0,
            5 => 1e30 * (self.unit() - 0.5),
            _ => plausible + spread * (self.unit() - 0.5),
        }
    }

    /// A frame number after the newest so far `last` (the next, or a few missed), or
    /// repeated, behind, or anywhere.
    fn frame(&mut self, last: u32) -> u32 {
        match self.next() % 16 {
            0 => self.next() as u32,
            1 => last,
            2 => last.saturating_sub(1),
            _ => last.saturating_add(1 + (self.next() % 3) as u32),
        }
    }

    /// An age: mostly on time, else late, negative or not a number.
    fn age(&mut self) -> f32 {
        match self.next() % 8 {
            0 => f32::NAN,
            1 => -1e-3,
            2 => 0.2,
            _ => 0.0,
        }
    }
}

fn sensors(kind: SensorKind, second: bool) -> Sensors<f32> {
    let mut places = [0.0; MAX_SENSORS];
    for (k, p) in places.iter_mut().enumerate().take(10) {
        *p = 0.02 * (k + 1) as f32;
    }
    Sensors {
        kind,
        count: 10,
        places,
        second,
        noise: [1.5e-4, 1e-3],
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn random_readings_never_break_the_estimator(
        seed in any::<u64>(),
        strain in any::<bool>(),
        second in any::<bool>(),
    ) {
        let model = Model::<f32, N>::new(&ArmParams::default().for_board()).unwrap();
        let kind = if strain { SensorKind::Strain } else { SensorKind::Marker };
        // Strain sensors that read the stretch need the stretch shapes (the host's build).
        let second = second && (basis::STRETCHES > 0 || !strain);
        let mut e = Box::new(Estimator::<f32, N>::EMPTY);
        let mut law = Box::new(Controller::<f32, N>::new(
            &ArmParams::default().for_board(),
            LawSettings::default(),
        ).unwrap());
        e.init(&model, Some(&sensors(kind, second)), EstimatorSettings::new(1e-3)).unwrap();
        let mut rng = Rng(seed | 1);
        let places = sensors(kind, second).places;
        let (mut last, mut presented) = (0u32, 0u32);
        for k in 0..300 {
            if k == 150 {
                // A phase switch mid-run, with a fit perhaps under way.
                e.set_design(&model, &Strains::rest());
            }
            let mut reading = Reading::NONE;
            if rng.next() % 3 == 0 {
                reading.frame = rng.frame(last);
                last = last.max(reading.frame);
                reading.present = (rng.next() as u32) & 0xffff;
                reading.age = rng.age();
                // Near the straight arm: a marker at (s, 0), a span's curvature about
                // zero and its stretch about one; the spreads reach well past the arm.
                for (values, &s) in reading.values.iter_mut().zip(&places) {
                    *values = if strain {
                        [rng.value(0.0, 80.0), rng.value(1.0, 0.2), rng.value(0.0, 1.0)]
                    } else {
                        [rng.value(s, 0.1), rng.value(0.0, 0.2), rng.value(0.0, 2.0)]
                    };
                }
                presented += u32::from(reading.present != 0);
            }
            e.update(&model, &reading);
            let u = core::array::from_fn(|_| rng.unit());
            // The law's Hill factors at the estimate, as the loop gives them.
            law.step(e.estimate());
            e.actuated(&model, &u, law.muscle_couples());
            let s = e.estimate();
            let finite = s.positions.iter().chain(&s.velocities).flatten()
                .chain(&s.thetas).chain(&s.omegas).all(|v| v.is_finite());
            prop_assert!(finite, "period {}: a non-finite estimate", k);
        }
        let c = e.counts();
        let settled = c.frames + c.rejected_frames + c.skipped_frames;
        // Up to two frames may still be in the queue: one being fitted, one waiting.
        prop_assert!(settled <= presented && presented - settled <= 2, "{:?} of {}", c, presented);
        prop_assert!(e.fitting() || settled == presented, "{:?} of {}", c, presented);
        // The plausible frames reached the fit (about a third are fitted).
        prop_assert!(c.frames > 0, "{:?} of {}", c, presented);
    }
}
