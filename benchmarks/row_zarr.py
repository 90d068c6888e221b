"""Chunked Zarr streaming of 8193^2 (chunks of 2048) against generating in memory and writing
once. Goal: at most 1.25x."""

from __future__ import annotations

import tempfile
from pathlib import Path

from _rows import interleaved, row, threads

import anisoterrain as at
from anisoterrain.generation.chunked import write_chunked
from anisoterrain.io import write_dem


def run(quick: bool) -> dict:
    n, chunk = (4097, 1024) if quick else (8193, 2048)
    model = at.FBS(0.7)
    with tempfile.TemporaryDirectory() as folder:
        streamed, whole = Path(folder) / "streamed.zarr", Path(folder) / "whole.zarr"

        def in_memory():
            write_dem(whole, at.generate(model, n, seed=1, threads=threads()), force=True)

        times = interleaved(
            {
                "ours": lambda: write_chunked(
                    model, n, streamed, seed=1, chunks=chunk, threads=threads(), progress=False, force=True
                ),
                "baseline": in_memory,
            },
            2 if quick else 3,
        )
    return row(f"chunked Zarr {n}^2 (chunks of {chunk})", "generating in memory and writing the Zarr once", 1.25, times)
