"""One DEM reader: a DEM given on the command line is read once, into one Grid, whatever the command
does with it; and one pixel-size rule: a ``--pixel-size`` that disagrees with a georeferenced DEM's
own spacing is refused, by every command, naming both."""

from __future__ import annotations

import collections
import functools

import numpy as np
import pytest
import rasterio.io

import anisoterrain as at
from anisoterrain import grid as grid_module
from anisoterrain import io
from anisoterrain.grid import Grid, as_grid

CRS = "EPSG:32633"


@pytest.fixture()
def dem(tmp_path):
    """A 129 x 129 FBS terrain at 1 m in UTM 33N, as a GeoTIFF in a folder of its own."""
    folder = tmp_path / "in"
    folder.mkdir()
    path = folder / "dem.tif"
    terrain = at.generate(at.FBS(0.5, sigma=2.0), 129, seed=4, pixel_size=1.0, dtype="float64")
    io.write_dem(path, terrain, crs=CRS, origin=(500000.0, 4100000.0))
    return path


@pytest.fixture()
def counted(monkeypatch, dem):
    """How often the DEM file is read (the io reader, the GeoTIFF reader, rasterio's sample reads of
    that file) and how often an array or a DataArray becomes a Grid, while the CLI runs."""
    counts = collections.Counter()

    def counting(key, function, file_only=False):
        @functools.wraps(function)
        def wrapper(*args, **kwargs):
            if not file_only or str(args[0].name).endswith(dem.name):
                counts[key] += 1
            return function(*args, **kwargs)

        return wrapper

    monkeypatch.setattr(io, "read_dem", counting("read_dem", io.read_dem))
    tif = io.FORMATS[".tif"]
    reader = io.Format(counting("read_geotiff", tif.reader), tif.writer, tif.streaming, tif.description)
    monkeypatch.setitem(io.FORMATS, ".tif", reader)
    monkeypatch.setattr(rasterio.io.DatasetReader, "read", counting("samples", rasterio.io.DatasetReader.read, True))
    monkeypatch.setattr(grid_module, "_from_dataarray", counting("to_grid", grid_module._from_dataarray))
    monkeypatch.setattr(grid_module, "_from_array", counting("to_grid", grid_module._from_array))
    return counts


ONCE = {"read_dem": 1, "read_geotiff": 1, "samples": 1, "to_grid": 1}

COMMANDS = {
    "sar": lambda dem, out: ["sar", dem, "-o", out / "sar.tif", "--figure", out / "f.png", "--view", out / "v.html"],
    "generate like": lambda dem, out: ["generate", "like", dem, "--model", "fbs", "-o", out / "like.tif"],
    "analyze": lambda dem, out: ["analyze", dem, "--json", out / "a.json", "--plot", out / "a.png"],
    "refine": lambda dem, out: ["refine", dem, "--factor", "2", "-o", out / "fine.tif"],
    "fit": lambda dem, out: ["fit", dem, "--model", "fbs", "--blocks", "2", "--json", out / "fit.json"],
    "view": lambda dem, out: ["view", dem, "--analysis", "-o", out / "v.html"],
    "convert": lambda dem, out: ["convert", dem, out / "x.npy"],
}


@pytest.mark.parametrize("command", list(COMMANDS))
def test_the_dem_is_read_and_converted_once(command, dem, counted, tmp_path, run):
    out = tmp_path / "out"
    out.mkdir()
    done = run(COMMANDS[command](dem, out) + (["-q"] if command in ("sar", "generate like", "refine") else []))
    assert done.exit_code == 0, done.stderr
    assert dict(counted) == ONCE
    assert list(out.iterdir())  # it did its work from that one reading


def test_as_grid_returns_a_grid_as_it_is(dem):
    grid = as_grid(dem)
    assert isinstance(grid, Grid) and grid.source == str(dem) and grid.crs == CRS
    assert as_grid(grid) is grid and as_grid(grid, pixel_size=1.0) is grid
    wider = as_grid(grid, pixel_size=(2.0, 3.0))
    assert wider.pixel_size == (2.0, 3.0) and wider.x[0] == grid.x[0] and wider.x[1] - wider.x[0] == 2.0
    assert wider.heights is grid.heights  # a new spacing, not a new reading


