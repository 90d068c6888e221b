"""The model theory of section 3 (Xia et al. 2009, corrected eq 15, docs/theory.md#local-hurst-exponent
and #finite-scale-anisotropy):
``local_hurst`` and ``predicted_hurst``, checked against their definitions."""

from __future__ import annotations

import math

import numpy as np
import pytest

import anisoterrain as at
from anisoterrain.models import Model

LAGS = np.geomspace(1e-3, 0.5, 9)
THETAS = np.arange(0.0, 360.0, 7.5)
MODELS = [
    at.CFBS(0.3, 0.6, rho=0.8),
    at.CFBS(0.4, 0.8, rho=0.8),
    at.CFBS(0.3, 0.7, sigma_x=2.0, sigma_y=0.5, p=0.3, rho=0.0),
    at.CFBS(0.25, 0.9, p=0.8, rho=-0.4, azimuth=30.0),
]


class Numeric(Model):
    """A model with only ``increment_variance``: the base class's numerical local_hurst."""

    name = "numeric"

    def __init__(self, inner):
        self.inner = inner

    def increment_variance(self, dx, dy):
        return self.inner.increment_variance(dx, dy)


@pytest.mark.parametrize("model", MODELS, ids=repr)
def test_axis_corollaries(model):
    """theta along the model's x axis gives Hx, along its y axis Hy, at every lag (section 3)."""
    a = model.azimuth
    for theta, expect in [(a, model.hx), (a + 180, model.hx), (a + 90, model.hy), (a + 270, model.hy)]:
        np.testing.assert_allclose(model.local_hurst(theta, LAGS), expect, rtol=0, atol=1e-12)


@pytest.mark.parametrize("p", [0.1, 0.5, 0.9])
@pytest.mark.parametrize("rho", [-0.5, 0.0, 0.8])
def test_equal_exponents_give_that_exponent(p, rho):
    """Hx = Hy = H gives H in every direction whatever p, rho and the sigmas (section 3)."""
    model = at.CFBS(0.45, 0.45, sigma_x=1.7, sigma_y=0.6, p=p, rho=rho)
    theta, lag = np.meshgrid(THETAS, LAGS)
    np.testing.assert_allclose(model.local_hurst(theta, lag), 0.45, rtol=0, atol=1e-12)


@pytest.mark.parametrize("model", MODELS, ids=repr)
def test_closed_form_equals_numerical_derivative(model):
    """CFBS's closed-form eq 15 equals d log sigma / d log lag of its eq 13 variance.

    Off the model's own axes: on them the closed form is exact (cos = 0) while the grid-side
    rotation leaves a rounding-level component whose |l|^(2H) is not differentiable at 0.
    """
    off_axis = THETAS[np.abs(((THETAS - model.azimuth) + 45) % 90 - 45) > 1]
    theta, lag = np.meshgrid(off_axis, LAGS)
    closed = model.local_hurst(theta, lag)
    numeric = Numeric(model).local_hurst(theta, lag)
    # Central difference with step 1e-4 in log lag: truncation ~ 1e-8 * |d3 log v| <= 1e-7.
    np.testing.assert_allclose(closed, numeric, rtol=0, atol=1e-7)
    # An independent check by a finite difference over a wider step.
    h = 1e-3
    up = model._direction_variance(theta, lag * math.exp(h))
    down = model._direction_variance(theta, lag * math.exp(-h))
    np.testing.assert_allclose(closed, 0.25 * (np.log(up) - np.log(down)) / h, rtol=0, atol=1e-5)


def test_local_hurst_between_the_exponents_for_nonnegative_rho():
    """For rho >= 0 every term of eq 13 is >= 0, so H is a weighted mean of Hx, (Hx+Hy)/2, Hy."""
    for model in (MODELS[0], MODELS[1], MODELS[2]):
        theta, lag = np.meshgrid(THETAS, LAGS)
        h = model.local_hurst(theta, lag)
        assert np.all(h >= min(model.hx, model.hy) - 1e-12) and np.all(h <= max(model.hx, model.hy) + 1e-12)


def test_small_lags_tend_to_the_rougher_exponent():
    """docs/theory.md#finite-scale-anisotropy: as the lag -> 0 H tends to min(Hx, Hy) off the smoother axis."""
    model = at.CFBS(0.3, 0.6)
    h = model.local_hurst(45.0, np.array([1e-12, 1e-6, 1e-2, 1.0]))
    assert abs(h[0] - 0.3) < 1e-3 and np.all(np.diff(h) > 0)


