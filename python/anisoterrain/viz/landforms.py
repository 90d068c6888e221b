r"""Figures of a routed DEM: the slope-area plot, the hypsometric curve, the river map.

Every function draws from a :class:`~anisoterrain.landforms.FlowRoutes` (``landforms.route``) and
returns a :class:`matplotlib.figure.Figure` built without pyplot, or draws into a given Axes:

- :func:`slope_area_panel`: drainage area against slope of the channel nodes, log-log, with the
  medians of the log-A bins and the fitted line :math:`S = k A^{-\theta}` of the slope-area
  concavity (Flint 1974) that :func:`~anisoterrain.landforms.landform_metrics` reports;
- :func:`hypsometry_panel`: the hypsometric curve of the largest basin (Strahler 1952) with its
  integral;
- :func:`river_map`: the river network coloured and widened by Strahler order, the lakes (filled
  depressions) and the outline of the largest basin over a hillshade, north up, axes in the grid's
  coordinates (meters east and north, or degrees) with a north arrow;
- :func:`landforms_figure`: the three side by side.

The colours of the orders and of the lakes (:mod:`anisoterrain.viz.palette`) are also the 3D viewer's
(:mod:`anisoterrain.viz.view`, ``drape="rivers"``).
"""

from __future__ import annotations

import numpy as np
from matplotlib.colors import LightSource
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from .._shared.errors import AnisoterrainError
from ..landforms.layers import check_river_threshold, lake_mask
from ..landforms.metrics import hypsometric_curve, largest_basin, slope_area
from ..landforms.routing import FlowRoutes
from .palette import LAKE_COLOUR, order_colours
from .plot import _axis_labels, _extent, _plain_ticks, north_arrow

__all__ = [
    "hypsometry_panel",
    "landforms_figure",
    "river_map",
    "slope_area_panel",
]

#: Most points of the slope-area scatter drawn (a fixed-seed sample of the channel nodes beyond it).
MAX_SCATTER = 20000


def _width(order):
    """Line width (points) of a river of Strahler order ``order`` on the map."""
    return 0.9 + 0.6 * (np.asarray(order) - 1)


def _area_text(area):
    """An area in m^2 for a title: km^2 from 1 km^2 up."""
    return f"{area / 1e6:.3g} km$^2$" if area >= 1e6 else f"{area:,.0f} m$^2$"


def _routes(routes):
    if not isinstance(routes, FlowRoutes):
        raise AnisoterrainError(f"routes must be the FlowRoutes of landforms.route, got {type(routes).__name__}")
    return routes


def slope_area_panel(routes, ax, *, channel_cells=100, bins=12, min_bin=20):
    """Draw the slope-area plot of ``routes`` into ``ax``: channel nodes, bin medians, fitted line.

    Parameters
    ----------
    routes : FlowRoutes
    ax : matplotlib.axes.Axes
    channel_cells, bins, min_bin : int
        As in :func:`~anisoterrain.landforms.landform_metrics` (the same theta).

    Returns
    -------
    SlopeArea
        What was drawn (:func:`anisoterrain.landforms.metrics.slope_area`).
    """
    data = slope_area(_routes(routes), channel_cells=channel_cells, bins=bins, min_bin=min_bin)
    count = data.area.size
    shown = np.arange(count)
    if count > MAX_SCATTER:
        shown = np.sort(np.random.default_rng(0).choice(count, MAX_SCATTER, replace=False))
    sample = f", {shown.size} of {count} drawn" if shown.size < count else ""
    ax.scatter(
        data.area[shown],
        data.slope[shown],
        s=3,
        color="0.55",
        alpha=0.35,
        linewidths=0,
        rasterized=True,
        label=f"channel nodes (A >= {channel_cells} cells{sample})",
    )
    if data.bin_area is not None:
        ax.plot(data.bin_area, data.bin_slope, "o", color="C3", markersize=6, label="medians of the log A bins")
        a = np.array([data.bin_area.min(), data.bin_area.max()])
        ax.plot(
            a,
            data.fitted(a),
            "-",
            color="C0",
            lw=2,
            label=rf"$S = {10**data.intercept:.3g}\,A^{{-\theta}}$, $\theta$ = {data.concavity:.3f}",
        )
    else:
        ax.text(0.5, 0.5, "too few channel nodes for a fit", transform=ax.transAxes, ha="center")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(r"drainage area A (m$^2$)")
    ax.set_ylabel("slope S (m/m)")
    ax.set_title("slope-area")
    ax.legend(loc="lower left", fontsize=8)
    return data


def hypsometry_panel(routes, ax):
    """Draw the hypsometric curve of the largest basin of ``routes`` into ``ax``.

    Returns
    -------
    float
        The hypsometric integral: the mean relative height, the area under the curve.
    """
    routes = _routes(routes)
    relative_area, relative_height = hypsometric_curve(routes)
    integral = float(relative_height.mean())
    ax.fill_between(relative_area, relative_height, color="C2", alpha=0.25, linewidth=0)
    ax.plot(relative_area, relative_height, color="C2", lw=2, label=f"hypsometric integral {integral:.3f}")
    ax.set(xlim=(0, 1), ylim=(0, 1), aspect="equal")
    ax.set_xlabel("relative area a/A (fraction of the basin above)")
    ax.set_ylabel("relative height (h - h_min) / (h_max - h_min)")
    area_km2 = relative_area.size * routes.cell_area / 1e6
    ax.set_title(f"hypsometric curve, largest basin ({area_km2:.3g} km$^2$)")
    ax.legend(loc="upper right", fontsize=8)
    return integral


