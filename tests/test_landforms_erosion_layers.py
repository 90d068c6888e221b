"""The weight maps of an erosion run (anisoterrain.landforms.erode_with_layers, write_erosion_layers,
`anisoterrain erode --layers`) and erosion of DEMs with nodata.

The references are independent of the layers' code: the drainage area and slope come from
:func:`anisoterrain.landforms.route` run again on the eroded heights, the rock uplift from the spec
(U T on every node that is not on a fixed edge), and the 16-bit counts are read back with Pillow.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

import anisoterrain as at
from anisoterrain.io import read_dem, write_dem
from anisoterrain.landforms import erode, erode_with_layers, landform_metrics, route, write_erosion_layers
from anisoterrain.landforms.erosion import preset
from anisoterrain.landforms.layers import EROSION_LAYERS, WETNESS_MIN_SLOPE

NAMES = ["deposition", "erosion", "flow", "talus", "wetness"]


@pytest.fixture(scope="module")
def dem():
    return at.generate(at.FBS(0.5), 97, seed=4, pixel_size=30.0, median_slope=15.0)


@pytest.fixture(scope="module")
def game(dem):
    return erode_with_layers(dem, preset("game-world", steps=6, droplets=3000), dtype="float64")


def _y_up(array):
    """Rows with y increasing (as read_dem returns every raster)."""
    return array.values[::-1] if array.y[0] > array.y[-1] else array.values


def test_layers_are_weights_in_the_unit_interval(game):
    _, layers = game
    assert sorted(layers) == NAMES == sorted(EROSION_LAYERS)
    for name, layer in layers.items():
        assert layer.dtype == np.float32 and layer.attrs["units"] == "1", name
        assert float(layer.min()) >= 0.0 and float(layer.max()) <= 1.0, name
        assert layer.attrs["valid_range"] == [0.0, 1.0] and layer.attrs["normalisation"], name
        # each is stretched so that its largest value is 1 (the run has a thermal pass: talus too)
        assert float(layer.max()) == 1.0, name
    assert float(layers["flow"].min()) == 0.0 and float(layers["wetness"].min()) == 0.0


def test_erosion_and_deposition_give_back_the_height_difference(dem, game):
    eroded, layers = game
    net = dem.values.astype(np.float64) - eroded.values
    e, d = layers["erosion"], layers["deposition"]
    back = e.values.astype(np.float64) * e.attrs["scale_m"] - d.values.astype(np.float64) * d.attrs["scale_m"]
    # float32 weights: half an ulp of 1 times the scale
    np.testing.assert_allclose(back, net, rtol=0, atol=2**-24 * max(e.attrs["scale_m"], d.attrs["scale_m"]))
    assert e.attrs["scale_m"] == pytest.approx(net.max()) and d.attrs["scale_m"] == pytest.approx(-net.min())
    assert not ((e.values > 0) & (d.values > 0)).any()  # a node is lowered or raised, not both
    spec = preset("game-world")
    assert d.attrs["uplift_m"] == pytest.approx(spec.uplift * 6 * spec.dt)  # U T, 6 steps, off the fixed edges


def test_flow_and_wetness_follow_their_formulas(game):
    eroded, layers = game
    routes = route(eroded)  # routed again, independently of the run
    cell = 30.0 * 30.0
    log_area = np.log(routes.area / cell)
    np.testing.assert_allclose(layers["flow"].values, log_area / log_area.max(), rtol=0, atol=1e-6)
    twi = np.log(routes.area / 30.0 / np.maximum(routes.slope(), WETNESS_MIN_SLOPE))
    expected = (twi - twi.min()) / (twi.max() - twi.min())
    np.testing.assert_allclose(layers["wetness"].values, expected, rtol=0, atol=1e-6)


def test_talus_is_zero_without_a_thermal_pass(dem):
    _, layers = erode_with_layers(dem, preset("mountain-range", steps=2))
    assert float(layers["talus"].max()) == 0.0 and layers["talus"].attrs["scale_m"] == 0.0


@pytest.mark.parametrize("fmt", ["png", "tif", "nc", "npy"])
def test_layer_files_round_trip(tmp_path, game, fmt):
    eroded, layers = game
    files = write_erosion_layers(eroded, layers, tmp_path / "set", format=fmt)
    assert sorted(files) == sorted(["height", *NAMES])
    index = json.loads((tmp_path / "set" / "layers.json").read_text())
    assert index["format"] == fmt and {e["name"] for e in index["layers"]} == set(files)
    height = read_dem(files["height"])
    if fmt == "png":
        from PIL import Image

        # the height layer is float32 (half an ulp of the largest height), then quantised (half a count)
        span, top = float(eroded.max() - eroded.min()), float(abs(eroded).max())
        np.testing.assert_allclose(_y_up(height), _y_up(eroded), rtol=0, atol=span / 65535 / 2 + 2**-24 * top * 1.01)
        for name in NAMES:
            counts = np.asarray(Image.open(files[name]), dtype=np.int64)  # rows north-up, as engines import
            north_up = layers[name].values[::-1] if layers[name].y[0] < layers[name].y[-1] else layers[name].values
            np.testing.assert_array_equal(counts, np.rint(north_up.astype(np.float64) * 65535).astype(np.int64))
    else:
        np.testing.assert_array_equal(_y_up(height), _y_up(eroded).astype(np.float32))
        for name in NAMES:
            back = read_dem(files[name])
            np.testing.assert_array_equal(_y_up(back), _y_up(layers[name]))
            assert back.attrs["units"] == "1"


def test_weight_layers_show_over_their_range_in_the_viewer(game):
    from anisoterrain.viz.view import page_data

    eroded, layers = game
    drape = page_data(eroded, drape=layers["flow"])["drape"]
    assert drape["legend"]["low"] == 0.0 and drape["legend"]["high"] == 1.0
    assert "flow weight" in drape["label"]


def _holed(dem):
    z = dem.values.copy()
    z[30:45, 40:60] = np.nan  # a hole inside
    z[0:6, 0:10] = np.nan  # and a corner off the map
    return dem.copy(data=z)


def test_erode_keeps_nodata_and_holds_its_rim(dem):
    holed = _holed(dem)
    out = erode(holed, preset("mountain-range", steps=4), dtype="float64")
    missing = np.isnan(holed.values)
    np.testing.assert_array_equal(np.isnan(out.values), missing)
    from scipy.ndimage import binary_dilation

    rim = binary_dilation(missing, structure=np.ones((3, 3), bool)) & ~missing
    np.testing.assert_array_equal(out.values[rim], holed.values[rim])  # base level, as a fixed edge
    assert np.isfinite(out.values[~missing]).all()
    metrics = landform_metrics(route(out))
    assert metrics.pits_per_node == 0.0
    # the valid part was eroded (valleys cut: the incision lowers nodes below input + uplift)
    interior = ~missing & ~rim
    assert (out.values[interior] < holed.values[interior] + 4 * 2e5 * 1e-3 - 1.0).mean() > 0.5


def test_cli_erodes_a_dem_with_nodata_and_writes_its_layers(tmp_path, run, dem):
    src = tmp_path / "holed.tif"
    write_dem(src, _holed(dem))
    out = tmp_path / "out.tif"
    done = run(["erode", src, "-o", out, "--steps", "3", "--layers", tmp_path / "L", "-q"])
    assert done.exit_code == 0, done.stderr
    np.testing.assert_array_equal(np.isnan(read_dem(out).values), np.isnan(read_dem(src).values))
    flow = read_dem(tmp_path / "L" / "flow.png")
    assert float(np.nanmin(flow.values)) == 0.0 and float(np.nanmax(flow.values)) == 1.0
    assert np.all(flow.values[np.isnan(read_dem(src).values)] == 0.0)  # weight 0 at nodata


def test_cli_layers_refuses_bad_targets_in_one_line(tmp_path, run, dem):
    src = tmp_path / "dem.tif"
    write_dem(src, dem)
    folder = tmp_path / "L"
    assert run(["erode", src, "-o", tmp_path / "a.tif", "--steps", "1", "--layers", folder, "-q"]).exit_code == 0
    before = {p.name: p.read_bytes() for p in folder.iterdir()}
    done = run(["erode", src, "-o", tmp_path / "b.tif", "--steps", "1", "--layers", folder])
    assert done.exit_code == 2 and done.stderr.count("\n") == 1 and "--layers" in done.stderr, done.stderr
    assert {p.name: p.read_bytes() for p in folder.iterdir()} == before and not (tmp_path / "b.tif").exists()
    named = tmp_path / "height.tif"  # the name of the set's height layer
    write_dem(named, dem)
    done = run(["erode", named, "-o", tmp_path / "c.tif", "--layers", tmp_path, "--layers-format", "tif", "--force"])
    assert done.exit_code == 2 and "would replace the input DEM" in done.stderr and done.stderr.count("\n") == 1
    done = run(["erode", src, "-o", folder / "flow.png", "--layers", folder, "--force"])
    assert done.exit_code == 2 and "would replace the output" in done.stderr and done.stderr.count("\n") == 1
    done = run(["erode", src, "-o", tmp_path / "e.tif", "--layers", src, "--force"])  # the folder is the input
    assert done.exit_code == 2 and "is the input DEM" in done.stderr and done.stderr.count("\n") == 1, done.stderr
    done = run(["erode", src, "-o", tmp_path / "d.tif", "--layers", tmp_path / "x", "--layers-format", "gif"])
    assert done.exit_code == 2 and "--layers-format" in done.stderr


# --- the memory check of huge worlds (docs/huge-worlds.md), without allocating -----------------


def test_erosion_memory_of_a_huge_world_is_refused_cleanly_with_its_estimate(monkeypatch):
    from anisoterrain._shared import validate
    from anisoterrain.landforms.erosion import BYTES_PER_NODE, check_erosion_memory, erosion_memory

    shape = (16400, 16400)  # 1025 x 1025 refined by 16
    assert erosion_memory(shape) == 16400 * 16400 * BYTES_PER_NODE
    assert erosion_memory(shape, layers=True) > erosion_memory(shape)
    # 8 GiB, 6.8 usable
    monkeypatch.setattr(validate, "memory_limits", lambda *root: [("the memory available now", 8 * 2**30)])
    gib = 16400 * 16400 * BYTES_PER_NODE / 2**30
    with pytest.raises(MemoryError, match=rf"eroding a 16400 x 16400 DEM needs about {gib:.1f} GiB .* 6\.8 GiB can"):
        check_erosion_memory(shape)
    monkeypatch.setattr(validate, "memory_limits", lambda *root: [("the memory available now", 64 * 2**30)])
    check_erosion_memory(shape)  # fits on a 64 GiB machine


def test_erode_refuses_before_allocating_when_the_dem_does_not_fit(monkeypatch, dem):
    from anisoterrain._shared import validate
    from anisoterrain.landforms.erosion import BYTES_PER_NODE

    need = dem.size * BYTES_PER_NODE
    # 85 % of it usable: too little
    monkeypatch.setattr(validate, "memory_limits", lambda *root: [("the memory available now", need)])
    with pytest.raises(MemoryError, match="eroding a 97 x 97 DEM needs about .* refine"):
        erode(dem, preset("mountain-range", steps=1))
    monkeypatch.setattr(validate, "memory_limits", lambda *root: [("the memory available now", 2 * need)])
    assert erode(dem, preset("mountain-range", steps=1)).shape == dem.shape


def test_cli_erode_memory_refusal_is_one_line(monkeypatch, tmp_path, run, dem):
    from anisoterrain._shared import validate

    src = tmp_path / "dem.tif"
    write_dem(src, dem)
    # room to read the DEM (12 bytes a node) but not to erode it (BYTES_PER_NODE = 64 a node)
    room = dem.size * 30 / validate.MEMORY_HEADROOM
    monkeypatch.setattr(validate, "memory_limits", lambda *root: [("the memory available now", room)])
    done = run(["erode", src, "-o", tmp_path / "out.tif"])
    assert done.exit_code != 0 and done.stderr.count("\n") == 1 and "eroding a 97 x 97 DEM" in done.stderr, done
    assert not (tmp_path / "out.tif").exists()


def test_png_layer_sets_hold_floats_only(tmp_path):
    import xarray as xr

    from anisoterrain.io import write_layer_set

    coords = {"y": np.arange(3.0) * 10, "x": np.arange(4.0) * 10}
    label = xr.DataArray(np.ones((3, 4), np.uint8), dims=("y", "x"), coords=coords, name="label",
                         attrs={"units": "1", "long_name": "label"})  # fmt: skip
    with pytest.raises(at.AnisoterrainError, match="16-bit PNG must be floats, got 'label'"):
        write_layer_set(tmp_path / "set", [label], fmt="png", png=True)
    with pytest.raises(at.AnisoterrainError, match="format must be one of tif"):  # not asked for
        write_layer_set(tmp_path / "set", [label.astype(np.float32)], fmt="png")
    assert not (tmp_path / "set").exists()
