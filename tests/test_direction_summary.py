"""One direction summary with uncertainty: agreement with a plain variogram (and madogram), interval coverage
on exact fields, recovery of every model, the principal axis, the verdict and the warnings."""

from __future__ import annotations

import math

import numpy as np
import pytest
from plain_structure import plain_madogram_slope, plain_variogram_slope, pyafbf_field
from real_dems import carrizo_grid, grand_canyon_utm, jacksboro_tif, lidar_dem_path, topobathy_utm

import anisoterrain as at
from anisoterrain.analysis import anisotropy_index, direction_summary, directional_hurst, smoothest_azimuth
from anisoterrain.grid import as_grid

# Lattice directions of the reference, as pixel offsets (dcol, drow).
LATTICE = [(1, 0), (0, 1), (1, 1), (-1, 1)]


def _dems(tmp_path):
    from anisoterrain.io import read_dem, reproject

    yield "lidar", as_grid(lidar_dem_path())
    yield "grand canyon", as_grid(grand_canyon_utm())
    yield "jacksboro", as_grid(reproject(read_dem(jacksboro_tif(tmp_path)), "utm"))
    yield "carrizo", carrizo_grid()
    yield "topobathy", topobathy_utm()
    pytest.importorskip("afbf", reason="PyAFBF is not installed (pip install --no-deps pyafbf imageio)")
    yield "pyafbf", as_grid(pyafbf_field(1))


@pytest.mark.slow
@pytest.mark.parametrize("moment, reference", [(2, plain_variogram_slope), (1, plain_madogram_slope)])
def test_every_mode_agrees_with_a_plain_structure_function(tmp_path, moment, reference):
    """Every mode within 0.03 in H of the plain lattice variogram slope (the default, moment 2), or of the
    plain madogram slope with moment 1, over the same lags, on five real DEMs (two with nodata at their
    edges) and a PyAFBF field, along every lattice direction of LATTICE. On these DEMs the two slopes
    themselves differ by up to 0.09 (docs/analysis.md): each moment must match its own reference.
    Before the fix the lattice mode borrowed the axis vector (1, 0) for the diagonals' first lag and
    the interpolate mode smoothed: 0.048 and 0.051 off on the Grand Canyon and Jacksboro."""
    for name, grid in _dems(tmp_path):
        world = [grid.transform @ np.array(s, dtype=float) for s in LATTICE]
        azimuths = [math.degrees(math.atan2(w[1], w[0])) % 180.0 for w in world]
        for mode in ("lattice", "primitive", "interpolate"):
            r = directional_hurst(grid, directions=azimuths, mode=mode, moment=moment)
            assert r.moment == moment
            for k, step in enumerate(LATTICE):
                plain = reference(grid.heights, step, r.lags[k], np.abs(np.diag(grid.transform)))
                assert abs(r.hurst[k] - plain) <= 0.03, (name, mode, step, r.hurst[k], plain)


COVERAGE_MODELS = [
    (at.FBS(0.5), "stein"),
    (at.CFBS(0.4, 0.7, azimuth=20.0), "exact"),
    (at.Bands(hurst=(0.3, 0.5, 0.7, 0.5)), "exact"),
    (at.AFBF(hurst={"shape": "cosine", "mean": 0.5, "amplitude": 0.2, "center": 30}, bands=32), "exact"),
]


@pytest.mark.slow
@pytest.mark.parametrize("model, method", COVERAGE_MODELS)
def test_h_intervals_cover_the_truth_on_exact_fields(model, method):
    """90 % intervals of H(theta) and V on 20 exact fields of each model (129^2, 8 directions) cover the model's own
    H(theta) at the lags used at least 0.90 - 2.5 binomial standard errors of the time. theta and theta + 180
    share their pairs, so their intervals are one interval (checked): 4 distinct intervals a field, 80 in all,
    floor 0.816 (a 75 % coverage lies 4.5 standard errors below 0.90). Counting 160 would treat the duplicates
    as independent draws and put the floor at 0.84, a standard error too high."""
    fields, level = 20, 0.9
    hits = count = v_hits = 0
    for seed in range(fields):
        dem = at.generate(model, 129, seed=1000 + seed, method=method, dtype="float64")
        s = direction_summary(dem, directions=8, replicates=40, level=level, seed=seed)
        truth, _ = _truth(model, dem, s.result)
        np.testing.assert_array_equal(s.hurst_ci[:4], s.hurst_ci[4:])  # theta + 180: the same interval
        np.testing.assert_allclose(truth[:4], truth[4:], atol=1e-12)
        hits += int(np.sum((s.hurst_ci[:4, 0] <= truth[:4]) & (truth[:4] <= s.hurst_ci[:4, 1])))
        count += 4
        v_hits += int(s.V_ci[0] <= anisotropy_index(truth) <= s.V_ci[1])
    floor = level - 2.5 * math.sqrt(level * (1 - level) / count)
    assert hits / count >= floor, (hits, count, floor)
    # V: one interval a field, floor 0.90 - 2.5 standard errors of 20 = 0.73 (the basic interval, before the
    # inversion of V's distribution, covered 14 of 20 on the CFBS)
    assert v_hits / fields >= level - 2.5 * math.sqrt(level * (1 - level) / fields), v_hits


