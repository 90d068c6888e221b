"""Intermittent roughness (generation.intermittency): kappa of Gaussian fields, the amplitude field's moments,
sigma_g recovered on a scale mixture built here with NumPy alone, and the like's auto switch."""

import math

import numpy as np
import pytest

import anisoterrain as at
from anisoterrain.generation.intermittency import (
    KAPPA_THRESHOLD,
    amplitude_field,
    fit_intermittency,
    increment_kappa,
    roughness_length,
    variogram_gain,
)


def _smooth_normal(rng, n, width):
    """NumPy only: periodic white noise smoothed by a Gaussian of sd ``width`` pixels, unit sample variance
    (correlation exp(-r^2 / (4 width^2)))."""
    k = np.fft.fftfreq(n) * 2 * np.pi
    filt = np.exp(-0.5 * (k[:, None] ** 2 + k[None, :] ** 2) * width**2)
    g = np.fft.ifft2(np.fft.fft2(rng.standard_normal((n, n))) * filt).real
    return g / g.std()


def test_kappa_of_exact_gaussian_fields_sits_far_above_the_threshold():
    """E|X| = sqrt(2/pi) sd(X) for a Gaussian X: kappa is 1 up to its sampling spread, measured here over seeds
    on exact fields (Stein's embedding) as small as 65 x 65; the auto threshold is more than 10 of those spreads
    below 1, so a Gaussian DEM never turns the amplitude field on by chance."""
    for n in (65, 129):
        for hurst in (0.3, 0.7):
            kappas = []
            for seed in range(6):
                field = at.generate(at.FBS(hurst), n, seed=seed, method="stein", dtype="float64").values
                kappas.append(increment_kappa(field))
                assert fit_intermittency(field).sigma == 0.0
            spread = np.std(kappas, ddof=1)
            assert abs(np.mean(kappas) - 1) < 4 * spread / math.sqrt(len(kappas)) + 1e-3, (n, hurst, kappas)
            assert 1 - KAPPA_THRESHOLD > 10 * spread, (n, hurst, spread)


def test_like_of_a_gaussian_field_leaves_intermittency_off():
    dem = at.generate(at.FBS(0.6), 129, seed=3, method="stein", dtype="float64", relief=40.0)
    like = at.generate_like(dem, "fbs", seed=1, dtype="float64")
    assert like.attrs["intermittency"] == "off (auto)" and like.attrs["intermittency_sigma"] == 0.0
    assert like.attrs["amplitude"] == "fitted, centred on the DEM's semivariogram"
    assert abs(increment_kappa(like.values) - 1) < 0.05  # a Gaussian DEM's kappa sits within 0.01 (above)
    forced = at.generate_like(dem, "fbs", seed=1, dtype="float64", intermittency="on")
    assert forced.attrs["intermittency"] == "on (on)" and forced.attrs["intermittency_sigma"] > 0
    # the mixture's kappa is exp(-sigma^2) times the Gaussian's: forcing it on lowers the like's kappa
    assert increment_kappa(forced.values) < increment_kappa(like.values)


def test_amplitude_field_moments_and_correlation():
    """s = exp(sigma G - sigma^2): E[s^2] = 1, E[s] = exp(-sigma^2/2), G of unit variance and correlation
    exp(-r^2 / (2 L^2)) (so exp(-1/2) at r = L); the sampling spread of a mean over an n x n field of
    correlation length L is about sd * sqrt(2 pi) L / n, and the tolerances are 4 of those."""
    n, sigma, length = 512, 0.7, 8.0
    s = amplitude_field((n, n), sigma, length, seed=11)
    g = (np.log(s) + sigma**2) / sigma
    tol = 4 * math.sqrt(2 * math.pi) * length / n
    assert abs(g.mean()) < tol and abs(g.var() - 1) < 2 * tol
    assert abs(np.mean(s**2) - 1) < tol * np.std(s**2)
    assert abs(np.mean(s) - math.exp(-(sigma**2) / 2)) < tol * np.std(s)
    lag = int(length)
    rho = np.mean([np.mean(g[:, lag:] * g[:, :-lag]), np.mean(g[lag:] * g[:-lag])]) / g.var()
    assert abs(rho - math.exp(-0.5)) < 2 * tol
    assert np.array_equal(s, amplitude_field((n, n), sigma, length, seed=11))
    assert not np.allclose(s, amplitude_field((n, n), sigma, length, seed=12))
    assert np.array_equal(amplitude_field((4, 5), 0.0, 3.0, seed=1), np.ones((4, 5)))


