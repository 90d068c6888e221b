r"""Intermittent roughness: a Gaussian field times a smooth log-normal amplitude (a Gaussian scale mixture).

A Gaussian field's increments have the Gaussianity ratio

.. math:: \kappa(d) = \frac{\pi}{2} \frac{(E|\Delta_d f|)^2}{E[\Delta_d f^2]} = 1

(:math:`E|X| = \sqrt{2/\pi}\,\mathrm{sd}(X)` for a centred Gaussian :math:`X`); a real DEM with cliffs
among flats has :math:`\kappa < 1`. The field :math:`s(x) B(x)`, with :math:`B` Gaussian and

.. math:: s(x) = \frac{\exp(\sigma_g G(x))}{\sqrt{E[\exp(2 \sigma_g G)]}} = \exp(\sigma_g G(x) - \sigma_g^2),

:math:`G` a unit-variance Gaussian field of correlation :math:`\rho(r) = \exp(-r^2 / (2 L^2))`, has
:math:`E[s^2] = 1` and :math:`E[s] = \exp(-\sigma_g^2 / 2)`. At lags :math:`r \ll L`,
:math:`\Delta_r (sB) \approx s\,\Delta_r B`: its mean square is :math:`E[s^2]\,\gamma_B = \gamma_B`
(the variogram is unchanged) and its mean absolute value :math:`E[s]\,E|\Delta_r B|`, so

.. math:: \kappa_{sB} = E[s]^2 \kappa_B = e^{-\sigma_g^2} \kappa_B, \qquad
          \sigma_g^2 = \ln(\kappa_B / \kappa_{\rm DEM})

gives the DEM's :math:`\kappa` (Andrews & Mallows 1974 for scale mixtures of normals; docs/real-dems.md
derives the variogram's correction at lags comparable to :math:`L`). :func:`fit_intermittency`
measures :math:`\kappa` and :math:`L` on a DEM; :func:`amplitude_field` draws :math:`s` from an
explicit seed through the core's counter-based streams.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._shared import _core
from .._shared.errors import AnisoterrainError

__all__ = [
    "KAPPA_THRESHOLD",
    "PROCESS_INTERMITTENCY",
    "Intermittency",
    "amplitude_field",
    "fit_intermittency",
    "increment_kappa",
    "roughness_length",
    "row_col_variogram",
    "variogram_gain",
]

#: Process of the counter-based draws of G (the bytes of "intermit" read as a little-endian integer).
PROCESS_INTERMITTENCY = int.from_bytes(b"intermit", "little")
#: ``intermittency="auto"`` turns the amplitude field on when the DEM's kappa at one pixel is below this
#: (exact Gaussian fields read within a few hundredths of 1: tests/test_intermittency.py measures the spread).
KAPPA_THRESHOLD = 0.85
#: Bounds of the amplitude's correlation length L, in pixels (lower) and as a fraction of the smaller side.
LENGTH_BOUNDS = (3.0, 0.1)


@dataclass(frozen=True)
class Intermittency:
    """The fitted amplitude field: ``sigma`` (sigma_g, 0 for none), ``length`` L (in the DEM's unit, the
    pixel's if ``pixel`` is 1) and the DEM's ``kappa`` at one pixel."""

    sigma: float
    length: float
    kappa: float


def increment_kappa(heights, lag=1):
    """The Gaussianity ratio ``(pi/2) (E|df|)^2 / E[df^2]`` of the increments at ``lag`` pixels along the
    rows and along the columns (each over its finite increments), averaged: 1 for a Gaussian field."""
    h = np.asarray(heights, dtype=float)
    lag = int(lag)
    values = []
    for d in (h[:, lag:] - h[:, :-lag], h[lag:] - h[:-lag]):
        d = d[np.isfinite(d)]
        if d.size == 0 or not np.any(d):
            raise AnisoterrainError(f"heights must have non-zero increments at lag {lag}, got none")
        values.append(math.pi / 2 * float(np.mean(np.abs(d))) ** 2 / float(np.mean(d * d)))
    return float(np.mean(values))


def _autocorrelation(values, valid):
    """The normalised autocorrelation of ``values`` (zero-mean over ``valid``, zero outside) by FFT,
    each lag over its pairs of valid points, as an array of lags (rows, cols) from (0, 0)."""
    rows, cols = values.shape
    shape = (2 * rows, 2 * cols)
    x = np.where(valid, values - values[valid].mean(), 0.0)
    fx, fm = np.fft.rfft2(x, shape), np.fft.rfft2(valid.astype(float), shape)
    num = np.fft.irfft2(fx * np.conj(fx), shape)
    pairs = np.fft.irfft2(fm * np.conj(fm), shape)
    cov = num / np.maximum(pairs, 1.0)
    return cov[:rows, :cols] / cov[0, 0]


def roughness_length(heights, pixel=(1.0, 1.0)):
    """The correlation length L of the DEM's roughness map ``log |grad h|`` (in the unit of ``pixel``,
    a ``(dx, dy)`` pair): the lag along rows and columns at which its autocorrelation, relative to its
    value at one pixel (which leaves out the pixel-scale noise of the gradient), falls to ``exp(-1/2)``
    (the Gaussian correlation ``exp(-r^2 / (2 L^2))`` of :func:`amplitude_field` there), linearly
    interpolated and bounded by :data:`LENGTH_BOUNDS`."""
    h = np.asarray(heights, dtype=float)
    dx, dy = pixel
    gy, gx = np.gradient(h, dy, dx)
    slope = np.hypot(gx, gy)
    valid = np.isfinite(slope) & (slope > 0)
    if valid.sum() < 16:
        raise AnisoterrainError(f"heights must have at least 16 points of non-zero slope, got {int(valid.sum())}")
    floor = np.percentile(slope[valid], 1)
    rough = np.log(np.maximum(np.where(valid, slope, floor), floor))
    acf = _autocorrelation(rough, valid)
    size = min(dx, dy)
    longest = LENGTH_BOUNDS[1] * min(h.shape[0] * dy, h.shape[1] * dx)
    lengths = []
    for line, step in ((acf[0, :], dx), (acf[:, 0], dy)):
        curve = line[1:] / line[1]
        below = np.nonzero(curve < math.exp(-0.5))[0]
        if below.size == 0:
            lengths.append(longest)
            continue
        i = int(below[0])
        lag = 1.0 + i if i == 0 else i + (curve[i - 1] - math.exp(-0.5)) / (curve[i - 1] - curve[i])
        lengths.append(lag * step)
    return float(np.clip(np.mean(lengths), LENGTH_BOUNDS[0] * size, max(longest, LENGTH_BOUNDS[0] * size)))


def fit_intermittency(heights, pixel=(1.0, 1.0), mode="auto", kappa_gaussian=1.0):
    """The amplitude field for a like of ``heights`` (a DEM's heights or, when the like keeps a trend, its
    residual; ``pixel`` its ``(dx, dy)``): ``sigma_g^2 = ln(kappa_B / kappa_DEM)`` with ``kappa_B =
    kappa_gaussian`` (1 for a Gaussian model) and the DEM's :func:`increment_kappa` at one pixel, 0 when that
    is not positive; ``L`` by :func:`roughness_length`. ``mode``: "on" fits it whatever kappa; "auto" only
    when kappa is below :data:`KAPPA_THRESHOLD` (else sigma_g = 0); "off": sigma_g = 0."""
    if mode not in ("auto", "on", "off"):
        raise AnisoterrainError(f"intermittency must be 'auto', 'on' or 'off', got {mode!r}")
    heights = np.asarray(heights, dtype=float)
    kappa = increment_kappa(heights)
    length = roughness_length(heights, pixel)
    if mode == "off" or (mode == "auto" and kappa >= KAPPA_THRESHOLD):
        return Intermittency(0.0, length, kappa)
    return Intermittency(math.sqrt(max(math.log(kappa_gaussian / kappa), 0.0)), length, kappa)


def row_col_variogram(heights, lags):
    """The semivariogram ``E[df^2] / 2`` along rows and columns pooled (finite increments), at each lag in
    pixels of ``lags``."""
    h = np.asarray(heights, dtype=float)
    out = []
    for k in lags:
        a, b = (h[:, k:] - h[:, :-k]) ** 2, (h[k:] - h[:-k]) ** 2
        a, b = a[np.isfinite(a)], b[np.isfinite(b)]
        out.append(0.5 * (a.sum() + b.sum()) / max(a.size + b.size, 1))
    return np.array(out)


def variogram_gain(field, target, lags):
    """The factor ``c`` that centres ``c^2`` times the semivariogram of ``field`` on that of ``target``
    in log over ``lags`` (pixels): ``c^2 = exp(mean(log(gamma_target / gamma_field)))``, the least-squares
    amplitude of the log-log curves (NaN points of either are left out)."""
    ratio = row_col_variogram(target, lags) / row_col_variogram(field, lags)
    ratio = ratio[np.isfinite(ratio) & (ratio > 0)]
    if ratio.size == 0:
        raise AnisoterrainError("field must have non-zero increments where target has, got none")
    return float(np.exp(0.5 * np.mean(np.log(ratio))))


def amplitude_field(shape, sigma, length, *, seed, stream=1):
    """The amplitude ``s = exp(sigma G - sigma^2)`` on ``shape`` (float64): ``E[s^2] = 1``,
    ``E[s] = exp(-sigma^2 / 2)`` (module docstring).

    ``G`` is white noise from the core's counter-based stream (``seed``, :data:`PROCESS_INTERMITTENCY`)
    smoothed by a Gaussian of standard deviation ``length / sqrt(2)`` (``length`` in pixels, a number or
    a (rows, cols) pair; periodic boundaries) and divided by the filter's exact discrete norm, so that it
    has unit variance and the correlation ``exp(-r^2 / (2 length^2))``.
    """
    from scipy.ndimage import gaussian_filter

    rows, cols = (int(n) for n in shape)
    ly, lx = (float(length), float(length)) if np.ndim(length) == 0 else (float(length[0]), float(length[1]))
    if not (ly > 0 and lx > 0 and math.isfinite(ly) and math.isfinite(lx)):
        raise AnisoterrainError(f"length must be > 0 (pixels), got {length!r}")
    if sigma == 0:
        return np.ones((rows, cols))
    pad_r, pad_c = min(rows, int(4 * ly) + 1), min(cols, int(4 * lx) + 1)
    noise = _core.normals(seed, PROCESS_INTERMITTENCY, (0, 0, rows + pad_r, cols + pad_c), 1, stream)[..., 0]
    filt = (ly / math.sqrt(2.0), lx / math.sqrt(2.0))
    g = gaussian_filter(noise, filt, mode="wrap")[:rows, :cols]
    delta = np.zeros((2 * pad_r + 1, 2 * pad_c + 1))
    delta[pad_r, pad_c] = 1.0
    g /= math.sqrt(float(np.sum(gaussian_filter(delta, filt, mode="constant") ** 2)))
    return np.exp(sigma * g - sigma * sigma)
