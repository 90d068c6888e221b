"""Every float parameter has finite, documented bounds, and a result that overflows in combination
is refused in one place: no traceback, no all-inf or all-zero terrain from finite input."""

from __future__ import annotations

import numpy as np
import pytest

import anisoterrain as at
from anisoterrain._shared.errors import AnisoterrainError
from anisoterrain._shared.validate import LENGTH_MAX, LENGTH_MIN


@pytest.mark.parametrize("sigma", [1e308, 1e50, 1e-320, 1e-50])
def test_sigma_out_of_its_bounds_is_refused(sigma):
    with pytest.raises(AnisoterrainError, match=r"sigma must be a finite number in \[1e-30, 1e\+30\]"):
        at.FBS(0.5, sigma=sigma)


@pytest.mark.parametrize("sigma", [1e30, 1e-30])
def test_sigma_at_its_bounds_gives_finite_nonzero_heights(sigma):
    # The heights are sigma times those of sigma = 1 (the same draws): in float64 up to rounding
    # (1e-9 of the range, far above float64's 1e-16 per operation); in float32 (range 1.2e-38 to
    # 3.4e38) the extremes stay finite and nonzero.
    unit = at.generate(at.FBS(0.5), 65, seed=1, dtype="float64").values
    heights = at.generate(at.FBS(0.5, sigma=sigma), 65, seed=1, dtype="float64").values
    np.testing.assert_allclose(heights, sigma * unit, rtol=0, atol=1e-9 * sigma * np.abs(unit).max())
    single = at.generate(at.FBS(0.5, sigma=sigma), 65, seed=1).values
    assert np.isfinite(single).all() and np.count_nonzero(single) == np.count_nonzero(unit)


@pytest.mark.parametrize("size", [1e308, 1e-12, LENGTH_MAX * 2, LENGTH_MIN / 2])
def test_a_pixel_size_beyond_the_range_of_lengths_is_refused(size):
    with pytest.raises(AnisoterrainError, match=r"pixel_size must be a finite number in \[1e-09, 1e\+09\]"):
        at.generate(at.FBS(0.5), 33, seed=1, pixel_size=size)
    with pytest.raises(AnisoterrainError, match="pixel_size must be"):
        at.generate(at.FBS(0.5), 33, seed=1, pixel_size=(1.0, size))


def test_a_reference_length_beyond_the_range_is_refused():
    with pytest.raises(AnisoterrainError, match="reference_length must be a finite number in"):
        at.generate(at.FBS(0.5), 33, seed=1, reference_length=1e300)


def test_bounded_inputs_that_overflow_together_are_refused_by_the_result_check():
    # sigma 1e30 at a lag of 1e18 reference lengths: sigma * (1e18)^0.9 = 1e46.2 > float32's 3.4e38.
    with pytest.raises(AnisoterrainError, match="heights must be finite, got values that overflow"):
        at.generate(at.FBS(0.9, sigma=1e30), 33, seed=1, pixel_size=1e9, reference_length=1e-9)


def test_an_empty_or_unknown_crs_is_refused(tmp_path):
    from anisoterrain.io import write_dem

    dem = at.generate(at.FBS(0.5), 17, seed=1)
    for crs in ("", "   ", "EPSG:99999"):
        with pytest.raises(AnisoterrainError, match="crs must be a CRS such as EPSG:32633"):
            write_dem(tmp_path / "d.tif", dem, crs=crs)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--sigma", "1e308"], "sigma must be a finite number in [1e-30, 1e+30]"),
        (["--sigma", "1e-320"], "sigma must be a finite number in [1e-30, 1e+30]"),
        (["--pixel-size", "1e308"], "pixel_size must be a finite number in [1e-09, 1e+09] (meters)"),
        (["--crs", ""], "crs must be a CRS such as EPSG:32633"),
    ],
)
def test_the_command_line_refuses_them_in_one_line(tmp_path, capsys, args, message):
    from anisoterrain.cli import main

    with pytest.raises(SystemExit) as done:
        main(["generate", "fbs", "--hurst", "0.5", "--size", "33", "-q", *args, "-o", str(tmp_path / "d.tif")])
    assert done.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]
    assert not (tmp_path / "d.tif").exists()


def test_option_objects_bound_their_lengths_and_angles():
    from anisoterrain.sar import Sensor

    with pytest.raises(AnisoterrainError, match=r"altitude must be a finite number in \[1e-09, 1e\+09\]"):
        Sensor(altitude=1e300)
    with pytest.raises(AnisoterrainError, match=r"azimuth must be a finite number in \[-360, 360\]"):
        at.CFBS(0.3, 0.7, azimuth=1e300)


def test_a_huge_tile_grid_is_refused_before_any_work(tmp_path, capsys):
    import time

    from anisoterrain.cli import main
    from anisoterrain.generation.tiles import MAX_TILES, TileSpec

    start = time.perf_counter()
    with pytest.raises(SystemExit) as done:
        main(["tiles", "fbs", "--hurst", "0.5", "--grid", "1000x1000", "-o", str(tmp_path / "t")])
    assert done.value.code == 2 and time.perf_counter() - start < 10  # it hung before
    assert f"grid must have at most {MAX_TILES} tiles, got 1000x1000" in capsys.readouterr().err
    assert not (tmp_path / "t").exists()
    TileSpec(3, (64, 64))  # the bound itself is allowed
    with pytest.raises(AnisoterrainError, match="the mosaic must have at most 17179869184 nodes"):
        TileSpec(8129, (64, 64))


def test_band_azimuths_are_bounded_before_they_are_folded():
    # 1e308 degrees folded into [-90, 90) is some angle: it is refused as given instead.
    with pytest.raises(AnisoterrainError, match=r"azimuth must be a finite number in \[-360, 360\], got 1e\+308"):
        at.Bands([0.3, 0.7], azimuth=[1e308, 0.0])
