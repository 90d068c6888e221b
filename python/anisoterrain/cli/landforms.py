"""``anisoterrain landforms DEM``: route the DEM and report its landform metrics."""

from __future__ import annotations

import click

from .options import band_option, force_option, pixel_size_option, read_dem_argument


def format_metrics(metrics, name: str) -> str:
    """The report of :func:`anisoterrain.landforms.landform_metrics`, one metric a line, with units."""

    def number(value, fmt=".3f"):
        return "n/a" if value is None else format(value, fmt)

    ci = metrics.concavity_ci
    lines = [
        f"landforms of {name} ({metrics.channel_nodes} channel nodes)",
        f"  pits per node          {metrics.pits_per_node:.5f}",
        f"  depression fraction    {metrics.depression_fraction:.4f}",
        f"  concavity (slope-area) {number(metrics.concavity)}"
        + (f"  (95% interval {ci[0]:.3f} to {ci[1]:.3f})" if ci else ""),
        f"  concavity (chi)        {number(metrics.concavity_chi, '.2f')}",
        f"  steepness k_s          {number(metrics.steepness, '.4g')} m^0.9",
        f"  Hack's exponent        {number(metrics.hack_exponent)}",
        f"  hypsometric integral   {metrics.hypsometric_integral:.3f}",
        f"  drainage density       {metrics.drainage_density_km:.3f} km^-1",
        f"  bifurcation ratio      {number(metrics.bifurcation_ratio, '.2f')}",
        f"  slope                  median {metrics.slope_deg['median']:.1f} deg, 90th percentile "
        f"{metrics.slope_deg['p90']:.1f} deg",
    ]
    return "\n".join(lines + [f"  note: {note}" for note in metrics.notes])


@click.command()
@click.argument("dem", type=click.Path(dir_okay=True, path_type=str))
@click.option("--json", "json_out", type=click.Path(dir_okay=False), default=None, help="Write the metrics as JSON.")
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of the concavity's bootstrap interval.")
@pixel_size_option(help="Pixel size in meters, for an array without georeferencing (.npy without sidecar).")
@band_option()
@force_option
def landforms(dem, json_out, seed, pixel_size, band, force):
    """Flow routing (priority-flood filling, D8) and the landform metrics of DEM: pits, depressions,
    slope-area and chi concavity, steepness, Hack's exponent, hypsometry, drainage density,
    bifurcation ratio, slopes. Definitions: docs/theory.md#landform-metrics.

    \b
    Examples:
      anisoterrain landforms dem.tif
      anisoterrain landforms dem.tif --json metrics.json
    """
    import json
    from pathlib import Path

    from ..io import check_writable, write_together
    from ..landforms import landform_metrics

    if json_out is not None:
        if Path(json_out).resolve() == Path(dem).resolve():
            raise click.BadParameter("is the input DEM", param_hint="--json")
        check_writable([json_out], force)
    heights = read_dem_argument(dem, pixel_size, band=band)
    metrics = landform_metrics(heights, seed=seed)
    click.echo(format_metrics(metrics, Path(dem).name))
    if json_out is not None:
        text = json.dumps({"dem": str(dem), **metrics.to_dict()}, indent=1, allow_nan=False) + "\n"
        write_together({json_out: lambda tmp: Path(tmp).write_text(text)}, force=force)
