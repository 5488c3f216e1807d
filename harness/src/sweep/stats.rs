//! `sweep.json`: a sweep's success rate and error distributions, computed from `runs.csv`
//! alone, so that a merged sweep reports what the unsharded one does.

use serde::Serialize;

use super::table::{Outcome, Runs};
use crate::summary::quantile;

/// The whole sweep.
#[derive(Clone, Debug, Serialize)]
pub struct SweepSummary {
    /// The sweep's name.
    pub sweep: String,
    /// Runs in the sweep.
    pub runs: usize,
    /// Runs that completed (the others' `status` in `runs.csv` says why not).
    pub completed: usize,
    /// Runs that completed with every phase's tip within `tolerance` of its design.
    pub succeeded: usize,
    /// `succeeded / runs`.
    pub success_rate: f64,
    /// The success tolerance, m.
    pub tolerance: f64,
    /// Per phase, over the completed runs (empty if none completed).
    pub phases: Vec<PhaseStats>,
    /// Per case, in the spec's order (empty without cases).
    pub cases: Vec<CaseStats>,
    /// Control steps whose QP did not converge, over all completed runs.
    pub qp_failures: u64,
}

/// One phase's ends over the completed runs.
#[derive(Clone, Debug, Serialize)]
pub struct PhaseStats {
    /// The tip's distance from its design, m.
    pub tip_to_design: Spread,
    /// The tip's distance from the target, m.
    pub tip_to_target: Spread,
    /// ‖e‖/‖e(0)‖.
    pub error_ratio: Spread,
}

/// One case's runs.
#[derive(Clone, Debug, Serialize)]
pub struct CaseStats {
    /// The case's name.
    pub name: String,
    /// Its runs.
    pub runs: usize,
    /// Its successful runs.
    pub succeeded: usize,
    /// Per phase, the median tip-to-design distance over its completed runs, m (empty if
    /// none completed).
    pub tip_to_design_median: Vec<f64>,
}

/// A distribution: median, 90th percentile and largest, each the sample of rank
/// `round(q·(n − 1))` in sorted order (as `summary.json`'s latencies; for an even count the
/// median is the upper of the two middle samples).
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Spread {
    /// Median.
    pub median: f64,
    /// 90th percentile.
    pub p90: f64,
    /// Largest.
    pub max: f64,
}

impl Spread {
    /// The spread of `samples` (not empty).
    fn of(mut samples: Vec<f64>) -> Self {
        samples.sort_by(f64::total_cmp);
        Self {
            median: quantile(&samples, 0.5),
            p90: quantile(&samples, 0.9),
            max: quantile(&samples, 1.0),
        }
    }
}

/// The summary of `runs` for the sweep `name` with success `tolerance`.
pub fn summarise(name: &str, tolerance: f64, runs: &Runs) -> SweepSummary {
    let completed: Vec<&Outcome> = runs
        .rows
        .iter()
        .filter_map(|r| r.outcome.as_ref().ok())
        .collect();
    let succeeded = completed.iter().filter(|o| o.success).count();
    SweepSummary {
        sweep: name.to_owned(),
        runs: runs.rows.len(),
        completed: completed.len(),
        succeeded,
        success_rate: succeeded as f64 / runs.rows.len().max(1) as f64,
        tolerance,
        phases: phase_stats(runs.phases, &completed),
        cases: case_stats(runs),
        qp_failures: completed.iter().map(|o| o.qp_failures).sum(),
    }
}

fn phase_stats(phases: usize, completed: &[&Outcome]) -> Vec<PhaseStats> {
    (0..phases)
        .map_while(|p| {
            let ends: Vec<_> = completed.iter().filter_map(|o| o.phases.get(p)).collect();
            (!ends.is_empty()).then(|| PhaseStats {
                tip_to_design: Spread::of(ends.iter().map(|e| e.tip_to_design).collect()),
                tip_to_target: Spread::of(ends.iter().map(|e| e.tip_to_target).collect()),
                error_ratio: Spread::of(ends.iter().map(|e| e.error_ratio).collect()),
            })
        })
        .collect()
}

fn case_stats(runs: &Runs) -> Vec<CaseStats> {
    let mut names: Vec<&str> = Vec::new();
    for r in &runs.rows {
        if !r.case.is_empty() && !names.contains(&r.case.as_str()) {
            names.push(&r.case);
        }
    }
    names
        .into_iter()
        .map(|name| {
            let rows: Vec<_> = runs.rows.iter().filter(|r| r.case == name).collect();
            let done: Vec<&Outcome> = rows
                .iter()
                .filter_map(|r| r.outcome.as_ref().ok())
                .collect();
            CaseStats {
                name: name.to_owned(),
                runs: rows.len(),
                succeeded: done.iter().filter(|o| o.success).count(),
                tip_to_design_median: phase_stats(runs.phases, &done)
                    .iter()
                    .map(|p| p.tip_to_design.median)
                    .collect(),
            }
        })
        .collect()
}
