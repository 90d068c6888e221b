"""The one in-memory form every reader returns and every writer takes.

A :class:`Raster` is a regular grid of heights with its rows in the order of increasing y
(the convention of :func:`anisoterrain.generate`: ``y = y0 + row * dy``), the coordinates of
its first node, the spacings, the attributes and an optional CRS. Formats that store rows
north-up (GeoTIFF, ENVI, PNG, RAW) flip them when writing and back when reading, so no caller
ever sees a flipped array.
"""

from __future__ import annotations

import dataclasses
import json
import math
import numbers
from collections.abc import Mapping
from typing import Any

import numpy as np
import xarray as xr

from .._shared.errors import AnisoterrainError
from .._shared.options import Options
from .._shared.typing import PixelSize, PixelSizeInput
from .._shared.validate import LENGTH_MAX, check_length, check_number, check_pair

__all__ = [
    "COORDINATE_RTOL",
    "Raster",
    "RasterSpec",
    "attrs_pixel_size",
    "attrs_to_json",
    "check_shape",
    "coordinate_step",
    "crs_is_geographic",
    "pixel_size_pair",
    "plain_attrs",
    "raster_from_input",
    "to_dataarray",
]

#: Coordinates are regular when every step is within this fraction of the first one. Coordinates
#: laid out as ``x0 + i * step`` in float64 are regular to about ``|x| * 2.2e-16`` (2e-9 m at
#: 1e7 m of northing), far below 1e-6 of any step of a millimetre or more; a grid that is really
#: irregular misses it by orders of magnitude. The one rule of the package (readers, writers,
#: :mod:`anisoterrain.grid`).
COORDINATE_RTOL = 1e-6


@dataclasses.dataclass
class Raster:
    """A regular grid of heights, rows in the order of increasing y.

    Attributes
    ----------
    heights : array-like, shape (rows, cols)
        A NumPy array, or a Dask array for the formats that stream.
    x0, y0 : float
        Coordinates of the node at row 0, column 0 (the smallest y).
    dx, dy : float
        Spacing of the columns and of the rows (both > 0), in CRS units (meters by default).
    attrs : dict
        Metadata (the generation parameters); JSON-compatible values.
    crs : str or None
        A CRS any of rasterio's parsers accepts ("EPSG:32633", WKT, PROJ).
    name : str
        The variable's name in self-describing formats.
    """

    heights: object
    x0: float = 0.0
    y0: float = 0.0
    dx: float = 1.0
    dy: float = 1.0
    attrs: dict = dataclasses.field(default_factory=dict)
    crs: str | None = None
    name: str = "height"

    @property
    def shape(self):
        return tuple(int(n) for n in self.heights.shape)

    def template(self, dtype=None):
        """This geometry with zero-memory heights of this shape and ``dtype`` (default: the
        heights' own): what a streaming writer needs before the heights exist."""
        dtype = np.dtype(dtype if dtype is not None else self.heights.dtype)
        return dataclasses.replace(self, heights=np.broadcast_to(np.zeros((), dtype=dtype), self.shape))

    @property
    def x(self):
        """Column coordinates, ``x0 + col * dx``."""
        return self.x0 + np.arange(self.shape[1]) * self.dx

    @property
    def y(self):
        """Row coordinates, ``y0 + row * dy`` (increasing)."""
        return self.y0 + np.arange(self.shape[0]) * self.dy

    @property
    def north_up_transform(self):
        """The affine transform of the rows flipped north-up, each pixel centred on its node.

        ``(a, b, c, d, e, f) = (dx, 0, x0 - dx/2, 0, -dy, y0 + (rows - 1/2) dy)``: GDAL's
        convention, where ``(c, f)`` is the outer corner of the top-left pixel.
        """
        from rasterio.transform import Affine

        rows = self.shape[0]
        return Affine(self.dx, 0.0, self.x0 - self.dx / 2, 0.0, -self.dy, self.y0 + (rows - 0.5) * self.dy)

    def geo_attrs(self):
        """The attributes a reader hands back: the stored ones, with the geometry that holds."""
        attrs = dict(self.attrs)
        attrs["pixel_size"] = float(self.dx)
        if not math.isclose(self.dx, self.dy, rel_tol=1e-12):
            attrs["pixel_size_y"] = float(self.dy)
        else:
            attrs.pop("pixel_size_y", None)
        if self.crs:
            attrs["crs"] = str(self.crs)
        return attrs


def check_shape(shape):
    """``(rows, cols)`` as two ints >= 1, or a ValueError naming ``shape``."""
    try:
        rows, cols = (int(n) for n in shape)
    except (TypeError, ValueError):
        raise AnisoterrainError(f"shape must be (rows, cols), got {shape!r}") from None
    if rows < 1 or cols < 1:
        raise AnisoterrainError(f"shape must have rows >= 1 and cols >= 1, got {shape!r}")
    return rows, cols


