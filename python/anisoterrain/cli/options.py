"""Options and helpers shared by the subcommands (after rasterio's ``rio/options.py``).

Each shared option is declared here once, with one type: sizes (:data:`SIZE`, :data:`TILE_SIDE`,
Unreal's names from :data:`anisoterrain.tiles.UNREAL_SIZES`), lengths in meters
(:data:`METERS`, e.g. :func:`pixel_size_option`), the seed, the output, ``--force`` and
``--quiet``; the terrain options of ``generate`` and ``tiles`` (:data:`terrain_options`,
:data:`fbs_options`, :data:`cfbs_options`) and the models they build (:func:`fbs_model`,
:func:`cfbs_model`); ``--band`` (:func:`band_option`); and the one way a command reads a DEM
argument (:func:`read_dem_argument`, or :func:`dem_input` for a command that hands the file to
the API).
"""

from __future__ import annotations

import contextlib
import re
import sys
from pathlib import Path

import click

from .._shared.errors import AnisoterrainError


def option_group(*options):
    """One decorator applying ``options`` in the order listed (the first is the first in --help)."""

    def decorate(command):
        for option in reversed(options):
            command = option(command)
        return command

    return decorate


class Meters(click.ParamType):
    """A finite length > 0 in meters."""

    name = "meters"

    def convert(self, value, param, ctx):
        from .._shared.validate import check_positive

        name = param.name if param is not None else "value"
        try:
            return check_positive(name, float(value), " (meters)")
        except (TypeError, ValueError):
            self.fail(f"{name} must be a finite number > 0 (meters), got {value!r}", param, ctx)


class Size(click.ParamType):
    """``N``, ``ROWSxCOLS`` or an Unreal name (``unreal-2017``) as (rows, cols); with
    ``square=True`` only ``N`` or a name, as one int."""

    def __init__(self, square=False):
        self.square = square
        self.name = "side" if square else "size"

    def convert(self, value, param, ctx):
        from ..generation.tiles import UNREAL_SIZES

        if isinstance(value, (int, tuple)):
            return value
        text = str(value).strip().lower()
        named = {f"unreal-{n}": n for n in UNREAL_SIZES}
        if text in named:
            return named[text] if self.square else (named[text], named[text])
        match = re.fullmatch(r"(\d+)" if self.square else r"(\d+)(?:x(\d+))?", text)
        shape = (int(match.group(1)), int(match.group(match.lastindex))) if match else None
        if shape is None or min(shape) < 2:
            what = "N >= 2" if self.square else "N or ROWSxCOLS (at least 2x2)"
            self.fail(f"expected {what} or one of {', '.join(named)}, got {value!r}", param, ctx)
        return shape[0] if self.square else shape


class Band(click.ParamType):
    """A band of a multi-band input: digits are a 1-based index, anything else a band's name.

    The file checks the value (:func:`anisoterrain.io.read_dem`): its message names its bands.
    """

    name = "band"

    def convert(self, value, param, ctx):
        text = str(value).strip()
        return int(text) if re.fullmatch(r"[+-]?\d+", text) else text


#: Lengths in meters (finite, > 0).
METERS = Meters()
#: A terrain's size: N, ROWSxCOLS or an Unreal name -> (rows, cols).
SIZE = Size()
#: A square tile's side: N or an Unreal name -> int.
TILE_SIDE = Size(square=True)


def pixel_size_option(default=None, help="Point spacing in meters."):
    """``--pixel-size`` in meters (:data:`METERS`)."""
    return click.option("--pixel-size", type=METERS, default=default, show_default=default is not None, help=help)


def band_option():
    """``--band N or NAME``: the band of a multi-band DEM (1-based, or a band's description)."""
    return click.option(
        "--band",
        type=Band(),
        default=None,
        help="Band of a multi-band DEM to read: 1-based index or name (a GeoTIFF band's description, "
        "a NetCDF/Zarr variable). Default: band 1 (NetCDF/Zarr: height).",
    )


def output_option(required=True):
    return click.option(
        "-o",
        "--output",
        "output",
        required=required,
        type=click.Path(dir_okay=True, writable=True),
        help="Output file; its extension picks the format.",
    )


