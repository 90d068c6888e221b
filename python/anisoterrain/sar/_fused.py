"""The ground-geometry image of :func:`~anisoterrain.sar.image.simulate` in fused passes of the
Rust core (``crates/anisoterrain-core/src/sar/fused.rs``), for the named backscatter models.

The formulas are those of :mod:`.image` and :mod:`.geometry`; the passes only compute them
without per-node arrays, with the GIL released and in parallel, reading the DEM's float32 or
float64 heights as they are (the border beyond the DEM, its odd reflection, is read on the
fly instead of padded):

1. the extents of the valid nodes (azimuth, ground and slant range) and the slant grid;
2. the layover and shadow masks (uint8, the only per-node array kept from here to the end);
3. the facets summed into the slant cells, each facet's geometry, backscatter and corners
   computed where it is summed; every block of 16 azimuth rows is summed in float64 by one task
   and stored as two float32 cell arrays, the image in its radiometry and the illuminated area;
4. the illuminated area sampled at the nodes, then the image with the speckle and its dB
   (float32), each cell array dropped once sampled, then the node layers (local incidence,
   slant range, foreshortening, float32).

So the peak memory is the outputs (six float32 layers and the mask: 6.25 times the DEM's
float32 bytes) and, while sampling, the two float32 cell arrays; nothing the size of the DEM is
float64 unless the DEM itself is.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .._shared.errors import AnisoterrainError
from .backscatter import cosine_law, muhleman
from .geometry import horizontal_coordinates, oblique_lines
from .speckle import PROCESS_SPECKLE

__all__ = ["border_width", "fused_ground_image", "law_of"]

_MAX_PAD = 64  # at most this many border nodes are added


def border_width(heights, dx, dy, sensor, nadir, centre, range_spacing, azimuth_spacing):
    """Nodes to add around the DEM (odd reflection) so that its edge cells are fully covered.

    The tent weights of an edge cell reach one cell beyond it, so the added border must span
    two cells in every coordinate that changes across the edge: across the first and last
    rows and columns, at least 2 * spacing / (the 10th percentile of the change per node).
    """
    depth = sensor.altitude
    need = 2
    for axis in (0, 1):
        for edge in (slice(0, 2), slice(-2, None)):
            part = np.asarray(heights[edge, :] if axis == 0 else heights[:, edge], dtype=np.float64)
            offset = (
                (0, 0) if edge.start == 0 else ((heights.shape[0] - 2, 0) if axis == 0 else (0, heights.shape[1] - 2))
            )
            az, ground = horizontal_coordinates(
                part.shape, dx, dy, sensor, centre=centre, nadir_distance=nadir, offset=offset
            )
            slant = np.hypot(ground, depth - part)
            for values, spacing in ((slant, range_spacing), (az, azimuth_spacing)):
                step = np.abs(np.diff(values, axis=axis))
                step = step[np.isfinite(step)]
                if step.size == 0:
                    continue
                typical = float(np.percentile(step, 10))
                if typical > 1e-6 * spacing:
                    need = max(need, math.ceil(2 * spacing / typical))
    return min(need, _MAX_PAD)


@dataclasses.dataclass(frozen=True)
class _SlantGrid:
    """The (azimuth, slant range) cells: the first cell's centre, the spacings and the counts."""

    azimuth0: float
    range0: float
    azimuth_spacing: float
    range_spacing: float
    n_azimuth: int
    n_range: int


def _grid_from_extents(extents, azimuth_spacing, range_spacing):
    """The cells from the first node on for nodes that span ``extents`` = (azimuth min, azimuth
    max, ground min, ground max, slant min, slant max)."""
    azimuth0, range0 = float(extents[0]), float(extents[4])
    n_r = int(math.floor((float(extents[5]) - range0) / range_spacing)) + 1
    n_a = int(math.floor((float(extents[1]) - azimuth0) / azimuth_spacing)) + 1
    if n_a * n_r > 1 << 31:
        raise AnisoterrainError(
            f"the slant grid would have {n_a} x {n_r} cells; choose larger range_spacing/azimuth_spacing"
        )
    return _SlantGrid(azimuth0, range0, azimuth_spacing, range_spacing, n_a, n_r)


def law_of(surface):
    """The core's ``(name, k, n)`` of a surface's backscatter model, or None for a callable."""
    params = dict(surface.backscatter_params or {})
    if surface.backscatter in ("muhleman", muhleman):
        return ("muhleman", 0.0, 0.0)
    if surface.backscatter in ("cosine", cosine_law):
        return ("cosine", float(params.get("k", 1.0)), float(params.get("n", 2.0)))
    return None


@dataclasses.dataclass(frozen=True)
class _Placed:
    """Where the DEM lies under the sensor: what the attributes and the core's passes need."""

    reference_height: float
    nadir_distance: float
    scene: tuple  # (border, (dx, dy), altitude, look, flight, centre, nadir_distance)
    source: np.ndarray  # the heights, with ``scene[0]`` border nodes already added
    pad: int  # facets beyond every edge


