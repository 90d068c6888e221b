"""No command writes onto its own input; broken inputs are refused; no silent wrong output.

- an output that is the input (the same path, a hard link, a file inside an input Zarr, the
  input's second file) is refused with ``--force`` too, and the input is left byte for byte;
- every output option checks its extension against its format (``sar --view s.txt``);
- a truncated ENVI data file, a Zarr store with a missing chunk (unless ``--allow-missing``) and a
  sidecar whose fields disagree with themselves or the data are refused;
- a reprojection to a geographic CRS keeps the pixel count and refuses a resolution in meters;
- ``tiles --force`` with a smaller grid leaves no tile of the old set.
"""

from __future__ import annotations

import json
import math
import os

import numpy as np
import pytest


def _one_line_error(done, *words):
    assert done.exit_code == 2, done.output
    assert done.stderr.count("\n") == 1 and done.stderr.startswith("anisoterrain: error: "), done.stderr
    for word in words:
        assert word in done.stderr, (word, done.stderr)


@pytest.fixture
def dem(tmp_path, run):
    path = tmp_path / "d.tif"
    done = run(
        ["generate", "fbs", "--hurst", "0.5", "--size", "65", "--seed", "4", "--crs", "EPSG:32633", "-q", "-o", path]
    )
    assert done.exit_code == 0, done.output
    return path


def test_no_command_writes_onto_its_own_input(tmp_path, run, dem):
    original = dem.read_bytes()
    link = tmp_path / "link.tif"
    os.link(dem, link)
    cases = [
        ["sar", dem, "-o", dem, "--force"],
        ["sar", tmp_path / "missing.tif", "-o", tmp_path / "missing.tif", "--force"],  # refused before reading
        ["sar", dem, "-o", tmp_path / "s.tif", "--figure", dem, "--force"],
        ["refine", link, "-o", dem, "--factor", "2", "--force"],  # a hard link of the output
        ["generate", "like", dem, "-o", dem, "--force"],
        ["analyze", dem, "--plot", dem, "--force"],
        ["analyze", dem, "--scale-plot", link, "--force"],
        ["fit", dem, "--plot", dem, "--force"],
        ["convert", dem, link, "--force"],
        ["landforms", dem, "--plot", link, "--force"],
    ]
    for args in cases:
        done = run(args)
        _one_line_error(done, "is the input", "write to another file")
    assert dem.read_bytes() == original and link.read_bytes() == original


def test_no_output_inside_an_input_zarr_nor_onto_a_second_input(tmp_path, run, dem):
    store = tmp_path / "d.zarr"
    assert run(["convert", dem, store]).exit_code == 0
    before = sorted(p.relative_to(store) for p in store.rglob("*"))
    _one_line_error(run(["analyze", store, "--plot", store / "p.png"]), "--plot", "is the input DEM")
    _one_line_error(run(["convert", store, store, "--force"]), "OUT", "is the input DEM")
    assert sorted(p.relative_to(store) for p in store.rglob("*")) == before
    strength = tmp_path / "strength.tif"
    strength.write_bytes(dem.read_bytes())
    _one_line_error(run(["sar", dem, "--strength", strength, "-o", strength, "--force"]), "is the input of --strength")


@pytest.mark.parametrize(
    ("args", "option", "suffix"),
    [
        (["sar", "{dem}", "-o", "{tmp}/s.tif", "--view", "{tmp}/s.txt"], "--view", "'txt'"),
        (["sar", "{dem}", "-o", "{tmp}/s.tif", "--png", "{tmp}/s.jpg"], "--png", "'jpg'"),
        (["sar", "{dem}", "-o", "{tmp}/s.zarr"], "--output", "'zarr'"),
        (["view", "{dem}", "-o", "{tmp}/v.txt"], "--output", "'txt'"),
        (["analyze", "{dem}", "--json", "{tmp}/a.txt"], "--json", "'txt'"),
        (["refine", "{dem}", "-o", "{tmp}/r.txt", "--factor", "2"], "--output", "'txt'"),
        (["generate", "fbs", "--hurst", "0.5", "-o", "{tmp}/g.html"], "--output", "'html'"),
    ],
)
def test_every_output_option_checks_its_extension(tmp_path, run, dem, args, option, suffix):
    done = run([a.format(dem=dem, tmp=tmp_path) for a in args])
    _one_line_error(done, option, "unsupported extension", suffix)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.tif"]


