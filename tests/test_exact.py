"""The reference generators: exact Davies-Harte CFBS, Stein FBS, spectral FBS.

Statistics are checked against theory with fixed seeds. The sample statistic is the mean of
the squared increments over every pair of a field at a lag h, averaged over independent seeds.
For a Gaussian field with stationary increments and variogram v its expectation is v(h), and
its variance follows from v alone (Isserlis): the increments d_i, d_j at separation s have
covariance rho(s) = (v(s + h) + v(s - h) - 2 v(s)) / 2, so the spatial mean of n squared
increments has variance (2 / n^2) sum_s count(s) rho(s)^2. The tolerances are that many
standard errors, computed from the model, never from the generators' output.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.fft as sfft

import anisoterrain as at
from anisoterrain.generation import exact as ex
from anisoterrain.generation.geometry import default_world_scale

# Each statistic is accepted within Z standard errors; with the ~200 comparisons below a
# Gaussian tail of 4.5 SE (p ~ 7e-6 each) makes a false failure improbable (~1e-3 overall).
Z = 4.5


def increment_stencil(lag):
    """f(x + h) - f(x) as a stencil: ((dy, dx) offset, weight) pairs."""
    return [((0, 0), -1.0), (tuple(lag), 1.0)]


def second_difference_stencil(lag):
    """f(x + h) - 2 f(x) + f(x - h): stationary, with short-range correlation for every H."""
    dy, dx = lag
    return [((-dy, -dx), 1.0), ((0, 0), -2.0), ((dy, dx), 1.0)]


def _valid_region(stencil, shape):
    offsets = np.array([offset for offset, _ in stencil])
    lo, hi = offsets.min(axis=0), offsets.max(axis=0)
    return lo, shape[0] - (hi[0] - lo[0]), shape[1] - (hi[1] - lo[1])


def apply_stencil(field, stencil):
    """sum_a w_a f(x + o_a) at every x where the whole stencil lies inside the field."""
    lo, nr, nc = _valid_region(stencil, field.shape)
    out = np.zeros((nr, nc))
    for (dy, dx), weight in stencil:
        r, c = dy - lo[0], dx - lo[1]
        out += weight * field[r : r + nr, c : c + nc]
    return out


def stencil_covariance(variogram, stencil, sy, sx):
    """Cov of the stencil's values at separation (sy, sx): -1/2 sum_ab w_a w_b v(s + o_a - o_b),
    valid for weights summing to 0 and a field with stationary increments, variogram v."""
    total = 0.0
    for (ay, ax), wa in stencil:
        for (by, bx), wb in stencil:
            total = total - 0.5 * wa * wb * variogram(sy + ay - by, sx + ax - bx)
    return total


def mean_square_theory(variogram, stencil, shape):
    """(expectation, standard error) of the spatial mean of the squared stencil values over a
    field of ``shape``: the mean of n values with covariance C(s) has, for Gaussian values,
    Var[mean of squares] = (2 / n^2) sum_s count(s) C(s)^2 (Isserlis)."""
    _, nr, nc = _valid_region(stencil, shape)
    sy, sx = np.meshgrid(np.arange(-nr + 1, nr), np.arange(-nc + 1, nc), indexing="ij")
    cov = stencil_covariance(variogram, stencil, sy, sx)
    count = (nr - np.abs(sy)) * (nc - np.abs(sx))
    return float(cov[nr - 1, nc - 1]), float(np.sqrt(2.0 * np.sum(count * cov**2)) / (nr * nc))


def model_variogram(model, length):
    return lambda sy, sx: model.increment_variance(sx / length, sy / length)


def mean_squares(make_field, seeds, stencils):
    """{name: mean over seeds of the spatial mean of the squared stencil values}."""
    sums = dict.fromkeys(stencils, 0.0)
    for seed in seeds:
        field = make_field(seed)
        for name, stencil in stencils.items():
            sums[name] += float(np.mean(apply_stencil(field, stencil) ** 2))
    return {name: total / len(seeds) for name, total in sums.items()}


def check_against_variogram(make_field, seeds, stencils, variogram, shape, what):
    """Every stencil's mean square within Z standard errors of theory; returns
    (measured, expected, se) dicts keyed like ``stencils``."""
    measured = mean_squares(make_field, seeds, stencils)
    expected, se = {}, {}
    for name, stencil in stencils.items():
        expected[name], se[name] = mean_square_theory(variogram, stencil, shape)
        se[name] /= np.sqrt(len(seeds))
    bad = {
        name: (round(measured[name] / expected[name], 4), round(Z * se[name] / expected[name], 4))
        for name in stencils
        if abs(measured[name] - expected[name]) > Z * se[name]
    }
    assert not bad, f"{what}: stencil -> (measured / expected, allowed relative deviation): {bad}"
    return measured, expected, se


def increments(lags):
    return {("d1", tuple(lag)): increment_stencil(lag) for lag in lags}


def second_differences(lags):
    return {("d2", tuple(lag)): second_difference_stencil(lag) for lag in lags}


def slope_bound(lengths, keys, measured, expected, se):
    """(measured slope, theoretical slope, bound) of log mean square against log lag.

    A least-squares slope is sum_i w_i y_i; with each |log measured_i - log expected_i| at
    most Z se_i / expected_i (to first order), the slopes differ by at most
    sum_i |w_i| Z se_i / expected_i."""
    x = np.log(np.asarray(lengths, dtype=float))
    x = x - x.mean()
    w = x / np.dot(x, x)
    m, e, s = (np.array([d[key] for key in keys]) for d in (measured, expected, se))
    return float(np.dot(w, np.log(m))), float(np.dot(w, np.log(e))), float(np.sum(np.abs(w) * Z * s / e))


# --- Davies-Harte fBm -------------------------------------------------------------------


@pytest.mark.parametrize("hurst", [0.1, 0.3, 0.5, 0.7, 0.9])
def test_davies_harte_increment_variance(hurst):
    n, step, seeds = 2049, 0.7, range(60)
    ks = (1, 2, 8, 32, 128, 512)
    stencils = increments([(0, k) for k in ks]) | second_differences([(0, k) for k in (1, 8, 64)])

    def path(seed):
        return ex.fbm_davies_harte(hurst, step, n, seed=seed, process=ex.PROCESS_EXACT_X)[None, :]

    def variogram(sy, sx):
        return step**2 * np.abs(sx).astype(float) ** (2 * hurst)

    measured, expected, se = check_against_variogram(path, seeds, stencils, variogram, (1, n), f"fBm H={hurst}")
    np.testing.assert_allclose([expected[("d1", (0, k))] for k in ks], step**2 * np.array(ks, float) ** (2 * hurst))
    keys = [("d1", (0, k)) for k in ks]
    mslope, tslope, bound = slope_bound(ks, keys, measured, expected, se)
    assert tslope == pytest.approx(2 * hurst, abs=1e-12)
    assert abs(mslope - tslope) <= bound


def test_fgn_embedding_is_nonnegative_and_exact_covariance():
    # The circulant's first n rows/cols reproduce the fGn Toeplitz covariance, and its
    # eigenvalues are >= 0 (Craigmile 2003) for H across (0, 1).
    for hurst in (0.02, 0.25, 0.5, 0.75, 0.98):
        gamma = ex.fgn_autocovariance(hurst, 16)
        assert gamma[0] == 1.0
        # gamma(k) sums to the fBm variance: Var B(k) = sum_{i,j<k} gamma(|i-j|) = k^(2H).
        k = 7
        toeplitz = gamma[np.abs(np.subtract.outer(np.arange(k), np.arange(k)))]
        assert toeplitz.sum() == pytest.approx(k ** (2 * hurst), rel=1e-12)
        row = np.concatenate([gamma, gamma[-2:0:-1]])
        assert np.fft.fft(row).real.min() > -1e-12


def test_standard_errors_match_seed_to_seed_spread():
    # The test machinery itself: the Isserlis standard error of one field's mean square
    # equals the spread of that statistic over 300 independent exact fields (the sample
    # variance of K Gaussian values is within 1 +- Z sqrt(2 / (K - 1)) of the truth).
    model, shape, seeds = at.FBS(0.5), (65, 65), range(300)
    variogram = model_variogram(model, 64.0)
    stencils = increments([(0, 1), (8, 8)]) | second_differences([(4, 0)])
    values = {name: [] for name in stencils}
    for seed in seeds:
        field = at.generate(model, shape, seed=seed, method="stein", dtype="float64").values
        for name, stencil in stencils.items():
            values[name].append(np.mean(apply_stencil(field, stencil) ** 2))
    allowed = Z * np.sqrt(2.0 / (len(seeds) - 1))
    for name, stencil in stencils.items():
        _, se = mean_square_theory(variogram, stencil, shape)
        ratio = np.var(values[name], ddof=1) / se**2
        assert abs(ratio - 1.0) < allowed, (name, ratio)


# --- the exact CFBS -----------------------------------------------------------------------


CFBS_SHAPE = (257, 257)
CFBS_SEEDS = range(16)


def _exact_field(model):
    return lambda seed: at.generate(model, CFBS_SHAPE, seed=seed, method="exact", dtype="float64").values


@pytest.mark.slow
@pytest.mark.parametrize("azimuth", [0.0, 90.0])
def test_exact_cfbs_has_hx_along_x_and_hy_along_y(azimuth):
    model = at.CFBS(0.3, 0.7, sigma_x=1.2, sigma_y=0.8, p=0.6, azimuth=azimuth)
    length = 256.0  # the default reference length: the world scale covering 257 pixels
    ks = (1, 4, 16, 64)
    along_x = [(0, k) for k in ks]
    along_y = [(k, 0) for k in ks]
    diagonals = [(k, k) for k in ks] + [(k, -k) for k in ks]
    stencils = increments(along_x + along_y + diagonals) | second_differences([(0, 1), (1, 0), (4, 4), (0, 16)])
    measured, expected, se = check_against_variogram(
        _exact_field(model), CFBS_SEEDS, stencils, model_variogram(model, length), CFBS_SHAPE, f"azimuth {azimuth}"
    )
    # Along the grid's axes the increments are those of one process: p Bx along x (for
    # azimuth 0), so the mean square is p^2 sx^2 (h/L)^(2 Hx) and its slope is 2 Hx.
    p, q = model.p, 1.0 - model.p
    first, second = (model.bx, model.by) if azimuth == 0.0 else (model.by, model.bx)
    weights = (p, q) if azimuth == 0.0 else (q, p)
    for lags, fbm, weight in ((along_x, first, weights[0]), (along_y, second, weights[1])):
        keys = [("d1", lag) for lag in lags]
        theory = weight**2 * fbm.sigma**2 * (np.array(ks, float) / length) ** (2 * fbm.hurst)
        np.testing.assert_allclose([expected[key] for key in keys], theory, rtol=1e-12)
        mslope, tslope, bound = slope_bound(ks, keys, measured, expected, se)
        assert tslope == pytest.approx(2 * fbm.hurst, abs=1e-12)
        assert abs(mslope - tslope) <= bound


def test_exact_refuses_rho_and_fbs():
    with pytest.raises(ValueError, match=r"rho = 0 only.*rho=0\.8.*theory\.md#rho-and-the-cross-term.*method='mpd'"):
        at.generate(at.CFBS(0.3, 0.6, rho=0.8), 33, seed=1, method="exact")
    with pytest.raises(ValueError, match="method='exact' generates a CFBS.*FBS.*method='stein'"):
        at.generate(at.FBS(0.5), 33, seed=1, method="exact")
    # MPD still takes rho != 0.
    at.generate(at.CFBS(0.3, 0.6, rho=0.8), 33, seed=1, method="mpd")


def test_exact_turned_cfbs_is_composed():
    # A turned model uses the quarter-pixel lattice; its axis-aligned twin at 90 degrees
    # differs, and both are finite and reproducible.
    model = at.CFBS(0.3, 0.7, azimuth=30.0)
    a = at.generate(model, (65, 90), seed=3, method="exact", dtype="float64").values
    b = at.generate(model, (65, 90), seed=3, method="exact", dtype="float64").values
    assert np.isfinite(a).all() and np.array_equal(a, b)


# --- the 2D synthesis -------------------------------------------------------------------


@pytest.mark.parametrize("grid", [(2, 2), (4, 6), (6, 4), (8, 10)])
def test_synthesis_covariance_is_exact(grid):
    # y is linear in the raw normals, so its covariance is J J^T with J the response to each
    # unit normal: it must equal sum_k a_k^2 cos(2 pi k . s / m) for an even amplitude a.
    m_rows, m_cols = grid
    ky, kx = np.meshgrid(np.fft.fftfreq(m_rows), np.fft.fftfreq(m_cols), indexing="ij")
    amp = 1.0 + np.cos(2 * np.pi * ky) + 0.5 * np.cos(4 * np.pi * kx) ** 2 + ky**2 + kx**2  # even, > 0
    half = (m_rows, m_cols // 2 + 1, 2)
    responses = []
    for i in range(int(np.prod(half))):
        unit = np.zeros(int(np.prod(half)))
        unit[i] = 1.0
        spectrum = ex.hermitian_noise(unit.reshape(half), m_cols) * amp[:, : m_cols // 2 + 1]
        responses.append(ex.synthesize(spectrum, m_cols, m_rows, m_cols).ravel())
    jac = np.array(responses).T
    yy, xx = np.meshgrid(np.arange(m_rows), np.arange(m_cols), indexing="ij")
    sy = yy.ravel()[:, None] - yy.ravel()[None, :]
    sx = xx.ravel()[:, None] - xx.ravel()[None, :]
    phase = 2 * np.pi * (ky.ravel()[None, None, :] * sy[..., None] + kx.ravel()[None, None, :] * sx[..., None])
    expected = (amp.ravel() ** 2 * np.cos(phase)).sum(axis=-1)
    np.testing.assert_allclose(jac @ jac.T, expected, rtol=0, atol=1e-12 * expected.max())


# --- Stein ------------------------------------------------------------------------------


STEIN_SHAPE = (257, 257)
STEIN_SEEDS = range(16)


def test_stein_constants():
    for hurst in (0.2, 0.5, 0.75):
        big_r, c0, c2, beta = ex.stein_constants(hurst)
        assert (big_r, beta) == (1.0, 0.0)
        assert c2 == pytest.approx(hurst) and c0 == pytest.approx(1 - hurst)
    for hurst in (0.76, 0.85, 0.99):
        alpha = 2 * hurst
        big_r, c0, c2, beta = ex.stein_constants(hurst)
        assert big_r == 2.0
        assert beta == pytest.approx(alpha * (2 - alpha) / 18)
    # c is continuous at r = 1 and r = R, and has zero slope at R (Stein 2002).
    for hurst in (0.3, 0.85):
        big_r = ex.stein_constants(hurst)[0]
        eps = 1e-7
        below, above = ex.stein_covariance([1 - eps, 1 + eps], hurst)
        assert below == pytest.approx(above, abs=1e-6)
        assert ex.stein_covariance([big_r - eps], hurst)[0] == pytest.approx(0.0, abs=1e-6)
        assert ex.stein_covariance([big_r + 0.1, 3.0], hurst).tolist() == [0.0, 0.0]


def test_stein_embedding_quarter_equals_full_fft():
    # The DCT-I of the quarter is the DFT of the whole periodized first row.
    hurst, shape = 0.85, (5, 8)
    spacing, (m_rows, m_cols) = ex.stein_grid(shape, hurst)
    jy, jx = np.meshgrid(np.arange(m_rows), np.arange(m_cols), indexing="ij")
    row = sum(
        ex.stein_covariance(np.hypot((jy - a * m_rows) * spacing, (jx - b * m_cols) * spacing), hurst)
        for a in (0, 1)
        for b in (0, 1)
    )
    full = np.fft.fft2(row).real
    quarter = ex._stein_sqrt_eigenvalues(hurst, spacing, (m_rows, m_cols)) ** 2
    np.testing.assert_allclose(full[: m_rows // 2 + 1, : m_cols // 2 + 1], quarter, rtol=1e-9, atol=1e-12)
    # The periods leave the terrain's lags untouched: P >= side + R along each axis.
    big_r = ex.stein_constants(hurst)[0]
    assert m_rows * spacing >= (shape[0] - 1) * spacing + big_r
    assert m_cols * spacing >= (shape[1] - 1) * spacing + big_r


@pytest.mark.slow
@pytest.mark.parametrize("hurst", [0.2, 0.35, 0.5, 0.7, 0.85])
def test_stein_increment_variance_is_exact(hurst):
    model = at.FBS(hurst, sigma=1.3)
    length = 100.0  # meters with pixel_size 1, i.e. 100 pixels

    def field(seed):
        return at.generate(
            model, STEIN_SHAPE, seed=seed, method="stein", dtype="float64", pixel_size=1.0, reference_length=length
        ).values

    ks = (1, 4, 16, 64)
    lags = [(0, k) for k in ks] + [(k, 0) for k in ks] + [(k, k) for k in ks] + [(k, -k) for k in ks]
    # Increments (whose spatial means vary a lot from field to field when H is large: long
    # memory) and second differences (short memory for every H: a tight check of the scaling).
    stencils = increments(lags) | second_differences([(0, 1), (1, 0), (1, 1), (1, -1), (0, 8), (8, 8)])
    variogram = model_variogram(model, length)
    check_against_variogram(field, STEIN_SEEDS, stencils, variogram, STEIN_SHAPE, f"Stein H={hurst}")


@pytest.mark.parametrize("hurst", [0.2, 0.5, 0.85])
def test_stein_large_lags_are_exact(hurst):
    # Lags up to the terrain's size, where the linear term sqrt(2 c2) (x1 Z1 + x2 Z2) matters
    # most. The relative spread of a mean square depends on lag / size only (self-similarity),
    # so many small fields measure large lags as well as few big ones, at a fraction of the cost.
    model, shape, length = at.FBS(hurst, sigma=0.5), (65, 65), 64.0

    def field(seed):
        return at.generate(model, shape, seed=seed, method="stein", dtype="float64", pixel_size=1.0).values

    stencils = increments([(0, 16), (16, 0), (16, 16), (16, -16), (0, 48), (48, 0), (40, 40), (40, -40)])
    check_against_variogram(field, range(300), stencils, model_variogram(model, length), shape, f"H={hurst}")


def test_stein_statistic_rejects_triangle_mpd():
    # The same check has the power to see an approximate generator: the triangle-net MPD
    # (docs/theory.md#triangle-net-artifact: not stationary, and its two diagonals differ).
    model, length = at.FBS(0.35), 256.0

    def field(seed):
        return at.generate(model, STEIN_SHAPE, seed=seed, method="mpd", dtype="float64").values

    stencils = increments([(1, 1), (1, -1)])
    with pytest.raises(AssertionError, match="allowed relative deviation"):
        check_against_variogram(field, STEIN_SEEDS, stencils, model_variogram(model, length), STEIN_SHAPE, "mpd")


def test_stein_rectangles_and_lines():
    # Any rectangle, lines included, with exact increments (a 1 x n line is a 1D fBm).
    model = at.FBS(0.6)
    for shape in [(1, 1), (1, 40), (40, 1), (30, 70)]:
        dem = at.generate(model, shape, seed=4, method="stein", dtype="float64")
        assert dem.shape == shape and np.isfinite(dem.values).all()
    n, seeds = 300, range(40)
    length = float(default_world_scale((1, n)))  # the default reference length, in pixels

    def line(seed):
        return at.generate(model, (1, n), seed=seed, method="stein", dtype="float64").values

    stencils = increments([(0, k) for k in (1, 8, 64)]) | second_differences([(0, 1), (0, 8)])
    check_against_variogram(line, seeds, stencils, model_variogram(model, length), (1, n), "Stein line")


def test_stein_refuses_cfbs():
    with pytest.raises(ValueError, match="method='stein' generates an isotropic FBS.*CFBS"):
        at.generate(at.CFBS(0.3, 0.6), 33, seed=1, method="stein")


# --- spectral -----------------------------------------------------------------------------


def _spectral_covariance(grid, hurst):
    """Covariance C(s) of the unit-amplitude spectral field on its periodic grid:
    E[f(x) f(x + s)] = sum_k P(k) cos(k . s), P = |k|^-(2H+2), P(0) = 0 (the synthesis
    f = Re sum_k sqrt(P(k)) xi_k exp(i k . x), E|xi|^2 = 2)."""
    m_rows, m_cols = grid
    ky = 2 * np.pi * np.fft.fftfreq(m_rows)
    kx = 2 * np.pi * np.fft.fftfreq(m_cols)
    k2 = ky[:, None] ** 2 + kx[None, :] ** 2
    k2[0, 0] = np.inf
    power = k2 ** -(hurst + 1.0)
    return np.fft.ifft2(power).real * power.size


@pytest.mark.parametrize("hurst", [0.2, 0.5, 0.8])
def test_spectral_matches_its_spectrum_and_approximates_2h(hurst):
    shape, seeds, length = (256, 256), range(12), 256.0
    model = at.FBS(hurst, sigma=2.0)
    grid = (sfft.next_fast_len(256), sfft.next_fast_len(256))
    cov = _spectral_covariance(grid, hurst)

    def unit_variogram(sy, sx):
        return 2.0 * (cov[0, 0] - cov[np.mod(sy, grid[0]), np.mod(sx, grid[1])])

    # The documented normalisation: least squares in log variance over the norm lags on x, y.
    ks = ex.spectral_norm_lags(shape)
    target = model.increment_variance(ks / length, 0.0)
    unit = unit_variogram(np.zeros_like(ks), ks)
    amp2 = float(np.exp(np.mean(np.log(target) - np.log(unit))))

    def variogram(sy, sx):
        return amp2 * unit_variogram(sy, sx)

    def field(seed):
        return at.generate(model, shape, seed=seed, method="spectral", dtype="float64").values

    lags = [(0, int(k)) for k in ks] + [(int(k), 0) for k in ks]
    stencils = increments(lags) | second_differences([(0, 1), (1, 1), (0, 8)])
    measured, expected, se = check_against_variogram(field, seeds, stencils, variogram, shape, f"spectral H={hurst}")
    # Its slope approximates 2H. The deviation is the method's own (periodic grid: no
    # frequencies below the fundamental nor above Nyquist), computed here from its spectrum;
    # docs/exact-generators.md tabulates it: under 0.1 in H over lags 1 .. n/4 for
    # 0.2 <= H <= 0.8. The measured slope may add the sampling bound.
    keys = [("d1", (0, int(k))) for k in ks]
    mslope, tslope, bound = slope_bound(ks, keys, measured, expected, se)
    assert abs(tslope / 2 - hurst) < 0.1
    assert abs(mslope - tslope) <= bound
    assert abs(mslope / 2 - hurst) < 0.1 + bound / 2


def test_spectral_refuses_cfbs():
    with pytest.raises(ValueError, match="method='spectral' generates an isotropic FBS.*CFBS"):
        at.generate(at.CFBS(0.3, 0.6), 33, seed=1, method="spectral")


# --- determinism, windows, worlds, dtypes ----------------------------------------------------


CASES = [
    ("exact", at.CFBS(0.3, 0.7, p=0.4)),
    ("exact", at.CFBS(0.4, 0.8, azimuth=30.0)),
    ("stein", at.FBS(0.35)),
    ("stein", at.FBS(0.85)),
    ("spectral", at.FBS(0.7)),
]


@pytest.mark.parametrize(("method", "model"), CASES)
def test_same_seed_same_bits_any_thread_count(method, model):
    shape = (75, 130)
    one = at.generate(model, shape, seed=11, method=method, dtype="float64", threads=1).values
    two = at.generate(model, shape, seed=11, method=method, dtype="float64", threads=2).values
    again = at.generate(model, shape, seed=11, method=method, dtype="float64").values
    other = at.generate(model, shape, seed=12, method=method, dtype="float64").values
    assert one.tobytes() == two.tobytes() == again.tobytes()
    assert not np.array_equal(one, other)


@pytest.mark.parametrize(("method", "model"), CASES)
def test_window_equals_crop(method, model):
    shape, window = (70, 90), (13, 21, 30, 41)
    whole = at.generate(model, shape, seed=5, method=method, dtype="float64")
    part = at.generate(model, shape, seed=5, method=method, dtype="float64", window=window)
    r, c, nr, nc = window
    assert part.values.tobytes() == np.ascontiguousarray(whole.values[r : r + nr, c : c + nc]).tobytes()
    np.testing.assert_array_equal(part.x.values, whole.x.values[c : c + nc])


@pytest.mark.parametrize(("method", "model"), CASES)
def test_dtype_and_regenerate(method, model):
    f64 = at.generate(model, (40, 33), seed=2, method=method, dtype="float64")
    f32 = at.generate(model, (40, 33), seed=2, method=method)
    assert f32.dtype == np.float32 and f64.dtype == np.float64
    if method == "spectral":
        # float32 is synthesized in complex64 (float64 in complex128): the two differ by the
        # transforms' single-precision rounding, at most about eps32 * log2(grid size) of the
        # field's scale for each of the two passes (Higham 2002, sec 24.1), with room 16x.
        grid = ex._even_fast_len(40) * ex._even_fast_len(33)
        bound = 32 * np.finfo(np.float32).eps * np.log2(grid) * np.abs(f64.values).max()
        assert np.abs(f32.values - f64.values).max() <= bound
    else:
        np.testing.assert_array_equal(f32.values, f64.values.astype(np.float32))
    assert f32.attrs["method"] == method
    # regenerate() passes world_scale back only when it was explicit: the attrs alone suffice.
    again = at.regenerate(f32.attrs)
    assert again.values.tobytes() == f32.values.tobytes()


@pytest.mark.parametrize("method", ["exact", "stein", "spectral"])
def test_explicit_world_scale_refused(method):
    model = at.CFBS(0.3, 0.6) if method == "exact" else at.FBS(0.5)
    with pytest.raises(ValueError, match=r"world_scale.*bounded domain.*method='mpd'"):
        at.generate(model, 33, seed=1, method=method, world_scale=64)


def test_grid_too_big_for_memory_is_refused(monkeypatch):
    # A machine with 200 GiB available: the 60000^2 output itself fits (about 17 GiB with the
    # generator's working copy), Stein's periodic embedding of it (several hundred GiB) does not.
    import anisoterrain._shared.validate as validate

    monkeypatch.setattr(validate, "memory_limits", lambda *root: [("the memory available now", 200 * 2**30)])
    with pytest.raises(MemoryError, match=r"periodic grid of \d+ x \d+ for method='stein'.*GiB.*method='mpd'"):
        at.generate(at.FBS(0.9), 60000, seed=1, method="stein")
