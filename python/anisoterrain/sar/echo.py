"""Stripmap SAR raw data (baseband echoes) of point targets and of a small DEM scene.

A platform flies a straight line along azimuth at speed v, transmitting a linear FM chirp of
bandwidth B and length T_p at the carrier f0 once every 1 / PRF seconds (slow time eta), and
samples the demodulated echo at the rate f_s (fast time tau). A target at azimuth position x_k
with closest-approach slant range R_k (reached at eta_k = x_k / v) returns, with the exact
hyperbolic range R(eta) = sqrt(R_k^2 + v^2 (eta - eta_k)^2) (Cumming & Wong 2005, eq 4.27),

.. math::

    s(\\eta, \\tau) = a_k\\, G(\\psi)\\, \\mathrm{rect}\\!\\left(\\frac{\\tau - 2R/c}{T_p}\\right)
        e^{-j 4 \\pi f_0 R / c}\\, e^{j \\pi K_r (\\tau - 2R/c)^2}, \\qquad K_r = B / T_p,

where psi is the angle off broadside along track, sin(psi) = v (eta - eta_k) / R(eta), and G
the two-way amplitude pattern of an antenna of length L_a: ``beam="sinc"`` the uniform
aperture's sinc^2(L_a sin(psi) / lambda), within its first nulls; ``beam="rect"`` an ideal
beam, 1 within the one-way -3 dB beamwidth 0.886 lambda / L_a and 0 outside (whose focused
response is the textbook sinc of azimuth resolution L_a / 2).

Two ways to build the echo, same model:

* ``method="direct"``: the formula evaluated at every sample of every pulse of every target
  (the reference; cost targets x pulses x chirp samples);
* ``method="sinc"``: each target's delayed impulse is put on the fast-time grid with a 16-tap
  Kaiser-windowed sinc (a fractional delay, accurate to about -60 dB within the chirp's band),
  and every pulse is convolved with the sampled chirp by FFT (cost targets x pulses x 16);
  the way to simulate a DEM scene.

A DEM scene (:func:`scene_echo`) is one scatterer per facet of the image simulation
(:mod:`.image`): at the facet's azimuth and slant range, amplitude sqrt(sigma0 A) (so that its
power is the facet's sigma0 times its area), and a phase uniform on (-pi, pi], the argument of
two standard normals of the node's counter-based stream (process 8), so reproducible from a seed.

References
----------
Cumming, I. G. & Wong, F. H. (2005). Digital Processing of Synthetic Aperture Radar Data:
Algorithms and Implementation, ch. 4 and 6. Artech House.
Franceschetti, G., Migliaccio, M., Riccio, D. & Schirinzi, G. (1992). SARAS: a synthetic
aperture radar (SAR) raw signal simulator. IEEE Trans. Geosci. Remote Sens. 30(1), 110-123.
Laakso, T. I., Valimaki, V., Karjalainen, M. & Laine, U. K. (1996). Splitting the unit delay:
tools for fractional delay filter design. IEEE Signal Processing Magazine 13(1), 30-60.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import ClassVar

import numpy as np

from .._shared.errors import AnisoterrainError
from .._shared.options import AZIMUTH, COORDINATE, Choice, Integer, Options, Real, Rule, Seed, refuse_unknown, take
from .._shared.validate import check_array, check_int, check_number, check_positive
from ._checks import dem_array

__all__ = [
    "PROCESS_SCATTERER_PHASE",
    "SPEED_OF_LIGHT",
    "EchoSpec",
    "Radar",
    "chirp",
    "fractional_delay_table",
    "kaiser_sinc",
    "point_echo",
    "scene_echo",
]

#: Speed of light in vacuum, m/s.
SPEED_OF_LIGHT = 299_792_458.0
#: The generator's process number for scatterer phases (crates/anisoterrain-core/src/rng.rs).
PROCESS_SCATTERER_PHASE = 8

_BEAMS = ("sinc", "rect")
_TAPS = 16  # fractional-delay taps of the "sinc" method
_KAISER_BETA = 7.0
_CHUNK = 1 << 22  # (target, pulse, tap) triples per accumulation step
_MARGIN = 64  # fast-time samples recorded beyond the nearest and farthest echo


@dataclasses.dataclass(frozen=True)
class Radar:
    """A stripmap SAR: waveform, platform and antenna (C-band defaults, close to ERS/Sentinel-1).

    Parameters
    ----------
    carrier : float
        Carrier frequency f0, Hz (5.405 GHz, C band).
    bandwidth : float
        Chirp bandwidth B, Hz (50 MHz: 0.886 c / (2B) = 2.66 m slant-range resolution, unweighted).
    pulse_length : float
        Chirp duration T_p, s (20 us).
    sampling_rate : float
        Complex sampling rate f_s of fast time, Hz, > B (60 MHz).
    prf : float
        Pulse repetition frequency, Hz, > the Doppler bandwidth (1700 Hz).
    speed : float
        Platform speed v, m/s (7500).
    antenna_length : float
        Azimuth antenna length L_a, m (10: 5 m azimuth resolution).
    altitude : float
        Height of the track, m (700 km).
    incidence : float
        Centre incidence angle, degrees (35); sets the scene's slant range.
    beam : {"sinc", "rect"}
        Azimuth antenna pattern (see the module docstring).
    """

    carrier: float = 5.405e9
    bandwidth: float = 50e6
    pulse_length: float = 20e-6
    sampling_rate: float = 60e6
    prf: float = 1700.0
    speed: float = 7500.0
    antenna_length: float = 10.0
    altitude: float = 700e3
    incidence: float = 35.0
    beam: str = "sinc"

    def __post_init__(self):
        for name, unit in (
            ("carrier", " Hz"),
            ("bandwidth", " Hz"),
            ("pulse_length", " s"),
            ("sampling_rate", " Hz"),
            ("prf", " Hz"),
            ("speed", " m/s"),
            ("antenna_length", " m"),
            ("altitude", " m"),
        ):
            object.__setattr__(self, name, check_positive(name, getattr(self, name), unit))
        incidence = check_number("incidence", self.incidence, 0, 90, lo_open=True, hi_open=True, unit=" degrees")
        object.__setattr__(self, "incidence", incidence)
        if self.beam not in _BEAMS:
            raise AnisoterrainError(f"beam must be one of {list(_BEAMS)}, got {self.beam!r}")
        if not self.sampling_rate > self.bandwidth:
            raise AnisoterrainError(
                f"sampling_rate must exceed the bandwidth ({self.bandwidth:g} Hz), got {self.sampling_rate:g}"
            )
        if self.bandwidth >= self.carrier:
            raise AnisoterrainError(
                f"bandwidth must be below the carrier ({self.carrier:g} Hz), got {self.bandwidth:g}"
            )
        if self.antenna_length <= self.wavelength:
            raise AnisoterrainError(
                f"antenna_length must exceed the wavelength ({self.wavelength:g} m), got {self.antenna_length:g}"
            )
        if not self.prf > self.doppler_bandwidth:
            raise AnisoterrainError(
                f"prf must exceed the Doppler bandwidth 0.886 * 2 v / L_a = {self.doppler_bandwidth:.1f} Hz, got {self.prf:g}"
            )
        if self.pulse_length * self.sampling_rate < 4:
            raise AnisoterrainError(f"pulse_length must span at least 4 samples, got {self.pulse_length:g} s")

    @property
    def wavelength(self):
        """lambda = c / f0, m."""
        return SPEED_OF_LIGHT / self.carrier

    @property
    def chirp_rate(self):
        """K_r = B / T_p, Hz/s."""
        return self.bandwidth / self.pulse_length

    @property
    def beamwidth(self):
        """One-way -3 dB azimuth beamwidth 0.886 lambda / L_a, radians."""
        return 0.886 * self.wavelength / self.antenna_length

    @property
    def doppler_bandwidth(self):
        """Doppler bandwidth of the -3 dB beam, (4 v / lambda) sin(beamwidth / 2) ~ 0.886 * 2 v / L_a, Hz."""
        return 4.0 * self.speed / self.wavelength * math.sin(self.beamwidth / 2)

    @property
    def range_resolution(self):
        """Theoretical slant-range resolution (-3 dB, unweighted) 0.886 c / (2 B), m."""
        return 0.886 * SPEED_OF_LIGHT / (2 * self.bandwidth)

    @property
    def azimuth_resolution(self):
        """Theoretical azimuth resolution (-3 dB, unweighted) 0.886 v / B_D ~ L_a / 2, m."""
        return 0.886 * self.speed / self.doppler_bandwidth

    @property
    def scene_range(self):
        """Closest-approach slant range of the scene centre on flat ground, altitude / cos(incidence)."""
        return self.altitude / math.cos(math.radians(self.incidence))

    def half_aperture(self, slant_range):
        """Half the along-track distance over which a target at ``slant_range`` is in the beam, m."""
        half_angle = (
            self.beamwidth / 2 if self.beam == "rect" else math.asin(min(1.0, self.wavelength / self.antenna_length))
        )
        return np.asarray(slant_range, dtype=np.float64) * math.tan(half_angle)

    def gain(self, sin_psi):
        """Two-way amplitude pattern G at the along-track angle psi (given sin(psi))."""
        sin_psi = np.asarray(sin_psi, dtype=np.float64)
        if self.beam == "rect":
            return np.where(np.abs(sin_psi) <= math.sin(self.beamwidth / 2), 1.0, 0.0)
        u = self.antenna_length * sin_psi / self.wavelength
        return np.where(np.abs(u) < 1.0, np.sinc(u) ** 2, 0.0)

    def to_attrs(self):
        """The parameters as flat attributes (for an xarray object or a file)."""
        return {f"radar_{f.name}": getattr(self, f.name) for f in dataclasses.fields(self)}

    @classmethod
    def from_attrs(cls, attrs):
        """The radar recorded by :meth:`to_attrs`."""
        try:
            return cls(**{f.name: attrs[f"radar_{f.name}"] for f in dataclasses.fields(cls)})
        except KeyError as missing:
            raise AnisoterrainError(f"these attributes do not describe a radar: no {missing}") from None


def chirp(radar, times):
    """The baseband LFM chirp exp(j pi K_r t^2) at ``times`` (s, centred on 0), 0 outside |t| <= T_p / 2."""
    times = np.asarray(times, dtype=np.float64)
    inside = np.abs(times) <= radar.pulse_length / 2
    return np.where(inside, np.exp(1j * np.pi * radar.chirp_rate * times**2), 0.0)


def kaiser_sinc(offset, taps, beta):
    """Kaiser-windowed sinc interpolation kernel of ``taps`` taps at ``offset`` samples."""
    from scipy.special import i0

    half = taps / 2
    offset = np.asarray(offset, dtype=np.float64)
    x = np.clip(offset / half, -1.0, 1.0)
    window = i0(beta * np.sqrt(1.0 - x * x)) / i0(beta)
    return np.where(np.abs(offset) < half, np.sinc(offset) * window, 0.0)


def fractional_delay_table(taps, beta, steps=4096):
    """Kernel weights of the taps -taps/2 + 1 ... taps/2 for fractions q / steps of a sample:
    an array (steps + 1, taps); row q interpolates at ``floor(p) + q / steps``. The nearest
    row's phase error at the band edge is below 2 pi / (2 steps) of a cycle (-64 dB for 4096)."""
    lags = np.arange(-taps // 2 + 1, taps // 2 + 1)
    fractions = np.arange(steps + 1) / steps
    return kaiser_sinc(lags[None, :] - fractions[:, None], taps, beta)


def _trajectory(radar, eta, x_k, range_k):
    """Range R(eta) and two-way gain of targets (k) over pulses (m): arrays (k, m)."""
    along = radar.speed * eta[None, :] - x_k[:, None]
    slant = np.sqrt(range_k[:, None] ** 2 + along**2)
    return slant, radar.gain(along / slant)


def _direct(data, radar, eta, tau0, x_k, range_k, amplitude):
    """Evaluate the echo formula sample by sample, target by target."""
    fs = radar.sampling_rate
    span = int(math.ceil(radar.pulse_length * fs)) + 2
    n_range = data.shape[1]
    for xk, rk, ak in zip(x_k, range_k, amplitude):
        slant, gain = _trajectory(radar, eta, np.array([xk]), np.array([rk]))
        lit = np.flatnonzero(gain[0] != 0)
        if lit.size == 0:
            continue
        delay = 2.0 * slant[0, lit] / SPEED_OF_LIGHT
        first = np.ceil((delay - radar.pulse_length / 2 - tau0) * fs).astype(np.int64)
        samples = first[:, None] + np.arange(span)[None, :]
        inside = (samples >= 0) & (samples < n_range)
        t = tau0 + samples / fs - delay[:, None]
        phase = np.exp(-4j * np.pi * slant[0, lit] / radar.wavelength)
        value = (ak * gain[0, lit] * phase)[:, None] * chirp(radar, t)
        rows = np.broadcast_to(lit[:, None], samples.shape)
        data[rows[inside], samples[inside]] += value[inside]


def _impulses(shape, radar, eta, tau0, x_k, range_k, amplitude):
    """Every target's complex impulse per pulse, placed with the fractional-delay kernel."""
    n_pulses, n_range = shape
    fs = radar.sampling_rate
    real = np.zeros(n_pulses * n_range)
    imag = np.zeros(n_pulses * n_range)
    taps = np.arange(-_TAPS // 2 + 1, _TAPS // 2 + 1)
    table = fractional_delay_table(_TAPS, _KAISER_BETA)
    steps = table.shape[0] - 1
    chunk = max(1, _CHUNK // (n_pulses * _TAPS))
    for start in range(0, x_k.size, chunk):
        part = slice(start, start + chunk)
        slant, gain = _trajectory(radar, eta, x_k[part], range_k[part])
        k_idx, m_idx = np.nonzero(gain)
        slant = slant[k_idx, m_idx]
        value = amplitude[part][k_idx] * gain[k_idx, m_idx] * np.exp(-4j * np.pi * slant / radar.wavelength)
        position = (2.0 * slant / SPEED_OF_LIGHT - tau0) * fs
        base = np.floor(position).astype(np.int64)
        # every tap lies inside the record: it extends _MARGIN > _TAPS samples beyond the echoes
        index = ((m_idx * n_range + base)[:, None] + taps[None, :]).ravel()
        weight = table[np.rint((position - base) * steps).astype(np.int64)]
        real += np.bincount(index, weights=(value.real[:, None] * weight).ravel(), minlength=real.size)
        imag += np.bincount(index, weights=(value.imag[:, None] * weight).ravel(), minlength=imag.size)
    return (real + 1j * imag).reshape(shape)


def _convolve_chirp(impulses, radar):
    """Every pulse's impulses convolved (linearly) with the sampled chirp."""
    from scipy import fft

    fs = radar.sampling_rate
    half = int(math.floor(radar.pulse_length * fs / 2))
    n_range = impulses.shape[1]
    n_fft = fft.next_fast_len(n_range + 2 * half + 1)
    lags = np.arange(-half, half + 1)
    kernel = np.zeros(n_fft, dtype=np.complex128)
    kernel[lags % n_fft] = chirp(radar, lags / fs)
    spectrum = fft.fft(impulses, n=n_fft, axis=1) * fft.fft(kernel)[None, :]
    return fft.ifft(spectrum, axis=1)[:, :n_range]


def _echo_grid(radar, x_k, range_k, pulses, start_time):
    """Slow times of the pulses and (first time, count) of fast time covering every target."""
    half = radar.half_aperture(range_k)
    if start_time is None:
        start_time = float(np.min((x_k - half) / radar.speed))
    if pulses is None:
        pulses = int(math.ceil((float(np.max((x_k + half) / radar.speed)) - start_time) * radar.prf)) + 1
    pulses = check_int("pulses", pulses, minimum=1)
    eta = start_time + np.arange(pulses) / radar.prf
    far = np.sqrt(range_k**2 + half**2)
    tau0 = 2.0 * float(range_k.min()) / SPEED_OF_LIGHT - radar.pulse_length / 2 - _MARGIN / radar.sampling_rate
    tau1 = 2.0 * float(far.max()) / SPEED_OF_LIGHT + radar.pulse_length / 2 + _MARGIN / radar.sampling_rate
    n_range = int(math.ceil((tau1 - tau0) * radar.sampling_rate)) + 1
    return eta, tau0, n_range


def _targets(targets, amplitudes):
    """(azimuths, slant ranges, complex amplitudes) of N >= 1 point targets, checked."""
    targets = check_array("targets", np.atleast_2d(np.asarray(targets, dtype=np.float64)), shape=(None, 2))
    if targets.shape[0] == 0:
        raise AnisoterrainError(
            f"targets must hold at least one (azimuth m, slant range m) row, got shape {targets.shape}"
        )
    check_array("the targets' slant ranges", targets[:, 1], lo=0.0, lo_open=True)
    if amplitudes is None:
        amplitudes = np.ones(targets.shape[0], dtype=np.complex128)
    amplitudes = np.broadcast_to(np.asarray(amplitudes, dtype=np.complex128), (targets.shape[0],)).copy()
    check_array("amplitudes", amplitudes, dtype=np.complex128)
    return targets[:, 0].copy(), targets[:, 1].copy(), amplitudes


def point_echo(targets, radar=None, *, amplitudes=None, pulses=None, start_time=None, method="auto"):
    """Raw stripmap echo of point targets.

    Parameters
    ----------
    targets : array (N, 2)
        (azimuth position x_k in m, closest-approach slant range R_k in m) of each target;
        ``radar.scene_range`` is the slant range of the scene centre.
    radar : Radar, optional
        The system (C-band defaults).
    amplitudes : array (N,), optional
        Complex amplitudes a_k (1).
    pulses : int, optional
        Number of pulses; by default enough for every target to cross the whole beam.
    start_time : float, optional
        Slow time of the first pulse, s (azimuth position / v); by default when the first
        target enters the beam.
    method : {"auto", "direct", "sinc"}
        Evaluation (module docstring); "auto" is "direct" for up to 16 targets.

    Returns
    -------
    xarray.DataArray (azimuth_time, range_time), complex64
        The demodulated echo, coordinates in seconds (range_time absolute: 2 R / c), the radar
        in the attributes (:meth:`Radar.from_attrs`).

    Examples
    --------
    >>> radar = Radar(beam="rect")
    >>> echo = point_echo([[0.0, radar.scene_range]], radar)
    >>> echo.dims, echo.shape[0] > 900
    (('azimuth_time', 'range_time'), True)
    """
    import xarray as xr

    radar = Radar() if radar is None else radar
    if not isinstance(radar, Radar):
        raise AnisoterrainError(f"radar must be an anisoterrain.sar.echo.Radar, got {type(radar).__name__}")
    x_k, range_k, amplitude = _targets(targets, amplitudes)
    if method == "auto":
        method = "direct" if x_k.size <= 16 else "sinc"
    if method not in ("direct", "sinc"):
        raise AnisoterrainError(f"method must be 'auto', 'direct' or 'sinc', got {method!r}")
    eta, tau0, n_range = _echo_grid(radar, x_k, range_k, pulses, start_time)
    if eta.size * n_range > 1 << 26:
        raise AnisoterrainError(
            f"the echo would have {eta.size} x {n_range} samples; simulate fewer pulses or a smaller scene"
        )
    if method == "direct":
        data = np.zeros((eta.size, n_range), dtype=np.complex128)
        _direct(data, radar, eta, tau0, x_k, range_k, amplitude)
    else:
        data = _convolve_chirp(_impulses((eta.size, n_range), radar, eta, tau0, x_k, range_k, amplitude), radar)
    attrs = radar.to_attrs()
    attrs.update(method=method, targets=int(x_k.size))
    return xr.DataArray(
        data.astype(np.complex64),
        dims=("azimuth_time", "range_time"),
        coords={
            "azimuth_time": ("azimuth_time", eta, {"units": "s"}),
            "range_time": ("range_time", tau0 + np.arange(n_range) / radar.sampling_rate, {"units": "s"}),
        },
        name="echo",
        attrs=attrs,
    )


@dataclasses.dataclass(frozen=True)
class EchoSpec(Options):
    """How :func:`scene_echo` turns a DEM into scatterers and records their echo.

    Parameters
    ----------
    look_azimuth : float
        Look direction, degrees counter-clockwise from +x (east) toward +y (north); 90, looking
        north, by default.
    seed : int
        Seed of the scatterers' phases, in [0, 2^64) (process 8).
    reference_height : float, optional
        Height of the reference plane, meters (the DEM's mean height by default).
    pulses : int, optional
        Number of pulses (>= 1); by default the whole scene crosses the beam.
    method : {"sinc", "direct", "auto"}
        Evaluation of the echo (the module docstring; "auto" as in :func:`point_echo`).

    Examples
    --------
    >>> EchoSpec(seed=5, pulses=64).pulses
    64
    >>> EchoSpec(method="fast")
    Traceback (most recent call last):
    ...
    anisoterrain.AnisoterrainError: method must be one of 'auto', 'direct', 'sinc', got 'fast'
    """

    look_azimuth: float = 90.0
    seed: int = 0
    reference_height: float | None = None
    pulses: int | None = None
    method: str = "sinc"

    rules: ClassVar[Mapping[str, Rule]] = {
        "look_azimuth": Real(AZIMUTH, " (degrees)"),
        "seed": Seed(),
        "reference_height": Real(COORDINATE, " (meters)", optional=True),
        "pulses": Integer(minimum=1, optional=True),
        "method": Choice(("sinc", "direct", "auto")),
    }


def scene_echo(dem, pixel_size=None, radar=None, *, surface=None, echo=None, **keywords):
    """Raw stripmap echo of a (small) DEM: one scatterer per lit facet.

    Parameters
    ----------
    dem : Grid, ndarray or xarray.DataArray (rows, cols)
        Heights in meters (rows along ground range, columns along azimuth).
    pixel_size : float or (dx, dy), optional
        Node spacing in meters (from a DataArray's coordinates when omitted).
    radar : Radar, optional
        The system; its ``altitude`` and ``incidence`` place the scene.
    surface : Surface, optional
        The backscatter and land cover, as in :func:`anisoterrain.sar.simulate`
        (:class:`~anisoterrain.sar.backscatter.Surface`), or its fields ``backscatter``,
        ``backscatter_params``, ``strength`` as keywords.
    echo : EchoSpec, optional
        The look direction, the phases' seed, the reference height, the pulses and the method
        (:class:`EchoSpec`), or its fields as keywords.

    An object and its fields as keywords are not taken together.

    Returns
    -------
    xarray.DataArray
        As :func:`point_echo`; azimuth positions are relative to the scene centre.
    """
    from .backscatter import Surface

    surface = take(Surface, surface, keywords, name="surface", function="scene_echo")
    echo = take(EchoSpec, echo, keywords, name="echo", function="scene_echo")
    refuse_unknown("scene_echo", keywords)
    from .._shared import _core
    from .backscatter import resolve_model
    from .geometry import SHADOW, Placement, Sensor, node_geometry

    radar = Radar() if radar is None else radar
    heights, (dx, dy), origin, _ = dem_array(dem, pixel_size)
    sensor = Sensor(radar.altitude, radar.incidence, echo.look_azimuth)
    model = resolve_model(surface.backscatter, surface.backscatter_params)
    geo = node_geometry(heights, dx, dy, sensor, placement=Placement(echo.reference_height))
    lit = geo.valid & ((geo.mask & SHADOW) == 0) & (geo.cos_local > 0)
    sigma0 = model(np.where(lit, geo.local_incidence, 0.0))
    if surface.strength is not None:
        from .image import check_strength

        sigma0 = sigma0 * check_strength(surface.strength, heights.shape)
    g = _core.normals(echo.seed, PROCESS_SCATTERER_PHASE, (origin[0], origin[1], heights.shape[0], heights.shape[1]), 2)
    phase = np.arctan2(g[..., 1], g[..., 0])
    amplitude = np.sqrt(np.where(lit, sigma0 * geo.area, 0.0)) * np.exp(1j * phase)
    use = lit & (np.abs(amplitude) > 0)
    if not use.any():
        raise AnisoterrainError("no facet of the DEM is lit: nothing to echo")
    targets = np.column_stack([geo.azimuth[use], geo.slant_range[use]])
    result = point_echo(targets, radar, amplitudes=amplitude[use], pulses=echo.pulses, method=echo.method)
    result.attrs.update(seed=echo.seed, look_azimuth_deg=sensor.look_azimuth, scatterers=int(use.sum()))
    return result
