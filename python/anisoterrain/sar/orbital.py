r"""A DEM seen from an orbit on the WGS84 ellipsoid: zero-Doppler geometry, masks, radiometry and
geocoding, in the DEM's grid and in radar geometry.

Every node (geodetic position from :func:`~anisoterrain.sar.earth.geodetic_nodes`, ECEF
:math:`x`) gets, in the Rust core (parallel, the same bits on any number of threads):

* its zero-Doppler time :math:`t`, the root of :math:`(x - p(t)) \cdot v(t) = 0` on the
  Hermite-interpolated orbit (Newton), and slant range :math:`R = |p(t) - x|`;
* the incidence on the ellipsoid (angle between its normal at the node and the line of sight
  :math:`\hat s = (p - x) / R`) and the local incidence (the facet's normal and :math:`\hat s`);
* the facet's area :math:`A` and its gamma area :math:`A_\gamma = \max(0, \vec A \cdot \hat s)`,
  the area projected on the plane perpendicular to the line of sight (Small 2011, eq. 7), with
  the facet of sarsen (the quadrilateral between the midpoints of the neighbouring nodes);
* layover and shadow (codes 0 none, 1 layover, 2 shadow, 3 both) along range lines of constant
  zero-Doppler time resampled on the DEM, scanned near to far from the sensor's position at
  the line's time: shadow where the look angle at the sensor does not exceed one nearer to it,
  layover where the slant range is not larger than a nearer sample's or not smaller than a
  farther one's (docs/sar.md, "Masks").

The radar grid has lines ``azimuth_interval`` seconds apart from the earliest node's time and
samples ``range_spacing`` meters apart from the nearest slant range; a node sits at the
fractional cell ``(line, sample) = ((t - t0) / dt, (R - R0) / dR)`` (the lookup table from
the DEM to radar geometry; ``dem_row``, ``dem_col`` of the radar grid are the way back, the
weighted mean index of the nodes in each cell). Values are spread on the four cells around a
node with bilinear weights (as sarsen's ``gamma_weights_bilinear``); with the cell's reference
area :math:`A_\beta = \Delta a \, \Delta R` (:math:`\Delta a = v_f \, \Delta t`, the footprint
speed :math:`v_f = |v| \, |x_c| / |p|` at the scene centre):

.. math::

    \beta^0_{cell} = \frac{\sum_i w_i \, \sigma^0(\theta_{loc,i}) A_i}{A_\beta},\qquad
    \sigma^0 = \beta^0 \sin\theta_e,\quad \gamma^0 = \beta^0 \tan\theta_e,\quad
    \gamma^0_T = \frac{\beta^0}{\sum_i w_i A_{\gamma,i} / A_\beta},

the last the terrain-flattened gamma0 (Small 2011, eq. 13), :math:`\theta_e` the ellipsoid
incidence. On the DEM's grid each is the bilinear sample of the radar image at the node's
cell (geocoding); :math:`\gamma^0_T` is NaN where the simulated area
:math:`\sum w A_\gamma / A_\beta` falls below ``flat_fraction`` (5 %) of the flat-earth value
:math:`\cot\theta_e` (shadow, steep back slopes: nothing to normalise by).

References
----------
Small, D. (2011). Flattening gamma: radiometric terrain correction for SAR imagery. IEEE Trans.
Geosci. Remote Sens. 49(8), 3081-3093.
Meier, E., Frei, U. & Nuesch, D. (1993). Precise terrain corrected geocoded images. In SAR
Geocoding: Data and Systems, Wichmann, 173-185.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import ClassVar

import numpy as np

from .._shared.errors import AnisoterrainError
from .._shared.geodesy import WGS84_A, WGS84_F
from .._shared.options import POSITIVE, Bounds, Choice, Options, Pair, Real, Rule, take
from .backscatter import Surface
from .earth import geodetic_nodes

__all__ = ["RadarGrid", "geocode", "node_arrays", "orbit_geometry", "orbit_image", "scene_guess", "scene_orbit"]

_MASK_ATTRS = {
    "units": "1",
    "long_name": "layover and shadow mask",
    "flag_values": [0, 1, 2, 3],
    "flag_meanings": "none layover shadow layover_and_shadow",
}


@dataclasses.dataclass(frozen=True)
class RadarGrid(Options):
    """The radar grid of :func:`orbit_image`, and the flattening's threshold.

    Parameters
    ----------
    azimuth_interval : float, optional
        Time between azimuth lines, s (default: the time the footprint takes to cross the DEM's
        larger pixel spacing).
    range_spacing : float, optional
        Slant-range sample spacing, m (default: the larger pixel spacing times the sine of the
        incidence at the scene centre).
    flat_fraction : float
        Terrain-flattened gamma0 is NaN where the simulated gamma area is below this fraction of
        the flat-earth area (0.05).
    place : (float, float), optional
        (lon, lat) in degrees where a DEM without CRS lies (see :mod:`anisoterrain.sar.earth`).
    spread : {"bilinear", "box"}
        How node values reach the cells and come back: ``"bilinear"`` spreads each on the four
        cells around it and samples the image bilinearly at the nodes; ``"box"`` sums the nodes
        in the unit square ``[L, L + 1) x [S, S + 1)`` of cell indices and gives each node its
        square's sum (what sarsen's ``gamma_weights_bilinear`` computes: the bilinear weights
        of the four corners of a square add up to 1).

    Examples
    --------
    >>> RadarGrid(range_spacing=-1.0)
    Traceback (most recent call last):
    ...
    anisoterrain.AnisoterrainError: range_spacing must be a finite number > 0 (m), got -1.0
    """

    azimuth_interval: float | None = None
    range_spacing: float | None = None
    flat_fraction: float = 0.05
    place: tuple[float, float] | None = None
    spread: str = "bilinear"

    rules: ClassVar[Mapping[str, Rule]] = {
        "azimuth_interval": Real(POSITIVE, " (s)", optional=True),
        "range_spacing": Real(POSITIVE, " (m)", optional=True),
        "flat_fraction": Real(Bounds(0.0, 1.0, hi_open=True), ""),
        "place": Pair(positive=False, unit=" (degrees)", optional=True),
        "spread": Choice(("bilinear", "box")),
    }


def scene_guess(orbit, nodes):
    """The zero-Doppler time of the DEM's middle node (or first finite one): Newton's start."""
    from .orbit import geodetic_to_ecef

    rows, cols = nodes.height.shape
    finite = np.argwhere(np.isfinite(nodes.height))
    if len(finite) == 0:
        raise AnisoterrainError("dem must have at least one finite height, got none")
    i, j = finite[np.argmin(np.abs(finite - [rows // 2, cols // 2]).sum(axis=1))]
    centre = geodetic_to_ecef(nodes.lon[i, j], nodes.lat[i, j], nodes.height[i, j])
    t = orbit.zero_doppler(centre, 0.5 * (orbit.times[0] + orbit.times[-1]))
    if not orbit.times[0] <= t <= orbit.times[-1]:
        raise AnisoterrainError(
            f"orbit must cover the scene's zero-Doppler time, got state vectors from {orbit.utc(orbit.times[0])} to "
            f"{orbit.utc(orbit.times[-1])} and the scene centre at {orbit.utc(t)}"
        )
    return t, centre


def orbit_geometry(dem, orbit, *, place=None):
    """Zero-Doppler geometry of every node of ``dem`` seen from ``orbit`` (see the module notes).

    Parameters
    ----------
    dem : Grid, DataArray or path
        Heights in meters with a CRS (or ``place``).
    orbit : Orbit
    place : (float, float), optional
        (lon, lat) of a DEM without CRS.

    Returns
    -------
    xarray.Dataset
        On the DEM's grid: ``azimuth_time`` (s from the orbit's epoch, attribute ``epoch``),
        ``slant_range`` (m), ``incidence`` and ``local_incidence`` (degrees), ``gamma_area`` and
        ``area`` (m^2), ``mask`` (0 none, 1 layover, 2 shadow, 3 both).
    """
    from ..grid import as_grid

    return _geometry(as_grid(dem), orbit, place)[0]


def _geometry(grid, orbit, place):
    """The Dataset of :func:`orbit_geometry` and the ECEF position of the scene's middle node."""
    nodes = geodetic_nodes(grid, place)
    guess, centre = scene_guess(orbit, nodes)
    t, r, inc, local, gamma, area, mask = node_arrays(nodes, orbit, guess)
    layers = {
        "azimuth_time": (t, "s", "zero-Doppler time, seconds from the orbit epoch"),
        "slant_range": (r, "m", "slant range from the sensor at zero Doppler"),
        "incidence": (np.degrees(inc), "degree", "incidence angle on the WGS84 ellipsoid"),
        "local_incidence": (np.degrees(local), "degree", "local incidence angle on the DEM facet"),
        "gamma_area": (gamma, "m2", "facet area projected perpendicular to the line of sight (Small 2011)"),
        "area": (area, "m2", "facet surface area"),
    }
    ds = _node_dataset(grid, layers, orbit, nodes)
    ds["mask"] = (("y", "x"), mask, dict(_MASK_ATTRS))
    ds["azimuth_time"].attrs["epoch"] = str(orbit.epoch)
    return ds, centre


