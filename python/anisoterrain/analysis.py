r"""The directional fractal exponent of a terrain and its anisotropy index (Xia et al. 2009).

For a direction theta the estimator of eq 6-9 fits

.. math::

    \log E|f(x + d) - f(x)| = H \log |d| + \log C, \qquad d = \ell\,(\cos\theta, \sin\theta)

over a set of lags ``ell``: the slope is the Hurst exponent ``H(theta)``, the intercept gives
``C`` and the increment deviation ``sigma = C sqrt(2 pi) / 2`` (eq 7: for Gaussian increments
``E|df| = 2 sigma / sqrt(2 pi)`` at unit lag), and the fractal dimension is ``D = 3 - H``
(eq 9). The mean absolute increment at each lag is taken over every pair of points of the DEM
that are both present (the sums run in the Rust core, see
``crates/anisoterrain-core/src/estimate.rs``). :func:`anisotropy_index` is eq 18,
``V = (max H - min H) / mean H``, and :func:`is_anisotropic` the paper's verdict ``V > T``.

Directions, lags and units
--------------------------
Azimuths are degrees counter-clockwise from the world's +x axis toward its +y axis, in the
world coordinates of the DEM (for a DataArray, its ``x`` and ``y`` coordinates; for a bare
array, x = column and y = row, as :func:`anisoterrain.generate` lays them out). A north-up
raster whose y coordinate decreases with the row is therefore measured correctly: 90 degrees is
north, whatever the row order. Lag lengths are in the DEM's horizontal unit: meters when a pixel
size is known (DataArray coordinates, a georeferenced file, or ``pixel_size``), pixels for a
bare array without ``pixel_size``; ``lags`` given by the caller are in that same unit, and so
are the result's ``lags``, ``C`` and ``sigma``. A geographic DEM (coordinates in degrees) gets
its pixel sizes in meters at its central latitude (WGS84 radii of curvature).

``mode="lattice"`` (default) uses integer lag vectors only: for each azimuth the shortest
primitive vector ``v`` of the pixel lattice whose direction, in metric coordinates (so
non-square pixels are handled), is within ``angle_tolerance`` (1 degree) of the azimuth, and
integer multiples ``k v`` of it, each with its true length ``k |v|`` (NOTES.md 2.7). No value is
interpolated, but the smallest lag of an off-axis direction is ``|v|`` (5.83 pixels for 30
degrees), not 1 pixel. ``mode="interpolate"`` puts every lag exactly on the azimuth and reads
the far point by bilinear interpolation, which smooths the surface and biases H upward at
lags of a few pixels (docs/analysis.md has measured numbers). theta and theta + 180 degrees
are computed once for both: in lattice mode they are the same pairs, swapped, so the
statistic is identical; in interpolate mode the far point of -d would be interpolated from
other taps than that of +d, a statistically equivalent estimate, and theta's is reported
for both.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np

from . import _core
from .io._raster import _spacing

__all__ = [
    "DirectionalHurst",
    "directional_hurst",
    "anisotropy_index",
    "is_anisotropic",
    "lattice_direction",
    "default_lags",
    "numpy_increment_sums",
    "dem_grid",
    "MODES",
    "DEFAULT_MAX_LAG_FRACTION",
    "DEFAULT_LAGS_PER_OCTAVE",
    "DEFAULT_MIN_LONGEST_LAG",
    "DEFAULT_ANGLE_TOLERANCE",
]

MODES = ("lattice", "interpolate")

#: The longest default lag as a fraction of the DEM's smaller side (see :func:`default_lags`).
DEFAULT_MAX_LAG_FRACTION = 1 / 16
#: ... but at least this many pixels (at most half the side).
DEFAULT_MIN_LONGEST_LAG = 32
#: Default lags per doubling of the lag (log-spaced, ratio 2 ** (1 / 2)).
DEFAULT_LAGS_PER_OCTAVE = 2
#: Largest angle, in degrees, between an azimuth and the lattice vector used for it.
DEFAULT_ANGLE_TOLERANCE = 1.0
#: Fewest distinct lags a fit needs (a slope and its standard error).
MIN_LAGS = 3
# Lattice vectors searched: components up to this many pixels.
_SEARCH_RADIUS = 64

# WGS84 ellipsoid.
_WGS84_A = 6378137.0
_WGS84_F = 1 / 298.257223563


@dataclass(frozen=True, eq=False)
class DirectionalHurst:
    """What :func:`directional_hurst` measured, one entry per azimuth.

    Attributes
    ----------
    azimuth : ndarray (K,)
        Azimuths in degrees (world coordinates, counter-clockwise from +x).
    hurst : ndarray (K,)
        Fitted slope H (NaN where the DEM has no relief along that azimuth).
    C : ndarray (K,)
        exp(intercept): E|df| at unit lag (one meter, or one pixel), in height units.
    sigma : ndarray (K,)
        ``C * sqrt(2 pi) / 2`` (eq 7).
    D : ndarray (K,)
        Fractal dimension ``3 - H`` (eq 9).
    stderr : ndarray (K,)
        Standard error of the slope (ordinary least squares).
    r2 : ndarray (K,)
        Coefficient of determination of the fit.
    lags : tuple of K ndarrays
        Lag lengths of each fit, in ``units``.
    lag_vectors : tuple of K ndarrays (n_k, 2)
        The lags as pixel offsets (dx along columns, dy along rows): integers in lattice mode,
        real in interpolate mode. Their direction follows the azimuth (theta + 180 gets the
        negated vectors of theta, which give the same statistic).
    mean_abs : tuple of K ndarrays
        E|df| at each lag, in height units.
    pair_count : tuple of K ndarrays
        Number of pairs averaged at each lag.
    vector_azimuth : ndarray (K,)
        Azimuth of the lag vectors actually used (equal to ``azimuth`` in interpolate mode;
        within the angle tolerance of it in lattice mode).
    pixel_size : (float, float)
        Length of one column step and of one row step, in ``units``.
    transform : ndarray (2, 2)
        Pixel offset (dx, dy) to world vector: ``world = transform @ (dx, dy)``.
    mode : str
        "lattice" or "interpolate".
    units : str
        "m" or "pixel": the unit of ``lags``, ``pixel_size``, ``C``'s unit lag.
    """

    azimuth: np.ndarray
    hurst: np.ndarray
    C: np.ndarray
    sigma: np.ndarray
    D: np.ndarray
    stderr: np.ndarray
    r2: np.ndarray
    lags: tuple
    lag_vectors: tuple
    mean_abs: tuple
    pair_count: tuple
    vector_azimuth: np.ndarray
    pixel_size: tuple
    transform: np.ndarray
    mode: str
    units: str

    @property
    def V(self) -> float:
        """The anisotropy index of eq 18 over the azimuths measured."""
        return anisotropy_index(self.hurst)

    @property
    def lag_window(self) -> tuple[float, float]:
        """(shortest, longest) lag over all azimuths, in ``units``: report it with H (NOTES.md 2.4)."""
        return float(min(l.min() for l in self.lags)), float(max(l.max() for l in self.lags))

    def world_lag_vectors(self) -> tuple:
        """The lag vectors in world coordinates (x, y), in ``units``: what a model defined in
        the world frame takes, e.g. ``model.predicted_hurst(r.azimuth, r.world_lag_vectors(),
        reference_length=L)`` with L in ``units``."""
        return tuple(v @ self.transform.T for v in self.lag_vectors)

    def to_dict(self) -> dict:
        """Plain lists and floats for JSON (NaN becomes None)."""

        def plain(values):
            return [None if not math.isfinite(float(v)) else float(v) for v in np.ravel(values)]

        return {
            "azimuth_deg": plain(self.azimuth),
            "hurst": plain(self.hurst),
            "C": plain(self.C),
            "sigma": plain(self.sigma),
            "D": plain(self.D),
            "stderr": plain(self.stderr),
            "r2": plain(self.r2),
            "lags": [plain(l) for l in self.lags],
            "lag_vectors": [np.asarray(v).tolist() for v in self.lag_vectors],
            "mean_abs": [plain(m) for m in self.mean_abs],
            "pair_count": [[int(c) for c in n] for n in self.pair_count],
            "vector_azimuth_deg": plain(self.vector_azimuth),
            "pixel_size": plain(self.pixel_size),
            "units": self.units,
            "mode": self.mode,
            "lag_window": plain(self.lag_window),
            "V": plain([self.V])[0],
        }


def anisotropy_index(hurst, axis=-1):
    r"""Anisotropy index of eq 18 (Xia et al. 2009).

    .. math:: V = \frac{\max_\theta H(\theta) - \min_\theta H(\theta)}{\operatorname{mean}_\theta H(\theta)}

    Parameters
    ----------
    hurst : array_like
        H per direction; for a 2-D array (for example seeds x directions), V is computed along
        ``axis``. A NaN gives NaN.
    axis : int
        The axis of the directions.

    Returns
    -------
    float or ndarray

    Examples
    --------
    >>> anisotropy_index([0.3, 0.45, 0.6, 0.45])
    0.6666666666666666
    """
    h = np.asarray(hurst, dtype=float)
    if h.ndim == 0 or h.shape[axis] == 0:
        raise ValueError(f"hurst must hold at least one direction, got shape {h.shape}")
    mean = h.mean(axis=axis)
    if np.any(mean == 0):
        raise ValueError("hurst has mean 0: the anisotropy index (max - min) / mean is undefined")
    v = np.ptp(h, axis=axis) / mean
    return float(v) if np.ndim(v) == 0 else v


def is_anisotropic(V, threshold=0.5):
    """The paper's verdict (section 4): anisotropic when ``V > threshold`` (T = 0.5).

    >>> is_anisotropic(0.774), is_anisotropic(0.254)
    (True, False)
    """
    t = float(threshold)
    if not (math.isfinite(t) and t >= 0):
        raise ValueError(f"threshold must be a finite number >= 0, got {threshold!r}")
    result = np.asarray(V, dtype=float) > t
    return bool(result) if result.ndim == 0 else result


def _check_positive_pair(name, value):
    """A positive number or a pair of them -> (x, y) floats."""
    try:
        pair = np.asarray(value, dtype=float).ravel()
    except (TypeError, ValueError):
        pair = np.array([])
    if pair.size == 1:
        pair = np.repeat(pair, 2)
    if pair.size != 2 or np.ndim(value) > 1 or not np.all(np.isfinite(pair) & (pair > 0)):
        raise ValueError(f"{name} must be a number > 0 or a pair (x, y) of them, got {value!r}")
    return float(pair[0]), float(pair[1])


def meters_per_degree(latitude):
    r"""Meters per degree of longitude and of latitude at ``latitude`` on the WGS84 ellipsoid.

    With :math:`e^2 = f (2 - f)`, :math:`W = \sqrt{1 - e^2 \sin^2\varphi}`: the prime-vertical
    radius :math:`N = a / W` and the meridian radius :math:`M = a (1 - e^2) / W^3`, so one degree
    spans :math:`N \cos\varphi \cdot \pi/180` east and :math:`M \pi / 180` north.

    >>> [round(v, 1) for v in meters_per_degree(0.0)]
    [111319.5, 110574.3]
    """
    phi = math.radians(float(latitude))
    if not abs(float(latitude)) <= 90:
        raise ValueError(f"latitude must be in [-90, 90] degrees, got {latitude!r}")
    e2 = _WGS84_F * (2 - _WGS84_F)
    w = math.sqrt(1 - e2 * math.sin(phi) ** 2)
    n, m = _WGS84_A / w, _WGS84_A * (1 - e2) / w**3
    return n * math.cos(phi) * math.pi / 180, m * math.pi / 180


def _is_geographic(da, xname, yname):
    names = {str(xname).lower(), str(yname).lower()}
    if names & {"lat", "lon", "latitude", "longitude"}:
        return True
    units = " ".join(str(da[n].attrs.get("units", "")).lower() for n in (xname, yname) if n in da.coords)
    if "degree" in units:
        return True
    crs = da.attrs.get("crs")
    if crs:
        try:
            from rasterio.crs import CRS

            return bool(CRS.from_user_input(crs).is_geographic)
        except Exception:  # an unparsable CRS: units unknown, keep the coordinates as they are
            return False
    return False


def dem_grid(dem, pixel_size=None):
    """The heights and geometry of any DEM input: (values, transform, units).

    Parameters
    ----------
    dem : ndarray, numpy.ma.MaskedArray, xarray.DataArray, str or PathLike
        A 2-D grid of heights (rows, cols); a file is read with
        :func:`anisoterrain.io.read_dem` (GeoTIFF with nodata, .npy, 16-bit PNG with its JSON
        sidecar, ...). Masked, nodata and non-finite values are missing.
    pixel_size : float or (float, float), optional
        Pixel size (x, y) in meters. For a bare array it sets the unit to meters (default: one
        pixel, unit "pixel"); for a DataArray it replaces the magnitudes of the coordinate
        spacings and keeps their signs.

    Returns
    -------
    values : ndarray (rows, cols), float32 or float64, C-contiguous, NaN where missing
    transform : ndarray (2, 2)
        World vector of a pixel offset (dx, dy): ``transform @ (dx, dy)``.
    units : str
        "m" or "pixel".
    """
    if isinstance(dem, (str, os.PathLike)):
        from .io import read_dem

        try:
            dem = read_dem(dem)
        except (OSError, RuntimeError) as err:  # rasterio's read errors are OSError subclasses
            if isinstance(err, FileNotFoundError):
                raise
            raise ValueError(f"cannot read the DEM {os.fspath(dem)}: {err}") from None
    sizes = None if pixel_size is None else _check_positive_pair("pixel_size", pixel_size)
    step = np.array([1.0, 1.0])
    units = "pixel"
    try:
        import xarray as xr
    except ImportError:  # pragma: no cover - xarray is a dependency
        xr = None
    if xr is not None and isinstance(dem, xr.DataArray):
        if dem.ndim != 2:
            raise ValueError(f"dem must be 2-D (rows, cols), got dims {dem.dims}")
        yname, xname = dem.dims
        steps = [_spacing(dem[n].values, n) if n in dem.coords else None for n in (xname, yname)]
        if all(s is not None for s in steps):
            step = np.array(steps, dtype=float)
            units = "m"
            if _is_geographic(dem, xname, yname):
                if str(xname).lower().startswith("lat") or str(yname).lower().startswith("lon"):
                    raise ValueError(f"a geographic dem must have dims (latitude, longitude), got {dem.dims}")
                # The central latitude: the mean of the first and last row's (the grid is regular).
                east, north = meters_per_degree(float(np.mean(dem[yname].values[[0, -1]])))
                step = step * np.array([east, north])
        elif "pixel_size" in dem.attrs:
            step = np.array(_check_positive_pair("dem.attrs['pixel_size']", dem.attrs["pixel_size"]))
            units = "m"
        values = dem.values
    else:
        if np.ma.isMaskedArray(dem):
            dem = np.ma.filled(np.ma.asarray(dem, dtype=np.float64), np.nan)
        values = np.asarray(dem)
    if values.ndim != 2:
        raise ValueError(f"dem must be a 2-D array (rows, cols), got shape {values.shape}")
    if sizes is not None:
        step = np.copysign(sizes, step)
        units = "m"
    if values.dtype not in (np.float32, np.float64):
        if not (np.issubdtype(values.dtype, np.number) or values.dtype == bool):
            raise ValueError(f"dem must hold numbers, got dtype {values.dtype}")
        values = values.astype(np.float64)
    values = np.ascontiguousarray(values)
    if values.size == 0 or not np.isfinite(values).any():
        raise ValueError(f"dem has no finite height (shape {values.shape}, all missing)")
    return values, np.diag(step), units


def _angle_deg(vectors):
    return np.degrees(np.arctan2(vectors[..., 1], vectors[..., 0]))


def _wrap(angle, period):
    """Angle difference wrapped into [-period/2, period/2)."""
    return (np.asarray(angle) + period / 2) % period - period / 2


def _lattice_candidates(radius=_SEARCH_RADIUS):
    """Primitive integer vectors (dx, dy) with |dx|, |dy| <= radius, one per +-pair."""
    r = np.arange(-radius, radius + 1)
    dx, dy = (a.ravel() for a in np.meshgrid(r, r))
    upper = (dy > 0) | ((dy == 0) & (dx > 0))
    dx, dy = dx[upper], dy[upper]
    prime = np.gcd(dx, dy) == 1
    return np.stack([dx[prime], dy[prime]], axis=1)


_CANDIDATES = _lattice_candidates()


def lattice_direction(azimuth, transform=np.eye(2), tolerance=DEFAULT_ANGLE_TOLERANCE):
    """The primitive lattice vector used for ``azimuth`` in lattice mode.

    The shortest (in world length) primitive integer vector whose world direction is within
    ``tolerance`` degrees of ``azimuth`` (modulo 180), pointing within 90 degrees of it; when
    no vector within the search radius (64 pixels) qualifies, the one of smallest angular
    error.

    Parameters
    ----------
    azimuth : float
        Degrees, world coordinates.
    transform : ndarray (2, 2)
        Pixel offset to world vector (see :func:`dem_grid`).
    tolerance : float
        Largest angular error, degrees.

    Returns
    -------
    ndarray (2,) of int64
        (dx, dy) in pixels.

    Examples
    --------
    >>> [lattice_direction(a).tolist() for a in (0, 15, 30, 45, 90, 195)]
    [[1, 0], [4, 1], [5, 3], [1, 1], [0, 1], [-4, -1]]
    >>> lattice_direction(45, np.diag([2.0, 1.0])).tolist()  # 2 m x 1 m pixels
    [1, 2]
    """
    world = _CANDIDATES @ np.asarray(transform, dtype=float).T
    error = np.abs(_wrap(_angle_deg(world) - float(azimuth), 180.0))
    length = np.hypot(world[:, 0], world[:, 1])
    ok = error <= tolerance + 1e-9
    if ok.any():
        index = np.flatnonzero(ok)[np.lexsort((error[ok], length[ok]))[0]]
    else:
        index = int(np.argmin(error))
    vector = _CANDIDATES[index].astype(np.int64)
    if abs(_wrap(_angle_deg(world[index]) - float(azimuth), 360.0)) > 90:
        vector = -vector
    return vector


def default_lags(shape, pixel_size=(1.0, 1.0), *, fraction=DEFAULT_MAX_LAG_FRACTION,
                 per_octave=DEFAULT_LAGS_PER_OCTAVE, floor=DEFAULT_MIN_LONGEST_LAG):
    """The default lag lengths: log-spaced from one pixel to 1/16 of the DEM's smaller side.

    From ``p = min(pixel_size)`` to ``max(fraction * side, floor * p)``, but at most half the
    side (``side = min(cols * px, rows * py)``), ``per_octave`` lags per doubling. On exact
    fBm (docs/analysis.md) the spread of H from field to field and from direction to
    direction grows with the longest lag (longer lags average fewer, more correlated pairs),
    while its bias stays below 0.01: 1/16 keeps the spread near its floor and still spans
    1.8 decades on a 1025-point DEM. The floor of 32 pixels gives every one of the 24 paper
    azimuths at least 4 distinct lattice lags (30 degrees steps by 5.83 pixels).

    >>> default_lags((1025, 1025)).round(2).tolist()[:5], float(default_lags((1025, 1025))[-1])
    ([1.0, 1.41, 2.0, 2.83, 4.0], 64.0625)
    >>> float(default_lags((257, 257))[-1]), float(default_lags((33, 40))[-1])
    (32.0, 16.5)
    """
    rows, cols = shape
    px, py = (abs(float(p)) for p in pixel_size)
    shortest = min(px, py)
    side = min(cols * px, rows * py)
    longest = min(max(fraction * side, floor * shortest), side / 2)
    if longest <= shortest:
        return np.array([shortest])
    count = int(math.floor(per_octave * math.log2(longest / shortest) + 1e-9)) + 1
    lags = shortest * 2.0 ** (np.arange(count) / per_octave)
    return lags if lags[-1] >= longest * (1 - 1e-9) else np.append(lags, longest)


def _azimuths(directions):
    if np.ndim(directions) == 0:
        try:
            n = int(directions)
        except (TypeError, ValueError):
            n = 0
        if n != directions or n < 1:
            raise ValueError(f"directions must be an integer >= 1 or a sequence of azimuths in degrees, got {directions!r}")
        return np.arange(n) * (360.0 / n)
    az = np.asarray(directions, dtype=float).ravel()
    if az.size == 0 or not np.all(np.isfinite(az)):
        raise ValueError(f"directions must hold at least one finite azimuth, got {directions!r}")
    return az


def _check_lags(lags, units):
    arr = np.asarray(lags, dtype=float).ravel()
    if arr.size == 0 or not np.all(np.isfinite(arr) & (arr > 0)):
        raise ValueError(f"lags must be lengths > 0 (in {units}), got {lags!r}")
    return np.unique(arr)


def _fit(lengths, means):
    """OLS of log(means) on log(lengths): (slope, intercept, stderr, r2)."""
    x, y = np.log(lengths), np.log(means)
    xm, ym = x - x.mean(), y - y.mean()
    sxx = float(xm @ xm)
    slope = float(xm @ ym) / sxx
    intercept = float(y.mean() - slope * x.mean())
    resid = ym - slope * xm
    sse, sst = float(resid @ resid), float(ym @ ym)
    stderr = math.sqrt(sse / (len(x) - 2) / sxx)
    r2 = 1.0 - sse / sst if sst > 0 else float("nan")
    return slope, intercept, stderr, r2


def numpy_increment_sums(values, lags):
    """Plain NumPy version of the kernel: per integer lag (dx, dy), the sum of
    ``|f(r + dy, c + dx) - f(r, c)|`` over the pairs where both are finite, and their count.

    The reference the Rust kernel (``_core.increment_sums``) is checked and benchmarked against.
    """
    f = np.asarray(values, dtype=np.float64)
    rows, cols = f.shape
    sums, counts = [], []
    for dx, dy in np.asarray(lags, dtype=np.int64):
        r0, r1 = max(0, -dy), rows - max(0, dy)
        c0, c1 = max(0, -dx), cols - max(0, dx)
        a, b = f[r0:r1, c0:c1], f[r0 + dy : r1 + dy, c0 + dx : c1 + dx]
        ok = np.isfinite(a) & np.isfinite(b)
        d = np.abs(b[ok] - a[ok])
        sums.append(float(d.sum()))
        counts.append(int(np.count_nonzero(ok)))
    return np.array(sums), np.array(counts, dtype=np.uint64)


def _plan_lattice(half, transform, lags, shape, tolerance):
    """Per distinct direction: (integer vectors (n, 2), lengths (n,))."""
    rows, cols = shape
    plans = []
    for theta in half:
        v = lattice_direction(theta, transform, tolerance)
        unit = float(np.hypot(*(transform @ v)))
        k = np.unique(np.maximum(1, np.rint(lags / unit)).astype(np.int64))
        vectors = k[:, None] * v[None, :]
        fits = (np.abs(vectors[:, 0]) < cols) & (np.abs(vectors[:, 1]) < rows)
        plans.append((vectors[fits], k[fits] * unit, k[~fits] * unit))
    return plans


def _plan_interpolate(half, transform, lags, shape):
    rows, cols = shape
    inverse = np.linalg.inv(transform)
    plans = []
    for theta in half:
        rad = math.radians(theta)
        direction = inverse @ np.array([math.cos(rad), math.sin(rad)])
        vectors = lags[:, None] * direction[None, :]
        fits = (np.ceil(np.abs(vectors[:, 0]) - 1e-9) < cols) & (np.ceil(np.abs(vectors[:, 1]) - 1e-9) < rows)
        plans.append((vectors[fits], lags[fits], lags[~fits]))
    return plans


def directional_hurst(
    dem,
    *,
    directions=24,
    lags=None,
    pixel_size=None,
    mode="lattice",
    angle_tolerance=DEFAULT_ANGLE_TOLERANCE,
    threads=None,
):
    r"""Hurst exponent H(theta) in each direction by the eq 6-9 estimator (Xia et al. 2009).

    For each azimuth the mean absolute increment ``E|f(x + d) - f(x)|`` is computed over
    every pair of present points at each lag ``d`` along it, and a least-squares line of its
    log against ``log |d|`` gives H (slope) and log C (intercept); ``sigma = C sqrt(2 pi) / 2``
    (eq 7), ``D = 3 - H`` (eq 9).

    Parameters
    ----------
    dem : ndarray, xarray.DataArray, str or PathLike
        The heights (rows, cols); see :func:`dem_grid` for what each input gives. NaN, masked
        and nodata points are left out of every pair they belong to.
    directions : int or sequence of float
        The number of azimuths ``k * 360 / directions`` (the paper: 24), or the azimuths
        themselves in degrees.
    lags : sequence of float, optional
        Lag lengths in the DEM's unit (meters when a pixel size is known, else pixels); the
        default is :func:`default_lags`. In lattice mode each is rounded to the nearest
        multiple of the direction's lattice vector (at least one), so a direction may get fewer
        distinct lags than given; at least 3 are needed.
    pixel_size : float or (float, float), optional
        Pixel size in meters (see :func:`dem_grid`).
    mode : {"lattice", "interpolate"}
        Integer lag vectors near each azimuth, or lags exactly on it by bilinear interpolation
        (see the module docstring and docs/analysis.md).
    angle_tolerance : float
        Lattice mode: largest angle in degrees between an azimuth and its lattice vector.
        With 1 degree the vectors' own azimuths change the predicted H of the paper's CFBS
        models by at most 0.005 at the 24 paper azimuths (tests/test_analysis.py), while the
        vectors stay short (at most 5.83 pixels on square pixels; 0.5 degrees would need
        (11, 3), 11.4 pixels, for 15 degrees).
    threads : int, optional
        Worker threads of the kernel (all cores by default); never changes the result.

    Returns
    -------
    DirectionalHurst

    Raises
    ------
    ValueError
        A DEM that is not 2-D, has no finite height, or is too small for the lags (fewer than
        3 distinct lags fit along some azimuth, or a lag has no valid pair); lags that are not
        positive or do not fit in the DEM; an unknown mode.

    Examples
    --------
    >>> import anisoterrain as at
    >>> dem = at.generate(at.FBS(0.5), 257, seed=3, method="stein")
    >>> r = directional_hurst(dem, directions=8)
    >>> r.azimuth.tolist()
    [0.0, 45.0, 90.0, 135.0, 180.0, 225.0, 270.0, 315.0]
    >>> bool(abs(r.hurst.mean() - 0.5) < 0.05), r.units
    (True, 'm')
    """
    if mode not in MODES:
        raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
    tol = float(angle_tolerance)
    if not (math.isfinite(tol) and 0 < tol < 90):
        raise ValueError(f"angle_tolerance must be in (0, 90) degrees, got {angle_tolerance!r}")
    values, transform, units = dem_grid(dem, pixel_size)
    shape = values.shape
    azimuth = _azimuths(directions)
    sizes = (float(np.hypot(*transform[:, 0])), float(np.hypot(*transform[:, 1])))
    if lags is None:
        lengths = default_lags(shape, sizes)
        given = False
    else:
        lengths = _check_lags(lags, units)
        given = True
    # theta and theta + 180 share the statistic (exactly in lattice mode, statistically in
    # interpolate mode): one plan per direction modulo 180.
    half_keys = np.round(np.mod(azimuth, 180.0), 9) % 180.0
    half, inverse = np.unique(half_keys, return_inverse=True)
    if mode == "lattice":
        plans = _plan_lattice(half, transform, lengths, shape, tol)
    else:
        plans = _plan_interpolate(half, transform, lengths, shape)
    for theta, (vectors, lens, dropped) in zip(half, plans):
        if given and len(dropped):
            raise ValueError(
                f"lags {np.round(dropped, 3).tolist()} {units} do not fit in the {shape[0]} x {shape[1]} DEM along "
                f"azimuth {theta:g} deg (a lag must span fewer than {shape[1]} columns and {shape[0]} rows)"
            )
        if len(vectors) < MIN_LAGS:
            raise ValueError(
                f"dem of shape {shape} is too small for the lags: azimuth {theta:g} deg has {len(vectors)} distinct "
                f"lag(s) ({np.round(lens, 3).tolist()} {units}), the fit needs at least {MIN_LAGS}; use a larger "
                "DEM, longer lags or mode='interpolate'"
            )
    all_vectors = np.concatenate([p[0] for p in plans])
    if mode == "lattice":
        sums, counts = _core.increment_sums(values, all_vectors.astype(np.int64), threads=threads)
    else:
        sums, counts = _core.increment_sums(values, all_vectors.astype(np.float64), interpolate=True, threads=threads)
    splits = np.cumsum([len(p[0]) for p in plans])[:-1]
    per_sums, per_counts = np.split(sums, splits), np.split(counts, splits)
    fits = []
    for theta, (vectors, lens, _), s, n in zip(half, plans, per_sums, per_counts):
        if np.any(n == 0):
            bad = lens[n == 0]
            raise ValueError(
                f"no pair of present points at lag(s) {np.round(bad, 3).tolist()} {units} along azimuth {theta:g} deg: "
                "too many missing values for these lags"
            )
        mean = s / n
        if np.all(mean > 0):
            fits.append((_fit(lens, mean), mean))
        else:  # no relief along this direction: H is undefined
            fits.append(((math.nan, math.nan, math.nan, math.nan), mean))
    slope, intercept, stderr, r2 = (np.array([fits[i][0][j] for i in inverse]) for j in range(4))
    C = np.exp(intercept)
    flip = [abs(_wrap(a - half[i], 360.0)) > 90 for a, i in zip(azimuth, inverse)]
    lag_vectors = tuple(-plans[i][0] if f else plans[i][0].copy() for i, f in zip(inverse, flip))
    world = [v[0] @ transform.T if len(v) else np.array([np.nan, np.nan]) for v in lag_vectors]
    return DirectionalHurst(
        azimuth=azimuth,
        hurst=slope,
        C=C,
        sigma=C * math.sqrt(2 * math.pi) / 2,
        D=3.0 - slope,
        stderr=stderr,
        r2=r2,
        lags=tuple(plans[i][1].copy() for i in inverse),
        lag_vectors=lag_vectors,
        mean_abs=tuple(fits[i][1].copy() for i in inverse),
        pair_count=tuple(per_counts[i].copy() for i in inverse),
        vector_azimuth=np.mod(np.array([_angle_deg(w) for w in world]), 360.0),
        pixel_size=sizes,
        transform=transform,
        mode=mode,
        units=units,
    )

from .hurst_function import hurst_function  # noqa: E402,F401 (beta(theta) by sector periodograms)
