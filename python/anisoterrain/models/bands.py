r"""Band models: sums of one-dimensional fBm along many directions, and anisotropic fractional
Brownian fields (AFBF) realised by them.

A **K-band field** (:class:`Bands`) is

.. math:: f(x) = \sum_{k=1}^{K} X_k(\langle x, u_k \rangle), \qquad u_k = (\cos\varphi_k, \sin\varphi_k)

with independent one-dimensional fBm :math:`X_k`, :math:`\operatorname{Var}[X_k(s + r) - X_k(s)]
= \sigma_k^2 |r / L|^{2H_k}`. Its increment variance is the finite sum

.. math:: v(d) = \sum_k \sigma_k^2\, |\langle d, u_k \rangle|^{2H_k}

(``d`` in units of the reference length L). A CFBS with rho = 0 is the case K = 2 with azimuths
``a`` and ``a + 90``, sigmas ``p sigma_x`` and ``(1 - p) sigma_y``.

An **AFBF** (:class:`AFBF`, Bonami & Estrade 2003) has Hurst function beta(theta) and
topothesy tau(theta), both pi-periodic, and increment variance

.. math:: v(d) = \tfrac12 \int_{-\pi}^{\pi} \tau(\theta)\, |\langle d, u(\theta)\rangle|^{2\beta(\theta)}\, d\theta
          = \int_{-\pi/2}^{\pi/2} \tau(\theta)\, |\langle d, u(\theta)\rangle|^{2\beta(\theta)}\, d\theta

(the variogram form of Bierme, Moisan & Richard 2015 without their constant gamma(beta)). It is
computed exactly for piecewise-constant beta and tau, since
:math:`\int_0^y |\cos s|^{a} ds = \tfrac12 B(\tfrac12, \tfrac{a+1}{2})\, I_{\sin^2 y}(\tfrac12, \tfrac{a+1}{2})`
(the regularised incomplete beta function), and by product integration otherwise (that same
closed form on 2048 cells with beta and tau taken at each cell's centre; error O(cell^2)).
Its generators use the K-band approximation :meth:`AFBF.band_approximation`: K lattice
directions (tan phi = q/p with small integers p, q, as Bierme, Moisan & Richard choose them),
band k carrying :math:`\beta(\varphi_k)` and the weight :math:`\sigma_k^2 = \int_{C_k} \tau`, the
integral of tau over the arc of directions nearer to phi_k than to its neighbours.

beta and tau are given as named shapes, never as expressions to evaluate (:data:`SHAPES`):
a number (constant), ``{"shape": "step", "inside", "outside", "center", "width"}``,
``{"shape": "cosine", "mean", "amplitude", "center"}`` (mean + amplitude cos 2(theta - center))
or ``{"shape": "table", "azimuth": [...], "value": [...], "kind": "constant" | "linear"}``
(periodic over 180 degrees). Angles are in degrees, counter-clockwise from +x.

Theory: ``docs/theory.md#beyond-the-cfbs``.

References
----------
Bonami A., Estrade A. (2003). Anisotropic analysis of some Gaussian models. J. Fourier Anal.
Appl. 9(3), 215-236.
Bierme H., Moisan L., Richard F. (2015). A turning-band method for the simulation of
anisotropic fractional Brownian fields. J. Comput. Graph. Stat. 24(3), 885-904.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Collection
from dataclasses import InitVar, dataclass
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from .._shared import validate as v
from .._shared.directions import bearing_to_azimuth, fold_axis
from .._shared.errors import AnisoterrainError
from .base import ANGLE, HURST, SIGMA, Bounds, Model, _cos_sin_deg, _power
from .spec import FitSpec, FlatParameters

__all__ = [
    "AFBF",
    "FIT_CELLS",
    "MAX_BANDS",
    "MAX_COMPONENT",
    "SHAPES",
    "Bands",
    "afbf_directions",
    "cos_power_integral",
    "default_azimuths",
    "lattice_azimuth",
    "lattice_direction",
    "nearest_lattice_direction",
    "shape_values",
]

#: Largest number of bands of a model.
MAX_BANDS = 2000
#: Largest |p| or |q| of a band's lattice direction (p, q).
MAX_COMPONENT = 64
#: Named shapes of beta(theta) and tau(theta), with their parameters.
SHAPES = {
    "constant": ("value",),
    "step": ("inside", "outside", "center", "width"),
    "cosine": ("mean", "amplitude", "center"),
    "table": ("azimuth", "value", "kind"),
}
#: Cells of the product integration of a smooth beta or tau.
QUADRATURE_CELLS = 2048
#: Cells of the product integration while ``fit(dem, "afbf")`` searches (:data:`AFBF.fit_spec`'s
#: surrogate): relative error of the variance below 1e-3 (:meth:`AFBF.quadrature_error`).
FIT_CELLS = 96


def lattice_azimuth(p: int, q: int) -> float:
    """Azimuth in degrees of the integer direction (p, q), in (-90, 90]."""
    angle = math.degrees(math.atan2(q, p))
    if angle <= -90.0:
        angle += 180.0
    elif angle > 90.0:
        angle -= 180.0
    return angle


def _wrap180(degrees):
    """Angles folded into [-90, 90)."""
    return np.mod(np.asarray(degrees, dtype=float) + 90.0, 180.0) - 90.0


def lattice_direction(azimuth, max_component: int = MAX_COMPONENT, tolerance: float = 1e-9):
    """The primitive integer direction (p, q), p > 0 or (0, 1), along ``azimuth`` degrees.

    A band along (p, q) projects every pixel onto the integer t = p col + q row. Raises
    ValueError when no direction with |p|, |q| <= ``max_component`` lies within ``tolerance``
    degrees of the azimuth, naming the nearest one (:func:`nearest_lattice_direction`).

    >>> lattice_direction(lattice_azimuth(2, 1))
    (2, 1)
    >>> lattice_direction(-45.0)
    (1, -1)
    """
    azimuth = float(_wrap180(v.check_number("azimuth", azimuth, ANGLE.lo, ANGLE.hi)))
    best, error = _nearest_lattice_direction(azimuth, int(max_component))
    if error <= float(tolerance):
        return best
    raise AnisoterrainError(
        f"azimuth must be a lattice direction atan2(q, p) with |p|, |q| <= {max_component} for the generators, "
        f"got {azimuth!r} (nearest: {best} at {lattice_azimuth(*best):.6f} degrees)"
    )


def nearest_lattice_direction(azimuth, max_component: int = MAX_COMPONENT):
    """The primitive integer direction (p, q), p > 0 or (0, 1), with |p|, |q| <= ``max_component``
    nearest in angle to ``azimuth`` degrees.

    Snapping error: in the octant |azimuth| <= 45 the candidate slopes q / p are +-the Farey
    fractions of order m = ``max_component``, whose neighbours a/b < c/d are 1 / (b d) apart with
    b + d > m. So b d >= m, with equality only for the two gaps next to the integers (0/1 to 1/m
    and (m - 1)/m to 1/1); every other gap is at most 1 / (2 (m - 1)). atan shrinks slope gaps (by
    1 / (1 + t^2) near slope t), so the widest angular gap is atan(1 / m), next to the axis, and
    the nearest direction is at most atan(1 / m) / 2 away: 0.4476 degrees for m = 64, reached
    halfway between an axis and its first lattice neighbour (the other octants are mirror images).

    >>> nearest_lattice_direction(20.0)  # tan 20 = 0.36397, 4 / 11 = 0.36364: 19.98 degrees
    (11, 4)
    >>> nearest_lattice_direction(90.3)
    (0, 1)
    """
    azimuth = float(_wrap180(v.check_number("azimuth", azimuth, ANGLE.lo, ANGLE.hi)))
    return _nearest_lattice_direction(azimuth, int(max_component))[0]


@functools.lru_cache(maxsize=8192)
def _nearest_lattice_direction(azimuth: float, max_component: int):
    """((p, q), angular distance in degrees) of the nearest lattice direction to a wrapped
    azimuth, every candidate length at once: for each longer component 1..m, the nearest
    shorter one."""
    rad = math.radians(azimuth)
    steep = abs(azimuth) > 45.0
    ratio = math.cos(rad) / math.sin(rad) if steep else math.tan(rad)
    big = np.arange(1, max_component + 1)
    small = np.round(big * ratio).astype(np.int64)
    keep = (np.abs(small) <= big) & (np.gcd(small, big) == 1)
    big, small = big[keep], small[keep]
    p, q = (small, big) if steep else (big, small)
    flip = ~((p > 0) | ((p == 0) & (q > 0)))
    p, q = np.where(flip, -p, p), np.where(flip, -q, q)
    angle = _wrap180(np.degrees(np.arctan2(q, p)))
    diff = np.abs(_wrap180(angle - azimuth))
    i = int(np.argmin(diff))
    return (int(p[i]), int(q[i])), float(diff[i])


def afbf_directions(count: int):
    """``count`` primitive lattice directions (p, q), spread evenly over 180 degrees.

    The candidates are all primitive (p, q) with max(|p|, |q|) <= m, m the smallest giving at
    least twice ``count``; for each target azimuth j 180 / count the nearest unused candidate
    is taken. Returns them sorted by azimuth in (-90, 90].
    """
    count = v.check_int("bands", count, minimum=1, maximum=MAX_BANDS)
    m = 1
    while True:
        cands = sorted(
            {
                (p, q) if (p > 0 or (p == 0 and q > 0)) else (-p, -q)
                for p in range(-m, m + 1)
                for q in range(-m, m + 1)
                if (p, q) != (0, 0) and math.gcd(p, q) == 1
            }
        )
        if len(cands) >= 2 * count or m >= MAX_COMPONENT:
            break
        m += 1
    angles = np.array([lattice_azimuth(p, q) for p, q in cands])
    free = np.ones(len(cands), dtype=bool)
    chosen = []
    for j in range(count):
        target = float(_wrap180(180.0 * j / count))
        diff = np.abs(_wrap180(angles - target))
        diff[~free] = np.inf
        i = int(np.argmin(diff))
        free[i] = False
        chosen.append(cands[i])
    return sorted(chosen, key=lambda d: lattice_azimuth(*d))


# --- shapes ------------------------------------------------------------------------------


def _normalise_shape(name: str, spec, lo: float, hi: float, lo_open: bool, hi_open: bool):
    """A shape spec as a canonical dict, every value checked to lie in the range."""

    def value(key, x):
        return v.check_number(f"{name} {key}", x, lo, hi, lo_open=lo_open, hi_open=hi_open)

    if not isinstance(spec, dict):
        return {"shape": "constant", "value": value("value", spec)}
    spec = dict(spec)
    kind = v.check_choice(f"{name} shape", spec.pop("shape", None), tuple(SHAPES))
    unknown = set(spec) - set(SHAPES[kind])
    if unknown:
        raise AnisoterrainError(f"{name} parameters must be among {list(SHAPES[kind])}, got {sorted(unknown)}")
    if kind == "constant":
        return {"shape": kind, "value": value("value", spec.get("value"))}
    if kind == "step":
        width = v.check_number(f"{name} width", spec.get("width"), 0.0, 180.0, lo_open=True, hi_open=True)
        return {
            "shape": kind,
            "inside": value("inside", spec.get("inside")),
            "outside": value("outside", spec.get("outside")),
            "center": float(_wrap180(v.check_number(f"{name} center", spec.get("center", 0.0)))),
            "width": width,
        }
    if kind == "cosine":
        mean = v.check_number(f"{name} mean", spec.get("mean"))
        amplitude = v.check_number(f"{name} amplitude", spec.get("amplitude"))
        value("mean - |amplitude|", mean - abs(amplitude))
        value("mean + |amplitude|", mean + abs(amplitude))
        center = float(_wrap180(v.check_number(f"{name} center", spec.get("center", 0.0))))
        return {"shape": kind, "mean": mean, "amplitude": amplitude, "center": center}
    az = spec.get("azimuth")
    vals = spec.get("value")
    if isinstance(az, (str, bytes)) or not hasattr(az, "__len__") or len(az) < 1:
        raise AnisoterrainError(f"{name} azimuth must be a list of at least 1 angle, got {az!r}")
    if isinstance(vals, (str, bytes)) or not hasattr(vals, "__len__") or len(vals) != len(az):
        raise AnisoterrainError(f"{name} value must be a list as long as {name} azimuth ({len(az)}), got {vals!r}")
    angles = [float(_wrap180(v.check_number(f"{name} azimuth", a))) for a in az]
    if len(set(angles)) != len(angles):
        raise AnisoterrainError(f"{name} azimuth must be distinct angles modulo 180 degrees, got {list(az)!r}")
    order = np.argsort(angles)
    return {
        "shape": kind,
        "azimuth": tuple(angles[i] for i in order),
        "value": tuple(value("value", vals[i]) for i in order),
        "kind": v.check_choice(f"{name} kind", spec.get("kind", "constant"), ("constant", "linear")),
    }


def shape_values(spec: dict, theta) -> np.ndarray:
    """A normalised shape's values at azimuths ``theta`` (degrees)."""
    theta = _wrap180(theta)
    kind = spec["shape"]
    if kind == "constant":
        return np.full(theta.shape, spec["value"])
    if kind == "step":
        inside = np.abs(_wrap180(theta - spec["center"])) <= spec["width"] / 2.0
        return np.where(inside, spec["inside"], spec["outside"])
    if kind == "cosine":
        return spec["mean"] + spec["amplitude"] * np.cos(np.deg2rad(2.0 * (theta - spec["center"])))
    az = np.asarray(spec["azimuth"])
    vals = np.asarray(spec["value"])
    if spec["kind"] == "constant":
        # value[i] on [az[i], az[i + 1]), periodically: before az[0] is the last piece.
        index = np.searchsorted(az, theta, side="right") - 1
        return vals[index % len(vals)]
    ext_az = np.concatenate([az - 180.0, az, az + 180.0])
    return np.interp(theta, ext_az, np.tile(vals, 3))


