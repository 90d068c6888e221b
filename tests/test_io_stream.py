"""Streaming writers (GeoTIFF, Zarr): windows in any order equal the in-memory write."""

from __future__ import annotations

import itertools

import dask.array as da
import numpy as np
import pytest
import rasterio
import xarray as xr

import anisoterrain as at
from anisoterrain.io import open_raster_writer, read_dem, write_dem


def _windows(shape, sizes, seed):
    """Irregular windows that tile ``shape`` (sizes not aligned to any tile), in a shuffled order."""
    rows = np.cumsum([0, *sizes[0]])
    cols = np.cumsum([0, *sizes[1]])
    assert (rows[-1], cols[-1]) == shape
    windows = [(r0, c0, r1 - r0, c1 - c0) for r0, r1 in itertools.pairwise(rows) for c0, c1 in itertools.pairwise(cols)]
    order = np.random.default_rng(seed).permutation(len(windows))
    return [windows[i] for i in order]


@pytest.mark.parametrize("ext", [".tif", ".zarr"])
def test_out_of_order_windows_equal_the_whole(tmp_path, ext):
    dem = at.generate(at.CFBS(0.4, 0.8), (300, 257), seed=4)
    windows = _windows(dem.shape, ([100, 37, 163], [256, 1]), seed=1)
    with open_raster_writer(
        tmp_path / f"s{ext}", dem.shape, pixel_size=2.0, attrs=dem.attrs, crs="EPSG:32633", chunks=(128, 128)
    ) as writer:
        assert not (tmp_path / f"s{ext}").exists()  # only at close
        for r0, c0, rows, cols in windows:
            writer.write_window(r0, c0, dem.values[r0 : r0 + rows, c0 : c0 + cols])
    streamed = read_dem(tmp_path / f"s{ext}")
    whole = read_dem(write_dem(tmp_path / f"w{ext}", dem, crs="EPSG:32633"))
    np.testing.assert_array_equal(streamed.values, dem.values)
    np.testing.assert_array_equal(streamed.values, whole.values)
    np.testing.assert_array_equal(streamed.y, whole.y)
    assert streamed.attrs == whole.attrs


def test_big_streamed_geotiff(tmp_path):
    """One 2049^2 terrain in 4 x 4 chunks of 513 (not multiples of the 256 tiles), in reverse."""
    dem = at.generate(at.FBS(0.7), 2049, seed=8)
    chunk = [513, 512, 512, 512]
    windows = _windows(dem.shape, (chunk, chunk), seed=0)[::-1]
    with open_raster_writer(tmp_path / "big.tif", dem.shape, pixel_size=2.0, attrs=dem.attrs) as writer:
        for r0, c0, rows, cols in windows:
            writer.write_window(r0, c0, dem.values[r0 : r0 + rows, c0 : c0 + cols])
    with rasterio.open(tmp_path / "big.tif") as src:
        assert src.overviews(1) == [2, 4, 8, 16]
        np.testing.assert_array_equal(src.read(1)[::-1], dem.values)


def test_zarr_stream_reads_with_open_zarr_and_nan_where_unwritten(tmp_path):
    with open_raster_writer(tmp_path / "part.zarr", (40, 50), pixel_size=5.0, chunks=(16, 16), attrs={"seed": 3}) as w:
        w.write_window(10, 20, np.ones((8, 9), np.float32))
    opened = xr.open_zarr(tmp_path / "part.zarr")["height"]
    assert opened.data.chunksize == (16, 16)
    values = opened.values
    assert np.all(values[10:18, 20:29] == 1) and np.isnan(values).sum() == 40 * 50 - 72
    np.testing.assert_array_equal(opened["x"], 5.0 * np.arange(50))
    assert read_dem(tmp_path / "part.zarr").attrs == {"seed": 3, "pixel_size": 5.0}


@pytest.mark.parametrize("ext", [".tif", ".zarr"])
def test_dask_backed_dem_is_written_chunk_by_chunk(tmp_path, ext):
    dem = at.generate(at.FBS(0.5), (130, 97), seed=6)
    lazy = dem.copy(data=da.from_array(dem.values, chunks=(50, 40)))
    back = read_dem(write_dem(tmp_path / f"lazy{ext}", lazy))
    np.testing.assert_array_equal(back.values, dem.values)
    if ext == ".zarr":
        assert back.data.chunksize == (50, 40)  # the Dask chunks become the Zarr chunks


@pytest.mark.parametrize("ext", [".tif", ".zarr"])
def test_exception_inside_the_block_leaves_nothing(tmp_path, ext):
    with pytest.raises(KeyError, match="boom"):
        with open_raster_writer(tmp_path / f"x{ext}", (64, 64), pixel_size=1.0) as w:
            w.write_window(0, 0, np.zeros((32, 32)))
            raise KeyError("boom")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("ext", [".tif", ".zarr"])
def test_window_errors(tmp_path, ext):
    with open_raster_writer(tmp_path / f"x{ext}", (10, 12), pixel_size=1.0) as w:
        with pytest.raises(
            ValueError, match=r"window rows 8\.\.11, cols 0\.\.2 lies outside the raster of shape \(10, 12\)"
        ):
            w.write_window(8, 0, np.zeros((3, 2)))
        with pytest.raises(ValueError, match="array must be 2D"):
            w.write_window(0, 0, np.zeros(3))
        w[2:4, 3:5] = np.full((2, 2), 7.0)  # slice assignment, as dask.array.store does
    assert (read_dem(tmp_path / f"x{ext}").values[2:4, 3:5] == 7).all()
    w.close()  # closing twice is harmless
    with pytest.raises(ValueError, match="closed"):
        w.write_window(0, 0, np.zeros((1, 1)))


def test_streaming_is_refused_for_other_formats_and_bad_arguments(tmp_path):
    with pytest.raises(ValueError, match=r"no streaming writer; streaming formats: \.tif, \.tiff, \.zarr"):
        open_raster_writer(tmp_path / "x.png", (4, 4), pixel_size=1.0)
    with pytest.raises(ValueError, match=r"shape must have rows >= 1 and cols >= 1, got \(0, 4\)"):
        open_raster_writer(tmp_path / "x.tif", (0, 4), pixel_size=1.0)
    with pytest.raises(ValueError, match=r"pixel_size must be a finite number in \[1e-09, 1e\+09\]"):
        open_raster_writer(tmp_path / "x.tif", (4, 4), pixel_size=float("nan"))
    with pytest.raises(ValueError, match="option 'decimate' does not apply to GeoTIFF"):
        open_raster_writer(tmp_path / "x.tif", (4, 4), pixel_size=1.0, decimate=2)
    assert list(tmp_path.iterdir()) == []


def test_streamed_cog(tmp_path):
    heights = np.add.outer(np.arange(700.0), np.arange(300.0)).astype(np.float32)
    with open_raster_writer(tmp_path / "c.tif", heights.shape, pixel_size=1.0, cog=True) as w:
        w.write_window(350, 0, heights[350:])
        w.write_window(0, 0, heights[:350])
    with rasterio.open(tmp_path / "c.tif") as src:
        assert src.tags(ns="IMAGE_STRUCTURE")["LAYOUT"] == "COG" and src.overviews(1) == [2, 4]
    np.testing.assert_array_equal(read_dem(tmp_path / "c.tif").values, heights)
    assert [p.name for p in tmp_path.iterdir()] == ["c.tif"]
