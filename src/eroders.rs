//! Bindings of the landform eroders (`anisoterrain_core::eroders`).
//!
//! Same pattern as `estimate.rs`: borrow the arrays (heights mutably: every eroder updates
//! them in place), release the GIL around the core call (`py.detach`), map the core's error
//! to a Python exception. Nodes are numbered by their flat row-major (C order) index.
use anisoterrain_core::eroders::diffusion::{LinearDiffusion, NonlinearDiffusion};
use anisoterrain_core::eroders::droplets::{DropletParams, Droplets};
use anisoterrain_core::eroders::stream_power::StreamPower;
use anisoterrain_core::eroders::thermal::Thermal;
use anisoterrain_core::eroders::{Field, Raster, Routes};
use anisoterrain_core::threads::with_threads;
use numpy::{
    Element, PyReadonlyArrayDyn, PyReadwriteArray2, PyReadwriteArrayDyn, PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;

use crate::errors::to_py;

/// A coefficient from Python: a float, or a float64 array with one value per node.
enum PyField<'py> {
    Uniform(f64),
    PerNode(PyReadonlyArrayDyn<'py, f64>),
}

impl<'py> PyField<'py> {
    fn extract(value: &Bound<'py, PyAny>, name: &str) -> PyResult<Self> {
        if let Ok(v) = value.extract::<f64>() {
            return Ok(PyField::Uniform(v));
        }
        value
            .extract::<PyReadonlyArrayDyn<'py, f64>>()
            .map(PyField::PerNode)
            .map_err(|_| {
                PyTypeError::new_err(format!(
                    "{name} must be a float or a float64 array with one value per node"
                ))
            })
    }

    fn field(&self, name: &str) -> PyResult<Field<'_>> {
        Ok(match self {
            PyField::Uniform(v) => Field::uniform(*v),
            PyField::PerNode(a) => Field::per_node(slice(a, name)?),
        })
    }
}

/// The array's values in C order, or a ValueError naming it when it is not C-contiguous.
fn slice<'a, T: Element>(array: &'a PyReadonlyArrayDyn<'_, T>, name: &str) -> PyResult<&'a [T]> {
    // `as_slice` also accepts Fortran order, whose flat order is not the nodes' numbering.
    if !array.is_c_contiguous() {
        return Err(not_c_contiguous(name));
    }
    array.as_slice().map_err(|_| not_c_contiguous(name))
}

fn not_c_contiguous(name: &str) -> PyErr {
    PyValueError::new_err(format!("{name} must be a C-contiguous array"))
}

/// Likewise for an array updated in place.
fn slice_mut<'a, T: Element>(
    array: &'a mut PyReadwriteArrayDyn<'_, T>,
    name: &str,
) -> PyResult<&'a mut [T]> {
    if !array.is_c_contiguous() {
        return Err(not_c_contiguous(name));
    }
    array.as_slice_mut().map_err(|_| not_c_contiguous(name))
}

