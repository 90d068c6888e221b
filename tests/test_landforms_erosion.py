"""Landscape evolution (anisoterrain.landforms.erosion, `anisoterrain erode`, `--erode`).

The presets are held to the ranges that real landscapes measure (Flint 1974 and Whipple & Tucker
1999 for the slope-area concavity, 0.35-0.6; Hack 1957 and Rigon et al. 1996 for Hack's exponent,
0.5-0.6; Strahler 1952 for the hypsometric integral of mature basins, 0.35-0.6; a DEM of a real
landscape has essentially no single-node pit, fewer than 1e-3 per node once its noise is gone;
median slopes of hills to steep ranges, 5-40 degrees), on generated FBS, CFBS and band terrains of
513 x 513 nodes at 30 m, with fixed seeds, measured both on our routing and on fastscapelib's.
"""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
import xarray as xr
from real_dems import jacksboro_tif
from test_landforms_metrics import _fastscapelib_routes

import anisoterrain as at
from anisoterrain._shared import _core
from anisoterrain.grid import as_grid
from anisoterrain.io import write_dem
from anisoterrain.landforms import landform_metrics, route
from anisoterrain.landforms.erosion import BOUNDS, PRESETS, ErosionSpec, erode, preset
from anisoterrain.workflows.like import erode_like

#: The ranges of real landscapes (module docstring).
CONCAVITY = (0.35, 0.6)
HACK = (0.5, 0.6)
HYPSOMETRY = (0.35, 0.6)
SLOPE_DEG = (5.0, 40.0)
MAX_PITS = 1e-3

TERRAINS = {
    "fbs": lambda: at.generate(at.FBS(0.5), 513, seed=1, pixel_size=30.0, median_slope=15.0),
    "cfbs": lambda: at.generate(
        at.CFBS(0.4, 0.6, rho=0.3, azimuth=30.0), 513, seed=1, pixel_size=30.0, median_slope=15.0
    ),
    "bands": lambda: at.generate(at.Bands(hurst=[0.4, 0.6, 0.5, 0.5]), 513, seed=1, pixel_size=30.0, median_slope=15.0),
}


def _in(value, bounds):
    return value is not None and bounds[0] <= value <= bounds[1]


def _check_ranges(metrics, label):
    got = (
        f"{label}: concavity {metrics.concavity}, Hack {metrics.hack_exponent}, pits {metrics.pits_per_node}, "
        f"HI {metrics.hypsometric_integral}, median slope {metrics.slope_deg['median']}"
    )
    assert _in(metrics.concavity, CONCAVITY), got
    assert _in(metrics.hack_exponent, HACK), got
    assert metrics.pits_per_node < MAX_PITS, got
    assert _in(metrics.hypsometric_integral, HYPSOMETRY), got
    assert _in(metrics.slope_deg["median"], SLOPE_DEG), got


def _never_uphill(heights, pixel_size):
    """Routed with epsilon filling, every receiver of the float32 heights is at most as high as its
    donor: the surface has no depression that water would have to climb out of."""
    h32 = np.asarray(heights, dtype=np.float32)
    routes = route(h32.astype(np.float64), pixel_size=pixel_size)
    flat = routes.raw.ravel()
    return bool(np.all(flat >= flat[routes.receivers]))


@pytest.mark.parametrize("terrain", sorted(TERRAINS))
def test_presets_measure_like_real_landscapes(terrain):
    dem = TERRAINS[terrain]()
    raw = landform_metrics(dem, bootstrap=0)
    assert raw.pits_per_node > 10 * MAX_PITS, "the generated terrain is not already a landscape"
    for name in PRESETS:
        eroded = erode(dem, name)
        assert eroded.dtype == np.float32 and eroded.shape == dem.shape
        ours = route(eroded)
        _check_ranges(landform_metrics(ours, bootstrap=0), f"{name} on {terrain}")
        theirs = landform_metrics(_fastscapelib_routes(ours), bootstrap=0)
        _check_ranges(theirs, f"{name} on {terrain}, fastscapelib's routing")
        assert _never_uphill(eroded.values, 30.0), name