def _breakpoints(spec: dict):
    """Azimuths in [-90, 90) where a piecewise-constant shape jumps; None for a smooth one."""
    kind = spec["shape"]
    if kind == "constant":
        return []
    if kind == "step":
        return sorted(float(_wrap180(spec["center"] + s * spec["width"] / 2.0)) for s in (-1.0, 1.0))
    if kind == "table" and spec["kind"] == "constant":
        return list(spec["azimuth"])
    return None


def cos_power_integral(alpha, x) -> np.ndarray:
    r"""F(x) = \int_0^x |cos s|^alpha ds (radians), for any real x, alpha > -1.

    On [0, pi/2], :math:`F = \tfrac12 B(\tfrac12, \tfrac{\alpha+1}{2}) I_{\sin^2 x}(\tfrac12, \tfrac{\alpha+1}{2})`;
    F grows by the full period :math:`B(\tfrac12, \tfrac{\alpha+1}{2})` every pi and is odd.
    """
    from scipy.special import beta, betainc

    alpha = np.asarray(alpha, dtype=float)
    x = np.asarray(x, dtype=float)
    b = 0.5 * (alpha + 1.0)
    period = beta(0.5, b)
    turns = np.floor((x + 0.5 * math.pi) / math.pi)
    r = x - turns * math.pi
    half = 0.5 * period * betainc(0.5, b, np.sin(r) ** 2)
    return turns * period + np.sign(r) * half


