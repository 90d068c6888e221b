"""Terrain models. Each model defines its increment variance; everything else works from it.

A model is a small frozen class with one essential method, :meth:`Model.increment_variance`:
the variance of ``f(x + d) - f(x)`` for a lag vector ``d = (dx, dy)`` measured in units of a
reference length L. The midpoint-displacement generators derive every displacement from it
(docs/theory.md#displacement-variance), :meth:`Model.local_hurst` and :meth:`Model.predicted_hurst` derive the
theory from it, and the plots draw from those.

Directions: ``dx`` runs along the grid's x axis (array columns), ``dy`` along its y axis
(array rows), and an azimuth is in degrees, counter-clockwise from +x toward +y.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import Field, InitVar, asdict, dataclass
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from .._shared.directions import bearing_to_azimuth, wrap_angle
from .._shared.errors import AnisoterrainError
from .._shared.options import Bounds
from .._shared.validate import check_number

__all__ = ["CFBS", "FBM1D", "FBS", "Model", "canonical_axis", "cfbs_azimuth_for_ridge"]


HURST = Bounds(0.0, 1.0, lo_open=True, hi_open=True)
#: Deviations: wide enough for any unit of height, narrow enough that their squares and the
#: displacement tables stay finite and normal in float64 (1e-320 underflows to zeros, 1e308 overflows).
SIGMA = Bounds(1e-30, 1e30)
WEIGHT = Bounds(0.0, 1.0)
CORRELATION = Bounds(-1.0, 1.0)
ANGLE = Bounds(-360.0, 360.0)


class _Bounded:
    """Dataclass mixin: every field named in :attr:`bounds` is checked (and stored as a float)
    after ``__init__``, by :func:`anisoterrain._validate.check_number`."""

    #: Parameter name -> the interval it must lie in; declared once per class.
    bounds: ClassVar[dict[str, Bounds]] = {}

    def __post_init__(self):
        for name, b in self.bounds.items():
            value = check_number(name, getattr(self, name), b.lo, b.hi, lo_open=b.lo_open, hi_open=b.hi_open)
            object.__setattr__(self, name, value)


def _cos_sin_deg(degrees):
    """cos and sin of an angle in degrees, exact at multiples of 90 degrees."""
    degrees = np.asarray(degrees, dtype=float)
    quarter = np.mod(degrees, 360.0)
    rad = np.deg2rad(degrees)
    cos, sin = np.cos(rad), np.sin(rad)
    exact = {0.0: (1.0, 0.0), 90.0: (0.0, 1.0), 180.0: (-1.0, 0.0), 270.0: (0.0, -1.0)}
    for angle, (c, s) in exact.items():
        hit = quarter == angle
        cos = np.where(hit, c, cos)
        sin = np.where(hit, s, sin)
    return cos, sin


def canonical_axis(azimuth):
    """An axis' azimuth in [0, 180): a fitted 179.9999996 is the axis at 0 degrees, written as such (the fits'
    canonical forms of every model with an azimuth)."""
    value = float(np.mod(azimuth, 180.0)) % 180.0
    return 0.0 if 180.0 - value < 1e-6 else value


def _power(base, exponent):
    """``base ** exponent`` with the core's pure-Rust libm: the same bits on every machine
    (NumPy's and the platform's pow may differ in the last bit between CPUs), so that the
    displacement tables, and with them the terrains, are bit-reproducible everywhere."""
    from .._shared import _core

    base = np.asarray(base, dtype=float)
    result = _core.power(base, float(exponent))
    return result if base.ndim else float(result[()])


def _fit_slope(log_lag, log_value):
    """Least-squares slope of log_value against log_lag (both 1-D)."""
    x = log_lag - log_lag.mean()
    return float(np.dot(x, log_value - log_value.mean()) / np.dot(x, x))


class Model(_Bounded, ABC):
    """A terrain model: a Gaussian field with stationary increments given by their variance.

    Subclasses are frozen dataclasses that declare their parameters' intervals in
    :attr:`bounds` (checked once, after ``__init__``) and implement :meth:`increment_variance`.
    """

    name: ClassVar[str]
    if TYPE_CHECKING:
        # Every concrete model is a dataclass (asdict and replace work on any model).
        __dataclass_fields__: ClassVar[dict[str, Field[Any]]]

    @abstractmethod
    def increment_variance(self, dx, dy):
        """Var[f(x + d) - f(x)] for lag d = (dx, dy), in units of the reference length L.

        Parameters
        ----------
        dx, dy : array_like
            Lag components along the grid's x and y axes, in units of L; broadcast together.

        Returns
        -------
        ndarray
            The variance, in squared height units (m^2 when sigma is in meters).
        """

    def params(self) -> dict:
        """The constructor's parameters, as a dict that :func:`model_from_dict` inverts."""
        return {"model": self.name, **asdict(self)}

    def _direction_variance(self, theta, lag):
        cos, sin = _cos_sin_deg(theta)
        lag = np.asarray(lag, dtype=float)
        return self.increment_variance(lag * cos, lag * sin)

    def smoothest_azimuth(self, lag, reference_length=None, step=0.05):
        r"""The azimuth along which the increments at lag ``lag`` are smallest: the direction the
        ridges and valleys run at that scale.

        .. math:: \hat\theta(\ell) = \arg\min_{\theta \in [0, 180)} v(\ell\cos\theta, \ell\sin\theta)

        searched every ``step`` degrees on :meth:`increment_variance`. Unlike a rule on the
        parameters (the axis of the larger H), it weighs every component by its contribution at
        that lag, so a component too weak to show at the grid's scale does not decide it.

        Parameters
        ----------
        lag : float
            Lag length, in units of ``reference_length`` (in units of L when None).
        reference_length : float, optional
            The model's reference length L in the unit of ``lag``.
        step : float
            Degrees between the azimuths searched.

        Returns
        -------
        float
            Degrees in [0, 180), counter-clockwise from +x; NaN for an isotropic model (no
            azimuth smaller than the others by more than a rounding).
        """
        lag = float(lag) / (1.0 if reference_length is None else float(reference_length))
        theta = np.arange(0.0, 180.0, step)
        variance = np.asarray(self._direction_variance(theta, lag), dtype=float)
        if not np.all(np.isfinite(variance)) or variance.max() - variance.min() <= 1e-9 * variance.max():
            return math.nan
        return float(theta[int(np.argmin(variance))])

    def local_hurst(self, theta, lag, reference_length=None):
        r"""Local Hurst exponent along azimuth ``theta`` at lag ``lag``.

        .. math:: H(\theta, \ell) = \frac{1}{2}\,\frac{d \ln v(\ell \cos\theta, \ell \sin\theta)}{d \ln \ell}

        the slope of log sigma against log lag (eq 15 of Xia et al. 2009, corrected in
        docs/theory.md#local-hurst-exponent). This generic version differentiates :meth:`increment_variance`
        numerically (central difference in log lag, error about 1e-9); models with a closed
        form override it.

        Parameters
        ----------
        theta : array_like
            Azimuth in degrees, counter-clockwise from the grid's x axis.
        lag : array_like
            Lag length, in units of ``reference_length`` (in units of L when None).
        reference_length : float, optional
            The model's reference length L in the unit of ``lag``.
        """
        lag = np.asarray(lag, dtype=float)
        if reference_length is not None:
            lag = lag / float(reference_length)
        step = 1e-4
        up = self._direction_variance(theta, lag * math.exp(step))
        down = self._direction_variance(theta, lag * math.exp(-step))
        return 0.5 * (np.log(up) - np.log(down)) / (2 * step)

    def predicted_hurst(self, azimuth, lags, reference_length=None):
        """The slope the eq 6-9 estimator would fit if the terrain followed this model exactly.

        For Gaussian increments E|f(x + d) - f(x)| = sqrt(2 v(d) / pi), so the estimator's
        log-log line of E|df| against |d| has the slope of ``0.5 log v(d)`` against
        ``log |d|``; this returns that least-squares slope over the given lags.

        Parameters
        ----------
        azimuth : array_like
            Azimuths in degrees, shape (K,).
        lags : array_like or sequence of arrays
            Either one 1-D array of lag lengths used at every azimuth, or, as the estimator's
            ``lag_vectors``, a sequence of K arrays of shape (n_k, 2) holding lag vectors
            (dx, dy): then each vector's own direction and length are used (``azimuth`` only
            fixes K).
        reference_length : float, optional
            L in the unit of ``lags`` (pixels for lag vectors, typically). Lags are taken as
            already in units of L when None.

        Returns
        -------
        ndarray, shape (K,)
        """
        azimuth = np.atleast_1d(np.asarray(azimuth, dtype=float))
        scale = 1.0 if reference_length is None else float(reference_length)
        vectors = _as_vector_lags(lags, len(azimuth))
        out = np.empty(len(azimuth))
        for k, theta in enumerate(azimuth):
            if vectors is None:
                length = np.asarray(lags, dtype=float) / scale
                cos, sin = _cos_sin_deg(theta)
                dx, dy = length * cos, length * sin
            else:
                vec = np.asarray(vectors[k], dtype=float) / scale
                dx, dy = vec[:, 0], vec[:, 1]
                length = np.hypot(dx, dy)
            out[k] = _fit_slope(np.log(length), 0.5 * np.log(self.increment_variance(dx, dy)))
        return out


