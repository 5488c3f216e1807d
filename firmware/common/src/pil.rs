//! The board's side of processor-in-the-loop runs, the same on every board with a
//! [`Mailbox`] and on the host (where tests drive it): each request the host's bridge writes
//! is handled in place and answered ([`Board::handle`]).
//!
//! A step request whose phase is new re-designs for the phase's task on board, with the host's
//! design settings, so that the two make the same design up to single precision. The first phase's
//! design is made at once, before its first step (`Controller::redesign`: the board designs before
//! the loop starts, the plant waiting). A later phase's is, on a board with an anytime re-design
//! ([`Board::with_anytime`]), a [`Job`] the firmware runs in the time its periods leave
//! ([`crate::redesign`]) while the law keeps the last design; each design it hands over takes
//! effect at the next step, whose answer carries it with the periods since the phase began and the
//! re-design's instructions so far. Without one, every phase re-designs at once. The answer carries
//! the step's own count. With sensors (the set-up's [`SensingMsg`]) the law reads the estimator's
//! estimate after the request's reading, in the order of the host's controller: the design becomes
//! one of the estimator's shapes with the re-design, then each step updates the estimate, runs the
//! law on it and tells the estimator its activations; an estimate that is lost answers zero
//! activations and `wire::SENSING_LOST`. The step's count includes the estimator's, which the
//! answer also gives apart. With integral action (a firmware with the `integral` feature, and a
//! set-up that asks for it) the observer follows each step, as in the host's controller: the
//! model's force under the step's activations, the observer's update, its estimate the law's
//! disturbance from the next step on; on sensors, the estimator's learnt scales instead
//! (`controller::estimate::scales`, at the set-up's integral gain), the law's answer scaled by
//! their ratio (`controller::integral::scale_answer`). Its cost is in the step's count. Counts come
//! from a [`Counter`] restarted before each counted region, so that they depend only on the
//! instructions run, never on how long the board waited for the host.
//!
//! [`Mailbox`]: wire::mailbox::Mailbox
//! [`SensingMsg`]: wire::mailbox::SensingMsg

use controller::ArmParams;
use controller::design::{DesignSettings, DesignWorkspace, Task};
use controller::estimate::{
    Estimator, EstimatorError, EstimatorSettings, Health, Reading, Sensors,
};
use controller::groups::LONGITUDINAL;
#[cfg(feature = "integral")]
use controller::integral::{IntegralSettings, Observer, scale_answer};
use controller::law::{Actuation, ArmState, Controller, LawSettings, Strains};
#[cfg(feature = "integral")]
use controller::math::WRENCH;
use controller::model::{Activations, Model};
#[cfg(feature = "integral")]
use wire::IntegralMsg;
use wire::mailbox::{
    Answer, Code, Command, DesignMsg, IntegralSettingsMsg, Request, TaskKind, TaskMsg, UsageMsg,
};
use wire::{SENSING_LOST, design_status_code, status_code};

use crate::redesign::{Handoff, Job, Kind, Work};
use crate::sequence::Counter;
use crate::shared_model::{BoardModel, SharedModel};
#[cfg(feature = "trim")]
use crate::trim::BoardTrim;

/// The controller on a grid of `N` elements, its re-design's work arrays, its estimator if the
/// firmware has one, and what it has been told.
pub struct Board<'a, const N: usize, M = &'static SharedModel<f32, N>> {
    law: &'a mut BoardLaw<N, M>,
    workspace: &'a mut DesignWorkspace<f32, N>,
    step: Step<N, M>,
    eyes: Option<Eyes<'a, N>>,
    /// Whether the controller is set up ([`Command::Configure`] succeeded).
    configured: bool,
    /// Whether the law reads the estimate (sensors) rather than the request's state.
    estimating: bool,
    /// The phase the controller's target belongs to (`None` before the first step).
    phase: Option<u32>,
    /// Control periods since the phase's first step.
    periods: u32,
    /// Where an anytime re-design hands its designs over, if the firmware runs one.
    handoff: Option<&'a Handoff<N>>,
    /// Whether the set-up asked for anytime re-designs (else each is made at once).
    anytime: bool,
    /// A re-design for the firmware to start ([`Board::take_job`]).
    job: Option<Job>,
    /// The number of the last re-design asked for, or past it after a set-up: only that
    /// re-design's hand-overs take effect.
    current_job: u32,
    /// The number of the re-design the firmware took last ([`Board::take_job`]): the one
    /// running, if any.
    running_job: u32,
    /// The current re-design's instructions so far ([`Board::ran_job`]).
    job_instructions: u64,
    /// The integral action's observer, in static storage, if the firmware has one.
    #[cfg(feature = "integral")]
    observer: Option<&'a mut Observer<f32, N>>,
    /// Whether the set-up asked for integral action on the state (the observer).
    #[cfg(feature = "integral")]
    integrating: bool,
    /// Whether it asked for integral action on sensors (the estimator's scales).
    #[cfg(feature = "integral")]
    scaling: bool,
    /// The tip's trim, if the set-up asked for it.
    #[cfg(feature = "trim")]
    trim: Option<BoardTrim>,
}

/// A board's law: `f32`, holding its model in storage of its own (`M`, a [`BoardModel`]), which
/// an anytime re-design reads too.
pub type BoardLaw<const N: usize, M = &'static SharedModel<f32, N>> = Controller<f32, N, M>;

/// The law's control step a board runs.
pub type Step<const N: usize, M> = fn(&mut BoardLaw<N, M>, &ArmState<f32, N>) -> Actuation<f32>;

/// The estimator's set-up ([`Estimator::init`]).
pub type Init<const N: usize> = fn(
    &mut Estimator<f32, N>,
    &Model<f32, N>,
    Option<&Sensors<f32>>,
    EstimatorSettings<f32>,
) -> Result<(), EstimatorError>;

/// A new design among the estimator's shapes ([`Estimator::set_design`]).
pub type SetDesign<const N: usize> = fn(&mut Estimator<f32, N>, &Model<f32, N>, &Strains<f32, N>);

/// The estimator's period ([`Estimator::update`]): a reading in, the estimate predicted to now.
pub type Sense<const N: usize> =
    fn(&mut Estimator<f32, N>, &Model<f32, N>, &Reading<f32>) -> Health;

/// The estimator told the law's activations ([`Estimator::actuated`]).
pub type Actuated<const N: usize> =
    fn(&mut Estimator<f32, N>, &Model<f32, N>, &Activations<f32>, &[[f32; LONGITUDINAL]; N]);

