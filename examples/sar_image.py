"""What a SAR sees of an anisotropic terrain: a CFBS DEM beside its simulated SAR image.

Run: python examples/sar_image.py [OUT_DIR] [SIZE]

Writes OUT_DIR/sar_image.png (default: docs/images/sar_image.png, the README's picture): the
DEM on the left, the simulated 4-look sigma0 image on the right with layover in red and shadow
in blue, both north-up with a north arrow. The sensor is Sentinel-1-like: an ascending pass
(heading 350 degrees, right-looking, so it looks east) from 700 km at 35 deg incidence. The
CFBS has the exponents of the paper's DEM4 (Hx = 0.4, Hy = 0.8) with its axes turned 20 deg.
"""

import sys
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from PIL import Image

import anisoterrain as at
from anisoterrain.sar import simulate
from anisoterrain.viz import plot

out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parent.parent / "docs" / "images"
size = int(sys.argv[2]) if len(sys.argv) > 2 else 513
out.mkdir(parents=True, exist_ok=True)

pixel = 5.0  # meters: a 2.5 km scene at the default size
dem = at.generate(
    at.CFBS(0.4, 0.8, rho=0.8, p=0.25, azimuth=20.0), size, seed=4, pixel_size=pixel, relief=0.035 * size * pixel
)
sar = simulate(dem, incidence=35.0, heading=350.0, look_side="right", looks=4, seed=4)

fig = plot.sar_figure(dem, sar, overlay=True)
sar_panel = fig.axes[1]
layover = 100 * np.mean((sar.mask.values & 1) > 0)
shadow = 100 * np.mean((sar.mask.values & 2) > 0)
sar_panel.text(
    0.01,
    0.01,
    f"layover {layover:.1f} % (red), shadow {shadow:.1f} % (blue)",
    transform=sar_panel.transAxes,
    color="white",
    fontsize=8,
    bbox=dict(facecolor="black", alpha=0.6, pad=2, linewidth=0),
)
target = out / "sar_image.png"
# render, then store with a 256-colour palette: the speckle makes a full-colour PNG heavy
fig.set_dpi(72)
canvas = FigureCanvasAgg(fig)
canvas.draw()
Image.fromarray(np.asarray(canvas.buffer_rgba())[..., :3]).quantize(colors=256).save(target, optimize=True)
print(f"wrote {target} ({target.stat().st_size // 1024} KB); layover {layover:.1f} %, shadow {shadow:.1f} %")
