//! The firmware's work, the same on the board and on the host (where the QEMU test checks the
//! board against it): the law on each recorded state, and one reach re-design at the switch to
//! the second target, every result written as one JSON line.
//!
//! Lines, in order:
//! - one per state: `{"state":k,"period":ms,"phase":p,"u":[12 f32 bit patterns],
//!   "error_norm":bits,"status":"converged","iterations":n,"step_instructions":i,
//!   "parts":[i; 6],"qp_instructions":i}`, where `parts` splits the step by
//!   `law::StepPart` (measure, hill, forces, assemble, qp, error_norm; each includes one read
//!   of the counter);
//! - one for the re-design (`Controller::redesign`, which also sets the new target), before
//!   the first state of the second phase: `{"redesign":…}` with its α (bit patterns), tip
//!   distance, iterations and instructions;
//! - a summary: [`Summary`].
//!
//! Floats are written as their IEEE-754 bit patterns (`f32::to_bits`), so that a comparison is
//! exact. Instruction counts come from a [`Counter`]; the host's reads zero.

use core::fmt::{self, Write};

use controller::ArmParams;
use controller::design::{DesignSettings, DesignWorkspace, Task};
use controller::law::{Actuation, ArmState, Controller, LawSettings, StepPart};

use crate::reach_states::{COUNT, FIRST_STRAINS, PERIODS, PHASES, STATES, TARGETS};

/// Elements of the arm of the recorded states (the table's N).
pub const ELEMENTS: usize = controller::ELEMENTS;

/// The controller of the replay (its recorded states are the plant's 100 elements); the PIL
/// firmware runs `Controller<f32, N>` on its own grid.
pub type Law = Controller<f32, ELEMENTS>;

/// The re-design's work arrays.
pub type Workspace = DesignWorkspace<f32, ELEMENTS>;

/// The parts of a step ([`StepPart::ALL`]).
pub const PARTS: usize = StepPart::ALL.len();

/// A count of executed instructions.
pub trait Counter {
    /// Instructions executed since the start or the last [`Counter::restart`].
    fn instructions(&mut self) -> u64;

    /// Restarts the count, where that makes later counts independent of what ran before
    /// (see `firmware_common::cortex`); a monotone counter may ignore it.
    fn restart(&mut self) {}
}

/// What the run found, for the last line.
#[derive(Clone, Copy, Debug)]
pub struct Summary {
    /// Control steps run.
    pub steps: usize,
    /// Median instructions per control step.
    pub step_instructions: u64,
    /// Largest instructions of a control step.
    pub step_instructions_max: u64,
    /// Median instructions per QP solve (the step's QP, solved again on its own).
    pub qp_instructions: u64,
    /// Per part of the step ([`StepPart::ALL`]'s order): the median over the states.
    pub parts_median: [u64; PARTS],
    /// Per part of the step: the largest over the states.
    pub parts_max: [u64; PARTS],
    /// The most instructions of a QP solve under the law's caps over [`ADVERSARIAL`] random
    /// problems solved cold (see [`adversarial_qps`]).
    pub qp_worst_instructions: u64,
    /// How many of those problems stopped at a cap.
    pub qp_capped: u32,
    /// Instructions of the re-design.
    pub redesign_instructions: u64,
    /// Whether every activation and error norm was finite and every activation in [0, 1],
    /// and the re-design's too.
    pub ok: bool,
}

/// What a board measures of itself, for its summary line.
#[derive(Clone, Copy, Debug)]
pub struct Memory {
    /// The deepest the stack has been, bytes.
    pub stack_high_water_bytes: usize,
    /// The statics, bytes.
    pub static_ram_bytes: usize,
    /// The clock the board's counter counts at, Hz.
    pub core_hz: u64,
}

impl Summary {
    /// Writes the summary line: the counts, a board's stack and RAM, the sizes of the law and
    /// the workspace, a board's clock, `ok`, the step's parts ([`StepPart::ALL`]'s names) with
    /// their medians and largest counts, and the adversarial QPs'. The host, which counts no
    /// instructions and measures no memory, passes no `board`.
    pub fn write(&self, out: &mut impl Write, board: Option<Memory>) -> fmt::Result {
        write!(
            out,
            "{{\"steps\":{},\"step_instructions\":{},\"step_instructions_max\":{},\
             \"qp_instructions\":{},\"redesign_instructions\":{}",
            self.steps,
            self.step_instructions,
            self.step_instructions_max,
            self.qp_instructions,
            self.redesign_instructions,
        )?;
        if let Some(m) = board {
            let (stack, statics) = (m.stack_high_water_bytes, m.static_ram_bytes);
            write!(
                out,
                ",\"stack_high_water_bytes\":{stack},\"static_ram_bytes\":{statics},\
                 \"ram_used_bytes\":{}",
                statics + stack
            )?;
        }
        write!(
            out,
            ",\"controller_bytes\":{},\"workspace_bytes\":{}",
            core::mem::size_of::<Law>(),
            core::mem::size_of::<Workspace>()
        )?;
        if let Some(m) = board {
            write!(out, ",\"core_hz\":{}", m.core_hz)?;
        }
        write!(out, ",\"ok\":{},\"parts\":\"", self.ok)?;
        for (i, part) in StepPart::ALL.iter().enumerate() {
            if i > 0 {
                out.write_char(',')?;
            }
            out.write_str(part.name())?;
        }
        write!(out, "\",\"parts_median\":")?;
        list(out, self.parts_median)?;
        write!(out, ",\"parts_max\":")?;
        list(out, self.parts_max)?;
        writeln!(
            out,
            ",\"qp_worst_instructions\":{},\"qp_capped\":{}}}",
            self.qp_worst_instructions, self.qp_capped
        )
    }
}

