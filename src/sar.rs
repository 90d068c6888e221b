//! Bindings of the SAR kernels (anisoterrain-core's `sar` module): borrow the arrays (which
//! must be C-contiguous), release the GIL around the core call, hand the results to NumPy.
use anisoterrain_core::region::Region;
use anisoterrain_core::sar::cells::{self, RadarGrid};
use anisoterrain_core::sar::circle;
use anisoterrain_core::sar::ellipsoid::{self, Ellipsoid};
use anisoterrain_core::sar::lines;
use anisoterrain_core::sar::orbit::Orbit;
use anisoterrain_core::sar::{self, fused, Grid, RangeLines, SlantGrid, Viewing};
use anisoterrain_core::threads::with_threads;
use numpy::{
    IntoPyArray, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyReadwriteArray2,
    PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use crate::errors::to_py;

type Pair = (f64, f64);

fn shaped<'py, T: numpy::Element>(
    py: Python<'py>,
    values: Vec<T>,
    shape: [usize; 2],
) -> PyResult<Bound<'py, PyAny>> {
    Ok(values.into_pyarray(py).reshape(shape)?.into_any())
}

fn slant_grid(grid: (f64, f64, f64, f64, usize, usize)) -> SlantGrid {
    SlantGrid {
        azimuth0: grid.0,
        range0: grid.1,
        azimuth_spacing: grid.2,
        range_spacing: grid.3,
        n_azimuth: grid.4,
        n_range: grid.5,
    }
}

/// Radar geometry of every node of `heights` (rows, cols): the tuple (azimuth, ground_range,
/// slant_range, look_angle, cos_local, local_incidence, foreshortening, norm, projected,
/// valid), arrays of the grid's shape. `offset` is the scene index (row, col) of node (0, 0).
#[pyfunction]
#[pyo3(signature = (heights, dy, dx, offset, altitude, look, flight, centre, nadir_distance, threads=None))]
#[allow(clippy::too_many_arguments)]
pub fn sar_node_geometry<'py>(
    py: Python<'py>,
    heights: PyReadonlyArray2<'py, f64>,
    dy: f64,
    dx: f64,
    offset: Pair,
    altitude: f64,
    look: Pair,
    flight: Pair,
    centre: Pair,
    nadir_distance: f64,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyTuple>> {
    let (rows, cols) = (heights.shape()[0], heights.shape()[1]);
    let z = heights.as_slice()?;
    let grid = Grid {
        rows,
        cols,
        dy,
        dx,
        offset,
    };
    let view = Viewing {
        altitude,
        look,
        flight,
        centre,
        nadir_distance,
    };
    let g = py
        .detach(|| with_threads(threads, || sar::node_geometry(z, grid, view)))
        .map_err(to_py)?
        .map_err(to_py)?;
    let shape = [rows, cols];
    let mut items = Vec::with_capacity(10);
    for values in [
        g.azimuth,
        g.ground_range,
        g.slant_range,
        g.look_angle,
        g.cos_local,
        g.local_incidence,
        g.foreshortening,
        g.norm,
        g.projected,
    ] {
        items.push(shaped(py, values, shape)?);
    }
    items.push(shaped(py, g.valid, shape)?);
    PyTuple::new(py, items)
}

/// Layover (1) and shadow (2) mask of a grid whose range lines are its columns, near range
/// at row 0 (or at the last row when `reverse`); `look` is any increasing function of the
/// look angle, NaN where missing.
#[pyfunction]
#[pyo3(signature = (look, slant, reverse, threads=None))]
pub fn sar_column_masks<'py>(
    py: Python<'py>,
    look: PyReadonlyArray2<'py, f64>,
    slant: PyReadonlyArray2<'py, f64>,
    reverse: bool,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyAny>> {
    let (rows, cols) = (look.shape()[0], look.shape()[1]);
    let (l, s) = (look.as_slice()?, slant.as_slice()?);
    let mask = py
        .detach(|| with_threads(threads, || sar::column_masks(l, s, rows, cols, reverse)))
        .map_err(to_py)?
        .map_err(to_py)?;
    shaped(py, mask, [rows, cols])
}

