"""A new terrain like a DEM: the model the DEM's increments prefer, on the DEM's grid, at its amplitude.

:func:`generate_like` fits the DEM (by default every candidate model of
:func:`anisoterrain.fit.fit_best`, the best by BIC, over lags from one pixel to a tenth of the DEM's
smaller side, the scales a like must keep, :func:`like_lags`) and generates a terrain of that model with the DEM's pixel
size and the fit's reference length, at the fitted amplitude: the fitted sigma at the DEM's own pixel
size is used as it is, so the slopes and the semivariogram are the model's, not a rescaling's
(``match_range=True`` maps the heights linearly onto the DEM's height range instead, as earlier
releases did). By default (``amplitude="centred"``) one gain, close to 1, then centres the like's
semivariogram on the DEM's, in log over lags spaced four per octave from one pixel to a tenth of the
smaller side (:func:`calibration_lags`): a finite field's variogram level wanders from seed to seed,
and the rank transform and the intermittent amplitude below move it too; ``amplitude="fitted"``
keeps the fitted level as it is. The gain is reported (``variogram_gain``). The terrain is laid on the DEM's grid: the same shape, coordinates (hence extent and
transform), CRS and orientation (the model's azimuths are world azimuths, so a north-up DEM gets a
north-up terrain with its ridges the same way), with the DEM's nodata points left as nodata.

The default generator, ``method="fourier"`` (:mod:`anisoterrain.generation.fourier`), gives every
model a smooth power spectrum fitted to its increment variance: no ridges locked on the grid's axes
(the sums of 1-D processes of a CFBS or Bands and the square lattice of midpoint displacement put
their slope power on a few lines of the spectrum, :func:`anisoterrain.analysis.plaid.plaid_index`).

A stationary Gaussian field has no landscape-scale shape of its own: its hypsometry and its relief
are a matter of chance, far wider from seed to seed than between real landscapes. So the like keeps
the DEM's **trend**, its heights smoothed by a Gaussian of standard deviation ``trend_length``
(:data:`TREND_FRACTION` of the smaller side by default; NaN-aware), and generates everything else:
the fitted field's power spectrum is multiplied by ``1 - exp(-|k|^2 s^2)``, the complement in power
of the smoothing's ``exp(-|k|^2 s^2)``, so trend plus field has the model's spectrum at every scale
where the model matches the DEM. ``trend_length=0`` gives a fully new, stationary terrain.

A DEM whose increments are heavy-tailed (cliffs among flats: the Gaussianity ratio kappa of its
residual's increments at one pixel below
:data:`~anisoterrain.generation.intermittency.KAPPA_THRESHOLD`) gets **intermittent roughness** by
default (``intermittency="auto"``): the generated part times a smooth log-normal amplitude whose
sigma_g gives the like the DEM's kappa at the same mean squared increment
(:mod:`anisoterrain.generation.intermittency`, docs/real-dems.md#intermittent-roughness).

A DEM whose pixels are not square (a geographic DEM, say) is generated on square pixels of the
smaller side covering the same extent and read at the DEM's nodes by linear interpolation along
the longer side (:func:`scipy.ndimage.map_coordinates`, order 1): the generators lay out
square pixels only, and a model fitted in metric coordinates must keep its metric anisotropy.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .._shared.errors import AnisoterrainError
from .._shared.options import Bounds, Choice, Options, Real, Rule, take

__all__ = [
    "TREND_FRACTION",
    "LikeSpec",
    "calibration_lags",
    "erode_like",
    "generate_like",
    "like_fit",
    "like_lags",
    "like_trend",
]

#: The default trend length as a fraction of the DEM's smaller side.
TREND_FRACTION = 1 / 64
#: The longest lag of the like's fit, as a fraction of the DEM's smaller side.
LIKE_MAX_LAG_FRACTION = 0.1
#: The shortest longest lag of the like's fit, in pixels, on a DEM whose tenth is shorter: each of the fit's
#: 36 directions has three lattice lags from 12 pixels on (tests/test_like.py). Shorter than the estimator's
#: default floor (32 pixels): on a small DEM that floor is a third of the side, far past the scales a like keeps.
LIKE_MIN_LONGEST_PX = 16
#: Steps of the gain that centres a like's semivariogram on the DEM's.
CALIBRATION_STEPS = 4
#: Lags per octave at which the gain compares the semivariograms.
CALIBRATION_PER_OCTAVE = 4


@dataclass(frozen=True, eq=False)
class LikeSpec(Options):
    """How :func:`generate_like` makes its terrain.

    Parameters
    ----------
    method : str
        Generation method of :func:`anisoterrain.generate`; "fourier" (any model, smooth spectrum)
        by default.
    dtype : {"float32", "float64"}
    keep_nodata : bool
        Leave the DEM's nodata points as NaN in the new terrain.
    match_range : bool
        Map the heights linearly onto the DEM's height range (the fitted amplitude is then lost).
    trend_length : float, optional
        Standard deviation, in the DEM's unit (meters), of the Gaussian smoothing whose result is kept
        as the like's trend (>= 0; 0: no trend); by default :data:`TREND_FRACTION` of the smaller side
        with method "fourier", none with the others (which cannot leave the trend's scales out).
    residual_distribution : bool
        With a trend: give the generated part the marginal distribution of the DEM's residual
        (heights minus trend) by a rank transform (:func:`_anamorphosis`), so that the like's
        height distribution, and with it its hypsometric integral, follows the DEM's.
    intermittency : {"auto", "off", "on"}
        Multiply the generated part by a smooth log-normal amplitude field
        (:mod:`anisoterrain.generation.intermittency`) whose sigma_g gives the like the DEM's Gaussianity
        ratio kappa at one pixel, at the same variogram: "auto" when the DEM's kappa is below
        :data:`~anisoterrain.generation.intermittency.KAPPA_THRESHOLD` (heavy-tailed increments), "on"
        whatever it is, "off" never.
    amplitude : {"centred", "fitted"}
        "centred": the fitted amplitude times one gain that centres the like's semivariogram on the
        DEM's in log over :func:`calibration_lags`; "fitted": the fitted amplitude as it is.
    """

    method: str = "fourier"
    dtype: str = "float32"
    keep_nodata: bool = True
    match_range: bool = False
    trend_length: float | None = None
    residual_distribution: bool = True
    intermittency: str = "auto"
    amplitude: str = "centred"

    rules: ClassVar[Mapping[str, Rule]] = {
        "dtype": Choice(("float32", "float64")),
        "intermittency": Choice(("auto", "off", "on")),
        "amplitude": Choice(("centred", "fitted")),
        "trend_length": Real(Bounds(0.0, math.inf), " (meters)", optional=True),
    }

    def _check_together(self):
        from ..generation.methods import METHODS

        Choice(tuple(METHODS)).check("method", self.method)
        if self.method != "fourier" and self.trend_length:
            raise AnisoterrainError(f"trend_length must be 0 unless method is 'fourier', got {self.trend_length!r}")


def like_trend(grid, length):
    """The DEM's heights smoothed by a Gaussian of standard deviation ``length`` (in its unit), NaN-aware
    (the smoothing of the valid heights over the smoothing of the valid mask), on its grid."""
    from scipy.ndimage import gaussian_filter

    heights = np.asarray(grid.heights, dtype=float)
    valid = np.isfinite(heights)
    dx, dy = grid.pixel_size
    sigma = (length / dy, length / dx)
    top = gaussian_filter(np.where(valid, heights, 0.0), sigma, mode="reflect")
    weight = gaussian_filter(valid.astype(float), sigma, mode="reflect")
    return np.where(weight > 1e-6, top / np.maximum(weight, 1e-6), np.nan)


def like_lags(pixel, longest):
    """The lags of the like's fit (up to a tenth of the smaller side, or :data:`LIKE_MIN_LONGEST_PX` on a small
    DEM): every whole pixel from 1 to 7 (where the slopes are decided, so
    they weigh in the fit as the short-lag regime does in a slope map), then 8 log-spaced lags from
    8 pixels to ``longest`` (in the unit of ``pixel``)."""
    knee = min(8.0 * pixel, longest)
    short = np.arange(1, int(knee / pixel)) * pixel
    return np.unique(np.concatenate([short, np.geomspace(knee, longest, 8)]))


def calibration_lags(shape):
    """The lags (whole pixels) at which a like's semivariogram is centred on its DEM's: from 1 to a tenth
    of the smaller side of ``shape``, :data:`CALIBRATION_PER_OCTAVE` per octave (every octave weighs the
    same, as in the fit's log-log plot; the many long lags of a linear spacing, whose level wanders most
    from seed to seed, would decide it otherwise)."""
    longest = max(min(shape) // 10, 1)
    count = CALIBRATION_PER_OCTAVE * max(int(math.ceil(math.log2(longest))), 1) + 1
    return np.unique(np.round(np.geomspace(1.0, longest, count)).astype(int))


def like_fit(grid, model=None, threads=None, fit_options=None):
    """The fit :func:`generate_like` generates from: ``model`` itself when it is a FitResult, else the fit of
    ``grid`` (a Grid) over :func:`like_lags` without standard errors, the best of the candidates by BIC
    (:func:`anisoterrain.fit.fit_best`) for "auto" or None. ``fit_options``: as :func:`anisoterrain.fit`'s."""
    fit_options = {} if fit_options is None else fit_options
    from ..fit.choice import fit_best
    from ..fit.engine import FitResult, fit

    if isinstance(model, FitResult):
        return model
    if fit_options.get("options") is None:
        fit_options.setdefault("blocks", 0)  # the standard errors are not needed here
        if fit_options.get("lags") is None:
            px = min(grid.pixel_size)
            side = min(grid.shape[0] * grid.pixel_size[1], grid.shape[1] * grid.pixel_size[0])
            # a tenth of the side, but no shorter than LIKE_MIN_LONGEST_PX (every azimuth needs its lags)
            longest = max(LIKE_MAX_LAG_FRACTION * side, min(LIKE_MIN_LONGEST_PX * px, side / 2))
            fit_options["lags"] = like_lags(px, longest)
        # L at the lag window's middle, the fit's default for every family closed under a change of L; an
        # AFBF's scan of L is skipped (the like is generated at the L it was fitted at either way)
        fit_options.setdefault(
            "reference_length", float(np.sqrt(np.min(fit_options["lags"]) * np.max(fit_options["lags"])))
        )
    if model is None or (isinstance(model, str) and model.lower() == "auto"):
        return fit_best(grid, threads=threads, **fit_options)
    return fit(grid, model, threads=threads, **fit_options)


