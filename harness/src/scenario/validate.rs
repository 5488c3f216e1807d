//! A scenario's checks, run before anything else: names, numbers, timing and phases, each
//! refusal naming the key and the value (the limits are the module's constants, [`super`]'s
//! documentation lists them).

use super::{MAX_DURATION, MAX_NAME, MAX_PLANT_STEPS, MAX_STRENGTH, Scenario, ScenarioError};

impl Scenario {
    /// Every check, in order.
    pub(super) fn validate(&self) -> Result<(), ScenarioError> {
        check_name(&self.name)?;
        self.validate_numbers()?;
        self.validate_timing()?;
        self.validate_phases()
    }

    /// Every rate, weight and stiffness positive (or non-negative) and finite.
    fn validate_numbers(&self) -> Result<(), ScenarioError> {
        positive("duration", self.duration)?;
        positive("dt", self.dt)?;
        positive("control_period", self.control_period)?;
        positive("couple_weight", self.couple_weight)?;
        positive("muscle_strength", self.muscle_strength)?;
        if let Err(e) = crate::grid::check(self.controller_elements) {
            return invalid(format!(
                "`controller_elements` = {} {e}",
                self.controller_elements
            ));
        }
        self.plant.validate()?;
        self.sensor.validate()?;
        self.actuator.validate()?;
        self.sensing.validate(self.control_period)?;
        self.integral.validate(&self.sensing)?;
        if self.muscle_strength > MAX_STRENGTH {
            return invalid(format!(
                "`muscle_strength` = {} is more than {MAX_STRENGTH} times the table's muscles",
                self.muscle_strength
            ));
        }
        positive("contact_stiffness", self.contact_stiffness)?;
        non_negative("damping", self.damping)?;
        non_negative("contact_damping", self.contact_damping)
    }

    /// The run's length within its limits, and the control period a whole number of steps.
    fn validate_timing(&self) -> Result<(), ScenarioError> {
        if self.duration > MAX_DURATION {
            return invalid(format!(
                "`duration` = {} s is longer than the limit of {MAX_DURATION} s",
                self.duration
            ));
        }
        if self.duration / self.dt > MAX_PLANT_STEPS {
            return invalid(format!(
                "`duration` / `dt` = {:.3e} plant steps is more than the limit of \
                 {MAX_PLANT_STEPS:.0e}",
                self.duration / self.dt
            ));
        }
        if self.duration < self.control_period {
            return invalid(format!(
                "`duration` ({} s) must be at least one control period ({} s)",
                self.duration, self.control_period
            ));
        }
        let hold = self.control_period / self.dt;
        if (hold - hold.round()).abs() > 1e-6 * hold || hold.round() < 1.0 {
            return invalid(format!(
                "`control_period` ({} s) must be a whole number of time steps `dt` ({} s)",
                self.control_period, self.dt
            ));
        }
        Ok(())
    }

    /// The phases in order from 0, each with one task the arm can be asked for, and the disc.
    fn validate_phases(&self) -> Result<(), ScenarioError> {
        if self.phases.is_empty() {
            return invalid("at least one `[[phases]]` entry is needed".into());
        }
        if self.phases[0].start != 0.0 {
            return invalid("the first phase must start at 0".into());
        }
        let arm = controller::ArmParams::default();
        for (i, p) in self.phases.iter().enumerate() {
            if !(p.start.is_finite() && p.start >= 0.0 && p.start < self.duration) {
                return invalid(format!(
                    "phase {i}: `start` must lie in [0, duration), got {}",
                    p.start
                ));
            }
            if i > 0 && p.start < self.phases[i - 1].start + self.control_period {
                return invalid(format!(
                    "phase {i}: phases must start in increasing order, at least one control \
                     period apart"
                ));
            }
            match (p.reach, p.grasp) {
                (Some(t), None) => crate::request::check_target(&arm, t)
                    .map_err(|e| ScenarioError::Invalid(format!("phase {i}: {e}")))?,
                (None, Some(true)) if self.disc.is_some() => {}
                (None, Some(true)) => {
                    return invalid(format!("phase {i}: `grasp` needs a `[disc]`"));
                }
                _ => {
                    return invalid(format!(
                        "phase {i}: give exactly one of `reach = [x, y]` or `grasp = true`"
                    ));
                }
            }
        }
        if let Some(d) = self.disc {
            positive("disc.radius", d.radius)?;
            crate::request::check_disc(&arm, d.centre, d.radius)
                .map_err(|e| ScenarioError::Invalid(e.to_string()))?;
        }
        Ok(())
    }
}

/// A refusal with `msg`.
pub(super) fn invalid(msg: String) -> Result<(), ScenarioError> {
    Err(ScenarioError::Invalid(msg))
}

/// Checks that `x` is finite and positive.
fn positive(name: &str, x: f64) -> Result<(), ScenarioError> {
    if x.is_finite() && x > 0.0 {
        Ok(())
    } else {
        invalid(format!("`{name}` must be positive, got {x}"))
    }
}

/// Checks that `x` is finite and not negative.
fn non_negative(name: &str, x: f64) -> Result<(), ScenarioError> {
    if x.is_finite() && x >= 0.0 {
        Ok(())
    } else {
        invalid(format!("`{name}` must be non-negative, got {x}"))
    }
}

