//! `harness sweep` and `harness sweep-merge`: many independent in-process runs of perturbed
//! scenarios (a grid, named cases, a seeded Monte Carlo; see [`spec`]), on every core, and
//! their tables, summary and figures.
//!
//! A sweep writes, into its output folder: `sweep.toml` (the spec it ran), `scenario.toml` (its
//! base scenario, before `[set]`), `runs.csv` (one row
//! per run, the same bytes for the same spec on any machine; see [`table`]), `wall.csv` (each
//! run's wall time and deadline misses, which depend on the machine), `sweep.json` (the
//! success rate and the error distributions; see [`stats`]) and the figures ([`plots`]).
//!
//! **Shards.** `--shard K/N` runs the runs whose number is `K − 1` modulo `N` (an equal share,
//! the grid's neighbours spread over the shards) and writes `runs.csv`, `wall.csv`,
//! `sweep.toml`, `scenario.toml` and `shard.json`; `sweep-merge` checks that its folders hold every shard of
//! one spec once and writes what the unsharded sweep writes, `runs.csv` byte for byte.

pub mod plots;
pub mod settle;
pub mod spec;
pub mod stats;
pub mod table;

use std::path::{Path, PathBuf};
use std::time::Instant;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::run;
use crate::setup::Setup;
use spec::{Plan, PlannedRun, SweepSpec};
use stats::SweepSummary;
use table::{Outcome, PhaseEnd, Row, Runs, Timing};

type Error = Box<dyn std::error::Error>;

/// One share of a sweep: the `k`-th (from 1) of `n`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// Which share, 1..=n.
    pub k: usize,
    /// How many shares.
    pub n: usize,
}

impl std::str::FromStr for Shard {
    type Err = String;

    /// Reads `K/N`, 1 ≤ K ≤ N.
    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("a shard is K/N with 1 ≤ K ≤ N, got `{s}`");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let (k, n): (usize, usize) = (k.parse().map_err(|_| bad())?, n.parse().map_err(|_| bad())?);
        if k >= 1 && k <= n {
            Ok(Self { k, n })
        } else {
            Err(bad())
        }
    }
}

impl Shard {
    /// Whether run `index` belongs to this share.
    pub fn holds(self, index: usize) -> bool {
        index % self.n == self.k - 1
    }
}

/// How to run a sweep.
#[derive(Clone, Debug)]
pub struct SweepOptions {
    /// The output folder.
    pub out: PathBuf,
    /// Only this share of the runs.
    pub shard: Option<Shard>,
    /// Worker threads (default: one per core, or `RAYON_NUM_THREADS`).
    pub jobs: Option<usize>,
    /// Show a progress bar on standard error.
    pub progress: bool,
}

/// What a sweep did, for the command's report.
#[derive(Clone, Debug)]
pub struct SweepReport {
    /// Runs done (the shard's, when sharded).
    pub runs: usize,
    /// The whole sweep's summary (unsharded runs only).
    pub summary: Option<SweepSummary>,
    /// The figures drawn.
    pub figures: Vec<String>,
    /// Wall time of the runs, s.
    pub wall_s: f64,
}

/// `shard.json`: which share of which sweep a folder holds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct ShardRecord {
    sweep: String,
    shard: Shard,
    /// Runs in the whole sweep.
    runs: usize,
}

impl ShardRecord {
    /// The record read from `dir`'s `shard.json`, its numbers checked as `--shard` checks
    /// them.
    fn read(dir: &Path) -> Result<Self, Error> {
        let record: Self = serde_json::from_str(&read(&dir.join("shard.json"))?)
            .map_err(|e| format!("{}: shard.json: {e}", dir.display()))?;
        let Shard { k, n } = record.shard;
        if !(1 <= k && k <= n && n <= spec::MAX_RUNS && record.runs <= spec::MAX_RUNS) {
            return Err(format!(
                "{}: shard.json: shard {k}/{n} of {} runs is not a share of a sweep",
                dir.display(),
                record.runs
            )
            .into());
        }
        Ok(record)
    }
}

