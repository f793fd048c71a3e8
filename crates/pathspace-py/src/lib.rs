//! Python bindings of pathspace (module `pathspace`): load a Mitsuba scene, render it
//! progressively with any estimator and edit document, read the image and its layers as numpy
//! arrays, rank the path classes lighting a region, and load, change and save edit documents.
//! Every function is a thin layer over the library crates, so results are those of
//! `pathspace render` and `pathspace inspect` bit for bit. Rendering releases the GIL.

mod edits;
mod image;
mod inspect;
mod scene;
mod session;

use pyo3::prelude::*;

pyo3::create_exception!(
    pathspace,
    Error,
    pyo3::exceptions::PyValueError,
    "Bad input: a scene, edit document, expression or argument pathspace cannot use."
);

/// A library error as a Python exception, with its chain of causes in one line.
fn error(e: impl std::fmt::Display) -> PyErr {
    Error::new_err(e.to_string())
}

/// The `pathspace` module.
#[pymodule]
fn pathspace(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("Error", m.py().get_type::<Error>())?;
    m.add_function(wrap_pyfunction!(scene::load, m)?)?;
    m.add_function(wrap_pyfunction!(image::read_exr, m)?)?;
    m.add_function(wrap_pyfunction!(image::write_image, m)?)?;
    m.add_function(wrap_pyfunction!(inspect::inspect, m)?)?;
    m.add_class::<scene::Scene>()?;
    m.add_class::<session::Session>()?;
    m.add_class::<edits::EditDocument>()?;
    m.add_class::<inspect::Entry>()?;
    Ok(())
}
