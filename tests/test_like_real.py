"""generate like on real DEMs that installed packages ship: slopes, semivariogram, hypsometry and no plaid.

Measured by plain NumPy here (not by the package's estimators), over five seeds each: the like's mean and
90th-percentile slope within 15 % of the DEM's, its semivariogram (rows and columns pooled) within 25 % at
every whole-pixel lag up to a tenth of the smaller side, its hypsometric integral (the elevation-relief
ratio (mean - min) / (max - min), Pike & Wilson 1971) within 0.05, and its plaid index no more than 0.1
above the DEM's. Five landscapes and pixel sizes: a 1 m LiDAR DEM, Jacksboro (83 m, UTM), the Grand Canyon
(62 m, UTM), Carrizo (2 m LiDAR) and Vancouver Island (2.4 km, UTM, with bathymetry); three have nodata at
the edges. Three have heavy-tailed increments (kappa near 0.5-0.6 at one pixel): their likes meet the
targets with the intermittent amplitude (generation.intermittency), which ``intermittency="auto"`` turns on
there and not on the LiDAR DEM or Jacksboro; the Grand Canyon and Carrizo need an anisotropic two-regime
model (aniso-break, cfbs-break), which the model choice picks.
"""

import numpy as np
import pytest
from real_dems import carrizo_grid, grand_canyon_utm, jacksboro_tif, lidar_dem_path, topobathy_utm

import anisoterrain as at


def _slopes(h, dx, dy):
    gy, gx = np.gradient(h, dy, dx)
    s = np.degrees(np.arctan(np.hypot(gx, gy)))
    return s[np.isfinite(s)]


def _semivariogram(h, lags):
    out = []
    for k in lags:
        a, b = (h[:, k:] - h[:, :-k]) ** 2, (h[k:] - h[:-k]) ** 2
        a, b = a[np.isfinite(a)], b[np.isfinite(b)]
        out.append(0.5 * (a.sum() + b.sum()) / (a.size + b.size))
    return np.array(out)


def _hypsometric(h):
    v = h[np.isfinite(h)]
    return (v.mean() - v.min()) / (v.max() - v.min())


def _check_likes(grid, intermittent=False):
    from anisoterrain.analysis.plaid import plaid_index

    h = np.asarray(grid.heights, dtype=float)
    dx, dy = grid.pixel_size
    lags = np.arange(1, min(h.shape) // 10 + 1)
    slopes, vg, hi, plaid = _slopes(h, dx, dy), _semivariogram(h, lags), _hypsometric(h), plaid_index(h)
    from anisoterrain.workflows.like import like_fit

    fitted = like_fit(grid)  # generate_like's own default fit, once for the five seeds
    for seed in range(5):
        new = at.generate_like(grid, fitted, seed=seed, dtype="float64")
        z = new.values
        s = _slopes(z, dx, dy)
        assert abs(s.mean() / slopes.mean() - 1) < 0.15, (seed, s.mean(), slopes.mean())
        assert abs(np.percentile(s, 90) / np.percentile(slopes, 90) - 1) < 0.15, seed
        ratio = _semivariogram(z, lags) / vg
        assert np.all(np.abs(ratio - 1) < 0.25), (seed, ratio.round(2))
        assert abs(_hypsometric(z) - hi) < 0.05, seed
        assert plaid_index(z) <= plaid + 0.1, seed
        on = "on (auto)" if intermittent else "off (auto)"
        assert new.attrs["intermittency"] == on, new.attrs["intermittency"]
        assert new.attrs["amplitude"] == "fitted, centred on the DEM's semivariogram"


@pytest.mark.slow
def test_like_of_the_lidar_dem():
    from anisoterrain.grid import as_grid

    _check_likes(as_grid(lidar_dem_path()))


@pytest.mark.slow
def test_like_of_jacksboro_in_utm(tmp_path):
    from anisoterrain.grid import as_grid
    from anisoterrain.io import read_dem, reproject

    grid = as_grid(reproject(read_dem(jacksboro_tif(tmp_path)), "utm"))
    assert grid.missing.any()  # the reprojection leaves nodata at the edges
    _check_likes(grid)


@pytest.mark.slow
def test_like_of_vancouver_island_with_intermittent_roughness():
    grid = topobathy_utm()
    assert grid.missing.any()
    _check_likes(grid, intermittent=True)


@pytest.mark.slow
def test_like_of_the_grand_canyon():
    from anisoterrain.grid import as_grid

    grid = as_grid(grand_canyon_utm())
    assert grid.missing.any()
    _check_likes(grid, intermittent=True)


@pytest.mark.slow
def test_like_of_carrizo():
    _check_likes(carrizo_grid(), intermittent=True)


def _kappa_1px(h):
    """(pi/2) (E|df|)^2 / E[df^2] at one pixel along rows and columns: 1 for Gaussian increments."""
    d = np.concatenate([np.ravel(h[:, 1:] - h[:, :-1]), np.ravel(h[1:] - h[:-1])])
    d = d[np.isfinite(d)]
    return np.pi / 2 * np.mean(np.abs(d)) ** 2 / np.mean(d * d)


def test_heavy_tailed_dems_are_told_apart(tmp_path):
    """What ``intermittency="auto"`` turns on: E|X| = sqrt(2/pi) sd(X) for a Gaussian X, so kappa is 1 for
    Gaussian increments (an exact fBm reads within 0.03 of it); the Grand Canyon and Carrizo read below 0.7,
    the LiDAR DEM and Jacksboro above 0.9."""
    from anisoterrain.grid import as_grid
    from anisoterrain.io import read_dem, reproject

    fbm = at.generate(at.FBS(0.7), 257, seed=4, method="stein", dtype="float64").values
    assert abs(_kappa_1px(fbm) - 1) < 0.03
    for grid in (as_grid(grand_canyon_utm()), carrizo_grid()):
        assert _kappa_1px(np.asarray(grid.heights, dtype=float)) < 0.7
    for grid in (as_grid(lidar_dem_path()), as_grid(reproject(read_dem(jacksboro_tif(tmp_path)), "utm"))):
        assert _kappa_1px(np.asarray(grid.heights, dtype=float)) > 0.9
