"""The eroders of the Rust core against fastscapelib 0.3 and against closed forms.

Parity: fastscapelib's ``FlowGraph`` routes a seeded random DEM on a ``RasterGrid`` with
fixed-value borders; its receivers, receiver distances, depth-first stack and accumulated
drainage area are handed to our stream-power kernel, and the result is compared with
``SPLEroder.erode`` on the same routes. The two compute the same closed form (n = 1) or the same
Newton iterates (n = 2) with the same lake and base-level rules, so they differ only by the
rounding of ``pow`` (our pure-Rust libm against the C library's, each within one unit in the last
place): relative differences of order 1e-15. The 1e-9 tolerance leaves six orders of magnitude.

Analytic checks: the steady-state slope S = (U / K)^(1/n) A^(-m/n) on a fixed drainage tree, and
monotone heights along the receivers after a step.
"""

from __future__ import annotations

import math

import fastscapelib as fs
import numpy as np
import pytest

from anisoterrain._shared import _core

SHAPE = (61, 47)
SPACING = (30.0, 20.0)  # (dy, dx): metres between rows, between columns


def random_dem(seed: int, shape=SHAPE, spacing=SPACING) -> np.ndarray:
    """A seeded rough DEM (metres) tilted towards the first row, well above zero."""
    rng = np.random.default_rng(seed)
    rows = np.arange(shape[0])[:, None] * spacing[0]
    return 100.0 + 0.02 * rows + 20.0 * rng.random(shape)


# fastscapelib's FlowGraph and eroders keep a bare reference to their grid: every grid made here
# stays alive for the whole session, or a collected grid would leave the graph reading freed memory.
_GRIDS: list = []


def raster_grid(shape, spacing=SPACING):
    """A fastscapelib RasterGrid with fixed-value borders, kept alive (see _GRIDS)."""
    grid = fs.RasterGrid(list(shape), list(spacing), fs.NodeStatus.FIXED_VALUE)
    _GRIDS.append(grid)
    return grid


def routed(dem: np.ndarray, resolver, spacing=SPACING):
    """fastscapelib's graph routed on ``dem`` (fixed-value borders), and the depression-filled
    DEM its sink resolver routed over (both resolvers fill)."""
    graph = fs.FlowGraph(raster_grid(dem.shape, spacing), [fs.SingleFlowRouter(), resolver])
    elevation = np.array(graph.update_routes(dem), dtype=np.float64)
    return graph, elevation


def plain_routes(graph):
    """(receivers uint32, receiver_distance float64, stack uint32, drainage_area float64):
    fastscapelib's single-flow graph as the plain arrays our kernel takes."""
    impl = graph.impl()
    assert impl.single_flow
    receivers = np.ascontiguousarray(impl.receivers[:, 0], dtype=np.uint32)
    distance = np.ascontiguousarray(impl.receivers_distance[:, 0], dtype=np.float64)
    stack = np.ascontiguousarray(impl.dfs_indices, dtype=np.uint32)
    area = np.ascontiguousarray(graph.accumulate(1.0), dtype=np.float64)
    return receivers, distance, stack, area


RESOLVERS = {"mst": fs.MSTSinkResolver, "pflood": fs.PFloodSinkResolver}


@pytest.mark.parametrize("resolver", sorted(RESOLVERS))
@pytest.mark.parametrize("surface", ["filled", "original"])
@pytest.mark.parametrize(
    ("n", "tolerance"),
    [(1.0, 1e-3), (2.0, 1e-3), (2.0, 1e-10)],
)
@pytest.mark.parametrize("per_node_k", [False, True])
def test_stream_power_matches_fastscapelib(resolver, surface, n, tolerance, per_node_k):
    """The routes of the filled DEM applied to the filled DEM (flats only), and to the original
    one, as fastscapelib's own examples do: there the depressions are lakes (not eroded) and
    their spill routes run uphill (not eroded either)."""
    dem = random_dem(7)
    graph, filled = routed(dem, RESOLVERS[resolver]())
    elevation = filled if surface == "filled" else dem
    receivers, distance, stack, area = plain_routes(graph)
    m, dt = 0.45, 2.0e3
    k_scalar = 4.0e-4 if n == 1.0 else 1.0e-2
    rng = np.random.default_rng(11)
    k = k_scalar * (0.5 + rng.random(dem.shape)) if per_node_k else k_scalar

    spl = fs.SPLEroder(graph, k, m, n, tolerance)
    expected = elevation - spl.erode(elevation, area, dt)

    ours = elevation.copy()
    limited = _core.stream_power(ours, receivers, distance, stack, area, k, m, n, dt, tolerance=tolerance)

    eroded = elevation - expected
    assert (eroded > 1e-3).sum() > dem.size // 4, "the step erodes a good part of the grid"
    np.testing.assert_allclose(ours, expected, rtol=1e-9, atol=0.0)
    # The nodes whose erosion was limited are decided by last-bit ties on the flats the filling
    # leaves (fastscapelib reads a receiver's new height as h - (h - h'), we read h' itself), so
    # the two counts may differ by a few; both limit such nodes to their receiver's height.
    assert 0 <= limited <= dem.size // 50 and spl.n_corr <= dem.size // 50


