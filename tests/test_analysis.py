"""The directional fractal-exponent estimator (eq 6-9), its kernel, and the anisotropy index (eq 18).

Validation tolerances come from the estimator's measured sampling spread on exact fields
(docs/analysis.md): on one 1025^2 exact fBm the mean of the 24 H values scatters from field to
field with a standard deviation of about 0.008 for H <= 0.5 and 0.02 for H = 0.7; on one
exact CFBS each H(theta) scatters by about 0.03 (the field is a sum of two 1-D paths, so it
holds only ~1000 independent increments per lag). Averaging n fields divides those by sqrt(n).
"""

from __future__ import annotations

import doctest
import json
import math

import numpy as np
import pytest
import xarray as xr

import anisoterrain as at
import anisoterrain.analysis.directional as an
from anisoterrain._shared import _core
from anisoterrain.analysis import anisotropy_index, directional_hurst, is_anisotropic

PAPER_AZIMUTHS = np.arange(24) * 15.0


def rough(shape, seed, holes=0.0, dtype=np.float64):
    """A rough test surface (cumulative sums of normals) with a fraction of NaN holes."""
    normals = _core.normals(seed, 77, (0, 0, shape[0], shape[1]), 2)
    f = np.cumsum(np.cumsum(normals[..., 0], 0), 1) * 0.01 + normals[..., 0]
    if holes:
        f[normals[..., 1] > np.quantile(normals[..., 1], 1 - holes)] = np.nan
    return f.astype(dtype)


# --- the kernel ----------------------------------------------------------------------------


@pytest.mark.parametrize("moment", [1, 2])
@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_kernel_matches_numpy_reference(dtype, moment):
    f = rough((67, 90), seed=1, holes=0.05, dtype=dtype)
    f[10, :] = np.inf  # one row of non-finite values: missing as well
    lags = np.array([[1, 0], [0, 1], [4, 1], [-3, 5], [5, -3], [-1, -1], [40, 0], [0, 60], [89, 66]])
    sums, counts = _core.increment_sums(f, lags, moment=moment)
    ref_sums, ref_counts = an.numpy_increment_sums(f, lags, moment=moment)
    np.testing.assert_array_equal(counts, ref_counts)
    np.testing.assert_allclose(sums, ref_sums, rtol=1e-12)
    assert counts[-1] == np.count_nonzero(np.isfinite(f[0, 0]) & np.isfinite(f[66, 89]))


def test_kernel_views_threads_and_errors():
    f = rough((80, 70), seed=2, holes=0.02)
    lags = np.array([[2, 1], [-5, 3], [0, 7]])
    base = _core.increment_sums(f, lags)
    # A non-contiguous view gives the same result as its contiguous copy.
    view = np.asarray(rough((160, 70), seed=2, holes=0.02))[::2]
    np.testing.assert_array_equal(_core.increment_sums(view, lags)[0], _core.increment_sums(view.copy(), lags)[0])
    for threads in (1, 2, 3):
        again = _core.increment_sums(f, lags, threads=threads)
        np.testing.assert_array_equal(again[0], base[0])  # same bits
        np.testing.assert_array_equal(again[1], base[1])
    with pytest.raises(ValueError, match="lag must be inside"):
        _core.increment_sums(f, np.array([[70, 0]]))
    with pytest.raises(ValueError, match="non-zero"):
        _core.increment_sums(f, np.array([[0, 0]]))
    with pytest.raises(TypeError, match="float32 or float64"):
        _core.increment_sums(np.ones((9, 9), dtype=np.int32), lags)
    with pytest.raises(TypeError, match="int64"):
        _core.increment_sums(f, lags.astype(float))
    with pytest.raises(ValueError, match=r"shape \(n, 2\)"):
        _core.increment_sums(f, np.ones((2, 3), dtype=np.int64))
    for call in (_core.increment_sums, lambda *a, **k: _core.block_increment_sums(*a, 8, **k)):
        with pytest.raises(at.AnisoterrainError, match="^moment must be 1 or 2, got 3$"):
            call(f, lags, moment=3)
    with pytest.raises(at.AnisoterrainError, match="moment must be one of 1, 2, got 3"):
        an.EstimatorSpec(moment=3)


