"""The NetCDF writer's parallel chunk compression (``io._hdf5_chunks``) against HDF5's own filters.

The reference is the file xarray and h5netcdf write when HDF5 runs the shuffle and deflate filters
itself (``Dataset.to_netcdf``, the writer before this one): with zlib as the deflater the file is
the same byte for byte; with ISA-L (the default when installed) every reader decodes the same
values and sees the same metadata. Readers: netCDF4-python (the NetCDF-C library), xarray with
the netcdf4 and h5netcdf engines, GDAL through rasterio, h5py and numcodecs for the raw chunks.
"""

from __future__ import annotations

import zlib

import numpy as np
import pytest

from anisoterrain.io import _hdf5_chunks, netcdf_zarr, write_dem
from anisoterrain.io._raster import raster_from_input

CRS = "EPSG:32633"
PIXEL = (2.0, 3.0)


def _heights(shape, dtype, seed, holes=False):
    """A random-walk surface (compresses like terrain), with a block of NaN when ``holes``."""
    rng = np.random.Generator(np.random.Philox(seed))
    heights = np.cumsum(rng.standard_normal(shape), axis=1).astype(dtype)
    if holes:
        heights[5:40, shape[1] - 90 : shape[1] - 3] = np.nan
    return heights


def _reference(path, heights, complevel=netcdf_zarr.NETCDF_COMPLEVEL):
    """The file HDF5's own filters write for ``heights`` (xarray + h5netcdf, as before this writer)."""
    raster = raster_from_input(heights, pixel_size=PIXEL, crs=CRS)
    ds = netcdf_zarr._dataset(raster, netcdf_zarr._netcdf_value)
    encoding = {**netcdf_zarr.netcdf_encoding(ds, complevel), **netcdf_zarr._COORD_ENCODING}
    path.write_bytes(ds.to_netcdf(engine="h5netcdf", encoding=encoding))
    return path


def _metadata(path):
    """What ncdump -hs shows: dimensions, and per variable its dims, type, attributes, chunking, filters."""
    import netCDF4

    with netCDF4.Dataset(path) as ds:
        variables = {
            name: (
                var.dimensions,
                str(var.dtype),
                {key: np.asarray(var.getncattr(key)).tolist() for key in var.ncattrs()},
                var.chunking(),
                var.filters(),
            )
            for name, var in ds.variables.items()
        }
        globals_ = {key: ds.getncattr(key) for key in ds.ncattrs()}
        return {name: len(dim) for name, dim in ds.dimensions.items()}, variables, globals_


def _same(a, b):
    """Equal values, NaN where the other is NaN (for attribute dictionaries holding NaN fill values)."""
    return repr(a) == repr(b)


@pytest.fixture
def zlib_only(monkeypatch):
    """The writer without ISA-L: zlib at every level, as HDF5's deflate filter runs it."""
    monkeypatch.setattr(_hdf5_chunks, "deflater", lambda level: zlib.compress)


CASES = [((1100, 1030), np.float32, False), ((1030, 1050), np.float64, False), ((1100, 1030), np.float32, True)]


@pytest.mark.parametrize("threads", ["1", "3"])
@pytest.mark.parametrize(("shape", "dtype", "holes"), CASES)
def test_with_zlib_the_file_is_hdf5s_byte_for_byte(tmp_path, monkeypatch, zlib_only, shape, dtype, holes, threads):
    """Odd sizes (edge chunks padded), float32 and float64, NaN holes, on one thread and on a pool."""
    monkeypatch.setenv("RAYON_NUM_THREADS", threads)
    encoded, encode = [], _hdf5_chunks.encode_chunk
    monkeypatch.setattr(
        _hdf5_chunks, "encode_chunk", lambda block, *args: encoded.append(block.shape) or encode(block, *args)
    )
    heights = _heights(shape, dtype, seed=7, holes=holes)
    ours = write_dem(tmp_path / "ours.nc", heights, pixel_size=PIXEL, crs=CRS)
    assert ours.read_bytes() == _reference(tmp_path / "ref.nc", heights).read_bytes()
    edge = (shape[0] - 1024, shape[1] - 1024)
    assert sorted(encoded) == sorted([(1024, 1024), (1024, edge[1]), (edge[0], 1024), edge])  # every chunk by us


