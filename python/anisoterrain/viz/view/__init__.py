"""A DEM in 3D: one self-contained HTML page, lit and coloured by height, that works offline.

:func:`write_view` writes the page, :func:`view_html` returns it as text and :func:`view` does
either and shows it inline in Jupyter. The page holds everything it needs: the heights as
16-bit counts with an offset and a scale (base64), an optional drape image (a simulated SAR
image, the radar layover/shadow mask, a hillshade, the rivers and lakes of the DEM's flow
routing), an optional polar plot of the directional
fractal exponent H(theta), and the viewer script (three.js and the viewer module, bundled by
``make viewer`` from ``viewer/``; three.js's MIT licence is at the top of the script and in
``LICENSE-three.txt`` beside it). The page makes no network request: its Content Security
Policy allows nothing but its own script (pinned by its SHA-256 hash) and inline styles.

Text from the input (attributes, GeoTIFF tags, file names) travels in a
``<script type="application/json">`` block with ``<``, ``>`` and ``&`` written as ``\\u003c``,
``\\u003e``, ``\\u0026``, and the viewer puts it in the page with ``textContent`` only, so a tag
that reads ``</script><script>...`` shows as text and runs nothing.

A DEM with more than ``max_vertices`` points is shown at reduced resolution: every k-th row and
column (and the last), the smallest k that fits the budget; the page says so. ``docs/view.md``
gives the page sizes and first-frame times measured at 1025^2, 4097^2 and 8193^2.
"""

from __future__ import annotations

import base64
import dataclasses
import hashlib
import html
import json
import math
from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import ClassVar

import numpy as np

from ..._shared.errors import AnisoterrainError
from ..._shared.options import POSITIVE, Bounds, Integer, Options, Real, Rule, refuse_unknown, take

__all__ = ["DEFAULT_MAX_VERTICES", "View", "view", "view_html", "write_view"]

#: Default vertex budget: a DEM with more points is decimated to fit (1449^2 points fit). It keeps the first
#: frame of an 8193^2 DEM within a few seconds in software WebGL (docs/view.md gives the times).
DEFAULT_MAX_VERTICES = 2_100_000
#: The 16-bit count that marks a missing height; finite heights use 0 .. NODATA - 1.
NODATA = 65535
#: Colours (RGB 0-255) of the radar mask drape: none, layover, shadow, both.
MASK_CLASSES = (
    ("no layover or shadow", (200, 200, 200)),
    ("layover", (255, 64, 51)),
    ("shadow", (51, 115, 255)),
    ("layover and shadow", (217, 51, 230)),
)
#: Attributes shown under their own headings, not among the "other tags".
_KNOWN_ATTRS = {
    "model",
    "model_params",
    "seed",
    "method",
    "net",
    "shape",
    "window",
    "world_scale",
    "explicit_world",
    "reference_length_m",
    "pixel_size",
    "pixel_size_y",
    "dtype",
    "relief",
    "relief_scale",
    "relief_offset",
    "height_scale",
    "height_offset",
    "units",
    "anisoterrain_version",
    "crs",
}


def _bundle():
    """The viewer script and the SHA-256 source expression that the page's CSP allows."""
    script = resources.files(__package__).joinpath("viewer.min.js").read_text(encoding="utf-8")
    if "</script" in script.lower() or "<!--" in script:
        raise RuntimeError("the viewer bundle contains '</script' or '<!--' and cannot be inlined")
    digest = base64.b64encode(hashlib.sha256(script.encode("utf-8")).digest()).decode("ascii")
    return script, f"'sha256-{digest}'"


def _json_for_script(data):
    """JSON that cannot end or alter its ``<script type="application/json">`` element."""
    text = json.dumps(data, ensure_ascii=True, allow_nan=False, separators=(",", ":"))
    return text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")


def _raster(dem, pixel_size=None):
    """The :class:`~anisoterrain.io.Raster` of the DEM; a :class:`~anisoterrain.grid.Grid` is laid
    out from its own fields (:meth:`~anisoterrain.grid.Grid.to_dataarray`), not read again."""
    from ...grid import Grid
    from ...io._raster import raster_from_input

    if isinstance(dem, Grid):
        grid = dem if pixel_size is None else dem.with_pixel_size(pixel_size)
        dem, pixel_size = grid.to_dataarray(), None
    return raster_from_input(dem, pixel_size=pixel_size)