def river_map(routes, ax, *, river_threshold=1e5, vert_exag=1.0):
    """Draw the rivers by Strahler order, the lakes and the largest basin over a hillshade into ``ax``.

    North up and east right, axes in the grid's coordinates (meters, or degrees for a geographic
    grid) with a north arrow. A river is drawn from each node of the network to its receiver.

    Parameters
    ----------
    routes : FlowRoutes
    ax : matplotlib.axes.Axes
    river_threshold : float
        Drainage area (m^2) of the network, in (0, A_max].
    vert_exag : float
        Vertical exaggeration of the hillshade.

    Returns
    -------
    int
        The highest Strahler order drawn.
    """
    from matplotlib.collections import LineCollection
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    routes = _routes(routes)
    threshold = check_river_threshold(routes, river_threshold)
    grid = routes.grid
    extent, shown = _extent(grid, routes.raw)
    finite = np.isfinite(shown)
    filled = np.where(finite, shown, np.nanmin(shown))
    dx, dy = routes.pixel_size
    shade = LightSource(azdeg=315, altdeg=45).hillshade(filled, vert_exag=vert_exag, dx=dx, dy=dy)
    grey = np.where(finite, 0.35 + 0.6 * shade, 1.0)
    ax.imshow(grey, extent=extent, origin="upper", cmap="gray", vmin=0, vmax=1, interpolation="nearest")
    lakes = _extent(grid, lake_mask(routes))[1]
    overlay = np.zeros((*lakes.shape, 4))
    overlay[lakes] = (*LAKE_COLOUR, 0.85)
    ax.imshow(overlay, extent=extent, origin="upper", interpolation="nearest")
    basin = _extent(grid, largest_basin(routes).astype(float))[1]
    ax.contour(basin, levels=[0.5], extent=extent, origin="upper", colors="C1", linewidths=1.2, linestyles="--")

    order = routes.strahler(threshold).ravel()
    rows, cols = routes.shape
    nodes = np.nonzero(order > 0)[0]
    receivers = routes.receivers[nodes].astype(np.int64)
    r0, c0 = np.divmod(nodes, cols)
    r1, c1 = np.divmod(receivers, cols)
    # Roots have no segment; a step across a periodic edge would cross the whole map.
    keep = (receivers != nodes) & (np.abs(r1 - r0) <= 1) & (np.abs(c1 - c0) <= 1) & (order[receivers] > 0)
    r0, c0, r1, c1, nodes = r0[keep], c0[keep], r1[keep], c1[keep], nodes[keep]
    top = int(order.max()) if order.size else 0
    colours = order_colours(top)
    segments = np.stack([np.column_stack([grid.x[c0], grid.y[r0]]), np.column_stack([grid.x[c1], grid.y[r1]])], axis=1)
    k = order[nodes].astype(int)
    ax.add_collection(LineCollection(segments, colors=colours[k - 1], linewidths=_width(k), capstyle="round"))
    ax.set_xlim(extent[0], extent[1])
    ax.set_ylim(extent[2], extent[3])
    ax.set_aspect("equal")
    xlabel, ylabel = _axis_labels(grid)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    _plain_ticks(ax)
    ax.xaxis.set_major_locator(MaxNLocator(5))
    north_arrow(ax)
    handles = [Line2D([], [], color=colours[i], lw=_width(i + 1), label=f"order {i + 1}") for i in range(top)]
    handles += [
        Patch(color=LAKE_COLOUR, label="lakes (filled depressions)"),
        Line2D([], [], color="C1", ls="--", label="largest basin"),
    ]
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8, frameon=False)
    ax.set_title(f"rivers (A >= {_area_text(threshold)}) by Strahler order, lakes")
    return top


def landforms_figure(routes, *, river_threshold=1e5, title=None, channel_cells=100, figsize=(17.5, 5.6)):
    """The slope-area plot, the hypsometric curve and the river map of a routed DEM, side by side.

    Parameters
    ----------
    routes : FlowRoutes
        From :func:`~anisoterrain.landforms.route`.
    river_threshold : float
        Drainage area (m^2) of the river network of the map, in (0, A_max].
    title : str, optional
        The figure's title (default: the DEM's file name, when it has one).
    channel_cells : int
        The channel nodes' least drainage area of the slope-area plot, in cells.
    figsize : (float, float)

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import numpy as np
    >>> from anisoterrain.landforms import route
    >>> from anisoterrain.viz.landforms import landforms_figure
    >>> z = np.add.outer(np.arange(40.0), np.abs(np.arange(41.0) - 20)) ** 1.1  # a valley, south low
    >>> fig = landforms_figure(route(z, pixel_size=10.0), river_threshold=2000.0, channel_cells=5)
    >>> fig.axes[0].get_title(), fig.axes[0].get_xscale(), fig.axes[2].get_xlabel()
    ('slope-area', 'log', 'x, east (m)')
    """
    routes = _routes(routes)
    check_river_threshold(routes, river_threshold)
    fig = Figure(figsize=figsize, layout="constrained")
    left, middle, right = fig.subplots(1, 3, gridspec_kw={"width_ratios": [1.0, 0.9, 1.2]})
    slope_area_panel(routes, left, channel_cells=channel_cells)
    hypsometry_panel(routes, middle)
    river_map(routes, right, river_threshold=river_threshold)
    source = routes.grid.source
    if title is None and source:
        from pathlib import Path

        title = Path(source).name
    if title:
        fig.suptitle(title)
    return fig