def check_pixel_size(pixel_size):
    """A finite pixel size > 0 (meters), or a ValueError naming ``pixel_size``."""
    return check_length("pixel_size", pixel_size)


def pixel_size_pair(pixel_size: PixelSizeInput, name: str = "pixel_size") -> PixelSize:
    """A pixel size as ``(dx, dy)``: a number (square pixels) or a pair, both finite and > 0.

    >>> pixel_size_pair(2.0), pixel_size_pair((2, 3))
    ((2.0, 2.0), (2.0, 3.0))
    """
    if np.ndim(pixel_size) == 0 and not isinstance(pixel_size, (str, bytes)):
        size = check_length(name, pixel_size)
        return size, size
    dx, dy = check_pair(name, pixel_size, unit=" (meters)")
    return check_length(name, dx), check_length(name, dy)


def check_origin(origin):
    """``(x0, y0)`` as two finite floats in [-1e9, 1e9] meters (``None`` is (0, 0)).

    The package's one ``origin``: the coordinates of the south-west node, the centre of the
    south-west pixel (node (0, 0) with the rows in order of increasing y, :attr:`Grid.origin
    <anisoterrain.grid.Grid.origin>` of the DEM read back). :func:`upper_left_corner` gives
    GDAL's upper-left corner of the same raster."""
    if origin is None:
        return 0.0, 0.0
    try:
        x0, y0 = origin
    except (TypeError, ValueError):
        raise AnisoterrainError(f"origin must be (x0, y0) in meters, got {origin!r}") from None
    return (
        check_number("origin x0", x0, -LENGTH_MAX, LENGTH_MAX, unit=" (meters)"),
        check_number("origin y0", y0, -LENGTH_MAX, LENGTH_MAX, unit=" (meters)"),
    )


def upper_left_corner(origin, shape, pixel_size):
    """GDAL's upper-left corner ``(x, y)`` (the outer corner of the north-west pixel, the
    geotransform's ``(c, f)``) of a raster of ``shape`` whose south-west node is ``origin``:
    ``(x0 - dx / 2, y0 + (rows - 0.5) dy)``.

    >>> upper_left_corner((500001.0, 3999995.0), (3, 5), 2.0)
    (500000.0, 4000000.0)
    """
    x0, y0 = check_origin(origin)
    dx, dy = pixel_size_pair(pixel_size)
    return x0 - dx / 2, y0 + (shape[0] - 0.5) * dy


def _placed(own, origin):
    """The shift that puts a DEM whose south-west node is at ``own`` at ``origin`` (module
    notes of :func:`raster_from_input`)."""
    if origin is None or own == (0.0, 0.0):
        return check_origin(origin)
    wanted = check_origin(origin)
    if wanted != own:
        raise AnisoterrainError(
            f"origin must be the DataArray's own south-west node {own} or None (origin places the south-west "
            f"node; it no longer shifts coordinates that do not start at 0), got {origin!r}"
        )
    return 0.0, 0.0


@dataclasses.dataclass(frozen=True, eq=False)
class RasterSpec(Options):
    """What a raster written window by window is, besides its shape (:func:`anisoterrain.io.open_raster_writer`).

    Parameters
    ----------
    pixel_size : float
        Spacing in meters (> 0, square pixels). Node (row, col) has coordinates
        ``(x0 + col * pixel_size, y0 + row * pixel_size)``; rows count with increasing y.
    dtype : str
        Sample type (default "float32").
    attrs : dict, optional
        Attributes stored with the raster (tags, Zarr attributes).
    crs : str, optional
        Coordinate reference system.
    origin : (float, float), optional
        ``(x0, y0)``: the coordinates of node (0, 0), the south-west node (:func:`check_origin`),
        meters; default (0, 0).
    name : str
        Variable name (Zarr) or band description (GeoTIFF).

    Examples
    --------
    >>> RasterSpec(2, crs="EPSG:32633").pixel_size
    2.0
    >>> RasterSpec(0.0)
    Traceback (most recent call last):
    ...
    anisoterrain.AnisoterrainError: pixel_size must be a finite number in [1e-09, 1e+09] (meters), got 0.0
    """

    pixel_size: float
    dtype: object = "float32"
    attrs: dict | None = None
    crs: str | None = None
    origin: tuple[float, float] | None = None
    name: str = "height"

    def _check_together(self):
        object.__setattr__(self, "pixel_size", check_pixel_size(self.pixel_size))
        object.__setattr__(self, "origin", check_origin(self.origin))
        object.__setattr__(self, "dtype", np.dtype(self.dtype))
        object.__setattr__(self, "attrs", dict(self.attrs or {}))
        object.__setattr__(self, "crs", str(self.crs) if self.crs else None)
        object.__setattr__(self, "name", str(self.name))

    def template(self, shape):
        """A :class:`Raster` of ``shape`` (no memory: its heights are a broadcast zero)."""
        heights = np.broadcast_to(np.zeros((), dtype=self.dtype), check_shape(shape))
        x0, y0 = self.origin
        return Raster(heights, x0, y0, self.pixel_size, self.pixel_size, self.attrs, self.crs, self.name)


