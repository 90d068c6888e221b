"""One reading of every DEM input: the same terrain as a DataArray, a north-up GeoTIFF and a
.npy with its sidecar gives the same spacing and orientation to the estimator, the SAR
simulation, the heightmap and the writers."""

from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr

from anisoterrain._shared import _core
from anisoterrain._shared.geodesy import meters_per_degree
from anisoterrain.analysis import directional_hurst
from anisoterrain.grid import as_grid
from anisoterrain.io import crs_is_geographic, read_dem, write_dem
from anisoterrain.viz import plot

DX, DY = 2.0, 3.0  # non-square pixels: a swapped pair shows
ROWS, COLS = 64, 48
X0, Y_TOP = 500100.0, 4000000.0


def heights():
    """A rough surface with a north-south trend, rows north to south (as a GeoTIFF stores them)."""
    normals = _core.normals(21, 5, (0, 0, ROWS, COLS), 1)[..., 0]
    rough = np.cumsum(np.cumsum(normals, 0), 1) * 0.05 + normals
    return rough - 0.5 * np.arange(ROWS)[:, None]  # falls toward the south


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    """The same terrain three ways: {name: input}, and the north-up heights."""
    import rasterio
    from rasterio.transform import Affine

    north_up = heights()
    folder = tmp_path_factory.mktemp("grid")
    dataarray = xr.DataArray(
        north_up,
        dims=("y", "x"),
        coords={"y": Y_TOP - DY * np.arange(ROWS), "x": X0 + DX * np.arange(COLS)},
        attrs={"crs": "EPSG:32633"},
    )
    tif = folder / "north_up.tif"
    with rasterio.open(
        tif,
        "w",
        driver="GTiff",
        width=COLS,
        height=ROWS,
        count=1,
        dtype="float64",
        crs="EPSG:32633",
        transform=Affine(DX, 0.0, X0 - DX / 2, 0.0, -DY, Y_TOP + DY / 2),
    ) as dst:
        dst.write(north_up, 1)
    npy = write_dem(folder / "terrain.npy", dataarray)
    return {"dataarray": dataarray, "geotiff": tif, "npy": npy}, north_up


def test_as_grid_reads_the_same_geometry_from_every_input(inputs):
    sources, north_up = inputs
    for name, source in sources.items():
        grid = as_grid(source)
        assert grid.pixel_size == (DX, DY), name
        assert grid.units == "m" and not grid.geographic and grid.crs == "EPSG:32633", name
        flat = grid.y_increasing()
        np.testing.assert_array_equal(flat.heights, north_up[::-1], err_msg=name)
        np.testing.assert_allclose(flat.y, Y_TOP - DY * np.arange(ROWS)[::-1], rtol=0, atol=1e-6, err_msg=name)
        np.testing.assert_allclose(flat.x, X0 + DX * np.arange(COLS), rtol=0, atol=1e-6, err_msg=name)
    # The readers return y increasing with the row; the DataArray is stored north-up.
    assert as_grid(sources["dataarray"]).north_up and not as_grid(sources["geotiff"]).north_up


def test_directional_hurst_agrees_on_spacing_and_orientation(inputs):
    sources, _ = inputs
    results = {
        name: directional_hurst(source, directions=[0.0, 45.0, 90.0, 135.0], mode="primitive")
        for name, source in sources.items()
    }
    reference = results["dataarray"]
    # Lags along x step by dx = 2 m, along y by dy = 3 m.
    np.testing.assert_allclose(np.diff(reference.lags[0])[:1], [DX])
    assert reference.lags[2][0] == DY
    for name, r in results.items():
        assert r.pixel_size == (DX, DY) and r.units == "m", name
        np.testing.assert_allclose(r.hurst, reference.hurst, rtol=0, atol=1e-12, err_msg=name)
        np.testing.assert_allclose(r.C, reference.C, rtol=1e-12, err_msg=name)
        for a, b in zip(r.world_lag_vectors(), reference.world_lag_vectors()):
            np.testing.assert_allclose(a, b, err_msg=name)
    # North (90 degrees) is the direction of the trend: the world lag vectors point to +y.
    assert np.all(reference.world_lag_vectors()[2][:, 1] > 0)


