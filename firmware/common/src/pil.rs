//! The board's side of processor-in-the-loop runs, the same on every board with a
//! [`Mailbox`] and on the host (where tests drive it): each request the host's bridge writes
//! is handled in place and answered ([`Board::handle`]).
//!
//! A step request whose phase is new first re-designs for the phase's task on board
//! (`Controller::redesign`, with the host's design settings, so that the two make the same
//! design up to single precision); the answer carries the re-design with its instruction
//! count, and the step's own count. Counts come from a [`Counter`] restarted before each
//! counted region, so that they depend only on the instructions run, never on how long the
//! board waited for the host.

use controller::ArmParams;
use controller::design::{DesignSettings, DesignWorkspace, Task};
use controller::law::{Actuation, ArmState, Controller, LawSettings};
use wire::mailbox::{Answer, Code, Command, DesignMsg, Request, TaskKind, TaskMsg, UsageMsg};
use wire::{design_status_code, status_code};

use crate::sequence::Counter;

/// The controller on a grid of `N` elements, its re-design's work arrays and what it has
/// been told.
pub struct Board<'a, const N: usize> {
    law: &'a mut Controller<f32, N>,
    step: Step<N>,
    workspace: &'a mut DesignWorkspace<f32, N>,
    /// Whether the controller is set up ([`Command::Configure`] succeeded).
    configured: bool,
    /// The phase the controller's target belongs to (`None` before the first step).
    phase: Option<u32>,
}

/// The control step a board runs.
pub type Step<const N: usize> = fn(&mut Controller<f32, N>, &ArmState<f32, N>) -> Actuation<f32>;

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

impl<'a, const N: usize> Board<'a, N> {
    /// A board on the controller and work arrays of static storage.
    pub fn new(
        law: &'a mut Controller<f32, N>,
        workspace: &'a mut DesignWorkspace<f32, N>,
        step: Step<N>,
    ) -> Self {
        Self {
            law,
            step,
            workspace,
            configured: false,
            phase: None,
        }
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

    fn configure(&mut self, request: &Request<N>) -> Code {
        let s = &request.settings;
        let arm = ArmParams::nominal(s.strength, s.hill != 0).for_board();
        let settings = LawSettings {
            couple_weight: request.settings.couple_weight,
            ..LawSettings::default()
        };
        self.configured = self.law.init(&arm, settings).is_ok();
        self.phase = None;
        if self.configured {
            Code::Ok
        } else {
            Code::InvalidSettings
        }
    }

    fn step(&mut self, request: &Request<N>, counter: &mut impl Counter, answer: &mut Answer) {
        if self.phase != Some(request.phase) {
            answer.design = self.redesign(&request.task, counter);
            self.phase = Some(request.phase);
        }
        counter.restart();
        let start = counter.instructions();
        let act = (self.step)(self.law, &request.state);
        answer.instructions = (counter.instructions() - start) as u32;
        answer.activations = act.activations;
        answer.error_norm = act.error_norm;
        answer.status = status_code(act.status);
        answer.iterations = act.iterations;
    }

    fn redesign(&mut self, task: &TaskMsg, counter: &mut impl Counter) -> DesignMsg {
        let task = match TaskKind::try_from(task.kind) {
            Ok(TaskKind::Grasp) => Task::grasp(task.point, task.radius),
            _ => Task::reach(task.point),
        };
        counter.restart();
        let start = counter.instructions();
        let d = self
            .law
            .redesign(task, &DesignSettings::default(), self.workspace);
        DesignMsg {
            done: 1,
            status: design_status_code(d.status),
            alpha: d.alpha,
            tip_distance: d.evaluation.tip_distance,
            iterations: d.iterations,
            instructions: (counter.instructions() - start) as u32,
        }
    }
}

#[cfg(test)]
mod tests {
    extern crate std;

    use std::boxed::Box;

    use controller::design::{DesignSettings, Task};
    use controller::law::LawSettings;
    use wire::mailbox::{Code, Command, SettingsMsg, TaskKind, TaskMsg, UsageMsg};

    use super::{Board, Next};
    use crate::reach_states::STATES;
    use crate::sequence::{Counter, ELEMENTS, Law, Workspace, init};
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
            _pad: 0,
            couple_weight,
            strength: 1.0,
        }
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
    /// exactly when the phase changes; set-up errors and unknown commands are refused.
    #[test]
    fn the_board_answers_as_the_host_controller() {
        let (mut law, mut workspace) = (Box::new(Law::EMPTY), Box::new(Workspace::EMPTY));
        let mut board = Board::new(&mut law, &mut workspace, super::Controller::step);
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
}
