//! Arrays between numpy and Rust: inputs checked (real dtype, shape, finite) with a
//! `ValueError` naming the argument, outputs as new float64 arrays.

use controller::math::Vector;
use numpy::{PyArray1, PyArray2, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// `obj` as float64 numbers of shape `shape`, checked: any array-like of integers or floats
/// (a list, a numpy array of another real dtype), every entry finite.
pub(crate) fn real(name: &str, obj: &Bound<'_, PyAny>, shape: &[usize]) -> PyResult<Vec<f64>> {
    let py = obj.py();
    let np = py.import("numpy")?;
    let array = np
        .call_method1("asarray", (obj,))
        .map_err(|e| PyValueError::new_err(format!("`{name}` is not an array: {e}")))?;
    let kind: String = array.getattr("dtype")?.getattr("kind")?.extract()?;
    if !matches!(kind.as_str(), "f" | "i" | "u") {
        let dtype = array.getattr("dtype")?.str()?.to_string();
        return Err(PyValueError::new_err(format!(
            "`{name}` must hold real numbers (an integer or float dtype), got dtype {dtype}"
        )));
    }
    let array = np.call_method1("ascontiguousarray", (array, "float64"))?;
    let array = array.cast::<PyArrayDyn<f64>>()?;
    if array.shape() != shape {
        return Err(PyValueError::new_err(format!(
            "`{name}` must have shape {shape:?}, got {:?}",
            array.shape()
        )));
    }
    let values = array.readonly().as_slice()?.to_vec();
    if let Some(i) = values.iter().position(|v| !v.is_finite()) {
        return Err(PyValueError::new_err(format!(
            "`{name}` must be finite: entry {i} (flat) is {}",
            values[i]
        )));
    }
    Ok(values)
}

/// `obj` as `n` finite 2-vectors (shape `(n, 2)`).
pub(crate) fn vectors(name: &str, obj: &Bound<'_, PyAny>, n: usize) -> PyResult<Vec<Vector<f64>>> {
    let flat = real(name, obj, &[n, 2])?;
    Ok(flat.chunks_exact(2).map(|c| [c[0], c[1]]).collect())
}

/// `obj` as a fixed-size array of finite numbers (shape `(K,)`).
pub(crate) fn fixed<const K: usize>(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<[f64; K]> {
    let flat = real(name, obj, &[K])?;
    let mut out = [0.0; K];
    out.copy_from_slice(&flat);
    Ok(out)
}

/// A new float64 array of shape `(len,)`.
pub(crate) fn row<'py>(py: Python<'py>, values: &[f64]) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_slice(py, values)
}

/// A new float64 array of shape `(len, K)`.
pub(crate) fn table<'py, const K: usize>(
    py: Python<'py>,
    rows: &[[f64; K]],
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let flat: Vec<f64> = rows.iter().flatten().copied().collect();
    PyArray1::from_vec(py, flat).reshape([rows.len(), K])
}
