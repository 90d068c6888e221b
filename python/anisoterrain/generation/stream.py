"""Terrains bigger than memory, streamed to disk: chunks computed a batch at a time, written as they come.

Every chunk is a window of the same world (:func:`anisoterrain.generate.generate_dask`), so a
streamed terrain is bit-identical to :func:`anisoterrain.generate` with the same arguments on
any scheduler (threads, processes, a distributed cluster). The chunks are computed a batch at a
time and written by a streaming writer of :mod:`anisoterrain.io`, so that at most two batches
are in memory and an interrupted run leaves no partial file. On the local threaded scheduler a
batch is one window of a row of chunks, computed by the core on every worker thread at once
(no Dask task per chunk) and cut into its chunks for the writer; other schedulers compute the
Dask array's blocks.
"""

from __future__ import annotations

import contextlib
import dataclasses
from collections.abc import Mapping
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Any, ClassVar

import numpy as np

from .._shared.dask import require
from .._shared.errors import AnisoterrainError
from .._shared.options import Integer, Options, Rule, refuse_unknown, take
from .._shared.validate import check_int, cpu_count
from .terrain import GenerationSpec, apply_relief, generate_array, generate_dask

__all__ = ["ChunkedRun", "write_chunked"]

#: The fields of a GenerationSpec that a chunked terrain takes (no median slope: it needs the whole).
_CHUNKED_FIELDS = tuple(key for key in GenerationSpec.keywords() if key != "median_slope")


@dataclasses.dataclass(frozen=True)
class ChunkedRun(Options):
    """How a terrain bigger than memory is computed and written, chunk by chunk, on Dask.

    Parameters
    ----------
    chunks : int or (int, int)
        Chunk size in points (each >= 1), ``N`` or ``(rows, cols)``.
    scheduler : str
        The Dask scheduler: "threads", "processes", "synchronous" or "distributed" (a cluster:
        the one at ``address``, else a local one of worker processes).
    address : str, optional
        ``tcp://HOST:PORT`` of an existing Dask scheduler.
    threads : int, optional
        Workers (>= 1) of the local schedulers (all cores by default); a cluster counts its own.
    progress : bool
        A progress bar over the chunks on stderr.

    Examples
    --------
    >>> ChunkedRun(256, threads=2).chunks
    (256, 256)
    >>> ChunkedRun(0)
    Traceback (most recent call last):
    ...
    anisoterrain.AnisoterrainError: chunks must be an integer >= 1, got 0
    """

    chunks: Any
    scheduler: Any = "threads"
    address: str | None = None
    threads: int | None = None
    progress: bool = True

    rules: ClassVar[Mapping[str, Rule]] = {"threads": Integer(minimum=1, optional=True)}

    def _check_together(self):
        chunks = self.chunks
        if isinstance(chunks, (str, bytes)) or not hasattr(chunks, "__iter__"):
            chunks = (chunks, chunks)
        sizes = tuple(chunks)
        if len(sizes) != 2:
            raise AnisoterrainError(f"chunks must be N or (rows, cols), got {self.chunks!r}")
        object.__setattr__(self, "chunks", tuple(check_int("chunks", c, minimum=1) for c in sizes))