def _field_on_grid(grid, fitted, seed, spec, trend_length, threads):
    """The generated heights on the DEM's nodes and storage orientation (float64), without trend."""
    from ..generation.fourier import fourier_field
    from ..generation.terrain import GenerationSpec, generate

    rows, cols = grid.shape
    dx, dy = grid.pixel_size
    size = min(dx, dy)
    fine = (int(math.ceil((rows - 1) * dy / size - 1e-9)) + 1, int(math.ceil((cols - 1) * dx / size - 1e-9)) + 1)
    if spec.method == "fourier":
        highpass = trend_length / size if trend_length else None
        heights = fourier_field(
            fitted.model, fine, fitted.reference_length / size, seed=seed, highpass=highpass, threads=threads
        )
    else:
        generation = GenerationSpec(
            method=spec.method, pixel_size=size, dtype="float64", reference_length=fitted.reference_length
        )
        heights = generate(fitted.model, fine, seed=seed, spec=generation, threads=threads).values
    # row index along +y, column index along +x (world directions)
    if fine != (rows, cols):
        from scipy.ndimage import map_coordinates

        r, c = np.meshgrid(np.arange(rows) * (dy / size), np.arange(cols) * (dx / size), indexing="ij")
        heights = map_coordinates(heights, [np.minimum(r, fine[0] - 1), np.minimum(c, fine[1] - 1)], order=1)
    sx, sy = grid.step
    if sy < 0:  # the DEM's rows run toward -y (north-up): so must the new terrain's
        heights = heights[::-1]
    if sx < 0:
        heights = heights[:, ::-1]
    return np.array(heights, dtype=np.float64)