def test_sar_simulate_agrees_on_spacing_and_orientation(inputs):
    from anisoterrain import sar

    sources, north_up = inputs
    images = {name: sar.simulate(source, incidence=40.0, altitude=5000.0) for name, source in sources.items()}
    reference = images["dataarray"]
    assert reference.attrs["pixel_size_m"] == [DX, DY]
    # The SAR works with y increasing (row 0 on the sensor's side): the north-up rows come flipped.
    np.testing.assert_allclose(reference.y.values, Y_TOP - DY * np.arange(ROWS)[::-1], atol=1e-6)
    for name, image in images.items():
        assert image.attrs["pixel_size_m"] == [DX, DY], name
        np.testing.assert_allclose(image.y.values, reference.y.values, atol=1e-6, err_msg=name)
        np.testing.assert_allclose(image.x.values, reference.x.values, atol=1e-6, err_msg=name)
        np.testing.assert_allclose(image.intensity.values, reference.intensity.values, rtol=1e-12, err_msg=name)
    # A pair is (dx, dy) for a bare array too: the y-increasing heights with (2, 3) give the same image.
    bare = sar.simulate(north_up[::-1], (DX, DY), incidence=40.0, altitude=5000.0)
    np.testing.assert_allclose(bare.intensity.values, reference.intensity.values, rtol=1e-12)
    swapped = sar.simulate(north_up[::-1], (DY, DX), incidence=40.0, altitude=5000.0)
    assert not np.allclose(swapped.intensity.values, reference.intensity.values, equal_nan=True)


def test_heightmap_agrees_on_extent_and_orientation(inputs):
    sources, north_up = inputs
    expected_extent = (X0 - DX / 2, X0 + (COLS - 0.5) * DX, Y_TOP - (ROWS - 0.5) * DY, Y_TOP + DY / 2)
    pictures = {}
    for name, source in sources.items():
        extent, shown = plot._extent(as_grid(source))
        np.testing.assert_allclose(extent, expected_extent, atol=1e-6, err_msg=name)
        np.testing.assert_array_equal(shown, north_up, err_msg=name)  # north row on top
        image = plot.heightmap(source, cmap="gray").axes[0].get_images()[0]
        np.testing.assert_allclose(image.get_extent(), expected_extent, atol=1e-6, err_msg=name)
        pictures[name] = np.asarray(image.get_array())
    for name, picture in pictures.items():
        np.testing.assert_allclose(picture, pictures["dataarray"], atol=1e-12, err_msg=name)


def test_write_dem_agrees_on_spacing_and_orientation(inputs, tmp_path):
    sources, north_up = inputs
    for name in ("dataarray", "geotiff", "npy"):
        source = sources[name]
        dem = source if isinstance(source, xr.DataArray) else read_dem(source)
        back = read_dem(write_dem(tmp_path / f"{name}.tif", dem))
        assert (back.attrs["pixel_size"], back.attrs["pixel_size_y"]) == (DX, DY), name
        np.testing.assert_array_equal(back.values, north_up[::-1].astype(np.float32), err_msg=name)  # float32 GeoTIFF
        grid = as_grid(back)
        assert grid.pixel_size == (DX, DY) and not grid.north_up, name
    # A bare array with the pair (dx, dy), rows in the order of increasing y.
    back = read_dem(write_dem(tmp_path / "bare.npy", north_up[::-1], pixel_size=(DX, DY)))
    assert as_grid(back).pixel_size == (DX, DY)
    np.testing.assert_allclose(back.y.values, DY * np.arange(ROWS))


