"""Checked writes without a small disk: a failing low-level write or fsync in ``io._atomic`` (a
write hook, no mount and no LD_PRELOAD), a GeoTIFF that does not read back, the NetCDF layout.

For every format a failure leaves the old file byte for byte, no temporary, and one OSError
"cannot write PATH: CAUSE" naming the final path (``tests/test_reliability_diskfull.py`` does
the same on a real full disk).
"""

from __future__ import annotations

import errno

import numpy as np
import pytest

#: Every DEM format written by write_dem, with the files one write produces.
FORMATS = {
    ".tif": ["d.tif"],
    ".nc": ["d.nc"],
    ".zarr": ["d.zarr"],
    ".npy": ["d.npy", "d.npy.json"],
    ".png": ["d.png", "d.png.json"],
    ".r16": ["d.r16", "d.r16.json"],
    ".hdr": ["d.hdr", "d.dat"],
    ".obj": ["d.obj"],
    ".glb": ["d.glb"],
}


def _heights(n, seed):
    from anisoterrain import FBS, generate

    return generate(FBS(hurst=0.5), (n, n), seed=seed, pixel_size=2.0)


def _snapshot(folder):
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.mark.parametrize("ext", list(FORMATS))
def test_a_failed_fsync_keeps_the_old_file_and_names_the_path(tmp_path, monkeypatch, ext):
    from anisoterrain.io import _atomic, write_dem

    target = tmp_path / f"d{ext}"
    write_dem(target, _heights(17, 1))
    before = _snapshot(tmp_path)

    def failing_fsync(fd):
        raise OSError(errno.EIO, "Input/output error")

    monkeypatch.setattr(_atomic.os, "fsync", failing_fsync)
    with pytest.raises(OSError, match=r"^cannot write .*d\.(\w+): Input/output error") as caught:
        write_dem(target, _heights(33, 2), force=True)
    assert str(tmp_path / "d") in str(caught.value)
    assert _snapshot(tmp_path) == before  # old bytes, and no temporary (hidden files included)
    assert _atomic.live_temporaries() == []


def test_a_short_write_of_a_netcdf_is_refused(tmp_path, monkeypatch):
    """The NetCDF is written by one checked loop of os.write: a write that stores nothing (a full
    disk) ends it with ENOSPC, not with a truncated file renamed into place."""
    from anisoterrain.io import _atomic, write_dem

    target = tmp_path / "d.nc"
    write_dem(target, _heights(17, 1))
    before = _snapshot(tmp_path)
    real_write = _atomic.os.write
    calls = []

    def short_write(fd, data):
        calls.append(len(data))
        return real_write(fd, data[:100]) if len(calls) == 1 else 0

    monkeypatch.setattr(_atomic.os, "write", short_write)
    with pytest.raises(OSError, match=r"cannot write .*d\.nc: No space left on device"):
        write_dem(target, _heights(65, 2), force=True)
    assert len(calls) == 2 and _snapshot(tmp_path) == before


def test_a_geotiff_that_does_not_read_back_is_not_renamed(tmp_path, monkeypatch):
    """GDAL reports a write failure at close only as a printed message; the file is reopened and
    read block by block before the rename. Here the flushed file is cut short, as a full disk does."""
    from anisoterrain.io import _atomic, write_dem

    target = tmp_path / "d.tif"
    write_dem(target, _heights(17, 1))
    before = _snapshot(tmp_path)
    real_verify = _atomic.verify_output

    def cut_then_verify(path, shown=None):
        with open(path, "r+b") as handle:
            handle.truncate(path.stat().st_size // 2)
        real_verify(path, shown)

    monkeypatch.setattr(_atomic, "verify_output", cut_then_verify)
    with pytest.raises(OSError, match=r"cannot write .*d\.tif: it does not read back"):
        write_dem(target, _heights(300, 2), force=True)
    assert _snapshot(tmp_path) == before


def test_netcdf_default_compression_is_zlib_1_with_shuffle_in_1024_chunks(tmp_path):
    """Issue's NetCDF layout: standard NetCDF-4 filters, read by netCDF4, xarray and GDAL."""
    import netCDF4
    import rasterio
    import xarray as xr

    from anisoterrain.io import write_dem

    heights = _heights(1200, 3)
    write_dem(tmp_path / "d.nc", heights)
    with netCDF4.Dataset(tmp_path / "d.nc") as ds:
        var = ds["height"]
        filters = var.filters()
        assert filters["zlib"] and filters["shuffle"] and filters["complevel"] == 1
        assert var.chunking() == [1024, 1024]
    with xr.open_dataset(tmp_path / "d.nc") as ds:
        np.testing.assert_array_equal(ds["height"].values, heights.values)
    with rasterio.open(f"netcdf:{tmp_path / 'd.nc'}:height") as src:
        assert src.shape == heights.shape
        np.testing.assert_array_equal(src.read(1)[::-1], heights.values)  # GDAL: north-up rows