/// Masks for an oblique look from range lines resampled on `heights` (NaN where missing):
/// `lines` = (s0, g0, step_s, step_g, n_s, n_g), `origin` the (azimuth, ground range) of node
/// (0, 0), `inverse` the inverse of the grid's [[ds/dcol, ds/drow], [dg/dcol, dg/drow]];
/// every node takes the mask of the sample nearest to its (azimuth, ground).
#[pyfunction]
#[pyo3(signature = (heights, altitude, lines, origin, inverse, azimuth, ground, threads=None))]
#[allow(clippy::too_many_arguments)]
pub fn sar_oblique_masks<'py>(
    py: Python<'py>,
    heights: PyReadonlyArray2<'py, f64>,
    altitude: f64,
    lines: (f64, f64, f64, f64, usize, usize),
    origin: Pair,
    inverse: (Pair, Pair),
    azimuth: PyReadonlyArray2<'py, f64>,
    ground: PyReadonlyArray2<'py, f64>,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyAny>> {
    let (rows, cols) = (heights.shape()[0], heights.shape()[1]);
    let (z, a, g) = (heights.as_slice()?, azimuth.as_slice()?, ground.as_slice()?);
    let spec = RangeLines {
        s0: lines.0,
        g0: lines.1,
        step_s: lines.2,
        step_g: lines.3,
        n_s: lines.4,
        n_g: lines.5,
        origin,
        inverse: [[inverse.0 .0, inverse.0 .1], [inverse.1 .0, inverse.1 .1]],
    };
    let mask = py
        .detach(|| {
            with_threads(threads, || {
                sar::oblique_masks(z, rows, cols, altitude, spec, a, g)
            })
        })
        .map_err(to_py)?
        .map_err(to_py)?;
    shaped(py, mask, [rows, cols])
}

/// Facet sums into the slant cells: `corner_azimuth`, `corner_range` (rows + 1, cols + 1),
/// `valid` and every array of `values` (rows, cols); `grid` = (azimuth0, range0,
/// azimuth_spacing, range_spacing, n_azimuth, n_range). Returns (n_azimuth, len(values),
/// n_range), the same for any `threads`.
/// With `lines`, the facets of each row share their azimuth footprint (an axis-aligned look)
/// and are summed line by line first.
#[pyfunction]
#[pyo3(signature = (corner_azimuth, corner_range, valid, values, grid, lines=false, threads=None))]
#[allow(clippy::too_many_arguments)]
pub fn sar_accumulate<'py>(
    py: Python<'py>,
    corner_azimuth: PyReadonlyArray2<'py, f64>,
    corner_range: PyReadonlyArray2<'py, f64>,
    valid: PyReadonlyArray2<'py, bool>,
    values: Vec<PyReadonlyArray2<'py, f64>>,
    grid: (f64, f64, f64, f64, usize, usize),
    lines: bool,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyAny>> {
    let (rows, cols) = (valid.shape()[0], valid.shape()[1]);
    let (ca, cr, ok) = (
        corner_azimuth.as_slice()?,
        corner_range.as_slice()?,
        valid.as_slice()?,
    );
    let slices = values
        .iter()
        .map(|v| v.as_slice())
        .collect::<Result<Vec<_>, _>>()?;
    let grid = slant_grid(grid);
    let totals = py
        .detach(|| {
            with_threads(threads, || {
                (if lines {
                    sar::accumulate_lines
                } else {
                    sar::accumulate
                })(rows, cols, ca, cr, ok, &slices, grid)
            })
        })
        .map_err(to_py)?
        .map_err(to_py)?;
    Ok(totals
        .into_pyarray(py)
        .reshape([grid.n_azimuth, slices.len(), grid.n_range])?
        .into_any())
}

/// Bilinear samples of `cells` (n_azimuth, n_range; NaN where empty) at every node's own
/// (azimuth, slant range), renormalized over the filled cells; NaN where none or not valid.
#[pyfunction]
#[pyo3(signature = (azimuth, slant, valid, grid, cells, threads=None))]
pub fn sar_sample_cells<'py>(
    py: Python<'py>,
    azimuth: PyReadonlyArray2<'py, f64>,
    slant: PyReadonlyArray2<'py, f64>,
    valid: PyReadonlyArray2<'py, bool>,
    grid: (f64, f64, f64, f64, usize, usize),
    cells: PyReadonlyArray2<'py, f64>,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyAny>> {
    let (rows, cols) = (azimuth.shape()[0], azimuth.shape()[1]);
    let (a, s, ok, c) = (
        azimuth.as_slice()?,
        slant.as_slice()?,
        valid.as_slice()?,
        cells.as_slice()?,
    );
    let grid = slant_grid(grid);
    let out = py
        .detach(|| with_threads(threads, || sar::sample_cells(a, s, ok, grid, c)))
        .map_err(to_py)?
        .map_err(to_py)?;
    shaped(py, out, [rows, cols])
}

