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

``mode="lattice"`` (default) uses integer lag vectors only and one physical lag window for every
direction: target lengths log-spaced four per octave (the default: one pixel to 1/16 of the
smaller side, at least 32 pixels); for each azimuth and target, the integer vector nearest in
direction among those whose metric length is within a factor 2 ** (1/8) of the target (so
non-square pixels are handled); a target is kept only if every azimuth has such a vector
within ``max(angle_tolerance, degrees(p / length))`` of its direction (``p`` the smaller pixel
size: the lattice cannot resolve a direction finer than about 1/length radians,
docs/theory.md#estimator-lattice-geometry). Every direction is then fitted over the same
lengths, with the same number of lags; the short lags of an off-axis direction use the nearest
lattice direction, which the result records (``lag_vectors``, ``vector_azimuth`` of the first
lag): a model's prediction from the vectors stays exact. A direction the lattice resolves (within
``angle_tolerance`` of a short primitive vector: the axes, the diagonals) uses its own multiples
wherever the nearest vector would be off it (:func:`anisoterrain.analysis.lattice.on_direction`).
``mode="primitive"`` is the earlier
estimator: integer multiples ``k v`` of the shortest primitive vector within ``angle_tolerance``
of the azimuth, each with its true length; its off-axis directions start at ``|v|`` (5.83 pixels
for 30 degrees), not at one pixel, so directions see different scales. ``mode="interpolate"``
puts every lag exactly on the azimuth and reads the far point by bilinear interpolation, which
smooths the surface; the smoothing of a Gaussian fBm is divided out (:func:`smoothing_factor`) and
the default lags start at 3 pixels (docs/analysis.md has measured numbers). theta and theta + 180 degrees
are computed once for both: with integer lags they are the same pairs, swapped, so the
statistic is identical; in interpolate mode the far point of -d would be interpolated from
other taps than that of +d, a statistically equivalent estimate, and theta's is reported
for both.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from .._shared import _core
from .._shared.directions import axis_bearing, azimuth_to_bearing
from .._shared.errors import AnisoterrainError
from .._shared.geodesy import meters_per_degree
from .._shared.options import Bounds, Choice, Options, Real, Rule, refuse_unknown, take
from .._shared.typing import PixelSize
from .._shared.validate import check_choice, check_int, check_number
from ..grid import Grid, as_grid
from .lattice import (
    DEFAULT_ANGLE_TOLERANCE,
    Plan,
    angle_deg,
    lattice_direction,
    plan_interpolate,
    plan_lattice,
    plan_window,
    wrap,
)

__all__ = [
    "DEFAULT_ANGLE_TOLERANCE",
    "DEFAULT_LAGS_PER_OCTAVE",
    "DEFAULT_MAX_LAG_FRACTION",
    "DEFAULT_MIN_LONGEST_LAG",
    "DETRENDS",
    "MODES",
    "MOMENTS",
    "ORDERS",
    "WINDOW_LAGS_PER_OCTAVE",
    "DirectionalHurst",
    "DominantDirection",
    "EstimatorSpec",
    "anisotropy_index",
    "default_lags",
    "detrended",
    "directional_hurst",
    "dominant_direction",
    "is_anisotropic",
    "lattice_direction",
    "mean_abs_scale",
    "meters_per_degree",
    "numpy_increment_sums",
    "numpy_increment_sums2",
    "smoothest_azimuth",
    "smoothing_factor",
    "verdict",
]

MODES = ("lattice", "interpolate", "primitive")

#: The longest default lag as a fraction of the DEM's smaller side (see :func:`default_lags`).
DEFAULT_MAX_LAG_FRACTION = 1 / 16
#: ... but at least this many pixels (at most half the side).
DEFAULT_MIN_LONGEST_LAG = 32
#: Default lags per doubling of the lag (log-spaced, ratio 2 ** (1 / 2)) in interpolate and primitive modes.
DEFAULT_LAGS_PER_OCTAVE = 2
#: Target lengths per doubling in lattice mode (ratio 2 ** (1 / 4)); each direction's vector for a
#: target is within half a step of it (a factor 2 ** (1 / 8)).
WINDOW_LAGS_PER_OCTAVE = 4
#: The shortest default lag of interpolate mode, in pixels: at one or two pixels the far point is read
#: from taps as close as the lag itself, and the smoothing correction (:func:`smoothing_factor`, exact
#: for a Gaussian fBm) leaves up to 0.03 in H on resampled DEMs (docs/analysis.md).
INTERPOLATE_SHORTEST = 3.0
#: Fewest distinct lags a fit needs (a slope and its standard error).
MIN_LAGS = 3
#: Fewest pairs of present points a lag needs (fewer make its mean absolute increment noise).
MIN_PAIRS = 16
#: Most azimuths one call measures.
MAX_DIRECTIONS = 3600
DETRENDS = ("none", "plane", "quadratic")
ORDERS = (1, 2)
#: The moments q of the increments the estimator averages: 1 the madogram E|df|, 2 the variogram E[df^2].
MOMENTS = (1, 2)


