"""How much memory reading a raster takes, found from its header before any data is read.

A reader loads the stored values and turns them into float64 heights (NaN for nodata), so a file
of ``rows x cols`` values of ``itemsize`` bytes needs about ``rows * cols * (itemsize + 8)``
bytes. :func:`check_read_fits` refuses, through the package's one memory rule
(:func:`anisoterrain._shared.validate.check_memory`), a file that would not fit, before the
reader allocates anything. Zarr stores are opened lazily and need no check.
"""

from __future__ import annotations

from pathlib import Path

from .._shared.validate import check_memory

#: Bytes per node of the heights a reader returns (float64), on top of the stored values.
HEIGHT_BYTES = 8


def stored_size(path) -> tuple[int, int, int] | None:
    """``(rows, cols, itemsize)`` of the first band of the raster at ``path`` from its header
    alone, or None for a format read lazily (Zarr) or a header that cannot be read here (the
    reader then reports what is wrong with the file)."""
    ext = Path(path).suffix.lower()
    try:
        if ext in (".tif", ".tiff", ".hdr", ".dat", ".png"):
            return _gdal_size(path, ext)
        if ext == ".npy":
            return _npy_size(path)
        if ext == ".r16":
            return _r16_size(path)
        if ext == ".nc":
            return _netcdf_size(path)
    except (OSError, ValueError):
        return None
    return None


def _gdal_size(path, ext):
    import warnings

    import numpy as np
    import rasterio
    from rasterio.errors import NotGeoreferencedWarning

    target = Path(path).with_suffix(".dat") if ext == ".hdr" else Path(path)
    with warnings.catch_warnings():  # a PNG or a bare raster has no geotransform: only its size is read
        warnings.simplefilter("ignore", NotGeoreferencedWarning)
        with rasterio.open(target) as src:
            return src.height, src.width, np.dtype(src.dtypes[0]).itemsize


def _npy_size(path):
    import numpy as np

    with open(path, "rb") as handle:
        major, _ = np.lib.format.read_magic(handle)
        read_header = np.lib.format.read_array_header_1_0 if major == 1 else np.lib.format.read_array_header_2_0
        shape, _, dtype = read_header(handle)
    if len(shape) != 2:
        return None
    return int(shape[0]), int(shape[1]), dtype.itemsize


def _r16_size(path):
    values = Path(path).stat().st_size // 2
    return 1, values, 2


def _netcdf_size(path):
    import numpy as np
    import xarray as xr

    with xr.open_dataset(path) as ds:
        planes = [v for v in ds.data_vars.values() if v.ndim == 2]
        if not planes:
            return None
        largest = max(planes, key=lambda v: v.size)
        return int(largest.shape[0]), int(largest.shape[1]), np.dtype(largest.dtype).itemsize


def check_read_fits(path) -> None:
    """Refuse, before reading, a raster whose heights do not fit in the memory this process may
    use (RAM, rlimits, the memory cgroup).

    Raises
    ------
    MemoryError
        Naming the file, its size and the memory it needs, and suggesting a chunked route.
    """
    size = stored_size(path)
    if size is None:
        return
    rows, cols, itemsize = size
    check_memory(
        float(rows) * cols * (itemsize + HEIGHT_BYTES),
        f"reading {Path(path).name} ({rows} x {cols} values of {itemsize} bytes)",
        "cut it into smaller parts first (gdal_translate -srcwin), or raise the limit",
    )
