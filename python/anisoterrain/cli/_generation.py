"""What the generating commands share (generate fbs|cfbs|bands|afbf, tiles): their output options,
the run that generates and writes, the slope report."""

from __future__ import annotations

import click

from .options import (
    METERS,
    SIZE,
    erode_option,
    force_option,
    option_group,
    output_option,
    quiet_option,
)

#: Above this many points a chunked run shows per-chunk progress; an in-memory run shows bands.
PROGRESS_POINTS = 4_000_000

#: Memory a writer may need beyond the array it writes, as a multiple of the array (a
#: flipped or quantised copy for rasters; vertices, faces and text for meshes).
WRITE_FACTOR = {".obj": 16.0, ".glb": 8.0}
DEFAULT_WRITE_FACTOR = 1.0
#: Memory of an erosion (--erode) as a multiple of the terrain's array: float64 heights, the
#: routing's conditioned heights, receivers, distances, stack, areas and the core's work arrays,
#: about 64 bytes a node.
EROSION_FACTOR = {"float32": 16.0, "float64": 8.0}

#: Formats whose writer converts the samples to its ``dtype`` option (default float32): the
#: CLI passes ``--dtype`` on. The others store the array's own type (.npy, .nc, .zarr; .obj
#: prints 17 digits for float64), except those below.
DTYPE_OPTION = (".tif", ".tiff", ".hdr", ".dat")
#: Formats that cannot hold float64 heights, and what they store instead.
NO_FLOAT64 = {".png": "16-bit counts", ".r16": "16-bit counts", ".glb": "float32 vertex positions"}


def _origin(ctx, param, value):
    if value is None:
        return None
    try:
        x, y = (float(v) for v in value.split(","))
    except ValueError:
        raise click.BadParameter(f"expected X,Y in meters, got {value!r}", param_hint="--origin") from None
    return x, y


#: ``--origin``: the south-west node, the package's one ``origin`` (:func:`anisoterrain.io.write_dem`).
origin_option = click.option(
    "--origin",
    callback=_origin,
    default=None,
    help="X,Y in meters of the south-west node (the centre of the south-west pixel; GDAL's upper-left corner is "
    "half a pixel west and (rows - 0.5) pixels north of it, and was the meaning of --origin in earlier releases); default: 0,0.",
)


#: The options of `generate` alone: the size, a relief and origin for the whole terrain, the output.
output_options = option_group(
    click.option(
        "--size", type=SIZE, default="1025", show_default=True, help="N, ROWSxCOLS or an Unreal name (unreal-2017)."
    ),
    click.option("--relief", type=METERS, default=None, help="Rescale heights to span [0, RELIEF] meters."),
    click.option(
        "--median-slope",
        type=click.FloatRange(0, 90, min_open=True, max_open=True),
        default=None,
        help="Instead of --relief: rescale heights so that the median slope is this many degrees.",
    ),
    origin_option,
    output_option(),
    force_option,
    quiet_option,
    click.option(
        "--chunk",
        type=click.IntRange(min=16),
        default=None,
        help="Generate and write in CHUNKxCHUNK blocks (Dask), never holding the terrain in memory.",
    ),
    click.option(
        "--scheduler",
        type=click.Choice(["threads", "processes", "distributed", "synchronous"]),
        default="threads",
        show_default=True,
        help="Dask scheduler for --chunk.",
    ),
    click.option(
        "--address",
        default=None,
        help="tcp://HOST:PORT of an existing Dask scheduler (implies --scheduler distributed).",
    ),
    click.option("--cog", is_flag=True, help="Write a Cloud-Optimized GeoTIFF."),
    click.option(
        "--decimate", type=click.IntRange(min=1), default=None, help="Meshes (.obj, .glb): keep every K-th point."
    ),
    click.option(
        "--texture",
        default=None,
        metavar="hillshade|IMAGE",
        help="A .glb mesh's texture: 'hillshade' (the terrain's) or a PNG/JPEG (a splat map) covering it north-up.",
    ),
    erode_option(
        "Erode the terrain with this preset (anisoterrain erode, docs/erosion.md) before writing it; "
        "the presets are calibrated on 30 m pixels (--pixel-size 30)."
    ),
)


def run_generation(model, *, method, net, opts):
    """Check the output, generate (in memory or in chunks) and write atomically."""
    from pathlib import Path

    from ..io import check_writable, format_for

    shape, output = opts["size"], opts["output"]
    format_for(output)  # an unknown extension fails before any work
    _check_chunk_options(opts)
    check_writable([Path(output)], opts["force"])
    kwargs = dict(
        seed=opts["seed"],
        method=method,
        net=net,
        pixel_size=opts["pixel_size"],
        dtype=opts["dtype"],
        relief=opts["relief"],
        median_slope=opts["median_slope"],
        reference_length=opts["reference_length"],
        world_scale=opts["world_scale"],
        stream=opts["stream"],
        threads=opts["threads"],
    )
    if opts["relief"] is not None and opts["median_slope"] is not None:
        raise click.BadParameter("give --relief or --median-slope, not both", param_hint="--median-slope")
    write = _write_chunked if opts["chunk"] else _write_in_memory
    if opts["chunk"] and opts["median_slope"] is not None:
        raise click.BadParameter("does not apply with --chunk (use --relief)", param_hint="--median-slope")
    if opts["chunk"] and opts.get("erode_preset") is not None:
        raise click.BadParameter(
            "does not apply with --chunk (erosion routes the whole terrain at once)", param_hint="--erode"
        )
    if opts["chunk"]:
        del kwargs["median_slope"]
    attrs = write(model, shape, output, opts, _write_options(opts, output), kwargs)
    if not opts["quiet"]:
        click.echo(f"wrote {output} ({shape[0]} x {shape[1]})", err=True)
    report_slopes(attrs)