def test_the_default_is_the_mountain_range():
    assert ErosionSpec() == preset("mountain-range")
    assert set(PRESETS) >= {"mountain-range", "rolling-hills", "dissected-plateau", "game-world"}


def test_like_of_a_real_mountain_dem_keeps_its_concavity(tmp_path):
    """Jacksboro (Appalachian ridge and valley, 74.5 x 92.5 m pixels): the new terrain like it,
    eroded, has the DEM's slope-area concavity within 0.1, no pits, and the DEM's height range."""
    grid = as_grid(jacksboro_tif(tmp_path))
    own = landform_metrics(grid, bootstrap=0)
    terrain = at.generate_like(grid, seed=1, trend_length=0)  # stationary: none of the DEM's valleys kept
    before = landform_metrics(terrain, bootstrap=0)
    eroded = erode_like(terrain, grid, "mountain-range")
    after = landform_metrics(eroded, bootstrap=0)
    assert own.concavity is not None and after.concavity is not None
    assert abs(before.concavity - own.concavity) > 0.1, "generation alone does not give the concavity"
    assert abs(after.concavity - own.concavity) <= 0.1, (after.concavity, own.concavity)
    assert after.pits_per_node < MAX_PITS
    assert float(eroded.min()) == float(np.nanmin(grid.heights)) and float(eroded.max()) == float(
        np.nanmax(grid.heights)
    )
    assert eroded.attrs["crs"] == terrain.attrs["crs"]
    assert np.array_equal(eroded.x, terrain.x) and np.array_equal(eroded.y, terrain.y)
    assert _never_uphill(eroded.values, grid.pixel_size)


def test_one_step_is_route_accumulate_stream_power_diffusion():
    """erode's step is the composition of the core's operators, with diffusion off the channels."""
    dem = at.generate(at.FBS(0.5), 65, seed=4, pixel_size=30.0, median_slope=15.0)
    spec = ErosionSpec(k=1e-4, uplift=1e-3, kd=0.01, channel_area=2e4, dt=1e4, steps=1)
    h = np.array(dem.values, dtype=np.float64)
    h, receivers, distance, stack = _core.flow_route(h, 30.0, 30.0, "fixed", fill="epsilon")
    area = _core.flow_accumulate(receivers, stack, h.shape, 30.0, 30.0)
    _core.stream_power(h, receivers, distance, stack, area, 1e-4, 0.45, 1.0, 1e4, uplift=1e-3)
    channels = area >= 2e4
    near = np.zeros_like(channels)
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            near |= np.roll(np.roll(np.pad(channels, 1), dr, 0), dc, 1)[1:-1, 1:-1]
    assert 0 < channels.sum() and near.sum() < near.size
    _core.diffusion_adi(h, 30.0, 30.0, np.where(near, 0.0, 0.01), 1e4)
    expected = _core.flow_route(h, 30.0, 30.0, "fixed", fill="epsilon")[0]
    got = erode(dem, spec, dtype="float64")
    assert np.array_equal(got.values, expected)


def test_same_inputs_same_bits_and_threads_do_not_matter():
    dem = at.generate(at.CFBS(0.3, 0.7), 129, seed=2, pixel_size=30.0, median_slope=20.0)
    a = erode(dem, "game-world")
    b = erode(dem, "game-world")
    c = erode(dem, "game-world", threads=1)
    assert a.values.tobytes() == b.values.tobytes() == c.values.tobytes()
    assert not np.array_equal(a.values, dem.values)


