"""generate like: the fitted amplitude kept (or the range matched), the trend and height distribution, no plaid."""

import math

import numpy as np
import pytest

import anisoterrain as at
from anisoterrain.analysis.plaid import plaid_index


@pytest.fixture(scope="module")
def isotropic():
    """An exact isotropic fBm (Stein 2002), H 0.7, at 2 m: its increments are the model's by construction."""
    return at.generate(at.FBS(0.7, 3.0), 257, seed=11, method="stein", pixel_size=2.0, reference_length=64.0)


def _mean_abs(h, k):
    return 0.5 * (np.abs(h[:, k:] - h[:, :-k]).mean() + np.abs(h[k:] - h[:-k]).mean())


def test_like_keeps_the_fitted_amplitude(isotropic):
    """No trend, no height mapping: the like is the fitted FBS itself, so its mean absolute increments at
    1, 4 and 16 pixels (three seeds' mean) are the true model's E|df| = sqrt(2 v / pi) within 10 % (the
    fit's error and the fields' spread at 257^2), while mapping it onto the DEM's height range
    (match_range) makes its amplitude a matter of the seed's relief. The default centres each like's
    semivariogram on the DEM's by one gain, which on an exact field is the fit's and the seed's error only:
    within the same 10 % of 1."""
    keep = dict(trend_length=0, residual_distribution=False, amplitude="fitted")
    new = [at.generate_like(isotropic, "fbs", seed=s, **keep) for s in (3, 4, 5)]
    assert new[0].attrs["amplitude"] == "fitted" and new[0].attrs["trend_length"] == 0.0
    assert new[0].attrs["variogram_gain"] == 1.0
    centred = at.generate_like(isotropic, "fbs", seed=3, trend_length=0, residual_distribution=False)
    assert centred.attrs["amplitude"] == "fitted, centred on the DEM's semivariogram"
    assert abs(centred.attrs["variogram_gain"] - 1) < 0.1, centred.attrs["variogram_gain"]
    for k in (1, 4, 16):
        theory = np.sqrt(2.0 / np.pi * at.FBS(0.7, 3.0).increment_variance(2.0 * k / 64.0, 0.0))
        measured = np.mean([_mean_abs(n.values.astype(float), k) for n in new])
        assert abs(measured / theory - 1) < 0.1, (k, measured, theory)
    matched = at.generate_like(isotropic, "fbs", seed=3, trend_length=0, match_range=True)
    assert float(matched.min()) == float(isotropic.min()) and float(matched.max()) == float(isotropic.max())
    assert matched.attrs["amplitude"] == "matched to the DEM's height range"


def test_like_keeps_trend_and_height_distribution(isotropic):
    h = isotropic.values.astype(float)
    new = at.generate_like(isotropic, "fbs", seed=4, dtype="float64")
    assert np.array_equal(np.sort(new.values.ravel()), np.sort(h.ravel()))  # the DEM's heights, rearranged
    assert not np.array_equal(new.values, h)
    side = 257 * 2.0
    assert new.attrs["trend_length"] == pytest.approx(side / 64)
    with pytest.raises(ValueError, match="trend_length must be 0 unless method is 'fourier'"):
        at.generate_like(isotropic, "fbs", seed=1, method="stein", trend_length=10.0)
    with pytest.raises(ValueError, match="trend_length"):
        at.generate_like(isotropic, "fbs", seed=1, trend_length=-1.0)


def test_plaid_index_of_axis_parallel_and_isotropic_fields(isotropic):
    """A CFBS made of two 1-D MPD processes along the grid's axes is all ridges along them; an exact
    isotropic field reads about 0."""
    woven = at.generate(at.CFBS(0.5, 0.5), 257, seed=2)
    assert plaid_index(woven) > 0.5
    assert abs(plaid_index(isotropic)) < 0.1
    with pytest.raises(ValueError, match="tolerance"):
        plaid_index(isotropic, tolerance=50)
    with pytest.raises(ValueError, match="16 x 16"):
        plaid_index(np.zeros((8, 8)))


def test_a_cfbs_like_is_not_woven(isotropic):
    """A CFBS with its axes on the grid's (as fitted to the real DEMs that showed the plaid): the midpoint
    construction, a sum of 1-D processes along those axes, weaves a plaid; the fourier generator gives
    the same increment variance a smooth spectrum, and the like has no more plaid than the DEM."""
    import dataclasses

    fitted = at.fit(isotropic, "cfbs", blocks=0)
    on_axes = dataclasses.replace(fitted, model=dataclasses.replace(fitted.model, azimuth=0.0))
    own = plaid_index(isotropic)
    assert plaid_index(at.generate_like(isotropic, on_axes, seed=5, method="mpd")) > own + 0.3
    assert plaid_index(at.generate_like(isotropic, on_axes, seed=5)) <= own + 0.1
    assert plaid_index(at.generate_like(isotropic, on_axes, seed=5, trend_length=0)) <= own + 0.1


def test_cli_like_reports_amplitude_and_choice(isotropic, tmp_path, run):
    from anisoterrain.io import write_dem

    path, out = tmp_path / "dem.tif", tmp_path / "like.tif"
    write_dem(path, isotropic)
    done = run(["generate", "like", path, "-o", out, "--seed", 2])
    assert done.exit_code == 0, done.stderr
    assert "amplitude: fitted, centred on the DEM's semivariogram; DEM's trend" in done.stderr
    assert "model chosen by BIC" in done.stderr and "variogram gain" in done.stderr
    forced = run(
        ["generate", "like", path, "-o", out, "--force", "--model", "fbs", "--match-range", "--trend-length", 0]
    )
    assert forced.exit_code == 0 and "amplitude: matched to the DEM's height range; no trend" in forced.stderr
    assert "model chosen" not in forced.stderr
    fitted = run(["generate", "like", path, "-o", out, "--force", "--model", "fbs", "--amplitude", "fitted"])
    assert fitted.exit_code == 0 and "variogram gain 1.000 (fitted)" in fitted.stderr
    bad = run(["generate", "like", path, "-o", out, "--force", "--method", "stein", "--trend-length", 5])
    assert bad.exit_code == 2 and "trend_length must be 0" in bad.stderr


def test_the_like_window_on_a_small_dem():
    """On a DEM whose tenth is under 16 pixels the like's fit ends at LIKE_MIN_LONGEST_PX, and every one of the
    fit's 36 directions has its three lattice lags already at 12 pixels (10 is too short)."""
    from anisoterrain.workflows.like import LIKE_MIN_LONGEST_PX, like_fit, like_lags

    dem = at.generate(at.FBS(0.7), 97, seed=1, method="stein", pixel_size=2.0)
    fitted = like_fit(at.grid.as_grid(dem), "fbs")
    # the reference length is the middle of the requested lags, 1 to 16 pixels (of 2 m)
    assert fitted.reference_length == pytest.approx(math.sqrt(2.0 * LIKE_MIN_LONGEST_PX * 2.0))
    assert min(len(v) for v in at.fit(dem, "fbs", blocks=0, lags=like_lags(2.0, 24.0)).analysis.lags) >= 3
    with pytest.raises(ValueError, match="too small for the lags"):
        at.fit(dem, "fbs", blocks=0, lags=like_lags(2.0, 20.0))