def _metric_spacing(raster):
    """(dx, dy) of the raster in meters: a geographic DEM's degrees become meters at its central
    latitude (the package's one rule, :func:`anisoterrain.grid.meters_per_degree`)."""
    from ..._shared.geodesy import meters_per_degree
    from ...io._raster import crs_is_geographic, to_dataarray

    if not (raster.crs and crs_is_geographic(raster.crs)):
        return raster.dx, raster.dy
    latitude = float(np.mean(np.asarray(to_dataarray(raster)["y"].values, dtype=np.float64)))
    east, north = meters_per_degree(latitude)
    return raster.dx * east, raster.dy * north


def _decimation(shape, max_vertices):
    from ...io.mesh import decimated_indices

    rows, cols = shape
    k = 1
    while True:
        ri, ci = decimated_indices(rows, k), decimated_indices(cols, k)
        if len(ri) * len(ci) <= max_vertices or (len(ri) <= 2 and len(ci) <= 2):
            return k, ri, ci
        # Jump close to the answer, then step: len(decimated_indices(n, k)) ~ n / k.
        k = max(k + 1, int(math.sqrt(rows * cols / max_vertices)))


def _take(array, ri, ci):
    """``array[ri][:, ci]`` as a NumPy array (NumPy or Dask)."""
    return np.asarray(array[ri, :][:, ci])


def _quantise(heights):
    finite = np.isfinite(heights)
    if not finite.any():
        raise AnisoterrainError(
            f"dem must have at least one finite height, got none in {heights.shape[0]} x {heights.shape[1]} points"
        )
    lo, hi = float(heights[finite].min()), float(heights[finite].max())
    scale = (hi - lo) / (NODATA - 1)
    counts = np.full(heights.shape, NODATA, dtype="<u2")
    if scale > 0:
        counts[finite] = np.rint((heights[finite] - lo) / scale).astype("<u2")
    else:
        counts[finite] = 0
    return counts, lo, hi, scale


def _b64(array):
    return base64.b64encode(np.ascontiguousarray(array).tobytes()).decode("ascii")


def _colormap(name):
    import matplotlib

    try:
        cmap = matplotlib.colormaps[name]
    except (KeyError, TypeError):
        raise AnisoterrainError(
            f"colormap must be a matplotlib colormap name (terrain, gist_earth, viridis, ...), got {name!r}"
        ) from None
    rgb = np.rint(cmap(np.linspace(0.0, 1.0, 256))[:, :3] * 255).astype(np.uint8)
    return {"name": str(name), "colors": _b64(rgb)}


def _format_number(value):
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def _describe(raster, source, metric):
    """Title and legend lines from the DEM's attributes (plain text; the page escapes it)."""
    attrs = raster.attrs
    lines = []
    model = attrs.get("model")
    params_text = ""
    if "model_params" in attrs:
        try:
            params = json.loads(attrs["model_params"])
            params_text = ", ".join(f"{k} {_format_number(v)}" for k, v in params.items() if k not in ("name", "model"))
        except (TypeError, ValueError):
            params_text = str(attrs["model_params"])
    refined = "refine_factor" in attrs  # the model of a refined DEM is its detail's, not the DEM's
    if model is not None:
        lines.append(f"{'detail model' if refined else 'model'} {model}" + (f": {params_text}" if params_text else ""))
    run = [f"{key} {attrs[key]}" for key in ("seed", "method", "net") if key in attrs and attrs[key] != "none"]
    if run:
        lines.append(", ".join(run))
    rows, cols = raster.shape
    mdx, mdy = metric
    spacing = f"{mdx:.6g} m" if math.isclose(mdx, mdy, rel_tol=1e-12) else f"{mdx:.6g} x {mdy:.6g} m (dx x dy)"
    if (mdx, mdy) != (raster.dx, raster.dy):
        spacing += f" ({raster.dx:.6g} x {raster.dy:.6g} degrees)"
    lines.append(f"{cols} x {rows} points (x by y), pixel {spacing}, {(cols - 1) * mdx:.6g} x {(rows - 1) * mdy:.6g} m")
    if raster.crs:
        lines.append(f"CRS {raster.crs}")
    others = [(k, v) for k, v in attrs.items() if k not in _KNOWN_ATTRS and len(str(v)) <= 200]
    for key, value in others[:8]:
        lines.append(f"{key}: {value}")
    if source is not None:
        lines.append(f"file {source}")
    if refined:
        title = f"{attrs.get('coarse_file', 'a coarse DEM')} refined x{attrs['refine_factor']} with {model} detail"
    elif model is not None:
        title = f"{model} terrain" + (f" ({params_text})" if params_text else "")
    elif source is not None:
        title = str(source)
    else:
        title = "DEM"
    return title, lines


