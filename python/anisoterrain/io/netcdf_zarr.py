"""NetCDF-4 (``.nc``, xarray with the h5netcdf engine) and Zarr (``.zarr``) stores.

Both hold one variable (``height`` by default) with dims ``("y", "x")``, its coordinates in
meters (``units`` attributes on them), rows in the order of increasing y exactly as
:func:`anisoterrain.generate` returns them, and the generation attributes on the variable
(``crs`` too when given). NetCDF attributes can only be strings, numbers and lists of
numbers, so any other value is stored as JSON text. Zarr attributes are JSON already.

Zarr is written in format 2 with consolidated metadata by default (read by every Zarr library,
GDAL and ``xarray.open_zarr`` without a warning), chunked (1024 x 1024 by default), NaN where
no window was written. :class:`ZarrWriter` creates the store's metadata and coordinates first
and then writes windows straight into the array, so a terrain bigger than memory streams into
it; :func:`read_zarr` returns a Dask-backed (lazy) DataArray.

References
----------
NetCDF Climate and Forecast (CF) Conventions 1.11; Zarr storage specification, version 2.
"""

from __future__ import annotations

import dataclasses
import numbers

import numpy as np

from .._dask import is_dask_array, require
from ._atomic import atomic_outputs
from ._raster import plain_attrs, raster_from_input, to_dataarray
from ._stream import WindowWriter, store_into

__all__ = ["write_netcdf", "read_netcdf", "ZarrWriter", "write_zarr", "read_zarr"]


def _require(module):
    return require(module, "this format")


def _netcdf_value(value):
    import json

    if isinstance(value, (str, numbers.Real)) and not isinstance(value, bool):
        return value
    if (
        isinstance(value, list)
        and value
        and all(isinstance(v, numbers.Real) and not isinstance(v, bool) for v in value)
    ):
        return np.asarray(value)
    return json.dumps(value)


def _dataset(raster):
    """The one-variable Dataset of ``raster`` (attrs include ``crs`` when there is one)."""
    return to_dataarray(raster).to_dataset(name=raster.name)


def write_netcdf(path, raster, *, force=False, complevel=4):
    """Write a NetCDF-4 file (h5netcdf engine, zlib level ``complevel``, 0 for none)."""
    _require("h5netcdf")
    if not (isinstance(complevel, int) and 0 <= complevel <= 9):
        raise ValueError(f"complevel must be an integer in [0, 9], got {complevel!r}")
    ds = _dataset(raster)
    var = ds[raster.name]
    var.attrs = {key: _netcdf_value(value) for key, value in plain_attrs(var.attrs).items()}
    encoding = {raster.name: {"zlib": True, "complevel": complevel} if complevel else {}}
    with atomic_outputs([path], force=force) as (tmp,):
        ds.to_netcdf(tmp, engine="h5netcdf", encoding=encoding)


def _the_variable(ds, path):
    """``height``, or the only 2D variable of ``ds``, with its dims named ("y", "x")."""
    if "height" in ds.data_vars:
        var = ds["height"]
    else:
        candidates = [v for v in ds.data_vars.values() if v.ndim == 2]
        if len(candidates) != 1:
            raise ValueError(
                f"{path}: expected a 'height' variable or a single 2D variable, found {list(ds.data_vars)}"
            )
        var = candidates[0]
    if var.ndim != 2:
        raise ValueError(f"{path}: variable {var.name!r} is not 2D (dims {var.dims})")
    if tuple(var.dims) != ("y", "x"):
        var = var.rename(dict(zip(var.dims, ("y", "x"), strict=True)))
    return var


def _raster_from_xarray(var):
    """A Raster from a stored variable; its JSON-text attributes stay text."""
    return raster_from_input(var, pixel_size=None if "x" in var.coords else var.attrs.get("pixel_size", 1.0))


def read_netcdf(path):
    """Read a NetCDF file into a :class:`Raster` (loaded into memory)."""
    import xarray as xr

    _require("h5netcdf")
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        var = _the_variable(ds, path).load()
    return _raster_from_xarray(var)


class ZarrWriter(WindowWriter):
    """Stream windows into a chunked Zarr store (NaN where nothing was written).

    Parameters
    ----------
    path : str or Path
        The output ``.zarr`` directory.
    grid : Raster
        Geometry, attributes and CRS; only the shape and dtype of ``grid.heights`` are used.
    force : bool
        Replace an existing store.
    chunks : (int, int), optional
        Chunk shape (default 1024 x 1024, clipped to the raster). Windows aligned with the
        chunks can be written by several processes at once; others must be written one at a time.
    zarr_format : {2, 3}
        Zarr format (default 2).
    dtype : str, optional
        Sample type (default: that of ``grid.heights``).
    """

    concurrent_windows = True

    def __init__(self, path, grid, *, force=False, chunks=None, zarr_format=2, dtype=None):
        if dtype is not None:
            grid = grid.template(dtype)
        if zarr_format not in (2, 3):
            raise ValueError(f"zarr_format must be 2 or 3, got {zarr_format!r}")
        if chunks is None:
            chunks = (1024, 1024)
        try:
            chunks = tuple(min(int(c), n) for c, n in zip(chunks, grid.shape, strict=True))
        except (TypeError, ValueError):
            raise ValueError(f"chunks must be (rows, cols), got {chunks!r}") from None
        if min(chunks) < 1:
            raise ValueError(f"chunks must be positive, got {chunks!r}")
        self.chunks, self._format, self._array = chunks, zarr_format, None
        super().__init__(path, grid, force=force)

    def _open(self, temp_path):
        _require("zarr")
        dask_array = _require("dask.array")
        grid = self.grid
        lazy = dask_array.full(
            grid.shape, np.nan if self.dtype.kind == "f" else 0, dtype=self.dtype, chunks=self.chunks
        )
        template = dataclasses.replace(grid, heights=lazy)
        encoding = {grid.name: {"chunks": self.chunks}}
        if self.dtype.kind == "f":
            encoding[grid.name]["_FillValue"] = np.nan
        _dataset(template).to_zarr(
            temp_path,
            mode="w-",
            compute=False,
            zarr_format=self._format,
            consolidated=self._format == 2,
            encoding=encoding,
        )
        import zarr

        self._array = zarr.open_group(str(temp_path), mode="r+", zarr_format=self._format)[grid.name]

    def _write(self, row0, col0, block):
        rows, cols = block.shape
        self._array[row0 : row0 + rows, col0 : col0 + cols] = block

    def _finish(self):
        self._array = None

    def _discard(self):
        self._array = None


def write_zarr(path, raster, *, force=False, chunks=None, zarr_format=2):
    """Write a Zarr store (all of it through :class:`ZarrWriter`; Dask heights chunk by chunk)."""
    if chunks is None and is_dask_array(raster.heights):
        chunks = tuple(c[0] for c in raster.heights.chunks)
    with ZarrWriter(path, raster.template(), force=force, chunks=chunks, zarr_format=zarr_format) as writer:
        store_into(writer, raster.heights)


def read_zarr(path):
    """Open a Zarr store lazily into a :class:`Raster` whose heights are a Dask array."""
    import xarray as xr

    _require("zarr")
    ds = xr.open_zarr(path)
    return _raster_from_xarray(_the_variable(ds, path))
