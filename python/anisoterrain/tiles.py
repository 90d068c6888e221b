"""Seamless tiles: a grid of terrains that share their edge rows and columns exactly.

Tile (i, j) of a grid of tiles of T x T points is the window
``(i (T - 1), j (T - 1), T, T)`` of one world, so neighbouring tiles share a row or column
of identical nodes (the layout game engines expect: Unity's 2^n + 1 sizes, Unreal's 1009,
2017, 4033, 8129).
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

import numpy as np

from .generate import generate

__all__ = ["tile_windows", "write_tiles", "UNREAL_SIZES"]

#: Unreal Engine's recommended landscape sizes (points per side).
UNREAL_SIZES = (1009, 2017, 4033, 8129)

#: Formats that quantise heights: every tile of a mosaic must use the same height range, or
#: the counts differ at the seams (game engines import them with one scale for all tiles).
QUANTISED = ("png", "r16")


def tile_windows(tile, grid):
    """{(i, j): (row0, col0, rows, cols)} for a ``grid`` = (rows, cols) of ``tile``-point tiles."""
    tile = int(tile)
    if tile < 2:
        raise ValueError(f"tile must be at least 2 points, got {tile}")
    rows, cols = (int(v) for v in grid)
    if rows < 1 or cols < 1:
        raise ValueError(f"grid must be at least 1x1, got {grid!r}")
    step = tile - 1
    return {(i, j): (i * step, j * step, tile, tile) for i in range(rows) for j in range(cols)}


def write_tiles(model, out_dir, *, tile, grid, seed, fmt="tif", force=False, progress=False, pixel_size=2.0, write_options=None, **kwargs):
    """Write a grid of seamless tiles and ``index.json`` describing their placement.

    Parameters
    ----------
    model : Model
    out_dir : path
        Folder for ``tile_R_C.EXT`` files (R, C: the grid position) and ``index.json``.
    tile : int
        Points per tile side.
    grid : (rows, cols)
    fmt : str
        Extension of the tile files (any format of :mod:`anisoterrain.io`).
    write_options : dict, optional
        Passed to :func:`anisoterrain.io.write_dem` (e.g. ``crs``).
    kwargs
        Keywords of :func:`anisoterrain.generate` (method, net, relief is not allowed: a
        per-tile rescaling would break the seams; give ``world_scale`` or let it default to
        the whole mosaic's).

    Returns
    -------
    dict
        The index.
    """
    import sys

    from tqdm.auto import tqdm

    from .io import format_for, write_dem

    if kwargs.get("relief") is not None:
        raise ValueError("relief rescales each tile by its own range and would break the seams; scale sigma instead")
    kwargs.pop("relief", None)
    windows = tile_windows(tile, grid)
    rows, cols = (int(v) for v in grid)
    shape = (rows * (tile - 1) + 1, cols * (tile - 1) + 1)
    out = Path(out_dir)
    ext = fmt.lstrip(".")
    format_for(f"tile.{ext}")
    index_path = out / "index.json"
    if index_path.exists() and not force:
        raise FileExistsError(f"{index_path} exists (use --force to overwrite)")
    out.mkdir(parents=True, exist_ok=True)
    options = dict(write_options or {})
    quantised = ext.lower() in QUANTISED
    entries = []
    passes = 2 if quantised else 1
    with tqdm(total=passes * len(windows), desc="tiles", unit="tile", file=sys.stderr, disable=not progress, leave=False) as bar:
        if quantised:
            # First pass: the mosaic's height range, shared by every tile's counts.
            lo, hi = np.inf, -np.inf
            for window in windows.values():
                part = generate(model, shape, seed=seed, window=window, pixel_size=pixel_size, **kwargs).values
                lo, hi = min(lo, float(np.nanmin(part))), max(hi, float(np.nanmax(part)))
                bar.update(1)
            options["height_range"] = (lo, hi)
        for (i, j), window in windows.items():
            dem = generate(model, shape, seed=seed, window=window, pixel_size=pixel_size, **kwargs)
            name = f"tile_{i}_{j}.{ext}"
            write_dem(out / name, dem, force=force, **options)
            entries.append(
                {
                    "file": name,
                    "row": i,
                    "col": j,
                    "pixel_offset": [window[0], window[1]],
                    "origin_m": [float(dem.x[0]), float(dem.y[0])],
                    "size": [tile, tile],
                }
            )
            bar.update(1)
    index = {
        "tile": tile,
        "height_range": list(options["height_range"]) if quantised else None,
        "grid": [rows, cols],
        "overlap": 1,
        "mosaic_shape": list(shape),
        "pixel_size": float(pixel_size),
        "seed": int(seed),
        "generation": {k: v for k, v in dem.attrs.items() if k not in ("window",)},
        "tiles": entries,
    }
    fd, tmp = tempfile.mkstemp(dir=out, prefix=".index-", suffix=".json")
    with os.fdopen(fd, "w") as handle:
        json.dump(index, handle, indent=1)
    os.replace(tmp, index_path)
    return index
