"""One landscape-evolution step at 2049^2: our eroders against fastscapelib's, in this process.

A step is: uplift, route (single flow, depressions resolved), accumulate the drainage area,
stream-power incision, hillslope diffusion. Both sides route with fastscapelib's ``FlowGraph``
(``SingleFlowRouter`` + ``MSTSinkResolver``) and accumulate with its ``accumulate``: those parts
are timed once per repeat and shared (they will come from the routing module later). Then

* fastscapelib: ``SPLEroder.erode`` then ``DiffusionADIEroder.erode`` on the eroded DEM;
* ours: ``_core.stream_power`` (uplift inside) then ``_core.diffusion_adi``, in place, on the
  same routes (their receivers and stack cast to uint32: timed apart as "glue").

Every time is reported as min / median over ``--repeat`` runs of the same step on the same DEM.
The ratios are fastscapelib's time over ours: for the eroders alone, and for the whole step
(routing and accumulation included on both sides). The two results are compared (largest
difference relative to the relief). Peak memory of our two eroders is measured in a fresh
subprocess as the growth of the high-water mark over one DEM-sized float64 array.

Goal: the whole step at least 2x faster than fastscapelib's loop once the routing is ours; the
eroders alone well beyond that; at most 6 DEM-sized float64 arrays beyond the input.

    python benchmarks/bench_erosion.py [--size 2049] [--repeat 5] [--threads N]
"""

from __future__ import annotations

import argparse
import pathlib
import statistics
import subprocess
import sys
import time

import fastscapelib as fs
import numpy as np

from anisoterrain._shared import _core

SPACING = 30.0  # metres between rows and between columns
K, M, N, KD = 2.0e-5, 0.4, 1.0, 0.05  # m^(1-2m)/yr, -, -, m^2/yr
UPLIFT, DT = 1.0e-3, 1.0e4  # m/yr, yr


def fractal_dem(n: int, seed: int = 0, hurst: float = 0.7) -> np.ndarray:
    """A seeded fBm-like surface (spectral synthesis, amplitude ~ k^-(H + 1)), metres."""
    rng = np.random.default_rng(seed)
    k = np.hypot(*np.meshgrid(np.fft.fftfreq(n), np.fft.rfftfreq(n), indexing="ij"))
    k[0, 0] = np.inf
    spectrum = k ** -(hurst + 1.0) * np.exp(2j * np.pi * rng.random(k.shape))
    z = np.fft.irfft2(spectrum, s=(n, n))
    return 500.0 * (z - z.min()) / (z.max() - z.min())


def timed(fn):
    start = time.perf_counter()
    out = fn()
    return time.perf_counter() - start, out


def step(dem, grid, threads):
    """One step both ways; the seconds of each part and the two results."""
    interior = np.zeros(dem.shape, dtype=bool)
    interior[1:-1, 1:-1] = True
    uplifted = dem + np.where(interior, UPLIFT * DT, 0.0)

    graph = fs.FlowGraph(grid, [fs.SingleFlowRouter(), fs.MSTSinkResolver()])
    t_route, _ = timed(lambda: graph.update_routes(uplifted))
    t_area, area = timed(lambda: graph.accumulate(SPACING * SPACING))

    spl = fs.SPLEroder(graph, K, M, N, 1e-3)
    diffusion = fs.DiffusionADIEroder(grid, KD)

    t_fs_spl, eroded = timed(lambda: uplifted - spl.erode(uplifted, area, DT))
    t_fs_diff, expected = timed(lambda: eroded - diffusion.erode(eroded, DT))

    def glue():
        impl = graph.impl()
        return (
            np.ascontiguousarray(impl.receivers[:, 0], dtype=np.uint32),
            np.ascontiguousarray(impl.receivers_distance[:, 0]),
            np.ascontiguousarray(impl.dfs_indices, dtype=np.uint32),
        )

    t_glue, (receivers, distance, stack) = timed(glue)
    ours = dem.copy()
    t_spl, _ = timed(
        lambda: _core.stream_power(ours, receivers, distance, stack, area, K, M, N, DT, uplift=UPLIFT, threads=threads)
    )
    t_diff, _ = timed(lambda: _core.diffusion_adi(ours, SPACING, SPACING, KD, DT, threads=threads))
    times = {
        "route": t_route,
        "accumulate": t_area,
        "fastscapelib SPL": t_fs_spl,
        "fastscapelib diffusion": t_fs_diff,
        "glue": t_glue,
        "our stream power": t_spl,
        "our diffusion": t_diff,
    }
    return times, expected, ours