/// One implicit stream-power step (Braun & Willett 2013), in place on `heights` (float64,
/// metres, any shape, C-contiguous; node i is its flat index). The graph: `receivers` (uint32,
/// an outlet is its own receiver), `receiver_distance` (float64, metres), `stack` (uint32,
/// outlets first, every node after its receiver); `drainage_area` (float64, m^2). `k`
/// (m^(1-2m)/yr) and `uplift` (m/yr, not applied at outlets) are floats or float64 arrays of
/// one value per node; `dt` in years; `tolerance` (metres) ends the Newton iterations of
/// n != 1. Returns the number of nodes whose erosion was limited to keep them above their
/// receiver.
#[pyfunction]
#[pyo3(signature = (heights, receivers, receiver_distance, stack, drainage_area, k, m, n, dt, *, uplift=None, tolerance=1e-3, threads=None))]
#[allow(clippy::too_many_arguments)]
pub fn stream_power<'py>(
    py: Python<'py>,
    mut heights: PyReadwriteArrayDyn<'py, f64>,
    receivers: PyReadonlyArrayDyn<'py, u32>,
    receiver_distance: PyReadonlyArrayDyn<'py, f64>,
    stack: PyReadonlyArrayDyn<'py, u32>,
    drainage_area: PyReadonlyArrayDyn<'py, f64>,
    k: &Bound<'py, PyAny>,
    m: f64,
    n: f64,
    dt: f64,
    uplift: Option<&Bound<'py, PyAny>>,
    tolerance: f64,
    threads: Option<usize>,
) -> PyResult<usize> {
    let k = PyField::extract(k, "k")?;
    let uplift = match uplift {
        Some(u) => PyField::extract(u, "uplift")?,
        None => PyField::Uniform(0.0),
    };
    let (k, uplift) = (k.field("k")?, uplift.field("uplift")?);
    let receivers = slice(&receivers, "receivers")?;
    let receiver_distance = slice(&receiver_distance, "receiver_distance")?;
    let stack = slice(&stack, "stack")?;
    let area = slice(&drainage_area, "drainage_area")?;
    let heights = slice_mut(&mut heights, "heights")?;
    let report = py
        .detach(|| {
            with_threads(threads, || {
                let routes = Routes::new(receivers, receiver_distance, stack)?;
                StreamPower::new(k, m, n, tolerance)?.erode(&routes, area, uplift, dt, heights)
            })
        })
        .map_err(to_py)?
        .map_err(to_py)?;
    Ok(report.limited)
}

/// A 2-D C-contiguous float64 array's rows, columns and values, with the raster of spacing
/// `dx` (between columns) and `dy` (between rows), metres.
fn raster_of<'a>(
    heights: &'a mut PyReadwriteArray2<'_, f64>,
    dx: f64,
    dy: f64,
) -> PyResult<(Raster, &'a mut [f64])> {
    let shape = heights.shape();
    let raster = Raster::new(shape[0], shape[1], dx, dy).map_err(to_py)?;
    if !heights.is_c_contiguous() {
        return Err(not_c_contiguous("heights"));
    }
    let values = heights
        .as_slice_mut()
        .map_err(|_| not_c_contiguous("heights"))?;
    Ok((raster, values))
}

/// One alternating-direction implicit step of linear diffusion dh/dt = div(k grad h), in
/// place on `heights` (2-D float64, metres, C-contiguous) whose border rows and columns are
/// fixed; `dx` (between columns) and `dy` (between rows) in metres, `k` in m^2/yr (a float or
/// a float64 array of the heights' shape), `dt` in years. With `critical_slope` (Sc), the
/// nonlinear flux k S / (1 - (S / Sc)^2) of Roering et al. (1999), its face diffusivities
/// frozen at the step's start.
#[pyfunction]
#[pyo3(signature = (heights, dx, dy, k, dt, *, critical_slope=None, threads=None))]
#[allow(clippy::too_many_arguments)]
pub fn diffusion_adi<'py>(
    py: Python<'py>,
    mut heights: PyReadwriteArray2<'py, f64>,
    dx: f64,
    dy: f64,
    k: &Bound<'py, PyAny>,
    dt: f64,
    critical_slope: Option<f64>,
    threads: Option<usize>,
) -> PyResult<()> {
    let k = PyField::extract(k, "k")?;
    let k = k.field("k")?;
    let (raster, heights) = raster_of(&mut heights, dx, dy)?;
    py.detach(|| {
        with_threads(threads, || match critical_slope {
            None => LinearDiffusion::new(raster, k)?.erode(heights, dt),
            Some(sc) => NonlinearDiffusion::new(raster, k, sc)?.erode(heights, dt),
        })
    })
    .map_err(to_py)?
    .map_err(to_py)
}