/// A firmware's estimator: its storage and its functions, which the firmware names (and
/// compiles where it chooses), so that a firmware without one never instantiates them.
pub struct Eyes<'a, const N: usize> {
    /// The estimator, in static storage.
    pub estimator: &'a mut Estimator<f32, N>,
    /// Its set-up.
    pub init: Init<N>,
    /// A phase's design among its shapes.
    pub set_design: SetDesign<N>,
    /// Its update, each period.
    pub sense: Sense<N>,
    /// The law's activations, each period.
    pub actuated: Actuated<N>,
}

/// What [`Board::handle`] leaves to the board after answering.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Next {
    /// Wait for the next request.
    Wait,
    /// Stop: the run is over.
    Stop,
    /// Fault on purpose ([`Command::Fault`]).
    Fault,
}

impl<'a, const N: usize, M: BoardModel<N>> Board<'a, N, M> {
    /// A board on the controller and work arrays of static storage, running `step` (compiled
    /// where the firmware chooses, so that nothing else instantiates it), with `eyes` if the
    /// firmware has an estimator (without one it refuses a set-up with sensors).
    pub fn new(
        law: &'a mut BoardLaw<N, M>,
        workspace: &'a mut DesignWorkspace<f32, N>,
        step: Step<N, M>,
        eyes: Option<Eyes<'a, N>>,
    ) -> Self {
        Self {
            law,
            workspace,
            step,
            eyes,
            configured: false,
            estimating: false,
            phase: None,
            periods: 0,
            handoff: None,
            anytime: false,
            job: None,
            current_job: 0,
            running_job: 0,
            job_instructions: 0,
            #[cfg(feature = "integral")]
            observer: None,
            #[cfg(feature = "integral")]
            integrating: false,
            #[cfg(feature = "integral")]
            scaling: false,
            #[cfg(feature = "trim")]
            trim: None,
        }
    }

    /// The board with integral action: `observer`, in static storage, is set up afresh by
    /// each [`Command::Configure`] that asks for it.
    #[cfg(feature = "integral")]
    pub fn with_integral(mut self, observer: &'a mut Observer<f32, N>) -> Self {
        self.observer = Some(observer);
        self
    }

    /// The board with an anytime re-design: with a set-up that asks for it, a phase after the
    /// first becomes a [`Job`] for the firmware ([`Board::take_job`]), whose designs arrive
    /// through `handoff` (a set-up that does not re-designs at once).
    ///
    /// # Safety
    /// [`Board::handle`] runs in a context that preempts the one running the jobs
    /// ([`crate::redesign::run`] on `handoff`), never the other way round; and it is handed
    /// a set-up ([`Command::Configure`]) only while no job runs, for a job reads the law's
    /// model ([`Board::model`]) in place, which a set-up rebuilds.
    #[allow(unsafe_code)]
    pub unsafe fn with_anytime(mut self, handoff: &'a Handoff<N>) -> Self {
        self.handoff = Some(handoff);
        self
    }

    /// The job to start, if any: a re-design a step asked for since the last call, or else a
    /// move of the tip's trim that is due, if the period leaves `room` for the rest strains it
    /// starts from, which go into `workspace` (the background's, idle). A job runs on
    /// [`Board::model`], and its results take effect as they arrive.
    pub fn take_job(&mut self, workspace: &mut DesignWorkspace<f32, N>, room: bool) -> Option<Job> {
        if let Some(job) = self.job.take() {
            self.running_job = job.number;
            return Some(job);
        }
        #[cfg(feature = "trim")]
        if let Some(trim) = &mut self.trim {
            let work = trim.take_move(self.law, workspace, room)?;
            return Some(Job {
                number: self.current_job,
                work,
            });
        }
        let _ = (workspace, room);
        None
    }

    /// The number of the re-design now wanted: one running with another number is stale (a
    /// phase switch or a set-up since), and the firmware may end it ([`crate::redesign::run`]).
    pub fn current_job(&self) -> u32 {
        self.current_job
    }

    /// Counts `instructions` more of the running re-design (the firmware's slices of it), if
    /// it is the current one: the slices a re-design left behind by a phase switch or a
    /// set-up runs before the next can start count in that one's latency, not in its
    /// instructions.
    pub fn ran_job(&mut self, instructions: u64) {
        if self.running_job == self.current_job {
            self.job_instructions += instructions;
        }
    }

    /// The law's model, which a re-design runs on.
    pub fn model(&self) -> &Model<f32, N> {
        self.law.model()
    }

    /// Handles `request` in place; `usage` measures the memory for [`Command::Stop`].
    pub fn handle(
        &mut self,
        request: &Request<N>,
        counter: &mut impl Counter,
        usage: impl FnOnce() -> UsageMsg,
    ) -> (Answer, Next) {
        let mut answer = Answer {
            seq: request.seq,
            ..Answer::EMPTY
        };
        let next = match Command::try_from(request.command) {
            Ok(Command::Configure) => {
                answer.code = self.configure(request).into();
                Next::Wait
            }
            Ok(Command::Step) if self.configured => {
                self.step(request, counter, &mut answer);
                Next::Wait
            }
            Ok(Command::Stop) => {
                answer.usage = usage();
                Next::Stop
            }
            Ok(Command::Fault) => Next::Fault,
            Ok(Command::Echo) => Next::Wait,
            Ok(Command::Step) | Err(_) => {
                answer.code = Code::UnknownCommand.into();
                Next::Wait
            }
        };
        (answer, next)
    }

