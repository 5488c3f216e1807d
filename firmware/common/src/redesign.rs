//! The anytime re-design: a phase's design made in the time the control periods leave, while
//! the law keeps running on the last design.
//!
//! A board runs [`run`] in its background context (thread mode), on the law's own model (which
//! only a set-up writes, and a set-up waits while a re-design runs: `crate::shared_model`),
//! and its control step in a context that preempts it (the period's interrupt). Each start of
//! the multi-start that beats the best so far is a design in its own right (the matching
//! condition holds at any α), so [`run`] hands it over at once through a [`Handoff`], which
//! the next step puts in effect ([`crate::pil::Board`]); the last hand-over is the design's
//! final result, bit for bit the one-go re-design's (`Controller::redesign`).
//!
//! **The hand-over.** One slot, latest wins: the producer marks the slot empty, writes it,
//! marks it full; the consumer takes it only when full. The consumer's context preempts the
//! producer's and never the other way round, so a take never sees a half-written slot and a
//! put is never interrupted by another put; a design overwritten before a step took it is
//! skipped, as a newer and better one replaces it.
//!
//! **The tip's trim** (a firmware with the `trim` feature) uses the same background, slot
//! and work arrays once a phase's design is final: a [`Work::Trim`] is one move
//! (`controller::trim`), from the rest strains the step's period left in the job's workspace,
//! handed over like a design ([`Kind::Move`], or [`Kind::Held`] when its gates held it back).

use core::cell::UnsafeCell;
use core::sync::atomic::{AtomicBool, Ordering, compiler_fence};

use controller::design::{Anytime, DesignSettings, DesignStatus, DesignSummary, DesignWorkspace};
use controller::design::{Task, design_anytime_in, matching};
use controller::law::Strains;
use controller::model::{Activations, Model, MuscleFields};
#[cfg(feature = "trim")]
use controller::{math::Vector, trim::TipTrim};

/// What a hand-over holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A re-design's design (its status, iterations and `last` say how far it got).
    Design,
    /// A trim move's design: its activations and their `w^d(α)`.
    Move,
    /// A trim move its gates held back: the activations as they were, and no strains (the
    /// slot's are not a design).
    Held,
}

/// A design handed from the re-design to the step.
#[derive(Clone, Debug, PartialEq)]
pub struct Staged<const N: usize> {
    /// The re-design it belongs to ([`crate::pil::Board::take_job`]'s number).
    pub job: u32,
    /// Its activations α.
    pub alpha: Activations<f32>,
    /// Its desired strains `w^d(α)`, solved from the rest state.
    pub strains: Strains<f32, N>,
    /// Its tip's distance from the task, m.
    pub tip_distance: f32,
    /// How the best start's optimisation ended, so far.
    pub status: DesignStatus,
    /// Levenberg–Marquardt iterations so far.
    pub iterations: u32,
    /// Whether this is the re-design's final result.
    pub last: bool,
    /// What it holds.
    pub kind: Kind,
}

/// One slot from the re-design (producer) to the control step (consumer), for a producer that
/// the consumer preempts (see the [module](self) docs).
pub struct Handoff<const N: usize> {
    full: AtomicBool,
    slot: UnsafeCell<Staged<N>>,
}

// SAFETY: the slot is written only while `full` is false and read only while it is true, by
// a consumer that preempts the producer (never concurrently on one core), as `put` and
// `take` require of their callers.
#[allow(unsafe_code)]
unsafe impl<const N: usize> Sync for Handoff<N> {}

impl<const N: usize> Handoff<N> {
    /// An empty slot (a `const fn`, for static storage).
    pub const fn new() -> Self {
        Self {
            full: AtomicBool::new(false),
            slot: UnsafeCell::new(Staged {
                job: 0,
                alpha: [0.0; controller::model::MUSCLES],
                strains: Strains::ZERO,
                tip_distance: 0.0,
                status: DesignStatus::Converged,
                iterations: 0,
                last: false,
                kind: Kind::Design,
            }),
        }
    }

