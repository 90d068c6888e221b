"""What a SAR sees of an anisotropic terrain: a CFBS DEM beside its simulated SAR image.

Run: python examples/sar_image.py [OUT_DIR] [SIZE]

Writes OUT_DIR/sar_image.png (default: docs/images/sar_image.png, the README's picture): the
hillshaded DEM on the left, the simulated 4-look sigma0 image on the right with layover in
red and shadow in blue. The sensor flies along x (azimuth) and looks toward +y (down the
picture) from 700 km at 35 deg incidence. The CFBS is the paper's DEM4 (Hx = 0.4, Hy = 0.8):
rough along azimuth, smooth along range.
"""

import sys
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import LightSource
from matplotlib.figure import Figure
from PIL import Image

import anisoterrain as at
from anisoterrain.plot import SAR_MASK_COLOURS as MASK_COLOURS
from anisoterrain.sar import simulate

out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parent.parent / "docs" / "images"
size = int(sys.argv[2]) if len(sys.argv) > 2 else 513
out.mkdir(parents=True, exist_ok=True)

pixel = 5.0  # meters: a 2.5 km scene at the default size
dem = at.generate(
    at.CFBS(0.4, 0.8, rho=0.8, p=0.25, azimuth=20.0), size, seed=4, pixel_size=pixel, relief=0.035 * size * pixel
)
sar = simulate(dem, incidence=35.0, looks=4, seed=4)

db = sar.intensity_db.values
low, high = np.nanpercentile(db, [2, 98])
grey = np.clip((np.nan_to_num(db, nan=low) - low) / (high - low), 0, 1)
rgb = np.repeat(grey[..., None], 3, axis=2)
for code, colour in MASK_COLOURS.items():
    hit = sar.mask.values == code
    rgb[hit] = 0.45 * rgb[hit] + 0.55 * np.asarray(colour)

extent = [0, size * pixel / 1000, size * pixel / 1000, 0]  # km, row 0 (the sensor's side) at the top
shade = LightSource(azdeg=315, altdeg=40).hillshade(dem.values, vert_exag=1.0, dx=pixel, dy=pixel)
fig = Figure(figsize=(9, 4.4), layout="constrained")
left, right = fig.subplots(1, 2, sharey=True)
left.imshow(shade, cmap="gray", extent=extent, interpolation="antialiased")
left.set(
    title="CFBS DEM (Hx 0.4, Hy 0.8, p 0.25, axes at 20 deg)", xlabel="x, azimuth (km)", ylabel="y, ground range (km)"
)
right.imshow(rgb, extent=extent, interpolation="antialiased")
right.set(title=f"SAR sigma0, 4 looks ({low:.0f} to {high:.0f} dB)", xlabel="x, azimuth (km)")
layover = 100 * np.mean((sar.mask.values & 1) > 0)
shadow = 100 * np.mean((sar.mask.values & 2) > 0)
right.text(
    0.01,
    0.01,
    f"layover {layover:.1f} % (red), shadow {shadow:.1f} % (blue)",
    transform=right.transAxes,
    color="yellow",
    fontsize=8,
)
target = out / "sar_image.png"
# render, then store with a 256-colour palette: the speckle makes a full-colour PNG heavy
fig.set_dpi(80)
canvas = FigureCanvasAgg(fig)
canvas.draw()
Image.fromarray(np.asarray(canvas.buffer_rgba())[..., :3]).quantize(colors=256).save(target, optimize=True)
print(f"wrote {target} ({target.stat().st_size // 1024} KB); layover {layover:.1f} %, shadow {shadow:.1f} %")