def write_chunked(model, shape, output, *, seed, run=None, spec=None, force=False, write_options=None, **keywords):
    """Generate a terrain chunk by chunk and stream it to ``output`` (Zarr or GeoTIFF).

    At most a few chunks per worker are in memory at once; the output is written under a
    temporary name and renamed when complete, so an interrupted run leaves nothing behind.

    Parameters
    ----------
    output : str or path
        ``.zarr`` or ``.tif`` (BigTIFF, tiled, compressed, with overviews; ``cog=True`` in
        ``write_options`` for a Cloud-Optimized GeoTIFF).
    run : ChunkedRun, optional
        The chunks, the scheduler, its address, the local workers and the progress bar
        (:class:`ChunkedRun`), or those fields as keywords (``chunks=`` is then required).
    spec : GenerationSpec, optional
        As in :func:`anisoterrain.generate.generate_dask` (or its fields as keywords).
    write_options : dict, optional
        Keywords of :func:`anisoterrain.io.open_raster_writer` (``crs``, ``origin``, ``cog``, ...).
    **keywords
        The fields of ``run`` and ``spec``, for a call without those objects; an object is not
        taken together with its fields.

    Other parameters are those of :func:`anisoterrain.generate.generate_dask`.

    Returns
    -------
    The ``output`` path.
    """
    run = take(ChunkedRun, run, keywords, name="run", function="write_chunked")
    spec = take(GenerationSpec, spec, keywords, name="spec", function="write_chunked", only=_CHUNKED_FIELDS)
    refuse_unknown("write_chunked", keywords)
    with _dask_client(run.scheduler, run.address) as client:
        target = client if client is not None else run.scheduler
        dem = generate_dask(model, shape, chunks=run.chunks, seed=seed, spec=spec, scheduler=target)
        workers = _worker_count(client, run.threads)
        with _open_writer(output, dem, force, write_options) as writer, _progress(dem, run.progress) as bar:
            if target == "threads":
                _stream_windows(_Batches(model, spec.geometry(shape), seed, spec, dem), writer, workers, bar)
            else:
                _stream_blocks(dem.data, writer, target, workers, bar)
    return output


# --- the Dask client ------------------------------------------------------------------------


@contextlib.contextmanager
def _dask_client(scheduler, address):
    """A distributed Client for ``scheduler='distributed'``, closed on exit, else None.

    The client joins an existing cluster at ``address``, else starts a local cluster of worker
    processes, which is closed with it.
    """
    client = _connect(address) if scheduler == "distributed" else None
    try:
        yield client
    finally:
        if client is not None:
            cluster = client.cluster
            client.close()
            if cluster is not None and not address:
                cluster.close()


def _connect(address):
    distributed = require("distributed", "scheduler='distributed'")
    if address:
        try:
            return distributed.Client(address, timeout="10s")
        except (OSError, TimeoutError) as err:
            raise AnisoterrainError(f"cannot reach a Dask scheduler at --address {address}: {err}") from None
    cluster = distributed.LocalCluster(processes=True, threads_per_worker=1, dashboard_address=None)
    return distributed.Client(cluster)


def _worker_count(client, threads):
    """Workers that compute (and write) chunks at once: the cluster's, else ``threads`` or the cores."""
    if client is not None:
        return len(client.scheduler_info()["workers"])
    return threads or cpu_count()


# --- writing --------------------------------------------------------------------------------


def _open_writer(output, dem, force, write_options):
    """The streaming writer of ``output`` for the lazy terrain ``dem``, its chunks as tiles
    (``write_options``: ``crs`` and ``origin`` of the raster, the format's creation options)."""
    from ..io import RasterSpec, open_raster_writer

    options = dict(write_options or {})
    placed = {key: options.pop(key) for key in ("crs", "origin") if key in options}
    raster = RasterSpec(float(dem.attrs["pixel_size"]), dtype=dem.dtype, attrs=dem.attrs, **placed)
    chunks = dem.data.chunks
    return open_raster_writer(
        output, dem.shape, raster=raster, force=force, chunks=(int(chunks[0][0]), int(chunks[1][0])), **options
    )


def _progress(dem, show):
    """A progress bar over the chunks of ``dem`` on stderr (silent unless ``show``, and off a
    terminal unless ``show="always"``)."""
    from .._shared.progress import progress_bar

    count = len(dem.data.chunks[0]) * len(dem.data.chunks[1])
    return progress_bar(count, desc="chunks", unit="chunk", show=show)


def _block_origins(chunks):
    """((i, j), (row0, col0)) of every block of a Dask array with ``chunks``, row by row."""
    rows = np.concatenate([[0], np.cumsum(chunks[0])[:-1]])
    cols = np.concatenate([[0], np.cumsum(chunks[1])[:-1]])
    return [((i, j), (int(r), int(c))) for i, r in enumerate(rows) for j, c in enumerate(cols)]


