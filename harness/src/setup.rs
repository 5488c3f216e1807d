//! A scenario resolved once into the parts a run's pieces take: the controller's model and
//! law, the phases' schedule, the plant's configuration, the loop's clock and what stands
//! between plant and controller. [`crate::run`] resolves its scenario at the start and hands
//! each piece its part; a controller node or a board's bridge started on its own resolves the
//! scenario file it is given in the same way, so every process works from the same parts.

use controller::ArmParams;
use controller::design::Task;
use controller::estimate::{EstimatorSettings, MAX_SENSORS, SensorKind, Sensors};
use controller::integral::IntegralSettings;
use controller::law::LawSettings;
use plant::{Damping, Disc, PlantConfig};

use crate::scenario::{ActuatorSpec, DiscSpec, Scenario, SensingModel, SensingSpec, SensorSpec};

/// A scenario's parts.
#[derive(Clone, Debug)]
pub struct Setup {
    /// The scenario's name: the outputs' and the figures' title.
    pub name: String,
    /// The controller.
    pub controller: ControllerSetup,
    /// The phases, in order.
    pub schedule: Schedule,
    /// The plant: the controller's arm with the scenario's `[plant]` factors, its step, its
    /// damping and its disc.
    pub plant: PlantConfig,
    /// The loop's timing.
    pub clock: Clock,
    /// The sensors between the plant's state and the controller.
    pub sensor: SensorSpec,
    /// The muscles' actuation between the controller's answer and the plant.
    pub actuator: ActuatorSpec,
    /// The plant-side sensors of `[sensing]` (the controller's view of them is in
    /// [`ControllerSetup::sensing`]).
    pub sensing: SensingSpec,
    /// The disc the grasp touches, as the summary and the figures show it (the plant's is in
    /// [`Setup::plant`]).
    pub disc: Option<DiscSpec>,
}

/// What the controller is: the same in process, in a controller node and (but for its
/// muscle profiles' cut) on a board.
#[derive(Clone, Debug, PartialEq)]
pub struct ControllerSetup {
    /// The controller's model of the arm: nominal but for the scenario's muscle strength and
    /// Hill's law (see [`ArmParams::nominal`]).
    pub arm: ArmParams,
    /// The scale of both muscle groups' `n_max` that `arm` has (a board builds its own model
    /// from it).
    pub strength: f64,
    /// The law's settings (the scenario's couple weight).
    pub law: LawSettings<f64>,
    /// Elements of the controller's model, one of [`crate::grid::GRIDS`].
    pub grid: usize,
    /// How the controller sees the arm.
    pub sensing: Sensing,
    /// The integral action's settings, if it is on (`[integral]`).
    pub integral: Option<IntegralSettings<f64>>,
    /// The tip's trim's gain, s⁻¹, if it is on (`[integral] tip_gain`).
    pub tip_gain: Option<f64>,
    /// PIL: whether the board re-designs anytime (`redesign`, resolved).
    pub anytime: bool,
}

/// How the controller sees the arm.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Sensing {
    /// The plant's state, as the law reads it (full sensing).
    State,
    /// The plant's state, fitted onto the estimator's shapes (full sensing with `estimate`).
    Shapes(EstimatorSettings<f64>),
    /// A sensors' reading, through the estimator.
    Sensors(Sensors<f64>, EstimatorSettings<f64>),
}

/// The phases: when each starts and what it designs for.
#[derive(Clone, Debug, PartialEq)]
pub struct Schedule {
    phases: Vec<(f64, Task<f64>)>,
}

/// The loop's timing, from the scenario's period, step and duration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Clock {
    /// The control period, s.
    pub control_period: f64,
    /// Plant steps per control period.
    pub hold: u64,
    /// Control periods in the run.
    pub periods: u64,
}