def test_squared_increments_are_the_variogram_of_a_direct_count():
    """moment=2 sums (b - a)^2 over the same pairs as moment=1, whatever the path: the lattice (checked
    against plain NumPy above), the interpolated one on a plane (every increment exactly a dx + b dy,
    its square exactly so), the blocks (adding up to the whole) and second-order increments."""
    rows, cols = 40, 50
    y, x = np.mgrid[0:rows, 0:cols].astype(float)
    plane = 0.7 * x - 1.3 * y
    offsets = np.array([[2.5, 0.25], [-3.75, 1.5], [0.0, -6.5], [10.2, 7.9]])
    sums, counts = _core.increment_sums(plane, offsets, interpolate=True, moment=2)
    np.testing.assert_allclose(sums / counts, (0.7 * offsets[:, 0] - 1.3 * offsets[:, 1]) ** 2, rtol=1e-12)
    f = rough((70, 61), seed=4, holes=0.05)
    lags = np.array([[1, 0], [3, -2], [0, 5]], dtype=np.int64)
    whole, n = _core.increment_sums(f, lags, moment=2)
    blocks, nb = _core.block_increment_sums(f, lags, 16, moment=2)
    np.testing.assert_allclose(blocks.sum(axis=(0, 1)), whole, rtol=1e-12)
    np.testing.assert_array_equal(nb.sum(axis=(0, 1)), n)
    real = np.array([[2.5, 1.25], [-4.5, 0.5]])
    whole, n = _core.increment_sums(f, real, interpolate=True, moment=2)
    blocks, nb = _core.block_increment_sums(f, real, 16, interpolate=True, moment=2)
    np.testing.assert_allclose(blocks.sum(axis=(0, 1)), whole, rtol=1e-12)
    np.testing.assert_array_equal(nb.sum(axis=(0, 1)), n)
    sums2, counts2 = an.numpy_increment_sums2(f, [(2, -3)], moment=2)
    d = f[:-6, 4:] - 2 * f[3:-3, 2:-2] + f[6:, :-4]
    assert counts2[0] == np.count_nonzero(np.isfinite(d)) and sums2[0] == pytest.approx(np.nansum(d * d))


@pytest.mark.parametrize("mode", ["lattice", "interpolate"])
def test_gaussian_fields_give_the_same_h_with_either_moment(mode):
    """Exact fBm (H 0.5, 8 fields of 257^2, Gaussian increments): E|df| = sqrt(2 E[df^2] / pi) at every lag, so
    the madogram and the variogram have the same slope; their per-field difference of the 8-direction mean H
    averages to 0 within 3 standard errors of its own spread over the fields."""
    diffs = []
    for seed in range(8):
        dem = at.generate(at.FBS(0.5), 257, seed=seed, method="stein", dtype="float64")
        two, one = (directional_hurst(dem, directions=8, mode=mode, moment=q) for q in (2, 1))
        assert (two.moment, one.moment) == (2, 1)
        diffs.append(two.hurst.mean() - one.hurst.mean())
    diffs = np.array(diffs)
    assert abs(diffs.mean()) <= 3 * diffs.std(ddof=1) / math.sqrt(diffs.size), diffs


def test_interpolated_kernel():
    # On a plane every bilinear interpolation is exact: E|df| = |a dx + b dy|.
    rows, cols = 40, 50
    y, x = np.mgrid[0:rows, 0:cols].astype(float)
    plane = 0.7 * x - 1.3 * y
    offsets = np.array([[2.5, 0.25], [-3.75, 1.5], [0.0, -6.5], [10.2, 7.9]])
    sums, counts = _core.increment_sums(plane, offsets, interpolate=True)
    np.testing.assert_allclose(sums / counts, np.abs(0.7 * offsets[:, 0] - 1.3 * offsets[:, 1]), rtol=1e-12)
    expect = [(rows - int(math.ceil(abs(dy)))) * (cols - int(math.ceil(abs(dx)))) for dx, dy in offsets]
    np.testing.assert_array_equal(counts, expect)
    # Integer offsets read no neighbour: exactly the lattice kernel, also next to holes.
    f = rough((30, 31), seed=3, holes=0.1)
    ints = np.array([[3, 1], [-2, 4], [0, 9]])
    lattice = _core.increment_sums(f, ints)
    interp = _core.increment_sums(f, ints.astype(float), interpolate=True)
    np.testing.assert_array_equal(lattice[0], interp[0])
    np.testing.assert_array_equal(lattice[1], interp[1])


# --- lattice directions --------------------------------------------------------------------


def test_lattice_directions_of_the_paper_azimuths():
    expect = {0: (1, 0), 15: (4, 1), 30: (5, 3), 45: (1, 1), 60: (3, 5), 75: (1, 4), 90: (0, 1), 105: (-1, 4)}
    for az, vec in expect.items():
        assert tuple(an.lattice_direction(az)) == vec
        assert tuple(an.lattice_direction(az + 180)) == (-vec[0], -vec[1])
    for az in PAPER_AZIMUTHS:
        v = an.lattice_direction(az)
        assert math.gcd(int(v[0]), int(v[1])) == 1
        error = (math.degrees(math.atan2(v[1], v[0])) - az + 180) % 360 - 180
        assert abs(error) <= an.DEFAULT_ANGLE_TOLERANCE + 1e-9
        # Shortest: no primitive vector shorter than v is within the tolerance.
        assert np.hypot(*v) <= np.hypot(5, 3) + 1e-12


def test_lattice_directions_in_metric_space():
    transform = np.diag([3.0, -1.0])  # 3 m columns, 1 m rows, y decreasing with the row
    for az in (0.0, 20.0, 45.0, 90.0, 135.0, 250.0):
        v = an.lattice_direction(az, transform)
        world = transform @ v
        error = (math.degrees(math.atan2(world[1], world[0])) - az + 180) % 360 - 180
        assert abs(error) <= 1.0 + 1e-9
    assert tuple(an.lattice_direction(45.0, transform)) == (1, -3)


