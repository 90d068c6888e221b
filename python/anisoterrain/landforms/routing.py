"""Flow routing of a DEM: :func:`route` and the :class:`FlowRoutes` it returns.

Rows stay as the grid stores them (a GeoTIFF read from a path has y increasing with the row; a
north-up grid has row 0 at its northern edge), so every layer lines up with its input. The D8 codes follow
the ESRI/GDAL convention in world directions (1 E, 2 SE, 4 S, 8 SW, 16 W, 32 NW, 64 N, 128 NE) whatever the
row order. Node indices are flat row-major, ``row * cols + col``.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .._shared import _core
from .._shared.errors import AnisoterrainError
from .._shared.typing import BoundarySpec, PixelSize
from .._shared.validate import check_choice, check_number
from ..grid import Grid, as_grid

__all__ = ["BOUNDARIES", "FILLS", "FlowRoutes", "route"]

#: Edge statuses: open outlets, closed walls, wrap-around.
BOUNDARIES = ("fixed", "closed", "periodic")
#: Depression handling: priority-flood with an epsilon gradient, flat filling with flat routing,
#: breaching (carving), or none (pits stay sinks).
FILLS = ("epsilon", "flat", "breach", "none")


#: D8 code -> the code of the same step when the rows run south to north (north and south swapped).
_SOUTH_UP_CODES = np.zeros(256, dtype=np.uint8)
for _code, _swapped in {1: 1, 2: 128, 4: 64, 8: 32, 16: 16, 32: 8, 64: 4, 128: 2}.items():
    _SOUTH_UP_CODES[_code] = _swapped


@dataclasses.dataclass(frozen=True, eq=False)
class FlowRoutes:
    """The D8 flow graph of a DEM, on its rows as stored.

    Attributes
    ----------
    raw : ndarray (rows, cols), float64
        The heights as read, NaN for nodata.
    conditioned : ndarray (rows, cols), float64
        The heights routed on (filled or breached), NaN for nodata.
    receivers : ndarray (n,), uint32
        Each node's receiver; an outlet, a sink and a nodata node are their own.
    distance : ndarray (n,), float64
        Distance to the receiver in meters (0 for a root).
    stack : ndarray (n,), uint32
        Every node once, each after its receiver: outlets first.
    area : ndarray (rows, cols), float64
        Drainage area in m^2 (each node contributes dx * dy).
    pixel_size : (dx, dy)
        Meters.
    grid : Grid
        The grid the DEM was read into (CRS, coordinates).
    """

    raw: np.ndarray
    conditioned: np.ndarray
    receivers: np.ndarray
    distance: np.ndarray
    stack: np.ndarray
    area: np.ndarray
    pixel_size: PixelSize
    grid: Grid
    boundaries: BoundarySpec = "fixed"

    @property
    def shape(self) -> tuple[int, int]:
        return self.raw.shape

    @property
    def cell_area(self) -> float:
        return self.pixel_size[0] * self.pixel_size[1]

    def slope(self) -> np.ndarray:
        """Slope to the receiver on the conditioned surface, m/m, (rows, cols); 0 at roots."""
        flat = self.conditioned.ravel()
        drop = flat - flat[self.receivers]
        with np.errstate(invalid="ignore", divide="ignore"):
            slope = np.where(self.distance > 0, drop / np.where(self.distance > 0, self.distance, 1.0), 0.0)
        return np.nan_to_num(slope, nan=0.0).reshape(self.shape)

    def basins(self) -> np.ndarray:
        """Basin label of every node (its outlet's rank in the stack), uint32 (rows, cols)."""
        return _core.flow_basins(self.receivers, self.stack, self.shape)

    def flow_length(self) -> np.ndarray:
        """Longest flow path upstream of every node, meters (0 at channel heads and ridges)."""
        return _core.flow_length(self.receivers, self.stack, self.distance, self.shape)

    def rivers(self, threshold: float = 1e5) -> np.ndarray:
        """The river mask: nodes draining at least ``threshold`` m^2."""
        threshold = check_number("threshold", threshold, 0.0, lo_open=True, unit=" (m^2)")
        return self.area >= threshold

    def strahler(self, threshold: float = 1e5) -> np.ndarray:
        """Strahler order of the rivers (:meth:`rivers`), uint8 (rows, cols), 0 off them."""
        return _core.flow_strahler(self.receivers, self.stack, self.rivers(threshold))

    def d8_codes(self) -> np.ndarray:
        """ESRI D8 codes in world directions, uint8 (rows, cols): 1 E, 2 SE, 4 S, 8 SW, 16 W, 32 NW, 64 N,
        128 NE; 0 at roots. (The core numbers them for row 0 north; rows of increasing y swap north and south.)"""
        codes = _core.flow_d8_codes(self.receivers, self.shape, self.boundaries)
        return codes if self.grid.north_up else _SOUTH_UP_CODES[codes]

    def lake_depth(self) -> np.ndarray:
        """Depth of the filled depressions, meters (conditioned minus raw, 0 elsewhere)."""
        return np.nan_to_num(np.maximum(self.conditioned - self.raw, 0.0), nan=0.0)

    def downstream_sum(self, values: np.ndarray) -> np.ndarray:
        """``s[n] = values[n] + s[receiver[n]]``, the sum of ``values`` from each node down to its outlet
        (the roots' values are not included), by pointer doubling: log2(longest path) vectorised passes."""
        total = np.where(self.receivers == np.arange(self.receivers.size), 0.0, np.asarray(values, float).ravel())
        target = self.receivers.astype(np.int64)
        while True:
            step = total[target]
            if not step.any():
                return total.reshape(self.shape)
            total = total + step
            target = target[target]


def route(dem, *, boundaries="fixed", fill="epsilon", epsilon=0.0, pixel_size=None, band=None, threads=None):
    """Condition a DEM and build its D8 flow graph.

    Parameters
    ----------
    dem : Grid, ndarray, xarray.DataArray or path
        Read once by :func:`anisoterrain.grid.as_grid`; its pixel size is used as it is (dx may
        differ from dy; the diagonal distance is ``hypot(dx, dy)``).
    boundaries : {"fixed", "closed", "periodic"} or (north, east, south, west)
        Edge statuses. Fixed edges are outlets; nodata nodes are outlets too.
    fill : {"epsilon", "flat", "breach", "none"}
        Priority-flood filling (Barnes, Lehman & Mulla 2014) with an epsilon gradient so that filled
        flats drain; flat filling with flats routed toward their outlets; breaching; or none.
    epsilon : float
        The rise per filled step in meters (0: one unit in the last place).

    Returns
    -------
    FlowRoutes

    Examples
    --------
    >>> import numpy as np
    >>> z = np.add.outer(np.arange(5.0), np.arange(5.0))  # rising to the south-east
    >>> r = route(z, pixel_size=10.0)
    >>> float(r.area.max()) >= 100.0 and r.d8_codes().shape
    (5, 5)
    """
    grid = dem if isinstance(dem, Grid) else as_grid(dem, pixel_size=pixel_size, band=band)
    if grid.units != "m":
        raise AnisoterrainError("route needs a pixel size in meters: give pixel_size= for a bare array")
    if isinstance(boundaries, str):
        check_choice("boundaries", boundaries, BOUNDARIES)
    else:
        boundaries = tuple(check_choice("boundaries", b, BOUNDARIES) for b in boundaries)
        if len(boundaries) != 4:
            raise AnisoterrainError(
                f"boundaries must be one status or four (north, east, south, west), got {boundaries}"
            )
        if not grid.north_up:  # the core numbers the sides with row 0 north; here row 0 is the southern edge
            boundaries = (boundaries[2], boundaries[1], boundaries[0], boundaries[3])
    check_choice("fill", fill, FILLS)
    raw = np.ascontiguousarray(grid.heights, dtype=np.float64)
    finite = raw[np.isfinite(raw)]
    if finite.size == 0:
        raise AnisoterrainError("the DEM has no height (every node is nodata): nothing to route")
    if finite.min() == finite.max():
        raise AnisoterrainError(f"the DEM is flat (every height is {finite.min():g} m): water has no way to go")
    dx, dy = grid.pixel_size
    conditioned, receivers, distance, stack = _core.flow_route(
        raw, dx, dy, boundaries, fill=fill, epsilon=float(epsilon), threads=threads
    )
    area = _core.flow_accumulate(receivers, stack, raw.shape, dx, dy)
    return FlowRoutes(raw, conditioned, receivers, distance, stack, area, (dx, dy), grid, boundaries)
