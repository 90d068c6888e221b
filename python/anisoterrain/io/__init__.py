"""Read and write DEMs in every format anisoterrain supports; the extension picks the format.

================  ==========================================================  ======  =========
extension         format                                                      read    streaming
================  ==========================================================  ======  =========
.tif, .tiff       GeoTIFF (float32/64, tiled, DEFLATE, BigTIFF, overviews)    yes     yes
.npy (+ .json)    NumPy array with a JSON sidecar                             yes     no
.png (+ .json)    16-bit grayscale PNG, quantised, with a JSON sidecar        yes     no
.r16 (+ .json)    RAW uint16 little-endian (Unity/Unreal), JSON sidecar       yes     no
.hdr / .dat       ENVI (float32/64 raw + text header with ``map info``)       yes     no
.obj              Wavefront OBJ triangle mesh                                 no      no
.glb              binary glTF 2.0 triangle mesh                               no      no
.nc               NetCDF-4 through xarray (h5netcdf engine)                   yes     no
.zarr             Zarr store through xarray                                   yes     yes
================  ==========================================================  ======  =========

Conventions shared by every format: a DEM is an ``xarray.DataArray`` with dims ``("y", "x")``,
coordinates in meters with y increasing with the row index (as :func:`anisoterrain.generate`
makes them), missing heights as NaN, and attributes (the generation parameters, ``pixel_size``,
``crs`` when known). Formats stored north-up are flipped on the way in and out, so reading
what was written gives the same array, coordinates and attributes. Every output is written
atomically and an existing one is never replaced without ``force=True``. ``docs/formats.md``
describes each layout.

Beyond DEMs:

- :func:`write_dataset` / :func:`read_dataset`: the variables of an :class:`xarray.Dataset` (a
  simulated SAR image) as the bands of one GeoTIFF or as a NetCDF-4 file, attributes kept;
  :func:`write_geotiff_bands` / :func:`read_geotiff_bands` for the GeoTIFF form alone;
- :func:`write_rgb_png`: an RGB picture as an 8-bit PNG;
- :func:`write_layer_set`: layers on one grid (a DEM's flow layers), one file per layer in one
  folder (GeoTIFF, NetCDF, Zarr, ``.npy``, ENVI) with units and descriptions, all or nothing.

Atomic outputs, for writers of their own (all-or-nothing sets of files):

- :func:`atomic_outputs`: ``with atomic_outputs([a, b], force=...) as (tmp_a, tmp_b): ...``
  writes to temporary names beside the targets and renames them all on success;
- :func:`atomic_folder`: ``with atomic_folder(folder, names=[...], force=...) as stage: ...``
  stages every file of a folder (tiles, a reproduction) and moves them in together;
- :func:`check_writable`: the one check that outputs may be written (their folder exists;
  an existing one needs ``force``), made by both before any work.

A failure inside either block (an exception, ``KeyboardInterrupt``) leaves no output and no
temporary file.
"""

from __future__ import annotations

import inspect
import typing
from pathlib import Path

from .._shared.errors import AnisoterrainError
from .._shared.options import take
from ._atomic import atomic_folder, atomic_outputs, check_writable, write_together
from ._band import band_index
from ._footprint import check_read_fits
from ._raster import (  # noqa: F401 (check_origin, check_pixel_size, check_shape: imported from here)
    COORDINATE_RTOL,
    Raster,
    RasterSpec,
    attrs_pixel_size,
    check_crs,
    check_origin,
    check_pixel_size,
    check_shape,
    coordinate_step,
    crs_is_geographic,
    pixel_size_pair,
    raster_from_input,
    to_dataarray,
    upper_left_corner,
)
from ._sidecar import COUNT_FORMATS, SIDECAR_FORMATS, data_path, lacks_sidecar, sidecar_path
from .envi import read_envi, write_envi
from .geotiff import (
    GeoTiffOptions,
    GeoTiffWriter,
    geotiff_transform,
    read_geotiff,
    read_geotiff_bands,
    write_geotiff,
    write_geotiff_bands,
)
from .image import read_dataset, write_dataset, write_rgb_png
from .layers import LAYER_FORMATS, check_layer_set, layer_files, write_layer_set
from .mesh import write_glb, write_obj
from .netcdf_zarr import ZarrWriter, read_netcdf, read_zarr, write_netcdf, write_zarr
from .npy import read_npy, write_npy
from .raster16 import read_png16, read_r16, write_png16, write_r16
from .reproject import reproject, utm_crs

