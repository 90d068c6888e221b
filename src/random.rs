//! Bindings of the counter-based random numbers, for the Python-side generators (exact
//! references, speckle) and for the tests that check them against NumPy's Philox.
use anisoterrain_core::region::Region;
use anisoterrain_core::rng::{key_for_seed, philox4x64_10, Normal};
use numpy::{IntoPyArray, PyArrayMethods};
use pyo3::prelude::*;

use crate::errors::to_py;

/// One Philox4x64-10 block for `counter` under the key of `seed`.
#[pyfunction]
pub fn philox_block(seed: u64, counter: [u64; 4]) -> [u64; 4] {
    philox4x64_10(counter, key_for_seed(seed))
}

/// The first `count` standard normals of every node of `window` = (row0, col0, rows, cols):
/// an array of shape (rows, cols, count), float64. Node (row, col) draws from its stream (its
/// lane of the block it shares with three neighbours, then its private stream; see
/// anisoterrain-core's rng module), as in the generators: the first normal is the one the
/// generators use.
#[pyfunction]
pub fn normals<'py>(
    py: Python<'py>,
    seed: u64,
    process: u64,
    window: (i64, i64, usize, usize),
    count: usize,
) -> PyResult<Bound<'py, PyAny>> {
    use anisoterrain_core::rng::BlockCache;
    use rayon::prelude::*;
    if count == 0 || count > 1 << 16 {
        return Err(pyo3::exceptions::PyValueError::new_err(format!(
            "count must be in [1, 65536], got {count}"
        )));
    }
    let w = Region::new(window.0, window.1, window.2, window.3).map_err(to_py)?;
    let values = py.detach(|| {
        let normal = Normal::new();
        let key = key_for_seed(seed);
        let mut out = vec![0.0f64; w.len() * count];
        out.par_chunks_mut(w.cols * count)
            .enumerate()
            .for_each(|(r, row)| {
                let mut cache = BlockCache::new(key, process);
                for (c, node) in row.chunks_mut(count).enumerate() {
                    let mut stream = cache.stream(w.col0 + c as i64, w.row0 + r as i64);
                    for value in node.iter_mut() {
                        *value = normal.sample(&mut stream);
                    }
                }
            });
        out
    });
    Ok(values
        .into_pyarray(py)
        .reshape([w.rows, w.cols, count])?
        .into_any())
}

/// `base ** exponent` element by element with the pure-Rust `libm` (the same bits on every
/// machine, unlike a SIMD or platform `pow`): the models' power laws, from which the
/// displacement tables are computed, use it.
#[pyfunction]
pub fn power<'py>(
    py: Python<'py>,
    base: numpy::PyReadonlyArrayDyn<'py, f64>,
    exponent: f64,
) -> Bound<'py, numpy::PyArrayDyn<f64>> {
    base.as_array()
        .mapv(|x| libm::pow(x, exponent))
        .into_pyarray(py)
}
