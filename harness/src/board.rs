//! What a board in the loop reported beside its answers ([`crate::wire::BoardMsg`]), as a
//! run's summary and figures take it: each phase's on-board design, rebuilt on the host in
//! double precision from the board's α (so that "its own design" is where the plant settles
//! for the activations the board chose), and the board's costs.

use controller::design::{self, Design, DesignSettings};
use controller::model::Model;

use crate::link::LinkReport;
use crate::setup::{ControllerSetup, Schedule};
use crate::summary::{BoardSummary, Instructions};
use crate::wire::BoardMsg;

/// The board's part of a run.
pub struct BoardRun<const N: usize> {
    /// Each phase's design, as the board made it on its grid of `N` elements.
    pub designs: Vec<Design<f64, N>>,
    /// The board's costs.
    pub summary: BoardSummary,
}

/// What the board counted in each answer, and the control period they are spaced by.
pub struct Counts<'a> {
    /// The control steps' instructions.
    pub steps: &'a [u64],
    /// The estimator's part of each.
    pub estimator: &'a [u64],
    /// The control periods' instructions.
    pub periods: &'a [u64],
    /// The control period, s.
    pub control_period: f64,
}

/// Collects the board's reports in `report` for the phases of `schedule` of a board running
/// `controller`, with its `counts`. Fails if a phase has no design or the board sent no
/// memory use (a run that did not end normally).
pub fn collect<const N: usize>(
    controller: &ControllerSetup,
    schedule: &Schedule,
    report: &LinkReport,
    counts: Counts<'_>,
) -> Result<BoardRun<N>, String> {
    // The board's model (its profiles cut at `BOARD_PROFILE_CUTOFF`), on which its α is a
    // design.
    let model = Model::<f64, N>::new(&controller.arm.for_board())
        .map_err(|e| format!("the scenario's arm: {e:?}"))?;
    let weights = DesignSettings::default().weights;
    let mut designs = Vec::new();
    let mut redesign_instructions = Vec::new();
    let (mut first_latency, mut final_latency) = (Vec::new(), Vec::new());
    let mut finished = Vec::new();
    let latency = |m: &BoardMsg| f64::from(m.design.latency) * counts.control_period;
    for p in 0..schedule.len() {
        let mut reports = report
            .board
            .iter()
            .filter(|m| m.kind == BoardMsg::DESIGN && m.phase as usize == p);
        let missing = || no_design(p, schedule.len(), controller.anytime);
        let first = reports.next().ok_or_else(missing)?;
        let last = reports.next_back().unwrap_or(first);
        first_latency.push(latency(first));
        final_latency.push(latency(last));
        finished.push(last.design.last != 0);
        let d = last.design;
        designs.push(design::design_at(
            &model,
            schedule.task(p),
            &weights,
            d.alpha.map(f64::from),
            wire::design_status(d.status),
            d.iterations,
        ));
        redesign_instructions.push(u64::from(d.instructions));
    }
    let usage = report
        .board
        .iter()
        .rfind(|m| m.kind == BoardMsg::USAGE)
        .ok_or("the board reported no memory use")?
        .usage;
    Ok(BoardRun {
        designs,
        summary: BoardSummary {
            instructions: Instructions::of(&mut counts.steps.to_vec()),
            estimator_instructions: controller
                .sensing
                .reads()
                .then(|| Instructions::of(&mut counts.estimator.to_vec())),
            period_instructions: Instructions::of(&mut counts.periods.to_vec()),
            redesign_instructions,
            design_latency_s: first_latency,
            final_design_latency_s: final_latency,
            designs_finished: finished,
            stack_high_water_bytes: usage.stack_high_water_bytes,
            ram_used_bytes: usage.ram_used_bytes,
        },
    })
}

/// The error of a run whose board reported no design for phase `p` (of `phases`, from 0).
/// An anytime re-design of a later phase is cut short by the next phase's start or by the run's
/// end, whichever comes first.
fn no_design(p: usize, phases: usize, anytime: bool) -> String {
    let mut e = format!("the board reported no design for phase {}", p + 1);
    if anytime && p > 0 {
        let by = if p + 1 < phases {
            format!("phase {}'s start", p + 2)
        } else {
            "the run's end".to_string()
        };
        e.push_str(&format!(
            ": its anytime re-design was not in effect by {by} (the steps leave it too little \
             of each period; set `redesign = \"blocking\"` or a coarser `controller_elements`)"
        ));
    }
    e
}

#[cfg(test)]
mod tests {
    use super::no_design;

    #[test]
    fn a_missing_design_names_what_cut_its_redesign_short() {
        let last = no_design(1, 2, true);
        assert!(last.contains("phase 2: its anytime re-design was not in effect by the run's end"));
        let cut = no_design(1, 3, true);
        assert!(
            cut.contains("phase 2: its anytime re-design was not in effect by phase 3's start")
        );
        // A blocking board, or the first phase's design (made before the loop starts), has no
        // re-design to blame.
        assert_eq!(
            no_design(1, 3, false),
            "the board reported no design for phase 2"
        );
        assert_eq!(
            no_design(0, 3, true),
            "the board reported no design for phase 1"
        );
    }
}
