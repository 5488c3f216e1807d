//! Seeded random arm states for fuzzing the `f32` law as the firmware runs it
//! (`Controller<f32, 100>`, Hill on): realistic shapes and motions with perturbations of every
//! scale, the same with entries replaced by the values that break arithmetic, and states of
//! arbitrary magnitudes. Shared by the `fuzz` example (10⁶ states and more) and the test that
//! CI runs (`tests/fuzz.rs`).

use controller::ArmParams;
use controller::design::{self, DesignSettings, Task};
use controller::law::{ArmState, Controller, LawSettings, Strains};
use controller::qp::QpStatus;

/// Elements of the arm (the firmware's N).
pub const N: usize = controller::ELEMENTS;

/// The kinds of state, in the order of [`Kind::ALL`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A smoothly bent arm in motion, every entry perturbed by noise of a random scale
    /// (1e-7 to 1e-1 in the entry's unit).
    Realistic,
    /// A realistic state with 1 to 20 entries replaced by NaN, ±∞, ±1e30, ±f32::MAX,
    /// subnormals or zero.
    Special,
    /// Every entry a random sign times 10^U(−40, 38).
    Wild,
}

impl Kind {
    /// All kinds.
    pub const ALL: [Kind; 3] = [Kind::Realistic, Kind::Special, Kind::Wild];
}

/// xorshift64*: a small, seedable, reproducible generator.
pub struct Rng(u64);

impl Rng {
    /// A generator from `seed` (any value).
    pub fn new(seed: u64) -> Self {
        Self(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1)
    }

    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f32 {
        (self.next() >> 40) as f32 / (1u64 << 24) as f32
    }

    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.unit()
    }

    /// Uniform in 0..n.
    pub fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// The values that break arithmetic.
const SPECIAL: [f32; 10] = [
    f32::NAN,
    f32::INFINITY,
    f32::NEG_INFINITY,
    1e30,
    -1e30,
    f32::MAX,
    f32::MIN,
    1e-40,
    -1e-40,
    0.0,
];

/// Entry `at` (of the 6N scalars: x, y, vx, vy, θ, ω, each over the N points) of `s`.
fn entry(s: &mut ArmState<f32, N>, at: usize) -> &mut f32 {
    let (field, j) = (at / N, at % N);
    match field {
        0 => &mut s.positions[j][0],
        1 => &mut s.positions[j][1],
        2 => &mut s.velocities[j][0],
        3 => &mut s.velocities[j][1],
        4 => &mut s.thetas[j],
        _ => &mut s.omegas[j],
    }
}

/// A bent arm in motion: curvature `k0 + k1 s` (m⁻¹) with |κ| up to 60 m⁻¹, stretch 0.85–1.1,
/// velocities up to 1 m/s and angular velocities up to 30 rad/s, smoothly varying.
fn realistic(rng: &mut Rng) -> ArmState<f32, N> {
    let ds = 0.2 / N as f32;
    let (k0, k1) = (rng.range(-30.0, 30.0), rng.range(-150.0, 150.0));
    let stretch = rng.range(0.85, 1.1);
    let speed = 10f32.powf(rng.range(-4.0, 0.0));
    let (vx, vy, spin) = (
        rng.range(-1.0, 1.0),
        rng.range(-1.0, 1.0),
        rng.range(-30.0, 30.0),
    );
    let mut s = ArmState::ZERO;
    let (mut x, mut y, mut theta) = (0.0f32, 0.0f32, 0.0f32);
    for j in 0..N {
        let at = (j as f32 + 0.5) * ds;
        theta += (k0 + k1 * at) * ds;
        x += stretch * ds * theta.cos();
        y += stretch * ds * theta.sin();
        let along = (j + 1) as f32 / N as f32;
        s.positions[j] = [x, y];
        s.thetas[j] = theta;
        s.velocities[j] = [speed * vx * along, speed * vy * along];
        s.omegas[j] = speed * spin * along;
    }
    let noise = 10f32.powf(rng.range(-7.0, -1.0));
    for at in 0..6 * N {
        *entry(&mut s, at) += noise * rng.range(-1.0, 1.0);
    }
    s
}