def _composed(grid, field, trend, valid, spec):
    """The like's heights from the generated ``field``: on the ``trend`` (None: none) and, with
    ``spec.residual_distribution``, mapped by rank onto the DEM's heights; else moved to the DEM's mean."""
    if trend is not None:
        trend = np.where(np.isfinite(trend), trend, np.nanmean(trend))
        heights = field - field[valid].mean() + trend
        if spec.residual_distribution:
            heights = _anamorphosis(heights, np.asarray(grid.heights, dtype=float), valid)
        return heights
    return field + (float(np.nanmean(grid.heights)) - field[valid].mean())


def _intermittent(grid, field, residual, spec, seed):
    """``field``, the generated part, multiplied around its mean by the amplitude field fitted to the DEM's
    ``residual`` (its heights minus the trend the like keeps;
    :func:`~anisoterrain.generation.intermittency.fit_intermittency`, ``spec.intermittency``), and the fit
    (an :class:`~anisoterrain.generation.intermittency.Intermittency`; sigma 0: ``field`` as it is)."""
    from ..generation.intermittency import amplitude_field, fit_intermittency

    fitted = fit_intermittency(residual, grid.pixel_size, spec.intermittency)
    if fitted.sigma > 0:
        dx, dy = grid.pixel_size
        amplitude = amplitude_field(field.shape, fitted.sigma, (fitted.length / dy, fitted.length / dx), seed=seed)
        field = (field - field.mean()) * amplitude
    return field, fitted


