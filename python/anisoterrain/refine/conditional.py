r"""Fractal detail on a coarse DEM: a finer DEM whose block means are the coarse cells.

:func:`refine` makes a DEM ``F`` times finer than a coarse one, with the same bounds and CRS,
whose ``F x F`` block means equal the coarse cells (``condition="mean"``; or whose samples at
the coarse nodes equal them, ``condition="point"``), and whose detail below the coarse cell is
a fractal field of a given model. It is a conditional simulation (docs/refine.md derives it):

.. math::

    \text{fine} = Z + P\big(C - B Z\big)

with ``Z`` an unconditional fractal field of the model at the fine pixel size
(:func:`anisoterrain.generate`'s MPD, window by window), ``B`` the ``F x F`` block mean (or the
sampling at the nodes) and ``P`` a local, separable, exactly mean-preserving (or interpolating)
upsampling with the same weights for every cell
(:mod:`anisoterrain.generators.histopolation`): ``B P = I`` gives ``B(fine) = B Z + C - B Z =
C``. ``P(C)`` is the smooth part, ``Z - P(B Z)`` the detail, whose block means are zero; it is
the area-to-point residual kriging of Kyriakidis (2004) with the kriging weights replaced by a
fixed mean-preserving stencil.

Every fine sample reads the coarse grid two units around its own and ``Z`` over those units
only, so a window of the output computed alone (``window=``, Dask chunks in
:func:`refine_dask`) has the same bits as the same part of the whole.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import math
from collections.abc import Mapping
from typing import ClassVar

import numpy as np
import xarray as xr

from .._shared.errors import AnisoterrainError
from .._shared.options import LENGTH, Bounds, Choice, Options, Real, Rule, refuse_unknown, take
from .._shared.validate import check_choice, check_int, check_memory, check_number, check_seed
from ..generation.geometry import Geometry
from ..generation.mpd import NETS
from ..models.base import FBS, Model
from ..models.registry import model_from_dict
from .histopolation import CONDITIONS, HALO, apply_axis, block_reduce, extend, weights

__all__ = [
    "CONDITIONS",
    "MAX_SUBGRID_HURST",
    "PRIOR_ROUGHNESS_RATIO",
    "RefineSpec",
    "SubgridModel",
    "block_mean",
    "refine",
    "refine_dask",
    "refine_from_attrs",
    "subgrid_model",
]

_DTYPES = ("float32", "float64")

#: The prior toward smoother detail: the roughness ``1 - H`` shrinks by at least this factor per
#: halving of the lag below the coarse DEM's small lags (more when the DEM's own H-by-scale trend
#: says so), docs/refine.md.
PRIOR_ROUGHNESS_RATIO = 0.9
#: ... and by at most this factor (a steeper measured trend is not extrapolated further).
MIN_ROUGHNESS_RATIO = 0.5
#: The largest sub-cell H the default gives (a smooth but not differentiable surface).
MAX_SUBGRID_HURST = 0.95
#: Lags (in coarse pixels) of the small-lag fit and of the trend fit of the default.
SMALL_LAGS = (1, 2, 3, 4)
LARGE_LAGS = (4, 6, 8, 11, 16)

#: Fine points per band of the in-memory refinement (bounds its temporary arrays).
BAND_POINTS = 1 << 22


# --- the sub-cell roughness ------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class SubgridModel:
    """The model of the detail below the coarse cell, and where it came from.

    Attributes
    ----------
    model : Model
        The fractal model of ``Z``.
    reference_length : float
        The model's reference length L in meters (its sigma is the increment deviation at L).
    source : str
        ``"model"`` (given), ``"subgrid_hurst"`` (given H, sigma from the coarse DEM) or
        ``"default"`` (H and sigma from the coarse DEM and the prior).
    coarse_hurst : float or None
        H of the coarse DEM at its smallest lags (1 to 4 pixels, mean of x and y), when measured.
    large_lag_hurst : float or None
        H of the coarse DEM at lags of 4 to 16 pixels, when the DEM is large enough.
    roughness_ratio : float or None
        The factor by which ``1 - H`` shrinks per halving of the lag, as used (the prior's,
        or the measured trend's).
    """

    model: Model
    reference_length: float
    source: str
    coarse_hurst: float | None = None
    large_lag_hurst: float | None = None
    roughness_ratio: float | None = None


def _offset_weights(factor):
    """Offsets e = -(F-1) .. F-1 between two sub-pixels of two blocks, and their frequencies."""
    e = np.arange(-(factor - 1), factor)
    return e, (factor - np.abs(e)) / float(factor * factor)


def _block_variogram(hurst, factor, lags):
    r"""Var of the difference of two ``F x F`` block means ``k`` blocks apart along x, for the
    unit fBm ``v(h) = (|h| / F)^{2H}`` on the fine lattice (h in fine pixels, L = one block):

    .. math:: v_B(k) = \sum_{e, e'} w_e w_{e'} \big[v(kF + e, e') - v(e, e')\big]

    with ``w_e = (F - |e|) / F^2`` the frequency of the offset ``e`` between two sub-pixels
    (the variance of a zero-sum combination of an intrinsic field, Chiles and Delfiner 2012,
    eq 4.3)."""
    e, w = _offset_weights(factor)
    ex, ey = np.meshgrid(e, e, indexing="ij")
    ww = np.outer(w, w)
    inner = np.sum(ww * ((ex**2 + ey**2) / factor**2) ** hurst)
    out = []
    for k in lags:
        out.append(np.sum(ww * (((k * factor + ex) ** 2 + ey**2) / factor**2) ** hurst) - inner)
    return np.array(out)


def _axis_increments(grid, multiples):
    """Along x (azimuth 0) and along y (90) of the coarse Grid: the lag lengths in pixels actually
    used, E|df| at each, and the fitted H (:func:`anisoterrain.analysis.directional_hurst`,
    lattice mode)."""
    from ..analysis.directional import EstimatorSpec, directional_hurst

    out = []
    for azimuth, size in ((0.0, grid.pixel_size[0]), (90.0, grid.pixel_size[1])):
        estimator = EstimatorSpec(lags=np.asarray(multiples, dtype=float) * size)
        r = directional_hurst(grid, directions=[azimuth], estimator=estimator)
        out.append((r.lags[0] / size, r.mean_abs[0], float(r.hurst[0])))
    return out


def subgrid_model(
    dem, factor, *, subgrid_hurst=None, pixel_size=None, condition="mean", net="triangle"
) -> SubgridModel:
    r"""The default model of the detail below the coarse cell, measured on the coarse DEM.

    H: the coarse DEM's E|df| along x and y at lags of 1 to 4 coarse pixels gives its small-lag
    H, ``H_s`` (the mean of the two axes). Real terrain is smoother at small scales than at
    large ones; the prior is that its roughness ``1 - H`` shrinks geometrically as the lag
    halves, by a ratio ``r`` per octave, so the detail gets

    .. math:: H_{sub} = 1 - (1 - H_s)\, r^{n}, \qquad n = \log_2\big(\bar\ell_s \sqrt{F}\big)

    with ``n`` the octaves from the centre of the small-lag fit (``l_s``, the geometric mean
    of its lags, in coarse pixels) down to the centre of the sub-cell lags (``1/sqrt(F)``).
    ``r`` is :data:`PRIOR_ROUGHNESS_RATIO`, or the DEM's own ratio when it is smaller (from
    its H at lags 4 to 16 pixels, ``H_l``: ``r = ((1 - H_s) / (1 - H_l))^(1/m)`` over the
    ``m`` octaves between the fits), but not below :data:`MIN_ROUGHNESS_RATIO`; ``H_sub`` is
    capped at :data:`MAX_SUBGRID_HURST`. ``subgrid_hurst`` replaces ``H_sub``.

    Sigma: the model is ``FBS(H_sub, sigma)`` with L = the coarse cell (``sqrt(dx dy)``).
    The terrain's increment variance at one coarse cell is taken as the coarse DEM's,
    ``(pi / 2) E|df|^2`` averaged over x and y (Gaussian increments), divided by the share
    that ``F x F`` block means of an fBm(``H_sub``) keep (:func:`_block_variogram`); at one
    fine pixel it is that times ``F^(-2 H_sub)``. The refined DEM is the smooth part ``P(C)``
    plus the detail, so sigma gives the detail the rest: the target minus the increment
    variance of ``P(C)`` at one fine pixel, divided by that of the detail ``Z - P(B Z)`` of the
    generator itself at sigma = 1 (:func:`_calibrate_sigma`).

    Parameters
    ----------
    dem : Grid, ndarray, DataArray or path
        The coarse DEM (read by :func:`anisoterrain.grid.as_grid`), at least 5 x 5.
    factor : int
        The refinement factor F >= 2.
    subgrid_hurst : float, optional
        H of the detail, in (0, 1).
    pixel_size : float or (float, float), optional
        ``(dx, dy)`` in meters of the coarse DEM.

    Returns
    -------
    SubgridModel
    """
    grid = _coarse_grid(dem, pixel_size)
    factor = _check_factor(factor)
    check_choice("condition", condition, CONDITIONS)
    return _measure(grid, factor, subgrid_hurst, condition, net)


def _centre(lags):
    return float(np.exp(np.mean(np.log(lags))))


def _measure(grid, factor, subgrid_hurst, condition="mean", net="triangle"):
    rows, cols = grid.shape
    if min(rows, cols) <= max(SMALL_LAGS):
        raise AnisoterrainError(
            f"dem must be at least {max(SMALL_LAGS) + 1} x {max(SMALL_LAGS) + 1} to measure its roughness, got "
            f"{rows} x {cols}; give model= (and reference_length=) instead"
        )
    small = _axis_increments(grid, SMALL_LAGS)
    h_small = float(np.clip(0.5 * (small[0][2] + small[1][2]), 0.02, 0.98))
    ratio, h_large = PRIOR_ROUGHNESS_RATIO, None
    if min(rows, cols) > max(LARGE_LAGS):
        large = _axis_increments(grid, LARGE_LAGS)
        h_large = float(np.clip(0.5 * (large[0][2] + large[1][2]), 0.02, 0.98))
        octaves = math.log2(_centre(large[0][0]) / _centre(small[0][0]))
        measured = ((1.0 - h_small) / (1.0 - h_large)) ** (1.0 / octaves)
        ratio = max(min(measured, PRIOR_ROUGHNESS_RATIO), MIN_ROUGHNESS_RATIO)
    if subgrid_hurst is not None:
        hurst = check_number("subgrid_hurst", subgrid_hurst, 0.0, 1.0, lo_open=True, hi_open=True)
        source = "subgrid_hurst"
    else:
        below = math.log2(_centre(small[0][0]) * math.sqrt(factor))
        hurst = min(1.0 - (1.0 - h_small) * ratio**below, MAX_SUBGRID_HURST)
        source = "default"
    coarse_variance = 0.5 * sum(math.pi / 2 * float(means[0]) ** 2 for _, means, _ in small)
    sigma = _calibrate_sigma(grid, factor, hurst, coarse_variance, condition, net)
    return SubgridModel(
        model=FBS(hurst, sigma),
        reference_length=_cell_size(grid),
        source=source,
        coarse_hurst=h_small,
        large_lag_hurst=h_large,
        roughness_ratio=float(ratio),
    )


#: Coarse cells on a side of the windows where :func:`_calibrate_sigma` measures.
PROBE_UNITS = 48


def _calibrate_sigma(grid, factor, hurst, coarse_variance, condition, net):
    """Sigma of ``FBS(hurst, sigma)`` (L = the coarse cell) that gives the refined DEM the
    terrain's increment variance at one fine pixel (see :func:`subgrid_model`).

    Both variances at one fine pixel are measured on probes, the mean over x and y of
    ``mean((f(x + 1) - f(x))^2)``: ``P(C)`` on the central ``PROBE_UNITS`` cells of the coarse
    DEM (missing cells filled), and the detail of the generator with sigma = 1, seed 0, on
    ``PROBE_UNITS`` cells of its own world (its small scales do not depend on the world's
    size). The detail gets at least a tenth of the target.
    """
    from ..generation.geometry import resolve_geometry
    from ..generation.terrain import generate_array

    w = weights(condition, factor)
    point_variance = coarse_variance / float(_block_variogram(hurst, factor, [1.0])[0])
    target = point_variance * factor ** (-2.0 * hurst)
    coarse, _ = _fill_missing(grid.heights)
    r0 = max(0, (coarse.shape[0] - PROBE_UNITS) // 2)
    c0 = max(0, (coarse.shape[1] - PROBE_UNITS) // 2)
    probe = coarse[r0 : r0 + PROBE_UNITS, c0 : c0 + PROBE_UNITS]
    smooth = apply_axis(apply_axis(extend(extend(probe, 1, HALO, HALO), 0, HALO, HALO), 1, w), 0, w)
    units = PROBE_UNITS + 2 * HALO
    size = _fine_count(units, factor, condition)
    geometry = resolve_geometry((size, size), reference_length=float(factor), pixel_size=1.0)
    z = generate_array(FBS(hurst, 1.0), geometry, seed=0, net=net, dtype="float64")
    zb = block_reduce(z, condition, factor)
    detail = z - apply_axis(apply_axis(extend(extend(zb, 1, HALO, HALO), 0, HALO, HALO), 1, w), 0, w)[:size, :size]
    inner = detail[HALO * factor : -HALO * factor, HALO * factor : -HALO * factor]
    unit = _lag1_variance(inner)
    wanted = max(target - _lag1_variance(smooth), 0.1 * target)
    return math.sqrt(wanted / unit) if unit > 0 and wanted > 0 else 1e-12


def _lag1_variance(h):
    return 0.5 * (float(np.mean(np.square(np.diff(h, axis=1)))) + float(np.mean(np.square(np.diff(h, axis=0)))))


def _cell_size(grid):
    return math.sqrt(grid.pixel_size[0] * grid.pixel_size[1])


# --- input ---------------------------------------------------------------------------------


def _check_factor(factor):
    return check_int("factor", factor, minimum=2)


def _coarse_grid(dem, pixel_size):
    from ..grid import as_grid

    grid = as_grid(dem, pixel_size=pixel_size)
    if grid.units != "m":
        raise AnisoterrainError(
            "pixel_size is required: the dem has no pixel size (no coordinates, attributes or sidecar); "
            "give pixel_size=(dx, dy) in meters"
        )
    rows, cols = grid.shape
    if rows < 2 or cols < 2:
        raise AnisoterrainError(f"dem must be at least 2 x 2, got shape {grid.shape}")
    if grid.step[0] < 0:
        raise AnisoterrainError("dem must have x increasing with the column (not mirrored east-west)")
    return grid


def _digest(heights):
    """sha256 of the coarse heights as float64 (C order, NaN canonical): what the output
    records so that :func:`refine_from_attrs` refines the same input."""
    values = np.ascontiguousarray(heights, dtype=np.float64)
    values = np.where(np.isfinite(values), values, np.nan)
    return hashlib.sha256(values.tobytes()).hexdigest()


def _fill_missing(heights):
    """The heights with every missing cell set to its nearest present one (for the smooth part
    only: the missing blocks are NaN in the output)."""
    missing = ~np.isfinite(heights)
    values = np.asarray(heights, dtype=np.float64)
    if not missing.any():
        return values, None
    from scipy.ndimage import distance_transform_edt

    _, (ri, ci) = distance_transform_edt(missing, return_indices=True)
    return values[ri, ci], missing


# --- the refinement plan ---------------------------------------------------------------------


@dataclasses.dataclass(frozen=True, eq=False)
class _Plan:
    """Everything a window of the refined DEM needs (small: the coarse grid and the model)."""

    coarse: np.ndarray  # float64, missing cells filled
    missing: np.ndarray | None  # coarse mask or None
    factor: int
    condition: str
    chosen: SubgridModel
    geometry: Geometry  # the fine lattice of Z
    seed: int
    net: str
    dtype: str
    shape: tuple  # fine (rows, cols)

    @property
    def units(self):
        return self.coarse.shape


def _fine_count(units, factor, condition):
    return units * factor if condition == "mean" else (units - 1) * factor + 1


def _plan(grid, factor, chosen, *, seed, condition, net, dtype):
    from ..generation.geometry import resolve_geometry
    from ..generation.terrain import generate_array

    rows, cols = grid.shape
    shape = (_fine_count(rows, factor, condition), _fine_count(cols, factor, condition))
    fine_pixel = _cell_size(grid) / factor
    geometry = resolve_geometry(shape, reference_length=chosen.reference_length, pixel_size=fine_pixel)
    # Validate model and net now (on a 1 x 1 window) rather than inside a worker.
    generate_array(chosen.model, geometry.part(0, 0, 1, 1), seed=seed, net=net, dtype="float64")
    coarse, missing = _fill_missing(grid.heights)
    return _Plan(coarse, missing, factor, condition, chosen, geometry, seed, net, dtype, shape)


def _span(start, count, factor, units):
    """Units [i0, i1) that hold fine samples [start, start + count), and [u0, u1): those
    widened by the halo, cut at the grid's ends."""
    i0, i1 = start // factor, (start + count - 1) // factor + 1
    return i0, i1, max(i0 - HALO, 0), min(i1 + HALO, units)