def _same_grid(raster, other, what):
    rows, cols = raster.shape
    if other.shape != raster.shape:
        raise AnisoterrainError(
            f"{what} must be on the DEM's grid of {rows} x {cols} points (rows x cols), "
            f"got {other.shape[0]} x {other.shape[1]}"
        )
    for name, a, b in (("dx", raster.dx, other.dx), ("dy", raster.dy, other.dy)):
        if not math.isclose(a, b, rel_tol=1e-9):
            raise AnisoterrainError(f"{what} must be on the DEM's grid ({name} = {a:.9g} m), got {name} = {b:.9g} m")
    for name, a, b, step in (("x0", raster.x0, other.x0, raster.dx), ("y0", raster.y0, other.y0, raster.dy)):
        if abs(a - b) > 1e-6 * step:
            raise AnisoterrainError(f"{what} must be on the DEM's grid ({name} = {a:.9g} m), got {name} = {b:.9g} m")


def _grey(values, label, unit="", linear_power=False, fixed=None):
    """A scalar drape as 8-bit grey, stretched from the 2nd to the 98th percentile, or over the
    range ``fixed`` (a weight map's ``valid_range``); a linear power (a SAR intensity) is shown in
    decibels, ``10 log10``, as radar images are."""
    values = np.asarray(values, dtype=np.float64)
    if linear_power:
        with np.errstate(divide="ignore", invalid="ignore"):
            values = 10.0 * np.log10(values)
        unit, label = "dB", f"{label}, intensity in dB"
    finite = values[np.isfinite(values)]
    if finite.size == 0:
        raise AnisoterrainError(f"drape must have at least one finite value, got none ({label})")
    lo, hi = (float(v) for v in (fixed if fixed is not None else np.percentile(finite, [2, 98])))
    if not hi > lo:
        lo, hi = float(finite.min()), float(finite.max())
    span = hi - lo if hi > lo else 1.0
    grey = np.clip((np.nan_to_num(values, nan=lo, posinf=hi, neginf=lo) - lo) / span, 0.0, 1.0)
    data = np.rint(grey * 255).astype(np.uint8)
    return {
        "label": label,
        "channels": 1,
        "data": _b64(data),
        "legend": {"kind": "ramp", "low": lo, "high": hi, "unit": unit},
    }


def _drape_from_array(values, raster, ri, ci, label):
    import xarray as xr

    if isinstance(values, xr.Dataset):
        if "intensity_db" in values:
            if values.attrs.get("geometry") == "slant":
                raise AnisoterrainError(
                    "drape must be on the DEM's grid; this SAR image is in slant-range geometry "
                    "(simulate it with geometry='ground')"
                )
            return _drape_from_array(
                values["intensity_db"].assign_attrs(units="dB"), raster, ri, ci, "simulated SAR intensity"
            )
        raise AnisoterrainError(
            f"drape must be a DataArray, an array or a Dataset with 'intensity_db', "
            f"got a Dataset with {sorted(values.data_vars)}"
        )
    unit = ""
    if isinstance(values, xr.DataArray):
        if values.ndim == 2:
            if values.attrs.get("geometry") == "slant":
                raise AnisoterrainError(
                    f"drape must be on the DEM's grid; {label} is a SAR image in slant-range geometry "
                    "(make it with --geometry ground)"
                )
            other = _raster(values, pixel_size=None if "x" in values.coords else raster.dx)
            _same_grid(raster, other, "drape")
            unit = str(values.attrs.get("units", ""))
            shown = _take(np.asarray(other.heights), ri, ci)
            weights = _weight_range(values.attrs)
            if weights is not None:  # a weight map of `anisoterrain erode --layers`: its own range, named
                name = str(values.attrs.get("long_name", label)).split(":")[0]
                return _grey(shown, f"{label}: {name} (0 to 1)", "", fixed=weights)
            # The GeoTIFF of `anisoterrain sar` (read_dem gives its first band, the linear intensity).
            linear = str(values.attrs.get("bands", "")).split(",")[0] == "intensity"
            return _grey(shown, label, unit, linear_power=linear)
        values = values.values
    array = np.asarray(values)
    rows, cols = raster.shape
    if array.ndim == 3 and array.shape[2] in (3, 4) and array.shape[:2] == (rows, cols):
        rgb = _take(array, ri, ci)[..., :3]
        if np.issubdtype(rgb.dtype, np.floating):
            rgb = np.rint(np.clip(np.nan_to_num(rgb), 0.0, 1.0) * 255)
        return {"label": label, "channels": 3, "data": _b64(rgb.astype(np.uint8)), "legend": None}
    if array.ndim != 2 or array.shape != (rows, cols):
        raise AnisoterrainError(
            f"drape must be on the DEM's grid of {rows} x {cols} points (rows x cols), "
            f"got an array of shape {array.shape}"
        )
    return _grey(_take(array, ri, ci), label, unit)


