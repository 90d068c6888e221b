"""Seamless tiles: a grid of terrains that share their edge rows and columns exactly.

Tile (i, j) of a grid of tiles of T x T points is the window
``(i (T - 1), j (T - 1), T, T)`` of one world, so neighbouring tiles share a row or column
of identical nodes (the layout game engines expect: Unity's 2^n + 1 sizes, Unreal's 1009,
2017, 4033, 8129).
"""

from __future__ import annotations

import json

import numpy as np

from .generate import generate

__all__ = ["UNREAL_SIZES", "mosaic_shape", "tile_windows", "write_tiles"]

#: Unreal Engine's recommended landscape sizes (points per side).
UNREAL_SIZES = (1009, 2017, 4033, 8129)

#: Formats that quantise heights: every tile of a mosaic must use the same height range, or
#: the counts differ at the seams (game engines import them with one scale for all tiles).
QUANTISED = ("png", "r16")

#: The name of the index file beside the tiles.
INDEX = "index.json"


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


def mosaic_shape(tile, grid):
    """(rows, cols) of the whole mosaic of a ``grid`` of ``tile``-point tiles (shared edges)."""
    rows, cols = (int(v) for v in grid)
    return rows * (tile - 1) + 1, cols * (tile - 1) + 1


def write_tiles(
    model,
    out_dir,
    *,
    tile,
    grid,
    seed,
    fmt="tif",
    force=False,
    progress=False,
    pixel_size=2.0,
    write_options=None,
    **kwargs,
):
    """Write a grid of seamless tiles and ``index.json`` describing their placement.

    The tiles and the index land together (:func:`anisoterrain.io.atomic_folder`): a failure
    part way (an error, an interrupt) leaves no tile, no index and no temporary file.

    Parameters
    ----------
    model : Model
    out_dir : path
        Folder for ``tile_R_C.EXT`` files (R, C: the grid position) and ``index.json``; its
        parent must exist. Other files in it are left alone.
    tile : int
        Points per tile side.
    grid : (rows, cols)
    seed : int
    fmt : str
        Extension of the tile files (any format of :mod:`anisoterrain.io`).
    force : bool
        Replace existing tiles and index; otherwise they raise :class:`FileExistsError` before
        any work.
    progress : bool
        A progress bar on stderr.
    pixel_size : float
        Point spacing in meters.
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
    from .io import atomic_folder, format_for

    if kwargs.pop("relief", None) is not None:
        raise ValueError("relief rescales each tile by its own range and would break the seams; scale sigma instead")
    windows = tile_windows(tile, grid)
    ext = fmt.lstrip(".")
    format_for(f"tile.{ext}")
    names = {position: f"tile_{position[0]}_{position[1]}.{ext}" for position in windows}
    shape = mosaic_shape(tile, grid)

    def part(window):
        return generate(model, shape, seed=seed, window=window, pixel_size=pixel_size, **kwargs)

    options = dict(write_options or {})
    quantised = ext.lower() in QUANTISED
    with atomic_folder(out_dir, names=[*names.values(), INDEX], force=force) as stage:
        with _progress_bar((2 if quantised else 1) * len(windows), progress) as bar:
            if quantised:
                options["height_range"] = _height_range(part, windows.values(), bar)
            entries, attrs = _write_parts(stage, part, windows, names, options, bar)
        index = _index(tile, grid, shape, pixel_size, seed, options.get("height_range"), attrs, entries)
        (stage / INDEX).write_text(json.dumps(index, indent=1))
    return index


def _progress_bar(total, progress):
    import sys

    from tqdm.auto import tqdm

    return tqdm(total=total, desc="tiles", unit="tile", file=sys.stderr, disable=not progress, leave=False)


def _height_range(part, windows, bar):
    """The mosaic's (lowest, highest) height, one tile at a time: every quantised tile shares it."""
    lo, hi = np.inf, -np.inf
    for window in windows:
        values = part(window).values
        lo, hi = min(lo, float(np.nanmin(values))), max(hi, float(np.nanmax(values)))
        bar.update(1)
    return lo, hi


def _write_parts(folder, part, windows, names, options, bar):
    """Generate and write each tile into ``folder``; (index entries, the generation attrs)."""
    from .io import write_dem

    entries, dem = [], None
    for (i, j), window in windows.items():
        dem = part(window)
        write_dem(folder / names[(i, j)], dem, **options)
        entries.append(_entry(names[(i, j)], i, j, window, dem))
        bar.update(1)
    return entries, {k: v for k, v in dem.attrs.items() if k != "window"}


def _entry(name, i, j, window, dem):
    """The index entry of tile (i, j)."""
    return {
        "file": name,
        "row": i,
        "col": j,
        "pixel_offset": [window[0], window[1]],
        "origin_m": [float(dem.x[0]), float(dem.y[0])],
        "size": [window[2], window[3]],
    }


def _index(tile, grid, shape, pixel_size, seed, height_range, attrs, entries):
    """The contents of ``index.json``."""
    return {
        "tile": tile,
        "height_range": list(height_range) if height_range is not None else None,
        "grid": [int(v) for v in grid],
        "overlap": 1,
        "mosaic_shape": list(shape),
        "pixel_size": float(pixel_size),
        "seed": int(seed),
        "generation": attrs,
        "tiles": entries,
    }