def _window(plan: _Plan, row0, col0, rows, cols, threads=None):
    """Fine samples [row0, row0 + rows) x [col0, col0 + cols) of the refined DEM."""
    from ..generation.terrain import generate_array

    f, cond = plan.factor, plan.condition
    i0y, i1y, u0y, u1y = _span(row0, rows, f, plan.units[0])
    i0x, i1x, u0x, u1x = _span(col0, cols, f, plan.units[1])
    # Z over the units [u0, u1): their blocks (mean) or the samples up to their last node (point).
    zrows = _fine_count(u1y - u0y, f, cond)
    zcols = _fine_count(u1x - u0x, f, cond)
    part = plan.geometry.part(u0y * f, u0x * f, zrows, zcols)
    z = generate_array(plan.chosen.model, part, seed=plan.seed, net=plan.net, dtype="float64", threads=threads)
    residual = plan.coarse[u0y:u1y, u0x:u1x] - block_reduce(z, cond, f)
    residual = extend(residual, 1, u0x - (i0x - HALO), (i1x + HALO) - u1x)
    residual = extend(residual, 0, u0y - (i0y - HALO), (i1y + HALO) - u1y)
    w = weights(cond, f)
    # `residual` now holds the units i0 - 2 .. i1 + 2 along both axes.
    smooth = apply_axis(apply_axis(residual, 1, w), 0, w)
    r_off, c_off = row0 - i0y * f, col0 - i0x * f
    out = smooth[r_off : r_off + rows, c_off : c_off + cols]
    zr, zc = row0 - u0y * f, col0 - u0x * f
    out += z[zr : zr + rows, zc : zc + cols]
    if plan.missing is not None:
        mask = _fine_mask(plan.missing, f, cond, row0, col0, rows, cols)
        out[mask] = np.nan
    return out.astype(plan.dtype, copy=False)