def _weight_range(attrs):
    """The ``valid_range`` (lo, hi) of a layer of weights (units ``1``), else None."""
    valid = attrs.get("valid_range")
    if str(attrs.get("units", "")) != "1" or valid is None or len(valid) != 2:
        return None
    lo, hi = (float(v) for v in valid)
    return (lo, hi) if math.isfinite(lo) and math.isfinite(hi) and hi > lo else None


#: The part of matplotlib's ``terrain`` colormap under the rivers drape: its land colours, green to
#: white (its lowest quarter is the sea's blues, which a river would be lost in).
LAND = (0.25, 1.0)


def _river_drape(drape, raster, ri, ci, step, river_threshold):
    """The rivers (by Strahler order) and lakes of the DEM, routed on all its points, over land
    colours of the heights (:data:`LAND`), on the shown grid: an RGB drape with its classes.

    A decimated view keeps each river visible: a shown point takes the highest order within the
    k x k points around it (k the decimation step)."""
    import matplotlib

    from ...io._raster import to_dataarray
    from ...landforms.layers import check_river_threshold, lake_mask
    from ...landforms.routing import FlowRoutes, route
    from ..palette import LAKE_COLOUR, order_colours

    if isinstance(drape, FlowRoutes):
        routes = drape
        if routes.shape != raster.shape:
            raise AnisoterrainError(
                f"drape must be on the DEM's grid of {raster.shape[0]} x {raster.shape[1]} points (rows x cols), "
                f"got FlowRoutes of {routes.shape[0]} x {routes.shape[1]}"
            )
    else:
        routes = route(to_dataarray(raster))
    threshold = check_river_threshold(routes, river_threshold)
    flip = routes.grid.north_up  # the raster's rows run with increasing y
    order = routes.strahler(threshold)
    lakes = lake_mask(routes)
    order, lakes = (order[::-1], lakes[::-1]) if flip else (order, lakes)
    if step > 1:
        from scipy.ndimage import maximum_filter

        order = maximum_filter(order, size=step, mode="nearest")
    order, lakes = _take(order, ri, ci), _take(lakes, ri, ci)
    heights = _take(raster.heights, ri, ci).astype(np.float64)
    finite = np.isfinite(heights)
    lo, hi = float(heights[finite].min()), float(heights[finite].max())
    scaled = np.clip((np.where(finite, heights, lo) - lo) / (hi - lo if hi > lo else 1.0), 0.0, 1.0)
    rgb = matplotlib.colormaps["terrain"](LAND[0] + (LAND[1] - LAND[0]) * scaled)[..., :3]
    rgb[~finite] = 0.5
    rgb[lakes] = LAKE_COLOUR
    top = int(order.max())
    colours = order_colours(top)
    on = order > 0
    rgb[on] = colours[order[on].astype(int) - 1]
    data = np.rint(np.clip(rgb, 0.0, 1.0) * 255).astype(np.uint8)
    where = "" if step == 1 else f", routed on all points, shown every {step}th"
    classes = [{"label": "lake (filled depression)", "color": [round(255 * c) for c in LAKE_COLOUR]}]
    classes += [
        {"label": f"river, Strahler order {k + 1}", "color": [round(255 * c) for c in colours[k]]} for k in range(top)
    ]
    return {
        "label": f"rivers (drainage area >= {threshold:g} m\u00b2) and lakes over land colours of the heights{where}",
        "channels": 3,
        "data": _b64(data),
        "legend": {"kind": "classes", "classes": classes},
    }


