"""NetCDF-4 (``.nc``, xarray with the h5netcdf engine) and Zarr (``.zarr``) stores, CF-1.8.

Both hold one variable (``height`` by default) with dims ``("y", "x")`` and rows in the order
of increasing y, exactly as :func:`anisoterrain.generate` returns them, laid out by the CF
conventions so that GDAL, rioxarray and other CF readers place the grid:

* global ``Conventions = "CF-1.8"`` (``"CF-1.9"`` for unsigned integer samples, labels and codes,
  which CF allows from version 1.9 on);
* ``x`` and ``y`` with ``standard_name`` (``projection_x_coordinate`` / ``projection_y_coordinate``,
  or ``longitude`` / ``latitude`` in a geographic CRS), ``long_name``, ``units`` and ``axis``;
* with a CRS, a scalar grid-mapping variable ``spatial_ref`` named by the height's
  ``grid_mapping`` attribute, holding the CF mapping parameters of :meth:`pyproj.crs.CRS.to_cf`
  (``grid_mapping_name``, ellipsoid, projection parameters), ``crs_wkt`` and GDAL's
  ``spatial_ref`` (the same WKT);
* the height with ``units`` (``m`` unless its attributes say otherwise), ``standard_name =
  surface_altitude`` and ``long_name``, and the generation attributes (``crs`` too), which
  :func:`anisoterrain.regenerate` reads. NetCDF attributes can only be strings, numbers and
  lists of numbers, so any other value is stored as JSON text; Zarr attributes are JSON already.

The global attribute ``anisoterrain_cf_attributes`` names the height attributes the writer
added for CF, so that reading gives back exactly the attributes that were written. Files
written before these conventions (bare coordinates, a ``crs`` attribute) are read the same way;
a file from another tool gets its CRS from its grid mapping's ``crs_wkt`` or ``spatial_ref``.

Zarr is written in format 2 with consolidated metadata by default (read by every Zarr library,
GDAL and ``xarray.open_zarr`` without a warning), chunked (1024 x 1024 by default), NaN where
no window was written. :class:`ZarrWriter` creates the store's metadata and coordinates first
and then writes windows straight into the array, so a terrain bigger than memory streams into
it; :func:`read_zarr` returns a Dask-backed (lazy) DataArray.

References
----------
NetCDF Climate and Forecast (CF) Metadata Conventions, version 1.8 (sections 4.1, 4.2, 5.6 and
appendix F, grid mappings); GDAL netCDF driver, "Georeference"; Zarr storage specification,
version 2.
"""

from __future__ import annotations

import contextlib
import contextvars
import dataclasses
import json
import numbers
from typing import ClassVar

import numpy as np

from .._shared.dask import is_dask_array, require
from .._shared.errors import AnisoterrainError
from ._atomic import atomic_outputs, write_bytes
from ._raster import plain_attrs, raster_from_input, to_dataarray
from ._stream import WindowWriter, store_into

__all__ = ["ZarrWriter", "missing_chunks_allowed", "read_netcdf", "read_zarr", "write_netcdf", "write_zarr"]


def _require(module):
    return require(module, "this format")


def _netcdf_value(value):
    if isinstance(value, (str, numbers.Real)) and not isinstance(value, bool):
        return value
    if (
        isinstance(value, list)
        and value
        and all(isinstance(v, numbers.Real) and not isinstance(v, bool) for v in value)
    ):
        return np.asarray(value)
    return json.dumps(value)


#: The CF version the files follow; the grid-mapping variable's name (the one GDAL and rioxarray use).
CONVENTIONS = "CF-1.8"
GRID_MAPPING = "spatial_ref"
#: Global attribute: the height attributes added for CF (space-separated), dropped on reading.
CF_ADDED = "anisoterrain_cf_attributes"
_HEIGHT_CF = {"units": "m", "standard_name": "surface_altitude", "long_name": "terrain height"}
_CF_UNITS = {"metre": "m", "foot": "ft", "US survey foot": "US_survey_foot"}


