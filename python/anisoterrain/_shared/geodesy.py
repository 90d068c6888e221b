"""Geodesy shared by the readers, the grid and the SAR geometry: the WGS84 ellipsoid."""

from __future__ import annotations

import math

from .validate import check_number

__all__ = ["WGS84_A", "WGS84_F", "meters_per_degree"]

#: WGS84 semi-major axis (meters) and flattening.
WGS84_A = 6378137.0
WGS84_F = 1 / 298.257223563


def meters_per_degree(latitude):
    r"""Meters per degree of longitude and of latitude at ``latitude`` on the WGS84 ellipsoid.

    With :math:`e^2 = f (2 - f)`, :math:`W = \sqrt{1 - e^2 \sin^2\varphi}`: the prime-vertical
    radius :math:`N = a / W` and the meridian radius :math:`M = a (1 - e^2) / W^3`, so one degree
    spans :math:`N \cos\varphi \cdot \pi/180` east and :math:`M \pi / 180` north (any geodesy
    text, e.g. Torge and Mueller, *Geodesy*, 4th ed., section 4.1).

    >>> [round(v, 1) for v in meters_per_degree(0.0)]
    [111319.5, 110574.3]
    """
    phi = math.radians(check_number("latitude", latitude, -90.0, 90.0, unit=" degrees"))
    e2 = WGS84_F * (2 - WGS84_F)
    w = math.sqrt(1 - e2 * math.sin(phi) ** 2)
    n, m = WGS84_A / w, WGS84_A * (1 - e2) / w**3
    return n * math.cos(phi) * math.pi / 180, m * math.pi / 180