    /// Writes the slot with `fill` and marks it full, replacing a design not yet taken.
    ///
    /// # Safety
    /// Only the producer's context calls it, and the consumer's context ([`Handoff::take`])
    /// preempts it, never the other way round (one thread, or a thread and an interrupt
    /// handler on one core).
    #[allow(unsafe_code)]
    pub unsafe fn put(&self, fill: impl FnOnce(&mut Staged<N>)) {
        self.full.store(false, Ordering::Relaxed);
        // The consumer preempts on this core: no write below may move above the store.
        compiler_fence(Ordering::SeqCst);
        // SAFETY: the slot is not full, so the consumer does not read it, and it cannot run
        // between here and the store below except by preempting this write, which it then
        // leaves alone; no other producer runs (the caller's contract).
        fill(unsafe { &mut *self.slot.get() });
        self.full.store(true, Ordering::Release);
    }

    /// Hands the slot to `read` if it is full, and empties it.
    ///
    /// # Safety
    /// Only the consumer's context calls it (see [`Handoff::put`]).
    #[allow(unsafe_code)]
    pub unsafe fn take<R>(&self, read: impl FnOnce(&Staged<N>) -> R) -> Option<R> {
        if !self.full.load(Ordering::Acquire) {
            return None;
        }
        // SAFETY: full, so the producer has finished writing it, and it does not run while
        // this context does (the caller's contract).
        let r = read(unsafe { &*self.slot.get() });
        self.full.store(false, Ordering::Release);
        Some(r)
    }
}

impl<const N: usize> Default for Handoff<N> {
    fn default() -> Self {
        Self::new()
    }
}

/// A job for the background: its number and its work.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Job {
    /// Its number, which its hand-overs carry.
    pub number: u32,
    /// What it computes.
    pub work: Work,
}

/// What a [`Job`] computes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Work {
    /// A phase's re-design, for its task, with the default design settings but `starts`
    /// starts (`DesignSettings::starts`).
    Design {
        /// The phase's task.
        task: Task<f32>,
        /// The multi-start's starts.
        starts: usize,
    },
    /// One move of the tip's trim.
    #[cfg(feature = "trim")]
    Trim(TrimMove),
}

/// One move of the tip's trim ([`TipTrim::update`]): the trim's state, and the tip and its
/// velocity (m, m/s) of the period whose rest strains the job's workspace holds.
#[cfg(feature = "trim")]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrimMove {
    /// The trim, as it was at that period.
    pub trim: TipTrim<f32>,
    /// The measured tip, m.
    pub tip: Vector<f32>,
    /// Its velocity, m/s.
    pub velocity: Vector<f32>,
    /// The control periods since the last move's state: the time this move spans.
    pub periods: u32,
}

/// Runs `job` on `model` (the law's) with the work arrays of the background, never the law's.
/// A re-design runs with the default design settings but its starts, handing each better start to `handoff`
/// as it is found and the final result last; once `stale` says the job is no longer wanted (a
/// phase switch or a set-up since), it ends before its next start and hands nothing more over,
/// so that the next job starts. A trim move hands its result over once.
///
/// # Safety
/// As [`Handoff::put`]: the caller's context is the one the consumer preempts.
#[allow(unsafe_code)]
pub unsafe fn run<const N: usize>(
    model: &Model<f32, N>,
    job: &Job,
    arrays: (&mut DesignWorkspace<f32, N>, &mut MuscleFields<f32, N>),
    handoff: &Handoff<N>,
    stale: &dyn Fn() -> bool,
) {
    match job.work {
        // SAFETY: the caller's contract.
        Work::Design { task, starts } => unsafe {
            let settings = DesignSettings {
                starts,
                ..DesignSettings::default()
            };
            design(model, (job.number, task, &settings), arrays, handoff, stale)
        },
        #[cfg(feature = "trim")]
        // SAFETY: the caller's contract.
        Work::Trim(ref m) => unsafe { trim_move(model, (job.number, m), arrays, handoff) },
    }
}

/// [`run`]'s re-design.
#[allow(unsafe_code)]
unsafe fn design<const N: usize>(
    model: &Model<f32, N>,
    (number, task, settings): (u32, Task<f32>, &DesignSettings),
    (workspace, fields): (&mut DesignWorkspace<f32, N>, &mut MuscleFields<f32, N>),
    handoff: &Handoff<N>,
    stale: &dyn Fn() -> bool,
) {
    let mut progress = Progress {
        model,
        number,
        handoff,
        stale,
    };
    let done = design_anytime_in(model, task, settings, workspace, fields, &mut progress);
    if !stale() {
        progress.hand(&done, Some(workspace.strains()));
    }
}

