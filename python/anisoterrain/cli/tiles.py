"""``anisoterrain tiles fbs|cfbs``: a grid of seamless tiles for game engines and GIS."""

from __future__ import annotations

import re

import click

from .generate import cfbs_model, cfbs_options, fbs_model, fbs_options, terrain_options
from .options import force_option, quiet_option


def _tile_size(value):
    text = str(value).strip().lower()
    named = {f"unreal-{n}": n for n in (1009, 2017, 4033, 8129)}
    if text in named:
        return named[text]
    if not text.isdigit() or int(text) < 2:
        raise click.BadParameter(f"expected a number of points >= 2 or a name ({', '.join(named)}), got {value!r}", param_hint="--tile")
    return int(text)


def _grid(value):
    match = re.fullmatch(r"(\d+)x(\d+)", str(value).strip().lower())
    if not match or int(match.group(1)) < 1 or int(match.group(2)) < 1:
        raise click.BadParameter(f"expected ROWSxCOLS such as 4x4, got {value!r}", param_hint="--grid")
    return int(match.group(1)), int(match.group(2))


def tile_options(command):
    for option in reversed(
        [
            click.option("--tile", default="1025", show_default=True, help="Points per tile side (Unity: 2^n+1; Unreal: 1009, 2017, 4033, 8129 or unreal-2017)."),
            click.option("--grid", default="2x2", show_default=True, help="ROWSxCOLS tiles."),
            click.option("--format", "fmt", default="tif", show_default=True, help="Tile file extension: tif, png, r16, npy, hdr, obj, glb, nc, zarr."),
            click.option("-o", "--output", "output", required=True, type=click.Path(file_okay=False), help="Output folder."),
            force_option,
            quiet_option,
        ]
    ):
        command = option(command)
    return command


def _run(model, method, net, opts):
    from ..tiles import write_tiles

    tile = _tile_size(opts.pop("tile"))
    grid = _grid(opts.pop("grid"))
    if opts.get("relief") is not None:
        raise click.BadParameter("a per-tile relief would break the seams; scale --sigma instead", param_hint="--relief")
    opts.pop("size", None)  # the mosaic's size follows from --tile and --grid
    write_options = {"crs": opts.pop("crs")} if opts.get("crs") else {}
    opts.pop("crs", None)
    if opts.pop("origin", None) is not None:
        raise click.BadParameter("tiles are placed by their grid position; --origin is not used", param_hint="--origin")
    index = write_tiles(
        model,
        opts.pop("output"),
        tile=tile,
        grid=grid,
        seed=opts.pop("seed"),
        fmt=opts.pop("fmt"),
        force=opts.pop("force"),
        progress=not opts.pop("quiet"),
        pixel_size=opts.pop("pixel_size"),
        method=method,
        net=net,
        reference_length=opts.pop("reference_length"),
        world_scale=opts.pop("world_scale"),
        dtype=opts.pop("dtype", "float32"),
        threads=opts.pop("threads", None),
        write_options=write_options,
    )
    click.echo(f"wrote {len(index['tiles'])} tiles of {tile} x {tile} and index.json", err=True)


@click.group()
def tiles():
    """A grid of tiles that share identical edge rows and columns."""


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
