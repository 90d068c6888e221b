r"""Directions, the two ways the package names them: math azimuths and compass bearings.

Every conversion between them lives here; the ridge rules of the models are in
:mod:`anisoterrain.models.ridges`.

- An **azimuth** is in degrees, counter-clockwise from +x (east) toward +y (north for a
  north-up raster): 0 east, 90 north. Models, the estimator and the SAR geometry use it.
- A **bearing** is in degrees, clockwise from north: 0 north, 90 east, as on a compass, in GIS
  and in SAR headings. ``bearing = 90 - azimuth`` (mod 360) either way.
- An **axis** (a ridge direction, a model's x axis) has no sense: it is defined modulo 180, and
  its bearing is given in [0, 180), e.g. 45 for a north-east / south-west trend.

A radar's **heading** is the bearing of its flight direction; a right-looking sensor looks 90
degrees clockwise from it (``look bearing = heading + 90``), a left-looking one 90 degrees
counter-clockwise. As an azimuth: right ``look_azimuth = -heading``, left
``look_azimuth = 180 - heading`` (mod 360). A Sentinel-1 ascending pass (heading about 350,
right-looking) looks toward azimuth 10 degrees: east, slightly north.

Examples
--------
>>> bearing_to_azimuth(45.0), azimuth_to_bearing(90.0)
(45.0, 0.0)
>>> look_azimuth_from_heading(350.0, "right")
10.0
>>> heading_from_look_azimuth(10.0, "right")
350.0
"""

from __future__ import annotations

from .validate import check_choice, check_number

__all__ = [
    "SIDES",
    "axis_bearing",
    "azimuth_to_bearing",
    "bearing_to_azimuth",
    "fold_axis",
    "heading_from_look_azimuth",
    "look_azimuth_from_heading",
    "wrap_angle",
]

#: The sides a side-looking radar may look to, relative to its flight direction.
SIDES = ("right", "left")


def wrap_angle(angle, period=360.0):
    """``angle`` in [0, period), with -0.0 and values a rounding below ``period`` mapped to 0."""
    value = float(angle) % period
    return 0.0 if value == 0.0 or period - value < 1e-12 else value


def bearing_to_azimuth(bearing, name="bearing"):
    """Azimuth (degrees CCW from east) of a compass bearing (degrees CW from north), in [0, 360)."""
    return wrap_angle(90.0 - check_number(name, bearing, unit=" (degrees)"))


def azimuth_to_bearing(azimuth, name="azimuth"):
    """Compass bearing (degrees CW from north) of an azimuth (degrees CCW from east), in [0, 360)."""
    return wrap_angle(90.0 - check_number(name, azimuth, unit=" (degrees)"))


def axis_bearing(bearing):
    """The bearing of an axis (a direction without sense) in [0, 180)."""
    return wrap_angle(check_number("bearing", bearing, unit=" (degrees)"), 180.0)


def look_azimuth_from_heading(heading, side="right"):
    """The horizontal look direction, as an azimuth in [0, 360), of a radar flying on ``heading``
    (bearing, degrees CW from north) and looking to ``side`` ("right" or "left")."""
    heading = check_number("heading", heading, unit=" (degrees, clockwise from north)")
    check_choice("look", side, SIDES)
    return wrap_angle(-heading if side == "right" else 180.0 - heading)


def heading_from_look_azimuth(look_azimuth, side="right"):
    """The heading (bearing of the flight, in [0, 360)) of a radar looking toward ``look_azimuth``
    from its ``side``: the inverse of :func:`look_azimuth_from_heading`."""
    look_azimuth = check_number("look_azimuth", look_azimuth, unit=" (degrees)")
    check_choice("look", side, SIDES)
    return wrap_angle(-look_azimuth if side == "right" else 180.0 - look_azimuth)


def fold_axis(azimuth):
    """An axis's azimuth in (-90, 90], as :func:`anisoterrain.models.bands.lattice_azimuth` gives them."""
    value = wrap_angle(azimuth, 180.0)
    return value - 180.0 if value > 90.0 else value