@dataclass(frozen=True, eq=False)
class EstimatorSpec(Options):
    r"""How the eq 6-9 estimator measures the increments of a DEM (:func:`directional_hurst`).

    Parameters
    ----------
    lags : sequence of float, optional
        Lag lengths in the DEM's unit (meters when a pixel size is known, else pixels), each
        > 0, at least 3; the default is :func:`default_lags` (four per octave in lattice mode,
        two otherwise). In lattice mode they are target lengths: each direction gets the vector
        described in the module docstring, and a target that some direction cannot match is
        left out; in primitive mode each is rounded to the nearest multiple of the direction's
        primitive vector (at least one), so a direction may get fewer distinct lags than given.
        Checked against the DEM's unit when measured.
    mode : {"lattice", "interpolate", "primitive"}
        Integer lag vectors near each azimuth with one lag window for all, lags exactly on it by
        bilinear interpolation, or multiples of one primitive vector per azimuth (see the module
        docstring and docs/analysis.md).
    angle_tolerance : float
        Degrees in (0, 90). Lattice mode: the floor of the direction tolerance
        ``max(angle_tolerance, degrees(p / length))``. Primitive mode: largest angle between an
        azimuth and its vector. With 1 degree the vectors' own azimuths change the predicted H
        of the paper's CFBS models by at most 0.005 at the 24 paper azimuths
        (tests/test_analysis.py), while the vectors stay short (at most 5.83 pixels on square
        pixels; 0.5 degrees would need (11, 3), 11.4 pixels, for 15 degrees).
    detrend : {"none", "plane", "quadratic"}
        Subtract the least-squares plane or quadratic surface of the present points first.
    order : {1, 2}
        1: increments f(x + d) - f(x); 2: second-order increments f(x + 2d) - 2 f(x + d) + f(x),
        blind to planes (for fBm their mean absolute value is ``sqrt(4 - 2 ** (2H))`` times the
        first-order one, so the slope is the same H; computed in NumPy, slower); integer lags
        only (not with "interpolate").
    moment : {1, 2}
        The moment q of the increments averaged at each lag: 2 (the default) the variogram
        :math:`2\gamma(d) = E[(f(x + d) - f(x))^2]`, 1 the madogram :math:`E|f(x + d) - f(x)|`.
        Either way the per-lag scale reported (``DirectionalHurst.mean_abs``) is a mean absolute
        increment: E|df| itself for q = 1, and for q = 2 its Gaussian equivalent

        .. math:: s(d) = \sqrt{2 E[(f(x + d) - f(x))^2] / \pi},

        which equals E|df| when the increments are Gaussian (E|X| = sigma sqrt(2 / pi)), so the
        slope of log s on log |d| is the variogram's H (half the slope of log 2 gamma) and C,
        sigma, the fit's and the bootstrap's models read it unchanged. On real DEMs, whose
        increments are heavier-tailed than Gaussian, the two slopes differ by more than the
        modes do (docs/analysis.md#the-moment-variogram-or-madogram); the variogram is what
        geostatistics and the like's targets use (Matheron 1963; Cressie 1993, section 2.2).

    Examples
    --------
    >>> EstimatorSpec(mode="primitive", order=2).order
    2
    >>> EstimatorSpec().moment, EstimatorSpec(moment=1).moment
    (2, 1)
    >>> EstimatorSpec(angle_tolerance=0)
    Traceback (most recent call last):
    ...
    anisoterrain.AnisoterrainError: angle_tolerance must be a finite number in (0, 90) degrees, got 0
    """

    lags: Any = None
    mode: str = "lattice"
    angle_tolerance: float = DEFAULT_ANGLE_TOLERANCE
    detrend: str = "none"
    order: int = 1
    moment: int = 2

    rules: ClassVar[Mapping[str, Rule]] = {
        "mode": Choice(MODES),
        "detrend": Choice(DETRENDS),
        "order": Choice(ORDERS),
        "moment": Choice(MOMENTS),
        "angle_tolerance": Real(Bounds(0.0, 90.0, lo_open=True, hi_open=True), " degrees"),
    }

    def _check_together(self):
        if self.order == 2 and self.mode == "interpolate":
            raise AnisoterrainError("order 2 needs integer lags: use mode='lattice' or 'primitive' with order=2")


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
        The mean absolute increment at each lag, in height units: E|df| (``moment`` 1) or its
        Gaussian equivalent ``sqrt(2 E[df^2] / pi)`` (``moment`` 2, see :class:`EstimatorSpec`).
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
    order : int
        1 for increments f(x + d) - f(x), 2 for f(x + 2d) - 2 f(x + d) + f(x) (``mean_abs`` holds
        those; ``C`` is converted to the first-order E|df| at unit lag of an fBm with that H).
    detrend : str
        The trend removed before measuring ("none", "plane", "quadratic").
    moment : int
        The moment q of the increments averaged: 2 the variogram, 1 the madogram.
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
    pixel_size: PixelSize
    transform: np.ndarray
    mode: str
    units: str
    order: int = 1
    detrend: str = "none"
    moment: int = 2

    @property
    def V(self) -> float:
        """The anisotropy index of eq 18 over the azimuths measured."""
        return anisotropy_index(self.hurst)

    @property
    def lag_window(self) -> tuple[float, float]:
        """(shortest, longest) lag over all azimuths, in ``units``: report it with H
        (docs/theory.md#finite-scale-anisotropy)."""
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
            "order": self.order,
            "detrend": self.detrend,
            "moment": self.moment,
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
        raise AnisoterrainError(f"hurst must hold at least one direction, got shape {h.shape}")
    mean = h.mean(axis=axis)
    if np.any(mean == 0):
        raise AnisoterrainError("hurst has mean 0: the anisotropy index (max - min) / mean is undefined")
    v = np.ptp(h, axis=axis) / mean
    return float(v) if np.ndim(v) == 0 else v


