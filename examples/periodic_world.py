"""A wrap-around game world: a periodic CFBS repeated 2 x 2, beside a terrain that does not wrap.

Left: ``method="periodic"`` (``generate ... --periodic``), one period repeated twice in each
direction: no seam. Right: the same model by midpoint displacement, repeated the same way: the
seams show. Also writes the periodic terrain as a textured glTF mesh (hillshade texture).
Run: python examples/periodic_world.py [OUT.png] [SIZE] [OUT.glb]
"""

import sys

import numpy as np
from matplotlib.colors import LightSource
from matplotlib.figure import Figure

import anisoterrain as at
from anisoterrain.io import write_dem

out = sys.argv[1] if len(sys.argv) > 1 else "docs/images/periodic_world.png"
size = int(sys.argv[2]) if len(sys.argv) > 2 else 257
mesh = sys.argv[3] if len(sys.argv) > 3 else "periodic_world.glb"
pixel = 10.0

model = at.CFBS(0.4, 0.8, sigma_x=5.0, sigma_y=5.0, azimuth=45.0)  # ridges along north-west
fig = Figure(figsize=(10, 5.2), layout="constrained")
for ax, method in zip(fig.subplots(1, 2), ("periodic", "mpd")):
    dem = at.generate(model, size, seed=7, method=method, pixel_size=pixel)
    period = dem.values[:-1, :-1] if method == "periodic" else dem.values
    world = np.tile(period, (2, 2))  # rows from the south: origin="lower" puts north up
    shade = LightSource(azdeg=315, altdeg=45).hillshade(world[::-1], vert_exag=8.0, dx=pixel, dy=pixel)[::-1]
    extent = [0, world.shape[1] * pixel / 1000, 0, world.shape[0] * pixel / 1000]
    ax.imshow(shade, cmap="gray", origin="lower", extent=extent)
    ax.set(xlabel="east (km)", ylabel="north (km)", title=f"method={method!r}, repeated 2 x 2")
    if method == "periodic":
        write_dem(mesh, dem, texture="hillshade", force=True)
fig.savefig(out, dpi=72)
print(f"wrote {out} and {mesh}")
