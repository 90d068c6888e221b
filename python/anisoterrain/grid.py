r"""One reading of every DEM input: heights, pixel size, orientation, coordinates, CRS.

:func:`as_grid` turns an array, a masked array, an ``xarray.DataArray`` or a file path into a
:class:`Grid`; :func:`anisoterrain.analysis.directional_hurst`, :func:`anisoterrain.sar.simulate`
(and the other SAR entry points) and :func:`anisoterrain.plot.heightmap` all start from it, so
they agree on the spacing and the orientation of the same input. :func:`anisoterrain.io.write_dem`
reads its input with :func:`anisoterrain.io._raster.raster_from_input`, the floor of the
package, which uses the same rules (``anisoterrain.io`` does not import this module).

Conventions (one per idea)
--------------------------
- A pixel-size pair is ``(dx, dy)``: x first (the step along a row, from one column to the
  next, east), y second (the step from one row to the next), positive. A single number means
  square pixels. The same order in ``pixel_size=`` arguments, in the ``pixel_size`` attribute
  (a number, or ``pixel_size`` = dx with ``pixel_size_y`` = dy, as the readers write it, or a
  pair ``[dx, dy]``), and in every result.
- Heights stay as stored: row 0 is the first row of the array. :attr:`Grid.north_up` says
  whether y decreases with the row (row 0 is the northern edge, as in a GeoTIFF); the readers of
  :mod:`anisoterrain.io` return y increasing with the row, so a GeoTIFF read from a path is not
  north-up here. :meth:`Grid.y_increasing` gives the rows in the order of increasing y.
- Coordinates are regular when every step is within
  :data:`~anisoterrain.io._raster.COORDINATE_RTOL` (1e-6) of the first.
- A CRS is geographic by rasterio's ``CRS.is_geographic``
  (:func:`~anisoterrain.io._raster.crs_is_geographic`); a DataArray is also geographic when its
  dims are named lat/lon/latitude/longitude or its coordinates' units say degrees. A geographic
  grid gets its pixel size in meters at its central latitude (the mean of its first and last
  row's latitude) on the WGS84 ellipsoid, :func:`meters_per_degree`.
- Units: ``"m"`` when a spacing is known (coordinates, the attributes, ``pixel_size``),
  ``"pixel"`` for a bare array without ``pixel_size`` (one unit per pixel).
"""

from __future__ import annotations

import dataclasses
import math
import os

import numpy as np

from ._shared.errors import AnisoterrainError
from ._shared.geodesy import WGS84_A, WGS84_F, meters_per_degree
from .io import (
    COORDINATE_RTOL,
    COUNT_FORMATS,
    attrs_pixel_size,
    coordinate_step,
    crs_is_geographic,
    lacks_sidecar,
    pixel_size_pair,
    sidecar_path,
)

__all__ = ["WGS84_A", "WGS84_F", "Grid", "as_grid", "is_geographic", "meters_per_degree"]

_GEOGRAPHIC_NAMES = {"lat", "lon", "latitude", "longitude"}


