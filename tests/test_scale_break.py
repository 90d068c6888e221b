"""The two-regime (scale-break) model, the fourier generator that honours it, and its fit."""

import math

import numpy as np
import pytest

import anisoterrain as at
from anisoterrain.models import ScaleBreakFBS


def test_increment_variance_is_continuous_power_laws():
    m = ScaleBreakFBS(0.8, 0.3, sigma=2.0, break_length=5.0)
    r = np.array([0.5, 1.0, 5.0, 10.0, 40.0])
    expected = np.where(r <= 5.0, 4.0 * r**1.6, 4.0 * 5.0**1.6 * (r / 5.0) ** 0.6)
    assert np.allclose(m.increment_variance(r, 0.0), expected, rtol=1e-12)
    assert np.allclose(m.increment_variance(0.0, r), expected, rtol=1e-12)  # isotropic
    below, above = m.increment_variance(5.0 * (1 - 1e-9), 0.0), m.increment_variance(5.0 * (1 + 1e-9), 0.0)
    assert above == pytest.approx(below, rel=1e-8)  # continuous at the break
    assert m.local_hurst(0.0, 2.0) == 0.8 and m.local_hurst(0.0, 20.0) == 0.3
    with pytest.raises(ValueError, match="hurst_above"):
        ScaleBreakFBS(0.5, 1.2)


def test_model_round_trips_and_is_fittable():
    from anisoterrain.models import fittable_models, model_from_dict

    m = ScaleBreakFBS(0.7, 0.4, 3.0, 2.0)
    assert model_from_dict(m.params()) == m
    assert fittable_models()["scale-break"] is ScaleBreakFBS


@pytest.mark.parametrize("model", [at.FBS(0.6, 1.5), ScaleBreakFBS(0.85, 0.3, 1.0, 16.0)])
def test_fourier_spectrum_has_the_models_increment_variance(model):
    """The exact expected squared increment of the generated field (2 sum P (1 - cos k.h), an
    independent formula) against the model's, along x, y and the diagonal."""
    from anisoterrain.generation.exact import spectral_variogram
    from anisoterrain.generation.fourier import fitted_power

    power, _ = fitted_power(model, 768, 1.0, 256)
    lags = np.array([1.0, 2, 3, 5, 8, 12, 16, 24, 32, 64, 128, 256])
    for axis, (ux, uy) in (("x", (1, 0)), ("y", (0, 1))):
        ratio = spectral_variogram(power, lags, axis) / model.increment_variance(lags * ux, lags * uy)
        # a spectrum cannot follow the kink exactly: 12 % at the break, 3 % elsewhere
        near = np.abs(np.log(lags / 16.0)) < 0.5 if isinstance(model, ScaleBreakFBS) else np.zeros(lags.size, bool)
        assert np.all(np.abs(ratio[~near] - 1) < 0.04), ratio
        assert np.all(np.abs(ratio[near] - 1) < 0.12), ratio


@pytest.mark.slow
def test_spectral_fields_recover_both_exponents_and_the_break():
    """Fourier fields (1024^2) of H1 0.8 below 8 px, H2 0.4 above: fit --model scale-break and the
    analysis' break finder recover H1, H2 within 0.03 (mean of three seeds) and the break within 20 %."""
    from anisoterrain.analysis.scale import fit_break

    truth = ScaleBreakFBS(0.8, 0.4, sigma=1.0, break_length=8.0)
    fits, breaks = [], []
    for seed in range(3):
        dem = at.generate(truth, 1024, seed=seed, method="fourier", reference_length=1.0, pixel_size=1.0)
        r = at.fit(dem, "scale-break", blocks=0, lags=np.geomspace(1, 128, 15))
        fits.append((r.model.hurst_below, r.model.hurst_above, r.model.break_length * r.reference_length))
        h = dem.values.astype(float)
        lags = np.unique(np.round(np.geomspace(1, 128, 29)).astype(int))
        means = [0.5 * (np.abs(h[:, k:] - h[:, :-k]).mean() + np.abs(h[k:] - h[:-k]).mean()) for k in lags]
        breaks.append(fit_break(lags, means).lag)
    fits = np.array(fits)
    assert abs(fits[:, 0].mean() - 0.8) < 0.03 and abs(fits[:, 1].mean() - 0.4) < 0.03, fits
    assert np.all(np.abs(fits[:, 2] / 8.0 - 1) < 0.2), fits
    assert np.all(np.abs(np.array(breaks) / 8.0 - 1) < 0.2), breaks


