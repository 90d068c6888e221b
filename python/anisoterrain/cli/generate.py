"""``anisoterrain generate fbs|cfbs``: make a terrain and write it in the format of -o's extension."""

from __future__ import annotations


import click

from .options import force_option, output_option, parse_size, quiet_option, seed_option

#: Above this many points a chunked run shows per-chunk progress; an in-memory run shows bands.
PROGRESS_POINTS = 4_000_000

#: Memory a writer may need beyond the array it writes, as a multiple of the array (a
#: flipped or quantised copy for rasters; vertices, faces and text for meshes).
WRITE_FACTOR = {".obj": 16.0, ".glb": 8.0}
DEFAULT_WRITE_FACTOR = 1.0


def _origin(ctx, param, value):
    if value is None:
        return None
    try:
        x, y = (float(v) for v in value.split(","))
    except ValueError:
        raise click.BadParameter(f"expected X,Y in meters, got {value!r}", param_hint="--origin") from None
    return x, y


def terrain_options(command):
    """Options every terrain command shares (generate fbs/cfbs, tiles fbs/cfbs)."""
    return _stack(
        click.option("--size", default="1025", show_default=True, help="N, ROWSxCOLS or an Unreal name (unreal-2017)."),
        seed_option,
        click.option("--pixel-size", type=float, default=2.0, show_default=True, help="Point spacing in meters."),
        click.option("--relief", type=float, default=None, help="Rescale heights to span [0, RELIEF] meters."),
        click.option("--reference-length", type=float, default=None, help="Models' reference length L in meters."),
        click.option("--world-scale", type=int, default=None, help="Coarsest MPD spacing in pixels (a power of two): one unbounded world per seed."),
        click.option("--dtype", type=click.Choice(["float32", "float64"]), default="float32", show_default=True),
        click.option("--crs", default=None, help="Coordinate reference system for GeoTIFF output, e.g. EPSG:32633."),
        click.option("--origin", callback=_origin, default=None, help="X,Y of the first point in meters (GeoTIFF)."),
        click.option("--threads", type=click.IntRange(min=1), default=None, help="Worker threads (all cores by default)."),
    )(command)


def output_options(command):
    return _stack(
            output_option(),
            force_option,
            quiet_option,
            click.option("--chunk", type=click.IntRange(min=16), default=None, help="Generate and write in CHUNKxCHUNK blocks (Dask), never holding the terrain in memory."),
            click.option("--scheduler", type=click.Choice(["threads", "processes", "distributed", "synchronous"]), default="threads", show_default=True, help="Dask scheduler for --chunk."),
            click.option("--address", default=None, help="tcp://HOST:PORT of an existing Dask scheduler (implies --scheduler distributed)."),
            click.option("--cog", is_flag=True, help="Write a Cloud-Optimized GeoTIFF."),
            click.option("--decimate", type=click.IntRange(min=1), default=None, help="Meshes (.obj, .glb): keep every K-th point."),
    )(command)


def run_generation(model, *, method, net, opts):
    """Validate the shared options, generate (in memory or in chunks) and write atomically."""
    from ..io import format_for
    from .options import check_output

    shape = parse_size(opts["size"])
    output = opts["output"]
    format_for(output)  # an unknown extension fails before any work
    check_output(output, opts["force"])
    for name in ("pixel_size", "relief", "reference_length"):
        value = opts.get(name)
        if value is not None and not value > 0:
            raise click.BadParameter(f"must be > 0, got {value}", param_hint="--" + name.replace("_", "-"))
    kwargs = dict(
        seed=opts["seed"],
        method=method,
        net=net,
        pixel_size=opts["pixel_size"],
        dtype=opts["dtype"],
        relief=opts["relief"],
        reference_length=opts["reference_length"],
        world_scale=opts["world_scale"],
        threads=opts["threads"],
    )
    write_options = {k: v for k, v in (("crs", opts["crs"]), ("origin", opts["origin"])) if v is not None}
    if opts["cog"]:
        write_options["cog"] = True
    if opts["decimate"]:
        if not str(output).lower().endswith((".obj", ".glb")):
            raise click.BadParameter("applies to mesh outputs (.obj, .glb) only", param_hint="--decimate")
        write_options["decimate"] = opts["decimate"]
    if opts["chunk"]:
        from ..chunked import write_chunked

        write_chunked(
            model,
            shape,
            output,
            chunks=opts["chunk"],
            scheduler="distributed" if opts["address"] else opts["scheduler"],
            address=opts["address"],
            force=opts["force"],
            progress=not opts["quiet"],
            write_options=write_options,
            **kwargs,
        )
    else:
        from pathlib import Path

        from .. import generate as generate_terrain
        from ..generate import MEMORY_FACTOR, check_memory
        from ..io import write_dem

        # The whole job, generation and writing, must fit: refuse before computing anything.
        write_factor = WRITE_FACTOR.get(Path(output).suffix.lower(), DEFAULT_WRITE_FACTOR)
        check_memory(shape, opts["dtype"], factor=MEMORY_FACTOR + write_factor)
        big = shape[0] * shape[1] >= PROGRESS_POINTS
        dem = generate_terrain(model, shape, progress=big and not opts["quiet"], **kwargs)
        write_dem(output, dem, force=opts["force"], **write_options)
    if not opts["quiet"]:
        click.echo(f"wrote {output} ({shape[0]} x {shape[1]})", err=True)