__all__ = [
    "COORDINATE_RTOL",
    "COUNT_FORMATS",
    "FORMATS",
    "LAYER_FORMATS",
    "SIDECAR_FORMATS",
    "Format",
    "GeoTiffOptions",
    "Raster",
    "RasterSpec",
    "atomic_folder",
    "atomic_outputs",
    "attrs_pixel_size",
    "band_names",
    "check_crs",
    "check_layer_set",
    "check_writable",
    "coordinate_step",
    "crs_is_geographic",
    "format_for",
    "geotiff_transform",
    "lacks_sidecar",
    "layer_files",
    "open_raster_writer",
    "pixel_size_pair",
    "read_dataset",
    "read_dem",
    "read_geotiff_bands",
    "reproject",
    "sidecar_path",
    "upper_left_corner",
    "utm_crs",
    "write_dataset",
    "write_dem",
    "write_geotiff_bands",
    "write_layer_set",
    "write_rgb_png",
    "write_together",
]


class _ReaderWriter(typing.NamedTuple):
    reader: typing.Callable | None
    writer: typing.Callable


class Format(_ReaderWriter):
    """One entry of :data:`FORMATS`: the pair ``(reader, writer)``, plus two attributes.

    ``reader(path) -> Raster`` (None for write-only formats); ``writer(path, raster, *,
    force=False, **options)``. Attributes: ``streaming``, the
    :class:`~anisoterrain.io._stream.WindowWriter` subclass that :func:`open_raster_writer`
    uses (or None), and ``description``, a short name for messages. It unpacks as a pair:
    ``reader, writer = FORMATS[".tif"]``.
    """

    def __new__(cls, reader, writer, streaming=None, description=""):
        self = super().__new__(cls, reader, writer)
        self.streaming = streaming
        self.description = description
        return self


_GEOTIFF = Format(read_geotiff, write_geotiff, GeoTiffWriter, "GeoTIFF")
_ENVI = Format(read_envi, write_envi, None, "ENVI (.dat + .hdr)")

#: Extension (lower case, with the dot) -> :class:`Format`.
FORMATS: dict[str, Format] = {
    ".tif": _GEOTIFF,
    ".tiff": _GEOTIFF,
    ".npy": Format(read_npy, write_npy, None, "NumPy .npy + JSON sidecar"),
    ".png": Format(read_png16, write_png16, None, "16-bit grayscale PNG + JSON sidecar"),
    ".r16": Format(read_r16, write_r16, None, "RAW uint16 little-endian + JSON sidecar"),
    ".hdr": _ENVI,
    ".dat": _ENVI,
    ".obj": Format(None, write_obj, None, "Wavefront OBJ mesh"),
    ".glb": Format(None, write_glb, None, "binary glTF 2.0 mesh"),
    ".nc": Format(read_netcdf, write_netcdf, None, "NetCDF-4"),
    ".zarr": Format(read_zarr, write_zarr, ZarrWriter, "Zarr store"),
}


def _extension(path):
    return Path(str(path).rstrip("/\\")).suffix.lower()


def format_for(path, role="output"):
    """The :class:`Format` for ``path``'s extension (``role``, "output" or "input", names it in errors).

    Raises
    ------
    ValueError
        For an unknown extension; the message lists the supported ones.

    Examples
    --------
    >>> from anisoterrain.io import format_for
    >>> format_for("dem.TIF").description
    'GeoTIFF'
    """
    ext = _extension(path)
    try:
        return FORMATS[ext]
    except KeyError:
        raise AnisoterrainError(
            f"unsupported {role} extension {ext or '(none)'!r} for {path}; supported: {', '.join(sorted(FORMATS))}"
        ) from None