def test_fit_best_picks_the_break_on_a_two_regime_field():
    from anisoterrain.fit import fit_best

    truth = ScaleBreakFBS(0.9, 0.3, sigma=1.0, break_length=8.0)
    dem = at.generate(truth, 384, seed=5, method="fourier", reference_length=1.0, pixel_size=1.0)
    r = fit_best(dem, ("fbs", "scale-break"), blocks=0, lags=np.geomspace(1, 48, 12))
    assert r.choice.best == "scale-break" and isinstance(r.model, ScaleBreakFBS)
    assert [c.model for c in r.choice.candidates] == ["scale-break", "fbs"]
    for c in r.choice.candidates:  # BIC = n_e ln(RSS / n) + k ln n_e, n_e = n / azimuths, from the reported numbers
        assert c.n_eff == pytest.approx(c.n / len(r.azimuth))
        assert c.bic == pytest.approx(c.n_eff * math.log(c.rss / c.n) + c.k * math.log(c.n_eff))
    plain = at.generate(at.FBS(0.5), 257, seed=2, method="stein")
    assert fit_best(plain, ("fbs", "scale-break"), blocks=0).choice.best == "fbs"  # the extra 2 parameters cost


def test_cli_fit_scale_break_and_auto(tmp_path, run):
    from anisoterrain.io import write_dem

    dem = at.generate(ScaleBreakFBS(0.9, 0.3, 1.0, 8.0), 256, seed=1, method="fourier", reference_length=1.0)
    path = tmp_path / "dem.tif"
    write_dem(path, dem)
    forced = run(["fit", path, "--model", "scale-break", "--blocks", 0])
    assert forced.exit_code == 0 and "scale-break fitted" in forced.output and "hurst_below" in forced.output
    auto = run(["fit", path, "--blocks", 0])
    assert auto.exit_code == 0 and "model chosen by BIC" in auto.output
    assert run(["fit", path, "--model", "nope"]).exit_code == 2


def test_cli_generate_scale_break_is_the_api_field(tmp_path, run):
    from anisoterrain.io import read_dem

    out = tmp_path / "two.tif"
    args = ["--hurst-below", 0.85, "--hurst-above", 0.35, "--break-length", 0.1, "--size", 129]
    done = run(["generate", "scale-break", *args, "--pixel-size", 5, "--reference-length", 640, "--seed", 3, "-o", out])
    assert done.exit_code == 0, done.stderr
    model = ScaleBreakFBS(0.85, 0.35, 1.0, 0.1)
    api = at.generate(model, 129, seed=3, method="fourier", pixel_size=5.0, reference_length=640.0)
    back = read_dem(out)
    np.testing.assert_array_equal(back.sortby("y").values, api.sortby("y").values)
    bad = run(["generate", "scale-break", *args[:4], "--break-length", -1, "-o", tmp_path / "x.tif"])
    assert bad.exit_code == 2 and "--break-length" in bad.stderr


# --- the anisotropic two-regime models ---------------------------------------------------------------------

from anisoterrain.models import AnisotropicScaleBreak, CFBSScaleBreak  # noqa: E402


def _law(r, h1, h2, b):
    """The two-segment law written out by hand: r^(2 H1) below b, b^(2 H1) (r / b)^(2 H2) above."""
    r = np.asarray(r, dtype=float)
    return np.where(r <= b, r ** (2 * h1), b ** (2 * h1) * (r / b) ** (2 * h2))


