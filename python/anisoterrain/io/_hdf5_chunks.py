"""Chunks of a NetCDF-4 variable compressed in parallel and stored as they are (HDF5 direct chunk writes).

HDF5 runs a dataset's filters (byte shuffle, then deflate) on one thread, chunk after chunk, while
the library holds h5py's lock: writing an 8193 x 8193 float32 DEM spent over 90 % of its time in
``Dataset.__setitem__``, that is in zlib. Here the same filters run in Python on a thread pool
(``zlib.compress`` and NumPy's copies release the GIL) and each encoded chunk is stored with
:meth:`h5py.h5d.DatasetID.write_direct_chunk` with filter mask 0 (every filter of the dataset's
pipeline applied). The dataset is created as before (by xarray and h5netcdf, with the shuffle and
deflate filters declared), so a reader decodes the chunks exactly as if HDF5 had encoded them: the
file stays standard NetCDF-4.

The two filters, as HDF5 defines them (``H5Zshuffle.c``, ``H5Zdeflate.c``): the shuffle of a chunk of
``n`` elements of ``s`` bytes writes byte ``k`` of every element, for ``k = 0 .. s-1`` in turn (the
transpose of the chunk's ``n x s`` bytes); deflate is zlib's ``compress2`` at the dataset's level
(a zlib stream: header, deflate data, Adler-32). Edge chunks are stored whole, padded with the
dataset's fill value, as HDF5 stores them.

The deflate is ISA-L's (the ``isal`` package) at levels 1 to 3 when it is installed: it writes the
same zlib format, which every inflater reads, about ten times faster than zlib at level 1 on
terrain heights, in a file a few percent larger (:func:`deflater`); zlib's otherwise, and at
levels 4 to 9 (ISA-L has no levels past 3).

References
----------
Intel, "ISA-L: Intelligent Storage Acceleration Library", igzip; The HDF Group, "HDF5 User's Guide", chapter "Datasets", section "Chunking" and the reference of
``H5Dwrite_chunk`` (direct chunk write); RFC 1950 (the zlib format).
"""

from __future__ import annotations

import collections
import itertools
import os
import zlib

import numpy as np

from .._shared.validate import THREADS_PER_CORE, cpu_count

__all__ = ["ChunkWriter", "compression_threads", "deflater", "encode_chunk"]

#: The highest HDF5 deflate level that ISA-L's deflate stands in for (its levels are 0 to 3).
ISAL_LEVELS = 3


def compression_threads():
    """Threads that compress chunks: ``RAYON_NUM_THREADS`` when it is a positive integer (the
    size of the core's thread pool, so one setting bounds both), at most :data:`THREADS_PER_CORE`
    per core, else every core this process may use."""
    value = os.environ.get("RAYON_NUM_THREADS", "")
    if value.isdigit() and int(value) > 0:
        return min(int(value), THREADS_PER_CORE * cpu_count())
    return cpu_count()


def _filters(dataset):
    """``(shuffle, level)`` of a chunked dataset whose pipeline is deflate or shuffle + deflate
    (the NetCDF-4 ``zlib`` and ``shuffle`` settings), else None."""
    import h5py

    plist = dataset.id.get_create_plist()
    if plist.get_layout() != h5py.h5d.CHUNKED:
        return None
    pipeline = [plist.get_filter(i) for i in range(plist.get_nfilters())]
    codes = [item[0] for item in pipeline]
    if codes == [h5py.h5z.FILTER_DEFLATE]:
        return False, int(pipeline[0][2][0])
    if codes == [h5py.h5z.FILTER_SHUFFLE, h5py.h5z.FILTER_DEFLATE]:
        return True, int(pipeline[1][2][0])
    return None


def deflater(level):
    """``compress(data, level)`` that writes a zlib stream for HDF5 deflate ``level``: ISA-L's
    ``isal_zlib.compress`` for levels 1 to :data:`ISAL_LEVELS` when ``isal`` is installed, else
    :func:`zlib.compress`. Both release the GIL while they compress."""
    if 1 <= level <= ISAL_LEVELS:
        try:
            from isal import isal_zlib
        except ImportError:
            return zlib.compress
        return isal_zlib.compress
    return zlib.compress


