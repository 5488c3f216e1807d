//! What the command line's options mean: the scenario a command runs, a run's options, and
//! a design request's arm and settings, each checked with a clear error.

use std::path::PathBuf;
use std::time::Duration;

use controller::ArmParams;
use controller::design::{DesignSettings, MAX_STARTS};
use harness::options::{DEFAULT_PIL_STALL, DEFAULT_STALL, Mode, RunOptions};
use harness::scenario::{MAX_STRENGTH, Scenario};

use crate::args::{Common, TimingArgs};

/// The error of a command.
pub(crate) type Error = Box<dyn std::error::Error>;

/// The scenario at `path`, or the built-in reach.
pub(crate) fn scenario(path: Option<&PathBuf>) -> Result<Scenario, Error> {
    Ok(match path {
        Some(p) => Scenario::load(p)?,
        None => Scenario::reach(),
    })
}

/// A run of `scenario` in `mode` into `out` (default `out/<name>`), with `timing`'s clock and
/// patience, and a progress bar.
pub(crate) fn run(
    scenario: &Scenario,
    mode: Mode,
    out: Option<PathBuf>,
    timing: &TimingArgs,
) -> Result<RunOptions, Error> {
    let ms = |name: &str, v: f64| -> Result<Duration, Error> {
        if v.is_finite() && v > 0.0 && v <= 3.6e6 {
            Ok(Duration::from_secs_f64(v * 1e-3))
        } else {
            Err(format!("--{name} must be positive and at most an hour, got {v}").into())
        }
    };
    let mut opts = RunOptions::new(
        scenario.control_period,
        out.unwrap_or_else(|| PathBuf::from("out").join(&scenario.name)),
    );
    opts.mode = mode;
    if let Some(d) = timing.deadline_ms {
        opts.deadline = ms("deadline-ms", d)?;
    }
    opts.stall = match timing.stall_timeout_ms {
        Some(v) => ms("stall-timeout-ms", v)?,
        None if mode == Mode::Pil => DEFAULT_PIL_STALL,
        None => DEFAULT_STALL,
    };
    opts.realtime = timing.realtime;
    opts.on_miss = timing.on_miss;
    opts.progress = true;
    Ok(opts)
}

/// The arm and the optimiser's settings of a design request.
pub(crate) fn design(common: &Common) -> Result<(ArmParams, DesignSettings), Error> {
    if !(1..=MAX_STARTS).contains(&common.starts) {
        return Err(format!(
            "--starts must be in 1..={MAX_STARTS}, got {}",
            common.starts
        )
        .into());
    }
    let strength = common.strength;
    if !(strength.is_finite() && strength > 0.0 && strength <= MAX_STRENGTH) {
        return Err(format!("--strength must be in (0, {MAX_STRENGTH}], got {strength}").into());
    }
    let settings = DesignSettings {
        starts: common.starts,
        ..DesignSettings::default()
    };
    Ok((ArmParams::nominal(strength, common.hill.is_on()), settings))
}
