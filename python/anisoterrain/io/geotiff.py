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

import dataclasses
import json
import warnings
from typing import Any

import numpy as np

from .._shared.errors import AnisoterrainError
from .._shared.options import Options, refuse_unknown, take
from ._raster import Raster, attrs_to_json
from ._stream import WindowWriter, store_into

__all__ = [
    "GeoTiffOptions",
    "GeoTiffWriter",
    "overview_factors",
    "raster_from_dataset",
    "read_geotiff",
    "read_geotiff_bands",
    "write_geotiff",
    "write_geotiff_bands",
]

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
            raise AnisoterrainError(f"overviews must be 'auto', None or a list of integers >= 2, got {overviews!r}")
        factors, side = [], max(shape)
        while side / (factors[-1] if factors else 1) > blocksize:
            factors.append(2 * factors[-1] if factors else 2)
        return factors
    try:
        factors = sorted({int(f) for f in overviews})
    except (TypeError, ValueError):
        raise AnisoterrainError(
            f"overviews must be 'auto', None or a list of integers >= 2, got {overviews!r}"
        ) from None
    if any(f < 2 for f in factors):
        raise AnisoterrainError(f"overviews must be 'auto', None or a list of integers >= 2, got {overviews!r}")
    return factors


def _tags(attrs):
    tags = {key: value if isinstance(value, str) else json.dumps(value) for key, value in attrs.items()}
    tags[ATTRS_TAG] = attrs_to_json(attrs)
    return tags


@dataclasses.dataclass(frozen=True, eq=False)
class GeoTiffOptions(Options):
    """The creation options of a GeoTIFF (:class:`GeoTiffWriter`, :func:`write_geotiff`).

    Parameters
    ----------
    dtype : str, optional
        Sample type in the file (default: that of the heights written).
    cog : bool
        Write a Cloud-Optimized GeoTIFF (GDAL's COG driver, from a staging file at close).
    overviews : "auto", None or list of int
        Decimation factors of the overviews (each >= 2); see :func:`overview_factors`.
    overview_resampling : str
        A :class:`rasterio.enums.Resampling` name (default "average").
    bigtiff : "auto", bool
        "auto" is GDAL's ``BIGTIFF=IF_SAFER``.
    blocksize : int
        Tile side in pixels, a positive multiple of 16 (default 256).
    compress : str
        GDAL compression (default "deflate"); "none" for none.

    Examples
    --------
    >>> GeoTiffOptions(cog=True, blocksize=512).blocksize
    512
    >>> GeoTiffOptions(blocksize=100)
    Traceback (most recent call last):
    ...
    anisoterrain.AnisoterrainError: blocksize must be a positive multiple of 16, got 100
    """

    dtype: Any = None
    cog: bool = False
    overviews: Any = "auto"
    overview_resampling: str = "average"
    bigtiff: Any = "auto"
    blocksize: int = 256
    compress: str = "deflate"

    def _check_together(self):
        from rasterio.enums import Resampling

        if self.bigtiff not in _BIGTIFF:
            raise AnisoterrainError(f"bigtiff must be 'auto', True or False, got {self.bigtiff!r}")
        if not (isinstance(self.blocksize, int) and self.blocksize >= 16 and self.blocksize % 16 == 0):
            raise AnisoterrainError(f"blocksize must be a positive multiple of 16, got {self.blocksize!r}")
        if self.overview_resampling not in Resampling.__members__:
            raise AnisoterrainError(
                f"overview_resampling must be one of {[r.name for r in Resampling]}, got {self.overview_resampling!r}"
            )
        overview_factors((1, 1), self.overviews, self.blocksize)  # the form of the factors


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
    options : GeoTiffOptions, optional
        The creation options (:class:`GeoTiffOptions`: ``dtype``, ``cog``, ``overviews``,
        ``overview_resampling``, ``bigtiff``, ``blocksize``, ``compress``); or those fields as
        keywords, not both.
    """

    #: The creation options, whose fields are the keywords the writer takes.
    options_class = GeoTiffOptions

    def __init__(self, path, grid, *, force=False, options=None, **keywords):
        from rasterio.enums import Resampling

        options = take(GeoTiffOptions, options, keywords, name="options", function="GeoTiffWriter")
        refuse_unknown("GeoTiffWriter", keywords)
        if options.dtype is not None:
            grid = grid.template(options.dtype)
        self._resampling = Resampling[options.overview_resampling]
        self._factors = overview_factors(grid.shape, options.overviews, options.blocksize)
        self._cog, self._bigtiff, self._blocksize = bool(options.cog), _BIGTIFF[options.bigtiff], options.blocksize
        self._compress = str(options.compress).upper()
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
        self._dataset.set_band_unit(1, str(grid.attrs.get("units", "m")))  # meters unless the attributes say otherwise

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

    ``options``: the fields of :class:`GeoTiffOptions` (``dtype``, here "float32" by default,
    ``cog``, ``overviews``, ``overview_resampling``, ``bigtiff``, ``blocksize``, ``compress``).
    """
    options.setdefault("dtype", "float32")
    creation = take(GeoTiffOptions, None, options, name="options", function="write_geotiff")
    refuse_unknown("write_geotiff", options)
    with GeoTiffWriter(path, raster.template(), force=force, options=creation) as writer:
        store_into(writer, raster.heights)