def _centring_gain(grid, field, kept, spec):
    """The gain of ``field`` that centres the finished like's semivariogram (:func:`_composed`, ``kept`` the
    pair ``(trend or None, valid)``) on the DEM's in log over :func:`calibration_lags`: with ``spec.amplitude``
    "centred", :data:`CALIBRATION_STEPS` steps of
    :func:`~anisoterrain.generation.intermittency.variogram_gain` (the rank transform of :func:`_composed`
    moves the level a little at each); 1 with "fitted"."""
    from ..generation.intermittency import variogram_gain

    gain = 1.0
    if spec.amplitude == "centred":
        trend, valid = kept
        dem, lags = np.asarray(grid.heights, dtype=float), calibration_lags(grid.shape)
        for _ in range(CALIBRATION_STEPS):
            like = np.where(valid, _composed(grid, gain * field, trend, valid, spec), np.nan)
            gain *= variogram_gain(like, dem, lags)
    return gain


def _finished(grid, field, kept, spec, seed):
    """The like's heights from ``field``, the generated part: with the intermittent amplitude
    (:func:`_intermittent`) and the centring gain (:func:`_centring_gain`), composed on the ``kept`` trend
    (:func:`_composed`). Returns the heights and the attributes: ``amplitude``, ``intermittency`` ("on" or
    "off", and the mode), ``intermittency_sigma``, ``intermittency_length`` (meters), ``variogram_gain``
    and ``increment_kappa`` (the residual's, at one pixel)."""
    trend, valid = kept
    dem = np.asarray(grid.heights, dtype=float)
    field, fitted = _intermittent(grid, field, dem if trend is None else dem - trend, spec, seed)
    gain = _centring_gain(grid, field, kept, spec)
    attrs = {
        "amplitude": "fitted" if spec.amplitude == "fitted" else "fitted, centred on the DEM's semivariogram",
        "intermittency": f"{'on' if fitted.sigma > 0 else 'off'} ({spec.intermittency})",
        "intermittency_sigma": fitted.sigma,
        "intermittency_length": fitted.length,
        "variogram_gain": gain,
        "increment_kappa": fitted.kappa,
    }
    return _composed(grid, gain * field, trend, valid, spec), attrs


def _anamorphosis(heights, residual, valid):
    """``heights`` mapped by rank onto the distribution of the DEM's ``residual`` (its valid points):
    the generated field keeps its order (hence its ridges and valleys) and takes the residual's
    marginal distribution (a Gaussian anamorphosis, Chiles & Delfiner 2012, section 6.2)."""
    target = np.sort(residual[np.isfinite(residual) & valid])
    out = heights.copy()
    order = np.argsort(heights[valid], kind="stable")
    ranks = np.empty(order.size)
    ranks[order] = (np.arange(order.size) + 0.5) / order.size
    out[valid] = np.quantile(target, ranks) if target.size != order.size else target[np.argsort(order)]
    return out


