"""Quickstart: generate an isotropic and an anisotropic terrain, write them, read one back.

Run: python examples/quickstart.py [OUT_DIR]
"""

import sys
from pathlib import Path

import numpy as np

import anisoterrain as at
from anisoterrain.io import read_dem, write_dem

out = Path(sys.argv[1] if len(sys.argv) > 1 else "example-output")
out.mkdir(exist_ok=True)

# The paper's DEM1: an FBS with H = 0.35 by the triangle-net MPD, 1025 x 1025 at 2 m.
dem1 = at.generate(at.FBS(0.35), 1025, seed=1)
# The paper's DEM3: a CFBS, rough along x (Hx = 0.3), smooth along y (Hy = 0.6), as the README's main
# example: 20 m pixels and 400 m of relief, the slopes of real hills (400 m over 2 km at 2 m would be cliffs).
dem3 = at.generate(at.CFBS(0.3, 0.6, rho=0.8), 1025, seed=1, pixel_size=20.0, relief=400.0)

write_dem(out / "dem1.tif", dem1, force=True)
write_dem(out / "dem3.tif", dem3, force=True, crs="EPSG:32650")
back = read_dem(out / "dem3.tif")
assert np.array_equal(back.values, dem3.values)

# The attributes are enough to regenerate the terrain exactly, here only a window of it.
window = at.regenerate(back.attrs, window=(100, 200, 64, 64))
assert np.array_equal(window.values, dem3.values[100:164, 200:264])
print(
    f"wrote {out / 'dem1.tif'} and {out / 'dem3.tif'}; heights span {float(dem3.min()):.1f}..{float(dem3.max()):.1f} m"
)