@dataclasses.dataclass(frozen=True, eq=False)
class Grid:
    """A regular grid of heights as :func:`as_grid` read it.

    Attributes
    ----------
    heights : ndarray (rows, cols)
        float32 or float64, C-contiguous, rows as stored, NaN where a height is missing
        (masked, nodata or non-finite).
    pixel_size : (float, float)
        ``(dx, dy)``, both > 0, in ``units`` (meters for a geographic grid too).
    x, y : ndarray
        Coordinates of the columns and of the rows, in the CRS's unit (degrees for a geographic
        grid; ``index * pixel size`` when the input had none).
    north_up : bool
        True when y decreases with the row (row 0 is the northern edge).
    units : str
        ``"m"`` or ``"pixel"``: the unit of ``pixel_size`` and :attr:`transform`.
    geographic : bool
        Whether ``x``, ``y`` are longitudes and latitudes in degrees.
    crs : str or None
        The CRS of ``x``, ``y`` when one is known (the ``crs`` attribute).
    attrs : dict
        The input's attributes (empty for an array).
    name : str or None
        The input's variable name (a DataArray's ``name``, a band's description).
    source : str or None
        The file the grid was read from, when it was.

    A grid is read once and handed on: :func:`as_grid` returns a ``Grid`` as it is, and every
    function of the package that takes a DEM takes one. ``grid[r0:r1, c0:c1]`` is a window of
    it, :meth:`to_dataarray` its DataArray.
    """

    heights: np.ndarray
    pixel_size: tuple[float, float]
    x: np.ndarray
    y: np.ndarray
    north_up: bool
    units: str
    geographic: bool = False
    crs: str | None = None
    attrs: dict = dataclasses.field(default_factory=dict)
    name: str | None = None
    source: str | None = None

    @property
    def shape(self) -> tuple[int, int]:
        """(rows, cols)."""
        return self.heights.shape

    @property
    def missing(self) -> np.ndarray:
        """The nodata mask: True where a height is missing."""
        return ~np.isfinite(self.heights)

    @property
    def origin(self) -> tuple[float, float]:
        """Coordinates ``(x, y)`` of the node at row 0, column 0."""
        return float(self.x[0]), float(self.y[0])

    @property
    def step(self) -> tuple[float, float]:
        """Signed ``(dx, dy)`` in ``units``: the world vector of one column step and one row step
        (dy < 0 for a north-up grid)."""
        sx = -1.0 if self.x.size > 1 and self.x[1] < self.x[0] else 1.0
        sy = -1.0 if self.north_up else 1.0
        return sx * self.pixel_size[0], sy * self.pixel_size[1]

    @property
    def transform(self) -> np.ndarray:
        """(2, 2) matrix from a pixel offset ``(dcol, drow)`` to a world vector in ``units``:
        ``world = transform @ (dcol, drow)``."""
        return np.diag(self.step)

    def y_increasing(self) -> Grid:
        """This grid with its rows in the order of increasing y (itself when already so)."""
        if not self.north_up:
            return self
        return dataclasses.replace(
            self, heights=np.ascontiguousarray(self.heights[::-1]), y=self.y[::-1].copy(), north_up=False
        )

    def __getitem__(self, key) -> Grid:
        """``grid[r0:r1, c0:c1]``: the window of rows ``r0:r1`` and columns ``c0:c1`` (slices of
        step 1), with its coordinates, spacing and attributes."""
        rows, cols = key
        if not all(isinstance(s, slice) and s.step in (None, 1) for s in (rows, cols)):
            raise TypeError(f"a Grid is indexed by two slices of step 1, got {key!r}")
        return dataclasses.replace(
            self, heights=np.ascontiguousarray(self.heights[rows, cols]), x=self.x[cols], y=self.y[rows]
        )

    def with_pixel_size(self, pixel_size) -> Grid:
        """This grid with the spacing ``pixel_size`` (``(dx, dy)`` or one number, meters), as
        :func:`as_grid` gives it to a DataArray: itself when that is its spacing already (within
        :data:`~anisoterrain.io.COORDINATE_RTOL`); otherwise its coordinates are laid out again
        from the first node, in their directions (a geographic grid keeps its degrees)."""
        dx, dy = pixel_size_pair(pixel_size)
        if self.units == "m" and all(
            math.isclose(a, b, rel_tol=COORDINATE_RTOL) for a, b in zip((dx, dy), self.pixel_size)
        ):
            return self
        x, y = (self.x, self.y) if self.geographic else (_relaid(self.x, dx), _relaid(self.y, dy))
        return dataclasses.replace(self, pixel_size=(dx, dy), x=x, y=y, units="m")

    def to_dataarray(self):
        """The grid as an ``xarray.DataArray``: dims ``("y", "x")`` with the rows as stored, the
        coordinates ``x``, ``y`` (none for a grid in pixels), the attributes with the spacing
        (``pixel_size``, ``pixel_size_y``; a geographic grid keeps its own) and the ``crs``.
        :func:`as_grid` reads it back as this grid."""
        import xarray as xr

        attrs = dict(self.attrs)
        coords = {}
        if self.units == "m":
            units = ("degrees_east", "degrees_north") if self.geographic else ("m", "m")
            coords = {"y": ("y", self.y, {"units": units[1]}), "x": ("x", self.x, {"units": units[0]})}
        if not self.geographic:
            attrs.pop("pixel_size_y", None)
            attrs.pop("pixel_size", None)
            if self.units == "m":
                attrs["pixel_size"] = float(self.pixel_size[0])
                if not math.isclose(*self.pixel_size, rel_tol=1e-12):
                    attrs["pixel_size_y"] = float(self.pixel_size[1])
        if self.crs:
            attrs["crs"] = self.crs
        return xr.DataArray(self.heights, dims=("y", "x"), coords=coords, name=self.name or "height", attrs=attrs)


def _relaid(coord, size):
    """A coordinate laid out again from its first node with steps of ``size``, in its direction."""
    if coord.size < 2:
        return coord
    return coord[0] + np.arange(coord.size) * math.copysign(size, coord[1] - coord[0])