def _accepted(function):
    """The keyword-only options of a writer (besides ``force``), and whether it forwards more; a
    writer that declares an option object (``options_class``) takes that object's fields."""
    declared = getattr(function, "options_class", None)
    if declared is not None:
        return list(declared.keywords()), False
    params = inspect.signature(function).parameters.values()
    names = [p.name for p in params if p.kind is p.KEYWORD_ONLY and p.name != "force"]
    return names, any(p.kind is p.VAR_KEYWORD for p in params)


def _check_options(function, fmt, options, path):
    """A ValueError naming the first option that ``function`` (of format ``fmt``) does not take."""
    accepted, forwards = _accepted(function)
    if forwards and fmt.streaming is not None:
        accepted += _accepted(fmt.streaming)[0]
    unknown = sorted(set(options) - set(accepted))
    if unknown:
        raise AnisoterrainError(
            f"option {unknown[0]!r} does not apply to {fmt.description} ({Path(str(path)).name}); "
            f"it accepts: {', '.join(accepted) or 'none'}"
        )


def write_dem(path, dem, *, force=False, pixel_size=None, crs=None, origin=None, **options):
    """Write a DEM; the format follows the extension of ``path``.

    Parameters
    ----------
    path : str or Path
        Output file (``.tif``, ``.tiff``, ``.npy``, ``.png``, ``.r16``, ``.hdr``/``.dat``,
        ``.obj``, ``.glb``, ``.nc``) or directory (``.zarr``). Sidecars (``NAME.ext.json``)
        and ENVI's second file are written beside it.
    dem : xarray.DataArray or array_like
        Heights in meters. A DataArray with dims ``("y", "x")`` and evenly spaced coordinates
        (any y direction; a Dask-backed one is streamed chunk by chunk to ``.tif`` and
        ``.zarr``); or a 2D array, rows in the order of increasing y, with ``pixel_size``.
    force : bool
        Replace existing outputs; otherwise they raise :class:`FileExistsError`.
    pixel_size : float or (float, float), optional
        Spacing ``(dx, dy)`` in meters (one number: square pixels); required for a plain array,
        checked against a DataArray's.
    crs : str, optional
        Coordinate reference system of the coordinates (``"EPSG:32633"``, WKT, PROJ); kept by
        GeoTIFF, ENVI, NetCDF, Zarr and the sidecars. Default: the DataArray's ``crs`` attr.
    origin : (float, float), optional
        ``(x0, y0)`` in meters of the south-west node, the centre of the south-west pixel (the
        package's one ``origin``: :func:`~anisoterrain.io._raster.check_origin`, the same in
        :class:`~anisoterrain.io.RasterSpec`, :class:`anisoterrain.generation.tiles.TileSpec`
        and ``--origin``). A plain array, or a DataArray whose coordinates start at (0, 0) (as
        :func:`anisoterrain.generate` makes them), is placed there; a DataArray with other
        coordinates keeps them, and another ``origin`` is refused. GDAL's upper-left corner is
        :func:`upper_left_corner`.
    **options
        Per format: GeoTIFF ``dtype="float32"``, ``cog=False``, ``overviews="auto"``,
        ``overview_resampling="average"``, ``bigtiff="auto"``, ``blocksize=256``,
        ``compress="deflate"``; ENVI ``dtype="float32"``; ``.npy`` ``sidecar=True``; ``.obj`` ``decimate=1``,
        ``up="y"``; ``.glb`` ``decimate=1``; ``.nc`` ``complevel=1``; ``.zarr``
        ``chunks=(1024, 1024)``, ``zarr_format=2``. Another option is a ValueError naming the
        options the format accepts.

    Returns
    -------
    pathlib.Path
        ``path``.

    Examples
    --------
    >>> import tempfile, pathlib, numpy as np
    >>> from anisoterrain.io import write_dem, read_dem
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "ramp.tif"
    >>> _ = write_dem(out, np.arange(12.0).reshape(3, 4), pixel_size=2.0, crs="EPSG:32633")
    >>> dem = read_dem(out)
    >>> dem.attrs["pixel_size"], dem.attrs["crs"], float(dem[2, 3])
    (2.0, 'EPSG:32633', 11.0)
    """
    fmt = format_for(path)
    _check_options(fmt.writer, fmt, options, path)
    raster = raster_from_input(dem, pixel_size=pixel_size, origin=origin, crs=crs)
    fmt.writer(path, raster, force=force, **options)
    return Path(path)