def _cf_crs(crs):
    """A :class:`pyproj.crs.CRS` from any CRS text, or a ValueError naming it."""
    pyproj = _require("pyproj")
    try:
        return pyproj.CRS.from_user_input(crs)
    except pyproj.exceptions.CRSError as error:
        raise AnisoterrainError(
            f"crs must be a coordinate reference system PROJ reads, got {crs!r} ({error})"
        ) from None


def _grid_mapping_attrs(crs):
    """The CF grid-mapping attributes of ``crs`` (``crs_wkt`` and GDAL's ``spatial_ref`` included)."""
    attrs = {key: list(value) if isinstance(value, tuple) else value for key, value in crs.to_cf().items()}
    attrs.setdefault("crs_wkt", crs.to_wkt())
    attrs["spatial_ref"] = attrs["crs_wkt"]
    attrs["long_name"] = crs.name
    return attrs


def _coordinate_attrs(crs):
    """The CF attributes of ``x`` and ``y``: geographic degrees, or projected in the CRS's unit."""
    if crs is not None and crs.is_geographic:
        return (
            {"standard_name": "longitude", "long_name": "longitude", "units": "degrees_east", "axis": "X"},
            {"standard_name": "latitude", "long_name": "latitude", "units": "degrees_north", "axis": "Y"},
        )
    unit = "m"
    if crs is not None and crs.axis_info:
        unit = _CF_UNITS.get(crs.axis_info[0].unit_name, crs.axis_info[0].unit_name)
    x = {"standard_name": "projection_x_coordinate", "long_name": "x coordinate of projection"}
    y = {"standard_name": "projection_y_coordinate", "long_name": "y coordinate of projection"}
    return {**x, "units": unit, "axis": "X"}, {**y, "units": unit, "axis": "Y"}


def _dataset(raster, value=lambda v: v, defaults=None):
    """The CF-1.8 Dataset of ``raster``: its variable, x and y, and the grid mapping when there is a CRS.

    ``value`` converts each attribute of the height (``_netcdf_value`` for NetCDF). ``defaults``: the
    CF attributes added to the variable when its own attributes lack them (a height's by default:
    units m, standard_name surface_altitude; a layer that is not a height brings its own).
    """
    from .._shared.version import __version__

    crs = _cf_crs(raster.crs) if raster.crs else None
    var = to_dataarray(raster)
    attrs = plain_attrs(var.attrs)
    defaults = _HEIGHT_CF if defaults is None else defaults
    added = {key: text for key, text in defaults.items() if key not in attrs}
    if crs is not None and "grid_mapping" not in attrs:
        added["grid_mapping"] = GRID_MAPPING
        var = var.assign_coords({GRID_MAPPING: ((), np.int32(0), _grid_mapping_attrs(crs))})
    var.attrs = {key: value(item) for key, item in {**attrs, **added}.items()}
    x_attrs, y_attrs = _coordinate_attrs(crs)
    var = var.assign_coords(x=("x", var["x"].values, x_attrs), y=("y", var["y"].values, y_attrs))
    ds = var.to_dataset(name=raster.name)
    ds.attrs = {
        # Unsigned integers (labels, codes) are CF from version 1.9 on (section 2.2).
        "Conventions": "CF-1.9" if np.dtype(raster.heights.dtype).kind == "u" else CONVENTIONS,
        "title": f"{raster.attrs.get('model', 'terrain')} {raster.name} written by anisoterrain",
        "source": f"anisoterrain {__version__}",
        "history": f"written by anisoterrain {__version__}",
        CF_ADDED: " ".join(sorted(added)),
    }
    return ds


#: Encoding that keeps ``_FillValue`` off the coordinates (CF 2.5.1: coordinates have no missing values).
_COORD_ENCODING = {"x": {"_FillValue": None}, "y": {"_FillValue": None}}


#: NetCDF compression: zlib level 1 with byte shuffle in 1024 x 1024 chunks: faster than zlib level 4
#: without shuffle and smaller on terrain heights (the shuffle groups the bytes of the exponents);
#: standard NetCDF-4 filters that GDAL, xarray and netCDF4 read.
NETCDF_COMPLEVEL = 1
NETCDF_CHUNK = 1024