def test_a_truncated_envi_file_is_refused(tmp_path, run, dem):
    from anisoterrain import AnisoterrainError
    from anisoterrain.io import read_dem

    assert run(["convert", dem, tmp_path / "e.hdr"]).exit_code == 0
    data = tmp_path / "e.dat"
    size = data.stat().st_size
    assert size == 65 * 65 * 4  # float32 samples, no header offset: the header's own arithmetic
    with open(data, "r+b") as handle:
        handle.truncate(size - 4 * 65 * 10)  # ten lines lost
    with pytest.raises(AnisoterrainError, match="truncated"):
        read_dem(tmp_path / "e.hdr")
    for command in (["analyze", tmp_path / "e.hdr"], ["sar", data, "-o", tmp_path / "s.tif"]):
        _one_line_error(run(command), "e.dat holds", "truncated")


def test_a_zarr_store_with_a_missing_chunk_is_refused_unless_allowed(tmp_path, run):
    from anisoterrain import AnisoterrainError
    from anisoterrain.io import read_dem, write_dem

    heights = np.arange(64 * 64, dtype=np.float32).reshape(64, 64)
    heights[:32, :32] = np.nan  # a chunk of NaN only is stored too: it is not "missing"
    store = tmp_path / "z.zarr"
    write_dem(store, heights, pixel_size=1.0, chunks=(32, 32))
    np.testing.assert_array_equal(read_dem(store).values, heights)
    os.remove(store / "height" / "1.1")  # rows 32-63, cols 32-63
    with pytest.raises(AnisoterrainError, match="1 of the 4 chunks of 'height' are missing"):
        read_dem(store)
    holes = read_dem(store, allow_missing=True).values
    assert np.isnan(holes[32:, 32:]).all()
    np.testing.assert_array_equal(holes[32:, :32], heights[32:, :32])
    _one_line_error(run(["analyze", store]), "missing", "--allow-missing")
    assert run(["convert", store, tmp_path / "z.tif", "--allow-missing"]).exit_code == 0


@pytest.mark.parametrize(
    ("field", "value", "words"),
    [
        ("pixel_size", -5, "pixel_size in"),
        ("pixel_size", "abc", "pixel_size in"),
        ("pixel_size_y", 0, "pixel_size_y in"),
        ("x_min", float("nan"), "x_min in"),
        ("rows", 7, "rows and cols in"),
        ("cols", 64, "rows and cols in"),
        ("dtype", "int16", "dtype in"),
        ("row_order", "sideways", "row_order in"),
        ("crs", "EPSG:99999999", "crs in"),
    ],
)
def test_sidecar_fields_are_checked_against_the_data(tmp_path, field, value, words):
    from anisoterrain import AnisoterrainError
    from anisoterrain.io import read_dem, sidecar_path, write_dem

    heights = np.arange(12.0 * 9).reshape(12, 9)
    path = tmp_path / "h.npy"
    write_dem(path, heights, pixel_size=2.0)
    side = sidecar_path(path)
    meta = json.loads(side.read_text())
    meta[field] = value
    side.write_text(json.dumps(meta))
    with pytest.raises(AnisoterrainError, match=words):
        read_dem(path)


