"""The directional H of a 1025^2 DEM (24 azimuths) against a lean NumPy directional estimator of the same
statistic, the variogram (the default moment): the mean squared increment over the same lag vectors by
array slices (no masks), then half the log-log slope per direction. Goal: at least 20x faster."""

from __future__ import annotations

import numpy as np
from _rows import interleaved, row, threads

import anisoterrain as at
from anisoterrain.analysis import directional_hurst


def lean_directional_hurst(z, lag_vectors):
    """H per direction: half the slope of log mean (z(x + h) - z(x))^2 against log |h| over its lags."""
    rows, cols = z.shape
    out = []
    for vectors in lag_vectors:
        means, lengths = [], []
        for dx, dy in vectors:
            dx, dy = int(dx), int(dy)
            a = z[max(0, -dy) : rows - max(0, dy), max(0, -dx) : cols - max(0, dx)]
            b = z[max(0, dy) : rows + min(0, dy), max(0, dx) : cols + min(0, dx)]
            means.append(np.square(b - a).mean())
            lengths.append(np.hypot(dx, dy))
        out.append(np.polyfit(np.log(lengths), np.log(means), 1)[0] / 2)
    return np.array(out)


def run(quick: bool) -> dict:
    dem = at.generate(at.CFBS(0.3, 0.6, rho=0.8), 1025, seed=1)
    z = dem.values
    vectors = directional_hurst(dem).lag_vectors
    times = interleaved(
        {
            "ours": lambda: directional_hurst(dem, threads=threads()),
            "baseline": lambda: lean_directional_hurst(z, vectors),
        },
        3 if quick else 7,
    )
    return row(
        "directional H 1025^2, 24 azimuths",
        "a lean NumPy directional variogram over the same lags (no masks)",
        20.0,
        times,
        better="higher",
    )