def report_slopes(attrs):
    """Print the slope statistics of what was written on stderr, and a warning when the median
    exceeds :data:`anisoterrain.generate.STEEP_MEDIAN_SLOPE_DEG` (also with --quiet)."""
    from ..generation.terrain import STEEP_MEDIAN_SLOPE_DEG

    median, p90 = (attrs or {}).get("slope_median_deg"), (attrs or {}).get("slope_p90_deg")
    if not isinstance(median, float):
        return
    click.echo(f"slopes: median {median:.1f} deg, 90th percentile {p90:.1f} deg", err=True)
    if median > STEEP_MEDIAN_SLOPE_DEG:
        click.echo(
            f"warning: the median slope {median:.1f} deg is above {STEEP_MEDIAN_SLOPE_DEG:g} deg, steeper than the "
            "steepest mountain ranges (a SAR image of it is mostly layover and shadow); lower --relief or the sigmas, "
            "raise --pixel-size, or ask for slopes directly with --median-slope",
            err=True,
        )


def dtype_options(dtype, extension):
    """The writer keywords that make a file of ``extension`` hold ``dtype`` heights.

    Raises
    ------
    click.BadParameter
        For float64 in a format that cannot hold it (:data:`NO_FLOAT64`).
    """
    if dtype == "float64" and extension in NO_FLOAT64:
        raise click.BadParameter(
            f"{extension} stores {NO_FLOAT64[extension]}, not float64; use .tif, .hdr, .npy, .nc or .zarr",
            param_hint="--dtype",
        )
    return {"dtype": dtype} if extension in DTYPE_OPTION else {}


def _check_chunk_options(opts):
    """--scheduler and --address apply to --chunk only: refuse them without it."""
    if opts["chunk"]:
        return
    for name, value, default in (("--address", opts["address"], None), ("--scheduler", opts["scheduler"], "threads")):
        if value != default:
            raise click.BadParameter("applies to chunked generation only: add --chunk", param_hint=name)


def _write_options(opts, output):
    """The keywords of :func:`anisoterrain.io.write_dem` that the options ask for."""
    from pathlib import Path

    options = {"crs": opts["crs"]} if opts["crs"] is not None else {}
    if opts["origin"] is not None:
        options["origin"] = opts["origin"]
    extension = Path(str(output).rstrip("/\\")).suffix.lower()
    if not opts["chunk"]:  # a chunked writer takes the terrain's dtype
        options.update(dtype_options(opts["dtype"], extension))
    elif opts["dtype"] == "float64":
        dtype_options("float64", extension)  # the check alone
    if opts["cog"]:
        options["cog"] = True
    if opts["decimate"]:
        if not str(output).lower().endswith((".obj", ".glb")):
            raise click.BadParameter("applies to mesh outputs (.obj, .glb) only", param_hint="--decimate")
        options["decimate"] = opts["decimate"]
    if opts["texture"] is not None:
        if not str(output).lower().endswith(".glb"):
            raise click.BadParameter("applies to .glb meshes only", param_hint="--texture")
        options["texture"] = opts["texture"]
    return options


def _write_chunked(model, shape, output, opts, write_options, kwargs):
    from ..generation.chunked import write_chunked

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


def _write_in_memory(model, shape, output, opts, write_options, kwargs):
    from pathlib import Path

    from ..generation import generate as generate_terrain
    from ..generation.terrain import MEMORY_FACTOR, check_memory
    from ..io import write_dem

    # The whole job, generation and writing, must fit: refuse before computing anything.
    write_factor = WRITE_FACTOR.get(Path(output).suffix.lower(), DEFAULT_WRITE_FACTOR)
    preset_name = opts.get("erode_preset")
    erosion = EROSION_FACTOR[opts["dtype"]] if preset_name is not None else 0.0
    check_memory(shape, opts["dtype"], factor=MEMORY_FACTOR + write_factor + erosion)
    big = shape[0] * shape[1] >= PROGRESS_POINTS
    from ..generation.terrain import slope_attrs

    dem = generate_terrain(model, shape, progress=big and not opts["quiet"], **kwargs)
    if preset_name is not None:
        from ..landforms.erosion import erode

        dem = erode(dem, preset_name, progress=not opts["quiet"], threads=opts["threads"])
    dem.attrs.update(slope_attrs(dem.values, opts["pixel_size"]))
    write_dem(output, dem, force=opts["force"], **write_options)
    return dem.attrs
