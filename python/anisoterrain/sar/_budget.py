"""What a SAR image simulation will cost, estimated from the DEM and the geometry before any work,
and the refusal of a job that would not fit in memory or would run for many minutes.

The image accumulates every facet into the (azimuth, slant range) cells its footprint covers
(:mod:`.image`, the accumulation in the Rust core), so its work is a cost per DEM node (the
node geometry, the backscatter, the speckle), a cost per (facet, cell) pair and a cost per
slant cell (the totals, their resampling), and its memory the cells and a few dozen per-node
arrays:

* a facet covers about ``1 + (w_u sin(phi) + |grad z| (dx + dy) cos(phi)) / delta_r`` range cells
  and ``1 + w_v / delta_s`` azimuth cells, with ``w_u = dx |u_x| + dy |u_y|`` and
  ``w_v = dx |v_x| + dy |v_y|`` its extent along the look and the flight and phi the incidence
  (slant range changes by ``sin(phi)`` per meter of ground range and ``cos(phi)`` per meter of
  height);
* the slant grid spans the scene's extent along the look times sin(phi) plus its height range
  times cos(phi) in range, and its extent along the flight in azimuth.

The rates are half those measured with two threads on this project's 2-core machine
(`benchmarks/bench_sar.py --budget` prints the estimate beside the measured time), so that the
estimate errs long on one core.

A DEM whose heights are not meters (the counts of a 16-bit PNG without its sidecar, up to
65535) or whose pixel size is far too small makes every facet cover thousands of cells and the
slant grid billions: the memory rule or the time limit refuses it in milliseconds.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from .._shared.errors import AnisoterrainError
from .._shared.validate import check_memory

__all__ = [
    "CELLS_PER_SECOND",
    "FUSED_CELL_BYTES",
    "FUSED_NODE_BYTES",
    "GRADIENT_POINTS",
    "MAX_SECONDS",
    "NODES_PER_SECOND",
    "PAIRS_PER_SECOND",
    "check_budget",
    "estimate",
]

#: DEM nodes per second (node geometry, backscatter, speckle, layers): measured 1.0e6 with two threads.
NODES_PER_SECOND = 5e5
#: (facet, cell) pairs accumulated per second: measured 1.4e8 with two threads (fBm DEMs of
#: 129^2 to 2049^2 nodes with 100 m to 65 km of relief).
PAIRS_PER_SECOND = 7e7
#: Slant cells per second (totals allocated, summed and resampled): measured 8.7e7 with two threads.
CELLS_PER_SECOND = 4e7
#: A simulation estimated to take longer than this is refused.
MAX_SECONDS = 600.0
#: Bytes per slant cell (the accumulated totals and the output layers, float64) and per node
#: (the node geometry, the facets' corners and the output layers on the padded DEM).
CELL_BYTES, NODE_BYTES = 8 * 12, 8 * 40
#: Nodes whose slopes give the mean gradient of the estimate.
GRADIENT_POINTS = 1 << 18
#: The same for the fused passes (:mod:`._fused`): the float32 cell arrays of the image and the
#: illuminated area per slant cell; per DEM node the six float32 layers and the uint8 mask.
FUSED_CELL_BYTES, FUSED_NODE_BYTES = 4 * 2, 4 * 6 + 1
#: Border nodes the image may add on every side (:data:`anisoterrain.sar._fused._MAX_PAD`).
BORDER = 65


def estimate(heights, dx, dy, sensor, *, range_spacing, azimuth_spacing, fused=False):
    """``(seconds, nbytes, (n_azimuth, n_range))``: the estimated time, the bytes and the slant grid
    of the image of ``heights`` (rows along increasing y), as the module docstring derives; the
    bytes of the fused passes when ``fused`` (:mod:`._fused`: nothing per padded node)."""
    from ..generation.terrain import _gradient_rows

    rows, cols = heights.shape
    phi = math.radians(sensor.incidence)
    (ux, uy), (vx, vy) = sensor.look, sensor.flight
    with np.errstate(invalid="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all missing: no span
        span = float(np.nanmax(heights) - np.nanmin(heights))  # no copy of the DEM
    span = span if math.isfinite(span) else 0.0
    extent_u = (cols - 1) * dx * abs(ux) + (rows - 1) * dy * abs(uy)
    extent_v = (cols - 1) * dx * abs(vx) + (rows - 1) * dy * abs(vy)
    n_range = (extent_u * math.sin(phi) + span * math.cos(phi)) / range_spacing + 1 + 2 * BORDER
    n_azimuth = extent_v / azimuth_spacing + 1 + 2 * BORDER
    # the mean slope from a sample of rows (at most GRADIENT_POINTS nodes: a few MB whatever the DEM)
    grad = _gradient_rows(heights, (dx, dy), GRADIENT_POINTS) if min(rows, cols) >= 3 else np.zeros(1)
    grad = grad if grad.size else np.zeros(1)
    w_u, w_v = dx * abs(ux) + dy * abs(uy), dx * abs(vx) + dy * abs(vy)

    def range_cells(gradient):
        return 1 + (w_u * math.sin(phi) + gradient * (dx + dy) * math.cos(phi)) / range_spacing

    nodes = (rows + 2 * BORDER) * (cols + 2 * BORDER)
    pairs = rows * cols * range_cells(float(grad.mean())) * (1 + w_v / azimuth_spacing)
    seconds = nodes / NODES_PER_SECOND + pairs / PAIRS_PER_SECOND + n_range * n_azimuth / CELLS_PER_SECOND
    nbytes = n_range * n_azimuth * CELL_BYTES + nodes * NODE_BYTES
    if fused:
        nbytes = n_range * n_azimuth * FUSED_CELL_BYTES + rows * cols * FUSED_NODE_BYTES
    return seconds, nbytes, (n_azimuth, n_range)


def check_budget(heights, dx, dy, sensor, *, range_spacing, azimuth_spacing, fused=False):
    """Refuse an image that would not fit in memory (MemoryError, the rule of
    :func:`anisoterrain._validate.check_memory`) or would take more than :data:`MAX_SECONDS`
    (ValueError), before any work."""
    seconds, nbytes, (n_az, n_r) = estimate(
        heights, dx, dy, sensor, range_spacing=range_spacing, azimuth_spacing=azimuth_spacing, fused=fused
    )
    rows, cols = heights.shape
    advice = (
        "check that the heights are in meters and the pixel size is right (a 16-bit PNG or .r16 without its "
        "sidecar holds counts, not meters), or give coarser range and azimuth spacings"
    )
    what = f"the SAR image of a {rows} x {cols} DEM ({n_az:.0f} x {n_r:.0f} slant cells)"
    check_memory(nbytes, what, advice)
    if seconds > MAX_SECONDS:
        raise AnisoterrainError(
            f"input DEM must give a SAR image of at most {MAX_SECONDS / 60:.0f} minutes of work, got an estimated "
            f"{seconds / 60:.0f} minutes ({n_az:.0f} x {n_r:.0f} slant cells); {advice}"
        )
