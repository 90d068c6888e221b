"""Image simulation from theory: flat ground, tilted planes, layover displacement, backscatter, speckle."""

import doctest
import importlib
import math

import numpy as np
import pytest
import xarray as xr

from anisoterrain.sar import cosine_law, muhleman, simulate, speckle_factors

H = 700e3


def look_angles(shape, dy, incidence, reference_height=0.0):
    """Flat-earth look angle of every node, sensor toward +y, computed here from scratch."""
    rows = shape[0]
    g0 = (H - reference_height) * math.tan(math.radians(incidence))
    g = g0 + (np.arange(rows) - (rows - 1) / 2) * dy
    return np.broadcast_to(np.arctan2(g, H)[:, None], shape)


@pytest.mark.parametrize("radiometry", ["sigma0", "beta0", "gamma0"])
@pytest.mark.parametrize("incidence", [25.0, 45.0])
def test_flat_dem_gives_the_model_everywhere(radiometry, incidence):
    z = np.zeros((48, 40))
    ds = simulate(z, 2.0, altitude=H, incidence=incidence, radiometry=radiometry)
    phi = look_angles(z.shape, 2.0, incidence)
    sigma0 = muhleman(phi)  # the formula itself is checked against numbers below
    expected = {"sigma0": sigma0, "beta0": sigma0 / np.sin(phi), "gamma0": sigma0 / np.cos(phi)}[radiometry]
    np.testing.assert_allclose(ds.intensity.values, expected, rtol=1e-4)
    assert int(ds.mask.max()) == 0
    # uniform: the only variation left is that of the look angle across the swath (~0.01 deg)
    spread = np.ptp(ds.intensity.values) / ds.intensity.values.mean()
    assert spread < 2 * np.ptp(expected) / expected.mean() + 1e-4
    np.testing.assert_allclose(ds.intensity_db.values, 10 * np.log10(expected), atol=5e-4)


@pytest.mark.parametrize("incidence", [20.0, 35.0, 60.0])
def test_projected_area_over_a_beta_is_cot_incidence_on_flat_ground(incidence):
    z = np.zeros((40, 32))
    for geometry in ("ground", "slant"):
        ds = simulate(z, 1.5, altitude=H, incidence=incidence, geometry=geometry)
        ratio = ds.illuminated_area.values
        if geometry == "ground":
            np.testing.assert_allclose(ratio, 1 / np.tan(look_angles(z.shape, 1.5, incidence)), rtol=1e-4)
        else:
            inner = ratio[2:-2, 2:-2]
            assert abs(np.mean(inner) * math.tan(math.radians(incidence)) - 1) < 2e-3


def test_flat_dem_uniform_for_other_cell_sizes_and_looks():
    z = np.zeros((50, 50))
    phi = look_angles(z.shape, 2.0, 35.0)
    for kw in (
        dict(range_spacing=0.7, azimuth_spacing=1.3),
        dict(range_spacing=3.1, azimuth_spacing=5.0),
        dict(look_azimuth=30.0),
    ):
        ds = simulate(z, 2.0, altitude=H, incidence=35.0, radiometry="gamma0", **kw)
        inner = ds.intensity.values[3:-3, 3:-3]
        if "look_azimuth" in kw:
            expected = muhleman(np.radians(35.0)) / math.cos(math.radians(35.0))
            np.testing.assert_allclose(inner, expected, rtol=2e-3)
        else:
            np.testing.assert_allclose(inner, (muhleman(phi) / np.cos(phi))[3:-3, 3:-3], rtol=1e-3)


@pytest.mark.parametrize("alpha", [-30.0, -10.0, 15.0, 28.0])
def test_tilted_planes_beta0_and_flattened_gamma0(alpha):
    """On a plane of range slope alpha (facing the sensor for alpha > 0) with the cosine law
    k cos^n: beta0 = sigma0(theta) / sin(theta) with theta = phi - alpha, and with n = 1
    gamma0 = k whatever the slope (terrain flattening, Small 2011)."""
    dy = 1.0
    z = np.repeat((np.arange(60) * dy * math.tan(math.radians(alpha)))[:, None], 24, axis=1)
    k = 0.3
    ds = simulate(
        z,
        dy,
        altitude=H,
        incidence=35.0,
        backscatter="cosine",
        backscatter_params={"k": k, "n": 1.0},
        radiometry="gamma0",
        reference_height=0.0,
    )
    np.testing.assert_allclose(ds.intensity.values[3:-3, 3:-3], k, rtol=1e-3)
    n = 2.0
    ds = simulate(
        z,
        dy,
        altitude=H,
        incidence=35.0,
        backscatter="cosine",
        backscatter_params={"k": k, "n": n},
        radiometry="beta0",
        reference_height=0.0,
    )
    phi = np.arctan2(
        np.broadcast_to((H * math.tan(math.radians(35.0)) + (np.arange(60) - 29.5) * dy)[:, None], z.shape), H - z
    )
    theta = phi - math.radians(alpha)
    np.testing.assert_allclose(
        ds.intensity.values[3:-3, 3:-3], (k * np.cos(theta) ** n / np.sin(theta))[3:-3, 3:-3], rtol=2e-3
    )


