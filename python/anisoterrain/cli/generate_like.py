"""``anisoterrain generate like DEM -o OUT``: a new terrain of the model fitted to DEM, on its grid."""

from __future__ import annotations

import click

from .options import dem_argument, erode_option, force_option, output_option, quiet_option, seed_option, threads_option


@click.command()
@dem_argument(no_spacing="meter", geographic_ok=True)
@output_option()
@seed_option
@click.option(
    "--model",
    "model_name",
    default="auto",
    show_default=True,
    help="Model to fit: auto (the best of fbs, cfbs, bands, scale-break, aniso-break, cfbs-break by BIC), or force "
    "one: cfbs, fbs, ...",
)
@click.option(
    "--method",
    type=click.Choice(["fourier", "mpd", "exact", "stein", "spectral"]),
    default="fourier",
    show_default=True,
    help="Generation method (fourier: any model, a smooth spectrum fitted to its increment variance; "
    "exact: CFBS only; stein, spectral: FBS only).",
)
@click.option(
    "--match-range",
    is_flag=True,
    help="Rescale the heights linearly to DEM's height range (default: keep the fitted amplitude).",
)
@click.option(
    "--trend-length",
    type=click.FloatRange(min=0),
    default=None,
    help="Keep DEM's heights smoothed by a Gaussian of this standard deviation (meters) as the trend; "
    "0: none, a stationary terrain. Default: 1/64 of the smaller side with --method fourier.",
)
@click.option(
    "--new-heights",
    is_flag=True,
    help="Do not map the heights onto DEM's height distribution (rank transform; default with a trend).",
)
@click.option(
    "--intermittency",
    type=click.Choice(["auto", "off", "on"]),
    default="auto",
    show_default=True,
    help="Multiply the generated part by a smooth log-normal amplitude so the increments are as heavy-tailed "
    "as DEM's (kappa at one pixel); auto: when DEM's kappa is measurably below a Gaussian's 1 (docs/real-dems.md).",
)
@click.option(
    "--amplitude",
    type=click.Choice(["centred", "fitted"]),
    default="centred",
    show_default=True,
    help="centred: the fitted amplitude times one gain that centres the like's semivariogram on DEM's "
    "(4 lags per octave, 1 px to a tenth of the side); fitted: the fitted amplitude as it is.",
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
    """A new terrain like DEM: the model DEM's increments prefer (anisoterrain fit), generated at
    the fitted amplitude with DEM's pixel size, extent, CRS and orientation, on DEM's trend and
    height distribution (docs/real-dems.md). --band picks the band of a multi-band DEM.

    \b
    Examples:
      anisoterrain generate like dem.tif -o new.tif --seed 7
      anisoterrain generate like dem.tif --model fbs -o new.png
      anisoterrain generate like dem.tif --trend-length 0 --match-range -o new.tif
    """
    from pathlib import Path

    from ..io import check_writable, format_for, write_dem
    from ..workflows.like import LikeSpec, generate_like
    from .analyze import parse_lags
    from .fit import check_model_name

    format_for(output)  # an unknown extension fails before any work
    check_writable([Path(output)], force)
    model_name, threads = opts["model_name"], opts["threads"]
    check_model_name(model_name)
    spec = LikeSpec(
        method=opts["method"],
        dtype=opts["dtype"],
        keep_nodata=not opts["fill_nodata"],
        match_range=opts["match_range"],
        trend_length=opts["trend_length"],
        residual_distribution=not opts["new_heights"],
        intermittency=opts["intermittency"],
        amplitude=opts["amplitude"],
    )
    terrain = generate_like(
        dem,  # the DEM's Grid, read once by dem_argument
        model_name,
        seed=opts["seed"],
        spec=spec,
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
        _report(terrain, output)


def _report(terrain, output):
    """What was written, at which amplitude, and the ranking of the candidate models (on stderr)."""
    import json

    from .fit import choice_lines

    params = ", ".join(f"{k}={v:.4g}" for k, v in terrain.attrs.items() if k in ("fit_rms",))
    click.echo(
        f"wrote {output} ({terrain.shape[0]} x {terrain.shape[1]}), {terrain.attrs['model_params']} "
        f"at L = {terrain.attrs['reference_length']:.4g} {terrain.attrs['units']}, {params}",
        err=True,
    )
    trend = terrain.attrs["trend_length"]
    kept = f"DEM's trend (Gaussian sd {trend:.4g} {terrain.attrs['units']})" if trend else "no trend"
    click.echo(f"amplitude: {terrain.attrs['amplitude']}; {kept}", err=True)
    click.echo(
        f"intermittency: {terrain.attrs['intermittency']}, DEM's kappa at 1 px "
        f"{terrain.attrs['increment_kappa']:.3f}, sigma_g {terrain.attrs['intermittency_sigma']:.3f}, "
        f"L {terrain.attrs['intermittency_length']:.4g} {terrain.attrs['units']}",
        err=True,
    )
    click.echo(f"variogram gain {terrain.attrs['variogram_gain']:.3f} ({terrain.attrs['amplitude']})", err=True)
    if "model_choice" in terrain.attrs:
        from ..fit.choice import Candidate, ModelChoice

        raw = json.loads(terrain.attrs["model_choice"])
        choice = ModelChoice(tuple(Candidate(**c) for c in raw["candidates"]), raw["criterion"])
        click.echo("\n".join(choice_lines(choice)), err=True)
