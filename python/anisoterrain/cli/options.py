"""Options and helpers shared by the subcommands (after rasterio's ``rio/options.py``).

Each shared option is declared here once, with one type: sizes (:data:`SIZE`, :data:`TILE_SIDE`,
Unreal's names from :data:`anisoterrain.tiles.UNREAL_SIZES`), lengths in meters
(:data:`METERS`, e.g. :func:`pixel_size_option`), the seed, the output, ``--force`` and
``--quiet``; the terrain options of ``generate`` and ``tiles`` (:data:`terrain_options`,
:data:`fbs_options`, :data:`cfbs_options`) and the models they build (:func:`fbs_model`,
:func:`cfbs_model`); ``--band`` (:func:`band_option`); and the one way a command reads a DEM
argument: :func:`dem_argument`, which declares it with ``--pixel-size``, ``--band`` (and
``--height-scale``) and hands the command body a :class:`~anisoterrain.grid.Grid` read once by
:func:`read_grid`.
"""

from __future__ import annotations

import contextlib
import re
from pathlib import Path

import click

from .._shared.errors import AnisoterrainError
from .._shared.validate import THREADS_PER_CORE, check_threads


def option_group(*options):
    """One decorator applying ``options`` in the order listed (the first is the first in --help)."""

    def decorate(command):
        for option in reversed(options):
            command = option(command)
        return command

    return decorate


class Meters(click.ParamType):
    """A finite length in meters, in the package's range of lengths (1e-9 to 1e9)."""

    name = "meters"

    def convert(self, value, param, ctx):
        from .._shared.validate import LENGTH_MAX, LENGTH_MIN, check_length

        name = param.name if param is not None else "value"
        try:
            return check_length(name, float(value))
        except (TypeError, ValueError):
            self.fail(
                f"{name} must be a finite number in [{LENGTH_MIN:g}, {LENGTH_MAX:g}] (meters), got {value!r}",
                param,
                ctx,
            )


class DrainageArea(click.ParamType):
    """A drainage area in m^2, finite and > 0 (a river network's threshold); the upper end of the
    range, the DEM's largest drainage area, is checked once the DEM is routed."""

    name = "m^2"

    def convert(self, value, param, ctx):
        import math

        try:
            area = float(value)
        except (TypeError, ValueError):
            area = math.nan
        if not (math.isfinite(area) and area > 0):
            self.fail(f"must be a drainage area in m^2 > 0 (e.g. 1e5), got {value!r}", param, ctx)
        return area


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
#: Drainage areas in m^2 (finite, > 0).
AREA = DrainageArea()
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


def dem_suffixes():
    """The extensions of the DEM writers (:data:`anisoterrain.io.FORMATS`)."""
    from ..io import FORMATS

    return tuple(FORMATS)


def figure_suffixes():
    """The extensions of the figure formats matplotlib writes (``.png``, ``.pdf``, ``.svg``, ...)."""
    from matplotlib.figure import Figure

    return tuple("." + name for name in Figure().canvas.get_supported_filetypes())


class OutputPath(click.Path):
    """An output file (or folder) of a command, with the extensions its format accepts.

    ``suffixes``: a tuple of extensions, or a function returning one (looked up when the option is
    given, so that a command's import stays light); None accepts any. ``what`` names the format
    in the message. :func:`dem_argument` refuses any :class:`OutputPath` that is, or is inside, or
    holds the command's input (:func:`check_not_input`), ``--force`` or not.
    """

    def __init__(self, suffixes=None, what="", *, folder=False, **keywords):
        keywords.setdefault("dir_okay", True)
        super().__init__(**keywords)
        self.suffixes, self.what, self.folder = suffixes, what or "format", folder

    def convert(self, value, param, ctx):
        value = super().convert(value, param, ctx)
        suffixes = self.suffixes() if callable(self.suffixes) else self.suffixes
        suffix = Path(value).suffix.lower()
        if suffixes and suffix not in suffixes:
            self.fail(
                f"{Path(value).name}: unsupported extension (unknown {self.what} {suffix.lstrip('.') or '(none)'!r}); "
                "use one of "
                f"{', '.join(suffixes)}",
                param,
                ctx,
            )
        return value


class InputPath(click.Path):
    """A second input file of a command (a strength map): outputs may not replace it either."""


def output_option(required=True, suffixes=dem_suffixes, what="DEM format"):
    """``-o/--output``: the output file, its extension one of ``suffixes`` (the DEM writers' by default)."""
    return click.option(
        "-o",
        "--output",
        "output",
        required=required,
        type=OutputPath(suffixes, what, writable=True),
        help="Output file; its extension picks the format.",
    )


