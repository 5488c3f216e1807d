//! The tip's trim on a board (`controller::trim`, docs/MODEL.md §8.3): its moves made in the
//! background, in the time the steps leave, as the anytime re-design is ([`crate::redesign`]).
//!
//! The host makes a move from every tenth period's state (`trim::PERIODS`) and puts its design
//! in effect ten periods later. A move is about one Levenberg–Marquardt iteration of the design
//! (a matching solve, twelve sensitivities, a 12-variable QP), more than a step leaves in ten
//! periods with integral action on; so a board makes a move from a period at least
//! `PERIODS` after the last move's, once the last has been handed over, and puts its design in
//! effect at the step after the hand-over. The move spans the periods since the last move's
//! state (its rate is `k` times that time), and the answer reports the periods from its state
//! to its effect (`IntegralMsg::trim_latency`).
//!
//! **The rest strains** the move linearises at are the law's state's
//! (`Controller::rest_strains`), taken in the step's context, where the law is, after the step
//! and into the background's workspace while no job runs; a period whose step leaves too little
//! room for them ([`BoardTrim::take_move`]'s `room`) waits for the next.
//!
//! A phase runs the trim once its design is final: the first at once, a later one once its
//! anytime re-design, a reach's first start only (`pil::Board`), has handed over its final
//! design.

use controller::design::{DesignWorkspace, Task};
use controller::math::Vector;
use controller::model::Activations;
use controller::trim::{PERIODS, TipTrim};

use crate::pil::BoardLaw;
use crate::redesign::{Kind, Staged, TrimMove, Work};
use crate::shared_model::BoardModel;

/// The trim of a board's set-up, and where its moves are.
#[derive(Clone, Debug)]
pub struct BoardTrim {
    trim: TipTrim<f32>,
    /// The phase's target, m, if it is a reach.
    target: Option<Vector<f32>>,
    /// Whether the phase runs the trim: a reach whose design is final.
    active: bool,
    /// Whether a move is with the background.
    moving: bool,
    /// Control periods since the last move's state (that of the move with the background,
    /// while one is).
    since: u32,
    /// The last step's tip and its velocity, m and m/s.
    tip: (Vector<f32>, Vector<f32>),
    /// Control periods from the last move in effect's state to its effect (0 before one in the
    /// phase).
    latency: u32,
}

impl BoardTrim {
    /// A trim of gain `gain` (s⁻¹) for a loop of period `period` (s), with no phase yet.
    pub fn new(gain: f32, period: f32) -> Self {
        Self {
            trim: TipTrim::new(gain, period),
            target: None,
            active: false,
            moving: false,
            since: 0,
            tip: ([0.0; 2], [0.0; 2]),
            latency: 0,
        }
    }

    /// A new phase for `task`: no trim until its design is final ([`BoardTrim::start`]); a
    /// move still with the background is another phase's (its hand-over is stale).
    pub fn switch(&mut self, task: &Task<f32>) {
        self.target = match task {
            Task::Reach(r) => Some(r.target),
            Task::Grasp(_) => None,
        };
        self.active = false;
        self.moving = false;
        self.latency = 0;
    }

    /// The phase's design is final, at `alpha`: a reach trims it from here on.
    pub fn start(&mut self, alpha: &Activations<f32>) {
        if let Some(target) = self.target {
            self.trim.start(alpha, target);
            self.active = true;
            // The phase's first step makes the first move, as on the host.
            self.since = PERIODS - 1;
        }
    }

    /// Counts a period whose state has the tip `tip` moving at `velocity` (m, m/s).
    pub fn stepped(&mut self, tip: Vector<f32>, velocity: Vector<f32>) {
        self.tip = (tip, velocity);
        self.since = self.since.saturating_add(1);
    }

    /// The move due now, if one is and the period leaves `room` for its rest strains: those
    /// of `law`'s last step, into `workspace` (the background's, idle).
    pub fn take_move<const N: usize, M: BoardModel<N>>(
        &mut self,
        law: &BoardLaw<N, M>,
        workspace: &mut DesignWorkspace<f32, N>,
        room: bool,
    ) -> Option<Work> {
        if !(self.active && !self.moving && self.since >= PERIODS && room) {
            return None;
        }
        if !law.rest_strains(workspace.strains_mut()) {
            return None;
        }
        let periods = core::mem::replace(&mut self.since, 0);
        self.moving = true;
        let (tip, velocity) = self.tip;
        Some(Work::Trim(TrimMove {
            trim: self.trim,
            tip,
            velocity,
            periods,
        }))
    }

    /// A move handed over, `staged`: its design becomes `law`'s target. Nothing changes if
    /// it is not a move (a design) or no move is with the background (a stale one).
    pub fn adopt<const N: usize, M: BoardModel<N>>(
        &mut self,
        staged: &Staged<N>,
        law: &mut BoardLaw<N, M>,
    ) {
        if staged.kind == Kind::Design || !self.moving {
            return;
        }
        self.moving = false;
        if staged.kind == Kind::Move {
            // A design's strains are finite.
            let _ = law.set_target(&staged.strains);
            self.trim.set_alpha(&staged.alpha);
            // The move's state was `since` steps before this one's.
            self.latency = self.since + 1;
        }
    }

    /// The trim's largest change of an activation from the phase's design.
    pub fn largest(&self) -> f32 {
        self.trim.largest()
    }

    /// Control periods from the last move in effect's state to its effect (0 before one in the
    /// phase).
    pub fn latency(&self) -> u32 {
        self.latency
    }
}