/// [`run`]'s trim move: the move from the rest strains `workspace` holds, handed over. Out of
/// line: its frame is on the background's stack only while it runs, not under a re-design's.
#[cfg(feature = "trim")]
#[inline(never)]
#[allow(unsafe_code)]
unsafe fn trim_move<const N: usize>(
    model: &Model<f32, N>,
    (number, m): (u32, &TrimMove),
    (workspace, fields): (&mut DesignWorkspace<f32, N>, &mut MuscleFields<f32, N>),
    handoff: &Handoff<N>,
) {
    let mut trim = m.trim;
    let moved = trim.update(model, m.tip, m.velocity, m.periods, workspace, fields);
    // SAFETY: the caller's contract.
    unsafe {
        handoff.put(|staged| {
            staged.job = number;
            staged.alpha = *trim.alpha();
            if moved {
                staged.strains.clone_from(workspace.strains());
            }
            staged.kind = if moved { Kind::Move } else { Kind::Held };
            staged.last = true;
        });
    }
}

/// A job's hand-overs, and its cancellation.
struct Progress<'a, const N: usize> {
    model: &'a Model<f32, N>,
    number: u32,
    handoff: &'a Handoff<N>,
    stale: &'a dyn Fn() -> bool,
}

impl<const N: usize> Progress<'_, N> {
    /// Hands `s` over; `solved` is the final design's strains, which the design leaves in its
    /// workspace, and a better start's are solved here from the rest state, as those were.
    fn hand(&self, s: &DesignSummary<f32>, solved: Option<&Strains<f32, N>>) {
        // SAFETY: `run`'s caller's contract.
        #[allow(unsafe_code)]
        unsafe {
            self.handoff.put(|staged| {
                staged.job = self.number;
                staged.alpha = s.alpha;
                match solved {
                    Some(strains) => staged.strains.clone_from(strains),
                    None => {
                        staged.strains.set_rest();
                        let _ = matching::solve(self.model, &s.alpha, &mut staged.strains);
                    }
                }
                staged.tip_distance = s.evaluation.tip_distance;
                staged.status = s.status;
                staged.iterations = s.iterations;
                staged.last = solved.is_some();
                staged.kind = Kind::Design;
            });
        }
    }
}

impl<const N: usize> Anytime<f32> for Progress<'_, N> {
    fn improved(&mut self, summary: &DesignSummary<f32>) {
        self.hand(summary, None);
    }

    fn cancelled(&mut self) -> bool {
        (self.stale)()
    }
}

#[cfg(test)]
mod tests {
    extern crate std;

    use core::cell::Cell;
    use std::boxed::Box;

    use controller::ArmParams;
    use controller::math::WRENCH;
    use controller::model::MUSCLES;

    use super::*;

    const N: usize = 25;

    /// A job stale before its first start hands nothing over; one that turns stale after it
    /// hands that start's design over (the board's interim one) but not a final one.
    #[test]
    #[allow(unsafe_code)]
    fn a_stale_job_ends_early_and_hands_no_final_design() {
        let model = Model::<f32, N>::new(&ArmParams::nominal(1.0, true).for_board()).unwrap();
        let job = Job {
            number: 3,
            work: Work::Design {
                task: Task::reach([0.10, 0.12]),
                starts: DesignSettings::default().starts,
            },
        };
        let mut ws = Box::new(DesignWorkspace::EMPTY);
        let mut fields = Box::new([[[0.0; WRENCH]; N]; MUSCLES]);
        let handoff = Handoff::<N>::new();
        // SAFETY (here and below): one thread, no consumer running.
        unsafe { run(&model, &job, (&mut ws, &mut fields), &handoff, &|| true) };
        assert_eq!(unsafe { handoff.take(|_| ()) }, None);
        let asked = Cell::new(0);
        let stale = || {
            asked.set(asked.get() + 1);
            asked.get() > 1
        };
        unsafe { run(&model, &job, (&mut ws, &mut fields), &handoff, &stale) };
        assert_eq!(
            unsafe { handoff.take(|s| (s.job, s.last)) },
            Some((3, false))
        );
    }
}
