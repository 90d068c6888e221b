r"""Fourier filtering with a power spectrum fitted to a model's increment variance: method ``"fourier"``.

A Gaussian field with a power spectrum ``P(k)`` on a periodic ``m x m`` grid has the exact mean
squared increment (Wood & Chan 1994; :func:`~anisoterrain.generation.exact.spectral_variogram`)

.. math:: E[(f(x + h) - f(x))^2] = 2 \sum_k P(k)\,\big(1 - \cos(k \cdot h)\big).

This generator writes ``P`` as a non-negative sum of basis spectra, each the power law
``|k|^{-3}`` on one ring of ``|k|`` (log-spaced, :data:`RINGS` of them) and, for an anisotropic
model, one sector of directions (:data:`SECTORS` over half a turn), and finds the weights by
non-negative least squares (Lawson & Hanson 1974) so that the field's increment variance matches
the model's :meth:`~anisoterrain.models.Model.increment_variance` in relative terms at lags of
every octave from one pixel to half the shape, along :data:`LATTICE_DIRECTIONS`. A model is
therefore generated from its one definition, whatever its form: an FBS, a two-regime
(:class:`~anisoterrain.models.ScaleBreakFBS`) field that keeps both exponents and the break, or an
anisotropic model, whose spectrum is then a smooth function of the direction (no power locked on
the grid's axes, unlike the sums of 1-D processes of a CFBS or the midpoint lattice). Smoothness
between neighbouring rings and sectors is asked for by a small penalty on their differences
(:data:`SMOOTHING`).

The periodic grid is square, at least :data:`PADDING` times the larger side: its fundamental lies
below the longest lag fitted, and the lags fitted are far from the period.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.fft as sfft

from .._shared import _core
from .._shared.errors import AnisoterrainError
from .._shared.typing import Dtype, Net
from ..models.base import Model
from .exact import _check_grid_memory, _even_fast_len, _finish, _require_bounded, _workers, hermitian_noise, synthesize
from .geometry import Geometry

__all__ = ["LATTICE_DIRECTIONS", "PROCESS_FOURIER", "fitted_power", "fourier_field", "fourier_heights"]

#: Process of the counter-based draws (the bytes of "fourier " read as a little-endian integer).
PROCESS_FOURIER = int.from_bytes(b"fourier ", "little")
#: Rings of |k| (log-spaced from the grid's fundamental to the corner of the Nyquist square).
RINGS = 28
#: Sectors of direction over half a turn for an anisotropic model (one for an isotropic one).
SECTORS = 12
#: Weight of the differences between neighbouring basis weights (relative to the fitted level).
SMOOTHING = 0.005
#: The periodic grid's side over the shape's larger side.
PADDING = 1.5
#: Integer lag directions (dx, dy) at which the increment variance is matched (0 to 162 degrees).
LATTICE_DIRECTIONS = (
    (1, 0),
    (3, 1),
    (2, 1),
    (1, 1),
    (1, 2),
    (1, 3),
    (0, 1),
    (-1, 3),
    (-1, 2),
    (-1, 1),
    (-2, 1),
    (-3, 1),
)


def _is_isotropic(model: Model, reference_length: float) -> bool:
    r = np.array([1.0, 1.0, math.sqrt(0.5)]) * reference_length
    v = np.asarray(model.increment_variance(np.array([r[0], 0.0, r[2]]), np.array([0.0, r[1], r[2]])), dtype=float)
    return bool(np.ptp(v) <= 1e-9 * v.max())


def _lags(directions, longest: float):
    """(t, p, q) multiples t of each direction (p, q) from length 1 to ``longest`` pixels."""
    out = []
    for p, q in directions:
        norm = math.hypot(p, q)
        steps = np.unique(np.round(np.geomspace(1.0, max(longest / norm, 1.0), 24)).astype(int))
        out += [(int(t), p, q) for t in steps]
    return np.array(out, dtype=float)


def _basis(side: int, sectors: int):
    """Per frequency of the ``side x side`` grid: its basis index (-1 for k = 0) and the basis value."""
    freq = 2.0 * np.pi * sfft.fftfreq(side)
    ky, kx = np.meshgrid(freq, freq, indexing="ij")
    k = np.hypot(kx, ky)
    edges = np.geomspace(2.0 * np.pi / side, math.pi * math.sqrt(2.0) * (1 + 1e-9), RINGS + 1)
    ring = np.clip(np.searchsorted(edges, k, side="right") - 1, 0, RINGS - 1)
    sector = np.floor(np.mod(np.degrees(np.arctan2(ky, kx)), 180.0) / (180.0 / sectors)).astype(int) % sectors
    index = ring * sectors + sector
    index[0, 0] = -1
    k[0, 0] = 1.0
    return index, k**-3.0


def _design(index, value, side, sectors, lags):
    """The increment variance of every basis spectrum at every lag (t p, t q): (lags, bases)."""
    count = RINGS * sectors
    iy, ix = np.indices(index.shape)
    keep = index >= 0
    columns = []
    rows = []
    for p, q in {(int(p), int(q)) for _, p, q in lags}:
        u = np.mod(p * ix + q * iy, side)[keep]  # k . (p, q) = 2 pi u / side
        marginal = np.bincount(index[keep] * side + u, weights=value[keep], minlength=count * side)
        marginal = marginal.reshape(count, side)
        mine = (lags[:, 1] == p) & (lags[:, 2] == q)
        phase = 2.0 * np.pi * np.outer(lags[mine, 0], np.arange(side)) / side
        rows.append(np.flatnonzero(mine))
        columns.append(2.0 * (1.0 - np.cos(phase)) @ marginal.T)
    design = np.empty((len(lags), count))
    for where, block in zip(rows, columns):
        design[where] = block
    return design


def _smoothing_rows(sectors: int) -> np.ndarray:
    """Differences of neighbouring weights: ring to ring, and sector to sector (cyclic)."""
    count = RINGS * sectors
    rows = []
    for j in range(count):
        ring, sector = divmod(j, sectors)
        if ring + 1 < RINGS:
            rows.append((j, j + sectors))
        if sectors > 1:
            rows.append((j, ring * sectors + (sector + 1) % sectors))
    out = np.zeros((len(rows), count))
    for i, (a, b) in enumerate(rows):
        out[i, a], out[i, b] = 1.0, -1.0
    return out


def fitted_power(model: Model, side: int, reference_length: float, longest: float):
    """The power spectrum (side, side) whose exact increment variance best matches the model's.

    Parameters
    ----------
    model : Model
        Any model; its lags are in units of ``reference_length``.
    side : int
        The periodic grid's side (even).
    reference_length : float
        L in pixels.
    longest : float
        The longest lag matched, in pixels.

    Returns
    -------
    (ndarray, float)
        The power of every frequency (FFT order) and the largest relative misfit of the
        increment variance over the lags matched.
    """
    from scipy.optimize import nnls

    sectors = 1 if _is_isotropic(model, reference_length) else SECTORS
    directions = LATTICE_DIRECTIONS if sectors > 1 else ((1, 0), (0, 1), (1, 1))
    lags = _lags(directions, longest)
    target = np.asarray(
        model.increment_variance(
            lags[:, 0] * lags[:, 1] / reference_length, lags[:, 0] * lags[:, 2] / reference_length
        ),
        dtype=float,
    )
    index, value = _basis(side, sectors)
    design = _design(index, value, side, sectors, lags) / target[:, None]
    level = float(np.sum(design.sum(axis=1)) / np.sum(design.sum(axis=1) ** 2))  # flat weights' best scale
    penalty = SMOOTHING * math.sqrt(len(lags)) * _smoothing_rows(sectors) / level
    weights, _ = nnls(np.vstack([design, penalty]), np.concatenate([np.ones(len(lags)), np.zeros(len(penalty))]))
    misfit = float(np.max(np.abs(design @ weights - 1.0)))
    power = np.where(index >= 0, weights[np.maximum(index, 0)] * value, 0.0)
    return power, misfit


def fourier_field(model: Model, shape, reference_length: float, *, seed: int, highpass=None, threads=None, stream=1):
    """A field of ``model`` on ``shape`` pixels (float64) by Fourier filtering (module docstring).

    ``highpass``, a length in pixels, keeps only the part of the spectrum that a Gaussian
    smoothing of that standard deviation removes, in power: ``P(k) (1 - exp(-|k|^2 s^2))``, the
    complement of the smoothed field's power (:func:`anisoterrain.generate_like` adds a DEM's
    smoothed heights to it).
    """
    rows, cols = shape
    side = _even_fast_len(PADDING * max(rows, cols, 8))
    _check_grid_memory(48.0 * side * side, "fourier", (rows, cols), (side, side))
    power, _ = fitted_power(model, side, reference_length, max(min(rows, cols) / 2.0, 2.0))
    if highpass is not None:
        freq = 2.0 * np.pi * sfft.fftfreq(side)
        k2 = freq[:, None] ** 2 + freq[None, :] ** 2
        power *= 1.0 - np.exp(-k2 * float(highpass) ** 2)
    pairs = _core.normals(seed, PROCESS_FOURIER, (0, 0, side, side // 2 + 1), 2, stream)
    spectrum = hermitian_noise(pairs, side)
    del pairs
    spectrum *= np.sqrt(power[:, : side // 2 + 1])
    return synthesize(spectrum, side, rows, cols, _workers(threads))


def fourier_heights(model: Model, geometry: Geometry, *, seed: int, net: Net, dtype: Dtype, threads=None, stream=1):
    """Method ``"fourier"`` of :func:`anisoterrain.generate` (module docstring): any model, its
    increment variance matched by the power spectrum; ``net`` is ignored.

    Raises
    ------
    ValueError
        For an explicit ``world_scale`` (the field is periodic over its own grid, not a window of a world).
    """
    if not isinstance(model, Model):
        raise AnisoterrainError(f"model must be an anisoterrain model, got {type(model).__name__}")
    _require_bounded(geometry, "fourier")
    rows, cols = geometry.shape
    field = fourier_field(model, (rows, cols), geometry.reference_length, seed=seed, threads=threads, stream=stream)
    field -= field[0, 0]
    return _finish(field, geometry, dtype)
