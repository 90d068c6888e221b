"""Periodic (wrap-around) terrain: opposite edges join seamlessly, the increments across the seam
are distributed like those inside, the model's H is kept, and tiles of a periodic mosaic wrap."""

from __future__ import annotations

import numpy as np
import pytest

import anisoterrain as at
from anisoterrain._shared.errors import AnisoterrainError

MODELS = [
    at.FBS(0.5, sigma=2.0),
    at.CFBS(0.3, 0.7, azimuth=0.0),
    at.Bands([0.3, 0.5, 0.7]),  # the default (snapped) directions
]


@pytest.mark.parametrize("model", MODELS, ids=lambda m: type(m).__name__)
def test_opposite_edges_are_the_same_nodes(model):
    import contextlib

    snapped = isinstance(model, at.Bands)  # 60 degrees is (15, 26): snapped to (1, 2) on the torus
    with pytest.warns(UserWarning, match="snapped to 0.00, 63.43, -63.43") if snapped else contextlib.nullcontext():
        heights = at.generate(model, (65, 97), seed=3, method="periodic").values
    np.testing.assert_array_equal(heights[0], heights[-1])
    np.testing.assert_array_equal(heights[:, 0], heights[:, -1])
    assert heights.std() > 0


def _seam_and_inside(heights, lag, axis):
    """Mean squared lag increments of the pairs that wrap over the seam and of those that do not,
    along ``axis`` of one period (the last row and column dropped)."""
    period = np.moveaxis(heights[:-1, :-1], axis, 1)
    n = period.shape[1]
    start = np.arange(n)
    partner = (start + lag) % n
    squared = (period[:, partner] - period[:, start]) ** 2
    wraps = start + lag >= n
    return squared[:, wraps].mean(), squared[:, ~wraps].mean()


def _seam_statistic(method, lag, seeds=range(24)):
    """Per seed, the seam's mean squared increment minus the inside's (x and y averaged), and its
    mean in units of its standard error over the seeds (independent realisations)."""
    differences = []
    for seed in seeds:
        heights = at.generate(at.FBS(0.5), 65, seed=seed, method=method, dtype="float64").values
        pairs = [_seam_and_inside(heights, lag, axis) for axis in (0, 1)]
        differences.append(np.mean([seam - inside for seam, inside in pairs]))
    differences = np.asarray(differences)
    return differences.mean() / (differences.std(ddof=1) / np.sqrt(len(differences)))


@pytest.mark.slow
@pytest.mark.parametrize("lag", [1, 4])
def test_increments_across_the_seam_are_distributed_like_those_inside(lag):
    # On the torus the field is stationary: the difference has mean 0, and its mean over 24
    # independent seeds lies within 4 standard errors of 0 (a 6e-5 two-sided chance of failing
    # by accident, for a normal mean).
    assert abs(_seam_statistic("periodic", lag)) < 4.0
    # The same statistic finds the seam of a terrain that does not wrap.
    assert abs(_seam_statistic("mpd", lag)) > 4.0


def _mean_hurst(model, method, seeds, lags):
    from anisoterrain.analysis.directional import directional_hurst

    estimates = []
    for seed in seeds:
        heights = at.generate(model, 257, seed=seed, method=method, dtype="float64")
        estimates.append(directional_hurst(heights, directions=[0, 90], lags=lags).hurst)
    estimates = np.asarray(estimates)
    return estimates.mean(axis=0), estimates.std(axis=0, ddof=1) / np.sqrt(len(seeds))


@pytest.mark.slow
@pytest.mark.parametrize(
    ("model", "reference"),
    [(at.FBS(0.3), "stein"), (at.FBS(0.5), "stein"), (at.Bands([0.3, 0.7], azimuth=[0, 90]), "exact")],
    ids=["fbs-0.3", "fbs-0.5", "bands-0.3-0.7"],
)
def test_the_model_hurst_exponent_is_kept(model, reference):
    # The eq 6-9 estimator on periodic terrains and on exact ones (Stein's method for the FBS,
    # Davies-Harte bands) of the same model: their mean estimates over 8 seeds agree within 4
    # standard errors of the difference (the estimator's bias at these lags is the same for both).
    lags = [1, 2, 4, 8, 16]
    periodic, se_periodic = _mean_hurst(model, "periodic", range(8), lags)
    exact, se_exact = _mean_hurst(model, reference, range(100, 108), lags)
    assert (np.abs(periodic - exact) < 4.0 * np.hypot(se_periodic, se_exact)).all(), (periodic, exact)