def test_a_sidecar_of_a_16_bit_heightmap_is_checked(tmp_path):
    from anisoterrain import AnisoterrainError
    from anisoterrain.io import read_dem, sidecar_path, write_dem

    for ext in (".png", ".r16"):
        path = tmp_path / f"h{ext}"
        write_dem(path, np.arange(12.0 * 9).reshape(12, 9), pixel_size=2.0)
        meta = json.loads(sidecar_path(path).read_text())
        for field, value in (("pixel_size", -5), ("height_scale", 0), ("rows", -3)):
            sidecar_path(path).write_text(json.dumps({**meta, field: value}))
            with pytest.raises(AnisoterrainError, match=f"{'rows' if field == 'rows' else field}"):
                read_dem(path)


def test_a_reprojection_to_degrees_keeps_the_pixel_count(tmp_path, run, dem):
    """2 m UTM pixels to EPSG:4326: the square degree pixel of the same count, whose size is the
    geometric mean of 2 m in degrees of longitude and of latitude at the centre (pyproj's geodesic)."""
    import pyproj
    import rasterio

    out = tmp_path / "g.tif"
    done = run(["convert", dem, out, "--crs", "EPSG:4326"])
    assert done.exit_code == 0, done.output
    with rasterio.open(dem) as src:
        lon, lat = pyproj.Transformer.from_crs(src.crs, "EPSG:4326", always_xy=True).transform(*src.xy(32, 32))
    geod = pyproj.Geod(ellps="WGS84")
    east = geod.inv(lon, lat, lon + 1e-3, lat)[2] / 1e-3  # meters per degree
    north = geod.inv(lon, lat, lon, lat + 1e-3)[2] / 1e-3
    expected = math.sqrt((2.0 / east) * (2.0 / north))
    with rasterio.open(out) as src:
        assert src.crs.is_geographic
        assert src.res[0] == pytest.approx(expected, rel=0.02) and src.res[1] == pytest.approx(expected, rel=0.02)
        heights = src.read(1)
    assert heights.size == pytest.approx(65 * 65, rel=0.1)  # the footprint's bounding box, rotated a little
    assert np.isfinite(heights).mean() > 0.9
    _one_line_error(
        run(["convert", dem, tmp_path / "g2.tif", "--crs", "EPSG:4326", "--resolution", "2"]),
        "--resolution",
        "at least 2 x 2 pixels",
        "degrees",
    )
    assert not (tmp_path / "g2.tif").exists()


def test_tiles_force_with_a_smaller_grid_leaves_no_stale_tile(tmp_path, run):
    out = tmp_path / "tiles"
    command = ["tiles", "fbs", "--hurst", "0.5", "--tile", "17", "-q", "-o", out]
    assert run([*command, "--grid", "3x3", "--format", "png"]).exit_code == 0
    (out / "notes.txt").write_text("mine")
    _one_line_error(run([*command, "--grid", "2x2", "--format", "npy"]), "exists", "--force")
    assert run([*command, "--grid", "2x2", "--format", "npy", "--force"]).exit_code == 0
    index = json.loads((out / "index.json").read_text())
    expected = {f"tile_{r}_{c}.npy" for r in range(2) for c in range(2)}
    assert {p.name for p in out.iterdir()} == expected | {f"{n}.json" for n in expected} | {"index.json", "notes.txt"}
    assert len(index["tiles"]) == 4


def test_a_layer_set_in_another_format_replaces_the_earlier_set(tmp_path):
    import xarray as xr

    from anisoterrain.io import write_layer_set

    def layer(name, value):
        coords = {"y": np.arange(8.0), "x": np.arange(9.0)}
        return xr.DataArray(
            np.full((8, 9), value), dims=("y", "x"), coords=coords, name=name, attrs={"units": "m", "long_name": name}
        )

    out = tmp_path / "set"
    write_layer_set(out, [layer("a", 0.0), layer("b", 1.0)], fmt="tif")
    (out / "notes.txt").write_text("mine")
    write_layer_set(out, [layer("a", 2.0)], fmt="npy", force=True)
    assert sorted(p.name for p in out.iterdir()) == ["a.npy", "a.npy.json", "layers.json", "notes.txt"]
