"""16-bit heightmaps for game engines: grayscale PNG and RAW ``.r16``, each with a JSON sidecar.

Heights are quantised linearly to unsigned 16-bit counts,

    count = round((h - h_min) / s),   s = (h_max - h_min) / 65535,
    h'    = count * s + h_min,        |h' - h| <= s / 2,

and the sidecar ``NAME.png.json`` / ``NAME.r16.json`` keeps ``height_scale = s`` and
``height_offset`` (see :mod:`._sidecar`), which is ``h_min``. When heights are missing (NaN),
count 0 is reserved for them (``nodata: 0``) and the others use 1..65535
(``s = (h_max - h_min) / 65534``, ``height_offset = h_min - s``, so that count 1 is ``h_min``).
A flat DEM is stored as all zeros with ``s = 1``. PNG samples are big-endian (the PNG
specification's order), ``.r16`` samples little-endian; the sidecar's ``byte_order`` says which.

Rows are stored north-up (row 0 is the largest y), like an image and like the heightmaps that
Unity and Unreal import; a terrain of ``65535 * s`` meters of height range placed at
``height_offset`` reproduces the DEM in those engines. ``.r16`` is little-endian with no header
(Unity's "Raw 16-bit, Windows byte order"); a square one can be read without its sidecar.

References
----------
PNG specification, 3rd ed. (W3C, 2025): 16-bit greyscale (colour type 0, bit depth 16).
Unity Manual, "Terrain heightmaps" (RAW 16-bit import).
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from .._shared.errors import AnisoterrainError
from ._atomic import atomic_outputs
from ._raster import Raster
from ._sidecar import check_sidecar, geometry_from_sidecar, read_sidecar, sidecar_path, write_sidecar

__all__ = ["dequantize16", "quantize16", "read_png16", "read_r16", "write_png16", "write_r16"]

_MAX = 65535


def quantize16(heights, height_range=None):
    """Heights -> (uint16 counts, scale, offset, nodata) with ``h ~ count * scale + offset``.

    The error of every finite height is at most ``scale / 2``; NaN maps to ``nodata`` (0), or
    ``nodata`` is None when every height is finite. ``height_range=(lo, hi)`` fixes the range
    that the counts span instead of the heights' own minimum and maximum: tiles of one mosaic
    must share it, or their counts differ at the seams.
    """
    h = np.asarray(heights, dtype=np.float64)
    finite = np.isfinite(h)
    if not finite.any():
        return np.zeros(h.shape, np.uint16), 1.0, 0.0, 0
    nodata = None if finite.all() else 0
    first = 0 if nodata is None else 1
    lo, hi = float(h[finite].min()), float(h[finite].max())
    if height_range is not None:
        r_lo, r_hi = (float(v) for v in height_range)
        if not (np.isfinite(r_lo) and np.isfinite(r_hi) and r_lo <= lo and hi <= r_hi):
            raise AnisoterrainError(f"height_range must contain the heights [{lo:g}, {hi:g}], got {height_range!r}")
        lo, hi = r_lo, r_hi
    scale = (hi - lo) / (_MAX - first) if hi > lo else 1.0
    offset = lo - first * scale
    counts = np.zeros(h.shape, np.uint16)
    counts[finite] = np.clip(np.rint((h[finite] - lo) / scale) + first, first, _MAX).astype(np.uint16)
    return counts, scale, offset, nodata


def dequantize16(counts, scale, offset, nodata):
    """Counts -> float64 heights, NaN where ``count == nodata``."""
    heights = counts.astype(np.float64) * scale + offset
    if nodata is not None:
        heights[counts == nodata] = np.nan
    return heights


def _write16(path, raster, force, fmt, store, height_range=None):
    """Quantise, then ``store(temp_path, north_up_counts)`` and the sidecar, both atomically."""
    counts, scale, offset, nodata = quantize16(raster.heights, height_range)
    with atomic_outputs([path, sidecar_path(path)], force=force) as (data_tmp, side_tmp):
        store(data_tmp, np.ascontiguousarray(counts[::-1]))
        write_sidecar(
            side_tmp,
            raster,
            fmt,
            "north-up",
            dtype="uint16",
            byte_order="big" if fmt == "png" else "little",  # PNG samples are big-endian (PNG spec 7.1)
            height_scale=scale,
            height_offset=offset,
            nodata=nodata,
        )


def _raster16(path, counts_north_up, meta):
    """The Raster of stored counts and their sidecar (raw counts, unit spacing without one)."""
    meta = meta or {}
    check_sidecar(meta, path, counts_north_up.shape, "uint16")
    counts = counts_north_up if meta.get("row_order") == "y-increasing" else counts_north_up[::-1]
    heights = dequantize16(
        counts, float(meta.get("height_scale", 1.0)), float(meta.get("height_offset", 0.0)), meta.get("nodata")
    )
    return Raster(heights, *geometry_from_sidecar(meta))


def write_png16(path, raster, *, force=False, height_range=None):
    """Write a 16-bit grayscale PNG (GDAL's PNG driver) and its sidecar; see the module notes.
    ``height_range=(lo, hi)``: the heights that counts 0 (1 with holes) and 65535 stand for."""

    def store(tmp, counts):
        import rasterio

        rows, cols = counts.shape
        with rasterio.Env(GDAL_PAM_ENABLED="NO"):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", rasterio.errors.NotGeoreferencedWarning)
                with rasterio.open(tmp, "w", driver="PNG", width=cols, height=rows, count=1, dtype="uint16") as dst:
                    dst.write(counts, 1)

    _write16(path, raster, force, "png", store, height_range)


def read_png16(path):
    """Read a grayscale PNG and its sidecar (without one: the counts as heights, unit spacing)."""
    import rasterio

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", rasterio.errors.NotGeoreferencedWarning)
        with rasterio.open(path) as src:
            check_heightmap_picture(path, src.count, src.dtypes[0], getattr(src, "colorinterp", None))
            counts = src.read(1)
    return _raster16(path, counts, read_sidecar(path))


def check_png_heightmap(path):
    """Refuse a PNG at ``path`` that is a picture, not a heightmap (:func:`check_heightmap_picture`)."""
    import rasterio

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", rasterio.errors.NotGeoreferencedWarning)
        with rasterio.open(path) as src:
            check_heightmap_picture(path.name if hasattr(path, "name") else path, src.count, src.dtypes[0])


def check_heightmap_picture(path, count, dtype, colorinterp=None):
    """Refuse a picture that is not a heightmap: RGB or RGBA (more than one band), or 8 bits.

    A heightmap PNG is one band of 16-bit counts (as :func:`write_png16` writes); a figure or a
    photo is not. Raises ValueError naming the input and what it is.
    """
    if count > 1:
        kinds = {3: "an RGB", 4: "an RGBA", 2: "a grey-and-alpha"}
        raise AnisoterrainError(
            f"input {path} is {kinds.get(count, f'a {count}-band')} picture ({count} bands of {dtype}), not a "
            "heightmap: a DEM PNG holds one band of 16-bit heights (as 'anisoterrain generate -o x.png' writes)"
        )
    if np.dtype(dtype).itemsize < 2:
        raise AnisoterrainError(
            f"input {path} is an 8-bit picture ({dtype}), not a heightmap: 256 levels are no DEM; a DEM PNG holds "
            "16-bit heights (as 'anisoterrain generate -o x.png' writes)"
        )


def write_r16(path, raster, *, force=False, height_range=None):
    """Write RAW uint16 little-endian (no header) and its sidecar; see the module notes.
    ``height_range=(lo, hi)``: the heights that counts 0 (1 with holes) and 65535 stand for."""
    _write16(path, raster, force, "r16", lambda tmp, counts: counts.astype("<u2").tofile(tmp), height_range)


def read_r16(path):
    """Read a RAW ``.r16`` and its sidecar; without one it must be square (Unity's convention)."""
    counts = np.fromfile(path, dtype="<u2")
    meta = read_sidecar(path)
    if meta is not None:
        shape = tuple(meta.get(key) for key in ("rows", "cols"))
        if not all(isinstance(n, int) and not isinstance(n, bool) and n > 0 for n in shape):
            raise AnisoterrainError(f"rows and cols in {sidecar_path(path)} must be integers > 0, got {shape}")
    else:
        side = math.isqrt(counts.size)
        if side * side != counts.size:
            raise AnisoterrainError(
                f"{path}: {counts.size} samples is not a square and there is no sidecar {sidecar_path(path)}"
            )
        shape = (side, side)
    if counts.size != shape[0] * shape[1]:
        raise AnisoterrainError(f"{path} holds {counts.size} samples but its sidecar says {shape[0]} x {shape[1]}")
    return _raster16(path, counts.reshape(shape), meta)
