//! Bindings of the K-band fields: the coarse spans a window reads, the bands' 1D MPD
//! processes, and the sum of the bands over a window.
use crate::errors::AnisoterrainError;
use anisoterrain_core::bands::{coarse_span, compose, compose_into, Direction};
use anisoterrain_core::compose::Axis;
use anisoterrain_core::mpd1d::Mpd1d;
use anisoterrain_core::region::Region;
use anisoterrain_core::rng::{Stream, PROCESS_BANDS_MPD};
use anisoterrain_core::threads::with_threads;
use numpy::{
    IntoPyArray, PyArray1, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyReadwriteArray2,
};
use pyo3::prelude::*;

use crate::errors::to_py;

fn region(window: (i64, i64, usize, usize)) -> PyResult<Region> {
    Region::new(window.0, window.1, window.2, window.3).map_err(to_py)
}

fn directions(dirs: &[(i64, i64)]) -> PyResult<Vec<Direction>> {
    dirs.iter()
        .map(|&(p, q)| Direction::new(p, q).map_err(to_py))
        .collect()
}

/// The coarse nodes (start, count) each band direction (p, q) reads for `window`.
#[pyfunction]
pub fn bands_spans(
    dirs: Vec<(i64, i64)>,
    window: (i64, i64, usize, usize),
) -> PyResult<Vec<(i64, usize)>> {
    let window = region(window)?;
    Ok(directions(&dirs)?
        .into_iter()
        .map(|d| {
            let s = coarse_span(d, window);
            (s.start, s.count)
        })
        .collect())
}

/// The 1D MPD processes of bands `bands[i]` at coarse nodes `spans[i]` = (start, count)
/// (float64 each), drawn in parallel over the bands: node k of band b has the normal drawn at
/// (k, b) of the K-band process, and the coarsest deviation `coarse_sd[i]` and the levels'
/// deviations `level_sd[i]` (one row per band, log2(world_scale) columns).
#[pyfunction]
#[pyo3(signature = (seed, bands, world_scale, coarse_sd, level_sd, spans, threads=None, stream=1))]
#[allow(clippy::too_many_arguments)]
pub fn bands_mpd1d<'py>(
    py: Python<'py>,
    seed: u64,
    bands: Vec<i64>,
    world_scale: u64,
    coarse_sd: Vec<f64>,
    level_sd: PyReadonlyArray2<'py, f64>,
    spans: Vec<(i64, usize)>,
    threads: Option<usize>,
    stream: u32,
) -> PyResult<Vec<Bound<'py, PyArray1<f64>>>> {
    let table = level_sd.as_array();
    let n = bands.len();
    if coarse_sd.len() != n || table.nrows() != n || spans.len() != n {
        return Err(AnisoterrainError::new_err(format!(
            "coarse_sd, level_sd and spans must have one entry per band ({n}), got {}, {} and {}",
            coarse_sd.len(),
            table.nrows(),
            spans.len()
        )));
    }
    let stream = Stream::from_version(stream).map_err(to_py)?;
    let specs = coarse_sd
        .iter()
        .zip(table.rows())
        .map(|(&sd, row)| {
            Mpd1d::new(seed, world_scale, sd, row.to_vec(), (1.0, 0.0))
                .map(|spec| spec.with_stream(stream))
                .map_err(to_py)
        })
        .collect::<PyResult<Vec<_>>>()?;
    let lines: Vec<(&Mpd1d, i64, i64, usize)> = specs
        .iter()
        .zip(bands.iter().zip(&spans))
        .map(|(spec, (&band, &(start, count)))| (spec, band, start, count))
        .collect();
    let values = py
        .detach(|| {
            with_threads(threads, || {
                Mpd1d::generate_streams(PROCESS_BANDS_MPD, &lines)
            })
        })
        .map_err(to_py)?
        .map_err(to_py)?;
    Ok(values.into_iter().map(|v| v.into_pyarray(py)).collect())
}

fn checked_dirs(dirs: &[(i64, i64)], starts: usize, values: usize) -> PyResult<Vec<Direction>> {
    let dirs = directions(dirs)?;
    if starts != dirs.len() || values != dirs.len() {
        return Err(AnisoterrainError::new_err(format!(
            "dirs, starts and values must have the same length, got {}, {starts} and {values}",
            dirs.len()
        )));
    }
    Ok(dirs)
}

