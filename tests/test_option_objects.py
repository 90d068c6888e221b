"""Option objects: each checks its fields once (a bad value is one line naming the field, its range
and the value); a function takes the object or its fields as keywords, the same either way, and
refuses both at once; no function of the package has more than 8 parameters or 60 lines of code."""

from __future__ import annotations

import ast
import importlib
import io
import tokenize
from pathlib import Path

import numpy as np
import pytest

import anisoterrain as at
from anisoterrain import AnisoterrainError

PACKAGE = Path(at.__file__).resolve().parent


def _option(module, name):
    return getattr(importlib.import_module(module), name)


#: (module, class, keywords with one bad value, the field, a piece of its range, the value as shown).
BAD_VALUES = [
    ("anisoterrain.sar", "Sensor", {"incidence": 95.0}, "incidence", "in (0, 90) degrees", "95.0"),
    ("anisoterrain.sar", "Sensor", {"altitude": -1.0}, "altitude", "in [1e-09, 1e+09] (meters)", "-1.0"),
    ("anisoterrain.sar", "Sensor", {"look_side": "up"}, "look_side", "one of 'left', 'right'", "'up'"),
    ("anisoterrain.sar", "ImageSpec", {"looks": 0}, "looks", "an integer >= 1", "0"),
    ("anisoterrain.sar", "ImageSpec", {"radiometry": "sigma"}, "radiometry", "'beta0', 'gamma0', 'sigma0'", "'sigma'"),
    ("anisoterrain.sar", "ImageSpec", {"seed": -1}, "seed", "[0, 2^64)", "-1"),
    ("anisoterrain.sar", "ImageSpec", {"range_spacing": 0.0}, "range_spacing", "in [1e-09, 1e+09] (meters)", "0.0"),
    ("anisoterrain.sar", "Surface", {"backscatter": "lambert"}, "backscatter", "'cosine', 'muhleman'", "'lambert'"),
    ("anisoterrain.sar", "EchoSpec", {"pulses": 0}, "pulses", "an integer >= 1", "0"),
    ("anisoterrain.sar", "EchoSpec", {"method": "fast"}, "method", "one of 'auto', 'direct', 'sinc'", "'fast'"),
    ("anisoterrain.sar.geometry", "Placement", {"reference_height": np.inf}, "reference_height", "(meters)", "inf"),
    (
        "anisoterrain.sar.geometry",
        "RangeLines",
        {"line_spacing": -2.0},
        "line_spacing",
        "in [1e-09, 1e+09] (meters)",
        "-2.0",
    ),
    ("anisoterrain", "GenerationSpec", {"pixel_size": -2}, "pixel_size", "in [1e-09, 1e+09] (meters)", "-2"),
    ("anisoterrain", "GenerationSpec", {"method": "fft"}, "method", "'mpd'", "'fft'"),
    ("anisoterrain", "GenerationSpec", {"median_slope": 90.0}, "median_slope", "in (0, 90) degrees", "90.0"),
    ("anisoterrain", "GenerationSpec", {"world_scale": 3}, "world_scale", "a power of two from 1 to 2^40", "3"),
    ("anisoterrain", "GenerationSpec", {"window": (0, 0, 0, 4)}, "window", "rows, cols >= 1", "(0, 0, 0, 4)"),
    ("anisoterrain.generation.tiles", "TileSpec", {"tile": 1, "grid": (2, 2)}, "tile", "at least 2 points", "1"),
    ("anisoterrain.generation.tiles", "TileSpec", {"tile": 9, "grid": (0, 2)}, "grid", "at least 1x1", "(0, 2)"),
    ("anisoterrain.generation.stream", "ChunkedRun", {"chunks": 0}, "chunks", "an integer >= 1", "0"),
    ("anisoterrain.generation.stream", "ChunkedRun", {"chunks": 64, "threads": 0}, "threads", ">= 1", "0"),
    ("anisoterrain", "RefineSpec", {"subgrid_hurst": 1.5}, "subgrid_hurst", "in (0, 1)", "1.5"),
    ("anisoterrain", "RefineSpec", {"condition": "area"}, "condition", "'mean', 'point'", "'area'"),
    ("anisoterrain", "RefineSpec", {"dtype": "int16"}, "dtype", "'float32', 'float64'", "'int16'"),
    ("anisoterrain.analysis", "EstimatorSpec", {"angle_tolerance": 90}, "angle_tolerance", "in (0, 90)", "90"),
    ("anisoterrain.analysis", "EstimatorSpec", {"order": 3}, "order", "one of 1, 2", "3"),
    ("anisoterrain.analysis", "EstimatorSpec", {"mode": "grid"}, "mode", "'interpolate', 'lattice'", "'grid'"),
    ("anisoterrain", "FitOptions", {"blocks": -1}, "blocks", "an integer >= 0", "-1"),
    ("anisoterrain", "FitOptions", {"directions": 0}, "directions", "an integer >= 1", "0"),
    ("anisoterrain", "FitOptions", {"reference_length": 0}, "reference_length", "in [1e-09, 1e+09] (meters)", "0"),
    ("anisoterrain.viz.plot", "HeightmapStyle", {"altdeg": 120}, "altdeg", "in [0, 90] degrees", "120"),
    ("anisoterrain.viz.plot", "HeightmapStyle", {"vert_exag": 0}, "vert_exag", "> 0", "0"),
    ("anisoterrain.viz.plot", "HeightmapStyle", {"cmap": "rainbowish"}, "cmap", "matplotlib colormap", "'rainbowish'"),
    ("anisoterrain.viz.plot", "PolarStyle", {"band": "iqr"}, "band", "one of 'range', 'sd'", "'iqr'"),
    ("anisoterrain.viz.plot", "PolarStyle", {"rmax": 0.0}, "rmax", "> 0", "0.0"),
    ("anisoterrain.viz.plot", "PolarStyle", {"figsize": (5.0, -1.0)}, "figsize", "> 0", "(5.0, -1.0)"),
    ("anisoterrain.io", "GeoTiffOptions", {"blocksize": 100}, "blocksize", "a positive multiple of 16", "100"),
    ("anisoterrain.io", "GeoTiffOptions", {"bigtiff": "maybe"}, "bigtiff", "'auto', True or False", "'maybe'"),
    ("anisoterrain.io", "GeoTiffOptions", {"overviews": [1, 2]}, "overviews", "integers >= 2", "[1, 2]"),
    ("anisoterrain.io", "RasterSpec", {"pixel_size": 0.0}, "pixel_size", "in [1e-09, 1e+09] (meters)", "0.0"),
]


