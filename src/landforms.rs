//! Bindings of the flow-routing half of the landforms layer (`anisoterrain_core::landforms`).
//!
//! Same pattern as `estimate.rs`: borrow the arrays, release the GIL around the core call
//! (`py.detach`), map the core's error to a Python exception, hand the results to NumPy.
//! Graph arrays are 1-D and indexed by flat row-major node index (`row * cols + col`);
//! rasters come back 2-D.
use std::borrow::Cow;

use anisoterrain_core::height::Height;
use anisoterrain_core::landforms::accumulate::{accumulate, accumulate_mfd};
use anisoterrain_core::landforms::basins::{self, basins};
use anisoterrain_core::landforms::codes::d8_codes;
use anisoterrain_core::landforms::condition::{condition, Conditioning};
use anisoterrain_core::landforms::graph::{donors, route, FlowGraph, Tree};
use anisoterrain_core::landforms::mfd::{MfdGraph, MfdView};
use anisoterrain_core::landforms::raster::{Boundaries, Edge, Raster};
use anisoterrain_core::landforms::strahler::strahler;
use anisoterrain_core::threads::with_threads;
use numpy::{IntoPyArray, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use crate::errors::to_py;

/// An edge status for all four edges, or one per edge (north, east, south, west). Its default
/// is a Rust value, so the functions that take it state their Python signature
/// (`text_signature`, read by `inspect.signature` and stubtest) with `boundaries="fixed"`.
#[derive(FromPyObject)]
pub enum BoundarySpec {
    /// The same status on every edge.
    All(String),
    /// (north, east, south, west).
    Edges((String, String, String, String)),
}

impl BoundarySpec {
    fn parse(&self) -> PyResult<Boundaries> {
        match self {
            BoundarySpec::All(s) => Ok(Boundaries::all(Edge::parse(s).map_err(to_py)?)),
            BoundarySpec::Edges((n, e, s, w)) => Ok(Boundaries {
                north: Edge::parse(n).map_err(to_py)?,
                east: Edge::parse(e).map_err(to_py)?,
                south: Edge::parse(s).map_err(to_py)?,
                west: Edge::parse(w).map_err(to_py)?,
            }),
        }
    }
}

fn raster(shape: (usize, usize), dx: f64, dy: f64, b: Boundaries) -> PyResult<Raster> {
    Raster::new(shape.0, shape.1, dx, dy, b).map_err(to_py)
}

/// A raster for the functions that need only the shape (and spacing).
fn plain(shape: (usize, usize), dx: f64, dy: f64) -> PyResult<Raster> {
    raster(shape, dx, dy, Boundaries::all(Edge::Fixed))
}

/// The heights as a contiguous row-major slice (copied only when the array is not).
fn contiguous<'a, T: Copy + numpy::Element>(
    dem: &'a PyReadonlyArray2<'_, T>,
) -> (Cow<'a, [T]>, (usize, usize)) {
    let view = dem.as_array();
    let shape = view.dim();
    let values = match view.to_slice() {
        Some(slice) => Cow::Borrowed(slice),
        None => Cow::Owned(view.iter().copied().collect()),
    };
    (values, shape)
}

/// Run `job` on a float32 or float64 2-D DEM without the GIL.
fn with_dem<'py, R: Send>(
    py: Python<'py>,
    dem: &Bound<'py, PyAny>,
    job32: impl FnOnce(&[f32], (usize, usize)) -> PyResult<R> + Send,
    job64: impl FnOnce(&[f64], (usize, usize)) -> PyResult<R> + Send,
) -> PyResult<R> {
    fn go<T: Height + numpy::Element, R: Send>(
        py: Python<'_>,
        dem: PyReadonlyArray2<'_, T>,
        job: impl FnOnce(&[T], (usize, usize)) -> PyResult<R> + Send,
    ) -> PyResult<R> {
        let (values, shape) = contiguous(&dem);
        let values: &[T] = &values;
        py.detach(|| job(values, shape))
    }
    if let Ok(a) = dem.extract::<PyReadonlyArray2<'py, f32>>() {
        go(py, a, job32)
    } else if let Ok(a) = dem.extract::<PyReadonlyArray2<'py, f64>>() {
        go(py, a, job64)
    } else {
        Err(PyTypeError::new_err(
            "dem must be a 2-D float32 or float64 NumPy array",
        ))
    }
}

