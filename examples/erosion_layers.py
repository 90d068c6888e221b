"""The weight maps of an erosion run, for engines: flow, erosion, deposition, talus and wetness in [0, 1].

An FBS terrain (30 m pixels, median slope 15 degrees, seed 1) eroded with the game-world preset;
erode_with_layers returns the eroded DEM and its weight maps, write_erosion_layers writes them as
16-bit PNG (a weight w is the count round(65535 w)) with the eroded DEM and layers.json. The picture
shows the eroded hillshade and each map (north up, x and y in km); the JSON file records the
normalisation of each map and the share of the nodes above 0.5.

Run: python examples/erosion_layers.py [OUTDIR] [SIZE]
(docs/erosion.md's picture: python examples/erosion_layers.py docs 513, which writes
docs/images/erosion_layers.png, docs/data/erosion_layers.json and the PNG set into a temporary folder)
"""

import json
import sys
import tempfile
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

import anisoterrain as at
from anisoterrain.landforms import erode_with_layers, write_erosion_layers
from anisoterrain.viz.plot import heightmap

out = Path(sys.argv[1] if len(sys.argv) > 1 else ".")
size = int(sys.argv[2]) if len(sys.argv) > 2 else 513
(out / "data").mkdir(parents=True, exist_ok=True)
(out / "images").mkdir(parents=True, exist_ok=True)

dem = at.generate(at.FBS(0.5), size, seed=1, pixel_size=30.0, median_slope=15.0)
eroded, layers = erode_with_layers(dem, "game-world")
folder = Path(tempfile.mkdtemp()) / "game_world_layers"
files = write_erosion_layers(eroded, layers, folder, format="png")
print("wrote", ", ".join(sorted(path.name for path in files.values())), "into", folder)

fig = Figure(figsize=(13.5, 8.4), layout="constrained")
axes = fig.subplots(2, 3)
heightmap(eroded, ax=axes[0][0], title="eroded (game-world)")
y = eroded["y"].values / 1000.0
x = eroded["x"].values / 1000.0
north_up = y[0] < y[-1]  # rows of increasing y: draw with the origin at the bottom
summary = {"size": size, "pixel_size": 30.0, "preset": "game-world", "seed": 1, "layers": {}}
for ax, (name, layer) in zip(axes.ravel()[1:], layers.items(), strict=True):
    image = ax.imshow(
        layer.values,
        origin="lower" if north_up else "upper",
        extent=(x[0], x[-1], min(y[0], y[-1]), max(y[0], y[-1])),
        cmap="gray",
        vmin=0.0,
        vmax=1.0,
    )
    ax.set_title(f"{name} weight")
    ax.set_xlabel("x (km)")
    ax.set_ylabel("y (km)")
    fig.colorbar(image, ax=ax, label="weight (0 to 1)", shrink=0.85)
    values = layer.values
    summary["layers"][name] = {
        "normalisation": layer.attrs["normalisation"],
        "scale_m": layer.attrs.get("scale_m"),
        "share_above_half": float(np.mean(values > 0.5)),
        "mean": float(values.mean()),
    }
fig.savefig(out / "images" / "erosion_layers.png", dpi=70)
(out / "data" / "erosion_layers.json").write_text(json.dumps(summary, indent=1) + "\n")
print(json.dumps(summary["layers"], indent=1))
