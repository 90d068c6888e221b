"""Figures of the paper (Xia et al. 2009): heightmaps (Fig 2, 4), polar plots of H (Fig 3, 5).

Every function returns a :class:`matplotlib.figure.Figure` built without pyplot (no global
state, safe with the Agg backend and in threads); save it with ``fig.savefig(path)``.

- :func:`heightmap`: the heights in colour with a hillshade and a colorbar in meters, north up.
- :func:`polar_hurst`: H against azimuth (radius H), optionally with a model's prediction and a
  band over several seeds.
- :func:`polar_c`: the intercept C(theta), which shows what V cannot (docs/theory.md#triangle-net-artifact: the
  triangle net's increments differ between its two diagonals while H does not).
- :func:`loglog_fit`: the estimator's log-log lines for chosen azimuths.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np
from matplotlib.cm import ScalarMappable
from matplotlib.colors import LightSource, Normalize
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from .._shared.errors import AnisoterrainError
from .._shared.options import AZIMUTH, POSITIVE, Bounds, Choice, Options, Pair, Real, Rule, refuse_unknown, take
from ..analysis.directional import DirectionalHurst
from ..grid import Grid, as_grid

__all__ = [
    "HeightmapStyle",
    "PolarStyle",
    "heightmap",
    "hurst_by_lag",
    "loglog_fit",
    "north_arrow",
    "orientation_arrow",
    "polar_c",
    "polar_hurst",
    "sar_db_limits",
    "sar_figure",
    "sar_image",
    "sar_panel",
]


def _extent(grid: Grid, values=None):
    """(extent, heights shown north up and east right) for imshow with origin="upper".

    The extent is in the grid's coordinates (meters, pixels, or degrees for a geographic grid),
    each pixel centred on its node. ``values``: another array on the grid's rows as stored (a
    layer), shown the same way instead of the heights."""
    rows, cols = grid.shape
    sx = (grid.x[1] - grid.x[0]) if cols > 1 else grid.step[0]
    sy = (grid.y[1] - grid.y[0]) if rows > 1 else grid.step[1]
    x0, y0 = grid.origin
    xs = x0 + np.array([-0.5, cols - 0.5]) * sx
    ys = y0 + np.array([-0.5, rows - 0.5]) * sy
    values = grid.heights.astype(np.float64) if values is None else np.asarray(values)
    # Show north (larger y) at the top: flip the rows when y increases with the row.
    shown = values if grid.north_up else values[::-1]
    if sx < 0:
        shown = shown[:, ::-1]
    return (xs.min(), xs.max(), ys.min(), ys.max()), shown


def _axis_labels(grid: Grid):
    if grid.geographic:
        return "longitude (degrees)", "latitude (degrees)"
    unit = "m" if grid.units == "m" else "pixels"
    return f"x, east ({unit})", f"y, north ({unit})"


@dataclasses.dataclass(frozen=True, eq=False)
class HeightmapStyle(Options):
    """How :func:`heightmap` colours and shades the heights.

    Parameters
    ----------
    cmap : str or Colormap
        Colour of the heights: a matplotlib colormap or its name ("terrain").
    azdeg : float
        Azimuth of the light source, degrees clockwise from north (map up); 315, the north-west.
    altdeg : float
        Altitude of the light source above the horizon, degrees in [0, 90] (45).
    vert_exag : float
        Vertical exaggeration of the hillshade, > 0 (dimensionless; 1).

    See ``matplotlib.colors.LightSource`` for the shading.

    Examples
    --------
    >>> HeightmapStyle(cmap="gray", vert_exag=0.3).vert_exag
    0.3
    >>> HeightmapStyle(altdeg=120)
    Traceback (most recent call last):
    ...
    anisoterrain.AnisoterrainError: altdeg must be a finite number in [0, 90] degrees, got 120
    """

    cmap: Any = "terrain"
    azdeg: float = 315.0
    altdeg: float = 45.0
    vert_exag: float = 1.0

    rules: ClassVar[Mapping[str, Rule]] = {
        "azdeg": Real(AZIMUTH, " degrees"),
        "altdeg": Real(Bounds(0.0, 90.0), " degrees"),
        "vert_exag": Real(POSITIVE),
    }

    def _check_together(self):
        import matplotlib

        if isinstance(self.cmap, str) and self.cmap not in matplotlib.colormaps:
            raise AnisoterrainError(f"cmap must be the name of a matplotlib colormap, got {self.cmap!r}")


def heightmap(dem, *, pixel_size=None, style=None, title=None, figsize=(6.4, 5.2), ax=None, **keywords):
    """The heights in colour, shaded by a light source, with a colorbar in meters (Fig 2, 4).

    Parameters
    ----------
    dem : Grid, ndarray, xarray.DataArray, str or PathLike
        As for :func:`anisoterrain.analysis.directional_hurst`; NaN is drawn transparent.
    pixel_size : float or (float, float), optional
        Pixel size ``(dx, dy)`` in meters (see :func:`anisoterrain.grid.as_grid`); a bare
        array without it is drawn in pixels.
    style : HeightmapStyle, optional
        The colormap and the light (:class:`HeightmapStyle`: ``cmap``, ``azdeg``, ``altdeg``,
        ``vert_exag``); or those fields as keywords (``heightmap(dem, cmap="gray")``), not both.
    title : str, optional
    figsize : (float, float)
        Size of a new figure, inches (ignored with ``ax``).
    ax : matplotlib.axes.Axes, optional
        Draw into this Axes (for panels of several terrains) instead of a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The new figure, or the figure of ``ax``.
    """
    style = take(HeightmapStyle, style, keywords, name="style", function="heightmap")
    refuse_unknown("heightmap", keywords)
    grid = as_grid(dem, pixel_size=pixel_size)
    extent, shown = _extent(grid)
    missing = ~np.isfinite(shown)
    lo, hi = float(np.nanmin(shown)), float(np.nanmax(shown))
    norm = Normalize(vmin=lo, vmax=hi if hi > lo else lo + 1.0)
    filled = np.where(missing, lo, shown)
    light = LightSource(azdeg=style.azdeg, altdeg=style.altdeg)
    dx, dy = grid.pixel_size
    cmap = _cmap(style.cmap)
    rgb = light.shade(filled, cmap=cmap, norm=norm, blend_mode="overlay", vert_exag=style.vert_exag, dx=dx, dy=dy)
    rgba = np.concatenate([rgb[..., :3], np.where(missing, 0.0, 1.0)[..., None]], axis=-1)
    if ax is None:
        fig = Figure(figsize=figsize, layout="constrained")
        ax = fig.add_subplot()
    else:
        fig = ax.figure
    ax.imshow(rgba, extent=extent, origin="upper", interpolation="nearest")
    ax.set_aspect("equal")
    xlabel, ylabel = _axis_labels(grid)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    _plain_ticks(ax)
    colorbar = fig.colorbar(ScalarMappable(norm=norm, cmap=cmap), ax=ax, shrink=0.85)
    colorbar.set_label("height (m)")
    if title:
        ax.set_title(title)
    return fig


def _cmap(cmap):
    import matplotlib

    return matplotlib.colormaps[cmap] if isinstance(cmap, str) else cmap


def _closed(azimuth, values):
    """Azimuths in radians sorted, with the first point repeated at +360 degrees."""
    azimuth = np.asarray(azimuth, dtype=float)
    order = np.argsort(np.mod(azimuth, 360.0))
    az = np.mod(azimuth[order], 360.0)
    vals = np.asarray(values, dtype=float)[..., order]
    return np.radians(np.append(az, az[0] + 360.0)), np.concatenate([vals, vals[..., :1]], axis=-1)


def _series(first, values, attribute):
    """(azimuth, values) from a DirectionalHurst, or from (azimuth, values) arrays."""
    if isinstance(first, DirectionalHurst):
        return first.azimuth, getattr(first, attribute) if values is None else values
    if values is None:
        raise AnisoterrainError(f"give a DirectionalHurst or both azimuth and {attribute} arrays")
    return np.asarray(first, dtype=float), values


@dataclasses.dataclass(frozen=True)
class PolarStyle(Options):
    """How a polar plot of H (or C, or beta) against azimuth is drawn (:func:`polar_hurst`).

    Parameters
    ----------
    band : {"range", "sd"}
        With one row of values per seed: the band drawn around their mean, min to max over the
        seeds ("range") or mean +- one standard deviation ("sd").
    label : str
        Legend of the measured values.
    predicted_label : str
        Legend of the prediction.
    title : str, optional
        Title above the plot (the radius's name follows it).
    rmax : float or None
        Outer radius, > 0, in the unit of the values (None: 1.1 x the largest value).
    figsize : (float, float)
        Size of the figure, inches.

    Examples
    --------
    >>> PolarStyle(band="sd", rmax=None).rmax is None
    True
    >>> PolarStyle(band="iqr")
    Traceback (most recent call last):
    ...
    anisoterrain.AnisoterrainError: band must be one of 'range', 'sd', got 'iqr'
    """

    band: str = "range"
    label: str = "measured H"
    predicted_label: str = "model"
    title: str | None = None
    rmax: float | None = 1.0
    figsize: tuple[float, float] = (5.6, 5.2)

    rules: ClassVar[Mapping[str, Rule]] = {
        "band": Choice(("range", "sd")),
        "rmax": Real(POSITIVE, optional=True),
        "figsize": Pair(unit=" (inches)"),
    }


def _polar(azimuth, values, *, style, rlabel, predicted=None, predicted_azimuth=None):
    """The polar figure of ``values`` at ``azimuth`` (and a prediction), drawn as ``style`` (a
    :class:`PolarStyle`) says, the radius named ``rlabel``."""
    band, label, title, rmax = style.band, style.label, style.title, style.rmax
    values = np.asarray(values, dtype=float)
    if values.ndim not in (1, 2) or values.shape[-1] != len(azimuth):
        raise AnisoterrainError(
            f"values must have shape (K,) or (seeds, K) with K = {len(azimuth)} azimuths, got {values.shape}"
        )
    fig = Figure(figsize=style.figsize, layout="constrained")
    ax = fig.add_subplot(projection="polar")
    ax.set_theta_zero_location("E")  # azimuth 0 along +x, counter-clockwise toward +y
    ax.set_theta_direction(1)
    theta, closed = _closed(azimuth, values)
    if values.ndim == 2:
        mean = closed.mean(axis=0)
        if band == "range":
            lower, upper = closed.min(axis=0), closed.max(axis=0)
            band_label = f"range over {values.shape[0]} seeds"
        else:
            sd = closed.std(axis=0, ddof=1) if values.shape[0] > 1 else np.zeros_like(mean)
            lower, upper = mean - sd, mean + sd
            band_label = f"mean +- sd over {values.shape[0]} seeds"
        ax.fill_between(theta, lower, upper, alpha=0.25, color="C0", label=band_label, linewidth=0)
        ax.plot(theta, mean, "o-", color="C0", markersize=3, label=f"{label} (mean)")
        top = np.nanmax(upper)
    else:
        ax.plot(theta, closed, "o-", color="C0", markersize=3, label=label)
        top = np.nanmax(closed)
    if predicted is not None:
        pred = np.asarray(predicted, dtype=float)
        pred_az = azimuth if predicted_azimuth is None else np.asarray(predicted_azimuth, dtype=float)
        if pred.shape != np.shape(pred_az):
            raise AnisoterrainError(f"predicted has shape {pred.shape}, its azimuths {np.shape(pred_az)}")
        ptheta, pclosed = _closed(pred_az, pred)
        ax.plot(ptheta, pclosed, "--", color="C3", label=style.predicted_label)
        top = max(top, np.nanmax(pclosed))
    ax.set_rlim(0, rmax if rmax is not None else (1.1 * top if np.isfinite(top) and top > 0 else 1.0))
    ticks = np.arange(0, 360, 30)
    compass = {0: "E", 90: "N", 180: "W", 270: "S"}  # for a north-up grid
    ax.set_xticks(np.radians(ticks), [f"{t}°" + (f" ({compass[t]})" if t in compass else "") for t in ticks])
    ax.set_rlabel_position(22.5)
    ax.yaxis.set_major_locator(MaxNLocator(4))
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.06), ncol=3, fontsize="small", frameon=False)
    ax.set_title(f"{title}\n(radius: {rlabel})" if title else f"radius: {rlabel}", pad=14, fontsize="medium")
    return fig


def polar_hurst(result_or_azimuth, hurst=None, *, predicted=None, predicted_azimuth=None, style=None, **keywords):
    """H against azimuth in polar form (radius H, angle azimuth): the paper's Fig 3 and 5.

    Parameters
    ----------
    result_or_azimuth : DirectionalHurst or array_like (K,)
        A result of :func:`~anisoterrain.analysis.directional_hurst`, or azimuths in degrees.
    hurst : array_like (K,) or (seeds, K), optional
        H per azimuth (taken from the result when omitted). With one row per seed the mean is
        drawn with a band (``style.band``).
    predicted : array_like, optional
        A model's H, e.g. ``model.predicted_hurst(result.azimuth, result.lag_vectors, L)``; at
        ``predicted_azimuth`` (default: the measured azimuths).
    style : PolarStyle, optional
        ``band``, ``label``, ``predicted_label``, ``title``, ``rmax`` and ``figsize``
        (:class:`PolarStyle`); or those fields as keywords (``polar_hurst(result,
        title="Fig 3")``), not both.

    Returns
    -------
    matplotlib.figure.Figure
    """
    style = take(PolarStyle, style, keywords, name="style", function="polar_hurst")
    refuse_unknown("polar_hurst", keywords)
    azimuth, values = _series(result_or_azimuth, hurst, "hurst")
    return _polar(azimuth, values, style=style, rlabel="H", predicted=predicted, predicted_azimuth=predicted_azimuth)


def polar_c(
    result_or_azimuth,
    C=None,
    *,
    band="range",
    label="measured C",
    title=None,
    rmax=None,
    figsize=(5.6, 5.2),
):
    """The intercept C(theta) of the estimator's fit in polar form.

    C is E|df| at unit lag: its dependence on direction is the anisotropy of the increments'
    size that the slope-based V cannot see (docs/theory.md#triangle-net-artifact: the triangle net's mean squared
    increments along its two diagonals differ by a factor 0.5-0.7).

    Parameters
    ----------
    result_or_azimuth : DirectionalHurst or array_like (K,)
    C : array_like (K,) or (seeds, K), optional
        Taken from the result when omitted; a band over seeds as in :func:`polar_hurst`.
    band, label, title, rmax, figsize
        As in :func:`polar_hurst` (``rmax`` None: 1.1 x the largest value).

    Returns
    -------
    matplotlib.figure.Figure
    """
    azimuth, values = _series(result_or_azimuth, C, "C")
    unit = result_or_azimuth.units if isinstance(result_or_azimuth, DirectionalHurst) else None
    rlabel = "C (m at 1 m lag)" if unit == "m" else "C"
    style = PolarStyle(band=band, label=label, predicted_label="", title=title, rmax=rmax, figsize=figsize)
    return _polar(azimuth, values, style=style, rlabel=rlabel)


def _nearest_azimuths(measured, azimuths=None):
    """Indices of the measured azimuths nearest to each of ``azimuths`` (default 0, 45, 90 and
    135 degrees), each index once, in the order asked."""
    measured = np.mod(np.asarray(measured, dtype=float), 360.0)
    wanted = [0.0, 45.0, 90.0, 135.0] if azimuths is None else list(np.atleast_1d(np.asarray(azimuths, dtype=float)))
    picks = []
    for az in wanted:
        k = int(np.argmin(np.abs((measured - az + 180.0) % 360.0 - 180.0)))
        if k not in picks:
            picks.append(k)
    return picks


def loglog_fit(result, azimuths=None, *, title=None, figsize=(6.0, 4.6)):
    """The estimator's log-log plot: the mean absolute increment (E|df|, or for the variogram its Gaussian
    equivalent sqrt(2 E[df^2] / pi)) against lag with the fitted line, per azimuth.

    Parameters
    ----------
    result : DirectionalHurst
    azimuths : sequence of float, optional
        Azimuths to show; each picks the nearest measured one (default: up to four of 0, 45,
        90 and 135 degrees, or the first four measured).
    title : str, optional
    figsize : (float, float)

    Returns
    -------
    matplotlib.figure.Figure
    """
    if not isinstance(result, DirectionalHurst):
        raise AnisoterrainError(f"result must be a DirectionalHurst, got {type(result).__name__}")
    picks = _nearest_azimuths(result.azimuth, azimuths)
    fig = Figure(figsize=figsize, layout="constrained")
    ax = fig.add_subplot()
    for i, k in enumerate(picks):
        lags, mean = result.lags[k], result.mean_abs[k]
        color = f"C{i % 10}"
        ax.loglog(lags, mean, "o", color=color, markersize=4)
        if np.isfinite(result.hurst[k]):
            line = np.geomspace(lags.min(), lags.max(), 50)
            ax.loglog(
                line,
                result.C[k] * line ** result.hurst[k],
                "-",
                color=color,
                label=f"{result.azimuth[k]:g} deg: H = {result.hurst[k]:.3f}, r2 = {result.r2[k]:.3f}",
            )
    unit = "m" if result.units == "m" else "pixels"
    ax.set_xlabel(f"lag |d| ({unit})")
    ax.set_ylabel("E|f(x + d) - f(x)| (m)" if result.moment == 1 else "sqrt(2 E[(f(x + d) - f(x))^2] / pi) (m)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize="small")
    if title:
        ax.set_title(title)
    return fig


def hurst_by_lag(scale, azimuths=None, *, title=None, figsize=(11.0, 4.6)):
    """H against lag for a few directions, and the polar H of each octave band.

    Left: the local slope of log E|df| against log |d| per band (one point per band, at its
    geometric centre, with its standard error) for up to four azimuths, and the direction-averaged
    one-break fit when it is significant. Right: H(theta) of each band as a polar curve.

    Parameters
    ----------
    scale : anisoterrain.scale.HurstByScale
    azimuths : sequence of float, optional
        Azimuths for the left panel (nearest measured; default 0, 45, 90, 135 degrees).
    title : str, optional
    figsize : (float, float)

    Returns
    -------
    matplotlib.figure.Figure
    """
    from ..analysis.scale import HurstByScale

    if not isinstance(scale, HurstByScale):
        raise AnisoterrainError(f"scale must be a HurstByScale, got {type(scale).__name__}")
    picks = _nearest_azimuths(scale.azimuth, azimuths)
    fig = Figure(figsize=figsize, layout="constrained")
    ax = fig.add_subplot(1, 2, 1)
    centers = scale.band_centers
    for i, k in enumerate(picks):
        ax.errorbar(
            centers,
            scale.band_hurst[k],
            yerr=scale.band_stderr[k],
            fmt="o-",
            color=f"C{i % 10}",
            markersize=4,
            capsize=2,
            label=f"{scale.azimuth[k]:g} deg",
        )
    b = scale.scale_break
    if b.significant:
        lo, hi = scale.band_edges[0], scale.band_edges[-1]
        ax.hlines(
            [b.hurst_below, b.hurst_above],
            [lo, b.lag],
            [b.lag, hi],
            colors="k",
            linestyles="--",
            label=f"break at {b.lag:.3g}: H {b.hurst_below:.2f} / {b.hurst_above:.2f}",
        )
    ax.set_xscale("log")
    unit = "m" if scale.curve.units == "m" else "pixels"
    ax.set_xlabel(f"lag |d| ({unit}), octave bands")
    ax.set_ylabel("H in the band")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize="small")
    polar = fig.add_subplot(1, 2, 2, projection="polar")
    theta = np.radians(np.append(scale.azimuth, scale.azimuth[0]))
    for j in range(scale.band_hurst.shape[1]):
        h = scale.band_hurst[:, j]
        if np.any(np.isfinite(h)):
            lo, hi = scale.band_edges[j], scale.band_edges[j + 1]
            polar.plot(theta, np.append(h, h[0]), "-o", markersize=2, label=f"{lo:.3g}-{hi:.3g}")
    polar.set_title("H per band of lag", fontsize="medium")
    polar.legend(fontsize="x-small", loc="upper left", bbox_to_anchor=(1.05, 1.0))
    if title:
        fig.suptitle(title)
    return fig


#: Colours (RGB in [0, 1]) of the SAR mask overlay by mask code: layover, shadow, both.
SAR_MASK_COLOURS = {1: (1.0, 0.25, 0.2), 2: (0.2, 0.45, 1.0), 3: (0.85, 0.2, 0.9)}


def _half_step_extent(values):
    """(first, last) edges of pixels centred on the regular coordinates ``values``."""
    values = np.asarray(values, dtype=np.float64)
    step = float(values[1] - values[0]) if values.size > 1 else 1.0
    return values[0] - step / 2, values[-1] + step / 2


def _sar_display(ds):
    """(dB image, mask, extent, x label, y label) as the picture shows them.

    Ground geometry: north up, east right (rows flipped when y increases with the row). Slant
    geometry: slant range across, near range on the left, and the flight direction up for a
    right-looking radar (down for a left-looking one), so that the picture is the scene turned,
    never mirrored (for a heading near 0 or 360, nearly north-up).
    """
    db, mask = np.asarray(ds.intensity_db.values, dtype=np.float64), np.asarray(ds.mask.values)
    if ds.attrs.get("geometry") == "slant":
        azimuth, ranges = np.asarray(ds["azimuth"].values), np.asarray(ds["range"].values)
        if ranges.size > 1 and ranges[1] < ranges[0]:
            db, mask, ranges = db[:, ::-1], mask[:, ::-1], ranges[::-1]
        up = ds.attrs.get("look_side", "right") == "right"  # the flight direction points up
        if (azimuth.size > 1 and azimuth[1] > azimuth[0]) == up:
            db, mask, azimuth = db[::-1], mask[::-1], azimuth[::-1]
        across, down = _half_step_extent(ranges), _half_step_extent(azimuth)
        heading = ds.attrs.get("heading_deg")
        flight = f", flight {'up' if up else 'down'}" + (f" (heading {heading:.0f} deg)" if heading is not None else "")
        return db, mask, [*across, down[1], down[0]], "slant range (m), far to the right", f"azimuth (m){flight}"
    x, y = np.asarray(ds["x"].values), np.asarray(ds["y"].values)
    if y.size > 1 and y[1] > y[0]:  # north (larger y) at the top
        db, mask, y = db[::-1], mask[::-1], y[::-1]
    if x.size > 1 and x[1] < x[0]:  # east (larger x) to the right
        db, mask, x = db[:, ::-1], mask[:, ::-1], x[::-1]
    across, down = _half_step_extent(x), _half_step_extent(y)
    return db, mask, [*across, down[1], down[0]], "x, east (m)", "y, north (m)"


def _plain_ticks(ax):
    """Tick labels as the coordinates themselves (UTM northings are millions of meters: no
    "1e6" offset above the axis)."""
    ax.ticklabel_format(axis="both", style="plain", useOffset=False)


def north_arrow(ax):
    """Draw a north arrow in the upper right corner of the north-up map panel ``ax``, black with a
    white halo so that it reads on dark and light pictures alike."""
    from matplotlib import patheffects

    halo = [patheffects.withStroke(linewidth=3.5, foreground="white")]
    ax.annotate(
        "N",
        xy=(0.93, 0.95),
        xytext=(0.93, 0.80),
        xycoords="axes fraction",
        ha="center",
        va="center",
        fontsize=11,
        fontweight="bold",
        path_effects=halo,
        arrowprops=dict(arrowstyle="-|>", color="black", lw=1.5, path_effects=halo),
    )


def sar_db_limits(db, db_range=None):
    """Grey-scale limits of a dB image: ``db_range``, or the 2nd and 98th percentiles.

    Parameters
    ----------
    db : array_like
        Intensities in dB (NaN ignored).
    db_range : (float, float), optional
        ``(low, high)`` with ``low < high``.

    Returns
    -------
    (float, float)
        ``(-30, 0)`` when no value is finite.
    """
    if db_range is not None:
        low, high = (float(v) for v in db_range)
        if not low < high:
            raise AnisoterrainError(f"db_range must be (LOW, HIGH) with LOW < HIGH, got {low:g} {high:g}")
        return low, high
    db = np.asarray(db, dtype=np.float64)
    finite = db[np.isfinite(db)]
    if finite.size == 0:
        return -30.0, 0.0
    low, high = np.percentile(finite, [2, 98])
    return float(low), float(max(high, low + 1e-6))


def db_picture(values, *, db_range=None, flip=False, nan_colour=(0.8, 0.1, 0.1)):
    """An RGB picture (floats in [0, 1]) of linear intensities ``values`` in dB, grey between the
    limits of :func:`sar_db_limits`, NaN (undefined) in ``nan_colour``; ``flip`` turns the rows
    upside down (rows stored south to north become north-up)."""
    with np.errstate(invalid="ignore", divide="ignore"):
        db = 10 * np.log10(np.asarray(values, dtype=np.float64))
    db = np.where(np.isfinite(db), db, np.nan)
    low, high = sar_db_limits(db, db_range)
    grey = np.clip((db - low) / (high - low), 0.0, 1.0)
    rgb = np.repeat(grey[..., None], 3, axis=-1)
    rgb[np.isnan(db)] = nan_colour
    return rgb[::-1] if flip else rgb


def sar_image(ds, *, db_range=None, overlay=False, arrow=False):
    """A simulated SAR image as an RGB picture: grey dB amplitude, the mask blended in if asked.

    Parameters
    ----------
    ds : xarray.Dataset
        A result of :func:`anisoterrain.sar.simulate` (``intensity_db`` and ``mask``).
    db_range : (float, float), optional
        dB limits of the grey scale (default: the 2nd and 98th percentiles, :func:`sar_db_limits`).
    overlay : bool
        Blend :data:`SAR_MASK_COLOURS` half and half into the masked pixels (red layover, blue
        shadow, magenta both).
    arrow : bool
        Draw the orientation into the picture's upper right corner, for a picture seen without
        axes (``anisoterrain sar --png``): a north arrow "N" in ground geometry, a flight arrow
        "flight" in slant geometry (:func:`orientation_arrow`).

    Returns
    -------
    numpy.ndarray (rows, cols, 3) of uint8
        Ground geometry: north up, east to the right. Slant geometry: slant range across (near
        range on the left), the flight direction up for a right-looking radar and down for a
        left-looking one (the scene turned, never mirrored).
    """
    db, mask, _, _, _ = _sar_display(ds)
    low, high = sar_db_limits(db, db_range)
    grey = np.clip((np.nan_to_num(db, nan=low) - low) / (high - low), 0.0, 1.0)
    rgb = np.repeat(grey[..., None], 3, axis=2)
    if overlay:
        for code, colour in SAR_MASK_COLOURS.items():
            hit = mask == code
            rgb[hit] = 0.5 * rgb[hit] + 0.5 * np.asarray(colour)
    rgb = np.rint(rgb * 255).astype(np.uint8)
    if not arrow:
        return rgb
    if ds.attrs.get("geometry") == "slant":
        return orientation_arrow(rgb, "flight", up=ds.attrs.get("look_side", "right") == "right")
    return orientation_arrow(rgb, "N", up=True)


#: Smallest side, in pixels, of a picture that gets an orientation arrow drawn into it.
MIN_ARROW_PICTURE = 48


def orientation_arrow(rgb, label, *, up=True):
    """A copy of the picture ``rgb`` with a labelled arrow drawn into its upper right corner.

    The arrow is white with a black outline, so that it reads on any grey level; its length is
    a tenth of the picture's smaller side (at least 16 pixels). A picture smaller than
    :data:`MIN_ARROW_PICTURE` pixels on a side is returned unchanged: there is no room.

    Parameters
    ----------
    rgb : numpy.ndarray (rows, cols, 3) of uint8
        Row 0 is the top of the picture.
    label : str
        The word at the arrow's tail ("N" for north, "flight" for a flight direction).
    up : bool
        Point the arrow up the picture (True) or down.

    Returns
    -------
    numpy.ndarray (rows, cols, 3) of uint8
    """
    from PIL import Image, ImageDraw, ImageFont

    rows, cols = rgb.shape[:2]
    if min(rows, cols) < MIN_ARROW_PICTURE:
        return rgb.copy()
    length = max(16, min(rows, cols) // 10)
    font = ImageFont.load_default(size=max(10, length // 3))
    picture = Image.fromarray(np.ascontiguousarray(rgb))
    draw = ImageDraw.Draw(picture)
    half_label = draw.textlength(label, font=font) / 2
    x = cols - 1 - max(length / 2, half_label) - 4  # the arrow's centre line
    label_height = font.getbbox(label)[3]
    top = 4 if up else 4 + label_height + 3  # a pointing-down arrow has its label above it
    bottom = top + length
    shaft, wing, head = max(2.5, length / 10), max(5.0, length / 4), length / 3
    outline = [(0, 0), (wing, head), (shaft, head), (shaft, length), (-shaft, length), (-shaft, head), (-wing, head)]
    # (across, along) from the tip; pointing down mirrors the arrow about its middle.
    points = [(x + u, top + v if up else bottom - v) for u, v in outline]
    draw.polygon(points, fill=(255, 255, 255), outline=(0, 0, 0), width=1 if length < 40 else 2)
    label_y = bottom + 3 if up else top - 3
    draw.text(
        (x, label_y),
        label,
        font=font,
        fill=(255, 255, 255),
        anchor="mt" if up else "mb",
        stroke_width=2,
        stroke_fill=(0, 0, 0),
    )
    return np.asarray(picture)


def sar_panel(ds, ax, *, db_range=None, overlay=False, title=None):
    """Draw a simulated SAR image into ``ax``, oriented and labelled as :func:`sar_image`.

    Ground geometry: north up with a north arrow, axes in meters east and north. Slant
    geometry: slant range across and azimuth (along the flight) up or down, as labelled.

    Parameters
    ----------
    ds : xarray.Dataset
        A result of :func:`anisoterrain.sar.simulate`.
    ax : matplotlib.axes.Axes
    db_range, overlay
        As in :func:`sar_image`.
    title : str, optional
        Default: the radiometry, the grey scale's dB limits, the heading, look side and incidence.

    Returns
    -------
    matplotlib.axes.Axes
        ``ax``.
    """
    db, _, extent, xlabel, ylabel = _sar_display(ds)
    slant = ds.attrs.get("geometry") == "slant"
    ax.imshow(
        sar_image(ds, db_range=db_range, overlay=overlay),
        extent=extent,
        interpolation="nearest",
        aspect="auto" if slant else "equal",
    )
    ax.set(xlabel=xlabel, ylabel=ylabel)
    _plain_ticks(ax)
    if not slant:
        north_arrow(ax)
    if title is None:
        low, high = sar_db_limits(db, db_range)
        heading, side = ds.attrs.get("heading_deg"), ds.attrs.get("look_side")
        sensor = f"heading {heading:.0f} deg, looking {side}, " if heading is not None and side else ""
        title = (
            f"SAR {ds.attrs.get('radiometry')} ({low:.0f} to {high:.0f} dB)\n{sensor}"
            f"incidence {ds.attrs.get('incidence_deg', float('nan')):g} deg"
        )
    ax.set_title(title, fontsize=10)
    return ax


def sar_figure(dem, ds, *, db_range=None, overlay=False, figsize=(11.0, 5.0)):
    """The DEM (:func:`heightmap`) beside its simulated SAR image (:func:`sar_image`).

    The DEM is north-up with a north arrow; the image is oriented as :func:`sar_image` (north-up,
    with a north arrow, in ground geometry), with labelled axes.

    Parameters
    ----------
    dem : Grid or xarray.DataArray
        The DEM that was simulated (as :func:`heightmap` takes it).
    ds : xarray.Dataset
        Its image from :func:`anisoterrain.sar.simulate`.
    db_range, overlay
        As in :func:`sar_image`.
    figsize : (float, float)

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig = Figure(figsize=figsize, layout="constrained")
    left, right = fig.subplots(1, 2)
    heightmap(dem, ax=left, title="DEM")
    north_arrow(left)
    sar_panel(ds, right, db_range=db_range, overlay=overlay)
    return fig


