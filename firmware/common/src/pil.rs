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
use controller::design::{DesignSettings, Task};
use controller::law::LawSettings;
use wire::mailbox::{Answer, DesignMsg, Request, TaskMsg, UsageMsg, code, command};
use wire::{design_status_code, status_code};

use crate::sequence::{Counter, ELEMENTS, Law, Workspace};

/// The request of an arm of [`ELEMENTS`] elements.
pub type BoardRequest = Request<ELEMENTS>;

/// The controller, its re-design's work arrays and what it has been told.
pub struct Board<'a> {
    law: &'a mut Law,
    workspace: &'a mut Workspace,
    /// Whether the controller is set up ([`command::CONFIGURE`] succeeded).
    configured: bool,
    /// The phase the controller's target belongs to (`None` before the first step).
    phase: Option<u32>,
}

/// What [`Board::handle`] leaves to the board after answering.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Next {
    /// Wait for the next request.
    Wait,
    /// Stop: the run is over.
    Stop,
    /// Fault on purpose ([`command::FAULT`]).
    Fault,
}

impl<'a> Board<'a> {
    /// A board on the controller and work arrays of static storage.
    pub fn new(law: &'a mut Law, workspace: &'a mut Workspace) -> Self {
        Self {
            law,
            workspace,
            configured: false,
            phase: None,
        }
    }

    /// Handles `request` in place; `usage` measures the memory for [`command::STOP`].
    pub fn handle(
        &mut self,
        request: &BoardRequest,
        counter: &mut impl Counter,
        usage: impl FnOnce() -> UsageMsg,
    ) -> (Answer, Next) {
        let mut answer = Answer {
            seq: request.seq,
            ..Answer::EMPTY
        };
        let next = match request.command {
            command::CONFIGURE => {
                answer.code = self.configure(request);
                Next::Wait
            }
            command::STEP if self.configured => {
                self.step(request, counter, &mut answer);
                Next::Wait
            }
            command::STOP => {
                answer.usage = usage();
                Next::Stop
            }
            command::FAULT => Next::Fault,
            _ => {
                answer.code = code::UNKNOWN_COMMAND;
                Next::Wait
            }
        };
        (answer, next)
    }

    fn configure(&mut self, request: &BoardRequest) -> u32 {
        let mut arm = ArmParams::default();
        arm.muscles.hill.enabled = request.settings.hill != 0;
        let settings = LawSettings {
            couple_weight: request.settings.couple_weight,
            ..LawSettings::default()
        };
        self.configured = self.law.init(&arm, settings).is_ok();
        self.phase = None;
        if self.configured {
            code::OK
        } else {
            code::INVALID_SETTINGS
        }
    }

    fn step(&mut self, request: &BoardRequest, counter: &mut impl Counter, answer: &mut Answer) {
        if self.phase != Some(request.phase) {
            answer.design = self.redesign(&request.task, counter);
            self.phase = Some(request.phase);
        }
        counter.restart();
        let start = counter.instructions();
        let act = self.law.step(&request.state);
        answer.instructions = (counter.instructions() - start) as u32;
        answer.activations = act.activations;
        answer.error_norm = act.error_norm;
        answer.status = status_code(act.status);
        answer.iterations = act.iterations;
    }

    fn redesign(&mut self, task: &TaskMsg, counter: &mut impl Counter) -> DesignMsg {
        let task = match task.kind {
            TaskMsg::GRASP => Task::Grasp {
                centre: task.point,
                radius: task.radius,
            },
            _ => Task::Reach { target: task.point },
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
