"""AFBF 1024^2 with 64 and 500 bands against PyAFBF 0.2.9 as it ships, on the same model (a step
Hurst function: 0.2 within 22.5 deg of the x axis, 0.7 elsewhere). Goal: at least 30x faster."""

from __future__ import annotations

import math

import numpy as np
from _rows import interleaved, row, threads

import anisoterrain as at


def pyafbf(n, bands, seed=0):
    """One PyAFBF turning-band simulation of n^2 (its draws from a seeded Generator)."""
    import afbf
    import afbf.Classes.PeriodicFunction as periodic
    import afbf.Classes.RandomProcess as process

    rng = np.random.default_rng(seed)
    process.randn = lambda *shape: rng.standard_normal(shape)
    periodic.rand = lambda *shape: rng.random(shape) if shape else rng.random()
    hurst = afbf.perfunction("step", 2)
    hurst.ChangeParameters(np.array([[0.7, 0.2]]), np.array([[-math.pi / 8, math.pi / 8]]))
    topo = afbf.perfunction("step-constant")
    topo.ChangeParameters(np.array([[1.0]]), np.zeros(topo.finter.shape))
    field = afbf.tbfield("afbf", topo, hurst, bands)
    field.Simulate(afbf.coordinates(n))
    return field


def run(quick: bool) -> list:
    n = 512 if quick else 1024
    out = []
    for bands in (64, 500):
        model = at.AFBF(hurst={"shape": "step", "inside": 0.2, "outside": 0.7, "center": 0, "width": 45}, bands=bands)
        times = interleaved(
            {
                "ours": lambda model=model: at.generate(model, n, seed=1, threads=threads()),
                "baseline": lambda bands=bands: pyafbf(n, bands),
            },
            2 if quick else 3,
        )
        out.append(row(f"AFBF {n}^2, {bands} bands", "PyAFBF 0.2.9 on the same model", 30.0, times, better="higher"))
    return out
