"""Seamless tiles: a grid of terrains that share their edge rows and columns exactly.

Tile (i, j) of a grid of tiles of T x T points is the window
``(i (T - 1), j (T - 1), T, T)`` of one world, so neighbouring tiles share a row or column
of identical nodes (the layout game engines expect: Unity's 2^n + 1 sizes, Unreal's 1009,
2017, 4033, 8129).
"""

from __future__ import annotations

import dataclasses
import json
import re
from pathlib import Path

import numpy as np

from .._shared.errors import AnisoterrainError
from .._shared.options import Options, refuse_unknown, take
from .terrain import GenerationSpec, generate

__all__ = ["UNREAL_SIZES", "TileSpec", "mosaic_shape", "tile_windows", "write_tiles"]

#: Unreal Engine's recommended landscape sizes (points per side).
UNREAL_SIZES = (1009, 2017, 4033, 8129)

#: Formats that quantise heights: every tile of a mosaic must use the same height range, or
#: the counts differ at the seams (game engines import them with one scale for all tiles).
QUANTISED = ("png", "r16")

#: The name of the index file beside the tiles.
INDEX = "index.json"

#: The fields of a :class:`~anisoterrain.generation.terrain.GenerationSpec` that tiles take as
#: keywords (each tile sets its window; a median slope would rescale each tile alone).
_TILE_FIELDS = tuple(key for key in GenerationSpec.keywords() if key not in ("window", "median_slope"))


def _check_tile(tile):
    tile = int(tile)
    if tile < 2:
        raise AnisoterrainError(f"tile must be at least 2 points, got {tile}")
    return tile


#: Most tiles a mosaic may have (a 64 x 64 grid): each tile is a file and a generation, so a
#: mistyped ``--grid 1000x1000`` would run for days; a larger world is one chunked terrain.
MAX_TILES = 4096

#: Most nodes a whole mosaic may have (2^34, 64 GiB of float32 heights).
MAX_MOSAIC_NODES = 1 << 34


def _check_grid(grid):
    rows, cols = (int(v) for v in grid)
    if rows < 1 or cols < 1:
        raise AnisoterrainError(f"grid must be at least 1x1, got {grid!r}")
    if rows * cols > MAX_TILES:
        raise AnisoterrainError(
            f"grid must have at most {MAX_TILES} tiles, got {rows}x{cols} = {rows * cols}; write a larger world "
            "as one chunked terrain (generate --chunk) or in several runs"
        )
    return rows, cols


def _check_work(tile, grid):
    """Refuse a mosaic of more than :data:`MAX_MOSAIC_NODES` nodes, before any work."""
    rows, cols = mosaic_shape(tile, grid)
    if rows * cols > MAX_MOSAIC_NODES:
        raise AnisoterrainError(
            f"the mosaic must have at most {MAX_MOSAIC_NODES} nodes (2^34), got {rows} x {cols} = {rows * cols:.3g} "
            f"({grid[0]}x{grid[1]} tiles of {tile} points); use fewer or smaller tiles"
        )


def tile_windows(tile, grid):
    """{(i, j): (row0, col0, rows, cols)} for a ``grid`` = (rows, cols) of ``tile``-point tiles."""
    tile = _check_tile(tile)
    rows, cols = _check_grid(grid)
    step = tile - 1
    return {(i, j): (i * step, j * step, tile, tile) for i in range(rows) for j in range(cols)}