def test_aniso_break_is_a_stretched_two_regime_law():
    m = AnisotropicScaleBreak(0.8, 0.4, sigma=1.5, break_length=3.0, ratio=2.0, azimuth=30.0)
    t = np.array([1.0, 2.0, 3.0, 5.0, 9.0])
    a = math.radians(30.0)
    along, across = (t * math.cos(a), t * math.sin(a)), (-t * math.sin(a), t * math.cos(a))
    # along the azimuth the stretched length is t sqrt(2), across it t / sqrt(2)
    assert np.allclose(m.increment_variance(*along), 2.25 * _law(t * math.sqrt(2), 0.8, 0.4, 3.0), rtol=1e-12)
    assert np.allclose(m.increment_variance(*across), 2.25 * _law(t / math.sqrt(2), 0.8, 0.4, 3.0), rtol=1e-12)
    iso = AnisotropicScaleBreak(0.8, 0.4, 1.5, 3.0, ratio=1.0, azimuth=77.0)
    assert np.allclose(iso.increment_variance(t, t), ScaleBreakFBS(0.8, 0.4, 1.5, 3.0).increment_variance(t, t))
    # a and 1/a at azimuths 90 degrees apart are one field: the canonical form has a >= 1, azimuth in [0, 180)
    from anisoterrain.models.scale_break import _canonical_aniso

    twin = _canonical_aniso(AnisotropicScaleBreak(0.8, 0.4, 1.5, 3.0, ratio=0.5, azimuth=-60.0))
    assert twin.ratio == pytest.approx(2.0) and twin.azimuth == pytest.approx(30.0)
    assert np.allclose(twin.increment_variance(*along), m.increment_variance(*along), rtol=1e-12)
    assert m.local_hurst(30.0, 1.0) == 0.8 and m.local_hurst(30.0, 3.0) == 0.4  # the break at 3 / sqrt(2) along
    assert m.local_hurst(120.0, 4.0) == 0.8  # and at 3 sqrt(2) across


def test_cfbs_break_is_a_cfbs_of_two_regime_processes():
    m = CFBSScaleBreak(0.5, 0.3, 0.9, 0.6, sigma_x=2.0, sigma_y=1.0, break_length=4.0, azimuth=90.0)
    t = np.array([1.0, 3.0, 4.0, 6.0, 20.0])
    # x axis of the model along +y of the grid: v = (sx^2 T_x(|ly_grid|) + sy^2 T_y(|lx_grid|)) / 4
    assert np.allclose(m.increment_variance(0.0, t), 0.25 * 4.0 * _law(t, 0.5, 0.3, 4.0), rtol=1e-12)
    assert np.allclose(m.increment_variance(t, 0.0), 0.25 * _law(t, 0.9, 0.6, 4.0), rtol=1e-12)
    both = m.increment_variance(t, t)
    assert np.allclose(both, 0.25 * (4.0 * _law(t, 0.5, 0.3, 4.0) + _law(t, 0.9, 0.6, 4.0)), rtol=1e-12)
    # equal exponents on each side of the break: the paper's CFBS (p = 1/2, rho = 0), whatever the break
    flat = CFBSScaleBreak(0.4, 0.4, 0.7, 0.7, 1.3, 0.8, break_length=2.5, azimuth=20.0)
    cfbs = at.CFBS(0.4, 0.7, sigma_x=1.3, sigma_y=0.8, azimuth=20.0)
    assert np.allclose(flat.increment_variance(t, 0.5 * t), cfbs.increment_variance(t, 0.5 * t), rtol=1e-12)
    # eq 15 at rho = 0: each process' exponent weighted by its share of the variance
    h = flat.local_hurst(np.array([0.0, 45.0, 90.0, 133.0]), 3.0)
    assert np.allclose(h, cfbs.local_hurst(np.array([0.0, 45.0, 90.0, 133.0]), 3.0), rtol=1e-12)
    assert m.local_hurst(90.0, 8.0) == pytest.approx(0.3)


