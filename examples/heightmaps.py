"""The README's picture: isotropic and anisotropic terrains side by side, hillshaded.

Top: FBS by the triangle-net MPD with H = 0.35 and 0.7 (the paper's DEM1, DEM2). Bottom:
CFBS with (Hx, Hy) = (0.3, 0.6) (DEM3) and (0.4, 0.8) turned to azimuth 30 degrees. Each has the README
main example's scale, 20 m pixels and 400 m of relief (real hill slopes), drawn in true proportions.
Run: python examples/heightmaps.py [OUT.png] [SIZE]
"""

import sys

from matplotlib.figure import Figure

import anisoterrain as at
from anisoterrain.viz import plot

out = sys.argv[1] if len(sys.argv) > 1 else "docs/images/heightmaps.png"
size = int(sys.argv[2]) if len(sys.argv) > 2 else 513

terrains = [
    ("FBS H = 0.35 (DEM1)", at.FBS(0.35)),
    ("FBS H = 0.7 (DEM2)", at.FBS(0.7)),
    ("CFBS Hx = 0.3, Hy = 0.6 (DEM3)", at.CFBS(0.3, 0.6, rho=0.8)),
    ("CFBS Hx = 0.4, Hy = 0.8, azimuth 30°", at.CFBS(0.4, 0.8, azimuth=30)),
]
fig = Figure(figsize=(10, 8.6), layout="constrained")
for ax, (title, model) in zip(fig.subplots(2, 2).ravel(), terrains):
    dem = at.generate(model, size, seed=2009, pixel_size=20.0, relief=400.0)
    plot.heightmap(dem, ax=ax, title=title, vert_exag=1.0)
fig.savefig(out, dpi=72)
print(f"wrote {out}")
