"""The conventions GIS, SAR and engine users expect, tested from the CLI as a user types them:
compass bearings for ridges, a right-looking radar with a heading and north-up pictures, checked
inputs, slope statistics, GDAL origins."""

from __future__ import annotations

import math

import numpy as np
import pytest

#: The cone: 10 m pixels, flanks at 60 degrees. At 35 degrees incidence the flank facing the
#: radar is steeper than the look angle (layover) and the far flank steeper than 90 - 35 = 55
#: degrees (shadow): docs/sar.md, layover and shadow.
PIXEL, FLANK_DEG, RADIUS = 10.0, 60.0, 300.0


def write_cone(path, crs="EPSG:32633", origin=(500000.0, 5000000.0)):
    """A cone in a north-up GeoTIFF; returns its (row, col) centre (row 0 the northern edge)."""
    import rasterio
    from affine import Affine

    n = 121
    rows, cols = np.mgrid[0:n, 0:n]
    centre = (n - 1) / 2
    r = np.hypot(rows - centre, cols - centre) * PIXEL
    z = np.clip(RADIUS - r, 0.0, None) * math.tan(math.radians(FLANK_DEG))
    with rasterio.open(
        path,
        "w",
        driver="GTiff",
        width=n,
        height=n,
        count=1,
        dtype="float32",
        crs=crs,
        transform=Affine(PIXEL, 0.0, origin[0], 0.0, -PIXEL, origin[1]),
    ) as dst:
        dst.write(z.astype(np.float32), 1)
    return centre, centre


def mask_band(path):
    import rasterio

    with rasterio.open(path) as src:
        assert src.transform.e < 0  # north-up: y decreases down the rows
        names = list(src.descriptions)
        return src.read(names.index("mask") + 1).astype(np.uint8)


def centroid(hit):
    rows, cols = np.nonzero(hit)
    assert rows.size > 20, "too few pixels to locate"
    return rows.mean(), cols.mean()


def overlay_pixels(rgb):
    """(red layover, blue shadow) pixels of a picture with the mask overlay (plot.SAR_MASK_COLOURS)."""
    rgb = rgb[..., :3].astype(int)
    red = (rgb[..., 0] - rgb[..., 2] > 60) & (rgb[..., 0] - rgb[..., 1] > 40)
    blue = (rgb[..., 2] - rgb[..., 0] > 60) & (rgb[..., 2] - rgb[..., 1] > 20)
    return red, blue


