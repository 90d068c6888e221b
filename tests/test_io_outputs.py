"""Multi-file outputs land whole or not at all; multi-band images keep their attributes.

Failures are injected into the writers on the k-th file: a mosaic of tiles, a reproduction of
the paper and the outputs of ``anisoterrain sar`` must then leave nothing under a final name
(or, with ``force``, the old outputs exactly as they were) and no temporary file.
"""

from __future__ import annotations

import doctest
import importlib
import json

import numpy as np
import pytest
import xarray as xr

import anisoterrain as at
import anisoterrain.io as aio
from anisoterrain.generation.tiles import write_tiles
from anisoterrain.io import _atomic, atomic_folder, read_dataset, read_dem, write_dataset, write_geotiff_bands


def _tree(folder):
    """{relative path: bytes} of every file below ``folder`` (hidden ones included)."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def _hidden(folder):
    return [p.name for p in folder.rglob(".*")]


def _fail_on_call(monkeypatch, owner, name, k):
    """``owner.name`` runs as usual but raises on its k-th call, before doing anything."""
    original, calls = getattr(owner, name), {"n": 0}

    def wrapper(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] == k:
            raise RuntimeError(f"simulated failure in call {k} of {name}")
        return original(*args, **kwargs)

    monkeypatch.setattr(owner, name, wrapper)
    return calls


# --- atomic_folder itself -------------------------------------------------------------------


def test_atomic_folder_failure_in_a_new_folder_leaves_nothing(tmp_path):
    with pytest.raises(RuntimeError, match="boom"), atomic_folder(tmp_path / "run", names=["a.txt"]) as stage:
        (stage / "a.txt").write_text("first")
        raise RuntimeError("boom")
    assert list(tmp_path.iterdir()) == []


def test_atomic_folder_refuses_existing_names_before_the_block_runs(tmp_path):
    (tmp_path / "a.txt").write_text("mine")
    entered = []
    with pytest.raises(FileExistsError, match="a.txt exists"), atomic_folder(tmp_path, names=["a.txt"]):
        entered.append(True)
    assert entered == [] and _tree(tmp_path) == {"a.txt": b"mine"}


def test_atomic_folder_requires_the_names_it_was_promised(tmp_path):
    folder = atomic_folder(tmp_path / "run", names=["a.txt"])
    with pytest.raises(RuntimeError, match="did not produce"), folder as stage:
        (stage / "b.txt").write_text("other")
    assert list(tmp_path.iterdir()) == []


def test_atomic_folder_rename_failure_restores_the_old_files(tmp_path, monkeypatch):
    """With force, a rename failing half way through the commit puts every old file back."""
    for name in ("a.txt", "b.txt", "c.txt"):
        (tmp_path / name).write_text(f"old {name}")
    (tmp_path / "keep.txt").write_text("not ours")
    before = _tree(tmp_path)
    real_replace, calls = _atomic.os.replace, []

    def replace(src, dst):
        calls.append(dst)
        if len(calls) == 5:  # 3 moved aside, 1 renamed into place, then the second fails
            raise OSError("simulated rename failure")
        return real_replace(src, dst)

    monkeypatch.setattr(_atomic.os, "replace", replace)
    with pytest.raises(OSError, match="simulated rename failure"):
        with atomic_folder(tmp_path, names=["a.txt", "b.txt", "c.txt"], force=True) as stage:
            for name in ("a.txt", "b.txt", "c.txt"):
                (stage / name).write_text(f"new {name}")
    assert _tree(tmp_path) == before


# --- tiles ----------------------------------------------------------------------------------

GRID, TILE = (2, 3), 17


@pytest.mark.parametrize("fmt", ["npy", "png", "tif"])  # with sidecars, quantised with sidecars, single files
@pytest.mark.parametrize("k", [1, 4, 6])  # the first, a middle and the last tile
def test_tiles_failing_on_the_kth_file_leave_no_mosaic(tmp_path, monkeypatch, fmt, k):
    out = tmp_path / "mosaic"
    calls = _fail_on_call(monkeypatch, aio, "write_dem", k)
    with pytest.raises(RuntimeError, match=f"call {k} of write_dem"):
        write_tiles(at.FBS(0.6), out, tile=TILE, grid=GRID, seed=3, fmt=fmt)
    assert calls["n"] == k  # the failure happened where intended, after k - 1 tiles were written
    assert list(tmp_path.iterdir()) == []  # no folder, no tile, no index, no staging folder


@pytest.mark.parametrize("k", [2, 6])
def test_tiles_failing_with_force_keep_the_old_mosaic(tmp_path, monkeypatch, k):
    out = tmp_path / "mosaic"
    out.mkdir()
    (out / "notes.txt").write_text("someone else's")
    write_tiles(at.FBS(0.6), out, tile=TILE, grid=GRID, seed=3, fmt="npy")
    before = _tree(out)
    assert len(before) == 1 + 1 + 2 * GRID[0] * GRID[1]  # notes, index, tiles with sidecars
    _fail_on_call(monkeypatch, aio, "write_dem", k)
    with pytest.raises(RuntimeError, match="simulated failure"):
        write_tiles(at.FBS(0.6), out, tile=TILE, grid=GRID, seed=4, fmt="npy", force=True)
    assert _tree(out) == before and _hidden(tmp_path) == []


def test_tiles_failing_on_the_index_leave_no_mosaic(tmp_path, monkeypatch):
    import anisoterrain.generation.tiles as tiles

    _fail_on_call(monkeypatch, tiles.json, "dumps", 1)
    with pytest.raises(RuntimeError, match="simulated failure"):
        write_tiles(at.FBS(0.6), tmp_path / "mosaic", tile=TILE, grid=GRID, seed=3, fmt="npy")
    assert list(tmp_path.iterdir()) == []


def test_tiles_refuse_any_existing_tile_before_work(tmp_path, monkeypatch):
    out = tmp_path / "mosaic"
    out.mkdir()
    (out / "tile_1_2.npy").write_bytes(b"mine")
    calls = _fail_on_call(monkeypatch, aio, "write_dem", 10**6)
    with pytest.raises(FileExistsError, match="tile_1_2.npy"):
        write_tiles(at.FBS(0.6), out, tile=TILE, grid=GRID, seed=3, fmt="npy")
    assert calls["n"] == 0 and _tree(out) == {"tile_1_2.npy": b"mine"}


# --- reproduce ------------------------------------------------------------------------------


def _reproduce(out, **kwargs):
    from anisoterrain.workflows.reproduce import reproduce

    return reproduce(out, seeds=1, size=65, compare=False, progress=False, **kwargs)


@pytest.mark.parametrize(
    "owner, name, k",
    [
        ("anisoterrain.io", "write_dem", 3),  # the third DEM
        ("anisoterrain.plot", "polar_c", 2),  # a figure, after the DEMs and results.json
        ("anisoterrain.report", "_to_html", 1),  # the last file: report.md is rendered, html not
    ],
)
@pytest.mark.slow
def test_reproduce_failing_part_way_leaves_nothing(tmp_path, monkeypatch, owner, name, k):
    out = tmp_path / "paper"
    out.mkdir()
    (out / "mine.txt").write_text("someone else's")
    _fail_on_call(monkeypatch, importlib.import_module(owner), name, k)
    with pytest.raises(RuntimeError, match="simulated failure"):
        _reproduce(out)
    assert _tree(out) == {"mine.txt": b"someone else's"}  # no DEM, figure, results or report; no temporary


@pytest.mark.slow
def test_reproduce_lands_every_output_together_and_the_report_does_not_overwrite(tmp_path):
    from anisoterrain.workflows.report import report_files, write_report
    from anisoterrain.workflows.reproduce import PAPER_EXPERIMENTS

    out = tmp_path / "paper"
    results = _reproduce(out)
    expected = {f"{e.name}.tif" for e in PAPER_EXPERIMENTS} | {"results.json"} | set(report_files(PAPER_EXPERIMENTS))
    assert {p.name for p in out.iterdir()} == expected
    assert json.loads((out / "results.json").read_text()) == results
    assert _hidden(tmp_path) == []
    before = _tree(out)
    with pytest.raises(FileExistsError, match="report.md"):
        write_report(out, results, {})
    assert _tree(out) == before
    write_report(out, results, {}, force=True)
    assert _tree(out)["report.md"] != before["report.md"] and _hidden(tmp_path) == []  # no figures listed now


# --- anisoterrain sar: three outputs, one commit ------------------------------------------------


def test_sar_cli_failing_on_the_figure_writes_no_output(tmp_path, monkeypatch, capsys):
    import anisoterrain.viz.plot as plot
    from anisoterrain.cli import main

    y, x = np.mgrid[0:40, 0:32]
    aio.write_dem(tmp_path / "hill.tif", 20.0 * np.exp(-((x - 16.0) ** 2 + (y - 20.0) ** 2) / 50.0), pixel_size=2.0)
    _fail_on_call(monkeypatch, plot, "sar_figure", 1)
    out = tmp_path / "out"
    out.mkdir()
    args = [
        "sar",
        str(tmp_path / "hill.tif"),
        "-o",
        str(out / "sar.tif"),
        "--png",
        str(out / "sar.png"),
        "--figure",
        str(out / "side.png"),
        "-q",
    ]
    with pytest.raises(RuntimeError, match="simulated failure"):
        main(args)
    assert list(out.iterdir()) == []


# --- multi-band images: attributes come back as values ---------------------------------------

ATTRS = {"incidence_deg": 35.0, "pixel_size_m": [2.0, 3.0], "seed": 7, "geometry": "ground", "looks": "none"}


def _dataset(dims=("y", "x")):
    rows, cols = 5, 4
    coords = {dims[0]: 10.0 + 3.0 * np.arange(rows), dims[1]: -4.0 + 2.0 * np.arange(cols)}
    a = np.arange(rows * cols, dtype=np.float32).reshape(rows, cols)
    b = np.where(a > 7, np.nan, -a).astype(np.float32)
    return xr.Dataset({"a": (dims, a), "b": (dims, b)}, coords=coords, attrs=dict(ATTRS))


def test_multiband_geotiff_round_trips_values_coordinates_and_attrs(tmp_path):
    ds = _dataset()
    write_geotiff_bands(tmp_path / "ab.tif", ds, crs="EPSG:32633")
    back = read_dataset(tmp_path / "ab.tif")
    assert list(back.data_vars) == ["a", "b"]
    for name in ("a", "b"):
        np.testing.assert_array_equal(back[name].values, ds[name].values)  # float32, NaN kept
    np.testing.assert_array_equal(back.y.values, ds.y.values)
    np.testing.assert_array_equal(back.x.values, ds.x.values)
    assert back.attrs == {**ATTRS, "crs": "EPSG:32633"}
    dem = read_dem(tmp_path / "ab.tif")  # band 1 through the DEM reader: the same values, not JSON text
    assert dem.attrs["pixel_size_m"] == [2.0, 3.0] and dem.attrs["seed"] == 7 and dem.attrs["incidence_deg"] == 35.0
    np.testing.assert_array_equal(dem.values, ds.a.values)


def test_multiband_geotiff_keeps_other_dims_as_stored(tmp_path):
    import rasterio

    ds = _dataset(("azimuth", "range"))
    write_dataset(tmp_path / "slant.tif", ds, crs="EPSG:32633")
    with rasterio.open(tmp_path / "slant.tif") as src:
        assert src.crs is None and src.transform.e > 0  # not map coordinates: no CRS, row 0 on top
        np.testing.assert_array_equal(src.read(1), ds.a.values)
    back = read_dataset(tmp_path / "slant.tif")
    assert back.a.dims == ("azimuth", "range")
    np.testing.assert_array_equal(back["range"].values, ds["range"].values)
    np.testing.assert_array_equal(back.b.values, ds.b.values)


def test_netcdf_dataset_round_trips_attrs(tmp_path):
    pytest.importorskip("h5netcdf")
    ds = _dataset()
    write_dataset(tmp_path / "ab.nc", ds)
    back = read_dataset(tmp_path / "ab.nc")
    assert back.attrs == ATTRS
    np.testing.assert_array_equal(back.b.values, ds.b.values)


def test_dataset_writers_refuse_bad_inputs(tmp_path):
    ds = _dataset()
    with pytest.raises(ValueError, match="unsupported extension"):
        write_dataset(tmp_path / "ab.png", ds)
    with pytest.raises(ValueError, match="variables"):
        write_dataset(tmp_path / "ab.tif", ds, variables=["c"])
    with pytest.raises(FileExistsError):
        write_dataset(tmp_path / "ab.tif", ds)
        write_dataset(tmp_path / "ab.tif", ds)
    assert _hidden(tmp_path) == []


@pytest.mark.parametrize("name", ["anisoterrain.io._atomic", "anisoterrain.io.geotiff"])
def test_docstring_examples(name):
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0
