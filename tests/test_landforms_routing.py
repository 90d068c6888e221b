"""Flow routing of the core (``_core.flow_*``) against two packages we did not write: fastscapelib's FlowGraph
and pysheds' Grid, on seeded random fields and on two real DEMs.

Node-for-node comparisons exclude only what the two sides are free to do differently, and each exclusion is
computed here from the heights, never from our output:

- D8 ties: a node whose steepest slope is reached by two neighbours may take either (each package breaks ties in
  its own neighbour order). Ties are common in filled depressions, where neighbours are equal or differ by a unit
  in the last place. Receivers are compared at every node without a tie; drainage areas where no node upstream
  has a tie (in either graph); basins where no node downstream has a tie.
- Grid edges for pysheds, which has no fixed-value outlets: it routes its edge cells inwards.
- Strahler order at confluences of three or more channels of unequal orders, where pysheds' rule (order + 1 only
  when all donors have the same order) departs from Strahler's (order + 1 when the highest order arrives twice),
  and everything downstream of them.

Every comparison also asserts that it covers most nodes, so that it cannot pass on an empty set.
"""

from __future__ import annotations

import fastscapelib as fs
import numpy as np
import pytest
from real_dems import jacksboro_tif, lidar_dem_path
from scipy import ndimage

from anisoterrain._shared import _core

# ---------------------------------------------------------------------------------------------------------------
# DEMs


def _read(path):
    import rasterio

    with rasterio.open(path) as src:
        z = src.read(1).astype(np.float64)
        nodata = src.nodata
        a, e = src.transform.a, src.transform.e
        crs = src.crs
        if nodata is not None:
            z[z == nodata] = np.nan
        if crs is not None and crs.is_geographic:
            bounds = src.bounds
            lat = np.radians(0.5 * (bounds.top + bounds.bottom))
            return z, abs(a) * 111_320.0 * np.cos(lat), abs(e) * 110_574.0
    return z, abs(a), abs(e)


@pytest.fixture(scope="module")
def dems(tmp_path_factory):
    """name -> (heights float64 with NaN for nodata, dx, dy)."""
    rng = np.random.default_rng(20240611)
    noise = rng.random((120, 150))
    smooth = ndimage.gaussian_filter(rng.standard_normal((150, 130)), 3.0) * 50.0
    jacksboro = _read(jacksboro_tif(tmp_path_factory.mktemp("jacksboro")))
    lidar = _read(lidar_dem_path())
    return {
        "noise": (noise, 2.0, 3.0),
        "smooth": (smooth, 10.0, 10.0),
        "jacksboro": jacksboro,
        "lidar": lidar,
    }


CASES = ["noise", "smooth", "jacksboro", "lidar"]