def netcdf_encoding(ds, complevel=NETCDF_COMPLEVEL):
    """The encoding of every 2D data variable of ``ds``: zlib ``complevel`` (0: none), shuffle, chunks."""
    encoding = {}
    for name, var in ds.data_vars.items():
        if var.ndim != 2 or not complevel:
            continue
        chunks = tuple(min(NETCDF_CHUNK, n) for n in var.shape)
        encoding[name] = {"zlib": True, "complevel": complevel, "shuffle": True, "chunksizes": chunks}
    return encoding


def store_netcdf(tmp, ds, encoding=None):
    """Write ``ds`` as NetCDF-4 to the new file ``tmp``: built in memory by h5netcdf, then written
    with every write checked (:func:`~anisoterrain.io._atomic.write_bytes`).

    xarray and h5netcdf write the structure (dimensions, coordinates, attributes, the grid
    mapping, each variable declared with its chunks and filters); the chunks of every deflated
    variable are then compressed on a thread pool and stored as they are
    (:class:`~anisoterrain.io._hdf5_chunks.ChunkWriter`), which HDF5 would do on one thread.

    HDF5 writing straight to a full disk fails inside its own flush, with a RuntimeError from
    h5py at close (or a crash when the half-closed file is collected); in memory it cannot fail
    that way, and the one checked write names the disk's error.
    """
    import io

    from xarray.backends import H5NetCDFStore

    from ._hdf5_chunks import ChunkWriter

    buffer = io.BytesIO()
    store = H5NetCDFStore.open(buffer, mode="w")
    try:
        writer = ChunkWriter()
        ds.dump_to_store(store, writer=writer, encoding=encoding)
        writer.sync()
    finally:
        store.close()
    write_bytes(tmp, buffer.getbuffer())


def write_netcdf(path, raster, *, force=False, complevel=NETCDF_COMPLEVEL):
    """Write a NetCDF-4 file (h5netcdf engine; zlib level ``complevel`` with shuffle in 1024 x 1024
    chunks, 0 for none)."""
    _write_netcdf(path, raster, force=force, complevel=complevel)


def _write_netcdf(path, raster, *, force=False, complevel=NETCDF_COMPLEVEL, defaults=None):
    """:func:`write_netcdf`, with the CF ``defaults`` of :func:`_dataset`. CF flag values
    (``flag_values``) are stored in the variable's own type, as CF 3.5 asks."""
    _require("h5netcdf")
    if not (isinstance(complevel, int) and 0 <= complevel <= 9):
        raise AnisoterrainError(f"complevel must be an integer in [0, 9], got {complevel!r}")
    ds = _dataset(raster, _netcdf_value, defaults)
    var = ds[raster.name]
    if "flag_values" in var.attrs:
        var.attrs["flag_values"] = np.asarray(var.attrs["flag_values"]).astype(var.dtype)
    encoding = {**netcdf_encoding(ds, complevel), **_COORD_ENCODING}
    with atomic_outputs([path], force=force) as (tmp,):
        store_netcdf(tmp, ds, encoding)


