"""``anisoterrain sar DEM -o OUT``: the simulated SAR image of a DEM, as GeoTIFF, PNG or figure."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import click
import numpy as np

from .options import (
    InputPath,
    OutputPath,
    dem_argument,
    figure_suffixes,
    force_option,
    orbit_options,
    output_option,
    quiet_option,
    read_grid,
    seed_option,
    sensor_options,
)

#: Bands of the GeoTIFF output, in this order (those the geometry has).
BAND_ORDER = (
    "intensity",
    "intensity_db",
    "local_incidence",
    "mask",
    "slant_range",
    "illuminated_area",
    "foreshortening",
)
#: Bands of the GeoTIFF output with --orbit, in this order.
ORBIT_BANDS = (
    "gamma0_flat",
    "beta0",
    "sigma0",
    "gamma0",
    "slant_range",
    "azimuth_time",
    "incidence",
    "local_incidence",
    "gamma_area",
    "mask",
    "simulated_area",
    "radar_line",
    "radar_sample",
)
#: Main-output extensions: a dataset (:func:`anisoterrain.io.write_dataset`) or a picture.
OUTPUTS = {".tif": "GeoTIFF", ".tiff": "GeoTIFF", ".nc": "NetCDF", ".png": "PNG"}


def _check_main_output(path):
    extension = Path(path).suffix.lower()
    if extension not in OUTPUTS:
        raise click.BadParameter(
            f"unsupported extension {extension or '(none)'!r}; use one of {', '.join(sorted(OUTPUTS))}",
            param_hint="--output",
        )


def _strength(path, shape):
    """The ``--strength`` map's values (only they matter: it lies on the DEM's grid), or None."""
    if path is None:
        return None
    values = read_grid(path, param_hint="--strength", no_spacing="meter", geographic_ok=True).heights
    if values.shape != tuple(shape):
        raise click.BadParameter(
            f"{Path(path).name} has shape {values.shape}, the DEM {tuple(shape)}", param_hint="--strength"
        )
    return values


def _db_range(ctx, param, value):
    if value is not None and not value[0] < value[1]:
        raise click.BadParameter(f"expected LOW < HIGH, got {value[0]:g} {value[1]:g}", param_hint="--db-range")
    return value


@dataclasses.dataclass(frozen=True)
class Outputs:
    """The files the command writes: the main ``output`` (.tif, .nc or .png) and, when asked, a
    ``png`` picture, a ``figure`` and a 3D ``view``; and how the pictures look: the dB limits
    ``db_range`` (LOW, HIGH, or None for the 2nd-98th percentile), the mask ``overlay`` and the
    orientation ``arrow``."""

    output: str
    png: str | None = None
    figure: str | None = None
    view: str | None = None
    db_range: tuple[float, float] | None = None
    overlay: bool = False
    arrow: bool = True

    @property
    def paths(self):
        """Every output path, the main one first."""
        return [Path(self.output)] + [Path(p) for p in (self.png, self.figure, self.view) if p is not None]


def _writers(outputs, dem, ds):
    """{path: write(temporary_path)} of every output asked for (``outputs`` an :class:`Outputs`,
    ``dem`` the DEM's Grid, ``ds`` the simulated image)."""
    from ..io import write_dataset, write_rgb_png
    from ..viz import plot

    look = dict(db_range=outputs.db_range, overlay=outputs.overlay)
    description = _description(ds, outputs.arrow)

    def picture(tmp):
        rgb = plot.sar_image(ds, **look, arrow=outputs.arrow)
        write_rgb_png(tmp, rgb, description=description)

    writers = {}
    if OUTPUTS[Path(outputs.output).suffix.lower()] == "PNG":
        writers[Path(outputs.output)] = picture
    else:
        names = [name for name in BAND_ORDER if name in ds]
        writers[Path(outputs.output)] = lambda tmp: write_dataset(tmp, ds, variables=names, crs=dem.crs)
    if outputs.png is not None:
        writers[Path(outputs.png)] = picture
    if outputs.figure is not None:
        # The temporary name keeps the extension, from which matplotlib picks the format.
        writers[Path(outputs.figure)] = lambda tmp: plot.sar_figure(dem, ds, **look).savefig(tmp, dpi=100)
    if outputs.view is not None:
        from ..viz.view import view_html

        title = f"{Path(outputs.output).stem}: simulated SAR ({ds.attrs.get('radiometry')} in dB) draped on the DEM"
        page = view_html(dem, drape=ds, title=title)
        writers[Path(outputs.view)] = lambda tmp: tmp.write_text(page, encoding="utf-8")
    return writers


def _description(ds, arrow):
    """The PNG's description: what it shows, which way up, and the arrow drawn in."""
    ground = ds.attrs.get("geometry") == "ground"
    orientation = (
        "north up, east to the right"
        if ground
        else "slant range across (near range left), flight direction "
        + ("up" if ds.attrs.get("look_side") == "right" else "down")
    )
    description = (
        f"anisoterrain sar: {ds.attrs.get('radiometry')} in dB, {ds.attrs.get('geometry')} geometry, {orientation}"
    )
    if arrow:
        description += "; the arrow drawn in the upper right corner is " + (
            "north" if ground else "the flight direction"
        )
    return description


def sar_options(opts):
    """The command's options as the simulation's option objects and the outputs: ``(sensor,
    image, surface, outputs)``, a :class:`~anisoterrain.sar.Sensor`, an
    :class:`~anisoterrain.sar.ImageSpec`, a :class:`~anisoterrain.sar.Surface` (without the
    ``--strength`` map, read later) and :class:`Outputs`. Bad values and combinations fail
    here, before any work."""
    from ..sar import ImageSpec, Sensor, Surface

    _check_main_output(opts["output"])
    if opts["heading"] is not None and opts["look_azimuth"] is not None:
        raise click.BadParameter("give --heading or --look-azimuth, not both", param_hint="--look-azimuth")
    sensor = Sensor(**{key: opts[key] for key in Sensor.keywords()})
    params = {key: value for key, value in (("k", opts["cosine_k"]), ("n", opts["cosine_n"])) if value is not None}
    if params and opts["backscatter"] != "cosine":
        raise click.BadParameter("--cosine-k and --cosine-n need --backscatter cosine", param_hint="--cosine-k")
    surface = Surface(opts["backscatter"], params or None)
    if opts["view"] is not None and opts["geometry"] != "ground":
        raise click.BadParameter(
            "the 3D view drapes an image on the DEM's grid: use it with --geometry ground", param_hint="--view"
        )
    image = ImageSpec(**{key: opts[key] for key in ImageSpec.keywords() if key in opts})
    outputs = Outputs(**{field.name: opts[field.name] for field in dataclasses.fields(Outputs)})
    return sensor, image, surface, outputs


@click.command("sar")
@dem_argument(height_scale=True)
@output_option(suffixes=tuple(OUTPUTS), what="SAR image format")
@sensor_options
@orbit_options
@click.option("--radiometry", type=click.Choice(["sigma0", "beta0", "gamma0"]), default="sigma0", show_default=True)
@click.option("--backscatter", type=click.Choice(["muhleman", "cosine"]), default="muhleman", show_default=True)
@click.option("--cosine-k", type=float, default=None, help="k of the cosine law k cos^n (1).")
@click.option("--cosine-n", type=float, default=None, help="n of the cosine law k cos^n (2).")
@click.option(
    "--strength",
    type=InputPath(),
    default=None,
    help="Raster of linear sigma0 multipliers on the DEM's grid (land cover).",
)
@click.option("--looks", type=int, default=None, help="Speckle with L looks (none by default).")
@seed_option
@click.option(
    "--geometry",
    type=click.Choice(["ground", "slant"]),
    default="ground",
    show_default=True,
    help="On the DEM's grid, or in (azimuth, slant range) cells.",
)
@click.option(
    "--range-spacing",
    type=float,
    default=None,
    help="Slant-range cell size, meters (default: the node spacing along the look times sin(incidence)).",
)
@click.option(
    "--azimuth-spacing",
    type=float,
    default=None,
    help="Azimuth cell size, meters (default: the node spacing along the flight).",
)
@click.option(
    "--radar",
    type=OutputPath((".tif", ".tiff", ".nc"), "SAR dataset format"),
    default=None,
    help="With --orbit, also write the radar-geometry image (.tif or .nc): beta0, simulated area, DEM row/col.",
)
@click.option("--azimuth-interval", type=float, default=None, help="With --orbit, time between radar lines, s.")
@click.option(
    "--spread",
    type=click.Choice(["bilinear", "box"]),
    default="bilinear",
    show_default=True,
    help="With --orbit, how nodes reach radar cells (box: sarsen's cell sums).",
)
@click.option(
    "--png",
    "png",
    type=OutputPath((".png",), "extension for a PNG"),
    default=None,
    help="Also write a PNG of the dB-scaled amplitude.",
)
@click.option(
    "--figure",
    type=OutputPath(figure_suffixes, "image format"),
    default=None,
    help="Also write a figure: the DEM's heightmap | the SAR image (.png, .pdf, .svg).",
)
@click.option(
    "--overlay", is_flag=True, help="Blend the mask into the PNG and figure (red layover, blue shadow, magenta both)."
)
@click.option(
    "--arrow/--no-arrow",
    default=True,
    show_default=True,
    help="Draw a north arrow (ground geometry) or a flight arrow (slant) into the PNG's upper right corner.",
)
@click.option(
    "--db-range",
    type=float,
    nargs=2,
    default=None,
    callback=_db_range,
    help="LOW HIGH: dB limits of the grey scale (2nd-98th percentile).",
)
@click.option(
    "--view",
    "view",
    type=OutputPath((".html", ".htm"), "extension for the 3D view (an HTML page)"),
    default=None,
    help="Also write the 3D view of the DEM draped with the image (.html; ground geometry).",
)
@force_option
@quiet_option
def sar(dem, **opts):
    """Simulate the SAR image of DEM and write it to OUT (.tif, .png or .nc); --band picks the
    band of a multi-band DEM.

    The radar flies on HEADING (degrees clockwise from north) and looks to its right (--look
    right, as Sentinel-1) or left, at ALTITUDE over flat earth, with INCIDENCE at the scene
    centre; a right-looking sensor looks toward the bearing HEADING + 90 (heading 350: east).
    --look-azimuth gives the look direction instead (degrees counter-clockwise from east); by
    default it is 90, looking north (flight toward the west when right-looking). A GeoTIFF holds
    one float32 band per variable, in this order (ground geometry): 1 intensity (linear), 2
    intensity_db, 3 local_incidence (degrees, signed), 4 mask (0 none, 1 layover, 2 shadow, 3
    both), 5 slant_range (m), 6 illuminated_area (sum A_gamma / A_beta), 7 foreshortening;
    in slant geometry the same without 7, rows along azimuth and columns along slant range.
    PNG and figure of the ground geometry are north-up (east to the right), the PNG with a north
    arrow drawn in (--no-arrow: none); in slant geometry they show slant range across (near range
    on the left) and the flight direction up for a right-looking radar (down for a left-looking
    one), the PNG with a flight arrow: the scene turned, never mirrored.

    \b
    Examples:
      anisoterrain sar dem3.tif -o sar3.tif --figure sar3_side.png
      anisoterrain sar dem3.tif -o sar3.png --looks 4 --seed 7 --overlay
      anisoterrain sar dem.npy --pixel-size 2 -o sar.tif --incidence 45 --radiometry gamma0
      anisoterrain sar dem3.tif -o s1.tif --heading 350 --look right --png s1.png
      anisoterrain sar dem3.tif -o slant.tif --geometry slant --look-azimuth 270
      anisoterrain sar dem3.tif -o sar3.tif --view sar3.html
    """
    from ..io import check_writable, write_together
    from ..sar import simulate
    from .options import progress

    if opts["orbit"] is not None:
        return _orbit_run(dem, opts)
    sensor, image, surface, outputs = sar_options(opts)
    targets = outputs.paths
    if len({t.resolve() for t in targets}) != len(targets):
        raise click.BadParameter("the outputs must be different files", param_hint="--output")
    check_writable(targets, opts["force"])
    with progress(4, "sar", quiet=opts["quiet"], unit="step") as bar:
        _warn_if_steep(dem, Path(dem.source).name)
        surface = surface.replace(strength=_strength(opts["strength"], dem.shape))
        bar.update(1)
        ds = simulate(dem, sensor, image=image, surface=surface)
        bar.update(2)
        writers = _writers(outputs, dem, ds)
        write_together(writers, force=opts["force"])
        bar.update(1)
    mask = ds.mask.values.astype(int)
    click.echo(
        "wrote " + ", ".join(str(path) for path in writers) + f"; layover {100 * ((mask & 1) > 0).mean():.1f} %, "
        f"shadow {100 * ((mask & 2) > 0).mean():.1f} % of the image"
    )


def _warn_if_steep(grid, name):
    """A warning on stderr when the input's median slope exceeds
    :data:`anisoterrain.generate.STEEP_MEDIAN_SLOPE_DEG`: heights not in meters, or a wrong pixel size."""
    from ..generation.terrain import STEEP_MEDIAN_SLOPE_DEG, slope_statistics

    if min(grid.shape) < 3:
        return
    median, _ = slope_statistics(grid.heights, grid.pixel_size)
    if median > STEEP_MEDIAN_SLOPE_DEG:
        click.echo(
            f"warning: input {name} has a median slope of {median:.1f} deg, above {STEEP_MEDIAN_SLOPE_DEG:g} deg "
            "(steeper than the steepest mountain ranges): check that its heights are in meters and its pixel size is "
            "right (a 16-bit PNG or .r16 holds counts); its image will be mostly layover and shadow",
            err=True,
        )


def _orbit_outputs(opts):
    """The outputs of ``sar --orbit``: {path: kind}, checked before any work."""
    refused = [name for name in ("figure", "view") if opts[name] is not None] + (["overlay"] if opts["overlay"] else [])
    if refused or opts["geometry"] != "ground" or opts["looks"] is not None:
        raise click.BadParameter(
            "--orbit writes the DEM-grid layers (-o), the radar geometry (--radar) and a PNG of gamma0_flat (--png): "
            f"it takes no --{(refused or ['geometry slant / --looks'])[0]}",
            param_hint="--orbit",
        )
    if Path(opts["output"]).suffix.lower() not in (".tif", ".tiff", ".nc"):
        raise click.BadParameter("with --orbit the output must be .tif or .nc", param_hint="--output")
    kinds = {Path(opts["output"]): "ground", Path(opts["radar"]) if opts["radar"] else None: "radar"}
    kinds.update({Path(opts["png"]) if opts["png"] else None: "png"})
    kinds.update({Path(opts["write_orbit"]) if opts["write_orbit"] else None: "orbit"})
    kinds.pop(None, None)
    if len({p.resolve() for p in kinds}) != len(kinds):
        raise click.BadParameter("the outputs must be different files", param_hint="--output")
    return kinds


def _orbit_run(dem, opts):
    """``sar --orbit``: the DEM seen from an orbit on the ellipsoid (:func:`anisoterrain.sar.orbit_image`)."""
    from ..io import check_writable, write_dataset, write_rgb_png, write_together
    from ..sar import RadarGrid, Sensor, Surface, orbit_image, scene_orbit
    from ..sar.orbit import write_orbit
    from ..viz.plot import db_picture
    from .options import progress

    kinds = _orbit_outputs(opts)
    check_writable(list(kinds), opts["force"])
    params = {key: value for key, value in (("k", opts["cosine_k"]), ("n", opts["cosine_n"])) if value is not None}
    surface = Surface(opts["backscatter"], params or None)
    place = tuple(opts["place"]) if opts["place"] else None
    radar = RadarGrid(opts["azimuth_interval"], opts["range_spacing"], place=place, spread=opts["spread"])
    with progress(3, "sar", quiet=opts["quiet"], unit="step") as bar:
        sensor = Sensor(**{key: opts[key] for key in Sensor.keywords()})
        orbit = scene_orbit(dem, opts["orbit"], sensor, place)
        bar.update(1)
        ground, image = orbit_image(dem, orbit, surface=surface, radar=radar)
        bar.update(1)
        write = {
            "ground": lambda path: lambda tmp: write_dataset(tmp, ground, variables=ORBIT_BANDS, crs=dem.crs),
            "radar": lambda path: lambda tmp: write_dataset(tmp, image),
            "png": lambda path: (
                lambda tmp: write_rgb_png(
                    tmp,
                    db_picture(ground.gamma0_flat.values, db_range=opts["db_range"], flip=not dem.north_up),
                    description="anisoterrain sar --orbit: terrain-flattened gamma0 in dB, north up, east to the right; "
                    "red where undefined (simulated area below 5 % of flat)",
                )
            ),
            "orbit": lambda path: lambda tmp: write_orbit(tmp, orbit, force=True),
        }
        write_together({path: write[kind](path) for path, kind in kinds.items()}, force=opts["force"])
        bar.update(1)
    mask = ground["mask"].values.astype(int)
    click.echo(
        "wrote " + ", ".join(str(p) for p in kinds) + f"; layover {100 * ((mask & 1) > 0).mean():.1f} %, shadow "
        f"{100 * ((mask & 2) > 0).mean():.1f} %, gamma0_flat undefined on "
        f"{100 * np.isnan(ground.gamma0_flat.values).mean():.1f} % of the nodes; heights "
        f"{ground.attrs['height_reference']}"
    )
