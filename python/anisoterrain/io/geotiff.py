"""GeoTIFF through rasterio: tiled, compressed, north-up, BigTIFF when large, overviews, COG.

Layout written (GDAL creation options in brackets):

- one band, float32 by default, nodata NaN;
- tiles of 256 x 256 [TILED=YES, BLOCKXSIZE=BLOCKYSIZE=256], DEFLATE with the floating-point
  predictor [COMPRESS=DEFLATE, PREDICTOR=3] (horizontal differencing, PREDICTOR=2, for integers);
- BigTIFF when the uncompressed raster could pass 4 GiB [BIGTIFF=IF_SAFER], or on request;
- rows north-up (row 0 = the largest y) with the affine transform
  ``(dx, 0, x0 - dx/2, 0, -dy, y0 + (rows - 1/2) dy)``: each pixel is centred on its DEM node
  (GDAL's "area" convention, so ``gdalinfo`` reports the DEM's extent plus half a pixel);
- the attributes as tags, one per attribute for ``gdalinfo``, and all of them in the
  ``ANISOTERRAIN_ATTRS`` tag as JSON, from which :func:`read_geotiff` restores them exactly;
- internal overviews (averages) built at close; with ``cog=True`` the tiled file is copied by
  GDAL's COG driver into a Cloud-Optimized GeoTIFF (overviews and tiles in the COG order).

References
----------
GeoTIFF 1.1, OGC 19-008r4 (2019); GDAL GTiff and COG driver documentation; Cloud Optimized
GeoTIFF, OGC 21-026 (2023).
"""

from __future__ import annotations

import json
import warnings

import numpy as np

from ._raster import Raster, attrs_to_json
from ._stream import WindowWriter, store_into

__all__ = ["GeoTiffWriter", "write_geotiff", "read_geotiff", "raster_from_dataset", "overview_factors"]

#: The tag that holds every attribute as JSON.
ATTRS_TAG = "ANISOTERRAIN_ATTRS"
_BIGTIFF = {"auto": "IF_SAFER", True: "YES", False: "NO"}


def overview_factors(shape, overviews="auto", blocksize=256):
    """The decimation factors of the overviews to build.

    ``"auto"``: 2, 4, 8, ... while the previous level is still larger than one tile
    (``max(rows, cols) / f > blocksize``), as GDAL's COG driver does; ``None`` or ``False``:
    none; a sequence of integers >= 2: exactly those.
    """
    if overviews is None or overviews is False:
        return []
    if isinstance(overviews, str):
        if overviews != "auto":
            raise ValueError(f"overviews must be 'auto', None or a list of integers >= 2, got {overviews!r}")
        factors, side = [], max(shape)
        while side / (factors[-1] if factors else 1) > blocksize:
            factors.append(2 * factors[-1] if factors else 2)
        return factors
    try:
        factors = sorted({int(f) for f in overviews})
    except (TypeError, ValueError):
        raise ValueError(f"overviews must be 'auto', None or a list of integers >= 2, got {overviews!r}") from None
    if any(f < 2 for f in factors):
        raise ValueError(f"overviews must be 'auto', None or a list of integers >= 2, got {overviews!r}")
    return factors


def _tags(attrs):
    tags = {key: value if isinstance(value, str) else json.dumps(value) for key, value in attrs.items()}
    tags[ATTRS_TAG] = attrs_to_json(attrs)
    return tags


