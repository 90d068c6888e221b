r"""The ridge direction of each model: which way its ridges and valleys run, as a compass bearing.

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

>>> from anisoterrain.models.bands import Bands
>>> round(ridge_bearing(Bands([0.3, 0.5, 0.7, 0.5], ridge_bearing=20.0)), 2)
19.98

The two-regime models: a stretched lag (:class:`~anisoterrain.models.AnisotropicScaleBreak`, stretch a > 1
along its azimuth) is rough along its azimuth, so its ridges run across it (along it for a < 1; none for
a = 1); a CFBS-break takes the CFBS rule on its short-lag exponents (the regime where slopes are decided).
"""

from __future__ import annotations

from .._shared.directions import axis_bearing, azimuth_to_bearing
from .bands import Bands, bands_azimuth_for_ridge, roughest_band
from .base import _smooth_axis, cfbs_azimuth_for_ridge
from .scale_break import AnisotropicScaleBreak, CFBSScaleBreak

__all__ = ["bands_azimuth_for_ridge", "cfbs_azimuth_for_ridge", "ridge_bearing", "roughest_band"]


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
    >>> from anisoterrain.models.bands import Bands
    >>> ridge_bearing(Bands([0.3, 0.6], azimuth=[135.0, 45.0]))
    45.0
    >>> from anisoterrain.models import AnisotropicScaleBreak
    >>> ridge_bearing(AnisotropicScaleBreak(0.8, 0.4, ratio=2.0, azimuth=0.0))  # rough along east: ridges run north
    0.0
    """
    if isinstance(model, Bands):
        rough = roughest_band(model.hurst, model.sigma)
        if rough is None:
            return None
        return axis_bearing(azimuth_to_bearing(model.azimuth[rough] + 90.0))
    if isinstance(model, AnisotropicScaleBreak):
        if model.ratio == 1.0:
            return None
        return axis_bearing(azimuth_to_bearing(model.azimuth + (90.0 if model.ratio > 1.0 else 0.0)))
    if isinstance(model, CFBSScaleBreak):
        axis = _smooth_axis(model.hx_below, model.hy_below, model.sigma_x, model.sigma_y)
    elif not all(hasattr(model, name) for name in ("hx", "hy", "azimuth")):
        return None
    else:
        axis = _smooth_axis(
            model.hx, model.hy, getattr(model, "sigma_x", 1.0), getattr(model, "sigma_y", 1.0), getattr(model, "p", 0.5)
        )
    if axis is None:
        return None
    azimuth = model.azimuth if axis == "x" else model.azimuth + 90.0
    return axis_bearing(azimuth_to_bearing(azimuth))
