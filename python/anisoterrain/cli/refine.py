"""``anisoterrain refine COARSE --factor F -o FINE``: fractal detail on a coarse DEM, coherent with its cells."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import click

from .options import dem_argument, force_option, output_option, quiet_option, seed_option, threads_option


def _model(value):
    """A model from JSON text or a .json file holding ``Model.params()`` (e.g. a DEM's
    ``model_params`` attribute)."""
    if value is None:
        return None
    from ..models.registry import model_from_dict

    text = Path(value).read_text() if value.lower().endswith(".json") and Path(value).is_file() else value
    try:
        params = json.loads(text)
    except json.JSONDecodeError:
        raise click.BadParameter(
            f'expected JSON such as \'{{"model": "FBS", "hurst": 0.8, "sigma": 2.0}}\' or a .json file, got {value!r}',
            param_hint="--model",
        ) from None
    if not isinstance(params, dict):
        raise click.BadParameter(f"expected a JSON object, got {value!r}", param_hint="--model")
    try:
        return model_from_dict(params)
    except (TypeError, ValueError) as err:
        raise click.BadParameter(str(err), param_hint="--model") from None


def _check_north_up(path):
    """A GeoTIFF input must be north-up and not rotated (its rows run south, its columns east)."""
    if Path(path).suffix.lower() not in (".tif", ".tiff"):
        return
    from ..io import geotiff_transform

    t = geotiff_transform(path)
    if t.b != 0 or t.d != 0:
        raise click.BadParameter(f"{path} has a rotated or sheared transform {tuple(t)[:6]}", param_hint="COARSE")
    if t.a <= 0 or t.e >= 0:
        raise click.BadParameter(
            f"{path} is not north-up (transform a = {t.a:g}, e = {t.e:g}; a > 0 and e < 0 expected)",
            param_hint="COARSE",
        )


def _file_digest(path):
    path = Path(path)
    if not path.is_file():
        return "none"
    digest = hashlib.sha256()
    with open(path, "rb") as stream:
        for block in iter(lambda: stream.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


@click.command()
@dem_argument("coarse", geographic_ok=True)
@click.option("--factor", type=int, required=True, help="Refinement factor F, an integer >= 2.")
@output_option()
@click.option(
    "--model",
    "model_json",
    default=None,
    help='Model of the detail as JSON (\'{"model": "CFBS", "hx": 0.4, ...}\') or a .json file.',
)
@click.option(
    "--reference-length",
    type=float,
    default=None,
    help="With --model: its reference length L in meters (default: the coarse cell).",
)
@click.option(
    "--subgrid-hurst",
    type=float,
    default=None,
    help="H of the detail (sigma from the coarse DEM); default: from the coarse DEM's H by scale.",
)
@click.option(
    "--condition",
    type=click.Choice(["mean", "point"]),
    default="mean",
    show_default=True,
    help="Coarse cells are F x F block means, or samples at the nodes.",
)
@seed_option
@click.option("--net", type=click.Choice(["triangle", "quad", "diamond-square"]), default="triangle", show_default=True)
@click.option("--dtype", type=click.Choice(["float32", "float64"]), default="float32", show_default=True)
@click.option(
    "--chunk",
    type=click.IntRange(min=16),
    default=None,
    help="Refine and write in CHUNKxCHUNK blocks (Dask): .tif (BigTIFF) or .zarr output.",
)
@click.option(
    "--scheduler",
    type=click.Choice(["threads", "processes", "distributed", "synchronous"]),
    default="threads",
    show_default=True,
    help="Dask scheduler for --chunk.",
)
@click.option(
    "--address", default=None, help="tcp://HOST:PORT of an existing Dask scheduler (implies --scheduler distributed)."
)
@threads_option
@force_option
@quiet_option
def refine(coarse, **opts):
    """Refine a coarse DEM by FACTOR: fractal detail whose F x F block means are the coarse cells.

    \b
    The detail's model comes from --model, else --subgrid-hurst with the coarse DEM's sigma,
    else the coarse DEM's H at its smallest lags and its H-by-scale trend (docs/refine.md).
    NaN cells stay NaN in their blocks; the output has the input's bounds and CRS. --band picks
    the band of a multi-band COARSE.

    \b
    Examples:
      anisoterrain refine srtm30.tif --factor 8 --seed 1 -o dem4m.tif
      anisoterrain refine srtm30.tif --factor 4 --subgrid-hurst 0.85 -o dem8m.tif
      anisoterrain refine big.tif --factor 4 --chunk 2048 -o fine.zarr
    """
    from ..io import check_writable, format_for
    from ..refine import refine as refine_dem
    from ..refine import refine_dask

    output, factor, force = opts["output"], opts["factor"], opts["force"]
    format_for(output)  # an unknown extension fails before any work
    check_writable([Path(output)], force)
    if factor < 2:
        raise click.BadParameter(f"must be an integer >= 2, got {factor}", param_hint="--factor")
    if opts["chunk"] and Path(output).suffix.lower() not in (".tif", ".tiff", ".zarr"):
        raise click.BadParameter("writes .tif or .zarr outputs only", param_hint="--chunk")
    _check_north_up(coarse.source)  # the file's header: the Grid has its rows turned y-increasing
    spec, run = refine_options(opts)
    if run is not None:  # coarse: the DEM's Grid, read once by dem_argument
        fine = refine_dask(coarse, factor, chunks=run.chunks, seed=opts["seed"], spec=spec)
    else:
        fine = refine_dem(coarse, factor, seed=opts["seed"], spec=spec, threads=opts["threads"])
    fine.attrs["coarse_file"] = Path(coarse.source).name
    fine.attrs["coarse_file_sha256"] = _file_digest(coarse.source)
    if run is not None:
        _write_chunked(fine, output, run, force=force)
    else:
        from ..io import write_dem

        write_dem(output, fine, force=force)
    if not opts["quiet"]:
        params = json.loads(fine.attrs["model_params"])
        described = ", ".join(
            f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in params.items() if k != "model"
        )
        click.echo(
            f"wrote {output} ({fine.shape[0]} x {fine.shape[1]}); detail {params['model']}({described}) "
            f"from {fine.attrs['refine_model_source']}",
            err=True,
        )


def refine_options(opts):
    """The command's options as option objects: ``(spec, run)``, the
    :class:`~anisoterrain.refine.RefineSpec` of the detail and, with ``--chunk``, the
    :class:`~anisoterrain.generation.stream.ChunkedRun` that writes it (else None)."""
    from ..generation.stream import ChunkedRun
    from ..refine import RefineSpec

    fields = {key: opts[key] for key in RefineSpec.keywords() if key in opts}
    spec = RefineSpec(model=_model(opts["model_json"]), **fields)
    if not opts["chunk"]:
        return spec, None
    run = ChunkedRun(
        opts["chunk"],
        scheduler="distributed" if opts["address"] else opts["scheduler"],
        address=opts["address"],
        threads=opts["threads"],
        progress=not opts["quiet"],
    )
    return spec, run


def _write_chunked(fine, output, run, *, force):
    """Stream the Dask-backed ``fine`` to ``output`` a batch of chunks at a time, as ``run`` (a
    :class:`~anisoterrain.generation.stream.ChunkedRun`) says."""
    from ..generation.stream import _dask_client, _progress, _stream_blocks, _worker_count
    from ..io import format_for
    from ..io._raster import raster_from_input

    raster = raster_from_input(fine)
    fmt = format_for(output)
    options = (
        {"chunks": tuple(int(c[0]) for c in raster.heights.chunks)} if fmt.streaming.__name__ == "ZarrWriter" else {}
    )
    with _dask_client(run.scheduler, run.address) as client:
        target = client if client is not None else run.scheduler
        workers = _worker_count(client, run.threads)
        with (
            fmt.streaming(output, raster.template(), force=force, **options) as writer,
            _progress(fine, run.progress) as bar,
        ):
            _stream_blocks(raster.heights, writer, target, workers, bar)