@pytest.mark.parametrize(
    ("module", "name", "keywords", "field", "bounds", "shown"),
    BAD_VALUES,
    ids=[f"{row[1]}.{row[3]}" for row in BAD_VALUES],
)
def test_a_bad_value_is_one_line_naming_the_field_its_range_and_the_value(module, name, keywords, field, bounds, shown):
    cls = _option(module, name)
    with pytest.raises(AnisoterrainError) as caught:
        cls(**keywords)
    message = str(caught.value)
    assert "\n" not in message
    assert message.startswith(f"{field} must be "), message
    assert bounds in message, message
    assert message.endswith(f"got {shown}"), message


def test_every_option_object_is_frozen_and_its_rules_name_its_fields():
    import dataclasses

    from anisoterrain._shared.options import Options

    classes = {_option(module, name) for module, name, *_ in BAD_VALUES}
    assert len(classes) == 16
    for cls in classes:
        assert issubclass(cls, Options) and dataclasses.is_dataclass(cls)
        assert set(cls.rules) <= set(cls.keywords()), cls
        instance = cls(**{key: value for key, value in _valid(cls).items()})
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(instance, cls.keywords()[-1], None)
        assert set(cls.keywords()) <= _documented(cls.__doc__), cls  # numpydoc, every field


def _documented(doc):
    """The names of a numpydoc Parameters section (``name : type`` or ``a, b : type`` lines)."""
    import re

    section = doc.split("Parameters\n    ----------\n", 1)[1]
    heads = re.findall(r"^    ([A-Za-z_][\w, ]*) :", section, flags=re.M)
    return {name.strip() for head in heads for name in head.split(",")}


