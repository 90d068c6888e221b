"""``anisoterrain erode DEM -o OUT``: landscape evolution of a DEM (stream power and hillslope diffusion),
and the ``--erode PRESET`` option of the generating commands."""

from __future__ import annotations

import click

from .options import PRESET, dem_argument, force_option, output_option, quiet_option, threads_option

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
}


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
def erode(dem, output, preset_name, dtype, threads, force, quiet, **values):
    """Erode DEM: STEPS steps of flow routing (priority-flood filling, D8), drainage area,
    uplift and stream-power incision (implicit), and hillslope diffusion (ADI). Defaults and
    presets: docs/erosion.md.

    \b
    Examples:
      anisoterrain erode dem.tif -o eroded.tif
      anisoterrain erode dem.tif -o hills.tif --preset rolling-hills
      anisoterrain erode dem.tif -o steep.tif --uplift 0.002 --steps 30 --dt 2e5
    """
    from pathlib import Path

    from ..generation.terrain import slope_attrs
    from ..io import check_writable, format_for, write_dem
    from ..landforms.erosion import erode as erode_dem
    from ._generation import dtype_options, report_slopes

    format_for(output)  # an unknown extension fails before any work
    options = dtype_options(dtype, Path(str(output)).suffix.lower())
    spec = build_spec(preset_name, values)
    check_writable([Path(output)], force)
    eroded = erode_dem(dem, spec, progress=not quiet, threads=threads, dtype="float64")
    if preset_name is not None:
        eroded.attrs["erosion_preset"] = preset_name
    eroded.attrs.update(slope_attrs(eroded.values, dem.pixel_size))
    write_dem(output, eroded, force=force, **options)
    if not quiet:
        click.echo(
            f"wrote {output} ({eroded.shape[0]} x {eroded.shape[1]}), {spec.steps} steps of {spec.dt:g} years",
            err=True,
        )
    report_slopes(eroded.attrs)
