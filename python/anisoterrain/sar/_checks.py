"""Argument checks shared by the SAR modules: the package's checks (:mod:`anisoterrain._validate`)
under the names the SAR code uses, and the one reading of a DEM input (:func:`dem_array`)."""

from __future__ import annotations

import numpy as np

from .._shared.errors import AnisoterrainError
from .._shared.validate import check_int, check_number, check_positive
from ..grid import as_grid

__all__ = ["dem_array", "finite", "in_open_interval", "positive", "positive_int"]


def finite(name, value, unit=""):
    """``value`` as a finite float, else a ValueError naming ``name``."""
    return check_number(name, value, unit=unit)


def positive(name, value, unit=""):
    """``value`` as a finite float > 0."""
    return check_positive(name, value, unit)


def in_open_interval(name, value, low, high, unit=""):
    """``value`` as a finite float in the open interval (low, high)."""
    return check_number(name, value, low, high, lo_open=True, hi_open=True, unit=unit)


def positive_int(name, value):
    """``value`` as an int >= 1 (bools and floats refused)."""
    return check_int(name, value, minimum=1)


def dem_array(dem, pixel_size=None, dtype=np.float64):
    """A DEM's heights with rows in the order of increasing y, its spacing and its grid.

    The input is read by :func:`anisoterrain.grid.as_grid` (``pixel_size`` is ``(dx, dy)`` or
    one number, in meters; a :class:`~anisoterrain.grid.Grid` is used as it is). Returns
    ``(heights, (dx, dy), origin, coords)``: contiguous heights of ``dtype`` (None: float32
    heights stay float32, without a copy when they can, anything else is float64); spacings in meters, x first as
    everywhere in the package; ``origin`` the
    (row, col) of the first node in its world (from the ``window`` attribute of
    :func:`anisoterrain.generate`, (0, 0) otherwise), which seeds the speckle so that a tile
    gets the speckle of the same part of the whole; ``coords`` the (y, x) coordinates. A DEM
    stored north-up (y decreasing with the row) is flipped, so that row 0 is always the
    smallest y, the side of the sensor.

    Raises
    ------
    ValueError
        No spacing known (a bare array needs ``pixel_size``), a geographic DEM (degrees),
        fewer than 2 x 2 heights, or anything :func:`~anisoterrain.grid.as_grid` refuses.
    """
    grid = as_grid(dem, pixel_size=pixel_size)
    if grid.units != "m":
        raise AnisoterrainError(
            "pixel_size is required: the DEM has no spacing in its coordinates or attrs (meters per pixel, or (dx, dy))"
        )
    if grid.geographic:
        raise AnisoterrainError(
            "dem must have coordinates in meters, got a geographic DEM (degrees); reproject it to a projected CRS "
            "(anisoterrain.io.reproject(dem, 'utm'), or anisoterrain convert IN OUT.tif --crs utm)"
        )
    if min(grid.shape) < 2:
        raise AnisoterrainError(f"dem must be a 2-D array of at least 2 x 2 heights, got shape {grid.shape}")
    grid = grid.y_increasing()
    window = grid.attrs.get("window")
    origin = (int(window[0]), int(window[1])) if window is not None and len(window) == 4 else (0, 0)
    if dtype is None:
        dtype = np.float32 if grid.heights.dtype == np.float32 else np.float64
    heights = np.ascontiguousarray(grid.heights, dtype=dtype)
    return heights, grid.pixel_size, origin, {"y": grid.y, "x": grid.x}