def raster_from_dataset(src, attrs=None, band=None):
    """A :class:`Raster` from one band of an open rasterio dataset (GeoTIFF, ENVI, ...).

    ``band``: a 1-based index or a band's name (its description, ``band_K`` without one), band 1
    by default; another value is a ValueError naming the bands
    (:func:`anisoterrain.io._band.band_index`).

    Nodata and masked samples become NaN (integer samples are read as float64); north-up
    rows are flipped so that y increases with the row; the coordinates are the pixel centres.
    A rotated or sheared transform is refused. ``attrs`` defaults to the tags (the JSON of
    ``ANISOTERRAIN_ATTRS`` when present).
    """
    transform = src.transform
    if transform.b != 0 or transform.d != 0:
        raise AnisoterrainError(
            f"{src.name}: rotated or sheared rasters are not supported (transform {tuple(transform)[:6]})"
        )
    from pathlib import Path

    from ._band import band_index, raster_band_names

    names = raster_band_names(src)
    index = band_index(band, names, Path(src.name).name)
    data = src.read(index + 1, masked=True)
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
    name = src.descriptions[index] or "height"
    return Raster(np.ascontiguousarray(heights), x_left + dx / 2, y0, float(dx), float(dy), attrs, crs_text, name)


def geotiff_transform(path):
    """The affine transform of a GeoTIFF (:class:`affine.Affine`), read from its header only."""
    import rasterio

    with rasterio.open(path) as src:
        return src.transform


def read_geotiff(path, band=None):
    """Read one band of a GeoTIFF (band 1 by default) into a :class:`Raster` (see :func:`raster_from_dataset`)."""
    import rasterio
    from rasterio.errors import NotGeoreferencedWarning

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NotGeoreferencedWarning)
        with rasterio.open(path) as src:
            return raster_from_dataset(src, band=band)


#: The tag that names the dims of a multi-band file's rows and columns (``"y,x"`` when absent).
DIMS_TAG = "ANISOTERRAIN_DIMS"


def _band_grid(ds, names):
    """``(dims, bands, transform, crs)`` of the variables ``names`` of ``ds``, rows as stored.

    Dims ``("y", "x")`` are map coordinates: the rows are flipped north-up and the CRS kept.
    Any other pair of dims (a SAR image's ``("azimuth", "range")``) is stored as it is, row 0 at
    the top, with the transform of its coordinates and no CRS.
    """
    from rasterio.transform import Affine

    from ._raster import coordinate_step, raster_from_input

    dims = tuple(ds[names[0]].dims)
    for name in names:
        if ds[name].ndim != 2 or tuple(ds[name].dims) != dims:
            raise AnisoterrainError(f"every band must be 2D with dims {dims}, got {name!r} with dims {ds[name].dims}")
    if dims == ("y", "x"):
        rasters = [raster_from_input(ds[name]) for name in names]
        return dims, [r.heights for r in rasters], rasters[0].north_up_transform, True
    steps = []
    for dim in dims:
        if dim not in ds.coords or ds.sizes[dim] < 2:
            raise AnisoterrainError(f"the bands need at least two coordinates along {dim!r} to place their pixels")
        steps.append(coordinate_step(ds[dim].values, dim))
    (d_row, d_col), (row0, col0) = steps, (float(ds[dims[0]][0]), float(ds[dims[1]][0]))
    transform = Affine(d_col, 0.0, col0 - d_col / 2, 0.0, d_row, row0 - d_row / 2)
    return dims, [np.asarray(ds[name].values) for name in names], transform, False