def test_result_keeps_the_grid_and_records_the_spec():
    dem = at.generate(at.FBS(0.6), 65, seed=3, pixel_size=30.0, median_slope=15.0)
    dem = dem.assign_coords(x=dem.x + 5e5, y=dem.y + 4e6)
    dem.attrs["crs"] = "EPSG:32633"
    out = erode(dem, "rolling-hills")
    assert out.dims == dem.dims and np.array_equal(out.x, dem.x) and np.array_equal(out.y, dem.y)
    assert out.attrs["crs"] == "EPSG:32633" and out.attrs["erosion_preset"] == "rolling-hills"
    recorded = json.loads(out.attrs["erosion"])
    assert ErosionSpec(**{k: tuple(v) if isinstance(v, list) else v for k, v in recorded.items()}) == preset(
        "rolling-hills"
    )
    assert out.attrs["erosion_years"] == pytest.approx(preset("rolling-hills").duration)
    assert out.attrs["seed"] == dem.attrs["seed"], "the source terrain's recipe is kept"


def test_steady_state_slopes_follow_the_stream_power_law():
    """Without diffusion, long uplift at U ends where K A^m S = U on every channel (our receivers
    and distances), whatever the start: S = (U / K) A^-m to the convergence of the last step."""
    dem = at.generate(at.FBS(0.5), 65, seed=5, pixel_size=30.0, median_slope=10.0)
    spec = ErosionSpec(k=1e-4, m=0.5, uplift=1e-3, kd=0.0, dt=1e6, steps=200)
    out = erode(dem, spec, dtype="float64")
    routes = route(out)
    inner = routes.distance > 0
    slope = routes.slope().ravel()[inner]
    expected = (1e-3 / 1e-4) * routes.area.ravel()[inner] ** -0.5
    np.testing.assert_allclose(slope, expected, rtol=1e-6)


def test_uplift_raster_and_boundaries():
    dem = at.generate(at.FBS(0.5), 65, seed=6, pixel_size=30.0, median_slope=10.0)
    uplift = np.full(dem.shape, 1e-3)
    uplift[:, :32] = 0.0
    out = erode(dem, ErosionSpec(uplift=uplift, kd=0.0, steps=10), dtype="float64").values
    flat = erode(dem, ErosionSpec(uplift=1e-3, kd=0.0, steps=10), dtype="float64").values
    assert out[:, 40:-1].mean() > out[:, 1:24].mean() and not np.array_equal(out, flat)
    closed = erode(dem, ErosionSpec(boundaries=("fixed", "closed", "fixed", "closed"), steps=5), dtype="float64")
    values = closed.values
    assert np.array_equal(values[0], dem.values[0].astype(np.float64)), "a fixed side holds its heights"
    assert not np.array_equal(values[1:-1, 0], dem.values[1:-1, 0].astype(np.float64)), "a closed side evolves"
    routes = route(closed, boundaries=("fixed", "closed", "fixed", "closed"), fill="none")
    flat_h = routes.raw.ravel()
    roots = routes.receivers == np.arange(flat_h.size)
    interior_roots = roots.reshape(dem.shape)[1:-1, :]
    assert not interior_roots.any(), "no pit: every node off the fixed sides drains"
    lowest = erode(dem, ErosionSpec(base_level="lowest", steps=2), dtype="float64").values
    edge = np.ones(dem.shape, dtype=bool)
    edge[1:-1, 1:-1] = False
    assert np.all(lowest[edge] == float(dem.values[edge].min()))


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"k": 5.0}, "k must be a finite number in [0, 0.1] (m^(1-2m)/yr), got 5.0"),
        ({"m": -1}, "m must be a finite number in [0, 2]"),
        ({"n": 0}, "n must be a finite number in [0.1, 4]"),
        ({"uplift": 1.0}, "uplift must be a finite number in [0, 0.1] (m/yr), got 1.0"),
        ({"kd": float("nan")}, "kd must be a finite number in [0, 10] (m^2/yr)"),
        ({"dt": 0}, "dt must be a finite number in (0, 1e+07] (years), got 0"),
        ({"steps": 0}, "steps must be an integer in [1, 100000], got 0"),
        ({"steps": 2.5}, "steps must be an integer"),
        ({"channel_area": 0}, "channel_area must be a finite number in (0, 1e+12] (m^2)"),
        ({"boundaries": "closed"}, "at least one fixed side"),
        ({"boundaries": ("fixed", "open", "fixed", "fixed")}, "boundaries must be one of"),
        ({"base_level": "sea"}, "base_level must be one of"),
        ({"uplift": np.full((3, 3), 0.5)}, "uplift must be in [0, 0.1] (m/yr) everywhere, got a maximum of 0.5"),
    ],
)
def test_spec_checks_every_parameter(changes, message):
    with pytest.raises(at.AnisoterrainError, match=re.escape(message)):
        ErosionSpec(**changes)