impl Setup {
    /// Resolves a validated scenario.
    pub fn of(scenario: &Scenario) -> Self {
        let controller = ControllerSetup::of(scenario);
        let plant = PlantConfig {
            arm: scenario.plant.arm(&controller.arm),
            elements: crate::ELEMENTS,
            dt: scenario.dt,
            damping: Damping::Uniform {
                rate: scenario.damping * scenario.plant.damping,
            },
            disc: scenario.disc.map(|d| Disc {
                stiffness: scenario.contact_stiffness,
                damping: scenario.contact_damping,
                ..Disc::new(d.centre, d.radius)
            }),
            ..PlantConfig::default()
        };
        Self {
            name: scenario.name.clone(),
            controller,
            schedule: Schedule::of(scenario),
            plant,
            clock: Clock {
                control_period: scenario.control_period,
                hold: (scenario.control_period / scenario.dt).round() as u64,
                periods: (scenario.duration / scenario.control_period).round() as u64,
            },
            sensor: scenario.sensor,
            actuator: scenario.actuator,
            sensing: scenario.sensing.clone(),
            disc: scenario.disc,
        }
    }
}

impl ControllerSetup {
    /// The controller of a scenario.
    pub fn of(scenario: &Scenario) -> Self {
        let arm = ArmParams::nominal(scenario.muscle_strength, scenario.hill);
        Self {
            sensing: Sensing::of(scenario, arm.rest_length),
            arm,
            strength: scenario.muscle_strength,
            law: LawSettings {
                couple_weight: scenario.couple_weight,
                ..LawSettings::default()
            },
            grid: scenario.controller_elements,
            anytime: scenario.anytime_redesign(),
            tip_gain: scenario
                .integral
                .trims()
                .then_some(scenario.integral.tip_gain),
            integral: scenario.integral.enabled.then_some(IntegralSettings {
                gain: scenario.integral.gain,
                period: scenario.control_period,
                damping: scenario.damping,
            }),
        }
    }
}

/// The least noise the estimator assumes of a sensor said to be exact: a marker's
/// coordinates (m), an angle (rad), a mean curvature (m⁻¹), a stretch.
const NOISE_FLOORS: [f64; 4] = [1e-6, 1e-5, 1e-3, 1e-5];

impl Sensing {
    /// Whether the controller gets a sensors' reading rather than the plant's state.
    pub fn reads(&self) -> bool {
        matches!(self, Self::Sensors(..))
    }

    /// The controller's view of a scenario's sensors, on its model's arm of rest length
    /// `length` (m), where it places them.
    fn of(scenario: &Scenario, length: f64) -> Self {
        let spec = &scenario.sensing;
        let period = scenario.control_period;
        let mut settings = EstimatorSettings::new(period);
        settings.timeout = spec.timeout;
        settings.acceleration = spec.acceleration;
        settings.motion = spec.motion;
        // Integral action on sensors: the estimator learns the arm's scales at the gain.
        if scenario.integral.enabled {
            settings.adaptation = scenario.integral.gain;
        }
        // A frame `latency` old is on time; two periods more are the reading's rounding.
        settings.max_age = settings.max_age.max(spec.latency + 2.0 * period);
        let (kind, noise) = match spec.model {
            SensingModel::Full if spec.estimate => return Self::Shapes(settings),
            SensingModel::Full => return Self::State,
            SensingModel::Markers => (
                SensorKind::Marker,
                [
                    spec.position_noise.max(NOISE_FLOORS[0]),
                    spec.angle_noise.max(NOISE_FLOORS[1]),
                ],
            ),
            SensingModel::Strain => (
                SensorKind::Strain,
                [
                    spec.curvature_noise.max(NOISE_FLOORS[2]),
                    spec.stretch_noise.max(NOISE_FLOORS[3]),
                ],
            ),
        };
        settings.shape_error = [spec.position_shape_error, spec.curvature_shape_error];
        let mut places = [0.0; MAX_SENSORS];
        for (p, f) in places.iter_mut().zip(spec.fractions()) {
            *p = f * length;
        }
        let sensors = Sensors {
            kind,
            count: spec.count,
            places,
            second: match kind {
                SensorKind::Marker => spec.angles,
                SensorKind::Strain => spec.stretch,
            },
            noise,
        };
        Self::Sensors(sensors, settings)
    }
}

