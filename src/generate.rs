//! Bindings of the terrain generators: MPD 2D, MPD 1D, and the CFBS composition.
//!
//! One pattern for every wrapper: borrow the inputs, release the GIL around the core call
//! (`py.detach`), map the core's error to a Python exception, hand the buffer to NumPy
//! without copying.
use crate::errors::AnisoterrainError;
use anisoterrain_core::compose::{Axis, Combination};
use anisoterrain_core::finite;
use anisoterrain_core::height::Height;
use anisoterrain_core::mpd1d::Mpd1d;
use anisoterrain_core::mpd2d::{LevelSd, Mpd2d, Net};
use anisoterrain_core::region::Region;
use anisoterrain_core::rng::Stream;
use anisoterrain_core::threads::with_threads;
use numpy::{IntoPyArray, PyArrayDyn, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;

use crate::errors::to_py;

fn parse_net(net: &str) -> PyResult<Net> {
    match net {
        "triangle" => Ok(Net::Triangle),
        "quad" => Ok(Net::Quad),
        "diamond-square" => Ok(Net::DiamondSquare),
        other => Err(AnisoterrainError::new_err(format!(
            "net must be 'triangle', 'quad' or 'diamond-square', got {other:?}"
        ))),
    }
}

/// A float dtype name -> which `Height` to compute in.
#[derive(Clone, Copy)]
enum Dtype {
    F32,
    F64,
}

fn parse_dtype(dtype: &str) -> PyResult<Dtype> {
    match dtype {
        "float32" => Ok(Dtype::F32),
        "float64" => Ok(Dtype::F64),
        other => Err(AnisoterrainError::new_err(format!(
            "dtype must be 'float32' or 'float64', got {other:?}"
        ))),
    }
}

/// Run `job` for the requested dtype without the GIL and return a (rows, cols) array.
fn run_2d<'py>(
    py: Python<'py>,
    dtype: Dtype,
    window: Region,
    threads: Option<usize>,
    job32: impl FnOnce() -> anisoterrain_core::Result<Vec<f32>> + Send,
    job64: impl FnOnce() -> anisoterrain_core::Result<Vec<f64>> + Send,
) -> PyResult<Bound<'py, PyAny>> {
    fn shaped<'py, T: Height + numpy::Element>(
        py: Python<'py>,
        values: Vec<T>,
        window: Region,
    ) -> PyResult<Bound<'py, PyAny>> {
        Ok(values
            .into_pyarray(py)
            .reshape([window.rows(), window.cols()])?
            .into_any())
    }
    match dtype {
        Dtype::F32 => {
            let values = py
                .detach(|| with_threads(threads, job32))
                .map_err(to_py)?
                .map_err(to_py)?;
            shaped(py, values, window)
        }
        Dtype::F64 => {
            let values = py
                .detach(|| with_threads(threads, job64))
                .map_err(to_py)?
                .map_err(to_py)?;
            shaped(py, values, window)
        }
    }
}

/// A `(row0, col0, rows, cols)` tuple as a checked core `Region`.
pub fn region(window: (i64, i64, usize, usize)) -> PyResult<Region> {
    Region::new(window.0, window.1, window.2, window.3).map_err(to_py)
}

/// The rows of an (n_levels, 3) array as the core's per-level deviations.
fn level_table(level_sd: &PyReadonlyArray2<'_, f64>) -> PyResult<Vec<LevelSd>> {
    let table = level_sd.as_array();
    if table.ncols() != 3 {
        return Err(AnisoterrainError::new_err(format!(
            "level_sd must have 3 columns (horizontal, vertical, centre), got {}",
            table.ncols()
        )));
    }
    Ok(table
        .rows()
        .into_iter()
        .map(|r| LevelSd {
            horizontal: r[0],
            vertical: r[1],
            centre: r[2],
        })
        .collect())
}