def test_peak_shift_in_ground_range_is_h_over_tan_incidence():
    """A top at height h appears h / tan(phi) nearer the sensor than a point of the same ground
    range on the ground (flat-earth ground range of the slant image, reference plane z = 0)."""
    h, d = 100.0, 1.0
    z = np.zeros((120, 81))
    z[56:65, 16:25] = h  # a flat-topped tower; its centre node (60, 20)
    strength = np.zeros_like(z)
    strength[60, 20] = 1.0  # only the tower's centre and a marker on the ground shine
    strength[60, 60] = 1.0
    # Left-looking toward +y: the flight, and the slant image's azimuth axis, run along +x.
    ds = simulate(
        z, d, altitude=H, incidence=35.0, strength=strength, geometry="slant", reference_height=0.0, look_side="left"
    )
    image = np.nan_to_num(ds.intensity.values)
    ground = ds.ground_range.values

    def apparent(column):
        line = image[column]
        return float((line * ground).sum() / line.sum())  # bilinear weights keep the centroid

    g = H * math.tan(math.radians(35.0)) + (60 - 59.5) * d
    phi = math.atan2(g, H)
    shift = apparent(60) - apparent(20)
    assert abs(shift - h / math.tan(phi)) < 0.05


def test_layover_brightens_and_shadow_darkens_the_image():
    y = np.arange(200.0)
    profile = np.maximum(0.0, 40.0 - np.abs(y - 100.0) * math.tan(math.radians(60.0)))
    z = np.repeat(profile[:, None], 10, axis=1)
    ds = simulate(z, 1.0, altitude=H, incidence=35.0, reference_height=0.0)
    flat_level = float(ds.intensity[10:40].mean())
    mask = ds.mask.values
    lay = (mask & 1) > 0
    assert float(ds.intensity.values[lay].mean()) > 3 * flat_level
    # deep in the shadow (two nodes from its ends) nothing is received at all
    deep = (mask == 2) & (np.roll(mask, 2, axis=0) == 2) & (np.roll(mask, -2, axis=0) == 2)
    assert deep.sum() > 20
    assert float(np.nanmax(ds.intensity.values[deep])) < 1e-9 * flat_level
    slant = simulate(z, 1.0, altitude=H, incidence=35.0, reference_height=0.0, geometry="slant")
    assert slant.intensity.dims == ("azimuth", "range")
    assert ((slant.mask.values & 1) > 0).any() and ((slant.mask.values & 2) > 0).any()


def test_power_is_conserved_in_slant_geometry():
    rng = np.random.default_rng(5)
    z = np.zeros((80, 80))  # rough inside, flat margins (the border facets are extrapolated)
    z[10:-10, 10:-10] = np.cumsum(rng.normal(size=(60, 60)), axis=0) * 0.5
    z[10:-10, 10:-10] -= np.linspace(z[10, 10:-10], z[-11, 10:-10], 60)
    ds = simulate(z, 2.0, altitude=H, incidence=40.0, geometry="slant", radiometry="beta0")
    from anisoterrain.sar.geometry import SHADOW, Sensor, node_geometry

    geo = node_geometry(z, 2.0, 2.0, Sensor(H, 40.0), line_spacing=2.0)
    lit = ((geo.mask & SHADOW) == 0) & (geo.cos_local > 0)
    total = float(np.sum(muhleman(geo.local_incidence[lit]) * geo.area[lit]))
    a_beta = ds.attrs["range_spacing_m"] * ds.attrs["azimuth_spacing_m"]
    received = float(np.nansum(ds.intensity.values)) * a_beta
    assert abs(received / total - 1) < 2e-3


