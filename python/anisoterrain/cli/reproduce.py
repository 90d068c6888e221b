"""``anisoterrain reproduce``: the paper's experiments with one command."""

from __future__ import annotations

import click

from .options import force_option, pixel_size_option, quiet_option


@click.command()
@click.option(
    "--out",
    "out_dir",
    required=True,
    type=click.Path(file_okay=False),
    help="Output folder (its parent must exist); every output lands together, or none.",
)
@click.option(
    "--seeds", type=click.IntRange(1, 10_000), default=20, show_default=True, help="Seeds per DEM (0 .. SEEDS-1)."
)
@click.option(
    "--size",
    type=click.IntRange(65, 16385),
    default=1024,
    show_default=True,
    help="Points per side (the paper's 1024).",
)
@pixel_size_option(2.0)
@click.option("--no-compare", is_flag=True, help="Only DEM1-DEM4, not the other nets, exact generators and rho = 0.")
@force_option
@quiet_option
def reproduce(out_dir, seeds, size, pixel_size, no_compare, force, quiet):
    """Reproduce the paper's DEM1-DEM4 over many seeds and write a report.

    \b
    Writes DIR/DEM1.tif .. DEM4.tif (first seed), heightmaps and polar plots of H and
    C(azimuth) as PNG, DIR/results.json, DIR/report.md and DIR/report.html.

    \b
    Examples:
      anisoterrain reproduce --out paper/
      anisoterrain reproduce --out quick/ --seeds 4 --size 513
    """
    from ..workflows.reproduce import reproduce as run

    results = run(
        out_dir, seeds=seeds, size=size, pixel_size=pixel_size, compare=not no_compare, progress=not quiet, force=force
    )
    ex = results["experiments"]
    click.echo(f"{'DEM':6} {'V paper':>8} {'V mean':>8} {'V sd':>6} {'V pred':>7}  verdict")
    for name in ("DEM1", "DEM2", "DEM3", "DEM4"):
        b = ex[name]
        verdict = "anisotropic" if b["anisotropic"] else "isotropic"
        values = f"{b['V_paper']:8.3f} {b['V_mean']:8.3f} {b['V_sd']:6.3f} {b['V_predicted']:7.3f}"
        click.echo(f"{name:6} {values}  {verdict}")
    from pathlib import Path

    click.echo(f"report: {Path(out_dir) / 'report.md'} (and report.html)")
