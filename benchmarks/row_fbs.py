"""FBS 8193^2 float32 (triangle net) against a fresh ``np.full`` of the output: stream 2, with
stream 1 timed in the same rounds. Goal: at most 6x."""

from __future__ import annotations

import numpy as np
from _rows import interleaved, ratio_samples, row, threads

import anisoterrain as at


def run(quick: bool) -> dict:
    n = 4097 if quick else 8193
    model = at.FBS(0.7)
    times = interleaved(
        {
            "ours": lambda: at.generate(model, n, seed=1, stream=2, threads=threads()),
            "baseline": lambda: np.full((n, n), 1.0, dtype=np.float32),
            "stream1": lambda: at.generate(model, n, seed=1, stream=1, threads=threads()),
        },
        3 if quick else 5,
    )
    return row(
        f"FBS {n}^2 float32, triangle net, stream 2",
        "a fresh np.full of the output",
        6.0,
        times,
        extra={"stream 1 x np.full": ratio_samples(times["stream1"], times["baseline"])},
    )
