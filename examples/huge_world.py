"""A huge world: erode a coarse terrain, refine it 16 times, give the fine terrain one short erosion step.

The chain of docs/huge-worlds.md at a size that runs in minutes: an FBS terrain of SIZE x SIZE nodes
at 480 m (seed 1, median slope 15 degrees) eroded with the mountain-range preset, refined by 16 to
30 m (anisoterrain.refine, seed 2: fractal detail whose 16 x 16 block means are the coarse cells),
then one erosion step of FINE_DT years at 30 m (the mountain-range parameters) to re-grade the
channels the detail blocked. landform_metrics measures every stage; the memory check's estimates
of the full-size chain (1025 x 1025 -> 16400 x 16400) are computed by the functions that refuse a
job that does not fit (erosion_memory; refine's check of its output) and compared with the memory
available on this machine now.

Run: python examples/huge_world.py [OUTDIR] [SIZE]
(docs/huge-worlds.md: python examples/huge_world.py docs 129, which writes docs/data/huge_world.json
and docs/images/huge_world.png)
"""

import json
import sys
import time
from pathlib import Path

from matplotlib.figure import Figure

import anisoterrain as at
from anisoterrain._shared.validate import MEMORY_HEADROOM, available_memory
from anisoterrain.landforms import erode, landform_metrics, route
from anisoterrain.landforms.erosion import erosion_memory, preset
from anisoterrain.viz.plot import heightmap

out = Path(sys.argv[1] if len(sys.argv) > 1 else ".")
size = int(sys.argv[2]) if len(sys.argv) > 2 else 129
FACTOR = 16
COARSE_PIXEL = 480.0
FINE_DT = 5e4
FULL = 1025  # the coarse size of the full chain
(out / "data").mkdir(parents=True, exist_ok=True)
(out / "images").mkdir(parents=True, exist_ok=True)


def measured(dem):
    m = landform_metrics(route(dem), bootstrap=0)
    return {
        "shape": list(dem.shape),
        "pixel_size_m": float(at.grid.as_grid(dem).pixel_size[0]),
        "concavity": m.concavity,
        "hack_exponent": m.hack_exponent,
        "pits_per_node": m.pits_per_node,
        "hypsometric_integral": m.hypsometric_integral,
        "median_slope_deg": m.slope_deg["median"],
    }


stages, seconds = {}, {}
start = time.perf_counter()
coarse = at.generate(at.FBS(0.5), size, seed=1, pixel_size=COARSE_PIXEL, median_slope=15.0)
eroded = erode(coarse, preset("mountain-range", base_level="lowest"))
seconds["erode coarse"] = time.perf_counter() - start
start = time.perf_counter()
fine = at.refine(eroded, FACTOR, seed=2)
seconds["refine"] = time.perf_counter() - start
start = time.perf_counter()
graded = erode(fine, preset("mountain-range", steps=1, dt=FINE_DT))
seconds["fine step"] = time.perf_counter() - start
for name, dem in (("generated", coarse), ("eroded", eroded), ("refined", fine), ("refined + fine step", graded)):
    stages[name] = measured(dem)
    print(name, json.dumps(stages[name]))

# The full chain's memory, as the checks that refuse a job compute it (bytes beyond the input).
fine_shape = (FULL * FACTOR, FULL * FACTOR)
usable = available_memory() * MEMORY_HEADROOM
memory = {
    "erode coarse": erosion_memory((FULL, FULL)),
    "refine (float32 output, its check's factor 1.1)": int(fine_shape[0] * fine_shape[1] * 4 * 1.1),
    "fine step": erosion_memory(fine_shape),
}
full = {
    "coarse_shape": [FULL, FULL],
    "fine_shape": list(fine_shape),
    "bytes": memory,
    "usable_here_bytes": int(usable),
    "fits_here": {name: bool(need <= usable) for name, need in memory.items()},
}
print(json.dumps(full, indent=1))

fig = Figure(figsize=(13.5, 8.6), layout="constrained")
axes = fig.subplots(2, 3)
heightmap(coarse, ax=axes[0][0], title=f"generated, {size} x {size} at {COARSE_PIXEL:g} m")
heightmap(eroded, ax=axes[0][1], title="eroded (mountain-range, lowest base)")
heightmap(fine, ax=axes[0][2], title=f"refined x{FACTOR}: {fine.shape[0]}^2 at 30 m")
heightmap(graded, ax=axes[1][0], title=f"+ one step of {FINE_DT:g} yr at 30 m")
zoom = slice(fine.shape[0] // 2 - 256, fine.shape[0] // 2 + 256)
heightmap(fine[zoom, zoom], ax=axes[1][1], title="refined, 512 x 512 at the centre")
heightmap(graded[zoom, zoom], ax=axes[1][2], title="+ fine step, the same window")
fig.savefig(out / "images" / "huge_world.png", dpi=70)
result = {"coarse_size": size, "factor": FACTOR, "coarse_pixel_m": COARSE_PIXEL, "fine_dt_years": FINE_DT,
          "seeds": {"terrain": 1, "refine": 2}, "stages": stages, "seconds": seconds, "full_chain": full}  # fmt: skip
(out / "data" / "huge_world.json").write_text(json.dumps(result, indent=1) + "\n")

# The table of docs/huge-worlds.md.
lines = ["| stage | grid | concavity | Hack | pits per node | hypsometric integral | median slope (deg) |",
         "|---|---|---|---|---|---|---|"]  # fmt: skip


def cell(value, form):
    """A metric for the table; "n/a" where the grid is too small to measure it (None)."""
    return "n/a" if value is None else format(value, form)


for name, s in stages.items():
    lines.append(
        f"| {name} | {s['shape'][0]} x {s['shape'][1]} at {s['pixel_size_m']:g} m | {cell(s['concavity'], '.3f')} | "
        f"{cell(s['hack_exponent'], '.3f')} | {cell(s['pits_per_node'], '.1e')} | "
        f"{cell(s['hypsometric_integral'], '.3f')} | {cell(s['median_slope_deg'], '.1f')} |"
    )
(out / "data" / "huge_world.md").write_text("\n".join(lines) + "\n")
print("\n".join(lines))