def test_bounds_are_declared_for_every_numeric_parameter():
    numeric = {f for f in ErosionSpec.FIELDS if f not in ("boundaries", "base_level")}
    assert numeric == set(BOUNDS)


def test_erode_refuses_bad_dems():
    with pytest.raises(at.AnisoterrainError, match="pixel size in meters"):
        erode(np.random.default_rng(0).random((9, 9)))
    dem = at.generate(at.FBS(0.5), 33, seed=1, pixel_size=30.0)
    holed = dem.copy()
    holed[5, 5] = np.nan
    with pytest.raises(at.AnisoterrainError, match="without nodata, got 1 missing"):
        erode(holed)
    with pytest.raises(at.AnisoterrainError, match="uplift must have the DEM's shape"):
        erode(dem, ErosionSpec(uplift=np.zeros((4, 4))))
    with pytest.raises(at.AnisoterrainError, match="preset must be one of"):
        erode(dem, "alps")


def test_with_concavity_keeps_the_incision_rate_at_one_square_kilometre():
    spec = preset("mountain-range").with_concavity(0.3)
    base = preset("mountain-range")
    assert spec.m == pytest.approx(0.3 * base.n)
    assert spec.k * 1e6**spec.m == pytest.approx(base.k * 1e6**base.m, rel=1e-12)


# --- the command line --------------------------------------------------------------------------


def _small_dem(tmp_path, size=65):
    path = tmp_path / "dem.tif"
    dem = at.generate(at.FBS(0.5), size, seed=8, pixel_size=30.0, median_slope=15.0)
    write_dem(path, dem)
    return path


def test_cli_erode_writes_the_eroded_dem(tmp_path, run):
    src = _small_dem(tmp_path)
    out = tmp_path / "eroded.tif"
    done = run(["erode", src, "-o", out, "--preset", "game-world", "--steps", "4", "-q"])
    assert done.exit_code == 0, done.output
    written = xr.open_dataarray(out, engine="rasterio").squeeze()
    expected = erode(as_grid(src), preset("game-world", steps=4))
    np.testing.assert_array_equal(written.values[::-1] if written.y[0] > written.y[-1] else written.values,
                                  expected.values[::-1] if expected.y[0] > expected.y[-1] else expected.values)  # fmt: skip
    again = run(["erode", src, "-o", out, "-q"])
    assert again.exit_code == 2 and "exists" in again.stderr and again.stderr.count("\n") == 1


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (["--k", "5"], ["--k", "[0, 0.1]", "5.0"]),
        (["--steps", "0"], ["--steps", "[1, 100000]", "0"]),
        (["--dt", "-3"], ["--dt", "(0, 1e+07]", "-3"]),
        (["--uplift", "2"], ["--uplift", "[0, 0.1]", "2"]),
        (["--m", "9"], ["--m", "[0, 2]", "9"]),
        (["--n", "0"], ["--n", "[0.1, 4]", "0"]),
        (["--kd", "-1"], ["--kd", "[0, 10]", "-1"]),
        (["--channel-area", "0"], ["--channel-area", "(0, 1e+12]", "0"]),
        (["--preset", "alps"], ["--preset", "mountain-range", "alps"]),
        (["--steps", "two"], ["--steps", "two"]),
    ],
)
def test_cli_erode_bad_options_are_one_line_and_write_nothing(tmp_path, run, args, words):
    src = _small_dem(tmp_path, 17)
    out = tmp_path / "out.tif"
    done = run(["erode", src, "-o", out, *args])
    assert done.exit_code == 2 and done.stderr.count("\n") == 1, done.output
    for word in words:
        assert word in done.stderr, (word, done.stderr)
    assert not out.exists() and list(tmp_path.iterdir()) == [src]


