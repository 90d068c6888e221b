"""Refinement speed and memory, ratios measured in one run.

1. Time: refining a 1025^2 coarse DEM by 8 (to 8200^2, block means) against generating an
   8193^2 FBS (the same MPD, in memory, float32). Goal: within 3x.
2. Memory: a 4097^2 coarse DEM refined by 4 (to 16388^2) chunked on Dask and streamed to a
   Zarr store, in a fresh subprocess: peak RSS. Goal: under 1.5 GB.

    python benchmarks/bench_refine.py [--coarse 1025] [--factor 8] [--big 4097] [--skip-memory]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time

import anisoterrain as at


def timed(fn):
    start = time.perf_counter()
    result = fn()
    return time.perf_counter() - start, result


def speed(coarse_size, factor):
    fine = (coarse_size - 1) * factor + 1
    coarse = at.generate(at.FBS(0.5, sigma=200.0), coarse_size, seed=1, pixel_size=30.0, dtype="float64")
    t_gen, _ = timed(lambda: at.generate(at.FBS(0.5), fine, seed=2))
    t_ref, out = timed(lambda: at.refine(coarse, factor, seed=3))
    print(f"generate FBS {fine}^2:                  {t_gen:7.2f} s")
    print(
        f"refine {coarse_size}^2 by {factor} to {out.shape[0]}x{out.shape[1]}: {t_ref:7.2f} s  ({t_ref / t_gen:.2f}x generate; goal <= 3x)"
    )


_CHILD = """
import resource, sys, tempfile, time, pathlib
import anisoterrain as at
from anisoterrain.cli import main
size, factor = int(sys.argv[1]), int(sys.argv[2])
tmp = pathlib.Path(tempfile.mkdtemp())
from anisoterrain.io import write_dem
write_dem(tmp / "coarse.tif", at.generate(at.FBS(0.5, sigma=200.0), size, seed=1, pixel_size=30.0), crs="EPSG:32633")
start = time.perf_counter()
try:
    main(["refine", str(tmp / "coarse.tif"), "--factor", str(factor), "--chunk", "2048", "-q", "-o", str(tmp / "fine.zarr")])
except SystemExit as done:
    assert done.code == 0, done.code
print(time.perf_counter() - start, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20)
"""


def memory(size, factor):
    out = subprocess.run(
        [sys.executable, "-c", _CHILD, str(size), str(factor)], capture_output=True, text=True, check=True
    )
    seconds, peak_gib = (float(v) for v in out.stdout.split())
    print(
        f"refine {size}^2 by {factor} chunked to Zarr: {seconds:7.1f} s, peak RSS {peak_gib:.2f} GiB (goal < 1.5 GB = 1.40 GiB)"
    )


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--coarse", type=int, default=1025)
    parser.add_argument("--factor", type=int, default=8)
    parser.add_argument("--big", type=int, default=4097)
    parser.add_argument("--skip-memory", action="store_true")
    args = parser.parse_args()
    speed(args.coarse, args.factor)
    if not args.skip_memory:
        memory(args.big, 4)


if __name__ == "__main__":
    main()
