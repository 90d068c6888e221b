"""Command results that were once silently wrong: the file's dtype, a georeferenced DEM with
``--pixel-size``, a ``--strength`` .npy, and the units of a DEM without spacing."""

from __future__ import annotations

import json

import numpy as np
import pytest
import rasterio

import anisoterrain as at
from anisoterrain.cli import main
from anisoterrain.io import read_dem, write_dem


def run(args, capsys):
    with pytest.raises(SystemExit) as done:
        main([str(a) for a in args])
    captured = capsys.readouterr()
    return done.value.code, captured.out, captured.err


GENERATE = ["generate", "fbs", "--hurst", "0.5", "--size", "33", "--seed", "3", "-q"]

#: Formats that hold float64 heights, read back by read_dem (OBJ has no reader: parsed below).
HOLD_FLOAT64 = ["x.tif", "x.hdr", "x.dat", "x.npy", "x.nc", "x.zarr"]


@pytest.mark.parametrize("name", HOLD_FLOAT64)
@pytest.mark.parametrize("dtype", ["float32", "float64"])
def test_generate_writes_the_dtype_asked_for(tmp_path, capsys, name, dtype):
    code, _, err = run([*GENERATE, "--dtype", dtype, "-o", tmp_path / name], capsys)
    assert code == 0, err
    back = read_dem(tmp_path / name)
    assert back.dtype == np.dtype(dtype) and back.attrs["dtype"] == dtype
    expected = at.generate(at.FBS(0.5), 33, seed=3, dtype=dtype)
    np.testing.assert_array_equal(back.values, expected.values)  # every bit, float64 not rounded to float32


@pytest.mark.parametrize("name", ["x.tif", "x.zarr"])
def test_chunked_generate_writes_the_dtype_asked_for(tmp_path, capsys, name):
    args = [*GENERATE[:5], "64", "--seed", "3", "-q", "--chunk", "32", "--scheduler", "synchronous"]
    code, _, err = run([*args, "--dtype", "float64", "-o", tmp_path / name], capsys)
    assert code == 0, err
    assert read_dem(tmp_path / name).dtype == np.float64


def test_envi_header_names_the_sample_type(tmp_path, capsys):
    for dtype, code_number in (("float32", "4"), ("float64", "5")):
        out = tmp_path / f"{dtype}.hdr"
        assert run([*GENERATE, "--dtype", dtype, "-o", out], capsys)[0] == 0
        assert f"data type = {code_number}\n" in out.read_text()
        assert (tmp_path / f"{dtype}.dat").stat().st_size == 33 * 33 * np.dtype(dtype).itemsize


def test_obj_keeps_float64_heights(tmp_path, capsys):
    out = tmp_path / "x.obj"
    assert run([*GENERATE, "--dtype", "float64", "-o", out], capsys)[0] == 0
    heights = [float(line.split()[2]) for line in out.read_text().splitlines() if line.startswith("v ")]
    expected = at.generate(at.FBS(0.5), 33, seed=3, dtype="float64").values
    # vertices run row by row from the first row; y up: the second number is the height
    np.testing.assert_array_equal(np.array(heights), expected.ravel())


