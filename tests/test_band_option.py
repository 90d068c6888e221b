"""``--band`` on every command that reads a DEM, and ``read_dem(path, band=)``: tested from the CLI
as a user types it, on a 3-band GeoTIFF whose bands are known and different (a flat band, an
fBm, a plane), against the same band written alone as a single-band GeoTIFF."""

from __future__ import annotations

import base64
import json
import re

import numpy as np
import pytest
import xarray as xr

import anisoterrain as at
from anisoterrain.io import read_dataset, read_dem, write_dataset

PIXEL, N = 10.0, 65
NAMES = ("flat", "height", "ramp")
#: The plane of band 3, meters per meter along x (east) and y (north).
SLOPE_X, SLOPE_Y = 0.3, 0.11


def _write_north_up(path, bands, names):
    """``bands`` (rows north-up, row 0 the northern edge) as a float64 GeoTIFF with descriptions."""
    import rasterio
    from affine import Affine

    transform = Affine(PIXEL, 0.0, 500000.0, 0.0, -PIXEL, 5000000.0 + N * PIXEL)
    with rasterio.open(
        path, "w", driver="GTiff", width=N, height=N, count=len(bands), dtype="float64",
        crs="EPSG:32633", transform=transform, nodata=np.nan,
    ) as dst:  # fmt: skip
        for k, (band, name) in enumerate(zip(bands, names, strict=True), start=1):
            dst.write(band, k)
            dst.set_band_description(k, name)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """(scene.tif with bands flat, height, ramp; one.tif with the height band alone; the bands north-up)."""
    folder = tmp_path_factory.mktemp("bands")
    fbm = at.generate(at.FBS(0.7), N, seed=4, relief=80.0).values[::-1].astype(np.float64)
    rows, cols = np.mgrid[0:N, 0:N]
    ramp = SLOPE_X * cols * PIXEL + SLOPE_Y * (N - 1 - rows) * PIXEL  # y grows northward, up the file
    bands = (np.full((N, N), 5.0), fbm, ramp)
    _write_north_up(folder / "scene.tif", bands, NAMES)
    _write_north_up(folder / "one.tif", bands[1:2], ("height",))
    return folder / "scene.tif", folder / "one.tif", bands


def _north_up(path):
    """The heights of a DEM file, rows north-up (as the GeoTIFF stores them)."""
    return read_dem(path).values[::-1]


# --- the API ---------------------------------------------------------------------------------


def test_read_dem_reads_the_band_by_index_and_by_name(files, recwarn):
    scene, _, bands = files
    for band, expect in ((None, 0), (1, 0), (2, 1), (3, 2), ("height", 1), ("ramp", 2)):
        dem = read_dem(scene, band=band)
        np.testing.assert_array_equal(dem.values[::-1], bands[expect])
        assert dem.name == NAMES[expect]
    assert not recwarn.list  # the API is quiet about the other bands: the note is the CLI's


@pytest.mark.parametrize("band", [0, 4, -1, "nosuch", 2.0, True])
def test_read_dem_refuses_a_band_it_does_not_have(files, band):
    message = (
        f"input scene.tif has 3 bands (flat, height, ramp): band must be 1 to 3 or one of those names, got {band!r}"
    )
    with pytest.raises(ValueError, match=re.escape(message)):
        read_dem(files[0], band=band)


def test_single_band_formats_take_band_1_only(files, tmp_path):
    _, one, bands = files
    np.testing.assert_array_equal(_north_up(one), read_dem(one, band=1).values[::-1])
    with pytest.raises(ValueError, match=re.escape("input one.tif has one band (height): band must be 1")):
        read_dem(one, band=2)
    npy = tmp_path / "h.npy"
    at.io.write_dem(npy, bands[1], pixel_size=PIXEL)
    np.testing.assert_array_equal(read_dem(npy, band=1).values, bands[1])
    with pytest.raises(ValueError, match=re.escape("input h.npy has one band: band must be 1, got 2")):
        read_dem(npy, band=2)


def test_as_grid_reads_the_band_of_a_file_and_of_a_dataset(files):
    from anisoterrain.grid import as_grid

    scene, _, bands = files
    np.testing.assert_array_equal(as_grid(scene, band=3).heights[::-1], bands[2])
    ds = read_dataset(scene)
    np.testing.assert_array_equal(as_grid(ds, band=2).heights, as_grid(ds, band="height").heights)
    with pytest.raises(ValueError, match="input Dataset has 3 bands"):
        as_grid(ds, band=5)