def node_arrays(nodes, orbit, guess, masks=True, height=None):
    """The core's per-node (azimuth_time, slant_range, incidence, local_incidence, gamma_area, area,
    mask) of :class:`~anisoterrain.sar.earth.GeodeticNodes` seen from ``orbit`` (angles in radians),
    at the nodes' own heights or at ``height`` (an array of the grid's shape, e.g. 0 for the ellipsoid)."""
    from .._shared import _core

    h = nodes.height if height is None else np.where(np.isfinite(nodes.height), height, np.nan)
    return _core.sar_orbit_geometry(
        np.ascontiguousarray(nodes.lon),
        np.ascontiguousarray(nodes.lat),
        np.ascontiguousarray(h, dtype=np.float64),
        orbit.times,
        orbit.positions,
        orbit.velocities,
        (WGS84_A, WGS84_F),
        guess,
        masks,
    )


def _node_dataset(grid, layers, orbit, nodes):
    import xarray as xr

    coords = {"y": ("y", np.asarray(grid.y)), "x": ("x", np.asarray(grid.x))}
    data = {name: (("y", "x"), v, {"units": u, "long_name": d}) for name, (v, u, d) in layers.items()}
    attrs = {
        "orbit_source": orbit.source,
        "orbit_epoch_utc": str(orbit.epoch),
        "height_reference": nodes.height_reference,
        "geodetic_crs": nodes.crs,
        "mask_codes": "0 none, 1 layover, 2 shadow, 3 layover and shadow",
    }
    if grid.crs:
        attrs["crs"] = str(grid.crs)
    return xr.Dataset(data, coords=coords, attrs=attrs)


