//! Read-only numpy views of a `Rod`'s own state: no copy, live as the rod steps.
//!
//! The one unsafe code of the package. It is sound because (1) `plant::Rod` never
//! reallocates its state's buffers (`plant::Rod::state` says so: `set_state` copies into
//! them), and the view holds a reference to the Python `Rod` that owns them, so the memory
//! outlives the view; (2) the views are not writeable, and the rod writes its state only in
//! methods that hold the GIL throughout, so numpy never reads while Rust writes.

#![allow(unsafe_code)]

use numpy::ndarray::{ArrayView1, ArrayView2};
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;

use crate::rod::Rod;

/// A `(n, 2)` view of the 2-vectors `field` picks from `rod`'s state.
pub(crate) fn vectors<'py>(
    rod: &Bound<'py, Rod>,
    field: impl Fn(&plant::RodState) -> &[[f64; 2]],
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let owner = rod.borrow();
    let rows = field(owner.inner().state());
    let view = ArrayView2::from_shape((rows.len(), 2), rows.as_flattened())
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    // SAFETY: see the module: the buffer lives as long as `rod`, which the array references.
    let array = unsafe { PyArray2::borrow_from_array(&view, rod.clone().into_any()) };
    drop(owner);
    array.readwrite().make_nonwriteable();
    Ok(array)
}

/// A `(n,)` view of the numbers `field` picks from `rod`'s state.
pub(crate) fn scalars<'py>(
    rod: &Bound<'py, Rod>,
    field: impl Fn(&plant::RodState) -> &[f64],
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let owner = rod.borrow();
    let view = ArrayView1::from(field(owner.inner().state()));
    // SAFETY: as in `vectors`.
    let array = unsafe { PyArray1::borrow_from_array(&view, rod.clone().into_any()) };
    drop(owner);
    array.readwrite().make_nonwriteable();
    Ok(array)
}
