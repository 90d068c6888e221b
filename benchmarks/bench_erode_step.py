"""One erosion step, ours against fastscapelib 0.3's loop of the same operators, measured in one run.

A step: priority-flood filling and D8 routing, drainage area, uplift and implicit stream power
(m = 0.45, n = 1), linear diffusion by ADI. Ours is ``anisoterrain.landforms.erosion.step`` (the
step of ``erode``; its diffusion is off the channels, which costs one mask); fastscapelib's is
``FlowGraph.update_routes`` (PFloodSinkResolver then SingleFlowRouter) + ``accumulate`` +
``SPLEroder.erode`` + ``DiffusionADIEroder.erode``, on the same FBS at 30 m, in the same process,
alternating. The ratio of the minimum and of the median of the repeats is printed, then the peak
resident memory of each, each measured in a fresh child process running a single step (after importing the library, so
its own memory is not counted; the goal is at most 6 float64 arrays of the DEM, 48 bytes a node).

    python benchmarks/bench_erode_step.py [--size 2049] [--repeats 5] [--skip-memory] [--json FILE]

(docs/erosion.md's numbers: --json docs/data/bench_erode_step.json; the memory of a whole erode call, quoted by
docs/huge-worlds.md: --skip-timings --json docs/data/bench_erode_memory.json)
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time

import numpy as np

PIXEL = 30.0
K, M, N, U, KD, DT = 5e-5, 0.45, 1.0, 1e-3, 5e-3, 2e5


def terrain(size):
    import anisoterrain as at

    dem = at.generate(at.FBS(0.5), size, seed=1, pixel_size=PIXEL, median_slope=15.0, dtype="float64")
    return np.ascontiguousarray(dem.values)


def ours(size):
    from anisoterrain.landforms.erosion import ErosionSpec, step

    spec = ErosionSpec(k=K, m=M, n=N, uplift=U, kd=KD, dt=DT, steps=1)
    return lambda h: step(h, (PIXEL, PIXEL), spec)  # step leaves its input as it is (no copy needed)


def fastscapelib(size):
    import fastscapelib as fs

    grid = fs.RasterGrid([size, size], [PIXEL, PIXEL], fs.NodeStatus.FIXED_VALUE)
    graph = fs.FlowGraph(grid, [fs.PFloodSinkResolver(), fs.SingleFlowRouter()])
    spl = fs.SPLEroder(graph, K, M, N, 1e-3)
    diffusion = fs.DiffusionADIEroder(grid, KD)
    interior = np.zeros((size, size), dtype=bool)
    interior[1:-1, 1:-1] = True
    uplift = np.where(interior, U * DT, 0.0)

    def run(h):
        uplifted = h + uplift
        filled = np.asarray(graph.update_routes(uplifted), dtype=np.float64)
        area = graph.accumulate(1.0)
        eroded = filled - spl.erode(filled, area, DT)
        return eroded - diffusion.erode(eroded, DT)

    run.keep = (grid, graph, spl, diffusion)  # fastscapelib's objects hold bare references to the grid
    return run


def timings(size, repeats):
    h = terrain(size)
    runs = {"anisoterrain": ours(size), "fastscapelib": fastscapelib(size)}
    times: dict[str, list[float]] = {name: [] for name in runs}
    for run in runs.values():
        run(h)  # warm up (thread pools, first-touch pages)
    for _ in range(repeats):
        for name, run in runs.items():
            start = time.perf_counter()
            run(h)
            times[name].append(time.perf_counter() - start)
    for name, ts in times.items():
        print(f"{name:13s} one step {size}^2: min {min(ts):6.3f} s, median {statistics.median(ts):6.3f} s")
    a, b = times["anisoterrain"], times["fastscapelib"]
    print(
        f"ratio ours / fastscapelib: min {min(a) / min(b):.2f}x, median "
        f"{statistics.median(a) / statistics.median(b):.2f}x (below 1: ours is faster)"
    )
    return {
        "seconds": {name: {"min": min(ts), "median": statistics.median(ts)} for name, ts in times.items()},
        "ratio": {"min": min(a) / min(b), "median": statistics.median(a) / statistics.median(b)},
    }


_CHILD = """
import re, sys
import numpy as np
def hwm():  # the peak resident set of this process (its own memory map: not inherited through exec)
    return int(re.search(r"VmHWM:\\s*(\\d+)", open("/proc/self/status").read()).group(1))
