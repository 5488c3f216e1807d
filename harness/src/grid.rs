//! The controller's grid: how many elements its model has, apart from the plant's
//! [`crate::ELEMENTS`]. The controller is generic in its size at compile time, so each
//! supported grid is built in, and [`at_grid!`](crate::at_grid) picks one at run time.

/// The controller grids a scenario may name (`controller_elements`): the divisors of the
/// plant's 100 elements from 10 up, so that every controller node is a plant node.
pub const GRIDS: [usize; 5] = [10, 20, 25, 50, 100];

const _: () = assert!(GRIDS[GRIDS.len() - 1] == crate::ELEMENTS);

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