@pytest.mark.parametrize("n", [1.0, 2.0])
def test_stream_power_with_uplift_matches_fastscapelib_after_uplift(n):
    """Our uplift is added before the implicit solve at every node but the outlets; fastscapelib
    takes the uplifted DEM. The outlets of a fixed-value raster are its borders."""
    dem = random_dem(3)
    u, dt, m = 2.0e-3, 5.0e3, 0.5
    interior = np.zeros(dem.shape, dtype=bool)
    interior[1:-1, 1:-1] = True
    uplifted = dem + np.where(interior, u * dt, 0.0)
    graph, _ = routed(uplifted, fs.MSTSinkResolver())
    elevation = uplifted
    receivers, distance, stack, area = plain_routes(graph)
    assert np.array_equal(receivers == np.arange(dem.size), ~interior.ravel())

    k = 3.0e-4 if n == 1.0 else 5.0e-3
    expected = elevation - fs.SPLEroder(graph, k, m, n, 1e-9).erode(elevation, area, dt)
    ours = dem.copy()
    _core.stream_power(ours, receivers, distance, stack, area, k, m, n, dt, uplift=u, tolerance=1e-9)
    np.testing.assert_allclose(ours, expected, rtol=1e-9, atol=0.0)

    per_node = dem.copy()
    uplift = np.full(dem.shape, u)
    _core.stream_power(per_node, receivers, distance, stack, area, k, m, n, dt, uplift=uplift, tolerance=1e-9)
    assert np.array_equal(per_node, ours)


@pytest.mark.parametrize(("n", "tolerance"), [(1.0, 1e-3), (2.0, 1e-11), (0.7, 1e-11)])
def test_stream_power_reaches_the_analytic_steady_state(n, tolerance):
    """On a fixed drainage tree with uniform uplift U, the step's fixed point is
    h_i - h_r = d (U / (K A^m))^(1/n) exactly (backward Euler's steady state is the continuous
    one): every reach's slope must converge to (U / K)^(1/n) A^(-m/n)."""
    dem = random_dem(5, shape=(31, 37))
    graph, _ = routed(dem, fs.MSTSinkResolver())
    receivers, distance, stack, area = plain_routes(graph)
    k, m, u, dt = 1.0e-4, 0.5, 1.0e-3, 1.0e5
    heights = dem.copy()
    for _ in range(1500):
        _core.stream_power(heights, receivers, distance, stack, area, k, m, n, dt, uplift=u, tolerance=tolerance)
    flat = heights.ravel()
    inner = receivers != np.arange(flat.size)
    slope = (flat[inner] - flat[receivers[inner]]) / distance[inner]
    expected = (u / k) ** (1.0 / n) * area.ravel()[inner] ** (-m / n)
    # The Newton stop leaves |g| <= tolerance, a drop error below tolerance metres on drops of
    # metres; n = 1 is the closed form.
    np.testing.assert_allclose(slope, expected, rtol=1e-9)
    assert np.array_equal(flat[~inner], dem.ravel()[~inner]), "outlets are fixed"