force_option = click.option("--force", is_flag=True, help="Overwrite an existing output.")
quiet_option = click.option("-q", "--quiet", is_flag=True, help="No progress bar.")
seed_option = click.option(
    "--seed", type=click.IntRange(0, 2**64 - 1), default=0, show_default=True, help="Random seed."
)
threads_option = click.option(
    "--threads", type=click.IntRange(min=1), default=None, help="Worker threads (all cores by default)."
)

#: Options every terrain command shares (generate fbs/cfbs, tiles fbs/cfbs).
terrain_options = option_group(
    seed_option,
    pixel_size_option(2.0),
    click.option("--reference-length", type=METERS, default=None, help="Models' reference length L in meters."),
    click.option(
        "--world-scale",
        type=int,
        default=None,
        help="Coarsest MPD spacing in pixels (a power of two): one unbounded world per seed.",
    ),
    click.option(
        "--dtype",
        type=click.Choice(["float32", "float64"]),
        default="float32",
        show_default=True,
        help="Sample type of the heights, kept by .tif, .hdr/.dat, .npy, .nc, .zarr and .obj; "
        ".png, .r16 (16-bit counts) and .glb (float32) refuse float64.",
    ),
    click.option(
        "--crs",
        default=None,
        help="Coordinate reference system of the output, e.g. EPSG:32633: kept by .tif, .hdr/.dat, .nc, "
        ".zarr and the sidecars of .npy, .png and .r16 (meshes store none).",
    ),
    threads_option,
)

#: FBS model options (shared by `generate fbs` and `tiles fbs`).
fbs_options = option_group(
    click.option("--hurst", type=float, required=True, help="Hurst exponent H in (0, 1); D = 3 - H."),
    click.option("--sigma", type=float, default=1.0, show_default=True, help="Increment deviation at lag L, meters."),
    click.option(
        "--net",
        type=click.Choice(["triangle", "quad", "diamond-square"]),
        default="triangle",
        show_default=True,
        help="Net of the midpoint displacement (--method mpd only).",
    ),
    click.option(
        "--method",
        type=click.Choice(["mpd", "stein", "spectral"]),
        default="mpd",
        show_default=True,
        help="mpd: random midpoint displacement; stein: exact fBm (Stein 2002); spectral: FFT synthesis.",
    ),
)


def ridge_bearing_option(detail=""):
    """``--ridge-bearing`` in degrees clockwise from north (generate and tiles cfbs, generate bands),
    one help text with a model's ``detail`` after it."""
    return click.option(
        "--ridge-bearing",
        type=float,
        default=None,
        help="Instead of --azimuth: compass bearing (degrees CW from north) along which ridges run" + (detail or "."),
    )


def check_azimuth_or_ridge(azimuth, ridge_bearing):
    """--azimuth and --ridge-bearing exclude each other."""
    if azimuth is not None and ridge_bearing is not None:
        raise click.BadParameter("give --azimuth or --ridge-bearing, not both", param_hint="--ridge-bearing")


#: CFBS model options (shared by `generate cfbs` and `tiles cfbs`).
cfbs_options = option_group(
    click.option("--hx", type=float, required=True, help="Hurst exponent along the model's x axis."),
    click.option("--hy", type=float, required=True, help="Hurst exponent along the model's y axis."),
    click.option("--sigma-x", type=float, default=1.0, show_default=True),
    click.option("--sigma-y", type=float, default=1.0, show_default=True),
    click.option("--p", "p", type=float, default=0.5, show_default=True, help="Weight of the x process, [0, 1]."),
    click.option(
        "--rho", type=float, default=0.0, show_default=True, help="Correlation of the processes' draws, [-1, 1]."
    ),
    click.option(
        "--azimuth",
        type=float,
        default=None,
        help="Direction of the model's x axis, degrees CCW from east (the grid's x); 0 by default.",
    ),
    ridge_bearing_option(),
    click.option(
        "--method",
        type=click.Choice(["mpd", "exact"]),
        default="mpd",
        show_default=True,
        help="mpd: 1D midpoint displacement; exact: Davies-Harte, rho = 0 only.",
    ),
)


