//! Mapping core errors to Python exceptions: one place, one rule.
use anisoterrain_core::CoreError;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::PyErr;

pub fn to_py(err: CoreError) -> PyErr {
    match err {
        CoreError::InvalidParameter { .. } | CoreError::Shape(_) => {
            PyValueError::new_err(err.to_string())
        }
        CoreError::Threads(_) => PyRuntimeError::new_err(err.to_string()),
    }
}