# --- models ------------------------------------------------------------------------------


#: Band directions of ``fit(dem, "bands")`` when no Bands instance gives them (degrees).
FIT_AZIMUTHS = (0.0, 45.0, 90.0, 135.0)


def _bands_flat(shape):
    """The flat parameters ``hurst[k]``, ``sigma[k]`` of Bands along ``shape``'s directions
    (:data:`FIT_AZIMUTHS` when None); the azimuths are held."""
    if shape is None:
        shape = Bands(hurst=[0.5] * len(FIT_AZIMUTHS), azimuth=list(FIT_AZIMUTHS))
    count, azimuth = len(shape), list(shape.azimuth)
    hurst = [f"hurst[{k}]" for k in range(count)]
    sigma = [f"sigma[{k}]" for k in range(count)]

    def values(model):
        return {**dict(zip(hurst, model.hurst)), **dict(zip(sigma, model.sigma))}

    def build(flat):
        return Bands(hurst=[flat[n] for n in hurst], sigma=[flat[n] for n in sigma], azimuth=azimuth)

    bounds = {**{n: HURST for n in hurst}, **{n: SIGMA for n in sigma}}
    return FlatParameters(bounds=bounds, scale=tuple(sigma), values=values, build=build)


#: Closest approach of beta to 0 or 1 in ``fit(dem, "afbf")``.
_JOINT_MARGIN = 1e-4
#: The flat parameters of ``fit(dem, "afbf")`` (:func:`_afbf_flat`).
AFBF_FIT_NAMES = ("hurst.mean", "hurst.amplitude", "hurst.center", "topothesy")


