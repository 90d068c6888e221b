"""Figures (paper Fig 2-5): each function returns a pyplot-free Figure that saves to PNG."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr
from matplotlib.collections import PolyCollection
from matplotlib.figure import Figure

import anisoterrain as at
from anisoterrain.analysis import directional_hurst
from anisoterrain.viz import plot


@pytest.fixture(scope="module")
def dem():
    return at.generate(at.CFBS(0.3, 0.6), 129, seed=1, method="exact", dtype="float64", relief=100.0)


@pytest.fixture(scope="module")
def result(dem):
    return directional_hurst(dem)


def _png(fig, tmp_path, name):
    path = tmp_path / name
    fig.savefig(path, dpi=60)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_heightmap_extent_colorbar_and_missing(dem, tmp_path):
    holes = dem.copy()
    holes[0, 0] = np.nan  # the south-west corner: row 0, y smallest
    fig = plot.heightmap(holes, title="DEM")
    assert isinstance(fig, Figure)
    ax, cbar_ax = fig.axes
    image = ax.get_images()[0]
    # Extent in meters, pixel-centred nodes: x from -1 to 257, y likewise (2 m pixels).
    assert image.get_extent() == pytest.approx([-1.0, 257.0, -1.0, 257.0])
    assert cbar_ax.get_ylabel() == "height (m)"
    rgba = image.get_array()
    # North up: the south-west corner is the bottom-left pixel of the image, and transparent.
    assert rgba[-1, 0, 3] == 0.0 and np.all(rgba[:-1, :, 3] == 1.0)
    assert ax.get_xlabel() == "x, east (m)" and ax.get_ylabel() == "y, north (m)"
    _png(fig, tmp_path, "heightmap.png")


def test_heightmap_lights_slopes_facing_the_light():
    """A slope facing north is brighter than one facing south under a light from the north,
    for both row orders (the image is drawn north-up)."""
    y, _ = np.mgrid[0:40, 0:40].astype(float)
    down_to_north = -y  # y increases with the row: heights fall toward the north
    brightness = {}
    for name, heights in (("north", down_to_north), ("south", -down_to_north)):
        fig = plot.heightmap(heights, azdeg=0.0, altdeg=30.0, cmap="gray")
        brightness[name] = fig.axes[0].get_images()[0].get_array()[..., :3].mean()
    assert brightness["north"] > brightness["south"]
    north_up = xr.DataArray(
        down_to_north[::-1], dims=("y", "x"), coords={"y": np.arange(40)[::-1] * 1.0, "x": np.arange(40) * 1.0}
    )
    same = plot.heightmap(north_up, azdeg=0.0, altdeg=30.0, cmap="gray").axes[0].get_images()[0].get_array()[..., :3]
    assert same.mean() == pytest.approx(brightness["north"])


def test_polar_hurst_with_prediction_and_seed_band(dem, result, tmp_path):
    model = at.CFBS(0.3, 0.6)
    reference = dem.attrs["reference_length_m"] / dem.attrs["pixel_size"]
    predicted = model.predicted_hurst(result.azimuth, result.lag_vectors, reference_length=reference)
    fig = plot.polar_hurst(result, predicted=predicted, title="Fig 3")
    ax = fig.axes[0]
    assert ax.name == "polar"
    measured, model_line = ax.get_lines()
    theta, radius = measured.get_data()
    assert len(theta) == 25 and theta[-1] == pytest.approx(theta[0] + 2 * np.pi)  # closed curve
    np.testing.assert_allclose(radius[:-1], result.hurst)
    np.testing.assert_allclose(model_line.get_data()[1][:-1], predicted)
    assert ax.get_ylim() == (0.0, 1.0)
    _png(fig, tmp_path, "polar.png")

    seeds = np.stack([result.hurst, result.hurst + 0.1, result.hurst - 0.05])
    banded = plot.polar_hurst(result.azimuth, seeds, band="range").axes[0]
    assert any(isinstance(c, PolyCollection) for c in banded.collections)
    np.testing.assert_allclose(banded.get_lines()[0].get_data()[1][:-1], seeds.mean(axis=0))
    sd = plot.polar_hurst(result.azimuth, seeds, band="sd").axes[0]
    assert any(isinstance(c, PolyCollection) for c in sd.collections)


def test_polar_hurst_sorts_azimuths_and_accepts_a_dense_prediction():
    az = np.array([90.0, 0.0, 270.0, 180.0])
    h = np.array([0.6, 0.3, 0.6, 0.3])
    dense = np.arange(0, 360, 5.0)
    fig = plot.polar_hurst(az, h, predicted=np.full(dense.shape, 0.45), predicted_azimuth=dense)
    theta, radius = fig.axes[0].get_lines()[0].get_data()
    np.testing.assert_allclose(np.degrees(theta), [0, 90, 180, 270, 360])
    np.testing.assert_allclose(radius, [0.3, 0.6, 0.3, 0.6, 0.3])
    assert len(fig.axes[0].get_lines()[1].get_data()[0]) == len(dense) + 1


def test_polar_c_and_loglog(result, tmp_path):
    fig = plot.polar_c(result)
    np.testing.assert_allclose(fig.axes[0].get_lines()[0].get_data()[1][:-1], result.C)
    assert fig.axes[0].get_ylim()[1] == pytest.approx(1.1 * result.C.max())
    _png(fig, tmp_path, "c.png")
    fig = plot.loglog_fit(result, azimuths=[0, 90, 92])  # 92 picks 90 again: shown once
    ax = fig.axes[0]
    assert ax.get_xscale() == "log" and ax.get_yscale() == "log"
    lines = ax.get_lines()
    assert len(lines) == 4  # points and fitted line for 0 and 90
    np.testing.assert_allclose(lines[0].get_data()[1], result.mean_abs[0])
    fitted = lines[1].get_data()
    np.testing.assert_allclose(fitted[1], result.C[0] * fitted[0] ** result.hurst[0])
    assert "H = " in ax.get_legend().get_texts()[0].get_text()
    _png(fig, tmp_path, "loglog.png")


def test_plot_errors(result):
    with pytest.raises(ValueError, match="shape"):
        plot.polar_hurst(result.azimuth, np.ones(5))
    with pytest.raises(ValueError, match="band"):
        plot.polar_hurst(result, band="iqr")
    with pytest.raises(ValueError, match="azimuth and hurst"):
        plot.polar_hurst(np.arange(4.0))
    with pytest.raises(ValueError, match="DirectionalHurst"):
        plot.loglog_fit(np.ones(3))
    with pytest.raises(ValueError, match="predicted"):
        plot.polar_hurst(result, predicted=np.ones(3))


def test_no_pyplot_state():
    import sys

    before = "matplotlib.pyplot" in sys.modules
    plot.polar_hurst(np.arange(4) * 90.0, np.full(4, 0.5))
    assert ("matplotlib.pyplot" in sys.modules) == before


def test_heightmap_draws_into_given_axes():
    from matplotlib.figure import Figure

    import anisoterrain as at
    from anisoterrain.viz import plot

    fig = Figure()
    axes = fig.subplots(1, 2)
    dem = at.generate(at.FBS(0.5), 33, seed=0)
    assert plot.heightmap(dem, ax=axes[1], title="right") is fig
    assert axes[1].get_title() == "right" and len(axes[1].images) == 1 and not axes[0].images
