"""DEM nodes on the earth: geodetic longitude, latitude and ellipsoidal height of every node.

The DEM's CRS decides (pyproj, always x = easting/longitude first):

* a 2D CRS (projected or geographic): longitude and latitude from it, the heights taken as
  ellipsoidal heights above WGS84 (the CRS says nothing about them);
* a compound CRS (horizontal + vertical, e.g. ``EPSG:32633+5773``, UTM with EGM96 heights): the
  3D transformation to WGS84 (EPSG:4979) that PROJ names as its best, which turns geoid heights
  into ellipsoidal ones with the geoid grid; refused when PROJ lacks that grid (PROJ would
  fall back to a "ballpark" transformation that leaves the heights as they are), naming it;
* no CRS: ``place=(lon, lat)`` lays the grid's x (east) and y (north) meters on the azimuthal
  equidistant projection centred there (``+proj=aeqd``), heights ellipsoidal; without it the
  DEM cannot be placed on the earth.

The result says which: ``height_reference`` is ``"ellipsoidal"`` or ``"geoid (converted by
...)"``, with ``crs`` the CRS used.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .._shared.errors import AnisoterrainError

__all__ = ["GeodeticNodes", "geodetic_nodes"]


@dataclasses.dataclass(frozen=True, eq=False)
class GeodeticNodes:
    """Longitude, latitude (degrees) and ellipsoidal height (m) of every node, (rows, cols) arrays,
    and how the heights were referenced (``height_reference``) and by which CRS (``crs``)."""

    lon: np.ndarray
    lat: np.ndarray
    height: np.ndarray
    height_reference: str
    crs: str


def _crs(grid, place):
    import pyproj

    if grid.crs:
        try:
            return pyproj.CRS.from_user_input(grid.crs)
        except pyproj.exceptions.CRSError as error:
            raise AnisoterrainError(f"crs must be a CRS PROJ reads, got {grid.crs!r} ({error})") from None
    if place is None:
        raise AnisoterrainError(
            "dem must have a CRS to be placed under an orbit, got none: give place=(lon, lat) (--place) to lay "
            "its x, y meters around that point"
        )
    lon, lat = (float(v) for v in place)
    if not (-180.0 <= lon <= 360.0 and -90.0 < lat < 90.0):
        raise AnisoterrainError(f"place must be (lon, lat) in degrees, got {place!r}")
    return pyproj.CRS.from_proj4(f"+proj=aeqd +lat_0={lat} +lon_0={lon} +x_0=0 +y_0=0 +ellps=WGS84 +units=m +no_defs")


_STEP = 8  # nodes between the exactly transformed ones of a large grid


def _horizontal(transformer, x, y):
    """Longitude and latitude of the nodes (x, y) of a regular grid: transformed exactly on every
    ``_STEP``-th row and column (and the last ones) and interpolated between them by bicubic splines
    (the map projections' inverses are smooth: the spline's error is below a micrometre for steps
    of a kilometre; the tests compare the geometry with sarsen's exact transform to 0.12 mm)."""
    rows, cols = x.shape
    if rows < 4 * _STEP or cols < 4 * _STEP:
        lon, lat = transformer.transform(x, y)
        return np.asarray(lon, dtype=np.float64), np.asarray(lat, dtype=np.float64)
    from scipy.interpolate import RectBivariateSpline

    r = np.unique(np.r_[np.arange(0, rows, _STEP), rows - 1])
    c = np.unique(np.r_[np.arange(0, cols, _STEP), cols - 1])
    lon, lat = transformer.transform(x[np.ix_(r, c)], y[np.ix_(r, c)])
    fine_r, fine_c = np.arange(rows, dtype=np.float64), np.arange(cols, dtype=np.float64)
    return tuple(
        RectBivariateSpline(r.astype(np.float64), c.astype(np.float64), np.asarray(v, dtype=np.float64))(fine_r, fine_c)
        for v in (lon, lat)
    )


def geodetic_nodes(grid, place=None):
    """The :class:`GeodeticNodes` of a :class:`~anisoterrain.grid.Grid` (see the module notes)."""
    import pyproj

    crs = _crs(grid, place)
    x, y = np.meshgrid(np.asarray(grid.x, dtype=np.float64), np.asarray(grid.y, dtype=np.float64))
    if not grid.crs:
        # a grid without CRS has coordinates from 0: centre them on the place
        x, y = x - 0.5 * (x.max() + x.min()), y - 0.5 * (y.max() + y.min())
    heights = np.asarray(grid.heights, dtype=np.float64)
    if crs.is_compound:
        try:
            transformer = pyproj.Transformer.from_crs(crs, "EPSG:4979", always_xy=True, only_best=True)
            lon, lat, h = transformer.transform(x, y, heights, errcheck=True)
        except pyproj.exceptions.ProjError as error:
            raise AnisoterrainError(
                f"crs must have a transformation to WGS84 ellipsoidal heights that PROJ can run, got {crs.name!r} "
                f"({error}); install its geoid grid (projsync) or give the DEM in a 2D CRS with ellipsoidal heights"
            ) from None
        if "ballpark" in transformer.description.lower() or "without ellipsoid height" in transformer.description:
            raise AnisoterrainError(
                f"crs must have a transformation to WGS84 ellipsoidal heights that PROJ can run, got {crs.name!r} "
                f"(PROJ offers only {transformer.description!r}: its geoid grid is missing); install the geoid grid "
                "(projsync) or give the DEM in a 2D CRS with ellipsoidal heights"
            )
        reference = f"geoid heights converted to ellipsoidal by {transformer.description}"
    else:
        lon, lat = _horizontal(pyproj.Transformer.from_crs(crs, "EPSG:4326", always_xy=True), x, y)
        h = heights
        reference = "ellipsoidal (WGS84; the CRS has no vertical datum, heights are taken as ellipsoidal)"
    lon, lat = np.asarray(lon, dtype=np.float64), np.asarray(lat, dtype=np.float64)
    h = np.where(np.isfinite(heights), np.asarray(h, dtype=np.float64), np.nan)
    return GeodeticNodes(lon, lat, h, reference, crs.srs)
