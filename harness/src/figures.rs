//! Figures like the paper's (plotters, PNG): the arm's transient and final shapes with muscle
//! shading and the targets (Fig. 2a, 2c), the activations (Fig. 3a) and the normalised error
//! (Fig. 3b) against time.

use std::path::Path;
use std::sync::OnceLock;

use controller::ArmParams;
use controller::design::Design;
use controller::groups::GROUPS;
use controller::math::Vector;
use controller::model::{Activations, MUSCLES, geometry, muscle};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::FontStyle;

use crate::report::TaskReport;
use crate::scenario::DiscSpec;
use crate::setup::{Schedule, Setup};

/// Muscle names in the controller's order.
pub const MUSCLE_NAMES: [&str; MUSCLES] = [
    "LMt1", "LMt2", "LMt3", "LMt4", "LMb1", "LMb2", "LMb3", "LMb4", "TM1", "TM2", "TM3", "TM4",
];

/// The arm at one instant: node positions (base first) and the activations in force.
pub struct Snapshot {
    /// Simulated time, s.
    pub time: f64,
    /// The phase in force.
    pub phase: usize,
    /// Node positions, base first, m.
    pub nodes: Vec<Vector<f64>>,
    /// The activations.
    pub activations: Activations<f64>,
}

impl Snapshot {
    /// The rod's current shape.
    pub fn of(rod: &plant::Rod, phase: usize, activations: Activations<f64>) -> Self {
        let mut nodes = vec![[0.0, 0.0]];
        nodes.extend_from_slice(&rod.state().positions);
        Self {
            time: rod.time(),
            phase,
            nodes,
            activations,
        }
    }
}

/// What the run recorded for the figures.
#[derive(Default)]
pub struct Trace {
    /// Control times, s.
    pub t: Vec<f64>,
    /// Activations at each control time.
    pub u: Vec<Activations<f64>>,
    /// `‖e‖/‖e(0)‖` at each control time (per phase).
    pub ratio: Vec<f64>,
    /// PIL: the board's instructions for each control step (empty otherwise).
    pub instructions: Vec<u64>,
    /// Shapes every 0.25 s and at the end.
    pub snapshots: Vec<Snapshot>,
}

impl Trace {
    /// Records one control step, with the board's instruction count if there is one.
    pub fn push(&mut self, t: f64, u: Activations<f64>, ratio: f64, instructions: Option<u64>) {
        self.t.push(t);
        self.u.push(u);
        self.ratio.push(ratio);
        self.instructions.extend(instructions);
    }
}

type Error = Box<dyn std::error::Error>;

/// The labels' font, bundled (with its licence in `assets/fonts/LICENSE`) so that the figures
/// need no system font.
const FONT: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");

/// Registers the bundled sans-serif font for the labels (plotters' `ab_glyph` renderer).
pub(crate) fn font() -> Result<(), Error> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = REGISTERED.get_or_init(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, FONT).is_ok()
    });
    if *ok {
        Ok(())
    } else {
        Err("the bundled font could not be read".into())
    }
}

/// Draws `arm.png`, `activations.png` and `error.png` into `out`, and `instructions.png` if
/// the trace has a board's instruction counts, for the run of `setup` whose phases ran
/// `designs`.
pub fn draw<const N: usize>(
    out: &Path,
    setup: &Setup,
    designs: &[Design<f64, N>],
    trace: &Trace,
) -> Result<(), Error> {
    font()?;
    arm_shapes(&out.join("arm.png"), setup, designs, trace)?;
    activations(&out.join("activations.png"), trace)?;
    error(&out.join("error.png"), &setup.schedule, trace)?;
    if !trace.instructions.is_empty() {
        instructions(&out.join("instructions.png"), setup, trace)?;
    }
    Ok(())
}

/// A 1 ms control period on a 168 MHz Cortex-M4F, in cycles: the budget a step's instruction
/// count is drawn against (instructions understate cycles; see docs/PIL.md).
pub const PERIOD_CYCLES_168MHZ: u64 = 168_000;

pub(crate) const PHASE_COLOURS: [RGBColor; 3] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
];

/// Local activation level of each group at rest arclength `s` (m), for shading: the
/// activation-weighted profiles over the group's full-activation force there, capped at 1.
fn shading(arm: &ArmParams, u: &Activations<f64>, s: f64) -> [f64; GROUPS] {
    let weights = muscle::group_weights(&muscle::profile::<f64>(arm, s), u);
    let area = arm.muscles.area_fraction * geometry::area_at(arm, s);
    let full = [
        arm.muscles.longitudinal_max_stress,
        arm.muscles.longitudinal_max_stress,
        arm.muscles.transverse_max_stress,
    ];
    core::array::from_fn(|g| (weights[g] / (area * full[g])).min(1.0))
}

fn mix(base: RGBColor, level: f64) -> RGBColor {
    let w = 1.0 - level;
    let c = |b: u8| (f64::from(b) * level + 235.0 * w) as u8;
    RGBColor(c(base.0), c(base.1), c(base.2))
}

