"""A new terrain like a DEM: the model fitted to it, on the DEM's grid, in its height range.

:func:`generate_like` fits a model to the DEM (:func:`anisoterrain.fit`), generates a terrain
of that model with the DEM's pixel size and the fit's reference length, and lays it on the
DEM's grid: the same shape, coordinates (hence extent and transform), CRS and orientation
(the model's azimuths are world azimuths, so a north-up DEM gets a north-up terrain with its
ridges the same way), rescaled linearly to the DEM's height range, with the DEM's nodata
points left as nodata.

A DEM whose pixels are not square (a geographic DEM, say) is generated on square pixels of the
smaller side covering the same extent and read at the DEM's nodes by linear interpolation along
the longer side (:func:`scipy.ndimage.map_coordinates`, order 1): the generators lay out
square pixels only, and a model fitted in metric coordinates must keep its metric anisotropy.
"""

from __future__ import annotations

import json
import math
import os

import numpy as np

from .._shared.errors import AnisoterrainError

__all__ = ["erode_like", "generate_like"]


def generate_like(
    dem, model=None, *, seed, method="mpd", dtype="float32", keep_nodata=True, threads=None, **fit_options
):
    """A new terrain like ``dem``: its fitted model, grid, CRS and height range.

    Parameters
    ----------
    dem : Grid, ndarray, xarray.DataArray, str or PathLike
        The DEM to imitate, read once by :func:`anisoterrain.grid.as_grid` (a Grid is used as
        it is) and fitted as :func:`anisoterrain.fit` fits it.
    model : str, Model class, FitResult or None
        The model to fit ("cfbs" when None, or "fbs", ...), or the result of an earlier
        :func:`anisoterrain.fit` of this DEM (then nothing is fitted again).
    seed : int
        Seed of the new terrain.
    method : str
        Generation method of :func:`anisoterrain.generate` ("mpd", "exact" for a CFBS,
        "stein" for an FBS, "spectral").
    dtype : {"float32", "float64"}
    keep_nodata : bool
        Leave the DEM's nodata points as NaN in the new terrain.
    threads : int, optional
    **fit_options
        Passed to :func:`anisoterrain.fit`: ``options`` (a :class:`~anisoterrain.fit.FitOptions`)
        or its fields ``lags``, ``directions``, ... (``blocks`` defaults to 0 here: no standard
        errors), and ``pixel_size``.

    Returns
    -------
    xarray.DataArray
        The DEM's dims and coordinates, its ``crs`` attribute, heights spanning the DEM's
        range; attributes ``model``, ``model_params``, ``reference_length``, ``units``,
        ``seed``, ``method``, ``like`` (the source) and ``fit_rms``.

    Examples
    --------
    >>> import anisoterrain as at
    >>> dem = at.generate(at.CFBS(0.3, 0.7, azimuth=30.0), 129, seed=1, method="exact", relief=50.0)
    >>> new = at.generate_like(dem, seed=2)
    >>> new.shape == dem.shape, bool(new.min() == dem.min() and new.max() == dem.max())
    (True, True)
    """
    from ..fit.engine import FitResult, fit
    from ..generation.terrain import GenerationSpec, generate
    from ..grid import as_grid

    grid = as_grid(dem, pixel_size=fit_options.pop("pixel_size", None))
    if fit_options.get("options") is None:
        fit_options.setdefault("blocks", 0)  # the standard errors are not needed here
    fitted = (
        model
        if isinstance(model, FitResult)
        else fit(grid, "cfbs" if model is None else model, threads=threads, **fit_options)
    )
    rows, cols = grid.shape
    dx, dy = grid.pixel_size
    size = min(dx, dy)
    fine = (int(math.ceil((rows - 1) * dy / size - 1e-9)) + 1, int(math.ceil((cols - 1) * dx / size - 1e-9)) + 1)
    spec = GenerationSpec(method=method, pixel_size=size, dtype="float64", reference_length=fitted.reference_length)
    terrain = generate(fitted.model, fine, seed=seed, spec=spec, threads=threads)
    heights = terrain.values  # row index along +y, column index along +x (world directions)
    if fine != (rows, cols):
        from scipy.ndimage import map_coordinates

        r, c = np.meshgrid(np.arange(rows) * (dy / size), np.arange(cols) * (dx / size), indexing="ij")
        heights = map_coordinates(heights, [np.minimum(r, fine[0] - 1), np.minimum(c, fine[1] - 1)], order=1)
    sx, sy = grid.step
    if sy < 0:  # the DEM's rows run toward -y (north-up): so must the new terrain's
        heights = heights[::-1]
    if sx < 0:
        heights = heights[:, ::-1]
    heights = np.array(heights, dtype=np.float64)
    valid = ~grid.missing if keep_nodata else np.ones(grid.shape, dtype=bool)
    lo, hi = float(np.nanmin(grid.heights)), float(np.nanmax(grid.heights))
    glo, ghi = float(heights[valid].min()), float(heights[valid].max())
    # The linear map onto [lo, hi], clipped against rounding so the range is exactly the DEM's.
    heights = np.clip(lo + (heights - glo) * ((hi - lo) / (ghi - glo)), lo, hi)
    heights[np.unravel_index(np.argmax(np.where(valid, heights, -np.inf)), heights.shape)] = hi
    if keep_nodata:
        heights[~valid] = np.nan
    heights = heights.astype(dtype)

    attrs = {
        "model": fitted.model.name,
        "model_params": json.dumps(fitted.model.params()),
        "reference_length": float(fitted.reference_length),
        "units": grid.units,
        "seed": int(seed),
        "method": method,
        "like": _source_name(dem, grid),
        "fit_rms": float(fitted.rms),
    }
    return _laid_on(dem, grid, heights, attrs)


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