def _afbf_flat(shape):
    """The flat parameters of an AFBF with a cosine Hurst function and a constant topothesy:
    ``hurst.mean``, ``hurst.amplitude`` (signed while fitting), ``hurst.center`` (degrees, read
    in [0, 180)) and ``topothesy``; ``bands`` is held (64, or ``shape``'s)."""
    bands = 64 if shape is None else shape.bands
    if shape is not None and (shape.hurst["shape"] != "cosine" or shape.topothesy["shape"] != "constant"):
        raise AnisoterrainError(
            "model must be an AFBF with a cosine hurst and a constant topothesy to be fitted, "
            f"got hurst {shape.hurst['shape']} and topothesy {shape.topothesy['shape']}"
        )
    mean, amplitude, center, tau = AFBF_FIT_NAMES

    def values(model):
        h = model.hurst
        return {mean: h["mean"], amplitude: h["amplitude"], center: h["center"] % 180.0, tau: model.topothesy["value"]}

    def build(flat):
        # The joint condition 0 < mean -+ |amplitude| < 1 by clipping the amplitude onto it: a
        # continuous map, so the optimiser meets no wall of rejected steps.
        room = min(flat[mean], 1.0 - flat[mean]) - _JOINT_MARGIN
        if room <= 0:
            raise AnisoterrainError(f"hurst mean must be in ({_JOINT_MARGIN}, {1 - _JOINT_MARGIN}), got {flat[mean]!r}")
        a = float(np.clip(flat[amplitude], -room, room))
        hurst = {"shape": "cosine", "mean": flat[mean], "amplitude": a, "center": flat[center]}
        return AFBF(hurst=hurst, topothesy=flat[tau], bands=bands)

    return FlatParameters(bounds=dict(AFBF.fit_bounds), scale=(), values=values, build=build, variance_scale=(tau,))


def _canonical_afbf(model):
    """The fitted AFBF with amplitude >= 0 and the center in [0, 180): (mean, -a, c) and
    (mean, a, c + 90) are the same Hurst function."""
    h = dict(model.hurst)
    if h["amplitude"] < 0:
        h["amplitude"], h["center"] = -h["amplitude"], h["center"] + 90.0
    return AFBF(hurst=h, topothesy=model.topothesy["value"], bands=model.bands)


def _coarse_afbf(model):
    """The AFBF on :data:`FIT_CELLS` product-integration cells, the fit's surrogate."""
    import dataclasses

    return dataclasses.replace(model, quadrature=FIT_CELLS)