fn d8_route<T: Height>(
    dem: &[T],
    shape: (usize, usize),
    dx: f64,
    dy: f64,
    b: Boundaries,
    how: Conditioning,
    threads: Option<usize>,
) -> PyResult<(Vec<f64>, FlowGraph)> {
    let r = raster(shape, dx, dy, b)?;
    with_threads(threads, || route(&r, dem, how))
        .map_err(to_py)?
        .map_err(to_py)
}

#[allow(clippy::too_many_arguments)]
fn mfd_route<T: Height>(
    dem: &[T],
    shape: (usize, usize),
    dx: f64,
    dy: f64,
    b: Boundaries,
    how: Conditioning,
    exponent: f64,
    threads: Option<usize>,
) -> PyResult<(Vec<f64>, MfdGraph)> {
    let r = raster(shape, dx, dy, b)?;
    with_threads(threads, || {
        let h = condition(&r, dem, how)?;
        let graph = if how == Conditioning::Flat {
            let d8 = FlowGraph::d8(&r, &h, true)?;
            MfdGraph::new(&r, &h, exponent, Some(d8.receivers()))?
        } else {
            MfdGraph::new(&r, &h, exponent, None)?
        };
        Ok((h, graph))
    })
    .map_err(to_py)?
    .map_err(to_py)
}

/// Condition `dem` (2-D float32/float64, NaN = nodata) and build its D8 flow graph.
/// Returns (filled float64 (rows, cols), receivers uint32 (n,), distances float64 (n,),
/// stack uint32 (n,)), with flat row-major node indices.
#[pyfunction]
#[pyo3(
    signature = (dem, dx, dy, boundaries=BoundarySpec::All("fixed".into()), *, fill="epsilon", epsilon=0.0, threads=None),
    text_signature = "(dem, dx, dy, boundaries=\"fixed\", *, fill=\"epsilon\", epsilon=0.0, threads=None)"
)]
#[allow(clippy::too_many_arguments)]
pub fn flow_route<'py>(
    py: Python<'py>,
    dem: &Bound<'py, PyAny>,
    dx: f64,
    dy: f64,
    boundaries: BoundarySpec,
    fill: &str,
    epsilon: f64,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyTuple>> {
    let b = boundaries.parse()?;
    let how = Conditioning::parse(fill, epsilon).map_err(to_py)?;
    let ((h, graph), shape) = with_dem(
        py,
        dem,
        |d, s| Ok((d8_route(d, s, dx, dy, b, how, threads)?, s)),
        |d, s| Ok((d8_route(d, s, dx, dy, b, how, threads)?, s)),
    )?;
    let parts = graph.into_parts();
    PyTuple::new(
        py,
        [
            h.into_pyarray(py).reshape([shape.0, shape.1])?.into_any(),
            parts.receivers.into_pyarray(py).into_any(),
            parts.distances.into_pyarray(py).into_any(),
            parts.stack.into_pyarray(py).into_any(),
        ],
    )
}

/// Condition `dem` and build its multiple-flow graph (flow split by slope^exponent).
/// Returns (filled float64 (rows, cols), offsets uint32 (n + 1,), receivers uint32 (m,),
/// fractions float64 (m,), distances float64 (m,), stack uint32 (n,)).
#[pyfunction]
#[pyo3(
    signature = (dem, dx, dy, boundaries=BoundarySpec::All("fixed".into()), *, fill="epsilon", epsilon=0.0, exponent=1.0, threads=None),
    text_signature = "(dem, dx, dy, boundaries=\"fixed\", *, fill=\"epsilon\", epsilon=0.0, exponent=1.0, threads=None)"
)]
#[allow(clippy::too_many_arguments)]
pub fn flow_route_mfd<'py>(
    py: Python<'py>,
    dem: &Bound<'py, PyAny>,
    dx: f64,
    dy: f64,
    boundaries: BoundarySpec,
    fill: &str,
    epsilon: f64,
    exponent: f64,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyTuple>> {
    let b = boundaries.parse()?;
    let how = Conditioning::parse(fill, epsilon).map_err(to_py)?;
    let ((h, graph), shape) = with_dem(
        py,
        dem,
        |d, s| Ok((mfd_route(d, s, dx, dy, b, how, exponent, threads)?, s)),
        |d, s| Ok((mfd_route(d, s, dx, dy, b, how, exponent, threads)?, s)),
    )?;
    let parts = graph.into_parts();
    PyTuple::new(
        py,
        [
            h.into_pyarray(py).reshape([shape.0, shape.1])?.into_any(),
            parts.offsets.into_pyarray(py).into_any(),
            parts.receivers.into_pyarray(py).into_any(),
            parts.fractions.into_pyarray(py).into_any(),
            parts.distances.into_pyarray(py).into_any(),
            parts.stack.into_pyarray(py).into_any(),
        ],
    )
}