/// The median of `values` (sorted in place); 0 if empty.
fn median(values: &mut [u64]) -> u64 {
    values.sort_unstable();
    match values.len() {
        0 => 0,
        n if n % 2 == 1 => values[n / 2],
        n => (values[n / 2 - 1] + values[n / 2]) / 2,
    }
}

fn in_unit_box(u: &[f32]) -> bool {
    u.iter().all(|v| v.is_finite() && (0.0..=1.0).contains(v))
}

/// Writes `values` as a JSON list of bit patterns.
fn bits(out: &mut impl Write, values: &[f32]) -> fmt::Result {
    list(out, values.iter().map(|v| u64::from(v.to_bits())))
}

/// Writes `values` as a JSON list.
fn list(out: &mut impl Write, values: impl IntoIterator<Item = u64>) -> fmt::Result {
    out.write_char('[')?;
    for (i, v) in values.into_iter().enumerate() {
        if i > 0 {
            out.write_char(',')?;
        }
        write!(out, "{v}")?;
    }
    out.write_char(']')
}

/// Runs the sequence on `law` (set up by [`init`]), writing the lines to `out`.
pub fn run(
    law: &mut Law,
    workspace: &mut Workspace,
    counter: &mut impl Counter,
    out: &mut impl Write,
) -> Summary {
    let mut step_counts = [0u64; COUNT];
    let mut qp_counts = [0u64; COUNT];
    let mut part_counts = [[0u64; COUNT]; PARTS];
    let mut redesign_instructions = 0;
    let mut ok = law.set_target(&FIRST_STRAINS).is_ok();
    let mut phase = 0;
    for (k, state) in STATES.iter().enumerate() {
        if PHASES[k] != phase {
            phase = PHASES[k];
            let (instructions, designed) = redesign(law, workspace, counter, out, phase);
            redesign_instructions = instructions;
            ok &= designed;
        }
        let (counts, stepped) = step(law, state, counter);
        ok &= stepped;
        write_step(out, k, phase, &counts);
        step_counts[k] = counts.step;
        qp_counts[k] = counts.qp;
        for (part, &count) in part_counts.iter_mut().zip(&counts.parts) {
            part[k] = count;
        }
    }
    ok &= finiteness_is_tested_on_board();
    let (qp_worst_instructions, qp_capped) = adversarial_qps(counter);
    let step_instructions_max = step_counts.iter().copied().max().unwrap_or(0);
    let parts_max = part_counts.map(|c| c.iter().copied().max().unwrap_or(0));
    Summary {
        steps: COUNT,
        step_instructions: median(&mut step_counts),
        step_instructions_max,
        qp_instructions: median(&mut qp_counts),
        parts_median: part_counts.map(|mut c| median(&mut c)),
        parts_max,
        qp_worst_instructions,
        qp_capped,
        redesign_instructions,
        ok,
    }
}

/// The re-design for `phase`'s target (one start), and its line; returns its instructions and
/// whether its α and tip distance are finite and in range.
fn redesign(
    law: &mut Law,
    workspace: &mut Workspace,
    counter: &mut impl Counter,
    out: &mut impl Write,
    phase: u8,
) -> (u64, bool) {
    let task = Task::reach(TARGETS[usize::from(phase)]);
    let settings = DesignSettings {
        starts: 1,
        ..DesignSettings::default()
    };
    let start = counter.instructions();
    let d = law.redesign(task, &settings, workspace);
    let instructions = counter.instructions() - start;
    let _ = write!(out, "{{\"redesign\":{{\"phase\":{phase},\"alpha\":");
    let _ = bits(out, &d.alpha);
    let _ = writeln!(
        out,
        ",\"tip_distance\":{},\"iterations\":{},\"evaluations\":{},\"converged\":{},\
         \"instructions\":{instructions}}}}}",
        d.evaluation.tip_distance.to_bits(),
        d.iterations,
        d.evaluations,
        d.status.converged()
    );
    let ok = in_unit_box(&d.alpha) && d.evaluation.tip_distance.is_finite();
    (instructions, ok)
}

/// One recorded state's control step: its answer and instructions, per part and for the QP
/// solved again on its own from the same warm start.
struct StepCounts {
    act: Actuation<f32>,
    step: u64,
    parts: [u64; PARTS],
    qp: u64,
}