def _valid(cls):
    """Keywords that make a valid ``cls`` (its required fields)."""
    return {"tile": {"tile": 9, "grid": (2, 2)}, "chunks": {"chunks": 64}, "pixel_size": {"pixel_size": 2.0}}.get(
        next(iter(cls.required()), ""), {}
    )


def test_checked_values_are_stored_normalised():
    from anisoterrain.generation.stream import ChunkedRun
    from anisoterrain.sar import ImageSpec, Sensor

    assert Sensor(altitude=5000, heading=350).altitude == 5000.0 and Sensor(heading=350).look_azimuth == 10.0
    assert ImageSpec(range_spacing=3).range_spacing == 3.0 and isinstance(ImageSpec(seed=np.int64(4)).seed, int)
    assert at.GenerationSpec(window=[1, 2, 3, 4]).window == (1, 2, 3, 4)
    assert ChunkedRun(64).chunks == (64, 64) and ChunkedRun((32, 48)).chunks == (32, 48)


# --- the object or its keywords -----------------------------------------------------------


@pytest.fixture(scope="module")
def dem():
    return at.generate(at.CFBS(0.3, 0.6, azimuth=20.0), 65, seed=3, pixel_size=10.0, relief=300.0)


def _same(a, b):
    import xarray as xr

    if isinstance(a, (xr.Dataset, xr.DataArray)):
        xr.testing.assert_identical(a, b)
    else:
        assert a == b


def test_simulate_takes_the_objects_or_their_keywords(dem):
    from anisoterrain.sar import ImageSpec, Sensor, Surface, simulate

    by_keywords = simulate(
        dem, heading=350.0, incidence=40.0, looks=4, seed=7, radiometry="gamma0", backscatter="cosine"
    )
    by_objects = simulate(
        dem,
        Sensor(heading=350.0, incidence=40.0),
        image=ImageSpec(looks=4, seed=7, radiometry="gamma0"),
        surface=Surface("cosine"),
    )
    _same(by_keywords, by_objects)
    mixed = simulate(
        dem, Sensor(heading=350.0, incidence=40.0), looks=4, seed=7, radiometry="gamma0", backscatter="cosine"
    )
    _same(by_keywords, mixed)  # each object from its own keywords


def test_simulate_reads_a_number_in_the_place_of_the_sensor_as_the_pixel_size():
    from anisoterrain.sar import Sensor, simulate

    z = np.zeros((16, 16))
    _same(simulate(z, 2.0, incidence=30.0), simulate(z, Sensor(incidence=30.0), pixel_size=2.0))
    _same(simulate(z, (2.0, 2.0), incidence=30.0), simulate(z, pixel_size=2.0, incidence=30.0))
    with pytest.raises(AnisoterrainError, match=r"pixel_size= or in the place of the sensor, not both"):
        simulate(z, 2.0, pixel_size=2.0)


