"""What users take away from the flow routing: the layer files, the figure, the rivers in the 3D view.

The layer files are read back by GDAL (rasterio), by the IOOS CF checker and by the package's own
readers, and checked against their definitions computed here from the files alone, in the files'
own row order: D8 codes point to the steepest-descent neighbour on the filled heights, drainage area
is a node's cell plus its donors' areas, Strahler order follows Strahler's rule (1952) on the river
mask, a basin label is shared along every flow step, the lake depth is the filled minus the raw
height of the input file. A transposed or flipped layer fails these. The figure and the viewer are
checked on a synthetic valley with a pit whose place is known: the lake is drawn there (north up,
east right) and the river along the valley's floor, whichever row order the grid has.
"""

from __future__ import annotations

import base64
import json
import math
import warnings

import numpy as np
import pytest
import rasterio
import xarray as xr
from matplotlib.figure import Figure
from real_dems import lidar_dem_path

from anisoterrain import AnisoterrainError
from anisoterrain.grid import as_grid
from anisoterrain.io import LAYER_FORMATS, read_dem, write_layer_set
from anisoterrain.landforms import flow_layers, landform_metrics, route, write_layers
from anisoterrain.landforms.layers import LAYERS, check_river_threshold
from anisoterrain.viz.landforms import hypsometry_panel, landforms_figure, river_map, slope_area_panel
from anisoterrain.viz.palette import LAKE_COLOUR, order_colours

#: River threshold on the 1 m LiDAR DEM (its largest drainage area is about 1.4e5 m^2).
THRESHOLD = 2000.0
UNITS = {"filled": "m", "lake_depth": "m", "d8": "1", "area": "m2", "strahler": "1", "basins": "1", "rivers": "1"}
DTYPES = {
    "filled": "float64",
    "lake_depth": "float32",
    "d8": "uint8",
    "area": "float64",
    "strahler": "uint8",
    "basins": "uint32",
    "rivers": "uint8",
}
#: ESRI D8 code -> (row step, column step) in a north-up raster (row 0 at the north).
STEPS = {1: (0, 1), 2: (1, 1), 4: (1, 0), 8: (1, -1), 16: (0, -1), 32: (-1, -1), 64: (-1, 0), 128: (-1, 1)}


@pytest.fixture(scope="module")
def lidar_routes():
    return route(as_grid(lidar_dem_path()))


@pytest.fixture(scope="module")
def written(lidar_routes, tmp_path_factory):
    """The LiDAR DEM's layers in every layer format."""
    folder = tmp_path_factory.mktemp("layers")
    return {
        fmt: write_layers(lidar_routes, folder / fmt, format=fmt, river_threshold=THRESHOLD) for fmt in LAYER_FORMATS
    }