def default_azimuths(count: int) -> list[float]:
    """The directions of ``count`` bands when none are given: k 180 / count degrees, k = 0 .. count - 1,
    each snapped to its nearest lattice direction (:func:`nearest_lattice_direction`, at most
    atan(1/64) / 2 degrees away), since the generators need lattice directions.

    >>> [round(a, 3) for a in default_azimuths(3)]
    [0.0, 60.018, -60.018]
    """
    return [lattice_azimuth(*nearest_lattice_direction(180.0 * k / count)) for k in range(count)]


def _as_list(name, value):
    if isinstance(value, (str, bytes, dict)) or not hasattr(value, "__len__"):
        raise AnisoterrainError(f"{name} must be a list of numbers, got {value!r}")
    return list(value)


@dataclass(frozen=True)
class Bands(Model):
    r"""A K-band field: K independent 1D fBm along K directions.

    .. math:: v(d) = \sum_k \sigma_k^2 |\langle d, u(\varphi_k)\rangle|^{2 H_k}

    with ``d`` in units of the reference length L.

    Parameters
    ----------
    hurst : sequence of float
        Hurst exponent H_k of each band, in (0, 1); K = len(hurst), 1 <= K <= :data:`MAX_BANDS`.
    sigma : sequence of float, optional
        Increment deviation of each band's process at lag L (> 0); all 1 by default.
    azimuth : sequence of float, optional
        Direction phi_k of each band, degrees counter-clockwise from +x; K equally spaced
        directions k 180 / K by default (:func:`default_azimuths`). The generators need lattice
        directions (:func:`lattice_direction`); any direction is fine for the model itself.
    ridge_bearing : float, optional
        Instead of ``azimuth``: the compass bearing (degrees clockwise from north, for a
        north-up grid) along which ridges and valleys run, i.e. of the axis perpendicular to
        the roughest band (smallest H, then largest sigma:
        :func:`anisoterrain.directions.ridge_bearing`). The default directions are turned
        together so that the roughest band points across that bearing, and each is snapped to
        its nearest lattice direction (:func:`anisoterrain.directions.bands_azimuth_for_ridge`;
        at most atan(1/64) / 2 = 0.448 degrees off, :func:`nearest_lattice_direction`). Not
        stored: the model keeps the snapped ``azimuth``, and ``ridge_bearing(model)`` gives the
        realised bearing. To turn a pattern of directions of your own, give
        ``azimuth=bands_azimuth_for_ridge(bearing, hurst, sigma, pattern)``.

    Raises
    ------
    ValueError
        For lists of different lengths, a value out of range, K out of [1, MAX_BANDS], both
        ``azimuth`` and ``ridge_bearing``, or a ``ridge_bearing`` for bands without one roughest
        band.

    Examples
    --------
    >>> Bands([0.5, 0.5], azimuth=[0, 90]).increment_variance(0.25, 0.25)
    0.5

    Ridges trending north-east (bearing 45): the rough band points north-west (azimuth 135,
    the lattice direction (1, -1) at -45), the smooth one north-east.

    >>> Bands([0.3, 0.7], ridge_bearing=45.0).azimuth
    (-45.0, 45.0)
    """

    name: ClassVar[str] = "Bands"
    #: :func:`anisoterrain.fit`: each band's hurst and sigma, the directions held.
    fit_spec: ClassVar[FitSpec] = FitSpec(
        flat=_bands_flat,
        note="band directions held (0/45/90/135 degrees unless a Bands instance gives them); "
        "hurst[k], sigma[k] of band k along azimuth[k]",
    )
    if TYPE_CHECKING:
        # The constructor takes any sequences of numbers; __post_init__ stores tuples of floats.
        hurst: tuple[float, ...]
        sigma: tuple[float, ...]
        azimuth: tuple[float, ...]

        def __init__(
            self,
            hurst: Collection[float],
            sigma: Collection[float] | None = None,
            azimuth: Collection[float] | None = None,
            ridge_bearing: float | None = None,
        ) -> None: ...
    else:
        hurst: tuple
        sigma: tuple | None = None
        azimuth: tuple | None = None
    ridge_bearing: InitVar[float | None] = None

    def __post_init__(self, ridge_bearing):
        hurst = _as_list("hurst", self.hurst)
        count = v.check_int("the number of bands", len(hurst), minimum=1, maximum=MAX_BANDS)
        sigma = [1.0] * count if self.sigma is None else _as_list("sigma", self.sigma)
        azimuth = default_azimuths(count) if self.azimuth is None else _as_list("azimuth", self.azimuth)
        if ridge_bearing is not None and self.azimuth is not None:
            raise AnisoterrainError(f"give azimuth or ridge_bearing, not both, got azimuth {self.azimuth!r}")
        for name, items in (("sigma", sigma), ("azimuth", azimuth)):
            if len(items) != count:
                raise AnisoterrainError(
                    f"{name} must have one value per band ({count}, the length of hurst), got {len(items)}"
                )
        set_ = object.__setattr__
        set_(self, "hurst", tuple(v.check_number("hurst", h, 0.0, 1.0, lo_open=True, hi_open=True) for h in hurst))
        set_(self, "sigma", tuple(v.check_number("sigma", s, SIGMA.lo, SIGMA.hi) for s in sigma))
        set_(self, "azimuth", tuple(v.check_number("azimuth", a, ANGLE.lo, ANGLE.hi) for a in azimuth))
        if ridge_bearing is not None:
            set_(self, "azimuth", tuple(bands_azimuth_for_ridge(ridge_bearing, self.hurst, self.sigma, self.azimuth)))

    def __len__(self):
        return len(self.hurst)

    def increment_variance(self, dx, dy):
        dx = np.asarray(dx, dtype=float)
        dy = np.asarray(dy, dtype=float)
        noise = 1e-12 * np.hypot(dx, dy)
        total = np.zeros(np.broadcast(dx, dy).shape)
        for h, s, a in zip(self.hurst, self.sigma, self.azimuth):
            cos, sin = _cos_sin_deg(a)
            t = np.abs(dx * cos + dy * sin)
            t = np.where(t < noise, 0.0, t)
            total = total + s * s * _power(t, 2.0 * h)
        return float(total) if total.ndim == 0 else total

    def directions(self):
        """The lattice direction (p, q) of each band (:func:`lattice_direction`)."""
        return [lattice_direction(a) for a in self.azimuth]


