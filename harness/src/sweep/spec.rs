//! A sweep's specification (TOML) and the runs it expands into.
//!
//! ```toml
//! name = "stiffness"
//! scenario = "reach.toml"   # relative to this file, or a [scenario] table; default: the
//!                           # built-in reach
//! tolerance = 1e-3          # m: a run succeeds when every phase ends this near its design
//! replicates = 1            # runs per setting, seeds `seed`, `seed + 1`, …
//! seed = 0
//!
//! [set]                     # every run
//! duration = 2.0
//!
//! [grid]                    # the Cartesian product of these lists
//! "plant.youngs_modulus" = [0.8, 1.0, 1.2]
//!
//! [[cases]]                 # named settings, each crossed with the grid
//! name = "slow sensors"
//! set = { "sensor.delay" = 2 }
//!
//! [monte_carlo]             # draws, each crossed with the cases and the grid
//! draws = 16
//! uniform = { "plant.damping" = [0.5, 2.0] }   # [low, high]
//! normal = { "actuator.noise" = [0.01, 0.002] } # [mean, σ]
//! ```
//!
//! A setting is a scenario key, dotted into its tables (`plant.youngs_modulus`,
//! `sensor.delay`, `muscle_strength`, `sensing.model`), set to a number, a boolean or a word
//! of the key's type. The runs are, in order, every case × grid point × draw × replicate (the
//! last fastest); a missing section counts as one empty element. Replicate `r` sets the
//! `[sensor]`'s, the `[actuator]`'s and the `[sensing]`'s seeds to `seed + r` unless a
//! setting names them, so that every setting sees the same noise for the same replicate. Every run's scenario is built and validated before
//! any runs.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, Normal, Uniform};
use serde::Deserialize;
use toml::{Table, Value};

use crate::scenario::Scenario;

/// The most runs a sweep may expand into.
pub const MAX_RUNS: usize = 100_000;

/// The most replicates per setting.
pub const MAX_REPLICATES: u32 = 10_000;

/// The largest first seed: every replicate's seed stays a TOML integer.
pub const MAX_SEED: u64 = (i64::MAX as u64) - MAX_REPLICATES as u64;

/// A sweep as read from TOML (see the module's documentation).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// Names the output folder (the rules of a scenario's name).
    pub name: String,
    /// The scenario every run starts from (default: the built-in reach).
    #[serde(default)]
    pub scenario: Option<BaseScenario>,
    /// A run succeeds when it completes with every phase's tip this near its design at the
    /// phase's end, m.
    #[serde(default = "default_tolerance")]
    pub tolerance: f64,
    /// Runs per setting.
    #[serde(default = "default_replicates")]
    pub replicates: u32,
    /// The first replicate's noise seed, and the Monte Carlo draws' seed.
    #[serde(default)]
    pub seed: u64,
    /// Settings of every run.
    #[serde(default)]
    pub set: Table,
    /// Lists of values whose Cartesian product the sweep runs.
    #[serde(default)]
    pub grid: BTreeMap<String, Vec<Value>>,
    /// Named settings.
    #[serde(default)]
    pub cases: Vec<Case>,
    /// Random settings.
    #[serde(default)]
    pub monte_carlo: Option<MonteCarlo>,
}

fn default_tolerance() -> f64 {
    1e-3
}
fn default_replicates() -> u32 {
    1
}

/// Where a sweep's scenario comes from.
#[derive(Clone, Debug, Deserialize)]
#[serde(untagged)]
pub enum BaseScenario {
    /// A scenario file, relative to the spec's folder.
    File(PathBuf),
    /// A scenario written out in the spec, as a table.
    Inline(Table),
}

/// A named group of settings.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    /// The case's name, in `runs.csv` (no commas, quotes or line breaks).
    pub name: String,
    /// Its settings.
    #[serde(default)]
    pub set: Table,
}

