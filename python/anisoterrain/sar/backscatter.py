"""Backscatter models: the normalized radar cross section sigma0 of a facet from its local incidence.

Both models give sigma0 per unit (true) surface area, linear (not dB), for a local incidence
theta in radians; facets that face away from the sensor (theta >= 90 deg) return nothing, 0.

References
----------
Muhleman, D. O. (1964). Radar scattering from Venus and the Moon. The Astronomical Journal
69(1), 34-41.
Ulaby, F. T., Moore, R. K. & Fung, A. K. (1982). Microwave Remote Sensing, vol. II, ch. 12
(the cosine law).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any

import numpy as np

from .._shared.errors import AnisoterrainError
from .._shared.options import Options
from .._shared.validate import check_number, check_positive

__all__ = ["MODELS", "Surface", "cosine_law", "muhleman", "resolve_model"]


def _facing(theta, law):
    """``law(cos, sin)`` of |theta| where the facet faces the sensor (|theta| < pi/2), else 0."""
    t = np.abs(np.asarray(theta, dtype=np.float64))
    facing = t < np.pi / 2
    t = np.where(facing, t, 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(facing, law(np.cos(t), np.sin(t)), 0.0)


def muhleman(theta):
    """Muhleman's (1964) backscatter law.

    .. math:: \\sigma^0(\\theta) = \\frac{0.0118 \\cos\\theta}{(\\sin\\theta + 0.111 \\cos\\theta)^3}

    Parameters
    ----------
    theta : array_like
        Local incidence angle, radians (its absolute value is used).

    Returns
    -------
    ndarray
        sigma0, linear; 0 for |theta| >= pi/2.

    Examples
    --------
    >>> round(float(muhleman(0.0)), 4)  # 0.0118 / 0.111**3
    8.6281
    """
    return _facing(theta, lambda c, s: 0.0118 * c / (s + 0.111 * c) ** 3)


def cosine_law(theta, k=1.0, n=2.0):
    """The cosine law sigma0 = k cos^n(theta) (n = 2: Lambert's law for backscatter).

    Parameters
    ----------
    theta : array_like
        Local incidence angle, radians (its absolute value is used).
    k : float
        sigma0 at normal incidence (> 0).
    n : float
        Exponent (>= 0).

    Returns
    -------
    ndarray
        sigma0, linear; 0 for |theta| >= pi/2.

    Examples
    --------
    >>> round(float(cosine_law(np.pi / 3, k=0.5, n=2)), 6)
    0.125
    """
    k = check_positive("k", k)
    n = check_number("n", n, 0.0)
    return _facing(theta, lambda c, s: k * c**n)


#: The named models, for ``backscatter="..."``.
MODELS = {"muhleman": muhleman, "cosine": cosine_law}


def resolve_model(backscatter, params=None):
    """A callable theta -> sigma0 from a model name (with its parameters) or a callable."""
    params = dict(params or {})
    if callable(backscatter):
        if params:
            return lambda theta: backscatter(theta, **params)
        return backscatter
    if backscatter not in MODELS:
        raise AnisoterrainError(f"backscatter must be one of {sorted(MODELS)} or a callable, got {backscatter!r}")
    model = MODELS[backscatter]
    if backscatter == "muhleman" and params:
        raise AnisoterrainError(f"the muhleman model takes no parameters, got {sorted(params)}")
    if backscatter == "cosine":
        unknown = set(params) - {"k", "n"}
        if unknown:
            raise AnisoterrainError(f"the cosine model takes k and n, got {sorted(unknown)}")
        cosine_law(0.0, **params)  # check the parameters now
        return lambda theta: cosine_law(theta, **params)
    return model


@dataclasses.dataclass(frozen=True, eq=False)
class Surface(Options):
    """What the ground returns to the radar: the backscatter model and a land-cover multiplier.

    Parameters
    ----------
    backscatter : {"muhleman", "cosine"} or callable
        sigma0 (linear, per unit surface area) as a function of the local incidence in radians:
        a model of :data:`MODELS` by name, or any callable.
    backscatter_params : dict, optional
        Parameters of the named model (``{"k": ..., "n": ...}`` for "cosine"; none for
        "muhleman"), or keywords of the callable.
    strength : array (rows, cols), optional
        Linear multiplier (>= 0, dimensionless) of every node's sigma0, on the DEM's grid (land
        cover); checked against the DEM's shape when it is used.

    Examples
    --------
    >>> Surface("cosine", {"k": 0.5, "n": 2}).sigma0(0.0)
    0.5
    >>> Surface("cosine", {"n": -1})
    Traceback (most recent call last):
    ...
    anisoterrain.AnisoterrainError: n must be a finite number >= 0, got -1
    """

    backscatter: str | Callable[..., Any] = "muhleman"
    backscatter_params: dict | None = None
    strength: Any = None

    def _check_together(self):
        resolve_model(self.backscatter, self.backscatter_params)

    def sigma0(self, theta):
        """sigma0 of the model at local incidence ``theta`` (radians), linear."""
        result = resolve_model(self.backscatter, self.backscatter_params)(theta)
        return float(result) if np.ndim(result) == 0 else result

    @property
    def name(self) -> str:
        """The model's name (a callable's ``__name__``)."""
        if isinstance(self.backscatter, str):
            return self.backscatter
        return getattr(self.backscatter, "__name__", "callable")
