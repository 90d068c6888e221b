"""Landforms: flow routing over a DEM and the landform metrics geomorphologists compare.

- ``routing``: :func:`route` conditions a DEM (priority-flood filling, breaching) and builds its D8 flow
  graph (:class:`FlowRoutes`: receivers, distances, a stack from the outlets upstream, drainage area),
  with the derived layers (basins, Strahler order, flow length, D8 codes, rivers, lakes);
- ``erosion``: :func:`erode` (routing, stream power, hillslope diffusion per step) with an
  :class:`ErosionSpec` or a preset (docs/erosion.md);
- ``metrics``: :func:`landform_metrics` (pits, depressions, slope-area concavity, steepness, Hack's
  exponent, hypsometry, drainage density, bifurcation ratio, slope and curvature), defined in
  docs/theory.md#landform-metrics;
- ``layers``: :func:`write_layers` writes the layers users take away (filled DEM, lake depth, D8 codes,
  drainage area, Strahler order, basins, rivers) through :mod:`anisoterrain.io`, and
  :func:`write_erosion_layers` the eroded DEM with the weight maps of its run (flow, erosion,
  deposition, talus, wetness; :func:`erode_with_layers`).

The numerics run in the Rust core (``_shared._core.flow_*``); this layer reads the grid once, keeps its
rows as stored, and computes the statistics with NumPy.
"""

from .erosion import PRESETS, ErosionSpec, erode, erode_with_layers, preset
from .layers import erosion_layers, flow_layers, write_erosion_layers, write_layers
from .metrics import LandformMetrics, MetricSpec, landform_metrics
from .routing import FlowRoutes, route

__all__ = [
    "PRESETS",
    "ErosionSpec",
    "FlowRoutes",
    "LandformMetrics",
    "MetricSpec",
    "erode",
    "erode_with_layers",
    "erosion_layers",
    "flow_layers",
    "landform_metrics",
    "preset",
    "route",
    "write_erosion_layers",
    "write_layers",
]
