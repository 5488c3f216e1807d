//! A sweep's results as tables: `runs.csv`, one row per run and the same bytes for the same
//! sweep, and `wall.csv`, what depends on the machine (each run's wall time and deadline
//! misses).
//!
//! `runs.csv`'s columns: `run` (its place in the sweep, from 0), `case`, one column per swept
//! key (its value in the run), `seed` (the noise seed), `status` (`ok`, or why the run
//! failed), `success` (the run completed with every phase's tip within the sweep's tolerance
//! of its design), then per phase `p` (from 1) `phase{p}_tip_to_target`,
//! `phase{p}_tip_to_design` (m, at the phase's end), `phase{p}_error_ratio` (‖e‖/‖e(0)‖
//! there) and `phase{p}_settle_s` (s from the phase's start until the tip stays within the
//! sweep's tolerance of the phase's target; empty if it does not by the phase's end),
//! `max_penetration` (m; 0 without a disc) and `qp_failures` (control steps whose QP did not
//! converge). A failed run's numbers are empty. Numbers are written in Rust's shortest
//! round-trip form, so that a table read back is the table written.

use std::fmt::Write as _;
use std::str::FromStr;

/// A phase's end in one run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhaseEnd {
    /// The tip's distance from the phase's target, m.
    pub tip_to_target: f64,
    /// The tip's distance from its design's tip, m.
    pub tip_to_design: f64,
    /// ‖e‖/‖e(0)‖ at the phase's end.
    pub error_ratio: f64,
    /// From the phase's start until the tip stays within the sweep's tolerance of the
    /// target, s; `None` if it is not within it at the phase's last control step.
    pub settle_s: Option<f64>,
}

/// What a completed run measured.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    /// Each phase's end, in order.
    pub phases: Vec<PhaseEnd>,
    /// The largest penetration into the disc over the run, m (0 without a disc).
    pub max_penetration: f64,
    /// Control steps whose QP did not converge.
    pub qp_failures: u64,
    /// Every phase ended within the sweep's tolerance of its design.
    pub success: bool,
}

/// One run's row of `runs.csv`.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// The run's place in the sweep, from 0.
    pub run: usize,
    /// Its case (empty without cases).
    pub case: String,
    /// The swept keys' values, in the table's column order.
    pub values: Vec<String>,
    /// The noise seed.
    pub seed: u64,
    /// What it measured, or why it failed (one line, no commas).
    pub outcome: Result<Outcome, String>,
}

/// One run's row of `wall.csv`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Timing {
    /// The run's place in the sweep.
    pub run: usize,
    /// Its wall time, s.
    pub wall_s: f64,
    /// Its controller's answers later than one control period of wall time.
    pub deadline_misses: u64,
}

/// `runs.csv` as a whole.
#[derive(Clone, Debug, PartialEq)]
pub struct Runs {
    /// The swept keys.
    pub columns: Vec<String>,
    /// Phases per run.
    pub phases: usize,
    /// The rows, by run.
    pub rows: Vec<Row>,
}

/// Why a table could not be read.
#[derive(Debug)]
pub struct TableError(pub String);

impl std::fmt::Display for TableError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for TableError {}

const PHASE_FIELDS: [&str; 4] = ["tip_to_target", "tip_to_design", "error_ratio", "settle_s"];

/// A failure's text as a single `status` cell: one line, no commas or quotes.
pub fn status_cell(error: &str) -> String {
    error.replace(',', ";").replace(['"', '\n', '\r'], " ")
}

impl Runs {
    /// The header line (without its line break).
    pub fn header(&self) -> String {
        let mut h = String::from("run,case");
        for c in &self.columns {
            let _ = write!(h, ",{c}");
        }
        h.push_str(",seed,status,success");
        for p in 1..=self.phases {
            for f in PHASE_FIELDS {
                let _ = write!(h, ",phase{p}_{f}");
            }
        }
        h.push_str(",max_penetration,qp_failures");
        h
    }

    /// The whole file's text.
    pub fn to_csv(&self) -> String {
        let mut text = self.header();
        text.push('\n');
        for row in &self.rows {
            text.push_str(&self.line(row));
            text.push('\n');
        }
        text
    }

