"""The paper's reproduction at its settings: 20 seeds x 4 DEMs at 1024^2, 24 directions.

Goal: under 60 s on this 2-core machine (the comparison runs are extra and timed apart).

    python benchmarks/bench_reproduce.py [--seeds 20] [--size 1024]
"""

from __future__ import annotations

import argparse
import time

from anisoterrain.workflows.reproduce import PAPER_EXPERIMENTS, comparison_experiments, measure


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--size", type=int, default=1024)
    args = parser.parse_args()
    seeds = list(range(args.seeds))
    measure(PAPER_EXPERIMENTS[0], [0], size=65)  # warm up imports and caches
    for title, experiments in (("DEM1-DEM4", PAPER_EXPERIMENTS), ("comparisons", comparison_experiments())):
        start = time.perf_counter()
        for exp in experiments:
            t = time.perf_counter()
            m = measure(exp, seeds, size=args.size)
            print(f"  {exp.name:22} V = {m.V.mean():.3f} +- {m.V.std(ddof=1):.3f}   {time.perf_counter() - t:6.1f} s")
        elapsed = time.perf_counter() - start
        print(
            f"{title}: {len(experiments)} x {args.seeds} seeds at {args.size}^2 in {elapsed:.1f} s"
            + (f" (goal < 60 s: {'met' if elapsed < 60 else 'NOT met'})" if title == "DEM1-DEM4" else "")
        )


if __name__ == "__main__":
    main()