def _the_variable(ds, path, band=None):
    """The variable ``band`` of ``ds`` (a name or a 1-based index among its 2D variables; by
    default ``height``, or the only 2D variable), with its dims named ("y", "x") and its
    attributes as written: the CF additions dropped, ``crs`` from the grid mapping if absent."""
    from pathlib import Path

    from ._band import band_index

    candidates = [v for v in ds.data_vars.values() if v.ndim == 2]
    if band is not None:
        var = candidates[band_index(band, [v.name for v in candidates], Path(path).name)]
    elif "height" in ds.data_vars:
        var = ds["height"]
    else:
        if len(candidates) != 1:
            raise AnisoterrainError(
                f"{path}: expected a 'height' variable or a single 2D variable, found {list(ds.data_vars)}; "
                "give band (--band N or NAME) to read one of its 2D variables"
            )
        var = candidates[0]
    if var.ndim != 2:
        raise AnisoterrainError(f"{path}: variable {var.name!r} is not 2D (dims {var.dims})")
    if tuple(var.dims) != ("y", "x"):
        var = var.rename(dict(zip(var.dims, ("y", "x"), strict=True)))
    mapping = var.attrs.get("grid_mapping", var.encoding.get("grid_mapping"))
    added = str(ds.attrs.get(CF_ADDED, "grid_mapping")).split()
    attrs = {key: value for key, value in var.attrs.items() if key not in added}
    if "crs" not in attrs and mapping in ds.variables:
        wkt = ds[mapping].attrs.get("crs_wkt", ds[mapping].attrs.get("spatial_ref"))
        if wkt:
            attrs["crs"] = str(wkt)
    var = var.drop_vars([name for name in var.coords if name not in ("x", "y")]).copy(deep=False)
    var.attrs = attrs
    return var


def _raster_from_xarray(var):
    """A Raster from a stored variable; its JSON-text attributes stay text."""
    return raster_from_input(var, pixel_size=None if "x" in var.coords else var.attrs.get("pixel_size", 1.0))


def open_store(path):
    """The Dataset of a NetCDF file (h5netcdf engine) or a Zarr store, opened lazily."""
    from pathlib import Path

    import xarray as xr

    if Path(path).suffix.lower() == ".zarr":
        _require("zarr")
        # Format 2 as written here has consolidated metadata (.zmetadata); format 3 is read without it.
        return xr.open_zarr(path, consolidated=(Path(path) / ".zmetadata").exists())
    _require("h5netcdf")
    return xr.open_dataset(path, engine="h5netcdf")


def read_netcdf(path, band=None):
    """Read a NetCDF file into a :class:`Raster` (loaded into memory); ``band``: see :func:`_the_variable`."""
    with open_store(path) as ds:
        var = _the_variable(ds, path, band).load()
    return _raster_from_xarray(var)