    fn line(&self, row: &Row) -> String {
        let mut l = format!("{},{}", row.run, row.case);
        for v in &row.values {
            let _ = write!(l, ",{v}");
        }
        let _ = write!(l, ",{}", row.seed);
        match &row.outcome {
            Ok(o) => {
                let _ = write!(l, ",ok,{}", o.success);
                for p in 0..self.phases {
                    match o.phases.get(p) {
                        Some(e) => {
                            let _ = write!(
                                l,
                                ",{},{},{},",
                                e.tip_to_target, e.tip_to_design, e.error_ratio
                            );
                            if let Some(t) = e.settle_s {
                                let _ = write!(l, "{t}");
                            }
                        }
                        None => l.push_str(&",".repeat(PHASE_FIELDS.len())),
                    }
                }
                let _ = write!(l, ",{},{}", o.max_penetration, o.qp_failures);
            }
            Err(why) => {
                let _ = write!(l, ",{},false", status_cell(why));
                l.push_str(&",".repeat(PHASE_FIELDS.len() * self.phases + 2));
            }
        }
        l
    }

    /// Reads a `runs.csv`.
    pub fn parse(text: &str) -> Result<Self, TableError> {
        let mut lines = text.lines();
        let header: Vec<&str> = lines
            .next()
            .ok_or_else(|| TableError("runs.csv is empty".into()))?
            .split(',')
            .collect();
        let seed_at = header
            .iter()
            .position(|h| *h == "seed")
            .filter(|i| *i >= 2 && header[..2] == ["run", "case"])
            .ok_or_else(|| TableError("runs.csv: not a sweep's header".into()))?;
        // After `seed`: status, success, the phases' fields, max_penetration, qp_failures.
        let tail = header.len().saturating_sub(seed_at + 5);
        if header.len() < seed_at + 5 || tail % PHASE_FIELDS.len() != 0 {
            return Err(TableError("runs.csv: not a sweep's header".into()));
        }
        let runs = Self {
            columns: header[2..seed_at].iter().map(|s| s.to_string()).collect(),
            phases: tail / PHASE_FIELDS.len(),
            rows: Vec::new(),
        };
        if runs.header() != header.join(",") {
            return Err(TableError("runs.csv: not a sweep's header".into()));
        }
        let rows = lines
            .enumerate()
            .map(|(i, l)| {
                runs.parse_row(l)
                    .map_err(|e| TableError(format!("runs.csv line {}: {e}", i + 2)))
            })
            .collect::<Result<_, _>>()?;
        Ok(Self { rows, ..runs })
    }

    fn parse_row(&self, line: &str) -> Result<Row, String> {
        let cells: Vec<&str> = line.split(',').collect();
        let width = self.header().split(',').count();
        if cells.len() != width {
            return Err(format!("{} cells, the header has {width}", cells.len()));
        }
        let k = self.columns.len();
        let run = number(cells[0])?;
        let seed = number(cells[2 + k])?;
        let status = cells[3 + k];
        let outcome = if status == "ok" {
            let numbers = &cells[5 + k..];
            let phases = numbers[..PHASE_FIELDS.len() * self.phases]
                .chunks(PHASE_FIELDS.len())
                .filter(|c| !c[0].is_empty())
                .map(|c| {
                    Ok(PhaseEnd {
                        tip_to_target: number(c[0])?,
                        tip_to_design: number(c[1])?,
                        error_ratio: number(c[2])?,
                        settle_s: (!c[3].is_empty()).then(|| number(c[3])).transpose()?,
                    })
                })
                .collect::<Result<_, String>>()?;
            let n = numbers.len();
            Ok(Outcome {
                phases,
                max_penetration: number(numbers[n - 2])?,
                qp_failures: number(numbers[n - 1])?,
                success: number(cells[4 + k])?,
            })
        } else {
            Err(status.to_owned())
        };
        Ok(Row {
            run,
            case: cells[1].to_owned(),
            values: cells[2..2 + k].iter().map(|s| s.to_string()).collect(),
            seed,
            outcome,
        })
    }
}

