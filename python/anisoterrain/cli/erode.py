"""``anisoterrain erode DEM -o OUT``: landscape evolution of a DEM (stream power and hillslope diffusion),
and the ``--erode PRESET`` option of the generating commands."""

from __future__ import annotations

import click

from .options import PRESET, OutputPath, dem_argument, force_option, output_option, quiet_option, threads_option

#: Option -> the ErosionSpec parameter it sets (the spec checks each against its declared bounds).
SPEC_OPTIONS = {
    "k": "--k",
    "m": "--m",
    "n": "--n",
    "uplift": "--uplift",
    "kd": "--kd",
    "channel_area": "--channel-area",
    "dt": "--dt",
    "steps": "--steps",
    "talus": "--talus",
    "droplets": "--droplets",
    "seed": "--seed",
    "base_level": "--base-level",
}

#: The formats of --layers-format (16-bit PNG and :data:`anisoterrain.io.LAYER_FORMATS`, listed here
#: so that --help needs no import of the io layer).
ERODE_LAYER_FORMATS = ("png", "tif", "nc", "zarr", "npy", "envi")


def build_spec(preset_name, values):
    """The ErosionSpec of ``preset_name`` (or the defaults) with the options given; a bad value is a
    BadParameter naming its option, its range and the value."""
    from ..landforms.erosion import ErosionSpec, preset
    from .options import as_click_error

    given = {name: value for name, value in values.items() if value is not None}
    prefixes = {f"{name} must": option for name, option in SPEC_OPTIONS.items()}
    if preset_name is None:
        return as_click_error(lambda: ErosionSpec(**given), prefixes)
    return as_click_error(lambda: preset(preset_name, **given), prefixes)


@click.command()
@dem_argument()
@output_option()
@click.option("--preset", "preset_name", type=PRESET, default=None, help="Parameters of a preset (docs/erosion.md); "
              "the options below change them.")  # fmt: skip
@click.option("--steps", type=int, default=None, help="Number of time steps.")
@click.option("--dt", type=float, default=None, help="Time step, years.")
@click.option("--uplift", type=float, default=None, help="Rock uplift rate U, m/yr.")
@click.option("--k", "k", type=float, default=None, help="Erodibility K of E = K A^m S^n, m^(1-2m)/yr.")
@click.option("--m", "m", type=float, default=None, help="Drainage-area exponent m.")
@click.option("--n", "n", type=float, default=None, help="Slope exponent n.")
@click.option("--kd", type=float, default=None, help="Hillslope diffusivity Kd, m^2/yr (0: none).")
@click.option("--base-level", type=click.Choice(["edges", "lowest"]), default=None, help="What the fixed edges "
              "hold: their own heights, or the lowest of them (one base level all around).")  # fmt: skip
@click.option("--channel-area", type=float, default=None, help="Drainage area, m^2, from which a node is a channel "
              "(no diffusion there nor next to it).")  # fmt: skip
@click.option("--dtype", type=click.Choice(["float32", "float64"]), default="float32", show_default=True,
              help="Sample type of the output (.tif, .hdr/.dat; .npy, .nc, .zarr store it too).")  # fmt: skip
@threads_option
@force_option
@quiet_option
@click.option("--talus", type=float, default=None, help="Tangent of the angle of repose of a thermal-erosion "
              "finishing pass (0: none; 1 is 45 deg).")  # fmt: skip
@click.option("--droplets", type=int, default=None, help="Droplets of a particle hydraulic-erosion finishing pass "
              "(0: none).")  # fmt: skip
@click.option("--seed", type=int, default=None, help="Seed of the droplets (the same bits on any thread count).")
@click.option("--layers", "layers_dir", type=OutputPath(folder=True), default=None, metavar="DIR", help="Also write the eroded "
              "DEM and the weight maps of the run into the folder DIR, each in [0, 1]: flow (log drainage area), "
              "erosion and deposition depths, talus (thermal deposits), wetness (ln(a/tan b)), and layers.json "
              "(docs/erosion.md#layers-for-engines).")  # fmt: skip
