r"""Periodic (wrap-around) terrain: method ``"periodic"``, for game worlds that repeat.

A terrain of ``rows x cols`` nodes is one period of a field on the torus of
``(rows - 1) x (cols - 1)`` nodes, with its last row and column repeating the first (the layout of
tiles that share their edges, :mod:`anisoterrain.generation.tiles`): copies placed
``(rows - 1)`` and ``(cols - 1)`` pixels apart join seamlessly, and ``heights[:-1, :-1]`` tiles
like a texture (``numpy.tile``). The field is stationary on the torus, so an increment across
the seam is distributed exactly like any other.

Spectral synthesis on the torus (Saupe 1988; circulant embedding, Wood & Chan 1994): white
noise ``w`` of standard normals at every node, filtered by the model's spectrum,

.. math:: f = \mathcal{F}^{-1}\big[\,a\,\sqrt{P(k)}\;\mathcal{F} w\,\big],
          \qquad E[(f(x + h) - f(x))^2] = \frac{2 a^2}{M} \sum_k P(k)\,(1 - \cos(k \cdot h))

over the M nodes of the torus (P(0) = 0: the field has mean zero over a period).

FBS
    ``P(k) = |k|^{-(2H + 2)}``, aliased (:func:`aliased_power`): the power of the continuous
    field folded into the lattice's band, so the increments follow the power law down to one
    pixel.
Bands, and a CFBS with ``rho = 0`` (two bands along its axes, weights ``p`` and ``1 - p``)
    Band k along its lattice direction (p_k, q_k) is a periodic 1D process X_k of
    ``t = p_k col + q_k row`` (steps of ``1 / |(p_k, q_k)|`` pixels), of period
    ``gcd(|p_k| (cols - 1), |q_k| (rows - 1))`` so that the sum wraps on the torus, with power
    ``|kappa|^{-(2 H_k + 1)}`` aliased into the grid's Nyquist band along the band,
    ``|kappa| <= pi / max(|p_k|, |q_k|)`` per step of t (as the band generators of
    :mod:`anisoterrain.generation.bands` do, so no band aliases into other directions).

Normalisation: ``a`` matches the exact expected mean squared increment above to the model's
``sigma^2 (|h| / L)^(2H)`` in the least-squares sense of log variance over the lags of
:func:`~anisoterrain.generation.exact.spectral_norm_lags`, as method ``"spectral"`` does. A
periodic field cannot follow the power law at lags near the period (its variogram levels off,
reaching its largest value at half a period), so the model's H holds at lags well below it.
``net`` is ignored; the result does not depend on ``threads``.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.fft as sfft

from .._shared import _core
from .._shared.errors import AnisoterrainError
from .._shared.typing import Dtype, Net
from .._shared.validate import check_memory
from ..models.bands import AFBF, Bands, lattice_azimuth, nearest_lattice_direction
from ..models.base import CFBS, FBS, Model
from .exact import _finish, _require_bounded, spectral_norm_lags, spectral_variogram
from .geometry import Geometry

__all__ = ["PROCESS_PERIODIC", "periodic_band", "periodic_fbs", "periodic_heights", "periodic_model"]

#: Process number of the periodic draws in the counter-based generator: the bytes "periodic",
#: apart from the small numbers of the other generators (crates/anisoterrain-core/src/random/rng.rs).
PROCESS_PERIODIC = int.from_bytes(b"periodic", "little")

#: Bytes per torus node the synthesis holds at once (noise, half spectrum, field; float64).
BYTES_PER_NODE = 40.0


def _white(seed: int, row0: int, rows: int, cols: int, stream: int = 1) -> np.ndarray:
    """Standard normals at ``rows x cols`` counters from row ``row0`` of the periodic process:
    an FBS torus takes rows 0 .. rows - 1, band k the row -(1 + k)."""
    return np.ascontiguousarray(_core.normals(seed, PROCESS_PERIODIC, (row0, 0, rows, cols), 1, stream)[..., 0])


def _amplitude(target, expected) -> float:
    """The a with a^2 expected ~ target in the least-squares sense of log variance."""
    return math.exp(0.5 * float(np.mean(np.log(target) - np.log(expected))))


#: Aliases summed on each side of the fundamental band in :func:`aliased_power` (the rest as an
#: integral).
ALIASES = 4


def aliased_power(kappa: np.ndarray, exponent: float, band: float, dims: int) -> np.ndarray:
    r"""The power ``|kappa|^(-exponent)`` of a field sampled on a lattice of fundamental band
    ``[-band, band]`` per axis, with the frequencies above it folded in (aliased):

    .. math:: P_a(\kappa) = \sum_{n \in \mathbb{Z}^d} |\kappa + 2 b n|^{-e}

    summed over ``|n_i| <= ALIASES`` and the rest approximated by its integral,
    ``S_d (2b)^{-e} \int_{R + 1/2}^\infty r^{d - 1 - e} dr`` (S_1 = 2, S_2 = 2 pi). Sampling a
    field of power ``|kappa|^{-e}`` gives exactly ``P_a``, so a lattice field with it has the
    power law's increments at every lag (a plain truncated spectrum lacks the folded power,
    which makes the smallest lags too smooth). ``kappa`` has shape (..., d); P_a(0) = 0.
    """
    offsets = np.arange(-ALIASES, ALIASES + 1) * 2.0 * band
    grids = np.meshgrid(*([offsets] * dims), indexing="ij")
    shifts = np.stack([g.ravel() for g in grids], axis=-1)
    total = np.zeros(kappa.shape[:-1])
    for shift in shifts:
        k2 = np.sum((kappa + shift) ** 2, axis=-1)
        with np.errstate(divide="ignore"):
            total += np.where(k2 > 0, k2, np.inf) ** (-exponent / 2.0)
    surface = 2.0 if dims == 1 else 2.0 * np.pi
    tail = surface * (2.0 * band) ** (-exponent) * (ALIASES + 0.5) ** (dims - exponent) / (exponent - dims)
    total += tail
    zero = np.all(kappa == 0, axis=-1)
    total[zero] = 0.0
    return total


def periodic_fbs(model: FBS, period, reference_length: float, *, seed: int, stream: int = 1) -> np.ndarray:
    """An FBS on the torus of ``period = (rows, cols)`` nodes (pixels of 1, L in pixels)."""
    rows, cols = period
    ky = 2.0 * np.pi * sfft.fftfreq(rows)
    kx = 2.0 * np.pi * sfft.fftfreq(cols)
    kappa = np.stack(np.meshgrid(kx, ky, indexing="xy"), axis=-1)  # (rows, cols, 2): (kx, ky)
    power = aliased_power(kappa, 2.0 * model.hurst + 2.0, np.pi, 2)
    ratios_target, ratios_expected = [], []
    for axis, side in (("x", cols), ("y", rows)):
        lags = spectral_norm_lags((rows + 1, cols + 1))
        lags = lags[lags < side / 2]
        if side > 2 and len(lags):
            ratios_target.append(model.increment_variance(lags / reference_length, 0.0))
            ratios_expected.append(spectral_variogram(power, lags, axis) / (rows * cols))
    amplitude = _amplitude(np.concatenate(ratios_target), np.concatenate(ratios_expected))
    spectrum = sfft.rfft2(_white(seed, 0, rows, cols, stream))
    spectrum *= np.sqrt(power[:, : cols // 2 + 1]) * amplitude
    return sfft.irfft2(spectrum, s=(rows, cols))


def periodic_band(
    hurst: float, sigma: float, direction, period, reference_length: float, *, seed: int, band: int, stream: int = 1
):
    """The periodic process X of band ``band`` along lattice ``direction`` (p, q) on the torus of
    ``period = (rows, cols)`` nodes: its values at t = 0 .. n - 1, n its period (module notes)."""
    p, q = direction
    rows, cols = period
    n = math.gcd(abs(p) * cols, abs(q) * rows)
    step = 1.0 / math.hypot(p, q)  # pixels per step of t
    coarse = max(abs(p), abs(q))
    kappa = 2.0 * np.pi * sfft.rfftfreq(n)
    power = np.zeros_like(kappa)
    passed = kappa <= np.pi / coarse + 1e-12
    power[passed] = aliased_power(kappa[passed, None], 2.0 * hurst + 1.0, np.pi / coarse, 1)
    weight = np.where((np.arange(kappa.size) == 0) | (2 * np.arange(kappa.size) == n), 1.0, 2.0)  # both signs
    lags = coarse * spectral_norm_lags((n // coarse + 1,))
    lags = lags[lags < n / 2]
    if not len(lags):
        raise AnisoterrainError(f"the period {n} of band {band} is too short for a periodic band: give a larger shape")
    expected = 2.0 / n * ((weight * power)[None, :] * (1.0 - np.cos(lags[:, None] * kappa[None, :]))).sum(axis=1)
    target = sigma**2 * (lags * step / reference_length) ** (2.0 * hurst)
    spectrum = sfft.rfft(_white(seed, -(1 + band), 1, n, stream)[0])
    spectrum *= np.sqrt(power) * _amplitude(target, expected)
    return sfft.irfft(spectrum, n=n)


#: Largest component of a band direction on the torus. A plane wave along (p, q) on a torus of
#: N x N nodes has wavelengths of at most N / |(p, q)| pixels, so a band along a direction of
#: large components (the 60 degrees of the default three bands snaps to (15, 26)) would lose
#: its long wavelengths; directions are snapped to components of at most this, within
#: atan(1 / 4) / 2 = 7 degrees.
PERIODIC_MAX_COMPONENT = 4


def _periodic_bands(bands: Bands) -> Bands:
    """``bands`` with each direction snapped to the nearest lattice direction of components at
    most :data:`PERIODIC_MAX_COMPONENT` (with a warning that names the change), if any is not."""
    import warnings

    snapped = [nearest_lattice_direction(a, PERIODIC_MAX_COMPONENT) for a in bands.azimuth]
    azimuth = [lattice_azimuth(p, q) for p, q in snapped]
    if snapped == list(bands.directions()):
        return bands
    warnings.warn(
        "periodic terrain: band azimuths "
        + ", ".join(f"{a:.2f}" for a in bands.azimuth)
        + " snapped to "
        + ", ".join(f"{a:.2f}" for a in azimuth)
        + f" (lattice directions with components <= {PERIODIC_MAX_COMPONENT}, which wrap on the torus)",
        stacklevel=3,
    )
    return Bands(list(bands.hurst), sigma=list(bands.sigma), azimuth=azimuth)


def periodic_model(model: Model) -> FBS | Bands:
    """The model as the periodic synthesis takes it: an FBS, or bands (a CFBS with ``rho = 0``
    as its two bands along its axes; an AFBF as its K-band approximation), their directions
    snapped to small lattice directions (:data:`PERIODIC_MAX_COMPONENT`)."""
    if isinstance(model, FBS):
        return model
    if isinstance(model, AFBF):
        return _periodic_bands(model.band_approximation())
    if isinstance(model, Bands):
        return _periodic_bands(model)
    if isinstance(model, CFBS):
        if model.rho != 0:
            raise AnisoterrainError(
                f"rho must be 0 for a periodic CFBS (its two processes are drawn independently), got {model.rho!r}"
            )
        return _periodic_bands(
            Bands(
                [model.hx, model.hy],
                sigma=[model.p * model.sigma_x, (1.0 - model.p) * model.sigma_y],
                azimuth=[model.azimuth, model.azimuth + 90.0],
            )
        )
    raise AnisoterrainError(f"method='periodic' generates an FBS, a CFBS or bands; got a {type(model).__name__}")


def _bands_field(bands: Bands, period, reference_length: float, seed: int, stream: int) -> np.ndarray:
    rows, cols = period
    field = np.zeros((rows, cols))
    r, c = np.arange(rows)[:, None], np.arange(cols)[None, :]
    for k, direction in enumerate(bands.directions()):
        values = periodic_band(
            bands.hurst[k], bands.sigma[k], direction, period, reference_length, seed=seed, band=k, stream=stream
        )
        field += values[(direction[0] * c + direction[1] * r) % values.size]
    return field


def periodic_heights(model: Model, geometry: Geometry, *, seed: int, net: Net, dtype: Dtype, threads=None, stream=1):
    """Heights of a periodic terrain (module notes): ``geometry.shape`` is one period plus the
    repeated last row and column; ``net`` and ``threads`` change nothing."""
    _require_bounded(geometry, "periodic")
    rows, cols = geometry.shape
    if rows < 3 or cols < 3:
        raise AnisoterrainError(f"shape must be at least 3 x 3 for a periodic terrain, got {rows} x {cols}")
    period = (rows - 1, cols - 1)
    check_memory(
        BYTES_PER_NODE * period[0] * period[1],
        f"a periodic {rows} x {cols} terrain",
        "give a smaller size (a periodic terrain is synthesised whole, not in chunks)",
    )
    field = _torus(periodic_model(model), period, float(geometry.reference_length), seed, stream)
    return _finish(np.pad(field, ((0, 1), (0, 1)), mode="wrap"), geometry, dtype)


def _torus(model, period, reference_length, seed, stream):
    """The field on the torus of ``period`` nodes (a fresh array each call; the tiles of a
    periodic mosaic are cut from one whole terrain, :func:`anisoterrain.generation.tiles.write_tiles`)."""
    if isinstance(model, FBS):
        return periodic_fbs(model, period, reference_length, seed=seed, stream=stream)
    return _bands_field(model, period, reference_length, seed, stream)
