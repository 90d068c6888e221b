"""analysis.hurst_function: beta(theta) recovered on exact K-band fields from an independent reference."""

import math

import numpy as np
import pytest

import anisoterrain as at
from anisoterrain.analysis import directional as analysis
from anisoterrain.models.bands import lattice_azimuth


def _fbm_cholesky(hurst, count, rng):
    """Exact fBm at 0 .. count - 1 (unit variance at lag 1) by Cholesky of its covariance."""
    t = np.arange(1, count, dtype=float)
    cov = 0.5 * (t[:, None] ** (2 * hurst) + t[None, :] ** (2 * hurst) - np.abs(t[:, None] - t[None, :]) ** (2 * hurst))
    return np.concatenate([[0.0], np.linalg.cholesky(cov) @ rng.standard_normal(count - 1)])


def _reference_bands(dirs, hurst, size, seed):
    """A K-band field along lattice directions with max(|p|, |q|) = 1 (no interpolation):
    f = sum_k |(p, q)|^-H_k B_k(p col + q row), B_k exact fBm on the integers."""
    rng = np.random.default_rng(seed)
    rows, cols = np.mgrid[0:size, 0:size]
    field = np.zeros((size, size))
    for (p, q), h in zip(dirs, hurst):
        t = p * cols + q * rows
        t0 = t.min()
        field += _fbm_cholesky(h, t.max() - t0 + 1, rng)[t - t0] * math.hypot(p, q) ** (-h)
    return field


@pytest.mark.slow
def test_beta_recovered_on_exact_band_fields():
    # Four bands along the axes and diagonals, eight fields of 256^2. The estimator's spread
    # and bias at this size were measured on such fields (module docstring): tolerance 4
    # standard errors of the mean plus 0.1 for the bias.
    dirs = [(1, 0), (1, 1), (0, 1), (-1, 1)]
    hurst = np.array([0.3, 0.7, 0.5, 0.4])
    azimuth = [lattice_azimuth(p, q) for p, q in dirs]
    est = np.array(
        [
            analysis.hurst_function(_reference_bands(dirs, hurst, 256, seed), directions=azimuth).beta
            for seed in range(8)
        ]
    )
    mean = est.mean(0)
    se = est.std(0, ddof=1) / math.sqrt(len(est))
    assert np.all(np.abs(mean - hurst) < 4 * se + 0.1), (mean, se)
    assert np.argmin(mean) == 0 and np.argmax(mean) == 1


def test_afbf_step_band_is_seen():
    # beta = 0.3 within 22.5 degrees of the x axis, 0.7 elsewhere: the sectors see the step.
    model = at.AFBF(hurst={"shape": "step", "inside": 0.3, "outside": 0.7, "center": 0, "width": 45}, bands=64)
    z = at.generate(model, 512, seed=2, method="exact", dtype="float64")
    res = analysis.hurst_function(z, directions=[0, 90])
    assert res.beta[0] < 0.45 and res.beta[1] > 0.55
    assert list(res.azimuth) == [0.0, 90.0]


def test_pixel_size_and_checks():
    z = _reference_bands([(1, 0)], [0.5], 64, 0)
    a = analysis.hurst_function(z, directions=[0])
    b = analysis.hurst_function(z, directions=[0], pixel_size=3.0)
    assert a.beta[0] == pytest.approx(b.beta[0], abs=1e-6)
    with pytest.raises(ValueError, match="dem must be a 2D array"):
        analysis.hurst_function(np.zeros(10))
    with pytest.raises(ValueError, match="half_width must be"):
        analysis.hurst_function(z, half_width=0)
    with pytest.raises(ValueError, match="frequencies must be"):
        analysis.hurst_function(z, frequencies=(0.3, 0.1))