/// `iterations` Jacobi iterations of thermal erosion on `heights` (2-D float64, metres,
/// C-contiguous; updated in place): every node gives `rate / 16` of its height difference above
/// `talus * distance` to each of its 8 neighbours (`dx` between columns, `dy` between rows,
/// metres; `talus` is the tangent of the angle of repose). Mass is conserved (closed borders).
/// Returns the largest remaining excess over the talus slope, in metres.
#[pyfunction]
#[pyo3(signature = (heights, dx, dy, talus, iterations, *, rate=1.0, threads=None))]
#[allow(clippy::too_many_arguments)]
pub fn thermal_erode<'py>(
    py: Python<'py>,
    mut heights: PyReadwriteArray2<'py, f64>,
    dx: f64,
    dy: f64,
    talus: f64,
    iterations: usize,
    rate: f64,
    threads: Option<usize>,
) -> PyResult<f64> {
    let (raster, heights) = raster_of(&mut heights, dx, dy)?;
    let report = py
        .detach(|| {
            with_threads(threads, || {
                Thermal::new(raster, talus, rate)?.erode(heights, iterations)
            })
        })
        .map_err(to_py)?
        .map_err(to_py)?;
    Ok(report.max_excess)
}

/// Droplets `0 .. droplets` of `seed` (particle hydraulic erosion), `batch` at a time in
/// parallel (default: one per 32768 nodes, at least 1, so that a batch's droplets seldom meet), on
/// `heights` (2-D float64, metres, C-contiguous; updated in place), `dx` between columns and
/// `dy` between rows (metres). `radius` is the erosion brush's radius in metres (default: three
/// node spacings, `3 min(dx, dy)`). The result is the same bits for a given seed and count
/// whatever the batch size and the number of threads (it is the droplets' sequential result).
/// Returns the volumes (eroded, deposited, carried off the raster), m^3, and the number of
/// droplets run again because an earlier one of their batch changed what they read.
#[pyfunction]
#[pyo3(signature = (heights, dx, dy, seed, droplets, *, batch=None, inertia=0.05, capacity=4.0, min_slope=0.01, erosion=0.3, deposition=0.3, evaporation=0.01, gravity=4.0, radius=None, lifetime=30, initial_water=1.0, initial_speed=1.0, threads=None))]
#[allow(clippy::too_many_arguments)]
pub fn droplet_erode<'py>(
    py: Python<'py>,
    mut heights: PyReadwriteArray2<'py, f64>,
    dx: f64,
    dy: f64,
    seed: u64,
    droplets: u64,
    batch: Option<usize>,
    inertia: f64,
    capacity: f64,
    min_slope: f64,
    erosion: f64,
    deposition: f64,
    evaporation: f64,
    gravity: f64,
    radius: Option<f64>,
    lifetime: usize,
    initial_water: f64,
    initial_speed: f64,
    threads: Option<usize>,
) -> PyResult<(f64, f64, f64, u64)> {
    let (raster, heights) = raster_of(&mut heights, dx, dy)?;
    let batch = batch.unwrap_or((raster.nodes() / 32768).max(1));
    let params = DropletParams {
        inertia,
        capacity,
        min_slope,
        erosion,
        deposition,
        evaporation,
        gravity,
        radius: radius.unwrap_or(3.0 * dx.min(dy)),
        lifetime,
        initial_water,
        initial_speed,
    };
    let report = py
        .detach(|| {
            with_threads(threads, || {
                Droplets::new(raster, params)?.erode(heights, seed, droplets, batch)
            })
        })
        .map_err(to_py)?
        .map_err(to_py)?;
    Ok((
        report.eroded,
        report.deposited,
        report.carried_out,
        report.reruns,
    ))
}

/// Add this file's functions to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(stream_power, m)?)?;
    m.add_function(wrap_pyfunction!(diffusion_adi, m)?)?;
    m.add_function(wrap_pyfunction!(thermal_erode, m)?)?;
    m.add_function(wrap_pyfunction!(droplet_erode, m)?)?;
    Ok(())
}
