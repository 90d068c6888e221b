//! Bindings of the counter-based random numbers, for the Python-side generators (exact
//! references, speckle) and for the tests that check them against NumPy's Philox, and of the
//! core's portable `pow`.
//!
//! Glue only: the sampler is `anisoterrain_core::sample`, the powers `anisoterrain_core::power`.
use std::borrow::Cow;

use anisoterrain_core::philox32::{key32, philox4x32_10};
use anisoterrain_core::rng::{key_for_seed, philox4x64_10, Stream};
use numpy::{IntoPyArray, PyArrayDyn, PyArrayMethods, PyReadonlyArrayDyn};
use pyo3::prelude::*;

use crate::errors::to_py;
use crate::generate::region;

/// One Philox4x64-10 block for `counter` under the key of `seed`.
#[pyfunction]
pub fn philox_block(seed: u64, counter: [u64; 4]) -> [u64; 4] {
    philox4x64_10(counter, key_for_seed(seed))
}

/// One Philox4x32-10 block for `counter` under stream 2's key of `seed`.
#[pyfunction]
pub fn philox4x32_block(seed: u64, counter: [u32; 4]) -> [u32; 4] {
    philox4x32_10(counter, key32(key_for_seed(seed)))
}

/// The first `count` standard normals of every node of `window` = (row0, col0, rows, cols):
/// an array of shape (rows, cols, count), float64. Node (row, col) draws from its stream (its
/// lane of the block it shares with three neighbours, then its private stream; see
/// anisoterrain-core's rng module), as in the generators: the first normal is the one the
/// generators use. `stream` is the stream version (1 or 2).
#[pyfunction]
#[pyo3(signature = (seed, process, window, count, stream=1))]
pub fn normals<'py>(
    py: Python<'py>,
    seed: u64,
    process: u64,
    window: (i64, i64, usize, usize),
    count: usize,
    stream: u32,
) -> PyResult<Bound<'py, PyAny>> {
    let w = region(window)?;
    let stream = Stream::from_version(stream).map_err(to_py)?;
    let values = py
        .detach(|| anisoterrain_core::sample::normals(stream, seed, process, w, count))
        .map_err(to_py)?;
    Ok(values
        .into_pyarray(py)
        .reshape([w.rows(), w.cols(), count])?
        .into_any())
}

/// `base ** exponent` element by element with the pure-Rust `libm` (the same bits on every
/// machine, unlike a SIMD or platform `pow`): the models' power laws, from which the
/// displacement tables are computed, use it.
#[pyfunction]
pub fn power<'py>(
    py: Python<'py>,
    base: PyReadonlyArrayDyn<'py, f64>,
    exponent: f64,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let view = base.as_array();
    let values = match view.as_slice() {
        Some(slice) => Cow::Borrowed(slice),
        None => Cow::Owned(view.iter().copied().collect()),
    };
    let values: &[f64] = &values;
    let powers = py.detach(|| anisoterrain_core::power::power(values, exponent));
    powers.into_pyarray(py).reshape(view.shape())
}
