r"""The layers of a routed DEM that users take away: :func:`flow_layers` and :func:`write_layers`.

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

The weight maps of an erosion run (:func:`erosion_layers`, :func:`write_erosion_layers`), for the
splat maps of game engines and the masks of GIS work, each a float32 in [0, 1] (0 at nodata):

================  ===========================================================================
layer             weight (``A`` drainage area, ``c = dx dy`` the cell area, ``N`` the nodes)
================  ===========================================================================
``flow``          :math:`\ln(A / c) / \ln(A_{max} / c)`: 0 on ridges, 1 at the largest outlet
``erosion``       :math:`e / e_{max}`, :math:`e = \max(h_0 - h_1, 0)`: how far the run lowered the
                  input height :math:`h_0` (m; :math:`h_1` the eroded height)
``deposition``    :math:`d / d_{max}`, :math:`d = \max(h_1 - h_0, 0)`: how far it raised it (deposits,
                  filled depressions and, with an uplift, rock uplift that outpaced erosion; m)
``talus``         :math:`t / t_{max}`, ``t`` the thickness the thermal pass deposited (scree, m);
                  0 everywhere when the run had no thermal pass (``talus = 0``)
``wetness``       the topographic wetness index :math:`w = \ln(a / \tan\beta)` (Beven & Kirkby
                  1979), :math:`a = A / \sqrt{dx\,dy}` the specific catchment area and
                  :math:`\tan\beta = \max(S, 10^{-3})` the D8 slope to the receiver, stretched
                  from its minimum to its maximum: :math:`(w - w_{min}) / (w_{max} - w_{min})`
================  ===========================================================================

Each depth layer keeps its scale in the attribute ``scale_m`` (the meters of weight 1), so
``erosion * scale_m - deposition * scale_m'`` gives back :math:`h_0 - h_1`, the height difference
(the uplift the run added is the attribute ``uplift_m`` of ``deposition``: its largest value); every layer's
``normalisation`` attribute states its formula and ``valid_range`` is ``[0, 1]``. The eroded DEM
goes with them as the layer ``height`` (m, NaN nodata).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .._shared.errors import AnisoterrainError
from .routing import FlowRoutes

__all__ = [
    "D8_CODES",
    "EROSION_LAYERS",
    "LAKE_DEPTH",
    "LAYERS",
    "check_river_threshold",
    "erosion_layers",
    "flow_layers",
    "lake_mask",
    "write_erosion_layers",
    "write_layers",
]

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
    return _on_grid(routes.grid, LAYERS, values, extra)


def _on_grid(grid, table, values, extra):
    """Layer name -> DataArray on ``grid`` for the layers of ``table`` (name -> (type, units, long
    name)), with the attributes of ``extra`` and the grid's geometry."""
    import xarray as xr

    template = grid.to_dataarray()
    geometry = {key: template.attrs[key] for key in ("pixel_size", "pixel_size_y", "crs") if key in template.attrs}
    out = {}
    for name, (dtype, units, long_name) in table.items():
        data = np.ascontiguousarray(values[name], dtype=dtype)
        attrs = {"units": units, "long_name": long_name, **extra.get(name, {}), **geometry}
        out[name] = xr.DataArray(data, dims=("y", "x"), coords=template.coords, name=name, attrs=attrs)
    return out


def _manifest(grid, pixel_size):
    dx, dy = pixel_size
    return {"source": grid.source, "pixel_size_m": [dx, dy] if not math.isclose(dx, dy, rel_tol=1e-12) else dx}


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
    manifest = {
        **_manifest(routes.grid, routes.pixel_size),
        "river_threshold_m2": float(layers["rivers"].attrs["river_threshold_m2"]),
        "boundaries": routes.boundaries if isinstance(routes.boundaries, str) else list(routes.boundaries),
    }
    return write_layer_set(folder, list(layers.values()), fmt=format, force=force, manifest=manifest)


#: The weight maps of an erosion run: name -> (sample type, units, long name); module notes.
EROSION_LAYERS = {
    "flow": ("float32", "1", "flow weight: log drainage area, ln(A/c) / ln(A_max/c)"),
    "erosion": ("float32", "1", "erosion weight: how far the run lowered the input, over its maximum (scale_m)"),
    "deposition": ("float32", "1", "deposition weight: how far the run raised the input, over its maximum (scale_m)"),
    "talus": ("float32", "1", "talus weight: scree deposited by the thermal pass over its maximum (scale_m)"),
    "wetness": ("float32", "1", "wetness weight: topographic wetness index ln(a / tan b), stretched min to max"),
}
#: The smallest slope of the wetness index (a filled flat has a slope of a few ulps).
WETNESS_MIN_SLOPE = 1e-3
#: The eroded DEM's layer in a set written by :func:`write_erosion_layers`.
HEIGHT_LAYER = {"height": ("float32", "m", "eroded heights")}


def _over_max(values, valid):
    """``values / max(values)`` on the valid nodes (0 elsewhere, and 0 everywhere when the maximum
    is 0), and that maximum."""
    values = np.where(valid, values, 0.0)
    top = float(values.max())
    if top > 0.0:
        values /= top
    else:
        values[:] = 0.0
    return values.astype(np.float32), top


