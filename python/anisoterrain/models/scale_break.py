r"""Two-regime (scale-break) fractional surfaces: one Hurst exponent below a break length, another above.

Real landscapes are not self-similar over every scale: hillslopes are smooth at short lags and the
landscape rough at long ones (Mark & Aronson 1984; the scale break of
:func:`anisoterrain.analysis.hurst_by_scale`). :class:`ScaleBreakFBS` is the isotropic field whose
increment variance is a power law of exponent ``2 H_1`` below the break length ``b`` and ``2 H_2``
above it, continuous at the break:

.. math::

    v(r) = \sigma^2 r^{2H_1} \quad (r \le b), \qquad
    v(r) = \sigma^2 b^{2H_1} (r / b)^{2H_2} \quad (r > b),

with ``r = |h| / L``. On a log-log plot of ``E|f(x + h) - f(x)| = sqrt(2 v / pi)`` it is the
continuous two-segment line that :func:`anisoterrain.analysis.scale.fit_break` fits to a DEM.
Generate it with ``method="fourier"`` (:mod:`anisoterrain.generation.fourier`, a spectrum fitted to
``v``); fit it with ``fit(dem, "scale-break")``.

Real DEMs are anisotropic as well as two-regime, and two anisotropic forms follow from the one
two-segment law :math:`T(r; H_1, H_2, b)` (the bracket above without sigma):

- :class:`AnisotropicScaleBreak` (``"aniso-break"``), geometric anisotropy: the lag length is
  measured in a stretched frame, :math:`r^2 = (a\,u^2 + w^2 / a) / L^2` with :math:`u` the lag's
  component along ``azimuth`` and :math:`w` across it, so :math:`v = \sigma^2 T(r)`. Every
  direction has the same exponents; with :math:`a > 1` the increments along ``azimuth`` are the
  larger (the terrain is rough along it, its ridges run across it) and the break is reached at a
  shorter lag along it, :math:`b / \sqrt{a}`, than across it, :math:`b \sqrt{a}`.
- :class:`CFBSScaleBreak` (``"cfbs-break"``), the CFBS of the paper (eq 10-13, p = 1/2, rho = 0)
  whose two 1-D processes each break at the same length:
  :math:`v = \tfrac14 [\sigma_x^2 T(|l_x|; H_{x1}, H_{x2}, b) + \sigma_y^2 T(|l_y|; H_{y1}, H_{y2}, b)]`,
  with :math:`(l_x, l_y)` the lag in the model's axes (x along ``azimuth``); each axis keeps its
  own exponents at both scales.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .._shared.options import Bounds
from .base import ANGLE, HURST, SIGMA, Model, _cos_sin_deg, _power, canonical_axis
from .spec import FitSpec, FlatParameters

__all__ = ["AXIS_RATIO", "BREAK_LENGTH", "AnisotropicScaleBreak", "CFBSScaleBreak", "ScaleBreakFBS", "two_regime"]

#: The break length in units of L: far enough from 0 and infinity that its logarithm is a number.
BREAK_LENGTH = Bounds(1e-6, 1e6)
#: The stretch a of :class:`AnisotropicScaleBreak` (fitted in log): up to 50 times more variance per
#: squared lag along one axis than across it.
AXIS_RATIO = Bounds(0.02, 50.0)


def two_regime(r2, hurst_below, hurst_above, break_length):
    r"""The two-segment law :math:`T(r) = r^{2H_1}` for :math:`r \le b`, :math:`b^{2H_1} (r/b)^{2H_2}` above,
    of the squared lag length ``r2`` (in units of L squared): continuous at ``b``, a power law on each side.

    >>> float(two_regime(4.0, 0.8, 0.3, 4.0)), round(float(two_regime(64.0, 0.8, 0.3, 4.0)) / 4.0**1.6, 6)
    (3.0314331330207964, 1.515717)
    """
    r2 = np.asarray(r2, dtype=float)
    b2 = break_length**2
    return np.where(r2 <= b2, _power(r2, hurst_below), _power(b2, hurst_below) * _power(r2 / b2, hurst_above))


def _scalar(result):
    return float(result) if np.ndim(result) == 0 else result


def _logged(cls, scale):
    """The fit's flat parameters of a two-regime class: its ``bounds`` in order, with each length
    (``break_length``, ``ratio``) fitted as its logarithm (``log_break``, ``log_ratio``: a step is a
    ratio); ``scale`` its scale parameters. (A class's ``fit_spec`` calls this by a lambda: the class
    does not exist yet where its spec is written.)"""
    logs = {"break_length": "log_break", "ratio": "log_ratio"}
    bounds = {logs.get(n, n): Bounds(math.log(b.lo), math.log(b.hi)) if n in logs else b for n, b in cls.bounds.items()}

    def values(model):
        return {logs.get(n, n): math.log(getattr(model, n)) if n in logs else getattr(model, n) for n in cls.bounds}

    def build(flat):
        return cls(**{n: math.exp(flat[logs[n]]) if n in logs else flat[n] for n in cls.bounds})

    return FlatParameters(bounds=bounds, scale=scale, values=values, build=build)


@dataclass(frozen=True)
class ScaleBreakFBS(Model):
    r"""Isotropic two-regime fractional surface (module docstring).

    Parameters
    ----------
    hurst_below : float
        H_1, the Hurst exponent at lags shorter than the break, in (0, 1).
    hurst_above : float
        H_2, the exponent at longer lags, in (0, 1).
    sigma : float
        Increment deviation at lag L of the short-lag regime (> 0, height units).
    break_length : float
        The break b in units of L.

    Examples
    --------
    >>> m = ScaleBreakFBS(0.8, 0.3, sigma=1.0, break_length=4.0)
    >>> m.increment_variance(2.0, 0.0) == 2.0**1.6, round(m.increment_variance(8.0, 0.0) / 4.0**1.6, 6)
    (True, 1.515717)
    >>> float(m.local_hurst(0.0, 2.0)), float(m.local_hurst(0.0, 8.0))
    (0.8, 0.3)
    """

    name: ClassVar[str] = "scale-break"
    bounds: ClassVar[dict[str, Bounds]] = {
        "hurst_below": HURST,
        "hurst_above": HURST,
        "sigma": SIGMA,
        "break_length": BREAK_LENGTH,
    }
    fit_spec: ClassVar[FitSpec] = FitSpec(
        flat=lambda shape: _logged(ScaleBreakFBS, ("sigma",)),
        start={"hurst_below": 0.7, "hurst_above": 0.4, "log_break": 0.0},
        note="sigma is the increment deviation at lag L of the short-lag regime; break_length is in units of L",
    )
    hurst_below: float
    hurst_above: float
    sigma: float = 1.0
    break_length: float = 1.0

    def increment_variance(self, dx, dy):
        r2 = np.square(np.asarray(dx, dtype=float)) + np.square(np.asarray(dy, dtype=float))
        return _scalar(self.sigma**2 * two_regime(r2, self.hurst_below, self.hurst_above, self.break_length))

    def local_hurst(self, theta, lag, reference_length=None):
        lag = np.asarray(lag, dtype=float)
        if reference_length is not None:
            lag = lag / float(reference_length)
        lag = np.broadcast_to(lag, np.broadcast(np.asarray(theta, dtype=float), lag).shape)
        return np.where(lag <= self.break_length, self.hurst_below, self.hurst_above)


def _axes(dx, dy, azimuth):
    """The lag's components along ``azimuth`` and across it (counter-clockwise by 90 degrees)."""
    cos, sin = _cos_sin_deg(azimuth)
    dx, dy = np.asarray(dx, dtype=float), np.asarray(dy, dtype=float)
    return dx * cos + dy * sin, -dx * sin + dy * cos