def is_anisotropic(V, threshold=0.5):
    """The paper's verdict (section 4): anisotropic when ``V > threshold`` (T = 0.5).

    >>> is_anisotropic(0.774), is_anisotropic(0.254)
    (True, False)
    """
    t = check_number("threshold", threshold, 0.0)
    result = np.asarray(V, dtype=float) > t
    return bool(result) if result.ndim == 0 else result


def default_lags(
    shape,
    pixel_size=(1.0, 1.0),
    *,
    fraction=DEFAULT_MAX_LAG_FRACTION,
    per_octave=DEFAULT_LAGS_PER_OCTAVE,
    floor=DEFAULT_MIN_LONGEST_LAG,
):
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
    """``directions`` as azimuths in degrees: ``k * 360 / n`` for a count n, else the values."""
    if np.ndim(directions) == 0:
        try:
            n = check_int("directions", directions, minimum=1, maximum=MAX_DIRECTIONS)
        except ValueError:
            raise AnisoterrainError(
                f"directions must be an integer from 1 to {MAX_DIRECTIONS} or a sequence of azimuths in degrees, "
                f"got {directions!r}"
            ) from None
        return np.arange(n) * (360.0 / n)
    az = np.asarray(directions, dtype=float).ravel()
    if az.size == 0 or not np.all(np.isfinite(az)):
        raise AnisoterrainError(f"directions must hold at least one finite azimuth, got {directions!r}")
    if az.size > MAX_DIRECTIONS:
        raise AnisoterrainError(f"directions must hold at most {MAX_DIRECTIONS} azimuths, got {az.size}")
    return az


def _check_lags(lags, units):
    arr = np.asarray(lags, dtype=float).ravel()
    if arr.size == 0 or not np.all(np.isfinite(arr) & (arr > 0)):
        raise AnisoterrainError(f"lags must be lengths > 0 (in {units}), got {lags!r}")
    return np.unique(arr)


def _fit(lengths, means):
    """Ordinary least squares of log(means) on log(lengths): (slope, intercept, stderr of the
    slope, r2); r2 is NaN when the means do not vary."""
    x, y = np.log(np.asarray(lengths, dtype=float)), np.log(np.asarray(means, dtype=float))
    n = x.size
    xm, ym = x - x.mean(), y - y.mean()
    sxx, syy = float(xm @ xm), float(ym @ ym)
    slope = float(xm @ ym) / sxx
    intercept = float(y.mean() - slope * x.mean())
    residual = max(syy - slope * slope * sxx, 0.0)
    stderr = math.sqrt(residual / (n - 2) / sxx) if n > 2 else math.nan
    r2 = 1.0 - residual / syy if np.ptp(y) > 0 else math.nan
    return slope, intercept, stderr, float(r2)


#: Rounds of the bilinear-smoothing correction of interpolate mode (:func:`smoothing_factor`).
SMOOTHING_ROUNDS = 4


def smoothing_factor(vectors, transform, hurst):
    r"""How much bilinear interpolation shrinks the mean absolute increment of an fBm, per lag.

    The far point of a real lag ``d`` is read as :math:`\tilde f = \sum_k w_k f(p_k)` from its
    lattice taps ``p_k`` (weights ``w_k``, summing to one). For an isotropic fBm of exponent H,
    whose variogram is :math:`E[f(x + h) - f(x)]^2 \propto |h|^{2H}`,

    .. math::

        E[\tilde f - f(0)]^2 \propto \sum_{j,k} w_j w_k \tfrac12
        \left(|p_j|^{2H} + |p_k|^{2H} - |p_j - p_k|^{2H}\right),

    and for Gaussian increments the mean absolute value scales with the standard deviation, so
    the factor is :math:`\rho(d) = \sqrt{E[\tilde f - f(0)]^2} / |d|^H` (1 for a lattice lag,
    below 1 between lattice points, most at short lags). Interpolate mode divides its means by
    ``rho`` at the H of the direction's own fit and refits, :data:`SMOOTHING_ROUNDS` times.

    Parameters
    ----------
    vectors : ndarray (n, 2)
        Real pixel offsets (dx, dy).
    transform : ndarray (2, 2)
        Pixel offset to world vector.
    hurst : float
        The exponent H, in (0, 1].

    Returns
    -------
    ndarray (n,)

    Examples
    --------
    >>> smoothing_factor(np.array([[2.0, 0.0], [0.5, 0.0]]), np.eye(2), 0.5).round(4).tolist()
    [1.0, 0.7071]
    """
    v = np.asarray(vectors, dtype=float)
    base = np.floor(v)
    frac = v - base
    corners = np.array([[0, 0], [1, 0], [0, 1], [1, 1]], dtype=float)
    taps = base[:, None, :] + corners[None, :, :]  # (n, 4, 2)
    wx = np.where(corners[None, :, 0] == 1, frac[:, None, 0], 1 - frac[:, None, 0])
    wy = np.where(corners[None, :, 1] == 1, frac[:, None, 1], 1 - frac[:, None, 1])
    w = wx * wy
    world = taps @ np.asarray(transform, dtype=float).T
    two_h = 2.0 * float(hurst)
    radial = np.hypot(world[..., 0], world[..., 1]) ** two_h
    between = np.hypot(*(world[:, :, None, :] - world[:, None, :, :]).transpose(3, 0, 1, 2)) ** two_h
    cov = 0.5 * (radial[:, :, None] + radial[:, None, :] - between)
    variance = np.einsum("nj,nk,njk->n", w, w, cov)
    length = np.hypot(*(v @ np.asarray(transform, dtype=float).T).T)
    return np.sqrt(np.maximum(variance, 0.0)) / length ** float(hurst)


