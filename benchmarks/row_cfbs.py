"""CFBS 8193^2 float32 at azimuth 30 against a fresh ``np.full`` of the output. Goal: at most 4x."""

from __future__ import annotations

import numpy as np
from _rows import interleaved, row, threads

import anisoterrain as at


def run(quick: bool) -> dict:
    n = 4097 if quick else 8193
    model = at.CFBS(0.4, 0.8, azimuth=30)
    times = interleaved(
        {
            "ours": lambda: at.generate(model, n, seed=1, threads=threads()),
            "baseline": lambda: np.full((n, n), 1.0, dtype=np.float32),
        },
        3 if quick else 5,
    )
    return row(f"CFBS {n}^2 float32 at azimuth 30", "a fresh np.full of the output", 4.0, times)
