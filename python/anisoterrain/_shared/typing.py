"""Type aliases shared by the annotations of the package and by the stub of the compiled core.

- ``PixelSize``: a pixel-size pair ``(dx, dy)``, x first (the step along a row), both > 0;
- ``PixelSizeInput``: what a ``pixel_size=`` argument takes: one number (square pixels) or a pair
  ``(dx, dy)`` (a tuple or a list);
- ``Window``: ``(row0, col0, rows, cols)`` of a lattice, in units of its spacing (row0, col0 may be
  negative);
- ``Dtype``: the float type a generator computes in, by name;
- ``Net``: the node net of a 2D midpoint displacement;
- ``EdgeStatus``, ``BoundarySpec``: the status of a raster's edge for flow routing, and the boundaries
  a router takes: one status for every edge, or one per edge (north, east, south, west);
- ``FillMethod``: how a router handles depressions.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

__all__ = ["BoundarySpec", "Dtype", "EdgeStatus", "FillMethod", "Net", "PixelSize", "PixelSizeInput", "Window"]

PixelSize = tuple[float, float]
PixelSizeInput = float | Sequence[float]
Window = tuple[int, int, int, int]
Dtype = Literal["float32", "float64"]
Net = Literal["triangle", "quad", "diamond-square"]
EdgeStatus = Literal["fixed", "closed", "periodic"]
BoundarySpec = EdgeStatus | tuple[EdgeStatus, EdgeStatus, EdgeStatus, EdgeStatus]
FillMethod = Literal["epsilon", "flat", "breach", "none"]