def _dataset(bands):
    coords = {"y": np.arange(N) * PIXEL, "x": np.arange(N) * PIXEL}
    return xr.Dataset({name: (("y", "x"), band) for name, band in zip(NAMES, bands, strict=True)}, coords=coords)


def test_netcdf_and_zarr_bands_are_their_2d_variables(files, tmp_path, run):
    """A file of several variables without ``height`` is refused without a band; ``band``
    names one, or counts them (1-based) in the file's order."""
    pytest.importorskip("h5netcdf")
    bands = files[2]
    nc = write_dataset(tmp_path / "scene.nc", _dataset(bands))
    store = tmp_path / "scene.zarr"
    _dataset(bands).drop_vars("height").to_zarr(store, zarr_format=2, consolidated=True)
    np.testing.assert_array_equal(read_dem(nc, band=3).values, bands[2])
    np.testing.assert_array_equal(read_dem(nc, band="height").values, bands[1])  # "height": the default too
    np.testing.assert_array_equal(read_dem(nc).values, bands[1])
    np.testing.assert_array_equal(read_dem(store, band=2).values, bands[2])  # flat, ramp: the 2nd is ramp
    with pytest.raises(ValueError, match=r"give band \(--band N or NAME\)"):
        read_dem(store)
    with pytest.raises(ValueError, match=re.escape("input scene.zarr has 2 bands (flat, ramp)")):
        read_dem(store, band="height")
    out = tmp_path / "ramp.npy"
    assert run(["convert", nc, out, "--band", "ramp"]).exit_code == 0
    np.testing.assert_array_equal(np.load(out), bands[2])


# --- the CLI ---------------------------------------------------------------------------------


@pytest.mark.parametrize("band", ["2", "height"])
def test_convert_writes_the_band(files, tmp_path, run, band):
    scene, _, bands = files
    out = tmp_path / "band.npy"
    done = run(["convert", scene, out, "--band", band])
    assert done.exit_code == 0, done.stderr
    np.testing.assert_array_equal(np.load(out)[::-1], bands[1])  # .npy rows: y increasing
    assert "note:" not in done.stderr


def test_without_band_the_note_names_the_bands(files, tmp_path, run):
    scene, _, bands = files
    out = tmp_path / "first.npy"
    done = run(["convert", scene, out])
    assert done.exit_code == 0
    np.testing.assert_array_equal(np.load(out)[::-1], bands[0])
    assert done.stderr.splitlines()[0] == (
        "note: input scene.tif has 3 bands (flat, height, ramp); reading band 1 (flat); "
        "give --band N or NAME to read another"
    )


QUICK_ANALYZE = ["--directions", "4", "--no-search", "--no-scales", "--no-axes"]


def test_analyze_reads_the_band(files, run):
    scene, one, _ = files
    flat = run(["analyze", scene, *QUICK_ANALYZE])  # band 1 is flat
    assert flat.exit_code == 2 and "no relief" in flat.stderr
    assert "note: input scene.tif has 3 bands" in flat.stderr
    banded = run(["analyze", scene, "--band", "2", *QUICK_ANALYZE])
    alone = run(["analyze", one, *QUICK_ANALYZE])
    assert banded.exit_code == alone.exit_code == 0
    assert banded.stdout == alone.stdout
    # A plane's increments grow as the lag along the axes (azimuths 0 and 90, exact lattice
    # vectors): H = 1 exactly, with r^2 = 1 (eq 6-9 on |z(x + l) - z(x)| = l |grad z . u|).
    plane = run(["analyze", scene, "--band", "ramp", *QUICK_ANALYZE])
    assert plane.exit_code == 0, plane.stderr
    rows = {float(r.split()[0]): r.split() for r in plane.stdout.splitlines()[1:5]}
    for azimuth in (0.0, 90.0):
        assert abs(float(rows[azimuth][1]) - 1.0) < 1e-3 and float(rows[azimuth][4]) > 0.9999


def _page_heights(path):
    """The heights of a view page (its data block: 16-bit counts, offset and scale) and its scale."""
    page = path.read_text()
    block = re.search(r'<script[^>]*type="application/json"[^>]*>(.*?)</script>', page, re.DOTALL).group(1)
    data = json.loads(block)
    grid, h = data["grid"], data["heights"]
    counts = np.frombuffer(base64.b64decode(h["data"]), dtype="<u2").reshape(grid["rows"], grid["cols"])
    return h["offset"] + counts * h["scale"], h["scale"]


