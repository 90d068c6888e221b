"""``anisoterrain sar``: outputs (GeoTIFF bands, PNG, figure, NetCDF) and one-line errors."""

import math

import numpy as np
import pytest
import rasterio
import xarray as xr

from anisoterrain.cli import main
from anisoterrain.cli.sar import BAND_ORDER
from anisoterrain.io import write_dem
from anisoterrain.sar import simulate


@pytest.fixture(scope="module")
def dem_file(tmp_path_factory):
    folder = tmp_path_factory.mktemp("sar_cli")
    y, x = np.mgrid[0:64, 0:48]
    z = 30.0 * np.exp(-((x - 24.0) ** 2 + (y - 30.0) ** 2) / 60.0)  # a hill steep enough for layover
    path = folder / "hill.tif"
    write_dem(path, z, pixel_size=2.0, crs="EPSG:32633")
    return path, z.astype(np.float32).astype(np.float64)  # as stored


def run(args, capsys):
    with pytest.raises(SystemExit) as done:
        main([str(a) for a in args])
    captured = capsys.readouterr()
    return done.value.code, captured.err


def test_geotiff_holds_every_variable_in_the_documented_order(dem_file, tmp_path, capsys):
    path, z = dem_file
    out = tmp_path / "sar.tif"
    code, err = run(["sar", path, "-o", out, "-q", "--incidence", "30"], capsys)
    assert code == 0, err
    expected = simulate(z, 2.0, incidence=30.0)
    with rasterio.open(out) as src:
        assert src.count == len(BAND_ORDER)
        assert src.descriptions == BAND_ORDER
        assert src.crs.to_string() == "EPSG:32633"
        assert math.isclose(src.transform.a, 2.0) and math.isclose(src.transform.e, -2.0)
        for band, name in enumerate(BAND_ORDER, start=1):
            stored = src.read(band)[::-1]  # north-up on disk: row 0 is the largest y
            np.testing.assert_allclose(stored, expected[name].values.astype(np.float32), rtol=1e-6, equal_nan=True)
        assert src.tags()["bands"] == ",".join(BAND_ORDER)
    mask = expected.mask.values
    assert (mask & 1).any()  # the hill lies over: the test DEM exercises the masks


def test_png_figure_and_slant_geotiff(dem_file, tmp_path, capsys):
    from PIL import Image

    path, _ = dem_file
    out = tmp_path / "slant.tif"
    png, fig = tmp_path / "amp.png", tmp_path / "side.png"
    code, err = run(
        [
            "sar",
            path,
            "-o",
            out,
            "--geometry",
            "slant",
            "--png",
            png,
            "--figure",
            fig,
            "--overlay",
            "--looks",
            "2",
            "-q",
        ],
        capsys,
    )
    assert code == 0, err
    with rasterio.open(out) as src:
        assert src.descriptions == tuple(n for n in BAND_ORDER if n != "foreshortening")
        assert src.crs is None
    image = np.asarray(Image.open(png))
    assert image.ndim == 3 and image.shape[2] == 3
    red = (image[..., 0].astype(int) - image[..., 2]) > 60  # layover is blended in red
    assert red.any()
    assert Image.open(fig).size[0] > Image.open(fig).size[1]  # two panels side by side
    plain = tmp_path / "plain.png"
    code, err = run(["sar", path, "-o", plain, "--db-range", "-25", "5", "-q"], capsys)
    assert code == 0, err
    grey = np.asarray(Image.open(plain))
    assert (grey[..., 0] == grey[..., 2]).all()


def test_netcdf_and_options_reach_the_simulation(dem_file, tmp_path, capsys):
    path, z = dem_file
    out = tmp_path / "sar.nc"
    args = [
        "sar",
        path,
        "-o",
        out,
        "--radiometry",
        "gamma0",
        "--backscatter",
        "cosine",
        "--cosine-k",
        "0.3",
        "--cosine-n",
        "1",
        "--altitude",
        "600000",
        "--look-azimuth",
        "270",
        "-q",
    ]
    code, err = run(args, capsys)
    assert code == 0, err
    ds = xr.open_dataset(out, engine="h5netcdf")
    expected = simulate(
        z,
        2.0,
        radiometry="gamma0",
        backscatter="cosine",
        backscatter_params={"k": 0.3, "n": 1.0},
        altitude=6e5,
        look_azimuth=270.0,
    )
    np.testing.assert_allclose(ds.intensity.values, expected.intensity.values, rtol=1e-12, equal_nan=True)
    ds.close()


def test_npy_needs_a_pixel_size(tmp_path, capsys):
    np.save(tmp_path / "dem.npy", np.zeros((20, 20)))
    code, err = run(["sar", tmp_path / "dem.npy", "-o", tmp_path / "a.tif", "-q"], capsys)
    assert code == 2 and "--pixel-size" in err
    code, err = run(["sar", tmp_path / "dem.npy", "-o", tmp_path / "a.tif", "--pixel-size", "2", "-q"], capsys)
    assert code == 0, err
    with rasterio.open(tmp_path / "a.tif") as src:
        assert math.isclose(src.transform.a, 2.0)


