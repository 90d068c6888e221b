r"""A two-regime (scale-break) fractional surface: one Hurst exponent below a break length, another above.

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
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .._shared.options import Bounds
from .base import HURST, SIGMA, Model, _power
from .spec import FitSpec, FlatParameters

__all__ = ["BREAK_LENGTH", "ScaleBreakFBS"]

#: The break length in units of L: far enough from 0 and infinity that its logarithm is a number.
BREAK_LENGTH = Bounds(1e-6, 1e6)


def _flat(shape):
    """The fit's parameters: the exponents, sigma (a scale) and the log of the break length
    (fitted in log, like every length, so a step is a ratio)."""
    bounds = {
        "hurst_below": HURST,
        "hurst_above": HURST,
        "sigma": SIGMA,
        "log_break": Bounds(math.log(BREAK_LENGTH.lo), math.log(BREAK_LENGTH.hi)),
    }

    def values(model):
        return {
            "hurst_below": model.hurst_below,
            "hurst_above": model.hurst_above,
            "sigma": model.sigma,
            "log_break": math.log(model.break_length),
        }

    def build(flat):
        return ScaleBreakFBS(flat["hurst_below"], flat["hurst_above"], flat["sigma"], math.exp(flat["log_break"]))

    return FlatParameters(bounds=bounds, scale=("sigma",), values=values, build=build)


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
        flat=_flat,
        start={"hurst_below": 0.7, "hurst_above": 0.4, "log_break": 0.0},
        note="sigma is the increment deviation at lag L of the short-lag regime; break_length is in units of L",
    )
    hurst_below: float
    hurst_above: float
    sigma: float = 1.0
    break_length: float = 1.0

    def increment_variance(self, dx, dy):
        r2 = np.square(np.asarray(dx, dtype=float)) + np.square(np.asarray(dy, dtype=float))
        b2 = self.break_length**2
        below = self.sigma**2 * _power(r2, self.hurst_below)
        above = self.sigma**2 * _power(b2, self.hurst_below) * _power(r2 / b2, self.hurst_above)
        result = np.where(r2 <= b2, below, above)
        return float(result) if np.ndim(result) == 0 else result

    def local_hurst(self, theta, lag, reference_length=None):
        lag = np.asarray(lag, dtype=float)
        if reference_length is not None:
            lag = lag / float(reference_length)
        lag = np.broadcast_to(lag, np.broadcast(np.asarray(theta, dtype=float), lag).shape)
        return np.where(lag <= self.break_length, self.hurst_below, self.hurst_above)