class GeoTiffWriter(WindowWriter):
    """Stream windows into a tiled, compressed (Big)GeoTIFF; overviews and COG at close.

    Parameters
    ----------
    path : str or Path
        The output ``.tif``/``.tiff``.
    grid : Raster
        Geometry, attributes and CRS; only the shape and dtype of ``grid.heights`` are used.
    force : bool
        Replace an existing file.
    dtype : str, optional
        Sample type in the file (default: that of ``grid.heights``).
    cog : bool
        Write a Cloud-Optimized GeoTIFF (GDAL's COG driver, from a staging file at close).
    overviews : "auto", None or list of int
        See :func:`overview_factors`.
    overview_resampling : str
        A :class:`rasterio.enums.Resampling` name (default "average").
    bigtiff : "auto", bool
        "auto" is GDAL's ``BIGTIFF=IF_SAFER``.
    blocksize : int
        Tile side, a multiple of 16 (default 256).
    compress : str
        GDAL compression (default "deflate"); "none" for none.
    """

    def __init__(
        self,
        path,
        grid,
        *,
        force=False,
        dtype=None,
        cog=False,
        overviews="auto",
        overview_resampling="average",
        bigtiff="auto",
        blocksize=256,
        compress="deflate",
    ):
        from rasterio.enums import Resampling

        if dtype is not None:
            grid = grid.template(dtype)
        if bigtiff not in _BIGTIFF:
            raise ValueError(f"bigtiff must be 'auto', True or False, got {bigtiff!r}")
        if not (isinstance(blocksize, int) and blocksize >= 16 and blocksize % 16 == 0):
            raise ValueError(f"blocksize must be a positive multiple of 16, got {blocksize!r}")
        try:
            self._resampling = Resampling[overview_resampling]
        except KeyError:
            raise ValueError(
                f"overview_resampling must be one of {[r.name for r in Resampling]}, got {overview_resampling!r}"
            ) from None
        self._factors = overview_factors(grid.shape, overviews, blocksize)
        self._cog, self._bigtiff, self._blocksize = bool(cog), _BIGTIFF[bigtiff], blocksize
        self._compress = str(compress).upper()
        self._dataset = None
        super().__init__(path, grid, force=force)

    #: GDAL block cache while streaming, in MB: GDAL's default (5 % of RAM) would let a big
    #: file's dirty tiles grow the process by gigabytes before they are flushed.
    CACHE_MB = 256

    def _creation_options(self):
        floating = np.issubdtype(self.dtype, np.floating)
        # NUM_THREADS: GDAL compresses the tiles on every core.
        options = {"BIGTIFF": self._bigtiff, "COMPRESS": self._compress, "NUM_THREADS": "ALL_CPUS"}
        if self._compress not in ("NONE", "JPEG", "WEBP", "LERC"):
            options["PREDICTOR"] = 3 if floating else 2
        return options, floating

    def _open(self, temp_path):
        import rasterio

        grid = self.grid
        # Entered into the writer's exit stack: the bounded cache lasts until the file is closed.
        self._stack.enter_context(rasterio.Env(GDAL_CACHEMAX=self.CACHE_MB))
        target = temp_path.with_name(temp_path.name + ".stage.tif") if self._cog else temp_path
        self._stage = target
        options, floating = self._creation_options()
        rows, cols = grid.shape
        self._dataset = rasterio.open(
            target,
            "w",
            driver="GTiff",
            width=cols,
            height=rows,
            count=1,
            dtype=self.dtype.name,
            crs=grid.crs,
            transform=grid.north_up_transform,
            nodata=np.nan if floating else None,
            tiled=True,
            blockxsize=self._blocksize,
            blockysize=self._blocksize,
            **options,
        )
        self._dataset.update_tags(**_tags(grid.attrs))
        self._dataset.set_band_description(1, grid.name)
        self._dataset.set_band_unit(1, "m")

    def _write(self, row0, col0, block):
        from rasterio.windows import Window

        rows, cols = block.shape
        top = self.shape[0] - row0 - rows  # the file is north-up
        self._dataset.write(block[::-1], 1, window=Window(col0, top, cols, rows))

    def _finish(self):
        import rasterio
        import rasterio.shutil

        dataset, self._dataset = self._dataset, None
        if self._factors:
            dataset.build_overviews(self._factors, self._resampling)
            dataset.update_tags(ns="rio_overview", resampling=self._resampling.name)
        dataset.close()
        if self._cog:
            options, _ = self._creation_options()
            options["PREDICTOR"] = "YES" if "PREDICTOR" in options else "NO"
            rasterio.shutil.copy(
                self._stage,
                self.temp_path,
                driver="COG",
                BLOCKSIZE=self._blocksize,
                OVERVIEWS="FORCE_USE_EXISTING" if self._factors else "NONE",
                **options,
            )

    def _discard(self):
        if self._dataset is not None:
            self._dataset.close()
            self._dataset = None


def write_geotiff(path, raster, *, force=False, **options):
    """Write ``raster`` to a GeoTIFF (all of it through :class:`GeoTiffWriter`).

    ``options``: ``dtype`` (default "float32"), ``cog``, ``overviews``, ``overview_resampling``,
    ``bigtiff``, ``blocksize``, ``compress``; see :class:`GeoTiffWriter`.
    """
    options.setdefault("dtype", "float32")
    with GeoTiffWriter(path, raster.template(), force=force, **options) as writer:
        store_into(writer, raster.heights)


def raster_from_dataset(src, attrs=None):
    """A :class:`Raster` from band 1 of an open rasterio dataset (GeoTIFF, ENVI, ...).

    Nodata and masked samples become NaN (integer samples are read as float64); north-up
    rows are flipped so that y increases with the row; the coordinates are the pixel centres.
    A rotated or sheared transform is refused. ``attrs`` defaults to the tags (the JSON of
    ``ANISOTERRAIN_ATTRS`` when present).
    """
    transform = src.transform
    if transform.b != 0 or transform.d != 0:
        raise ValueError(f"{src.name}: rotated or sheared rasters are not supported (transform {tuple(transform)[:6]})")
    data = src.read(1, masked=True)
    dtype = data.dtype if np.issubdtype(data.dtype, np.floating) else np.float64
    heights = np.ma.filled(data.astype(dtype), np.nan)
    dx, e = transform.a, transform.e
    if dx < 0:
        heights, dx, x_left = heights[:, ::-1], -dx, transform.c - src.width * -transform.a
    else:
        x_left = transform.c
    rows = src.height
    if e < 0:  # north-up: flip
        heights, dy, y0 = heights[::-1], -e, transform.f + e * (rows - 0.5)
    else:
        dy, y0 = e, transform.f + e / 2
    if attrs is None:
        tags = src.tags()
        tags.pop("AREA_OR_POINT", None)
        attrs = json.loads(tags[ATTRS_TAG]) if ATTRS_TAG in tags else tags
    crs = src.crs
    crs_text = crs.to_string() if crs is not None and (crs.is_geographic or crs.is_projected) else None
    name = src.descriptions[0] if src.descriptions and src.descriptions[0] else "height"
    return Raster(np.ascontiguousarray(heights), x_left + dx / 2, y0, float(dx), float(dy), attrs, crs_text, name)


def read_geotiff(path):
    """Read band 1 of a GeoTIFF into a :class:`Raster` (see :func:`raster_from_dataset`)."""
    import rasterio
    from rasterio.errors import NotGeoreferencedWarning

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NotGeoreferencedWarning)
        with rasterio.open(path) as src:
            return raster_from_dataset(src)
