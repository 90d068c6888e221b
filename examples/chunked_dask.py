"""A terrain bigger than you want in memory: generate it lazily on Dask and stream it to Zarr.

Every chunk is a window of the same world, so the result is bit-identical to an in-memory
generation. Run: python examples/chunked_dask.py [SIZE]
"""

import sys
import tempfile
from pathlib import Path

import numpy as np

import anisoterrain as at
from anisoterrain.generation.chunked import write_chunked
from anisoterrain.io import read_dem

size = int(sys.argv[1]) if len(sys.argv) > 1 else 4097
model = at.CFBS(0.4, 0.8, azimuth=30)

lazy = at.generate_dask(model, size, chunks=1024, seed=7)
print(lazy.data)  # a Dask array: nothing computed yet

with tempfile.TemporaryDirectory() as tmp:
    store = Path(tmp) / "terrain.zarr"
    write_chunked(model, (size, size), store, chunks=1024, seed=7, scheduler="threads")
    on_disk = read_dem(store)
    corner = at.generate(model, size, seed=7, window=(0, 0, 256, 256))
    assert np.array_equal(on_disk[:256, :256].values, corner.values)
    print(f"{store.name}: {size} x {size}, its corner equals the in-memory window bit for bit")
