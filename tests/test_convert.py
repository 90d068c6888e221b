"""`anisoterrain convert`: formats rewritten with their georeferencing, heights and provenance; resampling."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest

import anisoterrain as at
from anisoterrain.cli import main

CRS = "EPSG:32633"
ORIGIN = (500000.0, 4100000.0)  # first node (south-west pixel centre), meters


def run(args):
    with pytest.raises(SystemExit) as done:
        main([str(a) for a in args])
    return done.value.code


@pytest.fixture()
def source(tmp_path):
    """A generated 33 x 40 CFBS terrain at 2 m, 100 m of relief, in UTM 33N, as a GeoTIFF."""
    from anisoterrain.io import write_dem

    dem = at.generate(at.CFBS(0.3, 0.6, rho=0.5), (33, 40), seed=7, relief=100.0, dtype="float64")
    path = tmp_path / "src.tif"
    write_dem(path, dem, crs=CRS, origin=ORIGIN, dtype="float64")
    return path, dem


def _transform(path):
    import rasterio

    with rasterio.open(path) as src:
        return src.transform, src.crs.to_string()


@pytest.mark.parametrize("ext", ["nc", "png", "r16", "npy"])
def test_round_trip_keeps_crs_transform_heights_and_provenance(tmp_path, source, ext):
    from anisoterrain.io import read_dem

    src, dem = source
    out = tmp_path / f"dem.{ext}"
    assert run(["convert", src, out]) == 0
    got = read_dem(out)
    assert got.attrs["crs"] == CRS
    np.testing.assert_allclose(got.x.values, dem.x.values + ORIGIN[0], rtol=0, atol=1e-6)
    np.testing.assert_allclose(got.y.values, dem.y.values + ORIGIN[1], rtol=0, atol=1e-6)
    # 16-bit counts step by (h_max - h_min) / 65535 and round to the nearest: half a count at most.
    half_count = 0.5 * 100.0 / 65535 if ext in ("png", "r16") else 0.0
    assert np.max(np.abs(got.values - dem.values)) <= half_count * (1 + 1e-9) + 1e-9
    for key in ("model", "model_params", "seed", "relief"):
        assert got.attrs[key] == dem.attrs[key], key
    # ... and back to a GeoTIFF with the very transform of the source.
    back = tmp_path / f"back_{ext}.tif"
    assert run(["convert", out, back]) == 0
    (t_src, crs_src), (t_back, crs_back) = _transform(src), _transform(back)
    assert crs_back == crs_src
    np.testing.assert_allclose(tuple(t_back)[:6], tuple(t_src)[:6], rtol=0, atol=1e-6)


def test_sidecar_less_png_with_pixel_size_and_height_scale_becomes_geotiff_in_meters(tmp_path):
    import rasterio

    counts = (np.arange(12 * 15, dtype=np.uint16).reshape(12, 15) * 301).astype(np.uint16)  # north-up rows
    png = tmp_path / "height.png"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", rasterio.errors.NotGeoreferencedWarning)
        with rasterio.open(png, "w", driver="PNG", width=15, height=12, count=1, dtype="uint16") as dst:
            dst.write(counts, 1)
    out = tmp_path / "dem.tif"
    # Without the spacing and the scale: refused, nothing written.
    assert run(["convert", png, out]) == 2
    assert not out.exists()
    assert run(["convert", png, out, "--pixel-size", "2", "--height-scale", "0.01"]) == 0
    with rasterio.open(out) as src:
        heights = src.read(1)
        transform = src.transform
    np.testing.assert_allclose(heights, counts * 0.01, rtol=1e-6)
    assert (transform.a, transform.e) == (2.0, -2.0)
    from anisoterrain.io import read_dem

    assert read_dem(out).attrs["units"] == "m"


def test_size_unreal_2017_keeps_the_extent(tmp_path):
    """A bilinear surface h = a + b x + c y + d x y is reproduced exactly by bilinear resampling:
    the reference is the formula at the new nodes, not the code's output."""
    import rasterio

    from anisoterrain.io import read_dem, write_dem

    rows, cols, dx = 65, 80, 10.0
    y = ORIGIN[1] + np.arange(rows) * dx
    x = ORIGIN[0] + np.arange(cols) * dx

    def surface(xx, yy):
        u, v = xx - ORIGIN[0], yy - ORIGIN[1]
        return 50.0 + 0.02 * u - 0.03 * v + 1e-4 * u * v

    import xarray as xr

    dem = xr.DataArray(
        surface(x[None, :], y[:, None]), dims=("y", "x"), coords={"y": y, "x": x}, attrs={"seed": 3, "model": "test"}
    )
    src = tmp_path / "src.tif"
    write_dem(src, dem, crs=CRS, dtype="float64")
    out = tmp_path / "ue.tif"
    assert run(["convert", src, out, "--size", "unreal-2017"]) == 0
    got = read_dem(out)
    assert got.shape == (2017, 2017)
    # Same first and last nodes: the extent of the landscape is kept, the spacing scaled.
    assert got.x.values[[0, -1]] == pytest.approx(x[[0, -1]], abs=1e-6)
    assert got.y.values[[0, -1]] == pytest.approx(y[[0, -1]], abs=1e-6)
    # float64 coordinates near 5e5 m resolve steps to about 1e-10 m: rel 1e-9 of a 0.4 m step.
    assert got.attrs["pixel_size"] == pytest.approx(dx * (cols - 1) / 2016, rel=1e-9)
    assert got.attrs["pixel_size_y"] == pytest.approx(dx * (rows - 1) / 2016, rel=1e-9)
    np.testing.assert_allclose(got.values, surface(got.x.values[None, :], got.y.values[:, None]), atol=1e-8)
    assert "65x80" in got.attrs["resampled_from"] and got.attrs["seed"] == 3
    with rasterio.open(out) as dst, rasterio.open(src) as ref:
        assert dst.crs == ref.crs
        # Outer bounds differ by the change of half a pixel on each side, no more.
        for new, old, half in zip(
            dst.bounds, ref.bounds, (dst.res[0] - ref.res[0], dst.res[1] - ref.res[1]) * 2, strict=True
        ):
            assert abs(new - old) == pytest.approx(abs(half) / 2, abs=1e-6)