def test_generation_takes_the_spec_or_its_keywords(dem, tmp_path):
    from anisoterrain.generation.stream import ChunkedRun, write_chunked
    from anisoterrain.generation.tiles import TileSpec, write_tiles

    model = at.FBS(0.6)
    spec = at.GenerationSpec(method="mpd", net="quad", pixel_size=5.0, relief=20.0, window=(2, 3, 20, 30))
    _same(
        at.generate(model, 64, seed=2, spec=spec),
        at.generate(model, 64, seed=2, method="mpd", net="quad", pixel_size=5.0, relief=20.0, window=(2, 3, 20, 30)),
    )
    whole = at.generate(model, 64, seed=2, pixel_size=5.0, relief=20.0)
    window = at.GenerationSpec(pixel_size=5.0, window=(2, 3, 20, 30))  # the recorded relief is applied
    np.testing.assert_array_equal(at.regenerate(whole.attrs, spec=window).values, whole.values[2:22, 3:33])
    lazy = at.GenerationSpec(pixel_size=5.0, relief=20.0)
    _same(
        at.generate_dask(model, 70, chunks=32, seed=2, spec=lazy).compute(),
        at.generate_dask(model, 70, chunks=32, seed=2, pixel_size=5.0, relief=20.0).compute(),
    )
    tiles = TileSpec(9, (2, 2), fmt="npy")
    a = write_tiles(model, tmp_path / "a", seed=1, tiles=tiles, spec=at.GenerationSpec(relief=5.0))
    b = write_tiles(model, tmp_path / "b", seed=1, tile=9, grid=(2, 2), fmt="npy", relief=5.0)
    assert a == b
    write_chunked(model, 40, tmp_path / "a.zarr", seed=1, run=ChunkedRun(16, progress=False))
    write_chunked(model, 40, tmp_path / "b.zarr", seed=1, chunks=16, progress=False)
    from anisoterrain.io import read_dem

    _same(read_dem(tmp_path / "a.zarr"), read_dem(tmp_path / "b.zarr"))


def test_analysis_fit_and_refine_take_their_objects_or_their_keywords(dem):
    from anisoterrain.analysis import EstimatorSpec, directional_hurst, dominant_direction

    estimator = EstimatorSpec(mode="primitive", detrend="plane")
    one = directional_hurst(dem, directions=12, estimator=estimator)
    other = directional_hurst(dem, directions=12, mode="primitive", detrend="plane")
    np.testing.assert_array_equal(one.hurst, other.hurst)
    assert one.mode == other.mode == "primitive" and one.detrend == "plane"
    search = dominant_direction(dem, step=5.0, refine=1.0, estimator=EstimatorSpec(order=2))
    assert search.to_dict() == dominant_direction(dem, step=5.0, refine=1.0, order=2).to_dict()
    with pytest.raises(AnisoterrainError, match="estimator.mode must be 'lattice'"):
        dominant_direction(dem, estimator=EstimatorSpec(mode="primitive"))
    fitted = at.fit(dem, "fbs", options=at.FitOptions(blocks=0, directions=12))
    assert fitted.to_dict() == at.fit(dem, "fbs", blocks=0, directions=12).to_dict()
    spec = at.RefineSpec(subgrid_hurst=0.8, condition="point", dtype="float64")
    _same(
        at.refine(dem, 2, seed=1, spec=spec),
        at.refine(dem, 2, seed=1, subgrid_hurst=0.8, condition="point", dtype="float64"),
    )
    _same(at.refine_dask(dem, 2, chunks=40, seed=1, spec=spec).compute(), at.refine(dem, 2, seed=1, spec=spec))


def test_plots_take_their_style_or_its_keywords(dem):
    from anisoterrain.analysis import directional_hurst
    from anisoterrain.viz import plot

    def pixels(fig):
        from matplotlib.backends.backend_agg import FigureCanvasAgg

        canvas = FigureCanvasAgg(fig)
        canvas.draw()
        return np.asarray(canvas.buffer_rgba())

    styled = plot.heightmap(dem, style=plot.HeightmapStyle(cmap="gray", azdeg=0.0, altdeg=30.0))
    np.testing.assert_array_equal(pixels(styled), pixels(plot.heightmap(dem, cmap="gray", azdeg=0.0, altdeg=30.0)))
    result = directional_hurst(dem, directions=8)
    style = plot.PolarStyle(title="H", rmax=None, label="H of the DEM")
    np.testing.assert_array_equal(
        pixels(plot.polar_hurst(result, style=style)),
        pixels(plot.polar_hurst(result, title="H", rmax=None, label="H of the DEM")),
    )