def _companions(path):
    """``path`` and the files written or read with it: an ENVI pair, a sidecar."""
    from ..io import sidecar_path
    from ..io.envi import envi_paths

    path = Path(path)
    if path.suffix.lower() in (".hdr", ".dat"):
        return list(envi_paths(path))
    return [path, sidecar_path(path)]


def _same(a, b):
    """Whether two paths name one file: the same resolved path, or the same inode (a hard link)."""
    import os

    if a.resolve() == b.resolve():
        return True
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


def check_not_input(output, inputs, hint, folder=False):
    """Refuse an output that would write onto an input, ``--force`` or not.

    ``output`` clashes with an input (or its ENVI pair or sidecar) when it is the same path or the
    same inode (a hard link), when it lies inside an input folder (a Zarr store), or, unless
    ``folder`` (an output folder joined entry by entry, whose command checks its names), when it
    holds the input (a Zarr store or folder replaced whole). ``inputs``: {path: what it is}.
    """
    out = Path(output)
    for given, what in inputs.items():
        source = Path(given)
        for written in _companions(out) if not folder else [out]:
            for read in _companions(source):
                inside = read.resolve() in written.resolve().parents or (
                    not folder and written.resolve() in read.resolve().parents
                )
                if _same(written, read) or inside:
                    raise click.BadParameter(
                        f"{output} is the input {what} {source} (the same file, a hard link, or in or around its "
                        "folder): write to another file",
                        param_hint=hint,
                    )


def _check_outputs(ctx, params, inputs):
    """:func:`check_not_input` for every :class:`OutputPath` parameter of the running command."""
    if ctx is None:
        return
    for p in ctx.command.params:
        if isinstance(p.type, InputPath) and params.get(p.name):
            inputs[params[p.name]] = f"of {max(p.opts, key=len)}"
    for param in ctx.command.params:
        if isinstance(param.type, OutputPath) and params.get(param.name):
            hint = max(param.opts, key=len) if param.param_type_name == "option" else param.human_readable_name
            check_not_input(params[param.name], inputs, hint, folder=param.type.folder)


force_option = click.option("--force", is_flag=True, help="Overwrite an existing output.")
quiet_option = click.option("-q", "--quiet", is_flag=True, help="No progress bar.")
seed_option = click.option(
    "--seed", type=click.IntRange(0, 2**64 - 1), default=0, show_default=True, help="Random seed."
)
threads_option = click.option(
    "--threads",
    type=click.IntRange(min=1),
    default=None,
    callback=lambda ctx, param, value: check_threads(value, "--threads"),
    help=f"Worker threads (all cores by default; at most {THREADS_PER_CORE} per core, more are capped with a warning).",
)

#: ``--moment``: the moment of the increments the directional estimator averages
#: (:attr:`anisoterrain.analysis.EstimatorSpec.moment`), wherever the estimator's options are offered.
moment_option = click.option(
    "--moment",
    type=click.Choice(["1", "2"]),
    default="2",
    show_default=True,
    help="Moment of the increments at each lag: 2 the variogram E[df^2] (reported as its Gaussian-equivalent "
    "mean |df|, sqrt(2 E[df^2] / pi)), 1 the madogram E|df|.",
)


def _checked_crs(value):
    """``--crs`` as given, if it is a CRS rasterio knows (an empty or unknown one is refused)."""
    from ..io import check_crs

    try:
        return check_crs(value)
    except AnisoterrainError as err:
        raise click.BadParameter(str(err), param_hint="--crs") from None


#: ``--periodic``: the terrain wraps around (generate fbs/cfbs/bands, tiles fbs/cfbs).
periodic_option = click.option(
    "--periodic",
    is_flag=True,
    help="Wrap-around terrain: opposite edges join seamlessly (the last row and column repeat the first), by "
    "spectral synthesis on the torus; for repeating game worlds. Replaces --method.",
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
        callback=lambda ctx, param, value: _checked_crs(value),
        help="Coordinate reference system of the output, e.g. EPSG:32633: kept by .tif, .hdr/.dat, .nc, "
        ".zarr and the sidecars of .npy, .png and .r16 (meshes store none).",
    ),
    click.option(
        "--stream",
        type=click.IntRange(1, 2),
        default=1,
        show_default=True,
        help="Version of the normal stream: 1 (Philox4x64, the terrains of earlier releases) or 2 (Philox4x32 "
        "in SIMD lanes, faster); recorded in the output's attributes.",
    ),
    threads_option,
    periodic_option,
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


