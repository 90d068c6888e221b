"""JSON sidecars (``NAME.ext.json``) for the formats that cannot hold metadata themselves.

A sidecar records what is needed to turn the stored samples back into the DEM:

``format``, ``rows``, ``cols``; ``row_order`` (``"north-up"``: row 0 is the largest y, as in
images and game-engine heightmaps; ``"y-increasing"``: row 0 is the smallest y, as in the
DataArrays); for quantised formats ``dtype``, ``byte_order``, ``height_scale`` and
``height_offset`` (``height = count * height_scale + height_offset``, meters) and ``nodata``
(the count that marks a missing height, or null); ``pixel_size`` (and ``pixel_size_y`` when
the rows are spaced differently), ``x_min`` and ``y_min`` (the coordinates of the first column
and of the southernmost row), ``crs``; ``name``; ``attrs``, the generation parameters.

Each key has one meaning: the top-level ``height_scale`` is always meters per count. The relief
transform that :func:`anisoterrain.generate` applied to its raw output is ``attrs.relief_scale``
and ``attrs.relief_offset`` (files written before that name was chosen call it
``attrs.height_scale`` / ``attrs.height_offset``; :func:`anisoterrain.regenerate` reads both).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from .._shared.errors import AnisoterrainError
from ._raster import plain_attrs

__all__ = [
    "COUNT_FORMATS",
    "SIDECAR_FORMATS",
    "check_sidecar",
    "data_path",
    "geometry_from_sidecar",
    "lacks_sidecar",
    "read_sidecar",
    "sidecar_path",
    "write_sidecar",
]

SIDECAR_VERSION = 1
#: Extensions of the formats that keep their spacing (and attributes) in a sidecar.
SIDECAR_FORMATS = (".npy", ".png", ".r16")
#: ... of those whose samples are 16-bit counts: without the sidecar they have no height scale either.
COUNT_FORMATS = (".png", ".r16")


def sidecar_path(path):
    """``NAME.ext`` -> ``NAME.ext.json``: the one rule that names a sidecar."""
    path = Path(path)
    return path.with_name(path.name + ".json")


def data_path(path):
    """``NAME.ext.json`` -> ``NAME.ext``, the data file of a sidecar (the inverse of :func:`sidecar_path`)."""
    path = Path(path)
    return path.with_name(path.name[: -len(".json")]) if path.name.lower().endswith(".json") else path


def lacks_sidecar(path):
    """Whether ``path`` is of a format of :data:`SIDECAR_FORMATS` and its sidecar is not there."""
    return Path(path).suffix.lower() in SIDECAR_FORMATS and not sidecar_path(path).exists()


def write_sidecar(path, raster, fmt, row_order, **extra):
    """Write the sidecar of ``raster`` to ``path`` (the caller chooses the temporary name)."""
    rows, cols = raster.shape
    meta = {
        "anisoterrain_sidecar": SIDECAR_VERSION,
        "format": fmt,
        "rows": rows,
        "cols": cols,
        "row_order": row_order,
        **extra,
        "pixel_size": float(raster.dx),
        "x_min": float(raster.x0),
        "y_min": float(raster.y0),
        "crs": raster.crs,
        "name": raster.name,
        "units": str(raster.attrs.get("units", "m")),
        "attrs": plain_attrs(raster.attrs),
    }
    if not math.isclose(raster.dx, raster.dy, rel_tol=1e-12):
        meta["pixel_size_y"] = float(raster.dy)
    Path(path).write_text(json.dumps(meta, indent=1, default=str) + "\n")


def read_sidecar(path, required=False):
    """The sidecar of the data file ``path`` as a dict, or None when there is none."""
    side = sidecar_path(path)
    if not side.exists():
        if required:
            raise FileNotFoundError(f"{path} needs its sidecar {side}")
        return None
    try:
        return json.loads(side.read_text())
    except json.JSONDecodeError as error:
        raise AnisoterrainError(f"{side} is not valid JSON: {error}") from None


ROW_ORDERS = ("north-up", "y-increasing")


def _number(meta, key, side, positive=False):
    """The sidecar's ``key`` as a finite float (> 0 when ``positive``), or an error naming the file."""
    value = meta[key]
    try:
        number = float(value)
    except (TypeError, ValueError):
        number = math.nan
    if isinstance(value, bool) or not math.isfinite(number) or (positive and number <= 0):
        what = "a finite number > 0" if positive else "a finite number"
        raise AnisoterrainError(f"{key} in {side} must be {what}, got {value!r}")
    return number


def check_sidecar(meta, path, shape, dtype):
    """Check the fields of the sidecar of ``path`` against themselves and the stored data.

    ``shape``: the (rows, cols) the data file holds; ``dtype``: its sample type. A sidecar with a
    spacing <= 0 (which would mirror the coordinates), a coordinate or a height scale that is not
    a finite number, rows and cols or a dtype other than the data's, an unknown row order, or a
    CRS that PROJ cannot read is refused, naming the field and the file.
    """
    if not meta:
        return
    side = sidecar_path(path)
    for key in ("pixel_size", "pixel_size_y"):
        if key in meta:
            _number(meta, key, side, positive=True)
    for key in ("x_min", "y_min", "height_offset"):
        if key in meta:
            _number(meta, key, side)
    if "height_scale" in meta and _number(meta, "height_scale", side) == 0:
        raise AnisoterrainError(f"height_scale in {side} must be a finite number other than 0, got 0")
    stored = (meta.get("rows", shape[0]), meta.get("cols", shape[1]))
    if tuple(stored) != tuple(shape):
        raise AnisoterrainError(
            f"rows and cols in {side} must be those of {Path(path).name}, {shape[0]} x {shape[1]}, got "
            f"{stored[0]!r} x {stored[1]!r}"
        )
    if "dtype" in meta and str(meta["dtype"]) != str(dtype):
        raise AnisoterrainError(f"dtype in {side} must be that of {Path(path).name}, {dtype}, got {meta['dtype']!r}")
    if meta.get("row_order", "north-up") not in ROW_ORDERS:
        raise AnisoterrainError(
            f"row_order in {side} must be one of {', '.join(ROW_ORDERS)}, got {meta['row_order']!r}"
        )
    _check_crs(meta.get("crs"), side)


def _check_crs(crs, side):
    """A sidecar's CRS must be text PROJ reads (when pyproj is installed), or null."""
    if crs is None:
        return
    try:
        import pyproj
    except ImportError:
        return
    try:
        pyproj.CRS.from_user_input(str(crs))
    except pyproj.exceptions.CRSError:
        raise AnisoterrainError(
            f"crs in {side} must be a coordinate reference system PROJ reads, got {crs!r}"
        ) from None


def geometry_from_sidecar(meta):
    """``(x0, y0, dx, dy, attrs, crs, name)`` for :class:`Raster`, with defaults for a missing sidecar.

    Without a sidecar the grid has unit spacing and its first node at (0, 0).
    """
    meta = meta or {}
    dx = float(meta.get("pixel_size", 1.0))
    dy = float(meta.get("pixel_size_y", dx))
    return (
        float(meta.get("x_min", 0.0)),
        float(meta.get("y_min", 0.0)),
        dx,
        dy,
        dict(meta.get("attrs", {})),
        meta.get("crs"),
        meta.get("name", "height"),
    )
