//! A sweep's figures, drawn from `runs.csv`: each phase's tip-to-design distance against each
//! swept key (`tip-error-<key>.png`), and its distribution over the runs
//! (`error-distribution.png`), with the success tolerance.

use std::path::Path;

use plotters::prelude::*;

use super::table::Runs;
use crate::figures::{PHASE_COLOURS, font};

type Error = Box<dyn std::error::Error>;

/// The smallest distance drawn, m: the log axis's floor (smaller ones sit on it).
const FLOOR: f64 = 1e-7;

/// Draws the figures into `out`; returns their file names. Nothing is drawn if no run
/// completed.
pub fn draw(out: &Path, runs: &Runs, tolerance: f64) -> Result<Vec<String>, Error> {
    font()?;
    let mut names = Vec::new();
    if points(runs, None).is_empty() {
        return Ok(names);
    }
    for (c, key) in runs.columns.iter().enumerate() {
        let name = format!("tip-error-{key}.png");
        against(&out.join(&name), runs, c, tolerance)?;
        names.push(name);
    }
    let name = "error-distribution.png".to_owned();
    distribution(&out.join(&name), runs, tolerance)?;
    names.push(name);
    Ok(names)
}

/// `(phase, x, tip_to_design)` of every completed run, with `x` column `c`'s value (0 without
/// one; `true` is 1).
fn points(runs: &Runs, c: Option<usize>) -> Vec<(usize, f64, f64)> {
    runs.rows
        .iter()
        .filter_map(|r| Some((r, r.outcome.as_ref().ok()?)))
        .flat_map(|(r, o)| {
            let x = c.map_or(0.0, |c| numeric(&r.values[c]));
            o.phases
                .iter()
                .enumerate()
                .map(move |(p, e)| (p, x, e.tip_to_design.max(FLOOR)))
        })
        .collect()
}

fn numeric(cell: &str) -> f64 {
    match cell {
        "true" => 1.0,
        "false" => 0.0,
        _ => cell.parse().unwrap_or(0.0),
    }
}

/// An axis label for `x` on an axis reaching `span` in magnitude: scientific notation for
/// small or large spans.
fn label(x: f64, span: f64) -> String {
    if span != 0.0 && !(1e-2..1e4).contains(&span) {
        format!("{x:.1e}")
    } else {
        format!("{x:.3}")
            .trim_end_matches('0')
            .trim_end_matches('.')
            .to_owned()
    }
}

/// The y range of a log axis over `ys`, m, the tolerance included.
fn y_range(ys: impl Iterator<Item = f64>, tolerance: f64) -> (f64, f64) {
    let (lo, hi) = ys.fold((tolerance, tolerance), |(lo, hi), y| (lo.min(y), hi.max(y)));
    (lo / 2.0, hi * 2.0)
}

fn against(path: &Path, runs: &Runs, c: usize, tolerance: f64) -> Result<(), Error> {
    let pts = points(runs, Some(c));
    let (x0, x1) = pts
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.1), b.max(p.1))
        });
    let pad = ((x1 - x0) * 0.05).max(x0.abs() * 0.05).max(1e-9);
    let (y0, y1) = y_range(pts.iter().map(|p| p.2), tolerance);
    let root = BitMapBackend::new(path, (900, 600)).into_drawing_area();
    root.fill(&WHITE)?;
    let key = &runs.columns[c];
    let span = x0.abs().max(x1.abs());
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("Tip to design at each phase's end against {key}"),
            ("sans-serif", 20),
        )
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(75)
        .build_cartesian_2d((x0 - pad)..(x1 + pad), (y0..y1).log_scale())?;
    chart
        .configure_mesh()
        .x_desc(key.as_str())
        .y_desc("tip to design (m)")
        .x_label_formatter(&|x| label(*x, span))
        .y_label_formatter(&|y| format!("{y:.0e}"))
        .draw()?;
    for p in 0..runs.phases {
        let colour = PHASE_COLOURS[p % PHASE_COLOURS.len()];
        chart
            .draw_series(
                pts.iter()
                    .filter(|q| q.0 == p)
                    .map(|q| Circle::new((q.1, q.2), 4, colour.filled())),
            )?
            .label(format!("phase {}", p + 1))
            .legend(move |(x, y)| Circle::new((x, y), 4, colour.filled()));
    }
    chart
        .draw_series(LineSeries::new(
            [(x0 - pad, tolerance), (x1 + pad, tolerance)],
            BLACK.mix(0.5),
        ))?
        .label("tolerance")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLACK.mix(0.5)));
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}

/// The empirical distribution of each phase's tip-to-design distance.
fn distribution(path: &Path, runs: &Runs, tolerance: f64) -> Result<(), Error> {
    let pts = points(runs, None);
    let (x0, x1) = y_range(pts.iter().map(|p| p.2), tolerance);
    let root = BitMapBackend::new(path, (900, 600)).into_drawing_area();
    root.fill(&WHITE)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "Tip to design at each phase's end: share of runs within",
            ("sans-serif", 20),
        )
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d((x0..x1).log_scale(), 0.0..1.05)?;
    chart
        .configure_mesh()
        .x_desc("tip to design (m)")
        .y_desc("share of runs")
        .x_label_formatter(&|x| format!("{x:.0e}"))
        .draw()?;
    for p in 0..runs.phases {
        let mut d: Vec<f64> = pts.iter().filter(|q| q.0 == p).map(|q| q.2).collect();
        d.sort_by(f64::total_cmp);
        let n = d.len() as f64;
        let steps = d
            .iter()
            .enumerate()
            .flat_map(|(i, &x)| [(x, i as f64 / n), (x, (i + 1) as f64 / n)]);
        let colour = PHASE_COLOURS[p % PHASE_COLOURS.len()];
        chart
            .draw_series(LineSeries::new(steps, colour.stroke_width(2)))?
            .label(format!("phase {}", p + 1))
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 20, y)], colour.stroke_width(2)));
    }
    chart
        .draw_series(LineSeries::new(
            [(tolerance, 0.0), (tolerance, 1.05)],
            BLACK.mix(0.5),
        ))?
        .label("tolerance")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 20, y)], BLACK.mix(0.5)));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}