@dataclass(frozen=True)
class AFBF(Model):
    r"""An anisotropic fractional Brownian field (Bonami & Estrade 2003).

    .. math:: v(d) = \int_{-\pi/2}^{\pi/2} \tau(\theta)\, |\langle d, u(\theta)\rangle|^{2\beta(\theta)}\, d\theta

    (``d`` in units of L), exact for piecewise-constant beta and tau, product integration over
    :data:`QUADRATURE_CELLS` cells otherwise. Generated as its K-band approximation
    (:meth:`band_approximation`).

    Parameters
    ----------
    hurst : float or dict
        The Hurst function beta(theta), values in (0, 1): a number or a named shape (module
        docstring, :data:`SHAPES`).
    topothesy : float or dict
        tau(theta) >= 0, same forms; its integral over the half circle must be > 0.
    bands : int
        K, the number of bands of the approximation, 1 <= K <= :data:`MAX_BANDS`.
    quadrature : int
        Cells of the product integration of a smooth beta or tau (8 to 65536; default
        :data:`QUADRATURE_CELLS`); piecewise-constant shapes are integrated exactly whatever it is.

    Examples
    --------
    >>> m = AFBF(hurst=0.5, topothesy=1.0, bands=64)
    >>> round(float(m.increment_variance(1.0, 0.0)), 12)  # int |cos|: 2
    2.0
    """

    name: ClassVar[str] = "AFBF"
    #: Bounds of ``fit(dem, "afbf")``'s parameters, beta(theta) = mean + amplitude cos 2(theta - center):
    #: each value of beta must lie in (0, 1), i.e. ``0 < mean - |amplitude|`` and ``mean + |amplitude| < 1``
    #: (the box below, with that joint condition checked by the constructor); tau > 0; the center
    #: is an axis, read in [0, 180).
    fit_bounds: ClassVar[dict] = {
        "hurst.mean": HURST,
        "hurst.amplitude": Bounds(-0.5, 0.5, lo_open=True, hi_open=True),
        "hurst.center": Bounds(0.0, 180.0, hi_open=True),
        "topothesy": SIGMA,
    }
    #: :func:`anisoterrain.fit`: the cosine Hurst function and a constant topothesy (docs/fit.md).
    fit_spec: ClassVar[FitSpec] = FitSpec(
        flat=_afbf_flat,
        angles={"hurst.center": 180.0},
        starts=3,
        start={"hurst.amplitude": 0.1},
        canonical=_canonical_afbf,
        surrogate=_coarse_afbf,
        fit_reference_length=True,
        note="beta(theta) = hurst.mean + hurst.amplitude cos 2(theta - hurst.center), amplitude >= 0: the center is "
        "the azimuth of the largest beta, the direction the ridges run; tau = topothesy constant; bands held",
    )
    if TYPE_CHECKING:
        # The constructor takes a number or a shape dict; __post_init__ stores the canonical dict.
        hurst: dict[str, Any]
        topothesy: dict[str, Any]

        def __init__(
            self,
            hurst: float | dict[str, Any] = 0.5,
            topothesy: float | dict[str, Any] = 1.0,
            bands: int = 64,
            quadrature: int = QUADRATURE_CELLS,
        ) -> None: ...
    else:
        hurst: object = 0.5
        topothesy: object = 1.0
    bands: int = 64
    quadrature: int = QUADRATURE_CELLS

    def __post_init__(self):
        set_ = object.__setattr__
        set_(self, "hurst", _normalise_shape("hurst", self.hurst, 0.0, 1.0, True, True))
        set_(self, "topothesy", _normalise_shape("topothesy", self.topothesy, 0.0, math.inf, False, True))
        set_(self, "bands", v.check_int("bands", self.bands, minimum=1, maximum=MAX_BANDS))
        set_(self, "quadrature", v.check_int("quadrature", self.quadrature, minimum=8, maximum=1 << 16))
        edges, _, tau = self._cells()
        if not math.fsum(tau * np.diff(edges)) > 0:
            raise AnisoterrainError(f"topothesy must be > 0 somewhere, got {self.topothesy!r}")

    def __hash__(self):
        return hash(repr(self))

    def params(self) -> dict:
        out = {"model": self.name, "bands": self.bands}
        if self.quadrature != QUADRATURE_CELLS:
            out["quadrature"] = self.quadrature
        for key in ("hurst", "topothesy"):
            spec = dict(getattr(self, key))
            out[key] = (
                spec["value"]
                if spec["shape"] == "constant"
                else {k: (list(x) if isinstance(x, tuple) else x) for k, x in spec.items()}
            )
        return out

    def _cells(self):
        """(edges, beta, tau) in degrees over [-90, 90): exact pieces when both shapes are
        piecewise constant, product-integration cells otherwise."""
        bh, bt = _breakpoints(self.hurst), _breakpoints(self.topothesy)
        if bh is not None and bt is not None:
            edges = np.unique(np.concatenate([[-90.0, 90.0], bh, bt]))
        else:
            edges = np.linspace(-90.0, 90.0, self.quadrature + 1)
        mid = 0.5 * (edges[:-1] + edges[1:])
        return edges, shape_values(self.hurst, mid), shape_values(self.topothesy, mid)

    def hurst_function(self, theta) -> np.ndarray:
        """beta(theta) at azimuths ``theta`` (degrees)."""
        return shape_values(self.hurst, theta)

    def topothesy_function(self, theta) -> np.ndarray:
        """tau(theta) at azimuths ``theta`` (degrees)."""
        return shape_values(self.topothesy, theta)

    def increment_variance(self, dx, dy):
        dx = np.asarray(dx, dtype=float)
        dy = np.asarray(dy, dtype=float)
        shape = np.broadcast(dx, dy).shape
        r = np.hypot(dx, dy).ravel()
        psi = np.arctan2(np.broadcast_to(dy, shape).ravel(), np.broadcast_to(dx, shape).ravel())
        edges, beta, tau = self._cells()
        a, b = np.deg2rad(edges[:-1]), np.deg2rad(edges[1:])
        alpha = 2.0 * beta
        # int_a^b |cos(theta - psi)|^alpha dtheta for every (direction, cell): once per distinct direction
        # (a fit's lags repeat a few dozen directions at many lengths)
        psi, inverse = np.unique(psi, return_inverse=True)
        arc = cos_power_integral(alpha[None, :], b[None, :] - psi[:, None]) - cos_power_integral(
            alpha[None, :], a[None, :] - psi[:, None]
        )
        arc = arc[inverse.ravel()]
        with np.errstate(divide="ignore"):
            radial = np.where(r[:, None] > 0, r[:, None] ** alpha[None, :], 0.0)
        total = np.sum(tau[None, :] * radial * arc, axis=1).reshape(shape)
        return float(total) if total.ndim == 0 else total

    def band_approximation(self) -> Bands:
        r"""The K-band field the generators realise.

        Band k lies along lattice direction phi_k (:func:`afbf_directions`) with Hurst exponent
        beta(phi_k) and :math:`\sigma_k^2 = \int_{C_k} \tau(\theta) d\theta`, C_k the arc of
        directions nearer to phi_k than to its neighbours (integrated exactly on the shape's
        pieces, or on the product-integration cells).
        """
        dirs = afbf_directions(self.bands)
        phi = np.array([lattice_azimuth(p, q) for p, q in dirs])
        k = len(phi)
        if k == 1:
            lows, highs = np.array([phi[0] - 90.0]), np.array([phi[0] + 90.0])
        else:
            nxt = np.concatenate([phi[1:], [phi[0] + 180.0]])
            prv = np.concatenate([[phi[-1] - 180.0], phi[:-1]])
            lows, highs = 0.5 * (prv + phi), 0.5 * (phi + nxt)
        weights = self._tau_integrals(lows, highs)
        beta = self.hurst_function(phi)
        return Bands(hurst=list(beta), sigma=list(np.sqrt(weights)), azimuth=list(phi))

    def _tau_integrals(self, lows, highs) -> np.ndarray:
        r"""int_lo^hi tau(theta) dtheta (radians) for each pair (lows[k], highs[k]) in degrees,
        all at once.

        A cosine tau integrates in closed form; a linear table by the trapezoid rule on 257
        points per arc; a piecewise-constant tau through its primitive
        :math:`G(x) = \int_{-90}^{x} \tau`, exact on the pieces between its breakpoints and
        growing by :math:`G(90)` every 180 degrees, as ``G(hi) - G(lo)``.
        """
        lows, highs = np.asarray(lows, dtype=float), np.asarray(highs, dtype=float)
        spec = self.topothesy
        if spec["shape"] == "cosine":
            c = spec["center"]
            sin_part = np.sin(np.deg2rad(2.0 * (highs - c))) - np.sin(np.deg2rad(2.0 * (lows - c)))
            return spec["mean"] * np.deg2rad(highs - lows) + 0.5 * spec["amplitude"] * sin_part
        bt = _breakpoints(spec)
        if bt is None:  # a linear table: fine cells
            grid = np.linspace(lows, highs, 257, axis=-1)
            return np.trapezoid(shape_values(spec, grid), np.deg2rad(grid), axis=-1)
        cuts = np.unique(np.concatenate([[-90.0, 90.0], np.asarray(bt, dtype=float)]))
        level = shape_values(spec, 0.5 * (cuts[:-1] + cuts[1:]))
        nodes = np.concatenate([[0.0], np.cumsum(level * np.deg2rad(np.diff(cuts)))])

        def primitive(x):
            turns = np.floor((x + 90.0) / 180.0)
            r = x - turns * 180.0
            piece = np.clip(np.searchsorted(cuts, r, side="right") - 1, 0, len(level) - 1)
            return turns * nodes[-1] + nodes[piece] + level[piece] * np.deg2rad(r - cuts[piece])

        return primitive(highs) - primitive(lows)