/// Heights of `window` = (row0, col0, rows, cols) of a 2D MPD world.
///
/// `level_sd` is an (n_levels, 3) array of displacement deviations (horizontal edge,
/// vertical edge, centre), coarse to fine, with n_levels = log2(world_scale).
#[pyfunction]
#[pyo3(signature = (net, seed, world_scale, coarse_sd, level_sd, window, dtype="float32", threads=None, stream=1))]
#[allow(clippy::too_many_arguments)]
pub fn mpd2d<'py>(
    py: Python<'py>,
    net: &str,
    seed: u64,
    world_scale: u64,
    coarse_sd: f64,
    level_sd: PyReadonlyArray2<'py, f64>,
    window: (i64, i64, usize, usize),
    dtype: &str,
    threads: Option<usize>,
    stream: u32,
) -> PyResult<Bound<'py, PyAny>> {
    let levels = level_table(&level_sd)?;
    let spec = Mpd2d::new(parse_net(net)?, seed, world_scale, coarse_sd, levels)
        .map_err(to_py)?
        .with_stream(Stream::from_version(stream).map_err(to_py)?);
    let window = region(window)?;
    let dtype = parse_dtype(dtype)?;
    run_2d(
        py,
        dtype,
        window,
        threads,
        || Ok(spec.generate::<f32>(window)),
        || Ok(spec.generate::<f64>(window)),
    )
}

/// Values of a 1D MPD process at lattice nodes `start .. start + count` (float64).
#[pyfunction]
#[pyo3(signature = (seed, world_scale, coarse_sd, level_sd, mix, start, count, threads=None, stream=1))]
#[allow(clippy::too_many_arguments)]
pub fn mpd1d<'py>(
    py: Python<'py>,
    seed: u64,
    world_scale: u64,
    coarse_sd: f64,
    level_sd: PyReadonlyArray1<'py, f64>,
    mix: (f64, f64),
    start: i64,
    count: usize,
    threads: Option<usize>,
    stream: u32,
) -> PyResult<Bound<'py, PyAny>> {
    let levels = level_sd.as_array().to_vec();
    let spec = Mpd1d::new(seed, world_scale, coarse_sd, levels, mix)
        .map_err(to_py)?
        .with_stream(Stream::from_version(stream).map_err(to_py)?);
    let values = py
        .detach(|| with_threads(threads, || spec.generate(start, count)))
        .map_err(to_py)?
        .map_err(to_py)?;
    Ok(values.into_pyarray(py).into_any())
}

/// The lattice spans (start, count) of Bx and By that `window` reads, for a CFBS with weight
/// `p`, model azimuth `azimuth` (degrees) and 1D lattice spacing `delta` (pixels).
#[pyfunction]
pub fn cfbs_spans(
    p: f64,
    azimuth: f64,
    delta: f64,
    window: (i64, i64, usize, usize),
) -> PyResult<((i64, usize), (i64, usize))> {
    let comb = Combination::new(p, azimuth, delta).map_err(to_py)?;
    let (u, w) = comb.spans(region(window)?);
    Ok(((u.start, u.count), (w.start, w.count)))
}

/// CFBS heights p Bx(u) + (1 - p) By(w) of `window`, from the processes' node values.
#[pyfunction]
#[pyo3(signature = (p, azimuth, delta, bx_start, bx, by_start, by, window, dtype="float32", threads=None))]
#[allow(clippy::too_many_arguments)]
pub fn cfbs_compose<'py>(
    py: Python<'py>,
    p: f64,
    azimuth: f64,
    delta: f64,
    bx_start: i64,
    bx: PyReadonlyArray1<'py, f64>,
    by_start: i64,
    by: PyReadonlyArray1<'py, f64>,
    window: (i64, i64, usize, usize),
    dtype: &str,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyAny>> {
    let comb = Combination::new(p, azimuth, delta).map_err(to_py)?;
    let (bx, by) = (bx.as_slice()?, by.as_slice()?);
    let (ax, ay) = (
        Axis {
            start: bx_start,
            values: bx,
        },
        Axis {
            start: by_start,
            values: by,
        },
    );
    let window = region(window)?;
    let dtype = parse_dtype(dtype)?;
    run_2d(
        py,
        dtype,
        window,
        threads,
        || comb.compose::<f32>(window, ax, ay),
        || comb.compose::<f64>(window, ax, ay),
    )
}

/// Whether every value of a float32 or float64 array is finite (one parallel pass).
#[pyfunction]
pub fn all_finite(py: Python<'_>, values: &Bound<'_, PyAny>) -> PyResult<bool> {
    if let Ok(array) = values.cast::<PyArrayDyn<f32>>() {
        let view = array.readonly();
        let slice = view.as_slice()?;
        return Ok(py.detach(|| finite::all_finite(slice)));
    }
    if let Ok(array) = values.cast::<PyArrayDyn<f64>>() {
        let view = array.readonly();
        let slice = view.as_slice()?;
        return Ok(py.detach(|| finite::all_finite(slice)));
    }
    Err(AnisoterrainError::new_err(
        "values must be a contiguous float32 or float64 array",
    ))
}