def numpy_increment_sums(values, lags, moment=1):
    """Plain NumPy version of the kernel: per integer lag (dx, dy), the sum of
    ``|f(r + dy, c + dx) - f(r, c)| ** moment`` (``moment`` 1 or 2) over the pairs where both
    are finite, and their count.

    The reference the Rust kernel (``_core.increment_sums``) is checked and benchmarked against.
    """
    q = check_choice("moment", moment, MOMENTS)
    f = np.asarray(values, dtype=np.float64)
    rows, cols = f.shape
    sums, counts = [], []
    for dx, dy in np.asarray(lags, dtype=np.int64):
        r0, r1 = max(0, -dy), rows - max(0, dy)
        c0, c1 = max(0, -dx), cols - max(0, dx)
        a, b = f[r0:r1, c0:c1], f[r0 + dy : r1 + dy, c0 + dx : c1 + dx]
        ok = np.isfinite(a) & np.isfinite(b)
        d = np.abs(b[ok] - a[ok]) ** q
        sums.append(float(d.sum()))
        counts.append(int(np.count_nonzero(ok)))
    return np.array(sums), np.array(counts, dtype=np.uint64)


def numpy_increment_sums2(values, lags, moment=1):
    """Second-order increments: per integer lag d = (dx, dy), the sum of
    ``|f(r + 2 d) - 2 f(r + d) + f(r)| ** moment`` (``moment`` 1 or 2) over the triples where
    all three are finite, and their count. Blind to planes: a plane's second difference is zero."""
    q = check_choice("moment", moment, MOMENTS)
    f = np.asarray(values, dtype=np.float64)
    rows, cols = f.shape
    sums, counts = [], []
    for dx, dy in np.asarray(lags, dtype=np.int64):
        r0, r1 = max(0, -2 * dy), rows - max(0, 2 * dy)
        c0, c1 = max(0, -2 * dx), cols - max(0, 2 * dx)
        if r1 <= r0 or c1 <= c0:
            sums.append(0.0)
            counts.append(0)
            continue
        a = f[r0:r1, c0:c1]
        b = f[r0 + dy : r1 + dy, c0 + dx : c1 + dx]
        c = f[r0 + 2 * dy : r1 + 2 * dy, c0 + 2 * dx : c1 + 2 * dx]
        d = np.abs(c - 2.0 * b + a) ** q
        ok = np.isfinite(d)
        sums.append(float(d[ok].sum()))
        counts.append(int(np.count_nonzero(ok)))
    return np.array(sums), np.array(counts, dtype=np.uint64)


def detrended(grid: Grid, detrend: str) -> np.ndarray:
    """The heights minus their least-squares plane (``"plane"``) or quadratic surface
    (``"quadratic"``) in pixel coordinates, over the present points; ``"none"`` returns them as
    they are. float64."""
    check_choice("detrend", detrend, DETRENDS)
    heights = grid.heights
    if detrend == "none":
        return heights
    rows, cols = heights.shape
    r = (np.arange(rows) - (rows - 1) / 2) / max(rows, 1)
    c = (np.arange(cols) - (cols - 1) / 2) / max(cols, 1)
    cc, rr = np.meshgrid(c, r)
    terms = [np.ones_like(cc), cc, rr]
    if detrend == "quadratic":
        terms += [cc * cc, cc * rr, rr * rr]
    ok = np.isfinite(heights)
    design = np.stack([t[ok] for t in terms], axis=1)
    coef, *_ = np.linalg.lstsq(design, heights[ok].astype(np.float64), rcond=None)
    trend = sum(k * t for k, t in zip(coef, terms))
    residual = heights.astype(np.float64) - trend
    scale = float(np.max(np.abs(heights[ok]))) if ok.any() else 0.0
    if np.nanmax(np.abs(residual)) <= 1e-9 * max(scale, 1e-300):
        # The DEM is the trend itself, up to rounding: no relief is left.
        residual = np.where(ok, 0.0, np.nan)
    return residual


def _half_turn(azimuth):
    """The distinct directions modulo 180 degrees and, per azimuth, the index of its own.

    theta and theta + 180 share the statistic (exactly in lattice mode, statistically in
    interpolate mode): one plan per direction modulo 180."""
    keys = np.round(np.mod(azimuth, 180.0), 9) % 180.0
    return np.unique(keys, return_inverse=True)