def _fine_mask(missing, factor, condition, row0, col0, rows, cols):
    """Where the fine window lies in a missing coarse cell (mean) or nearest to a missing
    coarse node (point)."""
    r = np.arange(row0, row0 + rows)
    c = np.arange(col0, col0 + cols)
    if condition == "mean":
        ri, ci = r // factor, c // factor
    else:
        ri, ci = (2 * r + factor) // (2 * factor), (2 * c + factor) // (2 * factor)
        ri, ci = np.minimum(ri, missing.shape[0] - 1), np.minimum(ci, missing.shape[1] - 1)
    return missing[np.ix_(ri, ci)]


# --- the public API ----------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class RefineSpec(Options):
    """How :func:`refine` makes the detail below a coarse DEM's cells.

    Parameters
    ----------
    model : Model, optional
        The model of the detail (any :class:`anisoterrain.models.Model`, e.g. one fitted on a
        high-resolution DEM of similar terrain); its sigma is the increment deviation at
        ``reference_length``. Anisotropic models (CFBS) give detail along their own axes.
    subgrid_hurst : float, optional
        Without ``model``: the H of the detail, in (0, 1), with sigma from the coarse DEM
        (:func:`subgrid_model`). Neither: H from the coarse DEM's small lags and the prior.
    condition : {"mean", "point"}
        "mean": each coarse cell is the mean of its F x F block (the output is ``(rows F, cols
        F)`` with the same outer bounds, pixel-is-area). "point": the coarse values are samples
        at the nodes, kept exactly (the output is ``((rows - 1) F + 1, (cols - 1) F + 1)``
        with the same first and last nodes).
    reference_length : float, optional
        With ``model``: its reference length L, meters (> 0; default the coarse cell,
        ``sqrt(dx dy)``).
    net : {"triangle", "quad", "diamond-square"}
        The MPD net of the unconditional field (ignored by a CFBS).
    dtype : {"float32", "float64"}
        The output type (the computation is float64).

    Examples
    --------
    >>> RefineSpec(subgrid_hurst=0.8, condition="point").condition
    'point'
    >>> RefineSpec(subgrid_hurst=1.5)
    Traceback (most recent call last):
    ...
    anisoterrain.AnisoterrainError: subgrid_hurst must be a finite number in (0, 1), got 1.5
    """

    model: Model | None = None
    subgrid_hurst: float | None = None
    condition: str = "mean"
    reference_length: float | None = None
    net: str = "triangle"
    dtype: str = "float32"

    rules: ClassVar[Mapping[str, Rule]] = {
        "condition": Choice(CONDITIONS),
        "dtype": Choice(_DTYPES),
        "net": Choice(tuple(NETS)),
        "subgrid_hurst": Real(Bounds(0.0, 1.0, lo_open=True, hi_open=True), optional=True),
        "reference_length": Real(LENGTH, " (meters)", optional=True),
    }

    def _check_together(self):
        if self.model is None:
            if self.reference_length is not None:
                raise AnisoterrainError(
                    f"reference_length must be None without model= (it is the coarse cell), got {self.reference_length!r}"
                )
            return
        if not isinstance(self.model, Model):
            raise AnisoterrainError(
                f"model must be an anisoterrain model (FBS, CFBS, ...), got {type(self.model).__name__}"
            )
        if self.subgrid_hurst is not None:
            raise AnisoterrainError(f"subgrid_hurst must be None when model is given, got {self.subgrid_hurst!r}")