@click.option("--layers-format", type=click.Choice(ERODE_LAYER_FORMATS), default="png", show_default=True,
              help="Format of the layers: 16-bit PNG + JSON sidecar (engines' splat maps), GeoTIFF, NetCDF-4 "
              "(CF-1.8), Zarr, NumPy .npy + sidecar, ENVI.")  # fmt: skip
def erode(dem, output, **opts):
    """Erode DEM: STEPS steps of flow routing (priority-flood filling, D8), drainage area,
    uplift and stream-power incision (implicit), and hillslope diffusion (ADI). Nodata stays
    nodata (its neighbours are base level). Defaults and presets: docs/erosion.md.

    \b
    Examples:
      anisoterrain erode dem.tif -o eroded.tif
      anisoterrain erode dem.tif -o hills.tif --preset rolling-hills
      anisoterrain erode dem.tif -o steep.tif --uplift 0.002 --steps 30 --dt 2e5
      anisoterrain erode dem.tif -o world.png --preset game-world --layers world_layers
    """
    from pathlib import Path

    from ..generation.terrain import slope_attrs
    from ..io import check_writable, format_for, write_dem
    from ..landforms.erosion import erode_with_layers
    from ._generation import dtype_options, report_slopes

    quiet, layers_dir = opts["quiet"], opts["layers_dir"]
    format_for(output)  # an unknown extension fails before any work
    options = dtype_options(opts["dtype"], Path(str(output)).suffix.lower())
    spec = build_spec(opts["preset_name"], {name: opts[name] for name in SPEC_OPTIONS})
    check_writable([Path(output)], opts["force"])
    if layers_dir is not None:
        _check_layers(dem, output, layers_dir, opts["layers_format"], opts["force"])
    eroded, layers = erode_with_layers(dem, spec, progress=not quiet, threads=opts["threads"], dtype="float64")
    if opts["preset_name"] is not None:
        eroded.attrs["erosion_preset"] = opts["preset_name"]
    eroded.attrs.update(slope_attrs(eroded.values, dem.pixel_size))
    write_dem(output, eroded, force=opts["force"], **options)
    if layers_dir is not None:
        from ..landforms.layers import write_erosion_layers

        written = write_erosion_layers(eroded, layers, layers_dir, format=opts["layers_format"], force=opts["force"])
    if not quiet:
        click.echo(
            f"wrote {output} ({eroded.shape[0]} x {eroded.shape[1]}), {spec.steps} steps of {spec.dt:g} years",
            err=True,
        )
        if layers_dir is not None:
            click.echo(f"wrote {len(written)} layers ({opts['layers_format']}) into {layers_dir}", err=True)
    report_slopes(eroded.attrs)


def _check_layers(dem, output, folder, fmt, force):
    """Refuse a layer set whose files would replace the input or the output, or files of an
    earlier set (without --force), before any work; each error names --layers. (The folder
    itself being, or lying in, the input is refused by its :class:`OutputPath` type.)"""
    from pathlib import Path

    from ..io import check_layer_set, layer_files
    from ..landforms.layers import EROSION_LAYERS, HEIGHT_LAYER

    names = list(HEIGHT_LAYER) + list(EROSION_LAYERS)
    folder = Path(folder)
    targets = {(folder / file).resolve() for name in names for file in layer_files(name, fmt)}
    targets.add((folder / "layers.json").resolve())
    for path, what in ((dem.source, "the input DEM"), (output, "the output")):
        if path and Path(path).resolve() in targets:
            raise click.BadParameter(f"{folder} would replace {what} {Path(path).name}", param_hint="--layers")
    try:
        check_layer_set(folder, names, fmt=fmt, force=force, png=True)
    except (FileExistsError, FileNotFoundError, NotADirectoryError) as err:
        raise click.BadParameter(str(err), param_hint="--layers") from None