def _placed(heights, spacing, sensor, reference_height, cells):
    """The DEM placed under ``sensor`` (:class:`_Placed`); ``cells`` the (azimuth, range)
    spacings for the border the facets need (:func:`.image.border_width`)."""
    (dx, dy), (rows, cols) = spacing, heights.shape
    centre = ((cols - 1) / 2 * dx, (rows - 1) / 2 * dy)
    nadir = (sensor.altitude - reference_height) * math.tan(math.radians(sensor.incidence))
    pad = border_width(heights, dx, dy, sensor, nadir, centre, cells[1], cells[0])
    # one odd reflection read on the fly reaches pad + 1 nodes when the DEM is wider than that
    if pad + 2 <= min(rows, cols):
        source, stored = heights, 0
    else:
        source, stored = (
            np.pad(np.asarray(heights, dtype=np.float64), pad + 1, mode="reflect", reflect_type="odd"),
            pad + 1,
        )
    scene = (stored, (float(dx), float(dy)), sensor.altitude, sensor.look, sensor.flight, centre, nadir)
    # the ground range is affine: its least value over the facets' nodes is at a corner
    ux, uy = sensor.look
    ground = [
        nadir + ((j * dx - centre[0]) * ux + (i * dy - centre[1]) * uy)
        for i in (-pad - 1, rows + pad)
        for j in (-pad - 1, cols + pad)
    ]
    if min(ground) <= 0:
        raise AnisoterrainError(
            f"the scene reaches the sensor's nadir track: incidence must be larger for a scene "
            f"{max(ground) - min(ground):.0f} m wide in range at altitude {sensor.altitude:g} m, got {sensor.incidence:g}"
        )
    return _Placed(reference_height, nadir, scene, np.ascontiguousarray(source), pad)


def _masks(placed, sensor, extents, spacing):
    """Layover and shadow of the DEM's nodes, as :func:`.geometry.radar_masks` scans them."""
    from .._shared import _core

    if sensor.axis_aligned:
        look = int(sensor.look_azimuth)
        return _core.sar_image_masks(placed.source, placed.scene, axis=(look in (90, 270), look in (180, 270)))
    centre, nadir = placed.scene[5], placed.scene[6]
    corners = horizontal_coordinates((2, 2), *spacing, sensor, centre=centre, nadir_distance=nadir)
    lines = oblique_lines(extents[:4], corners, sensor, spacing)
    return _core.sar_image_masks(placed.source, placed.scene, oblique=lines)


def fused_ground_image(heights, spacing, sensor, image, law, strength, cells, origin):
    """``(layers, placed)``: the layers of the ground-geometry image of ``heights`` (float32,
    rows along increasing y) with pixel ``spacing`` (dx, dy), seen by ``sensor``, for the
    :class:`~.image.ImageSpec` ``image``, the core's ``law`` (:func:`law_of`), the land-cover
    ``strength`` (float64 or None), the cells' (azimuth, range) spacings ``cells`` and the
    (row, col) ``origin`` of the DEM's first node in its world (for the speckle)."""
    from .._shared import _core

    reference_height = image.reference_height
    if reference_height is None:
        finite = np.isfinite(heights)  # the mean of the finite heights without a copy of them
        reference_height = float(
            np.add.reduce(heights, axis=None, where=finite, dtype=np.float64) / np.count_nonzero(finite)
        )
        del finite
    top = float(np.nanmax(heights))
    if not sensor.altitude > max(top, reference_height):
        raise AnisoterrainError(
            f"altitude must be above the DEM's highest point and the reference height "
            f"({max(top, reference_height):g} m), got {sensor.altitude:g}"
        )
    placed = _placed(heights, spacing, sensor, reference_height, cells)
    extents = _core.sar_image_extents(placed.source, placed.scene)
    if not math.isfinite(extents[0]):
        raise AnisoterrainError("dem must have at least one node with finite heights and slopes, got none")
    grid = _grid_from_extents(extents, *cells)
    spec = (grid.azimuth0, grid.range0, grid.azimuth_spacing, grid.range_spacing, grid.n_azimuth, grid.n_range)
    mask = _masks(placed, sensor, extents, spacing)
    depth = sensor.altitude - reference_height
    # the layers that live beside the cells are allocated before them, so that the cells, freed
    # once sampled, are the last large allocation (and go back to the system)
    illuminated, intensity, decibels = (np.empty(heights.shape, dtype=np.float32) for _ in range(3))
    image_cells, area_cells = _core.sar_image_cells(
        placed.source, placed.scene, mask, placed.pad, law, spec, strength, (image.radiometry, depth)
    )
    _core.sar_image_sample(placed.source, placed.scene, spec, area_cells, illuminated)
    del area_cells
    speckle = None if image.looks is None else (int(image.seed), PROCESS_SPECKLE, int(image.looks), origin)
    _core.sar_image_sample(placed.source, placed.scene, spec, image_cells, intensity, speckle, decibels)
    del image_cells
    incidence, slant, foreshortening = _core.sar_image_layers(placed.source, placed.scene)
    layers = {
        "intensity": intensity,
        "intensity_db": decibels,
        "local_incidence": incidence,
        "mask": mask,
        "slant_range": slant,
        "illuminated_area": illuminated,
        "foreshortening": foreshortening,
    }
    return layers, placed, grid
