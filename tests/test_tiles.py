"""Seamless tiles: neighbours share identical edges; the index places every tile."""

from __future__ import annotations

import json

import numpy as np
import pytest

import anisoterrain as at
from anisoterrain.generation.tiles import tile_windows, write_tiles


def test_tile_windows_overlap_by_one():
    windows = tile_windows(5, (2, 3))
    assert windows[(0, 0)] == (0, 0, 5, 5)
    assert windows[(1, 2)] == (4, 8, 5, 5)
    with pytest.raises(ValueError, match="tile"):
        tile_windows(1, (2, 2))
    with pytest.raises(ValueError, match="grid"):
        tile_windows(5, (0, 2))


@pytest.mark.parametrize("model", [at.FBS(0.6), at.CFBS(0.3, 0.7, azimuth=25)])
def test_written_tiles_share_edges_and_match_the_mosaic(tmp_path, model):
    index = write_tiles(model, tmp_path, tile=33, grid=(2, 3), seed=4, fmt="npy")
    assert json.loads((tmp_path / "index.json").read_text()) == index
    tiles = {(t["row"], t["col"]): np.load(tmp_path / t["file"]) for t in index["tiles"]}
    for (i, j), tile in tiles.items():
        if (i, j + 1) in tiles:
            assert np.array_equal(tile[:, -1], tiles[(i, j + 1)][:, 0])
        if (i + 1, j) in tiles:
            assert np.array_equal(tile[-1, :], tiles[(i + 1, j)][0, :])
    mosaic = at.generate(model, index["mosaic_shape"], seed=4).values
    for t in index["tiles"]:
        r, c = t["pixel_offset"]
        assert np.array_equal(tiles[(t["row"], t["col"])], mosaic[r : r + 33, c : c + 33])


def test_tiles_refuse_median_slope_and_existing_index(tmp_path):
    with pytest.raises(ValueError, match="relief"):
        write_tiles(at.FBS(0.5), tmp_path, tile=9, grid=(1, 2), seed=0, fmt="npy", median_slope=20.0)
    write_tiles(at.FBS(0.5), tmp_path, tile=9, grid=(1, 2), seed=0, fmt="npy")
    with pytest.raises(FileExistsError):
        write_tiles(at.FBS(0.5), tmp_path, tile=9, grid=(1, 2), seed=0, fmt="npy")


def test_tiles_cli_unreal_size_by_name(tmp_path):
    from anisoterrain.cli import main

    with pytest.raises(SystemExit) as done:
        main(
            [
                "tiles",
                "fbs",
                "--hurst",
                "0.5",
                "--tile",
                "unreal-1009",
                "--grid",
                "1x2",
                "--format",
                "npy",
                "-q",
                "-o",
                str(tmp_path / "t"),
            ]
        )
    assert done.value.code == 0
    index = json.loads((tmp_path / "t" / "index.json").read_text())
    assert index["tile"] == 1009 and len(index["tiles"]) == 2


@pytest.mark.parametrize(
    "args, word",
    [
        (["--grid", "4"], "--grid"),
        (["--tile", "1"], "--tile"),
        (["--relief", "-5"], "--relief"),
        (["--origin", "1;2"], "--origin"),
    ],
)
def test_tiles_cli_errors(tmp_path, capsys, args, word):
    from anisoterrain.cli import main

    with pytest.raises(SystemExit) as done:
        main(["tiles", "fbs", "--hurst", "0.5", "-o", str(tmp_path / "t"), *args])
    assert done.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and word in err[0]


