"""Landform metrics: exact answers on small fields, and on real and generated DEMs the same metrics whether
the routes come from our router or from fastscapelib's (priority flood + single flow router), within the
tolerances the routing differences allow (concavity 0.1, pits a factor 2, depression fraction 0.03)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from real_dems import grand_canyon_utm, jacksboro_tif, lidar_dem_path
from scipy import ndimage

import anisoterrain as at
from anisoterrain.grid import as_grid
from anisoterrain.landforms import FlowRoutes, landform_metrics, route


def _fastscapelib_routes(ours: FlowRoutes) -> FlowRoutes:
    """The same DEM routed by fastscapelib: fixed-value edges, priority-flood filling (PFloodSinkResolver) and
    then steepest-descent routing (SingleFlowRouter)."""
    import fastscapelib as fs

    rows, cols = ours.shape
    dx, dy = ours.pixel_size
    # Nodata as fastscapelib's ghost nodes, with the valid nodes around them fixed-value outlets, as ours.
    nodata = np.isnan(ours.raw)
    rim = ndimage.binary_dilation(nodata, np.ones((3, 3), bool)) & ~nodata
    status = {(int(r), int(c)): fs.NodeStatus.FIXED_VALUE for r, c in zip(*np.nonzero(rim))}
    status.update({(int(r), int(c)): fs.NodeStatus.GHOST for r, c in zip(*np.nonzero(nodata))})
    grid = fs.RasterGrid([rows, cols], [dy, dx], fs.NodeStatus.FIXED_VALUE, status or None)
    graph = fs.FlowGraph(grid, [fs.PFloodSinkResolver(), fs.SingleFlowRouter()])  # fill first, then route
    filled = np.asarray(graph.update_routes(np.where(nodata, 0.0, ours.raw)), dtype=np.float64)
    filled[nodata] = np.nan
    impl = graph.impl()
    receivers = impl.receivers[:, 0].astype(np.uint32)
    distance = impl.receivers_distance[:, 0].astype(np.float64)
    stack = impl.dfs_indices.astype(np.uint32)
    area = np.asarray(graph.accumulate(1.0), dtype=np.float64)
    return dataclasses.replace(ours, conditioned=filled, receivers=receivers, distance=distance, stack=stack, area=area)


def test_pits_and_depressions_exact():
    z = np.full((6, 7), 10.0)
    z[2, 3] = 5.0  # one pit, 5 m deep
    z[4, 1] = 9.0  # and another
    r = route(z, pixel_size=10.0)  # rows kept as stored
    m = landform_metrics(r, bootstrap=0)
    assert m.pits_per_node == pytest.approx(2 / (4 * 5))
    assert m.depression_fraction == pytest.approx(2 / 42)
    assert r.lake_depth()[2, 3] == pytest.approx(5.0, abs=1e-6)


def test_hypsometric_integral_of_a_funnel():
    """z = r, the distance from the centre, with closed edges and the pit kept: one basin, the whole square.
    The mean distance from the centre of a square of half-side a is a (sqrt 2 + asinh 1) / 3, the largest
    a sqrt 2, so HI = (sqrt 2 + asinh 1) / (3 sqrt 2) = 0.5411; the grid's nodes give their own mean exactly."""
    y, x = np.mgrid[-100:101, -100:101].astype(float)
    r = np.hypot(x, y)
    m = landform_metrics(route(r, pixel_size=1.0, boundaries="closed", fill="none"), bootstrap=0)
    assert m.hypsometric_integral == pytest.approx(r.mean() / r.max(), rel=1e-12)
    assert m.hypsometric_integral == pytest.approx((np.sqrt(2) + np.arcsinh(1)) / (3 * np.sqrt(2)), abs=5e-3)


def test_flat_and_empty_dems_are_refused():
    with pytest.raises(at.AnisoterrainError, match="flat"):
        route(np.full((8, 8), 3.0), pixel_size=1.0)
    with pytest.raises(ValueError, match="finite height"):
        route(np.full((8, 8), np.nan), pixel_size=1.0)


def _dems(tmp_path):
    fbs = at.generate(at.FBS(0.5), 257, seed=3, pixel_size=30.0, median_slope=15.0)
    return {
        "jacksboro (74.5 x 92.5 m)": as_grid(jacksboro_tif(tmp_path)),
        "lidar (1 m)": as_grid(lidar_dem_path()),
        "grand canyon (62 m, nodata edges)": as_grid(grand_canyon_utm()),
        "fbs (30 m)": as_grid(fbs),
    }


@pytest.mark.parametrize(
    "name", ["jacksboro (74.5 x 92.5 m)", "lidar (1 m)", "grand canyon (62 m, nodata edges)", "fbs (30 m)"]
)
def test_metrics_agree_with_fastscapelib_routing(name, tmp_path):
    ours = route(_dems(tmp_path)[name])
    theirs = _fastscapelib_routes(ours)
    a, b = landform_metrics(ours, bootstrap=0), landform_metrics(theirs, bootstrap=0)
    assert b.pits_per_node / 2 <= a.pits_per_node <= 2 * b.pits_per_node
    assert abs(a.depression_fraction - b.depression_fraction) <= 0.03
    assert a.concavity is not None and b.concavity is not None
    assert abs(a.concavity - b.concavity) <= 0.1
    assert abs(a.hypsometric_integral - b.hypsometric_integral) <= 0.05


def test_cli_landforms_report_and_json(tmp_path, run):
    import json

    out = tmp_path / "metrics.json"
    done = run(["landforms", lidar_dem_path(), "--json", out])
    assert done.exit_code == 0, done.output
    assert "pits per node" in done.stdout and "hypsometric integral" in done.stdout
    saved = json.loads(out.read_text())
    direct = landform_metrics(lidar_dem_path())
    assert saved["pits_per_node"] == pytest.approx(direct.pits_per_node)
    assert saved["concavity"] == pytest.approx(direct.concavity)
    again = run(["landforms", lidar_dem_path(), "--json", out])
    assert again.exit_code == 2 and "exists" in again.stderr and again.stderr.count("\n") == 1
    flat = tmp_path / "flat.npy"
    np.save(flat, np.zeros((16, 16)))
    done = run(["landforms", flat, "--pixel-size", "1"])
    assert done.exit_code == 2 and "flat" in done.stderr


def test_metric_spec_checks_its_fields():
    from anisoterrain.landforms import MetricSpec

    with pytest.raises(at.AnisoterrainError, match="bins must be"):
        MetricSpec(bins=1)
    with pytest.raises(at.AnisoterrainError, match="drainage_threshold must be"):
        MetricSpec(drainage_threshold=-1.0)
    with pytest.raises(at.AnisoterrainError, match="not both"):
        landform_metrics(np.eye(8), MetricSpec(), bootstrap=0, pixel_size=1.0)
