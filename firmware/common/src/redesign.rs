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

use core::cell::UnsafeCell;
use core::sync::atomic::{AtomicBool, Ordering, compiler_fence};

use controller::design::{Anytime, DesignSettings, DesignStatus, DesignSummary, DesignWorkspace};
use controller::design::{Task, design_anytime_in, matching};
use controller::law::Strains;
use controller::model::{Activations, Model, MuscleFields};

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

/// A re-design to run: its number and its task.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Job {
    /// Its number, which its hand-overs carry.
    pub number: u32,
    /// The phase's task.
    pub task: Task<f32>,
}

/// Runs `job` on `model` (the law's) with the default design settings, handing each
/// better start to `handoff` as it is found and the final result last; the work arrays are
/// the re-design's own, never the law's. Once `stale` says the job is no longer wanted (a phase
/// switch or a set-up since), it ends before its next start and hands nothing more over, so
/// that the next job starts.
///
/// # Safety
/// As [`Handoff::put`]: the caller's context is the one the consumer preempts.
#[allow(unsafe_code)]
pub unsafe fn run<const N: usize>(
    model: &Model<f32, N>,
    job: Job,
    (workspace, fields): (&mut DesignWorkspace<f32, N>, &mut MuscleFields<f32, N>),
    handoff: &Handoff<N>,
    stale: &dyn Fn() -> bool,
) {
    let mut progress = Progress {
        model,
        job,
        handoff,
        stale,
    };
    let settings = DesignSettings::default();
    let done = design_anytime_in(model, job.task, &settings, workspace, fields, &mut progress);
    if !stale() {
        progress.hand(&done, Some(workspace.strains()));
    }
}

/// A job's hand-overs, and its cancellation.
struct Progress<'a, const N: usize> {
    model: &'a Model<f32, N>,
    job: Job,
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
                staged.job = self.job.number;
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
            task: Task::reach([0.10, 0.12]),
        };
        let mut ws = Box::new(DesignWorkspace::EMPTY);
        let mut fields = Box::new([[[0.0; WRENCH]; N]; MUSCLES]);
        let handoff = Handoff::<N>::new();
        // SAFETY (here and below): one thread, no consumer running.
        unsafe { run(&model, job, (&mut ws, &mut fields), &handoff, &|| true) };
        assert_eq!(unsafe { handoff.take(|_| ()) }, None);
        let asked = Cell::new(0);
        let stale = || {
            asked.set(asked.get() + 1);
            asked.get() > 1
        };
        unsafe { run(&model, job, (&mut ws, &mut fields), &handoff, &stale) };
        assert_eq!(
            unsafe { handoff.take(|s| (s.job, s.last)) },
            Some((3, false))
        );
    }
}