@pytest.mark.parametrize("n", [1.0, 2.0])
def test_rivers_never_flow_uphill_after_a_step(n):
    """Routes on the depression-filled DEM run downhill or flat; after a long step with uplift,
    the heights cast to float32 (rounding is monotone) must still be non-increasing along every
    receiver. Applied to the unfilled DEM, a node inside a depression is below its receiver by
    definition (water ponds there): such lake nodes are not eroded and are left out of the check,
    as are the spill routes that climb out of a depression."""
    dem = random_dem(21)
    # MST's filled DEM is non-increasing along its receivers (PFlood's leaves some receivers
    # one unit in the last place above their donors on its flats).
    graph, filled = routed(dem, fs.MSTSinkResolver())
    receivers, distance, stack, area = plain_routes(graph)
    flat = filled.ravel()
    assert np.all(flat >= flat[receivers]), "the filled DEM drains downhill"
    for dt in (1.0e2, 1.0e5, 1.0e9):
        heights = filled.copy()
        _core.stream_power(heights, receivers, distance, stack, area, 1e-4, 0.5, n, dt, uplift=1e-3)
        h32 = heights.astype(np.float32).ravel()
        assert np.all(h32 >= h32[receivers]), dt

    elevation = dem
    heights = elevation.copy()
    _core.stream_power(heights, receivers, distance, stack, area, 1e-4, 0.5, n, 1e5)
    flat_before, flat_after = elevation.ravel(), heights.ravel()
    downhill = flat_before >= flat_before[receivers]
    lake = flat_before <= flat_after[receivers]
    ok = downhill & ~lake
    assert ok.sum() > flat_after.size // 2 and lake.sum() > 50
    h32 = flat_after.astype(np.float32)
    assert np.all(h32[ok] >= h32[receivers[ok]])
    assert np.array_equal(flat_after[lake], flat_before[lake]), "lake nodes are not eroded"


def test_stream_power_rejects_bad_input_and_leaves_heights_alone():
    dem = random_dem(1, shape=(9, 8))
    graph, _ = routed(dem, fs.MSTSinkResolver())
    receivers, distance, stack, area = plain_routes(graph)
    heights = dem.copy()
    with pytest.raises(ValueError, match="before its receiver"):
        _core.stream_power(heights, receivers, distance, stack[::-1].copy(), area, 1e-4, 0.5, 1.0, 1.0)
    bad_area = area.copy()
    bad_area.flat[5] = -1.0
    with pytest.raises(ValueError, match="drainage_area must be finite and >= 0, got -1 at node 5"):
        _core.stream_power(heights, receivers, distance, stack, bad_area, 1e-4, 0.5, 1.0, 1.0)
    with pytest.raises(ValueError, match="k must have one value per node"):
        _core.stream_power(heights, receivers, distance, stack, area, np.ones(3), 0.5, 1.0, 1.0)
    with pytest.raises(ValueError, match="n must be finite and > 0"):
        _core.stream_power(heights, receivers, distance, stack, area, 1e-4, 0.5, 0.0, 1.0)
    with pytest.raises(TypeError):
        _core.stream_power(heights, receivers.astype(np.int64), distance, stack, area, 1e-4, 0.5, 1.0, 1.0)
    with pytest.raises(ValueError, match="C-contiguous"):
        _core.stream_power(np.asfortranarray(heights), receivers, distance, stack, area, 1e-4, 0.5, 1.0, 1.0)
    assert np.array_equal(heights, dem)


def adi_rounding_bound(k_max: float, dt: float, spacing=SPACING) -> float:
    """A bound on |ours - fastscapelib| relative to the largest height, for the same ADI scheme.

    Both evaluate the same expressions in the same order, so they agree bit for bit unless a
    compiler contracts a multiply-add into one fused operation, which changes that result by at
    most one rounding (eps = 2^-53). The Thomas recurrences of these diagonally dominant systems
    (diagonal 1 + 2a, off-diagonals -a, a = Kd dt / (2 d^2)) carry a perturbation forward with a
    factor below 1 and amplify the right-hand side's errors by at most the matrices' condition
    number, below 1 + 4a; ten roundings per node and half step, two half steps, make
    20 eps (1 + 4 a_x) (1 + 4 a_y)."""
    eps = np.finfo(np.float64).eps / 2
    dy, dx = spacing
    ax, ay = k_max * dt / (2 * dx * dx), k_max * dt / (2 * dy * dy)
    return 20 * eps * (1 + 4 * ax) * (1 + 4 * ay)