def _fast_compressors(zarr_format):
    """Blosc-LZ4 with byte shuffle: about 2.5x faster than the default Zstd on terrain heights
    and smaller (byte shuffle groups the exponents), so streaming is not held up by the codec."""
    if zarr_format == 2:
        import numcodecs

        return (numcodecs.Blosc(cname="lz4", clevel=5, shuffle=numcodecs.Blosc.SHUFFLE),)
    from zarr.codecs import BloscCodec

    return (BloscCodec(cname="lz4", clevel=5, shuffle="shuffle"),)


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
    #: The CF attributes added when the variable lacks them (:func:`_dataset`; None: a height's).
    cf_defaults: ClassVar[dict | None] = None

    def __init__(self, path, grid, *, force=False, chunks=None, zarr_format=2, dtype=None):
        if dtype is not None:
            grid = grid.template(dtype)
        if zarr_format not in (2, 3):
            raise AnisoterrainError(f"zarr_format must be 2 or 3, got {zarr_format!r}")
        if chunks is None:
            chunks = (1024, 1024)
        try:
            chunks = tuple(min(int(c), n) for c, n in zip(chunks, grid.shape, strict=True))
        except (TypeError, ValueError):
            raise AnisoterrainError(f"chunks must be (rows, cols), got {chunks!r}") from None
        if min(chunks) < 1:
            raise AnisoterrainError(f"chunks must be positive, got {chunks!r}")
        self.chunks, self._format, self._array, self._touched = chunks, zarr_format, None, set()
        super().__init__(path, grid, force=force)

    def _open(self, temp_path):
        _require("zarr")
        dask_array = _require("dask.array")
        grid = self.grid
        lazy = dask_array.full(
            grid.shape, np.nan if self.dtype.kind == "f" else 0, dtype=self.dtype, chunks=self.chunks
        )
        template = dataclasses.replace(grid, heights=lazy)
        encoding = {
            grid.name: {"chunks": self.chunks, "compressors": _fast_compressors(self._format)},
            **_COORD_ENCODING,
        }
        if self.dtype.kind == "f":
            encoding[grid.name]["_FillValue"] = np.nan
        _dataset(template, defaults=self.cf_defaults).to_zarr(
            temp_path,
            mode="w-",
            compute=False,
            zarr_format=self._format,
            consolidated=self._format == 2,
            encoding=encoding,
        )
        import zarr

        group = zarr.open_group(str(temp_path), mode="r+", zarr_format=self._format)
        # Every chunk is stored, even one of NaN only: a missing chunk then means a broken store.
        self._array = group[grid.name].with_config({"write_empty_chunks": True})

    def _write(self, row0, col0, block):
        rows, cols = block.shape
        self._array[row0 : row0 + rows, col0 : col0 + cols] = block
        (cr, cc), last = self.chunks, (row0 + rows - 1, col0 + cols - 1)
        self._touched.update(
            (i, j) for i in range(row0 // cr, last[0] // cr + 1) for j in range(col0 // cc, last[1] // cc + 1)
        )

    def _finish(self):
        """Store the chunks no window reached (NaN, or 0 for integers): a complete store has every
        chunk, so that a missing one always means a store cut short (:func:`read_zarr`)."""
        (cr, cc), (rows, cols) = self.chunks, self.shape
        fill = np.nan if self.dtype.kind == "f" else 0
        for i in range(-(-rows // cr)):
            for j in range(-(-cols // cc)):
                if (i, j) not in self._touched:
                    self._array[i * cr : (i + 1) * cr, j * cc : (j + 1) * cc] = fill
        self._array = None

    def _discard(self):
        self._array = None


def write_zarr(path, raster, *, force=False, chunks=None, zarr_format=2):
    """Write a Zarr store (all of it through :class:`ZarrWriter`; Dask heights chunk by chunk)."""
    if chunks is None and is_dask_array(raster.heights):
        chunks = tuple(c[0] for c in raster.heights.chunks)
    with ZarrWriter(path, raster.template(), force=force, chunks=chunks, zarr_format=zarr_format) as writer:
        store_into(writer, raster.heights)


#: Whether :func:`read_zarr` reads a store's missing chunks as NaN (``--allow-missing``) when its
#: ``allow_missing`` is not given; set for a block by :func:`missing_chunks_allowed`.
_ALLOW_MISSING = contextvars.ContextVar("anisoterrain_allow_missing_chunks", default=False)


@contextlib.contextmanager
def missing_chunks_allowed(allowed=True):
    """Inside the block, :func:`read_zarr` without ``allow_missing`` reads missing chunks as NaN
    (``allowed``) or refuses them (the default outside)."""
    token = _ALLOW_MISSING.set(bool(allowed))
    try:
        yield
    finally:
        _ALLOW_MISSING.reset(token)


def _check_chunks(path, name, allow_missing):
    """Refuse a store whose variable ``name`` lacks chunks (a copy cut short, a lost file): Zarr
    reads a missing chunk as its fill value, which would turn lost heights into NaN silently.
    :class:`ZarrWriter` writes every chunk, even one of NaN only."""
    import zarr

    array = zarr.open_array(str(path), path=name, mode="r")
    present, total = array.nchunks_initialized, array.nchunks
    if present < total and not allow_missing:
        raise AnisoterrainError(
            f"{path}: {total - present} of the {total} chunks of {name!r} are missing (a copy cut short?); "
            "give allow_missing=True (--allow-missing) to read them as NaN"
        )


def read_zarr(path, band=None, allow_missing=None):
    """Open a Zarr store lazily into a :class:`Raster` whose heights are a Dask array; ``band``:
    see :func:`_the_variable`. A store with missing chunks is refused unless ``allow_missing``
    (None: as :func:`missing_chunks_allowed` says, refused by default), which reads them as NaN."""
    var = _the_variable(open_store(path), path, band)
    _check_chunks(path, var.name, _ALLOW_MISSING.get() if allow_missing is None else allow_missing)
    return _raster_from_xarray(var)