def _matched_range(heights, grid, valid):
    """The linear map of ``heights`` onto the DEM's height range, clipped so the range is exactly the DEM's."""
    lo, hi = float(np.nanmin(grid.heights)), float(np.nanmax(grid.heights))
    glo, ghi = float(heights[valid].min()), float(heights[valid].max())
    heights = np.clip(lo + (heights - glo) * ((hi - lo) / (ghi - glo)), lo, hi)
    heights[np.unravel_index(np.argmax(np.where(valid, heights, -np.inf)), heights.shape)] = hi
    return heights


def generate_like(dem, model=None, *, seed, spec=None, threads=None, **keywords):
    """A new terrain like ``dem``: its preferred model at the fitted amplitude, on its grid, with its trend.

    Parameters
    ----------
    dem : Grid, ndarray, xarray.DataArray, str or PathLike
        The DEM to imitate, read once by :func:`anisoterrain.grid.as_grid` (a Grid is used as
        it is) and fitted as :func:`anisoterrain.fit` fits it.
    model : str, Model class, FitResult or None
        "auto" or None: the best of :data:`anisoterrain.fit.DEFAULT_CANDIDATES` by BIC
        (:func:`anisoterrain.fit.fit_best`); a model's name ("cfbs", "fbs", "scale-break", ...) to
        force it; or the result of an earlier fit of this DEM (then nothing is fitted again).
    seed : int
        Seed of the new terrain.
    spec : LikeSpec, optional
        ``method``, ``dtype``, ``keep_nodata``, ``match_range``, ``trend_length``, ``amplitude``, ...
        (:class:`LikeSpec`), or those as keywords.
    threads : int, optional
    **keywords
        The fields of ``spec``; the others go to :func:`anisoterrain.fit`: ``options`` (a
        :class:`~anisoterrain.fit.FitOptions`) or its fields ``lags`` (default: :func:`like_lags` up
        to a tenth of the smaller side), ``directions``, ... (``blocks`` defaults to 0 here), and ``pixel_size``.

    Returns
    -------
    xarray.DataArray
        The DEM's dims and coordinates, its ``crs`` attribute; attributes ``model``, ``model_params``,
        ``reference_length``, ``units``, ``seed``, ``method``, ``like`` (the source), ``fit_rms``,
        ``amplitude`` ("fitted", "fitted, centred on the DEM's semivariogram" or "matched to the DEM's
        height range"), ``variogram_gain``, ``trend_length``, the intermittency's attributes and, for a
        chosen model, ``model_choice`` (JSON of every candidate's criteria).

    Examples
    --------
    >>> import anisoterrain as at
    >>> dem = at.generate(at.FBS(0.7), 129, seed=1, method="stein", relief=50.0)
    >>> new = at.generate_like(dem, "fbs", seed=2, trend_length=0, amplitude="fitted")
    >>> new.shape == dem.shape, new.attrs["amplitude"]
    (True, 'fitted')
    >>> bool(at.generate_like(dem, "fbs", seed=2, match_range=True).max() == dem.max())
    True
    """
    from ..grid import as_grid

    spec = take(LikeSpec, spec, keywords, name="spec", function="generate_like")
    grid = as_grid(dem, pixel_size=keywords.pop("pixel_size", None))
    fitted = like_fit(grid, model, threads, keywords)
    trend_length = spec.trend_length
    if trend_length is None:
        side = min(grid.shape[0] * grid.pixel_size[1], grid.shape[1] * grid.pixel_size[0])
        trend_length = TREND_FRACTION * side if spec.method == "fourier" else 0.0
    field = _field_on_grid(grid, fitted, seed, spec, trend_length, threads)
    valid = ~grid.missing if spec.keep_nodata else np.ones(grid.shape, dtype=bool)
    trend = like_trend(grid, trend_length) if trend_length else None
    heights, mixture = _finished(grid, field, (trend, valid), spec, seed)
    amplitude = mixture.pop("amplitude")
    if spec.match_range:
        heights = _matched_range(heights, grid, valid)
    if spec.keep_nodata:
        heights[~valid] = np.nan
    attrs = {
        "model": fitted.model.name,
        "model_params": json.dumps(fitted.model.params()),
        "reference_length": float(fitted.reference_length),
        "units": grid.units,
        "seed": int(seed),
        "method": spec.method,
        "like": _source_name(dem, grid),
        "fit_rms": float(fitted.rms),
        "amplitude": "matched to the DEM's height range" if spec.match_range else amplitude,
        "trend_length": float(trend_length),
        **mixture,
    }
    if fitted.choice is not None:
        attrs["model_choice"] = json.dumps(fitted.choice.to_dict())
    return _laid_on(dem, grid, heights.astype(spec.dtype), attrs)