def orbit_image(dem, orbit, *, surface=None, radar=None, **keywords):
    """The simulated image of ``dem`` seen from ``orbit``: radiometry on the DEM's grid and in
    radar geometry (see the module notes for the formulas).

    Parameters
    ----------
    dem : Grid, DataArray or path
    orbit : Orbit
    surface : Surface, optional
        The backscatter law of every facet (Muhleman by default); ``Surface("cosine", {"k": 1,
        "n": 1})`` is a uniform gamma0 = 1 surface (its :math:`\\sigma^0 A = A_\\gamma`).
    radar : RadarGrid, optional
        The radar grid and the flattening threshold; or its fields as keywords.

    Returns
    -------
    (xarray.Dataset, xarray.Dataset)
        ``ground``: the layers of :func:`orbit_geometry` and ``beta0``, ``sigma0``, ``gamma0``,
        ``gamma0_flat`` (linear), ``simulated_area`` (the normalised gamma area of the node's
        cell), ``radar_line``, ``radar_sample`` (the node's fractional radar cell);
        ``radar``: dims (``line``, ``sample``) with coordinates ``azimuth_time`` (s) and
        ``slant_range`` (m): ``beta0``, ``simulated_area``, ``dem_row``, ``dem_col``.
    """
    radar = take(RadarGrid, radar, keywords, name="radar", function="orbit_image")
    if keywords:
        raise AnisoterrainError(f"orbit_image() got unexpected keywords {sorted(keywords)}")
    surface = Surface() if surface is None else surface
    from ..grid import as_grid

    grid = as_grid(dem)
    geo, centre = _geometry(grid, orbit, radar.place)
    cells = _radar_cells(geo, orbit, radar, grid, centre)
    return _radiometry(geo, cells, surface, radar, grid)


@dataclasses.dataclass(frozen=True, eq=False)
class _Cells:
    t0: float
    dt: float
    r0: float
    dr: float
    lines: int
    samples: int
    reference_area: float
    line: np.ndarray
    sample: np.ndarray


