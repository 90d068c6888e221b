"""GeoTIFF specifics: georeferencing, north-up orientation, tags, nodata, BigTIFF, overviews, COG."""

from __future__ import annotations

import json

import numpy as np
import pytest
import rasterio
from rasterio.transform import Affine

import anisoterrain as at
from anisoterrain.io import read_dem, write_dem


def _slope(shape=(50, 60), dx=2.0, gx=-0.5, gy=3.0):
    """Heights gx * x + gy * y on a grid with y increasing with the row (dz/dy = gy)."""
    y = np.arange(shape[0])[:, None] * dx
    x = np.arange(shape[1])[None, :] * dx
    return (gx * x + gy * y).astype(np.float32)


def test_north_up_transform_crs_and_layout(tmp_path):
    heights = _slope()
    path = write_dem(tmp_path / "slope.tif", heights, pixel_size=2.0, crs="EPSG:32633", origin=(500000.0, 4e6))
    with rasterio.open(path) as src:
        assert src.crs.to_epsg() == 32633
        # pixel centred on the nodes: the north-west pixel's outer corner is half a pixel out
        assert tuple(src.transform)[:6] == (2.0, 0.0, 500000.0 - 1.0, 0.0, -2.0, 4e6 + 49 * 2.0 + 1.0)
        assert src.dtypes == ("float32",) and np.isnan(src.nodata)
        assert src.block_shapes == [(256, 256)] and src.profile["tiled"]
        assert src.compression.name == "deflate"
        assert src.tags(ns="IMAGE_STRUCTURE").get("PREDICTOR") == "3"
        raw = src.read(1)
        # world coordinates from the file alone: the slope rises to the north (dz/dy = +3)
        (_, y_top), (_, y_bottom) = src.xy(0, 10), src.xy(49, 10)
        assert y_top > y_bottom
        dz_dy = (raw[0, 10] - raw[49, 10]) / (y_top - y_bottom)
        dz_dx = (raw[5, 59] - raw[5, 0]) / (src.xy(5, 59)[0] - src.xy(5, 0)[0])
        assert dz_dy == pytest.approx(3.0, rel=1e-6) and dz_dx == pytest.approx(-0.5, rel=1e-6)
        # sampling at a node's world coordinates gives that node's height
        samples = list(src.sample([(500000.0 + 2.0 * 7, 4e6 + 2.0 * 13)]))
        assert samples[0][0] == heights[13, 7]


def test_tags_hold_the_attributes(tmp_path):
    dem = at.generate(at.FBS(0.35), (40, 30), seed=9)
    path = write_dem(tmp_path / "dem.tif", dem)
    with rasterio.open(path) as src:
        tags = src.tags()
        assert tags["model"] == "FBS" and tags["seed"] == "9" and tags["shape"] == "[40, 30]"
        assert json.loads(tags["ANISOTERRAIN_ATTRS"]) == dem.attrs
        assert src.descriptions == ("height",) and src.units == ("m",)
    assert read_dem(path).attrs == {**dem.attrs, "pixel_size": 2.0}


def test_float64_on_request(tmp_path):
    heights = np.linspace(0, 1, 20, dtype=np.float64).reshape(4, 5) / 3
    back = read_dem(write_dem(tmp_path / "d.tif", heights, pixel_size=1.0, dtype="float64"))
    assert back.dtype == np.float64
    np.testing.assert_array_equal(back.values, heights)
    default = read_dem(write_dem(tmp_path / "f.tif", heights, pixel_size=1.0))
    assert default.dtype == np.float32  # float32 by default, as promised


def test_foreign_integer_geotiff_with_nodata(tmp_path):
    data = np.array([[1, 2, -9999], [4, 5, 6]], dtype=np.int16)  # row 0 is north
    with rasterio.open(
        tmp_path / "srtm.tif",
        "w",
        driver="GTiff",
        width=3,
        height=2,
        count=1,
        dtype="int16",
        nodata=-9999,
        crs="EPSG:4326",
        transform=Affine(0.5, 0.0, 7.0, 0.0, -0.5, 46.0),
    ) as dst:
        dst.write(data, 1)
    back = read_dem(tmp_path / "srtm.tif")
    assert back.dtype == np.float64 and back.attrs["crs"] == "EPSG:4326"
    np.testing.assert_array_equal(back.values, [[4, 5, 6], [1, 2, np.nan]])
    np.testing.assert_allclose(back.x, [7.25, 7.75, 8.25])
    np.testing.assert_allclose(back.y, [45.25, 45.75])


