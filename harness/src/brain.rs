//! The controller's side of the loop, the same in process and in the controller node: the
//! static designs of the scenario's phases (re-planned on board), and the law that answers
//! each state with activations.

use controller::design::DesignWorkspace;
use controller::design::Task;
use controller::design::{self, Design, DesignSettings};
use controller::estimate::{Estimator, Health};
use controller::integral::{Observer, scale_answer};
use controller::law::Controller;
use controller::math::WRENCH;
use controller::model::{MUSCLES, Model};
use controller::trim::{PERIODS, TipTrim};

use crate::ELEMENTS;
use crate::setup::{ControllerSetup, Schedule, Sensing};
use crate::wire::{ActuationMsg, CountsMsg, IntegralMsg, SENSING_LOST, StateMsg, status_code};

/// The static design of every phase of `schedule` for `controller`'s arm, on a grid of `N`
/// elements.
pub fn designs<const N: usize>(
    controller: &ControllerSetup,
    schedule: &Schedule,
) -> Vec<Design<f64, N>> {
    let model = Model::<f64, N>::new(&controller.arm).expect("a validated scenario's arm");
    (0..schedule.len())
        .map(|p| design::design(&model, schedule.task(p), &DesignSettings::default()))
        .collect()
}

/// The controller on a grid of `N` elements (by default the plant's): the law with the
/// phase's target.
pub struct Brain<const N: usize = ELEMENTS> {
    schedule: Schedule,
    designs: Vec<Design<f64, N>>,
    law: Controller<f64, N>,
    phase: Option<usize>,
    eyes: Eyes<N>,
    integral: Integral<N>,
    /// The tip's trim, which reach phases run.
    trim: Option<Box<Trimming<N>>>,
}

/// The tip's trim, the design at its activations, and its moves' latency.
struct Trimming<const N: usize> {
    trim: TipTrim<f64>,
    workspace: DesignWorkspace<f64, N>,
    /// Control periods from a move's state to its design's effect (0 before one in the
    /// phase).
    latency: u32,
}

/// The integral action the brain runs (docs/MODEL.md §8).
enum Integral<const N: usize> {
    /// None: the paper's law.
    Off,
    /// On the state: the observer on its momentum.
    Observer(Box<Observer<f64, N>>),
    /// On sensors: the scales the estimator learns.
    Scales,
}

/// How the brain sees the arm ([`Sensing`]).
enum Eyes<const N: usize> {
    /// The message's state.
    State,
    /// The message's state fitted onto the estimator's shapes.
    Shapes(Box<Estimator<f64, N>>),
    /// The message's reading, through the estimator.
    Sensors(Box<Estimator<f64, N>>),
}

impl<const N: usize> Brain<N> {
    /// Designs the phases and builds the law.
    pub fn new(controller: &ControllerSetup, schedule: &Schedule) -> Self {
        Self::with_designs(controller, schedule, designs(controller, schedule))
    }

    /// Builds the law for designs already made (one per phase of `schedule`).
    pub fn with_designs(
        controller: &ControllerSetup,
        schedule: &Schedule,
        designs: Vec<Design<f64, N>>,
    ) -> Self {
        let law = Controller::new(&controller.arm, controller.law).expect("validated scenario");
        let estimator = |sensors, settings| {
            let mut e = Box::new(Estimator::EMPTY);
            e.init(law.model(), sensors, settings)
                .expect("a validated scenario's sensors");
            e
        };
        let eyes = match &controller.sensing {
            Sensing::State => Eyes::State,
            Sensing::Shapes(settings) => Eyes::Shapes(estimator(None, *settings)),
            Sensing::Sensors(sensors, settings) => {
                Eyes::Sensors(estimator(Some(sensors), *settings))
            }
        };
        Self {
            designs,
            schedule: schedule.clone(),
            law,
            phase: None,
            eyes,
            integral: match controller.integral {
                None => Integral::Off,
                Some(_) if controller.sensing.reads() => Integral::Scales,
                Some(s) => Integral::Observer(Box::new(Observer::new(s))),
            },
            trim: (controller.tip_gain.zip(controller.integral)).map(|(k, s)| {
                Box::new(Trimming {
                    trim: TipTrim::new(k, s.period),
                    workspace: DesignWorkspace::EMPTY,
                    latency: 0,
                })
            }),
        }
    }