@click.group()
def generate():
    """Generate a fractal terrain (FBS or CFBS) and write it.

    \b
    The output format follows the extension of -o: .tif (GeoTIFF), .npy, .png (16-bit
    with a JSON sidecar), .r16 (RAW for game engines), .hdr/.dat (ENVI), .obj, .glb,
    .nc (NetCDF), .zarr.
    """


def _stack(*options):
    def decorate(command):
        for option in reversed(options):
            command = option(command)
        return command

    return decorate


#: FBS model options (shared by `generate fbs` and `tiles fbs`).
fbs_options = _stack(
    click.option("--hurst", type=float, required=True, help="Hurst exponent H in (0, 1); D = 3 - H."),
    click.option("--sigma", type=float, default=1.0, show_default=True, help="Increment deviation at lag L, meters."),
    click.option("--net", type=click.Choice(["triangle", "quad", "diamond-square"]), default="triangle", show_default=True),
    click.option("--method", type=click.Choice(["mpd", "stein", "spectral"]), default="mpd", show_default=True),
)

#: CFBS model options (shared by `generate cfbs` and `tiles cfbs`).
cfbs_options = _stack(
    click.option("--hx", type=float, required=True, help="Hurst exponent along the model's x axis."),
    click.option("--hy", type=float, required=True, help="Hurst exponent along the model's y axis."),
    click.option("--sigma-x", type=float, default=1.0, show_default=True),
    click.option("--sigma-y", type=float, default=1.0, show_default=True),
    click.option("--p", "p", type=float, default=0.5, show_default=True, help="Weight of the x process, [0, 1]."),
    click.option("--rho", type=float, default=0.0, show_default=True, help="Correlation of the processes' draws, [-1, 1]."),
    click.option("--azimuth", type=float, default=0.0, show_default=True, help="Direction of the model's x axis, degrees CCW from the grid's x."),
    click.option("--method", type=click.Choice(["mpd", "exact"]), default="mpd", show_default=True),
)


def fbs_model(opts):
    """(model, method, net) from the FBS options; pops them from ``opts``."""
    from ..models import FBS

    model = _model(FBS, hurst=("--hurst", opts.pop("hurst")), sigma=("--sigma", opts.pop("sigma")))
    return model, opts.pop("method"), opts.pop("net")


def cfbs_model(opts):
    """(model, method, net) from the CFBS options; pops them from ``opts``."""
    from ..models import CFBS

    names = ("hx", "hy", "sigma_x", "sigma_y", "p", "rho", "azimuth")
    model = _model(CFBS, **{n: ("--" + n.replace("_", "-"), opts.pop(n)) for n in names})
    return model, opts.pop("method"), "triangle"


@generate.command()
@fbs_options
@terrain_options
@output_options
def fbs(**opts):
    """Isotropic fractional Brownian surface by random midpoint displacement.

    \b
    Examples:
      anisoterrain generate fbs --hurst 0.35 --size 1025 --seed 1 -o dem1.tif
      anisoterrain generate fbs --hurst 0.7 --net diamond-square --relief 500 -o hills.png
      anisoterrain generate fbs --hurst 0.5 --size 65537 --chunk 4096 -o big.zarr
    """
    model, method, net = fbs_model(opts)
    run_generation(model, method=method, net=net, opts=opts)


@generate.command()
@cfbs_options
@terrain_options
@output_options
def cfbs(**opts):
    """Combined fractal Brownian surface (eq 10-13): anisotropic.

    \b
    Examples:
      anisoterrain generate cfbs --hx 0.3 --hy 0.6 --rho 0.8 --size 1025 -o dem3.tif
      anisoterrain generate cfbs --hx 0.4 --hy 0.8 --azimuth 30 --relief 800 -o ridges.glb
      anisoterrain generate cfbs --hx 0.3 --hy 0.6 --method exact -o exact.npy
    """
    model, method, net = cfbs_model(opts)
    run_generation(model, method=method, net=net, opts=opts)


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


from .generate_like import like as _like  # noqa: E402

generate.add_command(_like)

__all__ = ["generate", "terrain_options", "output_options", "run_generation", "fbs_options", "cfbs_options", "fbs_model", "cfbs_model"]