def _drape(drape, raster, ri, ci, shown, metric, river_threshold=1e5):
    """The drape block of the page data, on the shown grid."""
    from ...landforms.routing import FlowRoutes

    if drape is None:
        return None
    if isinstance(drape, FlowRoutes) or (isinstance(drape, str) and drape == "rivers"):
        step = int(ri[1] - ri[0]) if len(ri) > 1 else 1
        return _river_drape(drape, raster, ri, ci, step, river_threshold)
    rows, cols = shown.shape
    if isinstance(drape, str) and drape in ("mask", "hillshade"):
        step = int(ri[1] - ri[0]) if len(ri) > 1 else 1
        where = "" if step == 1 else f", computed on the shown grid (every {step}th point)"
        filled = np.where(np.isfinite(shown), shown, np.nanmin(shown))
        # Spacing of the shown grid (its last row and column may be closer: they are kept).
        dx = metric[0] * step
        dy = metric[1] * step
        if drape == "hillshade":
            from matplotlib.colors import LightSource

            # LightSource's azimuth is a bearing (clockwise from north) with row 0 at the top:
            # bearing 315 is the viewer's light, azimuth 135 (north-west); rows flipped to north-up.
            shade = LightSource(azdeg=315, altdeg=45).hillshade(filled[::-1], dx=dx, dy=dy)[::-1]
            data = np.rint(np.clip(shade, 0.0, 1.0) * 255).astype(np.uint8)
            return {
                "label": "hillshade (light from azimuth 135\u00b0, 45\u00b0 up)" + where,
                "channels": 1,
                "data": _b64(data),
                "legend": None,
            }
        import xarray as xr

        from ...sar import radar_geometry

        grid = xr.DataArray(filled, dims=("y", "x"), coords={"y": np.arange(rows) * dy, "x": np.arange(cols) * dx})
        geo = radar_geometry(grid)
        mask = np.asarray(geo["mask"].values, dtype=np.intp)
        palette = np.array([colour for _, colour in MASK_CLASSES], dtype=np.uint8)
        rgb = palette[np.clip(mask, 0, 3)]
        label = (
            f"radar layover/shadow mask (incidence {geo.attrs['incidence_deg']:g}\u00b0, "
            f"look azimuth {geo.attrs['look_azimuth_deg']:g}\u00b0{where})"
        )
        classes = [{"label": name, "color": list(colour)} for name, colour in MASK_CLASSES]
        return {"label": label, "channels": 3, "data": _b64(rgb), "legend": {"kind": "classes", "classes": classes}}
    if isinstance(drape, (str, Path)):
        from ...io import read_dem

        path = Path(drape)
        if not path.exists():
            raise FileNotFoundError(f"no such drape file: {path}")
        image = _sar_product(path)
        if image is not None:  # the output of `anisoterrain sar`: its dB band, its geometry checked
            if image.attrs.get("geometry") == "slant":
                raise AnisoterrainError(
                    f"drape must be on the DEM's grid; {path.name} is a SAR image in slant-range "
                    "geometry (make it with --geometry ground)"
                )
            return _drape_from_array(
                image["intensity_db"].assign_attrs(units="dB"), raster, ri, ci, f"{path.name}, intensity in dB"
            )
        return _drape_from_array(read_dem(path), raster, ri, ci, path.name)
    return _drape_from_array(drape, raster, ri, ci, "drape")


def _sar_product(path):
    """The Dataset of a multi-band SAR image file (:func:`anisoterrain.io.write_dataset`), else None."""
    from ...io import band_names, read_dataset

    if path.suffix.lower() in (".tif", ".tiff"):
        if len(band_names(path)) < 2:
            return None
    elif path.suffix.lower() != ".nc":
        return None
    image = read_dataset(path)
    return image if "intensity_db" in image else None


def _measured(dem, raster, pixel_size):
    """What ``analysis=True`` measures: the DEM's Grid (as it is), else the DataArray of its raster."""
    from ...grid import Grid, as_grid
    from ...io._raster import to_dataarray

    return as_grid(dem, pixel_size=pixel_size) if isinstance(dem, Grid) else to_dataarray(raster)


def _analysis(analysis, dem):
    if analysis is None or analysis is False:
        return None
    if analysis is True:
        from ...analysis.directional import directional_hurst

        analysis = directional_hurst(dem)
    if isinstance(analysis, dict):
        azimuth = analysis.get("azimuth_deg", analysis.get("azimuth"))
        hurst, beta = analysis.get("hurst"), analysis.get("beta")
        V, window, units = analysis.get("V"), analysis.get("lag_window"), analysis.get("units", "")
    else:
        azimuth, hurst = getattr(analysis, "azimuth", None), getattr(analysis, "hurst", None)
        beta = getattr(analysis, "beta", None)
        V, window, units = (
            getattr(analysis, "V", None),
            getattr(analysis, "lag_window", None),
            getattr(analysis, "units", ""),
        )
    if azimuth is None or hurst is None or len(azimuth) != len(hurst) or len(azimuth) == 0:
        raise AnisoterrainError(
            "analysis must be True, a DirectionalHurst result or its to_dict(), with as many "
            f"hurst values as azimuths, got {type(analysis).__name__}"
        )

    def plain(values):
        return [float(v) if v is not None and math.isfinite(float(v)) else None for v in np.ravel(values)]

    label = "H(\u03b8)"
    if window is not None:
        label += f", lags {float(window[0]):.4g} to {float(window[1]):.4g} {units}".rstrip()
    out = {
        "azimuth": plain(azimuth),
        "hurst": plain(hurst),
        "label": label,
        "V": float(V) if V is not None and math.isfinite(float(V)) else None,
        "beta": None,
    }
    if beta is not None and len(beta) == len(azimuth):
        out["beta"] = plain(beta)
    return out


