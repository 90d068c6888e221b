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