/// A chart of the plane, in metres.
type Plane<'a> = ChartContext<'a, BitMapBackend<'a>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// The arm figure (Fig. 2a, 2c): the disc, the shapes every 0.25 s in grey, and at the end
/// of each phase the arm shaded by its muscles' activity, its design dashed and its target.
fn arm_shapes<const N: usize>(
    path: &Path,
    setup: &Setup,
    designs: &[Design<f64, N>],
    trace: &Trace,
) -> Result<(), Error> {
    let root = BitMapBackend::new(path, (1000, 900)).into_drawing_area();
    root.fill(&WHITE)?;
    let (x0, x1, y0, y1) = (-0.08, 0.22, -0.06, 0.21);
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!(
                "{}: arm shapes (grey: every 0.25 s; shaded: end of each phase)",
                setup.name
            ),
            ("sans-serif", 22),
        )
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc("x (m)")
        .y_desc("y (m)")
        .light_line_style(WHITE.mix(0.0))
        .draw()?;
    if let Some(d) = setup.disc {
        chart.draw_series(std::iter::once(Polygon::new(
            disc_outline(&d),
            RGBColor(200, 200, 200).filled(),
        )))?;
    }
    for s in &trace.snapshots {
        chart.draw_series(LineSeries::new(
            s.nodes.iter().map(|r| (r[0], r[1])),
            RGBColor(170, 170, 170).stroke_width(1),
        ))?;
    }
    for (p, design) in designs.iter().enumerate().take(setup.schedule.len()) {
        // The last snapshot of the phase.
        if let Some(s) = trace.snapshots.iter().rev().find(|s| s.phase == p) {
            let marker = setup.schedule.task(p).marker();
            phase_end(&mut chart, &setup.controller.arm, s, design, marker)?;
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}

/// The arm at the end of its phase, snapshot `s`: shaded by muscle activity (top longitudinal
/// red, bottom blue), its centre line in the phase's colour with a legend entry, the design's
/// centre line dashed, and the task's `marker`.
fn phase_end<const N: usize>(
    chart: &mut Plane<'_>,
    arm: &ArmParams,
    s: &Snapshot,
    design: &Design<f64, N>,
    marker: Option<Vector<f64>>,
) -> Result<(), Error> {
    for Section { top, bottom, level } in shaded_sections(arm, s) {
        chart.draw_series(std::iter::once(Polygon::new(
            top,
            mix(RGBColor(220, 40, 40), level[0]).filled(),
        )))?;
        chart.draw_series(std::iter::once(Polygon::new(
            bottom,
            mix(RGBColor(40, 80, 220), level[1]).filled(),
        )))?;
    }
    let p = s.phase;
    let colour = PHASE_COLOURS[p % PHASE_COLOURS.len()];
    chart
        .draw_series(LineSeries::new(
            s.nodes.iter().map(|r| (r[0], r[1])),
            colour.stroke_width(2),
        ))?
        .label(format!("t = {:.2} s (phase {})", s.time, p + 1))
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
    let shape =
        std::iter::once((0.0, 0.0)).chain(design.shape.positions.iter().map(|r| (r[0], r[1])));
    chart.draw_series(DashedLineSeries::new(shape, 6, 4, BLACK.stroke_width(1)))?;
    if let Some(target) = marker {
        chart.draw_series(std::iter::once(Cross::new(
            (target[0], target[1]),
            8,
            colour.stroke_width(3),
        )))?;
    }
    Ok(())
}

/// The disc's outline, m: 97 points round it.
fn disc_outline(d: &DiscSpec) -> Vec<(f64, f64)> {
    (0..=96)
        .map(|k| {
            let a = k as f64 / 96.0 * std::f64::consts::TAU;
            (
                d.centre[0] + d.radius * a.cos(),
                d.centre[1] + d.radius * a.sin(),
            )
        })
        .collect()
}

/// One element of the drawn arm: the quadrilaterals of its top and bottom halves (m) and the
/// groups' shading levels there (see [`shading`]).
struct Section {
    top: Vec<(f64, f64)>,
    bottom: Vec<(f64, f64)>,
    level: [f64; GROUPS],
}

/// The arm's surface at snapshot `s`, element by element: the centre line offset by the
/// local radius along the normal, to each side.
fn shaded_sections(arm: &ArmParams, s: &Snapshot) -> Vec<Section> {
    let n = s.nodes.len();
    let ds = arm.rest_length / (n - 1) as f64;
    let radius = |i: usize| arm.radius_at(i as f64 * ds);
    let normal = |i: usize| {
        let (a, b) = (s.nodes[i.saturating_sub(1)], s.nodes[(i + 1).min(n - 1)]);
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let l = dx.hypot(dy).max(1e-12);
        [-dy / l, dx / l]
    };
    (0..n - 1)
        .map(|i| {
            let (na, nb) = (normal(i), normal(i + 1));
            let (ra, rb) = (s.nodes[i], s.nodes[i + 1]);
            let (pa, pb) = (radius(i), radius(i + 1));
            let side = |sign: f64| {
                vec![
                    (ra[0], ra[1]),
                    (rb[0], rb[1]),
                    (rb[0] + sign * pb * nb[0], rb[1] + sign * pb * nb[1]),
                    (ra[0] + sign * pa * na[0], ra[1] + sign * pa * na[1]),
                ]
            };
            Section {
                top: side(1.0),
                bottom: side(-1.0),
                level: shading(arm, &s.activations, (i as f64 + 0.5) * ds),
            }
        })
        .collect()
}

fn activations(path: &Path, trace: &Trace) -> Result<(), Error> {
    let root = BitMapBackend::new(path, (1100, 650)).into_drawing_area();
    root.fill(&WHITE)?;
    let t1 = trace.t.last().copied().unwrap_or(1.0).max(1e-3);
    let mut chart = ChartBuilder::on(&root)
        .caption("Activations u(t) (Fig. 3a)", ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(55)
        .build_cartesian_2d(0.0..t1, -0.02..1.02)?;
    chart
        .configure_mesh()
        .x_desc("t (s)")
        .y_desc("activation")
        .draw()?;
    for (i, name) in MUSCLE_NAMES.iter().enumerate() {
        let colour = Palette99::pick(i).to_rgba();
        let style = if i < 4 {
            colour.stroke_width(2)
        } else {
            colour.stroke_width(1)
        };
        chart
            .draw_series(LineSeries::new(
                trace.t.iter().zip(&trace.u).map(|(&t, u)| (t, u[i])),
                style,
            ))?
            .label(*name)
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
            });
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .draw()?;
    root.present()?;
    Ok(())
}

/// The normalised error against time (Fig. 3b), the phases' starts marked.
fn error(path: &Path, schedule: &Schedule, trace: &Trace) -> Result<(), Error> {
    let root = BitMapBackend::new(path, (1100, 600)).into_drawing_area();
    root.fill(&WHITE)?;
    let t1 = trace.t.last().copied().unwrap_or(1.0).max(1e-3);
    let floor = 1e-4;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            "Normalised error ‖e(t)‖/‖e(0)‖, per phase (Fig. 3b)",
            ("sans-serif", 22),
        )
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..t1, (floor..2.0).log_scale())?;
    chart
        .configure_mesh()
        .x_desc("t (s)")
        .y_desc("‖e‖/‖e(0)‖")
        .draw()?;
    chart.draw_series(LineSeries::new(
        trace
            .t
            .iter()
            .zip(&trace.ratio)
            .map(|(&t, &r)| (t, r.clamp(floor, 2.0))),
        PHASE_COLOURS[0].stroke_width(2),
    ))?;
    for p in 1..schedule.len() {
        let start = schedule.start(p);
        chart.draw_series(LineSeries::new(
            vec![(start, floor), (start, 2.0)],
            BLACK.mix(0.4),
        ))?;
    }
    root.present()?;
    Ok(())
}