@pytest.mark.parametrize("name", ["x.png", "x.r16", "x.glb"])
def test_formats_without_float64_refuse_it(tmp_path, capsys, name):
    code, _, err = run([*GENERATE, "--dtype", "float64", "-o", tmp_path / name], capsys)
    assert code == 2 and "--dtype" in err and "float64" in err and len(err.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == []


@pytest.fixture()
def utm_dem(tmp_path):
    y, x = np.mgrid[0:48, 0:40]
    z = 20.0 * np.exp(-((x - 20.0) ** 2 + (y - 24.0) ** 2) / 50.0)
    path = tmp_path / "utm.tif"
    write_dem(path, z, pixel_size=2.0, crs="EPSG:32633", origin=(500000.0, 4000000.0))
    return path, z


def test_sar_keeps_a_georeferenced_dem_where_it_is(utm_dem, tmp_path, capsys):
    path, _ = utm_dem
    out = tmp_path / "sar.tif"
    code, _, err = run(["sar", path, "-o", out, "-q"], capsys)
    assert code == 0, err
    with rasterio.open(out) as src, rasterio.open(path) as dem:
        assert src.crs == dem.crs and src.transform == dem.transform  # the image lies on the DEM


def test_sar_refuses_another_pixel_size_for_a_georeferenced_dem(utm_dem, tmp_path, capsys):
    path, _ = utm_dem
    code, _, err = run(["sar", path, "--pixel-size", "5", "-o", tmp_path / "sar.tif", "-q"], capsys)
    assert code == 2 and "--pixel-size 5 m" in err and "georeferenced" in err and len(err.strip().splitlines()) == 1
    assert "2 x 2 m" in err  # the DEM's own spacing
    assert not (tmp_path / "sar.tif").exists()
    # Its own spacing, repeated, is no disagreement.
    assert run(["sar", path, "--pixel-size", "2", "-o", tmp_path / "sar.tif", "-q"], capsys)[0] == 0


def test_sar_strength_npy(utm_dem, tmp_path, capsys):
    path, z = utm_dem
    strength = np.where(np.arange(40) < 20, 1.0, 4.0)[None, :].repeat(48, axis=0)
    np.save(tmp_path / "cover.npy", strength)  # no sidecar: only the values matter
    plain, scaled = tmp_path / "plain.tif", tmp_path / "scaled.tif"
    assert run(["sar", path, "-o", plain, "-q"], capsys)[0] == 0
    code, _, err = run(["sar", path, "--strength", tmp_path / "cover.npy", "-o", scaled, "-q"], capsys)
    assert code == 0, err
    with rasterio.open(plain) as a, rasterio.open(scaled) as b:
        base, cover = a.read(1)[::-1], b.read(1)[::-1]  # band 1: linear intensity, rows north-up on disk
    # ground geometry, no speckle: each node's intensity scales with its facet's strength
    lit = np.isfinite(base) & (base > 0)
    ratio = np.where(lit, cover / np.where(lit, base, 1.0), np.nan)
    np.testing.assert_allclose(ratio[:, :18][lit[:, :18]], 1.0, rtol=1e-5)
    np.testing.assert_allclose(ratio[:, 22:][lit[:, 22:]], 4.0, rtol=1e-5)
    code, _, err = run(
        ["sar", path, "--strength", tmp_path / "cover.npy", "--pixel-size", "3", "-o", tmp_path / "x.tif", "-q"], capsys
    )
    assert code == 2 and "--pixel-size" in err  # the DEM's own spacing, still


def test_sar_strength_of_the_wrong_shape(utm_dem, tmp_path, capsys):
    path, _ = utm_dem
    np.save(tmp_path / "cover.npy", np.ones((10, 10)))
    code, _, err = run(["sar", path, "--strength", tmp_path / "cover.npy", "-o", tmp_path / "x.tif", "-q"], capsys)
    assert code == 2 and "--strength" in err and "(10, 10)" in err


def test_analyze_without_spacing_reports_pixels(tmp_path, capsys):
    dem = at.generate(at.FBS(0.5), 129, seed=2)
    np.save(tmp_path / "raw.npy", dem.values)  # no sidecar: the spacing is unknown
    code, out, err = run(["analyze", tmp_path / "raw.npy", "--json", tmp_path / "raw.json"], capsys)
    assert code == 0, err
    assert " px " in out and " m " not in out and "lag of 1 px" in out
    record = json.loads((tmp_path / "raw.json").read_text())
    assert record["units"] == "pixel" and record["pixel_size"] == [1.0, 1.0]
    # with --pixel-size the same array is in meters, lags scaled by it
    code, out, _ = run(["analyze", tmp_path / "raw.npy", "--pixel-size", "2", "--json", tmp_path / "m.json"], capsys)
    meters = json.loads((tmp_path / "m.json").read_text())
    assert code == 0 and meters["units"] == "m" and "lag of 1 m" in out
    assert meters["lag_window"] == [2 * v for v in record["lag_window"]]


@pytest.mark.filterwarnings("ignore::rasterio.errors.NotGeoreferencedWarning")
def test_sidecars_name_the_byte_order_of_their_samples(tmp_path, capsys):
    for name, order in (("x.png", "big"), ("x.r16", "little")):
        assert run([*GENERATE, "-o", tmp_path / name], capsys)[0] == 0
        assert json.loads((tmp_path / f"{name}.json").read_text())["byte_order"] == order
    counts = np.fromfile(tmp_path / "x.r16", dtype="<u2").reshape(33, 33)
    with rasterio.open(tmp_path / "x.png") as src:  # GDAL decodes PNG's big-endian samples
        np.testing.assert_array_equal(src.read(1), counts)


@pytest.mark.parametrize(
    ("extra", "hint"),
    [
        (["--method", "stein", "--net", "quad"], "--net"),
        (["--method", "spectral", "--net", "triangle"], "--net"),
        (["--scheduler", "processes"], "--scheduler"),
        (["--address", "tcp://127.0.0.1:1"], "--address"),
    ],
)
def test_ignored_combinations_are_refused(tmp_path, capsys, extra, hint):
    code, _, err = run([*GENERATE, *extra, "-o", tmp_path / "x.tif"], capsys)
    assert code == 2 and hint in err and len(err.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == []


def test_tiles_write_the_dtype_asked_for(tmp_path, capsys):
    args = [
        "tiles",
        "fbs",
        "--hurst",
        "0.5",
        "--tile",
        "17",
        "--grid",
        "1x2",
        "--seed",
        "4",
        "-q",
        "--dtype",
        "float64",
    ]
    code, _, err = run([*args, "-o", tmp_path / "t"], capsys)
    assert code == 0, err
    tiles = sorted((tmp_path / "t").glob("*.tif"))
    assert len(tiles) == 2 and all(read_dem(t).dtype == np.float64 for t in tiles)
    code, _, err = run([*args, "--format", "png", "-o", tmp_path / "p"], capsys)
    assert code == 2 and "--dtype" in err and not (tmp_path / "p").exists()


def test_help_says_what_each_method_is(capsys):
    code, out, _ = run(["generate", "fbs", "--help"], capsys)
    text = " ".join(out.split())
    assert code == 0 and "Stein" in text and "spectral" in text and "(--method mpd only)" in text