def is_geographic(dem) -> bool:
    """Whether a DataArray's coordinates are degrees of longitude and latitude.

    True when a dim is named lat/lon/latitude/longitude, a coordinate's ``units`` attribute
    mentions degrees, or its ``crs`` attribute is geographic (rasterio's answer,
    :func:`~anisoterrain.io._raster.crs_is_geographic`).
    """
    if {str(n).lower() for n in dem.dims} & _GEOGRAPHIC_NAMES:
        return True
    units = " ".join(str(dem[n].attrs.get("units", "")).lower() for n in dem.dims if n in dem.coords)
    return "degree" in units or crs_is_geographic(dem.attrs.get("crs"))


def as_grid(dem, *, pixel_size=None, band=None, height_scale=None) -> Grid:
    """Read any DEM input into a :class:`Grid`.

    Parameters
    ----------
    dem : Grid, ndarray, numpy.ma.MaskedArray, xarray.DataArray, str or PathLike
        A 2-D grid of heights (rows, cols). A ``Grid`` is returned as it is (nothing is read or
        converted again). A file is read with :func:`anisoterrain.io.read_dem` (GeoTIFF with
        nodata, .npy with its sidecar, 16-bit PNG, ...). A DataArray's dims are (y, x) in that
        order, whatever their names; its spacing comes from its coordinates, else from its
        ``pixel_size`` attributes.
    pixel_size : float or (float, float), optional
        ``(dx, dy)`` in meters. For a bare array it sets the unit to meters (default: one
        pixel); for a DataArray or a Grid it replaces the spacing of its coordinates (their
        directions are kept; :meth:`Grid.with_pixel_size`).
    band : int or str, optional
        For a file, the band to read, as :func:`anisoterrain.io.read_dem` takes it (a 1-based
        index or a band's name; band 1 by default, without a warning). For an
        ``xarray.Dataset`` (e.g. a SAR product), the variable to read: its name or its 1-based
        index among the data variables. For an array, a DataArray or a Grid it must be None.
    height_scale : float, optional
        For a 16-bit PNG or .r16 file without its sidecar: meters per count (the counts are the
        heights without it). Ignored for a file with a sidecar, which holds its own.

    Returns
    -------
    Grid

    Raises
    ------
    AnisoterrainError
        Not 2-D, not numbers, no finite height, irregular coordinates, a bad ``pixel_size``, a
        geographic grid whose dims are not (latitude, longitude), an unreadable file, a 16-bit
        file without its sidecar and without ``pixel_size``.
    FileNotFoundError
        A path that does not exist.

    Examples
    --------
    >>> import numpy as np
    >>> g = as_grid(np.zeros((3, 4)), pixel_size=(2.0, 3.0))
    >>> g.pixel_size, g.units, g.north_up, g.y.tolist()
    ((2.0, 3.0), 'm', False, [0.0, 3.0, 6.0])
    >>> as_grid(g) is g
    True
    """
    import xarray as xr

    if isinstance(dem, Grid):
        if band is not None:
            raise AnisoterrainError(f"band must be None for a Grid, got {band!r}")
        return dem if pixel_size is None else dem.with_pixel_size(pixel_size)
    source = None
    if isinstance(dem, (str, os.PathLike)):
        source = os.fspath(dem)
        dem, band = _read(dem, pixel_size, band, height_scale), None
    if isinstance(dem, xr.Dataset):
        from .io._band import band_index

        names = list(dem.data_vars)
        if band is None:
            raise AnisoterrainError(f"band must name a variable of the Dataset, got None (it has {names})")
        dem = dem[names[band_index(band, names, "Dataset")]]
    elif band is not None:
        raise AnisoterrainError(f"band must be None for a {type(dem).__name__}, got {band!r}")
    given = None if pixel_size is None else pixel_size_pair(pixel_size)
    if isinstance(dem, xr.DataArray):
        return _from_dataarray(dem, given, source)
    return _from_array(dem, given)