__all__ += ["polar_fit"]


def polar_fit(fit_result, *, title=None, rmax=1.0, figsize=(5.6, 5.2)):
    """A model fit's H(theta) in polar form: measured (points) and the fitted model's prediction
    at the same lag vectors (dashed), from :func:`anisoterrain.fit`.

    The fit measures half a turn (theta and theta + 180 share their pairs); both halves are drawn.

    Parameters
    ----------
    fit_result : anisoterrain.fit.FitResult
    title : str, optional
        Default: the fitted model and the fit's rms residual.
    rmax : float or None
        Outer radius (None: 1.1 x the largest value).
    figsize : (float, float)

    Returns
    -------
    matplotlib.figure.Figure
    """
    azimuth = np.asarray(fit_result.azimuth, dtype=float)
    both = np.concatenate([azimuth, azimuth + 180.0])
    measured = np.concatenate([fit_result.measured_hurst] * 2)
    predicted = np.concatenate([fit_result.predicted_hurst] * 2)
    if title is None:
        import textwrap

        items = []
        for k, v in fit_result.model.params().items():
            if isinstance(v, dict):  # a named shape (AFBF): its numbers
                items += [(f"{k}.{n}", x) for n, x in v.items() if isinstance(x, (int, float))]
            elif k != "model":
                items.append((k, v))
        params = ", ".join(f"{k} {v:.3g}" for k, v in items)
        title = "\n".join(
            [f"{fit_result.model.name} fit, rms residual of log E|df| {fit_result.rms:.3g}", *textwrap.wrap(params, 48)]
        )
    style = PolarStyle(predicted_label=f"fitted {fit_result.model.name}", title=title, rmax=rmax, figsize=figsize)
    return _polar(both, measured, style=style, rlabel="H", predicted=predicted, predicted_azimuth=both)


