"""Type stubs of the compiled core ``anisoterrain._shared._core`` (the PyO3 bindings of ``src/``).

One section per binding file, in the order ``src/lib.rs`` registers them; each function is declared
with the signature the extension reports (``make lint`` checks this file against the built module
with stubtest). Windows are ``(row0, col0, rows, cols)`` in units of the lattice's spacing;
coordinates may be negative. Every function releases the GIL while it computes and raises
:class:`AnisoterrainError` (a ValueError) for bad input.

A new binding gets its declaration in its file's section and its name in that section's
``__all__ +=`` line (the module's ``__all__`` lists every registered name). Aliases the package
shares live in ``anisoterrain._shared.typing``; those used only here are private (``_Name``), since
stubtest reports public names the module does not have.
"""

from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from anisoterrain._shared.typing import BoundarySpec, Dtype, FillMethod, Net, Window

# float32 or float64 heights, as ``dtype`` asks.
_Heights = npt.NDArray[np.float32] | npt.NDArray[np.float64]
_Pair = tuple[float, float]
# (azimuth0, range0, azimuth_spacing, range_spacing, n_azimuth, n_range) of the slant cells.
_SlantGrid = tuple[float, float, float, float, int, int]

# Errors (src/errors.rs).
__all__ = ["AnisoterrainError"]

class AnisoterrainError(ValueError):
    """Bad input or bad data: the package's one exception type (a ValueError)."""

# Generators (src/generate.rs).
__all__ += ["all_finite", "cfbs_compose", "cfbs_spans", "mpd1d", "mpd2d"]

def all_finite(values: npt.NDArray[np.float32] | npt.NDArray[np.float64]) -> bool:
    """Whether no value of a C-contiguous float32/float64 array is NaN or infinite (one parallel pass)."""

def mpd2d(
    net: Net,
    seed: int,
    world_scale: int,
    coarse_sd: float,
    level_sd: npt.NDArray[np.float64],
    window: Window,
    dtype: Dtype = "float32",
    threads: int | None = None,
    stream: int = 1,
) -> _Heights:
    """2D random midpoint displacement of ``window``; ``level_sd`` is (log2(world_scale), 3):
    deviations of (horizontal edge, vertical edge, centre) nodes, coarse to fine; ``stream`` the stream version."""

def mpd1d(
    seed: int,
    world_scale: int,
    coarse_sd: float,
    level_sd: npt.NDArray[np.float64],
    mix: _Pair,
    start: int,
    count: int,
    threads: int | None = None,
    stream: int = 1,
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
) -> _Heights:
    """p Bx(u) + (1 - p) By(w) over ``window``, interpolating the processes linearly; ``bx`` holds Bx at nodes
    ``bx_start, bx_start + 1, ...`` (likewise ``by``) and must cover the spans ``cfbs_spans`` gives."""

# Random numbers and powers (src/random.rs).
__all__ += ["normals", "philox4x32_block", "philox_block", "power"]

def philox_block(seed: int, counter: Sequence[int]) -> list[int]:
    """Philox4x64-10 of the four words ``counter`` under the key (seed, "anisoter")."""

def philox4x32_block(seed: int, counter: Sequence[int]) -> list[int]:
    """Philox4x32-10 of the four 32-bit words ``counter`` under stream 2's key of ``seed``."""

def normals(seed: int, process: int, window: Window, count: int, stream: int = 1) -> npt.NDArray[np.float64]:
    """(rows, cols, count) standard normals: the first ``count`` (1 to 65536) of each node's stream (version
    ``stream``, 1 or 2)."""

def power(base: npt.NDArray[np.float64], exponent: float) -> npt.NDArray[np.float64]:
    """``base ** exponent`` element by element with the core's pure-Rust libm (the same bits on every machine);
    same shape as ``base``."""

# Directional increments (src/estimate.rs).
__all__ += ["block_increment_sums", "increment_sums"]

def increment_sums(
    dem: npt.NDArray[np.float32] | npt.NDArray[np.float64],
    lags: npt.NDArray[np.int64] | npt.NDArray[np.float64],
    *,
    interpolate: bool = False,
    moment: int = 1,
    threads: int | None = None,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.uint64]]:
    """Per lag (dx, dy): the sum of |f(r + dy, c + dx) - f(r, c)| ** moment (``moment`` 1 or 2)
    over the pairs where every point read is finite, and their count; int64 lattice vectors, or
    float64 offsets with the far point interpolated bilinearly when ``interpolate``."""