@pytest.mark.parametrize(
    "extra, fragment",
    [
        (["--incidence", "95"], "incidence must be a finite number in (0, 90)"),
        (["--incidence", "0"], "incidence must be a finite number in (0, 90)"),
        (["--incidence", "nan"], "incidence must be"),
        (["--altitude", "-1"], "altitude must be"),
        (["--altitude", "20"], "altitude must be above the DEM's highest point"),
        (["--looks", "0"], "looks must be an integer >= 1"),
        (["--looks", "two"], "--looks"),
        (["--look-azimuth", "inf"], "look_azimuth must be"),
        (["--range-spacing", "0"], "range_spacing must be"),
        (["--cosine-k", "2"], "--backscatter cosine"),
        (["--backscatter", "cosine", "--cosine-k", "-1"], "k must be"),
        (["--db-range", "5", "-5"], "LOW < HIGH"),
        (["--radiometry", "sigma1"], "--radiometry"),
    ],
)
def test_bad_values_give_one_line_and_status_2(dem_file, tmp_path, capsys, extra, fragment):
    path, _ = dem_file
    out = tmp_path / "bad.png"
    code, err = run(["sar", path, "-o", out, "-q", *extra], capsys)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("anisoterrain: error:")
    assert fragment in lines[0]
    assert not out.exists()


def test_bad_files(dem_file, tmp_path, capsys):
    path, _ = dem_file
    cases = []
    cases.append((["sar", tmp_path / "missing.tif", "-o", tmp_path / "o.tif"], "no such DEM file"))
    (tmp_path / "garbage.tif").write_bytes(b"not a tiff at all")
    cases.append((["sar", tmp_path / "garbage.tif", "-o", tmp_path / "o.tif"], "garbage.tif"))
    (tmp_path / "folder").mkdir()
    cases.append((["sar", tmp_path / "folder", "-o", tmp_path / "o.tif"], "folder"))
    cases.append((["sar", path, "-o", tmp_path / "o.jpg"], "unsupported extension"))
    cases.append((["sar", path, "-o", tmp_path / "nowhere" / "o.tif"], "does not exist"))
    cases.append((["sar", path, "-o", tmp_path / "same.png", "--png", tmp_path / "same.png"], "different files"))
    (tmp_path / "taken.tif").write_bytes(b"x")
    cases.append((["sar", path, "-o", tmp_path / "taken.tif"], "exists"))
    cases.append((["sar", path, "-o", tmp_path / "o2.tif", "--strength", tmp_path / "missing.tif"], "no such DEM file"))
    for args, fragment in cases:
        code, err = run([*args, "-q"], capsys)
        lines = err.strip().splitlines()
        assert code == 2 and len(lines) == 1 and lines[0].startswith("anisoterrain: error:"), (args, err)
        assert fragment in lines[0], (fragment, lines[0])
    assert (tmp_path / "taken.tif").read_bytes() == b"x"
    assert not (tmp_path / "o.tif").exists() and not (tmp_path / "o2.tif").exists()


def test_geographic_dem_is_refused(tmp_path, capsys):
    write_dem(tmp_path / "geo.tif", np.zeros((10, 10)), pixel_size=0.001, crs="EPSG:4326")
    code, err = run(["sar", tmp_path / "geo.tif", "-o", tmp_path / "o.tif", "-q"], capsys)
    assert code == 2 and "geographic" in err


def test_help_lists_examples(capsys):
    code, _ = run(["sar", "--help"], capsys)
    assert code == 0


def test_view_drapes_the_image_on_the_dem(dem_file, tmp_path, capsys):
    import base64
    import json
    import re

    path, z = dem_file
    out, view = tmp_path / "sar.tif", tmp_path / "sar.html"
    code, err = run(["sar", path, "-o", out, "--view", view, "-q", "--incidence", "30"], capsys)
    assert code == 0, err
    page = view.read_text(encoding="utf-8")
    data = json.loads(re.search(r'<script type="application/json"[^>]*>(.*?)</script>', page, re.S).group(1))
    drape = data["drape"]
    assert drape is not None and "SAR" in drape["label"] and drape["legend"]["unit"] == "dB"
    # The drape is the image's dB band on the DEM's grid: one byte per channel and DEM node.
    assert len(base64.b64decode(drape["data"])) == z.size * drape["channels"]


def test_view_refuses_slant_geometry_and_writes_nothing(dem_file, tmp_path, capsys):
    path, _ = dem_file
    out, view = tmp_path / "sar.tif", tmp_path / "sar.html"
    code, err = run(["sar", path, "-o", out, "--view", view, "--geometry", "slant", "-q"], capsys)
    assert code == 2 and "--view" in err and len(err.strip().splitlines()) == 1
    assert not out.exists() and not view.exists()
