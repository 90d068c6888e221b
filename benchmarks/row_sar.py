"""SAR 2049^2, broadside and look azimuth 120, against the bare per-node NumPy brightness
(gradient, local incidence, Muhleman's backscatter law). Goal: at most 2x. Whatever
``anisoterrain.sar.simulate`` is when the row runs is what it measures."""

from __future__ import annotations

import numpy as np
from _rows import interleaved, row

import anisoterrain as at
from anisoterrain.sar import muhleman, simulate


def per_node_brightness(z, pixel, incidence=35.0, altitude=700e3):
    """Gradient, local incidence and sigma0 per node: the floor of per-node NumPy work."""
    zy, zx = np.gradient(z, pixel)
    rows = z.shape[0]
    g = altitude * np.tan(np.radians(incidence)) + (np.arange(rows) - rows / 2)[:, None] * pixel
    phi = np.arctan2(g, altitude - z)
    cos_local = (zy * np.sin(phi) + np.cos(phi)) / np.sqrt(1 + zx * zx + zy * zy)
    return muhleman(np.arccos(np.clip(cos_local, -1, 1)))


def run(quick: bool) -> list:
    n, pixel = (1025 if quick else 2049), 2.0
    model = at.CFBS(0.4, 0.8, rho=0.8, p=0.25, azimuth=20.0)
    dem = at.generate(model, n, seed=1, pixel_size=pixel, relief=0.035 * n * pixel)
    z = dem.values.astype(np.float64)
    times = interleaved(
        {
            "broadside": lambda: simulate(dem, looks=4, seed=1),
            "oblique": lambda: simulate(dem, looks=4, seed=1, look_azimuth=120.0),
            "baseline": lambda: per_node_brightness(z, pixel),
        },
        2 if quick else 3,
    )
    baseline = "NumPy per-node brightness (gradient, local incidence, backscatter law)"
    return [
        row(
            f"SAR {n}^2, broadside, 4 looks", baseline, 2.0, {"ours": times["broadside"], "baseline": times["baseline"]}
        ),
        row(f"SAR {n}^2, look azimuth 120", baseline, 2.0, {"ours": times["oblique"], "baseline": times["baseline"]}),
    ]