def test_sigma_recovered_on_an_independent_scale_mixture():
    """A scale mixture built with NumPy alone: B Gaussian (width 1.5 px), s = exp(sigma G) with G smooth
    (correlation length L = 16 px). kappa = exp(-sigma^2) to first order; the term left out (the change of s
    over one pixel times B) raises kappa by about sigma^2 Var(B) E[dG^2] / E[dB^2] = 0.012 here, i.e. lowers
    the fitted sigma by about 0.012 / (2 sigma) = 0.0075. The tolerance: that bias plus 3 standard errors of
    the mean over six seeds, the spread measured on the same six."""
    n, sigma, length = 384, 0.8, 16.0
    sigmas, lengths = [], []
    for seed in range(6):
        rng = np.random.default_rng(seed)
        b = _smooth_normal(rng, n, 1.5)
        g = _smooth_normal(rng, n, length / math.sqrt(2))
        fitted = fit_intermittency(b * np.exp(sigma * g), mode="on")
        sigmas.append(fitted.sigma)
        lengths.append(fitted.length)
    bias = sigma**2 * (2 * (1 - math.exp(-1 / (2 * length**2)))) / (2 * (1 - math.exp(-1 / 9))) / (2 * sigma)
    spread = np.std(sigmas, ddof=1)
    assert abs(np.mean(sigmas) - sigma) < bias + 3 * spread / math.sqrt(len(sigmas)), sigmas
    assert spread < 0.1  # a 384 x 384 field pins sigma to a few hundredths
    # L of the roughness map: the pixel-scale noise of log|grad B| shortens it; within a factor of 2
    assert all(length / 2 < x < 2 * length for x in lengths), lengths
    assert fit_intermittency(b * np.exp(sigma * g), mode="off").sigma == 0.0


def test_roughness_length_is_bounded_and_gain_centres():
    rng = np.random.default_rng(5)
    white = rng.standard_normal((64, 64))
    assert 3.0 <= roughness_length(white) < 6.4  # white noise: a few pixels (central differences span 2)
    x = np.linspace(0, 1, 64)
    ramp = white * np.exp(4 * x)[None, :]  # roughness growing across the whole map
    assert roughness_length(ramp, (2.0, 2.0)) == pytest.approx(0.1 * 64 * 2.0)  # the upper bound, meters
    field = _smooth_normal(rng, 128, 3.0)
    assert math.isclose(variogram_gain(field, 2.5 * field, np.arange(1, 8)), 2.5)


def test_errors():
    with pytest.raises(at.AnisoterrainError, match="intermittency must be"):
        fit_intermittency(np.ones((8, 8)), mode="sometimes")
    with pytest.raises(at.AnisoterrainError, match="heights must have non-zero increments"):
        increment_kappa(np.ones((8, 8)))
    with pytest.raises(at.AnisoterrainError, match="length must be > 0"):
        amplitude_field((8, 8), 0.5, 0.0, seed=1)
    with pytest.raises(at.AnisoterrainError, match="intermittency must be"):
        at.generate_like(np.ones((16, 16)), "fbs", seed=1, intermittency="maybe")


def test_cli_intermittency_option(tmp_path, run):
    from anisoterrain.io import write_dem

    dem = at.generate(at.FBS(0.6), 65, seed=2, method="stein", pixel_size=5.0, relief=30.0)
    path, out = tmp_path / "dem.tif", tmp_path / "like.tif"
    write_dem(path, dem)
    done = run(["generate", "like", path, "-o", out, "--seed", 1, "--model", "fbs"])
    assert done.exit_code == 0, done.stderr
    assert "intermittency: off (auto), DEM's kappa at 1 px" in done.stderr and "sigma_g 0.000" in done.stderr
    rough = dem.copy(data=dem.values * np.exp(np.linspace(-1, 1, 65))[None, :])  # roughness growing eastward
    write_dem(path, rough, force=True)
    forced = run(["generate", "like", path, "-o", out, "--force", "--model", "fbs", "--intermittency", "on"])
    assert forced.exit_code == 0 and "intermittency: on (on)" in forced.stderr
    assert "amplitude: fitted, centred on the DEM's semivariogram" in forced.stderr
    bad = run(["generate", "like", path, "-o", out, "--force", "--intermittency", "sometimes"])
    assert bad.exit_code == 2