def test_writers_take_their_options_or_their_keywords(tmp_path):
    from anisoterrain.io import GeoTiffOptions, RasterSpec, open_raster_writer, read_dem

    block = np.arange(48.0 * 64).reshape(48, 64)
    raster = RasterSpec(2.0, attrs={"seed": 3}, origin=(100.0, 200.0))
    with open_raster_writer(tmp_path / "a.tif", block.shape, raster=raster, blocksize=32, overviews=None) as w:
        w.write_window(0, 0, block)
    with open_raster_writer(
        tmp_path / "b.tif",
        block.shape,
        pixel_size=2.0,
        attrs={"seed": 3},
        origin=(100.0, 200.0),
        blocksize=32,
        overviews=None,
    ) as w:
        w.write_window(0, 0, block)
    _same(read_dem(tmp_path / "a.tif"), read_dem(tmp_path / "b.tif"))
    from anisoterrain.io._raster import raster_from_input
    from anisoterrain.io.geotiff import GeoTiffWriter

    grid = raster_from_input(read_dem(tmp_path / "a.tif")).template()
    with GeoTiffWriter(tmp_path / "c.tif", grid, options=GeoTiffOptions(compress="none", overviews=None)) as w:
        w.write_window(0, 0, block)
    _same(read_dem(tmp_path / "c.tif"), read_dem(tmp_path / "a.tif"))
    with pytest.raises(AnisoterrainError, match="option 'zarr_format' does not apply to GeoTIFF"):
        open_raster_writer(tmp_path / "d.tif", block.shape, raster=raster, zarr_format=3)