def block_increment_sums(
    dem: npt.NDArray[np.float32] | npt.NDArray[np.float64],
    lags: npt.NDArray[np.int64] | npt.NDArray[np.float64],
    block: int,
    *,
    interpolate: bool = False,
    moment: int = 1,
    threads: int | None = None,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.uint64]]:
    """The sums and counts of ``increment_sums`` split by the ``block`` x ``block`` block of each
    pair's base point: two arrays of shape (blocks down, blocks across, n lags)."""

# K-band fields (src/bands.rs). A band direction is a lattice vector (p, q).
__all__ += ["bands_compose", "bands_compose_into", "bands_mpd1d", "bands_spans"]

def bands_spans(dirs: Sequence[tuple[int, int]], window: Window) -> list[tuple[int, int]]:
    """(start, count) of the coarse nodes each band direction reads for ``window``."""

def bands_mpd1d(
    seed: int,
    bands: Sequence[int],
    world_scale: int,
    coarse_sd: Sequence[float],
    level_sd: npt.NDArray[np.float64],
    spans: Sequence[tuple[int, int]],
    threads: int | None = None,
    stream: int = 1,
) -> list[npt.NDArray[np.float64]]:
    """The 1D MPD processes of ``bands`` at their coarse ``spans`` (start, count), drawn in
    parallel over the bands; ``level_sd`` holds one row of level deviations per band."""

def bands_compose(
    dirs: Sequence[tuple[int, int]],
    starts: Sequence[int],
    values: Sequence[npt.NDArray[np.float64]],
    window: Window,
    dtype: Dtype = "float32",
    threads: int | None = None,
) -> _Heights:
    """The sum of the bands over ``window``: band k along ``dirs[k]``, coarse node values ``values[k]`` from node
    ``starts[k]``."""

def bands_compose_into(
    out: _Heights,
    dirs: Sequence[tuple[int, int]],
    starts: Sequence[int],
    values: Sequence[npt.NDArray[np.float64]],
    window: Window,
    threads: int | None = None,
) -> None:
    """Adds the bands to ``out`` (C-contiguous, the window's shape) in place, each pixel rounded once."""

# Flow routing (src/landforms.rs). Nodes are flat row-major indices ``row * cols + col`` (row 0 north) held as
# uint32; a root (outlet: valid node on a fixed edge or next to nodata; pit; nodata node) is its own D8 receiver.
# The stack lists every node once, each after its receiver(s): outlets first, upstream later.
__all__ += [
    "flow_accumulate",
    "flow_accumulate_mfd",
    "flow_basins",
    "flow_d8_codes",
    "flow_donors",
    "flow_length",
    "flow_route",
    "flow_route_mfd",
    "flow_strahler",
]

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
__all__ += ["diffusion_adi", "droplet_erode", "stream_power", "thermal_erode"]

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

# SAR (src/sar.rs). Every array is C-contiguous; a pair is (azimuth, ground or slant range) or (x, y).
__all__ += [
    "sar_accumulate",
    "sar_column_masks",
    "sar_flat_ranges",
    "sar_image_cells",
    "sar_image_extents",
    "sar_image_layers",
    "sar_image_masks",
    "sar_image_sample",
    "sar_invert_heights",
    "sar_node_geometry",
    "sar_oblique_masks",
    "sar_orbit_geometry",
    "sar_orbit_states",
    "sar_sample_cells",
    "sar_sample_radar",
    "sar_speckle_factors",
    "sar_splat",
    "sar_zero_doppler",
]

def sar_node_geometry(
    heights: npt.NDArray[np.float64],
    dy: float,
    dx: float,
    offset: _Pair,
    altitude: float,
    look: _Pair,
    flight: _Pair,
    centre: _Pair,
    nadir_distance: float,
    threads: int | None = None,
) -> tuple[
    npt.NDArray[np.float64],
    npt.NDArray[np.float64],
    npt.NDArray[np.float64],
    npt.NDArray[np.float64],
    npt.NDArray[np.float64],
    npt.NDArray[np.float64],
    npt.NDArray[np.float64],
    npt.NDArray[np.float64],
    npt.NDArray[np.float64],
    npt.NDArray[np.bool_],
]:
    """(azimuth, ground_range, slant_range, look_angle, cos_local, local_incidence, foreshortening, norm, projected,
    valid) of every node, arrays of the grid's shape; ``offset`` is the scene index (row, col) of node (0, 0)."""

