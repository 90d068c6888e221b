r"""A DEM in another coordinate reference system: geographic SRTM or Copernicus tiles (degrees)
to a projected CRS in meters, which the SAR simulator, the tiles and the engines need.

The resampling is GDAL's, through :func:`rasterio.warp.reproject`; this module only builds the
target grid and keeps the package's conventions (pixel-centred nodes, north-up storage, the
DEM's attributes, NaN for nodata):

* the target CRS is any string rasterio parses, or ``"utm"``: the WGS84 UTM zone of the DEM's
  centre, ``EPSG:326zz`` north of the equator and ``EPSG:327zz`` south of it, with
  ``zz = floor((lon + 180) / 6) + 1`` (the zone's central meridian is ``6 zz - 183`` degrees);
* the target pixel is square, ``resolution`` meters, by default the geometric mean of the
  source pixel's ground sizes at the DEM's centre (:func:`anisoterrain.grid.meters_per_degree`
  for a geographic DEM), so that the number of samples stays about the same;
* the target extent is GDAL's: :func:`rasterio.warp.calculate_default_transform` of the source
  bounds (it samples the edges), snapped outward to whole target pixels;
* target nodes outside the source, or whose resampling kernel reaches a missing height, are NaN.

Bilinear resampling reproduces a plane exactly (``tests/test_reproject.py`` checks that against
PROJ's own transformation of the target nodes, through pyproj).
"""

from __future__ import annotations

import math

import numpy as np

from .._shared.errors import AnisoterrainError
from .._shared.validate import check_choice, check_memory, check_positive

__all__ = ["RESAMPLINGS", "reproject", "utm_crs"]

#: Resampling kernels offered (GDAL's names).
RESAMPLINGS = ("bilinear", "cubic", "nearest", "lanczos")


def utm_crs(longitude, latitude):
    """The EPSG code of the WGS84 UTM zone that holds (``longitude``, ``latitude``), in degrees.

    >>> utm_crs(-84.2, 36.4), utm_crs(151.2, -33.9), utm_crs(180.0, 10.0)
    ('EPSG:32616', 'EPSG:32756', 'EPSG:32660')
    """
    from .._shared.validate import check_number

    longitude = check_number("longitude", longitude, -180.0, 180.0, unit=" degrees")
    latitude = check_number("latitude", latitude, -90.0, 90.0, unit=" degrees")
    zone = min(int(math.floor((longitude + 180.0) / 6.0)) + 1, 60)
    return f"EPSG:{(32600 if latitude >= 0 else 32700) + zone}"


def _source(dem):
    """(Raster, its CRS as a rasterio CRS, its centre as (lon, lat))."""
    from rasterio.crs import CRS
    from rasterio.warp import transform as warp_points

    from ._raster import raster_from_input

    raster = raster_from_input(dem)
    if not raster.crs:
        raise AnisoterrainError("dem must have a CRS (a crs attribute or a georeferenced file) to be reprojected")
    crs = CRS.from_user_input(raster.crs)
    rows, cols = raster.shape
    cx, cy = raster.x0 + (cols - 1) * raster.dx / 2, raster.y0 + (rows - 1) * raster.dy / 2
    (lon,), (lat,) = warp_points(crs, CRS.from_epsg(4326), [cx], [cy])
    return raster, crs, (float(lon), float(lat))


def _ground_pixel(raster, crs, centre):
    """The source pixel's sizes in meters on the ground at the centre.

    Degrees are converted on the WGS84 ellipsoid; a projected CRS's pixel is measured by projecting a
    one-pixel step at the centre back to longitude and latitude, so a CRS whose scale is not one (Web
    Mercator's 1 / cos(latitude)) gives the size on the ground, not in its own units."""
    from .._shared.geodesy import meters_per_degree

    if crs.is_geographic:
        east, north = meters_per_degree(centre[1])
        return raster.dx * east, raster.dy * north
    from rasterio.crs import CRS
    from rasterio.warp import transform as warp_points

    rows, cols = raster.shape
    cx, cy = raster.x0 + (cols - 1) * raster.dx / 2, raster.y0 + (rows - 1) * raster.dy / 2
    lons, lats = warp_points(crs, CRS.from_epsg(4326), [cx, cx + raster.dx, cx], [cy, cy, cy + raster.dy])
    east, north = meters_per_degree(lats[0])

    factor = crs.linear_units_factor[1] if crs.linear_units_factor else 1.0

    def ground(k, nominal):
        size = math.hypot((lons[k] - lons[0]) * east, (lats[k] - lats[0]) * north)
        # A conformal CRS meant for the place (UTM's scale is within 0.1 % of one) keeps its nominal size.
        return nominal if abs(size / nominal - 1.0) < NOMINAL_SCALE_TOLERANCE else size

    return ground(1, raster.dx * factor), ground(2, raster.dy * factor)