def _with_hole(z):
    """``z`` with a rectangle of nodata inside it (the DEMs above have none)."""
    z = z.copy()
    r, c = z.shape
    z[r // 3 : r // 3 + 7, c // 2 : c // 2 + 9] = np.nan
    return z


# ---------------------------------------------------------------------------------------------------------------
# Helpers computed from the heights alone

# Our direction order (E, SE, S, SW, W, NW, N, NE) as (row, col) offsets; the D8 code of direction k is 1 << k.
OFFSETS = [(0, 1), (1, 1), (1, 0), (1, -1), (0, -1), (-1, -1), (-1, 0), (-1, 1)]


def _slopes(h, dx, dy):
    """(8, rows, cols) slopes (h - h_neighbour) / distance, NaN across the grid edge or to nodata."""
    rows, cols = h.shape
    pad = np.full((rows + 2, cols + 2), np.nan)
    pad[1:-1, 1:-1] = h
    diag = np.hypot(dx, dy)
    out = np.empty((8, rows, cols))
    for k, (dr, dc) in enumerate(OFFSETS):
        d = diag if dr and dc else (dx if dr == 0 else dy)
        out[k] = (h - pad[1 + dr : 1 + dr + rows, 1 + dc : 1 + dc + cols]) / d
    return out


def _outlets(h):
    """Fixed-value outlets: valid nodes on the grid edge or next to nodata."""
    nodata = np.isnan(h)
    out = ndimage.binary_dilation(nodata, np.ones((3, 3), bool)) & ~nodata
    out[0, :] = out[-1, :] = out[:, 0] = out[:, -1] = True
    return out & ~nodata


def _ties(h, dx, dy):
    """Nodes (not outlets, valid) whose largest positive slope is shared by two or more neighbours."""
    s = _slopes(h, dx, dy)
    best = np.nanmax(np.where(np.isnan(s), -np.inf, s), axis=0)
    count = (s == best[None]).sum(axis=0)
    return (count >= 2) & (best > 0) & ~_outlets(h) & ~np.isnan(h)


def _downstream_taint(flag, receivers, stack):
    """True where a flagged node lies on the path from the node to its root (the node included)."""
    taint = flag.ravel().copy()
    for i in stack:
        taint[i] |= taint[receivers[i]]
    return taint


def _upstream_taint(flag, receivers, stack):
    """True where a flagged node drains through the node (the node included)."""
    taint = flag.ravel().copy()
    for i in stack[::-1]:
        r = receivers[i]
        if r != i:
            taint[r] |= taint[i]
    return taint


def _roots(receivers, stack):
    """The root each node drains to."""
    root = np.empty_like(receivers)
    for i in stack:
        r = receivers[i]
        root[i] = i if r == i else root[r]
    return root


def _fastscape(h, dx, dy, routers):
    """A fastscapelib FlowGraph over ``h``: fixed-value edges; nodata as ghost nodes with a fixed-value rim."""
    rows, cols = h.shape
    nodata = np.isnan(h)
    status = {}
    rim = ndimage.binary_dilation(nodata, np.ones((3, 3), bool)) & ~nodata
    status.update({(int(r), int(c)): fs.NodeStatus.FIXED_VALUE for r, c in zip(*np.nonzero(rim))})
    status.update({(int(r), int(c)): fs.NodeStatus.GHOST for r, c in zip(*np.nonzero(nodata))})
    grid = fs.RasterGrid([rows, cols], [dy, dx], fs.NodeStatus.FIXED_VALUE, status or None)
    graph = fs.FlowGraph(grid, routers)
    filled = graph.update_routes(np.where(nodata, 0.0, h))
    return graph, filled, grid  # the graph refers to the grid without owning it: keep both


def _check_route_invariants(h, raw, receivers, distances, stack, dx, dy):
    """What every conditioned D8 graph must satisfy whatever its source."""
    n = h.size
    assert sorted(stack.tolist()) == list(range(n))
    position = np.empty(n, np.int64)
    position[stack] = np.arange(n)
    assert (position[receivers] <= position).all()
    flat = h.ravel()
    roots = receivers == np.arange(n)
    valid = ~np.isnan(flat)
    # Raw <= filled (fill variants), non-roots drain to a strictly lower node at the neighbour distance.
    assert (flat[~roots] > flat[receivers[~roots]]).all()
    rr, rc = np.divmod(receivers, h.shape[1])
    nr, nc = np.divmod(np.arange(n), h.shape[1])
    dr, dcol = rr - nr, rc - nc
    assert (np.abs(dr) <= 1).all() and (np.abs(dcol) <= 1).all()
    want = np.where(dr == 0, dx, np.where(dcol == 0, dy, np.hypot(dx, dy)))
    np.testing.assert_array_equal(distances[~roots], want[~roots])
    # Roots are outlets or nodata: no interior pit is left.
    np.testing.assert_array_equal(roots & valid, _outlets(h).ravel())
    assert np.array_equal(np.isnan(flat), np.isnan(raw.ravel()))


# ---------------------------------------------------------------------------------------------------------------
# fastscapelib


@pytest.mark.parametrize("case", CASES + ["noise-hole", "lidar-hole"])
def test_epsilon_fill_equals_fastscapelib_pflood(dems, case):
    name, _, hole = case.partition("-")
    z, dx, dy = dems[name]
    if hole:
        z = _with_hole(z)
    filled, receivers, distances, stack = _core.flow_route(z, dx, dy, "fixed", fill="epsilon")
    _check_route_invariants(filled, z, receivers, distances, stack, dx, dy)
    _, theirs, _grid = _fastscape(z, dx, dy, [fs.PFloodSinkResolver(), fs.SingleFlowRouter()])
    valid = ~np.isnan(z)
    assert (filled[valid] >= z[valid]).all()
    assert (filled[valid] > z[valid]).sum() > 20  # the DEMs have depressions to fill
    # Both are the priority flood + epsilon of Barnes et al. (2014), the next representable value as epsilon, from
    # the same outlets. The spill heights agree exactly (test_flat_fill_equals_pysheds_fill_depressions); the
    # epsilon steps on top depend on which of several equal-height nodes the queue serves first, so a filled node
    # may differ by a few units in the last place per node of its depression: far below 1e-9 of the relief.
    np.testing.assert_allclose(filled[valid], theirs[valid], rtol=0, atol=1e-9 * np.abs(z[valid]).max())
    assert (filled[valid] == theirs[valid]).mean() > 0.99


@pytest.mark.parametrize("case", CASES + ["noise-hole"])
def test_d8_receivers_area_and_basins_equal_fastscapelib(dems, case):
    name, _, hole = case.partition("-")
    z, dx, dy = dems[name]
    if hole:
        z = _with_hole(z)
    filled, receivers, distances, stack = _core.flow_route(z, dx, dy, "fixed", fill="epsilon")
    # fastscapelib routes the same heights (its own fill is compared above and may differ by units in the last
    # place, which would move receivers inside filled depressions).
    graph, _, grid = _fastscape(filled, dx, dy, [fs.SingleFlowRouter()])
    theirs = graph.impl().receivers[:, 0].astype(np.int64)
    valid = ~np.isnan(z).ravel()
    ties = _ties(filled, dx, dy).ravel()
    compared = valid & ~ties
    assert compared.mean() > 0.9
    np.testing.assert_array_equal(receivers[compared], theirs[compared])

    area = _core.flow_accumulate(receivers, stack, z.shape, dx, dy).ravel()
    their_area = graph.accumulate(1.0).ravel()
    their_stack = graph.impl().dfs_indices.astype(np.int64)
    clean = valid & ~_upstream_taint(ties, receivers, stack) & ~_upstream_taint(ties, theirs, their_stack)
    assert clean.mean() > 0.75
    # The same cells summed in another order: relative differences of at most (cells) x 2^-53.
    np.testing.assert_allclose(area[clean], their_area[clean], rtol=1e-10)
    # Roots hold the whole area of the valid nodes (the nodata cells are roots of their own).
    roots = receivers == np.arange(z.size)
    np.testing.assert_allclose(area[roots & valid].sum(), valid.sum() * dx * dy, rtol=1e-12)

    basins = _core.flow_basins(receivers, stack, z.shape).ravel()
    their_basins = graph.basins().ravel()
    ours_root, their_root = _roots(receivers, stack), _roots(theirs, their_stack)
    steady = valid & ~_downstream_taint(ties, receivers, stack) & ~_downstream_taint(ties, theirs, their_stack)
    assert steady.mean() > 0.3  # white noise: one tie in a big basin's outlet path unsettles the whole basin
    np.testing.assert_array_equal(ours_root[steady], their_root[steady])
    # Labels are a relabelling of the roots, one to one, in both.
    for labels, root in ((basins, ours_root), (their_basins, their_root)):
        pairs = np.unique(np.stack([labels[valid], root[valid]]), axis=1)
        assert len(np.unique(pairs[0])) == len(np.unique(pairs[1])) == pairs.shape[1]


@pytest.mark.parametrize("case", ["noise", "smooth", "lidar"])
@pytest.mark.parametrize("exponent", [1.0, 1.1])
def test_mfd_area_equals_fastscapelib_multiflow(dems, case, exponent):
    z, dx, dy = dems[case]
    filled, offsets, receivers, fractions, mdist, stack = _core.flow_route_mfd(
        z, dx, dy, "fixed", fill="epsilon", exponent=exponent
    )
    counts = np.diff(offsets)
    assert counts.max() > 1  # the flow does split
    sums = np.add.reduceat(fractions, offsets[:-1][counts > 0])
    np.testing.assert_allclose(sums, 1.0, rtol=1e-12)
    area = _core.flow_accumulate_mfd(offsets, receivers, fractions, stack, z.shape, dx, dy)
    graph, _, grid = _fastscape(filled, dx, dy, [fs.MultiFlowRouter(exponent)])
    # No ties matter here (every lower neighbour gets its share); only rounding of the fractions, which compounds
    # along flow paths: a few units of 2^-53 per node passed.
    np.testing.assert_allclose(area, graph.accumulate(1.0), rtol=1e-9)


# ---------------------------------------------------------------------------------------------------------------
# pysheds


@pytest.fixture
def pysheds_grid(monkeypatch):
    """pysheds 0.5 calls ``np.in1d``, which NumPy 2.4 removed; ``np.isin`` is its documented replacement."""
    if not hasattr(np, "in1d"):
        monkeypatch.setattr(np, "in1d", np.isin, raising=False)
    from affine import Affine
    from pysheds.grid import Grid
    from pysheds.sview import Raster, ViewFinder

    def make(h, dx, dy):
        """(grid, raster of a copy of ``h`` (pysheds fills in place), a function wrapping an array as a raster)."""
        affine = Affine(dx, 0.0, 0.0, 0.0, -dy, 0.0)

        def wrap(a, nodata):
            return Raster(np.array(a, copy=True), viewfinder=ViewFinder(affine=affine, shape=h.shape, nodata=nodata))

        raster = wrap(h.astype(np.float64), np.nan)
        return Grid.from_raster(raster), raster, wrap

    return make


@pytest.mark.parametrize("case", CASES)
def test_flat_fill_equals_pysheds_fill_depressions(dems, case, pysheds_grid):
    z, dx, dy = dems[case]
    grid, raster, _ = pysheds_grid(z, dx, dy)
    theirs = np.asarray(grid.fill_depressions(raster))
    assert (theirs > z).sum() > 20  # and ``z`` itself is untouched
    flat, *_ = _core.flow_route(z, dx, dy, "fixed", fill="flat")
    eps, *_ = _core.flow_route(z, dx, dy, "fixed", fill="epsilon")
    assert (flat > z).sum() > 20
    # The flat fill is the spill height of every node (the lowest, over paths to the edge, of the highest point on
    # the path): unique whatever the queue order, the same numbers in both.
    np.testing.assert_array_equal(flat, theirs)
    # The epsilon fill exceeds it by a unit in the last place per step into a depression: the fill depths agree to
    # (depression size) x 2^-52 relative.
    depth, their_depth = eps - z, theirs - z
    np.testing.assert_allclose(depth, their_depth, rtol=0, atol=1e-9 * np.abs(z).max())


@pytest.mark.parametrize("case", CASES + ["lidar-hole"])
def test_d8_codes_equal_pysheds_flowdir(dems, case, pysheds_grid):
    name, _, hole = case.partition("-")
    z, dx, dy = dems[name]
    if hole:
        z = _with_hole(z)
    filled, receivers, _, _ = _core.flow_route(z, dx, dy, "fixed", fill="epsilon")
    codes = _core.flow_d8_codes(receivers, z.shape)
    assert codes.dtype == np.uint8
    grid, raster, _ = pysheds_grid(filled, dx, dy)
    # pysheds' dirmap lists the codes for N, NE, E, SE, S, SW, W, NW: the ESRI convention, ours. It routes the grid
    # edge and the rim of a hole to valid neighbours, where we have outlets (code 0): those nodes are left out.
    theirs = np.asarray(grid.flowdir(raster, dirmap=(64, 128, 1, 2, 4, 8, 16, 32)))
    outlets = _outlets(filled)
    compared = ~outlets & ~np.isnan(filled) & ~_ties(filled, dx, dy)
    assert compared.mean() > 0.9
    np.testing.assert_array_equal(codes[compared], theirs[compared])
    assert (codes[outlets | np.isnan(filled)] == 0).all()


@pytest.mark.parametrize("case", CASES)
def test_accumulation_and_strahler_equal_pysheds(dems, case, pysheds_grid):
    z, dx, dy = dems[case]
    filled, receivers, _, stack = _core.flow_route(z, dx, dy, "fixed", fill="epsilon")
    codes = _core.flow_d8_codes(receivers, z.shape).astype(np.int64)
    area = _core.flow_accumulate(receivers, stack, z.shape, dx, dy)
    grid, _, wrap = pysheds_grid(filled, dx, dy)
    # pysheds reads our codes as its flow directions: the same graph on both sides, edge nodes (code 0) are sinks.
    fdir = wrap(codes, 0)
    interior = np.zeros(z.shape, bool)
    interior[1:-1, 1:-1] = True
    cells = np.asarray(grid.accumulation(fdir))
    # pysheds counts cells (exact integers); our areas are sums of dx * dy, each rounded: relative error at most
    # (cells) x 2^-53.
    np.testing.assert_allclose((area / (dx * dy))[interior], cells[interior], rtol=1e-10)

    threshold = 40 * dx * dy
    channels = area >= threshold
    order = _core.flow_strahler(receivers, stack, channels)
    theirs = np.asarray(grid.stream_order(fdir, wrap(channels, False)))
    assert order.max() >= 3

    # Confluences where the two rules differ, judged on pysheds' own orders of the donors.
    flat_order = theirs.ravel()
    divergent = np.zeros(z.size, bool)
    donors_of: dict[int, list[int]] = {}
    for i in np.flatnonzero(channels.ravel()):
        r = receivers[i]
        if r != i and channels.ravel()[r]:
            donors_of.setdefault(int(r), []).append(int(flat_order[i]))
    for node, orders in donors_of.items():
        top = max(orders)
        strahler = top + 1 if orders.count(top) >= 2 else top
        pysheds_rule = top + 1 if (min(orders) == top and len(orders) > 1) else top
        divergent[node] = strahler != pysheds_rule
    compared = channels.ravel() & interior.ravel() & ~_upstream_taint(divergent, receivers, stack)
    assert compared.sum() > 0.8 * (channels & interior).sum()
    np.testing.assert_array_equal(order.ravel()[compared], flat_order[compared])
    assert (order[~channels] == 0).all()


# ---------------------------------------------------------------------------------------------------------------
# Behaviour the packages above do not cover


@pytest.mark.parametrize("case", CASES)
def test_breach_drains_and_mostly_cuts(dems, case):
    z, dx, dy = dems[case]
    h, receivers, distances, stack = _core.flow_route(z, dx, dy, "fixed", fill="breach")
    _check_route_invariants(h, z, receivers, distances, stack, dx, dy)
    flat, *_ = _core.flow_route(z, dx, dy, "fixed", fill="flat")
    lowered, raised = (h < z).sum(), (h > z).sum()
    assert lowered > 0
    # Cutting moves far less earth than filling: the filled volume bounds the cut and the left-over fill.
    assert np.abs(h - z).sum() < np.abs(flat - z).sum()
    assert raised <= (flat > z).sum()


def test_flat_routing_drains_every_flat(dems):
    z, dx, dy = dems["lidar"]
    h, receivers, distances, stack = _core.flow_route(z, dx, dy, "fixed", fill="flat")
    n = z.size
    roots = receivers == np.arange(n)
    np.testing.assert_array_equal(roots, _outlets(h).ravel())
    # Flat nodes drain to a neighbour of their own height, the others downhill.
    flat = h.ravel()
    assert (flat[~roots] >= flat[receivers[~roots]]).all()
    assert (flat[~roots] == flat[receivers[~roots]]).sum() > 20


def test_periodic_and_closed_edges_conserve_area():
    rng = np.random.default_rng(7)
    z = rng.random((40, 50))
    dx, dy = 1.5, 0.5
    spec = ("fixed", "periodic", "closed", "periodic")  # north, east, south, west
    h, receivers, distances, stack = _core.flow_route(z, dx, dy, spec, fill="epsilon")
    roots = receivers == np.arange(z.size)
    # Only the north edge is an outlet.
    want = np.zeros(z.shape, bool)
    want[0] = True
    np.testing.assert_array_equal(roots.reshape(z.shape), want)
    area = _core.flow_accumulate(receivers, stack, z.shape, dx, dy)
    np.testing.assert_allclose(area.ravel()[roots].sum(), z.size * dx * dy, rtol=1e-12)
    codes = _core.flow_d8_codes(receivers, z.shape, spec)
    # Some flow crosses the west-east wrap: a node of the first column with a code pointing west.
    west = {16, 32, 8}
    assert any(int(c) in west for c in codes[:, 0])
    # Runoff weights: discharge of a uniform runoff of 2 is twice the area.
    q = _core.flow_accumulate(receivers, stack, z.shape, dx, dy, np.full(z.shape, 2.0))
    np.testing.assert_allclose(q, 2 * area, rtol=1e-12)


def test_flow_length_is_the_longest_upstream_path(dems):
    z, dx, dy = dems["smooth"]
    _, receivers, distances, stack = _core.flow_route(z, dx, dy, "fixed")
    length = _core.flow_length(receivers, stack, distances, z.shape).ravel()
    offsets, donors = _core.flow_donors(receivers)
    assert len(donors) == (receivers != np.arange(z.size)).sum()
    for i in range(z.size):
        ds = donors[offsets[i] : offsets[i + 1]]
        assert (receivers[ds] == i).all()
        want = max((length[d] + distances[d] for d in ds), default=0.0)
        assert length[i] == want
    assert length.max() > 20 * dx


def test_bad_input_is_a_value_error():
    z = np.random.default_rng(3).random((10, 12))
    with pytest.raises(ValueError, match="fill"):
        _core.flow_route(z, 1.0, 1.0, fill="carve")
    with pytest.raises(ValueError, match="dx"):
        _core.flow_route(z, 0.0, 1.0)
    with pytest.raises(ValueError, match="periodic"):
        _core.flow_route(z, 1.0, 1.0, ("periodic", "fixed", "fixed", "fixed"))
    with pytest.raises(ValueError, match="outlet"):
        _core.flow_route(z, 1.0, 1.0, "closed")
    _, receivers, _, stack = _core.flow_route(z, 1.0, 1.0)
    with pytest.raises(ValueError, match="stack"):
        _core.flow_accumulate(receivers, stack[::-1].copy(), z.shape, 1.0, 1.0)
    bad = receivers.copy()
    bad[13] = 100
    with pytest.raises(ValueError, match="neighbours"):
        _core.flow_d8_codes(bad, z.shape)
    with pytest.raises(TypeError):
        _core.flow_route(z.astype(np.int32), 1.0, 1.0)


def test_float32_input_and_thread_count_change_nothing(dems):
    z, dx, dy = dems["lidar"]
    z32 = z.astype(np.float32)
    one = _core.flow_route(z32, dx, dy, "fixed", fill="breach", threads=1)
    two = _core.flow_route(z32, dx, dy, "fixed", fill="breach", threads=2)
    wide = _core.flow_route(z32.astype(np.float64), dx, dy, "fixed", fill="breach")
    for a, b, c in zip(one, two, wide):
        np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(a, c)  # float32 heights are widened exactly
    m1 = _core.flow_route_mfd(z32, dx, dy, fill="flat", exponent=1.1, threads=1)
    m2 = _core.flow_route_mfd(z32, dx, dy, fill="flat", exponent=1.1, threads=2)
    for a, b in zip(m1, m2):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("fill", ["flat", "breach", "none"])
def test_mfd_graph_is_a_dag_that_conserves_area(dems, fill):
    z, dx, dy = dems["jacksboro"]
    h, offsets, receivers, fractions, distances, stack = _core.flow_route_mfd(z, dx, dy, fill=fill, exponent=1.1)
    n = z.size
    position = np.empty(n, np.int64)
    position[stack] = np.arange(n)
    donor = np.repeat(np.arange(n), np.diff(offsets))
    assert (position[receivers] < position[donor]).all()  # every node after all its receivers
    flat = h.ravel()
    assert (flat[receivers] <= flat[donor]).all()
    area = _core.flow_accumulate_mfd(offsets, receivers, fractions, stack, z.shape, dx, dy).ravel()
    roots = np.diff(offsets) == 0
    np.testing.assert_allclose(area[roots].sum(), n * dx * dy, rtol=1e-9)
    if fill != "none":  # conditioned: only the edge drains the raster
        np.testing.assert_array_equal(roots.reshape(z.shape), _outlets(h))