/// Seeded random settings: `draws` points, each key drawn independently.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MonteCarlo {
    /// How many points.
    pub draws: usize,
    /// `[low, high]` per key: uniform in that interval.
    #[serde(default)]
    pub uniform: BTreeMap<String, [f64; 2]>,
    /// `[mean, σ]` per key: Gaussian.
    #[serde(default)]
    pub normal: BTreeMap<String, [f64; 2]>,
}

/// Why a sweep specification was refused.
#[derive(Debug)]
pub struct SpecError(pub String);

impl std::fmt::Display for SpecError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "sweep: {}", self.0)
    }
}

impl std::error::Error for SpecError {}

fn refuse<T>(msg: impl Into<String>) -> Result<T, SpecError> {
    Err(SpecError(msg.into()))
}

/// One run of a sweep.
#[derive(Clone, Debug)]
pub struct PlannedRun {
    /// Its place in the sweep, from 0.
    pub index: usize,
    /// Its case's name (empty without cases).
    pub case: String,
    /// The swept keys' values in this run, in [`Plan::columns`] order, as written in
    /// `runs.csv`.
    pub values: Vec<String>,
    /// The noise seed.
    pub seed: u64,
    /// The scenario it runs.
    pub scenario: Scenario,
}

/// A sweep expanded: its runs and the keys that vary.
#[derive(Clone, Debug)]
pub struct Plan {
    /// The specification.
    pub spec: SweepSpec,
    /// The specification's text, copied into the outputs.
    pub text: String,
    /// The base scenario's text (before `[set]`), copied into the outputs beside the spec,
    /// whose `scenario` path may not resolve from there.
    pub scenario_text: String,
    /// The keys any case, grid or draw sets, sorted.
    pub columns: Vec<String>,
    /// The phases of the base scenario (every run's).
    pub phases: usize,
    /// The runs, in order.
    pub runs: Vec<PlannedRun>,
}

impl Plan {
    /// Reads a specification file and expands it.
    pub fn load(path: &Path) -> Result<Self, Box<dyn std::error::Error>> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| SpecError(format!("cannot read {}: {e}", path.display())))?;
        let folder = path.parent().unwrap_or(Path::new("."));
        Self::parse(&text, folder)
    }

    /// Parses and expands specification `text`, its scenario path relative to `folder`.
    pub fn parse(text: &str, folder: &Path) -> Result<Self, Box<dyn std::error::Error>> {
        let spec: SweepSpec = toml::from_str(text).map_err(|e| SpecError(e.to_string()))?;
        spec.validate()?;
        let base = match &spec.scenario {
            Some(BaseScenario::File(p)) => Scenario::load(&folder.join(p))?,
            Some(BaseScenario::Inline(t)) => Scenario::parse(&toml::to_string(t)?)?,
            None => Scenario::reach(),
        };
        let scenario_text = toml::to_string(&base)?;
        let mut base = full_table(&base)?;
        for (key, v) in &spec.set {
            set(&mut base, key, v)?;
        }
        let phases = build(&base)
            .map_err(|e| SpecError(format!("the scenario with `set` applied: {}", e.0)))?
            .phases
            .len();
        let columns = spec.columns();
        let runs = spec.expand(&base, &columns)?;
        Ok(Self {
            text: text.to_owned(),
            scenario_text,
            spec,
            columns,
            phases,
            runs,
        })
    }
}

