//! `cyberoctopus._native`: the plant, the static design, the law and the closed loop of the
//! CyberOctopus stack as a Python extension module (the package `cyberoctopus` wraps it; see
//! `python/cyberoctopus/_native.pyi` for the Python face).
//!
//! Every error reaches Python as an exception carrying the Rust message; bad arrays are a
//! `ValueError` naming the argument ([`arrays`]). Units are SI, as in the Rust crates.

use pyo3::prelude::*;

mod arrays;
mod design;
mod errors;
mod law;
mod rod;
mod run;
mod state;
mod status;
mod view;

/// The module's classes, functions, exceptions and sizes.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<rod::Rod>()?;
    m.add_class::<state::State>()?;
    m.add_class::<design::Design>()?;
    m.add_class::<law::Controller>()?;
    m.add_class::<law::Step>()?;
    m.add_class::<status::DesignStatus>()?;
    m.add_class::<status::QpStatus>()?;
    m.add_function(wrap_pyfunction!(design::reach, m)?)?;
    m.add_function(wrap_pyfunction!(design::grasp, m)?)?;
    m.add_function(wrap_pyfunction!(run::run_file, m)?)?;
    m.add_function(wrap_pyfunction!(run::run_json, m)?)?;
    m.add_function(wrap_pyfunction!(design::arm_parameters, m)?)?;
    errors::add(m)?;
    m.add("ELEMENTS", controller::ELEMENTS)?;
    m.add("MUSCLES", controller::model::MUSCLES)?;
    Ok(())
}