/// Gamma(L, 1/L) speckle factors of `window` = (row0, col0, rows, cols): per node the sum of
/// the squares of its first 2L standard normals of `process`, over 2L.
#[pyfunction]
#[pyo3(signature = (seed, process, window, looks, threads=None))]
pub fn sar_speckle_factors<'py>(
    py: Python<'py>,
    seed: u64,
    process: u64,
    window: (i64, i64, usize, usize),
    looks: usize,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyAny>> {
    let w = Region::new(window.0, window.1, window.2, window.3).map_err(to_py)?;
    let out = py
        .detach(|| with_threads(threads, || sar::speckle_factors(seed, process, w, looks)))
        .map_err(to_py)?
        .map_err(to_py)?;
    shaped(py, out, [w.rows(), w.cols()])
}

fn orbit_of<'a>(
    times: &'a PyReadonlyArray1<'_, f64>,
    positions: &'a PyReadonlyArray2<'_, f64>,
    velocities: &'a PyReadonlyArray2<'_, f64>,
) -> PyResult<Orbit<'a>> {
    Orbit::new(
        times.as_slice()?,
        positions.as_slice()?,
        velocities.as_slice()?,
    )
    .map_err(to_py)
}

/// Interpolated (position, velocity, acceleration) of the orbit (`times` (n,), `positions` and
/// `velocities` (n, 3), ECEF) at every time of `at`: three (len(at), 3) arrays.
#[pyfunction]
pub fn sar_orbit_states<'py>(
    py: Python<'py>,
    times: PyReadonlyArray1<'py, f64>,
    positions: PyReadonlyArray2<'py, f64>,
    velocities: PyReadonlyArray2<'py, f64>,
    at: PyReadonlyArray1<'py, f64>,
) -> PyResult<Bound<'py, PyTuple>> {
    let orbit = orbit_of(&times, &positions, &velocities)?;
    let at = at.as_slice()?;
    let mut out = [Vec::new(), Vec::new(), Vec::new()];
    for &t in at {
        let s = orbit.at(t);
        out[0].extend(s.position);
        out[1].extend(s.velocity);
        out[2].extend(s.acceleration);
    }
    let items = out
        .into_iter()
        .map(|v| shaped(py, v, [at.len(), 3]))
        .collect::<PyResult<Vec<_>>>()?;
    PyTuple::new(py, items)
}

/// Radar geometry of a grid of nodes (geodetic `lon`, `lat` in degrees, ellipsoidal `h` in m,
/// (rows, cols) each) seen from the orbit: the tuple (azimuth_time, slant_range, incidence,
/// local_incidence, gamma_area, area, mask) of (rows, cols) arrays (angles in radians; mask 1
/// layover, 2 shadow; all 0 without `masks`). `ellipsoid` = (a, f); Newton starts from `guess` (s).
#[pyfunction]
#[pyo3(signature = (lon, lat, h, times, positions, velocities, ellipsoid, guess, masks=true, threads=None))]
#[allow(clippy::too_many_arguments)]
pub fn sar_orbit_geometry<'py>(
    py: Python<'py>,
    lon: PyReadonlyArray2<'py, f64>,
    lat: PyReadonlyArray2<'py, f64>,
    h: PyReadonlyArray2<'py, f64>,
    times: PyReadonlyArray1<'py, f64>,
    positions: PyReadonlyArray2<'py, f64>,
    velocities: PyReadonlyArray2<'py, f64>,
    ellipsoid: Pair,
    guess: f64,
    masks: bool,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyTuple>> {
    let (rows, cols) = (h.shape()[0], h.shape()[1]);
    let orbit = orbit_of(&times, &positions, &velocities)?;
    let (lo, la, z) = (lon.as_slice()?, lat.as_slice()?, h.as_slice()?);
    let shape_of = Ellipsoid {
        a: ellipsoid.0,
        f: ellipsoid.1,
    };
    let (g, mask) = py
        .detach(|| {
            with_threads(threads, || {
                let g = ellipsoid::node_radar(lo, la, z, rows, cols, &orbit, shape_of, guess)?;
                let mask = if masks {
                    lines::orbit_masks(
                        &g.ecef,
                        &g.azimuth_time,
                        &g.slant_range,
                        rows,
                        cols,
                        &orbit,
                    )?
                } else {
                    vec![0u8; rows * cols]
                };
                Ok::<_, anisoterrain_core::CoreError>((g, mask))
            })
        })
        .map_err(to_py)?
        .map_err(to_py)?;
    let shape = [rows, cols];
    let mut items = Vec::with_capacity(7);
    for values in [
        g.azimuth_time,
        g.slant_range,
        g.incidence,
        g.local_incidence,
        g.gamma_area,
        g.area,
    ] {
        items.push(shaped(py, values, shape)?);
    }
    items.push(shaped(py, mask, shape)?);
    PyTuple::new(py, items)
}

