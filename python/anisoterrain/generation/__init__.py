"""Generation: heights of a model on a window of its unbounded world.

- ``terrain``: :func:`generate` (one window, in memory), :func:`generate_dask` (lazy, chunked),
  :func:`regenerate` (again from a file's attributes), slope and relief transforms;
- ``methods``: the generators by method name (``mpd``, ``exact``, ``stein``, ``spectral``, bands);
- ``mpd``, ``exact``, ``bands``: the generators; ``geometry``, ``cfbs_lattice``: the window and lattice
  bookkeeping they share;
- ``stream``, ``chunked``: chunked generation written straight to a store; ``tiles``: seamless tile mosaics.

Their options are objects: :class:`GenerationSpec` (method, grid, window, scale), ``tiles.TileSpec``
(a mosaic's layout) and ``stream.ChunkedRun`` (a chunked run on Dask); each function also takes
their fields as keywords.
"""

from .methods import METHODS
from .terrain import GenerationSpec, generate, generate_array, generate_dask, regenerate

__all__ = ["METHODS", "GenerationSpec", "generate", "generate_array", "generate_dask", "regenerate"]
