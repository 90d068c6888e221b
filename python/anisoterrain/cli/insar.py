"""``anisoterrain insar DEM -o OUT``: a simulated repeat-pass interferogram of a DEM, and its inversion."""

from __future__ import annotations

from pathlib import Path

import click
import numpy as np

from .options import (
    InputPath,
    OutputPath,
    dem_argument,
    dem_suffixes,
    force_option,
    orbit_options,
    output_option,
    quiet_option,
    seed_option,
    sensor_options,
)

#: Bands of the GeoTIFF output, in this order.
INSAR_BANDS = (
    "phase_wrapped",
    "phase_unwrapped",
    "phase_flat",
    "phase_topo",
    "coherence",
    "coherence_geometric",
    "coherence_thermal",
    "height_of_ambiguity",
    "perpendicular_baseline",
    "azimuth_time",
    "slant_range",
    "mask",
)


def _outputs(opts):
    """{path: kind} of the command's outputs, checked before any work."""
    if Path(opts["output"]).suffix.lower() not in (".tif", ".tiff", ".nc"):
        raise click.BadParameter("the output must be .tif or .nc", param_hint="--output")
    if (opts["baseline"] is None) == (opts["orbit2"] is None):
        raise click.BadParameter("give --baseline B_PERP or --orbit2 FILE (one of them)", param_hint="--baseline")
    kinds = {Path(opts["output"]): "pair"}
    for key in ("heights", "png", "write_orbit"):
        if opts[key] is not None:
            kinds[Path(opts[key])] = key
    if len({p.resolve() for p in kinds}) != len(kinds):
        raise click.BadParameter("the outputs must be different files", param_hint="--output")
    return kinds