def coordinate_step(coord, name):
    """The signed step of a regular coordinate, or None when it has fewer than 2 points.

    The coordinate is regular when every step is within :data:`COORDINATE_RTOL` of the first.

    Raises
    ------
    ValueError
        A zero step or steps that differ (an irregular grid).

    Examples
    --------
    >>> coordinate_step([10.0, 8.0, 6.0], "y")
    -2.0
    >>> coordinate_step([5.0], "x") is None
    True
    """
    values = np.asarray(coord, dtype=np.float64)
    if values.size < 2:
        return None
    steps = np.diff(values)
    step = float(steps[0])
    if step == 0 or not np.allclose(steps, step, rtol=COORDINATE_RTOL, atol=0):
        raise AnisoterrainError(f"coordinate {name} must be evenly spaced (a regular grid), got steps {steps[:4]}...")
    return step


def attrs_pixel_size(attrs: Mapping[str, Any]) -> PixelSize | None:
    """The pixel size ``(dx, dy)`` recorded in attributes, or None.

    ``attrs["pixel_size"]`` is a number (square pixels) or a pair ``(dx, dy)``;
    ``attrs["pixel_size_y"]``, when present, is ``dy`` (what :meth:`Raster.geo_attrs` writes for
    non-square pixels).

    >>> attrs_pixel_size({"pixel_size": 2.0, "pixel_size_y": 3.0})
    (2.0, 3.0)
    """
    if attrs.get("pixel_size") is None:
        return None
    dx, dy = pixel_size_pair(attrs["pixel_size"], "attrs['pixel_size']")
    if attrs.get("pixel_size_y") is not None:
        dy = check_length("attrs['pixel_size_y']", attrs["pixel_size_y"])
    return dx, dy


def raster_from_input(dem, *, pixel_size=None, origin=None, crs=None):
    """Normalise a DataArray or a 2D array into a :class:`Raster` (y increasing with the row).

    A DataArray must have dims ``("y", "x")``; its spacing comes from its coordinates (regular
    within :data:`COORDINATE_RTOL`), or from its ``pixel_size`` attributes
    (:func:`attrs_pixel_size`) when a side has a single point, and a ``pixel_size`` given as
    well must agree with it within the same tolerance. A DataArray whose y decreases with the
    row is flipped. A plain array needs ``pixel_size``. ``pixel_size`` is a number or a pair
    ``(dx, dy)`` in meters. ``origin`` places the south-west node (:func:`check_origin`): a plain
    array, or a DataArray whose coordinates start at (0, 0) (as :func:`anisoterrain.generate`
    makes them), gets its south-west node there; another DataArray keeps its coordinates, and
    an ``origin`` other than its own south-west node is refused (earlier releases added
    ``origin`` to any coordinates: refused rather than read differently).
    """
    check_origin(origin)
    given = None if pixel_size is None else pixel_size_pair(pixel_size)
    crs = check_crs(crs)
    if isinstance(dem, xr.DataArray):
        if dem.ndim != 2 or tuple(dem.dims) != ("y", "x"):
            raise AnisoterrainError(f"dem must be a 2D DataArray with dims ('y', 'x'), got dims {tuple(dem.dims)}")
        attrs = plain_attrs(dem.attrs)
        data = dem.data
        dx = coordinate_step(dem["x"], "x") if "x" in dem.coords else None
        dy = coordinate_step(dem["y"], "y") if "y" in dem.coords else None
        if dx is not None and dx < 0:
            raise AnisoterrainError("coordinate x must increase with the column index")
        fallback = given
        if fallback is None and (dx is None or dy is None):
            fallback = attrs_pixel_size(attrs)
        if fallback is None and (dx is None or dy is None):
            raise AnisoterrainError("pixel_size is required: the DataArray has no spacing in its coordinates or attrs")
        if given is not None:
            for step, size, axis in ((dx, given[0], "x"), (dy, given[1], "y")):
                if step is not None and not math.isclose(abs(step), size, rel_tol=COORDINATE_RTOL):
                    raise AnisoterrainError(
                        f"pixel_size={pixel_size!r} disagrees with the DataArray's {axis} spacing {abs(step)!r}"
                    )
        x0 = float(dem["x"][0]) if "x" in dem.coords else 0.0
        y0 = float(dem["y"][0]) if "y" in dem.coords else 0.0
        if dy is not None and dy < 0:  # stored north-up: flip to y increasing
            data = data[::-1]
            y0 = float(dem["y"][-1])
        dx = abs(dx) if dx is not None else fallback[0]
        dy = abs(dy) if dy is not None else fallback[1]
        name = str(dem.name) if dem.name is not None else "height"
        crs = crs if crs is not None else attrs.get("crs")
    else:
        if given is None:
            raise AnisoterrainError("pixel_size is required when dem is a plain array (meters between points)")
        data = dem if _is_dask(dem) else np.asarray(dem)
        if data.ndim != 2:
            raise AnisoterrainError(f"dem must be a 2D array (rows, cols), got shape {data.shape}")
        dx, dy = given
        x0 = y0 = 0.0
        attrs, name = {}, "height"
    if not _is_dask(data):
        data = np.asarray(data)
    if not (np.issubdtype(data.dtype, np.floating) or np.issubdtype(data.dtype, np.integer)):
        raise AnisoterrainError(f"dem must hold real numbers, got dtype {data.dtype}")
    check_shape(data.shape)
    attrs.pop("crs", None)
    attrs.pop("pixel_size_y", None)
    ox, oy = _placed((x0, y0), origin)
    return Raster(data, x0 + ox, y0 + oy, dx, dy, attrs, str(crs) if crs else None, name)


