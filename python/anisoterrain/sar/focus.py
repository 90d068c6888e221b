"""Focusing stripmap raw data with the range-Doppler algorithm (Cumming & Wong 2005, ch. 6).

1. Range compression: every pulse is matched-filtered with the chirp (an FFT, a multiply by
   the conjugate of the chirp's stationary-phase spectrum exp(-j pi f_tau^2 / K_r) over the
   chirp band |f_tau| <= B/2, optionally weighted, an inverse FFT); a target then peaks at
   tau = 2 R(eta) / c.
2. Azimuth FFT: to the range-Doppler domain (zero-padded so that nothing wraps); with zero
   squint the Doppler centroid is 0 and f_eta spans [-PRF/2, PRF/2).
3. Range cell migration correction: in the range-Doppler domain a target of closest range R0
   lies at R0 / D(f_eta), D = sqrt(1 - (lambda f_eta / (2 v))^2) (eq 6.13-6.25); every range
   line is resampled at those ranges with a 16-tap Kaiser-windowed sinc interpolator.
4. Azimuth matched filter: H(f_eta) = exp(+j 4 pi R0 D(f_eta) / lambda), range-dependent,
   over the Doppler band |f_eta| <= B_D/2, optionally weighted and (for the sinc beam) divided
   by the two-way antenna pattern sinc^2(L_a f_eta / (2 v)) so that the processed spectrum is
   flat; then an inverse azimuth FFT.

Unweighted, the focused response of a point target is a 2D sinc: -3 dB widths 0.886 c / (2 B)
in slant range and 0.886 v / B_D ~ L_a / 2 in azimuth, peak sidelobes at -13.26 dB.
Secondary range compression is left out: at C band and zero squint its phase error is about
pi f_tau^2 / K_src ~ 0.01 rad at the band edge for the default radar.
"""

from __future__ import annotations

import math

import numpy as np

from .._shared.errors import AnisoterrainError
from .._shared.validate import check_int, check_positive
from .echo import SPEED_OF_LIGHT, Radar, fractional_delay_table

__all__ = ["range_doppler", "spectral_window"]

_KAISER_BETA = 5.0


def spectral_window(frequencies, band, weighting=None):
    """Window over the frequencies |f| <= band / 2 (0 outside), ascending order of frequency.

    ``weighting`` is None (rectangular) or any window :func:`scipy.signal.get_window` knows
    ("hamming", ("kaiser", 2.5), ("taylor", 4, -35), ...), sampled over the band.
    """
    frequencies = np.asarray(frequencies, dtype=np.float64)
    inside = np.abs(frequencies) <= band / 2
    window = np.zeros(frequencies.shape)
    count = int(inside.sum())
    if count == 0:
        raise AnisoterrainError(f"the band {band:g} Hz holds no frequency bin")
    if weighting is None:
        window[inside] = 1.0
        return window
    from scipy.signal import get_window

    try:
        values = get_window(weighting, count, fftbins=False)
    except (ValueError, TypeError) as err:
        raise AnisoterrainError(f"weighting must be None or a scipy.signal window, got {weighting!r} ({err})") from None
    order = np.argsort(frequencies[inside], kind="stable")
    inner = np.empty(count)
    inner[order] = values
    window[inside] = inner
    return window


def _range_compress(data, radar, weighting):
    """Matched filtering of every pulse; returns the compressed pulses and the kept sample offset.

    The filter is made in the frequency domain from the chirp's stationary-phase spectrum,
    H(f) = W(f) exp(+j pi f^2 / K_r) for |f| <= B/2 (Cumming & Wong 2005, section 3.4.2,
    "option 3"), so an unweighted filter leaves the spectrum's magnitude as the chirp made it.
    """
    from scipy import fft

    fs = radar.sampling_rate
    half = int(math.floor(radar.pulse_length * fs / 2))
    n_range = data.shape[1]
    n_fft = fft.next_fast_len(n_range + 2 * half + 1)
    freqs = fft.fftfreq(n_fft, 1.0 / fs)
    matched = np.exp(1j * np.pi * freqs**2 / radar.chirp_rate) * spectral_window(freqs, radar.bandwidth, weighting)
    compressed = fft.ifft(fft.fft(data, n=n_fft, axis=1) * matched.astype(np.complex64)[None, :], axis=1)
    keep = slice(half, n_range - half) if n_range > 2 * half + 1 else slice(0, n_range)
    return compressed[:, keep], keep.start