def test_fourier_spectrum_has_the_aniso_breaks_increment_variance():
    """The exact expected squared increment of the generated field along x and y (2 sum P (1 - cos k.h),
    an independent formula) against the model's: 6 % away from the break (the isotropic model's 4 %, plus the
    coarser fit of a spectrum in 12 sectors of direction, worst at the longest lag fitted), 12 % near it
    (where each axis reaches it: b / sqrt(a) and b sqrt(a)). A CFBS-type model (two 1-D processes, its power
    on two lines of the spectrum) is followed only to some 10-30 % at long lags by a smooth spectrum, as the
    plain CFBS is: the generator gives up its lines to have no plaid (docs/fit.md)."""
    model = AnisotropicScaleBreak(0.85, 0.4, 1.0, 12.0, ratio=2.0, azimuth=30.0)
    from anisoterrain.generation.exact import spectral_variogram
    from anisoterrain.generation.fourier import fitted_power

    power, _ = fitted_power(model, 768, 1.0, 256)
    lags = np.array([1.0, 2, 3, 5, 8, 12, 16, 24, 32, 64, 128, 256])
    kinks = [12.0 / math.sqrt(2.0), 12.0 * math.sqrt(2.0)]
    for axis, (ux, uy) in (("x", (1, 0)), ("y", (0, 1))):
        ratio = spectral_variogram(power, lags, axis) / model.increment_variance(lags * ux, lags * uy)
        near = np.any([np.abs(np.log(lags / k)) < 0.6 for k in kinks], axis=0)
        assert np.all(np.abs(ratio[~near] - 1) < 0.06), (axis, ratio.round(3))
        assert np.all(np.abs(ratio[near] - 1) < 0.12), (axis, ratio.round(3))


def _recovered(truth, name, seeds=3):  # L = 1 pixel: the break is in pixels
    """Fits of ``name`` to fourier fields (1024^2, L = 1 pixel) of ``truth``, one per seed, over the lags of
    the isotropic model's recovery test."""
    out = []
    for seed in range(seeds):
        dem = at.generate(truth, 1024, seed=seed, method="fourier", reference_length=1.0, pixel_size=1.0)
        out.append(at.fit(dem, name, blocks=0, lags=np.geomspace(1, 128, 15), reference_length=1.0).model)
    return out


def _axis_gap(a, b):
    return abs((a - b + 90.0) % 180.0 - 90.0)


@pytest.mark.slow
def test_fits_recover_the_aniso_break():
    """Fourier fields of H1 0.8 below the break, 0.5 above (the Grand Canyon's fitted pair, 0.80 and 0.48,
    docs/real-dems.md), stretch 2 at azimuth 30: over three seeds the fits' mean recovers H1 and H2 within 0.03,
    the azimuth within 5 degrees, the break within 20 % and the stretch within 10 % (one field's azimuth and
    break scatter by up to 7 degrees and 25 %, as H2 and the break trade off). A sharper kink (H2 0.4)
    reads about 0.03 low in H1: a kinked law is no variogram, and its nearest field of non-negative spectrum
    rounds the kink (docs/fit.md#anisotropic-two-regime-models)."""
    truth = AnisotropicScaleBreak(0.8, 0.5, 1.0, 8.0, ratio=2.0, azimuth=30.0)
    fits = _recovered(truth, "aniso-break")
    assert abs(np.mean([f.hurst_below for f in fits]) - 0.8) < 0.03, fits
    assert abs(np.mean([f.hurst_above for f in fits]) - 0.5) < 0.03, fits
    assert abs(np.mean([(f.azimuth - 30.0 + 90.0) % 180.0 - 90.0 for f in fits])) < 5.0, fits
    assert abs(np.mean([f.break_length for f in fits]) / 8.0 - 1) < 0.2, fits
    assert abs(np.mean([f.ratio for f in fits]) / 2.0 - 1) < 0.1, fits