@dataclasses.dataclass(frozen=True, eq=False)
class ViewStyle(Options):
    """How the 3D view shows a DEM (:func:`view_html`).

    Parameters
    ----------
    exaggeration : float
        Initial vertical exaggeration, in (0, 100] (dimensionless); the page has a slider.
    colormap : str
        A matplotlib colormap name for the heights.
    title : str, optional
        The page title; default from the DEM's attributes (model and parameters).
    max_vertices : int
        Vertex budget (>= 4): a DEM with more points is shown decimated.
    river_threshold : float
        Drainage area (m^2, > 0) of the rivers of ``drape="rivers"``.

    Examples
    --------
    >>> ViewStyle(exaggeration=2.0).max_vertices == DEFAULT_MAX_VERTICES
    True
    >>> ViewStyle(exaggeration=0)
    Traceback (most recent call last):
    ...
    anisoterrain.AnisoterrainError: exaggeration must be a finite number in (0, 100], got 0
    """

    exaggeration: float = 1.0
    colormap: str = "terrain"
    title: str | None = None
    max_vertices: int = DEFAULT_MAX_VERTICES
    river_threshold: float = 1e5

    rules: ClassVar[Mapping[str, Rule]] = {
        "exaggeration": Real(Bounds(0.0, 100.0, lo_open=True)),
        "max_vertices": Integer(minimum=4),
        "river_threshold": Real(POSITIVE, " (m^2)"),
    }


def page_data(dem, *, drape=None, analysis=None, style=None, source=None, pixel_size=None, **keywords):
    """The JSON-compatible data block of the page (see :func:`view_html` for the parameters)."""
    style = take(ViewStyle, style, keywords, name="style", function="page_data")
    refuse_unknown("page_data", keywords)
    exaggeration, max_vertices, title = style.exaggeration, style.max_vertices, style.title
    river_threshold = style.river_threshold
    cmap = _colormap(style.colormap)
    raster = _raster(dem, pixel_size)
    rows, cols = raster.shape
    if rows < 2 or cols < 2:
        raise AnisoterrainError(f"dem must have at least 2 x 2 points, got {rows} x {cols}")
    step, ri, ci = _decimation(raster.shape, max_vertices)
    shown = _take(raster.heights, ri, ci).astype(np.float64)
    counts, lo, hi, scale = _quantise(shown)
    metric = _metric_spacing(raster)
    auto_title, lines = _describe(raster, source, metric)
    srows, scols = shown.shape
    if step == 1:
        resolution = f"all {scols} x {srows} points shown (vertex budget {max_vertices:,})"
    else:
        resolution = (
            f"shown at {scols} x {srows} of {cols} x {rows} points: every {step}th row and column "
            f"(vertex budget {max_vertices:,})"
        )
    resolution += f"; heights to {scale / 2:.3g} m (16-bit)" if scale > 0 else "; flat"
    return {
        "version": 1,
        "title": str(title) if title is not None else auto_title,
        "lines": lines,
        "resolution": resolution,
        # x and y of the shown columns and rows, in meters from the first node.
        "grid": {
            "cols": scols,
            "rows": srows,
            "x": (ci * metric[0]).tolist(),
            "y": (ri * metric[1]).tolist(),
            "full_cols": cols,
            "full_rows": rows,
            "step": step,
            "budget": max_vertices,
        },
        "heights": {"data": _b64(counts), "offset": lo, "scale": scale, "min": lo, "max": hi, "nodata": NODATA},
        "colormap": cmap,
        "exaggeration": exaggeration,
        "drape": _drape(drape, raster, ri, ci, shown, metric, river_threshold),
        "analysis": _analysis(analysis, _measured(dem, raster, pixel_size) if analysis is True else None),
    }


