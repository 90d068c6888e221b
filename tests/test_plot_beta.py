"""plot.polar_beta: the measured beta(theta) over the whole circle, the model's nominal curve."""

import numpy as np
import pytest

import anisoterrain as at
from anisoterrain.analysis import directional as analysis
from anisoterrain.viz import plot


def test_polar_beta_draws_measured_and_nominal():
    model = at.AFBF(hurst={"shape": "step", "inside": 0.3, "outside": 0.7, "center": 90, "width": 45}, bands=16)
    results = [
        analysis.hurst_function(at.generate(model, 64, seed=s, method="exact"), directions=[0, 45, 90, 135])
        for s in range(2)
    ]
    fig = plot.polar_beta(results, predicted=model)
    ax = fig.axes[0]
    measured, nominal = ax.lines[0], ax.lines[1]
    # beta is pi-periodic: 4 azimuths drawn on both halves, closed.
    mean = np.mean([r.beta for r in results], axis=0)
    np.testing.assert_allclose(measured.get_ydata()[:4], mean)
    np.testing.assert_allclose(measured.get_ydata()[4:8], mean)
    theta = np.degrees(nominal.get_xdata()[:-1])
    np.testing.assert_allclose(nominal.get_ydata()[:-1], model.hurst_function(theta))
    one = plot.polar_beta(results[0], predicted=([0, 90], [0.7, 0.3]))
    np.testing.assert_allclose(one.axes[0].lines[1].get_ydata(), [0.7, 0.3, 0.7, 0.3, 0.7])


def test_polar_beta_checks():
    with pytest.raises(ValueError, match="HurstFunction"):
        plot.polar_beta([1, 2])
    r = analysis.hurst_function(np.random.default_rng(0).standard_normal((32, 32)).cumsum(0), directions=[0, 90])
    s = analysis.hurst_function(np.random.default_rng(1).standard_normal((32, 32)).cumsum(0), directions=[0, 45])
    with pytest.raises(ValueError, match="share their azimuths"):
        plot.polar_beta([r, s])
    with pytest.raises(ValueError, match="predicted must be"):
        plot.polar_beta(r, predicted=3.0)