def _gdal(path, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", rasterio.errors.NotGeoreferencedWarning)
        return rasterio.open(path, **kwargs)


def _read_tif(files):
    """Layer name -> (values north-up as GDAL reads them, units, tags); and the transform and CRS."""
    out = {}
    for name, path in files.items():
        with _gdal(path) as src:
            out[name] = (src.read(1), src.units[0], src.tags(), src.dtypes[0])
            transform, crs = src.transform, src.crs
    return out, transform, crs


@pytest.mark.slow  # the layers of the 1 m LiDAR DEM in every format, seconds
def test_layer_files_obey_their_definitions_in_their_own_row_order(written):
    layers, transform, crs = _read_tif(written["tif"])
    with _gdal(lidar_dem_path()) as src:  # the input, as GDAL reads it: north-up
        raw = src.read(1, masked=True).astype(np.float64).filled(np.nan)
        assert transform.almost_equals(src.transform) and crs == src.crs
        dx, dy = src.res
    for name, (_, units, _, dtype) in layers.items():
        assert units == UNITS[name] and dtype == DTYPES[name], name
    filled, lake = layers["filled"][0], layers["lake_depth"][0]
    d8, area, order, basins, rivers = (layers[n][0] for n in ("d8", "area", "strahler", "basins", "rivers"))
    valid = np.isfinite(raw)
    assert (np.isfinite(filled) == valid).all() and (np.isfinite(lake) == valid).all()
    assert (filled[valid] >= raw[valid]).all()
    np.testing.assert_allclose(lake[valid], (filled - raw)[valid], rtol=2e-7, atol=1e-12)
    assert (lake[valid] > 1.0).sum() > 1000  # the glaciated landscape holds real lakes

    # D8: each code points down to the steepest of the 8 neighbours, on the filled heights.
    rows, cols = filled.shape
    pad = np.pad(filled, 1, constant_values=np.nan)
    slopes = {}
    for code, (dr, dc) in STEPS.items():
        neighbour = pad[1 + dr : rows + 1 + dr, 1 + dc : cols + 1 + dc]
        slopes[code] = (filled - neighbour) / math.hypot(dr * dy, dc * dx)
    steepest = np.nanmax(np.stack(list(slopes.values())), axis=0)
    flowing = d8 > 0
    assert set(np.unique(d8)) <= {0, *STEPS}
    assert not flowing[~valid].any()
    chosen = np.zeros_like(filled)
    for code in STEPS:
        chosen[d8 == code] = slopes[code][d8 == code]
    assert (chosen[flowing] > 0).all()
    np.testing.assert_allclose(chosen[flowing], steepest[flowing], rtol=1e-12)
    edge = np.zeros_like(valid)
    edge[[0, -1], :] = edge[:, [0, -1]] = True
    assert not flowing[edge].any()  # the edges are the outlets

    # Drainage area and Strahler order, accumulated here down the D8 steps from the highest node.
    index = np.arange(rows * cols).reshape(rows, cols)
    receiver = index.copy()
    for code, (dr, dc) in STEPS.items():
        r, c = np.nonzero(d8 == code)
        receiver[r, c] = index[r + dr, c + dc]
    receiver = receiver.ravel()
    order_of = np.argsort(-np.nan_to_num(filled, nan=-np.inf).ravel(), kind="stable")
    accumulated = np.where(valid.ravel(), dx * dy, 0.0)
    river = rivers.ravel().astype(bool)
    strahler = np.zeros(rows * cols, dtype=int)
    top, count = np.zeros(rows * cols, dtype=int), np.zeros(rows * cols, dtype=int)
    for n in order_of:
        m = receiver[n]
        if river[n]:
            strahler[n] = 1 if top[n] == 0 else top[n] + (count[n] >= 2)
        if m != n:
            accumulated[m] += accumulated[n]
            if river[n]:
                if strahler[n] > top[m]:
                    top[m], count[m] = strahler[n], 1
                elif strahler[n] == top[m]:
                    count[m] += 1
    np.testing.assert_allclose(area[valid], accumulated.reshape(rows, cols)[valid], rtol=1e-12)
    assert (rivers == ((area >= THRESHOLD) & valid)).all()
    assert (order == strahler.reshape(rows, cols)).all() and order.max() >= 3

    # Basins: one label along every flow step, one label per outlet, 0 for nodata.
    flat = basins.ravel()
    steps = np.nonzero(d8.ravel() > 0)[0]
    assert (flat[steps] == flat[receiver[steps]]).all()
    assert (basins[~valid] == 0).all() and (basins[valid] > 0).all()
    roots = valid & ~flowing
    assert np.unique(basins[valid]).size == roots.sum() == basins.max()


@pytest.mark.slow  # the layers of the 1 m LiDAR DEM in every format, seconds
def test_d8_codes_and_units_are_described_in_the_files(written):
    layers, _, _ = _read_tif(written["tif"])
    tags = layers["d8"][2]
    assert "1 E, 2 SE, 4 S, 8 SW, 16 W, 32 NW, 64 N, 128 NE" in tags["long_name"]
    assert json.loads(tags["flag_values"]) == [1, 2, 4, 8, 16, 32, 64, 128]
    assert tags["flag_meanings"].split() == [
        "east",
        "south_east",
        "south",
        "south_west",
        "west",
        "north_west",
        "north",
        "north_east",
    ]
    index = json.loads((written["tif"]["d8"].parent / "layers.json").read_text())
    assert index["river_threshold_m2"] == THRESHOLD and index["crs"] == "EPSG:26915"
    listed = {entry["name"]: entry for entry in index["layers"]}
    assert list(listed) == list(LAYERS)
    for name, entry in listed.items():
        assert entry["units"] == UNITS[name] and entry["dtype"] == DTYPES[name] and entry["long_name"]
        assert all((written["tif"][name].parent / file).is_file() for file in entry["files"])


@pytest.mark.slow  # the layers of the 1 m LiDAR DEM in every format, seconds
def test_netcdf_layers_open_in_gdal_and_pass_the_cf_checker(written, tmp_path):
    import compliance_checker.runner as runner

    reference, transform, crs = _read_tif(written["tif"])
    runner.CheckSuite.load_all_available_checkers()
    for name, path in written["nc"].items():
        with _gdal(f'NETCDF:"{path}":{name}') as src:
            assert src.crs == crs and src.units[0] == UNITS[name] and src.dtypes[0] == DTYPES[name]
            np.testing.assert_allclose(
                np.asarray(tuple(src.transform)[:6]), np.asarray(tuple(transform)[:6]), atol=1e-7
            )
            np.testing.assert_array_equal(src.read(1), reference[name][0])  # GDAL shows NetCDF north-up too
        with xr.open_dataset(path, engine="h5netcdf") as ds:
            conventions = ds.attrs["Conventions"]
            assert ds[name].attrs["long_name"] == LAYERS[name][2]
        assert conventions == ("CF-1.9" if DTYPES[name].startswith("uint") else "CF-1.8")  # CF 1.9: unsigned types
        report = tmp_path / f"{name}.json"
        standard = conventions.replace("CF-", "cf:")
        passed, _ = runner.ComplianceChecker.run_checker(
            str(path), [standard], 0, "lenient", output_filename=str(report), output_format="json"
        )
        results = json.loads(report.read_text())[standard]
        failed = [
            msg
            for priority in ("high_priorities", "medium_priorities", "low_priorities")
            for check in results[priority]
            if check["value"][0] < check["value"][1]
            for msg in check["msgs"]
        ]
        assert failed == [] and passed, (name, failed)


@pytest.mark.slow
@pytest.mark.parametrize("fmt", ["zarr", "npy", "envi"])
def test_every_layer_format_holds_the_same_layers(written, fmt):
    for name, path in written[fmt].items():
        tif, back = read_dem(written["tif"][name]), read_dem(path)
        np.testing.assert_array_equal(back.values, tif.values)
        np.testing.assert_array_equal(back["y"].values, tif["y"].values)
        assert back.attrs["units"] == UNITS[name] and back.attrs["crs"] == "EPSG:26915"
    if fmt == "zarr":
        with _gdal(f'ZARR:"{written[fmt]["d8"]}":/d8') as src:
            assert src.crs.to_epsg() == 26915 and src.dtypes[0] == "uint8" and src.units[0] == "1"
    if fmt == "npy":
        side = json.loads(written[fmt]["area"].with_name("area.npy.json").read_text())
        assert side["units"] == "m2" and np.load(written[fmt]["basins"]).dtype == np.uint32
    if fmt == "envi":
        header = written[fmt]["d8"].with_suffix(".hdr").read_text()
        assert "data type = 1\n" in header and "band names = {d8}" in header and "ESRI codes" in header
        with _gdal(written[fmt]["basins"], driver="ENVI") as src:
            assert src.crs.to_epsg() == 26915 and src.dtypes[0] == "uint32"


def test_a_failed_layer_set_leaves_nothing(lidar_routes, tmp_path, monkeypatch):
    import anisoterrain.io.layers as io_layers

    real, calls = io_layers._write, []

    def failing(path, raster, fmt):
        calls.append(path.name)
        if len(calls) == 4:
            raise OSError("no space left on device")
        real(path, raster, fmt)

    monkeypatch.setattr(io_layers, "_write", failing)
    with pytest.raises(OSError, match="no space"):
        write_layers(lidar_routes, tmp_path / "new", river_threshold=THRESHOLD)
    assert sorted(p.name for p in tmp_path.iterdir()) == []  # no folder, no staging folder
    monkeypatch.setattr(io_layers, "_write", real)
    earlier = write_layers(lidar_routes, tmp_path / "old", river_threshold=THRESHOLD)
    before = {p.name: p.read_bytes() for p in (tmp_path / "old").iterdir()}
    monkeypatch.setattr(io_layers, "_write", failing)
    calls.clear()
    with pytest.raises(OSError, match="no space"):
        write_layers(lidar_routes, tmp_path / "old", river_threshold=10 * THRESHOLD, force=True)
    assert {p.name: p.read_bytes() for p in (tmp_path / "old").iterdir()} == before
    assert sorted(earlier) == sorted(LAYERS)


def test_layer_set_checks(lidar_routes, tmp_path):
    layers = flow_layers(lidar_routes, river_threshold=THRESHOLD)
    with pytest.raises(AnisoterrainError, match=r"format must be one of tif, nc, zarr, npy, envi, got 'png' \(16-bit"):
        write_layers(lidar_routes, tmp_path / "x", format="png")
    a_file = tmp_path / "file"
    a_file.write_text("")
    with pytest.raises(NotADirectoryError, match="it is a file"):
        write_layers(lidar_routes, a_file)
    with pytest.raises(FileNotFoundError, match="does not exist"):
        write_layers(lidar_routes, tmp_path / "missing" / "x")
    bare = layers["area"].copy()
    del bare.attrs["units"]
    with pytest.raises(AnisoterrainError, match=r"attributes units and long_name \(lacks \['units'\]\)"):
        write_layer_set(tmp_path / "y", [bare])
    shifted = layers["d8"].assign_coords(x=layers["d8"]["x"] + 1.0)
    with pytest.raises(AnisoterrainError, match="share one grid"):
        write_layer_set(tmp_path / "y", [layers["area"], shifted])
    with pytest.raises(AnisoterrainError, match="names must differ"):
        write_layer_set(tmp_path / "y", [layers["area"], layers["area"]])
    largest = float(np.nanmax(lidar_routes.area))
    for bad in (0.0, -1.0, math.inf, 1.01 * largest, "a lot"):
        with pytest.raises(
            AnisoterrainError, match=rf"river_threshold must be a drainage area in \(0, {largest:g}\] m\^2"
        ):
            flow_layers(lidar_routes, river_threshold=bad)
    assert not (tmp_path / "x").exists() and not (tmp_path / "y").exists()


# ---------------------------------------------------------------- the command line


@pytest.mark.slow  # two runs of the command over the LiDAR DEM, with the figure: seconds
def test_cli_layers_plot_and_json(tmp_path, run, lidar_routes):
    dem = tmp_path / "dem.tif"
    dem.write_bytes(lidar_dem_path().read_bytes())
    done = run(
        [
            "landforms",
            dem,
            "--layers",
            tmp_path / "flow",
            "--plot",
            tmp_path / "f.png",
            "--json",
            tmp_path / "m.json",
            "--river-threshold",
            THRESHOLD,
        ]
    )
    assert done.exit_code == 0, done.output
    assert sorted(p.name for p in (tmp_path / "flow").iterdir()) == sorted(
        [f"{n}.tif" for n in LAYERS] + ["layers.json"]
    )
    saved = json.loads((tmp_path / "m.json").read_text())
    direct = landform_metrics(lidar_routes, drainage_threshold=THRESHOLD)  # the report's rivers are the layers'
    assert saved["drainage_density_km"] == pytest.approx(direct.drainage_density_km, rel=1e-12)
    from PIL import Image

    assert Image.open(tmp_path / "f.png").size[0] > 1500
    done = run(["landforms", dem, "--layers", tmp_path / "flow_nc", "--layers-format", "nc"])
    assert done.exit_code == 0 and (tmp_path / "flow_nc" / "basins.nc").is_file()


def _one_line_error(done, *words):
    assert done.exit_code == 2, done.output
    assert done.stderr.count("\n") == 1 and done.stderr.startswith("anisoterrain: error: "), done.stderr
    for word in words:
        assert word in done.stderr, (word, done.stderr)


def test_cli_refuses_bad_targets_before_any_work(tmp_path, run):
    dem = tmp_path / "dem.tif"
    dem.write_bytes(lidar_dem_path().read_bytes())
    assert run(["landforms", dem, "--layers", tmp_path / "flow"]).exit_code == 0
    before = {p.name: p.read_bytes() for p in (tmp_path / "flow").iterdir()}
    # An existing set without --force.
    _one_line_error(run(["landforms", dem, "--layers", tmp_path / "flow"]), "--layers", "exists", "--force")
    assert {p.name: p.read_bytes() for p in (tmp_path / "flow").iterdir()} == before
    # The input itself, as the folder, and as a file the set would replace (even with --force).
    _one_line_error(run(["landforms", dem, "--layers", dem]), "--layers", "is the input DEM")
    inside = tmp_path / "filled.tif"
    inside.write_bytes(dem.read_bytes())
    _one_line_error(
        run(["landforms", inside, "--layers", tmp_path, "--force"]),
        "--layers",
        "would replace the input DEM filled.tif",
    )
    assert inside.read_bytes() == dem.read_bytes()
    # A layer folder in a missing folder; a format that holds no layer; a plot that is not an image.
    _one_line_error(run(["landforms", dem, "--layers", tmp_path / "no" / "flow"]), "--layers", "does not exist")
    _one_line_error(
        run(["landforms", dem, "--layers", tmp_path / "a", "--layers-format", "png"]), "--layers-format", "'png'"
    )
    done = run(
        ["landforms", dem, "--layers", tmp_path / "b", "--json", tmp_path / "m.json", "--plot", tmp_path / "f.xyz"]
    )
    _one_line_error(done, "--plot", "unknown image format 'xyz'", "png")
    _one_line_error(  # a JSON output must say so (and so cannot be the plot as well)
        run(["landforms", dem, "--json", tmp_path / "same.png", "--plot", tmp_path / "same.png"]), "--json", "'png'"
    )
    _one_line_error(run(["landforms", dem, "--plot", dem]), "--plot", "is the input DEM")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["dem.tif", "filled.tif", "flow"]


def test_cli_bad_river_threshold_names_the_option_its_range_and_the_value(tmp_path, run, lidar_routes):
    dem = lidar_dem_path()
    for bad in ("0", "-5", "abc", "nan"):
        done = run(["landforms", dem, "--layers", tmp_path / "flow", "--river-threshold", bad])
        _one_line_error(done, "--river-threshold", "> 0", repr(bad))
    largest = float(np.nanmax(lidar_routes.area))
    done = run(["landforms", dem, "--plot", tmp_path / "f.png", "--river-threshold", "1e9"])
    _one_line_error(done, "--river-threshold must be a drainage area in (0, ", f"{largest:g}] m^2", "got 1e+09")
    assert list(tmp_path.iterdir()) == []


def test_cli_failure_while_writing_leaves_no_output(tmp_path, run, monkeypatch):
    def disk_full(self, *args, **kwargs):
        raise OSError("no space left on device")

    monkeypatch.setattr(Figure, "savefig", disk_full)
    done = run(
        [
            "landforms",
            lidar_dem_path(),
            "--layers",
            tmp_path / "flow",
            "--json",
            tmp_path / "m.json",
            "--plot",
            tmp_path / "f.png",
        ]
    )
    _one_line_error(done, "no space left on device")
    assert list(tmp_path.iterdir()) == []


def test_cli_layer_formats_are_the_io_formats():
    from anisoterrain.cli.landforms import LAYER_FORMAT_NAMES

    assert tuple(LAYER_FORMAT_NAMES) == tuple(LAYER_FORMATS)


def test_cli_view_rivers(tmp_path, run, lidar_routes):
    dem = lidar_dem_path()
    done = run(["view", dem, "-o", tmp_path / "v.html", "--rivers", "--river-threshold", "3000"])
    assert done.exit_code == 0, done.output
    data = _page_data((tmp_path / "v.html").read_text(encoding="utf-8"))
    assert data["drape"]["label"].startswith("rivers (drainage area >= 3000 m\u00b2)")
    assert run(["view", dem, "-o", tmp_path / "d.html", "--rivers"]).exit_code == 0  # the default, 1e5 m^2
    assert _page_data((tmp_path / "d.html").read_text(encoding="utf-8"))["drape"]["label"].startswith(
        "rivers (drainage area >= 100000 m\u00b2)"
    )
    largest = float(np.nanmax(lidar_routes.area))
    out = tmp_path / "w.html"
    done = run(["view", dem, "-o", out, "--rivers", "--river-threshold", "1e9"])
    _one_line_error(done, "--river-threshold must be a drainage area in (0, ", f"{largest:g}]", "1e+09")
    _one_line_error(
        run(["view", dem, "-o", out, "--rivers", "--river-threshold", "-5"]), "--river-threshold", "> 0", "'-5'"
    )
    _one_line_error(run(["view", dem, "-o", out, "--river-threshold", "3000"]), "--river-threshold", "give --rivers")
    _one_line_error(run(["view", dem, "-o", out, "--rivers", "--drape", "mask"]), "--rivers", "not both")
    assert not out.exists()


def _page_data(page):
    start = page.index('<script type="application/json" id="anisoterrain-data">') + len(
        '<script type="application/json" id="anisoterrain-data">'
    )
    return json.loads(page[start : page.index("</script>", start)])


# ---------------------------------------------------------------- the figure and the drape, on a known valley

#: A valley draining south along x = VALLEY_X, with a pit (a lake once filled) in the north-east.
ROWS, COLS, STEP = 60, 80, 10.0
X0, Y0 = 500_000.0, 4_000_000.0
VALLEY_X = X0 + 30 * STEP
PIT, PIT_RADIUS = (X0 + 62 * STEP, Y0 + 45 * STEP), 5.5 * STEP
#: The rivers' threshold in cells: more than a hillslope path collects before the valley floor (50 cells).
THRESHOLD_CELLS = 100


def _valley(north_up):
    x = X0 + STEP * np.arange(COLS)
    y = Y0 + STEP * np.arange(ROWS)
    xx, yy = np.meshgrid(x, y)
    z = 0.03 * (yy - Y0) + 0.05 * np.abs(xx - VALLEY_X) + 0.002 * (xx - X0)
    r = np.hypot(xx - PIT[0], yy - PIT[1])
    z = z - np.where(r < PIT_RADIUS, 8.0 * (1 - (r / PIT_RADIUS) ** 2), 0.0)
    if north_up:
        z, y = z[::-1], y[::-1]
    return xr.DataArray(z, dims=("y", "x"), coords={"y": y, "x": x}, attrs={"crs": "EPSG:32633"})


@pytest.mark.parametrize("north_up", [False, True])
def test_river_map_is_north_up_with_the_lake_and_the_river_in_their_places(north_up):
    routes = route(_valley(north_up))
    assert routes.grid.north_up is north_up
    fig = Figure()
    ax = fig.add_subplot()
    top = river_map(routes, ax, river_threshold=THRESHOLD_CELLS * STEP * STEP)
    assert top >= 2
    (x_min, x_max), (y_min, y_max) = ax.get_xlim(), ax.get_ylim()
    assert (x_min, x_max) == pytest.approx((X0 - STEP / 2, X0 + (COLS - 0.5) * STEP))
    assert (y_min, y_max) == pytest.approx((Y0 - STEP / 2, Y0 + (ROWS - 0.5) * STEP))  # north (larger y) up
    assert ax.get_xlabel() == "x, east (m)" and ax.get_ylabel() == "y, north (m)"
    assert any(text.get_text() == "N" for text in ax.texts)  # the north arrow
    # The lake overlay: every lake pixel lies in the pit, the pit's centre is lake, north at the top.
    overlay = ax.images[1].get_array()
    assert ax.images[1].origin == "upper" and tuple(ax.images[1].get_extent()) == pytest.approx(
        (x_min, x_max, y_min, y_max)
    )
    i, j = np.nonzero(overlay[..., 3] > 0)
    x, y = X0 + j * STEP, Y0 + (ROWS - 1 - i) * STEP
    assert i.size > 20 and (np.hypot(x - PIT[0], y - PIT[1]) < PIT_RADIUS).all()
    centre = (ROWS - 1 - round((PIT[1] - Y0) / STEP), round((PIT[0] - X0) / STEP))
    assert overlay[centre][3] > 0
    assert tuple(overlay[centre][:3]) == pytest.approx(LAKE_COLOUR)
    # The rivers: the trunk (the highest order) on the valley floor, down to the southern edge.
    lines = ax.collections[-1]
    segments = np.asarray(lines.get_segments())
    trunk = (lines.get_colors()[:, :3] == order_colours(top)[-1]).all(axis=1)
    assert trunk.sum() >= 10 and (np.abs(segments[trunk][..., 0] - VALLEY_X) < 1e-6).all()
    assert segments[trunk][..., 1].min() == pytest.approx(Y0)


def test_both_row_orders_draw_the_same_map():
    drawn = []
    for north_up in (False, True):
        fig = Figure()
        ax = fig.add_subplot()
        river_map(route(_valley(north_up)), ax, river_threshold=THRESHOLD_CELLS * STEP * STEP)
        segments = {tuple(np.round(s.ravel(), 6)) for s in ax.collections[-1].get_segments()}
        drawn.append((ax.images[0].get_array(), ax.images[1].get_array(), segments))
    np.testing.assert_array_equal(drawn[0][0], drawn[1][0])
    np.testing.assert_array_equal(drawn[0][1], drawn[1][1])
    assert drawn[0][2] == drawn[1][2]


def test_slope_area_panel_shows_the_reported_concavity(lidar_routes):
    fig = Figure()
    ax = fig.add_subplot()
    data = slope_area_panel(lidar_routes, ax)
    assert ax.get_xscale() == ax.get_yscale() == "log"
    assert "m$^2$" in ax.get_xlabel() and "m/m" in ax.get_ylabel()
    points = ax.collections[0].get_offsets()
    assert len(points) == data.area.size < 20000  # every channel node is drawn
    # The bins of the definition (docs/theory.md), recomputed from the plotted nodes.
    log_a, log_s = np.log10(points[:, 0]), np.log10(points[:, 1])
    edges = np.linspace(log_a.min(), log_a.max(), 13)
    which = np.clip(np.digitize(log_a, edges[1:-1]), 0, 11)
    medians = [
        (np.median(log_a[which == k]), np.median(log_s[which == k])) for k in range(12) if (which == k).sum() >= 20
    ]
    bin_a, bin_s = ax.lines[0].get_data()
    np.testing.assert_allclose(np.log10(bin_a), [m[0] for m in medians], rtol=1e-12)
    np.testing.assert_allclose(np.log10(bin_s), [m[1] for m in medians], rtol=1e-12)
    line_a, line_s = ax.lines[1].get_data()
    drawn_theta = -np.diff(np.log10(line_s))[0] / np.diff(np.log10(line_a))[0]
    reported = landform_metrics(lidar_routes, bootstrap=0).concavity
    assert drawn_theta == pytest.approx(reported, rel=1e-9)
    assert -np.polyfit(*np.array(medians).T, 1)[0] == pytest.approx(reported, rel=1e-9)
    assert f"{reported:.3f}" in ax.get_legend().get_texts()[2].get_text()


def test_hypsometric_curve_of_a_funnel_is_the_theory():
    """z = r on a square of half-side a, one basin (closed edges, the pit kept): the fraction of the
    area at or above relative height y = r / (a sqrt 2) is 1 - pi y^2 / 2 while the circle of radius r
    fits in the square (y <= 1 / sqrt 2); the area under the curve is the hypsometric integral."""
    y, x = np.mgrid[-100:101, -100:101].astype(float)
    routes = route(np.hypot(x, y), pixel_size=1.0, boundaries="closed", fill="none")
    fig = Figure()
    ax = fig.add_subplot()
    integral = hypsometry_panel(routes, ax)
    rel_area, rel_height = ax.lines[0].get_data()
    assert rel_area[0] > 0 and rel_area[-1] == 1.0 and (np.diff(rel_height) <= 0).all()
    levels = np.linspace(0.1, 0.65, 12)
    at_level = np.interp(-levels, -rel_height, rel_area)  # the curve's area fraction at each height
    np.testing.assert_allclose(at_level, 1 - np.pi * levels**2 / 2, atol=0.02)  # a cell's width: 1/100
    under = np.trapezoid(rel_height, rel_area)
    assert under == pytest.approx(integral, abs=2 / rel_area.size)
    assert integral == pytest.approx(landform_metrics(routes, bootstrap=0).hypsometric_integral, rel=1e-12)


def test_landforms_figure_checks_the_threshold_and_draws_three_panels(lidar_routes, tmp_path):
    fig = landforms_figure(lidar_routes, river_threshold=THRESHOLD)
    titles = [ax.get_title() for ax in fig.axes[:3]]
    assert titles[0] == "slope-area" and titles[1].startswith("hypsometric curve") and titles[2].startswith("rivers")
    assert fig.get_suptitle() == "dem.tif"
    with pytest.raises(AnisoterrainError, match="river_threshold must be a drainage area"):
        landforms_figure(lidar_routes, river_threshold=1e12)
    with pytest.raises(AnisoterrainError, match="routes must be the FlowRoutes"):
        landforms_figure(np.zeros((4, 4)))


def _drape_rgb(data):
    grid = data["grid"]
    rgb = np.frombuffer(base64.b64decode(data["drape"]["data"]), dtype=np.uint8)
    return rgb.reshape(grid["rows"], grid["cols"], 3), np.asarray(grid["x"]), np.asarray(grid["y"])


@pytest.mark.parametrize("north_up", [False, True])
def test_view_drape_puts_the_rivers_and_the_lake_in_their_places(north_up):
    from anisoterrain.viz.view import page_data

    threshold = THRESHOLD_CELLS * STEP * STEP
    dem = _valley(north_up)
    data = page_data(dem, drape="rivers", river_threshold=threshold)
    rgb, x, y = _drape_rgb(data)  # rows in the order of increasing y, x and y from the first node
    lake = (rgb == np.rint(np.asarray(LAKE_COLOUR) * 255)).all(axis=2)
    yy, xx = np.meshgrid(Y0 + y, X0 + x, indexing="ij")
    assert lake.sum() > 20 and (np.hypot(xx - PIT[0], yy - PIT[1])[lake] < PIT_RADIUS).all()
    orders = check_river_threshold(route(dem), threshold)  # a valid threshold
    assert orders == threshold
    colours = np.rint(order_colours(len(data["drape"]["legend"]["classes"]) - 1) * 255)
    river = (rgb[:, :, None, :] == colours[None, None]).all(axis=3).any(axis=2)
    trunk = (rgb == colours[-1]).all(axis=2)
    assert trunk.sum() >= 10 and (xx[trunk] == VALLEY_X).all() and trunk[0].any()  # down to the south edge
    labels = [c["label"] for c in data["drape"]["legend"]["classes"]]
    assert labels[0] == "lake (filled depression)" and labels[1] == "river, Strahler order 1"
    # Decimated, every shown row of the valley's southern half still holds a river point.
    coarse = page_data(dem, drape="rivers", river_threshold=threshold, max_vertices=1000)
    rgb, _, y = _drape_rgb(coarse)
    assert coarse["grid"]["step"] > 1
    river = (rgb[:, :, None, :] == colours[None, None]).all(axis=3).any(axis=2)
    assert river[y < 0.4 * ROWS * STEP].any(axis=1).all()
