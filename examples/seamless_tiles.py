"""Seamless tiles for a game engine: a 2 x 3 grid of 513-point tiles sharing their edges.

Run: python examples/seamless_tiles.py [OUT_DIR]
"""

import sys
from pathlib import Path

import numpy as np

import anisoterrain as at
from anisoterrain.generation.tiles import write_tiles
from anisoterrain.io import read_dem

out = Path(sys.argv[1] if len(sys.argv) > 1 else "example-tiles")
index = write_tiles(at.FBS(0.7, sigma=200.0), out, tile=513, grid=(2, 3), seed=3, fmt="tif", force=True)
left = read_dem(out / "tile_0_0.tif").values
right = read_dem(out / "tile_0_1.tif").values
assert np.array_equal(left[:, -1], right[:, 0])
print(f"{len(index['tiles'])} tiles in {out}, index in {out / 'index.json'}; shared edges are identical")
