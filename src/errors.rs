//! Mapping core errors to Python exceptions: one place, one rule.
use anisoterrain_core::CoreError;
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::PyErr;

create_exception!(
    anisoterrain,
    AnisoterrainError,
    PyValueError,
    "Bad input or bad data: the package's one exception type (a ValueError)."
);

/// The Python exception for a core error: [`AnisoterrainError`] (a `ValueError`) for bad input
/// (the message names what failed), `RuntimeError` for a thread pool that could not be built.
pub fn to_py(err: CoreError) -> PyErr {
    match err {
        CoreError::InvalidParameter { .. }
        | CoreError::InvalidLevel { .. }
        | CoreError::Shape(_) => AnisoterrainError::new_err(err.to_string()),
        CoreError::Threads(_) => PyRuntimeError::new_err(err.to_string()),
    }
}