def _pair(dem, opts, place):
    """The two orbits: --orbit (a file, or circular from the sensor options) and --orbit2 or --baseline."""
    from ..sar import Sensor, baseline_orbit, read_orbit, scene_orbit
    from ..sar.earth import geodetic_nodes
    from ..sar.orbit import geodetic_to_ecef

    sensor = Sensor(**{key: opts[key] for key in Sensor.keywords()})
    orbit = scene_orbit(dem, opts["orbit"] or "circular", sensor, place)
    if opts["orbit2"] is not None:
        return orbit, read_orbit(opts["orbit2"])
    rows, cols = dem.shape
    middle = geodetic_nodes(dem[rows // 2 : rows // 2 + 1, cols // 2 : cols // 2 + 1], place)
    centre = geodetic_to_ecef(middle.lon[0, 0], middle.lat[0, 0], float(np.nanmean(dem.heights)))
    return orbit, baseline_orbit(orbit, centre, opts["baseline"], opts["parallel_baseline"])


@click.command("insar")
@dem_argument(height_scale=True)
@output_option(suffixes=(".tif", ".tiff", ".nc"), what="interferogram format")
@sensor_options
@orbit_options
@click.option("--orbit2", type=InputPath(), default=None, help="The second pass's state-vector file.")
@click.option("--baseline", type=float, default=None, help="Instead of --orbit2: perpendicular baseline, m.")
@click.option("--parallel-baseline", type=float, default=0.0, show_default=True, help="With --baseline, m.")
@click.option("--wavelength", type=float, default=0.05546576, show_default=True, help="Radar wavelength, m.")
@click.option("--range-bandwidth", type=float, default=56.5e6, show_default=True, help="Range bandwidth, Hz.")
@click.option("--nesz", "nesz_db", type=float, default=-22.0, show_default=True, help="Noise-equivalent sigma0, dB.")
@click.option("--days", type=float, default=12.0, show_default=True, help="Days between the passes.")
@click.option("--tau-days", type=float, default=60.0, show_default=True, help="Temporal decorrelation time, days.")
@click.option("--looks", type=int, default=16, show_default=True, help="Looks of the phase estimate.")
@seed_option
@click.option(
    "--heights",
    type=OutputPath(dem_suffixes, "DEM format"),
    default=None,
    help="Also write the heights inverted from the phase.",
)
@click.option(
    "--png",
    type=click.Path(),
    default=None,
    help="Also write a PNG of the flattened interferogram (topographic phase wrapped, north up).",
)
@force_option
@quiet_option
def insar(dem, **opts):
    """Simulate the repeat-pass interferogram of DEM seen from two orbits and write it to OUT (.tif, .nc).

    The first pass flies --orbit (a .csv/.json/.EOF state-vector file, or by default a circular
    orbit from --altitude, --incidence, --heading/--look-azimuth and --look over the DEM's
    centre); the second --orbit2, or the first moved by --baseline metres perpendicular to the
    line of sight at the scene centre. OUT holds per DEM node, in this order: 1 phase_wrapped,
    2 phase_unwrapped, 3 phase_flat, 4 phase_topo (rad), 5 coherence, 6 coherence_geometric,
    7 coherence_thermal, 8 height_of_ambiguity (m), 9 perpendicular_baseline (m), 10
    azimuth_time (s), 11 slant_range (m), 12 mask (0 none, 1 layover, 2 shadow, 3 both).
    --heights writes the heights the unwrapped phase inverts to (GeoTIFF or any DEM format).

    \b
    Examples:
      anisoterrain insar dem.tif -o pair.tif --baseline 150 --heading 350 --incidence 38
      anisoterrain insar dem.tif -o pair.nc --orbit s1a.EOF --orbit2 s1a_12d.EOF --heights back.tif
    """
    from ..io import check_writable, write_dataset, write_dem, write_rgb_png, write_together
    from ..sar import Interferometry, interferogram, invert_heights
    from ..sar.orbit import write_orbit
    from .options import progress

    kinds = _outputs(opts)
    check_writable(list(kinds), opts["force"])
    spec = Interferometry(**{key: opts[key] for key in Interferometry.keywords()})
    place = tuple(opts["place"]) if opts["place"] else None
    with progress(3 + (opts["heights"] is not None), "insar", quiet=opts["quiet"], unit="step") as bar:
        orbit, second = _pair(dem, opts, place)
        bar.update(1)
        pair = interferogram(dem, orbit, second, spec=spec, place=place)
        bar.update(1)
        writers = {}
        if opts["heights"] is not None:
            heights = invert_heights(pair, dem, orbit, second, place=place)
            layer = dem.to_dataarray().copy(data=heights.astype(np.float32))
            writers[Path(opts["heights"])] = lambda tmp: write_dem(tmp, layer, force=True)
            bar.update(1)
        writers[Path(opts["output"])] = lambda tmp: write_dataset(tmp, pair, variables=INSAR_BANDS, crs=dem.crs)
        if opts["png"] is not None:
            writers[Path(opts["png"])] = lambda tmp: write_rgb_png(tmp, _phase_picture(pair, dem))
        if opts["write_orbit"] is not None:
            writers[Path(opts["write_orbit"])] = lambda tmp: write_orbit(tmp, second, force=True)
        write_together(writers, force=opts["force"])
        bar.update(1)
    good = pair.coherence.values > 0.85
    click.echo(
        "wrote " + ", ".join(str(p) for p in writers) + f"; height of ambiguity "
        f"{np.nanmedian(pair.height_of_ambiguity.values):.1f} m, perpendicular baseline "
        f"{np.nanmedian(pair.perpendicular_baseline.values):.1f} m, coherence > 0.85 on {100 * good.mean():.1f} %"
    )


def _phase_picture(pair, dem):
    """The flattened interferogram (the topographic phase, wrapped) as a cyclic colour picture
    (matplotlib's twilight), north up; black where undefined."""
    from matplotlib import colormaps

    phase = np.angle(np.exp(1j * pair.phase_topo.values))
    rgb = colormaps["twilight"]((phase + np.pi) / (2 * np.pi))[..., :3]
    rgb[~np.isfinite(phase)] = 0.0
    return rgb if dem.north_up else rgb[::-1]
