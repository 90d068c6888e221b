"""Speed of the directional estimator against the NumPy a user would write, in one process.

The row of ``make bench``: ``directional_hurst`` on a 1025 x 1025 float32 terrain (the paper's 24
azimuths, default lattice lags, the default moment: the variogram) against a lean NumPy directional
variogram over the same lag vectors: per lag, the two overlapping slices, ``np.square(b - a).mean()``,
no masks, then a ``np.polyfit`` of log mean on log lag per direction, halved. Both give H; the runs are interleaved and the
ratio (NumPy time / estimator time) is reported as min / median / max over the rounds. Goal: the
estimator at least 20x faster.

Run: ``.venv/bin/python benchmarks/bench_estimator.py [--size 1025] [--rounds 7]``
"""

from __future__ import annotations

import argparse
import time

import numpy as np

GOAL = 20.0


def lean_numpy_hurst(values, lag_vectors, lengths):
    """H per direction as a user would write it: slices, mean of squares, a log-log line per direction
    (its slope is 2 H)."""
    rows, cols = values.shape
    hurst = []
    for vectors, lags in zip(lag_vectors, lengths):
        means = []
        for dx, dy in vectors:
            a = values[max(0, -dy) : rows - max(0, dy), max(0, -dx) : cols - max(0, dx)]
            b = values[max(0, dy) : rows + min(0, dy), max(0, dx) : cols + min(0, dx)]
            means.append(np.square(b - a).mean())
        hurst.append(np.polyfit(np.log(lags), np.log(means), 1)[0] / 2)
    return np.array(hurst)


def measure(size=1025, rounds=7):
    """(ratio min, median, max, the estimator's median seconds, NumPy's median seconds)."""
    import anisoterrain as at
    from anisoterrain.analysis import directional_hurst

    dem = at.generate(at.CFBS(0.3, 0.6, rho=0.8), size, seed=1)  # float32, the generator's default
    result = directional_hurst(dem)
    half = len(result.azimuth) // 2  # theta and theta + 180 share their pairs: the user measures one
    vectors = [np.asarray(v, dtype=np.int64) for v in result.lag_vectors[:half]]
    lengths = [np.asarray(l) for l in result.lags[:half]]
    lean = lean_numpy_hurst(dem.values, vectors, lengths)
    if not np.allclose(lean, result.hurst[:half], atol=1e-6):  # the same statistic, or no comparison
        raise AssertionError(f"lean NumPy H {lean} differs from the estimator's {result.hurst[:half]}")
    ours, theirs = [], []
    for _ in range(rounds):
        start = time.perf_counter()
        lean_numpy_hurst(dem.values, vectors, lengths)
        theirs.append(time.perf_counter() - start)
        start = time.perf_counter()
        directional_hurst(dem)
        ours.append(time.perf_counter() - start)
    ratios = np.array(theirs) / np.array(ours)
    return (
        float(ratios.min()),
        float(np.median(ratios)),
        float(ratios.max()),
        float(np.median(ours)),
        float(np.median(theirs)),
    )


def ratio(size=1025, rounds=7):
    """(median ratio, min, median, max) for the bench harness."""
    low, median, high, _, _ = measure(size, rounds)
    return median, low, median, high


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--size", type=int, default=1025)
    parser.add_argument("--rounds", type=int, default=7)
    args = parser.parse_args(argv)
    low, median, high, ours, theirs = measure(args.size, args.rounds)
    print(
        f"directional H {args.size}^2 | lean NumPy | >= {GOAL:g}x faster | {median:.1f}x (min {low:.1f}, max "
        f"{high:.1f}; {ours * 1e3:.1f} ms against {theirs * 1e3:.1f} ms) | {'met' if median >= GOAL else 'missed'}"
    )


if __name__ == "__main__":
    main()
