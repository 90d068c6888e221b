"""Beyond the CFBS: a 16-band field and an AFBF beside a CFBS, their SAR images, and beta(theta).

Run: python examples/bands_afbf.py [OUT_DIR] [SIZE]

Writes three pictures to OUT_DIR (default: docs/images, the README's):

- ``bands_heightmaps.png``: hillshaded heightmaps of a CFBS (two 1D fBm along x and y, the
  paper's eq 10), a 16-band field (16 fBm along 16 lattice directions, one H) and an AFBF
  (beta = 0.3 within 22.5 degrees of the y axis, 0.7 elsewhere; 64 bands): rough along y, so
  its ridges run along x within +-22.5 degrees;
- ``bands_sar.png``: the simulated SAR images of the CFBS and of the AFBF (same relief and
  geometry, the radar looking north, along y; north-up): the CFBS's two families of slopes make a crosshatch,
  the AFBF's fan of directions does not;
- ``bands_polar_beta.png``: beta(theta) measured by ``analysis.hurst_function`` on exact
  AFBF fields (4 seeds) against the nominal beta(theta).
"""

import sys
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

import anisoterrain as at
from anisoterrain.analysis import directional as analysis
from anisoterrain.sar import simulate
from anisoterrain.viz import plot

out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parent.parent / "docs" / "images"
size = int(sys.argv[2]) if len(sys.argv) > 2 else 513
out.mkdir(parents=True, exist_ok=True)
pixel = 5.0
relief = 0.035 * size * pixel

step = {"shape": "step", "inside": 0.3, "outside": 0.7, "center": 90, "width": 45}
afbf = at.AFBF(hurst=step, bands=64)
terrains = [
    ("CFBS Hx = 0.4, Hy = 0.8, azimuth 20°", at.CFBS(0.4, 0.8, p=0.25, azimuth=20.0)),
    ("16 bands, H = 0.5", at.Bands([0.5] * 16, azimuth=list(at.AFBF(bands=16).band_approximation().azimuth))),
    ("AFBF: beta 0.3 within 22.5° of y, else 0.7", afbf),
]
dems = {title: at.generate(model, size, seed=4, pixel_size=pixel, relief=relief) for title, model in terrains}

fig = Figure(figsize=(15, 4.8), layout="constrained")
for ax, (title, dem) in zip(fig.subplots(1, 3), dems.items()):
    plot.heightmap(dem, ax=ax, title=title, vert_exag=0.3)
fig.savefig(out / "bands_heightmaps.png", dpi=60)

fig = Figure(figsize=(10, 5.2), layout="constrained")
for ax, title in zip(fig.subplots(1, 2), (terrains[0][0], terrains[2][0])):
    sar = simulate(dems[title], incidence=35.0, looks=4, seed=4)
    plot.sar_panel(sar, ax, title=f"SAR sigma0: {title.split(',')[0].split(':')[0]}, radar looking north")
fig.savefig(out / "bands_sar.png", dpi=60)

side = max(128, size)
results = [
    analysis.hurst_function(
        at.generate(afbf, side, seed=s, method="exact", dtype="float64"), directions=np.arange(0.0, 180.0, 7.5)
    )
    for s in range(4)
]
fig = plot.polar_beta(results, predicted=afbf, title=f"AFBF beta(theta), {side}^2, 4 seeds")
fig.savefig(out / "bands_polar_beta.png", dpi=72)
inside = np.mean([r.beta[np.abs(r.azimuth - 90) < 15] for r in results])
outside = np.mean([r.beta[np.abs(r.azimuth - 90) > 45] for r in results])
print(
    f"wrote {out}/bands_*.png; measured beta {inside:.2f} within 15 deg of y (nominal 0.3), {outside:.2f} beyond 45 deg (0.7)"
)