def fbs_model(opts):
    """(model, method, net) from the FBS options; pops them from ``opts``."""
    from ..models.base import FBS

    model = _model(FBS, hurst=("--hurst", opts.pop("hurst")), sigma=("--sigma", opts.pop("sigma")))
    method, net = opts.pop("method"), opts.pop("net")
    ctx = click.get_current_context(silent=True)
    explicit = ctx is not None and ctx.get_parameter_source("net") is not click.core.ParameterSource.DEFAULT
    if method != "mpd" and explicit:
        raise click.BadParameter(f"applies to --method mpd only (--method {method} has no net)", param_hint="--net")
    return model, method, net


def cfbs_model(opts):
    """(model, method, net) from the CFBS options; pops them from ``opts``."""
    from ..models.base import CFBS

    names = ("hx", "hy", "sigma_x", "sigma_y", "p", "rho", "azimuth", "ridge_bearing")
    params = {n: ("--" + n.replace("_", "-"), opts.pop(n)) for n in names}
    check_azimuth_or_ridge(params["azimuth"][1], params["ridge_bearing"][1])
    if params["azimuth"][1] is None:
        params["azimuth"] = ("--azimuth", 0.0)
    model = _model(CFBS, **params)
    return model, opts.pop("method"), "triangle"


def _model(cls, **params):
    """Build a model; a bad parameter becomes a BadParameter naming its option."""
    values = {name: value for name, (_, value) in params.items()}
    try:
        return cls(**values)
    except ValueError as err:
        message = str(err)
        for name, (hint, _) in params.items():
            if message.startswith(name + " "):
                raise click.BadParameter(message, param_hint=hint) from None
        raise


def as_click_error(build, option_of):
    """Run ``build()``; a ValueError becomes a BadParameter naming the option its message starts with."""
    try:
        return build()
    except ValueError as err:
        message = str(err)
        for prefix, option in option_of.items():
            if message.startswith(prefix):
                raise click.BadParameter(message, param_hint=option) from None
        raise


#: Extensions whose files hold 16-bit counts and keep their spacing and height scale in a sidecar.
COUNT_FORMATS = (".png", ".r16")


def height_scale_option(help="Meters per count of a 16-bit PNG or .r16 without its sidecar."):
    """``--height-scale`` in meters per count (:data:`METERS`)."""
    return click.option("--height-scale", type=METERS, default=None, help=help)


