"""The layers of a routed DEM that users take away: :func:`flow_layers` and :func:`write_layers`.

========================  =======  ======  ==================================================================
layer                     type     units   values
========================  =======  ======  ==================================================================
``filled``                float64  m       the heights routed on (depressions filled or breached); NaN nodata
``lake_depth``            float32  m       filled minus raw height, 0 off the depressions; NaN nodata
``d8``                    uint8    1       ESRI D8 code of the flow direction in world directions: 1 E, 2 SE,
                                           4 S, 8 SW, 16 W, 32 NW, 64 N, 128 NE; 0 at an outlet, a pit
                                           left unfilled and a nodata node
``area``                  float64  m2      drainage area, the node's own cell included; NaN nodata
``strahler``              uint8    1       Strahler order of the river network, 0 off it
``basins``                uint32   1       drainage basin, 1 .. N (the nodes that reach one outlet); 0 nodata
``rivers``                uint8    1       1 where the drainage area is at least the river threshold, else 0
========================  =======  ======  ==================================================================

``filled`` is float64 because the epsilon gradient of priority-flood filling is a few units in the
last place of a float64 height: a float32 copy would turn filled depressions back into flats. Every
layer is on the DEM's grid, with its coordinates and CRS; the writing is :mod:`anisoterrain.io`'s
(:func:`~anisoterrain.io.write_layer_set`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .._shared.errors import AnisoterrainError
from .routing import FlowRoutes

__all__ = ["D8_CODES", "LAKE_DEPTH", "LAYERS", "check_river_threshold", "flow_layers", "lake_mask", "write_layers"]

#: D8 code -> the world direction of the flow (ESRI, GDAL, TauDEM's "ESRI" option).
D8_CODES = {1: "E", 2: "SE", 4: "S", 8: "SW", 16: "W", 32: "NW", 64: "N", 128: "NE"}
_D8_WORDS = "east south_east south south_west west north_west north north_east"

#: Layer name -> (sample type, units, long name).
LAYERS = {
    "filled": ("float64", "m", "filled DEM: the heights routed on (depressions filled or breached)"),
    "lake_depth": ("float32", "m", "depth of the filled depressions (filled minus raw height), 0 elsewhere"),
    "d8": (
        "uint8",
        "1",
        "D8 flow direction, ESRI codes in world directions: 1 E, 2 SE, 4 S, 8 SW, 16 W, 32 NW, 64 N, 128 NE; "
        "0 at an outlet, a pit and nodata",
    ),
    "area": ("float64", "m2", "drainage area (the node's own cell included)"),
    "strahler": ("uint8", "1", "Strahler order of the river network, 0 off it"),
    "basins": ("uint32", "1", "drainage basin label 1..N (nodes draining to one outlet), 0 for nodata"),
    "rivers": ("uint8", "1", "river mask: 1 where the drainage area reaches the river threshold, else 0"),
}


#: A node is in a lake when the filling raised it by more than this (m): the depression rule of
#: :func:`~anisoterrain.landforms.landform_metrics`, above the epsilon steps of a filled flat.
LAKE_DEPTH = 1e-9


def lake_mask(routes: FlowRoutes) -> np.ndarray:
    """The lakes: nodes raised by the filling by more than :data:`LAKE_DEPTH`, (rows, cols) as stored."""
    return routes.lake_depth() > LAKE_DEPTH


def check_river_threshold(routes: FlowRoutes, threshold, name="river_threshold") -> float:
    """``threshold`` as a drainage area in (0, A_max] m^2, A_max the DEM's largest drainage area
    (a larger one has no river at all); an error naming ``name``, the range and the value otherwise.

    >>> import numpy as np
    >>> from anisoterrain.landforms import route
    >>> plane = route(np.add.outer(np.arange(4.0), np.arange(4.0)), pixel_size=10.0)  # edges are outlets
    >>> float(plane.area.max())  # the corner (0, 0) drains itself and the diagonal: 3 cells of 100 m^2
    300.0
    >>> check_river_threshold(plane, 1e6)
    Traceback (most recent call last):
    ...
    anisoterrain.AnisoterrainError: river_threshold must be a drainage area in (0, 300] m^2 (the DEM's largest), got 1e+06
    """
    largest = float(np.nanmax(routes.area))
    try:
        area = float(threshold)
    except (TypeError, ValueError):
        area = math.nan
    if not (math.isfinite(area) and 0.0 < area <= largest):
        shown = f"{area:g}" if math.isfinite(area) else repr(threshold)
        raise AnisoterrainError(
            f"{name} must be a drainage area in (0, {largest:g}] m^2 (the DEM's largest), got {shown}"
        )
    return area


def flow_layers(routes: FlowRoutes, *, river_threshold=1e5) -> dict:
    """The layers of :data:`LAYERS` as DataArrays on the DEM's grid (rows as the grid stores them).

    Parameters
    ----------
    routes : FlowRoutes
        From :func:`~anisoterrain.landforms.route`.
    river_threshold : float
        Drainage area (m^2) of the river network (``rivers``, ``strahler``), in (0, A_max].

    Returns
    -------
    dict
        Layer name -> :class:`xarray.DataArray` with dims ``("y", "x")``, the grid's coordinates,
        and the attributes ``units``, ``long_name`` (``flag_values``, ``flag_meanings`` for the codes
        and the mask), ``crs`` when the grid has one.
    """
    import xarray as xr

    if not isinstance(routes, FlowRoutes):
        raise AnisoterrainError(f"routes must be the FlowRoutes of landforms.route, got {type(routes).__name__}")
    threshold = check_river_threshold(routes, river_threshold)
    nodata = ~np.isfinite(routes.raw)
    rivers = routes.rivers(threshold) & ~nodata
    basins = routes.basins()
    _, labels = np.unique(basins[~nodata], return_inverse=True)
    numbered = np.zeros(routes.shape, dtype=np.uint32)
    numbered[~nodata] = labels.astype(np.uint32) + 1
    lake = routes.lake_depth().astype(np.float32)
    values = {
        "filled": routes.conditioned.astype(np.float64),
        "lake_depth": np.where(nodata, np.float32(np.nan), lake),
        "d8": np.where(nodata, 0, routes.d8_codes()).astype(np.uint8),
        "area": np.where(nodata, np.nan, routes.area),
        "strahler": np.where(rivers, routes.strahler(threshold), 0).astype(np.uint8),
        "basins": numbered,
        "rivers": rivers.astype(np.uint8),
    }
    extra: dict[str, dict[str, Any]] = {
        "d8": {"flag_values": list(D8_CODES), "flag_meanings": _D8_WORDS},
        "rivers": {"flag_values": [0, 1], "flag_meanings": "no_river river", "river_threshold_m2": threshold},
        "strahler": {"river_threshold_m2": threshold},
    }
    grid = routes.grid
    template = grid.to_dataarray()
    geometry = {key: template.attrs[key] for key in ("pixel_size", "pixel_size_y", "crs") if key in template.attrs}
    out = {}
    for name, (dtype, units, long_name) in LAYERS.items():
        data = np.ascontiguousarray(values[name], dtype=dtype)
        attrs = {"units": units, "long_name": long_name, **extra.get(name, {}), **geometry}
        out[name] = xr.DataArray(data, dims=("y", "x"), coords=template.coords, name=name, attrs=attrs)
    return out


def write_layers(routes: FlowRoutes, folder, *, format="tif", river_threshold=1e5, force=False):
    """Write the layers of :data:`LAYERS` into ``folder``, one file per layer, and ``layers.json``.

    All or nothing (:func:`anisoterrain.io.write_layer_set`): a failure leaves no partial folder.

    Parameters
    ----------
    routes : FlowRoutes
        From :func:`~anisoterrain.landforms.route`.
    folder : str or Path
        Created (its parent must exist); an existing folder with files of these names needs ``force``.
    format : {"tif", "nc", "zarr", "npy", "envi"}
        GeoTIFF, NetCDF-4 (CF-1.8), Zarr, NumPy with sidecar, ENVI (:data:`anisoterrain.io.LAYER_FORMATS`).
    river_threshold : float
        Drainage area (m^2) of the river network (``rivers``, ``strahler``).
    force : bool
        Replace the files of an earlier set.

    Returns
    -------
    dict
        Layer name -> path of its data file.

    Examples
    --------
    >>> import tempfile, pathlib, numpy as np
    >>> from anisoterrain.landforms import route, write_layers
    >>> z = np.add.outer(np.arange(20.0), np.abs(np.arange(21.0) - 10))  # a valley draining south
    >>> files = write_layers(route(z, pixel_size=10.0), pathlib.Path(tempfile.mkdtemp()) / "layers",
    ...                      river_threshold=1000.0)
    >>> sorted(files)
    ['area', 'basins', 'd8', 'filled', 'lake_depth', 'rivers', 'strahler']
    """
    from ..io import check_layer_set, write_layer_set

    check_layer_set(folder, list(LAYERS), fmt=format, force=force)  # before any work
    layers = flow_layers(routes, river_threshold=river_threshold)
    grid = routes.grid
    dx, dy = routes.pixel_size
    manifest = {
        "source": grid.source,
        "pixel_size_m": [dx, dy] if not math.isclose(dx, dy, rel_tol=1e-12) else dx,
        "river_threshold_m2": float(layers["rivers"].attrs["river_threshold_m2"]),
        "boundaries": routes.boundaries if isinstance(routes.boundaries, str) else list(routes.boundaries),
    }
    return write_layer_set(folder, list(layers.values()), fmt=format, force=force, manifest=manifest)