@pytest.mark.slow
@pytest.mark.parametrize("complevel", [0, 9])
def test_other_levels_are_hdf5s_too(tmp_path, complevel):
    """Level 0 (no filter: HDF5 writes it as before) and level 9 (zlib: ISA-L stops at level 3)."""
    heights = _heights((1030, 1100), np.float32, seed=8)
    ours = tmp_path / "ours.nc"
    netcdf_zarr.write_netcdf(ours, raster_from_input(heights, pixel_size=PIXEL, crs=CRS), complevel=complevel)
    assert ours.read_bytes() == _reference(tmp_path / "ref.nc", heights, complevel).read_bytes()


@pytest.mark.slow
@pytest.mark.parametrize(("shape", "dtype", "holes"), CASES)
def test_every_reader_gets_the_values_and_the_metadata(tmp_path, shape, dtype, holes):
    """The default deflater (ISA-L when installed): values bit for bit through netCDF4, both xarray
    engines and GDAL; ncdump's metadata (dims, types, attributes, grid mapping, chunks, filters) as HDF5's file."""
    import netCDF4
    import rasterio
    import xarray as xr

    heights = _heights(shape, dtype, seed=9, holes=holes)
    path = write_dem(tmp_path / "d.nc", heights, pixel_size=PIXEL, crs=CRS)
    assert _same(_metadata(path), _metadata(_reference(tmp_path / "ref.nc", heights)))
    dims, variables, _ = _metadata(path)
    assert dims == {"y": shape[0], "x": shape[1]}
    var_dims, var_type, attrs, chunking, filters = variables["height"]
    assert (var_dims, var_type, chunking) == (("y", "x"), np.dtype(dtype).name, [1024, 1024])
    assert filters["zlib"] and filters["shuffle"] and filters["complevel"] == 1 and not filters["fletcher32"]
    assert attrs["grid_mapping"] == "spatial_ref" and np.isnan(attrs["_FillValue"])
    assert variables["spatial_ref"][2]["crs_wkt"].startswith("PROJCRS")
    with netCDF4.Dataset(path) as ds:
        ds.set_auto_mask(False)
        np.testing.assert_array_equal(ds["height"][:], heights)
    for engine in ("netcdf4", "h5netcdf"):
        with xr.open_dataset(path, engine=engine) as ds:
            assert ds["height"].dtype == dtype
            np.testing.assert_array_equal(ds["height"].values, heights)
    with rasterio.open(f"netcdf:{path}:height") as src:
        assert src.crs.to_epsg() == 32633 and src.res == PIXEL
        np.testing.assert_array_equal(src.read(1)[::-1], heights)  # GDAL: north-up rows


def test_a_chunk_is_hdf5s_shuffle_then_deflate():
    """One encoded chunk against numcodecs' Shuffle (HDF5's byte shuffle) and zlib's inflate."""
    import numcodecs

    block = _heights((700, 900), np.float32, seed=10)
    stored = _hdf5_chunks.encode_chunk(block, (1024, 1024), np.nan, True, 1, _hdf5_chunks.deflater(1))
    full = np.full((1024, 1024), np.nan, np.float32)
    full[:700, :900] = block
    assert zlib.decompress(stored) == numcodecs.Shuffle(elementsize=4).encode(full).tobytes()
    plain = _hdf5_chunks.encode_chunk(full, (1024, 1024), np.nan, False, 1)
    assert zlib.decompress(plain) == full.tobytes()
    across = full.T  # a window whose elements are not side by side (a transposed source)
    stored = _hdf5_chunks.encode_chunk(across, (1024, 1024), np.nan, True, 1)
    assert zlib.decompress(stored) == numcodecs.Shuffle(elementsize=4).encode(np.ascontiguousarray(across)).tobytes()


def test_the_deflater_by_level():
    isal = pytest.importorskip("isal.isal_zlib")
    assert [_hdf5_chunks.deflater(level) for level in (1, 3)] == [isal.compress] * 2
    assert [_hdf5_chunks.deflater(level) for level in (4, 9)] == [zlib.compress] * 2


@pytest.mark.parametrize(("value", "expected"), [("2", 2), ("", None), ("0", None), ("many", None), ("100000", "cap")])
def test_the_pool_follows_rayon_num_threads(monkeypatch, value, expected):
    from anisoterrain._shared.validate import THREADS_PER_CORE, cpu_count

    monkeypatch.setenv("RAYON_NUM_THREADS", value)
    cap = THREADS_PER_CORE * cpu_count()
    assert _hdf5_chunks.compression_threads() == {None: cpu_count(), "cap": cap}.get(expected, expected)
