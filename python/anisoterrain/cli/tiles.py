"""``anisoterrain tiles fbs|cfbs``: a grid of seamless tiles for game engines and GIS."""

from __future__ import annotations

import re

import click

from ._generation import origin_option
from .options import (
    METERS,
    TILE_SIDE,
    cfbs_model,
    cfbs_options,
    fbs_model,
    fbs_options,
    force_option,
    option_group,
    quiet_option,
    terrain_options,
)


def _grid(ctx, param, value):
    match = re.fullmatch(r"(\d+)x(\d+)", str(value).strip().lower())
    if not match or int(match.group(1)) < 1 or int(match.group(2)) < 1:
        raise click.BadParameter(f"expected ROWSxCOLS such as 4x4, got {value!r}", param_hint="--grid")
    return int(match.group(1)), int(match.group(2))


tile_options = option_group(
    click.option(
        "--tile",
        type=TILE_SIDE,
        default="1025",
        show_default=True,
        help="Points per tile side (Unity: 2^n+1; Unreal: 1009, 2017, 4033, 8129 or unreal-2017).",
    ),
    click.option(
        "--grid", callback=_grid, default="2x2", show_default=True, help="ROWSxCOLS tiles (rows count from the south)."
    ),
    click.option(
        "--relief",
        type=METERS,
        default=None,
        help="Rescale the whole mosaic's heights to span [0, RELIEF] meters (one scale for every tile).",
    ),
    origin_option,
    click.option(
        "--format",
        "fmt",
        default="tif",
        show_default=True,
        help="Tile file extension: tif, png, r16, npy, hdr, obj, glb, nc, zarr.",
    ),
    click.option(
        "-o",
        "--output",
        "output",
        required=True,
        type=click.Path(file_okay=False),
        help="Output folder (its parent must exist); the tiles and index.json land together.",
    ),
    force_option,
    quiet_option,
)


#: The options that are fields of the tiles' GenerationSpec (besides the model's method and net).
_GENERATION_OPTIONS = ("pixel_size", "relief", "reference_length", "world_scale", "dtype", "stream")


def _write_options(opts):
    """crs, and the dtype the tiles' format needs to hold --dtype (float64 refused where it cannot)."""
    from ._generation import dtype_options

    options = dtype_options(opts["dtype"], "." + opts["fmt"].lower().lstrip("."))
    return {**options, "crs": opts["crs"]} if opts["crs"] else options


def _run(model, method, net, opts):
    from ..generation.terrain import GenerationSpec
    from ..generation.tiles import TileSpec, write_tiles

    tiles = TileSpec(**{key: opts[key] for key in TileSpec.keywords()})
    spec = GenerationSpec(method=method, net=net, **{key: opts[key] for key in _GENERATION_OPTIONS})
    index = write_tiles(
        model,
        opts["output"],
        seed=opts["seed"],
        tiles=tiles,
        spec=spec,
        force=opts["force"],
        progress=not opts["quiet"],
        write_options=_write_options(opts),
        threads=opts["threads"],
    )
    if not opts["quiet"]:
        click.echo(f"wrote {len(index['tiles'])} tiles of {opts['tile']} x {opts['tile']} and index.json", err=True)


@click.group()
def tiles():
    """A grid of tiles that share identical edge rows and columns.

    The tiles are windows of one terrain: --relief rescales the whole mosaic with one scale and
    --origin places its south-west node. tile_R_C has R from the south; index.json places
    every tile and gives Unreal's _x{col}_y{row from the north} names.
    """


@tiles.command("fbs")
@fbs_options
@terrain_options
@tile_options
def tiles_fbs(**opts):
    """Seamless FBS tiles.

    \b
    Examples:
      anisoterrain tiles fbs --hurst 0.7 --tile 1025 --grid 4x4 -o tiles/
      anisoterrain tiles fbs --hurst 0.5 --tile unreal-2017 --grid 2x3 --format r16 -o ue/
    """
    model, method, net = fbs_model(opts)
    _run(model, method, net, opts)


@tiles.command("cfbs")
@cfbs_options
@terrain_options
@tile_options
def tiles_cfbs(**opts):
    """Seamless CFBS tiles.

    \b
    Example:
      anisoterrain tiles cfbs --hx 0.3 --hy 0.6 --azimuth 30 --tile 513 --grid 3x3 -o ridges/
    """
    model, method, net = cfbs_model(opts)
    _run(model, method, net, opts)