def _radar_cells(geo, orbit, radar, grid, centre):
    t, r = geo.azimuth_time.values, geo.slant_range.values
    valid = np.isfinite(t) & np.isfinite(r)
    t0, r0 = float(t[valid].min()), float(r[valid].min())
    footprint, theta = _footprint(orbit, centre, float(np.median(t[valid])))
    spacing = _metric_spacing(grid) if grid.geographic else max(grid.pixel_size)
    dt = radar.azimuth_interval if radar.azimuth_interval is not None else spacing / footprint
    dr = radar.range_spacing if radar.range_spacing is not None else spacing * math.sin(theta)
    line, sample = (t - t0) / dt, (r - r0) / dr
    lines, samples = int(np.ceil(np.nanmax(line))) + 2, int(np.ceil(np.nanmax(sample))) + 2
    return _Cells(t0, dt, r0, dr, lines, samples, footprint * dt * dr, line, sample)


def _footprint(orbit, centre, guess):
    """The footprint speed (m/s) and the incidence (radians) at the scene centre: with the Jacobian
    J of (zero-Doppler time, slant range) over the tangent plane's east and north meters there, a
    cell of dt x dR covers dt dR / |det J| m^2 of ground, and its beta area is that times
    sin(incidence): ``v_f = sin(incidence) / |det J|``."""
    from .orbit import enu_basis

    norm = float(np.linalg.norm(centre))
    lat = math.degrees(math.asin(centre[2] / norm))
    lon = math.degrees(math.atan2(centre[1], centre[0]))
    east, north, _ = enu_basis(lon, lat)
    e2 = WGS84_F * (2 - WGS84_F)
    phi = math.atan2(centre[2], (1 - e2) * math.hypot(centre[0], centre[1]))  # geodetic latitude, near the surface
    up = np.array(
        [math.cos(phi) * math.cos(math.radians(lon)), math.cos(phi) * math.sin(math.radians(lon)), math.sin(phi)]
    )
    east, north = np.cross(up, np.cross(east, up)), np.cross(up, east)
    step = 10.0

    def seen(x):
        t = orbit.zero_doppler(x, guess)
        p = orbit.states([t])[0][0]
        return np.array([t, float(np.linalg.norm(p - x))]), p

    base, p = seen(centre)
    jac = np.column_stack([(seen(centre + step * e)[0] - base) / step for e in (east, north)])
    line = (p - centre) / float(np.linalg.norm(p - centre))
    theta = math.acos(float(line @ up))
    return math.sin(theta) / abs(float(np.linalg.det(jac))), theta


def _metric_spacing(grid):
    from .._shared.geodesy import meters_per_degree

    east, north = meters_per_degree(float(np.mean(grid.y)))
    return max(grid.pixel_size[0] * east, grid.pixel_size[1] * north)


def _radiometry(geo, cells, surface, radar, grid):
    from .._shared import _core

    local = np.radians(geo.local_incidence.values)
    power = surface.sigma0(local) * geo.area.values
    shape = (cells.lines, cells.samples)
    line, sample = np.ascontiguousarray(cells.line), np.ascontiguousarray(cells.sample)
    if radar.spread == "box":
        line, sample = np.floor(line), np.floor(sample)

    def splat(values):
        return _core.sar_splat(np.ascontiguousarray(values, dtype=np.float64), line, sample, *shape)

    beta_image = splat(power) / cells.reference_area
    area_image = splat(geo.gamma_area.values) / cells.reference_area
    weights = splat(np.where(np.isfinite(cells.line), 1.0, np.nan))
    rows, cols = np.indices(geo.azimuth_time.shape, dtype=np.float64)
    with np.errstate(invalid="ignore", divide="ignore"):
        dem_row, dem_col = splat(rows) / weights, splat(cols) / weights
    beta = _core.sar_sample_radar(beta_image, line, sample)
    simulated = _core.sar_sample_radar(area_image, line, sample)
    theta = np.radians(geo.incidence.values)
    with np.errstate(invalid="ignore", divide="ignore"):
        flat = np.where(simulated >= radar.flat_fraction / np.tan(theta), beta / simulated, np.nan)
    ground = geo.copy(deep=False)  # the geometry layers are shared, not copied
    layers = {
        "beta0": (beta, "1", "radar brightness beta0, linear"),
        "sigma0": (beta * np.sin(theta), "1", "sigma0 on the ellipsoid, beta0 sin(incidence), linear"),
        "gamma0": (beta * np.tan(theta), "1", "gamma0 on the ellipsoid, beta0 tan(incidence), linear"),
        "gamma0_flat": (flat, "1", "terrain-flattened gamma0 (Small 2011), linear; NaN where undefined"),
        "simulated_area": (simulated, "1", "simulated gamma area of the node's radar cell over its beta area"),
        "radar_line": (cells.line, "1", "fractional radar line (azimuth) of the node"),
        "radar_sample": (cells.sample, "1", "fractional radar sample (slant range) of the node"),
    }
    for name, (values, units, text) in layers.items():
        ground[name] = (("y", "x"), values, {"units": units, "long_name": text})
    attrs = _grid_attrs(cells, radar)
    ground.attrs.update(attrs)
    image = _radar_dataset(
        cells,
        {"beta0": beta_image, "simulated_area": area_image, "dem_row": dem_row, "dem_col": dem_col},
        {**geo.attrs, **attrs},
    )
    return ground, image


