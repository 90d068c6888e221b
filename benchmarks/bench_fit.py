"""Speed and accuracy of ``anisoterrain.fit``, in one run.

Speed (the goal: ``fit`` of a 1025^2 DEM under 2 s): the best of three runs of ``fit`` with
its default 3 x 3 block standard errors, without them (``blocks=0``), and the measurement it
starts from (``directional_hurst`` at the same 36 azimuths), printed as seconds and as ratios
to that measurement.

Accuracy (``--accuracy``, the tables of docs/fit.md): 20 exact CFBS (Hx 0.3, Hy 0.7, azimuth
30 deg, rho 0; Davies-Harte, ``method="exact"``) and the same model's 20 MPD terrains at 1025^2:
mean and standard deviation over the seeds of the fitted hx, hy and azimuth, and the mean block
standard error beside the spread over seeds; 5 exact isotropic FBS (Stein, H 0.5): hy - hx
against its block standard error.

Run: ``.venv/bin/python benchmarks/bench_fit.py [--accuracy] [--seeds 20]``
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

import anisoterrain as at
from anisoterrain.analysis import directional_hurst

TRUTH = at.CFBS(0.3, 0.7, azimuth=30.0)


def best_time(function, repeats=3):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return min(times)


def speed(size=1025):
    dem = at.generate(TRUTH, size, seed=1, method="exact")
    azimuths = np.arange(36) * 5.0
    at.fit(dem, blocks=0)  # warm up
    measure = best_time(lambda: directional_hurst(dem, directions=azimuths))
    bare = best_time(lambda: at.fit(dem, blocks=0))
    full = best_time(lambda: at.fit(dem))
    print(f"{size}^2 exact CFBS, 36 azimuths, default lags (best of 3)")
    print(f"  directional_hurst alone     {measure:7.3f} s")
    print(f"  fit, blocks=0               {bare:7.3f} s  ({bare / measure:5.1f} x the measurement)")
    print(f"  fit, 3 x 3 block errors     {full:7.3f} s  ({full / measure:5.1f} x the measurement)")
    print(f"  goal: fit of {size}^2 under 2 s: {'met' if full < 2.0 else 'MISSED'}")


def _circular_offset(angles, truth, period=180.0):
    return (np.asarray(angles) - truth + period / 2) % period - period / 2


def recovery(method, seeds, size=1025):
    rows, errors = [], []
    start = time.perf_counter()
    for seed in range(seeds):
        dem = at.generate(TRUTH, size, seed=seed, method=method)
        r = at.fit(dem)
        m = r.model
        rows.append((m.hx, m.hy, m.azimuth))
        errors.append((r.stderr["hx"], r.stderr["hy"], r.stderr["azimuth"]))
    rows, errors = np.array(rows), np.array(errors)
    rows[:, 2] = 30.0 + _circular_offset(rows[:, 2], 30.0)
    mean, sd = rows.mean(axis=0), rows.std(axis=0, ddof=1)
    print(f"\n{seeds} {method} CFBS(0.3, 0.7, azimuth 30) at {size}^2 ({time.perf_counter() - start:.0f} s)")
    print(f"  {'':8} {'truth':>7} {'mean':>8} {'sd':>7} {'mean-truth':>11} {'se of mean':>10} {'block se':>9}")
    for k, (name, truth) in enumerate((("hx", 0.3), ("hy", 0.7), ("azimuth", 30.0))):
        print(
            f"  {name:8} {truth:7.3f} {mean[k]:8.4f} {sd[k]:7.4f} {mean[k] - truth:+11.4f} "
            f"{sd[k] / math.sqrt(seeds):10.4f} {errors[:, k].mean():9.4f}"
        )
    return rows


def isotropic(seeds, size=1025):
    print(f"\n{seeds} exact isotropic FBS(0.5) (Stein) at {size}^2, fitted as CFBS and as FBS")
    print(f"  {'seed':>4} {'hx':>7} {'hy':>7} {'hy-hx':>7} {'se(hy-hx)':>9} {'fbs H':>7} {'se':>6}")
    for seed in range(seeds):
        dem = at.generate(at.FBS(0.5), size, seed=seed, method="stein")
        c, f = at.fit(dem, "cfbs"), at.fit(dem, "fbs")
        se = math.hypot(c.stderr["hx"], c.stderr["hy"])
        print(
            f"  {seed:4d} {c.model.hx:7.3f} {c.model.hy:7.3f} {c.model.hy - c.model.hx:7.3f} {se:9.3f} "
            f"{f.model.hurst:7.3f} {f.stderr['hurst']:6.3f}"
        )


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--accuracy", action="store_true", help="also the recovery tables of docs/fit.md")
    parser.add_argument("--seeds", type=int, default=20)
    args = parser.parse_args()
    speed()
    if args.accuracy:
        recovery("exact", args.seeds)
        recovery("mpd", args.seeds)
        isotropic(5)


if __name__ == "__main__":
    main()