@dataclasses.dataclass(frozen=True)
class TileSpec(Options):
    """The layout of a mosaic of seamless tiles (:func:`write_tiles`).

    Parameters
    ----------
    tile : int
        Points per tile side (>= 2); neighbouring tiles share their edge row or column.
    grid : (int, int)
        Tiles per column and per row of the mosaic, ``(rows, cols)``, each >= 1.
    fmt : str
        Extension of the tile files (any format of :mod:`anisoterrain.io`: "tif", "png", ...).
    origin : (float, float), optional
        ``(x, y)`` in meters of the mosaic's south-west node (the centre of its south-west
        pixel: the package's one ``origin``, as in :func:`anisoterrain.io.write_dem` and
        ``--origin``); default (0, 0). GDAL's upper-left corner of the mosaic is
        :func:`anisoterrain.io.upper_left_corner` of it (``upper_left_m`` in the index).

    Examples
    --------
    >>> TileSpec(33, (2, 3), fmt="npy").shape
    (65, 97)
    >>> TileSpec(1, (2, 2))
    Traceback (most recent call last):
    ...
    anisoterrain.AnisoterrainError: tile must be at least 2 points, got 1
    """

    tile: int
    grid: tuple[int, int]
    fmt: str = "tif"
    origin: tuple[float, float] | None = None

    def _check_together(self):
        from ..io import check_origin, format_for

        object.__setattr__(self, "tile", _check_tile(self.tile))
        object.__setattr__(self, "grid", _check_grid(self.grid))
        _check_work(self.tile, self.grid)
        object.__setattr__(self, "fmt", str(self.fmt).lstrip("."))
        format_for(f"tile.{self.fmt}")
        if self.origin is not None:
            object.__setattr__(self, "origin", tuple(check_origin(self.origin)))

    @property
    def shape(self):
        """(rows, cols) of the whole mosaic (shared edges counted once)."""
        return mosaic_shape(self.tile, self.grid)

    def windows(self):
        """{(i, j): (row0, col0, rows, cols)} of every tile."""
        return tile_windows(self.tile, self.grid)


def mosaic_shape(tile, grid):
    """(rows, cols) of the whole mosaic of a ``grid`` of ``tile``-point tiles (shared edges)."""
    rows, cols = (int(v) for v in grid)
    return rows * (tile - 1) + 1, cols * (tile - 1) + 1