#: Relative difference between a projected pixel's size on the ground and in the CRS's units below which
#: the CRS's own size is kept (UTM: at most 0.1 % inside its zone; Web Mercator: 1 / cos(latitude) - 1).
NOMINAL_SCALE_TOLERANCE = 0.005


def reproject(dem, crs, *, resolution=None, resampling="bilinear"):
    """``dem`` resampled onto a north-up grid of square pixels in the CRS ``crs``.

    Parameters
    ----------
    dem : xarray.DataArray
        A DEM with a ``crs`` attribute, as :func:`anisoterrain.io.read_dem` returns a
        georeferenced file (a geographic one has its coordinates in degrees).
    crs : str or int
        The target CRS (``"EPSG:32616"`` or just ``32616``, WKT, PROJ), or ``"utm"`` for the UTM
        zone of the DEM's centre (:func:`utm_crs`).
    resolution : float, optional
        The target pixel size in the target CRS's units (meters for the UTM zones, degrees for a
        geographic CRS). Default: in a projected CRS, the geometric mean of the source pixel's
        ground sizes at the centre; in a geographic CRS, the square degree pixel that keeps the
        source's pixel count over its footprint, ``sqrt(width_deg * height_deg / (rows * cols))``
        (a resolution in meters would be taken as degrees: 2 m as 2 degrees).
    resampling : {"bilinear", "cubic", "nearest", "lanczos"}
        GDAL's resampling kernel.

    Returns
    -------
    xarray.DataArray
        Dims ``("y", "x")``, y increasing with the row as every reader gives it, coordinates in
        the target CRS, NaN where the source has no height; the input's attributes, with
        ``crs``, ``pixel_size`` and ``reprojected_from`` (the source CRS, pixel size and
        resampling) set.

    Raises
    ------
    ValueError
        For a DEM without a CRS, an unknown CRS, a non-positive resolution, an unknown kernel, or
        a degenerate result: fewer than 2 x 2 pixels (a resolution in the wrong unit), or no
        height at all.
    """
    import xarray as xr
    from rasterio.warp import Resampling
    from rasterio.warp import reproject as warp

    resampling = check_choice("resampling", resampling, RESAMPLINGS)
    raster, source_crs, centre = _source(dem)
    target_crs = _target_crs(crs, centre)
    if resolution is None:
        resolution = _default_resolution(raster, source_crs, target_crs, centre)
    resolution = check_positive("resolution", resolution, " (target CRS units)")
    rows, cols = raster.shape
    transform, (out_rows, out_cols) = _target_grid(raster, source_crs, target_crs, resolution)
    _check_not_degenerate((out_rows, out_cols), raster, source_crs, target_crs, resolution)
    check_memory(
        8.0 * (out_rows * out_cols + rows * cols),
        f"reprojecting to a {out_rows} x {out_cols} grid",
        "give a coarser --resolution",
    )
    source = np.ascontiguousarray(np.asarray(raster.heights, dtype=np.float64)[::-1])  # north-up rows
    target = np.full((out_rows, out_cols), np.nan)
    warp(
        source,
        target,
        src_transform=raster.north_up_transform,
        src_crs=source_crs,
        src_nodata=np.nan,
        dst_transform=transform,
        dst_crs=target_crs,
        dst_nodata=np.nan,
        resampling=getattr(Resampling, resampling),
    )
    if np.isfinite(np.asarray(raster.heights)).any() and not np.isfinite(target).any():
        raise AnisoterrainError(
            f"the reprojection to {target_crs.to_string()} holds no height: the DEM's footprint and the target grid "
            "do not overlap"
        )
    attrs = dict(raster.attrs)
    attrs.update(
        crs=target_crs.to_string(),
        pixel_size=float(resolution),
        reprojected_from=(
            f"{source_crs.to_string()}, {rows} x {cols} pixels of {raster.dx:g} x {raster.dy:g}, "
            f"{resampling} (rasterio.warp.reproject)"
        ),
    )
    x = transform.c + (np.arange(out_cols) + 0.5) * resolution
    y = transform.f - out_rows * resolution + (np.arange(out_rows) + 0.5) * resolution  # increasing: rows flipped back
    x_units, y_units = ("degrees_east", "degrees_north") if target_crs.is_geographic else ("m", "m")
    return xr.DataArray(
        target[::-1].astype(raster.heights.dtype if raster.heights.dtype.kind == "f" else np.float64),
        dims=("y", "x"),
        coords={"y": ("y", y, {"units": y_units}), "x": ("x", x, {"units": x_units})},
        attrs=attrs,
        name=raster.name,
    )


