"""Argument checks shared by the SAR modules: one clear ValueError per bad value."""

from __future__ import annotations

import math
import operator

import numpy as np

__all__ = ["finite", "positive", "in_open_interval", "positive_int", "pixel_sizes", "dem_array"]


def finite(name, value, unit=""):
    """``value`` as a finite float, else a ValueError naming ``name``."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a finite number{unit}, got {value!r}") from None
    if not math.isfinite(number):
        raise ValueError(f"{name} must be a finite number{unit}, got {value!r}")
    return number


def positive(name, value, unit=""):
    """``value`` as a finite float > 0."""
    number = finite(name, value, unit)
    if number <= 0:
        raise ValueError(f"{name} must be a finite number > 0{unit}, got {value!r}")
    return number


def in_open_interval(name, value, low, high, unit=""):
    """``value`` as a float in the open interval (low, high)."""
    number = finite(name, value, unit)
    if not low < number < high:
        raise ValueError(f"{name} must be in ({low:g}, {high:g}){unit}, got {value!r}")
    return number


def positive_int(name, value):
    """``value`` as an int >= 1 (bools and floats refused)."""
    if isinstance(value, bool):
        raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
    try:
        number = operator.index(value)
    except TypeError:
        raise ValueError(f"{name} must be an integer >= 1, got {value!r}") from None
    if number < 1:
        raise ValueError(f"{name} must be an integer >= 1, got {value!r}")
    return number


def pixel_sizes(pixel_size):
    """``pixel_size`` (one number or (dy, dx)) as two floats > 0, meters per row and per column."""
    if np.ndim(pixel_size) == 0:
        size = positive("pixel_size", pixel_size, " (meters)")
        return size, size
    values = tuple(np.ravel(pixel_size))
    if len(values) != 2:
        raise ValueError(f"pixel_size must be a number or (dy, dx), got {pixel_size!r}")
    return positive("pixel_size dy", values[0], " (meters)"), positive("pixel_size dx", values[1], " (meters)")


def dem_array(dem, pixel_size=None):
    """A DEM's heights with rows in the order of increasing y, its spacing and its grid.

    Returns ``(heights, (dy, dx), origin, coords)``: float64 heights; spacings in meters;
    ``origin`` the (row, col) of the first node in its world (from the ``window`` attribute of
    :func:`anisoterrain.generate`, (0, 0) otherwise), which seeds the speckle so that a tile
    gets the speckle of the same part of the whole; ``coords`` the (y, x) coordinates. A
    DataArray whose y decreases with the row (stored north-up) is flipped, so that row 0 is
    always the smallest y, the side of the sensor.
    """
    origin = (0, 0)
    if hasattr(dem, "dims") and hasattr(dem, "values"):
        heights = np.asarray(dem.values, dtype=np.float64)
        if heights.ndim != 2:
            raise ValueError(f"dem must be a 2D array of heights, got shape {heights.shape}")
        if pixel_size is None:
            pixel_size = _spacing_of(dem)
        window = dem.attrs.get("window") if hasattr(dem, "attrs") else None
        if window is not None and len(window) == 4:
            origin = (int(window[0]), int(window[1]))
        ydim, xdim = dem.dims
        y = np.asarray(dem.coords[ydim].values, dtype=np.float64) if ydim in dem.coords else None
        x = np.asarray(dem.coords[xdim].values, dtype=np.float64) if xdim in dem.coords else None
        if y is not None and y.size > 1 and y[1] < y[0]:
            heights, y = heights[::-1], y[::-1]
    else:
        heights = np.asarray(dem, dtype=np.float64)
        x = y = None
        if pixel_size is None:
            raise ValueError("pixel_size is required for a bare array DEM (meters per pixel, or (dy, dx))")
    if heights.ndim != 2 or min(heights.shape) < 2:
        raise ValueError(f"dem must be a 2D array of at least 2 x 2 heights, got shape {heights.shape}")
    if not np.isfinite(heights).any():
        raise ValueError("dem has no finite heights")
    dy, dx = pixel_sizes(pixel_size)
    coords = {
        "y": y if y is not None else np.arange(heights.shape[0]) * dy,
        "x": x if x is not None else np.arange(heights.shape[1]) * dx,
    }
    return np.ascontiguousarray(heights), (dy, dx), origin, coords


def _spacing_of(dem):
    """(dy, dx) of a DataArray from its coordinates, else its ``pixel_size`` attribute."""
    sizes = []
    for dim in dem.dims:
        coord = dem.coords.get(dim)
        if coord is not None and coord.size >= 2:
            step = np.diff(np.asarray(coord.values, dtype=np.float64))
            if step[0] != 0 and np.allclose(step, step[0], rtol=1e-6):
                sizes.append(abs(float(step[0])))
                continue
        sizes.append(None)
    if None in sizes:
        attr = dem.attrs.get("pixel_size")
        if attr is None:
            raise ValueError("pixel_size is required: the DEM's coordinates are not regular and it has no pixel_size attribute")
        return attr
    return tuple(sizes)