def test_angle_tolerance_changes_h_by_less_than_0_01_for_the_paper_models():
    """Why 1 degree: at the 24 paper azimuths the lattice vectors' own azimuths change the
    predicted H of the paper's CFBS models by less than 0.01 (at most 0.005)."""
    vector_az = np.array([math.degrees(math.atan2(*an.lattice_direction(a)[::-1])) for a in PAPER_AZIMUTHS])
    lags = an.default_lags((1025, 1025))
    for model in (at.CFBS(0.3, 0.6, rho=0.8), at.CFBS(0.4, 0.8, rho=0.8), at.CFBS(0.3, 0.6), at.CFBS(0.4, 0.8)):
        for reference in (64.0, 1024.0):
            exact = model.predicted_hurst(PAPER_AZIMUTHS, lags, reference)
            used = model.predicted_hurst(vector_az, lags, reference)
            assert np.max(np.abs(exact - used)) < 0.01


def test_default_lags():
    lags = an.default_lags((1025, 1025), (2.0, 2.0))
    assert lags[0] == 2.0 and lags[-1] == pytest.approx(2.0 * 1025 / 16)
    np.testing.assert_allclose(np.diff(np.log2(lags[:-1])), 0.5)
    assert an.default_lags((257, 300))[-1] == 32.0  # the floor of 32 pixels
    assert an.default_lags((40, 40))[-1] == 20.0  # at most half the side


# --- exact answers -------------------------------------------------------------------------


#: The mean absolute increment the estimator reports for increments that are all +-g (a plane's): g for the
#: madogram (moment 1); sqrt(2 g^2 / pi) = g sqrt(2 / pi) for the variogram's Gaussian equivalent (moment 2).
CONSTANT_INCREMENT_SCALE = {1: 1.0, 2: math.sqrt(2 / math.pi)}


@pytest.mark.slow
@pytest.mark.parametrize("moment", [1, 2])
@pytest.mark.parametrize("mode", ["primitive", "interpolate"])
def test_plane_has_h_one_and_c_its_gradient(mode, moment):
    """f = a x + b y: E|f(x + d) - f(x)| = |a dx + b dy| = ell |a cos t + b sin t|, exactly H = 1
    (C times sqrt(2 / pi) with the variogram: :data:`CONSTANT_INCREMENT_SCALE`)."""
    rows, cols = 90, 100
    y, x = np.mgrid[0:rows, 0:cols].astype(float)
    a, b = 0.5, -0.2
    r = directional_hurst(a * x + b * y, directions=12, mode=mode, moment=moment)
    t = np.radians(r.vector_azimuth)
    np.testing.assert_allclose(r.hurst, 1.0, atol=1e-9)
    gradient = np.abs(a * np.cos(t) + b * np.sin(t))
    np.testing.assert_allclose(r.C, gradient * CONSTANT_INCREMENT_SCALE[moment], rtol=1e-9)
    np.testing.assert_allclose(r.r2, 1.0, atol=1e-9)
    np.testing.assert_allclose(r.sigma, r.C * math.sqrt(2 * math.pi) / 2)
    np.testing.assert_allclose(r.D, 3 - r.hurst)
    assert r.units == "pixel"


def test_world_azimuths_of_a_north_up_dem():
    """Azimuths are in world coordinates: a DEM rising to the east only (f = 3 x) has no relief
    at 90 deg (H undefined: NaN) whatever the row order, and C = 3 m/m at 0 deg (madogram; the
    variogram's Gaussian equivalent is 3 sqrt(2 / pi))."""
    rows, cols = 60, 64
    x = np.arange(cols) * 2.0
    y = 1000.0 - np.arange(rows) * 2.0  # north-up: y decreasing with the row
    heights = np.broadcast_to(3.0 * x, (rows, cols)).copy()
    dem = xr.DataArray(heights, dims=("y", "x"), coords={"y": y, "x": x})
    r = directional_hurst(dem, directions=[0.0, 90.0, 60.0], mode="primitive")
    assert r.units == "m" and r.pixel_size == (2.0, 2.0)
    assert r.hurst[0] == pytest.approx(1.0) and r.C[0] == pytest.approx(3.0 * CONSTANT_INCREMENT_SCALE[2])
    assert directional_hurst(dem, directions=[0.0], mode="primitive", moment=1).C[0] == pytest.approx(3.0)
    assert math.isnan(r.hurst[1]) and np.all(r.mean_abs[1] == 0)
    # 60 deg (north-east) in the world is (3, -5) in pixels of a north-up raster.
    assert tuple(r.lag_vectors[2][0]) == (3, -5)
    world = r.world_lag_vectors()[2][0]
    assert math.degrees(math.atan2(world[1], world[0])) == pytest.approx(60.0, abs=1.0)


