"""Reference generators: exact fBm by circulant embedding, and FFT spectral synthesis.

Three methods of :data:`anisoterrain.generators.METHODS`, each
``fn(model, geometry, *, seed, net, dtype, threads) -> ndarray (rows, cols)``:

``"exact"`` (:func:`exact_cfbs_heights`)
    A CFBS with rho = 0 as eq 10 literally says, ``f = p Bx(u) + (1 - p) By(w)``, with Bx and
    By exact fractional Brownian motions by the Davies & Harte (1987) circulant embedding of
    fractional Gaussian noise, summed cumulatively.
``"stein"`` (:func:`stein_heights`)
    An exact isotropic fractional Brownian surface (FBS) by Stein's (2002) circulant embedding
    of a modified covariance (docs/theory.md#stein).
``"spectral"`` (:func:`spectral_heights`)
    An FBS by FFT spectral synthesis, power spectrum proportional to ``|k|^-(2H+2)``: fast
    but approximate (periodic, and its variogram bends away from the power law at both ends).

All three generate a bounded domain, the whole ``geometry.shape``, and return the part
``geometry.window`` of it (so a window equals the crop, at the cost of the whole). Their
Gaussian draws come from the project's counter-based generator,
``anisoterrain._shared._core.normals(seed, process, (0, 0, rows, cols), 2)``, one complex normal per
frequency of the FFT grid (a pure function of seed, process and frequency index), with the
process numbers of ``crates/anisoterrain-core/src/rng.rs``. The FFT grid depends on the
shape, so unlike an MPD world with an explicit ``world_scale``, another shape is another
terrain. ``scipy.fft`` splits its work by whole 1-D lines, so the result does not depend on
``threads`` (the tests check it); across machines it may differ by FFT rounding (~1e-15
relative).

References
----------
Davies, R. B., Harte, D. S. (1987). Tests for Hurst effect. Biometrika 74(1), 95-101.
Wood, A. T. A., Chan, G. (1994). Simulation of stationary Gaussian processes in [0, 1]^d.
J. Comput. Graph. Stat. 3(4), 409-432.
Stein, M. L. (2002). Fast and exact simulation of fractional Brownian surfaces. J. Comput.
Graph. Stat. 11(3), 587-599.
Saupe, D. (1988). Algorithms for random fractals. In Peitgen & Saupe (eds), The Science of
Fractal Images, Springer, 71-136.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import scipy.fft as sfft

from .._shared import _core
from .._shared.errors import AnisoterrainError
from .._shared.typing import Dtype, Net
from .._shared.validate import check_int, check_memory, cpu_count
from ..models.base import CFBS, FBS, Model
from .cfbs_lattice import cfbs_axes, compose_cfbs
from .geometry import Geometry

__all__ = [
    "PROCESS_EXACT_X",
    "PROCESS_EXACT_Y",
    "PROCESS_SPECTRAL",
    "PROCESS_STEIN",
    "davies_harte_fgn",
    "exact_cfbs_heights",
    "fbm_davies_harte",
    "fgn_autocovariance",
    "hermitian_noise",
    "spectral_heights",
    "spectral_norm_lags",
    "spectral_power",
    "spectral_variogram",
    "stein_constants",
    "stein_covariance",
    "stein_grid",
    "stein_heights",
    "synthesize",
]

# Process numbers of the counter-based generator (PROCESS_* in crates/anisoterrain-core/src/rng.rs).
PROCESS_EXACT_X = 3
PROCESS_EXACT_Y = 4
PROCESS_STEIN = 5
PROCESS_SPECTRAL = 6

# Eigenvalues of a circulant embedding below -EIGEN_RTOL * max are an error; above it, rounding.
EIGEN_RTOL = 1e-10


# --- shared pieces ------------------------------------------------------------------------


def _require_bounded(geometry: Geometry, method: str):
    if geometry.explicit_world:
        raise AnisoterrainError(
            f"world_scale cannot be used with method={method!r}: the exact and spectral methods generate "
            "one bounded domain (the given shape), not an unbounded world; world_scale applies to method='mpd'"
        )


def _check_grid_memory(nbytes: float, method: str, shape, grid):
    """Refuse, with a MemoryError, a periodic grid whose arrays would not fit in the memory
    available now (the random draws are allocated in Rust, where an allocation failure aborts
    the process)."""
    check_memory(
        nbytes,
        f"shape {tuple(shape)} needs a periodic grid of {grid[0]} x {grid[1]} for method={method!r}, which",
        "use a smaller shape or method='mpd'",
    )


def _workers(threads):
    return cpu_count() if threads is None else int(threads)


def _complex_normals(seed: int, process: int, shape, stream: int = 1) -> np.ndarray:
    """Standard complex normals A + iB (A, B independent N(0, 1)), one per node of ``shape``,
    a pure function of (seed, process, node) under normal stream version ``stream``."""
    rows, cols = shape
    pairs = _core.normals(seed, process, (0, 0, rows, cols), 2, stream)
    return np.ascontiguousarray(pairs).view(np.complex128)[..., 0]


def hermitian_noise(pairs: np.ndarray, m_cols: int) -> np.ndarray:
    r"""Hermitian white noise on the half spectrum, from pairs of standard normals.

    ``pairs`` has shape (m_rows, m_cols // 2 + 1, 2) (both sizes even). Returns complex
    :math:`\eta_k` for frequencies :math:`k = (k_1, k_2)`, :math:`0 \le k_2 \le m_{cols}/2`,
    such that its Hermitian extension :math:`\eta_{-k} = \bar\eta_k` has
    :math:`E|\eta_k|^2 = 1` and independent components: :math:`(A + iB)/\sqrt 2` at every
    frequency, but real (:math:`\eta = A`) at the four self-conjugate ones, and in the columns
    :math:`k_2 = 0` and :math:`m_{cols}/2` rows :math:`k_1 > m_{rows}/2` are the conjugates of
    rows :math:`m_{rows} - k_1` (their own draws are not used). ``pairs`` is overwritten.
    """
    m_rows = pairs.shape[0]
    eta = np.ascontiguousarray(pairs).view(np.complex128)[..., 0]
    eta *= math.sqrt(0.5)
    for col in (0, m_cols // 2):
        column = eta[:, col]
        for row in (0, m_rows // 2):
            column[row] = column[row].real * math.sqrt(2.0)
        column[m_rows // 2 + 1 :] = np.conj(column[1 : m_rows // 2][::-1])
    return eta


def synthesize(spectrum: np.ndarray, m_cols: int, rows: int, cols: int, workers: int = 1) -> np.ndarray:
    r"""The real field :math:`y(x) = \sum_k X_k e^{2\pi i\, k \cdot x / m}` from its half
    spectrum ``X`` (shape (m_rows, m_cols // 2 + 1), Hermitian in the sense of
    :func:`hermitian_noise`), at the first ``rows`` x ``cols`` nodes of the periodic grid.

    With :math:`X_k = a_k \eta_k` (a_k >= 0 and even, a_{-k} = a_k; eta from
    :func:`hermitian_noise`), y is Gaussian with
    :math:`\operatorname{Cov}[y(x), y(x + s)] = \sum_k a_k^2 \cos(2\pi\, k \cdot s / m)`
    over the whole grid; a_k = sqrt(lambda_k / M) realises the circulant with eigenvalues
    lambda_k on M nodes exactly (Wood & Chan 1994). The inverse transform runs along the
    columns of the spectrum first, then along the rows that are needed only. ``spectrum`` is
    overwritten.
    """
    half = sfft.ifft(spectrum, axis=0, norm="forward", overwrite_x=True, workers=workers)
    return sfft.irfft(half[:rows], n=m_cols, axis=1, norm="forward", workers=workers)[:, :cols]


def _sqrt_eigenvalues(eigenvalues: np.ndarray, what: str) -> np.ndarray:
    """sqrt of a circulant's eigenvalues, in place; rounding-level negatives become 0.

    Raises ValueError if one is below ``-EIGEN_RTOL * max``: the embedding is then not
    nonnegative definite and the method would not be exact.
    """
    top = float(eigenvalues.max())
    low = float(eigenvalues.min())
    if not top > 0 or low < -EIGEN_RTOL * top:
        raise AnisoterrainError(
            f"the circulant embedding of {what} is not nonnegative definite "
            f"(eigenvalue {low:.3g}, largest {top:.3g}); the exact method cannot be used here"
        )
    np.maximum(eigenvalues, 0.0, out=eigenvalues)
    return np.sqrt(eigenvalues, out=eigenvalues)


def _even_fast_len(target: float) -> int:
    """The smallest even integer >= target whose half scipy.fft finds fast (2, 3, 5, 7, 11-smooth)."""
    return 2 * sfft.next_fast_len(max(1, math.ceil(target / 2)))


def _finish(field: np.ndarray, geometry: Geometry, dtype: Dtype) -> np.ndarray:
    row0, col0, rows, cols = geometry.window
    return np.ascontiguousarray(field[row0 : row0 + rows, col0 : col0 + cols], dtype=dtype)


# --- Davies-Harte: exact 1D fBm, and the CFBS made of two ---------------------------------


def fgn_autocovariance(hurst: float, n: int) -> np.ndarray:
    r"""Autocovariance of unit-variance fractional Gaussian noise at lags 0 .. n.

    .. math:: \gamma(k) = \tfrac{1}{2}\left(|k+1|^{2H} - 2|k|^{2H} + |k-1|^{2H}\right)

    the covariance of the unit-step increments of fBm with Var[B(t + h) - B(t)] = |h|^(2H).
    """
    k = np.arange(n + 1, dtype=float)
    two_h = 2.0 * float(hurst)
    return 0.5 * (np.abs(k + 1) ** two_h - 2 * k**two_h + np.abs(k - 1) ** two_h)


def davies_harte_fgn(hurst: float, n: int, *, seed: int, process: int, threads=None, stream=1) -> np.ndarray:
    r"""``n`` values of unit-variance fractional Gaussian noise, exactly (Davies & Harte 1987).

    The Toeplitz covariance of the n values is embedded in the circulant of size
    ``m = 2N`` (``N >= n`` a fast FFT length) with first row
    :math:`(\gamma(0), \ldots, \gamma(N), \gamma(N-1), \ldots, \gamma(1))`, whose eigenvalues
    :math:`\lambda = \mathrm{FFT}(c)` are nonnegative for fGn (Craigmile 2003). With
    :math:`\xi_j = A_j + i B_j` standard complex normals,

    .. math:: W = \operatorname{Re}\, \mathrm{FFT}\!\left(\sqrt{\lambda / m}\; \xi\right)

    has covariance exactly :math:`\gamma(|j - k|)` (Wood & Chan 1994), and ``W[:n]`` is
    returned. ``xi_j`` is ``_core.normals(seed, process, (0, j, 1, 1), 2, stream)``.
    """
    n = check_int("n", n, minimum=1)
    half = sfft.next_fast_len(n)
    gamma = fgn_autocovariance(hurst, half)
    row = np.concatenate([gamma, gamma[-2:0:-1]])
    m = row.size
    eigen = _sqrt_eigenvalues(sfft.fft(row, workers=1).real, f"fractional Gaussian noise (H = {hurst:g})")
    xi = _complex_normals(seed, process, (1, m), stream)[0]
    xi *= eigen / math.sqrt(m)
    return sfft.fft(xi, overwrite_x=True, workers=_workers(threads)).real[:n].copy()


def fbm_davies_harte(hurst: float, step_sd: float, count: int, *, seed: int, process: int, threads=None, stream=1):
    r"""Exact fBm at ``count`` equally spaced nodes, starting at 0.

    ``B[0] = 0`` and ``B[k] = step_sd * sum_{j < k} W_j`` with ``W`` from
    :func:`davies_harte_fgn`, so that :math:`\operatorname{Var}[B_{j+k} - B_j] = s^2 k^{2H}`
    with ``s = step_sd``.
    """
    out = np.zeros(int(count))
    if count > 1:
        noise = davies_harte_fgn(hurst, count - 1, seed=seed, process=process, threads=threads, stream=stream)
        np.cumsum(noise * step_sd, out=out[1:])
    return out


def exact_cfbs_heights(model: Model, geometry: Geometry, *, seed: int, net: Net, dtype: Dtype, threads=None, stream=1):
    r"""A CFBS with exact fBm processes: method ``"exact"``.

    .. math:: f(x, y) = p\, B_x(u) + (1 - p)\, B_y(w)

    (eq 10; ``u``, ``w`` the grid coordinates turned by the model's azimuth), with ``B_x``,
    ``B_y`` independent exact fBm (Davies & Harte 1987) on the 1-D lattices of
    :func:`anisoterrain.generators.cfbs_lattice.cfbs_axes` (spacing ``delta`` pixels): a lag of ``k``
    nodes has variance :math:`\sigma^2 (k \delta / L)^{2H}` with L the reference length in
    pixels. The increment variance is then eq 13 with rho = 0, exactly along the model's
    axes (and, off the axes of a turned model, up to the linear interpolation between nodes
    a quarter pixel apart). ``net`` is ignored. The processes are drawn over the spans of
    the whole shape (processes 3 and 4), and only the window is composed.

    Raises
    ------
    ValueError
        For a model that is not a CFBS, for rho != 0 (eq 13's cross term is then not a valid
        variogram, docs/theory.md#rho-and-the-cross-term; ``method="mpd"`` realises rho as correlated draws), and for
        an explicit ``world_scale``.
    """
    if not isinstance(model, CFBS):
        raise AnisoterrainError(
            f"method='exact' generates a CFBS from two exact 1-D fBm; got a {type(model).__name__} "
            "(use method='stein' for an exact FBS)"
        )
    if model.rho != 0.0:
        raise AnisoterrainError(
            f"method='exact' accepts rho = 0 only, got rho={model.rho!r}: for rho != 0 eq 13's cross term is not "
            "a valid variogram (docs/theory.md#rho-and-the-cross-term), so no exact field has it; "
            "method='mpd' realises rho as "
            "correlated Gaussian draws of the two 1-D processes"
        )
    _require_bounded(geometry, "exact")
    rows, cols = geometry.shape
    delta, (u0, nu), (w0, nw) = cfbs_axes(model, geometry, window=(0, 0, rows, cols))
    length = geometry.reference_length
    axes = []
    for process, fbm, start, count in ((PROCESS_EXACT_X, model.bx, u0, nu), (PROCESS_EXACT_Y, model.by, w0, nw)):
        step_sd = fbm.sigma * (delta / length) ** fbm.hurst
        draws = dict(seed=seed, process=process, threads=threads, stream=stream)
        values = fbm_davies_harte(fbm.hurst, step_sd, count, **draws)
        axes.append((start, values))
    return compose_cfbs(model, geometry, tuple(axes), dtype=dtype, threads=threads)


# --- Stein: exact isotropic 2D fBm ----------------------------------------------------------


def stein_constants(hurst: float):
    r"""(R, c0, c2, beta) of Stein's (2002) modified covariance for alpha = 2H (docs/theory.md#stein).

    R = 1 for H <= 0.75: beta = 0, c2 = alpha / 2, c0 = 1 - alpha / 2. Otherwise R = 2:

    .. math::

        \beta = \frac{\alpha (2 - \alpha)}{3 R (R^2 - 1)}, \quad
        c_2 = \frac{\alpha - \beta (R - 1)^2 (R + 2)}{2}, \quad
        c_0 = \beta (R - 1)^3 + 1 - c_2
    """
    alpha = 2.0 * float(hurst)
    if hurst <= 0.75:
        return 1.0, 1.0 - alpha / 2.0, alpha / 2.0, 0.0
    big_r = 2.0
    beta = alpha * (2.0 - alpha) / (3.0 * big_r * (big_r**2 - 1.0))
    c2 = (alpha - beta * (big_r - 1.0) ** 2 * (big_r + 2.0)) / 2.0
    c0 = beta * (big_r - 1.0) ** 3 + 1.0 - c2
    return big_r, c0, c2, beta


def stein_covariance(r, hurst: float) -> np.ndarray:
    r"""Stein's modified covariance c(r), a valid isotropic covariance on R^2 (Stein 2002).

    .. math::

        c(r) = \begin{cases} c_0 - r^{\alpha} + c_2 r^2 & 0 \le r \le 1 \\
                             \beta (R - r)^3 / r & 1 \le r \le R \\
                             0 & r \ge R \end{cases}

    with alpha = 2H and the constants of :func:`stein_constants`.
    """
    big_r, c0, c2, beta = stein_constants(hurst)
    r = np.asarray(r, dtype=float)
    out = np.zeros_like(r)
    inner = r <= 1.0
    ri = r[inner]
    out[inner] = c0 - ri ** (2.0 * hurst) + c2 * ri * ri
    if beta:
        outer = (r > 1.0) & (r < big_r)
        ro = r[outer]
        out[outer] = beta * (big_r - ro) ** 3 / ro
    return out


def stein_grid(shape, hurst: float):
    """(spacing, (m_rows, m_cols)) of Stein's embedding for a terrain of ``shape``.

    The spacing (Stein's units per pixel) makes the terrain's diagonal 1, so every pair of its
    points is within the range r <= 1 where c(r) = c0 - r^alpha + c2 r^2. The periodic grid
    has ``m >= (n - 1) + R / spacing`` nodes along an axis of n pixels (periods P >= side + R),
    so that no periodic image of c reaches a lag inside the terrain; each m is even and a fast
    FFT size.
    """
    rows, cols = shape
    diagonal = math.hypot(rows - 1, cols - 1)
    big_r = stein_constants(hurst)[0]
    return 1.0 / diagonal, (_even_fast_len(rows - 1 + big_r * diagonal), _even_fast_len(cols - 1 + big_r * diagonal))


def _stein_sqrt_eigenvalues(hurst: float, spacing: float, grid, workers: int = 1) -> np.ndarray:
    """sqrt(lambda) on the nonnegative-frequency quarter of the periodic grid.

    The circulant's first row is the periodized covariance sum_k c(|x + P k|), with
    P = m * spacing per axis; as c vanishes beyond R < P only the images k in {0, -1} of each
    axis can contribute. The periodization of a positive definite function is positive
    definite on the torus, so lambda >= 0 up to rounding. The row is even along both axes, so
    its DFT is the DCT-I of its quarter (0 .. m/2 along each axis).
    """
    m_rows, m_cols = grid
    big_r = stein_constants(hurst)[0]
    # Squared distances of each axis's two images, near (j) and far (m - j), for j = 0 .. m/2.
    images = []
    for m in (m_rows, m_cols):
        j = np.arange(m // 2 + 1, dtype=float)
        images.append(((j * spacing) ** 2, ((m - j) * spacing) ** 2))
    quarter = np.zeros((m_rows // 2 + 1, m_cols // 2 + 1))
    # Row blocks keep the temporaries small (fresh large allocations are slow to fault in).
    block = max(1, (1 << 18) // quarter.shape[1])
    for start in range(0, quarter.shape[0], block):
        out = quarter[start : start + block]
        for dy2 in images[0]:
            dy2 = dy2[start : start + block, None]
            for dx2 in images[1]:
                if dy2.min() + dx2.min() < big_r**2:
                    out += stein_covariance(np.sqrt(dy2 + dx2[None, :]), hurst)
    eigen = sfft.dctn(quarter, type=1, workers=workers)
    return _sqrt_eigenvalues(eigen, f"Stein's covariance (H = {hurst:g})")


@functools.lru_cache(maxsize=2)
def _stein_sqrt_eigenvalues_cached(hurst: float, spacing: float, grid: tuple, workers: int) -> np.ndarray:
    """:func:`_stein_sqrt_eigenvalues`, read-only; the last two (H, shape, workers) are kept,
    as the eigenvalues depend on (H, shape) only and runs over seeds reuse them."""
    value = _stein_sqrt_eigenvalues(hurst, spacing, grid, workers)
    value.flags.writeable = False
    return value


def stein_heights(model: Model, geometry: Geometry, *, seed: int, net: Net, dtype: Dtype, threads=None, stream=1):
    r"""An exact isotropic FBS by Stein's (2002) method: method ``"stein"``.

    With the terrain scaled so that its diagonal is 1 (``spacing`` Stein units per pixel,
    :func:`stein_grid`), a stationary Gaussian field Y with covariance ``c`` of
    :func:`stein_covariance` is drawn exactly by circulant embedding on a periodic grid (Wood &
    Chan 1994), and

    .. math:: X(x) = Y(x) - Y(0) + \sqrt{2 c_2}\,(x_1 Z_1 + x_2 Z_2)

    with independent normals Z1, Z2 (a linear term, docs/theory.md#stein) has
    :math:`\operatorname{Var}[X(x) - X(y)] = 2 |x - y|^{2H}` for every pair in the terrain.
    The heights are :math:`f = \sigma X / (\sqrt{2}\, (s L)^H)` (s the spacing, L the reference
    length in pixels), so that

    .. math:: \operatorname{Var}[f(x + h) - f(x)] = \sigma^2 (|h| / L)^{2H}

    exactly, for every lag h in pixels. Y is :func:`synthesize` with a_k = sqrt(lambda_k / M),
    lambda the eigenvalues of :func:`stein_grid`'s embedding; its noise is
    :func:`hermitian_noise` of the normals of process 5 at node (k1, k2) of the half spectrum,
    and Z1, Z2 are the pair of process 5 at node (row -1, col 0). R = 2 for
    H > 0.75 makes the periodic grid (1 + 2 sqrt 2)^2 ~ 15 times the terrain (for a square),
    against (1 + sqrt 2)^2 ~ 6 times for R = 1. ``net`` is ignored.

    Raises
    ------
    ValueError
        For a model that is not an FBS, an explicit ``world_scale``, or (never expected) a
        clearly negative embedding eigenvalue.
    MemoryError
        For a periodic grid that would not fit in the memory available now.
    """
    if not isinstance(model, FBS):
        raise AnisoterrainError(
            f"method='stein' generates an isotropic FBS; got a {type(model).__name__} "
            "(use method='exact' for a CFBS with rho = 0)"
        )
    _require_bounded(geometry, "stein")
    rows, cols = geometry.shape
    if rows == 1 and cols == 1:
        return np.zeros((1, 1), dtype=dtype)
    hurst = model.hurst
    spacing, grid = stein_grid((rows, cols), hurst)
    # The half spectrum (complex) and the eigenvalues' quarter, with some room for temporaries.
    _check_grid_memory(1.25 * (16 * grid[0] * (grid[1] // 2 + 1) + 2 * grid[0] * grid[1]), "stein", (rows, cols), grid)
    sqrt_eigen = _stein_sqrt_eigenvalues_cached(float(hurst), float(spacing), tuple(grid), _workers(threads))
    m_rows, m_cols = grid
    pairs = _core.normals(seed, PROCESS_STEIN, (0, 0, m_rows, m_cols // 2 + 1), 2, stream)
    spectrum = hermitian_noise(pairs, m_cols)
    del pairs
    # a_k = sqrt(lambda_k / M), unfolding the even quarter along the rows, a block at a time.
    fold = np.minimum(np.arange(m_rows), m_rows - np.arange(m_rows))
    norm = 1.0 / math.sqrt(m_rows * m_cols)
    block = max(1, (1 << 18) // spectrum.shape[1])
    for start in range(0, m_rows, block):
        stop = min(start + block, m_rows)
        spectrum[start:stop] *= sqrt_eigen[fold[start:stop]] * norm
    field = synthesize(spectrum, m_cols, rows, cols, _workers(threads))
    del spectrum
    field -= field[0, 0]
    z1, z2 = _core.normals(seed, PROCESS_STEIN, (-1, 0, 1, 1), 2, stream)[0, 0]
    c2 = stein_constants(hurst)[2]
    slope = math.sqrt(2.0 * c2) * spacing
    field += slope * (np.arange(cols) * z1)[None, :] + slope * (np.arange(rows) * z2)[:, None]
    field *= model.sigma / (math.sqrt(2.0) * (spacing * geometry.reference_length) ** hurst)
    return _finish(field, geometry, dtype)


# --- spectral synthesis -------------------------------------------------------------------


def spectral_power(grid, hurst: float) -> np.ndarray:
    r"""Unnormalised power of each frequency of a periodic grid (m_rows, m_cols).

    .. math:: P(k) = |k|^{-(2H + 2)}, \qquad k = 2\pi\,(j_x / m_{cols},\; j_y / m_{rows})

    in radians per pixel, with signed integer frequencies j (FFT order) and P(0) = 0.
    """
    m_rows, m_cols = grid
    ky = 2.0 * np.pi * sfft.fftfreq(m_rows)
    kx = 2.0 * np.pi * sfft.fftfreq(m_cols)
    k2 = ky[:, None] ** 2 + kx[None, :] ** 2
    k2[0, 0] = 1.0
    power = k2 ** (-(hurst + 1.0))
    power[0, 0] = 0.0
    return power


def spectral_variogram(power: np.ndarray, lags, axis: str) -> np.ndarray:
    r"""Exact expected mean squared increment of the spectral field along a grid axis.

    For the unit-amplitude field of :func:`synthesize` with a_k = sqrt(P(k)),

    .. math:: E[(f(x + h) - f(x))^2] = 2 \sum_k P(k)\,(1 - \cos(k \cdot h))

    evaluated for lags ``h`` (pixels) along ``axis`` ("x": columns, "y": rows).
    """
    along = 1 if axis == "x" else 0
    return _marginal_variogram(power.sum(axis=1 - along), lags)


def _marginal_variogram(marginal: np.ndarray, lags) -> np.ndarray:
    """:func:`spectral_variogram` from the power summed over the other axis (``marginal``)."""
    lags = np.asarray(lags, dtype=float)
    k = 2.0 * np.pi * sfft.fftfreq(marginal.size)
    return 2.0 * (marginal[None, :] * (1.0 - np.cos(lags[:, None] * k[None, :]))).sum(axis=1)


#: Rows of the periodic grid that the spectral method handles at once (its float64 temporaries).
_SPECTRAL_BLOCK = 256


def _spectral_noise(seed: int, grid, hurst: float, stream: int, ctype):
    """The half spectrum ``sqrt(P(k)) eta_k`` as ``ctype`` (eta: :func:`hermitian_noise` of the
    normals of process 6), and :func:`spectral_power` summed over rows (one value per column, in
    FFT order) and over columns (one per row), a block of rows at a time.

    Stream 1 draws node (k1, k2)'s pair as its first two normals (as every release did);
    stream 2 as the first normals of nodes (k1, 2 k2) and (k1, 2 k2 + 1), which its SIMD lanes
    give without a private block per node. ``sqrt(P)`` is computed in the spectrum's precision.
    """
    m_rows, m_cols = grid
    half = m_cols // 2 + 1
    real = np.dtype(ctype).type(0).real.dtype
    twice = np.full(half, 2.0)
    twice[0] = twice[-1] = 1.0  # m_cols is even: columns 0 and m_cols / 2 are their own mirrors
    per_column, per_row = np.zeros(half), np.zeros(m_rows)
    spectrum = np.empty((m_rows, half), dtype=ctype)
    for r0 in range(0, m_rows, _SPECTRAL_BLOCK):
        rows = min(_SPECTRAL_BLOCK, m_rows - r0)
        if stream == 1:
            pairs = _core.normals(seed, PROCESS_SPECTRAL, (r0, 0, rows, half), 2, 1)
        else:
            pairs = _core.normals(seed, PROCESS_SPECTRAL, (r0, 0, rows, 2 * half), 1, 2).reshape(rows, half, 2)
        block = spectrum[r0 : r0 + rows]
        block[...] = pairs.view(np.complex128)[..., 0]
        ky = (2.0 * np.pi * sfft.fftfreq(m_rows)[r0 : r0 + rows]).astype(real)
        kx = (2.0 * np.pi * sfft.rfftfreq(m_cols)).astype(real)
        k2 = ky[:, None] ** 2 + kx[None, :] ** 2
        if r0 == 0:
            k2[0, 0] = 1.0
        root = np.exp(np.log(k2) * real.type(-(hurst + 1.0) / 2.0))  # sqrt(P) = |k|^-(H+1)
        if r0 == 0:
            root[0, 0] = 0.0
        power = np.square(root, dtype=np.float64)
        per_column += power.sum(axis=0)
        per_row[r0 : r0 + rows] = power @ twice
        root *= real.type(math.sqrt(0.5))
        block *= root
    for col in (0, m_cols // 2):
        column = spectrum[:, col]
        for row in (0, m_rows // 2):
            column[row] = column[row].real * math.sqrt(2.0)
        column[m_rows // 2 + 1 :] = np.conj(column[1 : m_rows // 2][::-1])
    # Full column order (FFT order): columns j and m_cols - j share a power.
    return spectrum, np.concatenate([per_column, per_column[1:-1][::-1]]), per_row


def _synthesize_in_place(spectrum: np.ndarray, m_cols: int, shape, scale: float, workers: int) -> np.ndarray:
    """:func:`synthesize` in the spectrum's own memory: the transform along the columns in place,
    then the real transform along the rows a block at a time, each block's output written over
    its own spectrum rows (a row of ``m_cols`` reals fits in ``m_cols / 2 + 1`` complex values),
    and the ``shape`` = (rows, cols) field, times ``scale``, compacted to the front of the buffer.
    Returns a C-contiguous view of that buffer; ``spectrum`` is consumed."""
    rows, cols = shape
    spectrum = sfft.ifft(spectrum, axis=0, norm="forward", overwrite_x=True, workers=workers)
    real = spectrum.real.dtype
    flat = spectrum.view(real).reshape(-1)  # row r holds m_cols + 2 reals from r * (m_cols + 2)
    for r0 in range(0, rows, _SPECTRAL_BLOCK):
        r1 = min(r0 + _SPECTRAL_BLOCK, rows)
        field = sfft.irfft(spectrum[r0:r1], n=m_cols, axis=1, norm="forward", workers=workers)
        for r in range(r0, r1):  # row r moves to r * cols <= r * width: forward copies never clobber
            np.multiply(field[r - r0, :cols], scale, out=flat[r * cols : (r + 1) * cols], casting="same_kind")
    return flat[: rows * cols].reshape(rows, cols)


def spectral_norm_lags(shape) -> np.ndarray:
    """The lags (pixels) over which :func:`spectral_heights` fits its normalisation: up to 12
    log-spaced integers from 1 to a quarter of the smaller side longer than 1 (at least 1)."""
    sides = [n for n in shape if n > 1] or [2]
    top = max(1, (min(sides) - 1) // 4)
    return np.unique(np.round(np.geomspace(1, top, 12)).astype(int))


def spectral_heights(model: Model, geometry: Geometry, *, seed: int, net: Net, dtype: Dtype, threads=None, stream=1):
    r"""An FBS by FFT spectral synthesis (Saupe 1988): method ``"spectral"``, an approximation.

    On the periodic grid of the smallest even fast FFT sizes covering the shape,

    .. math:: f(x) = a \sum_k \sqrt{P(k)}\, \eta_k\, e^{i k \cdot x}

    (:func:`synthesize`) with P of :func:`spectral_power` and Hermitian white noise eta
    (:func:`hermitian_noise` of the normals of process 6 on the half spectrum), so that
    Cov[f(x), f(x + s)] = a^2 sum_k P(k) cos(k . s). The field is periodic over the grid, its
    large lags lack the frequencies below the grid's fundamental, and its small lags lack those
    above Nyquist, so its mean squared increment follows ``|h|^(2H)`` only in between
    (docs/exact-generators.md gives the numbers).

    Normalisation: ``a`` is chosen so that the field's exact expected mean squared increment
    (:func:`spectral_variogram`, computed from its own spectrum) matches the model's
    sigma^2 (|h| / L)^(2H) in the least-squares sense of log variance, over the lags of
    :func:`spectral_norm_lags` along x and y. Where both follow the power law, the match then
    holds at every scale, the scale L (pixels) included, which the heights need not contain.
    ``net`` is ignored.

    Raises
    ------
    ValueError
        For a model that is not an FBS or an explicit ``world_scale``.
    MemoryError
        For a grid that would not fit in the memory available now.
    """
    if not isinstance(model, FBS):
        raise AnisoterrainError(f"method='spectral' generates an isotropic FBS; got a {type(model).__name__}")
    _require_bounded(geometry, "spectral")
    rows, cols = geometry.shape
    if rows == 1 and cols == 1:
        return np.zeros((1, 1), dtype=dtype)
    grid = (_even_fast_len(rows), _even_fast_len(cols))
    ctype = np.complex64 if np.dtype(dtype) == np.float32 else np.complex128
    # The half spectrum in ``ctype`` and a block of float64 rows.
    itemsize = np.dtype(ctype).itemsize
    _check_grid_memory(
        itemsize * grid[0] * (grid[1] // 2 + 1) + 64.0 * _SPECTRAL_BLOCK * grid[1], "spectral", (rows, cols), grid
    )
    spectrum, per_column, per_row = _spectral_noise(seed, grid, model.hurst, stream, ctype)
    log_ratio = []
    for marginal, side in ((per_column, cols), (per_row, rows)):
        if side > 1:
            lags = spectral_norm_lags((rows, cols))
            target = model.increment_variance(lags / geometry.reference_length, 0.0)
            log_ratio.append(np.log(target) - np.log(_marginal_variogram(marginal, lags)))
    amplitude = math.exp(0.5 * float(np.mean(np.concatenate(log_ratio))))
    field = _synthesize_in_place(spectrum, grid[1], (rows, cols), amplitude, _workers(threads))
    if geometry.window == (0, 0, rows, cols) and field.dtype == np.dtype(dtype):
        return field
    return _finish(field, geometry, dtype)
