//! What a design request may ask, checked before anything is designed: a point (a tip target,
//! a disc's centre) within [`MAX_TARGET_LENGTHS`] rest lengths of the base, and a disc that
//! leaves the base free. `harness design` and the scenarios check with the same functions.

use controller::ArmParams;
use controller::design::{Grasp, Reach, Task};
use controller::math::Vector;

/// Why a design request was refused.
#[derive(Debug, PartialEq)]
pub enum RequestError {
    /// The arm's parameters are invalid.
    Params(controller::ParamError),
    /// The disc's radius is not positive.
    Radius(f64),
    /// A target (or disc centre) that is not finite, or farther from the base than
    /// [`MAX_TARGET_LENGTHS`] rest lengths.
    Target {
        /// The point, m.
        point: Vector<f64>,
        /// The largest distance accepted, m.
        limit: f64,
    },
    /// The disc contains (or touches) the arm's clamped base.
    DiscContainsBase {
        /// Distance from the disc's centre to the base, m.
        distance: f64,
        /// The disc's radius plus the base radius, m.
        reach: f64,
    },
}

impl std::fmt::Display for RequestError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Params(e) => write!(f, "invalid arm parameters: {e}"),
            Self::Radius(r) => write!(f, "the disc radius must be positive, got {r} m"),
            Self::Target { point, limit } => write!(
                f,
                "the target {point:?} m must be finite and within {limit} m of the base \
                 ({MAX_TARGET_LENGTHS} rest lengths); a target merely out of the arm's reach \
                 is designed and reported as unreachable"
            ),
            Self::DiscContainsBase { distance, reach } => write!(
                f,
                "the disc contains the arm's base: its centre is {distance:.4} m from the base, \
                 closer than its radius plus the base radius ({reach:.4} m)"
            ),
        }
    }
}

impl std::error::Error for RequestError {}

/// The farthest target from the base a design accepts, in rest lengths `L0`. The arm reaches
/// at most about `L0`; beyond a few `L0` a target is a mistake rather than a task.
pub const MAX_TARGET_LENGTHS: f64 = 10.0;

/// Checks that `point` (a tip target or a disc's centre) is finite and within
/// [`MAX_TARGET_LENGTHS`] rest lengths of the base.
pub fn check_target(arm: &ArmParams, point: Vector<f64>) -> Result<(), RequestError> {
    let limit = MAX_TARGET_LENGTHS * arm.rest_length;
    if point[0].hypot(point[1]) <= limit {
        Ok(())
    } else {
        Err(RequestError::Target { point, limit })
    }
}

/// Checks a design task against the arm (see [`check_target`] and [`check_disc`]).
pub fn check_task(arm: &ArmParams, task: &Task<f64>) -> Result<(), RequestError> {
    match *task {
        Task::Reach(Reach { target }) => check_target(arm, target),
        Task::Grasp(Grasp { centre, radius }) => check_disc(arm, centre, radius),
    }
}

/// Checks a grasp request against the arm.
pub fn check_disc(arm: &ArmParams, centre: Vector<f64>, radius: f64) -> Result<(), RequestError> {
    check_target(arm, centre)?;
    if !(radius > 0.0 && radius.is_finite()) {
        return Err(RequestError::Radius(radius));
    }
    let distance = centre[0].hypot(centre[1]);
    let reach = radius + arm.base_radius;
    if distance <= reach {
        return Err(RequestError::DiscContainsBase { distance, reach });
    }
    Ok(())
}
