//! Bindings of the directional increment kernel (`anisoterrain_core::estimate`).
//!
//! Same pattern as `generate.rs`: borrow the array, release the GIL around the core call
//! (`py.detach`), map the core's error to a Python exception, hand the results to NumPy.
use std::borrow::Cow;

use anisoterrain_core::estimate::{
    blocked_interpolated_increments, blocked_lattice_increments, interpolated_increments,
    lattice_increments, Blocked, Grid, IncrementSum, Moment, Sample,
};
use anisoterrain_core::threads::with_threads;
use numpy::ndarray::Array3;
use numpy::{IntoPyArray, PyReadonlyArray2};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use crate::errors::to_py;

/// The heights as a contiguous row-major slice (copied only when the array is not).
fn contiguous<'a, T: Sample + numpy::Element>(
    dem: &'a PyReadonlyArray2<'_, T>,
) -> (Cow<'a, [T]>, usize, usize) {
    let view = dem.as_array();
    let (rows, cols) = view.dim();
    let values = match view.to_slice() {
        Some(slice) => Cow::Borrowed(slice),
        None => Cow::Owned(view.iter().copied().collect()),
    };
    (values, rows, cols)
}

/// `(sums, counts)` as two NumPy arrays (float64, uint64).
fn to_arrays<'py>(py: Python<'py>, stats: Vec<IncrementSum>) -> PyResult<Bound<'py, PyTuple>> {
    let sums: Vec<f64> = stats.iter().map(|s| s.sum).collect();
    let counts: Vec<u64> = stats.iter().map(|s| s.count).collect();
    PyTuple::new(
        py,
        [
            sums.into_pyarray(py).into_any(),
            counts.into_pyarray(py).into_any(),
        ],
    )
}

/// A whole-grid kernel over `T` with its lags and moment.
type Kernel<T, L> = fn(Grid<'_, T>, &[L], Moment) -> anisoterrain_core::Result<Vec<IncrementSum>>;

/// Run one kernel on a float32 or float64 2-D array, without the GIL.
fn run<'py, L: Sync>(
    py: Python<'py>,
    dem: &Bound<'py, PyAny>,
    (lags, moment): (&[L], Moment),
    threads: Option<usize>,
    kernel32: Kernel<f32, L>,
    kernel64: Kernel<f64, L>,
) -> PyResult<Bound<'py, PyTuple>> {
    fn go<T: Sample + numpy::Element, L: Sync>(
        py: Python<'_>,
        dem: PyReadonlyArray2<'_, T>,
        (lags, moment): (&[L], Moment),
        threads: Option<usize>,
        kernel: Kernel<T, L>,
    ) -> PyResult<Vec<IncrementSum>> {
        let (values, rows, cols) = contiguous(&dem);
        let values: &[T] = &values;
        py.detach(|| {
            with_threads(threads, || {
                Grid::new(values, rows, cols).and_then(|g| kernel(g, lags, moment))
            })
        })
        .map_err(to_py)?
        .map_err(to_py)
    }
    let stats = if let Ok(a) = dem.extract::<PyReadonlyArray2<'py, f32>>() {
        go(py, a, (lags, moment), threads, kernel32)?
    } else if let Ok(a) = dem.extract::<PyReadonlyArray2<'py, f64>>() {
        go(py, a, (lags, moment), threads, kernel64)?
    } else {
        return Err(PyTypeError::new_err(
            "dem must be a 2-D float32 or float64 NumPy array",
        ));
    };
    to_arrays(py, stats)
}

/// Sums and counts of |f(r + dy, c + dx) - f(r, c)|^moment (moment 1 or 2) over the pairs
/// where both points are finite, for each lag of `lags`, an (n, 2) array of (dx, dy) (dx along
/// the columns, dy along the rows): int64 lattice vectors, or with `interpolate=True` float64
/// offsets whose far point is interpolated bilinearly (a pair counts when every tap it reads
/// is finite). `dem` is a 2-D float32 or float64 array, NaN = missing. Returns (sums float64
/// (n,), counts uint64 (n,)).
#[pyfunction]
#[pyo3(signature = (dem, lags, *, interpolate=false, moment=1, threads=None))]
pub fn increment_sums<'py>(
    py: Python<'py>,
    dem: &Bound<'py, PyAny>,
    lags: &Bound<'py, PyAny>,
    interpolate: bool,
    moment: u32,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyTuple>> {
    let moment = Moment::from_order(moment).map_err(to_py)?;
    if interpolate {
        let lags = pairs(&typed::<f64>(lags, "float64 (interpolate=True)")?)?;
        run(
            py,
            dem,
            (&lags, moment),
            threads,
            interpolated_increments::<f32>,
            interpolated_increments::<f64>,
        )
    } else {
        let lags = pairs(&typed::<i64>(lags, "int64 (interpolate=False)")?)?;
        run(
            py,
            dem,
            (&lags, moment),
            threads,
            lattice_increments::<f32>,
            lattice_increments::<f64>,
        )
    }
}