/// The donors of a D8 graph in compressed rows: (offsets uint32 (n + 1,), donors uint32
/// (n - roots,)); the donors of node i are donors[offsets[i]:offsets[i + 1]].
#[pyfunction]
pub fn flow_donors<'py>(
    py: Python<'py>,
    receivers: PyReadonlyArray1<'py, u32>,
) -> PyResult<Bound<'py, PyTuple>> {
    let recv = receivers.as_slice()?;
    let (offsets, donors) = py.detach(|| donors(recv)).map_err(to_py)?;
    PyTuple::new(
        py,
        [
            offsets.into_pyarray(py).into_any(),
            donors.into_pyarray(py).into_any(),
        ],
    )
}

fn tree<'a>(receivers: &'a [u32], stack: &'a [u32]) -> PyResult<Tree<'a>> {
    Tree::new(receivers, stack).map_err(to_py)
}

fn weights_slice<'a>(
    weights: &'a Option<PyReadonlyArray2<'_, f64>>,
) -> PyResult<Option<Cow<'a, [f64]>>> {
    Ok(weights.as_ref().map(|w| contiguous(w).0))
}

/// D8 accumulation of dx * dy * weights (drainage area in m^2 without weights) over the
/// graph (receivers, stack). Returns float64 (rows, cols).
#[pyfunction]
#[pyo3(signature = (receivers, stack, shape, dx, dy, weights=None))]
pub fn flow_accumulate<'py>(
    py: Python<'py>,
    receivers: PyReadonlyArray1<'py, u32>,
    stack: PyReadonlyArray1<'py, u32>,
    shape: (usize, usize),
    dx: f64,
    dy: f64,
    weights: Option<PyReadonlyArray2<'py, f64>>,
) -> PyResult<Bound<'py, PyAny>> {
    let r = plain(shape, dx, dy)?;
    let (recv, st) = (receivers.as_slice()?, stack.as_slice()?);
    let w = weights_slice(&weights)?;
    let w = w.as_deref();
    let acc = py.detach(|| tree(recv, st).and_then(|t| accumulate(&r, t, w).map_err(to_py)))?;
    Ok(acc.into_pyarray(py).reshape([shape.0, shape.1])?.into_any())
}

/// MFD accumulation of dx * dy * weights over the graph (offsets, receivers, fractions,
/// stack) of `flow_route_mfd`. Returns float64 (rows, cols).
#[pyfunction]
#[pyo3(signature = (offsets, receivers, fractions, stack, shape, dx, dy, weights=None))]
#[allow(clippy::too_many_arguments)]
pub fn flow_accumulate_mfd<'py>(
    py: Python<'py>,
    offsets: PyReadonlyArray1<'py, u32>,
    receivers: PyReadonlyArray1<'py, u32>,
    fractions: PyReadonlyArray1<'py, f64>,
    stack: PyReadonlyArray1<'py, u32>,
    shape: (usize, usize),
    dx: f64,
    dy: f64,
    weights: Option<PyReadonlyArray2<'py, f64>>,
) -> PyResult<Bound<'py, PyAny>> {
    let r = plain(shape, dx, dy)?;
    let (off, recv, frac, st) = (
        offsets.as_slice()?,
        receivers.as_slice()?,
        fractions.as_slice()?,
        stack.as_slice()?,
    );
    let w = weights_slice(&weights)?;
    let w = w.as_deref();
    let acc = py
        .detach(|| MfdView::new(off, recv, frac, st).and_then(|g| accumulate_mfd(&r, g, w)))
        .map_err(to_py)?;
    Ok(acc.into_pyarray(py).reshape([shape.0, shape.1])?.into_any())
}