def sar_column_masks(
    look: npt.NDArray[np.float64],
    slant: npt.NDArray[np.float64],
    reverse: bool,
    threads: int | None = None,
) -> npt.NDArray[np.uint8]:
    """Layover (1) and shadow (2) mask, range lines along the columns, near range at row 0 (the last row when
    ``reverse``); ``look`` increases with the look angle, NaN where missing."""

def sar_oblique_masks(
    heights: npt.NDArray[np.float64],
    altitude: float,
    lines: tuple[float, float, float, float, int, int],
    origin: _Pair,
    inverse: tuple[_Pair, _Pair],
    azimuth: npt.NDArray[np.float64],
    ground: npt.NDArray[np.float64],
    threads: int | None = None,
) -> npt.NDArray[np.uint8]:
    """Masks for an oblique look from range lines ``lines`` = (s0, g0, step_s, step_g, n_s, n_g) resampled on
    ``heights``; every node takes the mask of the sample nearest to its (azimuth, ground)."""

def sar_accumulate(
    corner_azimuth: npt.NDArray[np.float64],
    corner_range: npt.NDArray[np.float64],
    valid: npt.NDArray[np.bool_],
    values: Sequence[npt.NDArray[np.float64]],
    grid: _SlantGrid,
    lines: bool = False,
    threads: int | None = None,
) -> npt.NDArray[np.float64]:
    """Facet sums into the slant cells, (n_azimuth, len(values), n_range); corners (rows + 1, cols + 1), ``valid``
    and ``values`` (rows, cols). With ``lines`` each row's facets share their azimuth footprint."""

def sar_sample_cells(
    azimuth: npt.NDArray[np.float64],
    slant: npt.NDArray[np.float64],
    valid: npt.NDArray[np.bool_],
    grid: _SlantGrid,
    cells: npt.NDArray[np.float64],
    threads: int | None = None,
) -> npt.NDArray[np.float64]:
    """Bilinear samples of ``cells`` (n_azimuth, n_range; NaN where empty) at every node's (azimuth, slant range),
    renormalized over the filled cells; NaN where none or not valid."""

# (border, (dx, dy), altitude, look, flight, centre, nadir_distance) of the fused passes
_Scene = tuple[int, _Pair, float, _Pair, _Pair, _Pair, float]
_Lines = tuple[float, float, float, float, int, int]

def sar_image_extents(
    heights: _Heights, scene: _Scene, threads: int | None = None
) -> tuple[float, float, float, float, float, float]:
    """(azimuth min, azimuth max, ground min, ground max, slant min, slant max) over the valid nodes of the DEM
    ``heights`` (float32 or float64, ``scene[0]`` border nodes already added) placed by ``scene``."""

def sar_image_masks(
    heights: _Heights,
    scene: _Scene,
    axis: tuple[bool, bool] | None = None,
    oblique: tuple[_Lines, _Pair, tuple[_Pair, _Pair]] | None = None,
    threads: int | None = None,
) -> npt.NDArray[np.uint8]:
    """Layover (1) and shadow (2) of every DEM node: range lines along an axis (``axis`` = (along_y, reverse)) or
    resampled (``oblique`` = (lines, origin, inverse) as ``sar_oblique_masks`` takes them)."""

def sar_image_cells(
    heights: _Heights,
    scene: _Scene,
    mask: npt.NDArray[np.uint8],
    border: int,
    law: tuple[str, float, float],
    grid: _SlantGrid,
    strength: npt.NDArray[np.float64] | None,
    radiometry: tuple[str, float],
    threads: int | None = None,
) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.float32]]:
    """The facets (``border`` beyond every edge) summed into the slant cells: the (image, illuminated area) cells,
    float32, the image in ``radiometry`` = (name, altitude above the reference plane). ``law`` is ("muhleman", 0, 0)
    or ("cosine", k, n)."""

def sar_image_sample(
    heights: _Heights,
    scene: _Scene,
    grid: _SlantGrid,
    cells: npt.NDArray[np.float32],
    out: npt.NDArray[np.float32],
    speckle: tuple[int, int, int, tuple[int, int]] | None = None,
    db_out: npt.NDArray[np.float32] | None = None,
    threads: int | None = None,
) -> None:
    """``cells`` sampled at every DEM node into ``out`` (float32, the DEM's shape), times the speckle (seed,
    process, looks, (row0, col0)) when given; 10 log10 of the result into ``db_out`` when given."""

