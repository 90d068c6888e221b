r"""Directions, the two ways the package names them: math azimuths and compass bearings.

Every conversion between them lives here.

- An **azimuth** is in degrees, counter-clockwise from +x (east) toward +y (north for a
  north-up raster): 0 east, 90 north. Models, the estimator and the SAR geometry use it.
- A **bearing** is in degrees, clockwise from north: 0 north, 90 east, as on a compass, in GIS
  and in SAR headings. ``bearing = 90 - azimuth`` (mod 360) either way.
- An **axis** (a ridge direction, a model's x axis) has no sense: it is defined modulo 180, and
  its bearing is given in [0, 180), e.g. 45 for a north-east / south-west trend.

The ridge bearing of a CFBS is the bearing of its *smooth* axis, the one along which ridges and
valleys run: the model axis with the larger Hurst exponent (the smaller fractal dimension
D = 3 - H; at lags below the reference length its increments are the smaller ones, see
docs/theory.md#local-hurst-exponent). With equal exponents, the axis whose weighted deviation
(``p sigma_x`` against ``(1 - p) sigma_y``) is the smaller. A model with neither difference is
isotropic and has no ridge bearing.

A band field (:class:`anisoterrain.band_models.Bands`) sums K one-dimensional fBm, band k a
function of ``<x, u_k>`` alone: constant across ``u_k``, so its ridges run perpendicular to
``u_k``. Its ridge bearing is the bearing of the axis perpendicular to its *roughest* band, the
one with the smallest Hurst exponent (at lags below the reference length that band's increments
dominate; ties broken by the larger sigma). Bands tied in both (an isotropic set, an AFBF's
band approximation of constant beta and tau) have no ridge bearing. For K = 2 at azimuths
``a, a + 90`` with sigmas ``p sigma_x, (1 - p) sigma_y`` (the CFBS with rho = 0) this is the CFBS
rule: the rough band is the rough axis, and the ridges run along the other one.
``Bands(hurst, sigma, ridge_bearing=B)`` turns the band directions together so that the
roughest band points across ``B`` and snaps each to its nearest lattice direction
(:func:`bands_azimuth_for_ridge`). Worked example: hurst (0.3, 0.5, 0.7, 0.5) at the default
azimuths 0, 45, 90, 135 and ``B = 20``: the rough band must point along azimuth
``(90 - 20) + 90 = 160``, a turn of 160 degrees, giving 160, 205, 250, 295, i.e. -20, 25, 70, -65
(mod 180); snapped, the rough band is (11, -4) at -19.98 degrees and the ridges run along
bearing 19.98.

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
>>> from anisoterrain.band_models import Bands
>>> round(ridge_bearing(Bands([0.3, 0.5, 0.7, 0.5], ridge_bearing=20.0)), 2)
19.98
"""

from __future__ import annotations

import math

from ._validate import check_choice, check_number

__all__ = [
    "SIDES",
    "axis_bearing",
    "azimuth_to_bearing",
    "bands_azimuth_for_ridge",
    "bearing_to_azimuth",
    "cfbs_azimuth_for_ridge",
    "heading_from_look_azimuth",
    "look_azimuth_from_heading",
    "ridge_bearing",
    "roughest_band",
]

#: The sides a side-looking radar may look to, relative to its flight direction.
SIDES = ("right", "left")


def _wrap(angle, period=360.0):
    """``angle`` in [0, period), with -0.0 and values a rounding below ``period`` mapped to 0."""
    value = float(angle) % period
    return 0.0 if value == 0.0 or period - value < 1e-12 else value


def bearing_to_azimuth(bearing, name="bearing"):
    """Azimuth (degrees CCW from east) of a compass bearing (degrees CW from north), in [0, 360)."""
    return _wrap(90.0 - check_number(name, bearing, unit=" (degrees)"))


def azimuth_to_bearing(azimuth, name="azimuth"):
    """Compass bearing (degrees CW from north) of an azimuth (degrees CCW from east), in [0, 360)."""
    return _wrap(90.0 - check_number(name, azimuth, unit=" (degrees)"))


def axis_bearing(bearing):
    """The bearing of an axis (a direction without sense) in [0, 180)."""
    return _wrap(check_number("bearing", bearing, unit=" (degrees)"), 180.0)


def _smooth_axis(hx, hy, sigma_x=1.0, sigma_y=1.0, p=0.5):
    """ "x" or "y": the CFBS model axis along which the terrain is smooth (module docstring);
    None for an isotropic model."""
    if hx != hy:
        return "x" if hx > hy else "y"
    wx, wy = p * sigma_x, (1.0 - p) * sigma_y
    if wx == wy:
        return None
    return "x" if wx < wy else "y"


def cfbs_azimuth_for_ridge(ridge, hx, hy, sigma_x=1.0, sigma_y=1.0, p=0.5):
    """The CFBS ``azimuth`` (of its x axis, degrees CCW from east, in [0, 180)) whose smooth axis has
    the compass bearing ``ridge``.

    >>> cfbs_azimuth_for_ridge(45.0, hx=0.3, hy=0.6)  # rough x axis: it points north-west
    135.0
    >>> cfbs_azimuth_for_ridge(45.0, hx=0.8, hy=0.4)  # smooth x axis: it points north-east
    45.0

    Raises
    ------
    ValueError
        When the model is isotropic (equal exponents and equal weighted deviations).
    """
    axis = _smooth_axis(hx, hy, sigma_x, sigma_y, p)
    if axis is None:
        raise ValueError(
            f"ridge_bearing needs an anisotropic model (hx != hy, or p sigma_x != (1 - p) sigma_y), got hx = hy = {hx}"
        )
    azimuth = bearing_to_azimuth(ridge, "ridge_bearing")
    return _wrap(azimuth if axis == "x" else azimuth - 90.0, 180.0)