/// Runs `plan` (its share `opts.shard`) and writes its outputs into `opts.out`.
pub fn run(plan: &Plan, opts: &SweepOptions) -> Result<SweepReport, Error> {
    std::fs::create_dir_all(&opts.out).map_err(write_error(&opts.out))?;
    write(&opts.out.join("sweep.toml"), &plan.text)?;
    write(&opts.out.join("scenario.toml"), &plan.scenario_text)?;
    let mine: Vec<&PlannedRun> = plan
        .runs
        .iter()
        .filter(|r| opts.shard.is_none_or(|s| s.holds(r.index)))
        .collect();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.jobs.unwrap_or(0))
        .build()?;
    let bar = progress_bar(&plan.spec.name, mine.len() as u64, opts.progress);
    let started = Instant::now();
    let results: Vec<(Row, Timing)> = pool.install(|| {
        mine.par_iter()
            .map(|r| {
                let done = one(r, plan.spec.tolerance);
                bar.inc(1);
                done
            })
            .collect()
    });
    bar.finish_and_clear();
    let wall_s = started.elapsed().as_secs_f64();
    let (rows, timings): (Vec<Row>, Vec<Timing>) = results.into_iter().unzip();
    let runs = Runs {
        columns: plan.columns.clone(),
        phases: plan.phases,
        rows,
    };
    let mut report = SweepReport {
        runs: mine.len(),
        summary: None,
        figures: Vec::new(),
        wall_s,
    };
    match opts.shard {
        Some(shard) => {
            write_tables(&opts.out, &runs, &timings)?;
            let record = ShardRecord {
                sweep: plan.spec.name.clone(),
                shard,
                runs: plan.runs.len(),
            };
            write(
                &opts.out.join("shard.json"),
                &serde_json::to_string_pretty(&record)?,
            )?;
        }
        None => {
            let (summary, figures) = finish(&opts.out, &plan.spec, &runs, &timings)?;
            report.summary = Some(summary);
            report.figures = figures;
        }
    }
    Ok(report)
}

/// Joins the shards in `dirs` into `out`: the tables, `sweep.toml`, `sweep.json` and the
/// figures one unsharded run writes. Refuses shards of different specs, a shard missing or
/// given twice, and rows that are not their shard's.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<(SweepSummary, Vec<String>), Error> {
    let mut text: Option<String> = None;
    let mut scenario: Option<String> = None;
    let mut shards: Vec<(ShardRecord, Runs, Vec<Timing>)> = Vec::new();
    for dir in dirs {
        let spec_text = read(&dir.join("sweep.toml"))?;
        if text.as_ref().is_some_and(|t| *t != spec_text) {
            return Err(format!("{}: a different sweep's shard", dir.display()).into());
        }
        text = Some(spec_text);
        let record = ShardRecord::read(dir)?;
        let base = read(&dir.join("scenario.toml"))?;
        if scenario.as_ref().is_some_and(|b| *b != base) {
            return Err(format!("{}: a shard of another base scenario", dir.display()).into());
        }
        scenario = Some(base);
        let runs = Runs::parse(&read(&dir.join("runs.csv"))?)
            .map_err(|e| format!("{}: {e}", dir.display()))?;
        let wall = table::parse_wall(&read(&dir.join("wall.csv"))?)
            .map_err(|e| format!("{}: {e}", dir.display()))?;
        check_shard(dir, &record, &runs, &wall)?;
        shards.push((record, runs, wall));
    }
    let text = text.ok_or("sweep-merge: no folders given")?;
    let spec: SweepSpec = toml::from_str(&text)?;
    spec.validate()?;
    let first = &shards[0];
    let n = first.0.shard.n;
    let mut seen = vec![false; n];
    for (record, runs, _) in &shards {
        if record.shard.n != n || record.runs != first.0.runs || runs.header() != first.1.header() {
            return Err("sweep-merge: the shards split the sweep differently".into());
        }
        if std::mem::replace(&mut seen[record.shard.k - 1], true) {
            return Err(format!("sweep-merge: shard {}/{n} is given twice", record.shard.k).into());
        }
    }
    if let Some(k) = seen.iter().position(|s| !s) {
        return Err(format!("sweep-merge: shard {}/{n} is missing", k + 1).into());
    }
    let mut runs = Runs {
        rows: Vec::new(),
        ..first.1.clone()
    };
    let mut timings = Vec::new();
    for (_, r, w) in shards {
        runs.rows.extend(r.rows);
        timings.extend(w);
    }
    runs.rows.sort_by_key(|r| r.run);
    timings.sort_by_key(|t| t.run);
    std::fs::create_dir_all(out).map_err(write_error(out))?;
    write(&out.join("sweep.toml"), &text)?;
    write(&out.join("scenario.toml"), &scenario.unwrap_or_default())?;
    finish(out, &spec, &runs, &timings)
}