def test_flipping_rows_with_their_coordinates_changes_nothing():
    dem = at.generate(at.CFBS(0.3, 0.6), 129, seed=4, method="exact", dtype="float64")
    flipped = dem.isel(y=slice(None, None, -1))
    a, b = directional_hurst(dem), directional_hurst(flipped)
    np.testing.assert_allclose(a.hurst, b.hurst, rtol=0, atol=1e-12)
    np.testing.assert_allclose(a.C, b.C, rtol=1e-12)
    for va, vb in zip(a.world_lag_vectors(), b.world_lag_vectors()):
        np.testing.assert_allclose(va, vb)


def test_theta_and_theta_plus_180_share_the_statistic():
    r = directional_hurst(rough((100, 100), seed=5), directions=24)
    for k in range(12):
        assert r.hurst[k] == r.hurst[k + 12] and r.C[k] == r.C[k + 12]
        np.testing.assert_array_equal(r.lag_vectors[k + 12], -r.lag_vectors[k])
        np.testing.assert_array_equal(r.lags[k + 12], r.lags[k])


def test_lattice_lags_are_multiples_with_their_true_length():
    r = directional_hurst(rough((200, 200), seed=6), directions=[30.0], pixel_size=2.0, mode="primitive")
    vectors, lengths = r.lag_vectors[0], r.lags[0]
    k = vectors[:, 0] // 5
    np.testing.assert_array_equal(vectors, k[:, None] * np.array([5, 3]))
    np.testing.assert_allclose(lengths, 2.0 * k * math.hypot(5, 3))
    assert len(np.unique(k)) == len(k) >= 4


# --- inputs --------------------------------------------------------------------------------


def test_pixel_size_scales_lags_and_c_not_h():
    f = rough((120, 120), seed=7)
    px = directional_hurst(f, directions=8)
    m = directional_hurst(f, directions=8, pixel_size=2.5)
    da = directional_hurst(
        xr.DataArray(f, dims=("y", "x"), coords={"y": np.arange(120) * 2.5, "x": np.arange(120) * 2.5}), directions=8
    )
    np.testing.assert_allclose(m.hurst, px.hurst, atol=1e-12)
    np.testing.assert_allclose(da.hurst, px.hurst, atol=1e-12)
    # log C_m = log C_px - H log 2.5 (the same line, its x axis in meters).
    np.testing.assert_allclose(m.C, px.C * 2.5 ** (-px.hurst), rtol=1e-10)
    assert (px.units, m.units, da.units) == ("pixel", "m", "m")


def test_non_square_pixels():
    f = rough((150, 100), seed=8)
    dem = xr.DataArray(f, dims=("y", "x"), coords={"y": np.arange(150) * 1.0, "x": np.arange(100) * 2.0})
    r = directional_hurst(dem, directions=[0.0, 45.0, 90.0], mode="primitive")
    assert r.pixel_size == (2.0, 1.0)
    assert tuple(r.lag_vectors[1][0]) == (1, 2)  # (2 m, 2 m): exactly 45 degrees
    np.testing.assert_allclose(r.lags[0], 2.0 * r.lag_vectors[0][:, 0])
    np.testing.assert_allclose(r.lags[1], np.hypot(2.0 * r.lag_vectors[1][:, 0], r.lag_vectors[1][:, 1]))
    assert r.lags[2][0] == 1.0


def test_geographic_dem_gets_meters_at_its_central_latitude():
    # Known WGS84 values: one degree of latitude is 110574.3 m at the equator, 111132.0 m at 45 deg;
    # one degree of longitude 111319.5 m at the equator, 78846.8 m at 45 deg.
    assert an.meters_per_degree(0.0) == pytest.approx((111319.49, 110574.27), abs=0.05)
    assert an.meters_per_degree(45.0) == pytest.approx((78846.81, 111131.75), abs=0.05)
    step = 1 / 3600
    lat = 44.95 + np.arange(101) * step  # central latitude 44.9638...
    lon = 7.0 + np.arange(90) * step
    dem = xr.DataArray(rough((101, 90), seed=9), dims=("lat", "lon"), coords={"lat": lat, "lon": lon})
    r = directional_hurst(dem, directions=4)
    east, north = an.meters_per_degree(float(lat.mean()))
    assert r.pixel_size == pytest.approx((east * step, north * step), rel=1e-9)
    assert r.units == "m"
    units = xr.DataArray(
        dem.values,
        dims=("y", "x"),
        coords={"y": ("y", lat, {"units": "degrees_north"}), "x": ("x", lon, {"units": "degrees_east"})},
    )
    assert directional_hurst(units, directions=4).pixel_size == r.pixel_size
    with pytest.raises(ValueError, match="dims \\(latitude, longitude\\)"):
        directional_hurst(dem.transpose("lon", "lat"))