/// Checks that `name` can name a folder inside the output root (see the module's limits).
pub fn check_name(name: &str) -> Result<(), ScenarioError> {
    let allowed = |c: char| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.');
    if !name.is_empty()
        && name.len() <= MAX_NAME
        && !name.starts_with('.')
        && name.chars().all(allowed)
    {
        Ok(())
    } else {
        Err(ScenarioError::Invalid(format!(
            "`name` = {name:?} must be 1 to {MAX_NAME} letters, digits, `-`, `_` or `.`, not \
             starting with `.` (it names the output folder)"
        )))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_scenarios_say_what_is_wrong() {
        let cases = [
            (
                "duration = 1.0\n[[phases]]\nstart = 0.0\nreach = [0.1",
                "malformed",
            ),
            (
                "duration = 1.0\nspeed = 3\n[[phases]]\nstart = 0.0\nreach = [0.1, 0.1]",
                "unknown field",
            ),
            (
                "duration = -1.0\n[[phases]]\nstart = 0.0\nreach = [0.1, 0.1]",
                "duration",
            ),
            ("duration = 1.0\nphases = []", "at least one"),
            (
                "duration = 1.0\n[[phases]]\nstart = 0.5\nreach = [0.1, 0.1]",
                "start at 0",
            ),
            (
                "duration = 1.0\n[[phases]]\nstart = 0.0\ngrasp = true",
                "needs a `[disc]`",
            ),
            (
                "duration = 1.0\ncontrol_period = 1.5e-5\n[[phases]]\nstart = 0.0\nreach = [0.1, 0.1]",
                "whole number",
            ),
            (
                "duration = 1.0\n[disc]\ncentre = [0.0, 0.0]\nradius = 0.02\n[[phases]]\nstart = 0.0\ngrasp = true",
                "contains the arm's base",
            ),
            (
                "duration = 1e9\n[[phases]]\nstart = 0.0\nreach = [0.1, 0.1]",
                "longer than the limit of 600 s",
            ),
            (
                "duration = 10.0\ndt = 1e-8\ncontrol_period = 1e-3\n[[phases]]\nstart = 0.0\nreach = [0.1, 0.1]",
                "plant steps",
            ),
            (
                "duration = 1e-4\n[[phases]]\nstart = 0.0\nreach = [0.1, 0.1]",
                "at least one control period",
            ),
            (
                "duration = 1.0\n[[phases]]\nstart = 0.0\nreach = [1e308, -1e308]",
                "within 2 m of the base",
            ),
            (
                "duration = 1.0\n[[phases]]\nstart = 0.0\nreach = [nan, 0.1]",
                "must be finite",
            ),
            (
                "duration = 1.0\nmuscle_strength = 0.0\n[[phases]]\nstart = 0.0\nreach = [0.1, 0.1]",
                "muscle_strength",
            ),
            (
                "duration = 1.0\nmuscle_strength = 11.0\n[[phases]]\nstart = 0.0\nreach = [0.1, 0.1]",
                "more than 10 times",
            ),
            (
                "duration = 1.0\nmuscle_strength = nan\n[[phases]]\nstart = 0.0\nreach = [0.1, 0.1]",
                "muscle_strength",
            ),
            (
                "duration = 1.0\n[plant]\nyoungs_modulus = 0.0\n[[phases]]\nstart = 0.0\nreach = [0.1, 0.1]",
                "`plant.youngs_modulus` = 0 must be a factor in [0.1, 10]",
            ),
            (
                "duration = 1.0\n[plant]\nradii = inf\n[[phases]]\nstart = 0.0\nreach = [0.1, 0.1]",
                "`plant.radii`",
            ),
            (
                "duration = 1.0\n[plant]\nstiffness = 1.2\n[[phases]]\nstart = 0.0\nreach = [0.1, 0.1]",
                "unknown field",
            ),
            (
                "duration = 1.0\n[sensor]\nangle_noise = -1e-3\n[[phases]]\nstart = 0.0\nreach = [0.1, 0.1]",
                "`sensor.angle_noise` = -0.001 must be in [0, 1]",
            ),
            (
                "duration = 1.0\n[sensor]\ndelay = 5000\n[[phases]]\nstart = 0.0\nreach = [0.1, 0.1]",
                "more than 1000 control periods",
            ),
            (
                "duration = 1.0\n[actuator]\nnoise = nan\n[[phases]]\nstart = 0.0\nreach = [0.1, 0.1]",
                "`actuator.noise`",
            ),
            (
                "duration = 1.0\n[disc]\ncentre = [inf, 0.0]\nradius = 0.02\n[[phases]]\nstart = 0.0\ngrasp = true",
                "must be finite",
            ),
        ];
        for (text, needle) in cases {
            let err = Scenario::parse(text).unwrap_err().to_string();
            assert!(err.contains(needle), "{text:?}: {err}");
        }
    }

    /// A name that would lead the output folder out of the output root is refused.
    #[test]
    fn names_stay_inside_the_output_root() {
        let with = |name: &str| {
            format!("name = {name:?}\nduration = 1.0\n[[phases]]\nstart = 0.0\nreach = [0.1, 0.1]")
        };
        for name in [
            "../../../escaped",
            "a/b",
            "a\\b",
            "..",
            ".hidden",
            "",
            "/etc",
        ] {
            let err = Scenario::parse(&with(name)).unwrap_err().to_string();
            assert!(err.contains("`name`"), "{name:?}: {err}");
        }
        for name in ["reach-two-targets", "grasp_1", "v1.2"] {
            assert!(Scenario::parse(&with(name)).is_ok(), "{name:?}");
        }
    }
}
