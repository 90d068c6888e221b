r"""Landscape evolution of a DEM: :class:`ErosionSpec` (the parameters, checked in one place) and
:func:`erode` (the time loop), with named presets (:data:`PRESETS`).

Every step of ``dt`` years runs, on float64 heights in meters (docs/theory.md#erosion):

1. routing: priority-flood filling with an epsilon gradient (Barnes, Lehman & Mulla 2014), then D8
   steepest descent (``_core.flow_route``); the filled heights replace the heights, so no
   depression survives a step;
2. accumulation: drainage area ``A`` in m^2 (``_core.flow_accumulate``);
3. uplift and detachment-limited stream power, :math:`\partial h / \partial t = U - K A^m S^n`, implicit
   along the stack from the outlets upstream (Braun & Willett 2013; ``_core.stream_power``);
4. linear hillslope diffusion, :math:`\partial h / \partial t = \nabla \cdot (K_d \nabla h)`, by an
   alternating-direction implicit step (Peaceman & Rachford 1955; ``_core.diffusion_adi``), on the
   hillslopes only: :math:`K_d` is 0 on the channels (nodes draining at least ``channel_area``) and
   on their 8 neighbours. On a DEM of tens of meters a valley is one node wide, and creep applied
   there fills it from its sides, flattening the slope-area relation of the channels; channels
   carry their sediment away by water, which the stream-power law already accounts for.

After the last step the heights are filled once more (the first operation of a next step), so the
surface handed back drains to its outlets everywhere: no pit, and heights never rising along a
receiver, also once rounded to float32 (rounding is monotone).

Units
-----
- ``k``: the erodibility :math:`K` in :math:`\mathrm{m}^{1-2m}\,\mathrm{yr}^{-1}` (erosion in m/yr for
  ``A`` in m^2 and a dimensionless slope ``S``, whatever ``n``); its value depends on ``m``;
- ``m``, ``n``: dimensionless exponents of area and slope (steady-state concavity :math:`m / n`);
- ``uplift``: :math:`U` in m/yr, uniform or a raster of the DEM's shape (outlets are not uplifted);
- ``kd``: the diffusivity :math:`K_d` in m^2/yr;
- ``base_level``: ``"edges"`` (the fixed edges keep the DEM's heights) or ``"lowest"`` (they are
  lowered, once before the first step, to the lowest of them: one base level all around, as a
  landscape draining to the sea or to a trunk river);
- ``channel_area``: m^2, the drainage area from which a node is a channel (no creep);
- ``dt``: years per step; ``steps``: their number (the run spans ``dt * steps`` years).
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np

from .._shared import _core
from .._shared.errors import AnisoterrainError
from .._shared.validate import check_array, check_choice, check_int, check_memory, check_number
from ..grid import Grid, as_grid
from ..models.base import Bounds
from .routing import BOUNDARIES

__all__ = ["BOUNDS", "PRESETS", "REFERENCE_AREA", "ErosionSpec", "erode", "preset", "step"]

#: The interval of every numeric parameter of :class:`ErosionSpec` (``steps`` is an integer), with
#: its unit: wide enough for any landscape on Earth at any resolution the package generates, narrow
#: enough to refuse a unit slip (a K of 1 m^0.1/yr levels a mountain range in a year).
BOUNDS: dict[str, tuple[Bounds, str]] = {
    "k": (Bounds(0.0, 1e-1), "m^(1-2m)/yr"),
    "m": (Bounds(0.0, 2.0), "dimensionless"),
    "n": (Bounds(0.1, 4.0), "dimensionless"),
    "uplift": (Bounds(0.0, 0.1), "m/yr"),
    "kd": (Bounds(0.0, 10.0), "m^2/yr"),
    "channel_area": (Bounds(0.0, 1e12, lo_open=True), "m^2"),
    "dt": (Bounds(0.0, 1e7, lo_open=True), "years"),
    "steps": (Bounds(1, 100_000), "steps"),
    "talus": (Bounds(0.0, 10.0), "tangent of the angle of repose"),
    "droplets": (Bounds(0, 100_000_000), "droplets"),
    "seed": (Bounds(0, 2**64 - 1), "seed"),
}

#: Integer parameters of :data:`BOUNDS`.
_INTEGERS = ("steps", "droplets", "seed")

#: Thermal iterations of the finishing pass (:class:`ErosionSpec`'s ``talus``).
THERMAL_ITERATIONS = 50


#: What the fixed edges hold (:class:`ErosionSpec`'s ``base_level``).
BASE_LEVELS = ("edges", "lowest")

#: Drainage area (m^2, 1 km^2) at which :meth:`ErosionSpec.with_concavity` keeps the incision rate.
REFERENCE_AREA = 1e6

#: Bytes per node that :func:`erode` holds: float64 heights, the routing's conditioned heights,
#: receivers, distances, stack, areas, the diffusivities and the core's work arrays.
BYTES_PER_NODE = 96


@dataclasses.dataclass(frozen=True, eq=False)
class ErosionSpec:
    """The parameters of :func:`erode` (module docstring for the units), checked once, here.

    The defaults are a mountain belt at steady state between a rock uplift of 1 mm/yr and fluvial
    incision (6 Myr, long past the response time of a 15 km range): on 30 m DEMs it measures like
    real landscapes (docs/erosion.md).

    Attributes
    ----------
    k : float
        Erodibility K, m^(1-2m)/yr.
    m, n : float
        Exponents of drainage area and of slope.
    uplift : float or ndarray
        Rock uplift rate U, m/yr: one number, or one value per node (the DEM's shape).
    kd : float
        Hillslope diffusivity Kd, m^2/yr (0: none).
    channel_area : float
        Drainage area, m^2, from which a node is a channel: no diffusion there nor on its 8
        neighbours (the default, 0.1 km^2, is a typical channel-head area).
    dt : float
        Time step, years.
    steps : int
        Number of steps.
    base_level : {"edges", "lowest"}
        What the fixed edges hold: their own heights, or the lowest of them.
    boundaries : str or (north, east, south, west)
        Edge statuses of the routing (``"fixed"``, ``"closed"``, ``"periodic"``): fixed edges are
        base level (held, not uplifted); at least one side must be fixed, for the water to leave.
    talus : float
        Tangent of the angle of repose of a thermal-erosion finishing pass (0: none): material above
        it slides to lower neighbours (:data:`THERMAL_ITERATIONS` Jacobi iterations, mass conserved).
    droplets : int
        Droplets of a particle hydraulic-erosion finishing pass (0: none; the game-terrain method:
        droplets with inertia carry, erode and deposit sediment), after the thermal pass.
    seed : int
        Seed of the droplets' starting points: the same seed gives the same bits on any thread count.
    """

    k: float = 5e-5
    m: float = 0.45
    n: float = 1.0
    uplift: Any = 1e-3
    kd: float = 5e-3
    channel_area: float = 1e5
    dt: float = 2e5
    steps: int = 30
    base_level: str = "edges"
    boundaries: Any = "fixed"
    talus: float = 0.0
    droplets: int = 0
    seed: int = 0

    #: Parameters compared and recorded (the order of :meth:`to_dict`).
    FIELDS: ClassVar[tuple[str, ...]] = ("k", "m", "n", "uplift", "kd", "channel_area", "dt", "steps", "base_level",
                                          "boundaries", "talus", "droplets", "seed")  # fmt: skip

    def __post_init__(self):
        for name, (b, unit) in BOUNDS.items():
            if name == "uplift" and not np.isscalar(self.uplift):
                continue
            if name in _INTEGERS:
                value: Any = check_int(name, getattr(self, name), minimum=int(b.lo), maximum=int(b.hi))
            else:
                value = check_number(
                    name, getattr(self, name), b.lo, b.hi, lo_open=b.lo_open, hi_open=b.hi_open, unit=f" ({unit})"
                )
            object.__setattr__(self, name, value)
        if not np.isscalar(self.uplift):
            b, unit = BOUNDS["uplift"]
            uplift = check_array("uplift", self.uplift, lo=b.lo)
            if uplift.ndim != 2:
                raise AnisoterrainError(f"uplift must be a number or a 2-D raster (m/yr), got shape {uplift.shape}")
            if uplift.size and uplift.max() > b.hi:
                raise AnisoterrainError(
                    f"uplift must be in [{b.lo:g}, {b.hi:g}] ({unit}) everywhere, got a maximum of {uplift.max():g}"
                )
            uplift = np.ascontiguousarray(uplift, dtype=np.float64)
            uplift.setflags(write=False)
            object.__setattr__(self, "uplift", uplift)
        object.__setattr__(self, "boundaries", _check_boundaries(self.boundaries))
        check_choice("base_level", self.base_level, BASE_LEVELS)

    @property
    def duration(self) -> float:
        """The span of the run, years."""
        return self.dt * self.steps

    def replace(self, **changes) -> ErosionSpec:
        """This spec with ``changes`` (each checked); ``None`` values are ignored."""
        return dataclasses.replace(self, **{k: v for k, v in changes.items() if v is not None})

    def with_concavity(self, concavity: float, reference_area: float = REFERENCE_AREA) -> ErosionSpec:
        """This spec with ``m = n * concavity`` (the steady-state slope-area concavity is m / n) and
        ``k`` rescaled so that the incision rate ``K A^m S^n`` at a drainage area of
        ``reference_area`` m^2 is unchanged: ``K' = K * reference_area^(m - m')``."""
        b = BOUNDS["m"][0]
        concavity = check_number("concavity", concavity, 0.0, b.hi / self.n, lo_open=True)
        m = concavity * self.n
        return self.replace(m=m, k=self.k * reference_area ** (self.m - m))

    def to_dict(self) -> dict:
        """The parameters as JSON-ready values; a raster uplift is summarised (mean, min, max)."""
        out: dict[str, Any] = {}
        for name in self.FIELDS:
            value = getattr(self, name)
            if name == "uplift" and isinstance(value, np.ndarray):
                value = {"raster": list(value.shape), "mean": float(value.mean()), "min": float(value.min()),
                         "max": float(value.max())}  # fmt: skip
            out[name] = list(value) if isinstance(value, tuple) else value
        return out

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), sort_keys=False)

    def __eq__(self, other):
        if not isinstance(other, ErosionSpec):
            return NotImplemented
        for name in self.FIELDS:
            a, b = getattr(self, name), getattr(other, name)
            if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
                if not (isinstance(a, np.ndarray) and isinstance(b, np.ndarray) and np.array_equal(a, b)):
                    return False
            elif a != b:
                return False
        return True

    __hash__ = None  # type: ignore[assignment]


def _check_boundaries(boundaries):
    if isinstance(boundaries, str):
        sides: tuple = (check_choice("boundaries", boundaries, BOUNDARIES),) * 4
        value: Any = boundaries
    else:
        try:
            sides = tuple(boundaries)
        except TypeError:
            raise AnisoterrainError(
                f"boundaries must be one of {BOUNDARIES} or a (north, east, south, west) tuple of them, "
                f"got {boundaries!r}"
            ) from None
        if len(sides) != 4:
            raise AnisoterrainError(f"boundaries must have 4 sides (north, east, south, west), got {boundaries!r}")
        sides = tuple(check_choice("boundaries", s, BOUNDARIES) for s in sides)
        value = sides
    if "fixed" not in sides:
        raise AnisoterrainError(
            f"boundaries must have at least one fixed side (the base level the rivers reach), got {boundaries!r}"
        )
    return value


#: The presets, declared as data: each a description and the parameters it sets (the others keep
#: :class:`ErosionSpec`'s defaults). Their metrics on FBS, CFBS and band terrains are measured by
#: examples/erosion_presets.py and tabulated in docs/erosion.md.
PRESETS: dict[str, dict[str, Any]] = {
    "mountain-range": {
        "description": "a steep range growing toward steady state between rock uplift and incision; sharp ridges",
        "params": {"k": 5e-5, "uplift": 1e-3, "kd": 5e-3, "dt": 2e5, "steps": 30, "base_level": "edges"},
    },
    "rolling-hills": {
        "description": "low hills draining to one base level: slow uplift, fast incision, creep-rounded hilltops",
        "params": {"k": 1e-4, "uplift": 8e-4, "kd": 1e-2, "dt": 2e5, "steps": 30, "base_level": "lowest"},
    },
    "dissected-plateau": {
        "description": "an uplifted surface cut by steep valleys working back from one base level; broad uplands",
        "params": {"k": 1e-4, "uplift": 1.6e-3, "kd": 1e-2, "dt": 2e5, "steps": 30, "base_level": "lowest"},
    },
    "game-world": {
        "description": "quick: the mountain range in 15 long steps, finished by talus slides (45 deg) and 30000 "
        "droplets (about one per 9 nodes of a 513 x 513 map: give more with droplets= for a larger one)",
        "params": {
            "k": 5e-5,
            "uplift": 1e-3,
            "kd": 5e-3,
            "dt": 4e5,
            "steps": 15,
            "base_level": "edges",
            "talus": 1.0,
            "droplets": 30_000,
        },
    },
}


def preset(name: str, **changes) -> ErosionSpec:
    """The :class:`ErosionSpec` of the preset ``name`` (:data:`PRESETS`), with ``changes``
    (``None`` values ignored)."""
    check_choice("preset", name, PRESETS)
    return ErosionSpec(**PRESETS[name]["params"]).replace(**changes)


def erode(dem, spec=None, *, progress=False, threads=None, dtype=None):
    """Erode a DEM: ``spec.steps`` steps of routing, accumulation, stream power and diffusion.

    Parameters
    ----------
    dem : Grid, ndarray, xarray.DataArray or path
        Read once by :func:`anisoterrain.grid.as_grid`; its pixel size must be in meters, and it
        must have no nodata.
    spec : ErosionSpec, str or mapping, optional
        The parameters, a preset's name (:data:`PRESETS`) or a mapping of parameters; by default
        ``ErosionSpec()``.
    progress : bool
        A progress bar on stderr (steps done, time left), shown only on a terminal.
    threads : int, optional
        Worker threads of the core (all cores by default); never changes the result.
    dtype : {"float32", "float64"}, optional
        Sample type of the result; by default the DEM's.

    Returns
    -------
    xarray.DataArray
        The eroded heights on the DEM's grid (dims, coordinates, CRS, attributes), with the
        attributes ``erosion`` (the spec as JSON), ``erosion_preset`` (when a preset was named)
        and ``erosion_years``.

    Examples
    --------
    >>> import anisoterrain as at
    >>> dem = at.generate(at.FBS(0.5), 33, seed=1, pixel_size=30.0, median_slope=15.0)
    >>> out = erode(dem, "game-world")
    >>> out.shape, out.attrs["erosion_preset"], str(out.dtype)
    ((33, 33), 'game-world', 'float32')
    """
    spec, preset_name = _resolve_spec(spec)
    grid = dem if isinstance(dem, Grid) else as_grid(dem)
    if grid.units != "m":
        raise AnisoterrainError("erode needs a pixel size in meters: give pixel_size= for a bare array")
    if grid.missing.any():
        raise AnisoterrainError(
            f"erode needs a DEM without nodata, got {int(grid.missing.sum())} missing heights: fill them first"
        )
    if min(grid.shape) < 3:
        raise AnisoterrainError(f"erode needs a DEM of at least 3 x 3 nodes, got {grid.shape[0]} x {grid.shape[1]}")
    check_memory(grid.shape[0] * grid.shape[1] * BYTES_PER_NODE, f"eroding a {grid.shape[0]} x {grid.shape[1]} DEM")
    uplift = spec.uplift
    if isinstance(uplift, np.ndarray) and uplift.shape != grid.shape:
        raise AnisoterrainError(f"uplift must have the DEM's shape {grid.shape}, got shape {uplift.shape}")
    out_dtype = np.dtype(
        grid.heights.dtype if dtype is None else check_choice("dtype", str(dtype), ("float32", "float64"))
    )

    heights = np.array(grid.heights, dtype=np.float64, order="C")
    dx, dy = grid.pixel_size
    boundaries = spec.boundaries
    if spec.base_level == "lowest":
        edge = _fixed_edges(heights.shape, boundaries)
        heights[edge] = heights[edge].min()
    for index in _steps(spec.steps, progress):
        if index == spec.steps - 1:  # the last fluvial step re-grades the channels the finishing passes filled
            _finish(heights, (dx, dy), spec, threads)
        heights = step(heights, (dx, dy), spec, uplift=uplift, threads=threads)
    heights = _core.flow_route(heights, dx, dy, boundaries, fill="epsilon", threads=threads)[0]

    attrs = {
        "erosion": spec.to_json(),
        "erosion_years": float(spec.duration),
        **({"erosion_preset": preset_name} if preset_name else {}),
    }
    template = grid.to_dataarray()
    result = template.copy(data=heights.astype(out_dtype))
    result.attrs.update(attrs)
    return result


def step(heights, pixel_size, spec, *, uplift=None, threads=None):
    """One step of :func:`erode` on float64 heights (C order, no nodata): routing with epsilon
    filling, accumulation, uplift and stream power, diffusion off the channels. Returns the new
    heights (the routing's filled copy, eroded in place); ``uplift`` overrides ``spec.uplift``."""
    dx, dy = pixel_size
    uplift = spec.uplift if uplift is None else uplift
    heights, receivers, distance, stack = _core.flow_route(heights, dx, dy, spec.boundaries, fill="epsilon",
                                                           threads=threads)  # fmt: skip
    area = _core.flow_accumulate(receivers, stack, heights.shape, dx, dy)
    _core.stream_power(heights, receivers, distance, stack, area, spec.k, spec.m, spec.n, spec.dt,
                       uplift=uplift, threads=threads)  # fmt: skip
    if spec.kd > 0.0:
        kd = np.where(_near_channels(area >= spec.channel_area), 0.0, spec.kd)
        _diffuse(heights, dx, dy, kd, spec.dt, spec.boundaries, threads)
    return heights


def _finish(heights, pixel_size, spec, threads):
    """The finishing passes, in place: thermal erosion down to the talus slope, then the droplets."""
    dx, dy = pixel_size
    if spec.talus > 0.0:
        _core.thermal_erode(heights, dx, dy, spec.talus, THERMAL_ITERATIONS, threads=threads)
    if spec.droplets:
        _core.droplet_erode(heights, dx, dy, spec.seed, spec.droplets, threads=threads)


def _resolve_spec(spec) -> tuple[ErosionSpec, str | None]:
    if spec is None:
        return ErosionSpec(), None
    if isinstance(spec, ErosionSpec):
        return spec, None
    if isinstance(spec, str):
        return preset(spec), spec
    if isinstance(spec, Mapping):
        unknown = sorted(set(spec) - set(ErosionSpec.FIELDS))
        if unknown:
            raise AnisoterrainError(f"spec must name parameters among {ErosionSpec.FIELDS}, got {unknown}")
        return ErosionSpec(**spec), None
    raise AnisoterrainError(f"spec must be an ErosionSpec, a preset's name or a mapping, got {spec!r}")


def _steps(count, progress):
    """range(count), with a tqdm bar on stderr (only on a terminal) when ``progress``."""
    if not progress:
        return range(count)
    from .._shared.progress import progress_bar

    return progress_bar(count, desc="erode", unit="step", iterable=range(count))


def _fixed_edges(shape, boundaries):
    """The nodes of the fixed sides (north = row 0, as the routing numbers them)."""
    north, east, south, west = _sides(boundaries)
    edge = np.zeros(shape, dtype=bool)
    edge[0, :] |= north == "fixed"
    edge[-1, :] |= south == "fixed"
    edge[:, 0] |= west == "fixed"
    edge[:, -1] |= east == "fixed"
    return edge


def _near_channels(channels):
    """The channel mask grown by one node in the 8 directions (whole-array shifts, no node loop)."""
    grown = channels.copy()
    grown[1:] |= channels[:-1]
    grown[:-1] |= channels[1:]
    rows = grown.copy()
    grown[:, 1:] |= rows[:, :-1]
    grown[:, :-1] |= rows[:, 1:]
    return grown


def _sides(boundaries):
    return (boundaries,) * 4 if isinstance(boundaries, str) else tuple(boundaries)


def _diffuse(heights, dx, dy, kd, dt, boundaries, threads):
    """One ADI diffusion step in place. The core's scheme holds its border rows and columns; a fixed
    side is such a border. A closed or periodic side gets a ghost row (column) outside it, at the
    step's start values of the side itself (closed: no gradient across it) or of the opposite side
    (periodic), so its nodes diffuse too."""
    north, east, south, west = _sides(boundaries)
    if (north, east, south, west) == ("fixed",) * 4:
        _core.diffusion_adi(heights, dx, dy, kd, dt, threads=threads)
        return
    top = heights[-1] if north == "periodic" else heights[0]
    bottom = heights[0] if south == "periodic" else heights[-1]
    padded = np.vstack([top[None], heights, bottom[None]])
    left = padded[:, -1] if west == "periodic" else padded[:, 0]
    right = padded[:, 0] if east == "periodic" else padded[:, -1]
    padded = np.ascontiguousarray(np.column_stack([left, padded, right]))
    if isinstance(kd, np.ndarray):
        kd = np.ascontiguousarray(np.pad(kd, 1, mode="edge"))
    _core.diffusion_adi(padded, dx, dy, kd, dt, threads=threads)
    inner = padded[1:-1, 1:-1]
    keep = _fixed_edges(heights.shape, boundaries)
    heights[~keep] = inner[~keep]