def write_tiles(
    model, out_dir, *, seed, tiles=None, spec=None, force=False, progress=False, write_options=None, **keywords
):
    """Write a grid of seamless tiles and ``index.json`` describing their placement.

    The tiles and the index land together (:func:`anisoterrain.io.atomic_folder`): a failure
    part way (an error, an interrupt) leaves no tile, no index and no temporary file.

    Tile rows count from the south: tile ``(0, 0)`` is the south-west one (Unity's terrain
    grid, x east and z north); Unreal's tiled landscape import counts its ``_y`` from the north,
    so each index entry also gives ``row_from_north`` and the ``unreal_name`` suffix
    ``_x{col}_y{row_from_north}``.

    Parameters
    ----------
    model : Model
    out_dir : path
        Folder for ``tile_R_C.EXT`` files (R, C: the grid position, R from the south) and
        ``index.json``; its parent must exist. Other files in it are left alone.
    seed : int
    tiles : TileSpec, optional
        The mosaic: points per ``tile`` side, the ``grid`` (rows, cols) of tiles, the files'
        ``fmt`` and the ``origin``, its south-west node (:class:`TileSpec`); or those
        fields as keywords (``tile=`` and ``grid=`` are then required), not both.
    spec : GenerationSpec, optional
        How the terrain is generated (:class:`~anisoterrain.generation.terrain.GenerationSpec`,
        without ``window``, which each tile sets, and without ``median_slope``, which would
        rescale each tile), or its fields as keywords. Its ``relief`` rescales the heights of
        the whole mosaic to span [0, relief] meters: one scale and offset for every tile, from
        the mosaic's range found by a first pass over the tiles (nothing is written in it), so
        the shared edges stay identical. Give ``world_scale`` or let it default to the whole
        mosaic's.
    force : bool
        Replace existing tiles and index; otherwise they raise :class:`FileExistsError` before
        any work.
    progress : bool
        A progress bar on stderr, counting tiles (and a first one for the mosaic's height range
        when ``relief`` or a 16-bit format needs it).
    write_options : dict, optional
        Passed to :func:`anisoterrain.io.write_dem` (e.g. ``crs``).
    **keywords
        The fields of ``tiles`` and ``spec`` (for a call without those objects), and
        ``threads`` (worker threads of the generator).

    Returns
    -------
    dict
        The index.

    Raises
    ------
    ValueError
        For ``median_slope`` (a per-tile rescaling would break the seams) and bad values.
    """
    from ..io import atomic_folder, check_origin
    from .terrain import relief_from_range

    if keywords.get("median_slope") is not None or getattr(spec, "median_slope", None) is not None:
        raise AnisoterrainError(
            "median_slope is not available for tiles (it would rescale each tile); give relief instead"
        )
    keywords.pop("median_slope", None)
    tiles = take(TileSpec, tiles, keywords, name="tiles", function="write_tiles")
    spec = take(GenerationSpec, spec, keywords, name="spec", function="write_tiles", only=_TILE_FIELDS)
    if spec.window is not None:
        raise AnisoterrainError(f"window must be None for tiles (each tile is a window), got {spec.window!r}")
    threads = keywords.pop("threads", None)
    refuse_unknown("write_tiles", keywords)
    windows = tiles.windows()
    names = {position: f"tile_{position[0]}_{position[1]}.{tiles.fmt}" for position in windows}
    shape = tiles.shape
    offset = check_origin(tiles.origin)

    raw = _tile_source(model, shape, seed, spec.replace(relief=None), threads)

    options = dict(write_options or {})
    if "origin" in options:
        raise AnisoterrainError(
            f"write_options must not hold origin (give the tiles' origin), got origin={options['origin']!r}"
        )
    quantised = tiles.fmt.lower() in QUANTISED
    with atomic_folder(out_dir, names=[*names.values(), INDEX], force=force, stale=_old_tiles(out_dir)) as stage:
        transform, height_range = None, None
        if quantised or spec.relief is not None:
            with _progress_bar(len(windows), progress, "height range") as bar:
                lo, hi = _height_range(raw, windows.values(), bar)
            if spec.relief is not None:
                transform = relief_from_range(lo, hi, spec.relief)
            # The transform is monotone: the transformed extremes are those of the tiles, bit for bit.
            height_range = _rescaled((lo, hi), spec.dtype, transform)
        if quantised:
            options["height_range"] = height_range

        def part(window):
            dem = raw(window)
            if transform is not None:
                _rescale(dem, transform, spec.relief)
            return dem

        with _progress_bar(len(windows), progress, "tiles") as bar:
            entries, attrs = _write_parts(stage, part, windows, names, (offset, options), bar)
        index = _index(tiles, spec.pixel_size, seed, height_range, attrs, entries, offset)
        (stage / INDEX).write_text(json.dumps(index, indent=1))
    return index


def _tile_source(model, shape, seed, spec, threads):
    """``raw(window)``: the tile of the mosaic at ``window`` as generated (the mosaic's relief is
    applied later). A periodic mosaic is one field on the torus, synthesised whole: it is made
    once here and each tile is cut from it (the same bits as ``generate(window=...)``, which
    would synthesise the torus again for every tile); any other method draws each tile alone."""
    if spec.method != "periodic":
        return lambda window: generate(model, shape, seed=seed, spec=spec.replace(window=window), threads=threads)
    whole = generate(model, shape, seed=seed, spec=spec, threads=threads)

    def cut(window):
        row0, col0, rows, cols = window
        tile = whole[row0 : row0 + rows, col0 : col0 + cols].copy()
        tile.attrs["window"] = list(window)
        return tile

    return cut


#: The names of a set's tiles and their sidecars (``tile_ROW_COL.EXT``, ``tile_ROW_COL.EXT.json``).
_TILE_NAME = re.compile(r"tile_\d+_\d+\.\w+(\.json)?")


def _old_tiles(out_dir):
    """The tiles of an earlier set in ``out_dir``: replaced by the new set, those it does not
    write again removed (a smaller grid leaves no stale tile behind)."""
    folder = Path(out_dir)
    if not folder.is_dir():
        return []
    return sorted(entry.name for entry in folder.iterdir() if _TILE_NAME.fullmatch(entry.name))