def _calls(tmp_path):
    """(call, the parameter, a keyword of its object) for every function that takes an option object."""
    from anisoterrain.analysis import EstimatorSpec, directional_hurst, dominant_direction
    from anisoterrain.generation.stream import ChunkedRun, write_chunked
    from anisoterrain.generation.terrain import generation_attrs
    from anisoterrain.generation.tiles import TileSpec, write_tiles
    from anisoterrain.io import GeoTiffOptions, RasterSpec, open_raster_writer
    from anisoterrain.io.geotiff import GeoTiffWriter
    from anisoterrain.sar import EchoSpec, ImageSpec, Sensor, Surface, radar_geometry, scene_echo, simulate
    from anisoterrain.sar.geometry import Placement, RangeLines, node_geometry, radar_masks
    from anisoterrain.sar.image import slant_image
    from anisoterrain.viz import plot

    z = np.zeros((8, 8))
    model, spec = at.FBS(0.5), at.GenerationSpec()
    return [
        (lambda: simulate(z, Sensor(), pixel_size=1.0, incidence=30.0), "sensor", "incidence"),
        (lambda: simulate(z, image=ImageSpec(), pixel_size=1.0, looks=2), "image", "looks"),
        (lambda: simulate(z, surface=Surface(), pixel_size=1.0, backscatter="cosine"), "surface", "backscatter"),
        (lambda: radar_geometry(z, Sensor(), pixel_size=1.0, heading=10.0), "sensor", "heading"),
        (lambda: slant_image(z, 1.0, 1.0, Sensor(), image=ImageSpec(), range_spacing=1.0), "image", "range_spacing"),
        (lambda: scene_echo(z, 1.0, echo=EchoSpec(), seed=3), "echo", "seed"),
        (lambda: scene_echo(z, 1.0, surface=Surface(), strength=z), "surface", "strength"),
        (lambda: node_geometry(z, 1.0, 1.0, Sensor(), placement=Placement(), offset=(1, 1)), "placement", "offset"),
        (lambda: radar_masks(z, z, z, z, Sensor(), lines=RangeLines(), spacing=1.0), "lines", "spacing"),
        (lambda: at.generate(model, 9, seed=1, spec=spec, pixel_size=3.0), "spec", "pixel_size"),
        (lambda: at.generate_dask(model, 9, chunks=4, seed=1, spec=spec, net="quad"), "spec", "net"),
        (lambda: at.regenerate(at.generate(model, 9, seed=1).attrs, spec=spec, method="stein"), "spec", "method"),
        (
            lambda: generation_attrs(model, None, seed=1, spec=spec, relief=2.0, height_scale=1, height_offset=0),
            "spec",
            "relief",
        ),
        (lambda: write_tiles(model, tmp_path, seed=1, tiles=TileSpec(9, (1, 1)), fmt="npy"), "tiles", "fmt"),
        (
            lambda: write_tiles(model, tmp_path, seed=1, tile=9, grid=(1, 1), spec=spec, dtype="float64"),
            "spec",
            "dtype",
        ),
        (lambda: write_chunked(model, 9, tmp_path / "x.zarr", seed=1, run=ChunkedRun(4), chunks=4), "run", "chunks"),
        (lambda: at.refine(z, 2, seed=1, pixel_size=1.0, spec=at.RefineSpec(), net="quad"), "spec", "net"),
        (lambda: at.refine_dask(z, 2, chunks=4, seed=1, spec=at.RefineSpec(), dtype="float64"), "spec", "dtype"),
        (lambda: directional_hurst(z, estimator=EstimatorSpec(), order=2), "estimator", "order"),
        (lambda: dominant_direction(z, estimator=EstimatorSpec(), lags=[1, 2, 3]), "estimator", "lags"),
        (lambda: at.fit(z, options=at.FitOptions(), blocks=0), "options", "blocks"),
        (lambda: plot.heightmap(z, style=plot.HeightmapStyle(), cmap="gray"), "style", "cmap"),
        (lambda: plot.polar_hurst([0.0, 90.0], [0.5, 0.5], style=plot.PolarStyle(), title="t"), "style", "title"),
        (
            lambda: open_raster_writer(tmp_path / "x.tif", (4, 4), raster=RasterSpec(1.0), crs="EPSG:32633"),
            "raster",
            "crs",
        ),
        (lambda: GeoTiffWriter(tmp_path / "x.tif", None, options=GeoTiffOptions(), cog=True), "options", "cog"),
    ]


def test_an_object_and_its_keywords_together_are_an_error_naming_both(tmp_path):
    calls = _calls(tmp_path)
    assert len(calls) == 25
    for call, name, keyword in calls:
        with pytest.raises(AnisoterrainError) as caught:
            call()
        message = str(caught.value)
        assert "\n" not in message
        assert f" takes {name} (a" in message and message.endswith(f"not both: got {name} and {keyword}"), message
    assert not list(tmp_path.iterdir())  # refused before any work


def test_an_object_of_another_type_or_an_unknown_keyword_is_refused():
    from anisoterrain.sar import ImageSpec, simulate

    z = np.zeros((8, 8))
    with pytest.raises(AnisoterrainError, match="image must be an ImageSpec, got dict"):
        simulate(z, pixel_size=1.0, image={"looks": 2})
    with pytest.raises(AnisoterrainError, match="spec must be a GenerationSpec, got ImageSpec"):
        at.generate(at.FBS(0.5), 9, seed=1, spec=ImageSpec())
    with pytest.raises(TypeError, match=r"simulate\(\) got an unexpected keyword argument 'look'"):
        simulate(z, pixel_size=1.0, look="right")
    with pytest.raises(TypeError, match=r"generate_dask\(\) got an unexpected keyword argument 'median_slope'"):
        at.generate_dask(at.FBS(0.5), 9, chunks=4, seed=1, median_slope=10.0)
    with pytest.raises(TypeError, match=r"slant_image\(\) got an unexpected keyword argument 'looks'"):
        from anisoterrain.sar import Sensor
        from anisoterrain.sar.image import slant_image

        slant_image(z, 1.0, 1.0, Sensor(), looks=2)