def _plan(grid: Grid, half, lags, mode, tolerance, order=1, min_lags=MIN_LAGS) -> list[Plan]:
    """The lag vectors of every direction of ``half``, checked against the DEM's size.

    ``lags`` None takes :func:`default_lags` (which may be cut at the DEM's edge); lags given
    by the caller must all fit."""
    given = lags is not None
    rows, cols = grid.shape
    # A second-order increment spans 2 d: its vector must fit twice.
    shape = grid.shape if order == 1 else ((rows - 1) // 2 + 1, (cols - 1) // 2 + 1)
    if mode == "lattice":
        per_octave = WINDOW_LAGS_PER_OCTAVE
        lengths = (
            _check_lags(lags, grid.units) if given else default_lags(grid.shape, grid.pixel_size, per_octave=per_octave)
        )
        plans = plan_window(half, grid.transform, lengths, shape, tolerance, 0.5 / per_octave)
    else:
        lengths = _check_lags(lags, grid.units) if given else default_lags(grid.shape, grid.pixel_size)
        if mode == "interpolate" and not given:
            lengths = lengths[lengths >= INTERPOLATE_SHORTEST * min(grid.pixel_size) * (1 - 1e-9)]
        if mode == "primitive":
            plans = plan_lattice(half, grid.transform, lengths, shape, tolerance)
        else:
            plans = plan_interpolate(half, grid.transform, lengths, shape)
    span = "" if order == 1 else " (twice the lag, for second-order increments)"
    for theta, plan in zip(half, plans):
        if given and len(plan.dropped):
            raise AnisoterrainError(
                f"lags {np.round(plan.dropped, 3).tolist()} {grid.units} do not fit in the {rows} x {cols} DEM along "
                f"azimuth {theta:g} deg (a lag{span} must span fewer than {cols} columns and {rows} rows)"
            )
        if len(plan.vectors) < min_lags:
            raise AnisoterrainError(
                f"dem of shape {grid.shape} is too small for the lags: azimuth {theta:g} deg has {len(plan.vectors)} "
                f"distinct lag(s) ({np.round(plan.lengths, 3).tolist()} {grid.units}), the fit needs at least "
                f"{MIN_LAGS}; use a larger DEM, longer lags or mode='interpolate'"
            )
    return plans


def mean_abs_scale(sums, counts, moment):
    r"""The mean absolute increment of increment sums: ``sums / counts`` for ``moment`` 1 (sums of
    |df|), and for ``moment`` 2 (sums of df^2) its Gaussian equivalent

    .. math:: s = \sqrt{\frac{2}{\pi} \frac{\sum \Delta f^2}{N}},

    equal to E|df| for Gaussian increments (see :class:`EstimatorSpec`). NaN where ``counts`` is 0.

    >>> mean_abs_scale([6.0], [3], 1).tolist(), mean_abs_scale([np.pi], [2], 2).tolist()
    ([2.0], [1.0])
    """
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.asarray(sums, dtype=float) / np.asarray(counts, dtype=float)
    return mean if int(moment) == 1 else np.sqrt(2.0 / math.pi * mean)


def _increment_means(grid: Grid, heights, half, plans, mode, order, threads, moment):
    """Per direction: (the mean absolute increment at each lag, pair count at each lag), from the
    Rust kernel (or :func:`numpy_increment_sums2` for second-order increments), as
    :func:`mean_abs_scale` of the sums of ``|df| ** moment``."""
    vectors = np.concatenate([p.vectors for p in plans])
    if order == 2:
        sums, counts = numpy_increment_sums2(heights, vectors, moment)
    else:
        interpolate = mode == "interpolate"
        lags = vectors.astype(np.float64) if interpolate else vectors.astype(np.int64)
        sums, counts = _core.increment_sums(heights, lags, interpolate=interpolate, moment=int(moment), threads=threads)
    splits = np.cumsum([len(p.vectors) for p in plans])[:-1]
    result = []
    for theta, plan, s, n in zip(half, plans, np.split(sums, splits), np.split(counts, splits)):
        if np.any(n == 0):
            raise AnisoterrainError(
                f"no pair of present points at lag(s) {np.round(plan.lengths[n == 0], 3).tolist()} {grid.units} "
                f"along azimuth {theta:g} deg: too many missing values for these lags"
            )
        if np.any(n < MIN_PAIRS):
            raise AnisoterrainError(
                f"too few pairs of present points at lag(s) {np.round(plan.lengths[n < MIN_PAIRS], 3).tolist()} "
                f"{grid.units} along azimuth {theta:g} deg ({int(n.min())}; at least {MIN_PAIRS} needed): too many "
                f"missing values for these lags"
            )
        result.append((mean_abs_scale(s, n, moment), n))
    if np.all(sums[counts > 0] == 0):
        raise AnisoterrainError(
            "dem has no relief: every increment at every lag and azimuth is zero ("
            + (
                "a flat, constant or planar DEM: second-order increments do not see planes)"
                if order == 2
                else "a flat or constant DEM)"
            )
        )
    return result


def _fit_directions(plans, means, transform=None):
    """Per direction: (slope, intercept, stderr, r2), NaN where there is no relief along it.

    With ``transform`` (interpolate mode) each direction's means are divided by the bilinear
    smoothing factor at its fitted H and refitted (:func:`smoothing_factor`)."""
    fits = []
    for plan, (mean, _) in zip(plans, means):
        if not np.all(mean > 0):
            fits.append((math.nan,) * 4)
            continue
        fit = _fit(plan.lengths, mean)
        for _ in range(SMOOTHING_ROUNDS if transform is not None else 0):
            hurst = min(max(fit[0], 0.01), 1.0)
            fit = _fit(plan.lengths, mean / smoothing_factor(plan.vectors, transform, hurst))
        fits.append(fit)
    return fits


def _assemble(grid: Grid, azimuth, half, inverse, plans, means, fits, estimator: EstimatorSpec) -> DirectionalHurst:
    """Spread the per-direction results back to every azimuth (theta + 180 gets -v); ``estimator``
    says how they were measured (its mode, order, moment and detrending are recorded)."""
    order = estimator.order
    slope, intercept, stderr, r2 = (np.array([fits[i][j] for i in inverse]) for j in range(4))
    C = np.exp(intercept)
    if order == 2:
        # E|f(x + 2d) - 2 f(x + d) + f(x)| = sqrt(4 - 2 ** (2H)) E|f(x + d) - f(x)| for fBm.
        with np.errstate(invalid="ignore", divide="ignore"):
            C = np.where(slope < 1, C / np.sqrt(np.maximum(4.0 - 2.0 ** (2 * slope), 0.0)), np.nan)
    flip = [abs(wrap(a - half[i], 360.0)) > 90 for a, i in zip(azimuth, inverse)]
    lag_vectors = tuple(-plans[i].vectors if f else plans[i].vectors.copy() for i, f in zip(inverse, flip))
    transform = grid.transform
    world = [v[0] @ transform.T if len(v) else np.array([np.nan, np.nan]) for v in lag_vectors]
    return DirectionalHurst(
        azimuth=azimuth,
        hurst=slope,
        C=C,
        sigma=C * math.sqrt(2 * math.pi) / 2,
        D=3.0 - slope,
        stderr=stderr,
        r2=r2,
        lags=tuple(plans[i].lengths.copy() for i in inverse),
        lag_vectors=lag_vectors,
        mean_abs=tuple(means[i][0].copy() for i in inverse),
        pair_count=tuple(means[i][1].copy() for i in inverse),
        vector_azimuth=np.mod(np.array([angle_deg(w) for w in world]), 360.0),
        pixel_size=grid.pixel_size,
        transform=transform,
        mode=estimator.mode,
        units=grid.units,
        order=order,
        detrend=estimator.detrend,
        moment=estimator.moment,
    )


def directional_hurst(dem, *, directions=24, estimator=None, pixel_size=None, threads=None, **keywords):
    r"""Hurst exponent H(theta) in each direction by the eq 6-9 estimator (Xia et al. 2009).

    For each azimuth the mean absolute increment ``E|f(x + d) - f(x)|`` is computed over
    every pair of present points at each lag ``d`` along it, and a least-squares line of its
    log against ``log |d|`` gives H (slope) and log C (intercept); ``sigma = C sqrt(2 pi) / 2``
    (eq 7), ``D = 3 - H`` (eq 9).

    Parameters
    ----------
    dem : Grid, ndarray, xarray.DataArray, str or PathLike
        The heights (rows, cols), read by :func:`anisoterrain.grid.as_grid` (a Grid is used as
        it is). NaN, masked and nodata points are left out of every pair they belong to.
    directions : int or sequence of float
        The number of azimuths ``k * 360 / directions`` (the paper: 24), or the azimuths
        themselves in degrees.
    estimator : EstimatorSpec, optional
        The ``lags``, the ``mode`` of the lag vectors, the ``angle_tolerance``, the
        ``detrend`` and the increment ``order`` (:class:`EstimatorSpec`; by default lattice
        vectors over :func:`default_lags`, first-order increments, no detrending).
    pixel_size : float or (float, float), optional
        Pixel size ``(dx, dy)`` in meters (see :func:`anisoterrain.grid.as_grid`).
    threads : int, optional
        Worker threads of the kernel (all cores by default); never changes the result.
    **keywords
        The fields of ``estimator``, for a call without it (``directional_hurst(dem,
        mode="primitive", lags=[2, 4, 8])``, as in earlier releases); not together with it.

    Returns
    -------
    DirectionalHurst

    Raises
    ------
    ValueError
        A DEM that is not 2-D, has no finite height, or is too small for the lags (fewer than
        3 distinct lags fit along some azimuth, or a lag has fewer than 16 valid pairs); a DEM
        with no relief at all (every increment zero: flat or constant); lags that are not
        positive or do not fit in the DEM; an unknown mode, detrend or order; more than 3600
        directions.

    Examples
    --------
    >>> import anisoterrain as at
    >>> dem = at.generate(at.FBS(0.5), 257, seed=3, method="stein")
    >>> r = directional_hurst(dem, directions=8)
    >>> r.azimuth.tolist()
    [0.0, 45.0, 90.0, 135.0, 180.0, 225.0, 270.0, 315.0]
    >>> bool(abs(r.hurst.mean() - 0.5) < 0.05), r.units
    (True, 'm')
    >>> p = directional_hurst(dem, directions=8, estimator=EstimatorSpec(mode="primitive"))
    >>> p.mode, bool((p.hurst == directional_hurst(dem, directions=8, mode="primitive").hurst).all())
    ('primitive', True)
    """
    est = take(EstimatorSpec, estimator, keywords, name="estimator", function="directional_hurst")
    refuse_unknown("directional_hurst", keywords)
    grid = as_grid(dem, pixel_size=pixel_size)  # a Grid as it is
    azimuth = _azimuths(directions)
    half, inverse = _half_turn(azimuth)
    plans = _plan(grid, half, est.lags, est.mode, est.angle_tolerance, est.order)
    heights = detrended(grid, est.detrend)
    means = _increment_means(grid, heights, half, plans, est.mode, est.order, threads, est.moment)
    fits = _fit_directions(plans, means, grid.transform if est.mode == "interpolate" else None)
    return _assemble(grid, azimuth, half, inverse, plans, means, fits, est)


#: Below this mean H (over the directions) V = (max H - min H) / mean H divides by a number that
#: is mostly noise: white noise, a picture or a quantised surface, not a fractal terrain.
MIN_MEAN_HURST = 0.05


def verdict(V, threshold=0.5, hurst=None) -> str:
    """ "anisotropic" when ``V > threshold``, "isotropic" when not, "undetermined" when V is NaN
    (some direction has no H: no relief along it, or no fit) or negative, or when the mean of the
    directions' ``hurst`` (if given) is below :data:`MIN_MEAN_HURST`, where V is not meaningful.

    >>> verdict(0.774), verdict(0.254), verdict(float("nan")), verdict(7.8, hurst=[0.01, -0.007])
    ('anisotropic', 'isotropic', 'undetermined', 'undetermined')
    """
    if not math.isfinite(float(V)) or float(V) < 0:
        return "undetermined"
    if hurst is not None and not float(np.nanmean(np.asarray(hurst, dtype=float))) >= MIN_MEAN_HURST:
        return "undetermined"
    return "anisotropic" if is_anisotropic(V, threshold) else "isotropic"


@dataclass(frozen=True, eq=False)
class DominantDirection:
    """The orientation-free anisotropy of :func:`dominant_direction`.

    Attributes
    ----------
    azimuth : float
        Azimuth of the largest H, degrees in [0, 180) counter-clockwise from +x (world).
    bearing : float
        The same direction as a compass bearing in [0, 180), clockwise from north (y), for
        north-up data: ``(90 - azimuth) mod 180``.
    hurst_max, hurst_min : float
        The largest and smallest H over the search.
    azimuth_min : float
        Azimuth of the smallest H.
    V : float
        ``(max H - min H) / mean H`` over the searched azimuths: the anisotropy index whatever
        the terrain's orientation against a fixed set of azimuths.
    search : DirectionalHurst
        Every azimuth measured (the coarse grid and the refinements), sorted.
    ridge_azimuth : float
        Azimuth in [0, 180) of the smallest increments over the lag window: the direction along
        which the terrain is smoothest, the one its ridges and valleys run along
        (:func:`smoothest_azimuth`).
    ridge_bearing : float
        The same as a compass bearing in [0, 180), for north-up data.
    """

    azimuth: float
    bearing: float
    hurst_max: float
    hurst_min: float
    azimuth_min: float
    V: float
    search: DirectionalHurst
    ridge_azimuth: float = math.nan
    ridge_bearing: float = math.nan

    def to_dict(self) -> dict:
        def plain(v):
            return None if not math.isfinite(float(v)) else float(v)

        return {
            "azimuth_deg": plain(self.azimuth),
            "bearing_deg": plain(self.bearing),
            "hurst_max": plain(self.hurst_max),
            "hurst_min": plain(self.hurst_min),
            "azimuth_min_deg": plain(self.azimuth_min),
            "V": plain(self.V),
            "ridge_azimuth_deg": plain(self.ridge_azimuth),
            "ridge_bearing_deg": plain(self.ridge_bearing),
        }


def smoothest_azimuth(result: DirectionalHurst) -> float:
    r"""The azimuth of the smallest increments over the lag window: where ridges and valleys run.

    For every measured azimuth theta, ``log E|df(theta, l)|`` is read (log-log interpolated) at
    eight lags spread over the window common to all azimuths, less its mean over the azimuths
    at that lag; the azimuth with the smallest mean over the lags is returned:

    .. math:: \hat\theta = \arg\min_\theta \sum_l \Big[\log E|f(x + l u_\theta) - f(x)|
              - \overline{\log E|f(x + l u) - f(x)|}^{\,u}\Big]

    Unlike the azimuth of the largest H (a slope, disturbed where the lag vectors of an
    off-lattice azimuth mix directions), the increments themselves are smallest along the smooth
    axis at every lag for a CFBS or a band field, so this azimuth follows the axis to within the
    lag vectors' angular tolerance (measured within about a degree on exact CFBS at any rotation,
    tests/test_analysis.py). NaN when no azimuth has finite increments.

    Parameters
    ----------
    result : DirectionalHurst
        Azimuths measured with their lags and mean absolute increments.

    Returns
    -------
    float
        Degrees in [0, 180), counter-clockwise from +x.
    """
    lags = [np.asarray(l, dtype=float) for l in result.lags]
    means = [np.asarray(m, dtype=float) for m in result.mean_abs]
    usable = [k for k, (l, m) in enumerate(zip(lags, means)) if l.size and np.all(np.isfinite(m)) and np.all(m > 0)]
    if not usable:
        return math.nan
    lo, hi = max(lags[k].min() for k in usable), min(lags[k].max() for k in usable)
    if not lo <= hi:
        return math.nan
    common = np.log(np.geomspace(lo, hi, 8))
    profile = np.array([np.interp(common, np.log(lags[k]), np.log(means[k])) for k in usable])
    score = (profile - profile.mean(axis=0)).mean(axis=1)
    return float(np.mod(result.azimuth[usable[int(np.argmin(score))]], 180.0))


#: The fields of an :class:`EstimatorSpec` that :func:`dominant_direction` takes as keywords (it
#: measures in lattice mode).
_SEARCH_FIELDS = ("lags", "angle_tolerance", "detrend", "order")


def dominant_direction(
    dem, *, step=1.0, refine=0.1, estimator=None, pixel_size=None, threads=None, **keywords
) -> DominantDirection:
    """Search the azimuth of the extreme H finely: the dominant direction and V over it.

    A fixed set of azimuths (the paper's 24, every 15 degrees) sees a narrow maximum of H only
    when it falls on one of them: with the paper's normalisation a CFBS shows its larger H only
    within about a degree of its smooth axis (docs/theory.md#finite-scale-anisotropy). This
    measures H (lattice mode, one lag window for all, as :func:`directional_hurst`) every
    ``step`` degrees over a half turn (theta and theta + 180 share the statistic), then every
    ``refine`` degrees within one ``step`` of the largest and of the smallest H and of the
    smallest increments. The ridge direction, the azimuth of the smallest increments
    (:func:`smoothest_azimuth`), is the robust statement of where the terrain is smooth.

    V over the search is robust to the orientation (tests/test_analysis.py turns a CFBS through
    0-90 degrees); the azimuth of the largest H is less so: the short lags of an off-lattice
    azimuth use the nearest lattice direction, and on a strongly anisotropic field that mixing
    of directions moves the maximum (measured on exact CFBS Hx 0.3, Hy 0.8 at 513^2: within
    about 10 degrees of the smooth axis at most angles, but up to 65 degrees off at some; see
    docs/analysis.md).

    Parameters
    ----------
    dem, pixel_size, threads
        As for :func:`directional_hurst`.
    step : float
        Degrees between the azimuths of the first pass, in (0, 15].
    refine : float
        Degrees between the azimuths of the refinement, in (0, step].
    estimator : EstimatorSpec, optional
        As for :func:`directional_hurst`, in lattice mode (its default); or its fields
        ``lags``, ``angle_tolerance``, ``detrend`` and ``order`` as keywords, not both.

    Returns
    -------
    DominantDirection

    Examples
    --------
    >>> import anisoterrain as at
    >>> dem = at.generate(at.CFBS(0.3, 0.8, azimuth=20.0), 257, seed=1, method="exact")
    >>> d = dominant_direction(dem, step=2.0, refine=0.5)
    >>> d.V > 0.5, d.bearing == (90.0 - d.azimuth) % 180.0
    (True, True)
    """
    est = take(EstimatorSpec, estimator, keywords, name="estimator", function="dominant_direction", only=_SEARCH_FIELDS)
    refuse_unknown("dominant_direction", keywords)
    if est.mode != "lattice":
        raise AnisoterrainError(f"estimator.mode must be 'lattice' for the search of directions, got {est.mode!r}")
    step = check_number("step", step, 0.0, 15.0, lo_open=True, unit=" degrees")
    refine = check_number("refine", refine, 0.0, step, lo_open=True, unit=" degrees")
    grid = as_grid(dem, pixel_size=pixel_size)  # a Grid as it is
    options = dict(estimator=est, threads=threads)
    coarse = directional_hurst(grid, directions=np.arange(0.0, 180.0 - 1e-9, step), **options)
    if not np.all(np.isfinite(coarse.hurst)):
        first, second = coarse, None
    else:
        around = lambda a: np.mod(a + np.arange(-step + refine, step - 1e-9, refine), 180.0)
        centres = [coarse.azimuth[np.argmax(coarse.hurst)], coarse.azimuth[np.argmin(coarse.hurst)]]
        ridge = smoothest_azimuth(coarse)
        if math.isfinite(ridge) and min(abs((ridge - c + 90.0) % 180.0 - 90.0) for c in centres) > 1e-9:
            centres.append(ridge)
        extra = np.concatenate([around(c) for c in centres])
        first, second = coarse, directional_hurst(grid, directions=extra, **options)
    az = first.azimuth if second is None else np.concatenate([first.azimuth, second.azimuth])
    hurst = first.hurst if second is None else np.concatenate([first.hurst, second.hurst])
    order_ = np.argsort(az, kind="stable")
    if second is None:
        search = first
    else:
        joined: dict[str, Any] = {}
        for field in ("lags", "lag_vectors", "mean_abs", "pair_count"):
            both = getattr(first, field) + getattr(second, field)
            joined[field] = tuple(both[i] for i in order_)
        for field in ("azimuth", "hurst", "C", "sigma", "D", "stderr", "r2", "vector_azimuth"):
            joined[field] = np.concatenate([getattr(first, field), getattr(second, field)])[order_]
        search = DirectionalHurst(
            **joined,
            pixel_size=first.pixel_size,
            transform=first.transform,
            mode=first.mode,
            units=first.units,
            order=first.order,
            detrend=first.detrend,
            moment=first.moment,
        )
    if np.all(np.isfinite(hurst)):
        V = anisotropy_index(hurst)
        hi, lo = int(np.argmax(hurst)), int(np.argmin(hurst))
        azimuth, azimuth_min, hmax, hmin = float(az[hi]), float(az[lo]), float(hurst[hi]), float(hurst[lo])
    else:
        V = azimuth = azimuth_min = hmax = hmin = math.nan
    ridge = smoothest_azimuth(search)
    bearing, ridge_bearing = (
        axis_bearing(azimuth_to_bearing(a)) if math.isfinite(a) else math.nan for a in (azimuth, ridge)
    )
    return DominantDirection(azimuth, bearing, hmax, hmin, azimuth_min, V, search, ridge, ridge_bearing)


from .hurst_function import hurst_function  # noqa: E402,F401 (beta(theta) by sector periodograms)
