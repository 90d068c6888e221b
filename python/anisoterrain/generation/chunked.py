"""Terrains bigger than memory, under their former names.

:func:`generate_dask` lives in :mod:`anisoterrain.generate` beside :func:`anisoterrain.generate`,
and :func:`write_chunked` in :mod:`anisoterrain.stream` with the other applications; this module
re-exports both, so that ``from anisoterrain.chunked import ...`` keeps working.

>>> import anisoterrain, anisoterrain.stream
>>> generate_dask is anisoterrain.generate_dask and write_chunked is anisoterrain.stream.write_chunked
True
"""

from __future__ import annotations

from .stream import write_chunked
from .terrain import generate_dask

__all__ = ["generate_dask", "write_chunked"]
