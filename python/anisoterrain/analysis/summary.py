r"""One direction summary with uncertainty: H(theta) and V with confidence intervals, one principal
axis, one verdict, and the warnings a reader needs (docs/analysis.md#one-summary-with-uncertainty).

The intervals come from a **parametric bootstrap** by default (``method="exact"``; Davison &
Hinkley 1997, section 2.2): a model is fitted to the DEM's own increments (four bands along the
lattice directions 0, 45, 90 and 135 degrees, each an fBm with its own H_k and sigma_k, fitted by
least squares to log E|df| at every lag vector the estimator used: :func:`_replicate_model`), exact
fields of it (a sum of exact 1-D fBm, cheap at any size) are drawn on the DEM's grid, with its
missing points, and measured by the same estimator. With ``H_m(theta)`` the model's own H at those
lag vectors, the replicates' errors ``e(theta) = H*(theta) - H_m(theta)`` give H(theta)'s
bias-corrected prediction interval ``H(theta) - mean(e) +- t sd(e) sqrt(1 + 1/B)``; V's interval inverts
its sampling distribution (Neyman 1937): the errors laid on candidate truths whose anisotropy is the
model's scaled from 0 up give V's distribution at each, and the interval holds every candidate's V whose
central range holds the DEM's (:func:`_inverted_v_interval`; V is biased upward by the noise of H(theta),
most near isotropy, where the basic interval ``[V - q_hi, V - q_lo]`` of ``V* - V(H_m)`` covered too
rarely). A fitted
anisotropic model, not an isotropic fBm at the DEM's mean H: the estimator's spread grows in
proportion to H and further with the anisotropy, so isotropic replicates gave intervals too narrow
on anisotropic fields; these cover at the nominal rate (docs/analysis.md has the measured coverage). ``method="block"`` is the
nonparametric alternative, a **spatial
block bootstrap** (Kunsch 1989; Lahiri 2003, ch. 2): square blocks of base points whose increment
sums are computed once (``_core.block_increment_sums``) and resampled with replacement. It is fast
but too narrow on fractal terrain: the absolute increments of an fBm with H >= 1/2 are long-range
dependent (their covariance falls as r^(4H-4), not summable in 2-D), which no block captures;
docs/analysis.md has the measured coverage of both.

The **principal axis** is the ridge direction: the azimuth of the smallest increments over the lag
window (:func:`anisoterrain.analysis.directional.smoothest_azimuth`), the direction along which the
terrain is smoothest and its ridges and valleys run. It is read from the increments themselves, not
from a slope, so the short lags' mixture of lattice directions does not move it (the azimuth of the
largest H, or the major axis of the tensor of H(theta), missed the axis of exact CFBS and AFBF
fields by 30-60 degrees where this one is within a few; docs/analysis.md). Its interval comes from
the replicates' profiles of log E|df| over the directions (added to the DEM's for exact replicates).
The **verdict** compares the interval of V with
the paper's threshold T (Xia et al. 2009, section 4): "anisotropic" when the whole interval lies
above T, "isotropic" when it lies below, and "undetermined" when it straddles T (or when H is not
meaningful: see :func:`anisoterrain.analysis.directional.verdict`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .._shared import _core
from .._shared.directions import axis_bearing, azimuth_to_bearing
from .._shared.options import Bounds, Choice, Integer, Options, Real, Rule, refuse_unknown, take
from ..grid import as_grid
from . import directional as an

__all__ = [
    "BOOTSTRAP_PROCESS",
    "BootstrapSpec",
    "DirectionSummary",
    "direction_summary",
]

#: The process number of the bootstrap's draws in the core's counter-based streams (far from the
#: generators' processes, so a DEM generated with the same seed does not share its numbers).
BOOTSTRAP_PROCESS = 0x626F_6F74
#: A log-log plot is called curved when the slopes of its first and last octaves differ by more
#: than this (and by more than their bootstrap interval): H would change by that over the window.
CURVATURE_TOLERANCE = 0.1
#: Scales of the anisotropy of the candidate truths of V's interval (:func:`_inverted_v_interval`): from
#: isotropy to four times the fitted model's anisotropy, in steps of 0.005.
ANISOTROPY_SCALES = np.linspace(0.0, 4.0, 801)
#: Cells (candidates x replicates x directions) of V's sampled distributions held at once.
_CANDIDATE_CELLS = 1 << 21


METHODS = ("exact", "block")


@dataclass(frozen=True, eq=False)
class BootstrapSpec(Options):
    """How :func:`direction_summary` draws its replicates.

    Parameters
    ----------
    method : {"exact", "block"}
        Exact replicates of a four-band model fitted to the DEM's increments (parametric) or
        resampled spatial blocks of the DEM (module docstring).
    replicates : int
        Bootstrap replicates, 20 to 10000.
    level : float
        Confidence level of the intervals, in (0, 1).
    block : int, optional
        ``method="block"``: side of the square blocks in pixels (at least 2); by default the
        larger of an eighth of the DEM's smaller side and twice the longest lag.
    seed : int
        Seed of the draws (the core's counter-based streams): the same seed gives the same intervals.

    Examples
    --------
    >>> BootstrapSpec(level=0.95).replicates
    40
    """

    method: str = "exact"
    replicates: int = 40
    level: float = 0.9
    block: int | None = None
    seed: int = 0

    rules: ClassVar[Mapping[str, Rule]] = {
        "method": Choice(METHODS),
        "replicates": Integer(minimum=20, maximum=10000),
        "level": Real(Bounds(0.0, 1.0, lo_open=True, hi_open=True)),
        "block": Integer(minimum=2, optional=True),
        "seed": Integer(minimum=0, maximum=2**63 - 1),
    }


@dataclass(frozen=True, eq=False)
class DirectionSummary:
    """What :func:`direction_summary` found.

    Attributes
    ----------
    result : DirectionalHurst
        The point estimate (every direction, its lags and means).
    hurst_ci : ndarray (K, 2)
        Interval of H per azimuth at the confidence level (module docstring).
    V, V_ci : float, (float, float)
        Eq 18 over the azimuths and its basic bootstrap interval.
    axis_azimuth : float
        The principal axis (the ridge direction, of the smallest increments), degrees in [0, 180)
        counter-clockwise from +x; ``axis_bearing`` the same clockwise from north.
    axis_ci : (float, float)
        Percentile interval of the axis, degrees (it may run past 0 or 180: an axis).
    verdict : str
        "anisotropic", "isotropic" or "undetermined" (module docstring).
    threshold, level : float
        T of the verdict and the confidence level.
    octaves : tuple of (float, float, float)
        Per octave of the lag window: (shortest lag, longest lag, slope of the direction-mean
        log E|df| on log lag over it): a straight log-log plot has the same slope in every row.
    warnings : tuple of str
        An H outside (0, 1), a curved log-log plot.
    method : str
        "exact" or "block".
    replicates, block : int
        The bootstrap's replicates and block side (pixels; 0 for ``method="exact"``).
    """

    result: an.DirectionalHurst
    hurst_ci: np.ndarray
    V: float
    V_ci: tuple[float, float]
    axis_azimuth: float
    axis_bearing: float
    axis_ci: tuple[float, float]
    verdict: str
    threshold: float
    level: float
    octaves: tuple
    warnings: tuple
    replicates: int
    block: int
    method: str = "exact"

    def to_dict(self) -> dict:
        """Plain lists and floats for JSON (NaN becomes None)."""

        def plain(values):
            return [None if not math.isfinite(float(v)) else float(v) for v in np.ravel(values)]

        return {
            "azimuth_deg": plain(self.result.azimuth),
            "hurst": plain(self.result.hurst),
            "hurst_ci": [plain(row) for row in self.hurst_ci],
            "V": plain([self.V])[0],
            "V_ci": plain(self.V_ci),
            "axis_azimuth_deg": plain([self.axis_azimuth])[0],
            "axis_bearing_deg": plain([self.axis_bearing])[0],
            "axis_ci_deg": plain(self.axis_ci),
            "verdict": self.verdict,
            "threshold": self.threshold,
            "level": self.level,
            "octaves": [plain(row) for row in self.octaves],
            "warnings": list(self.warnings),
            "method": self.method,
            "replicates": self.replicates,
            "block_px": self.block,
        }


def _profiles(plans, half, means):
    """Per replicate (rows of ``means``, laid out as the plans' vectors): the smoothness profile of
    :func:`~anisoterrain.analysis.directional.smoothest_azimuth` over the directions ``half``
    (log E|df| at eight lags of the common window, less its mean over the directions, averaged over
    the lags), shape (replicates, directions)."""
    means = np.atleast_2d(means)
    lo = max(float(p.lengths.min()) for p in plans)
    hi = min(float(p.lengths.max()) for p in plans)
    common = np.log(np.geomspace(lo, hi, 8))
    splits = np.cumsum([len(p.vectors) for p in plans])[:-1]
    parts = np.split(means, splits, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        curves = np.stack(
            [np.array([np.interp(common, np.log(p.lengths), np.log(row)) for row in m]) for p, m in zip(plans, parts)],
            axis=1,
        )  # (replicates, directions, 8)
    return (curves - curves.mean(axis=1, keepdims=True)).mean(axis=2)


def _axes(half, profiles):
    """The azimuth in [0, 180) of each profile's minimum (NaN where a profile is not finite)."""
    finite = np.all(np.isfinite(profiles), axis=1)
    axis = np.full(profiles.shape[0], np.nan)
    axis[finite] = np.mod(np.asarray(half)[np.argmin(profiles[finite], axis=1)], 180.0)
    return axis


def _draws(seed, replicates, blocks):
    """(replicates, blocks) block indices, uniform, from the core's counter-based normals."""
    from scipy.special import ndtr

    z = _core.normals(int(seed), BOOTSTRAP_PROCESS, (0, 0, replicates, blocks), 1)[..., 0]
    return np.minimum((ndtr(z) * blocks).astype(np.int64), blocks - 1)


def _block_sums(heights, vectors, block, est, threads):
    """(sums, counts), each (blocks, lags), per square block of base points: sums of ``|df| ** q`` with
    the increment order and moment q of the estimator options ``est``."""
    if est.order == 2:
        return _numpy_block_sums2(heights, vectors, block, est.moment)
    interpolate, dtype = (True, np.float64) if est.mode == "interpolate" else (False, np.int64)
    s, n = _core.block_increment_sums(
        heights, vectors.astype(dtype), block, interpolate=interpolate, moment=int(est.moment), threads=threads
    )
    return s.reshape(-1, s.shape[-1]), n.reshape(-1, n.shape[-1]).astype(np.float64)


def _numpy_block_sums2(heights, vectors, block, moment):
    """Second-order increments per block of base points (NumPy, as :func:`numpy_increment_sums2`): sums
    of their absolute values to the power ``moment``."""
    f = np.asarray(heights, dtype=np.float64)
    rows, cols = f.shape
    down, across = -(-rows // block), -(-cols // block)
    sums, counts = np.zeros((down, across, len(vectors))), np.zeros((down, across, len(vectors)))
    for k, (dx, dy) in enumerate(np.asarray(vectors, dtype=np.int64)):
        r0, r1 = max(0, -2 * dy), rows - max(0, 2 * dy)
        c0, c1 = max(0, -2 * dx), cols - max(0, 2 * dx)
        if r1 <= r0 or c1 <= c0:
            continue
        d = np.full((rows, cols), np.nan)
        a, b = f[r0:r1, c0:c1], f[r0 + dy : r1 + dy, c0 + dx : c1 + dx]
        d[r0:r1, c0:c1] = np.abs(f[r0 + 2 * dy : r1 + 2 * dy, c0 + 2 * dx : c1 + 2 * dx] - 2.0 * b + a) ** moment
        ok = np.isfinite(d)
        edges_r, edges_c = np.arange(0, rows, block), np.arange(0, cols, block)
        sums[..., k] = np.add.reduceat(np.add.reduceat(np.where(ok, d, 0.0), edges_r, 0), edges_c, 1)
        counts[..., k] = np.add.reduceat(np.add.reduceat(ok.astype(float), edges_r, 0), edges_c, 1)
    return sums.reshape(-1, len(vectors)), counts.reshape(-1, len(vectors))


def _slopes(lengths, means):
    """Least-squares slopes of log(means) (..., n) on log(lengths) (n,)."""
    x = np.log(lengths)
    x = x - x.mean()
    y = np.log(means)
    return ((y - y.mean(axis=-1, keepdims=True)) * x).sum(axis=-1) / (x @ x)


def _replicate_hurst(means, plans, factors):
    """(replicates, directions) H of the resampled means (replicates, total lags)."""
    splits = np.cumsum([len(p.vectors) for p in plans])[:-1]
    columns = np.split(np.arange(means.shape[1]), splits)
    out = np.empty((means.shape[0], len(plans)))
    for j, (plan, cols) in enumerate(zip(plans, columns)):
        m = means[:, cols] / factors[j]
        with np.errstate(invalid="ignore", divide="ignore"):
            out[:, j] = np.where(np.all(m > 0, axis=1), _slopes(plan.lengths, np.where(m > 0, m, 1.0)), np.nan)
    return out


def _octave_slopes(lengths, means):
    """Slopes of log(means) (..., n) on log(lengths) over each octave [L0 2^o, L0 2^(o+1)] of the
    lags (ends shared) that holds at least two lags: ((shortest, longest) per octave, slopes (..., O))."""
    lengths = np.asarray(lengths, dtype=float)
    spans, slopes = [], []
    start = lengths[0]
    while start <= lengths[-1]:
        inside = (lengths >= start * (1 - 1e-9)) & (lengths <= 2 * start * (1 + 1e-9))
        if inside.sum() >= 2:
            spans.append((float(lengths[inside][0]), float(lengths[inside][-1])))
            slopes.append(_slopes(lengths[inside], np.asarray(means)[..., inside]))
        start *= 2
    return spans, np.stack(slopes, axis=-1)


def _curvature(plans, means):
    """Mean over the directions of (slope of the last octave - slope of the first), for means
    (..., total lags) laid out as the plans' vectors."""
    splits = np.cumsum([len(p.vectors) for p in plans])[:-1]
    parts = np.split(np.asarray(means), splits, axis=-1)
    return np.mean(
        [
            _octave_slopes(p.lengths, m)[1][..., -1] - _octave_slopes(p.lengths, m)[1][..., 0]
            for p, m in zip(plans, parts)
        ],
        axis=0,
    )


def _octave_rows(plans, means):
    """Per octave of the first direction's window: (shortest, longest, mean slope over directions)."""
    splits = np.cumsum([len(p.vectors) for p in plans])[:-1]
    parts = np.split(np.asarray(means), splits, axis=-1)
    spans, _ = _octave_slopes(plans[0].lengths, parts[0])
    per = [_octave_slopes(p.lengths, m)[1] for p, m in zip(plans, parts)]
    count = min(len(x) for x in per)
    slope = np.mean([x[:count] for x in per], axis=0)
    return tuple((lo, hi, float(v)) for (lo, hi), v in zip(spans[:count], slope))


def _warnings(result, curvature, curvature_ci):
    """An H outside (0, 1); a log-log plot whose first and last octaves differ in slope."""
    notes = []
    h = result.hurst[np.isfinite(result.hurst)]
    if h.size and (h.min() <= 0 or h.max() >= 1):
        notes.append(
            f"fitted H outside (0, 1): {h.min():.3f} to {h.max():.3f}; the surface is not a fractal over these lags "
            "(a trend, a smooth surface or a step: try --detrend plane or shorter lags)"
        )
    lo, hi = curvature_ci
    if abs(curvature) > CURVATURE_TOLERANCE and not lo <= 0 <= hi:
        notes.append(
            f"the log-log plot is not straight: the last octave's slope differs from the first's by {curvature:+.3f} "
            f"(interval {lo:+.3f} to {hi:+.3f}); H depends on the lag window (see the octave rows, hurst_by_scale)"
        )
    return tuple(notes)


def _interval(values, level, axis=0):
    q = (1 - level) / 2
    with np.errstate(invalid="ignore"):
        return np.nanquantile(values, [q, 1 - q], axis=axis)


def _hurst_interval(hurst, replicates, boot):
    """(K, 2) intervals of H. ``method="exact"``: ``H - b +- t sd``, with ``b`` and ``sd`` the mean and
    the spread of the replicates' errors about their model's own H(theta) and ``t`` Student's quantile
    with replicates - 1 degrees of freedom (a bias-corrected prediction interval: steadier than extreme
    quantiles when the replicates are few; ``replicates`` holds ``H - error``). ``method="block"``: the replicates'
    percentiles."""
    if boot.method == "block":
        return _interval(replicates, boot.level).T
    from scipy.stats import t as student

    centre = np.nanmean(replicates, axis=0)
    sd = np.nanstd(replicates, axis=0, ddof=1)
    n = replicates.shape[0]
    z = float(student.ppf(0.5 + boot.level / 2, n - 1)) * math.sqrt(1 + 1 / n)
    return np.stack([centre - z * sd, centre + z * sd], axis=1)


def _axis_interval(axis, replicates, level):
    """Percentile interval of an axis: replicate deviations wrapped into [-90, 90) around it."""
    if not math.isfinite(axis):
        return (math.nan, math.nan)
    delta = (np.asarray(replicates) - axis + 90.0) % 180.0 - 90.0
    lo, hi = _interval(delta[np.isfinite(delta)], level)
    return (float(axis + lo), float(axis + hi))


def _inverted_v_interval(V, errors, shape, level):
    r"""V's interval by inverting its sampling distribution (Neyman 1937) over a family of candidate truths.

    The candidates scale the anisotropy of the replicates' model, :math:`h_\lambda(\theta) = m + \lambda
    (H_m(\theta) - m)` (``shape`` = H_m, m its mean, :data:`ANISOTROPY_SCALES` for lambda); the replicates'
    errors :math:`e_i = H^*_i - H_m` laid on each give V's sampling distribution there,
    :math:`V(h_\lambda + e_i)`. The interval holds :math:`V(h_\lambda)` of every candidate whose central
    ``level`` of that distribution holds the DEM's V; it starts at 0 when the isotropic candidate does, or
    when V lies below even its range (an observed H(theta) flatter than isotropy's noise). V >= 0 and is
    biased upward by the noise of H(theta), most near isotropy, where a basic interval (V minus the
    replicates' errors of V) covers too rarely."""
    m = float(np.mean(shape))
    candidates = m + ANISOTROPY_SCALES[:, None] * (np.asarray(shape, dtype=float) - m)[None, :]
    truths = an.anisotropy_index(candidates, axis=1)
    errors = np.asarray(errors, dtype=float)
    step = max(1, _CANDIDATE_CELLS // max(errors.size, 1))  # candidates per pass: memory bounded by the cells
    lo, hi = np.concatenate(
        [
            _interval(an.anisotropy_index(part[:, None, :] + errors[None, :, :], axis=2), level, axis=1)
            for part in np.split(candidates, range(step, len(candidates), step))
        ],
        axis=1,
    )
    held = (lo <= V) & (V <= hi)
    if not held.any():
        return (0.0, 0.0) if V < lo[0] else (math.nan, math.nan)
    return (0.0 if held[0] else float(truths[held].min()), float(truths[held].max()))


def _basic_v_interval(V, v_rep, level):
    """The basic bootstrap interval of V from the replicates' V (Davison & Hinkley 1997, eq 5.6), its ends
    kept in [0, inf) (V >= 0; section 5.2.1)."""
    if not math.isfinite(V):
        return (math.nan, math.nan)
    q = _interval(np.atleast_1d(v_rep), level)
    return (float(max(2 * V - q[1], 0.0)), float(max(2 * V - q[0], 0.0)))


def _verdict(V, interval, threshold, hurst):
    """The paper's verdict on the interval of V (module docstring)."""
    point = an.verdict(V, threshold, hurst)
    if point == "undetermined" or not all(math.isfinite(v) for v in interval):
        return "undetermined"
    if interval[0] > threshold:
        return "anisotropic"
    return "isotropic" if interval[1] <= threshold else "undetermined"


def _default_block(grid, plans):
    longest = max(float(np.abs(p.vectors).max()) for p in plans)
    return int(max(min(grid.shape) // 8, math.ceil(2 * longest), 2))


def direction_summary(
    dem, *, directions=24, estimator=None, bootstrap=None, threshold=0.5, pixel_size=None, threads=None, **keywords
) -> DirectionSummary:
    """H(theta) and V with bootstrap intervals, the principal axis and one verdict.

    Parameters
    ----------
    dem, directions, estimator, pixel_size, threads
        As for :func:`anisoterrain.analysis.directional_hurst`.
    bootstrap : BootstrapSpec, optional
        Method, replicates, confidence level, block side and seed (its fields as keywords also
        work, as do ``progress=True`` for a progress bar on stderr).
    threshold : float
        T of the verdict (the paper: 0.5).

    Returns
    -------
    DirectionSummary

    Examples
    --------
    >>> import anisoterrain as at
    >>> dem = at.generate(at.FBS(0.5), 257, seed=3, method="stein")
    >>> s = direction_summary(dem, directions=8, replicates=20)
    >>> s.verdict, bool(s.hurst_ci[0, 0] < 0.5 < s.hurst_ci[0, 1])
    ('isotropic', True)
    """
    progress = bool(keywords.pop("progress", False))
    boot = take(BootstrapSpec, bootstrap, keywords, name="bootstrap", function="direction_summary")
    est = take(an.EstimatorSpec, estimator, keywords, name="estimator", function="direction_summary")
    refuse_unknown("direction_summary", keywords)
    grid = as_grid(dem, pixel_size=pixel_size)
    result = an.directional_hurst(grid, directions=directions, estimator=est, threads=threads)
    half, inverse = an._half_turn(result.azimuth)
    plans = an._plan(grid, half, est.lags, est.mode, est.angle_tolerance, est.order)
    if boot.method == "exact":
        h_rep, means, truth = _exact_replicates(grid, result, est, boot, (threads, progress))
        V_ci, block = _inverted_v_interval(result.V, h_rep - truth, truth, boot.level), 0
        h_rep = result.hurst - (h_rep - truth)  # H - (H* - H_model)
    else:
        block = boot.block if boot.block is not None else _default_block(grid, plans)
        vectors = np.concatenate([p.vectors for p in plans])
        sums, counts = _block_sums(an.detrended(grid, est.detrend), vectors, block, est, threads)
        weights = np.stack(
            [np.bincount(row, minlength=sums.shape[0]) for row in _draws(boot.seed, boot.replicates, sums.shape[0])]
        )
        # the resampled sums of |df| ** q, as the same mean absolute increment the point estimate reports
        means = an.mean_abs_scale(weights @ sums, weights @ counts, est.moment)
        h_rep = _replicate_hurst(means, plans, _smoothing(plans, result, half, inverse, grid, est.mode))[:, inverse]
        finite = np.all(np.isfinite(h_rep), axis=1)
        v_rep = an.anisotropy_index(h_rep[finite], axis=1) if finite.any() else np.array([np.nan])
        V_ci = _basic_v_interval(result.V, v_rep, boot.level)
    return _assemble(result, plans, (means, h_rep, V_ci), block, boot, threshold)


def _replicate_model(result, order):
    r"""The replicates' model: four bands (azimuths 0, 45, 90 and 135 degrees of the pixel lattice) fitted by
    least squares to the DEM's mean absolute increments at the lag vectors the estimator used,

    .. math:: \log E|\Delta f(d)| = \tfrac12 \log(2 v(d) / \pi), \qquad
              v(d) = \sum_k \sigma_k^2 |\langle d, u_k \rangle|^{2 H_k}

    (d in pixels; for ``order=2`` the second increments' variance ``4 v(d) - v(2 d)``). A fitted
    anisotropic model, not an isotropic fBm: the spread of H(theta) grows with H(theta) and with the
    anisotropy (docs/analysis.md), and the replicates must carry both."""
    from scipy.optimize import least_squares

    from ..models import Bands

    vectors = np.concatenate([np.asarray(v, dtype=float) for v in result.lag_vectors])
    means = np.concatenate([np.asarray(m, dtype=float) for m in result.mean_abs])
    keep = np.isfinite(means) & (means > 0)
    vectors, target = vectors[keep], np.log(means[keep])
    units = np.array([[1.0, 0.0], [math.sqrt(0.5), math.sqrt(0.5)], [0.0, 1.0], [-math.sqrt(0.5), math.sqrt(0.5)]])
    along = np.abs(vectors @ units.T)  # (lags, 4)

    def variance(params, scale=1.0):
        return (np.exp(2 * params[4:]) * (scale * along) ** (2 * params[:4])).sum(axis=1)

    def residuals(params):
        v = variance(params) if order == 1 else 4 * variance(params) - variance(params, 2.0)
        return 0.5 * np.log(2 * np.maximum(v, 1e-300) / np.pi) - target

    mean_h = float(np.nanmean(result.hurst))
    start = np.r_[[min(max(mean_h, 0.1), 0.9)] * 4, [float(np.mean(target))] * 4]
    lower, upper = np.r_[[0.02] * 4, [start[4] - 30.0] * 4], np.r_[[0.98] * 4, [start[4] + 30.0] * 4]
    fitted = least_squares(residuals, start, bounds=(lower, upper)).x
    return Bands(hurst=tuple(fitted[:4]), sigma=tuple(np.exp(fitted[4:])), azimuth=(0.0, 45.0, 90.0, 135.0))


def _exact_replicates(grid, result, est, boot, run):
    """Replicates of the four-band model fitted to the DEM (:func:`_replicate_model`; exact fields, a
    sum of exact 1-D fBm along lattice directions), on the DEM's grid with its missing points: their
    (replicates, azimuths) H, their means (replicates, total lags) in the plans' layout, and the
    model's own H(theta) at the lag vectors used (the replicates' truth)."""
    from .._shared.progress import progress_bar
    from ..generation.terrain import generate

    threads, progress = run
    model = _replicate_model(result, est.order)
    truth = model.predicted_hurst(result.azimuth, result.lag_vectors)
    missing = ~np.isfinite(grid.heights)
    h_rep, means = [], []
    for i in progress_bar(desc="bootstrap", unit="field", show=bool(progress), iterable=range(boot.replicates)):
        seed = _core.philox_block(boot.seed, [i, BOOTSTRAP_PROCESS, 0, 0])[0]
        spec = {"method": "exact", "dtype": "float64", "pixel_size": 1.0, "reference_length": 1.0}
        field = generate(model, grid.shape, seed=seed, **spec).values
        field[missing] = np.nan
        replicate = dataclasses.replace(grid, heights=field)  # the DEM's grid, the replicate's heights
        r = an.directional_hurst(replicate, directions=result.azimuth, estimator=est, threads=threads)
        h_rep.append(r.hurst)
        means.append(np.concatenate(_point_means(r)))
    return np.array(h_rep), np.array(means), truth


def _smoothing(plans, result, half, inverse, grid, mode):
    """Per direction of ``half``: the bilinear smoothing factors of interpolate mode at its H (1 otherwise)."""
    first = [int(np.flatnonzero(inverse == j)[0]) for j in range(len(half))]
    if mode != "interpolate":
        return [np.ones(len(p.vectors)) for p in plans]
    return [
        an.smoothing_factor(p.vectors, grid.transform, min(max(float(result.hurst[k]), 0.01), 1.0))
        if math.isfinite(result.hurst[k])
        else np.ones(len(p.vectors))
        for p, k in zip(plans, first)
    ]


def _assemble(result, plans, replicates, block, boot, threshold):
    """The summary from the point estimate and the replicates (means, H per azimuth) with V's interval."""
    means, h_rep, V_ci = replicates
    V = result.V
    half, _ = an._half_turn(result.azimuth)
    point = _profiles(plans, half, np.concatenate(_point_means(result)))
    axis = float(_axes(half, point)[0])
    noise = _profiles(plans, half, means)
    if boot.method == "exact":  # the replicates' profiles about their mean are the noise of the DEM's
        noise = point + (noise - np.nanmean(noise, axis=0, keepdims=True))
    axis_ci = _axis_interval(axis, _axes(half, noise), boot.level)
    point_means = np.concatenate(_point_means(result))
    curvature = float(_curvature(plans, point_means))
    if boot.method == "exact":  # the replicates' curvature about its mean is the noise of the DEM's
        noise = np.asarray(_curvature(plans, means))
        noise = noise[np.isfinite(noise)]
        c_ci = curvature - _interval(noise - noise.mean(), boot.level)[::-1]
    else:
        c_ci = _interval(np.asarray(_curvature(plans, means))[np.all(np.isfinite(means), axis=1)], boot.level)
    return DirectionSummary(
        result=result,
        hurst_ci=_hurst_interval(result.hurst, h_rep, boot),
        V=V,
        V_ci=V_ci,
        axis_azimuth=axis,
        axis_bearing=axis_bearing(azimuth_to_bearing(axis)) if math.isfinite(axis) else math.nan,
        axis_ci=axis_ci,
        verdict=_verdict(V, V_ci, threshold, result.hurst),
        threshold=float(threshold),
        level=boot.level,
        octaves=_octave_rows(plans, point_means),
        warnings=_warnings(result, curvature, (float(c_ci[0]), float(c_ci[1]))),
        replicates=boot.replicates,
        block=block,
        method=boot.method,
    )


def _point_means(result):
    """The means of ``result`` per distinct direction modulo 180 degrees, in the plans' order."""
    half, inverse = an._half_turn(result.azimuth)
    return [result.mean_abs[int(np.flatnonzero(inverse == j)[0])] for j in range(len(half))]