def _read(path, pixel_size=None, band=None, height_scale=None):
    """Read a DEM file (its ``band``, as :func:`anisoterrain.io.read_dem` does). A 16-bit PNG or
    .r16 without its sidecar holds counts without a spacing: it needs ``pixel_size``, and its
    counts become meters by ``height_scale`` when given."""
    from pathlib import Path

    from .io import read_dem

    path = Path(path)
    try:
        if path.suffix.lower() == ".png" and path.exists():
            from .io.raster16 import check_png_heightmap

            check_png_heightmap(path)
        counts = path.suffix.lower() in COUNT_FORMATS and lacks_sidecar(path)
        if counts and pixel_size is None:
            raise AnisoterrainError(
                f"input {path.name} has no sidecar {sidecar_path(path).name}: its 16-bit counts have no pixel size "
                "(give pixel_size, --pixel-size) and no height scale (give height_scale, --height-scale, or write "
                "the sidecar, docs/formats.md)"
            )
        dem = read_dem(path, band=band)
    except FileNotFoundError:
        raise
    except (OSError, RuntimeError) as err:  # rasterio's read errors are OSError subclasses
        raise AnisoterrainError(f"cannot read the DEM {os.fspath(path)}: {err}") from None
    if counts and height_scale is not None:
        from ._shared.validate import check_length

        scale = check_length("height_scale", height_scale, " (meters per count)")
        dem = dem.copy(data=np.asarray(dem.values, dtype=np.float64) * scale)
        dem.attrs.update(input_meters_per_count=scale, units="m")
    return dem


def _heights(values):
    """Float heights, C-contiguous, NaN where missing; the checks every input shares."""
    if np.ma.isMaskedArray(values):
        values = np.ma.filled(np.ma.asarray(values, dtype=np.float64), np.nan)
    values = np.asarray(values)
    if values.ndim != 2:
        raise AnisoterrainError(f"dem must be a 2-D array (rows, cols), got shape {values.shape}")
    if values.dtype not in (np.float32, np.float64):
        if not (np.issubdtype(values.dtype, np.number) or values.dtype == bool):
            raise AnisoterrainError(f"dem must hold numbers, got dtype {values.dtype}")
        values = values.astype(np.float64)
    values = np.ascontiguousarray(values)
    if values.size == 0 or not np.isfinite(values).any():
        raise AnisoterrainError(f"dem must hold a finite height, got shape {values.shape} with no finite heights")
    return values


def _from_array(dem, given):
    heights = _heights(dem)
    rows, cols = heights.shape
    dx, dy = given if given is not None else (1.0, 1.0)
    return Grid(
        heights=heights,
        pixel_size=(dx, dy),
        x=np.arange(cols) * dx,
        y=np.arange(rows) * dy,
        north_up=False,
        units="pixel" if given is None else "m",
    )


def _from_dataarray(dem, given, source=None):
    if dem.ndim != 2:
        raise AnisoterrainError(f"dem must be 2-D (rows, cols), got dims {dem.dims}")
    heights = _heights(dem.values)
    yname, xname = dem.dims
    steps = [coordinate_step(dem[n].values, n) if n in dem.coords else None for n in (xname, yname)]
    geographic = is_geographic(dem)
    if geographic and (str(xname).lower().startswith("lat") or str(yname).lower().startswith("lon")):
        raise AnisoterrainError(f"a geographic dem must have dims (latitude, longitude), got {dem.dims}")
    if None not in steps:
        sizes, units = (abs(steps[0]), abs(steps[1])), "m"
        if geographic:
            east, north = meters_per_degree(float(np.mean(dem[yname].values[[0, -1]])))
            sizes = (sizes[0] * east, sizes[1] * north)
    else:
        recorded = attrs_pixel_size(dem.attrs)
        sizes, units = (recorded, "m") if recorded is not None else ((1.0, 1.0), "pixel")
    if given is not None:
        sizes, units = given, "m"
    rows, cols = heights.shape
    x = _coordinate(dem, xname, cols, sizes[0] if not geographic else None)
    y = _coordinate(dem, yname, rows, sizes[1] if not geographic else None)
    crs = dem.attrs.get("crs")
    return Grid(
        heights=heights,
        pixel_size=(float(sizes[0]), float(sizes[1])),
        x=x,
        y=y,
        north_up=bool(steps[1] is not None and steps[1] < 0),
        units=units,
        geographic=geographic,
        crs=str(crs) if crs else None,
        attrs=dict(dem.attrs),
        name=None if dem.name is None else str(dem.name),
        source=source,
    )


def _coordinate(dem, name, count, size):
    """A dim's coordinate as float64: the stored one, laid out again from its first node when
    ``size`` replaces its spacing, or ``index * size`` when it has none."""
    if name not in dem.coords:
        return np.arange(count) * (size if size is not None else 1.0)
    stored = np.asarray(dem[name].values, dtype=np.float64)
    if size is None or stored.size < 2 or abs(stored[1] - stored[0]) == size:
        return stored
    return stored[0] + np.arange(count) * math.copysign(size, stored[1] - stored[0])