_PAGE = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta http-equiv="Content-Security-Policy" content="default-src 'none'; script-src {script_hash}; \
style-src 'unsafe-inline'; img-src data: blob:">
<meta name="viewport" content="width=device-width, initial-scale=1">
<meta name="generator" content="anisoterrain {version}">
<title>{title}</title>
<style>
html, body {{ margin: 0; height: 100%; background: #1b1e23; color: #e8e8e8; font: 13px/1.35 sans-serif; }}
#anisoterrain-root {{ position: fixed; inset: 0; display: flex; }}
.view {{ position: relative; flex: 1 1 auto; min-width: 0; }}
.view > canvas {{ display: block; width: 100%; height: 100%; touch-action: none; }}
.compass {{ position: absolute; top: 10px; right: 10px; width: 48px; height: 48px; border-radius: 50%;
  background: rgba(0, 0, 0, 0.35); pointer-events: none; }}
.compass > svg {{ display: block; width: 100%; height: 100%; }}
.panel {{ flex: 0 0 320px; overflow-y: auto; padding: 10px 12px; box-sizing: border-box; background: #22262c;
  overflow-wrap: anywhere; }}
.title {{ font-size: 16px; margin: 0 0 6px; }}
.line, .note {{ color: #c8c8c8; }}
.note {{ margin-top: 6px; font-size: 12px; color: #a8a8a8; }}
.legend {{ margin-top: 8px; }}
.legend-title {{ font-weight: bold; margin-bottom: 4px; }}
.legend-row {{ display: flex; height: 130px; }}
.legend-bar {{ width: 16px; height: 130px; image-rendering: pixelated; border: 1px solid #666; }}
.legend-labels {{ position: relative; flex: 1; margin-left: 6px; }}
.legend-label {{ position: absolute; transform: translateY(-50%); white-space: nowrap; }}
.legend-class {{ display: flex; align-items: center; gap: 6px; }}
.swatch {{ display: inline-block; width: 12px; height: 12px; border: 1px solid #666; }}
.controls {{ margin-top: 8px; display: flex; flex-direction: column; gap: 4px; }}
.controls input[type=range] {{ vertical-align: middle; width: 150px; }}
.polar {{ margin-top: 12px; }}
.error {{ position: absolute; top: 45%; left: 0; right: 0; text-align: center; color: #ff8a80; }}
</style>
</head>
<body>
<div id="anisoterrain-root"></div>
<script type="application/json" id="anisoterrain-data">{data}</script>
<script>{script}</script>
</body>
</html>
"""


def view_html(dem, *, drape=None, analysis=None, style=None, source=None, pixel_size=None, **keywords):
    """The HTML page of a DEM's 3D view, as text.

    Parameters
    ----------
    dem : Grid, xarray.DataArray or array_like
        Heights in meters: a :class:`~anisoterrain.grid.Grid` (used as it is, not read again),
        dims ``("y", "x")`` with evenly spaced coordinates (what :func:`anisoterrain.generate`
        and :func:`anisoterrain.io.read_dem` return); or a 2D array with ``pixel_size``. NaN marks missing heights (not drawn).
    drape : None, "mask", "hillshade", "rivers", FlowRoutes, path, array, DataArray or Dataset, optional
        An image laid over the surface instead of the height colours (a check box switches):
        ``"mask"``, the radar layover/shadow mask of :func:`anisoterrain.sar.radar_geometry`
        (default sensor); ``"hillshade"``; ``"rivers"``, the river network (drainage area at
        least ``river_threshold``) coloured by Strahler order and the lakes (filled depressions)
        over the heights in the land colours of the ``terrain`` colormap, routed by
        :func:`anisoterrain.landforms.route` on every point of the DEM (or a ``FlowRoutes`` of
        the DEM, routed already); a raster file on the DEM's grid (a SAR GeoTIFF of
        ``anisoterrain sar``: its first band, a linear intensity, is shown in dB); a 2D array
        or DataArray on the DEM's grid (grey, 2nd-98th percentile stretch; a weight map of
        :func:`anisoterrain.landforms.write_erosion_layers`, units 1 with a ``valid_range``,
        over that range, so 0 is black and 1 white in every layer); an RGB array
        ``(rows, cols, 3)``; or the Dataset of :func:`anisoterrain.sar.simulate` in ground
        geometry (its ``intensity_db``).
    analysis : None, True, DirectionalHurst or dict, optional
        The polar plot of H(theta) beside the view: True measures it with
        :func:`anisoterrain.analysis.directional_hurst`; a result or its ``to_dict()`` is
        drawn as given (with ``beta`` beside it when the result has one).
    style : ViewStyle, optional
        How the page shows the DEM (:class:`ViewStyle`: ``exaggeration``, ``colormap``, ``title``,
        ``max_vertices``, ``river_threshold``, below); or those fields as keywords, not both.
    exaggeration : float
        Initial vertical exaggeration, in (0, 100]; the page has a slider.
    colormap : str
        A matplotlib colormap name for the heights.
    title : str, optional
        The page title; default from the DEM's attributes (model and parameters).
    max_vertices : int
        Vertex budget: a DEM with more points is shown decimated (every k-th row and column).
    source : str, optional
        A file name to show in the legend.
    pixel_size : float, optional
        Spacing in meters, for a plain array.
    river_threshold : float
        Drainage area (m^2) of the rivers of ``drape="rivers"``, in (0, A_max] (the DEM's largest
        drainage area).

    Returns
    -------
    str
        The page. Nothing in it reaches the network.

    Raises
    ------
    ValueError
        A DEM without finite heights, a drape not on the DEM's grid, a bad option.
    """
    from ..._shared.version import __version__

    style = take(ViewStyle, style, keywords, name="style", function="view_html")
    refuse_unknown("view_html", keywords)
    data = page_data(dem, drape=drape, analysis=analysis, style=style, source=source, pixel_size=pixel_size)
    script, script_hash = _bundle()
    return _PAGE.format(
        script_hash=script_hash,
        version=html.escape(__version__),
        title=html.escape(data["title"]),
        data=_json_for_script(data),
        script=script,
    )


def write_view(dem, path, *, force=False, **options):
    """Write the 3D view of a DEM as one self-contained HTML file (atomically).

    Parameters
    ----------
    dem : Grid, xarray.DataArray or array_like
        See :func:`view_html`.
    path : str or Path
        The output ``.html`` file; its folder must exist.
    force : bool
        Replace an existing file; otherwise :class:`FileExistsError`, checked before any work.
    **options
        ``drape``, ``analysis``, ``exaggeration``, ``colormap``, ``title``, ``max_vertices``,
        ``source``, ``pixel_size``, ``river_threshold`` of :func:`view_html`.

    Returns
    -------
    pathlib.Path
        ``path``.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> import anisoterrain as at
    >>> from anisoterrain.view import write_view
    >>> out = write_view(at.generate(at.FBS(0.7), 65, seed=1), pathlib.Path(tempfile.mkdtemp()) / "v.html")
    >>> out.read_text(encoding="utf-8").startswith("<!DOCTYPE html>")
    True
    """
    from ...io._atomic import atomic_outputs, check_writable

    path = Path(path)
    check_writable([path], force)
    page = view_html(dem, **options)
    with atomic_outputs([path], force=force) as (tmp,):
        tmp.write_text(page, encoding="utf-8")
    return path


class View:
    """A written or in-memory 3D view; Jupyter shows it inline (an ``<iframe srcdoc>``).

    Attributes
    ----------
    html : str
        The page.
    path : pathlib.Path or None
        Where it was written, if it was.
    """

    def __init__(self, page, path=None, height=600):
        self.html = page
        self.path = path
        self.height = int(height)

    def _repr_html_(self):
        return (
            f'<iframe srcdoc="{html.escape(self.html, quote=True)}" style="width:100%;height:{self.height}px;'
            f'border:0" sandbox="allow-scripts"></iframe>'
        )

    def __repr__(self):
        where = f" at {self.path}" if self.path is not None else ""
        return f"<anisoterrain View{where}, {len(self.html.encode('utf-8')):,} bytes>"


def view(dem, path=None, *, force=False, height=600, **options):
    """The 3D view of a DEM: written to ``path`` when given, shown inline in Jupyter.

    Parameters
    ----------
    dem : Grid, xarray.DataArray or array_like
        See :func:`view_html`.
    path : str or Path, optional
        Also write the page there (see :func:`write_view`).
    force : bool
        Replace an existing ``path``.
    height : int
        Height of the inline frame in Jupyter, in CSS pixels.
    **options
        Those of :func:`view_html`.

    Returns
    -------
    View
        Its ``_repr_html_`` embeds the page in the notebook.
    """
    if path is not None:
        from ...io._atomic import atomic_outputs, check_writable

        path = Path(path)
        check_writable([path], force)
    page = view_html(dem, **options)
    if path is not None:
        with atomic_outputs([path], force=force) as (tmp,):
            tmp.write_text(page, encoding="utf-8")
    return View(page, path, height)