/// The board's instructions per control step over time, with the 1 ms period at 168 MHz
/// (dashed) and half of it (dotted), the step's floor.
fn instructions(path: &Path, setup: &Setup, trace: &Trace) -> Result<(), Error> {
    let root = BitMapBackend::new(path, (1100, 600)).into_drawing_area();
    root.fill(&WHITE)?;
    let t1 = trace.t.last().copied().unwrap_or(1.0).max(1e-3);
    let top = trace
        .instructions
        .iter()
        .copied()
        .max()
        .unwrap_or(0)
        .max(PERIOD_CYCLES_168MHZ) as f64
        * 1.15e-3;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!(
                "{}: instructions per control step on the board (dashed: 1 ms at 168 MHz, dotted: half)",
                setup.name
            ),
            ("sans-serif", 22),
        )
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..t1, 0.0..top)?;
    chart
        .configure_mesh()
        .x_desc("t (s)")
        .y_desc("instructions (thousands)")
        .draw()?;
    chart.draw_series(
        trace
            .t
            .iter()
            .zip(&trace.instructions)
            .map(|(&t, &n)| Circle::new((t, n as f64 * 1e-3), 1, PHASE_COLOURS[0].filled())),
    )?;
    let budget = PERIOD_CYCLES_168MHZ as f64 * 1e-3;
    chart.draw_series(DashedLineSeries::new(
        vec![(0.0, budget), (t1, budget)],
        8,
        5,
        PHASE_COLOURS[1].stroke_width(2),
    ))?;
    chart.draw_series(DashedLineSeries::new(
        vec![(0.0, budget / 2.0), (t1, budget / 2.0)],
        2,
        4,
        PHASE_COLOURS[1].stroke_width(2),
    ))?;
    for p in 1..setup.schedule.len() {
        let start = setup.schedule.start(p);
        chart.draw_series(LineSeries::new(
            vec![(start, 0.0), (start, top)],
            BLACK.mix(0.4),
        ))?;
    }
    root.present()?;
    Ok(())
}