/// One state of `kind`.
pub fn state(kind: Kind, rng: &mut Rng) -> ArmState<f32, N> {
    match kind {
        Kind::Realistic => realistic(rng),
        Kind::Special => {
            let mut s = realistic(rng);
            for _ in 0..1 + rng.below(20) {
                let at = rng.below(6 * N);
                *entry(&mut s, at) = SPECIAL[rng.below(SPECIAL.len())];
            }
            s
        }
        Kind::Wild => {
            let mut s = ArmState::ZERO;
            for at in 0..6 * N {
                let sign = if rng.unit() < 0.5 { -1.0 } else { 1.0 };
                *entry(&mut s, at) = sign * 10f32.powf(rng.range(-40.0, 38.0));
            }
            s
        }
    }
}

/// The firmware's controller (f32, N = 100, Hill on), and the desired strains of the reach
/// experiment's two targets (designed in f32 on its model), to alternate between.
pub fn setup() -> (Box<Controller<f32, N>>, [Box<Strains<f32, N>>; 2]) {
    let mut law = Box::new(Controller::EMPTY);
    law.init(&ArmParams::default(), LawSettings::default())
        .expect("the default arm's parameters are valid");
    let settings = DesignSettings {
        starts: 1,
        ..DesignSettings::default()
    };
    let targets = [[0.10, 0.12], [0.0, 0.04]].map(|target| {
        Box::new(design::design(law.model(), Task::reach(target), &settings).strains)
    });
    (law, targets)
}

/// What a batch of states found.
#[derive(Clone, Debug, Default)]
pub struct Tally {
    /// States stepped, per kind.
    pub states: [u64; 3],
    /// Answers per QP status: converged, iteration cap, non-finite input (or another).
    pub statuses: [u64; 3],
    /// The most QP iterations of one step.
    pub max_iterations: u32,
    /// The smallest and largest activation seen.
    pub range: [f32; 2],
    /// Answers with a non-finite or out-of-box activation, a non-finite error norm, or more
    /// iterations than the cap.
    pub failures: u64,
    /// The index of the first failing state.
    pub first_failure: Option<u64>,
}

/// Steps `law` on `count` states from `seed`, kinds in turn, switching targets every 1000.
pub fn run(
    law: &mut Controller<f32, N>,
    targets: &[Box<Strains<f32, N>>; 2],
    seed: u64,
    count: u64,
) -> Tally {
    let mut rng = Rng::new(seed);
    let cap = LawSettings::<f32>::default().qp.max_iterations;
    let mut tally = Tally {
        range: [f32::INFINITY, f32::NEG_INFINITY],
        ..Tally::default()
    };
    for k in 0..count {
        if k % 1000 == 0 {
            let _ = law.set_target(&targets[(k / 1000 % 2) as usize]);
        }
        let kind = Kind::ALL[(k % 3) as usize];
        let act = law.step(&state(kind, &mut rng));
        tally.states[(k % 3) as usize] += 1;
        tally.statuses[match act.status {
            QpStatus::Converged => 0,
            QpStatus::IterationCap => 1,
            // Non-finite input, and any status added later.
            _ => 2,
        }] += 1;
        tally.max_iterations = tally.max_iterations.max(act.iterations);
        for &u in &act.activations {
            tally.range = [tally.range[0].min(u), tally.range[1].max(u)];
        }
        let ok = act
            .activations
            .iter()
            .all(|u| u.is_finite() && (0.0..=1.0).contains(u))
            && act.error_norm.is_finite()
            && act.iterations <= cap;
        if !ok {
            tally.failures += 1;
            tally.first_failure.get_or_insert(k);
        }
    }
    tally
}
