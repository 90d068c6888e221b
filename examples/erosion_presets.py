"""The erosion presets on FBS, CFBS and band terrains: before/after hillshades and their landform metrics.

Each preset (anisoterrain.landforms.erosion.PRESETS) erodes three generated terrains (30 m pixels,
median slope 15 degrees, seed 1); the metrics of each result (landform_metrics, on our routing and on
fastscapelib's when it is installed) go to a JSON file, the hillshades to one picture.

Run: python examples/erosion_presets.py [OUTDIR] [SIZE]
(docs/erosion.md's table and picture: python examples/erosion_presets.py docs 513, which writes
docs/data/erosion_presets.json and docs/images/erosion_presets.png)
"""

import json
import sys
from pathlib import Path

from matplotlib.figure import Figure

import anisoterrain as at
from anisoterrain.landforms import landform_metrics, route
from anisoterrain.landforms.erosion import PRESETS, erode
from anisoterrain.viz.plot import heightmap

out = Path(sys.argv[1] if len(sys.argv) > 1 else ".")
size = int(sys.argv[2]) if len(sys.argv) > 2 else 513
(out / "data").mkdir(parents=True, exist_ok=True)
(out / "images").mkdir(parents=True, exist_ok=True)

TERRAINS = {
    "FBS(0.5)": at.FBS(0.5),
    "CFBS(0.4, 0.6, rho 0.3, azimuth 30)": at.CFBS(0.4, 0.6, rho=0.3, azimuth=30.0),
    "Bands(H 0.4, 0.6, 0.5, 0.5)": at.Bands(hurst=[0.4, 0.6, 0.5, 0.5]),
}


def fastscapelib_routes(ours):
    """The DEM routed by fastscapelib (fixed-value edges, PFloodSinkResolver then SingleFlowRouter)."""
    import dataclasses

    import fastscapelib as fs
    import numpy as np

    rows, cols = ours.shape
    dx, dy = ours.pixel_size
    grid = fs.RasterGrid([rows, cols], [dy, dx], fs.NodeStatus.FIXED_VALUE)
    graph = fs.FlowGraph(grid, [fs.PFloodSinkResolver(), fs.SingleFlowRouter()])
    filled = np.asarray(graph.update_routes(ours.raw), dtype=np.float64)
    impl = graph.impl()
    return dataclasses.replace(
        ours,
        conditioned=filled,
        receivers=impl.receivers[:, 0].astype(np.uint32),
        distance=impl.receivers_distance[:, 0].astype(np.float64),
        stack=impl.dfs_indices.astype(np.uint32),
        area=np.asarray(graph.accumulate(1.0), dtype=np.float64),
    )


def summary(metrics):
    return {
        "concavity": metrics.concavity,
        "hack_exponent": metrics.hack_exponent,
        "pits_per_node": metrics.pits_per_node,
        "hypsometric_integral": metrics.hypsometric_integral,
        "median_slope_deg": metrics.slope_deg["median"],
    }


try:
    import fastscapelib  # noqa: F401

    have_fastscapelib = True
except ImportError:
    have_fastscapelib = False

results = {"size": size, "pixel_size": 30.0, "seed": 1, "presets": {}}
fig = Figure(figsize=(4 * (len(PRESETS) + 1), 3.4 * len(TERRAINS)), layout="constrained")
axes = fig.subplots(len(TERRAINS), len(PRESETS) + 1, squeeze=False)
for row, (label, model) in enumerate(TERRAINS.items()):
    dem = at.generate(model, size, seed=1, pixel_size=30.0, median_slope=15.0)
    heightmap(dem, ax=axes[row][0], title=f"{label}: generated")
    results.setdefault("generated", {})[label] = summary(landform_metrics(dem, bootstrap=0))
    for col, name in enumerate(PRESETS, start=1):
        eroded = erode(dem, name)
        routes = route(eroded)
        entry = {"ours": summary(landform_metrics(routes, bootstrap=0))}
        if have_fastscapelib:
            entry["fastscapelib"] = summary(landform_metrics(fastscapelib_routes(routes), bootstrap=0))
        results["presets"].setdefault(name, {})[label] = entry
        heightmap(eroded, ax=axes[row][col], title=f"{name}")
        print(name, label, json.dumps(entry["ours"]))
fig.savefig(out / "images" / "erosion_presets.png", dpi=60)
(out / "data" / "erosion_presets.json").write_text(json.dumps(results, indent=1) + "\n")

# The table of docs/erosion.md: one row per preset and terrain, our routing (fastscapelib's in brackets).
lines = [
    "| preset | terrain | concavity | Hack | pits per node | hypsometric integral | median slope (deg) |",
    "|---|---|---|---|---|---|---|",
]


def cell(entry, key, fmt):
    values = [entry[side][key] for side in ("ours", "fastscapelib") if side in entry]
    shown = ["n/a" if v is None else format(v, fmt) for v in values]
    return shown[0] + (f" ({shown[1]})" if len(shown) > 1 else "")


for name, by_terrain in results["presets"].items():
    for label, entry in by_terrain.items():
        lines.append(
            f"| {name} | {label} | {cell(entry, 'concavity', '.3f')} | {cell(entry, 'hack_exponent', '.3f')} | "
            f"{cell(entry, 'pits_per_node', '.1e')} | {cell(entry, 'hypsometric_integral', '.3f')} | "
            f"{cell(entry, 'median_slope_deg', '.1f')} |"
        )
(out / "data" / "erosion_presets.md").write_text("\n".join(lines) + "\n")