def test_size_n_to_png(tmp_path, source):
    from anisoterrain.io import read_dem

    src, dem = source
    out = tmp_path / "small.png"
    assert run(["convert", src, out, "--size", "17"]) == 0
    got = read_dem(out)
    assert got.shape == (17, 17) and got.attrs["crs"] == CRS
    # Every second-to-fourth node of the 33 rows coincides with an output node: those rows are exact (to a count).
    np.testing.assert_allclose(got.values[:, 0], dem.values[::2, 0], atol=0.5 * 100 / 65535 + 1e-9)
    side = json.loads((tmp_path / "small.png.json").read_text())
    assert side["rows"] == side["cols"] == 17


@pytest.mark.parametrize(
    "args",
    [
        ["missing.tif", "out.tif"],
        ["src.tif", "out.xyz"],
        ["src.tif", "out.tif", "--size", "1"],
        ["src.tif", "out.tif", "--size", "unreal-17"],
        ["src.tif", "src.tif"],
        ["src.tif", "out.tif", "--pixel-size", "3"],  # georeferenced input: its spacing is its own
    ],
)
def test_bad_input_is_one_line_exit_2_nothing_written(tmp_path, source, capsys, args, monkeypatch):
    monkeypatch.chdir(tmp_path)
    before = sorted(p.name for p in tmp_path.iterdir())
    assert run(["convert", *args]) == 2
    err = capsys.readouterr().err
    assert err.startswith("anisoterrain: error:") and err.count("\n") == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_existing_output_needs_force(tmp_path, source):
    src, _ = source
    out = tmp_path / "dem.png"
    assert run(["convert", src, out]) == 0
    assert run(["convert", src, out]) == 2
    assert run(["convert", src, out, "--force", "--size", "9"]) == 0
    assert json.loads((tmp_path / "dem.png.json").read_text())["rows"] == 9


def test_one_height_scale_meaning_per_sidecar_key(tmp_path):
    """The sidecar's ``height_scale`` is meters per count; the relief transform of the generator is
    ``relief_scale`` / ``relief_offset`` in the attrs, and files that call it height_scale still regenerate."""
    from anisoterrain.io import write_dem

    dem = at.generate(at.FBS(0.5), (17, 17), seed=2, relief=50.0)
    out = tmp_path / "dem.png"
    write_dem(out, dem)
    side = json.loads((tmp_path / "dem.png.json").read_text())
    assert side["height_scale"] == pytest.approx(50.0 / 65535, rel=1e-6)  # meters per count
    assert "height_scale" not in side["attrs"] and "height_offset" not in side["attrs"]
    raw = at.generate(at.FBS(0.5), (17, 17), seed=2)
    scale, offset = side["attrs"]["relief_scale"], side["attrs"]["relief_offset"]
    np.testing.assert_allclose(dem.values, raw.values * scale + offset, rtol=1e-6, atol=1e-4)
    old = dict(dem.attrs)
    old["height_scale"], old["height_offset"] = old.pop("relief_scale"), old.pop("relief_offset")
    np.testing.assert_array_equal(at.regenerate(old).values, dem.values)
