"""Impulse-response analysis of a focused point target: resolution, PSLR, ISLR.

A patch around the peak is upsampled by zero-padding its 2D spectrum (the focused spectrum is
centred on zero frequency in both directions), and the intensity |s|^2 is cut through the
upsampled peak along range and along azimuth. On each cut (Curlander & McDonough 1991,
section 3.2.3; Cumming & Wong 2005, section 2.7):

* resolution: the width between the two points where the intensity is half the peak (-3 dB),
  linearly interpolated;
* mainlobe: from the peak out to the first minimum on each side (the first nulls);
* PSLR = 10 log10(highest intensity outside the mainlobe / peak intensity);
* ISLR = 10 log10(energy outside the mainlobe / energy inside it), over the cut.

For the unweighted sinc response: resolution 0.886 / bandwidth, PSLR -13.26 dB, ISLR -9.7 dB
(over an infinite cut; a cut of +-N nulls misses about 1 / (pi^2 N) of the sidelobe energy).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .._shared.errors import AnisoterrainError
from ._checks import positive_int

__all__ = ["Cut", "ImpulseResponse", "analyze_cut", "impulse_response"]


@dataclasses.dataclass(frozen=True)
class Cut:
    """Measures of one cut through the peak (resolution in the coordinate's units, m)."""

    resolution: float
    pslr: float
    islr: float
    mainlobe: tuple


@dataclasses.dataclass(frozen=True)
class ImpulseResponse:
    """Range and azimuth cuts, and the peak's position (m) and intensity."""

    range: Cut
    azimuth: Cut
    peak_azimuth: float
    peak_range: float
    peak_intensity: float


def _crossing(values, start, step, level):
    """Fractional index where ``values`` first falls below ``level`` walking from ``start``."""
    i = start
    while 0 <= i + step < values.size and values[i + step] >= level:
        i += step
    j = i + step
    if not 0 <= j < values.size:
        raise AnisoterrainError("the cut does not fall to half the peak: widen the window")
    return i + step * (values[i] - level) / (values[i] - values[j])


def _first_minimum(values, start, step):
    i = start
    while 0 <= i + step < values.size and values[i + step] <= values[i]:
        i += step
    return i


def analyze_cut(intensity, spacing):
    """Resolution, PSLR and ISLR of one intensity cut with its peak inside.

    Parameters
    ----------
    intensity : array (n,)
        |s|^2 along the cut.
    spacing : float
        Distance between samples.

    Returns
    -------
    Cut

    Examples
    --------
    >>> x = np.linspace(-20, 20, 4001)
    >>> cut = analyze_cut(np.sinc(x) ** 2, x[1] - x[0])
    >>> round(cut.resolution, 3), round(cut.pslr, 2)
    (0.886, -13.26)
    """
    intensity = np.asarray(intensity, dtype=np.float64)
    peak = int(np.argmax(intensity))
    top = intensity[peak]
    if not top > 0:
        raise AnisoterrainError("the cut has no positive peak")
    half = top / 2
    width = _crossing(intensity, peak, 1, half) - _crossing(intensity, peak, -1, half)
    left, right = _first_minimum(intensity, peak, -1), _first_minimum(intensity, peak, 1)
    main = intensity[left : right + 1]
    side = np.concatenate([intensity[:left], intensity[right + 1 :]])
    if side.size == 0:
        raise AnisoterrainError("the cut holds no sidelobe: widen the window")
    pslr = 10 * np.log10(side.max() / top)
    islr = 10 * np.log10(side.sum() / main.sum())
    return Cut(
        resolution=float(width * spacing),
        pslr=float(pslr),
        islr=float(islr),
        mainlobe=(int(left - peak), int(right - peak)),
    )


def _upsample(patch, factor):
    """Band-limited interpolation of a 2D patch by zero-padding its centred spectrum."""
    from scipy import fft

    rows, cols = patch.shape
    spectrum = fft.fftshift(fft.fft2(patch))
    padded = np.zeros((rows * factor, cols * factor), dtype=np.complex128)
    r0 = (rows * factor - rows) // 2
    c0 = (cols * factor - cols) // 2
    padded[r0 : r0 + rows, c0 : c0 + cols] = spectrum
    return fft.ifft2(fft.ifftshift(padded)) * factor * factor


def impulse_response(image, position=None, *, window=32, upsample=16):
    """Measure the impulse response of a focused point target.

    Parameters
    ----------
    image : xarray.DataArray (azimuth, range), complex
        A focused image (:func:`anisoterrain.sar.range_doppler`), coordinates in meters.
    position : (azimuth, range), optional
        Where to look (m); the strongest pixel within ``window`` samples of it is the peak.
        The image's strongest pixel by default.
    window : int
        Half-size of the analysed patch, in samples (32).
    upsample : int
        Interpolation factor (16).

    Returns
    -------
    ImpulseResponse
        ``range`` and ``azimuth`` :class:`Cut` (resolutions in m), the peak's position in the
        image's coordinates (m) and its intensity.
    """
    window = positive_int("window", window)
    upsample = positive_int("upsample", upsample)
    values = np.asarray(image.values)
    azimuth = np.asarray(image.coords["azimuth"].values, dtype=np.float64)
    ranges = np.asarray(image.coords["range"].values, dtype=np.float64)
    power = np.abs(values) ** 2
    if position is None:
        i, k = np.unravel_index(int(np.argmax(power)), power.shape)
    else:
        ci = int(np.argmin(np.abs(azimuth - position[0])))
        ck = int(np.argmin(np.abs(ranges - position[1])))
        box = power[max(ci - window, 0) : ci + window + 1, max(ck - window, 0) : ck + window + 1]
        di, dk = np.unravel_index(int(np.argmax(box)), box.shape)
        i, k = max(ci - window, 0) + di, max(ck - window, 0) + dk
    if not (window <= i < power.shape[0] - window and window <= k < power.shape[1] - window):
        raise AnisoterrainError(f"the peak at ({i}, {k}) is within {window} samples of the image's edge")
    patch = values[i - window : i + window, k - window : k + window]
    fine = np.abs(_upsample(patch, upsample)) ** 2
    fi, fk = np.unravel_index(int(np.argmax(fine)), fine.shape)
    d_az = (azimuth[-1] - azimuth[0]) / (azimuth.size - 1)
    d_r = (ranges[-1] - ranges[0]) / (ranges.size - 1)
    return ImpulseResponse(
        range=analyze_cut(fine[fi, :], d_r / upsample),
        azimuth=analyze_cut(fine[:, fk], d_az / upsample),
        peak_azimuth=float(azimuth[i - window] + fi / upsample * d_az),
        peak_range=float(ranges[k - window] + fk / upsample * d_r),
        peak_intensity=float(fine[fi, fk]),
    )
