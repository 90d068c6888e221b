"""The 3D view page without a browser: its data block, escaping, size, decimation and errors.

``tests/test_view_browser.py`` loads the pages in headless Chromium.
"""

from __future__ import annotations

import base64
import hashlib
import html
import json
import re

import numpy as np
import pytest
import rasterio
import xarray as xr

import anisoterrain as at
from anisoterrain.cli import main
from anisoterrain.io import write_dem
from anisoterrain.io.mesh import decimated_indices
from anisoterrain.viz.view import NODATA, View, view_html, write_view

SCRIPTS = re.compile(r"<script([^>]*)>(.*?)</script>", re.DOTALL)


def run(args):
    with pytest.raises(SystemExit) as done:
        main([str(a) for a in args])
    return done.value.code


def data_of(page):
    """The page's JSON data block, parsed."""
    blocks = [body for attrs, body in SCRIPTS.findall(page) if 'type="application/json"' in attrs]
    assert len(blocks) == 1
    return json.loads(blocks[0])


def heights_of(data):
    g, h = data["grid"], data["heights"]
    counts = np.frombuffer(base64.b64decode(h["data"]), dtype="<u2").reshape(g["rows"], g["cols"])
    heights = np.where(counts == NODATA, np.nan, h["offset"] + counts * h["scale"])
    return counts, heights


@pytest.fixture(scope="module")
def dem():
    return at.generate(at.CFBS(0.3, 0.6, rho=0.8), 129, seed=3, relief=200.0)


def test_heights_round_trip_within_half_a_count(dem):
    values = dem.values.astype(np.float64).copy()
    values[5, 7] = np.nan
    holed = dem.copy(data=values)
    data = data_of(view_html(holed))
    counts, heights = heights_of(data)
    h = data["heights"]
    assert data["grid"]["step"] == 1 and counts.shape == dem.shape
    assert counts[5, 7] == NODATA and (counts != NODATA).sum() == values.size - 1
    assert h["min"] == np.nanmin(values) and h["max"] == np.nanmax(values)
    assert h["scale"] == pytest.approx((h["max"] - h["min"]) / (NODATA - 1))
    # 16-bit quantisation: every height within half a count of its value.
    np.testing.assert_array_less(np.abs(heights - values)[np.isfinite(values)], h["scale"] / 2 * (1 + 1e-9))
    # Rows in the order of increasing y, in meters from the first node.
    np.testing.assert_allclose(data["grid"]["x"], dem.x.values - float(dem.x[0]))
    np.testing.assert_allclose(data["grid"]["y"], dem.y.values - float(dem.y[0]))


def test_flat_dem_and_plain_array():
    data = data_of(view_html(np.full((3, 4), 7.5), pixel_size=2.0))
    counts, heights = heights_of(data)
    assert (counts == 0).all() and np.all(heights == 7.5)
    assert data["grid"]["x"] == [0.0, 2.0, 4.0, 6.0] and data["grid"]["y"] == [0.0, 2.0, 4.0]


def test_self_contained_and_script_pinned_by_csp(dem):
    page = view_html(dem)
    assert page.startswith("<!DOCTYPE html>")
    # No element that loads anything: no link, img, iframe, or script with src.
    head = page[: page.index("<script")]
    assert not re.search(r"<(link|img|iframe|object|embed|audio|video|source)\b", head, re.IGNORECASE)
    scripts = SCRIPTS.findall(page)
    assert [("src=" in attrs) for attrs, _ in scripts] == [False, False]
    csp = re.search(r'http-equiv="Content-Security-Policy" content="([^"]*)"', page).group(1)
    assert "default-src 'none'" in csp
    code = scripts[1][1]
    digest = base64.b64encode(hashlib.sha256(code.encode("utf-8")).digest()).decode()
    assert f"script-src 'sha256-{digest}'" in csp
    # The three.js licence travels with its code.
    assert "Copyright" in code[:2000] and "three.js" in code[:2000] and "MIT License" in code[:2000]