def afbf_anisotropy(result, level: float = 0.05) -> dict:
    r"""The fitted cosine Hurst function of ``fit(dem, "afbf")`` both ways, and whether its
    amplitude is significant.

    beta(theta) = mean + amplitude cos 2(theta - center) with amplitude >= 0: ``center`` is the
    azimuth of the largest beta, ``center + 90`` that of the smallest (the roughest direction of
    the spectrum). The significance test is on the cosine components
    :math:`w = (a \cos 2c, a \sin 2c)`, which, unlike the amplitude, are estimated without bias
    near a = 0: with the block estimates :math:`w_i` (n blocks, sample covariance S), Hotelling's
    :math:`T^2 = n\, w^T S^{-1} w` of the whole DEM's ``w`` gives
    :math:`F = T^2 (n - 2) / (2 (n - 1))`, F(2, n - 2) distributed when the field is isotropic.
    When the p-value is not below ``level`` the center is undefined (reported as NaN).

    Parameters
    ----------
    result : anisoterrain.fit.FitResult
        A fit of an :class:`AFBF`.
    level : float
        Significance level of the test.

    Returns
    -------
    dict
        ``mean``, ``amplitude``, ``center_azimuth`` and ``center_bearing`` (of the largest beta,
        an axis in [0, 180)), ``roughest_azimuth`` and ``roughest_bearing`` (center + 90),
        ``p_value`` (NaN without at least 3 blocks), ``significant`` (bool or None when
        untested), ``blocks``.
    """
    from scipy.stats import f as f_distribution

    from .._shared.directions import axis_bearing, azimuth_to_bearing

    model = result.model
    if not isinstance(model, AFBF) or model.hurst["shape"] != "cosine":
        raise AnisoterrainError(f"result must be a fit of an AFBF with a cosine hurst, got {type(model).__name__}")

    def components(m):
        h = m.hurst
        angle = np.deg2rad(2.0 * h["center"])
        return np.array([h["amplitude"] * np.cos(angle), h["amplitude"] * np.sin(angle)])

    h = model.hurst
    center = h["center"] % 180.0
    p_value, significant = math.nan, None
    n = len(result.block_models)
    if n >= 3:
        w = components(model)
        blocks = np.array([components(m) for m in result.block_models])
        cov = np.cov(blocks, rowvar=False)
        if np.linalg.cond(cov) < 1e12:
            t2 = n * float(w @ np.linalg.solve(cov, w))
            p_value = float(f_distribution.sf(t2 * (n - 2) / (2.0 * (n - 1)), 2, n - 2))
            significant = p_value < level
    undefined = significant is False
    rough = (center + 90.0) % 180.0
    return {
        "mean": float(h["mean"]),
        "amplitude": float(h["amplitude"]),
        "center_azimuth": math.nan if undefined else float(center),
        "center_bearing": math.nan if undefined else float(axis_bearing(azimuth_to_bearing(center))),
        "roughest_azimuth": math.nan if undefined else float(rough),
        "roughest_bearing": math.nan if undefined else float(axis_bearing(azimuth_to_bearing(rough))),
        "p_value": p_value,
        "significant": significant,
        "blocks": n,
    }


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
        raise AnisoterrainError(
            "ridge_bearing needs one roughest band (a single smallest hurst, or one largest sigma among the bands "
            f"of smallest hurst), got hurst {tuple(hurst)} and sigma {tuple(sigma)}"
        )
    turn = across - azimuth[rough]
    turned = [fold_axis(a + turn) for a in azimuth]
    if not snap:
        return turned
    return [lattice_azimuth(*nearest_lattice_direction(a)) for a in turned]