def _two_regime_path(n, h1, h2, b, seed):
    """A 1-D Gaussian process with stationary increments whose variance is T(k; h1, h2, b) within a few per
    cent at lags 1 to n / 8, by independent NumPy/SciPy code. The kinked law itself is no variogram (its
    increments' covariance, the second difference of T, makes a circulant embedding indefinite), so the
    process is the nearest one of non-negative spectrum: the periodic (period 8 n) power is a sum of 60
    log-spaced bands of |w|^-3, weighted by SciPy's NNLS so that 2 sum P (1 - cos w k) = T(k) in relative
    terms, then drawn with NumPy's FFT and generator."""
    from scipy.optimize import nnls

    m = 8 * n
    w = 2 * np.pi * np.fft.rfftfreq(m)[1:]
    edges = np.geomspace(w[0], w[-1] * 1.0001, 61)
    lags = np.unique(np.round(np.geomspace(1, n / 8, 60)))
    law = np.where(lags <= b, lags ** (2 * h1), b ** (2 * h1) * (lags / b) ** (2 * h2))
    basis = np.array([np.where((w >= lo) & (w < hi), w**-3.0, 0.0) for lo, hi in zip(edges[:-1], edges[1:])])
    design = 4 * (basis * (1 - np.cos(np.outer(lags, w)))[:, None, :]).sum(axis=2) / m
    weights, _ = nnls(design / law[:, None], np.ones(lags.size))
    power = weights @ basis  # per frequency: Var = (4 / m) sum P (1 - cos w k) over the half spectrum
    rng = np.random.default_rng(seed)
    xi = rng.standard_normal(w.size) + 1j * rng.standard_normal(w.size)
    spectrum = np.concatenate([[0.0], np.sqrt(power * m / 2) * xi])
    return np.fft.irfft(spectrum, m)[: n + 1]


@pytest.mark.slow
def test_fits_recover_the_cfbs_break_on_independent_fields():
    """Fields of independent NumPy code (:func:`_two_regime_path`, two 1-D processes along the grid's axes)
    of a CFBS-break: each axis' H1, H2 within 0.03 (mean of twelve 4096^2 fields: a CFBS holds one path per
    axis, so the long-lag exponent of a field spreads by 0.045, a standard error of 0.013 for the mean), the
    azimuth within 5 degrees, the break within 20 %."""
    truth = CFBSScaleBreak(0.55, 0.3, 0.9, 0.5, 1.0, 1.0, break_length=8.0, azimuth=0.0)
    n, fits = 4096, []
    for seed in range(12):
        bx = _two_regime_path(n - 1, truth.hx_below, truth.hx_above, 8.0, seed=10 * seed)
        by = _two_regime_path(n - 1, truth.hy_below, truth.hy_above, 8.0, seed=10 * seed + 1)
        grid = at.generate(at.FBS(0.5), n, seed=0, method="stein", pixel_size=1.0)  # its coordinates only
        dem = grid.copy(data=0.5 * (bx[None, :] + by[:, None]))
        r = at.fit(dem, "cfbs-break", blocks=0, lags=np.geomspace(1, 128, 15))  # L: the window's middle
        fits.append((r.model, r.model.break_length * r.reference_length))
    for name in ("hx_below", "hx_above", "hy_below", "hy_above"):
        assert abs(np.mean([getattr(f, name) for f, _ in fits]) - getattr(truth, name)) < 0.03, (name, fits)
    assert all(_axis_gap(f.azimuth, 0.0) < 5.0 for f, _ in fits), fits
    assert all(abs(b / 8.0 - 1) < 0.2 for _, b in fits), fits


def test_new_models_round_trip_and_are_candidates():
    from anisoterrain.fit import DEFAULT_CANDIDATES
    from anisoterrain.models import fittable_models, model_from_dict

    for m in (AnisotropicScaleBreak(0.7, 0.4, 2.0, 3.0, 1.5, 40.0), CFBSScaleBreak(0.5, 0.4, 0.8, 0.6, 1, 2, 3, 10)):
        assert model_from_dict(m.params()) == m
        assert fittable_models()[m.name] is type(m) and m.name in DEFAULT_CANDIDATES
    with pytest.raises(ValueError, match="ratio"):
        AnisotropicScaleBreak(0.7, 0.4, ratio=0.0)