impl SweepSpec {
    /// Checks the spec's own values (its name, tolerance, counts, lists and draws).
    pub fn validate(&self) -> Result<(), SpecError> {
        crate::scenario::check_name(&self.name).map_err(|e| SpecError(e.to_string()))?;
        if !(self.tolerance.is_finite() && self.tolerance > 0.0) {
            return refuse(format!("`tolerance` = {} must be positive", self.tolerance));
        }
        if !(1..=MAX_REPLICATES).contains(&self.replicates) {
            return refuse(format!(
                "`replicates` = {} must be in 1..={MAX_REPLICATES}",
                self.replicates
            ));
        }
        if self.seed > MAX_SEED {
            return refuse(format!("`seed` = {} is more than {MAX_SEED}", self.seed));
        }
        for (key, values) in &self.grid {
            if values.is_empty() {
                return refuse(format!("`grid.\"{key}\"` has no values"));
            }
        }
        for case in &self.cases {
            if case.name.is_empty() || case.name.contains([',', '"', '\n', '\r']) {
                return refuse(format!(
                    "case name {:?} must be non-empty, without commas, quotes or line breaks",
                    case.name
                ));
            }
        }
        if let Some(mc) = &self.monte_carlo {
            mc.validate()?;
        }
        let runs = [
            self.cases.len().max(1),
            self.monte_carlo.as_ref().map_or(1, |m| m.draws),
            self.replicates as usize,
        ]
        .into_iter()
        .chain(self.grid.values().map(Vec::len))
        .try_fold(1usize, |n, k| n.checked_mul(k))
        .filter(|n| *n <= MAX_RUNS);
        if runs.is_none() {
            return refuse(format!("the sweep expands into more than {MAX_RUNS} runs"));
        }
        Ok(())
    }

    /// The keys the runs vary, sorted.
    fn columns(&self) -> Vec<String> {
        let mut keys: Vec<String> = self.grid.keys().cloned().collect();
        keys.extend(self.cases.iter().flat_map(|c| c.set.keys().cloned()));
        if let Some(mc) = &self.monte_carlo {
            keys.extend(mc.uniform.keys().chain(mc.normal.keys()).cloned());
        }
        keys.sort();
        keys.dedup();
        keys
    }

    /// Every run: case × grid point × draw × replicate.
    fn expand(&self, base: &Table, columns: &[String]) -> Result<Vec<PlannedRun>, SpecError> {
        let cases = if self.cases.is_empty() {
            vec![Case {
                name: String::new(),
                set: Table::new(),
            }]
        } else {
            self.cases.clone()
        };
        let points = grid_points(&self.grid);
        let draws = match &self.monte_carlo {
            Some(mc) => mc.draw(self.seed)?,
            None => vec![Table::new()],
        };
        let mut runs = Vec::new();
        for case in &cases {
            for point in &points {
                for draw in &draws {
                    for r in 0..self.replicates {
                        let seed = self.seed + u64::from(r);
                        // `[set]` is in the base already; it is named here so that a seed it
                        // sets is kept.
                        let settings = [&self.set, &case.set, point, draw];
                        let index = runs.len();
                        let run = planned(base, &settings, columns, seed, index, &case.name)?;
                        runs.push(run);
                    }
                }
            }
        }
        Ok(runs)
    }
}

impl MonteCarlo {
    fn validate(&self) -> Result<(), SpecError> {
        if self.draws == 0 {
            return refuse("`monte_carlo.draws` must be at least 1");
        }
        for (key, [lo, hi]) in &self.uniform {
            if !(lo.is_finite() && hi.is_finite() && lo < hi && (hi - lo).is_finite()) {
                return refuse(format!(
                    "`monte_carlo.uniform.\"{key}\"` = [{lo}, {hi}] needs finite low < high"
                ));
            }
        }
        for (key, [mean, sd]) in &self.normal {
            if !(mean.is_finite() && sd.is_finite() && *sd > 0.0) {
                return refuse(format!(
                    "`monte_carlo.normal.\"{key}\"` = [{mean}, {sd}] needs a finite mean and \
                     a positive σ"
                ));
            }
            if self.uniform.contains_key(key) {
                return refuse(format!("`{key}` is drawn twice"));
            }
        }
        Ok(())
    }