@pytest.mark.filterwarnings("ignore::rasterio.errors.NotGeoreferencedWarning")  # a raw PNG read
@pytest.mark.parametrize("fmt", ["r16", "png"])
def test_16_bit_tiles_share_one_height_scale_and_their_seams(tmp_path, fmt):
    from anisoterrain.io import read_dem

    index = write_tiles(at.FBS(0.5), tmp_path, tile=33, grid=(2, 2), seed=1, fmt=fmt)
    metas = [json.loads((tmp_path / f"{t['file']}.json").read_text()) for t in index["tiles"]]
    assert len({(m["height_scale"], m["height_offset"]) for m in metas}) == 1
    # The stored counts (not only the heights) agree along every seam.
    counts = {}
    for t in index["tiles"]:
        path = tmp_path / t["file"]
        if fmt == "r16":
            raw = np.fromfile(path, dtype="<u2").reshape(33, 33)
        else:
            import rasterio

            with rasterio.open(path) as src:
                raw = src.read(1)
        counts[(t["row"], t["col"])] = raw
    assert np.array_equal(counts[(0, 0)][:, -1], counts[(0, 1)][:, 0])
    # The files are north-up: a tile's top file row is its last DEM row.
    assert np.array_equal(counts[(0, 0)][0, :], counts[(1, 0)][-1, :])
    # The mosaic's range is what the counts span.
    mosaic = at.generate(at.FBS(0.5), index["mosaic_shape"], seed=1).values
    assert index["height_range"] == [float(mosaic.min()), float(mosaic.max())]
    assert read_dem(tmp_path / f"tile_0_0.{fmt}").shape == (33, 33)


def _cli(*args):
    from anisoterrain.cli import main

    with pytest.raises(SystemExit) as done:
        main([str(a) for a in args])
    assert done.value.code == 0


def test_tiles_cli_relief_is_one_scale_for_the_mosaic(tmp_path):
    out = tmp_path / "t"
    _cli(
        "tiles",
        "fbs",
        "--hurst",
        0.5,
        "--tile",
        17,
        "--grid",
        "2x3",
        "--relief",
        100,
        "--format",
        "npy",
        "-q",
        "-o",
        out,
    )
    index = json.loads((out / "index.json").read_text())
    tiles = {(t["row"], t["col"]): np.load(out / t["file"]) for t in index["tiles"]}
    # Shared edges are identical after the rescaling.
    for (i, j), tile in tiles.items():
        if (i, j + 1) in tiles:
            assert np.array_equal(tile[:, -1], tiles[(i, j + 1)][:, 0])
        if (i + 1, j) in tiles:
            assert np.array_equal(tile[-1, :], tiles[(i + 1, j)][0, :])
    # The tiles are windows of the whole mosaic rescaled once to [0, 100].
    mosaic = at.generate(at.FBS(0.5), index["mosaic_shape"], seed=0, relief=100.0).values
    for t in index["tiles"]:
        r, c = t["pixel_offset"]
        assert np.array_equal(tiles[(t["row"], t["col"])], mosaic[r : r + 17, c : c + 17])
    assert min(float(v.min()) for v in tiles.values()) == pytest.approx(0.0, abs=1e-4)
    assert max(float(v.max()) for v in tiles.values()) == pytest.approx(100.0, rel=1e-6)
    assert index["generation"]["relief"] == 100.0


def test_16_bit_tiles_with_relief_span_the_relief_and_share_their_counts(tmp_path):
    index = write_tiles(at.FBS(0.6), tmp_path, tile=17, grid=(2, 2), seed=3, fmt="r16", relief=250.0)
    assert index["height_range"] == pytest.approx([0.0, 250.0], abs=1e-4)
    counts = {
        (t["row"], t["col"]): np.fromfile(tmp_path / t["file"], dtype="<u2").reshape(17, 17) for t in index["tiles"]
    }
    assert np.array_equal(counts[(0, 0)][:, -1], counts[(0, 1)][:, 0])
    assert np.array_equal(counts[(0, 0)][0, :], counts[(1, 0)][-1, :])  # north-up files: the top row is the north edge
    every = np.concatenate([c.ravel() for c in counts.values()])
    assert every.min() == 0 and every.max() == 65535


def test_generate_origin_is_the_south_west_node(tmp_path):
    import rasterio

    out = tmp_path / "x.tif"
    # 9 rows of 2 m: the south-west node (500001, 3999983) is 0.5 px east and 8.5 px south of the
    # upper-left corner (500000, 4000000), GDAL's transform origin.
    _cli(
        "generate",
        "fbs",
        "--hurst",
        0.5,
        "--size",
        "9x13",
        "--pixel-size",
        2,
        "--origin",
        "500001,3999983",
        "-q",
        "-o",
        out,
    )
    with rasterio.open(out) as src:
        assert (src.transform.c, src.transform.f) == (500000.0, 4000000.0)
        assert (src.transform.a, src.transform.e) == (2.0, -2.0)
        assert (src.height, src.width) == (9, 13)
        assert src.xy(8, 0) == (500001.0, 3999983.0)  # the centre of the south-west pixel
    from anisoterrain.grid import as_grid
    from anisoterrain.io import read_dem

    dem = read_dem(out)
    assert float(dem.x[0]) == 500001.0 and float(dem.y[0]) == 3999983.0
    assert as_grid(out).origin == (500001.0, 3999983.0)