def read_dem_argument(
    path,
    pixel_size=None,
    param_hint="--pixel-size",
    height_scale=None,
    takes_height_scale=False,
    needs_spacing=True,
    band=None,
    geographic_ok=False,
):
    """The DEM file at ``path`` as a DataArray (:func:`anisoterrain.io.read_dem`), for a command.

    A ``.npy`` without its sidecar needs ``pixel_size`` (unless ``needs_spacing=False``: a map
    whose values alone matter); a 16-bit ``.png`` or ``.r16`` without one needs ``pixel_size``
    and ``height_scale`` (meters per count; a command without ``--height-scale``,
    ``takes_height_scale`` False, says how to give them). A given ``pixel_size`` replaces the
    spacing of a DEM without a CRS, its first node kept where it is; a DEM with a CRS has its
    spacing in its georeferencing, and ``pixel_size`` is refused for it rather than silently
    moving it. A DEM in a geographic CRS (degrees) is refused, unless ``geographic_ok`` (a
    command that reprojects it). ``band`` (``--band``) picks the
    band of a multi-band file; without it, a note on stderr says that band 1 is read
    (:func:`note_bands`).
    """
    import numpy as np
    import xarray as xr

    from ..io import read_dem

    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"no such DEM file: {path}")
    if path.is_dir() and path.suffix.lower() != ".zarr":
        raise IsADirectoryError(f"the DEM {path} is a folder, not a file")
    sidecar_less = path.suffix.lower() == ".npy" and not Path(f"{path}.json").exists()
    if sidecar_less and pixel_size is None and needs_spacing:
        raise click.BadParameter(
            f"input {path.name} has no sidecar {path.name}.json with its spacing: give --pixel-size",
            param_hint=param_hint,
        )
    if path.suffix.lower() == ".png" and path.exists():
        from ..io.raster16 import check_png_heightmap

        check_png_heightmap(path)
    counts = path.suffix.lower() in COUNT_FORMATS and not Path(f"{path}.json").exists()
    if counts and (pixel_size is None or height_scale is None):
        if takes_height_scale:
            fix = "give --pixel-size and --height-scale (meters per count)"
        else:
            fix = (
                f"write its sidecar {path.name}.json with its pixel_size and height_scale (docs/formats.md), "
                "or read it with `anisoterrain sar --pixel-size --height-scale`"
            )
        raise click.BadParameter(
            f"input {path.name} has no sidecar {path.name}.json: its 16-bit counts have no pixel size and no height "
            f"scale; {fix}",
            param_hint=param_hint,
        )
    try:
        dem = read_dem(path, band=band)
    except (OSError, RuntimeError) as err:  # rasterio and NumPy errors on unreadable files
        raise AnisoterrainError(f"cannot read the input DEM {path}: {err}") from None
    if counts:
        dem = dem * height_scale
        dem.attrs.update(input_meters_per_count=float(height_scale), units="m")
    if band is None:
        note_bands(path)
    if dem.attrs.get("crs"):
        from ..io import crs_is_geographic

        if crs_is_geographic(dem.attrs["crs"]) and not geographic_ok:
            raise AnisoterrainError(
                f"the DEM {path.name} is in a geographic CRS (degrees); reproject it to a projected CRS in meters: "
                f"anisoterrain convert {path.name} {path.stem}_utm.tif --crs utm"
            )
        if pixel_size is not None:
            raise click.BadParameter(
                f"{path.name} is georeferenced ({dem.attrs['crs']}, pixels of "
                f"{float(abs(dem.x[1] - dem.x[0])) if dem.sizes['x'] > 1 else 'unknown'} m): its spacing is its own; "
                "leave --pixel-size out (it is for DEMs without georeferencing, such as a .npy without sidecar)",
                param_hint=param_hint,
            )
    if pixel_size is not None:
        rows, cols = dem.shape  # read_dem gives y increasing with the row
        x0, y0 = float(dem.x[0]), float(dem.y[0])
        coords = {"y": y0 + np.arange(rows) * pixel_size, "x": x0 + np.arange(cols) * pixel_size}
        attrs = dict(dem.attrs, pixel_size=pixel_size)
        dem = xr.DataArray(np.asarray(dem.values), dims=("y", "x"), coords=coords, attrs=attrs)
    return dem


def note_bands(path, names=None):
    """A note on stderr when a GeoTIFF or ENVI file of several bands is read without ``--band``.

    ``names``: the bands of ``path`` (:func:`anisoterrain.io.band_names`), when known.
    """
    path = Path(path)
    if path.suffix.lower() not in (".tif", ".tiff", ".hdr", ".dat"):
        return  # NetCDF and Zarr: a file of several variables without height needs --band
    if names is None:
        from ..io import band_names

        names = band_names(path)
    if len(names) > 1:
        click.echo(
            f"note: input {path.name} has {len(names)} bands ({', '.join(names)}); reading band 1 ({names[0]}); "
            "give --band N or NAME to read another",
            err=True,
        )


def dem_input(path, band=None):
    """The DEM input of a command that hands it to the API (analyze, fit, refine, generate like).

    ``path`` itself (the API reads it, band 1) when ``band`` is None or the file has one band;
    otherwise the DataArray of that band (:func:`anisoterrain.io.read_dem`). A ``band`` the
    file does not have is a ValueError naming its bands; a multi-band file without ``band``
    gets the note of :func:`note_bands`.
    """
    from ..io import band_index, band_names, read_dem

    try:
        names = band_names(path)
    except (OSError, RuntimeError, ValueError) as err:  # unreadable: the API says so, as for any file
        if band is None:
            return path
        raise AnisoterrainError(f"cannot read the input DEM {path}: {err}") from None
    band_index(band, names, Path(path).name)
    if band is None:
        note_bands(path, names)
    return path if band is None or len(names) == 1 else read_dem(path, band=band)


@contextlib.contextmanager
def progress(total, desc, quiet=False, unit="it"):
    """A tqdm progress bar on stderr, or a silent stand-in when quiet."""
    from tqdm.auto import tqdm

    bar = tqdm(total=total, desc=desc, unit=unit, disable=quiet or None, file=sys.stderr, leave=False)
    try:
        yield bar
    finally:
        bar.close()