def _default_resolution(raster, source_crs, target_crs, centre):
    """The default pixel size in the target CRS's units (see :func:`reproject`)."""
    if not target_crs.is_geographic:
        return math.sqrt(math.prod(_ground_pixel(raster, source_crs, centre)))
    from rasterio.warp import calculate_default_transform

    rows, cols = raster.shape
    west, east = raster.x0 - raster.dx / 2, raster.x0 + (cols - 0.5) * raster.dx
    south, north = raster.y0 - raster.dy / 2, raster.y0 + (rows - 0.5) * raster.dy
    guess, width, height = calculate_default_transform(source_crs, target_crs, cols, rows, west, south, east, north)
    return math.sqrt(abs(guess.a * width * guess.e * height) / (rows * cols))


def _check_not_degenerate(shape, raster, source_crs, target_crs, resolution):
    """Refuse a target grid of fewer than 2 x 2 pixels, naming the resolution that keeps the pixel count."""
    if min(shape) >= 2:
        return
    rows, cols = raster.shape
    centre = None
    if target_crs.is_geographic:
        from rasterio.crs import CRS
        from rasterio.warp import transform as warp_points

        cx, cy = raster.x0 + (cols - 1) * raster.dx / 2, raster.y0 + (rows - 1) * raster.dy / 2
        (lon,), (lat,) = warp_points(source_crs, CRS.from_epsg(4326), [cx], [cy])
        centre = (float(lon), float(lat))
    keeps = _default_resolution(raster, source_crs, target_crs, centre)
    unit = "degrees" if target_crs.is_geographic else "target CRS units"
    raise AnisoterrainError(
        f"resolution must give at least 2 x 2 pixels in {target_crs.to_string()}, got {resolution:g} ({unit}), "
        f"which gives {shape[0]} x {shape[1]} from {rows} x {cols}; {keeps:.6g} {unit} keeps the pixel count "
        "(a resolution in meters for a geographic CRS is taken as degrees)"
    )


def _target_crs(crs, centre):
    """The rasterio CRS of the ``crs`` argument: ``"utm"`` is the zone of ``centre`` (lon, lat),
    a bare number an EPSG code, as users type it."""
    from rasterio.crs import CRS
    from rasterio.errors import CRSError

    text = str(crs).strip()
    if text.lower() == "utm":
        text = utm_crs(*centre)
    elif text.isdigit():
        text = f"EPSG:{text}"
    try:
        return CRS.from_user_input(text)
    except CRSError as err:
        raise AnisoterrainError(f"crs must be a CRS rasterio knows, or 'utm', got {crs!r} ({err})") from None


def _target_grid(raster, source_crs, target_crs, resolution):
    """``(transform, (rows, cols))`` of the north-up target grid: GDAL's suggested extent of the
    source's footprint, its edges snapped outward to multiples of ``resolution``."""
    from rasterio.transform import Affine
    from rasterio.warp import calculate_default_transform

    rows, cols = raster.shape
    west, east = raster.x0 - raster.dx / 2, raster.x0 + (cols - 0.5) * raster.dx
    south, north = raster.y0 - raster.dy / 2, raster.y0 + (rows - 0.5) * raster.dy
    guess, width, height = calculate_default_transform(source_crs, target_crs, cols, rows, west, south, east, north)
    left = math.floor(guess.c / resolution) * resolution
    top = math.ceil(guess.f / resolution) * resolution
    right = math.ceil((guess.c + guess.a * width) / resolution) * resolution
    bottom = math.floor((guess.f + guess.e * height) / resolution) * resolution
    shape = (round((top - bottom) / resolution), round((right - left) / resolution))
    return Affine(resolution, 0.0, left, 0.0, -resolution, top), shape
