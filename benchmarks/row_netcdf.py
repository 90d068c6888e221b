"""Writing an 8193^2 float32 DEM to NetCDF against generating it. Goal: at most 3x."""

from __future__ import annotations

import tempfile
from pathlib import Path

from _rows import interleaved, row, threads

import anisoterrain as at
from anisoterrain.io import write_dem


def run(quick: bool) -> dict:
    n = 4097 if quick else 8193
    model = at.FBS(0.7)
    dem = at.generate(model, n, seed=1)
    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder) / "dem.nc"
        times = interleaved(
            {
                "ours": lambda: write_dem(out, dem, force=True),
                "baseline": lambda: at.generate(model, n, seed=1, threads=threads()),
            },
            2 if quick else 3,
        )
        size = out.stat().st_size
    return row(
        f"NetCDF write {n}^2 float32",
        "generating the same DEM",
        3.0,
        times,
        extra={"file MB": size / 1e6, "MB/s": [dem.values.nbytes / 1e6 / s for s in times["ours"]]},
    )