def test_geographic_geotiff(tmp_path):
    import rasterio
    from rasterio.transform import Affine

    step = 1 / 3600  # one arc-second, north-up, centred at 60 N
    f = rough((90, 80), seed=15).astype(np.float32)
    path = tmp_path / "geo.tif"
    with rasterio.open(
        path,
        "w",
        driver="GTiff",
        width=80,
        height=90,
        count=1,
        dtype="float32",
        crs="EPSG:4326",
        transform=Affine(step, 0.0, 10.0, 0.0, -step, 60.0 + 45 * step),
    ) as dst:
        dst.write(f, 1)
    r = directional_hurst(path, directions=4)
    east, north = an.meters_per_degree(60.0)
    assert r.pixel_size == pytest.approx((east * step, north * step), rel=1e-6)
    assert r.pixel_size[0] == pytest.approx(15.5, abs=0.1)  # cos 60 deg: about half of 30.9 m


def test_missing_values_are_masked_not_averaged(tmp_path):
    f = rough((100, 110), seed=10)
    holes = f.copy()
    holes[20:30, 40:55] = np.nan
    r = directional_hurst(holes, directions=8)
    masked = directional_hurst(np.ma.masked_invalid(holes), directions=8)
    np.testing.assert_array_equal(r.hurst, masked.hurst)
    # Pair counts drop by exactly the pairs touching the hole.
    full = directional_hurst(f, directions=8)
    assert all(np.all(a < b) for a, b in zip(r.pair_count, full.pair_count))
    lags = np.concatenate(r.lag_vectors[:4])
    _, expect = an.numpy_increment_sums(holes, lags)
    np.testing.assert_array_equal(np.concatenate(r.pair_count[:4]), expect)


def test_geotiff_with_nodata(tmp_path):
    import rasterio
    from rasterio.transform import Affine

    f = rough((80, 90), seed=11).astype(np.float32)
    f[5:9, 10:14] = -9999.0
    path = tmp_path / "dem.tif"
    with rasterio.open(
        path,
        "w",
        driver="GTiff",
        width=90,
        height=80,
        count=1,
        dtype="float32",
        nodata=-9999.0,
        crs="EPSG:32633",
        transform=Affine(2.0, 0.0, 500000.0, 0.0, -2.0, 4000000.0),
    ) as dst:
        dst.write(f, 1)
    r = directional_hurst(path, directions=8)
    # The file is north-up; as an array with y increasing, its rows are reversed.
    expect = np.where(f == -9999.0, np.nan, f)[::-1]
    ref = directional_hurst(expect, directions=8, pixel_size=2.0)
    np.testing.assert_allclose(r.hurst, ref.hurst, atol=1e-12)
    assert r.units == "m" and r.pixel_size == (2.0, 2.0)
    np.testing.assert_array_equal(np.concatenate(r.pair_count), np.concatenate(ref.pair_count))


def test_npy_and_png_files(tmp_path):
    from anisoterrain.io import write_dem

    dem = at.generate(at.FBS(0.5), 129, seed=12, method="stein", dtype="float64", relief=500.0)
    base = directional_hurst(dem)
    write_dem(tmp_path / "d.npy", dem)
    np.testing.assert_allclose(directional_hurst(str(tmp_path / "d.npy")).hurst, base.hurst, atol=1e-12)
    write_dem(tmp_path / "d.png", dem)
    png = directional_hurst(tmp_path / "d.png")
    # 16-bit quantisation of a 500 m relief: steps of 7.6 mm, uniform error sd 2.2 mm, far
    # below the 1-pixel mean increment (~0.3 m here): H moves by < 0.01.
    assert png.units == "m"
    np.testing.assert_allclose(png.hurst, base.hurst, atol=0.01)


# --- errors ---------------------------------------------------------------------------------


def test_errors():
    f = rough((100, 100), seed=13)
    with pytest.raises(ValueError, match="2-D"):
        directional_hurst(np.zeros((4, 4, 4)))
    with pytest.raises(ValueError, match="2-D"):
        directional_hurst(np.zeros(50))
    with pytest.raises(ValueError, match="no finite height"):
        directional_hurst(np.full((50, 50), np.nan))
    with pytest.raises(ValueError, match="too small for the lags"):
        directional_hurst(f[:8, :8])
    with pytest.raises(ValueError, match=r"lags \[150.0\] pixel do not fit"):
        directional_hurst(f, lags=[1, 2, 4, 150], directions=[0.0])
    with pytest.raises(ValueError, match="lags must be lengths > 0"):
        directional_hurst(f, lags=[0, 1, 2])
    with pytest.raises(ValueError, match="lags must be lengths > 0"):
        directional_hurst(f, lags=[1, np.nan, 2])
    with pytest.raises(ValueError, match="mode must be one of"):
        directional_hurst(f, mode="fft")
    with pytest.raises(ValueError, match="directions must be"):
        directional_hurst(f, directions=0)
    with pytest.raises(ValueError, match="directions must be"):
        directional_hurst(f, directions=2.5)
    for bad in (-1, (1, 2, 3), "x", np.ones((2, 2))):
        with pytest.raises(ValueError, match="pixel_size must be"):
            directional_hurst(f, pixel_size=bad)
    with pytest.raises(ValueError, match="angle_tolerance"):
        directional_hurst(f, angle_tolerance=0)
    with pytest.raises(ValueError, match="dem must hold numbers"):
        directional_hurst(np.array([["a"] * 20] * 20))
    # A lag with no pair of present points.
    sparse = np.full((60, 60), np.nan)
    sparse[::7, ::7] = 1.0
    with pytest.raises(ValueError, match="no pair of present points"):
        directional_hurst(sparse, directions=[0.0], lags=[1, 7, 14])
    with pytest.raises(ValueError, match="evenly spaced"):
        directional_hurst(xr.DataArray(f, dims=("y", "x"), coords={"y": np.arange(100) ** 1.5, "x": np.arange(100)}))


