"""Dask, an optional dependency: whether data is a Dask array, and its import with one clear error.

Chunked generation, streamed writing and the Zarr and NetCDF formats need the ``[dask]`` extra
(Dask, Distributed, Zarr, h5netcdf). Every module asks here, so that a missing package always
fails the same way: a :class:`ModuleNotFoundError` naming the package and the extra, which the
command line prints as one line.
"""

from __future__ import annotations

import importlib
from typing import Any

__all__ = ["EXTRA", "is_dask_array", "require"]

#: The install hint of the optional dependencies.
EXTRA = "pip install 'anisoterrain[dask]'"


def is_dask_array(data: Any) -> bool:
    """Whether ``data`` is a Dask collection (decided from its type, without importing Dask)."""
    return type(data).__module__.split(".")[0] == "dask"


def require(module: str = "dask.array", purpose: str = "this") -> Any:
    """Import ``module`` (e.g. ``"dask.array"``, ``"distributed"``, ``"zarr"``) and return it.

    Raises
    ------
    ModuleNotFoundError
        ``"<module> is needed for <purpose>: pip install 'anisoterrain[dask]'"``.
    """
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError:
        raise ModuleNotFoundError(f"{module} is needed for {purpose}: {EXTRA}", name=module) from None
