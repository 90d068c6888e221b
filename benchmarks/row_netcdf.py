"""Writing an 8193^2 float32 DEM to NetCDF against generating it. Goal: at most 3x.

The writer compresses its chunks on a pool of ``RAYON_NUM_THREADS`` threads (set by the harness
with the core's), so both sides run at the row's thread count. ``deflate s`` in the extras is the
floor: shuffling and deflating the same chunks on that pool, without HDF5 or the disk.
"""

from __future__ import annotations

import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from _rows import interleaved, row, seconds, threads

import anisoterrain as at
from anisoterrain.io import write_dem
from anisoterrain.io._hdf5_chunks import compression_threads, deflater, encode_chunk
from anisoterrain.io.netcdf_zarr import NETCDF_CHUNK, NETCDF_COMPLEVEL


def deflate_only(heights):
    """Shuffle + deflate of every chunk of ``heights`` on the writer's pool (the results dropped)."""
    chunk, compress = (NETCDF_CHUNK, NETCDF_CHUNK), deflater(NETCDF_COMPLEVEL)
    starts = [
        (r, c) for r in range(0, heights.shape[0], NETCDF_CHUNK) for c in range(0, heights.shape[1], NETCDF_CHUNK)
    ]

    def encode(start):
        block = heights[start[0] : start[0] + NETCDF_CHUNK, start[1] : start[1] + NETCDF_CHUNK]
        return len(encode_chunk(block, chunk, float("nan"), True, NETCDF_COMPLEVEL, compress))

    with ThreadPoolExecutor(compression_threads()) as pool:
        return sum(pool.map(encode, starts))


def run(quick: bool) -> dict:
    n = 4097 if quick else 8193
    model = at.FBS(0.7)
    dem = at.generate(model, n, seed=1)
    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder) / "dem.nc"
        times = interleaved(
            {
                "ours": lambda: write_dem(out, dem, force=True),
                "baseline": lambda: at.generate(model, n, seed=1, threads=threads()),
            },
            2 if quick else 3,
        )
        size = out.stat().st_size
    floor = sorted(seconds(lambda: deflate_only(dem.values)) for _ in range(3))[1]
    return row(
        f"NetCDF write {n}^2 float32",
        "generating the same DEM",
        3.0,
        times,
        extra={
            "file MB": size / 1e6,
            "MB/s": [dem.values.nbytes / 1e6 / s for s in times["ours"]],
            "deflate s": floor,
        },
    )
