"""Type stubs of the Rust extension ``anisoterrain._core`` (see src/*.rs for the bindings).

Windows are ``(row0, col0, rows, cols)`` in units of the lattice's spacing; coordinates may be
negative. Every function releases the GIL while it computes and raises ValueError for bad input.
"""

from typing import Literal

import numpy as np
import numpy.typing as npt

Window = tuple[int, int, int, int]
Dtype = Literal["float32", "float64"]

def mpd2d(
    net: Literal["triangle", "quad", "diamond-square"],
    seed: int,
    world_scale: int,
    coarse_sd: float,
    level_sd: npt.NDArray[np.float64],
    window: Window,
    dtype: Dtype = "float32",
    threads: int | None = None,
) -> npt.NDArray[np.floating]:
    """2D random midpoint displacement of ``window``; ``level_sd`` is (log2(world_scale), 3):
    deviations of (horizontal edge, vertical edge, centre) nodes, coarse to fine."""

def mpd1d(
    seed: int,
    world_scale: int,
    coarse_sd: float,
    level_sd: npt.NDArray[np.float64],
    mix: tuple[float, float],
    start: int,
    count: int,
    threads: int | None = None,
) -> npt.NDArray[np.float64]:
    """1D MPD at lattice nodes ``start .. start + count``; draws are ``mix[0] n0 + mix[1] n1``."""

def cfbs_spans(p: float, azimuth: float, delta: float, window: Window) -> tuple[tuple[int, int], tuple[int, int]]:
    """((u_start, u_count), (w_start, w_count)): the 1D lattice nodes that ``window`` of a CFBS with weight ``p``,
    model azimuth ``azimuth`` (degrees) and 1D lattice spacing ``delta`` (pixels) reads."""

def cfbs_compose(
    p: float,
    azimuth: float,
    delta: float,
    bx_start: int,
    bx: npt.NDArray[np.float64],
    by_start: int,
    by: npt.NDArray[np.float64],
    window: Window,
    dtype: Dtype = "float32",
    threads: int | None = None,
) -> npt.NDArray[np.floating]:
    """p Bx(u) + (1 - p) By(w) over ``window``, interpolating the processes linearly; ``bx`` holds Bx at nodes
    ``bx_start, bx_start + 1, ...`` (likewise ``by``) and must cover the spans ``cfbs_spans`` gives."""

def philox_block(seed: int, counter: list[int] | tuple[int, int, int, int]) -> list[int]:
    """Philox4x64-10 of ``counter`` under the key (seed, "anisoter")."""

def normals(seed: int, process: int, window: Window, count: int) -> npt.NDArray[np.float64]:
    """(rows, cols, count) standard normals: the first ``count`` (1 to 65536) of each node's stream."""

def power(base: npt.NDArray[np.float64], exponent: float) -> npt.NDArray[np.float64]:
    """``base ** exponent`` element by element with the core's pure-Rust libm (the same bits on every machine);
    same shape as ``base``."""

def increment_sums(
    dem: npt.NDArray[np.floating],
    lags: npt.NDArray[np.int64] | npt.NDArray[np.float64],
    *,
    interpolate: bool = False,
    threads: int | None = None,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.uint64]]:
    """Per lag (dx, dy): the sum of |f(r + dy, c + dx) - f(r, c)| over the pairs where every
    point read is finite, and their count; int64 lattice vectors, or float64 offsets with the
    far point interpolated bilinearly when ``interpolate``."""

# Landform eroders (src/eroders.rs). Heights are float64 metres updated in place (C-contiguous,
# any shape); node i is the flat row-major index; times are in years.

def stream_power(
    heights: npt.NDArray[np.float64],
    receivers: npt.NDArray[np.uint32],
    receiver_distance: npt.NDArray[np.float64],
    stack: npt.NDArray[np.uint32],
    drainage_area: npt.NDArray[np.float64],
    k: float | npt.NDArray[np.float64],
    m: float,
    n: float,
    dt: float,
    *,
    uplift: float | npt.NDArray[np.float64] | None = None,
    tolerance: float = 1e-3,
    threads: int | None = None,
) -> int:
    """One implicit step of dh/dt = U - K A^m S^n along ``stack`` (outlets first, every node after
    its receiver; an outlet is its own receiver and is neither uplifted nor eroded). ``k`` in
    m^(1-2m)/yr, ``uplift`` in m/yr (per node or uniform; default none), ``drainage_area`` in m^2,
    ``receiver_distance`` in metres; ``tolerance`` (metres) stops the Newton iterations of n != 1.
    Returns the number of nodes whose erosion was limited to keep them above their receiver."""

def diffusion_adi(
    heights: npt.NDArray[np.float64],
    dx: float,
    dy: float,
    k: float | npt.NDArray[np.float64],
    dt: float,
    *,
    critical_slope: float | None = None,
    threads: int | None = None,
) -> None:
    """One alternating-direction implicit step of dh/dt = div(k grad h) on the 2-D ``heights``, in
    place; the border rows and columns are fixed. ``dx`` (between columns) and ``dy`` (between
    rows) in metres, ``k`` in m^2/yr (uniform or of the heights' shape), ``dt`` in years. With
    ``critical_slope`` Sc, the nonlinear flux k S / (1 - (S / Sc)^2), face diffusivities frozen at
    the step's start and capped at 100 k."""

def thermal_erode(
    heights: npt.NDArray[np.float64],
    dx: float,
    dy: float,
    talus: float,
    iterations: int,
    *,
    rate: float = 1.0,
    threads: int | None = None,
) -> float:
    """``iterations`` Jacobi iterations of thermal erosion on the 2-D ``heights``, in place: each node
    gives ``rate / 16`` (0 < rate <= 1) of its height difference above ``talus`` (tangent of the angle
    of repose) times the distance to each of its 8 neighbours. Mass is conserved (closed borders); the
    same bits for any thread count. Returns the largest remaining excess over the talus slope (m)."""

def droplet_erode(
    heights: npt.NDArray[np.float64],
    dx: float,
    dy: float,
    seed: int,
    droplets: int,
    *,
    batch: int | None = None,
    inertia: float = 0.05,
    capacity: float = 4.0,
    min_slope: float = 0.01,
    erosion: float = 0.3,
    deposition: float = 0.3,
    evaporation: float = 0.01,
    gravity: float = 4.0,
    radius: float | None = None,
    lifetime: int = 30,
    initial_water: float = 1.0,
    initial_speed: float = 1.0,
    threads: int | None = None,
) -> tuple[float, float, float, int]:
    """Particle hydraulic erosion by droplets ``0 .. droplets`` of ``seed`` on the 2-D ``heights``, in
    place; the border nodes are the base level (never changed). Steps of ``min(dx, dy)`` metres;
    ``radius`` is the erosion brush in metres (default ``3 min(dx, dy)``). The result is the droplets
    run one after another in order, the same bits for a (seed, droplets) whatever ``batch`` (how many
    run at once; default one per 32768 nodes) and the thread count. Returns the volumes (eroded,
    deposited, carried off the raster) in m^3 and the number of droplets rerun."""