/// Sums of `values` (any shape) spread bilinearly onto a (lines, samples) radar grid at the
/// fractional cell indices `line`, `sample` (same shape); non-finite values are skipped.
#[pyfunction]
#[pyo3(signature = (values, line, sample, lines, samples))]
pub fn sar_splat<'py>(
    py: Python<'py>,
    values: PyReadonlyArray2<'py, f64>,
    line: PyReadonlyArray2<'py, f64>,
    sample: PyReadonlyArray2<'py, f64>,
    lines: usize,
    samples: usize,
) -> PyResult<Bound<'py, PyAny>> {
    let (v, l, s) = (values.as_slice()?, line.as_slice()?, sample.as_slice()?);
    let grid = RadarGrid { lines, samples };
    let out = py.detach(|| cells::splat(v, l, s, grid)).map_err(to_py)?;
    shaped(py, out, [lines, samples])
}

/// Bilinear samples of the radar `image` (lines, samples) at fractional cell indices `line`,
/// `sample` ((rows, cols) each): a (rows, cols) array, NaN outside the image.
#[pyfunction]
#[pyo3(signature = (image, line, sample, threads=None))]
pub fn sar_sample_radar<'py>(
    py: Python<'py>,
    image: PyReadonlyArray2<'py, f64>,
    line: PyReadonlyArray2<'py, f64>,
    sample: PyReadonlyArray2<'py, f64>,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyAny>> {
    let grid = RadarGrid {
        lines: image.shape()[0],
        samples: image.shape()[1],
    };
    let shape = [line.shape()[0], line.shape()[1]];
    let (im, l, s) = (image.as_slice()?, line.as_slice()?, sample.as_slice()?);
    let out = py
        .detach(|| with_threads(threads, || cells::sample(im, l, s, grid)))
        .map_err(to_py)?
        .map_err(to_py)?;
    shaped(py, out, shape)
}

/// Zero-Doppler time, slant range and sensor position of ECEF points `points` (n, 3) seen from the
/// orbit, Newton from `guess` (s) for the first point and from the previous point's time after:
/// the tuple (times (n,), ranges (n,), sensor positions (n, 3)).
#[pyfunction]
#[pyo3(signature = (points, times, positions, velocities, guess))]
pub fn sar_zero_doppler<'py>(
    py: Python<'py>,
    points: PyReadonlyArray2<'py, f64>,
    times: PyReadonlyArray1<'py, f64>,
    positions: PyReadonlyArray2<'py, f64>,
    velocities: PyReadonlyArray2<'py, f64>,
    guess: f64,
) -> PyResult<Bound<'py, PyTuple>> {
    let orbit = orbit_of(&times, &positions, &velocities)?;
    let x = points.as_slice()?;
    let n = x.len() / 3;
    let (t, r, p) =
        py.detach(|| anisoterrain_core::sar::orbit::zero_doppler_points(&orbit, x, guess));
    let items = vec![
        t.into_pyarray(py).into_any(),
        r.into_pyarray(py).into_any(),
        shaped(py, p, [n, 3])?,
    ];
    PyTuple::new(py, items)
}