def _as_vector_lags(lags, count):
    """Return the per-azimuth vector lags, or None when ``lags`` is one array of lengths."""
    if isinstance(lags, np.ndarray) and lags.dtype != object:
        if lags.ndim == 1:
            return None
        if lags.ndim == 3 and lags.shape[0] == count and lags.shape[2] == 2:
            return list(lags)
        raise AnisoterrainError(f"lags must be 1-D lengths or K arrays of (n, 2) vectors, got shape {lags.shape}")
    items = list(lags)
    if items and np.ndim(items[0]) == 0:
        return None
    if len(items) != count:
        raise AnisoterrainError(f"got {len(items)} arrays of lag vectors for {count} azimuths")
    for item in items:
        if np.ndim(item) != 2 or np.shape(item)[1] != 2:
            raise AnisoterrainError(f"each array of lag vectors must have shape (n, 2), got {np.shape(item)}")
    return items


@dataclass(frozen=True)
class FBM1D(_Bounded):
    """One-dimensional fractional Brownian motion: Var[B(t + h) - B(t)] = sigma^2 |h|^(2H).

    ``h`` is in units of the reference length L. The building block of :class:`CFBS`.
    """

    bounds: ClassVar[dict[str, Bounds]] = {"hurst": HURST, "sigma": SIGMA}
    hurst: float
    sigma: float = 1.0

    def increment_variance(self, h):
        return self.sigma**2 * _power(np.abs(np.asarray(h, dtype=float)), 2 * self.hurst)