PEAK_SCRIPT = """
import sys, numpy as np, fastscapelib as fs
sys.path.insert(0, sys.argv[2])
from bench_erosion import fractal_dem, SPACING, K, M, N, KD, UPLIFT, DT
from anisoterrain._shared import _core
def status(key):
    for line in open("/proc/self/status"):
        if line.startswith(key):
            return int(line.split()[1]) * 1024
n = int(sys.argv[1])
dem = fractal_dem(n)
grid = fs.RasterGrid([n, n], [SPACING, SPACING], fs.NodeStatus.FIXED_VALUE)
graph = fs.FlowGraph(grid, [fs.SingleFlowRouter(), fs.MSTSinkResolver()])
graph.update_routes(dem)
area = graph.accumulate(SPACING * SPACING)
impl = graph.impl()
rec = np.ascontiguousarray(impl.receivers[:, 0], dtype=np.uint32)
dist = np.ascontiguousarray(impl.receivers_distance[:, 0])
stack = np.ascontiguousarray(impl.dfs_indices, dtype=np.uint32)
heights = dem.copy()
open("/proc/self/clear_refs", "w").write("5")
base = status("VmRSS:")
_core.stream_power(heights, rec, dist, stack, area, K, M, N, DT, uplift=UPLIFT)
_core.diffusion_adi(heights, SPACING, SPACING, KD, DT)
print((status("VmHWM:") - base) / dem.nbytes)
"""


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--size", type=int, default=2049)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--threads", type=int, default=None)
    args = parser.parse_args(argv)

    n = args.size
    dem = fractal_dem(n)
    grid = fs.RasterGrid([n, n], [SPACING, SPACING], fs.NodeStatus.FIXED_VALUE)
    runs = []
    for _ in range(args.repeat):
        times, expected, ours = step(dem, grid, args.threads)
        runs.append(times)
    relief = float(dem.max() - dem.min())
    diff = float(np.abs(ours - expected).max()) / relief

    def stats(key):
        values = [r[key] for r in runs]
        return min(values), statistics.median(values)

    print(f"one step at {n}^2, dx = dy = {SPACING:g} m, dt = {DT:g} yr, threads = {args.threads or 'all'}")
    print(f"{'part':<24}{'min s':>10}{'median s':>10}")
    for key in runs[0]:
        lo, mid = stats(key)
        print(f"{key:<24}{lo:>10.4f}{mid:>10.4f}")

    def total(keys, pick):
        return sum(stats(k)[pick] for k in keys)

    shared = ["route", "accumulate"]
    theirs = ["fastscapelib SPL", "fastscapelib diffusion"]
    ours_keys = ["our stream power", "our diffusion"]
    for pick, name in ((0, "min"), (1, "median")):
        spl = stats("fastscapelib SPL")[pick] / stats("our stream power")[pick]
        adi = stats("fastscapelib diffusion")[pick] / stats("our diffusion")[pick]
        eroders = total(theirs, pick) / total(ours_keys, pick)
        eroders_glue = total(theirs, pick) / total([*ours_keys, "glue"], pick)
        whole = total([*shared, *theirs], pick) / total([*shared, *ours_keys, "glue"], pick)
        print(
            f"ratio fastscapelib / ours ({name}): stream power {spl:.2f}x, diffusion {adi:.2f}x, "
            f"eroders {eroders:.2f}x, eroders + glue {eroders_glue:.2f}x, "
            f"whole step with fastscapelib's routing on both sides {whole:.2f}x"
        )
    print(f"largest |ours - fastscapelib| / relief: {diff:.2e}")

    peak = subprocess.run(
        [sys.executable, "-c", PEAK_SCRIPT, str(n), str(pathlib.Path(__file__).parent)],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    print(f"peak memory of our two eroders: {float(peak):.2f} DEM-sized float64 arrays beyond the input")


if __name__ == "__main__":
    main()
