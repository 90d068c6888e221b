"""``anisoterrain generate like DEM -o OUT``: a new terrain of the model fitted to DEM, on its grid."""

from __future__ import annotations

import click

from .options import dem_argument, erode_option, force_option, output_option, quiet_option, seed_option, threads_option


@click.command()
@dem_argument(no_spacing="meter", geographic_ok=True)
@output_option()
@seed_option
@click.option("--model", "model_name", default="cfbs", show_default=True, help="Model to fit: cfbs, fbs, ...")
@click.option(
    "--method",
    type=click.Choice(["mpd", "exact", "stein", "spectral"]),
    default="mpd",
    show_default=True,
    help="Generation method (exact: CFBS only; stein, spectral: FBS only).",
)
@click.option("--lags", default=None, help="Lag lengths of the fit, 'L1,L2,...' or 'MIN:MAX:N' (as for fit).")
@click.option("--dtype", type=click.Choice(["float32", "float64"]), default="float32", show_default=True)
@click.option(
    "--fill-nodata", is_flag=True, help="Give the DEM's nodata points heights too (default: keep them nodata)."
)
@threads_option
@erode_option(
    "Erode the new terrain with this preset (docs/erosion.md), its concavity m/n set to the DEM's own "
    "slope-area concavity, then map it back onto the DEM's height range."
)
@force_option
@quiet_option
def like(dem, output, band, force, quiet, **opts):
    """A new terrain like DEM: the model fitted to DEM (anisoterrain fit), generated with DEM's
    pixel size, extent, CRS and orientation, rescaled to DEM's height range. --band picks the
    band of a multi-band DEM.

    \b
    Examples:
      anisoterrain generate like dem.tif -o new.tif --seed 7
      anisoterrain generate like dem.tif --model fbs -o new.png
    """
    from pathlib import Path

    from ..io import check_writable, format_for, write_dem
    from ..workflows.like import generate_like
    from .analyze import parse_lags
    from .fit import _model_names

    format_for(output)  # an unknown extension fails before any work
    check_writable([Path(output)], force)
    names, model_name, threads = _model_names(), opts["model_name"], opts["threads"]
    if model_name.lower() not in names:
        raise click.BadParameter(f"must be one of {', '.join(names)}, got {model_name!r}", param_hint="--model")
    terrain = generate_like(
        dem,  # the DEM's Grid, read once by dem_argument
        model_name,
        seed=opts["seed"],
        method=opts["method"],
        dtype=opts["dtype"],
        keep_nodata=not opts["fill_nodata"],
        threads=threads,
        lags=parse_lags(opts["lags"]),
    )
    if opts["erode_preset"] is not None:
        from ..workflows.like import erode_like

        terrain = erode_like(terrain, dem, opts["erode_preset"], progress=not quiet, threads=threads)
    if band is not None:
        terrain.attrs["like"] = f"{dem.source} band {band}"
    write_dem(output, terrain, force=force)
    if not quiet:
        params = ", ".join(f"{k}={v:.4g}" for k, v in terrain.attrs.items() if k in ("fit_rms",))
        click.echo(
            f"wrote {output} ({terrain.shape[0]} x {terrain.shape[1]}), {terrain.attrs['model_params']} "
            f"at L = {terrain.attrs['reference_length']:.4g} {terrain.attrs['units']}, {params}",
            err=True,
        )