@dataclass(frozen=True)
class FBS(Model):
    r"""Isotropic fractional Brownian surface (Xia et al. 2009, section 2).

    .. math:: \operatorname{Var}[f(x + h) - f(x)] = \sigma^2 (|h| / L)^{2H}

    Parameters
    ----------
    hurst : float
        Hurst exponent H, 0 < H < 1; the fractal dimension is D = 3 - H.
    sigma : float
        Standard deviation of the increment at lag L, in height units (meters).

    Examples
    --------
    >>> FBS(0.5).increment_variance(0.25, 0.0)
    0.25
    """

    name: ClassVar[str] = "FBS"
    bounds: ClassVar[dict[str, Bounds]] = {"hurst": HURST, "sigma": SIGMA}
    hurst: float
    sigma: float = 1.0

    def increment_variance(self, dx, dy):
        r2 = np.square(np.asarray(dx, dtype=float)) + np.square(np.asarray(dy, dtype=float))
        result = self.sigma**2 * _power(r2, self.hurst)
        return float(result) if np.ndim(result) == 0 else result

    def local_hurst(self, theta, lag, reference_length=None):
        shape = np.broadcast(np.asarray(theta, dtype=float), np.asarray(lag, dtype=float)).shape
        return np.full(shape, self.hurst) if shape else self.hurst


