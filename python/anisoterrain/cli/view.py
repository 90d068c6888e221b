"""``anisoterrain view DEM -o view.html``: the DEM in 3D, one self-contained HTML page."""

from __future__ import annotations

import click

from .options import AREA, OutputPath, dem_argument


@click.command()
@dem_argument(no_spacing="meter", geographic_ok=True)
@click.option(
    "-o",
    "--output",
    "output",
    required=True,
    type=OutputPath((".html", ".htm"), "extension for an HTML page", dir_okay=False),
    help="The HTML page to write.",
)
@click.option(
    "--exaggeration",
    type=click.FloatRange(0, 100, min_open=True),
    default=1.0,
    show_default=True,
    help="Initial vertical exaggeration (the page has a slider).",
)
@click.option("--colormap", default="terrain", show_default=True, help="Matplotlib colormap of the heights.")
@click.option(
    "--drape",
    default=None,
    help="Image over the surface: 'mask' (radar layover/shadow), 'hillshade', or a raster file on the "
    "DEM's grid (e.g. the GeoTIFF of 'anisoterrain sar', shown in dB).",
)
@click.option(
    "--rivers",
    is_flag=True,
    help="Drape the rivers by Strahler order and the lakes over the heights (in land colours), from the "
    "DEM's flow routing (instead of --drape).",
)
@click.option(
    "--river-threshold",
    type=AREA,
    default=None,
    help="Drainage area (m^2) of the rivers of --rivers.  [default: 1e5]",
)
@click.option("--analysis", is_flag=True, help="Measure H in 24 directions and draw its polar plot beside the view.")
@click.option("--title", default=None, help="Page title (default: the model and parameters from the DEM's tags).")
@click.option(
    "--max-vertices",
    type=click.IntRange(min=4),
    default=None,
    help="Vertex budget; a larger DEM is shown decimated. Default: 2,100,000 (1449 x 1449 fits).",
)
@click.option("--force", is_flag=True, help="Overwrite an existing output.")
def view(dem, output, drape, rivers, river_threshold, force, **style):
    """Write a 3D view of DEM as one HTML page that works offline (no network request).

    The page shows the DEM lit and coloured by height in true proportions (meters on every
    axis), with orbit, pan and zoom (mouse and touch), an exaggeration slider, a height legend,
    the model and parameters from the DEM's tags, and optionally a drape and the polar plot of
    H(theta). DEM is any format anisoterrain reads; --band picks the band of a multi-band file.

    \b
    Examples:
      anisoterrain view dem3.tif -o dem3.html --exaggeration 2
      anisoterrain view dem3.tif -o dem3_sar.html --drape dem3_sar.tif
      anisoterrain view dem3.tif -o dem3_mask.html --drape mask --analysis
      anisoterrain view dem.tif -o dem_rivers.html --rivers --river-threshold 5e5
    """
    from pathlib import Path

    from ..io._atomic import check_writable
    from ..viz.view import DEFAULT_MAX_VERTICES, ViewStyle, write_view

    out = Path(output)
    if out.suffix.lower() not in (".html", ".htm"):
        raise click.BadParameter(f"the view is an HTML page: name it .html, got {out.name!r}", param_hint="--output")
    try:
        check_writable([out], force)
    except (FileExistsError, FileNotFoundError) as err:
        raise click.BadParameter(str(err), param_hint="--output") from None
    if drape is not None and rivers:
        raise click.BadParameter("one drape at a time: give --rivers or --drape, not both", param_hint="--rivers")
    if river_threshold is not None and not rivers:
        raise click.BadParameter(
            "is the threshold of the --rivers drape: give --rivers too", param_hint="--river-threshold"
        )
    threshold = 1e5 if river_threshold is None else river_threshold
    if drape is not None and drape not in ("mask", "hillshade") and not Path(drape).exists():
        raise click.BadParameter(f"no such file: {drape} (or use 'mask' or 'hillshade')", param_hint="--drape")
    if rivers:
        from ..landforms.layers import check_river_threshold
        from ..landforms.routing import route

        drape = route(dem)  # its rivers and lakes are the drape
        check_river_threshold(drape, threshold, name="--river-threshold")
    analysis = style.pop("analysis")
    if style["max_vertices"] is None:
        style["max_vertices"] = DEFAULT_MAX_VERTICES
    write_view(
        dem,  # the DEM's Grid, read once by dem_argument
        out,
        force=force,
        drape=drape,
        analysis=True if analysis else None,
        style=ViewStyle(river_threshold=threshold, **style),
        source=Path(dem.source).name,
    )
    click.echo(f"wrote {out} ({out.stat().st_size / 1e6:.1f} MB)")