type OrbitArrays<'py> = (
    PyReadonlyArray1<'py, f64>,
    PyReadonlyArray2<'py, f64>,
    PyReadonlyArray2<'py, f64>,
);

/// Slant range from `second` of each pixel's ellipsoid point: pixels at zero-Doppler time `t`
/// and range `r` ((n,)) on `first`, set by the ECEF `points` ((n, 3)); `ellipsoid` = (a, f).
#[pyfunction]
#[pyo3(signature = (t, r, points, first, second, ellipsoid, guess))]
#[allow(clippy::too_many_arguments)]
pub fn sar_flat_ranges<'py>(
    py: Python<'py>,
    t: PyReadonlyArray1<'py, f64>,
    r: PyReadonlyArray1<'py, f64>,
    points: PyReadonlyArray2<'py, f64>,
    first: OrbitArrays<'py>,
    second: OrbitArrays<'py>,
    ellipsoid: Pair,
    guess: f64,
) -> PyResult<Bound<'py, PyAny>> {
    let o1 = orbit_of(&first.0, &first.1, &first.2)?;
    let o2 = orbit_of(&second.0, &second.1, &second.2)?;
    let (t, r, x) = (t.as_slice()?, r.as_slice()?, points.as_slice()?);
    check_pixels(t.len(), r.len(), x.len(), t.len())?;
    let e = Ellipsoid {
        a: ellipsoid.0,
        f: ellipsoid.1,
    };
    let out = py.detach(|| circle::flat_ranges(t, r, x, (&o1, &o2), e, guess));
    Ok(out.into_pyarray(py).into_any())
}

fn check_pixels(t: usize, r: usize, x: usize, phase: usize) -> PyResult<()> {
    if r != t || x != 3 * t || phase != t {
        return Err(to_py(anisoterrain_core::CoreError::Shape(format!(
            "t, r (and phase) must have one value per pixel and points three, got {t}, {r}, {x} and {phase}"
        ))));
    }
    Ok(())
}

/// Ellipsoidal heights of the points whose phase `k_wave (R2 - R1)` is `phase` on each pixel's
/// range-Doppler circle (pixels as in `sar_flat_ranges`), by `steps` Newton steps.
#[pyfunction]
#[pyo3(signature = (t, r, points, phase, k_wave, first, second, ellipsoid, guess, steps))]
#[allow(clippy::too_many_arguments)]
pub fn sar_invert_heights<'py>(
    py: Python<'py>,
    t: PyReadonlyArray1<'py, f64>,
    r: PyReadonlyArray1<'py, f64>,
    points: PyReadonlyArray2<'py, f64>,
    phase: PyReadonlyArray1<'py, f64>,
    k_wave: f64,
    first: OrbitArrays<'py>,
    second: OrbitArrays<'py>,
    ellipsoid: Pair,
    guess: f64,
    steps: usize,
) -> PyResult<Bound<'py, PyAny>> {
    let o1 = orbit_of(&first.0, &first.1, &first.2)?;
    let o2 = orbit_of(&second.0, &second.1, &second.2)?;
    let (t, r, x, ph) = (
        t.as_slice()?,
        r.as_slice()?,
        points.as_slice()?,
        phase.as_slice()?,
    );
    check_pixels(t.len(), r.len(), x.len(), ph.len())?;
    let e = Ellipsoid {
        a: ellipsoid.0,
        f: ellipsoid.1,
    };
    let out = py.detach(|| circle::invert(t, r, x, ph, k_wave, (&o1, &o2), e, guess, steps));
    Ok(out.into_pyarray(py).into_any())
}

/// Where a DEM lies under the sensor, as the fused SAR passes take it: (border, (dx, dy),
/// altitude, look, flight, centre, nadir_distance), `border` the nodes already added on
/// every side of the stored heights.
type SceneSpec = (usize, Pair, f64, Pair, Pair, Pair, f64);

fn viewing(spec: &SceneSpec) -> Viewing {
    Viewing {
        altitude: spec.2,
        look: spec.3,
        flight: spec.4,
        centre: spec.5,
        nadir_distance: spec.6,
    }
}