impl Schedule {
    /// The phases of a validated scenario (a grasp phase has its disc).
    fn of(scenario: &Scenario) -> Self {
        let task = |reach: Option<_>| match (reach, scenario.disc) {
            (Some(target), _) => Task::reach(target),
            (None, Some(d)) => Task::grasp(d.centre, d.radius),
            (None, None) => unreachable!("validated: a grasp phase has a disc"),
        };
        Self {
            phases: scenario
                .phases
                .iter()
                .map(|p| (p.start, task(p.reach)))
                .collect(),
        }
    }

    /// The number of phases.
    pub fn len(&self) -> usize {
        self.phases.len()
    }

    /// Whether there are no phases (never, for a validated scenario).
    pub fn is_empty(&self) -> bool {
        self.phases.is_empty()
    }

    /// When phase `p` starts, s.
    pub fn start(&self, p: usize) -> f64 {
        self.phases[p].0
    }

    /// The design task of phase `p`.
    pub fn task(&self, p: usize) -> Task<f64> {
        self.phases[p].1
    }

    /// The phase in force at time `t` (s).
    pub fn phase_at(&self, t: f64) -> usize {
        self.phases
            .iter()
            .rposition(|&(start, _)| start <= t + 1e-12)
            .unwrap_or(0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_scenarios_resolve_to_their_parts() {
        let r = Setup::of(&Scenario::reach());
        assert_eq!((r.clock.periods, r.clock.hold), (4000, 100));
        assert_eq!(r.schedule.phase_at(1.999), 0);
        assert_eq!(r.schedule.phase_at(2.0), 1);
        assert_eq!(r.schedule.task(1), Task::reach([0.0, 0.04]));
        assert_eq!(
            r.plant.arm, r.controller.arm,
            "the plant is the model by default"
        );
        let g = Scenario::parse(include_str!("../../scenarios/grasp.toml")).unwrap();
        let g = Setup::of(&g);
        assert!(matches!(g.schedule.task(0), Task::Grasp(_)));
        assert!(g.plant.disc.is_some() && g.disc.is_some());
        let p = Scenario::parse(include_str!("../../scenarios/reach-paper.toml")).unwrap();
        let p = ControllerSetup::of(&p);
        let table = ArmParams::default().muscles;
        assert_eq!(
            (p.arm.muscles.longitudinal_max_stress, p.strength),
            (1.5 * table.longitudinal_max_stress, 1.5)
        );
    }

    /// A `[sensing]` table reaches the estimator: the sensors at their places on the model's
    /// arm, the noise, the process noise, the shapes' errors (a default kept) and the
    /// prediction; a negative shapes' error is refused.
    #[test]
    fn the_sensing_table_sets_the_estimator() {
        let text = |extra: &str| {
            format!(
                "duration = 1.0\n[sensing]\nmodel = \"strain\"\ncount = 4\n\
                 curvature_noise = 0.5\nacceleration = 1e-3\n{extra}\n\
                 [[phases]]\nstart = 0.0\nreach = [0.1, 0.1]\n"
            )
        };
        let scenario = Scenario::parse(&text("curvature_shape_error = 0.25")).unwrap();
        let Sensing::Sensors(sensors, settings) = Setup::of(&scenario).controller.sensing else {
            panic!("strain sensors");
        };
        let length = ArmParams::default().rest_length;
        assert_eq!(sensors.kind, SensorKind::Strain);
        assert_eq!(
            &sensors.places[..4],
            &[0.25, 0.5, 0.75, 1.0].map(|f| f * length)
        );
        assert_eq!((sensors.noise[0], settings.acceleration), (0.5, 1e-3));
        let defaults = EstimatorSettings::<f64>::new(1e-3).shape_error;
        assert_eq!(settings.shape_error, [defaults[0], 0.25]);
        // The model's motion by default; `motion = false` leaves the rate that decays.
        assert!(settings.motion);
        let scenario = Scenario::parse(&text("motion = false")).unwrap();
        let Sensing::Sensors(_, settings) = Setup::of(&scenario).controller.sensing else {
            panic!("strain sensors");
        };
        assert!(!settings.motion);
        let err = Scenario::parse(&text("position_shape_error = -1.0")).unwrap_err();
        assert!(
            err.to_string().contains("sensing.position_shape_error"),
            "{err}"
        );
    }
}