@pytest.mark.parametrize("k", [1e-2, 1.0, 50.0])
@pytest.mark.parametrize("dt", [1.0, 1e3, 1e6])
@pytest.mark.parametrize("per_node_k", [False, True])
def test_diffusion_matches_fastscapelib(k, dt, per_node_k):
    dem = random_dem(9)
    kd = k * (0.5 + np.random.default_rng(2).random(dem.shape)) if per_node_k else k
    eroder = fs.DiffusionADIEroder(raster_grid(dem.shape), kd)
    expected = dem - eroder.erode(dem, dt)
    ours = dem.copy()
    _core.diffusion_adi(ours, SPACING[1], SPACING[0], kd, dt)
    assert np.abs(ours - dem).max() > 1e-3, "the step changes the heights"
    bound = adi_rounding_bound(float(np.max(kd)), dt) * np.abs(dem).max()
    np.testing.assert_allclose(ours, expected, rtol=0.0, atol=bound)
    border = np.ones(dem.shape, dtype=bool)
    border[1:-1, 1:-1] = False
    assert np.array_equal(ours[border], dem[border]), "fixed-value borders"


@pytest.mark.parametrize(("p", "q", "dt"), [(1, 1, 10.0), (4, 3, 1e3), (9, 2, 1e6)])
def test_diffusion_sine_mode_decays_by_its_exact_factor(p, q, dt):
    """sin(p pi r / (R-1)) sin(q pi c / (C-1)) with zero borders is an eigenvector of both half
    steps, with discrete-Laplacian eigenvalues l = -4 sin^2(theta / 2) / d^2 per axis: one step
    multiplies it by g = (1 + a_x)(1 + a_y) / ((1 - a_x)(1 - a_y)), a = dt Kd l / 2."""
    rows, cols, k = 29, 37, 2.0
    dy, dx = SPACING
    r = np.arange(rows)[:, None]
    c = np.arange(cols)[None, :]
    mode = np.sin(p * np.pi * r / (rows - 1)) * np.sin(q * np.pi * c / (cols - 1))
    mode[[0, -1], :] = 0.0
    mode[:, [0, -1]] = 0.0
    heights = mode.copy()
    _core.diffusion_adi(heights, dx, dy, k, dt)
    lx = -4 / dx**2 * np.sin(q * np.pi / (2 * (cols - 1))) ** 2
    ly = -4 / dy**2 * np.sin(p * np.pi / (2 * (rows - 1))) ** 2
    ax, ay = dt * k * lx / 2, dt * k * ly / 2
    g = (1 + ax) * (1 + ay) / ((1 - ax) * (1 - ay))
    # The mode's own rounding (1e-16) amplified by the systems' condition number 1 + |a_x| + |a_y|.
    np.testing.assert_allclose(heights, g * mode, rtol=0, atol=1e-14 * (1 + abs(ax) + abs(ay)))


def test_nonlinear_diffusion_keeps_uniform_slopes_and_tends_to_linear():
    """A uniform slope carries a uniform flux (a steady state of the nonlinear equation) below,
    near and above the critical slope; with Sc far above every slope the step is the linear one."""
    dy, dx = SPACING
    rows, cols = 21, 26
    for slope in (0.1, 0.5, 0.9):
        plane = slope * dx * np.tile(np.arange(cols, dtype=np.float64), (rows, 1))
        heights = plane.copy()
        _core.diffusion_adi(heights, dx, dy, 2.0, 1e4, critical_slope=0.6)
        np.testing.assert_allclose(heights, plane, rtol=0, atol=1e-9 * plane.max())
    dem = random_dem(4, shape=(rows, cols))
    linear, nonlinear = dem.copy(), dem.copy()
    _core.diffusion_adi(linear, dx, dy, 2.0, 50.0)
    _core.diffusion_adi(nonlinear, dx, dy, 2.0, 50.0, critical_slope=1e9)
    # The same operations but for the order in which face means are formed: a few roundings.
    np.testing.assert_allclose(nonlinear, linear, rtol=0, atol=1e-12 * np.abs(dem).max())
    steep = dem.copy()
    _core.diffusion_adi(steep, dx, dy, 2.0, 50.0, critical_slope=0.4)
    assert np.abs(steep - dem).max() > np.abs(linear - dem).max(), "steep slopes move faster"