def _prepare(dem, factor, *, seed, spec, pixel_size):
    """The coarse grid and the plan of a refinement (``spec`` a :class:`RefineSpec`)."""
    grid = _coarse_grid(dem, pixel_size)
    factor = _check_factor(factor)
    seed = check_seed(seed)
    _check_fits(grid.shape, factor, spec)
    if spec.model is not None:
        length = _cell_size(grid) if spec.reference_length is None else spec.reference_length
        chosen = SubgridModel(spec.model, length, "model")
    else:
        chosen = _measure(grid, factor, spec.subgrid_hurst, spec.condition, spec.net)
    return grid, _plan(grid, factor, chosen, seed=seed, condition=spec.condition, net=spec.net, dtype=spec.dtype)


def refine(dem, factor, *, seed, spec=None, pixel_size=None, window=None, threads=None, **keywords):
    r"""Refine a coarse DEM by ``factor`` with fractal detail coherent with its cells.

    Parameters
    ----------
    dem : Grid, ndarray, numpy.ma.MaskedArray, xarray.DataArray, str or PathLike
        The coarse DEM, read by :func:`anisoterrain.grid.as_grid` (a file by
        :func:`anisoterrain.io.read_dem`); it must have a pixel size (coordinates, attributes,
        a sidecar, or ``pixel_size``) and x increasing with the column. NaN (nodata, masked)
        cells stay NaN in their blocks and nowhere else.
    factor : int
        F >= 2: the output has F times the resolution along each axis.
    seed : int
        Seed of the detail, in [0, 2^64).
    spec : RefineSpec, optional
        The detail: its ``model`` (or ``subgrid_hurst``, or neither: from the coarse DEM), the
        ``condition`` ("mean" or "point"), the model's ``reference_length``, the ``net`` and the
        output ``dtype`` (:class:`RefineSpec`).
    pixel_size : float or (float, float), optional
        ``(dx, dy)`` of the coarse DEM in meters, for inputs without one.
    window : (row, col, rows, cols), optional
        Compute only this part of the fine grid; it equals the same part of the whole.
    threads : int, optional
        Worker threads of the generator; never changes the result.
    **keywords
        The fields of ``spec``, for a call without it (``refine(dem, 4, seed=1,
        subgrid_hurst=0.8)``, as in earlier releases); not together with ``spec``.

    Returns
    -------
    xarray.DataArray
        The fine DEM, dims ``("y", "x")`` with the input's orientation, coordinates (the
        input's CRS units: degrees for a geographic grid) and attributes that record how it was
        made (:func:`refine_from_attrs` refines again from them).

    Raises
    ------
    ValueError
        A factor that is not an integer >= 2, a DEM without pixel size or mirrored, a bad
        model, seed, condition, dtype or window, or ``spec`` together with its keywords.

    Notes
    -----
    The detail is generated on a square lattice of spacing ``sqrt(dx dy) / F``; a coarse DEM
    with non-square pixels gets it stretched by ``sqrt(dx / dy)`` along x (and the inverse
    along y).

    Examples
    --------
    >>> import numpy as np, anisoterrain as at
    >>> coarse = at.generate(at.FBS(0.5, sigma=20.0), 33, seed=1, pixel_size=30.0)
    >>> fine = at.refine(coarse, 4, seed=2, spec=at.RefineSpec(dtype="float64"))
    >>> fine.shape, fine.attrs["refine_model_source"]
    ((132, 132), 'default')
    >>> from anisoterrain.refine import block_mean
    >>> bool(np.allclose(block_mean(fine.values, 4), coarse.values, atol=1e-9))
    True
    >>> bool((at.refine(coarse, 4, seed=2, dtype="float64") == fine).all())
    True
    """
    spec = take(RefineSpec, spec, keywords, name="spec", function="refine")
    refuse_unknown("refine", keywords)
    grid, plan = _prepare(dem, factor, seed=seed, spec=spec, pixel_size=pixel_size)
    return _compute(grid, plan, window, threads)