    /// The phases' designs.
    pub fn designs(&self) -> &[Design<f64, N>] {
        &self.designs
    }

    /// Answers one state (a non-finite state gets the last good activations and status 2).
    pub fn answer(&mut self, msg: &StateMsg<N>) -> ActuationMsg {
        let phase = if msg.time.is_finite() {
            self.schedule.phase_at(msg.time)
        } else {
            self.phase.unwrap_or(0)
        };
        if self.phase != Some(phase) {
            let design = &self.designs[phase].strains;
            // A finite design always converts.
            let _ = self.law.set_target(design);
            if let Eyes::Shapes(e) | Eyes::Sensors(e) = &mut self.eyes {
                e.set_design(self.law.model(), design);
            }
            if let (Some(trim), Task::Reach(r)) = (&mut self.trim, self.schedule.task(phase)) {
                trim.trim.start(&self.designs[phase].alpha, r.target);
                trim.latency = 0;
            }
            self.phase = Some(phase);
        }
        let model = self.law.model();
        // The state is read in place, in the controller's own layout.
        let (state, counts, learnt) = match &mut self.eyes {
            Eyes::State => (&msg.state, CountsMsg::default(), None),
            Eyes::Shapes(e) => {
                let counts = e.counts().into();
                (e.fit_state(model, &msg.state), counts, None)
            }
            Eyes::Sensors(e) => {
                let health = e.update(model, &msg.reading);
                let counts = e.counts().into();
                if health == Health::Lost {
                    return ActuationMsg {
                        seq: msg.seq,
                        activations: [0.0; MUSCLES],
                        error_norm: 0.0,
                        status: SENSING_LOST,
                        iterations: 0,
                        instructions: 0,
                        estimator_instructions: 0,
                        period_instructions: 0,
                        sensing: counts,
                        integral: IntegralMsg::ZERO,
                    };
                }
                let learnt = (e.scales(), e.scale_resets());
                (e.estimate(), counts, Some(learnt))
            }
        };
        let mut act = self.law.step(state);
        let integral = match (&mut self.integral, learnt) {
            (Integral::Scales, Some((scales, resets))) => IntegralMsg {
                largest: scale_answer(&self.law, &scales, &mut act),
                resets,
                scales: [scales.stiffness, scales.strength, scales.damping],
                ..IntegralMsg::ZERO
            },
            (Integral::Observer(observer), _) => {
                let mut force = [[0.0; WRENCH]; N];
                self.law.model_force(&act.activations, &mut force);
                let r = observer.update(self.law.model(), state, &force);
                self.law.set_disturbance(Some(r));
                IntegralMsg {
                    largest: observer.largest(),
                    resets: observer.resets(),
                    ..IntegralMsg::ZERO
                }
            }
            _ => IntegralMsg::ZERO,
        };
        let (mut trimmed, mut trim_latency) = (0.0, 0);
        if let (Some(t), Task::Reach(_)) = (&mut self.trim, self.schedule.task(phase)) {
            let tip = (state.positions[N - 1], state.velocities[N - 1]);
            if self.law.trim((&mut t.trim, &mut t.workspace), tip.0, tip.1) {
                t.latency = PERIODS;
            }
            (trimmed, trim_latency) = (t.trim.largest(), t.latency);
        }
        if let Eyes::Sensors(e) = &mut self.eyes {
            e.actuated(
                self.law.model(),
                &act.activations,
                self.law.muscle_couples(),
            );
        }
        let integral = IntegralMsg {
            trim: trimmed,
            trim_latency,
            ..integral
        };
        ActuationMsg {
            seq: msg.seq,
            activations: act.activations,
            error_norm: act.error_norm,
            status: status_code(act.status),
            iterations: act.iterations,
            instructions: 0,
            estimator_instructions: 0,
            period_instructions: 0,
            sensing: counts,
            integral,
        }
    }
}
