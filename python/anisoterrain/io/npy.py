"""NumPy ``.npy`` with a JSON sidecar ``NAME.npy.json`` (spacing, coordinates, attributes).

The array is the DataArray's ``values`` exactly (same dtype, rows in the order of increasing
y), so ``numpy.load`` alone gives the heights; the sidecar lets :func:`read_npy` restore the
coordinates and attributes. Without a sidecar (an array from elsewhere) the reader assumes unit
spacing and the first node at (0, 0).

Reference: NEP 1, "A simple file format for NumPy arrays".
"""

from __future__ import annotations

import numpy as np

from .._shared.errors import AnisoterrainError
from ._atomic import atomic_outputs
from ._raster import Raster
from ._sidecar import check_sidecar, geometry_from_sidecar, read_sidecar, sidecar_path, write_sidecar

__all__ = ["read_npy", "write_npy"]


def write_npy(path, raster, *, force=False, sidecar=True):
    """Write ``raster.heights`` to ``path`` and, unless ``sidecar=False``, its JSON sidecar."""
    targets = [path, sidecar_path(path)] if sidecar else [path]
    with atomic_outputs(targets, force=force) as temps:
        with open(temps[0], "wb") as handle:
            np.save(handle, np.asarray(raster.heights), allow_pickle=False)
        if sidecar:
            write_sidecar(temps[1], raster, "npy", "y-increasing", dtype=str(raster.heights.dtype))


def read_npy(path):
    """Read a 2D ``.npy`` (and its sidecar when present) into a :class:`Raster`."""
    heights = np.load(path, allow_pickle=False)
    if heights.ndim != 2:
        raise AnisoterrainError(f"{path} holds an array of shape {heights.shape}, not a 2D DEM")
    meta = read_sidecar(path)
    check_sidecar(meta, path, heights.shape, heights.dtype)
    if meta and meta.get("row_order") == "north-up":
        heights = heights[::-1]
    return Raster(heights, *geometry_from_sidecar(meta))