/// `lags` as a 2-D array of `T`, or a TypeError naming the dtype wanted.
fn typed<'py, T: numpy::Element>(
    lags: &Bound<'py, PyAny>,
    dtype: &str,
) -> PyResult<PyReadonlyArray2<'py, T>> {
    lags.extract()
        .map_err(|_| PyTypeError::new_err(format!("lags must be a 2-D {dtype} NumPy array")))
}

/// The rows of an (n, 2) array as (dx, dy) pairs.
fn pairs<T: numpy::Element + Copy>(lags: &PyReadonlyArray2<'_, T>) -> PyResult<Vec<(T, T)>> {
    let view = lags.as_array();
    if view.ncols() != 2 {
        return Err(crate::errors::AnisoterrainError::new_err(format!(
            "lags must have shape (n, 2) holding (dx, dy), got {:?}",
            view.shape()
        )));
    }
    Ok(view.rows().into_iter().map(|r| (r[0], r[1])).collect())
}

/// A blocked kernel over `T` with its lags and block size.
type BlockedKernel<T, L> =
    fn(Grid<'_, T>, &[L], usize, Moment) -> anisoterrain_core::Result<Blocked>;

/// The sums of `increment_sums` split by the square block (`block` x `block` base points) of
/// each pair's base point: (sums float64, counts uint64), each of shape (blocks down, blocks
/// across, n lags). What a spatial block bootstrap resamples.
#[pyfunction]
#[pyo3(signature = (dem, lags, block, *, interpolate=false, moment=1, threads=None))]
pub fn block_increment_sums<'py>(
    py: Python<'py>,
    dem: &Bound<'py, PyAny>,
    lags: &Bound<'py, PyAny>,
    block: usize,
    interpolate: bool,
    moment: u32,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyTuple>> {
    fn go<T: Sample + numpy::Element, L: Sync>(
        py: Python<'_>,
        dem: PyReadonlyArray2<'_, T>,
        (lags, block, moment): (&[L], usize, Moment),
        threads: Option<usize>,
        kernel: BlockedKernel<T, L>,
    ) -> PyResult<Blocked> {
        let (values, rows, cols) = contiguous(&dem);
        let values: &[T] = &values;
        py.detach(|| {
            with_threads(threads, || {
                Grid::new(values, rows, cols).and_then(|g| kernel(g, lags, block, moment))
            })
        })
        .map_err(to_py)?
        .map_err(to_py)
    }
    fn typed_run<'py, L: Sync>(
        py: Python<'py>,
        dem: &Bound<'py, PyAny>,
        job: (&[L], usize, Moment),
        threads: Option<usize>,
        kernels: (BlockedKernel<f32, L>, BlockedKernel<f64, L>),
    ) -> PyResult<Blocked> {
        if let Ok(a) = dem.extract::<PyReadonlyArray2<'py, f32>>() {
            go(py, a, job, threads, kernels.0)
        } else if let Ok(a) = dem.extract::<PyReadonlyArray2<'py, f64>>() {
            go(py, a, job, threads, kernels.1)
        } else {
            Err(PyTypeError::new_err(
                "dem must be a 2-D float32 or float64 NumPy array",
            ))
        }
    }
    let moment = Moment::from_order(moment).map_err(to_py)?;
    let out = if interpolate {
        let lags = pairs(&typed::<f64>(lags, "float64 (interpolate=True)")?)?;
        let kernels = (
            blocked_interpolated_increments::<f32> as BlockedKernel<f32, (f64, f64)>,
            blocked_interpolated_increments::<f64> as BlockedKernel<f64, (f64, f64)>,
        );
        typed_run(py, dem, (&lags, block, moment), threads, kernels)?
    } else {
        let lags = pairs(&typed::<i64>(lags, "int64 (interpolate=False)")?)?;
        let kernels = (
            blocked_lattice_increments::<f32> as BlockedKernel<f32, (i64, i64)>,
            blocked_lattice_increments::<f64> as BlockedKernel<f64, (i64, i64)>,
        );
        typed_run(py, dem, (&lags, block, moment), threads, kernels)?
    };
    let shape = (
        out.blocks_down,
        out.blocks_across,
        out.sums.len() / (out.blocks_down * out.blocks_across).max(1),
    );
    let sums = Array3::from_shape_vec(shape, out.sums.iter().map(|s| s.sum).collect())
        .map_err(|e| PyTypeError::new_err(e.to_string()))?;
    let counts = Array3::from_shape_vec(shape, out.sums.iter().map(|s| s.count).collect())
        .map_err(|e| PyTypeError::new_err(e.to_string()))?;
    PyTuple::new(
        py,
        [
            sums.into_pyarray(py).into_any(),
            counts.into_pyarray(py).into_any(),
        ],
    )
}