def test_masks_are_those_of_the_dem_alone():
    rng = np.random.default_rng(2)
    z = np.cumsum(np.cumsum(rng.normal(size=(70, 60)), axis=0), axis=1) * 0.3
    from anisoterrain.sar import radar_geometry as geometry

    for look in (90.0, 250.0):
        expected = geometry(z, 1.0, altitude=H, incidence=30.0, look_azimuth=look).mask.values
        assert (expected > 0).any()
        np.testing.assert_array_equal(
            simulate(z, 1.0, altitude=H, incidence=30.0, look_azimuth=look).mask.values, expected
        )


def test_strength_multiplies_sigma0():
    z = np.zeros((30, 30))
    base = simulate(z, 2.0).intensity.values
    twice = simulate(z, 2.0, strength=np.full(z.shape, 2.0)).intensity.values
    np.testing.assert_allclose(twice, 2 * base, rtol=1e-12)
    with pytest.raises(ValueError, match="strength must have the DEM's shape"):
        simulate(z, 2.0, strength=np.ones((3, 3)))
    with pytest.raises(ValueError, match="strength must be finite and >= 0"):
        simulate(z, 2.0, strength=-np.ones(z.shape))


@pytest.mark.parametrize("degrees", [0.0, 10.0, 30.0, 45.0, 60.0, 80.0, 89.0])
def test_muhleman_values(degrees):
    t = math.radians(degrees)
    expected = 0.0118 * math.cos(t) / (math.sin(t) + 0.111 * math.cos(t)) ** 3
    assert math.isclose(float(muhleman(t)), expected, rel_tol=1e-12)
    assert math.isclose(float(muhleman(-t)), expected, rel_tol=1e-12)


def test_muhleman_limits_and_cosine_law():
    assert math.isclose(float(muhleman(0.0)), 0.0118 / 0.111**3)
    angles = np.radians(np.arange(0, 90, 5.0))
    assert (np.diff(muhleman(angles)) < 0).all()
    assert float(muhleman(math.pi / 2)) == 0.0 and float(muhleman(2.0)) == 0.0
    assert math.isclose(float(cosine_law(math.radians(60), k=0.5, n=3)), 0.5 * 0.125)
    assert float(cosine_law(2.0)) == 0.0
    with pytest.raises(ValueError, match="n must be a finite number >= 0"):
        cosine_law(0.1, n=-1)
    with pytest.raises(ValueError, match="backscatter must be one of"):
        simulate(np.zeros((8, 8)), 1.0, backscatter="lambert")
    with pytest.raises(ValueError, match="muhleman model takes no parameters"):
        simulate(np.zeros((8, 8)), 1.0, backscatter_params={"k": 1})
    flat = simulate(np.zeros((16, 16)), 1.0, backscatter=lambda t: np.full(np.shape(t), 0.25))
    np.testing.assert_allclose(flat.intensity.values, 0.25, rtol=1e-4)


@pytest.mark.parametrize("looks", [1, 4])
def test_speckle_has_l_equivalent_looks(looks):
    """Gamma(L, 1/L): mean 1 and ENL = mean^2 / variance = L, to four standard errors
    (the sample variance of Gamma(L) has relative error sqrt((2 + 6/L) / N))."""
    z = np.zeros((256, 256))
    clean = simulate(z, 2.0).intensity.values
    ratio = simulate(z, 2.0, looks=looks, seed=11).intensity.values / clean
    n = ratio.size
    assert abs(ratio.mean() - 1) < 4 / math.sqrt(looks * n)
    enl = ratio.mean() ** 2 / ratio.var()
    assert abs(enl / looks - 1) < 4 * math.sqrt((2 + 6 / looks) / n)
    from scipy import stats

    assert stats.kstest(ratio.ravel()[:20000], stats.gamma(looks, scale=1 / looks).cdf).pvalue > 1e-3