def _truth(model, dem, r):
    """The model's own H(theta) at the lag vectors used, and its ridge axis: the azimuth of the smallest
    sqrt(v(d)) over the window, from its increment variance v (no field involved)."""
    from types import SimpleNamespace

    reference = dem.attrs["reference_length_m"] / dem.attrs["pixel_size"]
    hurst = model.predicted_hurst(r.azimuth, r.lag_vectors, reference_length=reference)
    means = [np.sqrt(model.increment_variance(v[:, 0] / reference, v[:, 1] / reference)) for v in r.lag_vectors]
    return hurst, smoothest_azimuth(SimpleNamespace(azimuth=r.azimuth, lags=r.lags, mean_abs=means))


@pytest.mark.slow
@pytest.mark.parametrize(
    "model, method",
    [
        (at.FBS(0.6), "stein"),
        (at.CFBS(0.4, 0.7, azimuth=20.0), "exact"),
        (at.Bands(hurst=(0.3, 0.5, 0.7, 0.5)), "exact"),
        (at.AFBF(hurst={"shape": "cosine", "mean": 0.5, "amplitude": 0.2, "center": 30}, bands=32), "exact"),
    ],
)
def test_exact_fields_of_every_model_are_recovered(model, method):
    """The default estimator on exact fields (4 seeds, 513^2, azimuths every degree): the direction-mean H within
    0.03 of the model's own prediction at the lags used, and the principal axis (the ridge direction)
    within 5 degrees of the model's, for the models that have one."""
    errors, axes, truths, hurst = [], [], [], None
    for seed in range(4):
        dem = at.generate(model, 513, seed=seed, method=method, dtype="float64")
        r = directional_hurst(dem, directions=np.arange(180.0))
        hurst, axis = _truth(model, dem, r)
        errors.append(r.hurst - hurst)
        axes.append(smoothest_azimuth(r))
        truths.append(axis)
    assert abs(np.mean(errors)) <= 0.03, np.round(np.mean(errors, axis=0), 3)
    if np.ptp(hurst) > 0.05:  # an anisotropic model: its axis
        delta = (np.array(axes) - np.array(truths) + 90.0) % 180.0 - 90.0
        assert np.all(np.abs(delta) <= 5.0), (axes, truths)


def test_summary_axis_is_the_ridge_direction_of_a_rotated_cfbs():
    """An exact CFBS whose rough axis is at 20 degrees has its ridges along 110 degrees."""
    dem = at.generate(at.CFBS(0.3, 0.8, azimuth=20.0), 257, seed=1, method="exact")
    s = direction_summary(dem, directions=180, replicates=20, method="block")
    assert abs((s.axis_azimuth - 110.0 + 90.0) % 180.0 - 90.0) <= 5.0, s.axis_azimuth
    lo, hi = s.axis_ci
    assert lo <= s.axis_azimuth <= hi


def test_verdict_follows_the_interval_and_warns_on_a_curved_plot():
    """White noise on a smooth fBm: slope near 0 at short lags, near H at long ones; the summary
    warns that the plot is not straight. A wave past half its period gives H < 0: warned."""
    from anisoterrain._shared import _core

    n = 257
    smooth = at.generate(at.FBS(0.8), n, seed=5, method="stein", dtype="float64").values
    noise = np.asarray(_core.normals(2, 7, (0, 0, n, n), 1))[..., 0]
    step = np.std(np.diff(smooth, axis=1))  # noise twice the unit-lag increment: it rules the first octave
    s = direction_summary(smooth + 2.0 * step * noise, directions=8, replicates=20)
    assert any("not straight" in w for w in s.warnings), s.octaves
    slopes = [row[2] for row in s.octaves]
    assert slopes[0] < slopes[-1] - 0.1  # the octave rows show it
    lo, hi = s.V_ci
    assert s.verdict == ("anisotropic" if lo > 0.5 else "isotropic" if hi <= 0.5 else "undetermined")
    # A wave of period 64 px seen over lags 32 to 56 px: its increments shrink with the lag, H < 0.
    y, x = np.mgrid[0:257, 0:257].astype(float)
    wave = np.sin(2 * np.pi * x / 64) + np.sin(2 * np.pi * y / 64) + 0.01 * noise
    w = direction_summary(wave, directions=4, lags=[32, 40, 48, 56], replicates=20)
    assert np.all(w.result.hurst[[0, 2]] < 0) and any("outside (0, 1)" in m for m in w.warnings)