def sar_image_layers(
    heights: _Heights, scene: _Scene, threads: int | None = None
) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.float32], npt.NDArray[np.float32]]:
    """(local incidence in degrees, slant range, foreshortening) of every DEM node, float32, NaN where not valid."""

def sar_orbit_states(
    times: npt.NDArray[np.float64],
    positions: npt.NDArray[np.float64],
    velocities: npt.NDArray[np.float64],
    at: npt.NDArray[np.float64],
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Hermite-interpolated (position, velocity, acceleration), (len(at), 3) each, of the state vectors ``times``
    (n,), ``positions`` and ``velocities`` (n, 3), ECEF."""

def sar_orbit_geometry(
    lon: npt.NDArray[np.float64],
    lat: npt.NDArray[np.float64],
    h: npt.NDArray[np.float64],
    times: npt.NDArray[np.float64],
    positions: npt.NDArray[np.float64],
    velocities: npt.NDArray[np.float64],
    ellipsoid: tuple[float, float],
    guess: float,
    masks: bool = True,
    threads: int | None = None,
) -> tuple[
    npt.NDArray[np.float64],
    npt.NDArray[np.float64],
    npt.NDArray[np.float64],
    npt.NDArray[np.float64],
    npt.NDArray[np.float64],
    npt.NDArray[np.float64],
    npt.NDArray[np.uint8],
]:
    """(azimuth_time, slant_range, incidence, local_incidence, gamma_area, area, mask) of the nodes at geodetic
    ``lon``, ``lat`` (degrees) and ellipsoidal ``h`` (m) seen from the orbit; angles in radians; ``ellipsoid`` =
    (a, f); Newton starts from ``guess`` (s); ``masks`` False leaves the mask 0."""

def sar_splat(
    values: npt.NDArray[np.float64],
    line: npt.NDArray[np.float64],
    sample: npt.NDArray[np.float64],
    lines: int,
    samples: int,
) -> npt.NDArray[np.float64]:
    """Sums of ``values`` spread bilinearly onto a (lines, samples) grid at fractional indices (line, sample)."""

def sar_sample_radar(
    image: npt.NDArray[np.float64],
    line: npt.NDArray[np.float64],
    sample: npt.NDArray[np.float64],
    threads: int | None = None,
) -> npt.NDArray[np.float64]:
    """Bilinear samples of ``image`` (lines, samples) at fractional indices; NaN outside."""

def sar_zero_doppler(
    points: npt.NDArray[np.float64],
    times: npt.NDArray[np.float64],
    positions: npt.NDArray[np.float64],
    velocities: npt.NDArray[np.float64],
    guess: float,
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """(zero-Doppler times (n,), slant ranges (n,), sensor positions (n, 3)) of ECEF ``points`` (n, 3)."""

_OrbitArrays = tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64]]

def sar_flat_ranges(
    t: npt.NDArray[np.float64],
    r: npt.NDArray[np.float64],
    points: npt.NDArray[np.float64],
    first: _OrbitArrays,
    second: _OrbitArrays,
    ellipsoid: tuple[float, float],
    guess: float,
) -> npt.NDArray[np.float64]:
    """Slant range from ``second`` of each pixel's ellipsoid point (the height-0 point of its range-Doppler circle
    on ``first``): pixels at times ``t`` and ranges ``r`` (n,), set by the ECEF ``points`` (n, 3)."""

def sar_invert_heights(
    t: npt.NDArray[np.float64],
    r: npt.NDArray[np.float64],
    points: npt.NDArray[np.float64],
    phase: npt.NDArray[np.float64],
    k_wave: float,
    first: _OrbitArrays,
    second: _OrbitArrays,
    ellipsoid: tuple[float, float],
    guess: float,
    steps: int,
) -> npt.NDArray[np.float64]:
    """Ellipsoidal heights of the points of each pixel's range-Doppler circle whose phase ``k_wave (R2 - R1)`` is
    ``phase``, by ``steps`` Newton steps from the pixel's ellipsoid point."""

def sar_speckle_factors(
    seed: int, process: int, window: Window, looks: int, threads: int | None = None
) -> npt.NDArray[np.float64]:
    """Gamma(L, 1/L) speckle factors of ``window``: per node the mean square of its first 2L normals of ``process``."""