@dataclass(frozen=True)
class CFBS(Model):
    r"""Combined fractal Brownian surface (Xia et al. 2009, eq 10-13).

    .. math::

        f(l) = p\, f_x(l_x) + (1 - p)\, f_y(l_y)

        \sigma^2(\Delta l) = p^2 \sigma_x^2 |\Delta l_x|^{2H_x}
            + (1-p)^2 \sigma_y^2 |\Delta l_y|^{2H_y}
            + 2 p (1-p) \rho\, \sigma_x \sigma_y |\Delta l_x|^{H_x} |\Delta l_y|^{H_y}

    with ``(l_x, l_y)`` the model's own axes: the grid's axes turned counter-clockwise by
    ``azimuth``, i.e. ``l_x = x cos a + y sin a``, ``l_y = -x sin a + y cos a``. The
    anisotropy is defined in the model's frame; ``azimuth`` then rotates the whole field, so
    the x axis of the model (the one with ``hx``, ``sigma_x``) points along ``azimuth`` on
    the grid.

    :meth:`increment_variance` is eq 13 as the paper writes it. For ``rho != 0`` that is
    not the variogram of any random field (docs/theory.md#rho-and-the-cross-term: the mixed second difference would
    have negative variance); the generators realise ``rho`` instead as the correlation of
    the Gaussian draws of the two 1-D processes at the same node and level, and the cross
    term of eq 13 is then not realised. For ``rho = 0`` the model is exact.

    Parameters
    ----------
    hx, hy : float
        Hurst exponents of the processes along the model's x and y axes, in (0, 1).
    sigma_x, sigma_y : float
        Their increment deviations at lag L, > 0.
    p : float
        Weight of the x process, in [0, 1].
    rho : float
        Correlation of the two processes' Gaussian draws, in [-1, 1] (the generators' reading of
        eq 11's rho; not the correlation of their increments: docs/theory.md#rho-and-the-cross-term).
    azimuth : float
        Direction of the model's x axis, degrees counter-clockwise from the grid's x axis.
    ridge_bearing : float, optional
        Instead of ``azimuth``: the compass bearing (degrees clockwise from north, for a
        north-up grid) of the direction along which the terrain is smooth, i.e. along which
        ridges and valleys run (the axis with the larger Hurst exponent,
        :func:`anisoterrain.directions.ridge_bearing`). It sets ``azimuth``
        (:func:`anisoterrain.directions.cfbs_azimuth_for_ridge`) and is not stored itself.

    Examples
    --------
    Ridges trending north-east (bearing 45) with a rough x axis: that axis points north-west.

    >>> CFBS(0.3, 0.6, ridge_bearing=45.0).azimuth
    135.0
    """

    name: ClassVar[str] = "CFBS"
    bounds: ClassVar[dict[str, Bounds]] = {
        "hx": HURST,
        "hy": HURST,
        "sigma_x": SIGMA,
        "sigma_y": SIGMA,
        "p": WEIGHT,
        "rho": CORRELATION,
        "azimuth": ANGLE,
    }
    hx: float
    hy: float
    sigma_x: float = 1.0
    sigma_y: float = 1.0
    p: float = 0.5
    rho: float = 0.0
    azimuth: float = 0.0
    ridge_bearing: InitVar[float | None] = None

    def __post_init__(self, ridge_bearing):
        super().__post_init__()
        if ridge_bearing is not None:
            if self.azimuth != 0.0:
                raise AnisoterrainError(f"give azimuth or ridge_bearing, not both, got azimuth {self.azimuth!r}")
            azimuth = cfbs_azimuth_for_ridge(ridge_bearing, self.hx, self.hy, self.sigma_x, self.sigma_y, self.p)
            object.__setattr__(self, "azimuth", azimuth)

    @property
    def bx(self) -> FBM1D:
        """The process along the model's x axis."""
        return FBM1D(self.hx, self.sigma_x)

    @property
    def by(self) -> FBM1D:
        """The process along the model's y axis."""
        return FBM1D(self.hy, self.sigma_y)

    def model_axes(self, dx, dy):
        """Lag components (l_x, l_y) in the model's frame for grid components (dx, dy).

        A component below 1e-12 of the lag's length is rounding noise of the rotation (a lag
        along the model's own axis at an azimuth whose cosine is inexact) and is set to zero:
        a rough exponent would otherwise amplify it (|1e-17|^0.5 is not negligible in a log).
        """
        cos, sin = _cos_sin_deg(self.azimuth)
        dx = np.asarray(dx, dtype=float)
        dy = np.asarray(dy, dtype=float)
        lx, ly = dx * cos + dy * sin, -dx * sin + dy * cos
        noise = 1e-12 * np.hypot(dx, dy)
        return np.where(np.abs(lx) < noise, 0.0, lx), np.where(np.abs(ly) < noise, 0.0, ly)

    def increment_variance(self, dx, dy):
        lx, ly = self.model_axes(dx, dy)
        p, q = self.p, 1.0 - self.p
        vx = self.bx.increment_variance(lx)
        vy = self.by.increment_variance(ly)
        result = p * p * vx + q * q * vy + 2 * p * q * self.rho * np.sqrt(vx * vy)
        return float(result) if np.ndim(result) == 0 else result

    def local_hurst(self, theta, lag, reference_length=None):
        r"""The corrected eq 15 (docs/theory.md#local-hurst-exponent), in closed form.

        With t = theta - azimuth, A = p^2 sx^2 |cos t|^(2Hx), B = (1-p)^2 sy^2 |sin t|^(2Hy),
        C = 2 p (1-p) rho sx sy |cos t|^Hx |sin t|^Hy:

        .. math::

            H(t, \ell) = \frac{2H_x A \ell^{2H_x} + 2H_y B \ell^{2H_y} + (H_x+H_y) C \ell^{H_x+H_y}}
                              {2 (A \ell^{2H_x} + B \ell^{2H_y} + C \ell^{H_x+H_y})}

        Corollaries (section 3): t = 0 gives Hx, t = 90 deg gives Hy, Hx = Hy gives that H.
        """
        lag = np.asarray(lag, dtype=float)
        if reference_length is not None:
            lag = lag / float(reference_length)
        cos, sin = _cos_sin_deg(np.asarray(theta, dtype=float) - self.azimuth)
        c, s = np.abs(cos), np.abs(sin)
        p, q = self.p, 1.0 - self.p
        hx, hy = self.hx, self.hy
        a = p * p * self.sigma_x**2 * c ** (2 * hx) * lag ** (2 * hx)
        b = q * q * self.sigma_y**2 * s ** (2 * hy) * lag ** (2 * hy)
        cross = 2 * p * q * self.rho * self.sigma_x * self.sigma_y * c**hx * s**hy * lag ** (hx + hy)
        return (2 * hx * a + 2 * hy * b + (hx + hy) * cross) / (2 * (a + b + cross))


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
        raise AnisoterrainError(
            f"ridge_bearing needs an anisotropic model (hx != hy, or p sigma_x != (1 - p) sigma_y), got hx = hy = {hx}"
        )
    azimuth = bearing_to_azimuth(ridge, "ridge_bearing")
    return wrap_angle(azimuth if axis == "x" else azimuth - 90.0, 180.0)
