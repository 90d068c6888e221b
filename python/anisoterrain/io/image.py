"""Images that are not DEMs: a Dataset of several variables (a SAR image), and RGB pictures.

- :func:`write_dataset` / :func:`read_dataset`: the 2D variables of an :class:`xarray.Dataset`
  as the bands of one GeoTIFF (``.tif``, ``.tiff``; see
  :func:`~anisoterrain.io.geotiff.write_geotiff_bands`) or as the variables of a NetCDF-4 file
  (``.nc``, h5netcdf engine). Both keep the attributes as JSON (the ``ANISOTERRAIN_ATTRS`` tag or
  attribute), so reading gives back the same numbers, lists and strings.
- :func:`write_rgb_png`: an ``(rows, cols, 3)`` array as an 8-bit RGB PNG (three channels, no
  alpha) through Pillow, with a ``Description`` text chunk.

Every output is written atomically (:func:`anisoterrain.io.atomic_outputs`).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .._shared.errors import AnisoterrainError
from ._atomic import atomic_outputs
from ._raster import attrs_to_json
from .geotiff import ATTRS_TAG, read_geotiff_bands, write_geotiff_bands

__all__ = ["DATASET_FORMATS", "read_dataset", "write_dataset", "write_rgb_png"]

#: Extensions :func:`write_dataset` and :func:`read_dataset` take, and their format.
DATASET_FORMATS = {".tif": "GeoTIFF", ".tiff": "GeoTIFF", ".nc": "NetCDF-4"}


def _dataset_format(path):
    ext = Path(path).suffix.lower()
    if ext not in DATASET_FORMATS:
        supported = ", ".join(DATASET_FORMATS)
        raise AnisoterrainError(f"unsupported extension {ext or '(none)'!r} for {path}; use one of {supported}")
    return DATASET_FORMATS[ext]


def write_dataset(path, ds, *, variables=None, crs=None, force=False):
    """Write the 2D variables of ``ds`` to a multi-band GeoTIFF or a NetCDF-4 file, by extension.

    Parameters
    ----------
    path : str or Path
        ``.tif``/``.tiff`` (float32 bands, see
        :func:`~anisoterrain.io.geotiff.write_geotiff_bands`) or ``.nc`` (the variables as they
        are, h5netcdf engine; needs ``h5netcdf``, in the ``dask`` extra).
    ds : xarray.Dataset
    variables : sequence of str, optional
        The variables to write, in band order (default: all).
    crs : str, optional
        CRS of map coordinates (dims ``("y", "x")``); stored by both formats.
    force : bool
        Replace an existing file.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    if _dataset_format(path) == "GeoTIFF":
        return write_geotiff_bands(path, ds, variables=variables, crs=crs, force=force)
    from .netcdf_zarr import _netcdf_value, _require, netcdf_encoding, store_netcdf

    _require("h5netcdf")
    out = ds if variables is None else ds[list(variables)]
    attrs = dict(out.attrs)
    if crs is not None:
        attrs["crs"] = str(crs)
    stored = {key: _netcdf_value(value) for key, value in json.loads(attrs_to_json(attrs)).items()}
    stored[ATTRS_TAG] = attrs_to_json(attrs)
    out = _with_grid_mapping(out.copy(), crs if crs is not None else attrs.get("crs"))
    out.attrs = stored
    with atomic_outputs([path], force=force) as (tmp,):
        store_netcdf(tmp, out, netcdf_encoding(out))
    return Path(path)


def _with_grid_mapping(ds, crs):
    """``ds`` with the CF grid mapping of ``crs`` (a ``spatial_ref`` variable named by every (y, x)
    variable's ``grid_mapping``) and CF x/y attributes, so GIS tools place it; unchanged without a CRS
    or without (y, x) dims."""
    if not crs or not {"y", "x"} <= set(ds.dims):
        return ds
    from .netcdf_zarr import GRID_MAPPING, _cf_crs, _coordinate_attrs, _grid_mapping_attrs

    cf = _cf_crs(crs)
    ds = ds.assign_coords({GRID_MAPPING: ((), np.int32(0), _grid_mapping_attrs(cf))})
    x_attrs, y_attrs = _coordinate_attrs(cf)
    ds = ds.assign_coords(x=("x", ds["x"].values, x_attrs), y=("y", ds["y"].values, y_attrs))
    for name in ds.data_vars:
        if ds[name].dims == ("y", "x"):
            ds[name].attrs["grid_mapping"] = GRID_MAPPING
    return ds


def read_dataset(path):
    """Read a file of :func:`write_dataset` into an :class:`xarray.Dataset` (loaded into memory).

    The attributes come back as they were written (from their JSON copy); a file from another
    tool keeps its own attributes.
    """
    if _dataset_format(path) == "GeoTIFF":
        return read_geotiff_bands(path)
    import xarray as xr

    from .netcdf_zarr import _require

    _require("h5netcdf")
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        out = ds.load()
    if ATTRS_TAG in out.attrs:
        out.attrs = json.loads(out.attrs[ATTRS_TAG])
    return out


def write_rgb_png(path, rgb, *, description=None, force=False):
    """Write an ``(rows, cols, 3)`` RGB array (uint8, or floats in [0, 1]) as an 8-bit RGB PNG.

    Parameters
    ----------
    path : str or Path
        The output ``.png``.
    rgb : array_like (rows, cols, 3)
        Row 0 is the top of the picture.
    description : str, optional
        Stored in the PNG's ``Description`` text chunk.
    force : bool
        Replace an existing file.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    from PIL import Image
    from PIL.PngImagePlugin import PngInfo

    rgb = np.asarray(rgb)
    if rgb.ndim != 3 or rgb.shape[2] != 3:
        raise AnisoterrainError(f"rgb must have shape (rows, cols, 3), got {rgb.shape}")
    if rgb.dtype != np.uint8:
        rgb = np.rint(np.clip(np.asarray(rgb, dtype=np.float64), 0.0, 1.0) * 255).astype(np.uint8)
    info = PngInfo()
    if description:
        info.add_text("Description", description)
    with atomic_outputs([path], force=force) as (tmp,):
        Image.fromarray(np.ascontiguousarray(rgb)).save(tmp, format="PNG", pnginfo=info)
    return Path(path)