def _canonical_aniso(model):
    """The stretch a >= 1 (a and 1/a at azimuths 90 degrees apart are the same field), azimuth in [0, 180)."""
    ratio, azimuth = model.ratio, model.azimuth
    if ratio < 1.0:
        ratio, azimuth = 1.0 / ratio, azimuth + 90.0
    return dataclasses.replace(model, ratio=ratio, azimuth=canonical_axis(azimuth))


@dataclass(frozen=True)
class AnisotropicScaleBreak(Model):
    r"""Two-regime fractional surface with geometric anisotropy (module docstring):
    :math:`v = \sigma^2 T(r)`, :math:`r^2 = a u^2 + w^2 / a`.

    Parameters
    ----------
    hurst_below, hurst_above : float
        H_1 and H_2, in (0, 1), the same in every direction.
    sigma : float
        Increment deviation at a stretched lag of L (> 0, height units).
    break_length : float
        The break b in stretched units of L.
    ratio : float
        The stretch a (in [0.02, 50]): a lag along ``azimuth`` has the stretched length of a lag ``a``
        times as long across it; 1 is isotropic (:class:`ScaleBreakFBS`).
    azimuth : float
        The stretched axis, degrees counter-clockwise from +x (the rough one when ``ratio > 1``).

    Examples
    --------
    >>> m = AnisotropicScaleBreak(0.8, 0.4, sigma=1.0, break_length=4.0, ratio=4.0, azimuth=90.0)
    >>> m.increment_variance(0.0, 1.0) == 4.0**0.8, m.increment_variance(1.0, 0.0) == 0.25**0.8
    (True, True)
    >>> float(m.local_hurst(90.0, 3.0)), float(m.local_hurst(0.0, 3.0))
    (0.4, 0.8)
    """

    name: ClassVar[str] = "aniso-break"
    bounds: ClassVar[dict[str, Bounds]] = {
        "hurst_below": HURST,
        "hurst_above": HURST,
        "sigma": SIGMA,
        "break_length": BREAK_LENGTH,
        "ratio": AXIS_RATIO,
        "azimuth": ANGLE,
    }
    fit_spec: ClassVar[FitSpec] = FitSpec(
        flat=lambda shape: _logged(AnisotropicScaleBreak, ("sigma",)),
        angles={"azimuth": 180.0},
        start={"hurst_below": 0.7, "hurst_above": 0.4, "log_break": 0.0, "log_ratio": 0.5},
        canonical=_canonical_aniso,
        note=(
            "sigma and break_length are in stretched units of L (r^2 = a u^2 + w^2 / a); ratio a >= 1, "
            "azimuth (of the rough, stretched axis) in [0, 180)"
        ),
    )
    hurst_below: float
    hurst_above: float
    sigma: float = 1.0
    break_length: float = 1.0
    ratio: float = 1.0
    azimuth: float = 0.0

    def _stretched(self, u, w):
        return self.ratio * np.square(u) + np.square(w) / self.ratio

    def increment_variance(self, dx, dy):
        r2 = self._stretched(*_axes(dx, dy, self.azimuth))
        return _scalar(self.sigma**2 * two_regime(r2, self.hurst_below, self.hurst_above, self.break_length))

    def local_hurst(self, theta, lag, reference_length=None):
        lag = np.asarray(lag, dtype=float)
        if reference_length is not None:
            lag = lag / float(reference_length)
        cos, sin = _cos_sin_deg(np.asarray(theta, dtype=float) - self.azimuth)
        r2 = np.square(lag) * self._stretched(cos, sin)
        return np.where(r2 <= self.break_length**2, self.hurst_below, self.hurst_above)