def test_anisotropy_index_and_verdict():
    assert anisotropy_index([0.3, 0.6, 0.45]) == pytest.approx(0.3 / 0.45)
    assert anisotropy_index(np.full(24, 0.35)) == 0.0
    per_seed = anisotropy_index(np.array([[0.3, 0.6], [0.5, 0.5]]))
    np.testing.assert_allclose(per_seed, [0.3 / 0.45, 0.0])
    assert is_anisotropic(0.774) and not is_anisotropic(0.254) and not is_anisotropic(0.5)
    assert is_anisotropic(0.3, threshold=0.2)
    np.testing.assert_array_equal(is_anisotropic([0.1, 0.9]), [False, True])
    assert math.isnan(anisotropy_index([0.3, np.nan]))
    with pytest.raises(ValueError, match="at least one direction"):
        anisotropy_index([])
    with pytest.raises(ValueError, match="mean 0"):
        anisotropy_index([-0.1, 0.1])
    with pytest.raises(ValueError, match="threshold"):
        is_anisotropic(0.3, threshold=-1)


def test_to_dict_is_plain_json():
    r = directional_hurst(rough((100, 100), seed=14), directions=6)
    d = r.to_dict()
    text = json.dumps(d, allow_nan=False)
    back = json.loads(text)
    assert back["azimuth_deg"] == [0.0, 60.0, 120.0, 180.0, 240.0, 300.0]
    assert back["hurst"] == pytest.approx(r.hurst.tolist())
    assert back["V"] == pytest.approx(r.V)
    assert len(back["lags"]) == 6 and back["lag_vectors"][0][0] == [1, 0]
    assert {"C", "sigma", "D", "r2", "stderr", "mean_abs", "pair_count", "units", "mode"} <= set(back)