def test_rotated_geotiff_is_refused(tmp_path):
    with rasterio.open(
        tmp_path / "rot.tif",
        "w",
        driver="GTiff",
        width=2,
        height=2,
        count=1,
        dtype="float32",
        transform=Affine(1.0, 0.2, 0.0, 0.1, -1.0, 2.0),
    ) as dst:
        dst.write(np.zeros((2, 2), np.float32), 1)
    with pytest.raises(ValueError, match="rotated or sheared"):
        read_dem(tmp_path / "rot.tif")


def test_bigtiff_automatic_and_on_request(tmp_path):
    from anisoterrain.io import open_raster_writer

    small = write_dem(tmp_path / "small.tif", np.zeros((8, 8), np.float32), pixel_size=1.0)
    assert small.read_bytes()[:4] == b"II*\x00"  # classic TIFF
    forced = write_dem(tmp_path / "forced.tif", np.zeros((8, 8), np.float32), pixel_size=1.0, bigtiff=True)
    assert forced.read_bytes()[:4] == b"II+\x00"  # BigTIFF (version 43)
    # 30000^2 float32 is 3.6 GB uncompressed: BigTIFF without asking; nothing written, so the
    # compressed file stays small and this takes a fraction of a second
    with open_raster_writer(tmp_path / "huge.tif", (30000, 30000), pixel_size=2.0, overviews=None):
        pass
    assert (tmp_path / "huge.tif").read_bytes()[:4] == b"II+\x00"
    with rasterio.open(tmp_path / "huge.tif") as src:
        assert (src.height, src.width) == (30000, 30000)
    with pytest.raises(ValueError, match="bigtiff must be 'auto', True or False"):
        write_dem(tmp_path / "x.tif", np.zeros((2, 2)), pixel_size=1.0, bigtiff="sometimes")


def test_overviews_auto_explicit_and_none(tmp_path):
    heights = _slope((600, 520))
    auto = write_dem(tmp_path / "auto.tif", heights, pixel_size=2.0)
    explicit = write_dem(tmp_path / "explicit.tif", heights, pixel_size=2.0, overviews=[2, 8])
    none = write_dem(tmp_path / "none.tif", heights, pixel_size=2.0, overviews=None)
    with rasterio.open(auto) as src:
        assert src.overviews(1) == [2, 4]  # halve while the level is larger than a 256 tile
        # an average of a plane is the plane at the block centres
        half = src.read(1, out_shape=(300, 260))
        np.testing.assert_allclose(half[::-1], heights.reshape(300, 2, 260, 2).mean(axis=(1, 3)), rtol=1e-6)
    with rasterio.open(explicit) as src:
        assert src.overviews(1) == [2, 8]
    with rasterio.open(none) as src:
        assert src.overviews(1) == []
    with pytest.raises(ValueError, match="overviews must be 'auto', None or a list of integers >= 2"):
        write_dem(tmp_path / "bad.tif", heights, pixel_size=2.0, overviews=[1])


def test_cog_is_a_valid_cloud_optimized_geotiff(tmp_path):
    dem = at.generate(at.FBS(0.7), (600, 500), seed=2)
    path = write_dem(tmp_path / "dem.tif", dem, cog=True, crs="EPSG:32633")
    with rasterio.open(path) as src:
        assert src.tags(ns="IMAGE_STRUCTURE")["LAYOUT"] == "COG"
        assert src.driver == "GTiff" and src.profile["tiled"] and src.block_shapes == [(256, 256)]
        assert src.overviews(1) == [2, 4]
        assert src.compression.name == "deflate" and src.crs.to_epsg() == 32633
        assert json.loads(src.tags()["ANISOTERRAIN_ATTRS"]) == dem.attrs
    np.testing.assert_array_equal(read_dem(path).values, dem.values)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["dem.tif"]  # no staging file left