    /// The draws' settings, from `seed`: per draw, the uniform keys then the normal ones,
    /// each in sorted order.
    fn draw(&self, seed: u64) -> Result<Vec<Table>, SpecError> {
        let mut rng = StdRng::seed_from_u64(seed);
        let mut uniform = Vec::new();
        for (key, [lo, hi]) in &self.uniform {
            let u = Uniform::new(*lo, *hi).map_err(|e| {
                SpecError(format!(
                    "`monte_carlo.uniform.\"{key}\"` = [{lo}, {hi}]: {e}"
                ))
            })?;
            uniform.push((key, u));
        }
        let mut normal = Vec::new();
        for (key, [mean, sd]) in &self.normal {
            let n = Normal::new(*mean, *sd).map_err(|e| {
                SpecError(format!(
                    "`monte_carlo.normal.\"{key}\"` = [{mean}, {sd}]: {e}"
                ))
            })?;
            normal.push((key, n));
        }
        Ok((0..self.draws)
            .map(|_| {
                let mut t = Table::new();
                for (key, u) in &uniform {
                    t.insert((*key).clone(), Value::Float(u.sample(&mut rng)));
                }
                for (key, n) in &normal {
                    t.insert((*key).clone(), Value::Float(n.sample(&mut rng)));
                }
                t
            })
            .collect())
    }
}

/// The grid's points, the last key fastest; one empty point for no grid.
fn grid_points(grid: &BTreeMap<String, Vec<Value>>) -> Vec<Table> {
    grid.iter()
        .fold(vec![Table::new()], |points, (key, values)| {
            points
                .iter()
                .flat_map(|p| {
                    values.iter().map(move |v| {
                        let mut p = p.clone();
                        p.insert(key.clone(), v.clone());
                        p
                    })
                })
                .collect()
        })
}

/// Run `index`: `base` with `settings` applied in order, and the noise seeds.
fn planned(
    base: &Table,
    settings: &[&Table],
    columns: &[String],
    seed: u64,
    index: usize,
    case: &str,
) -> Result<PlannedRun, SpecError> {
    let context = |e: SpecError| SpecError(format!("run {index}: {}", e.0));
    let mut table = base.clone();
    let named = |key: &str| settings.iter().any(|s| s.contains_key(key));
    let seed_value = Value::Integer(i64::try_from(seed).unwrap_or(i64::MAX));
    for key in ["sensor.seed", "actuator.seed", "sensing.seed"] {
        if !named(key) {
            set(&mut table, key, &seed_value).map_err(context)?;
        }
    }
    for s in settings {
        for (key, v) in s.iter() {
            set(&mut table, key, v).map_err(context)?;
        }
    }
    let values = columns
        .iter()
        .map(|key| lookup(&table, key).map(cell))
        .collect::<Result<_, _>>()
        .map_err(context)?;
    let scenario = build(&table).map_err(context)?;
    Ok(PlannedRun {
        index,
        case: case.to_owned(),
        values,
        seed,
        scenario,
    })
}

/// The scenario as a table with every key present, the sections and keys a nominal scenario
/// leaves out (`plant`, `sensor`, `actuator`, `sensing`, `integral`, `muscle_strength`,
/// `controller_elements`) included, so that any key can be set and read.
fn full_table(scenario: &Scenario) -> Result<Table, SpecError> {
    let as_table = |v: Result<Value, toml::ser::Error>| match v {
        Ok(Value::Table(t)) => Ok(t),
        Ok(_) => refuse("a scenario section is not a table"),
        Err(e) => refuse(e.to_string()),
    };
    let mut table = as_table(Value::try_from(scenario))?;
    table.insert(
        "plant".into(),
        Value::Table(as_table(Value::try_from(scenario.plant))?),
    );
    table.insert(
        "sensor".into(),
        Value::Table(as_table(Value::try_from(scenario.sensor))?),
    );
    table.insert(
        "actuator".into(),
        Value::Table(as_table(Value::try_from(scenario.actuator))?),
    );
    table.insert(
        "sensing".into(),
        Value::Table(as_table(Value::try_from(scenario.sensing.clone()))?),
    );
    table.insert(
        "integral".into(),
        Value::Table(as_table(Value::try_from(scenario.integral))?),
    );
    // Keys a scenario leaves out at their defaults.
    table.insert(
        "muscle_strength".into(),
        Value::Float(scenario.muscle_strength),
    );
    let elements = i64::try_from(scenario.controller_elements).unwrap_or(i64::MAX);
    table.insert("controller_elements".into(), Value::Integer(elements));
    Ok(table)
}

