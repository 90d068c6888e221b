"""Speed of generate like: an AFBF like against a CFBS like of the same DEM, in one process.

The 1 m LiDAR DEM that the ``lidar`` package ships (400 x 400). Each round times ``generate_like(dem,
"cfbs")`` and ``generate_like(dem, "afbf")`` (the fit and the generation, fourier method, default trend
and height distribution) one after the other, so both see the same machine load; the ratio of each
round's two times is reported, with its median over the rounds. Goal: the AFBF like at most 3 times the
CFBS like (the median ratio).

Run: ``.venv/bin/python benchmarks/bench_like.py [--rounds N]``
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

import anisoterrain as at
from anisoterrain.grid import as_grid

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from real_dems import lidar_dem_path


def timed(grid, model, seed):
    """Seconds of one like of ``grid`` with ``model`` forced."""
    start = time.perf_counter()
    at.generate_like(grid, model, seed=seed)
    return time.perf_counter() - start


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    grid = as_grid(lidar_dem_path())
    at.generate_like(grid, "fbs", seed=0)  # imports and caches warmed up
    ratios = []
    for k in range(args.rounds):
        cfbs, afbf = timed(grid, "cfbs", k), timed(grid, "afbf", k)
        ratios.append(afbf / cfbs)
        print(f"round {k}: cfbs like {cfbs:.2f} s, afbf like {afbf:.2f} s, ratio {afbf / cfbs:.2f}")
    median = float(np.median(ratios))
    print(f"median ratio afbf / cfbs: {median:.2f} (goal <= 3): {'met' if median <= 3 else 'NOT met'}")


if __name__ == "__main__":
    main()