def test_cli_erode_refuses_to_overwrite_its_input(tmp_path, run):
    src = _small_dem(tmp_path, 17)
    before = src.read_bytes()
    done = run(["erode", src, "-o", src, "--force"])
    assert done.exit_code == 2 and "is the input DEM" in done.stderr and done.stderr.count("\n") == 1
    assert src.read_bytes() == before


def test_cli_generate_erode(tmp_path, run):
    out = tmp_path / "g.tif"
    base = ["generate", "fbs", "--hurst", "0.5", "--size", "65", "--pixel-size", "30", "--seed", "3", "-q"]
    done = run([*base, "--median-slope", "15", "--erode", "game-world", "-o", out])
    assert done.exit_code == 0, done.output
    written = as_grid(out)
    dem = at.generate(at.FBS(0.5), 65, seed=3, pixel_size=30.0, median_slope=15.0)
    expected = erode(dem, "game-world")
    heights = written.y_increasing().heights
    np.testing.assert_array_equal(heights, expected.values)
    assert json.loads(xr.open_dataarray(out, engine="rasterio").attrs["erosion"])["steps"] == 15
    chunked = run([*base, "--erode", "game-world", "--chunk", "32", "-o", tmp_path / "c.tif"])
    assert chunked.exit_code == 2 and "--erode" in chunked.stderr and not (tmp_path / "c.tif").exists()
    bad = run([*base, "--erode", "alps", "-o", tmp_path / "b.tif"])
    assert bad.exit_code == 2 and "--erode" in bad.stderr and not (tmp_path / "b.tif").exists()
    for kind in (["cfbs", "--hx", "0.3", "--hy", "0.7"], ["bands", "--hurst", "0.3,0.7", "--azimuth", "0,90"],
                 ["afbf"]):  # fmt: skip
        path = tmp_path / f"{kind[0]}.tif"
        done = run(
            ["generate", *kind, "--size", "33", "--pixel-size", "30", "--erode", "rolling-hills", "-q", "-o", path]
        )
        assert done.exit_code == 0 and "erosion" in xr.open_dataarray(path, engine="rasterio").attrs, done.output


def test_cli_generate_like_erode(tmp_path, run):
    src = _small_dem(tmp_path, 129)
    out = tmp_path / "like.tif"
    done = run(["generate", "like", src, "-o", out, "--seed", "2", "--erode", "game-world", "-q"])
    assert done.exit_code == 0, done.output
    like = as_grid(out)
    source = as_grid(src)
    assert like.shape == source.shape and like.crs == source.crs
    assert np.nanmin(like.heights) == np.nanmin(source.heights) and np.nanmax(like.heights) == np.nanmax(source.heights)
    assert landform_metrics(like, bootstrap=0).pits_per_node < MAX_PITS


def test_finishing_passes_keep_mass_bounds_and_bits(tmp_path, run):
    """Talus slides and droplets are seeded and thread-independent; a bad count is a one-line error."""
    from anisoterrain.landforms import erode, preset

    dem = at.generate(at.FBS(0.5), 65, seed=4, pixel_size=30.0, median_slope=25.0)
    spec = preset("game-world", steps=2, droplets=2000, seed=7)
    one, two = erode(dem, spec, threads=1), erode(dem, spec, threads=2)
    assert np.array_equal(one.values, two.values)
    other = erode(dem, spec.replace(seed=8))
    assert not np.array_equal(one.values, other.values)
    src = tmp_path / "in.tif"
    write_dem(src, dem)
    done = run(["erode", src, "-o", tmp_path / "out.tif", "--droplets", "-1"])
    assert done.exit_code == 2 and "--droplets" in done.stderr and "[0, 100000000]" in done.stderr
    assert not (tmp_path / "out.tif").exists()