def test_diffusion_rejects_bad_input():
    heights = random_dem(2, shape=(6, 7))
    before = heights.copy()
    with pytest.raises(ValueError, match="dx must be finite and > 0"):
        _core.diffusion_adi(heights, 0.0, 1.0, 1.0, 1.0)
    with pytest.raises(ValueError, match="k must have one value per node"):
        _core.diffusion_adi(heights, 1.0, 1.0, np.ones(5), 1.0)
    with pytest.raises(ValueError, match="k must be finite and >= 0"):
        _core.diffusion_adi(heights, 1.0, 1.0, -1.0, 1.0)
    with pytest.raises(ValueError, match="C-contiguous"):
        _core.diffusion_adi(np.asfortranarray(heights), 1.0, 1.0, 1.0, 1.0)
    with pytest.raises(ValueError, match="critical_slope must be finite and > 0"):
        _core.diffusion_adi(heights, 1.0, 1.0, 1.0, 1.0, critical_slope=-0.5)
    assert np.array_equal(heights, before)


def _neighbour_excess(h: np.ndarray, dx: float, dy: float, talus: float):
    """For each of the 8 neighbour offsets (dr, dc): the excess max(h - h_neighbour - T L, 0) of
    every node over that neighbour (0 where the neighbour is off the grid)."""
    rows, cols = h.shape
    out = []
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            if dr == 0 and dc == 0:
                continue
            length = np.hypot(dx * abs(dc), dy * abs(dr))
            padded = np.full((rows + 2, cols + 2), np.inf)
            padded[1:-1, 1:-1] = h
            other = padded[1 + dr : 1 + dr + rows, 1 + dc : 1 + dc + cols]
            with np.errstate(invalid="ignore"):
                e = np.maximum(h - other - talus * length, 0.0)
            out.append((dr, dc, np.where(np.isfinite(other), e, 0.0)))
    return out


def reference_thermal_iteration(h, dx, dy, talus, rate):
    """One Jacobi iteration written from the definition: every node gives rate/16 of each excess
    to that neighbour, all from the old heights."""
    new = h.copy()
    kappa = rate / 16.0
    for dr, dc, e in _neighbour_excess(h, dx, dy, talus):
        new -= kappa * e
        # What node (r, c) gives to (r + dr, c + dc) arrives there.
        gained = np.zeros_like(h)
        rows, cols = h.shape
        dst_r = slice(max(dr, 0), rows + min(dr, 0))
        dst_c = slice(max(dc, 0), cols + min(dc, 0))
        src_r = slice(max(-dr, 0), rows + min(-dr, 0))
        src_c = slice(max(-dc, 0), cols + min(-dc, 0))
        gained[dst_r, dst_c] = kappa * e[src_r, src_c]
        new += gained
    return new


def test_thermal_matches_its_definition_and_conserves_mass():
    dy, dx = SPACING
    dem = random_dem(13, shape=(45, 52))
    talus, rate = 0.3, 0.8
    expected = dem.copy()
    for _ in range(3):
        expected = reference_thermal_iteration(expected, dx, dy, talus, rate)
    ours = dem.copy()
    _core.thermal_erode(ours, dx, dy, talus, 3, rate=rate)
    # The same sums of the same eight terms in another order: a few roundings of the heights.
    np.testing.assert_allclose(ours, expected, rtol=0, atol=1e-12 * np.abs(dem).max())
    assert not np.array_equal(ours, dem)

    many = dem.copy()
    iterations = 400
    remaining = _core.thermal_erode(many, dx, dy, talus, iterations)
    # Each iteration rounds every node's new height once (relative error 2^-53), so the exact
    # sum (math.fsum) may drift by at most iterations * 2^-53 of the sum of |h|.
    drift = abs(math.fsum(many.ravel()) - math.fsum(dem.ravel()))
    assert drift <= iterations * np.finfo(np.float64).eps / 2 * math.fsum(np.abs(dem).ravel())
    worst = max(float(e.max()) for _, _, e in _neighbour_excess(many, dx, dy, talus))
    assert remaining == pytest.approx(worst, abs=1e-12)
    assert many.min() >= dem.min() and many.max() <= dem.max(), "no new extremes"


def test_thermal_ends_below_the_talus_slope():
    dy, dx = SPACING
    dem = random_dem(17, shape=(30, 33))
    talus = 0.2
    heights = dem.copy()
    remaining = _core.thermal_erode(heights, dx, dy, talus, 6000)
    for _, _, e in _neighbour_excess(heights, dx, dy, talus):
        assert e.max() < 1e-9
    assert remaining < 1e-9
    first = max(float(e.max()) for _, _, e in _neighbour_excess(dem, dx, dy, talus))
    assert first > 5.0, "the start had slopes well above talus"