def periodic_method(opts, method):
    """``"periodic"`` with ``--periodic`` (refusing an explicit ``--method``), else ``method``;
    pops the flag from ``opts``."""
    if not opts.pop("periodic", False):
        return method
    ctx = click.get_current_context(silent=True)
    if ctx is not None and ctx.get_parameter_source("method") is not click.core.ParameterSource.DEFAULT:
        raise click.BadParameter(
            "--periodic has its own synthesis on the torus: give no --method", param_hint="--method"
        )
    return "periodic"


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
    method, net = periodic_method(opts, opts.pop("method")), opts.pop("net")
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
    return model, periodic_method(opts, opts.pop("method")), "triangle"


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


def height_scale_option(help="Meters per count of a 16-bit PNG or .r16 without its sidecar."):
    """``--height-scale`` in meters per count (:data:`METERS`)."""
    return click.option("--height-scale", type=METERS, default=None, help=help)


class PixelSize(click.ParamType):
    """A DEM's spacing in meters: ``D`` (square pixels) or ``DX,DY``, finite and > 0."""

    name = "pixel size"

    def get_metavar(self, param, ctx=None):
        return "D|DX,DY"

    def convert(self, value, param, ctx):
        if isinstance(value, (float, tuple)):
            return value
        try:
            parts = [float(v) for v in str(value).split(",")]
        except ValueError:
            parts = []
        from .._shared.validate import LENGTH_MAX, LENGTH_MIN

        if len(parts) not in (1, 2) or not all(LENGTH_MIN <= p <= LENGTH_MAX for p in parts):
            self.fail(
                f"expected D or DX,DY in meters, each in [{LENGTH_MIN:g}, {LENGTH_MAX:g}], got {value!r}", param, ctx
            )
        return parts[0] if len(parts) == 1 else tuple(parts)


#: A DEM's ``--pixel-size``: D or DX,DY in meters.
PIXEL_SIZE = PixelSize()

#: What a DEM argument does with a file that has no spacing of its own (a .npy without its
#: sidecar) and no ``--pixel-size``: refuse it, read it in pixels, or take the reader's one meter.
NO_SPACING = ("refuse", "pixels", "meter")


def dem_argument(
    name="dem",
    *,
    metavar=None,
    height_scale=False,
    no_spacing="refuse",
    geographic_ok=False,
    pixel_size_help="Pixel size in meters, D or DX,DY, for a DEM without georeferencing (a .npy without sidecar); "
    "a georeferenced DEM has its own.",
):
    """The DEM argument of a command, read once into a :class:`anisoterrain.grid.Grid`.

    A decorator (in the spirit of rasterio's ``file_in_handler``, which parses a file argument
    before the command runs) that declares the argument ``name`` with ``--pixel-size``
    (:data:`PIXEL_SIZE`), ``--band`` (:func:`band_option`) and, with ``height_scale=True``,
    ``--height-scale``; reads the file once with :func:`read_grid` before the command body
    runs; and calls the body with ``name`` bound to the Grid (its ``source`` is the path). The
    body gets ``pixel_size``, ``band`` and ``height_scale`` too only if its signature names them.

    ``no_spacing`` is one of :data:`NO_SPACING`; ``geographic_ok`` a bool, or a function of the
    command's parameters (a dict) that says whether a DEM in degrees is accepted (convert
    accepts one when it reprojects it).
    """
    import functools
    import inspect

    if no_spacing not in NO_SPACING:
        raise ValueError(f"no_spacing must be one of {NO_SPACING}, got {no_spacing!r}")  # a programming error

    def decorate(command):
        wanted = set(inspect.signature(command).parameters)

        @functools.wraps(command)
        def read_then_run(**params):
            from ..io.netcdf_zarr import missing_chunks_allowed

            _check_outputs(click.get_current_context(silent=True), params, {params[name]: "DEM"})
            given = {key: params.pop(key, None) for key in ("pixel_size", "band", "height_scale")}
            accepted = geographic_ok(params) if callable(geographic_ok) else bool(geographic_ok)
            with missing_chunks_allowed(params.pop("allow_missing", False)):
                params[name] = read_grid(
                    params[name],
                    **given,
                    takes_height_scale=height_scale,
                    no_spacing=no_spacing,
                    geographic_ok=accepted,
                )
            params.update({key: value for key, value in given.items() if key in wanted})
            return command(**params)

        options = [
            click.argument(name, metavar=metavar, type=click.Path(dir_okay=True)),
            click.option("--pixel-size", type=PIXEL_SIZE, default=None, help=pixel_size_help),
        ]
        if height_scale:
            options.append(height_scale_option())
        options.append(band_option())
        options.append(
            click.option(
                "--allow-missing",
                is_flag=True,
                help="Read the missing chunks of a Zarr DEM as NaN (refused by default: a copy cut short).",
            )
        )
        return option_group(*options)(read_then_run)

    return decorate