def _fold(azimuth):
    """An axis's azimuth in (-90, 90], as :func:`anisoterrain.band_models.lattice_azimuth` gives them."""
    value = _wrap(azimuth, 180.0)
    return value - 180.0 if value > 90.0 else value


def roughest_band(hurst, sigma):
    """Index of the roughest band: the smallest hurst, among those the largest sigma; None when two
    bands tie in both. Values within a rounding (1e-9 relative) tie, so that the bands of an
    isotropic AFBF's approximation, whose sigmas are arc integrals, have no ridge bearing."""
    low = min(hurst)
    tied = [k for k, h in enumerate(hurst) if math.isclose(h, low, rel_tol=1e-9)]
    high = max(sigma[k] for k in tied)
    top = [k for k in tied if math.isclose(sigma[k], high, rel_tol=1e-9)]
    return top[0] if len(top) == 1 else None


def bands_azimuth_for_ridge(ridge, hurst, sigma, azimuth, snap=True):
    """Band azimuths (degrees CCW from east, in (-90, 90]) whose ridges run along compass bearing
    ``ridge``: ``azimuth`` turned by one angle so that the roughest band (module docstring) points
    across the bearing, each then snapped to its nearest lattice direction
    (:func:`anisoterrain.band_models.nearest_lattice_direction`, at most atan(1/64) / 2 degrees
    away), or not with ``snap=False``.

    >>> bands_azimuth_for_ridge(45.0, [0.3, 0.7], [1.0, 1.0], [0.0, 90.0])  # rough band north-west
    [-45.0, 45.0]
    >>> bands_azimuth_for_ridge(0.0, [0.7, 0.3, 0.5], [1.0, 1.0, 1.0], [0.0, 60.0, 120.0], snap=False)
    [-60.0, 0.0, 60.0]

    Raises
    ------
    ValueError
        For a non-finite ``ridge``, or bands without one roughest band.
    """
    across = bearing_to_azimuth(ridge, "ridge_bearing") + 90.0
    rough = roughest_band(list(hurst), list(sigma))
    if rough is None:
        raise ValueError(
            "ridge_bearing needs one roughest band (a single smallest hurst, or one largest sigma among the bands "
            f"of smallest hurst), got hurst {tuple(hurst)} and sigma {tuple(sigma)}"
        )
    turn = across - azimuth[rough]
    turned = [_fold(a + turn) for a in azimuth]
    if not snap:
        return turned
    from .band_models import lattice_azimuth, nearest_lattice_direction

    return [lattice_azimuth(*nearest_lattice_direction(a)) for a in turned]


def ridge_bearing(model):
    """The compass bearing in [0, 180) of the axis along which ``model``'s terrain is smooth.

    Parameters
    ----------
    model : anisoterrain.models.CFBS, anisoterrain.band_models.Bands, or a model with ``hx``,
        ``hy`` and ``azimuth``

    Returns
    -------
    float or None
        None for a model without a ridge direction (isotropic, bands without one roughest band,
        an AFBF, or a model without an azimuth).

    >>> from anisoterrain.models import CFBS
    >>> ridge_bearing(CFBS(0.3, 0.6, azimuth=135.0))
    45.0
    >>> from anisoterrain.band_models import Bands
    >>> ridge_bearing(Bands([0.3, 0.6], azimuth=[135.0, 45.0]))
    45.0
    """
    from .band_models import Bands

    if isinstance(model, Bands):
        rough = roughest_band(model.hurst, model.sigma)
        if rough is None:
            return None
        return axis_bearing(azimuth_to_bearing(model.azimuth[rough] + 90.0))
    if not all(hasattr(model, name) for name in ("hx", "hy", "azimuth")):
        return None
    axis = _smooth_axis(
        model.hx, model.hy, getattr(model, "sigma_x", 1.0), getattr(model, "sigma_y", 1.0), getattr(model, "p", 0.5)
    )
    if axis is None:
        return None
    azimuth = model.azimuth if axis == "x" else model.azimuth + 90.0
    return axis_bearing(azimuth_to_bearing(azimuth))


def look_azimuth_from_heading(heading, side="right"):
    """The horizontal look direction, as an azimuth in [0, 360), of a radar flying on ``heading``
    (bearing, degrees CW from north) and looking to ``side`` ("right" or "left")."""
    heading = check_number("heading", heading, unit=" (degrees, clockwise from north)")
    check_choice("look", side, SIDES)
    return _wrap(-heading if side == "right" else 180.0 - heading)


def heading_from_look_azimuth(look_azimuth, side="right"):
    """The heading (bearing of the flight, in [0, 360)) of a radar looking toward ``look_azimuth``
    from its ``side``: the inverse of :func:`look_azimuth_from_heading`."""
    look_azimuth = check_number("look_azimuth", look_azimuth, unit=" (degrees)")
    check_choice("look", side, SIDES)
    return _wrap(-look_azimuth if side == "right" else 180.0 - look_azimuth)