    /// Out of line: the set-up's temporaries (the arm's parameters, the model's) then take no
    /// room in the step's frame.
    #[inline(never)]
    fn configure(&mut self, request: &Request<N>) -> Code {
        let s = &request.settings;
        let arm = ArmParams::nominal_in::<f32>(s.strength, s.hill != 0).for_board();
        let settings = LawSettings {
            couple_weight: request.settings.couple_weight,
            ..LawSettings::default()
        };
        self.configured = false;
        let Ok(mut sensing) = s.sensing.sensors() else {
            return Code::InvalidSettings;
        };
        if settings.validate().is_err() {
            return Code::InvalidSettings;
        }
        // SAFETY: no re-design runs on the model (with an anytime one, `Board::with_anytime`'s
        // contract), and the law does not step while its board handles a request.
        #[allow(unsafe_code)]
        let built = unsafe { self.law.model_store().init(&arm) };
        if built
            .and_then(|()| self.law.init_on_model(settings))
            .is_err()
        {
            return Code::InvalidSettings;
        }
        let integral = s.integral.gain != 0.0;
        if let Some((sensors, settings)) = &mut sensing {
            let Some(eyes) = &mut self.eyes else {
                return Code::NoEstimator;
            };
            // On sensors the integral action is the estimator's scales, learnt at its gain
            // (as the host's set-up has it).
            if integral {
                if !cfg!(feature = "integral") {
                    return Code::NoIntegral;
                }
                settings.adaptation = s.integral.gain as f32;
            }
            let model = self.law.model();
            if (eyes.init)(eyes.estimator, model, Some(sensors), *settings).is_err() {
                return Code::InvalidSettings;
            }
        }
        // The trim runs on the state, its moves in the anytime background.
        if s.integral.tip_gain != 0.0 {
            if !cfg!(feature = "trim") {
                return Code::NoTrim;
            }
            if sensing.is_some() || !(s.integral.tip_gain.is_finite() && s.integral.tip_gain > 0.0)
            {
                return Code::InvalidSettings;
            }
            if s.anytime == 0 || self.handoff.is_none() {
                return Code::NoAnytime;
            }
        }
        // The observer reads the state: on sensors it is not set up.
        let code = if sensing.is_some() {
            self.set_integral(&IntegralSettingsMsg::OFF)
        } else {
            self.set_integral(&s.integral)
        };
        if code != Code::Ok {
            return code;
        }
        #[cfg(feature = "integral")]
        {
            self.scaling = integral && sensing.is_some();
        }
        if s.anytime != 0 && self.handoff.is_none() {
            return Code::NoAnytime;
        }
        self.configured = true;
        self.estimating = sensing.is_some();
        self.phase = None;
        // A re-design still running from before takes no effect (its number is past).
        self.job = None;
        self.current_job = self.current_job.wrapping_add(1);
        self.anytime = s.anytime != 0;
        Code::Ok
    }

    /// Sets the observer up for `msg` (none when its gain is 0).
    #[cfg(feature = "integral")]
    fn set_integral(&mut self, msg: &IntegralSettingsMsg) -> Code {
        self.integrating = false;
        #[cfg(feature = "trim")]
        {
            self.trim = None;
        }
        if msg.gain == 0.0 {
            return Code::Ok;
        }
        let Some(observer) = &mut self.observer else {
            return Code::NoIntegral;
        };
        let positive = |v: f64| v.is_finite() && v > 0.0;
        if !(positive(msg.gain) && positive(msg.period) && positive(msg.damping)) {
            return Code::InvalidSettings;
        }
        **observer = Observer::new(IntegralSettings {
            gain: msg.gain as f32,
            period: msg.period as f32,
            damping: msg.damping as f32,
        });
        self.integrating = true;
        #[cfg(feature = "trim")]
        {
            self.trim = (msg.tip_gain > 0.0)
                .then(|| BoardTrim::new(msg.tip_gain as f32, msg.period as f32));
        }
        Code::Ok
    }

    /// No integral action in this firmware: a set-up that asks for it is refused.
    #[cfg(not(feature = "integral"))]
    fn set_integral(&mut self, msg: &IntegralSettingsMsg) -> Code {
        if msg.gain == 0.0 {
            Code::Ok
        } else {
            Code::NoIntegral
        }
    }

    /// The law's step on `state`, then the integral action's observer if it is on.
    fn law_step(&mut self, state: &ArmState<f32, N>, answer: &mut Answer) -> Actuation<f32> {
        let act = (self.step)(self.law, state);
        #[cfg(feature = "integral")]
        self.observe(state, &act.activations, answer);
        #[cfg(feature = "trim")]
        if let Some(trim) = &mut self.trim {
            trim.stepped(state.positions[N - 1], state.velocities[N - 1]);
            answer.integral.trim = f64::from(trim.largest());
            answer.integral.trim_latency = trim.latency();
        }
        #[cfg(not(feature = "integral"))]
        let _ = answer;
        act
    }

    /// The observer's update after a step that answered `activations` on `state`, if it is
    /// on. Out of line: its arrays (the model's force, the observer's own) then take the
    /// period's stack only while it runs, not under the step's.
    #[cfg(feature = "integral")]
    #[inline(never)]
    fn observe(
        &mut self,
        state: &ArmState<f32, N>,
        activations: &Activations<f32>,
        answer: &mut Answer,
    ) {
        let Some(observer) = self.observer.as_mut().filter(|_| self.integrating) else {
            return;
        };
        let mut force = [[0.0; WRENCH]; N];
        self.law.model_force(activations, &mut force);
        let r = observer.update(self.law.model(), state, &force);
        self.law.set_disturbance(Some(r));
        answer.integral = IntegralMsg {
            largest: f64::from(observer.largest()),
            resets: observer.resets(),
            ..IntegralMsg::ZERO
        };
    }

    fn step(&mut self, request: &Request<N>, counter: &mut impl Counter, answer: &mut Answer) {
        if self.phase == Some(request.phase) {
            self.periods += 1;
        } else {
            let first = self.phase.is_none();
            self.phase = Some(request.phase);
            self.periods = 0;
            let task = task_of(&request.task);
            #[cfg(feature = "trim")]
            if let Some(trim) = &mut self.trim {
                trim.switch(&task);
            }
            if self.anytime && !first {
                self.current_job = self.current_job.wrapping_add(1);
                self.job = Some(Job {
                    number: self.current_job,
                    work: Work::Design {
                        task,
                        starts: self.starts(&task),
                    },
                });
                self.job_instructions = 0;
            } else {
                answer.design = self.redesign(task, counter);
                #[cfg(feature = "trim")]
                if let Some(trim) = &mut self.trim {
                    trim.start(&answer.design.alpha);
                }
            }
        }
        counter.restart();
        let start = counter.instructions();
        self.adopt(answer);
        let estimating = self.estimating;
        #[cfg(feature = "integral")]
        let scaling = self.scaling;
        #[cfg(not(feature = "integral"))]
        let scaling = false;
        let act = if let Some(eyes) = self.eyes.as_mut().filter(|_| estimating) {
            let law = (&mut *self.law, self.step, scaling);
            step_on_estimate(law, eyes, &request.reading, (counter, start), answer)
        } else {
            Some(self.law_step(&request.state, answer))
        };
        answer.instructions = (counter.instructions() - start) as u32;
        answer.period_instructions = answer.instructions;
        let Some(act) = act else {
            answer.status = SENSING_LOST;
            return;
        };
        answer.activations = act.activations;
        answer.error_norm = act.error_norm;
        answer.status = status_code(act.status);
        answer.iterations = act.iterations;
    }