def _canonical_cfbs_break(model):
    """The rougher short-lag exponent on the x axis (the axes swapped with the azimuth turned by 90
    degrees give the same field), the azimuth in [0, 180)."""
    if model.hx_below > model.hy_below:
        model = dataclasses.replace(
            model,
            hx_below=model.hy_below,
            hx_above=model.hy_above,
            hy_below=model.hx_below,
            hy_above=model.hx_above,
            sigma_x=model.sigma_y,
            sigma_y=model.sigma_x,
            azimuth=model.azimuth + 90.0,
        )
    return dataclasses.replace(model, azimuth=canonical_axis(model.azimuth))


@dataclass(frozen=True)
class CFBSScaleBreak(Model):
    r"""A CFBS (p = 1/2, rho = 0) whose two 1-D processes break at one length (module docstring):
    :math:`v = \tfrac14 [\sigma_x^2 T(|l_x|; H_{x1}, H_{x2}, b) + \sigma_y^2 T(|l_y|; H_{y1}, H_{y2}, b)]`.

    Parameters
    ----------
    hx_below, hx_above : float
        Hurst exponents of the process along the model's x axis below and above the break, in (0, 1).
    hy_below, hy_above : float
        Those of the process along its y axis.
    sigma_x, sigma_y : float
        The processes' increment deviations at lag L of the short-lag regime (> 0).
    break_length : float
        The break b in units of L, the same on both axes.
    azimuth : float
        Direction of the model's x axis, degrees counter-clockwise from +x.

    Examples
    --------
    >>> m = CFBSScaleBreak(0.6, 0.3, 0.9, 0.5, sigma_x=2.0, sigma_y=2.0, break_length=4.0)
    >>> m.increment_variance(2.0, 0.0) == 2.0**1.2, m.increment_variance(0.0, 2.0) == 2.0**1.8
    (True, True)
    >>> float(m.local_hurst(0.0, 8.0)), float(m.local_hurst(90.0, 2.0))
    (0.3, 0.9)
    """

    name: ClassVar[str] = "cfbs-break"
    bounds: ClassVar[dict[str, Bounds]] = {
        "hx_below": HURST,
        "hx_above": HURST,
        "hy_below": HURST,
        "hy_above": HURST,
        "sigma_x": SIGMA,
        "sigma_y": SIGMA,
        "break_length": BREAK_LENGTH,
        "azimuth": ANGLE,
    }
    fit_spec: ClassVar[FitSpec] = FitSpec(
        flat=lambda shape: _logged(CFBSScaleBreak, ("sigma_x", "sigma_y")),
        angles={"azimuth": 180.0},
        start={"hx_below": 0.6, "hx_above": 0.4, "hy_below": 0.8, "hy_above": 0.5, "log_break": 0.0},
        canonical=_canonical_cfbs_break,
        note=(
            "p = 1/2 and rho = 0 held as for CFBS; sigma_x, sigma_y at lag L of the short-lag regime; "
            "break_length in units of L; hx_below <= hy_below, azimuth (of the x axis) in [0, 180)"
        ),
    )
    hx_below: float
    hx_above: float
    hy_below: float
    hy_above: float
    sigma_x: float = 1.0
    sigma_y: float = 1.0
    break_length: float = 1.0
    azimuth: float = 0.0

    def _parts(self, lx, ly):
        """The two processes' contributions to the variance, and their local exponents."""
        b = self.break_length
        lx2, ly2 = np.square(lx), np.square(ly)
        vx = 0.25 * self.sigma_x**2 * two_regime(lx2, self.hx_below, self.hx_above, b)
        vy = 0.25 * self.sigma_y**2 * two_regime(ly2, self.hy_below, self.hy_above, b)
        hx = np.where(lx2 <= b * b, self.hx_below, self.hx_above)
        hy = np.where(ly2 <= b * b, self.hy_below, self.hy_above)
        return vx, vy, hx, hy

    def increment_variance(self, dx, dy):
        vx, vy, _, _ = self._parts(*_axes(dx, dy, self.azimuth))
        return _scalar(vx + vy)

    def local_hurst(self, theta, lag, reference_length=None):
        r"""d log v / d (2 log lag): each process' exponent weighted by its share of the variance,
        :math:`H = (H_x v_x + H_y v_y) / (v_x + v_y)` (the CFBS rule of eq 15 at rho = 0)."""
        lag = np.asarray(lag, dtype=float)
        if reference_length is not None:
            lag = lag / float(reference_length)
        cos, sin = _cos_sin_deg(np.asarray(theta, dtype=float) - self.azimuth)
        vx, vy, hx, hy = self._parts(lag * np.abs(cos), lag * np.abs(sin))
        return (hx * vx + hy * vy) / (vx + vy)
