"""Real DEMs shipped offline by matplotlib: Jacksboro fault (geographic 3 arc-second, about
74.5 m x 92.5 m pixels) and topobathy. Their verdicts must be stable across lag windows."""

from __future__ import annotations

import numpy as np
import pytest

from anisoterrain.analysis import directional_hurst, dominant_direction, verdict
from anisoterrain.analysis.scale import hurst_by_scale


def _jacksboro_tif(tmp_path):
    cbook = pytest.importorskip("matplotlib.cbook")
    import rasterio
    from rasterio.transform import from_origin

    data = cbook.get_sample_data("jacksboro_fault_dem.npz")
    z = np.asarray(data["elevation"], dtype=np.float32)
    north = max(float(data["ymin"]), float(data["ymax"]))  # the file's ymin / ymax are swapped in meaning
    path = tmp_path / "jacksboro.tif"
    with rasterio.open(
        path,
        "w",
        driver="GTiff",
        width=z.shape[1],
        height=z.shape[0],
        count=1,
        dtype="float32",
        crs="EPSG:4326",
        transform=from_origin(float(data["xmin"]), north, float(data["dx"]), float(data["dy"])),
    ) as dst:
        dst.write(z, 1)
    return path


def test_jacksboro_is_isotropic_at_every_lag_window(tmp_path):
    path = _jacksboro_tif(tmp_path)
    r = directional_hurst(path)
    assert r.units == "m" and 74 < r.pixel_size[0] < 75.5 and 92 < r.pixel_size[1] < 93
    assert r.V < 0.3 and 0.4 < r.hurst.mean() < 0.8
    d = dominant_direction(path)
    assert verdict(d.V) == "isotropic"  # the fine search reads V 0.35: below T = 0.5
    for longest in (600.0, 1200.0, 2400.0, 4800.0):
        lags = 74.5 * 2.0 ** np.arange(0, np.log2(longest / 74.5) + 1e-9, 0.25)
        window = directional_hurst(path, lags=lags)
        assert verdict(window.V) == "isotropic", (longest, window.V)
    # H falls with scale: smoother hillslopes, rougher landscape.
    scale = hurst_by_scale(path)
    assert scale.scale_break.hurst_below > scale.scale_break.hurst_above


def test_topobathy_in_geographic_coordinates():
    cbook = pytest.importorskip("matplotlib.cbook")
    import xarray as xr

    data = cbook.get_sample_data("topobathy.npz")
    lat, lon = np.asarray(data["latitude"], dtype=float), np.asarray(data["longitude"], dtype=float)
    # Its coordinates are stored in float32 (steps vary by 3e-4 of a step): put them on their regular grid.
    lat, lon = np.linspace(lat[0], lat[-1], lat.size), np.linspace(lon[0], lon[-1], lon.size)
    z = xr.DataArray(np.asarray(data["topo"], dtype=float), dims=("lat", "lon"), coords={"lat": lat, "lon": lon})
    r = directional_hurst(z)
    assert r.units == "m"
    assert np.all(np.isfinite(r.hurst)) and 0.3 < r.hurst.mean() < 1.0
    d = dominant_direction(z)
    assert verdict(d.V) in ("isotropic", "anisotropic") and 0 <= d.azimuth < 180