    /// The starts of an anytime re-design for `task`: with the tip's trim, a reach's first
    /// start only (from α = 0.25, the host's first), which the trim then continues on the arm
    /// in the background the other starts would take (at the table's strength they do not
    /// end within the 2 s phase); otherwise the default design settings'.
    fn starts(&self, task: &Task<f32>) -> usize {
        #[cfg(feature = "trim")]
        if self.trim.is_some() && matches!(task, Task::Reach(_)) {
            return 1;
        }
        let _ = task;
        DesignSettings::default().starts
    }

    /// Puts in effect the running re-design's design handed over since the last step, if
    /// any, and reports it in `answer`.
    fn adopt(&mut self, answer: &mut Answer) {
        let Some(handoff) = self.handoff.filter(|_| self.anytime) else {
            return;
        };
        let (law, eyes, job) = (&mut *self.law, &mut self.eyes, self.current_job);
        let estimating = self.estimating;
        #[cfg(feature = "trim")]
        let trim = &mut self.trim;
        // SAFETY: steps run in the context that preempts the re-design's
        // (`Board::with_anytime`'s contract).
        #[allow(unsafe_code)]
        let taken = unsafe {
            handoff.take(|staged| {
                if staged.job != job || staged.kind != Kind::Design {
                    #[cfg(feature = "trim")]
                    if let Some(t) = trim.as_mut().filter(|_| staged.job == job) {
                        t.adopt(staged, law);
                    }
                    return None;
                }
                let _ = law.set_target(&staged.strains);
                show_design(eyes, estimating, law.model(), &staged.strains);
                #[cfg(feature = "trim")]
                if let Some(t) = trim.as_mut().filter(|_| staged.last) {
                    t.start(&staged.alpha);
                }
                Some(DesignMsg {
                    done: 1,
                    status: design_status_code(staged.status),
                    alpha: staged.alpha,
                    tip_distance: staged.tip_distance,
                    iterations: staged.iterations,
                    instructions: self.job_instructions.min(u64::from(u32::MAX)) as u32,
                    latency: self.periods,
                    last: u32::from(staged.last),
                })
            })
        };
        if let Some(Some(design)) = taken {
            answer.design = design;
        }
    }

    fn redesign(&mut self, task: Task<f32>, counter: &mut impl Counter) -> DesignMsg {
        counter.restart();
        let start = counter.instructions();
        let d = self
            .law
            .redesign(task, &DesignSettings::default(), self.workspace);
        show_design(
            &mut self.eyes,
            self.estimating,
            self.law.model(),
            self.workspace.strains(),
        );
        DesignMsg {
            done: 1,
            status: design_status_code(d.status),
            alpha: d.alpha,
            tip_distance: d.evaluation.tip_distance,
            iterations: d.iterations,
            instructions: (counter.instructions() - start) as u32,
            latency: 0,
            last: 1,
        }
    }
}

/// Gives a new design's strains to the estimator, if the law reads its estimate.
fn show_design<const N: usize>(
    eyes: &mut Option<Eyes<'_, N>>,
    estimating: bool,
    model: &Model<f32, N>,
    strains: &Strains<f32, N>,
) {
    if let Some(eyes) = eyes.as_mut().filter(|_| estimating) {
        (eyes.set_design)(eyes.estimator, model, strains);
    }
}

/// The task a request names, in single precision.
fn task_of(task: &TaskMsg) -> Task<f32> {
    match TaskKind::try_from(task.kind) {
        Ok(TaskKind::Grasp) => Task::grasp(task.point, task.radius),
        _ => Task::reach(task.point),
    }
}

/// The estimator's update on `reading`, the law's `step` on its estimate (if `scaling`, its
/// answer scaled for an arm of the estimator's learnt scales), the estimator told the
/// activations; `None` if the estimate is lost (the answer's activations stay zero, the muscles
/// relaxed). The estimator's instructions since `start` (the step's count) go into `answer`,
/// with its counts.
fn step_on_estimate<const N: usize, M: BoardModel<N>>(
    (law, step, scaling): (&mut BoardLaw<N, M>, Step<N, M>, bool),
    eyes: &mut Eyes<'_, N>,
    reading: &Reading<f32>,
    (counter, start): (&mut impl Counter, u64),
    answer: &mut Answer,
) -> Option<Actuation<f32>> {
    let health = (eyes.sense)(eyes.estimator, law.model(), reading);
    let sensed = counter.instructions();
    answer.sensing = eyes.estimator.counts().into();
    if health == Health::Lost {
        answer.estimator_instructions = (sensed - start) as u32;
        return None;
    }
    let mut act = step(law, eyes.estimator.estimate());
    if scaling {
        scale_for_the_arm(law, eyes.estimator, &mut act, answer);
    }
    let stepped = counter.instructions();
    let couples = law.muscle_couples();
    (eyes.actuated)(eyes.estimator, law.model(), &act.activations, couples);
    answer.estimator_instructions = (sensed - start + counter.instructions() - stepped) as u32;
    Some(act)
}

/// The law's answer `act` scaled for an arm of the estimator's learnt scales
/// (`controller::integral::scale_answer`), reported in `answer`.
#[cfg(feature = "integral")]
fn scale_for_the_arm<const N: usize, M: BoardModel<N>>(
    law: &BoardLaw<N, M>,
    estimator: &Estimator<f32, N>,
    act: &mut Actuation<f32>,
    answer: &mut Answer,
) {
    let scales = estimator.scales();
    answer.integral = IntegralMsg {
        largest: f64::from(scale_answer(law, &scales, act)),
        resets: estimator.scale_resets(),
        scales: [scales.stiffness, scales.strength, scales.damping].map(f64::from),
        ..IntegralMsg::ZERO
    };
}

/// Without integral action the law's answer is the model's (the set-up refused it).
#[cfg(not(feature = "integral"))]
fn scale_for_the_arm<const N: usize, M: BoardModel<N>>(
    _: &BoardLaw<N, M>,
    _: &Estimator<f32, N>,
    _: &mut Actuation<f32>,
    _: &mut Answer,
) {
}

#[cfg(test)]
mod tests {
    extern crate std;

    use std::boxed::Box;

    use controller::design::{DesignSettings, Task};
    use controller::estimate::{
        Estimator, EstimatorSettings, MAX_SENSORS, Reading, SensorKind, Sensors, basis,
    };
    use controller::law::{ArmState, Controller, LawSettings};
    use wire::mailbox::{
        Code, Command, IntegralSettingsMsg, SensingMsg, SettingsMsg, TaskKind, TaskMsg, UsageMsg,
    };

    use controller::math::WRENCH;
    use controller::model::MUSCLES;

    use super::{Board, BoardLaw, Eyes, Next};
    use crate::reach_states::STATES;
    use crate::redesign::{Handoff, Work, run};
    use crate::sequence::{Counter, ELEMENTS, Law, Workspace, init};
    use crate::shared_model::SharedModel;
    use wire::SENSING_LOST;
    use wire::mailbox::Request;