def test_text_from_the_input_is_escaped(dem, tmp_path):
    evil = '</script><script>window.pwned = 1</script><img src=x onerror="window.pwned = 2"> & <b>'
    tagged = dem.copy()
    tagged.attrs = dict(dem.attrs, description=evil)
    page = view_html(tagged, title=evil, source="a</script>.tif")
    assert "window.pwned" in page  # it is there, as data
    assert page.count("</script>") == 2 and page.lower().count("<script") == 2
    assert "<img" not in page and "<b>" not in page
    assert f"<title>{html.escape(evil)}</title>" in page
    data = data_of(page)
    assert data["title"] == evil
    assert f"description: {evil}" in data["lines"] and "file a</script>.tif" in data["lines"]


def test_title_and_legend_lines_from_attrs(dem):
    data = data_of(view_html(dem))
    assert data["title"].startswith("CFBS terrain (hx 0.3, hy 0.6")
    assert "rho 0.8" in data["lines"][0] and "seed 3" in data["lines"][1]
    assert "129 x 129 points (x by y), pixel 2 m, 256 x 256 m" in data["lines"]


def test_decimation_fits_the_budget_with_the_smallest_step():
    dem = at.generate(at.FBS(0.7), (201, 301), seed=1)
    budget = 5000
    data = data_of(view_html(dem, max_vertices=budget))
    g = data["grid"]
    k = g["step"]
    assert g["rows"] * g["cols"] <= budget
    assert len(decimated_indices(201, k - 1)) * len(decimated_indices(301, k - 1)) > budget
    np.testing.assert_array_equal(np.array(g["x"]) / 2.0, decimated_indices(301, k))  # the last column is kept
    _, heights = heights_of(data)
    expect = dem.values[np.ix_(decimated_indices(201, k), decimated_indices(301, k))]
    np.testing.assert_allclose(heights, expect, atol=data["heights"]["scale"])
    assert f"of 301 x 201 points: every {k}th row and column (vertex budget 5,000)" in data["resolution"]


def test_page_size_is_the_bundle_plus_base64_of_two_bytes_a_point():
    small = len(view_html(at.generate(at.FBS(0.7), 9, seed=1)).encode())
    big = len(view_html(at.generate(at.FBS(0.7), 513, seed=1)).encode())
    points = 513 * 513 - 81
    per_point = (big - small) / points
    # 2 bytes in base64 (8/3) plus the x and y lists (a few bytes per row and column).
    assert 8 / 3 <= per_point < 8 / 3 * 1.03


def test_drapes(dem, tmp_path):
    mask = data_of(view_html(dem, drape="mask"))["drape"]
    assert mask["channels"] == 3 and [c["label"] for c in mask["legend"]["classes"]][1:3] == ["layover", "shadow"]
    rgb = np.frombuffer(base64.b64decode(mask["data"]), np.uint8).reshape(-1, 3)
    geo = at.sar.radar_geometry(dem)
    palette = np.array([c["color"] for c in mask["legend"]["classes"]])
    np.testing.assert_array_equal(rgb, palette[geo["mask"].values.ravel()])
    shade = data_of(view_html(dem, drape="hillshade"))["drape"]
    assert shade["channels"] == 1 and len(base64.b64decode(shade["data"])) == dem.size
    # A raster on the DEM's grid, from a file: grey, 2nd-98th percentile stretch.
    image = dem.copy(data=np.arange(dem.size, dtype=np.float64).reshape(dem.shape) - 100.0)
    write_dem(tmp_path / "img.tif", image)
    grey = data_of(view_html(dem, drape=tmp_path / "img.tif"))["drape"]
    assert grey["label"] == "img.tif" and grey["legend"]["low"] == pytest.approx(np.percentile(image.values, 2))
    counts = np.frombuffer(base64.b64decode(grey["data"]), np.uint8).reshape(dem.shape)
    assert counts[0, 0] == 0 and counts[-1, -1] == 255 and np.all(np.diff(counts.ravel().astype(int)) >= 0)
    # A linear SAR intensity is shown in dB.
    sim = at.sar.simulate(dem, seed=1)
    sar = data_of(view_html(dem, drape=sim))["drape"]
    assert sar["legend"]["unit"] == "dB" and sar["label"] == "simulated SAR intensity"