def test_docstring_examples():
    result = doctest.testmod(an, optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0


# --- validation on exact fields -------------------------------------------------------------


@pytest.mark.slow
@pytest.mark.parametrize("hurst, seeds", [(0.2, 1), (0.35, 1), (0.5, 4), (0.7, 8)])
def test_exact_fbm_mean_h_and_isotropy(hurst, seeds):
    """Stein's exact fBm, 1025^2: the mean of the 24 H within 0.03 of the truth, V well below 0.5.

    Measured spread of that mean from field to field (10 fields each, default lags): sd 0.006
    (H = 0.2), 0.008 (0.35), 0.016 (0.5), 0.021 (0.7), with |bias| < 0.01. Averaging `seeds`
    fields leaves >= 3.5 sd of margin in every case. V per field stayed below 0.21 over 10
    fields for every H: 0.35 leaves a margin and is still "well below 0.5"."""
    means = []
    for seed in range(seeds):
        dem = at.generate(at.FBS(hurst), 1025, seed=seed, method="stein")
        r = directional_hurst(dem)
        means.append(r.hurst.mean())
        assert r.V < 0.35, (seed, r.V)
        assert not is_anisotropic(r.V)
        assert np.all(r.r2 > 0.95)
    assert abs(np.mean(means) - hurst) < 0.03, means


@pytest.mark.slow
def test_exact_cfbs_matches_the_prediction():
    """Exact CFBS (rho = 0, Davies-Harte axes), 513^2, 32 fields: the field-averaged H(theta)
    within 0.05 of ``predicted_hurst`` at the estimator's own lag vectors, at every azimuth,
    and V of that curve within 0.1 of the predicted V.

    Measured on one field: sd of each H(theta) about 0.05 at 513^2 and a bias within +-0.02
    (log of a mean, Jensen). Over 8 disjoint blocks of 16 fields the largest error of the mean
    curve was 0.008-0.052 and V within 0.05 of the prediction; 32 fields divide the spread by
    a further sqrt(2). V of a single field scatters by 0.16 and is biased upward by its
    max - min, hence the averaged curve."""
    for model in (at.CFBS(0.3, 0.6), at.CFBS(0.4, 0.8, p=0.4)):
        hurst = []
        for seed in range(32):
            dem = at.generate(model, 513, seed=seed, method="exact")
            r = directional_hurst(dem)
            hurst.append(r.hurst)
        reference = dem.attrs["reference_length_m"] / dem.attrs["pixel_size"]  # in pixels
        predicted = model.predicted_hurst(r.azimuth, r.lag_vectors, reference_length=reference)
        mean = np.mean(hurst, axis=0)
        assert np.max(np.abs(mean - predicted)) < 0.05, np.round(mean - predicted, 3)
        assert abs(anisotropy_index(mean) - anisotropy_index(predicted)) < 0.1
        assert anisotropy_index(predicted) > 0.5  # the prediction itself is "anisotropic"
        # The same prediction from the world-frame vectors in meters.
        world = model.predicted_hurst(
            r.azimuth, r.world_lag_vectors(), reference_length=dem.attrs["reference_length_m"]
        )
        np.testing.assert_allclose(world, predicted, atol=1e-12)


def test_interpolation_smoothing_is_corrected():
    """Bilinear interpolation smooths: on rough exact fBm (H = 0.2) interpolate mode measured
    +0.028 above the truth before its smoothing correction (docs/analysis.md). With the
    correction (exact for a Gaussian fBm) and lags from 3 pixels it is as unbiased as lattice
    mode: the sd of a 24-mean is 0.01 per 513^2 field, so 0.015 on a 3-field mean is > 2.5 sd."""
    lattice, interp = [], []
    for seed in range(3):
        dem = at.generate(at.FBS(0.2), 513, seed=seed, method="stein")
        lattice.append(directional_hurst(dem).hurst.mean())
        interp.append(directional_hurst(dem, mode="interpolate").hurst.mean())
    assert abs(np.mean(lattice) - 0.2) < 0.015
    assert abs(np.mean(interp) - 0.2) < 0.015


def test_smoothing_factor_matches_a_hand_derived_case():
    """Halfway between two lattice points along x, f~ - f(0) = (f(1) - f(0)) / 2 has variance
    1/4 for a unit fBm, against |0.5|^(2H) on the line: rho = 0.5 / 0.5^H."""
    for hurst in (0.2, 0.5, 0.9):
        rho = an.smoothing_factor(np.array([[0.5, 0.0], [3.0, 0.0]]), np.eye(2), hurst)
        np.testing.assert_allclose(rho, [0.5 / 0.5**hurst, 1.0], rtol=1e-12)


# --- one lag window for every direction (lattice mode) --------------------------------------


def test_every_direction_shares_one_lag_window():
    """Lattice mode: per target length (4 per octave) every azimuth gets an integer vector within
    a factor 2 ** (1/8) of it and within max(1 deg, 1 px / length) of its direction, or its own
    lattice vector's multiple within half an octave, so all directions are fitted over the same
    targets (a direction may use one vector for two targets: counts differ by the repeats)."""
    r = directional_hurst(rough((1025, 1025), seed=16), directions=24)
    counts = [len(l) for l in r.lags]
    assert min(counts) >= 14 and max(counts) - min(counts) <= 2
    shortest = np.array([l.min() for l in r.lags])
    longest = np.array([l.max() for l in r.lags])
    assert shortest.min() == 1.0 and shortest.max() <= math.sqrt(2) + 1e-9
    assert np.all(np.abs(np.log2(longest / np.exp(np.log(longest).mean()))) <= 2 * 0.125 + 1e-9)
    assert longest.min() >= 60
    for az, vectors, l in zip(r.azimuth, r.lag_vectors, r.lags):
        assert np.issubdtype(vectors.dtype, np.integer)
        np.testing.assert_allclose(np.hypot(vectors[:, 0], vectors[:, 1]), l)
        error = np.abs((np.degrees(np.arctan2(vectors[:, 1], vectors[:, 0])) - az + 180) % 360 - 180)
        assert np.all(error <= np.maximum(1.0, np.degrees(1.0 / l)) + 1e-9)
        if az % 45 == 0:  # a direction the lattice resolves at one or two pixels: never mixed
            assert np.all(error < 1e-9), (az, vectors)


def test_plane_in_lattice_mode_matches_its_vectors():
    """A plane f = a x + b y has E|df| = |a dx + b dy| exactly; with the direction of the lattice
    vectors varying with the lag, H is the slope of log |a dx + b dy| on log |d| over them."""
    rows, cols = 90, 100
    y, x = np.mgrid[0:rows, 0:cols].astype(float)
    a, b = 0.5, -0.2
    r = directional_hurst(a * x + b * y, directions=12)
    for k, v in enumerate(r.lag_vectors):
        exact = np.abs(a * v[:, 0] + b * v[:, 1]) * CONSTANT_INCREMENT_SCALE[r.moment]
        np.testing.assert_allclose(r.mean_abs[k], exact, rtol=1e-9)
        slope = np.polyfit(np.log(np.hypot(v[:, 0], v[:, 1])), np.log(exact), 1)[0]
        assert r.hurst[k] == pytest.approx(slope, abs=1e-9)


def test_smooth_below_rough_above_is_isotropic():
    """An isotropic field smooth below a few pixels and rough above (exact fBm H = 0.25 blurred by a
    Gaussian of 2 px): one lag window for every direction keeps V small (measured 0.03-0.05 on
    three fields), where multiples of one primitive vector per direction give 0.35-0.40 (the
    off-axis directions start at 4-6 px, in the rough regime, the axes at 1 px, in the smooth one)."""
    from scipy.ndimage import gaussian_filter

    for seed in (20, 21):
        dem = at.generate(at.FBS(0.25), 1025, seed=seed, method="stein", dtype="float64")
        blurred = gaussian_filter(dem.values, 2.0, mode="nearest")
        r = directional_hurst(blurred)
        assert r.V < 0.15, r.V
        assert directional_hurst(blurred, mode="primitive").V > 2 * r.V


# --- degenerate input, trends, orientation --------------------------------------------------


def test_degenerate_inputs_name_their_cause():
    with pytest.raises(ValueError, match="no relief"):
        directional_hurst(np.full((64, 64), 5.0))
    half = np.full((64, 64), 5.0)
    half[:, 40:] = np.nan
    with pytest.raises(ValueError, match="no relief"):
        directional_hurst(half)
    with pytest.raises(ValueError, match="from 1 to 3600"):
        directional_hurst(rough((64, 64), seed=1), directions=3601)
    with pytest.raises(ValueError, match="at most 3600"):
        directional_hurst(rough((64, 64), seed=1), directions=np.linspace(0, 90, 3601))
    sparse = np.full((60, 60), np.nan)
    sparse[::3, ::3] = rough((20, 20), seed=2)
    with pytest.raises(ValueError, match="too few pairs"):
        directional_hurst(sparse[:12, :12], directions=[0.0], lags=[3, 6, 9], mode="primitive")
    # Relief along x only: H is NaN at 90 deg, so V is NaN and the verdict "undetermined".
    ramp = np.broadcast_to(rough((1, 64), seed=3), (64, 64)).copy()
    r = directional_hurst(ramp, directions=4)
    assert math.isnan(r.hurst[1]) and math.isnan(r.V) and an.verdict(r.V) == "undetermined"
    assert an.verdict(0.6) == "anisotropic" and an.verdict(0.2) == "isotropic"


@pytest.mark.parametrize("option", [{"detrend": "plane"}, {"order": 2}])
def test_fbm_plus_a_steep_plane(option):
    """Exact fBm H 0.5 plus a plane 50x steeper than its 1-pixel increments: the plain estimator sees
    the plane (H near 1 along it); detrending or second-order increments give the fBm's H within
    0.02 (the 24-mean; its field-to-field sd is 0.016 at 1025^2, here the same field as without
    the plane)."""
    dem = at.generate(at.FBS(0.5), 513, seed=5, method="stein", dtype="float64")
    f = dem.values
    y, x = np.mgrid[0 : f.shape[0], 0 : f.shape[1]]
    step = np.mean(np.abs(np.diff(f, axis=1)))
    tilted = f + 50 * step * (0.8 * x + 0.6 * y)
    base = directional_hurst(f).hurst.mean()
    assert directional_hurst(tilted).hurst.mean() > base + 0.2
    measured = directional_hurst(tilted, **option).hurst.mean()
    assert abs(measured - 0.5) < 0.05 and abs(measured - base) < 0.02, (measured, base)


def test_order_2_sums_match_a_direct_count():
    f = rough((40, 50), seed=6, holes=0.05)
    sums, counts = an.numpy_increment_sums2(f, [(1, 0), (2, -3)])
    d = f[6:, 4:] - 2 * f[3:-3, 2:-2] + f[:-6, :-4]  # (2, -3): rows r+2dy etc., shifted to start at 0
    d = f[:-6, 4:] - 2 * f[3:-3, 2:-2] + f[6:, :-4]
    assert counts[1] == np.count_nonzero(np.isfinite(d)) and sums[1] == pytest.approx(np.nansum(np.abs(d)))


@pytest.mark.slow
def test_rotated_cfbs_gets_one_verdict():
    """The same exact CFBS (Hx 0.3, Hy 0.8) turned through 0-90 degrees in steps of 7.5 degrees at
    513^2: V over the 24 paper azimuths falls to 0.27 where the smooth axis lies between them
    (measured 0.27-1.37), while V over the fine search stays above 0.69 at every angle: one verdict,
    "anisotropic". The dominant direction is reported as an azimuth and as a bearing.

    The ridge direction (smallest increments) is the smooth axis, at rotation + 90, to within
    the lag vectors' angular tolerance (max(1 deg, 1 px / length): 1 deg for every lag of this
    window) plus the 0.1-degree step of the refinement."""
    verdicts, v24 = set(), []
    for a in np.arange(0.0, 90.1, 7.5):
        dem = at.generate(at.CFBS(0.3, 0.8, azimuth=float(a)), 513, seed=1, method="exact")
        d = an.dominant_direction(dem)
        verdicts.add(an.verdict(d.V))
        v24.append(directional_hurst(dem).V)
        assert 0 <= d.azimuth < 180 and d.bearing == pytest.approx((90 - d.azimuth) % 180)
        off = (d.ridge_azimuth - (a + 90.0) + 90.0) % 180.0 - 90.0
        assert abs(off) <= 1.1, (a, d.ridge_azimuth)
        assert d.ridge_bearing == pytest.approx((90 - d.ridge_azimuth) % 180)
    assert verdicts == {"anisotropic"}
    assert min(v24) < 0.5  # the fixed azimuths alone would have called some of them isotropic
