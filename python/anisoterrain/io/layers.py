"""Sets of layers on one grid (a DEM's derived rasters): one file per layer in one folder, all or nothing.

:func:`write_layer_set` writes each layer, an :class:`xarray.DataArray` named for its file and
described by its attributes, in its own sample type, and an index ``layers.json``, into a folder
through :func:`~anisoterrain.io.atomic_folder`: every file lands together, or none does (a failure
leaves no partial folder, and no folder at all when there was none).

A layer's attributes say what it is, in CF terms (the NetCDF Climate and Forecast conventions,
version 1.8, sections 3.1-3.5): ``units`` (UDUNITS: ``m``, ``m2``, ``1``), ``long_name``, and for a
layer of codes ``flag_values`` with ``flag_meanings`` (one word per value). Each format keeps them:

==========  ==================  ==============================================================
format      files per layer     units and description
==========  ==================  ==============================================================
``tif``     ``NAME.tif``        band unit (GDAL ``GetUnitType``), band description ``NAME``, the
                                attributes as tags (``gdalinfo`` lists them)
``nc``      ``NAME.nc``         CF-1.8 variable ``NAME`` with ``units``, ``long_name``, flags
                                (in the variable's type) and its grid mapping
``zarr``    ``NAME.zarr``       the same CF attributes, as Zarr attributes
``npy``     ``NAME.npy`` +      the array as it is; the sidecar holds ``units`` and the
            ``NAME.npy.json``   attributes
``envi``    ``NAME.dat`` +      ``band names = {NAME}``, the description (long name, units) and
            ``NAME.hdr``        the attributes in the header
==========  ==================  ==============================================================

Each keeps the sample type: floats (NaN for nodata) and the integer types of labels and codes.
The 16-bit PNG and RAW formats hold quantised heights (their counts do not keep a float or a 32-bit
label) and meshes hold no layer, so they are not offered. Rows are stored as every DEM of the
package: north-up in GeoTIFF and ENVI, y increasing in NetCDF, Zarr and ``.npy``, with the
coordinates and the CRS (:func:`~anisoterrain.io.write_dem`).

``layers.json`` lists, for each layer, its files, sample type, units, long name and flags, with
the entries of ``manifest`` (the source DEM, the parameters that made the layers).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import ClassVar

import numpy as np

from .._shared.errors import AnisoterrainError
from ._atomic import atomic_folder, check_writable
from ._raster import plain_attrs, raster_from_input

__all__ = ["LAYER_FORMATS", "MANIFEST", "check_layer_set", "layer_files", "write_layer_set"]

#: Layer format -> (extension, description).
LAYER_FORMATS = {
    "tif": (".tif", "GeoTIFF"),
    "nc": (".nc", "NetCDF-4 (CF-1.8)"),
    "zarr": (".zarr", "Zarr store (CF-1.8 attributes)"),
    "npy": (".npy", "NumPy .npy + JSON sidecar"),
    "envi": (".hdr", "ENVI (.dat + .hdr)"),
}
#: The index of a layer folder.
MANIFEST = "layers.json"
#: Why the other extensions of :data:`anisoterrain.io.FORMATS` hold no layer.
_NOT_LAYERS = {
    "png": "16-bit PNG holds quantised heights, not labels, codes or floats",
    "r16": "RAW .r16 holds quantised heights, not labels, codes or floats",
    "obj": "a mesh holds no layer",
    "glb": "a mesh holds no layer",
    "tiff": "use 'tif'",
    "hdr": "use 'envi'",
    "dat": "use 'envi'",
}


def check_layer_format(fmt) -> str:
    """``fmt`` as a key of :data:`LAYER_FORMATS` (a leading dot and the case are ignored), or an
    error naming the formats."""
    key = str(fmt).lower().lstrip(".")
    if key not in LAYER_FORMATS:
        why = f" ({_NOT_LAYERS[key]})" if key in _NOT_LAYERS else ""
        raise AnisoterrainError(f"format must be one of {', '.join(LAYER_FORMATS)}, got {fmt!r}{why}")
    return key


def layer_files(name, fmt) -> tuple[str, ...]:
    """The file names one layer ``name`` writes in format ``fmt`` (the data file first)."""
    fmt = check_layer_format(fmt)
    if fmt == "npy":
        return f"{name}.npy", f"{name}.npy.json"
    if fmt == "envi":
        return f"{name}.dat", f"{name}.hdr"
    return (f"{name}{LAYER_FORMATS[fmt][0]}",)


def _earlier_set(folder):
    """The files of the layer set already in ``folder``, as its manifest lists them: those the new
    set does not write again (another format, fewer layers) are removed when it lands."""
    try:
        index = json.loads((Path(folder) / MANIFEST).read_text())
        return [str(f) for entry in index["layers"] for f in entry["files"] if "/" not in str(f)]
    except (OSError, ValueError, KeyError, TypeError):
        return []


def _all_files(names, fmt):
    return [file for name in names for file in layer_files(name, fmt)] + [MANIFEST]


def check_layer_set(folder, names, *, fmt="tif", force=False):
    """The check :func:`write_layer_set` makes before any work, for a caller to make it earlier.

    Raises
    ------
    NotADirectoryError
        ``folder`` is a file.
    FileNotFoundError
        The parent of ``folder`` does not exist.
    FileExistsError
        A file of the set is in ``folder`` already and ``force`` is false.
    AnisoterrainError
        An unknown format.
    """
    folder = Path(folder)
    files = _all_files(names, fmt)
    if folder.exists() and not folder.is_dir():
        raise NotADirectoryError(f"cannot write the layers into {folder}: it is a file, not a folder")
    if not folder.parent.is_dir():
        raise FileNotFoundError(f"cannot write {folder}: the folder {folder.parent} does not exist")
    if folder.is_dir():
        check_writable([folder / file for file in files], force)
    return files


def _same_grid(rasters, names):
    first = rasters[0]
    for raster, name in zip(rasters[1:], names[1:], strict=True):
        same = raster.shape == first.shape and all(
            math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-9 * max(first.dx, first.dy))
            for a, b in ((raster.x0, first.x0), (raster.y0, first.y0), (raster.dx, first.dx), (raster.dy, first.dy))
        )
        if not same or raster.crs != first.crs:
            raise AnisoterrainError(f"layers must share one grid: {name!r} differs from {names[0]!r}")


def _layer_zarr_writer():
    """A :class:`~anisoterrain.io.netcdf_zarr.ZarrWriter` that adds no height attributes (a layer
    brings its own units and long name)."""
    from .netcdf_zarr import ZarrWriter

    class LayerZarrWriter(ZarrWriter):
        cf_defaults: ClassVar[dict | None] = {}

    return LayerZarrWriter


def _write(path, raster, fmt):
    """Write one layer (its own sample type) to ``path``, a fresh name in the staging folder."""
    integer = np.issubdtype(raster.heights.dtype, np.integer)
    dtype = raster.heights.dtype.name
    if fmt == "tif":
        from .geotiff import write_geotiff

        # Overviews of labels and codes pick a sample (averages of codes mean nothing).
        write_geotiff(path, raster, dtype=dtype, overview_resampling="nearest" if integer else "average")
    elif fmt == "nc":
        from .netcdf_zarr import _write_netcdf

        _write_netcdf(path, raster, defaults={})
    elif fmt == "zarr":
        from ._stream import store_into

        with _layer_zarr_writer()(path, raster.template(), dtype=dtype) as writer:
            store_into(writer, raster.heights)
    elif fmt == "npy":
        from .npy import write_npy

        write_npy(path, raster)
    else:
        from .envi import write_envi

        write_envi(path, raster, dtype=dtype)


def write_layer_set(folder, layers, *, fmt="tif", force=False, manifest=None):
    """Write ``layers`` into ``folder``, one file per layer (two for ``npy`` and ``envi``), and
    ``layers.json``; everything lands together or nothing does.

    Parameters
    ----------
    folder : str or Path
        The output folder: created (its parent must exist), or an existing folder whose files of
        the same names are replaced only with ``force`` (its other files are left as they are).
    layers : sequence of xarray.DataArray
        Dims ``("y", "x")`` on one grid (any y direction, as :func:`~anisoterrain.io.write_dem`
        takes them), each with a ``name`` (its file's name) and the attributes ``units`` and
        ``long_name`` (and ``flag_values``, ``flag_meanings`` for codes), ``crs`` for the CRS.
        Floats or integers; NaN marks nodata in a float layer.
    fmt : {"tif", "nc", "zarr", "npy", "envi"}
        See :data:`LAYER_FORMATS` and the module notes.
    force : bool
        Replace files of an earlier set.
    manifest : dict, optional
        JSON-compatible entries added to ``layers.json``.

    Returns
    -------
    dict
        Layer name -> the path of its data file.

    Raises
    ------
    NotADirectoryError, FileNotFoundError, FileExistsError
        As :func:`check_layer_set`, before anything is written.
    AnisoterrainError
        An unknown format, a layer without a name, units or long name, layers on different grids.

    Examples
    --------
    >>> import tempfile, pathlib, numpy as np, xarray as xr
    >>> from anisoterrain.io import read_dem, write_layer_set
    >>> coords = {"y": np.arange(3.0) * 10, "x": np.arange(4.0) * 10}
    >>> a = xr.DataArray(np.ones((3, 4)), dims=("y", "x"), coords=coords, name="depth",
    ...                  attrs={"units": "m", "long_name": "water depth", "crs": "EPSG:32633"})
    >>> b = xr.DataArray(np.arange(12, dtype=np.uint8).reshape(3, 4), dims=("y", "x"), coords=coords,
    ...                  name="label", attrs={"units": "1", "long_name": "label", "crs": "EPSG:32633"})
    >>> out = write_layer_set(pathlib.Path(tempfile.mkdtemp()) / "set", [a, b])
    >>> sorted(p.name for p in out["label"].parent.iterdir())
    ['depth.tif', 'label.tif', 'layers.json']
    >>> back = read_dem(out["label"])
    >>> back.dtype.name, back.attrs["units"], int(back[2, 3])
    ('float64', '1', 11)
    """
    fmt = check_layer_format(fmt)
    layers = list(layers)
    if not layers:
        raise AnisoterrainError("layers must hold at least one layer, got none")
    names = []
    for layer in layers:
        name = "" if layer.name is None else str(layer.name)
        if not name or Path(name).name != name or name.startswith("."):
            raise AnisoterrainError(f"every layer needs a plain file name as its name, got {layer.name!r}")
        missing = [key for key in ("units", "long_name") if key not in layer.attrs]
        if missing:
            raise AnisoterrainError(f"layer {name!r} must have the attributes units and long_name (lacks {missing})")
        names.append(name)
    if len(set(names)) < len(names):
        raise AnisoterrainError(f"layer names must differ, got {names}")
    files = check_layer_set(folder, names, fmt=fmt, force=force)
    rasters = [raster_from_input(layer) for layer in layers]
    _same_grid(rasters, names)
    entries = []
    for name, raster in zip(names, rasters, strict=True):
        attrs = plain_attrs(raster.attrs)
        entry = {"name": name, "files": list(layer_files(name, fmt)), "dtype": raster.heights.dtype.name}
        entry.update(
            {key: attrs[key] for key in ("units", "long_name", "flag_values", "flag_meanings") if key in attrs}
        )
        entries.append(entry)
    index = {
        "format": fmt,
        **(plain_attrs(manifest) if manifest else {}),
        "crs": rasters[0].crs,
        "shape": list(rasters[0].shape),
        "layers": entries,
    }
    text = json.dumps(index, indent=1, allow_nan=False) + "\n"
    with atomic_folder(folder, names=files, force=force, stale=_earlier_set(folder)) as stage:
        for name, raster in zip(names, rasters, strict=True):
            _write(stage / layer_files(name, fmt)[0], raster, fmt)
        (stage / MANIFEST).write_text(text)
    folder = Path(folder)
    return {name: folder / layer_files(name, fmt)[0] for name in names}