@dataclasses.dataclass(frozen=True)
class _Batches:
    """What the local path computes: the terrain's model, geometry, seed and spec, and its lazy
    DataArray ``dem`` (its chunks, and the relief transform recorded in its attributes)."""

    model: Any
    geometry: Any
    seed: int
    spec: GenerationSpec
    dem: Any

    def windows(self, workers):
        """(row0, col0, rows, [col0 of each chunk, ...], [cols of each chunk, ...]) per batch: up to
        ``2 * workers`` chunks of one row of chunks."""
        row_sizes, col_sizes = self.dem.data.chunks
        rows0 = np.concatenate([[0], np.cumsum(row_sizes)[:-1]])
        cols0 = np.concatenate([[0], np.cumsum(col_sizes)[:-1]])
        batch = max(1, 2 * workers)
        for r0, rows in zip(rows0, row_sizes):
            for j in range(0, len(col_sizes), batch):
                yield int(r0), [int(c) for c in cols0[j : j + batch]], [int(c) for c in col_sizes[j : j + batch]], rows

    def heights(self, row0, col0, rows, cols, workers):
        """The window's heights, relief applied as :func:`generate_dask` records it."""
        spec = self.spec
        how = dict(method="mpd", net=spec.net, dtype=spec.dtype, stream=spec.stream, threads=workers)
        heights = generate_array(self.model, self.geometry.part(row0, col0, rows, cols), seed=self.seed, **how)
        scale, offset = float(self.dem.attrs["relief_scale"]), float(self.dem.attrs["relief_offset"])
        if scale != 1.0 or offset != 0.0:
            apply_relief(heights, scale, offset)
        return heights


def _stream_windows(batches, writer, workers, bar):
    """Each batch one window computed on ``workers`` threads, its chunks written while the next
    window is computed (at most two windows in memory)."""
    with _window_writes(writer, workers) as submit:
        pending = []
        for row0, cols0, widths, rows in batches.windows(workers):
            heights = batches.heights(row0, cols0[0], rows, sum(widths), workers)
            _finish_writes(pending, bar)
            pending = [submit(row0, c0, heights[:, c0 - cols0[0] : c0 - cols0[0] + w]) for c0, w in zip(cols0, widths)]
        _finish_writes(pending, bar)


def _stream_blocks(data, writer, scheduler, workers, bar):
    """Compute the blocks of ``data`` in batches of two per worker and write each batch.

    While one batch is being written (compressed, in threads when the format allows it), the
    next is computed; at most two batches are in memory.
    """
    dask = require("dask", "chunked generation")
    blocks = data.to_delayed()
    jobs = _block_origins(data.chunks)
    batch = max(1, 2 * workers)
    with _window_writes(writer, workers) as submit:
        pending = []
        for start in range(0, len(jobs), batch):
            part = jobs[start : start + batch]
            arrays = dask.compute(*[blocks[index] for index, _ in part], scheduler=scheduler)
            _finish_writes(pending, bar)
            pending = [submit(row0, col0, array) for (_, (row0, col0)), array in zip(part, arrays)]
        _finish_writes(pending, bar)


@contextlib.contextmanager
def _window_writes(writer, workers):
    """``submit(row0, col0, block) -> Future``: in a thread pool when the writer takes windows
    from several threads at once, else written at once (a completed future)."""
    if not writer.concurrent_windows:
        yield lambda row0, col0, block: _written(writer.write_window(row0, col0, block))
        return
    pool = ThreadPoolExecutor(max_workers=workers)
    try:
        yield lambda row0, col0, block: pool.submit(writer.write_window, row0, col0, block)
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _written(result):
    done = Future()
    done.set_result(result)
    return done


def _finish_writes(pending, bar):
    """Wait for submitted window writes (raising the first error) and count them."""
    for future in pending:
        future.result()
        bar.update(1)
    pending.clear()