@pytest.mark.parametrize(
    ("heading", "side", "layover_side", "shadow_side"),
    [
        (350.0, "right", "west", "east"),  # Sentinel-1 ascending: looking east
        (190.0, "right", "east", "west"),  # descending: looking west
        (270.0, "right", "south", "north"),  # flying west, looking north
        (270.0, "left", "north", "south"),  # the same track, looking south
    ],
)
def test_cone_layover_and_shadow_sides_in_geotiff_png_and_figure(
    run, tmp_path, heading, side, layover_side, shadow_side
):
    from PIL import Image

    dem = tmp_path / "cone.tif"
    centre = write_cone(dem)
    out, png, fig = tmp_path / "sar.tif", tmp_path / "sar.png", tmp_path / "fig.png"
    result = run(
        [
            "sar",
            dem,
            "-o",
            out,
            "--heading",
            heading,
            "--look",
            side,
            "--incidence",
            35,
            "--png",
            png,
            "--figure",
            fig,
            "--overlay",
            "-q",
        ]
    )
    assert result.exit_code == 0, result.output

    def where(position, ref):
        """The compass side of a (row, col) position relative to ref in a north-up picture."""
        drow, dcol = position[0] - ref[0], position[1] - ref[1]
        if abs(dcol) > abs(drow):
            return "east" if dcol > 0 else "west"
        return "south" if drow > 0 else "north"

    mask = mask_band(out)
    assert where(centroid((mask & 1) > 0), centre) == layover_side
    assert where(centroid((mask & 2) > 0), centre) == shadow_side

    picture = np.asarray(Image.open(png).convert("RGB"))
    assert picture.shape[:2] == mask.shape
    red, blue = overlay_pixels(picture)
    assert where(centroid(red), centre) == layover_side
    assert where(centroid(blue), centre) == shadow_side

    figure = np.asarray(Image.open(fig).convert("RGB"))
    right = figure[:, figure.shape[1] // 2 :]  # the SAR panel (the heightmap's colours hold blues)
    red, blue = overlay_pixels(right)
    panel = centroid(red | blue)
    assert where(centroid(red), panel) == layover_side
    assert where(centroid(blue), panel) == shadow_side


@pytest.mark.parametrize("up", [True, False])
def test_orientation_arrow_points_where_asked(up):
    """The arrow's head (its widest white rows) is at its upper end when it points up."""
    from anisoterrain.viz.plot import orientation_arrow

    grey = np.full((200, 300, 3), 100, dtype=np.uint8)
    drawn = orientation_arrow(grey, "", up=up)  # no label: only the arrow is white
    white = np.all(drawn == 255, axis=2)
    rows = np.flatnonzero(white.any(axis=1))
    assert rows.size and white[:, : 300 * 3 // 4].sum() == 0 and rows.max() < 200 // 3  # upper right corner
    width = white[rows].sum(axis=1)
    head = rows[np.argmax(width)]
    assert (head < rows.mean()) == up


def test_sar_png_carries_its_arrow_unless_asked_not_to(run, tmp_path):
    from PIL import Image

    dem = tmp_path / "cone.tif"
    write_cone(dem)
    pictures = {}
    for name, flag in (("with", []), ("without", ["--no-arrow"])):
        out = tmp_path / f"{name}.png"
        assert run(["sar", dem, "-o", out, "--heading", 350, "-q", *flag]).exit_code == 0
        image = Image.open(out)
        pictures[name] = (np.asarray(image.convert("RGB")).astype(int), image.info.get("Description", ""))
    (arrowed, note), (bare, bare_note) = pictures["with"], pictures["without"]
    changed = np.any(arrowed != bare, axis=2)
    rows, cols = np.nonzero(changed)
    assert rows.size > 0 and rows.max() < bare.shape[0] // 3 and cols.min() > bare.shape[1] * 2 // 3
    assert "arrow" in note and "north" in note and "arrow" not in bare_note


def test_sar_records_heading_and_look_side(run, tmp_path):
    import xarray as xr

    dem = tmp_path / "cone.tif"
    write_cone(dem)
    out = tmp_path / "sar.nc"
    assert run(["sar", dem, "-o", out, "--heading", 350, "-q"]).exit_code == 0
    with xr.open_dataset(out) as ds:
        assert ds.attrs["heading_deg"] == pytest.approx(350.0)
        assert ds.attrs["look_side"] == "right"
        assert ds.attrs["look_azimuth_deg"] == pytest.approx(10.0)  # east, 10 degrees toward north


def test_heading_and_look_azimuth_are_one_choice(run, tmp_path):
    dem = tmp_path / "cone.tif"
    write_cone(dem)
    result = run(["sar", dem, "-o", tmp_path / "s.tif", "--heading", 350, "--look-azimuth", 10])
    assert result.exit_code == 2 and "--heading or --look-azimuth" in result.output


def test_sensor_heading_maps_to_look_azimuth():
    from anisoterrain.sar.geometry import Sensor

    # Right-looking: the look is the flight turned 90 degrees clockwise (toward the right hand).
    for heading in (0.0, 90.0, 180.0, 270.0, 350.0):
        s = Sensor(heading=heading)
        bearing = math.radians(heading)
        flight = (math.sin(bearing), math.cos(bearing))  # (east, north) of the heading
        assert s.flight == pytest.approx(flight, abs=1e-12)
        assert s.look == pytest.approx((flight[1], -flight[0]), abs=1e-12)
        left = Sensor(heading=heading, look_side="left")
        assert left.look == pytest.approx((-flight[1], flight[0]), abs=1e-12)
    with pytest.raises(ValueError, match="look_azimuth must agree"):
        Sensor(look_azimuth=90.0, heading=350.0)
    with pytest.raises(ValueError, match="look_side must be one of"):
        Sensor(look_side="up")


# --- inputs are checked ---------------------------------------------------------------------


def write_counts_png(path, counts):
    """A 16-bit grayscale PNG without a sidecar, as another tool writes it."""
    from PIL import Image

    Image.fromarray(np.asarray(counts, dtype=np.uint16)).save(path)


def test_rgba_figure_is_refused_as_a_dem(run, tmp_path):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(2, 2))
    fig.subplots().plot([0, 1], [1, 0])
    picture = tmp_path / "figure.png"
    fig.savefig(picture)
    result = run(["analyze", picture])
    assert result.exit_code == 2
    assert "input" in result.stderr and "RGBA picture" in result.stderr and "not a heightmap" in result.stderr


def test_8bit_grey_picture_is_refused(run, tmp_path):
    from PIL import Image

    picture = tmp_path / "grey.png"
    Image.fromarray((np.arange(64 * 64) % 256).astype(np.uint8).reshape(64, 64)).save(picture)
    result = run(["analyze", picture, "--pixel-size", 2])
    assert result.exit_code == 2 and "8-bit picture" in result.stderr


def test_sidecarless_16bit_png_needs_pixel_size_and_height_scale(run, tmp_path):
    import anisoterrain as at

    dem = at.generate(at.FBS(0.5), 65, seed=3, relief=1000.0)
    counts = np.rint(dem.values / 1000.0 * 65535)
    png = tmp_path / "other.png"
    write_counts_png(png, counts)
    result = run(["analyze", png])
    assert result.exit_code == 2 and "no sidecar" in result.stderr and "--pixel-size" in result.stderr
    result = run(["sar", png, "-o", tmp_path / "s.tif", "--pixel-size", 2])
    assert result.exit_code == 2 and "--height-scale" in result.stderr
    # With both numbers it is a DEM in meters: the image equals that of the heights themselves.
    out = tmp_path / "s.nc"
    result = run(["sar", png, "-o", out, "--pixel-size", 2, "--height-scale", 1000.0 / 65535, "-q"])
    assert result.exit_code == 0, result.stderr
    import xarray as xr

    from anisoterrain.sar import simulate

    expected = simulate(counts[::-1] * (1000.0 / 65535), 2.0)  # PNG rows run north to south
    with xr.open_dataset(out) as ds:
        # float32 storage: agreement to its rounding, far below what a wrong scale or row order gives
        np.testing.assert_allclose(ds.intensity.values, expected.intensity.values, rtol=2e-3, atol=1e-6)


@pytest.mark.slow
def test_sar_refuses_counts_read_as_meters_before_any_work(run, tmp_path):
    """A 4097^2 16-bit PNG read as meters at 1 m, imaged in slant geometry: its slant grid would
    have about 4200 x 97000 cells of 96 bytes (about 40 GB), so it is refused from the estimate,
    before any work. (The ground geometry's fused passes need a few DEM-sized float32 arrays
    whatever the slopes, so there the same mistake runs and warns, as the next test shows.)"""
    import time

    import anisoterrain as at

    dem = at.generate(at.FBS(0.5), 4097, seed=3, relief=1.0)
    png = tmp_path / "counts.png"
    write_counts_png(png, np.rint(dem.values * 65535))
    start = time.perf_counter()
    args = ["--pixel-size", 1, "--height-scale", 1, "--geometry", "slant"]
    result = run(["sar", png, "-o", tmp_path / "s.tif", *args])
    assert result.exit_code == 2
    assert time.perf_counter() - start < 60  # refused from the estimate, not after minutes of work
    assert "slant cells" in result.stderr and "heights are in meters" in result.stderr
    assert not (tmp_path / "s.tif").exists()


def test_sar_warns_about_implausible_slopes(run, tmp_path):
    """The same mistake on a small DEM runs (coarse cells keep it small), and says why its image is
    mostly layover and shadow: a median slope far above the steepest mountain ranges."""
    import anisoterrain as at

    dem = at.generate(at.FBS(0.5), 129, seed=3, relief=1.0)
    png = tmp_path / "counts.png"
    write_counts_png(png, np.rint(dem.values * 65535))
    out = tmp_path / "s.tif"
    args = ["--pixel-size", 1, "--height-scale", 1, "--range-spacing", 200, "--azimuth-spacing", 8, "-q"]
    result = run(["sar", png, "-o", out, *args])
    assert result.exit_code == 0, result.stderr
    import re

    # 65535 counts over 128 pixels of H 0.5: one-pixel steps of thousands of "meters" per meter
    found = re.search(r"median slope of ([\d.]+) deg", result.stderr)
    assert found and float(found.group(1)) > 85.0 and "heights are in meters" in result.stderr
    quiet = run(["sar", png, "-o", tmp_path / "right.tif", "--pixel-size", 1, "--height-scale", 1e-4, "-q"])
    assert quiet.exit_code == 0 and "median slope" not in quiet.stderr  # 0.1 mm counts: 6.5 m of relief


def test_sidecar_given_as_input_is_named(run, tmp_path):
    (tmp_path / "x.png.json").write_text("{}")
    result = run(["analyze", tmp_path / "x.png.json"])
    assert result.exit_code == 2
    assert "unsupported input extension '.json'" in result.stderr and "sidecar of x.png" in result.stderr


def test_multiband_input_says_which_band_it_reads(run, tmp_path):
    dem = tmp_path / "cone.tif"
    write_cone(dem)
    product = tmp_path / "sar.tif"
    assert run(["sar", dem, "-o", product, "-q"]).exit_code == 0
    import subprocess
    import sys
    from pathlib import Path

    # A real process: the warning reaches stderr as the CLI prints it (pytest would capture it).
    command = [str(Path(sys.executable).parent / "anisoterrain"), "analyze", str(product), "--directions", "4"]
    done = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert "note: input sar.tif has 7 bands" in done.stderr
    assert "reading band 1 (intensity); give --band N or NAME to read another" in done.stderr


# --- bearings -------------------------------------------------------------------------------


#: The README's north-east ridges, as a user types them.
NORTH_EAST_RIDGES = ["generate", "cfbs", "--hx", 0.3, "--hy", 0.8, "--ridge-bearing", 45, "--size", 257, "--seed", 2]


def north_up_heights(path):
    import rasterio

    with rasterio.open(path) as src:
        assert src.transform.e < 0
        return src.read(1).astype(np.float64)


def test_ridge_bearing_north_east_gives_smooth_north_east_increments(run, tmp_path):
    out = tmp_path / "ne.tif"
    result = run([*NORTH_EAST_RIDGES, "-o", out, "-q"])
    assert result.exit_code == 0, result.stderr
    z = north_up_heights(out)  # row 0 north: north-east is (row - k, col + k)
    k = 4
    north_east = np.abs(z[:-k, k:] - z[k:, :-k]).mean()  # z[r - k, c + k] - z[r, c]
    north_west = np.abs(z[:-k, :-k] - z[k:, k:]).mean()
    # Along the ridges the increment deviation is (l / L)^(H_smooth - H_rough) = (4 sqrt 2 / 256)^0.5 ~ 0.15
    # times the one across them (equal sigmas and weights): far below one half.
    assert north_east < 0.5 * north_west


@pytest.mark.parametrize("bearing", [30.0, 120.0])
def test_analyze_finds_the_ridge_bearing_a_terrain_was_made_with(run, tmp_path, bearing):
    """generate --ridge-bearing B, then analyze: the ridge direction it prints is B, to within the
    lag vectors' angular tolerance (1 degree) and the search's 0.1-degree refinement."""
    import re

    out = tmp_path / "ridges.tif"
    args = ["generate", "cfbs", "--hx", 0.4, "--hy", 0.8, "--ridge-bearing", bearing, "--size", 513, "--seed", 4]
    assert run([*args, "--pixel-size", 5, "-o", out, "-q"]).exit_code == 0
    result = run(["analyze", out])
    assert result.exit_code == 0, result.stderr
    found = re.search(r"fine search: .*ridge direction azimuth (-?[\d.]+) deg", result.stdout)
    assert found, result.stdout
    off = (90.0 - float(found.group(1)) - bearing + 90.0) % 180.0 - 90.0  # bearing = 90 - azimuth
    assert abs(off) <= 1.1
    assert "indicative only" not in result.stdout


def test_ridge_bearing_and_azimuth_name_the_same_model(run, tmp_path):
    from anisoterrain.models import CFBS

    assert CFBS(0.3, 0.6, ridge_bearing=45.0) == CFBS(0.3, 0.6, azimuth=135.0)
    assert CFBS(0.8, 0.4, ridge_bearing=45.0) == CFBS(0.8, 0.4, azimuth=45.0)
    assert CFBS(0.3, 0.6, ridge_bearing=0.0).azimuth == 0.0  # ridges north-south: rough axis east-west
    with pytest.raises(ValueError, match="anisotropic"):
        CFBS(0.5, 0.5, ridge_bearing=10.0)
    with pytest.raises(ValueError, match="not both"):
        CFBS(0.3, 0.6, azimuth=20.0, ridge_bearing=10.0)
    a, b = tmp_path / "a.npy", tmp_path / "b.npy"
    common = ["--hx", 0.3, "--hy", 0.6, "--size", 65, "--seed", 1, "-q"]
    assert run(["generate", "cfbs", *common, "--ridge-bearing", 45, "-o", a]).exit_code == 0
    assert run(["generate", "cfbs", *common, "--azimuth", 135, "-o", b]).exit_code == 0
    np.testing.assert_array_equal(np.load(a), np.load(b))
    result = run(["generate", "cfbs", *common, "--azimuth", 135, "--ridge-bearing", 45, "-o", tmp_path / "c.npy"])
    assert result.exit_code == 2 and "not both" in result.stderr


def test_fit_reports_the_ridge_both_ways(run, tmp_path):
    out = tmp_path / "ne.tif"
    assert run([*NORTH_EAST_RIDGES, "-o", out, "-q"]).exit_code == 0
    result = run(["fit", out])
    assert result.exit_code == 0, result.stderr
    line = next(s for s in result.stdout.splitlines() if s.startswith("ridges"))
    bearing = float(line.split("bearing ")[1].split()[0])
    assert abs((bearing - 45.0 + 90.0) % 180.0 - 90.0) < 5.0
    assert "clockwise from north" in line and "counter-clockwise from east" in line


def test_directions_round_trip():
    from anisoterrain._shared import directions as d

    for angle in np.linspace(-720.0, 720.0, 97):
        assert d.azimuth_to_bearing(d.bearing_to_azimuth(angle)) == pytest.approx(angle % 360.0, abs=1e-9)
        for side in d.SIDES:
            look = d.look_azimuth_from_heading(angle, side)
            assert d.heading_from_look_azimuth(look, side) == pytest.approx(angle % 360.0, abs=1e-9)
    assert d.bearing_to_azimuth(0.0) == 90.0 and d.bearing_to_azimuth(90.0) == 0.0  # north, east


# --- slopes ---------------------------------------------------------------------------------


def test_generate_reports_slopes_and_warns_when_steep(run, tmp_path):
    out = tmp_path / "steep.tif"
    result = run(["generate", "cfbs", "--hx", 0.3, "--hy", 0.6, "--size", 257, "--relief", 300, "-o", out, "-q"])
    assert result.exit_code == 0
    assert "slopes: median" in result.stderr and "warning: the median slope" in result.stderr
    from anisoterrain.generation.terrain import slope_statistics
    from anisoterrain.io import read_dem

    dem = read_dem(out)
    median, p90 = slope_statistics(dem.values, 2.0)
    assert dem.attrs["slope_median_deg"] == pytest.approx(median, rel=1e-6)
    assert dem.attrs["slope_p90_deg"] == pytest.approx(p90, rel=1e-6)
    gentle = tmp_path / "gentle.tif"
    result = run(
        ["generate", "cfbs", "--hx", 0.3, "--hy", 0.6, "--size", 257, "--median-slope", 15, "-o", gentle, "-q"]
    )
    assert result.exit_code == 0 and "warning" not in result.stderr
    assert slope_statistics(read_dem(gentle).values, 2.0)[0] == pytest.approx(15.0, abs=0.01)


def test_slope_statistics_of_a_cone():
    from anisoterrain.generation.terrain import slope_statistics

    n = 201
    rows, cols = np.mgrid[0:n, 0:n]
    r = np.hypot(rows - 100, cols - 100)
    z = (200.0 - r) * math.tan(math.radians(30.0))  # 30 degrees everywhere (the apex is one node)
    median, p90 = slope_statistics(z, 1.0)
    assert median == pytest.approx(30.0, abs=0.05) and p90 == pytest.approx(30.0, abs=0.05)


def test_analyze_prints_the_files_model_prediction(run, tmp_path):
    out = tmp_path / "ne.tif"
    assert run([*NORTH_EAST_RIDGES, "-o", out, "-q"]).exit_code == 0
    # Exact lattice lines (primitive mode): the one-window default borrows nearby lattice directions
    # at short lags, where the ridge's narrow smooth axis is not resolved (the prediction follows the
    # vectors either way, but along exact lines it shows hy).
    result = run(["analyze", out, "--directions", 8, "--mode", "primitive"])
    assert result.exit_code == 0, result.stderr
    lines = result.stdout.splitlines()
    start = next(i for i, s in enumerate(lines) if s.startswith("the file's model CFBS"))
    rows = {float(s.split()[0]): (float(s.split()[1]), float(s.split()[2])) for s in lines[start + 2 : start + 10]}
    # The model's own numbers: H along the ridge (azimuth 45) near hy, across it (135) near hx.
    assert rows[45.0][1] > 0.7 and rows[135.0][1] < 0.4
    from anisoterrain.models import CFBS

    model = CFBS(0.3, 0.8, ridge_bearing=45.0)
    assert model.local_hurst(45.0, 1e-3) == pytest.approx(0.8) and model.local_hurst(135.0, 1e-3) == pytest.approx(0.3)
    result = run(["analyze", write_cone(tmp_path / "cone.tif") and tmp_path / "cone.tif", "--directions", 4])
    assert "the file's model" not in result.stdout  # no model recorded: no prediction