def test_thermal_is_the_same_for_one_and_two_threads():
    dem = random_dem(19, shape=(64, 48))
    a, b = dem.copy(), dem.copy()
    _core.thermal_erode(a, 20.0, 30.0, 0.25, 17, threads=1)
    _core.thermal_erode(b, 20.0, 30.0, 0.25, 17, threads=2)
    assert a.tobytes() == b.tobytes()


def _droplet_rounding_bound(heights, droplets, lifetime, radius, dx, dy):
    """The most the volume balance can be off by rounding: every height change rounds the node it
    is added to once (2^-53 of |h|); a droplet makes at most lifetime steps, each changing at most
    the brush's nodes or the 4 corners of its cell."""
    brush = (2 * radius / dx + 1) * (2 * radius / dy + 1)
    changes = droplets * (lifetime * max(brush, 4) + 4)
    return changes * np.finfo(np.float64).eps / 2 * np.abs(heights).max() * dx * dy * 4


def test_droplets_change_the_volume_by_what_leaves_the_grid():
    dy, dx = SPACING
    dem = random_dem(23, shape=(70, 64))
    heights = dem.copy()
    count, radius = 5000, 45.0
    eroded, deposited, carried_out, _ = _core.droplet_erode(heights, dx, dy, 8, count, radius=radius)
    assert eroded > 0 and deposited > 0 and carried_out > 0
    change = (math.fsum(heights.ravel()) - math.fsum(dem.ravel())) * dx * dy
    bound = _droplet_rounding_bound(dem, count, 30, radius, dx, dy)
    assert abs(change + carried_out) <= bound
    assert abs(eroded - deposited - carried_out) <= bound


def test_droplets_in_a_closed_bowl_keep_the_volume():
    rows, cols, d = 48, 52, 5.0
    r = np.arange(rows)[:, None] - (rows - 1) / 2
    c = np.arange(cols)[None, :] - (cols - 1) / 2
    bowl = 0.5 * (r * r + c * c)
    heights = bowl.copy()
    count, lifetime = 3000, 120
    eroded, _, carried_out, _ = _core.droplet_erode(heights, d, d, 2, count, inertia=0.0, lifetime=lifetime)
    assert carried_out == 0.0 and eroded > 0
    change = (math.fsum(heights.ravel()) - math.fsum(bowl.ravel())) * d * d
    assert abs(change) <= _droplet_rounding_bound(bowl, count, lifetime, 3 * d, d, d)


def test_droplets_are_bit_reproducible_for_a_seed_with_one_and_two_threads():
    """The result is defined as the droplets run one after another: one droplet at a time on one
    thread is that definition, and batches run in parallel on one or two threads must give the same
    bits (a droplet that read what an earlier one of its batch changed is rerun)."""
    dy, dx = SPACING
    dem = random_dem(29, shape=(80, 75))

    def run(batch, threads):
        heights = dem.copy()
        report = _core.droplet_erode(heights, dx, dy, 42, 4000, batch=batch, threads=threads)
        return heights.tobytes(), report[:3], report[3]

    sequential, volumes, reruns = run(1, 1)
    assert reruns == 0
    rerun_counts = []
    for batch, threads in [(200, 1), (200, 2), (200, 2), (37, 2), (5000, 2)]:
        bits, vols, reruns = run(batch, threads)
        assert bits == sequential and vols == volumes, (batch, threads)
        rerun_counts.append(reruns)
    assert max(rerun_counts) > 0, "batches of this size meet: the rerun path is exercised"
    other = dem.copy()
    _core.droplet_erode(other, dx, dy, 43, 4000, threads=2)
    assert other.tobytes() != sequential
    assert sequential != dem.tobytes()


def test_droplets_reject_bad_input():
    heights = random_dem(2, shape=(6, 7))
    before = heights.copy()
    with pytest.raises(ValueError, match="inertia must be in"):
        _core.droplet_erode(heights, 1.0, 1.0, 1, 10, inertia=1.0)
    with pytest.raises(ValueError, match="batch must be at least 1"):
        _core.droplet_erode(heights, 1.0, 1.0, 1, 10, batch=0)
    with pytest.raises(ValueError, match="lifetime must be at least 1"):
        _core.droplet_erode(heights, 1.0, 1.0, 1, 10, lifetime=0)
    assert np.array_equal(heights, before)