def test_speckle_is_reproducible_and_windows_agree():
    a = speckle_factors((40, 50), 3, seed=9)
    np.testing.assert_array_equal(a, speckle_factors((40, 50), 3, seed=9))
    assert not np.array_equal(a, speckle_factors((40, 50), 3, seed=10))
    np.testing.assert_array_equal(speckle_factors((5, 7), 3, seed=9, origin=(20, 30)), a[20:25, 30:37])
    # a DEM tile made by generate carries its window: its speckle is that of the whole
    z = np.zeros((40, 50))
    whole = xr.DataArray(
        z,
        dims=("y", "x"),
        coords={"y": np.arange(40) * 2.0, "x": np.arange(50) * 2.0},
        attrs={"window": [0, 0, 40, 50]},
    )
    tile = xr.DataArray(
        z[10:30, 5:45],
        dims=("y", "x"),
        coords={"y": np.arange(10, 30) * 2.0, "x": np.arange(5, 45) * 2.0},
        attrs={"window": [10, 5, 20, 40]},
    )
    s_whole = simulate(whole, looks=2, seed=4).intensity.values / simulate(whole).intensity.values
    s_tile = simulate(tile, looks=2, seed=4).intensity.values / simulate(tile).intensity.values
    # the layers are float32: each ratio carries the rounding of two intensities and of the
    # division (3 x 2^-24 relative), the comparison that of two ratios, on top of the 1e-9 the
    # geometry of a tile and of the whole differ by
    np.testing.assert_allclose(s_tile, s_whole[10:30, 5:45], rtol=6 * 2.0**-24 + 1e-9)


def test_dataarray_input_and_output_grid():
    z = np.zeros((20, 30))
    dem = xr.DataArray(z, dims=("y", "x"), coords={"y": 100 + np.arange(20) * 3.0, "x": 50 + np.arange(30) * 3.0})
    ds = simulate(dem)
    assert ds.intensity.dims == ("y", "x")
    np.testing.assert_array_equal(ds.y.values, dem.y.values)
    assert ds.attrs["pixel_size_m"] == [3.0, 3.0]
    north_up = dem.isel(y=slice(None, None, -1))  # y decreasing: flipped so that row 0 is the smallest y
    np.testing.assert_allclose(simulate(north_up).intensity.values, ds.intensity.values)
    assert set(ds.data_vars) >= {"intensity", "intensity_db", "local_incidence", "mask", "slant_range"}
    slant = simulate(dem, geometry="slant")
    ranges = slant["range"].values
    np.testing.assert_allclose(slant.ground_range.values, np.sqrt(ranges**2 - H**2), rtol=1e-12)


def test_missing_nodes_stay_missing():
    z = np.zeros((30, 30))
    z[10:12, 10:12] = np.nan
    ds = simulate(z, 2.0)
    assert np.isnan(ds.intensity.values[10:12, 10:12]).all()
    assert np.isfinite(ds.intensity.values[:8]).all()


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(radiometry="sigma1"), "radiometry must be one of"),
        (dict(geometry="map"), "geometry must be one of"),
        (dict(looks=0), "looks must be an integer >= 1"),
        (dict(looks=1.5), "looks must be an integer >= 1"),
        (dict(looks=True), "looks must be an integer >= 1"),
        (dict(range_spacing=0.0), "range_spacing must be"),
        (dict(azimuth_spacing=-1.0), "azimuth_spacing must be"),
        (dict(incidence=91.0), "incidence must be a finite number in"),
        (dict(seed=-1, looks=1), "seed must be an integer"),
    ],
)
def test_bad_arguments(kwargs, message):
    with pytest.raises(ValueError, match=message):
        simulate(np.zeros((10, 10)), 1.0, **kwargs)


@pytest.mark.parametrize(
    "name",
    ["anisoterrain.sar.backscatter", "anisoterrain.sar.speckle", "anisoterrain.sar.image", "anisoterrain.sar.geometry"],
)
def test_docstring_examples(name):
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0


@pytest.mark.parametrize("pixel", [(1.0, 3.0), (3.0, 1.0)])
def test_rectangular_pixels_are_x_first(pixel):
    """``(dx, dy)``: a plane rising toward the sensor's look (+y) by tan(alpha) per meter has the
    local incidence ``look - alpha`` whichever of dx and dy is the longer, and the image keeps the
    DEM's coordinates, x stepping by dx and y by dy."""
    dx, dy = pixel
    alpha = 20.0
    rows, cols = 40, 30
    z = np.repeat((np.arange(rows) * dy * math.tan(math.radians(alpha)))[:, None], cols, axis=1)
    ds = simulate(z, pixel, altitude=H, incidence=35.0, reference_height=0.0)
    g = H * math.tan(math.radians(35.0)) + (np.arange(rows) - (rows - 1) / 2) * dy  # ground range of each row
    expected = np.degrees(np.arctan2(g[:, None], H - z)) - alpha
    inner = (slice(2, -2), slice(2, -2))
    np.testing.assert_allclose(ds.local_incidence.values[inner], expected[inner], atol=1e-6)
    assert np.diff(ds.x.values)[0] == dx and np.diff(ds.y.values)[0] == dy