def test_a_grid_and_its_dataarray_are_the_same_dem(dem):
    grid = as_grid(dem)
    array = grid.to_dataarray()
    assert array.dims == ("y", "x") and array.attrs["crs"] == CRS and array.attrs["pixel_size"] == 1.0
    back = as_grid(array)
    np.testing.assert_array_equal(back.heights, grid.heights)
    np.testing.assert_array_equal(back.x, grid.x)
    np.testing.assert_array_equal(back.y, grid.y)
    assert (back.pixel_size, back.north_up, back.crs) == (grid.pixel_size, grid.north_up, grid.crs)
    window = grid[10:20, 30:45]
    assert window.shape == (10, 15) and window.x[0] == grid.x[30] and window.pixel_size == grid.pixel_size


def test_the_library_takes_the_grid(dem):
    """The functions a command calls take the Grid and give what they give for the file."""
    from anisoterrain.analysis import directional_hurst

    grid = as_grid(dem)
    from_grid, from_file = directional_hurst(grid, directions=8), directional_hurst(dem, directions=8)
    np.testing.assert_array_equal(from_grid.hurst, from_file.hurst)
    fitted = at.fit(grid, "fbs", blocks=2)
    assert fitted.model.hurst == at.fit(dem, "fbs", blocks=2).model.hurst
    like = at.generate_like(grid, "fbs", seed=1)
    assert like.attrs["crs"] == CRS and like.attrs["like"] == str(dem) and like.shape == grid.shape
    np.testing.assert_array_equal(like.x.values, grid.x)


# --- one pixel-size rule ----------------------------------------------------------------------

REFUSING = {
    "analyze": lambda dem, out: ["analyze", dem, "--json", out / "a.json"],
    "fit": lambda dem, out: ["fit", dem, "--json", out / "fit.json"],
    "refine": lambda dem, out: ["refine", dem, "--factor", "2", "-o", out / "fine.tif"],
    "view": lambda dem, out: ["view", dem, "-o", out / "v.html"],
    "sar": lambda dem, out: ["sar", dem, "-o", out / "sar.tif"],
    "convert": lambda dem, out: ["convert", dem, out / "x.tif"],
    "generate like": lambda dem, out: ["generate", "like", dem, "-o", out / "like.tif"],
}


@pytest.mark.parametrize("command", list(REFUSING))
def test_a_pixel_size_that_disagrees_with_the_georeferencing_is_refused(command, dem, tmp_path, run):
    out = tmp_path / "out"
    out.mkdir()
    done = run([*REFUSING[command](dem, out), "--pixel-size", "5"])
    assert done.exit_code == 2 and done.stdout == ""
    assert done.stderr.count("\n") == 1 and done.stderr.startswith("anisoterrain: error: ")
    # Both spacings, and where the DEM's comes from.
    assert "--pixel-size 5 m" in done.stderr and "own spacing 1 x 1 m" in done.stderr and CRS in done.stderr
    assert list(out.iterdir()) == []


@pytest.mark.parametrize("command", ["analyze", "sar", "refine"])
def test_a_pixel_size_equal_to_the_georeferencing_is_accepted(command, dem, tmp_path, run):
    out = tmp_path / "out"
    out.mkdir()
    quick = {"analyze": ["--no-search", "--no-scales", "--no-axes"], "sar": ["-q"], "refine": ["-q"]}[command]
    done = run([*REFUSING[command](dem, out), "--pixel-size", "1", *quick])
    assert done.exit_code == 0, done.stderr
    assert list(out.iterdir())


def test_a_pixel_size_sets_the_spacing_of_a_dem_without_georeferencing(tmp_path, run):
    bare = tmp_path / "bare.npy"
    np.save(bare, at.generate(at.FBS(0.5), 129, seed=4).values)  # no sidecar: no spacing of its own
    out = tmp_path / "a.json"
    done = run(["analyze", bare, "--pixel-size", "5", "--no-search", "--no-scales", "--no-axes", "--json", out])
    assert done.exit_code == 0, done.stderr
    assert "lag of 1 m" in done.stdout and '"pixel_size": [\n  5.0,\n  5.0\n ]' in out.read_text()