/// Run `$body` with `$scene` the [`fused::Scene`] of `$heights` (a float32 or float64 2-D array)
/// and `$spec`: the body is compiled once for each height type.
macro_rules! on_scene {
    ($heights:expr, $spec:expr, |$scene:ident| $body:expr) => {{
        let spec: &SceneSpec = $spec;
        if let Ok(array) = $heights.extract::<PyReadonlyArray2<'_, f32>>() {
            let shape = (array.shape()[0], array.shape()[1]);
            let dem = fused::Dem::new(array.as_slice()?, shape, spec.0, spec.1).map_err(to_py)?;
            let $scene = fused::Scene {
                dem,
                view: viewing(spec),
            };
            $body
        } else {
            let array = $heights.extract::<PyReadonlyArray2<'_, f64>>()?;
            let shape = (array.shape()[0], array.shape()[1]);
            let dem = fused::Dem::new(array.as_slice()?, shape, spec.0, spec.1).map_err(to_py)?;
            let $scene = fused::Scene {
                dem,
                view: viewing(spec),
            };
            $body
        }
    }};
}

/// (azimuth min, azimuth max, ground min, ground max, slant min, slant max) over the valid
/// nodes of the DEM `heights` (float32 or float64) placed by `scene`.
#[pyfunction]
#[pyo3(signature = (heights, scene, threads=None))]
pub fn sar_image_extents(
    py: Python<'_>,
    heights: &Bound<'_, PyAny>,
    scene: SceneSpec,
    threads: Option<usize>,
) -> PyResult<(f64, f64, f64, f64, f64, f64)> {
    let e = on_scene!(heights, &scene, |s| py
        .detach(|| with_threads(threads, || fused::extents(&s)))
        .map_err(to_py)?);
    Ok((e[0], e[1], e[2], e[3], e[4], e[5]))
}

/// Layover (1) and shadow (2) of every node of the DEM `heights`: `lines` is (along_y,
/// reverse) for range lines along a grid axis, or the oblique range lines (s0, g0, step_s,
/// step_g, n_s, n_g), `origin` and `inverse` as in `sar_oblique_masks`.
#[pyfunction]
#[pyo3(signature = (heights, scene, axis=None, oblique=None, threads=None))]
#[allow(clippy::type_complexity)]
pub fn sar_image_masks<'py>(
    py: Python<'py>,
    heights: &Bound<'py, PyAny>,
    scene: SceneSpec,
    axis: Option<(bool, bool)>,
    oblique: Option<((f64, f64, f64, f64, usize, usize), Pair, (Pair, Pair))>,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyAny>> {
    let lines = match (axis, oblique) {
        (Some((along_y, reverse)), None) => fused::Lines::Axis { along_y, reverse },
        (None, Some((l, origin, inverse))) => fused::Lines::Oblique(RangeLines {
            s0: l.0,
            g0: l.1,
            step_s: l.2,
            step_g: l.3,
            n_s: l.4,
            n_g: l.5,
            origin,
            inverse: [[inverse.0 .0, inverse.0 .1], [inverse.1 .0, inverse.1 .1]],
        }),
        _ => {
            return Err(pyo3::exceptions::PyValueError::new_err(
                "lines must be given as axis or as oblique, not both",
            ))
        }
    };
    on_scene!(heights, &scene, |s| {
        let mask = py
            .detach(|| with_threads(threads, || fused::masks(&s, lines)))
            .map_err(to_py)?;
        shaped(py, mask, [s.dem.rows, s.dem.cols])
    })
}

