//! The controller's grid: how many elements its model has, apart from the plant's
//! [`crate::ELEMENTS`]. The controller is generic in its size at compile time, so each
//! supported grid is built in, and [`at_grid!`] picks one at run time; both come from the one
//! list in the `controller` crate.

pub use controller::{GRIDS, at_grid};

/// Whether `nc` is one of [`GRIDS`]; if not, what it must be (for the caller to name `nc`).
pub fn check(nc: usize) -> Result<(), String> {
    if GRIDS.contains(&nc) {
        Ok(())
    } else {
        Err(format!("must be one of {GRIDS:?}"))
    }
}
