//! When a phase's tip settles: the time from the phase's start after which every control
//! step's tip stays within a distance of the phase's target (`runs.csv`'s
//! `phase{p}_settle_s`).

use crate::record::Series;
use crate::report::TaskReport;
use crate::setup::Schedule;

/// Per phase of `schedule`, the time (s, from the phase's start) from which the tip of every
/// control step of `series` in the phase is within `tolerance` (m) of the phase's target;
/// `None` where the phase's last step is not. A phase with no steps counts as not settled.
pub fn settle_times(schedule: &Schedule, series: &Series, tolerance: f64) -> Vec<Option<f64>> {
    (0..schedule.len())
        .map(|p| {
            let task = schedule.task(p);
            let start = schedule.start(p);
            let steps: Vec<(f64, bool)> = series
                .t
                .iter()
                .zip(&series.tip)
                .filter(|&(&t, _)| schedule.phase_at(t) == p)
                .map(|(&t, &tip)| (t, task.tip_distance(tip) <= tolerance))
                .collect();
            // The first step of the last run of steps within the tolerance.
            let last_out = steps.iter().rposition(|&(_, within)| !within);
            let first_in = last_out.map_or(0, |i| i + 1);
            steps.get(first_in).map(|&(t, _)| t - start)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;
    use crate::setup::Setup;

    fn series(tips: &[[f64; 2]]) -> Series {
        Series {
            t: (0..tips.len()).map(|k| k as f64 * 0.5).collect(),
            tip: tips.to_vec(),
            ..Series::default()
        }
    }

    #[test]
    fn the_tip_settles_where_it_stays_within() {
        // Two phases of 2 s (steps every 0.5 s): targets (0.10, 0.12) and (0, 0.04).
        let schedule = Setup::of(&Scenario::reach()).schedule;
        let (a, b, far) = ([0.1005, 0.12], [0.0, 0.0415], [0.2, 0.0]);
        let s = series(&[far, a, far, a, b, far, b, b]);
        // Phase 1: out at 1.0 s, in from 1.5 s; phase 2: in at 2.0 s, out at 2.5, in from 3.0.
        assert_eq!(settle_times(&schedule, &s, 2e-3), [Some(1.5), Some(1.0)]);
        // Never out: settled from the start; out at the last step: not settled.
        let s = series(&[a, a, a, a, b, b, b, far]);
        assert_eq!(settle_times(&schedule, &s, 2e-3), [Some(0.0), None]);
    }
}
