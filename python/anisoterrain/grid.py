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
from .io import attrs_pixel_size, coordinate_step, crs_is_geographic, pixel_size_pair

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


def as_grid(dem, *, pixel_size=None, band=None) -> Grid:
    """Read any DEM input into a :class:`Grid`.

    Parameters
    ----------
    dem : ndarray, numpy.ma.MaskedArray, xarray.DataArray, str or PathLike
        A 2-D grid of heights (rows, cols). A file is read with
        :func:`anisoterrain.io.read_dem` (GeoTIFF with nodata, .npy with its sidecar, 16-bit
        PNG, ...). A DataArray's dims are (y, x) in that order, whatever their names; its
        spacing comes from its coordinates, else from its ``pixel_size`` attributes.
    pixel_size : float or (float, float), optional
        ``(dx, dy)`` in meters. For a bare array it sets the unit to meters (default: one
        pixel); for a DataArray it replaces the spacing of its coordinates (their directions
        are kept).
    band : int or str, optional
        For a file, the band to read, as :func:`anisoterrain.io.read_dem` takes it (a 1-based
        index or a band's name; band 1 by default, without a warning). For an
        ``xarray.Dataset`` (e.g. a SAR product), the variable to read: its name or its 1-based
        index among the data variables. For an array or a DataArray it must be None.

    Returns
    -------
    Grid

    Raises
    ------
    ValueError
        Not 2-D, not numbers, no finite height, irregular coordinates, a bad ``pixel_size``, a
        geographic grid whose dims are not (latitude, longitude), an unreadable file.
    FileNotFoundError
        A path that does not exist.

    Examples
    --------
    >>> import numpy as np
    >>> g = as_grid(np.zeros((3, 4)), pixel_size=(2.0, 3.0))
    >>> g.pixel_size, g.units, g.north_up, g.y.tolist()
    ((2.0, 3.0), 'm', False, [0.0, 3.0, 6.0])
    """
    import xarray as xr

    if isinstance(dem, (str, os.PathLike)):
        dem, band = _read(dem, pixel_size, band), None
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
        return _from_dataarray(dem, given)
    return _from_array(dem, given)


def _read(path, pixel_size=None, band=None):
    """Read a DEM file (its ``band``, as :func:`anisoterrain.io.read_dem` does). A 16-bit PNG or
    .r16 without its sidecar holds counts without a spacing: it needs ``pixel_size``."""
    from pathlib import Path

    from .io import read_dem

    path = Path(path)
    try:
        if path.suffix.lower() == ".png" and path.exists():
            from .io.raster16 import check_png_heightmap

            check_png_heightmap(path)
        if path.suffix.lower() in (".png", ".r16") and pixel_size is None and not Path(f"{path}.json").exists():
            raise AnisoterrainError(
                f"input {path.name} has no sidecar {path.name}.json: its 16-bit counts have no pixel size (give "
                "pixel_size, --pixel-size) and no height scale (write the sidecar, docs/formats.md, or read the "
                "counts and scale them to meters first)"
            )
        return read_dem(path, band=band)
    except FileNotFoundError:
        raise
    except (OSError, RuntimeError) as err:  # rasterio's read errors are OSError subclasses
        raise AnisoterrainError(f"cannot read the DEM {os.fspath(path)}: {err}") from None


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


def _from_dataarray(dem, given):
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