def test_a_required_field_missing_from_the_keywords_is_a_type_error(tmp_path):
    from anisoterrain.generation.stream import write_chunked
    from anisoterrain.generation.tiles import write_tiles
    from anisoterrain.io import open_raster_writer

    with pytest.raises(TypeError, match=r"write_tiles\(\) missing required keyword argument\(s\) 'tile', 'grid'"):
        write_tiles(at.FBS(0.5), tmp_path / "t", seed=1)
    with pytest.raises(TypeError, match=r"write_chunked\(\) missing required keyword argument\(s\) 'chunks'"):
        write_chunked(at.FBS(0.5), 9, tmp_path / "x.zarr", seed=1)
    with pytest.raises(TypeError, match=r"open_raster_writer\(\) .* 'pixel_size' \(or give raster=RasterSpec"):
        open_raster_writer(tmp_path / "x.tif", (4, 4))


def test_the_command_line_reports_a_bad_option_value_as_one_line(run, tmp_path):
    dem = at.generate(at.FBS(0.6), 33, seed=1, relief=20.0)
    from anisoterrain.io import write_dem

    write_dem(tmp_path / "dem.tif", dem)
    for args, message in (
        (
            ["sar", tmp_path / "dem.tif", "-o", tmp_path / "s.tif", "--looks", "0"],
            "looks must be an integer >= 1, got 0",
        ),
        (["sar", tmp_path / "dem.tif", "-o", tmp_path / "s.tif", "--incidence", "90"], "incidence must be a finite"),
        (
            ["refine", tmp_path / "dem.tif", "--factor", "2", "-o", tmp_path / "f.tif", "--subgrid-hurst", "2"],
            "subgrid_hurst must be",
        ),
        (["analyze", tmp_path / "dem.tif", "--mode", "interpolate", "--order", "2"], "order 2 needs integer lags"),
    ):
        done = run(args)
        assert done.exit_code == 2, done.output
        assert message in done.stderr and len(done.stderr.strip().splitlines()) == 1, done.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["dem.tif"]


# --- the size of the functions --------------------------------------------------------------

#: Functions allowed more than 8 parameters (none: every long list is an option object or **opts).
WIDE: set[str] = set()


def _functions():
    for path in sorted(PACKAGE.rglob("*.py")):
        source = path.read_text()
        code = set()
        for token in tokenize.generate_tokens(io.StringIO(source).readline):
            if token.type not in (tokenize.COMMENT, tokenize.NL, tokenize.NEWLINE, tokenize.INDENT, tokenize.DEDENT):
                code.update(range(token.start[0], token.end[0] + 1))
        tree = ast.parse(source)
        docstrings = set()
        for node in ast.walk(tree):
            body = getattr(node, "body", None)
            if isinstance(body, list) and body and isinstance(body[0], ast.Expr):
                if isinstance(body[0].value, ast.Constant) and isinstance(body[0].value.value, str):
                    docstrings.update(range(body[0].lineno, body[0].end_lineno + 1))
        for node in ast.walk(tree):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                args = node.args
                names = [a.arg for a in args.posonlyargs + args.args + args.kwonlyargs]
                count = len([n for n in names if n not in ("self", "cls")])
                lines = [
                    n for n in range(node.body[0].lineno, node.end_lineno + 1) if n in code and n not in docstrings
                ]
                yield f"{path.relative_to(PACKAGE).as_posix()}:{node.name}", count, len(lines)


def test_no_function_takes_more_than_8_parameters_or_runs_over_60_lines():
    functions = list(_functions())
    assert len(functions) > 500
    wide = {name for name, count, _ in functions if count > 8}
    assert wide <= WIDE, sorted(wide - WIDE)
    long = {name: lines for name, _, lines in functions if lines > 60}
    assert not long, long