/// The scenario a full table describes, validated.
fn build(table: &Table) -> Result<Scenario, SpecError> {
    let text = toml::to_string(table).map_err(|e| SpecError(e.to_string()))?;
    Scenario::parse(&text).map_err(|e| SpecError(e.to_string()))
}

/// Sets dotted `key` in `table` to `value`: the key must name a number, a boolean or a word
/// (`sensing.model`) of the scenario, and `value` have its type (an integer for a float is
/// taken as a float).
fn set(table: &mut Table, key: &str, value: &Value) -> Result<(), SpecError> {
    if key == "name" {
        return refuse("`name` is not a setting: a sweep names its runs itself");
    }
    let (path, last) = match key.rsplit_once('.') {
        Some((path, last)) => (Some(path), last),
        None => (None, key),
    };
    let mut t = table;
    for part in path.into_iter().flat_map(|p| p.split('.')) {
        t = match t.get_mut(part) {
            Some(Value::Table(inner)) => inner,
            _ => return refuse(format!("`{key}` is not a scenario setting")),
        };
    }
    let slot = match t.get_mut(last) {
        Some(slot) => slot,
        None => return refuse(format!("`{key}` is not a scenario setting")),
    };
    *slot = match (&*slot, value) {
        (Value::Float(_), Value::Float(f)) => Value::Float(*f),
        (Value::Float(_), Value::Integer(i)) => Value::Float(*i as f64),
        (Value::Integer(_), Value::Integer(_))
        | (Value::Boolean(_), Value::Boolean(_))
        | (Value::String(_), Value::String(_)) => value.clone(),
        (Value::Float(_) | Value::Integer(_) | Value::Boolean(_) | Value::String(_), _) => {
            return refuse(format!("`{key}` takes {}, not {value}", type_name(slot)));
        }
        _ => {
            return refuse(format!(
                "`{key}` is not a number, a boolean or a word, not a setting"
            ));
        }
    };
    Ok(())
}

fn type_name(v: &Value) -> &'static str {
    match v {
        Value::Float(_) => "a number",
        Value::Integer(_) => "an integer",
        Value::Boolean(_) => "a boolean",
        Value::String(_) => "a word",
        _ => "something else",
    }
}

/// The value of dotted `key` in `table`.
fn lookup<'a>(table: &'a Table, key: &str) -> Result<&'a Value, SpecError> {
    let mut parts = key.split('.').peekable();
    let mut t = table;
    while let Some(part) = parts.next() {
        match (t.get(part), parts.peek()) {
            (Some(Value::Table(inner)), Some(_)) => t = inner,
            (Some(v), None) => return Ok(v),
            _ => break,
        }
    }
    refuse(format!("`{key}` is not a scenario setting"))
}

