"""``anisoterrain landforms DEM``: route the DEM and report its landform metrics."""

from __future__ import annotations

import click

from .options import AREA, OutputPath, dem_argument, figure_suffixes, force_option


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


#: The formats of --layers-format (:data:`anisoterrain.io.LAYER_FORMATS`, listed here so that --help
#: needs no import of the io layer).
LAYER_FORMAT_NAMES = ("tif", "nc", "zarr", "npy", "envi")


def _check_outputs(dem, json_out, plot_path, layers_dir, layers_format, force):
    """Refuse bad targets before any work: each names its option (an existing output without --force,
    the input DEM, two outputs on one file, an image format matplotlib cannot write)."""
    from pathlib import Path

    from ..io import check_layer_set, check_writable, layer_files
    from ..landforms.layers import LAYERS
    from .analyze import _plot_format

    source = Path(dem.source).resolve() if dem.source else None
    files = {}
    for hint, path in (("--json", json_out), ("--plot", plot_path)):
        if path is None:
            continue
        path = Path(path)  # (the input DEM itself is refused by dem_argument)
        try:
            check_writable([path], force)
        except (FileExistsError, FileNotFoundError) as err:
            raise click.BadParameter(str(err), param_hint=hint) from None
        files[hint] = path
    if len({p.resolve() for p in files.values()}) < len(files):
        raise click.BadParameter("--json and --plot must name different files", param_hint="--plot")
    plot_format = _plot_format(files["--plot"]) if "--plot" in files else None
    if layers_dir is not None:
        folder = Path(layers_dir)
        targets = {(folder / name).resolve() for layer in LAYERS for name in layer_files(layer, layers_format)}
        targets |= {folder.resolve(), (folder / "layers.json").resolve()}
        if source is not None and source in targets:
            what = "is the input DEM" if folder.resolve() == source else f"would replace the input DEM {source.name}"
            raise click.BadParameter(f"{folder} {what}", param_hint="--layers")
        clash = [hint for hint, path in files.items() if path.resolve() in targets]
        if clash:
            raise click.BadParameter(f"{clash[0]} names a file of the layer folder {folder}", param_hint="--layers")
        try:
            check_layer_set(folder, list(LAYERS), fmt=layers_format, force=force)
        except (FileExistsError, FileNotFoundError, NotADirectoryError) as err:
            raise click.BadParameter(str(err), param_hint="--layers") from None
    return files, plot_format


@click.command()
@dem_argument(geographic_ok=True)
@click.option(
    "--json",
    "json_out",
    type=OutputPath((".json",), "JSON extension", dir_okay=False),
    default=None,
    help="Write the metrics as JSON.",
)
@click.option(
    "--layers",
    "layers_dir",
    type=OutputPath(folder=True),
    default=None,
    metavar="DIR",
    help="Write the flow layers into the folder DIR, one file per layer: filled DEM (m), lake depth (m), D8 "
    "codes (ESRI), drainage area (m^2), Strahler order, basin labels, river mask, and layers.json.",
)
@click.option(
    "--layers-format",
    type=click.Choice(LAYER_FORMAT_NAMES),
    default="tif",
    show_default=True,
    help="Format of the layers: GeoTIFF, NetCDF-4 (CF-1.8), Zarr, NumPy .npy + sidecar, ENVI.",
)
@click.option(
    "--river-threshold",
    type=AREA,
    default=1e5,
    show_default=True,
    help="Drainage area (m^2) of the river network: the rivers and Strahler layers, the river map, and the "
    "drainage density and bifurcation ratio of the report.",
)
@click.option(
    "--plot",
    "plot_path",
    type=OutputPath(figure_suffixes, "image format", dir_okay=False),
    default=None,
    help="Write the figure: slope-area plot, hypsometric curve, river map (PNG, PDF, SVG, ... by extension).",
)
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of the concavity's bootstrap interval.")
@force_option
def landforms(dem, json_out, layers_dir, layers_format, river_threshold, plot_path, seed, force):
    """Flow routing (priority-flood filling, D8) and the landform metrics of DEM: pits, depressions,
    slope-area and chi concavity, steepness, Hack's exponent, hypsometry, drainage density,
    bifurcation ratio, slopes. Definitions: docs/theory.md#landform-metrics; the layers and the
    figure: docs/landforms.md.

    \b
    Examples:
      anisoterrain landforms dem.tif
      anisoterrain landforms dem.tif --json metrics.json
      anisoterrain landforms dem.tif --layers dem_flow --river-threshold 5e5 --plot dem_flow.png
    """
    import json
    from pathlib import Path

    from ..io import atomic_outputs
    from ..landforms import landform_metrics, route, write_layers
    from ..landforms.layers import check_river_threshold

    files, plot_format = _check_outputs(dem, json_out, plot_path, layers_dir, layers_format, force)
    routes = route(dem)
    if layers_dir is not None or plot_path is not None:
        check_river_threshold(routes, river_threshold, name="--river-threshold")
    metrics = landform_metrics(routes, seed=seed, drainage_threshold=river_threshold)
    click.echo(format_metrics(metrics, Path(dem.source).name))
    figure = None
    if plot_format is not None:
        from ..viz.landforms import landforms_figure

        figure = landforms_figure(routes, river_threshold=river_threshold)
    # Render first, then write: the files are renamed into place after the layer folder has landed,
    # and a failure before that leaves neither.
    with atomic_outputs(list(files.values()), force=force) as temps:
        staged = dict(zip(files, temps, strict=True))
        if "--json" in staged:
            text = json.dumps({"dem": str(dem.source), **metrics.to_dict()}, indent=1, allow_nan=False) + "\n"
            staged["--json"].write_text(text)
        if figure is not None:
            figure.savefig(staged["--plot"], format=plot_format, dpi=120)
        if layers_dir is not None:
            written = write_layers(
                routes, layers_dir, format=layers_format, river_threshold=river_threshold, force=force
            )
    for path in files.values():
        click.echo(f"wrote {path}")
    if layers_dir is not None:
        click.echo(f"wrote {len(written)} layers ({layers_format}) into {layers_dir}")