def write_geotiff_bands(path, ds, *, variables=None, crs=None, force=False, compress="deflate"):
    """Write 2D variables of a Dataset as the float32 bands of one GeoTIFF, named and described.

    Band ``k`` holds ``variables[k - 1]``, its description is the variable's name, and the
    Dataset's attributes are stored as in :func:`write_geotiff` (one tag each, and all of them
    as JSON in the ``ANISOTERRAIN_ATTRS`` tag), so :func:`read_geotiff_bands` and
    :func:`anisoterrain.io.read_dem` (band 1) give them back as the same numbers, lists and
    strings. A ``bands`` tag lists the names for ``gdalinfo``. Written atomically.

    Parameters
    ----------
    path : str or Path
        The output ``.tif``/``.tiff``.
    ds : xarray.Dataset
        Variables on one regular grid. Dims ``("y", "x")`` (map coordinates, any y direction)
        are stored north-up with ``crs``; other dims, such as a slant-range SAR image's
        ``("azimuth", "range")``, are stored row 0 at the top without a CRS, and their names
        are kept in the ``ANISOTERRAIN_DIMS`` tag.
    variables : sequence of str, optional
        The variables, in band order (default: every data variable).
    crs : str, optional
        CRS of map coordinates (default: the Dataset's ``crs`` attribute).
    force : bool
        Replace an existing file.
    compress : str
        GDAL compression (default "deflate").

    Returns
    -------
    pathlib.Path
        ``path``.

    Examples
    --------
    >>> import tempfile, pathlib, numpy as np, xarray as xr
    >>> from anisoterrain.io import read_geotiff_bands, write_geotiff_bands
    >>> grid = {"y": np.arange(3.0) * 2, "x": np.arange(4.0) * 2}
    >>> ds = xr.Dataset({"a": (("y", "x"), np.ones((3, 4))), "b": (("y", "x"), np.zeros((3, 4)))},
    ...                 coords=grid, attrs={"incidence_deg": 35.0, "pixel_size_m": [2.0, 2.0]})
    >>> out = write_geotiff_bands(pathlib.Path(tempfile.mkdtemp()) / "ab.tif", ds, crs="EPSG:32633")
    >>> back = read_geotiff_bands(out)
    >>> list(back.data_vars), back.attrs["pixel_size_m"], back.attrs["crs"]
    (['a', 'b'], [2.0, 2.0], 'EPSG:32633')
    """
    import rasterio

    from ._atomic import atomic_outputs

    names = list(ds.data_vars) if variables is None else [str(v) for v in variables]
    missing = [name for name in names if name not in ds.data_vars]
    if not names or missing:
        raise AnisoterrainError(
            f"variables must name data variables of the Dataset {list(ds.data_vars)}, got {missing or names}"
        )
    dims, bands, transform, mapped = _band_grid(ds, names)
    attrs = dict(ds.attrs)
    crs = (crs if crs is not None else attrs.pop("crs", None)) if mapped else None
    attrs.pop("crs", None)
    rows, cols = bands[0].shape
    profile = dict(
        driver="GTiff",
        height=rows,
        width=cols,
        count=len(bands),
        dtype="float32",
        transform=transform,
        nodata=np.nan,
        compress=compress,
        tiled=rows >= 256 and cols >= 256,
        crs=crs or None,
    )
    tags = dict(_tags(attrs), bands=",".join(names))
    if not mapped:
        tags[DIMS_TAG] = ",".join(dims)
    with atomic_outputs([path], force=force) as (tmp,), rasterio.open(tmp, "w", **profile) as dst:
        for index, (name, band) in enumerate(zip(names, bands, strict=True), start=1):
            dst.write((band[::-1] if mapped else band).astype(np.float32), index)
            dst.set_band_description(index, name)
            attrs = ds[name].attrs
            if attrs.get("units") is not None:
                dst.set_band_unit(index, str(attrs["units"]))
            band_tags = {key: str(attrs[key]) for key in ("long_name", "flag_meanings") if attrs.get(key) is not None}
            if band_tags:
                dst.update_tags(index, **band_tags)
        dst.update_tags(**tags)
    from pathlib import Path

    return Path(path)


def _filled(data):
    """A masked band as floats (its own float type; float64 for integers), NaN where masked."""
    dtype = data.dtype if np.issubdtype(data.dtype, np.floating) else np.float64
    return np.ma.filled(data.astype(dtype), np.nan)


def read_geotiff_bands(path):
    """Read every band of a GeoTIFF into an :class:`xarray.Dataset`, one variable per band.

    The inverse of :func:`write_geotiff_bands`: variables named by the band descriptions
    (``band_1``, ... when a band has none), coordinates at the pixel centres (y increasing with
    the row for map coordinates; the dims of the ``ANISOTERRAIN_DIMS`` tag otherwise), NaN for
    nodata, attributes from the ``ANISOTERRAIN_ATTRS`` tag (or the plain tags of a file from
    another tool) with ``crs`` when the file has one.
    """
    import rasterio
    import xarray as xr
    from rasterio.errors import NotGeoreferencedWarning

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NotGeoreferencedWarning)
        with rasterio.open(path) as src:
            first = raster_from_dataset(src)
            tags = src.tags()
            names = [d or f"band_{k}" for k, d in enumerate(src.descriptions, start=1)]
            bands = [_filled(src.read(k, masked=True)) for k in range(1, src.count + 1)]
            flip = src.transform.e < 0
    dims = tuple(tags.get(DIMS_TAG, "y,x").split(","))
    data = {name: (dims, band[::-1] if flip else band) for name, band in zip(names, bands, strict=True)}
    coords = {dims[0]: first.y, dims[1]: first.x}
    attrs = dict(first.attrs)
    if first.crs:
        attrs["crs"] = first.crs
    return xr.Dataset(data, coords=coords, attrs=attrs)