/// Basin labels uint32 (rows, cols): the label of the root each node drains to, numbered
/// 0, 1, ... in stack order.
#[pyfunction]
pub fn flow_basins<'py>(
    py: Python<'py>,
    receivers: PyReadonlyArray1<'py, u32>,
    stack: PyReadonlyArray1<'py, u32>,
    shape: (usize, usize),
) -> PyResult<Bound<'py, PyAny>> {
    plain(shape, 1.0, 1.0)?
        .check_len("receivers", receivers.len()?)
        .map_err(to_py)?;
    let (recv, st) = (receivers.as_slice()?, stack.as_slice()?);
    let labels = py.detach(|| tree(recv, st).map(basins))?;
    Ok(labels
        .into_pyarray(py)
        .reshape([shape.0, shape.1])?
        .into_any())
}

/// Longest upstream flow path length float64 (rows, cols), along the receivers, with
/// `distances` the distance of each node to its receiver.
#[pyfunction]
pub fn flow_length<'py>(
    py: Python<'py>,
    receivers: PyReadonlyArray1<'py, u32>,
    stack: PyReadonlyArray1<'py, u32>,
    distances: PyReadonlyArray1<'py, f64>,
    shape: (usize, usize),
) -> PyResult<Bound<'py, PyAny>> {
    plain(shape, 1.0, 1.0)?
        .check_len("receivers", receivers.len()?)
        .map_err(to_py)?;
    let (recv, st, dist) = (
        receivers.as_slice()?,
        stack.as_slice()?,
        distances.as_slice()?,
    );
    let length =
        py.detach(|| tree(recv, st).and_then(|t| basins::flow_length(t, dist).map_err(to_py)))?;
    Ok(length
        .into_pyarray(py)
        .reshape([shape.0, shape.1])?
        .into_any())
}

/// Strahler order uint8 (rows, cols) over the channel mask `channels` (2-D bool); 0 off
/// the channels.
#[pyfunction]
pub fn flow_strahler<'py>(
    py: Python<'py>,
    receivers: PyReadonlyArray1<'py, u32>,
    stack: PyReadonlyArray1<'py, u32>,
    channels: PyReadonlyArray2<'py, bool>,
) -> PyResult<Bound<'py, PyAny>> {
    let (mask, shape) = contiguous(&channels);
    let (recv, st) = (receivers.as_slice()?, stack.as_slice()?);
    let mask: &[bool] = &mask;
    let order = py.detach(|| tree(recv, st).and_then(|t| strahler(t, mask).map_err(to_py)))?;
    Ok(order
        .into_pyarray(py)
        .reshape([shape.0, shape.1])?
        .into_any())
}

/// ESRI D8 codes uint8 (rows, cols) of the receivers: 1 E, 2 SE, 4 S, 8 SW, 16 W, 32 NW,
/// 64 N, 128 NE (row 0 north), 0 for a node that is its own receiver.
#[pyfunction]
#[pyo3(
    signature = (receivers, shape, boundaries=BoundarySpec::All("fixed".into())),
    text_signature = "(receivers, shape, boundaries=\"fixed\")"
)]
pub fn flow_d8_codes<'py>(
    py: Python<'py>,
    receivers: PyReadonlyArray1<'py, u32>,
    shape: (usize, usize),
    boundaries: BoundarySpec,
) -> PyResult<Bound<'py, PyAny>> {
    let r = raster(shape, 1.0, 1.0, boundaries.parse()?)?;
    let recv = receivers.as_slice()?;
    let codes = py.detach(|| d8_codes(&r, recv)).map_err(to_py)?;
    Ok(codes
        .into_pyarray(py)
        .reshape([shape.0, shape.1])?
        .into_any())
}

/// Add this file's functions to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(flow_route, m)?)?;
    m.add_function(wrap_pyfunction!(flow_route_mfd, m)?)?;
    m.add_function(wrap_pyfunction!(flow_donors, m)?)?;
    m.add_function(wrap_pyfunction!(flow_accumulate, m)?)?;
    m.add_function(wrap_pyfunction!(flow_accumulate_mfd, m)?)?;
    m.add_function(wrap_pyfunction!(flow_basins, m)?)?;
    m.add_function(wrap_pyfunction!(flow_length, m)?)?;
    m.add_function(wrap_pyfunction!(flow_strahler, m)?)?;
    m.add_function(wrap_pyfunction!(flow_d8_codes, m)?)?;
    Ok(())
}