def _stretch(values, valid):
    lo, hi = float(values[valid].min()), float(values[valid].max())
    out = np.where(valid, (values - lo) / (hi - lo), 0.0) if hi > lo else np.zeros(values.shape)
    return np.clip(out, 0.0, 1.0).astype(np.float32), (lo, hi)


def erosion_layers(run) -> dict:
    """The weight maps of :data:`EROSION_LAYERS` from an erosion run (module notes for the formulas).

    Parameters
    ----------
    run : ErosionRun
        From :func:`anisoterrain.landforms.erosion._erode` (as
        :func:`~anisoterrain.landforms.erosion.erode_with_layers` makes it).

    Returns
    -------
    dict
        Layer name -> float32 :class:`xarray.DataArray` in [0, 1] on the DEM's grid, with the
        attributes ``units`` (1), ``long_name``, ``normalisation``, ``valid_range`` and, for the
        depth layers, ``scale_m``.
    """
    grid = run.grid
    valid = ~grid.missing
    dx, dy = grid.pixel_size
    cell = dx * dy
    area = run.area.reshape(grid.shape)
    # One float64 temporary at a time; each map is float32 once made.
    flow, log_top = _over_max(np.log(np.maximum(area, cell) / cell), valid)
    net = np.asarray(grid.heights, dtype=np.float64) - run.heights
    erosion, e_top = _over_max(np.maximum(net, 0.0), valid)
    np.negative(net, out=net)
    deposition, d_top = _over_max(np.maximum(net, 0.0), valid)
    del net
    talus, t_top = _over_max(run.talus, valid)
    flat = run.heights.ravel()
    slope = flat - flat[run.receivers]
    np.divide(slope, run.distance, out=slope, where=run.distance > 0)
    slope[run.distance <= 0] = 0.0
    np.nan_to_num(slope, copy=False)
    np.maximum(slope, WETNESS_MIN_SLOPE, out=slope)
    twi = np.log(area.ravel() / math.sqrt(cell) / slope).reshape(grid.shape)
    del slope
    wetness, (w_lo, w_hi) = _stretch(twi, valid)
    del twi
    values = {"flow": flow, "erosion": erosion, "deposition": deposition, "talus": talus, "wetness": wetness}
    extra = {
        "flow": {
            "normalisation": f"ln(A/c) / {log_top:.9g}, c = {cell:g} m2 (A_max = {math.exp(log_top) * cell:g} m2)"
        },
        "erosion": {"normalisation": "max(h0 - h1, 0) / scale_m", "scale_m": e_top},
        "deposition": {
            "normalisation": "max(h1 - h0, 0) / scale_m",
            "scale_m": d_top,
            "uplift_m": float(run.uplift.max()),
        },
        "talus": {"normalisation": "thermal-pass deposit / scale_m", "scale_m": t_top},
        "wetness": {
            "normalisation": f"(ln(a / max(tan b, {WETNESS_MIN_SLOPE:g})) - {w_lo:.9g}) / {w_hi - w_lo:.9g}, "
            f"a = A / {math.sqrt(cell):g} m",
        },
    }
    for entry in extra.values():
        entry["valid_range"] = [0.0, 1.0]
    return _on_grid(grid, EROSION_LAYERS, values, extra)


def write_erosion_layers(eroded, layers, folder, *, format="tif", force=False):
    """Write the eroded DEM (layer ``height``) and its weight maps into ``folder``, one file per
    layer, and ``layers.json``; all or nothing (:func:`anisoterrain.io.write_layer_set`).

    Parameters
    ----------
    eroded : xarray.DataArray
        The eroded heights (:func:`~anisoterrain.landforms.erosion.erode_with_layers`).
    layers : dict
        Its weight maps (the same call).
    folder : str or Path
        Created (its parent must exist); files of these names already there need ``force``.
    format : {"png", "tif", "nc", "zarr", "npy", "envi"}
        16-bit PNG with a JSON sidecar (a weight w is the count round(65535 w); the heights are
        quantised over their range, the sidecar keeps the scale), or a raster format
        (:data:`anisoterrain.io.LAYER_FORMATS`, float32 values).
    force : bool
        Replace the files of an earlier set.

    Returns
    -------
    dict
        Layer name -> path of its data file.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> import anisoterrain as at
    >>> from anisoterrain.landforms.erosion import erode_with_layers
    >>> dem = at.generate(at.FBS(0.5), 33, seed=1, pixel_size=30.0, median_slope=15.0)
    >>> files = write_erosion_layers(*erode_with_layers(dem, "game-world"), pathlib.Path(tempfile.mkdtemp()) / "w",
    ...                              format="png")
    >>> sorted(path.name for path in files.values())
    ['deposition.png', 'erosion.png', 'flow.png', 'height.png', 'talus.png', 'wetness.png']
    """
    from ..grid import as_grid
    from ..io import check_layer_set, write_layer_set

    names = list(HEIGHT_LAYER) + list(EROSION_LAYERS)
    check_layer_set(folder, names, fmt=format, force=force, png=True)
    grid = as_grid(eroded)
    height = _on_grid(grid, HEIGHT_LAYER, {"height": grid.heights}, {})["height"]
    manifest = {**_manifest(grid, grid.pixel_size), "erosion": str(eroded.attrs.get("erosion", ""))}
    manifest["normalisation"] = {name: layer.attrs["normalisation"] for name, layer in layers.items()}
    return write_layer_set(folder, [height, *layers.values()], fmt=format, force=force, manifest=manifest, png=True)