/// The law's step on `state`, counted, and whether its answer is finite and in range and the
/// QP solved again gives it.
fn step(
    law: &mut Law,
    state: &ArmState<f32, ELEMENTS>,
    counter: &mut impl Counter,
) -> (StepCounts, bool) {
    let warm = law.last_activations();
    let start = counter.instructions();
    let mut marks = [start; PARTS];
    let act = law.step_probed(state, |part| {
        marks[part as usize] = counter.instructions();
    });
    let step = counter.instructions() - start;
    let mut parts = [0; PARTS];
    let mut previous = start;
    for (count, &mark) in parts.iter_mut().zip(&marks) {
        *count = mark - previous;
        previous = mark;
    }
    let qp_settings = LawSettings::<f32>::default().qp;
    let start = counter.instructions();
    let again = law.qp().solve(&warm, &qp_settings);
    let qp = counter.instructions() - start;
    let ok =
        in_unit_box(&act.activations) && act.error_norm.is_finite() && again.x == act.activations;
    (
        StepCounts {
            act,
            step,
            parts,
            qp,
        },
        ok,
    )
}

/// The line of state `k` (of `phase`).
fn write_step(out: &mut impl Write, k: usize, phase: u8, counts: &StepCounts) {
    let act = &counts.act;
    let _ = write!(
        out,
        "{{\"state\":{k},\"period\":{},\"phase\":{phase},\"u\":",
        PERIODS[k]
    );
    let _ = bits(out, &act.activations);
    let _ = write!(
        out,
        ",\"error_norm\":{},\"status\":\"{}\",\"iterations\":{},\"step_instructions\":{},\
         \"parts\":",
        act.error_norm.to_bits(),
        act.status.name(),
        act.iterations,
        counts.step,
    );
    let _ = list(out, counts.parts);
    let _ = writeln!(out, ",\"qp_instructions\":{}}}", counts.qp);
}

/// The board's own finiteness test (`controller::real::fast::all_finite`, hand-written on a
/// Cortex-M4F) on 29 values, finite, then with a NaN or an infinity at each place: in the
/// blocks of twelve and in the rest alike.
fn finiteness_is_tested_on_board() -> bool {
    use controller::real::fast::all_finite;
    let mut values: [f32; 29] = core::array::from_fn(|k| k as f32 - 14.5);
    let mut ok = all_finite(&values) && all_finite(&[]);
    for k in 0..values.len() {
        let keep = values[k];
        for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            values[k] = bad;
            ok &= !all_finite(&values);
        }
        values[k] = keep;
    }
    ok && all_finite(&values)
}

/// Random problems of [`adversarial_qps`].
pub const ADVERSARIAL: u32 = 64;

/// The QP's worst case under the law's caps: [`ADVERSARIAL`] random problems `H = AᵀA`
/// (`A` uniform in [−1, 1]¹²ˣ¹²), `z = H t` with the unconstrained minimiser `t` uniform in
/// [−0.5, 1.5]¹² (so that many bounds are active), each solved from 0.5 everywhere, far from
/// its answer. Returns the most instructions of a solve and how many stopped at a cap.
pub fn adversarial_qps(counter: &mut impl Counter) -> (u64, u32) {
    use controller::model::MUSCLES;
    use controller::qp::{BoxQp, QpStatus};
    let mut seed = 0x2545_f491_4f6c_dd1d_u64;
    let mut uniform = move || {
        // xorshift64*: a deterministic stream, the same on every board.
        seed ^= seed >> 12;
        seed ^= seed << 25;
        seed ^= seed >> 27;
        (seed.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 40) as f32 / (1u64 << 24) as f32
    };
    let settings = LawSettings::<f32>::default().qp;
    let (mut worst, mut capped) = (0, 0);
    for _ in 0..ADVERSARIAL {
        let a: [[f32; MUSCLES]; MUSCLES] =
            core::array::from_fn(|_| core::array::from_fn(|_| 2.0 * uniform() - 1.0));
        let mut qp = BoxQp::<f32, MUSCLES> {
            h: nalgebra::SMatrix::zeros(),
            z: nalgebra::SVector::zeros(),
            lo: nalgebra::SVector::zeros(),
            hi: nalgebra::SVector::repeat(1.0),
        };
        for i in 0..MUSCLES {
            for j in 0..MUSCLES {
                qp.h[(i, j)] = (0..MUSCLES).map(|k| a[k][i] * a[k][j]).sum();
            }
        }
        let t: [f32; MUSCLES] = core::array::from_fn(|_| 2.0 * uniform() - 0.5);
        for i in 0..MUSCLES {
            qp.z[i] = (0..MUSCLES).map(|j| qp.h[(i, j)] * t[j]).sum();
        }
        counter.restart();
        let start = counter.instructions();
        let sol = qp.solve(&[0.5; MUSCLES], &settings);
        worst = worst.max(counter.instructions() - start);
        capped += u32::from(sol.status == QpStatus::IterationCap);
    }
    (worst, capped)
}

/// Sets `law` up in place for the default arm as a board models it (Hill on).
pub fn init(law: &mut Law) -> bool {
    law.init(&ArmParams::default().for_board(), LawSettings::default())
        .is_ok()
}
