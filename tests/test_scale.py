"""H by scale: octave bands of lag and the one-break fit, on fields whose curve is known exactly.

The band slopes of a sum of two independent exact fBm are compared with the slope of
0.5 log v(d) over the same lag vectors, v the sum of the two increment variances (E|df| =
sqrt(2 v / pi) for Gaussian increments), not with numbers taken from the code.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import anisoterrain as at
from anisoterrain.analysis.scale import fit_break, hurst_by_scale


def test_fit_break_on_exact_curves():
    lags = 2.0 ** np.arange(0, 8, 0.25)
    b = fit_break(lags, np.minimum(lags, 16.0) ** 0.3 * np.maximum(lags / 16.0, 1.0) ** 0.8)
    assert b.lag == pytest.approx(16.0) and b.significant
    assert b.hurst_below == pytest.approx(0.3, abs=1e-9) and b.hurst_above == pytest.approx(0.8, abs=1e-9)
    straight = fit_break(lags, 3.0 * lags**0.5 * (1 + 0.001 * np.sin(lags)))
    assert not straight.significant and straight.hurst_single == pytest.approx(0.5, abs=0.01)
    assert math.isnan(fit_break(lags[:4], lags[:4]).lag)  # too few lags for a break


def _sum_of_fbm(size, seed, crossover):
    """H 0.25 below ``crossover`` pixels, H 0.9 above: sigma_rough chosen so both variances are
    equal at the crossover; the variance of the sum is the sum of the variances."""
    rough, smooth = at.FBS(0.25), at.FBS(0.9)
    a = at.generate(rough, size, seed=seed, method="stein", dtype="float64")
    b = at.generate(smooth, size, seed=seed + 100, method="stein", dtype="float64")
    L = a.attrs["reference_length_m"] / a.attrs["pixel_size"]
    scale = math.sqrt(smooth.increment_variance(crossover / L, 0.0) / rough.increment_variance(crossover / L, 0.0))
    values = scale * a.values + b.values
    variance = lambda v: (
        scale**2 * rough.increment_variance(v[:, 0] / L, v[:, 1] / L)
        + smooth.increment_variance(v[:, 0] / L, v[:, 1] / L)
    )
    return values, variance


@pytest.mark.slow
def test_bands_follow_the_exact_curve_of_a_sum_of_fbm():
    """Sum of exact fBm H 0.25 and H 0.9 crossing at 8 px, 1025^2, 2 fields: every band's H (mean over
    12 azimuths and the fields) within 0.06 of the exact band slope, the break significant between 4 and
    24 px, H below < 0.5 and above > 0.7. An exact fBm has no significant break."""
    errors, breaks = [], []
    for seed in (1, 2):
        values, variance = _sum_of_fbm(1025, seed, 8.0)
        r = hurst_by_scale(values, directions=12)
        expect = np.full(r.band_hurst.shape, np.nan)
        for k, vectors in enumerate(r.curve.lag_vectors):
            lengths = np.hypot(vectors[:, 0], vectors[:, 1])
            for j in range(len(r.band_edges) - 1):
                inside = (lengths >= r.band_edges[j] * (1 - 1e-9)) & (lengths <= r.band_edges[j + 1] * (1 + 1e-9))
                if inside.sum() >= 3:
                    expect[k, j] = np.polyfit(np.log(lengths[inside]), 0.5 * np.log(variance(vectors[inside])), 1)[0]
        errors.append(np.nanmean(r.band_hurst - expect, axis=0))
        breaks.append(r.scale_break)
    assert np.nanmax(np.abs(np.mean(errors, axis=0))) < 0.06, np.round(np.mean(errors, axis=0), 3)
    for b in breaks:
        assert b.significant and 4 <= b.lag <= 24, b
        assert b.hurst_below < 0.5 and b.hurst_above > 0.7, b
    fbm = hurst_by_scale(at.generate(at.FBS(0.5), 1025, seed=3, method="stein"), directions=12)
    assert not fbm.scale_break.significant, fbm.scale_break
    # Bands up to 1/16 of the side (the longer ones average few independent pairs and scatter more).
    short = fbm.band_edges[1:] <= 1025 / 16
    assert np.nanmax(np.abs(fbm.band_hurst[:, short] - 0.5)) < 0.1


def test_blurred_rough_field_breaks_from_smooth_to_rough():
    """Exact fBm H 0.25 blurred by a Gaussian of 2 px: smooth below a few pixels (H near 1), H 0.25
    far above; the break is significant, between 2 and 16 px, and every band up to 1/16 of the side is
    isotropic."""
    from scipy.ndimage import gaussian_filter

    dem = at.generate(at.FBS(0.25), 1025, seed=20, method="stein", dtype="float64")
    r = hurst_by_scale(gaussian_filter(dem.values, 2.0, mode="nearest"), directions=12)
    b = r.scale_break
    assert b.significant and 2 <= b.lag <= 16 and b.hurst_below > 0.7 and b.hurst_above < 0.45, b
    short = (r.band_edges[1:] <= 1025 / 16) & np.isfinite(r.band_V)  # longer bands scatter more
    assert abs(np.mean(r.band_hurst[:, np.flatnonzero(short)[-1]]) - 0.25) < 0.06
    assert np.all(r.band_V[short] < 0.3), r.band_V


def test_result_shapes_and_json():
    import json

    r = hurst_by_scale(at.generate(at.FBS(0.4), 257, seed=4, method="stein"), directions=4)
    assert r.band_hurst.shape == (4, len(r.band_edges) - 1)
    np.testing.assert_allclose(np.diff(np.log2(r.band_edges)), 1.0)
    json.dumps(r.to_dict(), allow_nan=False)
    with pytest.raises(ValueError, match="band_octaves"):
        hurst_by_scale(np.zeros((10, 10)), band_octaves=0)


def test_docstring_examples():
    import doctest

    import anisoterrain.analysis.scale as module

    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0