def _rescaled(extremes, dtype, transform):
    """The ``(lo, hi)`` heights after the relief ``transform`` in the tiles' dtype (or as is)."""
    from .terrain import apply_relief

    if transform is None:
        return float(extremes[0]), float(extremes[1])
    values = np.array(extremes, dtype=dtype)
    apply_relief(values, *transform)
    return float(values[0]), float(values[1])


def _rescale(dem, transform, relief):
    """In place: the mosaic's relief transform on one tile, recorded in its attrs."""
    from .terrain import apply_relief

    apply_relief(dem.values, *transform)
    dem.attrs.update(relief=float(relief), relief_scale=float(transform[0]), relief_offset=float(transform[1]))


def _progress_bar(total, progress, desc):
    from .._shared.progress import progress_bar

    return progress_bar(total, desc=desc, unit="tile", show=progress)


def _height_range(part, windows, bar):
    """The mosaic's (lowest, highest) height, one tile at a time: every quantised tile shares it."""
    lo, hi = np.inf, -np.inf
    for window in windows:
        values = part(window).values
        lo, hi = min(lo, float(np.nanmin(values))), max(hi, float(np.nanmax(values)))
        bar.update(1)
    return lo, hi


def _write_parts(folder, part, windows, names, placing, bar):
    """Generate and write each tile into ``folder``, its coordinates moved by the mosaic's
    origin (``placing``: that and the write options); (index entries, the generation attrs)."""
    from ..io import write_dem

    (ox, oy), options = placing
    rows = max(i for i, _ in windows) + 1
    entries, dem = [], None
    for (i, j), window in windows.items():
        dem = part(window)
        dem = dem.assign_coords(x=dem.x + ox, y=dem.y + oy)
        write_dem(folder / names[(i, j)], dem, **options)
        entries.append(_entry(names[(i, j)], i, j, rows, window, dem))
        bar.update(1)
    return entries, {k: v for k, v in dem.attrs.items() if k != "window"}


def _entry(name, i, j, rows, window, dem):
    """The index entry of tile (i, j) of a grid of ``rows`` tile rows (``dem`` placed)."""
    from ..io import upper_left_corner

    dx = float(dem.attrs["pixel_size"])
    x0, y0 = float(dem.x[0]), float(dem.y[0])
    return {
        "file": name,
        "row": i,
        "col": j,
        "row_from_north": rows - 1 - i,
        "unreal_name": f"_x{j}_y{rows - 1 - i}",
        "pixel_offset": [window[0], window[1]],
        "origin_m": [x0, y0],
        "upper_left_m": list(upper_left_corner((x0, y0), window[2:], dx)),
        "size": [window[2], window[3]],
    }


#: How ``index.json`` says which way the tile rows count and what each engine calls a tile.
TILE_NAMING = {
    "row": "tile rows count from the south: row 0 is the southernmost (tile_0_0 is the south-west tile)",
    "unity": "grid position (x = col, z = row), x east and z north: place a terrain at its origin_m minus the "
    "mosaic's origin_m, (x, 0, y) in Unity's axes",
    "unreal": "tiled landscape import names _x{col}_y{row_from_north}: x from the west, y from the north",
}


def _index(tiles, pixel_size, seed, height_range, attrs, entries, offset):
    """The contents of ``index.json`` (``tiles`` the :class:`TileSpec`)."""
    from ..io import upper_left_corner

    shape = tiles.shape
    return {
        "tile": tiles.tile,
        "height_range": list(height_range) if height_range is not None else None,
        "grid": [int(v) for v in tiles.grid],
        "overlap": 1,
        "mosaic_shape": list(shape),
        "pixel_size": float(pixel_size),
        "upper_left_m": list(upper_left_corner(offset, shape, pixel_size)),
        "origin_m": list(offset),
        "naming": TILE_NAMING,
        "seed": int(seed),
        "generation": attrs,
        "tiles": entries,
    }