fn slices<'a>(values: &'a [PyReadonlyArray1<'_, f64>]) -> PyResult<Vec<&'a [f64]>> {
    Ok(values
        .iter()
        .map(|v| v.as_slice())
        .collect::<Result<_, _>>()?)
}

fn axes<'a>(
    dirs: &[Direction],
    starts: &[i64],
    slices: &[&'a [f64]],
) -> Vec<(Direction, Axis<'a>)> {
    dirs.iter()
        .zip(starts.iter().zip(slices.iter()))
        .map(|(&d, (&start, &values))| (d, Axis { start, values }))
        .collect()
}

/// Adds the bands to the heights in `out` (a C-contiguous float32 or float64 array of the
/// window's shape), in place: each pixel is its height widened to f64 plus the bands in order,
/// rounded once to the array's type. Streaming the bands in groups keeps memory near the output.
#[pyfunction]
#[pyo3(signature = (out, dirs, starts, values, window, threads=None))]
pub fn bands_compose_into<'py>(
    py: Python<'py>,
    out: Bound<'py, PyAny>,
    dirs: Vec<(i64, i64)>,
    starts: Vec<i64>,
    values: Vec<PyReadonlyArray1<'py, f64>>,
    window: (i64, i64, usize, usize),
    threads: Option<usize>,
) -> PyResult<()> {
    let dirs = checked_dirs(&dirs, starts.len(), values.len())?;
    let slices = slices(&values)?;
    let bands = axes(&dirs, &starts, &slices);
    let window = region(window)?;
    if let Ok(mut array) = out.extract::<PyReadwriteArray2<'py, f32>>() {
        let heights = array.as_slice_mut()?;
        py.detach(|| with_threads(threads, || compose_into(window, &bands, heights, true)))
            .map_err(to_py)?
            .map_err(to_py)
    } else if let Ok(mut array) = out.extract::<PyReadwriteArray2<'py, f64>>() {
        let heights = array.as_slice_mut()?;
        py.detach(|| with_threads(threads, || compose_into(window, &bands, heights, true)))
            .map_err(to_py)?
            .map_err(to_py)
    } else {
        Err(AnisoterrainError::new_err(
            "out must be a writable C-contiguous 2D float32 or float64 array",
        ))
    }
}

/// Heights of `window`: the sum of the bands, band k along `dirs[k]` with coarse node values
/// `values[k]` starting at node `starts[k]`.
#[pyfunction]
#[pyo3(signature = (dirs, starts, values, window, dtype="float32", threads=None))]
pub fn bands_compose<'py>(
    py: Python<'py>,
    dirs: Vec<(i64, i64)>,
    starts: Vec<i64>,
    values: Vec<PyReadonlyArray1<'py, f64>>,
    window: (i64, i64, usize, usize),
    dtype: &str,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyAny>> {
    let dirs = checked_dirs(&dirs, starts.len(), values.len())?;
    let slices = slices(&values)?;
    let bands = axes(&dirs, &starts, &slices);
    let window = region(window)?;
    let shape = [window.rows(), window.cols()];
    match dtype {
        "float32" => {
            let out = py
                .detach(|| with_threads(threads, || compose::<f32>(window, &bands)))
                .map_err(to_py)?
                .map_err(to_py)?;
            Ok(out.into_pyarray(py).reshape(shape)?.into_any())
        }
        "float64" => {
            let out = py
                .detach(|| with_threads(threads, || compose::<f64>(window, &bands)))
                .map_err(to_py)?
                .map_err(to_py)?;
            Ok(out.into_pyarray(py).reshape(shape)?.into_any())
        }
        other => Err(AnisoterrainError::new_err(format!(
            "dtype must be 'float32' or 'float64', got {other:?}"
        ))),
    }
}

/// Add this file's functions to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(bands_spans, m)?)?;
    m.add_function(wrap_pyfunction!(bands_mpd1d, m)?)?;
    m.add_function(wrap_pyfunction!(bands_compose, m)?)?;
    m.add_function(wrap_pyfunction!(bands_compose_into, m)?)?;
    Ok(())
}