def test_analysis_block(dem):
    from anisoterrain.analysis import directional_hurst

    result = directional_hurst(dem)
    block = data_of(view_html(dem, analysis=True))["analysis"]
    assert block["azimuth"] == pytest.approx(result.azimuth.tolist())
    assert block["hurst"] == pytest.approx(result.hurst.tolist()) and block["V"] == pytest.approx(result.V)
    given = data_of(view_html(dem, analysis={"azimuth": [0, 90], "hurst": [0.3, 0.6], "beta": [1.6, 2.2]}))
    assert given["analysis"]["beta"] == [1.6, 2.2]


def test_bad_input_raises(dem, tmp_path):
    with pytest.raises(ValueError, match="at least one finite height"):
        view_html(dem.copy(data=np.full(dem.shape, np.nan)))
    with pytest.raises(ValueError, match="drape must be on the DEM's grid of 129 x 129"):
        view_html(dem, drape=np.zeros((128, 129)))
    shifted = dem.assign_coords(x=dem.x + 1.0)
    with pytest.raises(ValueError, match=r"drape must be on the DEM's grid \(x0"):
        view_html(dem, drape=shifted)
    with pytest.raises(ValueError, match="colormap must be a matplotlib colormap name"):
        view_html(dem, colormap="no-such-map")
    with pytest.raises(ValueError, match="exaggeration must be"):
        view_html(dem, exaggeration=0)
    out = tmp_path / "v.html"
    out.write_text("keep")
    with pytest.raises(FileExistsError):
        write_view(dem, out)
    assert out.read_text() == "keep"
    write_view(dem, out, force=True)
    assert out.read_text(encoding="utf-8").startswith("<!DOCTYPE html>")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["v.html"]


def test_jupyter_repr(dem, tmp_path):
    from anisoterrain.viz.plot import view

    shown = view(dem, tmp_path / "j.html")
    assert isinstance(shown, View) and shown.path.read_text(encoding="utf-8") == shown.html
    frame = shown._repr_html_()
    assert frame.startswith('<iframe srcdoc="&lt;!DOCTYPE html&gt;') and 'sandbox="allow-scripts"' in frame


@pytest.fixture()
def tif(tmp_path, dem):
    path = tmp_path / "dem.tif"
    write_dem(path, dem)
    return path


def test_cli_writes_the_page(tif, dem, tmp_path, capsys):
    out = tmp_path / "v.html"
    assert run(["view", tif, "-o", out, "--exaggeration", "2", "--drape", "mask", "--analysis"]) == 0
    assert capsys.readouterr().out.startswith(f"wrote {out}")
    data = data_of(out.read_text(encoding="utf-8"))
    assert data["exaggeration"] == 2 and data["drape"]["channels"] == 3 and len(data["analysis"]["hurst"]) == 24
    assert "file dem.tif" in data["lines"]
    # The GeoTIFF of `anisoterrain sar` as the drape: its linear intensity shown in dB.
    assert run(["sar", tif, "-o", tmp_path / "sar.tif", "--seed", "1"]) == 0
    assert run(["view", tif, "-o", tmp_path / "sar.html", "--drape", tmp_path / "sar.tif"]) == 0
    drape = data_of((tmp_path / "sar.html").read_text(encoding="utf-8"))["drape"]
    with rasterio.open(tmp_path / "sar.tif") as src:
        db = src.read(2)[::-1]  # the intensity_db band, rows flipped to y increasing
    assert drape["label"] == "sar.tif, intensity in dB" and drape["legend"]["unit"] == "dB"
    low, high = np.percentile(db[np.isfinite(db)], [2, 98])
    assert drape["legend"]["low"] == pytest.approx(low, abs=1e-4)
    assert drape["legend"]["high"] == pytest.approx(high, abs=1e-4)
    np.save(tmp_path / "bare.npy", dem.values)
    assert run(["view", tmp_path / "bare.npy", "-o", tmp_path / "bare.html", "--pixel-size", "5"]) == 0
    assert data_of((tmp_path / "bare.html").read_text(encoding="utf-8"))["grid"]["x"][:3] == [0.0, 5.0, 10.0]