def test_one_tolerance_for_regular_coordinates(tmp_path):
    """Coordinates off by 1e-8 of a step are regular for every entry point; off by 1e-4, for none."""
    f = heights()
    x = X0 + DX * np.arange(COLS)
    for jitter, regular in ((1e-8, True), (1e-4, False)):
        y = DY * np.arange(ROWS) + DY * jitter * (np.arange(ROWS) % 2)
        dem = xr.DataArray(f, dims=("y", "x"), coords={"y": y, "x": x})
        if regular:
            assert as_grid(dem).pixel_size == pytest.approx((DX, DY), rel=1e-7)
            write_dem(tmp_path / "ok.npy", dem)
            continue
        with pytest.raises(ValueError, match="evenly spaced"):
            as_grid(dem)
        with pytest.raises(ValueError, match="evenly spaced"):
            write_dem(tmp_path / "bad.npy", dem)


def test_pixel_size_replaces_the_spacing_and_keeps_the_directions(inputs):
    sources, _ = inputs
    grid = as_grid(sources["dataarray"], pixel_size=(4.0, 5.0))
    assert grid.pixel_size == (4.0, 5.0) and grid.north_up
    assert grid.step == (4.0, -5.0)
    np.testing.assert_allclose(grid.y, Y_TOP - 5.0 * np.arange(ROWS))
    bare = as_grid(np.zeros((3, 4)))
    assert bare.units == "pixel" and bare.pixel_size == (1.0, 1.0)
    with pytest.raises(ValueError, match="pixel_size must be"):
        as_grid(np.zeros((3, 4)), pixel_size=(1.0, -2.0))


def test_geographic_rule():
    """The one answer: rasterio's CRS API; an unparsable CRS is not geographic."""
    assert crs_is_geographic("EPSG:4326") and not crs_is_geographic("EPSG:32633")
    assert not crs_is_geographic("not a CRS") and not crs_is_geographic(None)
    step = 1 / 3600
    lat = 60.0 + step * (np.arange(ROWS) - (ROWS - 1) / 2)  # centred at 60 N
    dem = xr.DataArray(
        heights(), dims=("y", "x"), coords={"y": lat, "x": 10.0 + step * np.arange(COLS)}, attrs={"crs": "EPSG:4326"}
    )
    grid = as_grid(dem)
    east, north = meters_per_degree((lat[0] + lat[-1]) / 2)
    assert grid.geographic and grid.pixel_size == pytest.approx((east * step, north * step), rel=1e-9)
    # Published WGS84 lengths at 60 N: 55 800 m per degree of longitude, 111 412 m of latitude.
    assert grid.pixel_size == pytest.approx((55800.0 * step, 111412.0 * step), rel=1e-3)
    from anisoterrain import sar

    with pytest.raises(ValueError, match="geographic"):
        sar.simulate(dem)


def test_as_grid_errors(tmp_path):
    with pytest.raises(ValueError, match="2-D"):
        as_grid(np.zeros(5))
    with pytest.raises(ValueError, match="no finite heights"):
        as_grid(np.full((3, 3), np.nan))
    with pytest.raises(ValueError, match="dem must hold numbers"):
        as_grid(np.array([["a", "b"], ["c", "d"]]))
    with pytest.raises(FileNotFoundError):
        as_grid(tmp_path / "missing.tif")
    bad = tmp_path / "bad.tif"
    bad.write_bytes(b"not a tiff")
    with pytest.raises(ValueError, match="cannot read the DEM"):
        as_grid(bad)
    ds = xr.Dataset({"height": (("y", "x"), np.ones((3, 3)))})
    assert as_grid(ds, band="height").units == "pixel"
    with pytest.raises(ValueError, match="band must"):
        as_grid(ds)
    with pytest.raises(ValueError, match="band must be None"):
        as_grid(np.ones((3, 3)), band="height")
    assert math.isclose(as_grid(np.ma.masked_invalid([[1.0, np.nan], [2.0, 3.0]])).missing.sum(), 1)
