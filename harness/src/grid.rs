//! The controller's grid: how many elements its model has, apart from the plant's
//! [`crate::ELEMENTS`]. The controller is generic in its size at compile time, so each
//! supported grid is built in, and [`at_grid!`](crate::at_grid) picks one at run time.

/// The controller grids a scenario may name (`controller_elements`).
pub use controller::GRIDS;

/// Calls the generic function `f::<NC>(args…)` with `NC` the run-time grid `nc`, one of
/// [`GRIDS`] (the scenario checks it; any other value gets the plant's grid).
#[macro_export]
macro_rules! at_grid {
    ($nc:expr, $f:ident ( $($arg:expr),* $(,)? )) => {
        match $nc {
            10 => $f::<10>($($arg),*),
            20 => $f::<20>($($arg),*),
            25 => $f::<25>($($arg),*),
            50 => $f::<50>($($arg),*),
            _ => $f::<{ $crate::ELEMENTS }>($($arg),*),
        }
    };
}