def test_tiles_origin_places_the_mosaic_south_west_node_and_names_the_tiles(tmp_path):
    import os
    import stat

    import rasterio

    out = tmp_path / "t"
    # A 33 x 49 mosaic of 2 m: south-west node (500001, 3999935), upper-left corner (500000, 4000000).
    _cli(
        "tiles",
        "fbs",
        "--hurst",
        0.5,
        "--tile",
        17,
        "--grid",
        "2x3",
        "--pixel-size",
        2,
        "--crs",
        "EPSG:32633",
        "--origin",
        "500001,3999935",
        "-q",
        "-o",
        out,
    )
    index = json.loads((out / "index.json").read_text())
    assert index["upper_left_m"] == [500000.0, 4000000.0] and index["origin_m"] == [500001.0, 3999935.0]
    step = 16 * 2.0
    for t in index["tiles"]:
        north = 1 - t["row"]
        assert t["row_from_north"] == north and t["unreal_name"] == f"_x{t['col']}_y{north}"
        with rasterio.open(out / t["file"]) as src:
            assert (src.transform.c, src.transform.f) == (500000.0 + t["col"] * step, 4000000.0 - north * step)
        assert t["upper_left_m"] == [500000.0 + t["col"] * step, 4000000.0 - north * step]
        assert t["origin_m"] == [500001.0 + t["col"] * step, 3999935.0 + t["row"] * step]
    # Every output has the same umask-respecting mode, the index included.
    umask = os.umask(0)
    os.umask(umask)
    modes = {p.name: stat.S_IMODE(p.stat().st_mode) for p in out.iterdir()}
    assert set(modes.values()) == {0o666 & ~umask}, modes


def test_tiles_progress_counts_tiles(tmp_path, monkeypatch):
    import anisoterrain.generation.tiles as tiles

    totals, original = [], tiles._progress_bar
    monkeypatch.setattr(tiles, "_progress_bar", lambda total, *a: totals.append(total) or original(total, *a))
    write_tiles(at.FBS(0.5), tmp_path / "a", tile=9, grid=(2, 2), seed=0, fmt="npy")
    assert totals == [4]
    write_tiles(at.FBS(0.5), tmp_path / "b", tile=9, grid=(2, 2), seed=0, fmt="png", relief=10.0)
    assert totals == [4, 4, 4]  # the height-range pass, then the tiles: each counts the 4 tiles


def test_write_dem_and_write_tiles_put_the_same_node_at_the_same_coordinate(tmp_path):
    # One origin for both: the mosaic written whole by write_dem and in tiles by write_tiles,
    # read back with rasterio (pixel centres from each file's own transform), places every
    # node at the same (x, y) with the same height; the south-west pixel's centre is the origin.
    import rasterio

    from anisoterrain.io import write_dem

    model, origin = at.FBS(0.5), (300010.0, 5000020.0)
    index = write_tiles(model, tmp_path / "t", seed=4, tile=9, grid=(2, 3), pixel_size=5.0, origin=origin)
    whole = at.generate(model, (17, 25), seed=4, pixel_size=5.0)
    write_dem(tmp_path / "whole.tif", whole, origin=origin)
    with rasterio.open(tmp_path / "whole.tif") as src:
        heights, xy = src.read(1), src.xy
        assert xy(src.height - 1, 0) == origin
        for t in index["tiles"]:
            with rasterio.open(tmp_path / "t" / t["file"]) as tile:
                part = tile.read(1)
                for r, c in ((0, 0), (tile.height - 1, 0), (3, 5), (tile.height - 1, tile.width - 1)):
                    # (r, c) from the tile's top: mosaic row from the top and column of that node
                    row = src.height - 1 - (t["pixel_offset"][0] + tile.height - 1 - r)
                    col = t["pixel_offset"][1] + c
                    assert tile.xy(r, c) == xy(row, col)
                    assert part[r, c] == heights[row, col]
