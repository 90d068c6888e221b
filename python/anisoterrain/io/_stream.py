"""The base of the streaming writers: windows in, one atomic output at close."""

from __future__ import annotations

import abc
import contextlib
import operator

import numpy as np

from .._shared.dask import is_dask_array, require
from .._shared.errors import AnisoterrainError
from ._atomic import atomic_outputs

__all__ = ["WindowWriter", "store_into"]


def store_into(writer, heights):
    """Write all of ``heights`` through a streaming writer: a NumPy array at once, a Dask array
    chunk by chunk (computed in parallel by :func:`dask.array.store`, written one at a time)."""
    if is_dask_array(heights):
        require("dask.array", "a Dask array").store(heights, writer, lock=True)
    else:
        writer.write_window(0, 0, heights)


class WindowWriter(abc.ABC):
    """Write a raster window by window; the file appears under its name only at :meth:`close`.

    Subclasses implement ``_open(temp_path)``, ``_write(row0, col0, block)`` (``block`` already
    cast to :attr:`dtype` and checked against the bounds), ``_finish()`` and ``_discard()``.
    Windows may come in any order and may overlap (the last one written wins). Used as a
    context manager, an exception inside the ``with`` block removes everything written.
    Assigning ``writer[r0:r1, c0:c1] = block`` is the same as ``write_window(r0, c0, block)``,
    so a writer is a valid target of :func:`dask.array.store`.
    """

    #: Whether windows aligned with the writer's ``chunks`` may be written from several
    #: threads at once (a Zarr store: one file per chunk); otherwise one at a time.
    concurrent_windows = False

    def __init__(self, path, grid, *, force=False):
        self.path = path
        self.grid = grid
        self.shape = grid.shape
        self.dtype = np.dtype(grid.heights.dtype)
        self._stack = contextlib.ExitStack()
        self._closed = False
        (temp,) = self._stack.enter_context(atomic_outputs([path], force=force))
        self.temp_path = temp
        try:
            self._open(temp)
        except BaseException as error:
            self._abort(error)
            raise

    def __enter__(self):
        return self

    def __exit__(self, exc_type, exc, tb):
        if exc_type is None:
            self.close()
        else:
            self._abort(exc)
        return False

    def write_window(self, row0, col0, array):
        """Write ``array`` with its first element at (``row0``, ``col0``).

        Rows count in the order of increasing y, as in the DataArrays of
        :func:`anisoterrain.generate`; the writer flips them where the format is north-up.
        """
        if self._closed:
            raise AnisoterrainError(f"the writer of {self.path} is closed")
        block = np.asarray(array)
        if block.ndim != 2:
            raise AnisoterrainError(f"array must be 2D (rows, cols), got shape {block.shape}")
        row0, col0 = operator.index(row0), operator.index(col0)
        rows, cols = block.shape
        if not (0 <= row0 and row0 + rows <= self.shape[0] and 0 <= col0 and col0 + cols <= self.shape[1]):
            raise AnisoterrainError(
                f"window rows {row0}..{row0 + rows}, cols {col0}..{col0 + cols} lies outside the raster "
                f"of shape {self.shape}"
            )
        if block.size:
            self._write(row0, col0, block.astype(self.dtype, copy=False))

    def __setitem__(self, key, value):
        rows, cols = key
        if (
            not (isinstance(rows, slice) and isinstance(cols, slice))
            or rows.step not in (None, 1)
            or cols.step not in (None, 1)
        ):
            raise AnisoterrainError(f"a writer takes contiguous 2D slices, got {key!r}")
        self.write_window(rows.start or 0, cols.start or 0, value)

    def close(self):
        """Finish the file (overviews, conversion) and rename it into place."""
        if self._closed:
            return
        try:
            self._finish()
        except BaseException as error:
            self._abort(error)
            raise
        self._closed = True
        self._stack.close()

    def abort(self):
        """Stop and remove everything written; the target is left as it was."""
        self._abort(RuntimeError(f"writing {self.path} was aborted"))

    def _abort(self, error):
        if self._closed:
            return
        self._closed = True
        with contextlib.suppress(Exception):
            self._discard()
        self._stack.__exit__(type(error), error, error.__traceback__)

    @abc.abstractmethod
    def _open(self, temp_path):
        """Create the output at ``temp_path``."""

    @abc.abstractmethod
    def _write(self, row0, col0, block):
        """Store ``block`` (cast, within bounds) at (``row0``, ``col0``)."""

    @abc.abstractmethod
    def _finish(self):
        """Complete and close the output at the temporary path."""

    @abc.abstractmethod
    def _discard(self):
        """Release any open handle (the temporary files are removed afterwards)."""