def test_tiles_of_a_periodic_mosaic_wrap(tmp_path):
    from anisoterrain.generation.tiles import write_tiles
    from anisoterrain.io import read_dem

    write_tiles(at.FBS(0.5), tmp_path / "t", seed=1, tile=17, grid=(2, 3), fmt="npy", method="periodic")
    tile = {(i, j): read_dem(tmp_path / "t" / f"tile_{i}_{j}.npy").values for i in range(2) for j in range(3)}
    for i in range(2):  # the east edge of the last column of tiles is the west edge of the first
        np.testing.assert_array_equal(tile[(i, 2)][:, -1], tile[(i, 0)][:, 0])
    for j in range(3):  # the north edge of the top row is the south edge of the bottom row
        np.testing.assert_array_equal(tile[(1, j)][-1], tile[(0, j)][0])
    whole = at.generate(at.FBS(0.5), (33, 49), seed=1, method="periodic").values
    np.testing.assert_array_equal(tile[(1, 2)], whole[16:, 32:])


def test_a_periodic_mosaic_synthesises_its_torus_once(tmp_path, monkeypatch):
    # Six tiles of one torus: one synthesis, and no cache left behind (a second mosaic of
    # another seed is synthesised afresh, and repeats the first bit for bit when given its seed).
    from anisoterrain.generation import periodic
    from anisoterrain.generation.tiles import write_tiles
    from anisoterrain.io import read_dem

    calls = []
    synthesise = periodic.periodic_fbs
    monkeypatch.setattr(periodic, "periodic_fbs", lambda *a, **k: calls.append(k["seed"]) or synthesise(*a, **k))
    for name, seed in (("a", 1), ("b", 2), ("c", 1)):
        write_tiles(at.FBS(0.5), tmp_path / name, seed=seed, tile=17, grid=(2, 3), fmt="npy", method="periodic")
    assert calls == [1, 2, 1]
    for i, j in ((0, 0), (1, 2)):
        first, again = (read_dem(tmp_path / n / f"tile_{i}_{j}.npy") for n in ("a", "c"))
        np.testing.assert_array_equal(first.values, again.values)
        assert first.attrs["window"] == [16 * i, 16 * j, 17, 17]


def test_what_cannot_be_periodic_is_refused():
    with pytest.raises(AnisoterrainError, match="rho must be 0 for a periodic CFBS"):
        at.generate(at.CFBS(0.3, 0.7, rho=0.5), 33, seed=1, method="periodic")
    with pytest.raises(AnisoterrainError, match="shape must be at least 3 x 3"):
        at.generate(at.FBS(0.5), (2, 9), seed=1, method="periodic")
    with pytest.raises(AnisoterrainError, match="world_scale cannot be used with method='periodic'"):
        at.generate(at.FBS(0.5), 33, seed=1, method="periodic", world_scale=64)


def test_the_command_line_writes_a_periodic_terrain(tmp_path, capsys):
    from anisoterrain.cli import main
    from anisoterrain.io import read_dem

    args = ["generate", "bands", "--hurst", "0.3,0.7", "--size", "33", "--periodic", "-q"]
    with pytest.raises(SystemExit) as done:
        main([*args, "-o", str(tmp_path / "p.tif")])
    assert done.value.code == 0
    heights = read_dem(tmp_path / "p.tif").values
    np.testing.assert_array_equal(heights[:, 0], heights[:, -1])
    with pytest.raises(SystemExit) as done:
        main(["generate", "fbs", "--hurst", "0.5", "--periodic", "--method", "stein", "-o", str(tmp_path / "q.tif")])
    assert done.value.code == 2 and "--periodic has its own synthesis" in capsys.readouterr().err