def _is_dask(data):
    from .._shared.dask import is_dask_array

    return is_dask_array(data)


def is_lazy(raster):
    """Whether the heights are a Dask array (computed chunk by chunk by the streaming writers)."""
    return _is_dask(raster.heights)


def to_dataarray(raster):
    """The DataArray a reader returns: dims ("y", "x"), coordinates, restored attributes."""
    geographic = crs_is_geographic(raster.crs)
    units = ("degrees_east", "degrees_north") if geographic else ("m", "m")
    return xr.DataArray(
        raster.heights,
        dims=("y", "x"),
        coords={
            "y": ("y", raster.y, {"units": units[1]}),
            "x": ("x", raster.x, {"units": units[0]}),
        },
        name=raster.name,
        attrs=raster.geo_attrs(),
    )


def check_crs(crs):
    """``crs`` as given if it is None or a CRS rasterio's ``CRS.from_user_input`` parses (an
    ``EPSG:`` code, WKT, PROJ text); an empty or unknown one is refused.

    >>> check_crs("EPSG:32633")
    'EPSG:32633'
    >>> check_crs("")
    Traceback (most recent call last):
    ...
    anisoterrain.AnisoterrainError: crs must be a CRS such as EPSG:32633, WKT or PROJ text, got ''
    """
    if crs is None:
        return None
    from rasterio.crs import CRS
    from rasterio.errors import CRSError

    text = str(crs).strip()
    try:
        if text:
            CRS.from_user_input(text)
            return crs
    except CRSError:
        pass
    raise AnisoterrainError(f"crs must be a CRS such as EPSG:32633, WKT or PROJ text, got {crs!r}")


def crs_is_geographic(crs):
    """Whether ``crs`` (anything rasterio's ``CRS.from_user_input`` takes) is geographic.

    The one answer of the package: rasterio's ``CRS.is_geographic``; no CRS, or one rasterio
    cannot parse (:class:`rasterio.errors.CRSError`), is not geographic (its units are unknown,
    the coordinates are kept as they are).

    >>> crs_is_geographic("EPSG:4326"), crs_is_geographic("EPSG:32633"), crs_is_geographic(None)
    (True, False, False)
    """
    if not crs:
        return False
    from rasterio.crs import CRS
    from rasterio.errors import CRSError

    try:
        return bool(CRS.from_user_input(crs).is_geographic)
    except CRSError:
        return False


def plain_attrs(attrs):
    """Attributes with NumPy scalars and arrays turned into Python numbers and lists."""
    return {str(key): _plain(value) for key, value in dict(attrs).items()}


def _plain(value):
    if isinstance(value, np.ndarray):
        return [_plain(v) for v in value.tolist()] if value.ndim else _plain(value.item())
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, numbers.Integral):
        return int(value)
    if isinstance(value, numbers.Real):
        return float(value)
    if isinstance(value, bytes):
        return value.decode("utf-8", "replace")
    return value


def attrs_to_json(attrs):
    """Attributes as one JSON text (what GeoTIFF tags, ENVI headers and sidecars keep)."""
    return json.dumps(plain_attrs(attrs), sort_keys=True, default=str)