def test_view_shows_the_band(files, tmp_path, run):
    scene, _, bands = files
    out = tmp_path / "v.html"
    assert run(["view", scene, "-o", out, "--band", "2"]).exit_code == 0
    heights, scale = _page_heights(out)
    rows_up = heights if np.allclose(heights, bands[1], atol=scale) else heights[::-1]
    assert np.max(np.abs(rows_up - bands[1])) <= scale / 2 + 1e-9  # within half a count


def test_sar_images_the_band(files, tmp_path, run):
    scene, one, _ = files
    banded, alone = tmp_path / "banded.tif", tmp_path / "alone.tif"
    assert run(["sar", scene, "-o", banded, "--band", "height", "-q"]).exit_code == 0
    assert run(["sar", one, "-o", alone, "-q"]).exit_code == 0
    a, b = read_dataset(banded), read_dataset(alone)
    for name in a.data_vars:
        np.testing.assert_array_equal(a[name].values, b[name].values)
    assert a["intensity"].std() > 0  # the fBm, not the flat band (one incidence everywhere)


def test_fit_fits_the_band(files, tmp_path, run):
    scene, one, _ = files
    assert "no relief" in run(["fit", scene, "--blocks", "0"]).stderr
    records = []
    for args in ([scene, "--band", "2"], [one]):
        out = tmp_path / f"fit{len(records)}.json"
        assert run(["fit", *args, "--model", "fbs", "--blocks", "0", "--json", out]).exit_code == 0
        record = json.loads(out.read_text())
        record.pop("dem")
        records.append(record)
    assert records[0] == records[1]


def test_refine_refines_the_band(files, tmp_path, run):
    scene, one, bands = files
    banded, alone = tmp_path / "banded.tif", tmp_path / "alone.tif"
    common = ["--factor", "2", "--seed", "3", "--subgrid-hurst", "0.7", "-q"]
    assert run(["refine", scene, "--band", "2", "-o", banded, *common]).exit_code == 0
    assert run(["refine", one, "-o", alone, *common]).exit_code == 0
    np.testing.assert_array_equal(_north_up(banded), _north_up(alone))


def test_generate_like_follows_the_band(files, tmp_path, run):
    scene, one, bands = files
    banded, alone = tmp_path / "banded.tif", tmp_path / "alone.tif"
    common = ["--model", "fbs", "--seed", "5", "-q"]
    assert run(["generate", "like", scene, "--band", "2", "-o", banded, *common]).exit_code == 0
    assert run(["generate", "like", one, "-o", alone, *common]).exit_code == 0
    new = _north_up(banded)
    np.testing.assert_array_equal(new, _north_up(alone))
    # Rescaled to the band's height range (float32 output: to its rounding).
    np.testing.assert_allclose([new.min(), new.max()], [bands[1].min(), bands[1].max()], rtol=1e-6)


COMMANDS = {
    "analyze": lambda dem, out: ["analyze", dem, *QUICK_ANALYZE],
    "convert": lambda dem, out: ["convert", dem, out / "x.npy"],
    "view": lambda dem, out: ["view", dem, "-o", out / "x.html"],
    "sar": lambda dem, out: ["sar", dem, "-o", out / "x.tif", "-q"],
    "fit": lambda dem, out: ["fit", dem, "--blocks", "0"],
    "refine": lambda dem, out: ["refine", dem, "--factor", "2", "-o", out / "x.tif", "-q"],
    "generate like": lambda dem, out: ["generate", "like", dem, "-o", out / "x.tif", "-q"],
}


@pytest.mark.parametrize("command", list(COMMANDS))
@pytest.mark.parametrize("band", ["4", "0", "nosuch"])
def test_a_band_the_file_lacks_is_one_line_naming_the_bands(files, tmp_path, run, command, band):
    done = run([*COMMANDS[command](files[0], tmp_path), "--band", band])
    assert done.exit_code == 2
    shown = band if band.isdigit() else repr(band)
    assert done.stderr == (
        "anisoterrain: error: input scene.tif has 3 bands (flat, height, ramp): band must be 1 to 3 or one of "
        f"those names, got {shown}\n"
    )
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("command", list(COMMANDS))
def test_band_2_of_a_single_band_file_is_refused(files, tmp_path, run, command):
    done = run([*COMMANDS[command](files[1], tmp_path), "--band", "2"])
    assert done.exit_code == 2
    assert (
        done.stderr == "anisoterrain: error: input one.tif has one band (height): band must be 1 or its name, got 2\n"
    )