    type BoardRequest = Request<ELEMENTS>;

    /// Counts calls: every region costs 10 "instructions", so a count shows a region ran.
    struct Ticks(u64);

    impl Counter for Ticks {
        fn instructions(&mut self) -> u64 {
            self.0 += 10;
            self.0
        }
    }

    fn settings(couple_weight: f64) -> SettingsMsg {
        SettingsMsg {
            hill: 1,
            anytime: 0,
            couple_weight,
            strength: 1.0,
            integral: IntegralSettingsMsg::OFF,
            sensing: SensingMsg::STATE,
        }
    }

    /// A board in storage of its own (boxed: too large for a test's stack).
    struct Boxed {
        law: Box<BoardLaw<ELEMENTS>>,
        estimator: Box<Estimator<f32, ELEMENTS>>,
        workspace: Box<Workspace>,
    }

    impl Boxed {
        fn new() -> Self {
            // The model leaks: a board's is static.
            let model = Box::leak(Box::new(SharedModel::new()));
            Self {
                law: Box::new(Controller::holding(&*model)),
                estimator: Box::new(Estimator::EMPTY),
                workspace: Box::new(Workspace::EMPTY),
            }
        }

        /// The board, with the host's estimator if `eyes`.
        fn board(&mut self, eyes: bool) -> Board<'_, ELEMENTS> {
            let eyes = eyes.then_some(Eyes {
                estimator: &mut self.estimator,
                init: Estimator::init,
                set_design: Estimator::set_design,
                sense: Estimator::update,
                actuated: Estimator::actuated,
            });
            Board::new(&mut self.law, &mut self.workspace, Controller::step, eyes)
        }
    }

    /// Ten markers on the recorded arm's nodes 10, 20, …, 100, positions only.
    fn markers() -> SensingMsg {
        ten_sensors(SensorKind::Marker, false, [1.5e-4, 0.0])
    }

    /// Ten sensors of `kind` at the recorded arm's nodes 10, 20, …, 100 (a strain sensor's
    /// span ends there), reading the second quantity if `second`, with `noise`.
    fn ten_sensors(kind: SensorKind, second: bool, noise: [f64; 2]) -> SensingMsg {
        let mut places = [0.0; MAX_SENSORS];
        for (k, p) in places.iter_mut().enumerate().take(10) {
            *p = 0.02 * (k + 1) as f64;
        }
        let sensors = Sensors {
            kind,
            count: 10,
            places,
            second,
            noise,
        };
        SensingMsg::of(&sensors, &EstimatorSettings::new(1e-3))
    }

    /// Frame `frame` of [`markers`] on recorded state `k`, taken this period.
    fn marker_reading(k: usize, frame: u32) -> Reading<f32> {
        let mut reading = Reading::NONE;
        reading.frame = frame;
        reading.present = (1 << 10) - 1;
        for (m, values) in reading.values.iter_mut().enumerate().take(10) {
            let [x, y] = STATES[k].positions[10 * m + 9];
            *values = [x, y, 0.0];
        }
        reading
    }

    fn request(command: impl Into<u32>, seq: u64, phase: u32) -> Box<BoardRequest> {
        let mut r = Box::new(BoardRequest::EMPTY);
        r.command = command.into();
        r.seq = seq;
        r.phase = phase;
        r.settings = settings(LawSettings::<f32>::default().couple_weight);
        r.task = TaskMsg {
            kind: TaskKind::Reach.into(),
            point: [0.10, 0.12],
            radius: 0.0,
        };
        r.state = STATES[0].clone();
        r
    }

    fn usage() -> UsageMsg {
        UsageMsg {
            stack_high_water_bytes: 7,
            ram_used_bytes: 9,
        }
    }

    /// The board's answers are the host's f32 controller's, bit for bit, with a re-design
    /// exactly when the phase changes; set-up errors, sensors (this board has no estimator)
    /// and unknown commands are refused.
    #[test]
    fn the_board_answers_as_the_host_controller() {
        let mut storage = Boxed::new();
        let mut board = storage.board(false);
        let mut ticks = Ticks(0);
        let (early, next) = board.handle(&request(Command::Step, 0, 0), &mut ticks, usage);
        assert_eq!(
            (early.code, next),
            (u32::from(Code::UnknownCommand), Next::Wait)
        );
        let mut bad = request(Command::Configure, 0, 0);
        bad.settings = settings(f64::NAN);
        assert_eq!(
            board.handle(&bad, &mut ticks, usage).0.code,
            u32::from(Code::InvalidSettings)
        );
        // This firmware has no estimator: sensors are refused.
        let mut sensing = request(Command::Configure, 0, 0);
        sensing.settings.sensing = markers();
        assert_eq!(
            board.handle(&sensing, &mut ticks, usage).0.code,
            u32::from(Code::NoEstimator)
        );
        let configure = request(Command::Configure, 0, 0);
        let ok = u32::from(Code::Ok);
        assert_eq!(board.handle(&configure, &mut ticks, usage).0.code, ok);

        let (mut host, mut host_ws) = (Box::new(Law::EMPTY), Box::new(Workspace::EMPTY));
        assert!(init(&mut host));
        let task = Task::reach([0.10, 0.12]);
        let design = host.redesign(task, &DesignSettings::default(), &mut host_ws);
        for (k, phase) in [(0, 0), (1, 0), (2, 1)] {
            let mut step = request(Command::Step, k, phase);
            step.state = STATES[k as usize].clone();
            let (answer, next) = board.handle(&step, &mut ticks, usage);
            assert_eq!((answer.code, answer.seq, next), (ok, k, Next::Wait));
            // A new phase re-designs first (phase 1 asks for the same target here, so the
            // host's one design still applies).
            assert_eq!(answer.design.done, u32::from(k != 1), "state {k}");
            if answer.design.done == 1 {
                assert_eq!(answer.design.alpha, design.alpha);
                assert_eq!(answer.design.instructions, 10);
                if k == 2 {
                    host.redesign(task, &DesignSettings::default(), &mut host_ws);
                }
            }
            let act = host.step(&STATES[k as usize]);
            assert_eq!(answer.activations, act.activations);
            assert_eq!(answer.error_norm.to_bits(), act.error_norm.to_bits());
            assert_eq!(answer.iterations, act.iterations);
            assert_eq!(answer.instructions, 10);
        }
        let (stop, next) = board.handle(&request(Command::Stop, 9, 0), &mut ticks, usage);
        assert_eq!((stop.usage, next), (usage(), Next::Stop));
        let fault = board.handle(&request(Command::Fault, 9, 0), &mut ticks, usage);
        assert_eq!(fault.1, Next::Fault);
        assert_eq!(
            board
                .handle(&request(99u32, 9, 0), &mut ticks, usage)
                .0
                .code,
            u32::from(Code::UnknownCommand)
        );
    }

    /// With an anytime re-design the first phase still designs before its first step; a
    /// later phase keeps the last design and asks for a job, whose hand-overs take effect at
    /// the next step (the final one the host's one-go re-design, bit for bit, with the periods
    /// since the phase began and the job's instructions); a stale job's hand-over is dropped,
    /// and its slices are not counted in the next job's instructions.
    #[test]
    fn with_an_anytime_redesign_the_law_keeps_its_design_until_the_job_hands_over() {
        let handoff = Box::new(Handoff::<ELEMENTS>::new());
        let mut storage = Boxed::new();
        // SAFETY: one thread: the job below runs between the board's steps.
        #[allow(unsafe_code)]
        let mut board = unsafe { storage.board(false).with_anytime(&handoff) };
        let mut ticks = Ticks(0);
        let ok = u32::from(Code::Ok);
        let mut configure = request(Command::Configure, 0, 0);
        configure.settings.anytime = 1;
        assert_eq!(board.handle(&configure, &mut ticks, usage).0.code, ok);
        let (mut host, mut host_ws) = (Box::new(Law::EMPTY), Box::new(Workspace::EMPTY));
        assert!(init(&mut host));
        let settings = DesignSettings::default();
        let (first, mouth) = (Task::reach([0.10, 0.12]), Task::reach([0.0, 0.04]));
        host.redesign(first, &settings, &mut host_ws);
        let mut step = |board: &mut Board<'_, ELEMENTS>, k: u64, phase: u32| {
            let mut r = request(Command::Step, k, phase);
            r.state = STATES[k as usize].clone();
            if phase == 1 {
                r.task.point = [0.0, 0.04];
            }
            let (answer, _) = board.handle(&r, &mut ticks, usage);
            assert_eq!((answer.code, answer.seq), (ok, k));
            answer
        };
        let a = step(&mut board, 0, 0);
        assert_eq!((a.design.done, a.design.latency, a.design.last), (1, 0, 1));
        // The background's workspace, which only a trim's move would write.
        let mut spare = Box::new(Workspace::EMPTY);
        assert!(board.take_job(&mut spare, true).is_none());
        // The switch: the law answers on the first design, and a job is asked for.
        for k in 1..3 {
            let a = step(&mut board, k, 1);
            assert_eq!(a.design.done, 0);
            assert_eq!(a.activations, host.step(&STATES[k as usize]).activations);
        }
        let job = board.take_job(&mut spare, true).unwrap();
        let starts = DesignSettings::default().starts;
        assert_eq!(
            job.work,
            Work::Design {
                task: mouth,
                starts
            }
        );
        assert!(board.take_job(&mut spare, true).is_none());
        // A hand-over from another job is not this phase's design.
        // SAFETY: as above.
        #[allow(unsafe_code)]
        unsafe {
            handoff.put(|s| s.job = 7)
        };
        assert_eq!(step(&mut board, 3, 1).design.done, 0);
        host.step(&STATES[3]);
        let model = board.model().clone();
        let mut ws = Box::new(Workspace::EMPTY);
        let mut fields = Box::new([[[0.0; WRENCH]; ELEMENTS]; MUSCLES]);
        // SAFETY: as above.
        #[allow(unsafe_code)]
        unsafe {
            run(&model, &job, (&mut ws, &mut fields), &handoff, &|| false)
        };
        board.ran_job(1234);
        let d = host.redesign(mouth, &settings, &mut host_ws);
        let a = step(&mut board, 4, 1);
        assert_eq!((a.design.done, a.design.last), (1, 1));
        assert_eq!((a.design.latency, a.design.instructions), (3, 1234));
        assert_eq!(a.design.alpha, d.alpha);
        assert_eq!(a.design.iterations, d.iterations);
        assert_eq!(a.activations, host.step(&STATES[4]).activations);
        assert_eq!(step(&mut board, 5, 1).design.done, 0);
        // After a new set-up a job from before takes no effect, even one with the number
        // the next job gets.
        let reset = board.handle(&configure, &mut Ticks(0), usage);
        assert_eq!(reset.0.code, ok);
        step(&mut board, 6, 0);
        step(&mut board, 7, 1);
        let next = board.take_job(&mut spare, true).unwrap();
        assert!(next.number > job.number);
        // SAFETY: as above.
        #[allow(unsafe_code)]
        unsafe {
            handoff.put(|s| s.job = job.number)
        };
        assert_eq!(step(&mut board, 8, 1).design.done, 0);
        // A phase switch while `next` runs: its slices count in the new job's latency, not
        // in its instructions.
        step(&mut board, 9, 0);
        board.ran_job(500);
        let last = board.take_job(&mut spare, true).unwrap();
        board.ran_job(77);
        // SAFETY: as above.
        #[allow(unsafe_code)]
        unsafe {
            handoff.put(|s| {
                s.job = last.number;
                s.last = true;
            })
        };
        let a = step(&mut board, 10, 0);
        assert_eq!((a.design.done, a.design.last), (1, 1));
        assert_eq!((a.design.instructions, a.design.latency), (77, 1));
    }

    /// The host's f32 law and estimator on `markers()`, the scales learnt at `adaptation`
    /// (s⁻¹, 0: not), the first reach target designed and among the estimator's shapes.
    fn host_on_markers(adaptation: f32) -> (Box<Law>, Box<Estimator<f32, ELEMENTS>>) {
        let (mut host, mut host_ws) = (Box::new(Law::EMPTY), Box::new(Workspace::EMPTY));
        assert!(init(&mut host));
        let mut estimator = Box::new(Estimator::<f32, ELEMENTS>::EMPTY);
        let (sensors, mut settings) = markers().sensors().unwrap().unwrap();
        settings.adaptation = adaptation;
        estimator
            .init(host.model(), Some(&sensors), settings)
            .unwrap();
        host.redesign(
            Task::reach([0.10, 0.12]),
            &DesignSettings::default(),
            &mut host_ws,
        );
        estimator.set_design(host.model(), host_ws.strains());
        (host, estimator)
    }

    /// With markers the board answers as the host's f32 controller on the host's f32
    /// estimator, bit for bit, in the host controller's order (the design a shape at the
    /// re-design; update, step, activations told), and counts the estimator apart; once no
    /// frame has come for the estimator's timeout, it answers zero activations and
    /// `SENSING_LOST`. A set-up with an unknown sensing kind is refused.
    #[test]
    fn with_markers_the_board_answers_as_the_host_estimator_and_law() {
        let mut storage = Boxed::new();
        let mut board = storage.board(true);
        let mut ticks = Ticks(0);
        let mut configure = request(Command::Configure, 0, 0);
        configure.settings.sensing = SensingMsg {
            kind: 9,
            ..markers()
        };
        let refused = u32::from(Code::InvalidSettings);
        assert_eq!(board.handle(&configure, &mut ticks, usage).0.code, refused);
        let ok = u32::from(Code::Ok);
        // Strain sensors that read the stretch: refused where the controller is built without
        // the stretch shapes, as the firmware is (`cargo test -p firmware-common`), taken
        // where it has them (the workspace's build, with the harness's features).
        configure.settings.sensing = ten_sensors(SensorKind::Strain, true, [0.5, 1e-3]);
        let stretch = if basis::STRETCHES == 0 { refused } else { ok };
        assert_eq!(board.handle(&configure, &mut ticks, usage).0.code, stretch);
        configure.settings.sensing = markers();
        assert_eq!(board.handle(&configure, &mut ticks, usage).0.code, ok);

        let (mut host, mut estimator) = host_on_markers(0.0);
        for k in 0..6 {
            let mut step = request(Command::Step, k as u64, 0);
            step.state = ArmState::ZERO;
            step.reading = marker_reading(k, k as u32);
            let (answer, _) = board.handle(&step, &mut ticks, usage);
            estimator.update(host.model(), &step.reading);
            let act = host.step(estimator.estimate());
            estimator.actuated(host.model(), &act.activations, host.muscle_couples());
            assert_eq!(answer.activations, act.activations, "state {k}");
            assert_eq!(answer.error_norm.to_bits(), act.error_norm.to_bits());
            assert_eq!(answer.sensing, estimator.counts().into());
            // Ticks: four reads after the step's start, two of them ending the estimator's parts.
            assert_eq!(
                (answer.instructions, answer.estimator_instructions),
                (40, 20)
            );
        }
        // No frame for longer than the timeout (0.1 s at 1 ms): lost, relaxed.
        let mut last = None;
        for k in 6..120u64 {
            let mut step = request(Command::Step, k, 0);
            step.reading = Reading::NONE;
            last = Some(board.handle(&step, &mut ticks, usage).0);
            estimator.update(host.model(), &step.reading);
        }
        let lost = last.unwrap();
        assert_eq!((lost.status, lost.activations), (SENSING_LOST, [0.0; 12]));
        // Frames every period, each fitted over several: some fitted, the rest skipped.
        let counts = estimator.counts();
        assert_eq!(lost.sensing, counts.into());
        assert_eq!(counts.frames + counts.skipped_frames, 6);
        assert!(counts.frames > 0);
    }

    /// With markers and integral action the board learns the arm's scales as the host's f32
    /// estimator does, at the set-up's integral gain, and scales the law's answer by them as the
    /// host does: the answers and the scales bit for bit, the observer not needed (nor set
    /// up).
    #[cfg(feature = "integral")]
    #[test]
    fn with_markers_and_integral_action_the_board_learns_the_scales_as_the_host() {
        use controller::integral::scale_answer;

        let mut storage = Boxed::new();
        let mut board = storage.board(true);
        let mut ticks = Ticks(0);
        let mut configure = request(Command::Configure, 0, 0);
        configure.settings.sensing = markers();
        configure.settings.integral = IntegralSettingsMsg {
            gain: 20.0,
            period: 1e-3,
            damping: 8.0,
            tip_gain: 0.0,
        };
        let ok = u32::from(Code::Ok);
        assert_eq!(board.handle(&configure, &mut ticks, usage).0.code, ok);

        let (mut host, mut estimator) = host_on_markers(20.0);
        let mut moved = false;
        // A frame every eight periods, the arm jumping between the recorded states: the
        // frames correct the model's motion, and the scales move.
        for k in 0..64 {
            let mut step = request(Command::Step, k as u64, 0);
            if k % 8 == 0 {
                step.reading = marker_reading((k / 8) % STATES.len(), (k / 8) as u32);
            }
            let (answer, _) = board.handle(&step, &mut ticks, usage);
            estimator.update(host.model(), &step.reading);
            let mut act = host.step(estimator.estimate());
            scale_answer(&host, &estimator.scales(), &mut act);
            estimator.actuated(host.model(), &act.activations, host.muscle_couples());
            let s = estimator.scales();
            let scales = [s.stiffness, s.strength, s.damping].map(f64::from);
            assert_eq!(answer.activations, act.activations, "period {k}");
            assert_eq!(answer.integral.scales, scales, "period {k}");
            moved |= scales != [1.0; 3];
        }
        assert!(moved, "{:?}", estimator.scales());
    }

    /// With integral action the board answers as the host's f32 law followed by its f32
    /// observer, bit for bit, the observer set up from the request's settings; a firmware
    /// board without an observer refuses the set-up.
    #[cfg(feature = "integral")]
    #[test]
    fn with_integral_action_the_board_answers_as_the_host_law_and_observer() {
        use controller::integral::{IntegralSettings, Observer};
        use controller::math::WRENCH;

        let integral = IntegralSettingsMsg {
            gain: 20.0,
            period: 1e-3,
            damping: 8.0,
            tip_gain: 0.0,
        };
        let mut storage = Boxed::new();
        let mut configure = request(Command::Configure, 0, 0);
        configure.settings.integral = integral;
        let mut ticks = Ticks(0);
        let refused = storage.board(false).handle(&configure, &mut ticks, usage).0;
        assert_eq!(refused.code, u32::from(Code::NoIntegral));
        let mut observer = Box::new(Observer::new(IntegralSettings {
            gain: 0.0,
            period: 0.0,
            damping: 0.0,
        }));
        let mut board = storage.board(false).with_integral(&mut observer);
        let ok = u32::from(Code::Ok);
        assert_eq!(board.handle(&configure, &mut ticks, usage).0.code, ok);

        let (mut host, mut host_ws) = (Box::new(Law::EMPTY), Box::new(Workspace::EMPTY));
        assert!(init(&mut host));
        host.redesign(
            Task::reach([0.10, 0.12]),
            &DesignSettings::default(),
            &mut host_ws,
        );
        let mut host_observer = Observer::<f32, ELEMENTS>::new(IntegralSettings {
            gain: 20.0,
            period: 1e-3,
            damping: 8.0,
        });
        for k in 0..STATES.len().min(6) {
            let mut step = request(Command::Step, k as u64, 0);
            step.state = STATES[k].clone();
            let (answer, _) = board.handle(&step, &mut ticks, usage);
            let act = host.step(&STATES[k]);
            let mut force = [[0.0; WRENCH]; ELEMENTS];
            host.model_force(&act.activations, &mut force);
            let r = host_observer.update(host.model(), &STATES[k], &force);
            host.set_disturbance(Some(r));
            assert_eq!(answer.activations, act.activations, "state {k}");
            assert_eq!(
                answer.integral.largest,
                f64::from(host_observer.largest()),
                "state {k}"
            );
        }
        // From the second state on the observer estimates, and the law cancels it.
        assert!(host_observer.largest() > 0.0);
    }

    /// With the tip's trim the board makes a move as a background job, from the rest strains
    /// of the step's law, only where the period leaves room for them, one at a time and none
    /// sooner than `trim::PERIODS` periods after the last's state; its design takes effect at
    /// the next step, the move the host's f32 trim makes bit for bit. A move from before a
    /// phase switch takes no effect, and a set-up without the anytime background is refused.
    #[cfg(feature = "trim")]
    #[test]
    fn with_the_trim_the_board_moves_as_the_host_trim() {
        use controller::design::shooting;
        use controller::integral::{IntegralSettings, Observer};
        use controller::trim::{PERIODS, TipTrim};

        let settings = IntegralSettings {
            gain: 20.0,
            period: 1e-3,
            damping: 8.0,
        };
        let mut configure = request(Command::Configure, 0, 0);
        configure.settings.integral = IntegralSettingsMsg {
            gain: 20.0,
            period: 1e-3,
            damping: 8.0,
            tip_gain: 12.0,
        };
        let (mut storage, handoff) = (Boxed::new(), Handoff::new());
        let mut observer = Box::new(Observer::new(settings));
        let (mut ticks, ok) = (Ticks(0), u32::from(Code::Ok));
        let mut board = storage.board(false).with_integral(&mut observer);
        let refused = board.handle(&configure, &mut ticks, usage).0.code;
        assert_eq!(refused, u32::from(Code::NoAnytime));
        configure.settings.anytime = 1;
        // SAFETY: one thread: the jobs below run between the board's steps.
        #[allow(unsafe_code)]
        let mut board = unsafe { board.with_anytime(&handoff) };
        assert_eq!(board.handle(&configure, &mut ticks, usage).0.code, ok);

        // The host: the f32 law, its observer, and the trim with its own work arrays.
        let (mut host, mut host_ws) = (Box::new(Law::EMPTY), Box::new(Workspace::EMPTY));
        assert!(init(&mut host));
        let first = Task::reach([0.10, 0.12]);
        let d = host.redesign(first, &DesignSettings::default(), &mut host_ws);
        let mut host_observer = Observer::<f32, ELEMENTS>::new(settings);
        let mut host_trim = TipTrim::new(12.0, 1e-3);
        host_trim.start(&d.alpha, [0.10, 0.12]);
        // The arm held still, bent 5 % less than the design: its tip settled centimetres off.
        let mut bent = host_ws.strains().clone();
        bent.kappa.iter_mut().for_each(|k| *k *= 0.95);
        let held = shooting::rest_state(host.model(), &bent);
        let mut fields = Box::new([[[0.0; WRENCH]; ELEMENTS]; MUSCLES]);
        let (mut spare, mut board_fields) = (Box::new(Workspace::EMPTY), fields.clone());
        let mut step = |board: &mut Board<'_, ELEMENTS>, k: usize, phase: u32| {
            let mut r = request(Command::Step, k as u64, phase);
            r.state = held.clone();
            board.handle(&r, &mut ticks, usage).0
        };
        let mut host_step = |host: &mut Law, _: usize| {
            let act = host.step(&held);
            let mut force = [[0.0; WRENCH]; ELEMENTS];
            host.model_force(&act.activations, &mut force);
            let r = host_observer.update(host.model(), &held, &force);
            host.set_disturbance(Some(r));
            act.activations
        };
        let (r, v) = (held.positions[ELEMENTS - 1], held.velocities[ELEMENTS - 1]);

        assert_eq!(step(&mut board, 0, 0).activations, host_step(&mut host, 0));
        assert!(board.take_job(&mut spare, false).is_none(), "no room");
        let job = board.take_job(&mut spare, true).unwrap();
        assert!(matches!(job.work, Work::Trim(m) if m.periods == PERIODS));
        assert!(host.rest_strains(host_ws.strains_mut()));
        assert!(host_trim.update(host.model(), r, v, PERIODS, &mut host_ws, &mut fields));
        // One move at a time.
        assert_eq!(step(&mut board, 1, 0).activations, host_step(&mut host, 1));
        assert!(board.take_job(&mut spare, true).is_none());
        // SAFETY: as above.
        #[allow(unsafe_code)]
        unsafe {
            run(
                board.model(),
                &job,
                (&mut spare, &mut board_fields),
                &handoff,
                &|| false,
            )
        };
        let _ = host.set_target(host_ws.strains());
        let a = step(&mut board, 2, 0);
        assert_eq!(a.activations, host_step(&mut host, 2));
        assert_eq!(a.integral.trim_latency, 2);
        assert_eq!(a.integral.trim, f64::from(host_trim.largest()));
        assert!(a.integral.trim > 0.0);
        // The next move: from the state `PERIODS` after the last's.
        for k in 3..usize::try_from(PERIODS).unwrap() {
            assert_eq!(step(&mut board, k, 0).activations, host_step(&mut host, k));
            assert!(board.take_job(&mut spare, true).is_none(), "state {k}");
        }
        let k = usize::try_from(PERIODS).unwrap();
        step(&mut board, k, 0);
        let stale = board.take_job(&mut spare, true).unwrap();
        assert!(matches!(stale.work, Work::Trim(m) if m.periods == PERIODS));
        // A phase switch while it runs: the new phase's design is the next job, and the move
        // from before takes no effect.
        step(&mut board, k + 1, 1);
        let next = board.take_job(&mut spare, true).unwrap();
        // With the trim, a reach's re-design makes its first start only (the test's second
        // phase has the first's target).
        let starts = 1;
        assert_eq!(
            next.work,
            Work::Design {
                task: first,
                starts
            }
        );
        // SAFETY: as above.
        #[allow(unsafe_code)]
        unsafe {
            run(
                board.model(),
                &stale,
                (&mut spare, &mut board_fields),
                &handoff,
                &|| false,
            )
        };
        let a = step(&mut board, k + 2, 1);
        assert_eq!((a.integral.trim_latency, a.design.done), (0, 0));
    }
}
