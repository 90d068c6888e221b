r"""Generators of band models (:class:`~anisoterrain.band_models.Bands`, and
:class:`~anisoterrain.band_models.AFBF` through its K-band approximation).

.. math:: f(\mathrm{col}, \mathrm{row}) = \sum_k X_k(t_k), \qquad t_k = p_k\,\mathrm{col} + q_k\,\mathrm{row}

Band k runs along its lattice direction (p_k, q_k) (:func:`~anisoterrain.band_models.lattice_direction`),
so every pixel projects onto an integer t_k. Its process X_k is drawn at the nodes of a coarse
lattice, node J at t = m J with m = max(|p|, |q|): consecutive nodes are
``delta = m / sqrt(p^2 + q^2)`` pixels apart along the band (between 1 and sqrt 2), and their
frequencies end at the grid's Nyquist frequency along the band, so the band does not alias into
other directions. The other integers t are filled by a Kaiser-windowed sinc
(``crates/anisoterrain-core/src/bands.rs``), which passes through the nodes, tile by tile of the
window over each tile's own projection range. The bands are drawn and added
:data:`BAND_GROUP` at a time, so memory stays near the output's. At node lags the
increment variance of band k is :math:`\sigma_k^2 (j \delta / L)^{2H_k}`.

``"mpd"`` (:func:`bands_mpd_heights`)
    Each X_k a window-addressable 1D MPD on its coarse lattice (the CFBS's 1D MPD, eq 4-5,
    coarsest nodes ``world_scale`` nodes apart, draws of process 9 at (node, k)): windows are
    crops, an explicit ``world_scale`` makes one unbounded world per seed, Dask chunks and tiles
    work, and the result does not depend on the thread count.
``"exact"`` (:func:`bands_exact_heights`)
    Each X_k an exact fBm at its coarse nodes by the Davies & Harte (1987) circulant embedding
    of fractional Gaussian noise (:func:`anisoterrain.generators.exact.fgn_autocovariance`),
    complex normals of process 10 at (j, k), over the span of the whole shape.

Theory: ``docs/theory.md#beyond-the-cfbs``.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.fft as sfft

from .._shared import _core
from .._shared.typing import Dtype, Net
from .._shared.validate import check_memory
from ..models.bands import AFBF, Bands
from ..models.base import _power
from .exact import _require_bounded, _sqrt_eigenvalues, fgn_autocovariance
from .geometry import Geometry

__all__ = [
    "PROCESS_BANDS_EXACT",
    "PROCESS_BANDS_MPD",
    "band_fgn",
    "band_layout",
    "bands_exact_heights",
    "bands_mpd_heights",
    "with_bands",
]

# Process numbers of the counter-based generator (PROCESS_BANDS_* in crates/anisoterrain-core/src/rng.rs).
PROCESS_BANDS_MPD = 9
PROCESS_BANDS_EXACT = 10


def _as_bands(model) -> Bands:
    return model.band_approximation() if isinstance(model, AFBF) else model


def band_layout(model: Bands):
    """[(p, q, delta)] for each band: its lattice direction and coarse node spacing in pixels."""
    out = []
    for p, q in model.directions():
        out.append((p, q, max(abs(p), abs(q)) / math.hypot(p, q)))
    return out


#: Bands whose coarse nodes are drawn and added to the heights together. The heights are
#: widened to f64, the group added in order and rounded back once per group, so in float32 the
#: result depends on this number (never on windows or threads): it is part of the output's
#: definition and must not change.
BAND_GROUP = 32


def _check_band_memory(model: Bands, geometry: Geometry, dtype: Dtype):
    rows, cols = geometry.window[2:]
    group = band_layout(model)[:BAND_GROUP]
    nodes = sum((abs(p) * cols + abs(q) * rows) / max(abs(p), abs(q)) + 16 for p, q, _ in group)
    out = rows * cols * np.dtype(dtype).itemsize
    check_memory(out + 32.0 * nodes, f"a {rows} x {cols} {dtype} field of {len(model)} bands")


def _sum_in_groups(layout, geometry: Geometry, dtype: Dtype, threads, values_of):
    """The window's heights: bands added :data:`BAND_GROUP` at a time, ``values_of(group)``
    giving the coarse node values of the bands in ``group`` (a range of band indices), drawn only
    when their group is added."""
    rows, cols = geometry.window[2:]
    out = np.zeros((rows, cols), dtype=dtype)
    for first in range(0, len(layout), BAND_GROUP):
        group = range(first, min(first + BAND_GROUP, len(layout)))
        dirs = [layout[k][:2] for k in group]
        values = values_of(group)
        _core.bands_compose_into(
            out, dirs, [start for start, _ in values], [v for _, v in values], geometry.window, threads
        )
    return out


def _mpd_table(hurst: float, sigma: float, world_scale: int, length: float):
    """(coarse_sd, level_sd) of a 1D MPD with v(j) = sigma^2 (j / length)^(2H) at node lag j
    (eq 5: a midpoint deviates from its ends' mean with variance v(s/2) - v(s)/4), every level
    at once (the same operations level by level as one at a time)."""
    levels = int(world_scale).bit_length() - 1
    h = (int(world_scale) >> np.arange(levels, dtype=np.int64)) / length
    var = sigma**2 * (_power(h / 2.0, 2 * hurst) - _power(h, 2 * hurst) / 4.0)
    table = np.sqrt(np.maximum(var, 0.0))
    coarse = math.sqrt(0.5 * sigma**2 * _power(world_scale / length, 2 * hurst))
    return coarse, table


def bands_mpd_heights(model, geometry: Geometry, *, seed: int, net: Net, dtype: Dtype, threads=None, stream=1):
    """A band model by one window-addressable 1D MPD per band (``net`` is ignored); the
    processes of a group of bands are drawn in one parallel call."""
    bands = _as_bands(model)
    _check_band_memory(bands, geometry, dtype)
    layout = band_layout(bands)
    dirs = [(p, q) for p, q, _ in layout]
    spans = _core.bands_spans(dirs, geometry.window)
    levels = int(geometry.world_scale).bit_length() - 1

    def values_of(group):
        tables = [
            _mpd_table(bands.hurst[k], bands.sigma[k], geometry.world_scale, geometry.reference_length / layout[k][2])
            for k in group
        ]
        coarse = [c for c, _ in tables]
        level_sd = np.array([t for _, t in tables], dtype=float).reshape(len(group), levels)
        own = [spans[k] for k in group]
        drawn = _core.bands_mpd1d(seed, list(group), geometry.world_scale, coarse, level_sd, own, threads, stream)
        return [(span[0], v) for span, v in zip(own, drawn)]

    return _sum_in_groups(layout, geometry, dtype, threads, values_of)


def band_fgn(hurst: float, n: int, *, seed: int, band: int, stream: int = 1) -> np.ndarray:
    r"""``n`` values of unit-variance fractional Gaussian noise for band ``band``, exactly.

    Davies & Harte (1987) as :func:`anisoterrain.generators.exact.davies_harte_fgn`: the
    circulant of size m = 2N (N >= n a fast FFT length) with first row
    (gamma(0) .. gamma(N), gamma(N-1) .. gamma(1)) has eigenvalues lambda >= 0, and
    Re FFT(sqrt(lambda / m) xi) has covariance gamma(|j - k|); here xi_j is the complex normal
    ``_core.normals(seed, 10, (band, j, 1, 1), 2, stream)``, so every band has its own draws.
    """
    half = sfft.next_fast_len(int(n))
    gamma = fgn_autocovariance(hurst, half)
    row = np.concatenate([gamma, gamma[-2:0:-1]])
    m = row.size
    eigen = _sqrt_eigenvalues(sfft.fft(row, workers=1).real, f"fractional Gaussian noise (H = {hurst:g})")
    pairs = _core.normals(seed, PROCESS_BANDS_EXACT, (band, 0, 1, m), 2, stream)
    xi = np.ascontiguousarray(pairs).view(np.complex128)[0, :, 0]
    xi *= eigen / math.sqrt(m)
    return sfft.fft(xi, overwrite_x=True, workers=1).real[:n].copy()


def bands_exact_heights(model, geometry: Geometry, *, seed: int, net: Net, dtype: Dtype, threads=None, stream=1):
    """A band model with exact (Davies-Harte) fBm at every band's coarse nodes (``net`` is ignored).

    The processes cover the spans of the whole shape, so a window equals the crop.
    """
    _require_bounded(geometry, "exact")
    bands = _as_bands(model)
    _check_band_memory(bands, geometry, dtype)
    layout = band_layout(bands)
    dirs = [(p, q) for p, q, _ in layout]
    rows, cols = geometry.shape
    spans = _core.bands_spans(dirs, (0, 0, rows, cols))

    def path(k):
        hurst, sigma, delta = bands.hurst[k], bands.sigma[k], layout[k][2]
        step_sd = sigma * (delta / geometry.reference_length) ** hurst
        values = np.zeros(spans[k][1])
        if values.size > 1:
            np.cumsum(band_fgn(hurst, values.size - 1, seed=seed, band=k, stream=stream) * step_sd, out=values[1:])
        return spans[k][0], values

    return _sum_in_groups(layout, geometry, dtype, threads, lambda group: [path(k) for k in group])


def with_bands(methods: dict) -> dict:
    """``methods`` with ``"mpd"`` and ``"exact"`` sending band models to this module."""
    out = dict(methods)
    for name, band_fn in (("mpd", bands_mpd_heights), ("exact", bands_exact_heights)):
        base = methods[name]

        def route(model, geometry, *, _base=base, _band=band_fn, **options):
            if isinstance(model, (Bands, AFBF)):
                return _band(model, geometry, **options)
            return _base(model, geometry, **options)

        route.__doc__ = base.__doc__
        out[name] = route
    return out