@pytest.mark.parametrize(
    "case, message",
    [
        ("nan", "must hold a finite height"),  # the one reader refuses it first
        ("drape", "drape must be on the DEM's grid"),
        ("exists", "exists; give --force"),
        ("colormap", "colormap must be a matplotlib colormap name"),
        ("nodrape", "--drape"),
        ("slant", "slant-range geometry"),
    ],
)
def test_cli_errors_one_line_exit_2_nothing_written(case, message, tif, dem, tmp_path, capsys):
    out = tmp_path / "v.html"
    args = ["view", tif, "-o", out]
    if case == "nan":
        write_dem(tif, dem.copy(data=np.full(dem.shape, np.nan, dtype=np.float32)), force=True)
    elif case == "drape":
        write_dem(tmp_path / "small.tif", xr.zeros_like(dem)[:-1])
        args += ["--drape", tmp_path / "small.tif"]
    elif case == "exists":
        out.write_text("keep")
    elif case == "colormap":
        args += ["--colormap", "no-such-map"]
    elif case == "slant":
        assert run(["sar", tif, "-o", tmp_path / "slant.tif", "--geometry", "slant"]) == 0
        capsys.readouterr()
        args += ["--drape", tmp_path / "slant.tif"]
    else:
        args += ["--drape", tmp_path / "missing.tif"]
    before = sorted(p.name for p in tmp_path.iterdir())
    assert run(args) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("anisoterrain: error: ") and message in err
    assert sorted(p.name for p in tmp_path.iterdir()) == before
    if case == "exists":
        assert out.read_text() == "keep"


def test_docstring_examples():
    import doctest

    import anisoterrain.viz.view

    result = doctest.testmod(anisoterrain.viz.view, optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0


def test_geographic_dem_is_drawn_in_meters_and_a_refined_dem_says_so():
    import json
    import re

    import numpy as np
    import xarray as xr

    from anisoterrain._shared.geodesy import meters_per_degree
    from anisoterrain.viz.view import view_html

    lat = np.linspace(36.7, 36.5, 41)  # north-up, 0.005 degrees
    lon = np.linspace(-84.4, -84.2, 41)
    heights = np.add.outer(np.arange(41.0), np.arange(41.0))
    dem = xr.DataArray(
        heights,
        dims=("y", "x"),
        coords={"y": lat, "x": lon},
        attrs={"crs": "EPSG:4326", "refine_factor": 4, "coarse_file": "srtm.tif", "model": "FBS"},
    )
    page = view_html(dem)
    data = json.loads(re.search(r'<script type="application/json"[^>]*>(.*?)</script>', page, re.S).group(1))
    east, north = meters_per_degree(float(lat.mean()))
    # The surface spans the DEM's extent in meters, not in degrees.
    assert data["grid"]["x"][-1] == pytest.approx(40 * 0.005 * east, rel=1e-9)
    assert data["grid"]["y"][-1] == pytest.approx(40 * 0.005 * north, rel=1e-9)
    assert data["title"].startswith("srtm.tif refined x4") and any("detail model FBS" in line for line in data["lines"])


def test_cli_refuses_an_output_that_is_not_html(tif, tmp_path, capsys):
    out = tmp_path / "v.png"
    assert run(["view", tif, "-o", out]) == 2
    err = capsys.readouterr().err
    assert "HTML" in err and len(err.strip().splitlines()) == 1 and not out.exists()


def test_view_style_or_its_keywords_not_both():
    from anisoterrain import AnisoterrainError
    from anisoterrain.viz.view import ViewStyle

    dem = at.generate(at.FBS(0.7), 17, seed=1)
    assert data_of(view_html(dem, style=ViewStyle(exaggeration=3.0))) == data_of(view_html(dem, exaggeration=3.0))
    with pytest.raises(AnisoterrainError, match="not both|both"):
        view_html(dem, style=ViewStyle(), exaggeration=3.0)
    with pytest.raises(AnisoterrainError, match=r"max_vertices must be an integer >= 4, got 2"):
        ViewStyle(max_vertices=2)
