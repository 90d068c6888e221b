"""Speed and memory of flow routing + accumulation: the core against fastscapelib and pysheds on the same DEM.

The DEM is a CFBS terrain from the project's generator (float64, 30 m cells). Each contender runs in its own
subprocess, which loads the DEM from a file, then times a few repeats of

- ours: ``_core.flow_route`` (priority-flood + epsilon fill, D8 receivers, distances, donors, stack) and
  ``_core.flow_accumulate`` (drainage area);
- fastscapelib 0.3: ``FlowGraph([PFloodSinkResolver(), SingleFlowRouter()])``: ``update_routes`` and
  ``accumulate`` (the graph is built once, outside the timing);
- pysheds 0.5: ``fill_depressions``, ``resolve_flats``, ``flowdir``, ``accumulation``.

Times are wall clock (the machine may be shared: the CPU time of the process is printed too; ours uses every
core for its parallel parts). Peak extra memory is the growth of the process's resident high-water mark (``VmHWM`` in /proc/self/status) over
its resident size after loading the DEM, over the whole first repeat (the outputs included), given in units of
one float64 DEM-sized array (8 bytes per node). Rust allocations count, unlike with tracemalloc.

Goals at 4097 x 4097: faster than both (ratios > 1) and at most 6 DEM-sized float64 arrays of extra memory.

Run: ``.venv/bin/python benchmarks/bench_routing.py [--sizes 1025 4097] [--repeats 3] [--skip-pysheds]``
"""

from __future__ import annotations

import argparse
import json
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

CELL = 30.0  # metres, both directions


def _status(field):
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(field + ":"):
            return int(line.split()[1]) * 1024
    raise RuntimeError(f"{field} missing from /proc/self/status")


def _ours(dem):
    from anisoterrain._shared import _core

    def run():
        _, receivers, _, stack = _core.flow_route(dem, CELL, CELL, "fixed", fill="epsilon")
        return _core.flow_accumulate(receivers, stack, dem.shape, CELL, CELL)

    return run


def _fastscape(dem):
    import fastscapelib as fs

    grid = fs.RasterGrid(list(dem.shape), [CELL, CELL], fs.NodeStatus.FIXED_VALUE)
    graph = fs.FlowGraph(grid, [fs.PFloodSinkResolver(), fs.SingleFlowRouter()])

    def run():
        graph.update_routes(dem)
        return graph.accumulate(1.0)

    run.keep = (grid, graph)  # the graph refers to the grid without owning it
    return run


def _pysheds(dem):
    if not hasattr(np, "in1d"):  # pysheds 0.5 calls np.in1d, removed in NumPy 2.4; np.isin replaces it
        np.in1d = np.isin
    from affine import Affine
    from pysheds.grid import Grid
    from pysheds.sview import Raster, ViewFinder

    view = ViewFinder(affine=Affine(CELL, 0.0, 0.0, 0.0, -CELL, 0.0), shape=dem.shape, nodata=np.nan)

    def run():
        grid = Grid(viewfinder=view)
        raster = Raster(dem.copy(), viewfinder=view)  # pysheds fills in place
        filled = grid.fill_depressions(raster)
        inflated = grid.resolve_flats(filled)
        fdir = grid.flowdir(inflated)
        return grid.accumulation(fdir)

    return run


CONTENDERS = {"ours": _ours, "fastscapelib": _fastscape, "pysheds": _pysheds}


def worker(name, path, repeats):
    dem = np.load(path)
    run = CONTENDERS[name](dem)
    base = _status("VmRSS")
    times, cpu = [], []
    for k in range(repeats):
        start, usage = time.perf_counter(), resource.getrusage(resource.RUSAGE_SELF)
        out = run()
        times.append(time.perf_counter() - start)
        after = resource.getrusage(resource.RUSAGE_SELF)
        cpu.append(after.ru_utime + after.ru_stime - usage.ru_utime - usage.ru_stime)
        if k == 0:
            peak = _status("VmHWM") - base
            total = float(np.asarray(out).max())
        del out
    print(json.dumps({"times": times, "cpu": cpu, "peak": peak, "max_area": total}))


def measure(name, path, repeats):
    cmd = [sys.executable, __file__, "--worker", name, "--dem", str(path), "--repeats", str(repeats)]
    done = subprocess.run(cmd, check=True, capture_output=True, text=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def terrain(size):
    import anisoterrain as at

    return np.asarray(at.generate(at.CFBS(0.3, 0.6, rho=0.8), size, seed=7).values, dtype=np.float64) * 1000.0


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[1025, 4097])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--skip-pysheds", action="store_true")
    parser.add_argument("--worker", choices=sorted(CONTENDERS), help=argparse.SUPPRESS)
    parser.add_argument("--dem", type=Path, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        worker(args.worker, args.dem, args.repeats)
        return
    names = [n for n in CONTENDERS if not (args.skip_pysheds and n == "pysheds")]
    with tempfile.TemporaryDirectory() as folder:
        for size in args.sizes:
            path = Path(folder) / f"dem{size}.npy"
            np.save(path, terrain(size))
            array = 8 * size * size
            print(f"\nrouting + accumulation, {size} x {size} float64 ({array / 2**20:.0f} MiB per DEM-sized array)")
            results = {}
            for name in names:
                results[name] = r = measure(name, path, args.repeats)
                t = r["times"]
                print(
                    f"  {name:13s} wall min {min(t):7.3f} s  median {statistics.median(t):7.3f} s  "
                    f"cpu min {min(r['cpu']):7.3f} s  "
                    f"peak extra memory {r['peak'] / array:5.2f} DEM arrays ({r['peak'] / 2**20:7.0f} MiB)"
                )
            ours = results["ours"]
            for name in names[1:]:
                t, o = results[name]["times"], ours["times"]
                c, oc = results[name]["cpu"], ours["cpu"]
                print(
                    f"  {name} / ours: wall min {min(t) / min(o):6.2f}x  median "
                    f"{statistics.median(t) / statistics.median(o):6.2f}x  cpu min {min(c) / min(oc):6.2f}x"
                )
            # Same outlets and the same graph up to ties: the largest drainage area is the same. (pysheds has no
            # fixed-value edges: it routes edge cells inwards, so its areas are not comparable.)
            same = abs(results["fastscapelib"]["max_area"] - ours["max_area"]) <= 1e-6 * ours["max_area"]
            print(f"  largest drainage area, ours and fastscapelib agree: {same}")


if __name__ == "__main__":
    main()