def read_grid(
    path,
    pixel_size=None,
    band=None,
    height_scale=None,
    *,
    takes_height_scale=False,
    no_spacing="refuse",
    geographic_ok=False,
    param_hint="--pixel-size",
):
    """The DEM file at ``path`` as a :class:`~anisoterrain.grid.Grid`, read once by
    :func:`anisoterrain.grid.as_grid` (the one reader of :mod:`anisoterrain.io` for its format),
    with the checks every command makes of its DEM.

    - A ``.npy`` without its sidecar has no spacing: without ``pixel_size`` it is refused, read
      in pixels or at the reader's one meter, as ``no_spacing`` says (:data:`NO_SPACING`).
    - A 16-bit ``.png`` or ``.r16`` without its sidecar holds counts: it needs ``pixel_size`` and
      ``height_scale`` (meters per count); a command without ``--height-scale``
      (``takes_height_scale`` False) says how to give them.
    - A georeferenced DEM (a CRS, or coordinates in degrees) has its own spacing: a
      ``pixel_size`` that disagrees with it is refused, naming both; an equal one is accepted. A
      ``pixel_size`` replaces the spacing of a DEM without georeferencing, its first node kept.
    - A DEM in a geographic CRS (degrees) is refused unless ``geographic_ok`` (a command that
      reprojects it or measures in meters on the ellipsoid).
    - Without ``band`` a note on stderr says that band 1 of a multi-band file is read
      (:func:`note_bands`).
    """
    from ..grid import as_grid
    from ..io import COUNT_FORMATS, lacks_sidecar

    given, path = path, Path(path)
    if not path.exists():
        raise FileNotFoundError(f"no such DEM file: {path}")
    if path.is_dir() and path.suffix.lower() != ".zarr":
        raise IsADirectoryError(f"the DEM {path} is a folder, not a file")
    _check_spacing_known(path, pixel_size, height_scale, takes_height_scale, no_spacing, param_hint)
    counts = path.suffix.lower() in COUNT_FORMATS and lacks_sidecar(path)
    grid = as_grid(
        given,
        band=band,
        pixel_size=pixel_size if counts else None,
        height_scale=height_scale if counts else None,
    )
    if band is None:
        note_bands(path)
    if grid.geographic and not geographic_ok:
        raise AnisoterrainError(
            f"the DEM {path.name} is in a geographic CRS (degrees); reproject it to a projected CRS in meters: "
            f"anisoterrain convert {path.name} {path.stem}_utm.tif --crs utm"
        )
    if grid.crs or grid.geographic:
        return _own_spacing(grid, pixel_size, path.name)
    if pixel_size is not None:
        return grid.with_pixel_size(pixel_size)
    if no_spacing == "pixels" and lacks_sidecar(path):
        return _in_pixels(grid)
    return grid


def _check_spacing_known(path, pixel_size, height_scale, takes_height_scale, no_spacing, param_hint):
    """Refuse a file without a sidecar whose spacing (and, for 16-bit counts, height scale) is not
    given, before it is read."""
    from ..io import COUNT_FORMATS, lacks_sidecar, sidecar_path

    if not lacks_sidecar(path):
        return
    side = sidecar_path(path).name
    if path.suffix.lower() not in COUNT_FORMATS:
        if pixel_size is None and no_spacing == "refuse":
            raise click.BadParameter(
                f"input {path.name} has no sidecar {side} with its spacing: give --pixel-size", param_hint=param_hint
            )
        return
    if takes_height_scale and pixel_size is not None and height_scale is not None:
        return
    if path.suffix.lower() == ".png":  # a picture (RGB, RGBA, 8-bit) is refused as such first
        from ..io.raster16 import check_png_heightmap

        check_png_heightmap(path)
    if takes_height_scale:
        fix = "give --pixel-size and --height-scale (meters per count)"
    else:
        fix = (
            f"write its sidecar {side} with its pixel_size and height_scale (docs/formats.md), or convert it to "
            f"meters first: anisoterrain convert {path.name} {path.stem}.tif --pixel-size D --height-scale S"
        )
    raise click.BadParameter(
        f"input {path.name} has no sidecar {side}: its 16-bit counts have no pixel size and no height scale; {fix}",
        param_hint=param_hint,
    )