/// The facets of the DEM `heights` with `border` facets beyond its edges, summed into the
/// cells of `grid`: the (image, illuminated area) cells, float32, the image in `radiometry`
/// ("beta0", "sigma0" with the sensor's altitude above the reference plane, or "gamma0").
/// `law` is ("muhleman", 0, 0) or ("cosine", k, n), `strength` a multiplier of sigma0 on the
/// DEM's grid, `mask` the DEM's masks.
#[pyfunction]
#[pyo3(signature = (heights, scene, mask, border, law, grid, strength, radiometry, threads=None))]
#[allow(clippy::too_many_arguments)]
pub fn sar_image_cells<'py>(
    py: Python<'py>,
    heights: &Bound<'py, PyAny>,
    scene: SceneSpec,
    mask: PyReadonlyArray2<'py, u8>,
    border: usize,
    law: (String, f64, f64),
    grid: (f64, f64, f64, f64, usize, usize),
    strength: Option<PyReadonlyArray2<'py, f64>>,
    radiometry: (String, f64),
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyTuple>> {
    let bad = |what: String| pyo3::exceptions::PyValueError::new_err(what);
    let law = match law.0.as_str() {
        "muhleman" => fused::Backscatter::Muhleman,
        "cosine" => fused::Backscatter::Cosine { k: law.1, n: law.2 },
        other => return Err(bad(format!("law must be muhleman or cosine, got {other}"))),
    };
    let kind = match (radiometry.0.as_str(), radiometry.1) {
        ("beta0", _) => fused::Radiometry::Beta0,
        ("sigma0", depth) => fused::Radiometry::Sigma0 { depth },
        ("gamma0", _) => fused::Radiometry::Gamma0,
        (other, _) => {
            return Err(bad(format!(
                "radiometry must be beta0, sigma0 or gamma0, got {other}"
            )))
        }
    };
    let strength = strength.as_ref().map(|s| s.as_slice()).transpose()?;
    let mask = mask.as_slice()?;
    let grid = slant_grid(grid);
    on_scene!(heights, &scene, |s| {
        let n = s.dem.rows * s.dem.cols;
        if mask.len() != n || strength.is_some_and(|x| x.len() != n) {
            return Err(bad(
                "mask and strength must have the DEM's shape".to_string()
            ));
        }
        let ground = fused::Ground {
            law,
            strength,
            mask,
        };
        let facets = fused::Facets {
            scene: s,
            ground,
            border,
            values: 3,
        };
        let shape = [grid.n_azimuth, grid.n_range];
        let (image, area) = py
            .detach(|| with_threads(threads, || fused::image_cells(&facets, grid, kind)))
            .map_err(to_py)?;
        PyTuple::new(py, [shaped(py, image, shape)?, shaped(py, area, shape)?])
    })
}

/// `cells` (float32, NaN where empty) sampled at every node of the DEM `heights` into `out`
/// (float32, the DEM's shape), times the speckle (seed, process, looks, (row0, col0)) when
/// given; with `db_out`, 10 log10 of the result into it.
#[pyfunction]
#[pyo3(signature = (heights, scene, grid, cells, out, speckle=None, db_out=None, threads=None))]
#[allow(clippy::too_many_arguments)]
pub fn sar_image_sample<'py>(
    py: Python<'py>,
    heights: &Bound<'py, PyAny>,
    scene: SceneSpec,
    grid: (f64, f64, f64, f64, usize, usize),
    cells: PyReadonlyArray2<'py, f32>,
    mut out: PyReadwriteArray2<'py, f32>,
    speckle: Option<(u64, u64, usize, (i64, i64))>,
    db_out: Option<PyReadwriteArray2<'py, f32>>,
    threads: Option<usize>,
) -> PyResult<()> {
    let grid = slant_grid(grid);
    let cells = cells.as_slice()?;
    let speckle = speckle.map(|(seed, process, looks, origin)| fused::Speckle {
        seed,
        process,
        looks,
        origin,
    });
    let mut db_out = db_out;
    let out = out.as_slice_mut()?;
    let db = match db_out.as_mut() {
        Some(d) => Some(d.as_slice_mut()?),
        None => None,
    };
    on_scene!(heights, &scene, |s| {
        py.detach(|| {
            with_threads(threads, || {
                fused::sample_nodes(&s, grid, cells, speckle, (&mut *out, db))
            })
        })
        .map_err(to_py)?
        .map_err(to_py)
    })
}

/// (local incidence in degrees, slant range, foreshortening) of every node of the DEM
/// `heights`, float32, NaN where not valid.
#[pyfunction]
#[pyo3(signature = (heights, scene, threads=None))]
pub fn sar_image_layers<'py>(
    py: Python<'py>,
    heights: &Bound<'py, PyAny>,
    scene: SceneSpec,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyTuple>> {
    on_scene!(heights, &scene, |s| {
        let [a, b, c] = py
            .detach(|| with_threads(threads, || fused::node_layers(&s)))
            .map_err(to_py)?;
        let shape = [s.dem.rows, s.dem.cols];
        PyTuple::new(
            py,
            [
                shaped(py, a, shape)?,
                shaped(py, b, shape)?,
                shaped(py, c, shape)?,
            ],
        )
    })
}