def read_dem(path, band=None, *, allow_missing=None):
    """Read a DEM written by :func:`write_dem` (or by another tool, in a format it reads).

    Parameters
    ----------
    path : str or Path
        ``.tif``/``.tiff``, ``.npy``, ``.png``, ``.r16``, ``.hdr``/``.dat``, ``.nc`` or
        ``.zarr`` (meshes have no reader).
    band : int or str, optional
        The band of a multi-band input: a 1-based index (as in GDAL and rasterio) or a band's
        name. GeoTIFF and ENVI: a raster band, named by its description (``band_K`` when it
        has none); None reads band 1, without a warning (the CLI prints a note). NetCDF and
        Zarr: one of the 2D data variables, in the file's order, or by name; None reads
        ``height``, or the only 2D variable, and refuses a file of several others. ``.npy``,
        ``.png`` and ``.r16`` hold one band: ``band`` must be None or 1.
    allow_missing : bool, optional
        A Zarr store with missing chunks is refused (its heights would be NaN there silently);
        True reads them as NaN. None: refused, unless inside
        :func:`~anisoterrain.io.netcdf_zarr.missing_chunks_allowed` (the CLI's ``--allow-missing``).

    Returns
    -------
    xarray.DataArray
        Dims ``("y", "x")``, coordinates at the nodes (pixel centres), y increasing with the
        row, NaN for nodata, attributes restored (``pixel_size``; ``crs`` when known). For a
        GeoTIFF in a geographic CRS the coordinates are in degrees. A Zarr store is opened
        lazily (Dask-backed); the other formats are read into memory. 16-bit formats come back
        as float64 heights ``count * height_scale + height_offset``.

    Raises
    ------
    ValueError
        An unreadable format, or a ``band`` the file does not have; the message names the
        input and its bands (``input scene.tif has 3 bands (sigma0_db, layover, shadow): band
        must be 1 to 3 or one of those names, got 4``).

    Examples
    --------
    >>> import tempfile, pathlib, numpy as np, xarray as xr
    >>> from anisoterrain.io import read_dem, write_dataset
    >>> grid = {"y": np.arange(3.0), "x": np.arange(4.0)}
    >>> ds = xr.Dataset({"a": (("y", "x"), np.zeros((3, 4))), "b": (("y", "x"), np.ones((3, 4)))}, coords=grid)
    >>> out = write_dataset(pathlib.Path(tempfile.mkdtemp()) / "ab.tif", ds)
    >>> float(read_dem(out).max()), float(read_dem(out, band=2).max()), read_dem(out, band="b").name
    (0.0, 1.0, 'b')
    """
    readable = ", ".join(ext for ext, f in sorted(FORMATS.items()) if f.reader is not None)
    try:
        fmt = format_for(path, role="input")
    except ValueError:
        ext = _extension(path)
        data = data_path(path)
        hint = (
            f" ({Path(path).name} is the sidecar of {data.name}: give that)"
            if ext == ".json" and _extension(data) in FORMATS
            else ""
        )
        raise AnisoterrainError(
            f"unsupported input extension {ext or '(none)'!r} for {path}{hint}; readable: {readable}"
        ) from None
    if fmt.reader is None:
        raise AnisoterrainError(f"{fmt.description} ({path}) is write-only; readable formats: {readable}")
    if not Path(path).exists():
        raise FileNotFoundError(f"no such file: {path}")
    check_read_fits(path)
    accepted = inspect.signature(fmt.reader).parameters
    if "allow_missing" in accepted:
        return to_dataarray(fmt.reader(path, band=band, allow_missing=allow_missing))
    if "band" in accepted:
        return to_dataarray(fmt.reader(path, band=band))
    band_index(band, (None,), Path(path).name)  # one band: None or 1
    return to_dataarray(fmt.reader(path))