def test_reference_length_rescales_the_lag():
    model = MODELS[2]
    np.testing.assert_allclose(
        model.local_hurst(30.0, LAGS * 512, reference_length=512), model.local_hurst(30.0, LAGS), rtol=1e-12
    )


def test_fbs_is_isotropic():
    model = at.FBS(0.35, sigma=3.0)
    np.testing.assert_allclose(model.local_hurst(THETAS, 0.1), 0.35)
    vectors = [np.array([[1, 0], [2, 0], [4, 0]]), np.array([[3, 4], [6, 8], [30, 40]])]
    np.testing.assert_allclose(model.predicted_hurst([0.0, 53.13], vectors, reference_length=100), 0.35, atol=1e-12)


def _slope(lengths, variance):
    x = np.log(lengths)
    y = 0.5 * np.log(variance)
    return np.polyfit(x, y, 1)[0]


def test_predicted_hurst_with_lengths_is_the_fitted_slope():
    """One array of lag lengths: the OLS slope of log sqrt(v(l cos t, l sin t)) on log l."""
    model = MODELS[0]
    lags = np.geomspace(1, 64, 13)
    azimuth = np.array([0.0, 15.0, 45.0, 80.0, 90.0])
    got = model.predicted_hurst(azimuth, lags, reference_length=1024)
    for theta, value in zip(azimuth, got):
        # Rounded so that 90 degrees gives exactly (0, 1), as the models' own helper does.
        c, s = round(math.cos(math.radians(theta)), 14), round(math.sin(math.radians(theta)), 14)
        v = model.increment_variance(lags * c / 1024, lags * s / 1024)
        assert value == pytest.approx(_slope(lags, v), abs=1e-10)
    assert got[0] == pytest.approx(0.3, abs=1e-12) and got[-1] == pytest.approx(0.6, abs=1e-12)


def test_predicted_hurst_with_vector_lags_uses_each_vector():
    """Per-azimuth lag vectors: each vector's own direction and length (the lattice estimator's
    input); the azimuth values themselves are not used."""
    model = MODELS[2]
    vectors = [np.array([[4, 1], [8, 2], [16, 4], [32, 8]]), np.array([[5, 3], [10, 6], [20, 12]])]
    got = model.predicted_hurst([15.0, 30.0], vectors, reference_length=256)
    for vec, value in zip(vectors, got):
        v = model.increment_variance(vec[:, 0] / 256, vec[:, 1] / 256)
        assert value == pytest.approx(_slope(np.hypot(vec[:, 0], vec[:, 1]), v), abs=1e-12)
    # The same as lengths along the vectors' exact directions, not along 15 and 30 degrees.
    along = model.predicted_hurst([math.degrees(math.atan2(1, 4))], np.hypot(4, 1) * np.array([1, 2, 4, 8]), 256)
    assert got[0] == pytest.approx(along[0], abs=1e-12)
    assert got[0] != pytest.approx(model.predicted_hurst([15.0], np.hypot(4, 1) * np.array([1, 2, 4, 8]), 256)[0])


def test_predicted_hurst_is_symmetric_under_half_turn():
    model = MODELS[2]
    lags = np.geomspace(2, 100, 8)
    np.testing.assert_allclose(
        model.predicted_hurst(THETAS, lags, 500), model.predicted_hurst(THETAS + 180, lags, 500), atol=1e-12
    )


def test_predicted_hurst_bad_vector_shapes():
    with pytest.raises(ValueError, match="for 2 azimuths"):
        MODELS[0].predicted_hurst([0.0, 1.0], [np.ones((3, 2))])
    with pytest.raises(ValueError, match=r"shape \(n, 2\)"):
        MODELS[0].predicted_hurst([0.0], [np.ones((3, 3))])


def test_rotated_cfbs_prediction_along_its_own_axes_is_exact():
    # The rotation's rounding noise must not leak the rough process into the smooth axis.
    model = at.CFBS(0.25, 0.9, p=0.8, rho=-0.4, azimuth=30)
    lags = np.geomspace(0.01, 0.2, 8)
    np.testing.assert_allclose(model.predicted_hurst([120, 300, 30, 210], lags), [0.9, 0.9, 0.25, 0.25], atol=1e-9)
