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

# Flow routing (src/landforms.rs). Nodes are flat row-major indices ``row * cols + col`` (row 0 north) held as
# uint32; a root (outlet: valid node on a fixed edge or next to nodata; pit; nodata node) is its own D8 receiver.
# The stack lists every node once, each after its receiver(s): outlets first, upstream later.

EdgeStatus = Literal["fixed", "closed", "periodic"]
# One status for all edges, or (north, east, south, west).
BoundarySpec = EdgeStatus | tuple[EdgeStatus, EdgeStatus, EdgeStatus, EdgeStatus]
FillMethod = Literal["epsilon", "flat", "breach", "none"]

def flow_route(
    dem: npt.NDArray[np.float32] | npt.NDArray[np.float64],
    dx: float,
    dy: float,
    boundaries: BoundarySpec = "fixed",
    *,
    fill: FillMethod = "epsilon",
    epsilon: float = 0.0,
    threads: int | None = None,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.uint32], npt.NDArray[np.float64], npt.NDArray[np.uint32]]:
    """Condition ``dem`` (NaN = nodata; dx along a row, dy along a column, metres) and build its D8 graph:
    (conditioned heights float64 (rows, cols), receivers uint32 (n,), distance to the receiver float64 (n,),
    stack uint32 (n,)). ``epsilon`` 0 means one unit in the last place per filled step."""

def flow_route_mfd(
    dem: npt.NDArray[np.float32] | npt.NDArray[np.float64],
    dx: float,
    dy: float,
    boundaries: BoundarySpec = "fixed",
    *,
    fill: FillMethod = "epsilon",
    epsilon: float = 0.0,
    exponent: float = 1.0,
    threads: int | None = None,
) -> tuple[
    npt.NDArray[np.float64],
    npt.NDArray[np.uint32],
    npt.NDArray[np.uint32],
    npt.NDArray[np.float64],
    npt.NDArray[np.float64],
    npt.NDArray[np.uint32],
]:
    """Condition ``dem`` and build its multiple-flow graph, flow split in proportion to slope**exponent over the
    strictly lower neighbours: (heights float64 (rows, cols), offsets uint32 (n + 1,), receivers uint32 (m,),
    fractions float64 (m,), distances float64 (m,), stack uint32 (n,)); node i's receivers are
    ``receivers[offsets[i]:offsets[i + 1]]``."""

def flow_donors(receivers: npt.NDArray[np.uint32]) -> tuple[npt.NDArray[np.uint32], npt.NDArray[np.uint32]]:
    """(offsets uint32 (n + 1,), donors uint32 (n - roots,)): node i's donors, increasing, are
    ``donors[offsets[i]:offsets[i + 1]]``."""

def flow_accumulate(
    receivers: npt.NDArray[np.uint32],
    stack: npt.NDArray[np.uint32],
    shape: tuple[int, int],
    dx: float,
    dy: float,
    weights: npt.NDArray[np.float64] | None = None,
) -> npt.NDArray[np.float64]:
    """D8 accumulation of dx * dy * weights (drainage area in m^2 without weights), float64 (rows, cols)."""

def flow_accumulate_mfd(
    offsets: npt.NDArray[np.uint32],
    receivers: npt.NDArray[np.uint32],
    fractions: npt.NDArray[np.float64],
    stack: npt.NDArray[np.uint32],
    shape: tuple[int, int],
    dx: float,
    dy: float,
    weights: npt.NDArray[np.float64] | None = None,
) -> npt.NDArray[np.float64]:
    """MFD accumulation of dx * dy * weights over a ``flow_route_mfd`` graph, float64 (rows, cols)."""

def flow_basins(
    receivers: npt.NDArray[np.uint32], stack: npt.NDArray[np.uint32], shape: tuple[int, int]
) -> npt.NDArray[np.uint32]:
    """Basin label of every node, uint32 (rows, cols): its root's rank among the roots in stack order."""

def flow_length(
    receivers: npt.NDArray[np.uint32],
    stack: npt.NDArray[np.uint32],
    distances: npt.NDArray[np.float64],
    shape: tuple[int, int],
) -> npt.NDArray[np.float64]:
    """Longest upstream flow path length along the receivers, float64 (rows, cols); 0 at nodes with no donor."""

def flow_strahler(
    receivers: npt.NDArray[np.uint32], stack: npt.NDArray[np.uint32], channels: npt.NDArray[np.bool_]
) -> npt.NDArray[np.uint8]:
    """Strahler order over the channel mask (2-D bool), uint8 (rows, cols); 0 off the channels."""

def flow_d8_codes(
    receivers: npt.NDArray[np.uint32], shape: tuple[int, int], boundaries: BoundarySpec = "fixed"
) -> npt.NDArray[np.uint8]:
    """ESRI D8 codes, uint8 (rows, cols): 1 E, 2 SE, 4 S, 8 SW, 16 W, 32 NW, 64 N, 128 NE; 0 for a root."""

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
    threads: int | None = None,
) -> None:
    """One alternating-direction implicit step of dh/dt = div(k grad h) on the 2-D ``heights``, in
    place; the border rows and columns are fixed. ``dx`` (between columns) and ``dy`` (between
    rows) in metres, ``k`` in m^2/yr (uniform or of the heights' shape), ``dt`` in years."""