/// A value as `runs.csv` writes it (numbers in Rust's shortest round-trip form).
fn cell(v: &Value) -> String {
    match v {
        Value::Float(f) => f.to_string(),
        Value::Integer(i) => i.to_string(),
        Value::Boolean(b) => b.to_string(),
        other => other.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SCENARIO: &str = "[scenario]\nduration = 0.1\nphases = [{ start = 0.0, reach = \
                            [0.1, 0.12] }]\n";

    fn plan(body: &str) -> Plan {
        Plan::parse(&format!("name = \"t\"\n{body}\n{SCENARIO}"), Path::new(".")).unwrap()
    }

    #[test]
    fn runs_are_cases_by_grid_by_replicates_the_last_fastest() {
        let p = plan(
            "replicates = 2\nseed = 5\n[grid]\n\"plant.damping\" = [0.5, 2]\n\
             \"sensor.delay\" = [0, 3]\n[[cases]]\nname = \"a\"\n[[cases]]\nname = \"b\"\n\
             set = { \"sensor.position_noise\" = 1e-4, \"actuator.seed\" = 99 }",
        );
        assert_eq!(
            p.columns,
            [
                "actuator.seed",
                "plant.damping",
                "sensor.delay",
                "sensor.position_noise"
            ]
        );
        assert_eq!(p.runs.len(), 2 * 4 * 2);
        let r = &p.runs[11]; // case b, damping 0.5, delay 3, replicate 1
        assert_eq!((r.index, r.case.as_str(), r.seed), (11, "b", 6));
        assert_eq!(r.values, ["99", "0.5", "3", "0.0001"]);
        assert_eq!(r.scenario.plant.damping, 0.5, "an integer taken as a float");
        assert_eq!(r.scenario.sensor.delay, 3);
        assert_eq!(r.scenario.sensor.seed, 6, "the replicate's seed");
        assert_eq!(r.scenario.actuator.seed, 99, "a named seed is kept");
        let r = &p.runs[0];
        assert_eq!(
            r.values,
            ["5", "0.5", "0", "0"],
            "unset keys read as the scenario's"
        );
        assert_eq!(p.runs[6].scenario.plant.damping, 2.0);
    }

    #[test]
    fn monte_carlo_draws_are_seeded_and_in_range() {
        let body = "seed = 3\n[monte_carlo]\ndraws = 50\nuniform = { \"plant.youngs_modulus\" \
                    = [0.8, 1.2] }\nnormal = { \"sensor.position_noise\" = [1e-3, 1e-4] }";
        let (a, b) = (plan(body), plan(body));
        let e: Vec<f64> = a
            .runs
            .iter()
            .map(|r| r.scenario.plant.youngs_modulus)
            .collect();
        let e2: Vec<f64> = b
            .runs
            .iter()
            .map(|r| r.scenario.plant.youngs_modulus)
            .collect();
        assert_eq!(e, e2, "the same seed draws the same points");
        assert!(e.iter().all(|v| (0.8..1.2).contains(v)));
        let mean = e.iter().sum::<f64>() / 50.0;
        // The mean of 50 uniform draws on [0.8, 1.2]: σ = 0.4/√12/√50 = 0.016; 4σ.
        assert!((mean - 1.0).abs() < 0.065, "{mean}");
        let noise: Vec<f64> = a
            .runs
            .iter()
            .map(|r| r.scenario.sensor.position_noise)
            .collect();
        let m = noise.iter().sum::<f64>() / 50.0;
        // σ/√50 = 1.4e-5; 4σ.
        assert!((m - 1e-3).abs() < 6e-5, "{m}");
        let other = plan(&body.replace("seed = 3", "seed = 4"));
        assert_ne!(other.runs[0].scenario.plant.youngs_modulus, e[0]);
    }

    #[test]
    fn a_seed_set_for_every_run_is_kept() {
        let p = plan("replicates = 2\n[set]\n\"sensor.seed\" = 7");
        assert!(p.runs.iter().all(|r| r.scenario.sensor.seed == 7));
        assert_eq!(
            p.runs[1].scenario.actuator.seed, 1,
            "the other seed is the replicate's"
        );
    }

    #[test]
    fn keys_left_out_at_their_defaults_can_be_swept() {
        let p = plan("[grid]\nmuscle_strength = [1, 1.5]\ncontroller_elements = [25, 100]");
        assert_eq!(p.runs.len(), 4);
        // Columns sorted; the grid's last key fastest.
        assert_eq!(p.runs[1].values, ["25", "1.5"]);
        assert_eq!(p.runs[1].scenario.muscle_strength, 1.5);
        assert_eq!(p.runs[1].scenario.controller_elements, 25);
        assert_eq!(p.runs[2].values, ["100", "1"]);
    }

    #[test]
    fn set_applies_to_every_run_and_is_not_a_column() {
        let p = plan("[set]\nduration = 0.05\n\"sensor.delay\" = 1");
        assert_eq!(p.runs.len(), 1);
        assert!(p.columns.is_empty());
        assert_eq!(p.runs[0].scenario.duration, 0.05);
        assert_eq!(p.runs[0].scenario.sensor.delay, 1);
    }
}