def encode_chunk(block, chunks, fill, shuffle, level, compress=zlib.compress):
    """The stored bytes of ``block``: padded to ``chunks`` with ``fill``, byte-shuffled when
    ``shuffle``, deflated (zlib format) at ``level`` by ``compress`` (:func:`deflater`)."""
    if block.shape != tuple(chunks):
        full = np.full(chunks, fill, dtype=block.dtype)
        full[tuple(slice(0, n) for n in block.shape)] = block
        block = full
    size = block.dtype.itemsize
    if not (shuffle and size > 1):
        return compress(np.ascontiguousarray(block), level)
    if block.strides[-1] != size:  # the bytes of an element must sit together for the view below
        block = np.ascontiguousarray(block)
    # One copy from the (strided) window: byte k of every element, for each k in turn.
    planes = np.moveaxis(block.view(np.uint8).reshape(*block.shape, size), -1, 0)
    return compress(np.ascontiguousarray(planes), level)


class ChunkWriter:
    """An xarray array writer (its ``add(source, target, region)``) that stores the NumPy data of
    deflated NetCDF-4 variables by :func:`encode_chunk` on ``threads`` threads, and hands every
    other write to xarray's own :class:`~xarray.backends.common.ArrayWriter`.

    Call :meth:`sync` once the dataset's structure is written (after ``Dataset.dump_to_store``)
    and before the file is closed.
    """

    def __init__(self, threads=None):
        from xarray.backends.common import ArrayWriter

        self.threads = compression_threads() if threads is None else threads
        self._plain = ArrayWriter()
        self._direct = []

    def add(self, source, target, region=None):
        """Keep the pair for :meth:`sync` when its target can take encoded chunks, else write it as xarray does."""
        dataset = getattr(getattr(target, "get_array", lambda: None)(), "_h5ds", None)
        suitable = (
            region is None
            and isinstance(source, np.ndarray)
            and dataset is not None
            and source.shape == dataset.shape
            and source.dtype == dataset.dtype
            and source.size > 0
        )
        filters = _filters(dataset) if suitable else None
        if filters is None:
            self._plain.add(source, target, region)
        else:
            self._direct.append((source, dataset, filters))

    def sync(self):
        """Store every kept variable chunk by chunk, then the writes xarray defers (Dask sources)."""
        for source, dataset, (shuffle, level) in self._direct:
            self._store(source, dataset, shuffle, level)
        self._direct = []
        self._plain.sync()

    def _store(self, source, dataset, shuffle, level):
        """Encode the chunks of ``source`` on the pool, at most two per thread under way, and
        write each (in order) as soon as it is ready."""
        chunks = dataset.chunks
        fill, compress = dataset.fillvalue, deflater(level)
        counts = [-(-n // c) for n, c in zip(source.shape, chunks, strict=True)]
        offsets = [tuple(i * c for i, c in zip(index, chunks)) for index in itertools.product(*map(range, counts))]

        def encode(offset):
            block = source[tuple(slice(o, o + c) for o, c in zip(offset, chunks))]
            return encode_chunk(block, chunks, fill, shuffle, level, compress)

        if self.threads <= 1 or len(offsets) == 1:
            for offset in offsets:
                dataset.id.write_direct_chunk(offset, encode(offset), filter_mask=0)
            return
        from concurrent.futures import ThreadPoolExecutor

        with ThreadPoolExecutor(max_workers=min(self.threads, len(offsets))) as pool:
            pending = collections.deque()
            for offset in offsets:
                pending.append((offset, pool.submit(encode, offset)))
                if len(pending) >= 2 * self.threads:
                    done, future = pending.popleft()
                    dataset.id.write_direct_chunk(done, future.result(), filter_mask=0)
            while pending:
                done, future = pending.popleft()
                dataset.id.write_direct_chunk(done, future.result(), filter_mask=0)
