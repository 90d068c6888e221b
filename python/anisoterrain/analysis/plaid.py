r"""The plaid index: how much of a terrain's slope runs in ridges locked to the grid's axes.

A field built from parts that each vary along one grid axis (a sum of 1-D processes along x and y,
or midpoint displacement on a square lattice) has ridges and creases parallel to the rows and
columns: in the Fourier domain its gradient power sits on the axes ``k_x = 0`` and ``k_y = 0``.
:func:`plaid_index` measures that share against the share an isotropic field with the same radial
spectrum would have:

.. math::

    s = \frac{\sum_{k \in A} |k|^2 |\hat f(k)|^2}{\sum_{k} |k|^2 |\hat f(k)|^2}, \qquad
    s_0 = \frac{\sum_{k \in A} \bar G(|k|)}{\sum_{k} \bar G(|k|)}, \qquad
    \text{plaid} = \frac{s - s_0}{1 - s_0}

over the frequencies between the second harmonic and the inscribed Nyquist circle, ``A`` those
within ``tolerance`` degrees of an axis, and ``G-bar`` the gradient power averaged over rings of
``|k|`` (the isotropic field's expected power at that frequency). An isotropic field reads about
0, a field whose gradient power lies wholly on the axes reads 1. The heights are the gradient's
finite differences (no edge jump between the first and last row), with missing points set to
zero slope, under a Hann taper (Harris 1978) so that the DEM's edges do not leak onto the axes.
"""

from __future__ import annotations

import math

import numpy as np

from .._shared.errors import AnisoterrainError

__all__ = ["PLAID_TOLERANCE", "plaid_index"]

#: Degrees either side of a grid axis counted as "on the axis".
PLAID_TOLERANCE = 3.0


def _tapered_gradients(heights):
    """Finite-difference gradients (per pixel) of ``heights``, NaN as zero, under a 2-D Hann taper."""
    gx = np.diff(heights, axis=1)[:-1, :]
    gy = np.diff(heights, axis=0)[:, :-1]
    gx, gy = np.where(np.isfinite(gx), gx, 0.0), np.where(np.isfinite(gy), gy, 0.0)
    rows, cols = gx.shape
    taper = np.outer(np.hanning(rows), np.hanning(cols))
    return (gx - gx[taper > 0].mean()) * taper, (gy - gy[taper > 0].mean()) * taper


def plaid_index(dem, tolerance=PLAID_TOLERANCE, azimuth=0.0):
    """The share of the gradient spectrum's power within ``tolerance`` degrees of the grid axes,
    relative to an isotropic field's (module docstring): about 0 isotropic, 1 all on the axes.

    Parameters
    ----------
    dem : Grid, ndarray, xarray.DataArray, str or PathLike
        Heights (NaN where missing), read by :func:`anisoterrain.grid.as_grid`; at least 16 x 16.
    tolerance : float
        Half-width in degrees of the sectors around the axes, in (0, 45).
    azimuth : float
        The axes measured, degrees counter-clockwise from the grid's x axis (and that + 90): 0 for the
        grid's own; a CFBS's ``azimuth`` for the weave along its model axes. An azimuth counts in array
        index space (column, row), as the pixels are square.

    Returns
    -------
    float

    Examples
    --------
    A CFBS by midpoint displacement on the grid's axes is a sum of a function of x and one of y, all plaid;
    an exact isotropic field is not.

    >>> import anisoterrain as at
    >>> plaid_index(at.generate(at.CFBS(0.5, 0.5), 129, seed=2)) > 0.5
    True
    >>> abs(plaid_index(at.generate(at.FBS(0.5), 129, seed=2, method="stein"))) < 0.1
    True
    >>> turned = at.generate(at.CFBS(0.5, 0.5, azimuth=30.0), 129, seed=2, method="exact")
    >>> plaid_index(turned) < 0.2, plaid_index(turned, azimuth=30.0) > 0.5
    (True, True)
    """
    from .._shared.validate import check_number
    from ..grid import as_grid

    tolerance = check_number("tolerance", tolerance, 0.0, 45.0, lo_open=True, hi_open=True)
    heights = np.asarray(as_grid(dem).heights, dtype=float)
    if min(heights.shape) < 16:
        raise AnisoterrainError(f"dem must be at least 16 x 16 points, got {heights.shape[0]} x {heights.shape[1]}")
    gx, gy = _tapered_gradients(heights)
    power = np.abs(np.fft.fft2(gx)) ** 2 + np.abs(np.fft.fft2(gy)) ** 2
    rows, cols = power.shape
    ky, kx = np.meshgrid(np.fft.fftfreq(rows), np.fft.fftfreq(cols), indexing="ij")
    radius = np.hypot(kx, ky)
    ring = (radius >= 2.0 / min(rows, cols)) & (radius <= 0.5)
    azimuth = check_number("azimuth", azimuth)
    angle = np.mod(np.degrees(np.arctan2(ky, kx)) - azimuth, 90.0)  # 0 (or 90) on one of the two axes
    on_axis = ring & ((angle <= tolerance) | (angle >= 90.0 - tolerance))
    if not power[ring].sum() > 0:
        raise AnisoterrainError("dem must have some slope, got a flat DEM")
    bins = np.minimum((radius / 0.5 * 64).astype(int), 64)
    counts = np.bincount(bins[ring], minlength=65)
    mean = np.bincount(bins[ring], weights=power[ring], minlength=65) / np.maximum(counts, 1)
    isotropic = mean[bins]
    share = power[on_axis].sum() / power[ring].sum()
    share0 = isotropic[on_axis].sum() / isotropic[ring].sum()
    return float((share - share0) / (1.0 - share0)) if math.isfinite(share0) else math.nan