sys.path.insert(0, {here!r})
import bench_erode_step as b
h = np.load({npy!r})
import {module}  # the libraries' own memory is not the step's
base = hwm()
b.{which}({size})(h)
peak = hwm()
print(base, peak)
"""


_ERODE_CHILD = """
import re, sys
import numpy as np
import xarray as xr
def hwm():
    return int(re.search(r"VmHWM:\\s*(\\d+)", open("/proc/self/status").read()).group(1))
from anisoterrain.landforms.erosion import erode, erode_with_layers, preset
h = np.load({npy!r}).astype(np.float32)
dem = xr.DataArray(h, dims=("y", "x"), coords={{"y": np.arange(h.shape[0]) * 30.0, "x": np.arange(h.shape[1]) * 30.0}})
base = hwm()
{call}
print(base, hwm())
"""

#: What erode_memory runs: one step of a preset from a float32 DEM, without and with its layers.
_ERODE_CALLS = {
    "erode (mountain-range, 1 step)": 'erode(dem, preset("mountain-range", steps=1))',
    "erode_with_layers (game-world, 1 step)": 'erode_with_layers(dem, preset("game-world", steps=1))',
}


def erode_memory(size):
    """Peak resident memory of a whole erode call beyond its float32 input, bytes a node (the
    bound of landforms.erosion.erosion_memory), each in a fresh child process."""
    import tempfile
    from pathlib import Path

    folder = tempfile.mkdtemp()
    npy = str(Path(folder) / "terrain.npy")
    np.save(npy, terrain(size))
    peaks = {}
    for name, call in _ERODE_CALLS.items():
        code = _ERODE_CHILD.format(npy=npy, call=call)
        done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
        base, peak = (int(v) for v in done.stdout.split())
        peaks[name] = (peak - base) * 1024 / size**2
        print(f"{name}: {peaks[name]:.0f} bytes/node beyond the float32 input")
    Path(npy).unlink()
    Path(folder).rmdir()
    return peaks


def memory(size):
    import tempfile
    from pathlib import Path

    here = str(Path(__file__).resolve().parent)
    folder = tempfile.mkdtemp()
    npy = str(Path(folder) / "terrain.npy")
    np.save(npy, terrain(size))
    peaks = {}
    for which, module in (("ours", "anisoterrain.landforms.erosion"), ("fastscapelib", "fastscapelib")):
        code = _CHILD.format(here=here, npy=npy, size=size, which=which, module=module)
        done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
        base, peak = (int(v) for v in done.stdout.split())
        print(
            f"{which:13s} peak RSS {peak / 1024:7.0f} MiB (the input terrain and libraries: {base / 1024:.0f} MiB; "
            f"the step: +{(peak - base) / 1024:.0f} MiB, {(peak - base) * 1024 / size**2:.0f} bytes/node)"
        )
        peaks[which] = {"step_mib": (peak - base) / 1024, "bytes_per_node": (peak - base) * 1024 / size**2}
    Path(npy).unlink()
    Path(folder).rmdir()
    return peaks


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--size", type=int, default=2049)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--skip-memory", action="store_true")
    parser.add_argument("--skip-timings", action="store_true")
    parser.add_argument("--json", default=None, help="Also write the numbers to this JSON file.")
    args = parser.parse_args()
    result: dict = {"size": args.size, "repeats": args.repeats}
    if not args.skip_timings:
        result["timings"] = timings(args.size, args.repeats)
    if not args.skip_memory:
        result["memory"] = memory(args.size)
        result["erode_memory_bytes_per_node"] = erode_memory(args.size)
    if args.json:
        import json
        import os

        result["cpus"] = os.cpu_count()
        result["load_average"] = os.getloadavg()
        with open(args.json, "w") as out:
            out.write(json.dumps(result, indent=1) + "\n")


if __name__ == "__main__":
    main()