def _laid_on(dem, grid, heights, attrs):
    """The new heights as a DataArray on the DEM's grid: a DataArray, a file or a Grid lends its
    dims, coordinates and georeferencing (not its generation attributes, which do not describe
    this terrain); an array, the coordinates of its grid."""
    import xarray as xr

    template = dem if isinstance(dem, xr.DataArray) else None if isinstance(dem, np.ndarray) else grid.to_dataarray()
    if template is not None and template.coords:
        keep = {k: v for k, v in template.attrs.items() if k in ("crs", "pixel_size", "pixel_size_y")}
        return xr.DataArray(
            heights,
            dims=template.dims,
            coords={d: template[d] for d in template.dims if d in template.coords},
            name=template.name or "height",
            attrs={**keep, **attrs},
        )
    return xr.DataArray(heights, dims=("y", "x"), coords={"y": grid.y, "x": grid.x}, name="height", attrs=attrs)


def _source_name(dem, grid):
    """What the terrain is like: the DEM's file, else its name, else "array"."""
    if isinstance(dem, (str, bytes, os.PathLike)):
        return os.fspath(dem)
    name = (grid.source or grid.name) if dem is grid else getattr(dem, "name", None)
    return str(name) if name is not None else "array"


def erode_like(terrain, dem, spec=None, *, progress=False, threads=None):
    """A terrain of :func:`generate_like` eroded like ``dem``'s landforms, in ``dem``'s height range.

    The spec's concavity ``m / n``, which the eroded channels reach at steady state, is set to the
    slope-area concavity that :func:`anisoterrain.landforms.landform_metrics` measures on ``dem``
    (:meth:`~anisoterrain.landforms.ErosionSpec.with_concavity`, which keeps the incision rate at
    1 km^2); a DEM whose concavity cannot be measured, or is outside (0, 1], keeps the spec's own.
    The eroded heights are then mapped linearly back onto the DEM's height range, as
    :func:`generate_like` maps the generated ones (slopes, areas and lengths keep their ratios: the
    concavity, Hack's exponent and the hypsometry are unchanged).

    Parameters
    ----------
    terrain : xarray.DataArray
        The result of :func:`generate_like` for ``dem``.
    dem : Grid, ndarray, xarray.DataArray, str or PathLike
        The DEM imitated.
    spec : ErosionSpec, str or None
        Parameters or a preset's name (:data:`anisoterrain.landforms.erosion.PRESETS`); by default
        :class:`~anisoterrain.landforms.ErosionSpec`'s.

    Returns
    -------
    xarray.DataArray
        ``terrain`` eroded, with the attributes of both and ``erosion_concavity_source``: the DEM's
        measured concavity, or ``"spec"``.
    """
    from ..grid import as_grid
    from ..landforms.erosion import ErosionSpec, erode, preset
    from ..landforms.metrics import landform_metrics

    grid = as_grid(dem)
    base = preset(spec) if isinstance(spec, str) else ErosionSpec() if spec is None else spec
    concavity = landform_metrics(grid, bootstrap=0).concavity
    measured = concavity is not None and 0.0 < concavity <= 1.0
    shaped = base.with_concavity(concavity) if measured else base
    eroded = erode(terrain, shaped, progress=progress, threads=threads, dtype="float64")
    heights = eroded.values
    lo, hi = float(np.nanmin(grid.heights)), float(np.nanmax(grid.heights))
    elo, ehi = float(heights.min()), float(heights.max())
    if not ehi > elo:
        raise AnisoterrainError("the eroded terrain is flat: nothing to map onto the DEM's height range")
    heights = np.clip(lo + (heights - elo) * ((hi - lo) / (ehi - elo)), lo, hi)
    out = eroded.copy(data=heights.astype(terrain.dtype))
    out.attrs.update(terrain.attrs)
    out.attrs["erosion"] = eroded.attrs["erosion"]
    out.attrs["erosion_concavity_source"] = float(concavity) if measured else "spec"
    if isinstance(spec, str):
        out.attrs["erosion_preset"] = spec
    return out
