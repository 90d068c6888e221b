r"""The Hurst function beta(theta) of a terrain, from periodogram slopes per angular sector.

Line increments of an anisotropic fractional Brownian field see its smallest Hurst index in
every direction (Bonami & Estrade 2003), so the directional H(theta) of the eq 6-9 estimator
cannot show beta(theta). The spectrum can: an AFBF has spectral density
:math:`\tau(\theta) |\xi|^{-2\beta(\theta) - 2}`, and a band along u with Hurst exponent H puts
the 1D spectrum :math:`\propto |\kappa|^{-2H-1}` on the line of wave vectors parallel to u,
so that the power of a sector in a ring of radius r decays in both cases as :math:`r^{-2\beta-1}`. So,
for each azimuth theta, :func:`hurst_function`

1. removes the least-squares plane from the terrain and tapers it with a 2D Hann window
   (the terrain is not periodic; the taper keeps the leakage of its edges below the spectrum),
2. takes the periodogram :math:`|\hat f(\xi)|^2` on the FFT grid (frequencies in cycles per
   meter when ``pixel_size`` is given, per pixel otherwise),
3. sums it over the cells of the sector of wave vectors within ``half_width`` degrees of
   theta (modulo 180, widened to :data:`TRANSVERSE_HALO` bins either side of its axis) in
   log-spaced radial bins between ``frequencies``, divided by each bin's radial width: the
   radial power density, which decays as :math:`r^{-2\beta - 1}` both for an AFBF
   (r dr dtheta cells of density :math:`r^{-2\beta-2}`) and for a band (its whole line spectrum
   :math:`\kappa^{-2H-1}`),
4. fits density ~ c r^s by a Whittle-type contrast (unbiased for the gamma-distributed
   periodogram sums, unlike a line through their logs): beta = (-s - 1) / 2.

The azimuth is that of the wave vector: a band along u(phi) is seen at theta = phi. Measured on
exact four-band fields of 256 x 256 (bands along the axes and diagonals, H = 0.3 to 0.7, eight
independent Cholesky references, default settings; ``tests/test_hurst_function.py``): bias
within +-0.08 and spread 0.08 to 0.19 per field. A band is one 1D process, so its sector holds
one periodogram line of about 100 frequencies over less than a decade: the spread falls only
as 1/sqrt(side). An AFBF's sector averages several bands and is steadier. A sector that holds no
band (a K-band field with few bands) sees only leakage, and its beta means nothing.

References
----------
Bonami A., Estrade A. (2003). Anisotropic analysis of some Gaussian models. J. Fourier Anal.
Appl. 9(3), 215-236.
Bierme H., Richard F. (2008). Estimation of anisotropic Gaussian fields through Radon
transform. ESAIM: Probab. Stat. 12, 30-50.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._shared import validate as v
from .._shared.errors import AnisoterrainError

__all__ = ["TRANSVERSE_HALO", "HurstFunction", "hurst_function"]

#: Frequency bins on either side of a sector's axis that always belong to it: the Hann taper
#: spreads a band's line spectrum over about three bins across, which a narrow sector near the
#: origin would otherwise cut.
TRANSVERSE_HALO = 1.5


@dataclass(frozen=True)
class HurstFunction:
    """Result of :func:`hurst_function`.

    Attributes
    ----------
    azimuth : ndarray
        Directions, degrees counter-clockwise from +x.
    beta : ndarray
        The estimated Hurst function at each azimuth (NaN where a sector had too few cells).
    slope : ndarray
        The fitted log-log slope of the sector's radial power density (beta = (-slope - 1) / 2).
    frequencies : (float, float)
        The radial range fitted, in cycles per unit of ``pixel_size``.
    half_width : float
        Half the sector's opening, degrees.
    """

    azimuth: np.ndarray
    beta: np.ndarray
    slope: np.ndarray
    frequencies: tuple
    half_width: float


def _detrended_taper(z: np.ndarray) -> np.ndarray:
    rows, cols = z.shape
    y, x = np.mgrid[0:rows, 0:cols]
    design = np.column_stack([np.ones(z.size), x.ravel(), y.ravel()])
    coef, *_ = np.linalg.lstsq(design, z.ravel(), rcond=None)
    flat = z - (design @ coef).reshape(z.shape)
    return flat * np.outer(np.hanning(rows), np.hanning(cols))


def _whittle_slope(log_r: np.ndarray, density: np.ndarray) -> float:
    r"""Slope s of density ~ c r^s by the Whittle-type contrast sum(log mu + y / mu).

    A periodogram sum over a bin is its mean times a gamma variable of unit mean whose shape
    grows with the bin's size; a least-squares line through log sums would be biased by the
    log of that variable (E log of one exponential is -0.58), this contrast is not, since
    E[y / mu] = 1 at the truth. c is profiled out: c(s) = mean(y r^-s).
    """
    from scipy.optimize import minimize_scalar

    scale = float(np.mean(density))

    def contrast(slope):
        return len(log_r) * np.log(np.mean(density / scale * np.exp(-slope * log_r))) + slope * log_r.sum()

    return float(minimize_scalar(contrast, bounds=(-6.0, 2.0), method="bounded", options={"xatol": 1e-7}).x)


def hurst_function(dem, directions=None, *, half_width=7.5, frequencies=None, bins=12, pixel_size=1.0):
    r"""Estimate beta(theta) by periodogram slopes per angular sector (module docstring).

    Parameters
    ----------
    dem : array_like or xarray.DataArray, shape (rows, cols)
        Heights; row index along +y, column index along +x. NaN is not allowed.
    directions : array_like, optional
        Azimuths in degrees; 0, 15, ..., 165 by default.
    half_width : float
        Half-opening of each sector in degrees, in (0, 90].
    frequencies : (float, float), optional
        Radial range of the fit in cycles per unit of ``pixel_size``; by default from
        8 / (min side) to 0.25 cycles per pixel.
    bins : int
        Log-spaced radial bins in that range (>= 3).
    pixel_size : float or (dx, dy)
        Pixel size, meters.

    Returns
    -------
    HurstFunction

    Raises
    ------
    ValueError
        For a terrain that is not 2D or smaller than 16 x 16, non-finite heights, or bad options.
    """
    z = np.asarray(getattr(dem, "values", dem), dtype=float)
    if z.ndim != 2 or min(z.shape) < 16:
        raise AnisoterrainError(f"dem must be a 2D array of at least 16 x 16, got shape {z.shape}")
    if not np.all(np.isfinite(z)):
        raise AnisoterrainError("dem must hold finite heights only, got NaN or inf")
    dx, dy = v.check_pair("pixel_size", pixel_size, unit=" (meters)")
    half_width = v.check_number("half_width", half_width, 0.0, 90.0, lo_open=True)
    bins = v.check_int("bins", bins, minimum=3, maximum=200)
    azimuth = np.atleast_1d(np.arange(0.0, 180.0, 15.0) if directions is None else np.asarray(directions, dtype=float))
    for a in azimuth:
        v.check_number("directions", a)
    rows, cols = z.shape
    if frequencies is None:
        lo, hi = 8.0 / min(rows, cols) / max(dx, dy), 0.25 / max(dx, dy)
    else:
        lo, hi = v.check_pair("frequencies", frequencies)
        if not lo < hi:
            raise AnisoterrainError(f"frequencies must be (low, high) with low < high, got {frequencies!r}")
    power = np.abs(np.fft.fft2(_detrended_taper(z))) ** 2
    fy = np.fft.fftfreq(rows, d=dy)[:, None]
    fx = np.fft.fftfreq(cols, d=dx)[None, :]
    radius = np.hypot(fx, fy)
    angle = np.degrees(np.arctan2(np.broadcast_to(fy, power.shape), np.broadcast_to(fx, power.shape)))
    edges = np.geomspace(lo, hi, bins + 1)
    which_bin = np.digitize(radius, edges) - 1
    inside = (which_bin >= 0) & (which_bin < bins)
    beta = np.full(len(azimuth), np.nan)
    slope = np.full(len(azimuth), np.nan)
    centres = np.sqrt(edges[:-1] * edges[1:])
    widths = np.diff(edges)
    bin_size = max(1.0 / (cols * dx), 1.0 / (rows * dy))
    for i, a in enumerate(azimuth):
        off = np.abs(np.mod(angle - a + 90.0, 180.0) - 90.0)
        across = radius * np.sin(np.radians(off)) / bin_size
        cell = inside & ((off <= half_width) | (across <= TRANSVERSE_HALO))
        sums = np.bincount(which_bin[cell], weights=power[cell], minlength=bins)
        ok = sums > 0
        if ok.sum() < 3:
            continue
        s = _whittle_slope(np.log(centres[ok]), sums[ok] / widths[ok])
        slope[i] = s
        beta[i] = (-s - 1.0) / 2.0
    return HurstFunction(azimuth=azimuth, beta=beta, slope=slope, frequencies=(lo, hi), half_width=half_width)
