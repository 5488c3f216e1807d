//! What a command prints: a run's or a sweep's summary in words on standard error, then as
//! one JSON line on standard output.

use std::path::Path;

use harness::summary::Summary;
use harness::sweep::stats::SweepSummary;

/// Prints a run's summary: per phase where the tip ended, the latencies, a board's costs, the
/// files written to `out`, and the summary as JSON.
pub(crate) fn run(summary: &Summary, out: &Path) -> Result<(), Box<dyn std::error::Error>> {
    for (i, p) in summary.phases.iter().enumerate() {
        let reach = match p.target_reached {
            Some(false) => ", out of reach",
            _ => "",
        };
        eprintln!(
            "phase {}: tip {:.2} mm from the target (design {:.2} mm{reach}), {:.3} mm from the \
             design's tip, error ratio {:.2e}",
            i + 1,
            p.final_tip_distance * 1e3,
            p.design_tip_distance * 1e3,
            p.final_to_design_distance * 1e3,
            p.error_ratio_end,
        );
    }
    let l = &summary.latency_us;
    eprintln!(
        "latency p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs; {} answers later than {:.3} ms",
        l.p50, l.p99, l.max, summary.deadline_misses, summary.deadline_ms
    );
    let mut figures = "arm.png, activations.png, error.png".to_owned();
    if let Some(b) = &summary.board {
        let i = &b.instructions;
        eprintln!(
            "board: instructions per step p50 {}, p99 {}, max {}; per period, re-design \
             included, max {}; re-designs {:?}, in effect after {:?} s, last after {:?} s \
             (finished {:?}); stack {} B, RAM {} B",
            i.p50,
            i.p99,
            i.max,
            b.period_instructions.max,
            b.redesign_instructions,
            b.design_latency_s,
            b.final_design_latency_s,
            b.designs_finished,
            b.stack_high_water_bytes,
            b.ram_used_bytes
        );
        figures.push_str(", instructions.png");
    }
    eprintln!(
        "wrote {} (timeseries.csv, summary.json, {figures})",
        out.display()
    );
    println!("{}", serde_json::to_string(summary)?);
    Ok(())
}

/// Prints a sweep's summary: how many runs succeeded, per phase the tip's distance to its
/// design, the files written to `out`, and the summary as JSON.
pub(crate) fn sweep(
    summary: &SweepSummary,
    out: &Path,
    figures: &[String],
) -> Result<(), Box<dyn std::error::Error>> {
    eprintln!(
        "{} of {} runs succeeded (tip within {:.3} mm of its design at every phase's end); {} \
         failed",
        summary.succeeded,
        summary.runs,
        summary.tolerance * 1e3,
        summary.runs - summary.completed
    );
    for (p, s) in summary.phases.iter().enumerate() {
        eprintln!(
            "phase {}: tip to design median {:.3} mm, p90 {:.3} mm, max {:.3} mm",
            p + 1,
            s.tip_to_design.median * 1e3,
            s.tip_to_design.p90 * 1e3,
            s.tip_to_design.max * 1e3
        );
    }
    eprintln!(
        "wrote {} (runs.csv, wall.csv, sweep.json, sweep.toml, scenario.toml{})",
        out.display(),
        figures.iter().map(|f| format!(", {f}")).collect::<String>()
    );
    println!("{}", serde_json::to_string(summary)?);
    Ok(())
}