def _own_spacing(grid, pixel_size, name):
    """A georeferenced grid: its spacing is its own; a ``--pixel-size`` may only repeat it."""
    import math

    if pixel_size is None:
        return grid
    from ..io import COORDINATE_RTOL, pixel_size_pair

    given = pixel_size_pair(pixel_size)
    if all(math.isclose(a, b, rel_tol=COORDINATE_RTOL) for a, b in zip(given, grid.pixel_size)):
        return grid
    shown = f"{given[0]:g}" if given[0] == given[1] else f"{given[0]:g},{given[1]:g}"
    dx, dy = grid.pixel_size
    raise click.UsageError(
        f"--pixel-size {shown} m disagrees with the DEM's own spacing {dx:g} x {dy:g} m ({name} is georeferenced, "
        f"{grid.crs or 'in degrees'}): leave --pixel-size out, or resample the DEM first (anisoterrain convert "
        f"{name} OUT.tif --crs CRS --resolution D)"
    )


def _in_pixels(grid):
    """The grid of a file without spacing, in pixels: lags and lengths are counted in pixels."""
    import dataclasses

    import numpy as np

    rows, cols = grid.shape
    attrs = {k: v for k, v in grid.attrs.items() if k not in ("pixel_size", "pixel_size_y")}
    return dataclasses.replace(
        grid,
        pixel_size=(1.0, 1.0),
        x=np.arange(cols, dtype=np.float64),
        y=np.arange(rows, dtype=np.float64),
        units="pixel",
        attrs=attrs,
    )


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


@contextlib.contextmanager
def progress(total, desc, quiet=False, unit="it"):
    """A progress bar on stderr (only on a terminal), or a silent stand-in when quiet."""
    from .._shared.progress import progress_bar

    bar = progress_bar(total, desc=desc, unit=unit, show=not quiet)
    try:
        yield bar
    finally:
        bar.close()


class PresetName(click.ParamType):
    """The name of an erosion preset (:data:`anisoterrain.landforms.erosion.PRESETS`), looked up only
    when the option is given or --help lists it (so that importing a command stays light)."""

    name = "preset"

    def get_metavar(self, param, ctx=None):
        from ..landforms.erosion import PRESETS

        return "[" + "|".join(PRESETS) + "]"

    def convert(self, value, param, ctx):
        from ..landforms.erosion import PRESETS

        if value not in PRESETS:
            self.fail(f"must be one of {', '.join(PRESETS)}, got {value!r}", param, ctx)
        return value


PRESET = PresetName()


def erode_option(help_text):
    """``--erode PRESET`` of ``generate fbs|cfbs|bands|afbf`` and ``generate like``."""
    return click.option("--erode", "erode_preset", type=PRESET, default=None, help=help_text)


#: The sensor of the SAR commands: altitude, incidence, flight heading or look azimuth, look side.
sensor_options = option_group(
    click.option(
        "--altitude",
        type=float,
        default=700e3,
        show_default=True,
        help="Sensor height above z = 0 (flat earth) or above the ellipsoid (--orbit circular), meters.",
    ),
    click.option(
        "--incidence",
        type=float,
        default=35.0,
        show_default=True,
        help="Look angle at the scene centre, degrees in (0, 90).",
    ),
    click.option(
        "--heading",
        type=float,
        default=None,
        help="Flight direction, degrees clockwise from north (Sentinel-1: ~350 ascending, ~190 descending).",
    ),
    click.option(
        "--look",
        "look_side",
        type=click.Choice(["right", "left"]),
        default="right",
        show_default=True,
        help="Side the radar looks to along its flight.",
    ),
    click.option(
        "--look-azimuth",
        type=float,
        default=None,
        help="Instead of --heading: look direction, degrees CCW from east (default 90: looking north).",
    ),
)

#: Where the SAR commands' sensor flies on the earth: an orbit file, or a circular orbit built from
#: the sensor options; and where a DEM without CRS lies.
orbit_options = option_group(
    click.option(
        "--orbit",
        "orbit",
        type=InputPath(),
        default=None,
        metavar="FILE|circular",
        help="Fly a real orbit on the WGS84 ellipsoid: a state-vector file (.csv, .json, Sentinel-1 .EOF) or "
        "'circular' (a circular orbit from --altitude, --incidence, --heading/--look-azimuth and --look at the "
        "DEM's centre).",
    ),
    click.option(
        "--place",
        type=float,
        nargs=2,
        default=None,
        metavar="LON LAT",
        help="With --orbit, where a DEM without CRS lies (its x, y meters around that point).",
    ),
    click.option(
        "--write-orbit",
        type=OutputPath((".csv", ".json", ".eof", ".xml"), "orbit format"),
        default=None,
        help="With --orbit, also write the orbit used (.csv, .json or .EOF).",
    ),
)
