r"""H by scale: the directional exponent in octave bands of lag, and a one-break fit.

Real terrain is not self-similar: hillslopes are smooth at short lags and landscapes rough at
long ones, so one slope over the whole lag window (:func:`anisoterrain.analysis.directional_hurst`)
averages different regimes (docs/theory.md#local-hurst-exponent,
docs/theory.md#finite-scale-anisotropy). :func:`hurst_by_scale` measures the log-log curve
``log E|f(x + d) - f(x)|`` against ``log |d|`` per direction over a long window (one pixel to a
eighth of the DEM's smaller side, four lags per octave, the same lattice window for every
direction), then

- fits H(theta) in each octave band of lag (the least-squares slope over the lags in the band),
  with the anisotropy index V of each band;
- fits one scale break to the direction-averaged curve: a continuous two-segment line

  .. math:: y(x) = a + H_1 \min(x - x_b, 0) + H_2 \max(x - x_b, 0), \qquad x = \log |d|,

  with the break ``x_b`` searched over the measured lags (at least one octave on either side),
  against one straight line. The break is *significant* when the F test of the two extra
  parameters (break and slope change) gives p < 0.01 **and** the slopes differ by at least
  :data:`MIN_BREAK_CHANGE` (0.1): the residuals of neighbouring lags are correlated, so the F
  test alone overstates the evidence on long windows, and a change of H below 0.1 is within the
  sampling spread of one field (docs/analysis.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .directional import DirectionalHurst
from .._shared.errors import AnisoterrainError

__all__ = ["BREAK_P_VALUE", "MIN_BREAK_CHANGE", "HurstByScale", "ScaleBreak", "fit_break", "hurst_by_scale"]

#: Smallest |H above - H below| a significant break must have.
MIN_BREAK_CHANGE = 0.1
#: Largest p-value of the F test of a significant break.
BREAK_P_VALUE = 0.01
#: The longest default lag of :func:`hurst_by_scale` as a fraction of the DEM's smaller side (longer lags
#: bend every curve down: on exact fBm at 1025^2 the band 128-256 px reads H 0.1 low).
SCALE_MAX_LAG_FRACTION = 1 / 8
#: Default lags per octave of :func:`hurst_by_scale` (a one-octave band then holds 5).
SCALE_LAGS_PER_OCTAVE = 4
#: Long lags are measured on the DEM decimated by a power of two m (every m-th row and column,
#: exact increments of the vectors that are multiples of m) while the lag is at least
#: ``DECIMATE_LAG`` decimated pixels and the decimated DEM keeps at least ``DECIMATE_MIN_SIDE`` points
#: per side: pairs that far apart are strongly correlated, so the m^2 fewer pairs cost little
#: precision, and the cost of a 8193^2 DEM drops from all pairs at all lags.
DECIMATE_LAG = 32
DECIMATE_MIN_SIDE = 1024


def _decimated(grid, m):
    import dataclasses

    if m == 1:
        return grid
    return dataclasses.replace(
        grid,
        heights=np.ascontiguousarray(grid.heights[::m, ::m]),
        x=grid.x[::m].copy(),
        y=grid.y[::m].copy(),
        pixel_size=(grid.pixel_size[0] * m, grid.pixel_size[1] * m),
    )


def _curve(grid, directions, lags, est, threads):
    """The per-azimuth log-log curve over ``lags`` (lattice mode), long lags on decimated grids, with the
    detrending, increment order and moment of the estimator options ``est``."""
    from . import directional as an
    from .lattice import Plan

    detrend, order = est.detrend, est.order
    azimuth = an._azimuths(directions)
    half, inverse = an._half_turn(azimuth)
    targets = an._check_lags(lags, grid.units)
    pixel = min(grid.pixel_size)
    top = 1
    while min(grid.shape) // (2 * top) >= DECIMATE_MIN_SIDE:
        top *= 2
    factor = np.ones(len(targets), dtype=np.int64)
    for k, t in enumerate(targets):
        while factor[k] < top and t / pixel >= DECIMATE_LAG * 2 * factor[k]:
            factor[k] *= 2
    parts = []
    for m in np.unique(factor):
        g = _decimated(grid, int(m))
        plans = an._plan(g, half, targets[factor == m], "lattice", an.DEFAULT_ANGLE_TOLERANCE, order, min_lags=0)
        heights = an.detrended(g, detrend)
        means = an._increment_means(g, heights, half, plans, "lattice", order, threads, est.moment)
        parts.append((int(m), plans, means))
    plans, means = [], []
    for i in range(len(half)):
        plans.append(
            Plan(
                np.concatenate([m * p[i].vectors for m, p, _ in parts]),
                np.concatenate([p[i].lengths for _, p, _ in parts]),
                np.concatenate([p[i].dropped for _, p, _ in parts]),
            )
        )
        means.append((np.concatenate([e[i][0] for _, _, e in parts]), np.concatenate([e[i][1] for _, _, e in parts])))
        if len(plans[-1].vectors) < an.MIN_LAGS:
            raise AnisoterrainError(
                f"dem of shape {grid.shape} is too small for the lags: azimuth {half[i]:g} deg has "
                f"{len(plans[-1].vectors)} lag(s), the fit needs at least {an.MIN_LAGS}"
            )
    fits = an._fit_directions(plans, means)
    return an._assemble(grid, azimuth, half, inverse, plans, means, fits, est)


@dataclass(frozen=True)
class ScaleBreak:
    """A one-break fit of a log-log curve (see the module docstring).

    Attributes
    ----------
    lag : float
        Lag length of the break, in the curve's unit (NaN when no break could be fitted).
    hurst_below, hurst_above : float
        Slopes below and above the break.
    hurst_single : float
        Slope of one straight line over all lags.
    f_statistic, p_value : float
        F test of the two-segment line against the single line (2 extra parameters).
    significant : bool
        ``p_value < BREAK_P_VALUE`` and ``|hurst_above - hurst_below| >= MIN_BREAK_CHANGE``.
    """

    lag: float
    hurst_below: float
    hurst_above: float
    hurst_single: float
    f_statistic: float
    p_value: float
    significant: bool

    def to_dict(self) -> dict:
        return {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in self.__dict__.items()}


def _hinge_fit(x, y, xb):
    """Least squares of y on the continuous two-segment line with its break at ``xb``."""
    design = np.stack([np.ones_like(x), np.minimum(x - xb, 0.0), np.maximum(x - xb, 0.0)], axis=1)
    coef, *_ = np.linalg.lstsq(design, y, rcond=None)
    return coef, float(np.sum((design @ coef - y) ** 2))


def fit_break(lengths, means, min_octaves=1.0):
    """One scale break of a log-log curve: ``log means`` against ``log lengths``.

    Parameters
    ----------
    lengths, means : array_like (n,)
        Lag lengths (> 0) and E|df| at them (> 0).
    min_octaves : float
        Each segment spans at least this many octaves of lag.

    Returns
    -------
    ScaleBreak

    Examples
    --------
    >>> lags = 2.0 ** np.arange(0, 7, 0.25)
    >>> b = fit_break(lags, np.minimum(lags, 8.0) ** 0.9 * np.maximum(lags / 8.0, 1.0) ** 0.3)
    >>> round(b.lag, 3), round(b.hurst_below, 3), round(b.hurst_above, 3), b.significant
    (8.0, 0.9, 0.3, True)
    """
    from scipy.stats import f as f_distribution

    x, y = np.log(np.asarray(lengths, dtype=float)), np.log(np.asarray(means, dtype=float))
    order = np.argsort(x)
    x, y = x[order], y[order]
    n = len(x)
    single = np.polyfit(x, y, 1) if n >= 2 else (math.nan, math.nan)
    rss1 = float(np.sum((np.polyval(single, x) - y) ** 2)) if n >= 2 else math.nan
    span = min_octaves * math.log(2) - 1e-9
    candidates = [xb for xb in x if xb - x[0] >= span and x[-1] - xb >= span]
    nan = math.nan
    if n < 6 or not candidates:
        return ScaleBreak(nan, nan, nan, float(single[0]), nan, nan, False)
    best = min(((_hinge_fit(x, y, xb), xb) for xb in candidates), key=lambda item: item[0][1])
    (coef, rss2), xb = best
    dof = n - 4
    if rss2 <= 1e-300 * max(rss1, 1.0):
        f_stat, p = math.inf, 0.0
    else:
        f_stat = ((rss1 - rss2) / 2) / (rss2 / dof)
        p = float(f_distribution.sf(f_stat, 2, dof))
    below, above = float(coef[1]), float(coef[2])
    significant = bool(p < BREAK_P_VALUE and abs(above - below) >= MIN_BREAK_CHANGE)
    return ScaleBreak(float(math.exp(xb)), below, above, float(single[0]), float(f_stat), p, significant)


@dataclass(frozen=True, eq=False)
class HurstByScale:
    """What :func:`hurst_by_scale` measured.

    Attributes
    ----------
    curve : anisoterrain.analysis.DirectionalHurst
        The whole-window fit per azimuth, with each azimuth's lags, lag vectors and E|df| (the
        log-log curves).
    band_edges : ndarray (B + 1,)
        Lag lengths bounding the octave bands, in ``curve.units``.
    band_hurst : ndarray (K, B)
        H per azimuth and band (NaN where a band holds fewer than 3 lags).
    band_stderr : ndarray (K, B)
        Standard error of each band's slope.
    scale_break : ScaleBreak
        The one-break fit of the curve averaged over directions (log of E|df| averaged at each
        common target length).
    direction_breaks : tuple of ScaleBreak
        The same fit per azimuth.
    """

    curve: DirectionalHurst
    band_edges: np.ndarray
    band_hurst: np.ndarray
    band_stderr: np.ndarray
    scale_break: ScaleBreak
    direction_breaks: tuple

    @property
    def azimuth(self):
        return self.curve.azimuth

    @property
    def band_centers(self):
        """Geometric centre of each band."""
        return np.sqrt(self.band_edges[:-1] * self.band_edges[1:])

    @property
    def band_V(self):
        """The anisotropy index of each band (NaN where a direction has no H in it)."""

        out = []
        for h in self.band_hurst.T:
            mean = np.mean(h)
            out.append(float(np.ptp(h) / mean) if np.all(np.isfinite(h)) and mean != 0 else math.nan)
        return np.array(out)

    def to_dict(self) -> dict:
        def plain(values):
            return [None if not math.isfinite(float(v)) else float(v) for v in np.ravel(values)]

        return {
            "azimuth_deg": plain(self.azimuth),
            "band_edges": plain(self.band_edges),
            "band_hurst": [plain(row) for row in self.band_hurst],
            "band_stderr": [plain(row) for row in self.band_stderr],
            "band_V": plain(self.band_V),
            "scale_break": self.scale_break.to_dict(),
            "direction_breaks": [b.to_dict() for b in self.direction_breaks],
            "lags": [plain(l) for l in self.curve.lags],
            "mean_abs": [plain(m) for m in self.curve.mean_abs],
            "moment": self.curve.moment,
            "units": self.curve.units,
        }


def _band_fits(lengths, means, edges):
    from scipy.stats import linregress

    h, se = np.full(len(edges) - 1, np.nan), np.full(len(edges) - 1, np.nan)
    for b in range(len(edges) - 1):
        inside = (lengths >= edges[b] * (1 - 1e-9)) & (lengths <= edges[b + 1] * (1 + 1e-9))
        if np.count_nonzero(inside) >= 3 and np.all(means[inside] > 0):
            line = linregress(np.log(lengths[inside]), np.log(means[inside]))
            h[b], se[b] = line.slope, line.stderr
    return h, se


def hurst_by_scale(
    dem, *, directions=12, lags=None, band_octaves=1.0, pixel_size=None, estimator=None, threads=None, **keywords
):
    """H(theta) in octave bands of lag, the log-log curve per direction, and a one-break fit.

    Parameters
    ----------
    dem : Grid, ndarray, xarray.DataArray, str or PathLike
        As for :func:`anisoterrain.analysis.directional_hurst`.
    directions : int or sequence of float
        Number of azimuths ``k * 360 / n`` or the azimuths (degrees).
    lags : sequence of float, optional
        Target lag lengths (DEM units); default: log-spaced, four per octave, from one pixel to a
        eighth of the DEM's smaller side. Every direction gets its lattice vector nearest in
        direction within a factor 2 ** (1/8) of each target (lattice mode). On DEMs of 2048 points
        a side or more, lags of 64 pixels and more are measured on the DEM decimated by a power
        of two (see :data:`DECIMATE_LAG`); ``curve.lag_vectors`` are in pixels of the DEM itself.
    band_octaves : float
        Width of each band in octaves (bands start at the shortest lag).
    estimator : EstimatorSpec, optional
        Its ``detrend``, increment ``order`` and ``moment`` are used (or give them as keywords:
        ``hurst_by_scale(dem, detrend="plane", moment=1)``); the lags are this function's own
        ``lags``, in lattice mode.
    pixel_size, threads
        As for :func:`anisoterrain.analysis.directional_hurst`.

    Returns
    -------
    HurstByScale

    Raises
    ------
    ValueError
        As :func:`anisoterrain.analysis.directional_hurst`; ``band_octaves`` not > 0; an
        ``estimator`` with lags or a mode other than "lattice".

    Examples
    --------
    >>> import anisoterrain as at
    >>> dem = at.generate(at.FBS(0.5), 257, seed=1, method="stein")
    >>> r = hurst_by_scale(dem, directions=4)
    >>> r.band_hurst.shape, bool(r.scale_break.significant)
    ((4, 5), False)
    """
    from .._shared.options import refuse_unknown, take
    from .._shared.validate import check_number
    from ..grid import as_grid
    from .directional import EstimatorSpec, default_lags

    only = ("detrend", "order", "moment")
    est = take(EstimatorSpec, estimator, keywords, name="estimator", function="hurst_by_scale", only=only)
    refuse_unknown("hurst_by_scale", keywords)
    if est.lags is not None or est.mode != "lattice":
        raise AnisoterrainError(
            f"estimator must leave lags and mode alone (hurst_by_scale takes its own lags, lattice mode), "
            f"got lags={est.lags!r}, mode={est.mode!r}"
        )
    width = check_number("band_octaves", band_octaves, 0.0, lo_open=True)
    grid = as_grid(dem, pixel_size=pixel_size)  # a Grid as it is
    if lags is None:
        lags = default_lags(
            grid.shape, grid.pixel_size, fraction=SCALE_MAX_LAG_FRACTION, per_octave=SCALE_LAGS_PER_OCTAVE, floor=4
        )
    curve = _curve(grid, directions, lags, est, threads)
    shortest, longest = curve.lag_window
    count = max(1, int(math.floor(math.log2(longest / shortest) / width + 1e-6)))
    edges = shortest * 2.0 ** (width * np.arange(count + 1))
    fits = [_band_fits(l, m, edges) for l, m in zip(curve.lags, curve.mean_abs)]
    band_hurst = np.array([h for h, _ in fits])
    band_stderr = np.array([s for _, s in fits])
    finite = [np.all(m > 0) for m in curve.mean_abs]
    direction_breaks = tuple(
        fit_break(l, m) if ok else ScaleBreak(*(math.nan,) * 6, False)
        for l, m, ok in zip(curve.lags, curve.mean_abs, finite)
    )
    if any(finite):
        # Directions share their target lengths (within a factor 2 ** (1/8)): average the logs.
        used = [k for k, ok in enumerate(finite) if ok and len(curve.lags[k]) == len(curve.lags[0])]
        x = np.exp(np.mean([np.log(curve.lags[k]) for k in used], axis=0))
        y = np.exp(np.mean([np.log(curve.mean_abs[k]) for k in used], axis=0))
        overall = fit_break(x, y)
    else:
        overall = ScaleBreak(*(math.nan,) * 6, False)
    return HurstByScale(curve, edges, band_hurst, band_stderr, overall, direction_breaks)