def _rcmc(spectrum, doppler, ranges, radar, fs, taps):
    """Resample every range line of the range-Doppler data at R0 / D(f_eta)."""
    d = np.sqrt(1.0 - (radar.wavelength * doppler / (2.0 * radar.speed)) ** 2)
    shift = (ranges[None, :] * (1.0 / d[:, None] - 1.0)) * 2.0 * fs / SPEED_OF_LIGHT  # samples
    n_range = spectrum.shape[1]
    position = np.arange(n_range)[None, :] + shift
    base = np.floor(position).astype(np.int64)
    table = fractional_delay_table(taps, _KAISER_BETA).astype(np.float32)
    steps = table.shape[0] - 1
    row_of_table = np.rint((position - base) * steps).astype(np.int64)
    out = np.zeros_like(spectrum)
    rows = np.arange(spectrum.shape[0])[:, None]
    for j, tap in enumerate(range(-taps // 2 + 1, taps // 2 + 1)):
        index = base + tap
        inside = (index >= 0) & (index < n_range)
        weight = np.where(inside, table[row_of_table, j], 0.0)
        out += weight * spectrum[rows, np.clip(index, 0, n_range - 1)]
    return out


_SAME = object()


def range_doppler(
    echo,
    *,
    weighting=None,
    range_weighting=_SAME,
    azimuth_weighting=_SAME,
    doppler_bandwidth=None,
    beam_compensation=True,
    rcmc=True,
    taps=16,
):
    """Focus a stripmap echo with the range-Doppler algorithm.

    Parameters
    ----------
    echo : xarray.DataArray (azimuth_time, range_time)
        Raw data from :func:`anisoterrain.sar.point_echo` or :func:`~anisoterrain.sar.scene_echo`
        (the radar is read from its attributes).
    weighting : window, optional
        Amplitude weighting of the range and azimuth spectra (None: unweighted; e.g.
        "hamming", ("kaiser", 2.5), ("taylor", 4, -35)).
    range_weighting, azimuth_weighting : window, optional
        The weighting of one direction only (both default to ``weighting``).
    doppler_bandwidth : float, optional
        Processed Doppler bandwidth in Hz, at most the PRF (the -3 dB beam's B_D).
    beam_compensation : bool
        For the sinc beam, divide the azimuth spectrum by the two-way antenna pattern over the
        processed band (a flat spectrum: unweighted response).
    rcmc : bool
        Correct the range cell migration (switch off only to see what it does).
    taps : int
        Taps of the RCMC interpolator (16; the range band fills B / f_s of the sampling rate,
        0.83 by default, which a shorter kernel attenuates by percents between samples).

    Returns
    -------
    xarray.DataArray (azimuth, range), complex64
        The focused image; coordinates azimuth position v * eta (m) and slant range c tau / 2 (m).
        Only the range samples where the whole chirp was recorded are kept.

    Examples
    --------
    >>> from anisoterrain.sar.echo import Radar, point_echo
    >>> radar = Radar(beam="rect")
    >>> image = range_doppler(point_echo([[0.0, radar.scene_range]], radar))
    >>> peak = np.unravel_index(int(np.argmax(abs(image.values))), image.shape)
    >>> abs(float(image.azimuth[peak[0]])) < 5.0, abs(float(image.range[peak[1]]) - radar.scene_range) < 3.0
    (True, True)
    """
    if not hasattr(echo, "attrs") or echo.ndim != 2:
        raise AnisoterrainError("echo must be the 2D DataArray of point_echo or scene_echo")
    radar = Radar.from_attrs(echo.attrs)
    taps = check_int("taps", taps, minimum=1)
    range_weighting = weighting if range_weighting is _SAME else range_weighting
    azimuth_weighting = weighting if azimuth_weighting is _SAME else azimuth_weighting
    doppler_bandwidth = _doppler_bandwidth(radar, doppler_bandwidth)
    beam_compensation = bool(beam_compensation and radar.beam == "sinc")

    data = np.asarray(echo.values, dtype=np.complex64)
    compressed, first = _range_compress(data, radar, range_weighting)
    tau = np.asarray(echo.coords["range_time"].values, dtype=np.float64)[first : first + compressed.shape[1]]
    ranges = SPEED_OF_LIGHT * tau / 2.0
    spectrum, doppler = _azimuth_spectrum(compressed, ranges, radar)
    if rcmc:
        spectrum = _rcmc(spectrum, doppler, ranges, radar, radar.sampling_rate, taps)
    window = _azimuth_window(doppler, radar, doppler_bandwidth, azimuth_weighting, beam_compensation)
    image = _azimuth_compress(spectrum, doppler, ranges, radar, window)[: data.shape[0]]
    attrs = dict(echo.attrs)
    attrs.update(
        focusing="range-Doppler",
        range_weighting=str(range_weighting),
        azimuth_weighting=str(azimuth_weighting),
        doppler_bandwidth_hz=doppler_bandwidth,
        beam_compensation=int(beam_compensation),
        rcmc=int(bool(rcmc)),
    )
    eta = np.asarray(echo.coords["azimuth_time"].values, dtype=np.float64)
    return _focused(image, radar.speed * eta, ranges, attrs)


def _doppler_bandwidth(radar, bandwidth):
    """The processed Doppler bandwidth in Hz: the beam's B_D by default, at most the PRF."""
    if bandwidth is None:
        bandwidth = radar.doppler_bandwidth
    bandwidth = check_positive("doppler_bandwidth", bandwidth, " Hz")
    if bandwidth > radar.prf:
        raise AnisoterrainError(f"doppler_bandwidth must be at most the PRF ({radar.prf:g} Hz), got {bandwidth:g}")
    return bandwidth


def _azimuth_spectrum(compressed, ranges, radar):
    """The range-compressed pulses in the range-Doppler domain, and the Doppler frequencies.

    The azimuth FFT is zero-padded by the synthetic aperture of the farthest range, so that
    no target's response wraps around.
    """
    from scipy import fft

    n_pulses = compressed.shape[0]
    aperture = int(math.ceil(2 * float(radar.half_aperture(ranges.max())) / radar.speed * radar.prf))
    n_fft = fft.next_fast_len(n_pulses + aperture)
    spectrum = fft.fft(compressed.astype(np.complex64), n=n_fft, axis=0)
    return spectrum, fft.fftfreq(n_fft, 1.0 / radar.prf)


def _azimuth_window(doppler, radar, bandwidth, weighting, beam_compensation):
    """The azimuth spectral window over |f_eta| <= B_D / 2, divided by the two-way sinc
    pattern sinc^2(L_a f_eta / (2 v)) when ``beam_compensation`` (floored at 1e-3)."""
    window = spectral_window(doppler, bandwidth, weighting)
    if beam_compensation:
        pattern = np.sinc(radar.antenna_length * doppler / (2.0 * radar.speed)) ** 2
        window = np.where(window > 0, window / np.maximum(pattern, 1e-3), 0.0)
    return window


def _azimuth_compress(spectrum, doppler, ranges, radar, window):
    """Azimuth matched filter H(f_eta) = exp(+j 4 pi R0 D(f_eta) / lambda) times ``window``,
    range by range, and the inverse azimuth FFT."""
    from scipy import fft

    d = np.sqrt(1.0 - (radar.wavelength * doppler / (2.0 * radar.speed)) ** 2)
    matched = np.exp(4j * np.pi * ranges[None, :] * d[:, None] / radar.wavelength) * window[:, None]
    return fft.ifft(spectrum * matched.astype(np.complex64), axis=0)


def _focused(image, azimuths, ranges, attrs):
    """The focused image as a DataArray (azimuth, range), complex64, coordinates in meters."""
    import xarray as xr

    return xr.DataArray(
        image.astype(np.complex64),
        dims=("azimuth", "range"),
        coords={
            "azimuth": ("azimuth", azimuths, {"units": "m"}),
            "range": ("range", ranges, {"units": "m", "long_name": "slant range"}),
        },
        name="image",
        attrs=attrs,
    )