def open_raster_writer(path, shape, *, raster=None, force=False, **keywords):
    """A streaming writer for rasters too big for memory (GeoTIFF or Zarr, by extension).

    Use it as a context manager and write windows in any order; the output appears under its
    name only when the block ends without an exception (otherwise nothing is left)::

        with open_raster_writer("big.tif", (65537, 65537), pixel_size=2.0, attrs=dem_attrs) as w:
            for row0, col0, block in chunks:
                w.write_window(row0, col0, block)

    Parameters
    ----------
    path : str or Path
        ``.tif``/``.tiff`` (tiled, compressed, BigTIFF when large, overviews built at close,
        ``cog=True`` for a Cloud-Optimized GeoTIFF) or ``.zarr`` (chunked store).
    shape : (int, int)
        ``(rows, cols)`` of the whole raster.
    raster : RasterSpec, optional
        The raster: ``pixel_size`` (meters), ``dtype``, ``attrs``, ``crs``, ``origin`` (the
        coordinates of node (0, 0)) and ``name`` (:class:`~anisoterrain.io._raster.RasterSpec`);
        or those fields as keywords (``pixel_size=`` is then required), not both.
    force : bool
        Replace an existing output.
    **keywords
        The fields of ``raster``, for a call without it; ``chunks``, the Zarr chunk shape
        (default 1024 x 1024; a GeoTIFF ignores it, its tiles are ``blocksize``, so a chunked
        generator can pass the same arguments for both); and the format's creation options,
        GeoTIFF: ``cog``, ``overviews``, ``overview_resampling``, ``bigtiff``, ``blocksize``,
        ``compress`` (:class:`~anisoterrain.io.geotiff.GeoTiffOptions`); Zarr: ``zarr_format``.

    Returns
    -------
    WindowWriter
        With ``write_window(row0, col0, array)``, ``close()``, ``abort()``, and slice
        assignment (a :func:`dask.array.store` target).
    """
    fmt = format_for(path)
    if fmt.streaming is None:
        streaming = ", ".join(ext for ext, f in sorted(FORMATS.items()) if f.streaming is not None)
        raise AnisoterrainError(f"{fmt.description} ({path}) has no streaming writer; streaming formats: {streaming}")
    raster = take(RasterSpec, raster, keywords, name="raster", function="open_raster_writer")
    chunks = keywords.pop("chunks", None)
    _check_options(fmt.streaming, fmt, keywords, path)
    grid = raster.template(shape)
    if fmt.streaming is ZarrWriter:
        keywords["chunks"] = chunks
    return fmt.streaming(path, grid, force=force, **keywords)


def band_names(path):
    """The names of the bands of the DEM file ``path``, in order (see the module notes).

    A format of one band gives ``(None,)``. The file is opened for its metadata only.
    """
    path = Path(path)
    fmt = format_for(path, role="input")
    if fmt.description == "GeoTIFF" or fmt.description.startswith("ENVI"):
        import warnings

        import rasterio
        from rasterio.errors import NotGeoreferencedWarning

        from ._band import raster_band_names
        from .envi import _data_file

        target, driver = (path, None) if fmt.description == "GeoTIFF" else (_data_file(path), "ENVI")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", NotGeoreferencedWarning)
            with rasterio.open(target, driver=driver) as src:
                return raster_band_names(src)
    if path.suffix.lower() in (".nc", ".zarr"):
        from .netcdf_zarr import open_store

        with open_store(path) as ds:
            return tuple(name for name, var in ds.data_vars.items() if var.ndim == 2)
    return (None,)