fn number<T: FromStr>(cell: &str) -> Result<T, String> {
    cell.parse()
        .map_err(|_| format!("`{cell}` is not a number"))
}

/// `wall.csv`'s header.
pub const WALL_HEADER: &str = "run,wall_s,deadline_misses";

/// `wall.csv`'s text.
pub fn wall_csv(timings: &[Timing]) -> String {
    let mut text = format!("{WALL_HEADER}\n");
    for t in timings {
        let _ = writeln!(text, "{},{},{}", t.run, t.wall_s, t.deadline_misses);
    }
    text
}

/// Reads a `wall.csv`.
pub fn parse_wall(text: &str) -> Result<Vec<Timing>, TableError> {
    let mut lines = text.lines();
    if lines.next() != Some(WALL_HEADER) {
        return Err(TableError("wall.csv: not a sweep's header".into()));
    }
    lines
        .enumerate()
        .map(|(i, l)| timing(l).map_err(|e| TableError(format!("wall.csv line {}: {e}", i + 2))))
        .collect()
}

fn timing(line: &str) -> Result<Timing, String> {
    match line.split(',').collect::<Vec<_>>()[..] {
        [run, wall, misses] => Ok(Timing {
            run: number(run)?,
            wall_s: number(wall)?,
            deadline_misses: number(misses)?,
        }),
        _ => Err("three cells expected".to_owned()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table() -> Runs {
        let ok = Outcome {
            phases: vec![
                PhaseEnd {
                    tip_to_target: 1.25e-4,
                    tip_to_design: 0.1 + 0.2,
                    error_ratio: 3.3e-7,
                    settle_s: Some(1.137),
                },
                PhaseEnd {
                    tip_to_target: 0.0307,
                    tip_to_design: f64::MIN_POSITIVE,
                    error_ratio: 1.0 / 3.0,
                    settle_s: None,
                },
            ],
            max_penetration: 0.0,
            qp_failures: 3,
            success: true,
        };
        Runs {
            columns: vec!["plant.youngs_modulus".into(), "sensor.delay".into()],
            phases: 2,
            rows: vec![
                Row {
                    run: 0,
                    case: "stiff".into(),
                    values: vec!["0.8".into(), "2".into()],
                    seed: 7,
                    outcome: Ok(ok),
                },
                Row {
                    run: 1,
                    case: String::new(),
                    values: vec!["1.2".into(), "0".into()],
                    seed: 8,
                    outcome: Err(status_cell("plant: blew up, at t = 0.1\nsecond line")),
                },
            ],
        }
    }

    #[test]
    fn a_table_read_back_is_the_table_written() {
        let t = table();
        let text = t.to_csv();
        assert_eq!(Runs::parse(&text).unwrap(), t);
        assert_eq!(Runs::parse(&text).unwrap().to_csv(), text);
        assert!(text.contains(",plant: blew up; at t = 0.1 second line,false,"));
    }

    #[test]
    fn malformed_tables_are_refused() {
        let text = table().to_csv();
        assert!(Runs::parse("").is_err());
        assert!(Runs::parse("a,b,c\n").is_err());
        let short = text.replace(",2,7,ok", ",2,ok");
        assert!(Runs::parse(&short).unwrap_err().0.contains("line 2"));
        let bad = text.replace("0.8", "zero");
        assert!(Runs::parse(&bad).is_ok(), "values are kept as written");
        let bad = text.replace(",3\n", ",three\n");
        assert!(Runs::parse(&bad).unwrap_err().0.contains("three"));
    }

    #[test]
    fn wall_times_read_back() {
        let t = [
            Timing {
                run: 0,
                wall_s: 1.5,
                deadline_misses: 0,
            },
            Timing {
                run: 3,
                wall_s: 0.1 + 0.2,
                deadline_misses: 2,
            },
        ];
        assert_eq!(parse_wall(&wall_csv(&t)).unwrap(), t);
        assert!(parse_wall("run,wall\n").is_err());
    }
}
