r"""Landform metrics of a routed DEM (docs/theory.md#landform-metrics).

Every metric reads one :class:`~anisoterrain.landforms.routing.FlowRoutes`: priority-flood filled heights
with every edge node an outlet, D8 receivers by steepest slope, drainage area ``A`` in m^2 and the slope
``S`` to the receiver on the filled surface. Interior nodes are those off the edge.

- pits per node: interior nodes strictly lower than all 8 neighbours on the raw DEM, over the interior nodes;
- depression fraction: nodes raised by the filling by more than 1e-9 m, over all nodes with a height;
- slope-area concavity :math:`\theta`: channel nodes (``A >= 100`` cells, ``S > 1e-6``) in 12 bins of equal
  width in :math:`\log A`; bins of at least 20 nodes; the least-squares line through their
  (median :math:`\log A`, median :math:`\log S`) has slope :math:`-\theta` (Flint's law
  :math:`S = k_s A^{-\theta}`, Flint 1974); a 95 % interval by bootstrap over the nodes;
- steepness :math:`k_s`: the median of :math:`S A^{\theta_{ref}}`, :math:`\theta_{ref} = 0.45`;
- chi concavity: the :math:`\theta` whose :math:`\chi = \int (A_0 / A)^\theta dx` (Perron & Royden 2013) makes
  the heights of the largest basin's channels most nearly a straight line in :math:`\chi` (largest
  :math:`R^2`, scanned in steps of 0.05);
- Hack's exponent h: the same binned regression of :math:`\log L` on :math:`\log A` over nodes with
  ``A >= 50`` cells, ``L`` the longest flow path upstream (Hack 1957);
- hypsometric integral: ``(mean - min) / (max - min)`` of the filled heights of the largest basin
  (Strahler 1952);
- drainage density: the D8 length of the channel links (``A >=`` 1e5 m^2) per unit area, km^-1;
- bifurcation ratio: Horton's :math:`R_b`, from the number of Strahler streams of each order
  (:math:`10^{-b}`, b the slope of :math:`\log_{10} N_\omega` on :math:`\omega`);
- slope (degrees, central differences) and curvature (the Laplacian of the heights, 1/m) percentiles.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .._shared.errors import AnisoterrainError
from .._shared.validate import check_int, check_number, check_seed
from .routing import FlowRoutes, route

__all__ = [
    "LandformMetrics",
    "MetricSpec",
    "SlopeArea",
    "hypsometric_curve",
    "landform_metrics",
    "largest_basin",
    "slope_area",
]

#: Concavities of the chi scan.
CHI_THETAS = tuple(round(0.05 * k, 2) for k in range(1, 21))


@dataclasses.dataclass(frozen=True)
class LandformMetrics:
    """The metrics of :func:`landform_metrics`; a metric that the DEM cannot support is None, with the
    reason in ``notes``."""

    pits_per_node: float
    depression_fraction: float
    concavity: float | None
    concavity_ci: tuple[float, float] | None
    concavity_chi: float | None
    steepness: float | None
    hack_exponent: float | None
    hypsometric_integral: float
    drainage_density_km: float
    bifurcation_ratio: float | None
    slope_deg: dict
    curvature: dict
    channel_nodes: int
    notes: tuple[str, ...] = ()

    def to_dict(self) -> dict:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in dataclasses.asdict(self).items()}


@dataclasses.dataclass(frozen=True)
class MetricSpec:
    """The choices behind :func:`landform_metrics` (module docstring), checked once here.

    Attributes
    ----------
    channel_cells : int
        Drainage area, in cells, of the channel nodes of the concavity and the steepness (>= 1).
    hack_cells : int
        Drainage area, in cells, of the nodes of the Hack regression (>= 1).
    theta_ref : float
        Reference concavity of the steepness index, in [0, 2].
    drainage_threshold : float
        Drainage area (m^2, > 0) of the channel links of the drainage density and the bifurcation ratio.
    bins : int
        Bins of equal width in log A (>= 2).
    min_bin : int
        Nodes a bin needs to count (>= 2).
    bootstrap : int
        Bootstrap resamples of the concavity interval (>= 0; 0: no interval).
    """

    channel_cells: int = 100
    hack_cells: int = 50
    theta_ref: float = 0.45
    drainage_threshold: float = 1e5
    bins: int = 12
    min_bin: int = 20
    bootstrap: int = 200

    def __post_init__(self):
        checked = {
            "channel_cells": check_int("channel_cells", self.channel_cells, minimum=1),
            "hack_cells": check_int("hack_cells", self.hack_cells, minimum=1),
            "theta_ref": check_number("theta_ref", self.theta_ref, 0.0, 2.0),
            "drainage_threshold": check_number(
                "drainage_threshold", self.drainage_threshold, 0.0, lo_open=True, unit=" (m^2)"
            ),
            "bins": check_int("bins", self.bins, minimum=2),
            "min_bin": check_int("min_bin", self.min_bin, minimum=2),
            "bootstrap": check_int("bootstrap", self.bootstrap, minimum=0),
        }
        for name, value in checked.items():
            object.__setattr__(self, name, value)


def landform_metrics(dem, spec: MetricSpec | None = None, *, seed=0, **choices) -> LandformMetrics:
    """The landform metrics of a DEM (module docstring), from its :func:`~anisoterrain.landforms.route`.

    Parameters
    ----------
    dem : FlowRoutes, Grid, ndarray, DataArray or path
        A routed DEM, or a DEM to route with fixed edges and epsilon filling.
    spec : MetricSpec, optional
        The thresholds, bins and bootstrap; or give its fields as keywords (``bootstrap=0``), not both.
    seed : int
        Seed of the bootstrap.

    Examples
    --------
    >>> import numpy as np
    >>> z = np.full((6, 7), 10.0)
    >>> z[2, 3] = 5.0  # one pit among 4 x 5 interior nodes
    >>> landform_metrics(z, bootstrap=0, pixel_size=10.0).pits_per_node
    0.05
    """
    pixel_size = choices.pop("pixel_size", None)
    if spec is not None and choices:
        raise AnisoterrainError(f"give spec or its fields as keywords, not both, got spec and {sorted(choices)}")
    spec = spec if spec is not None else MetricSpec(**choices)
    seed = check_seed(seed)
    routes = dem if isinstance(dem, FlowRoutes) else route(dem, pixel_size=pixel_size)
    notes: list[str] = []
    area, slope, channel = _channel(routes, spec.channel_cells)
    log_a, log_s = np.log10(area[channel]), np.log10(np.where(channel, slope, 1.0)[channel])
    concavity, interval = _concavity(log_a, log_s, spec, seed, notes)
    steep = float(np.median(slope[channel] * area[channel] ** spec.theta_ref)) if channel.any() else None
    basin = _largest_basin(routes)  # once: the chi concavity and the hypsometry both read it
    return LandformMetrics(
        pits_per_node=_pits_per_node(routes.raw),
        depression_fraction=_depression_fraction(routes),
        concavity=concavity,
        concavity_ci=interval,
        concavity_chi=_chi_concavity(routes, basin & channel, notes),
        steepness=steep,
        hack_exponent=_hack(routes, spec, notes),
        hypsometric_integral=_hypsometric_integral(routes, basin),
        drainage_density_km=_drainage_density(routes, spec.drainage_threshold),
        bifurcation_ratio=_bifurcation_ratio(routes, spec.drainage_threshold, notes),
        slope_deg=_percentiles(_slope_degrees(routes)),
        curvature=_percentiles(_laplacian(routes)),
        channel_nodes=int(channel.sum()),
        notes=tuple(notes),
    )


def _pits_per_node(raw: np.ndarray) -> float:
    centre = raw[1:-1, 1:-1]
    lower = np.isfinite(centre)
    rows, cols = raw.shape
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            if dr or dc:
                neighbour = raw[1 + dr : rows - 1 + dr, 1 + dc : cols - 1 + dc]
                lower &= centre < neighbour  # NaN neighbours compare False: no pit next to nodata
    return float(lower.sum() / max(centre.size, 1))


def _depression_fraction(routes: FlowRoutes) -> float:
    valid = np.isfinite(routes.raw)
    raised = (routes.conditioned - routes.raw) > 1e-9
    return float((raised & valid).sum() / max(valid.sum(), 1))


def _binned_points(log_x, log_y, bins, min_bin):
    """The (median x, median y) of the bins of equal width in x holding at least ``min_bin`` points,
    as two arrays; None with fewer than two such bins."""
    if log_x.size < 2 * min_bin or log_x.min() == log_x.max():
        return None
    edges = np.linspace(log_x.min(), log_x.max(), bins + 1)
    which = np.clip(np.digitize(log_x, edges[1:-1]), 0, bins - 1)
    order = np.argsort(which, kind="stable")
    counts = np.bincount(which, minlength=bins)
    groups = np.split(order, np.cumsum(counts)[:-1])
    points = [(np.median(log_x[g]), np.median(log_y[g])) for g in groups if g.size >= min_bin]
    if len(points) < 2:
        return None
    x, y = np.array(points).T
    return x, y


def _binned_line(log_x, log_y, bins, min_bin):
    """Slope of the least-squares line through :func:`_binned_points`; None with fewer than two bins."""
    points = _binned_points(log_x, log_y, bins, min_bin)
    if points is None:
        return None
    x, y = points
    return float(np.polyfit(x, y, 1)[0])


def _concavity(log_a, log_s, spec, seed, notes):
    bins, min_bin, bootstrap = spec.bins, spec.min_bin, spec.bootstrap
    fitted = _binned_line(log_a, log_s, bins, min_bin)
    if fitted is None:
        notes.append(f"concavity: {log_a.size} channel nodes fill fewer than two bins of {min_bin}")
        return None, None
    if not bootstrap:
        return -fitted, None
    rng = np.random.default_rng(seed)
    draws = []
    for _ in range(bootstrap):
        pick = rng.integers(0, log_a.size, log_a.size)
        value = _binned_line(log_a[pick], log_s[pick], bins, min_bin)
        if value is not None:
            draws.append(-value)
    low, high = np.percentile(draws, [2.5, 97.5])
    return -fitted, (float(low), float(high))


@dataclasses.dataclass(frozen=True)
class SlopeArea:
    """The slope-area data of the concavity (module docstring): what :func:`landform_metrics` fits.

    Attributes
    ----------
    area, slope : ndarray
        Drainage area (m^2) and slope (m/m) of the channel nodes.
    bin_area, bin_slope : ndarray or None
        The medians of the bins of at least ``min_bin`` nodes (m^2, m/m); None with fewer than two.
    concavity : float or None
        theta: minus the slope of the least-squares line through the bins' (log10 A, log10 S).
    intercept : float or None
        That line's log10 S at A = 1 m^2: ``S = 10**intercept * A**-concavity``.
    channel_cells : int
        The channel nodes' least drainage area, in cells.
    """

    area: np.ndarray
    slope: np.ndarray
    bin_area: np.ndarray | None
    bin_slope: np.ndarray | None
    concavity: float | None
    intercept: float | None
    channel_cells: int

    def fitted(self, area) -> np.ndarray:
        """The fitted slope ``10**intercept * area**-concavity`` (m/m) at drainage areas ``area`` (m^2)."""
        if self.concavity is None or self.intercept is None:
            raise AnisoterrainError("the slope-area fit needs two bins of channel nodes; this DEM has fewer")
        return 10.0 ** (self.intercept - self.concavity * np.log10(np.asarray(area, dtype=float)))


def _channel(routes: FlowRoutes, channel_cells: int):
    area, slope = routes.area.ravel(), routes.slope().ravel()
    channel = (area >= channel_cells * routes.cell_area) & (slope > 1e-6) & np.isfinite(routes.raw.ravel())
    return area, slope, channel


def slope_area(dem, spec: MetricSpec | None = None, **choices) -> SlopeArea:
    """The channel nodes' drainage area and slope, their binned medians and the fitted line of the
    slope-area concavity of :func:`landform_metrics` (the same spec gives the same theta).

    Parameters
    ----------
    dem : FlowRoutes, Grid, ndarray, DataArray or path
        A routed DEM, or a DEM to route with fixed edges and epsilon filling.
    spec : MetricSpec, optional
        Its ``channel_cells``, ``bins`` and ``min_bin``; or give its fields as keywords, not both.

    Returns
    -------
    SlopeArea
    """
    if spec is not None and choices:
        raise AnisoterrainError(f"give spec or its fields as keywords, not both, got spec and {sorted(choices)}")
    spec = spec if spec is not None else MetricSpec(**choices)
    routes = dem if isinstance(dem, FlowRoutes) else route(dem)
    area, slope, channel = _channel(routes, spec.channel_cells)
    a, s = area[channel], slope[channel]
    points = _binned_points(np.log10(a), np.log10(s), spec.bins, spec.min_bin)
    if points is None:
        return SlopeArea(a, s, None, None, None, None, spec.channel_cells)
    x, y = points
    gradient, intercept = np.polyfit(x, y, 1)
    return SlopeArea(a, s, 10.0**x, 10.0**y, -float(gradient), float(intercept), spec.channel_cells)


def hypsometric_curve(dem) -> tuple[np.ndarray, np.ndarray]:
    """The hypsometric curve of the largest basin (Strahler 1952), on its filled heights.

    Returns ``(relative_area, relative_height)``, both in [0, 1], relative_area increasing: the
    fraction ``a / A`` of the basin's nodes at or above the relative height ``(h - min) / (max - min)``.
    The area under the curve is the hypsometric integral of :func:`landform_metrics` (to one node).

    Parameters
    ----------
    dem : FlowRoutes, Grid, ndarray, DataArray or path
        A routed DEM, or a DEM to route with fixed edges and epsilon filling.
    """
    routes = dem if isinstance(dem, FlowRoutes) else route(dem)
    heights = np.sort(routes.conditioned.ravel()[_largest_basin(routes)])[::-1]
    low, high = heights[-1], heights[0]
    relative = (heights - low) / (high - low) if high > low else np.zeros_like(heights)
    return np.arange(1, heights.size + 1) / heights.size, relative


def largest_basin(dem) -> np.ndarray:
    """The mask (rows, cols) of the basin with the most nodes that have a height: the basin of the
    hypsometric integral and of the chi concavity."""
    routes = dem if isinstance(dem, FlowRoutes) else route(dem)
    labels = routes.basins()
    valid = np.isfinite(routes.raw)
    counts = np.bincount(labels[valid])
    return (labels == int(np.argmax(counts))) & valid


def _largest_basin(routes: FlowRoutes) -> np.ndarray:
    return largest_basin(routes).ravel()


def _chi_concavity(routes, basin, notes):
    """``basin``: the channel nodes of the largest basin (flat mask)."""
    if basin.sum() < 50:
        notes.append(f"chi concavity: the largest basin has {int(basin.sum())} channel nodes (50 needed)")
        return None
    area, height = routes.area.ravel(), routes.conditioned.ravel()
    best, best_r2 = None, -math.inf
    for theta in CHI_THETAS:
        chi = routes.downstream_sum((1e6 / area) ** theta * routes.distance).ravel()
        x, z = chi[basin], height[basin]
        r = np.corrcoef(x, z)[0, 1] if x.std() > 0 and z.std() > 0 else 0.0
        if r * r > best_r2:
            best, best_r2 = theta, r * r
    return best


def _hack(routes, spec, notes):
    bins, min_bin = spec.bins, spec.min_bin
    area, length = routes.area.ravel(), routes.flow_length().ravel()
    nodes = (area >= spec.hack_cells * routes.cell_area) & (length > 0) & np.isfinite(routes.raw.ravel())
    value = _binned_line(np.log10(area[nodes]), np.log10(length[nodes]), bins, min_bin)
    if value is None:
        notes.append(f"Hack's exponent: {int(nodes.sum())} nodes fill fewer than two bins of {min_bin}")
    return value


def _hypsometric_integral(routes, basin):
    heights = routes.conditioned.ravel()[basin]
    low, high = heights.min(), heights.max()
    return float((heights.mean() - low) / (high - low)) if high > low else 0.0


def _drainage_density(routes, threshold):
    links = (routes.area.ravel() >= threshold) & (routes.distance > 0)
    surface = np.isfinite(routes.raw).sum() * routes.cell_area
    return float(routes.distance[links].sum() / surface * 1000.0)


def _bifurcation_ratio(routes, threshold, notes):
    order = routes.strahler(threshold).ravel()
    receiver_order = order[routes.receivers]
    is_root = routes.receivers == np.arange(order.size)
    # A stream of order w ends where its receiver has a higher order (or at an outlet).
    ends = (order > 0) & ((receiver_order != order) | is_root)
    counts = np.bincount(order[ends], minlength=int(order.max()) + 1)[1:]
    orders = np.nonzero(counts)[0] + 1
    if orders.size < 2:
        notes.append("bifurcation ratio: the river network has fewer than two Strahler orders")
        return None
    slope = np.polyfit(orders, np.log10(counts[orders - 1]), 1)[0]
    return float(10.0 ** (-slope))


def _slope_degrees(routes):
    dx, dy = routes.pixel_size
    gy, gx = np.gradient(routes.raw, dy, dx)
    return np.degrees(np.arctan(np.hypot(gx, gy)))


def _laplacian(routes):
    dx, dy = routes.pixel_size
    z = routes.raw
    lap = np.full_like(z, np.nan)
    lap[1:-1, 1:-1] = (z[1:-1, 2:] - 2 * z[1:-1, 1:-1] + z[1:-1, :-2]) / dx**2 + (
        z[2:, 1:-1] - 2 * z[1:-1, 1:-1] + z[:-2, 1:-1]
    ) / dy**2
    return lap


def _percentiles(values):
    finite = values[np.isfinite(values)]
    if finite.size == 0:
        raise AnisoterrainError("the DEM has no finite heights to measure")
    p10, p50, p90 = np.percentile(finite, [10, 50, 90])
    return {"mean": float(finite.mean()), "p10": float(p10), "median": float(p50), "p90": float(p90)}