/// A shard's rows are exactly its share of the sweep, its timings theirs.
fn check_shard(
    dir: &Path,
    record: &ShardRecord,
    runs: &Runs,
    wall: &[Timing],
) -> Result<(), Error> {
    let expected: Vec<usize> = (0..record.runs)
        .filter(|i| record.shard.holds(*i))
        .collect();
    let rows: Vec<usize> = runs.rows.iter().map(|r| r.run).collect();
    let timed: Vec<usize> = wall.iter().map(|t| t.run).collect();
    if rows != expected || timed != expected {
        return Err(format!(
            "{}: shard {}/{} does not hold its share of the {} runs (an unfinished shard?)",
            dir.display(),
            record.shard.k,
            record.shard.n,
            record.runs
        )
        .into());
    }
    Ok(())
}

/// Writes the tables, `sweep.json` and the figures of a whole sweep.
fn finish(
    out: &Path,
    spec: &SweepSpec,
    runs: &Runs,
    timings: &[Timing],
) -> Result<(SweepSummary, Vec<String>), Error> {
    write_tables(out, runs, timings)?;
    let summary = stats::summarise(&spec.name, spec.tolerance, runs);
    write(
        &out.join("sweep.json"),
        &serde_json::to_string_pretty(&summary)?,
    )?;
    let figures = plots::draw(out, runs, spec.tolerance).map_err(|e| format!("figures: {e}"))?;
    Ok((summary, figures))
}

fn write_tables(out: &Path, runs: &Runs, timings: &[Timing]) -> Result<(), Error> {
    write(&out.join("runs.csv"), &runs.to_csv())?;
    write(&out.join("wall.csv"), &table::wall_csv(timings))
}

/// Runs one planned run; its row and its timing.
fn one(r: &PlannedRun, tolerance: f64) -> (Row, Timing) {
    let started = Instant::now();
    let result = run::in_memory_series(&r.scenario);
    let wall_s = started.elapsed().as_secs_f64();
    let deadline_misses = result.as_ref().map_or(0, |(s, _)| s.deadline_misses);
    let schedule = Setup::of(&r.scenario).schedule;
    let outcome = result
        .map(|(s, series)| {
            let settle = settle::settle_times(&schedule, &series, tolerance);
            let phases: Vec<PhaseEnd> = s
                .phases
                .iter()
                .zip(settle)
                .map(|(p, settle_s)| PhaseEnd {
                    tip_to_target: p.final_tip_distance,
                    tip_to_design: p.final_to_design_distance,
                    error_ratio: p.error_ratio_end,
                    settle_s,
                })
                .collect();
            Outcome {
                success: phases.iter().all(|p| p.tip_to_design <= tolerance),
                phases,
                max_penetration: s.max_penetration.unwrap_or(0.0),
                qp_failures: s.qp_failures,
            }
        })
        .map_err(|e| table::status_cell(&e.to_string()));
    let row = Row {
        run: r.index,
        case: r.case.clone(),
        values: r.values.clone(),
        seed: r.seed,
        outcome,
    };
    let timing = Timing {
        run: r.index,
        wall_s,
        deadline_misses,
    };
    (row, timing)
}

fn progress_bar(name: &str, runs: u64, shown: bool) -> ProgressBar {
    let bar = if shown {
        ProgressBar::new(runs)
    } else {
        ProgressBar::with_draw_target(Some(runs), ProgressDrawTarget::hidden())
    };
    if let Ok(style) = ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} runs ({eta})") {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_message(name.to_owned());
    bar
}

fn write_error(path: &Path) -> impl Fn(std::io::Error) -> Error + '_ {
    move |e| format!("cannot write {}: {e}", path.display()).into()
}

fn write(path: &Path, text: &str) -> Result<(), Error> {
    std::fs::write(path, text).map_err(write_error(path))
}

fn read(path: &Path) -> Result<String, Error> {
    std::fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()).into())
}