def test_block_sums_add_up_and_the_block_bootstrap_runs():
    from anisoterrain._shared import _core

    z = at.generate(at.FBS(0.5), 129, seed=1, method="stein", dtype="float64").values
    z[:5, :7] = np.nan
    lags = np.array([[1, 0], [3, -2], [0, 5]], dtype=np.int64)
    sums, counts = _core.block_increment_sums(z, lags, 32)
    whole, n = _core.increment_sums(z, lags)
    assert sums.shape == (5, 5, 3)
    np.testing.assert_allclose(sums.sum(axis=(0, 1)), whole, rtol=1e-12)
    np.testing.assert_array_equal(counts.sum(axis=(0, 1)), n)
    s = direction_summary(z, directions=4, method="block", replicates=50, block=32)
    assert s.method == "block" and s.block == 32 and np.all(s.hurst_ci[:, 0] < s.hurst_ci[:, 1])
    with pytest.raises(at.AnisoterrainError, match="replicates"):
        direction_summary(z, replicates=5)


@pytest.mark.parametrize("order", [1, 2])
@pytest.mark.parametrize("moment", [1, 2])
def test_block_bootstrap_resamples_the_moment_it_reports(moment, order):
    """Every block taken once, the block sums give back the point estimate's means exactly: the bootstrap
    resamples the sums of |df| ** moment that the reported scale is made of (for either increment order)."""
    import anisoterrain.analysis.directional as an
    from anisoterrain.analysis.summary import _block_sums, _point_means

    z = at.generate(at.FBS(0.5), 129, seed=2, method="stein", dtype="float64").values
    z[:6, :9] = np.nan
    est = an.EstimatorSpec(moment=moment, order=order, mode="primitive")
    r = directional_hurst(z, directions=4, estimator=est)
    half, _ = an._half_turn(r.azimuth)
    plans = an._plan(as_grid(z), half, est.lags, est.mode, est.angle_tolerance, est.order)
    vectors = np.concatenate([p.vectors for p in plans])
    sums, counts = _block_sums(z, vectors, 32, est, None)
    whole = an.mean_abs_scale(sums.sum(axis=0), counts.sum(axis=0), moment)
    np.testing.assert_allclose(whole, np.concatenate(_point_means(r)), rtol=1e-12)


@pytest.mark.parametrize("order", [1, 2])
def test_replicate_model_recovers_a_band_model_from_its_own_increments(order):
    """Fed the exact mean absolute increments of a four-band model (sqrt(2 v / pi) for Gaussian increments;
    sqrt(2 (4 v(d) - v(2 d)) / pi) for second increments), the replicates' fit returns that model."""
    from types import SimpleNamespace

    from anisoterrain.analysis.summary import _replicate_model

    truth = at.Bands(hurst=(0.3, 0.55, 0.8, 0.45), sigma=(1.0, 0.5, 2.0, 0.8), azimuth=(0.0, 45.0, 90.0, 135.0))
    steps = [(1, 0), (2, 1), (1, 1), (1, 2), (0, 1), (-1, 2), (-1, 1), (-2, 1)]
    vectors = [np.array([[k * a, k * b] for k in (1, 2, 3, 5, 8, 13)], dtype=float) for a, b in steps]

    def v(d, scale=1.0):
        return truth.increment_variance(scale * d[:, 0], scale * d[:, 1])

    means = [np.sqrt(2 * (v(d) if order == 1 else 4 * v(d) - v(d, 2.0)) / np.pi) for d in vectors]
    fake = SimpleNamespace(lag_vectors=vectors, mean_abs=means, hurst=np.full(len(steps), 0.5))
    model = _replicate_model(fake, order)
    np.testing.assert_allclose(model.hurst, truth.hurst, atol=1e-4)
    np.testing.assert_allclose(model.sigma, truth.sigma, rtol=1e-3)