from .view import view  # noqa: E402,F401  (the 3D HTML view; anisoterrain.view has the rest)

__all__ += ["polar_beta"]


def polar_beta(
    result,
    predicted=None,
    *,
    label="measured beta",
    predicted_label="model beta(theta)",
    title=None,
    rmax=1.0,
    figsize=(5.6, 5.2),
):
    """The Hurst function beta(theta) in polar form (radius beta, angle azimuth).

    Parameters
    ----------
    result : HurstFunction or sequence of HurstFunction
        A result of :func:`anisoterrain.analysis.hurst_function`; several results (one per seed,
        the same azimuths) are drawn as their mean with the min-max band.
    predicted : model or (azimuth, beta), optional
        The nominal beta(theta): an :class:`~anisoterrain.AFBF` (its ``hurst_function`` on a fine
        circle), or azimuths in degrees and values.
    label, predicted_label, title : str
    rmax : float or None
        Outer radius (None: 1.1 x the largest value).
    figsize : (float, float)

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ValueError
        For results of different azimuths or a ``predicted`` of another form.
    """
    from ..analysis.hurst_function import HurstFunction

    results = [result] if isinstance(result, HurstFunction) else list(result)
    if not results or not all(isinstance(r, HurstFunction) for r in results):
        raise AnisoterrainError(f"result must be a HurstFunction or a list of them, got {type(result).__name__}")
    azimuth = np.asarray(results[0].azimuth, dtype=float)
    if any(not np.array_equal(r.azimuth, azimuth) for r in results):
        raise AnisoterrainError("results must share their azimuths")
    # beta is pi-periodic: show the whole circle.
    full_az = np.concatenate([azimuth, azimuth + 180.0])
    values = np.array([np.concatenate([r.beta, r.beta]) for r in results])
    pred_az = pred = None
    if predicted is not None:
        if hasattr(predicted, "hurst_function"):
            pred_az = np.arange(0.0, 360.0, 0.5)
            pred = np.asarray(predicted.hurst_function(pred_az), dtype=float)
        else:
            try:
                pred_az, pred = (np.asarray(x, dtype=float) for x in predicted)
            except (TypeError, ValueError):
                raise AnisoterrainError("predicted must be an AFBF or (azimuth, beta) arrays") from None
            pred_az, pred = np.concatenate([pred_az, pred_az + 180.0]), np.concatenate([pred, pred])
    style = PolarStyle(label=label, predicted_label=predicted_label, title=title, rmax=rmax, figsize=figsize)
    shown = values if len(results) > 1 else values[0]
    return _polar(full_az, shown, style=style, rlabel="beta", predicted=pred, predicted_azimuth=pred_az)