#: Bytes per node of the calibration probe (the detail, its block means, the smooth part and
#: the generator's temporaries, all float64).
PROBE_BYTES_PER_NODE = 5 * 8


def _check_fits(shape, factor, spec):
    """Refuse, before anything is computed, a refinement whose calibration probe (when the model
    is measured) does not fit in memory; the output is checked where it is allocated."""
    if spec.model is None:
        probe = _fine_count(PROBE_UNITS + 2 * HALO, factor, spec.condition)
        check_memory(
            float(probe) ** 2 * PROBE_BYTES_PER_NODE,
            f"calibrating the detail of a refinement by factor {factor} (a {probe} x {probe} probe)",
            "use a smaller factor, or give the detail's model (--model, or model= of RefineSpec)",
        )


def _compute(grid, plan, window, threads):
    win = _check_window(window, plan.shape)
    row0, col0, rows, cols = win
    # The output; the bands' temporaries are bounded.
    check_memory(
        1.1 * rows * cols * np.dtype(plan.dtype).itemsize,
        f"a {rows} x {cols} {plan.dtype} refined DEM",
        "refine it in chunks instead (--chunk on the command line, refine_dask in Python)",
    )
    out = np.empty((rows, cols), dtype=plan.dtype)
    band = max(plan.factor, (BAND_POINTS // max(cols, 1)) // plan.factor * plan.factor)
    starts = [row0] + list(range((row0 // band + 1) * band, row0 + rows, band))
    stops = starts[1:] + [row0 + rows]

    for start, stop in zip(starts, stops):
        out[start - row0 : stop - row0] = _window(plan, start, col0, stop - start, cols, threads=threads)
    return _dataarray(out, grid, plan, win)


def _check_window(window, shape):
    if window is None:
        return (0, 0) + tuple(shape)
    try:
        win = tuple(check_int("window", v) for v in window)
    except TypeError:
        raise AnisoterrainError(f"window must be (row, col, rows, cols), got {window!r}") from None
    if len(win) != 4 or win[2] < 1 or win[3] < 1:
        raise AnisoterrainError(f"window must be (row, col, rows, cols) with rows, cols >= 1, got {window!r}")
    if win[0] < 0 or win[1] < 0 or win[0] + win[2] > shape[0] or win[1] + win[3] > shape[1]:
        raise AnisoterrainError(f"window must lie inside the refined DEM of shape {tuple(shape)}, got {window!r}")
    return win


def _fine_coordinates(coord, factor, condition, start, count):
    """Coordinates of fine samples [start, start + count) along an axis of coarse ``coord``."""
    coord = np.asarray(coord, dtype=np.float64)
    step = coord[1] - coord[0]
    index = np.arange(start, start + count, dtype=np.float64)
    if condition == "mean":
        return coord[0] + ((index + 0.5) / factor - 0.5) * step
    return coord[0] + index / factor * step


def _dataarray(heights, grid, plan, win):
    row0, col0, rows, cols = win
    f, cond = plan.factor, plan.condition
    return xr.DataArray(
        heights,
        dims=("y", "x"),
        coords={
            "y": _fine_coordinates(grid.y, f, cond, row0, rows),
            "x": _fine_coordinates(grid.x, f, cond, col0, cols),
        },
        name="height",
        attrs=_attrs(grid, plan, win),
    )


def _attrs(grid, plan, win):
    from .._shared.version import __version__

    chosen = plan.chosen
    attrs = {
        "refine_factor": int(plan.factor),
        "refine_condition": plan.condition,
        "refine_model_source": chosen.source,
        "model": chosen.model.name,
        "model_params": json.dumps(chosen.model.params()),
        "reference_length_m": float(chosen.reference_length),
        "seed": int(plan.seed),
        "net": plan.net,
        "dtype": plan.dtype,
        "shape": list(plan.shape),
        "window": list(win),
        "coarse_shape": list(grid.shape),
        "coarse_sha256": _digest(grid.heights),
        "coarse_hurst": "none" if chosen.coarse_hurst is None else float(chosen.coarse_hurst),
        "large_lag_hurst": "none" if chosen.large_lag_hurst is None else float(chosen.large_lag_hurst),
        "roughness_ratio": "none" if chosen.roughness_ratio is None else float(chosen.roughness_ratio),
        "units": "m",
        "anisoterrain_version": __version__,
    }
    if grid.crs:
        attrs["crs"] = grid.crs
    if not grid.geographic:
        attrs["pixel_size"] = grid.pixel_size[0] / plan.factor
        if grid.pixel_size[1] != grid.pixel_size[0]:
            attrs["pixel_size_y"] = grid.pixel_size[1] / plan.factor
    return attrs


def refine_from_attrs(dem, attrs, **overrides):
    """Refine ``dem`` again as recorded in the attributes of an output of :func:`refine`.

    ``dem`` must be the same coarse DEM (its heights' sha256 is checked); ``overrides``
    replace ``window``, ``dtype`` or ``threads``.

    >>> import anisoterrain as at
    >>> coarse = at.generate(at.FBS(0.5, sigma=20.0), 17, seed=1, pixel_size=30.0)
    >>> fine = at.refine(coarse, 2, seed=3)
    >>> bool((refine_from_attrs(coarse, fine.attrs, window=(4, 4, 6, 6)) == fine[4:10, 4:10]).all())
    True
    """
    attrs = dict(getattr(attrs, "attrs", attrs))
    unknown = set(overrides) - {"window", "dtype", "threads"}
    if unknown:
        raise AnisoterrainError(f"overrides must be window, dtype or threads, got {sorted(unknown)}")
    try:
        model = model_from_dict(json.loads(attrs["model_params"]))
        chosen = SubgridModel(
            model,
            float(attrs["reference_length_m"]),
            attrs["refine_model_source"],
            *(
                None if attrs[k] == "none" else float(attrs[k])
                for k in ("coarse_hurst", "large_lag_hurst", "roughness_ratio")
            ),
        )
        factor, condition = int(attrs["refine_factor"]), attrs["refine_condition"]
        kwargs = dict(seed=int(attrs["seed"]), net=attrs["net"], dtype=overrides.get("dtype", attrs["dtype"]))
        digest = attrs["coarse_sha256"]
    except KeyError as missing:
        raise AnisoterrainError(f"these attributes were not written by anisoterrain.refine: no {missing}") from None
    grid = _coarse_grid(dem, None)
    if _digest(grid.heights) != digest:
        raise AnisoterrainError("dem must be the coarse DEM these attributes were refined from (its sha256 differs)")
    check_choice("dtype", kwargs["dtype"], _DTYPES)
    plan = _plan(grid, factor, chosen, condition=condition, **kwargs)
    return _compute(grid, plan, overrides.get("window"), overrides.get("threads"))


def refine_dask(dem, factor, *, chunks, seed, spec=None, pixel_size=None, **keywords):
    """Like :func:`refine`, lazily: a DataArray backed by Dask, one window per chunk.

    Parameters
    ----------
    chunks : int or (rows, cols)
        Chunk size in fine points. Computed with any scheduler, the result has the same bits
        as :func:`refine` with the same arguments.

    Other parameters are those of :func:`refine` (``spec``, a :class:`RefineSpec`, or its
    fields as keywords).

    Examples
    --------
    >>> import anisoterrain as at
    >>> coarse = at.generate(at.FBS(0.5, sigma=20.0), 17, seed=1, pixel_size=30.0)
    >>> lazy = at.refine_dask(coarse, 4, chunks=24, seed=3)
    >>> bool((lazy.compute() == at.refine(coarse, 4, seed=3)).all())
    True
    """
    from .._shared.dask import require
    from ..generation.terrain import _chunk_sizes

    spec = take(RefineSpec, spec, keywords, name="spec", function="refine_dask")
    refuse_unknown("refine_dask", keywords)
    da = require("dask.array", "chunked refinement")
    grid, plan = _prepare(dem, factor, seed=seed, spec=spec, pixel_size=pixel_size)
    sizes = _chunk_sizes(chunks, plan.geometry)
    lazy = da.map_blocks(
        functools.partial(_chunk, plan=plan),
        chunks=sizes,
        dtype=plan.dtype,
        meta=np.empty((0, 0), dtype=plan.dtype),
    )
    win = (0, 0) + tuple(plan.shape)
    return _dataarray(lazy, grid, plan, win)


def _chunk(block_info=None, *, plan):
    (r0, r1), (c0, c1) = block_info[None]["array-location"]
    return _window(plan, r0, c0, r1 - r0, c1 - c0, threads=1)


def block_mean(fine, factor):
    """The ``factor x factor`` block means of a 2-D array whose sides are multiples of it
    (NaN where a block holds a NaN).

    >>> block_mean(np.arange(16.0).reshape(4, 4), 2).tolist()
    [[2.5, 4.5], [10.5, 12.5]]
    """
    fine = np.asarray(fine, dtype=np.float64)
    factor = check_int("factor", factor, minimum=1)
    rows, cols = fine.shape[0] // factor, fine.shape[1] // factor
    if rows * factor != fine.shape[0] or cols * factor != fine.shape[1]:
        raise AnisoterrainError(f"fine must have sides that are multiples of factor {factor}, got shape {fine.shape}")
    return fine.reshape(rows, factor, cols, factor).mean(axis=(1, 3))