def _grid_attrs(cells, radar):
    return {
        "radar_azimuth_time0_s": cells.t0,
        "radar_azimuth_interval_s": cells.dt,
        "radar_slant_range0_m": cells.r0,
        "radar_range_spacing_m": cells.dr,
        "radar_lines": cells.lines,
        "radar_samples": cells.samples,
        "radar_reference_area_m2": cells.reference_area,
        "gamma0_flat_undefined": f"NaN where the simulated area is below {radar.flat_fraction:g} of cot(incidence)",
    }


_RADAR_TEXT = {
    "beta0": ("1", "radar brightness beta0, linear"),
    "simulated_area": ("1", "sum of gamma areas in the cell over its beta area"),
    "dem_row": ("1", "mean DEM row index of the nodes in the cell"),
    "dem_col": ("1", "mean DEM column index of the nodes in the cell"),
}


def _radar_dataset(cells, images, attrs):
    import xarray as xr

    dims = ("line", "sample")
    coords = {
        "line": ("line", np.arange(cells.lines, dtype=np.float64), {"units": "1", "long_name": "radar line"}),
        "sample": ("sample", np.arange(cells.samples, dtype=np.float64), {"units": "1", "long_name": "radar sample"}),
        "azimuth_time": ("line", cells.t0 + cells.dt * np.arange(cells.lines), {"units": "s"}),
        "slant_range": ("sample", cells.r0 + cells.dr * np.arange(cells.samples), {"units": "m"}),
    }
    data = {
        name: (dims, values, {"units": _RADAR_TEXT[name][0], "long_name": _RADAR_TEXT[name][1]})
        for name, values in images.items()
    }
    attrs = {k: v for k, v in attrs.items() if k != "crs"}
    attrs["geometry"] = "radar"
    return xr.Dataset(data, coords=coords, attrs=attrs)


def geocode(image, ground):
    """A radar-geometry image (lines, samples) sampled bilinearly onto the DEM's grid at each node's
    fractional radar cell (``ground.radar_line``, ``ground.radar_sample`` from :func:`orbit_image`);
    NaN outside the image. Returns a DataArray on the DEM's grid."""
    from .._shared import _core

    values = np.ascontiguousarray(getattr(image, "values", image), dtype=np.float64)
    out = _core.sar_sample_radar(
        values,
        np.ascontiguousarray(ground.radar_line.values),
        np.ascontiguousarray(ground.radar_sample.values),
    )
    return ground.radar_line.copy(data=out).assign_attrs(long_name="geocoded radar image", units="1")


def scene_orbit(dem, orbit, sensor=None, place=None):
    """The :class:`~anisoterrain.sar.orbit.Orbit` of a command: ``orbit`` itself, the state vectors of a file
    (:func:`~anisoterrain.sar.orbit.read_orbit`), or ``"circular"``: the circular orbit of ``sensor`` (a
    :class:`~anisoterrain.sar.Sensor`) over the DEM's middle node at its mean height."""
    from ..grid import as_grid
    from .orbit import Orbit, circular_orbit, read_orbit

    if isinstance(orbit, Orbit):
        return orbit
    if str(orbit).lower() != "circular":
        return read_orbit(orbit)
    grid = as_grid(dem)
    rows, cols = grid.shape
    middle = geodetic_nodes(grid[rows // 2 : rows // 2 + 1, cols // 2 : cols // 2 + 1], place)
    centre = (float(middle.lon[0, 0]), float(middle.lat[0, 0]), float(np.nanmean(grid.heights)))
    return circular_orbit(centre, sensor)
