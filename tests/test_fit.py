"""anisoterrain.fit and generate_like: recovery on exact fields, the registry, the report,
the grid of a terrain made like a DEM (also a real geographic DEM), and the command line."""

import json
import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import pytest

import anisoterrain as at
from anisoterrain.models import HURST, SIGMA, Bounds, Model
from anisoterrain.models.registry import fit_spec, fittable_models
from anisoterrain.models.spec import FitSpec

TRUTH = at.CFBS(0.3, 0.7, azimuth=30.0)  # rho = 0, p = 1/2: exactly what fit's CFBS represents


def _angle_diff(a, b, period=180.0):
    return (a - b + period / 2) % period - period / 2


@pytest.fixture(scope="module")
def exact_fits():
    """Fits of 20 exact CFBS fields at 1025^2 (about 25 s; benchmarks/bench_fit.py times them)."""
    out = []
    for seed in range(20):
        dem = at.generate(TRUTH, 1025, seed=seed, method="exact")
        out.append(at.fit(dem, "cfbs", blocks=0))
    return out


@pytest.mark.slow
def test_exact_cfbs_parameters_recovered(exact_fits):
    hx = np.array([r.model.hx for r in exact_fits])
    hy = np.array([r.model.hy for r in exact_fits])
    az = np.array([r.model.azimuth for r in exact_fits])
    # The stated goal (mean within 0.03 and 3 degrees), or three standard errors of the mean of
    # these seeds where their spread makes 0.03 stricter than the sample can resolve.
    for values, truth, goal in ((hx, 0.3, 0.03), (hy, 0.7, 0.03)):
        tolerance = max(goal, 3 * values.std(ddof=1) / math.sqrt(len(values)))
        assert abs(values.mean() - truth) < tolerance, (values, tolerance)
    assert abs(_angle_diff(az, 30.0).mean()) < 3.0
    assert np.all(np.abs(_angle_diff(az, 30.0)) < 3.0)
    for r in exact_fits:
        assert r.model.p == 0.5 and r.model.rho == 0.0


def test_exact_cfbs_sigmas_recovered(exact_fits):
    """Each fitted 1-D process has the truth's increment deviation at the fit's reference
    length (the truth's L is the generation's world scale, 1024 pixels = 2048 m)."""
    for r in exact_fits[:6]:
        L, m = r.reference_length, r.model
        for fitted_sd, sigma, weight, hurst in (
            (m.p * m.sigma_x, TRUTH.sigma_x, TRUTH.p, TRUTH.hx),
            ((1 - m.p) * m.sigma_y, TRUTH.sigma_y, 1 - TRUTH.p, TRUTH.hy),
        ):
            true_sd = weight * sigma * (L / 2048.0) ** hurst
            # E|df| at lag L within 15 % (an H error of 0.05 over the 1.4 octaves to the window's end).
            assert 0.85 < fitted_sd / true_sd < 1.15, (m, fitted_sd, true_sd)


def test_report_predicts_measured_hurst(exact_fits):
    r = exact_fits[0]
    assert r.azimuth.shape == r.measured_hurst.shape == r.predicted_hurst.shape == r.rms_residual.shape
    assert np.all(np.diff(r.azimuth) > 0) and r.azimuth.min() >= 0 and r.azimuth.max() < 180
    # Away from the smooth axis the measured and predicted H agree to the estimator's spread.
    off_axis = np.abs(_angle_diff(r.azimuth, 120.0)) > 10
    assert np.median(np.abs(r.measured_hurst - r.predicted_hurst)[off_axis]) < 0.05
    assert 0 < r.rms < 0.1
    assert r.lag_window[0] > 0 and r.lag_window[1] > r.lag_window[0]
    record = json.loads(json.dumps(r.to_dict(), allow_nan=False))
    assert record["model"]["model"] == "CFBS" and len(record["residuals"]) == len(r.azimuth)


@pytest.fixture(scope="module")
def isotropic():
    return at.generate(at.FBS(0.5), 1025, seed=11, method="stein")


@pytest.mark.slow
def test_isotropic_field_fits_equal_exponents(isotropic):
    r = at.fit(isotropic, "cfbs")
    se = math.hypot(r.stderr["hx"], r.stderr["hy"])
    assert np.isfinite(se) and se > 0
    assert r.model.hy - r.model.hx < 3 * se + 0.02, (r.model, r.stderr)
    f = at.fit(isotropic, "fbs")
    assert abs(f.model.hurst - 0.5) < 3 * f.stderr["hurst"] + 0.02, (f.model, f.stderr)
    assert set(f.stderr) == {"hurst", "sigma"} and "blocks" in f.stderr_method


def test_block_standard_errors_track_the_spread(exact_fits):
    """Block errors of one field against the spread of hx over independent seeds: same order."""
    seed_sd = np.std([r.model.hx for r in exact_fits], ddof=1)
    r = at.fit(at.generate(TRUTH, 1025, seed=100, method="exact"), "cfbs")
    assert len(r.block_models) == 9
    assert seed_sd / 4 < r.stderr["hx"] < seed_sd * 4, (r.stderr["hx"], seed_sd)


def test_new_model_class_adds_itself(isotropic):
    """A model class declaring a FitSpec is fitted from its increment variance alone."""

    @dataclass(frozen=True)
    class PowerLaw(Model):
        name: ClassVar[str] = "PowerLaw"
        bounds: ClassVar[dict[str, Bounds]] = {"hurst": HURST, "amplitude": SIGMA}
        fit_spec: ClassVar[FitSpec] = FitSpec(scale=("amplitude",))
        hurst: float
        amplitude: float = 1.0

        def increment_variance(self, dx, dy):
            return self.amplitude**2 * (np.square(dx) + np.square(dy)) ** self.hurst

    assert fittable_models()["powerlaw"] is PowerLaw and fit_spec(PowerLaw).scale == ("amplitude",)
    mine = at.fit(isotropic, "powerlaw", blocks=0)
    fbs = at.fit(isotropic, "fbs", blocks=0)
    assert mine.model.hurst == pytest.approx(fbs.model.hurst, abs=1e-6)
    assert mine.model.amplitude == pytest.approx(fbs.model.sigma, rel=1e-5)


def test_unknown_model_and_flat_dem():
    with pytest.raises(ValueError, match="model must be one of"):
        at.fit(np.random.default_rng(0).normal(size=(65, 65)), "nope")
    with pytest.raises(ValueError):
        at.fit(np.zeros((129, 129)))


# --- generate like -------------------------------------------------------------------------


def test_generate_like_grid_range_and_model():
    dem = at.generate(TRUTH, 513, seed=3, method="exact", relief=300.0)
    new = at.generate_like(dem, "cfbs", seed=4, method="exact", match_range=True)
    assert new.attrs["amplitude"] == "matched to the DEM's height range"
    assert new.shape == dem.shape and new.dims == dem.dims
    assert np.array_equal(new.x, dem.x) and np.array_equal(new.y, dem.y)
    assert float(new.min()) == float(dem.min()) and float(new.max()) == float(dem.max())
    assert not np.array_equal(new.values, dem.values)
    params = json.loads(new.attrs["model_params"])
    assert params["model"] == "CFBS" and new.attrs["seed"] == 4
    refit = at.fit(new, blocks=0)
    assert abs(_angle_diff(refit.model.azimuth, 30.0)) < 3 and abs(refit.model.hx - 0.3) < 0.06
    with pytest.raises(TypeError, match="like"):  # "like" is a workflow (fit, then generate), not a generate option
        at.generate(shape=64, like=dem, seed=1)


def test_generate_like_keeps_world_orientation_of_north_up_dem():
    """Rows stored north-up (y decreasing): the same world field, so the same fitted azimuth,
    and the new terrain's ridges run the same way in the world."""
    dem = at.generate(TRUTH, 513, seed=5, method="exact")
    north_up = dem[::-1]  # the same heights at the same (x, y): y now decreases with the row
    assert at.fit(north_up, blocks=0).model.azimuth == pytest.approx(at.fit(dem, blocks=0).model.azimuth, abs=1e-6)
    new = at.generate_like(north_up, "cfbs", seed=6, method="exact")
    assert new.y.values[0] > new.y.values[-1]
    assert abs(_angle_diff(at.fit(new, blocks=0).model.azimuth, 30.0)) < 3


def test_generate_like_keeps_nodata():
    dem = at.generate(TRUTH, 257, seed=7, method="exact", relief=100.0)
    holed = dem.copy()
    holed.values[:20, :30] = np.nan
    new = at.generate_like(holed, seed=8)
    assert np.array_equal(np.isnan(new.values), np.isnan(holed.values))
    assert float(new.min()) == float(holed.min()) and float(new.max()) == float(holed.max())


@pytest.fixture(scope="module")
def jacksboro_tif(tmp_path_factory):
    """matplotlib's real sample DEM (3 arc-second pixels, row 0 north) as a GeoTIFF, EPSG:4326."""
    import xarray as xr
    from matplotlib import cbook

    from anisoterrain.io import write_dem

    data = cbook.get_sample_data("jacksboro_fault_dem.npz")
    z = data["elevation"].astype(np.float32)
    rows, cols = z.shape
    step = float(data["dx"])
    lon = float(data["xmin"]) + step * np.arange(cols)
    lat = max(float(data["ymin"]), float(data["ymax"])) - step * np.arange(rows)
    dem = xr.DataArray(z, dims=("y", "x"), coords={"y": lat, "x": lon}, attrs={"crs": "EPSG:4326"})
    path = tmp_path_factory.mktemp("jacksboro") / "jacksboro.tif"
    write_dem(path, dem)
    return path, dem


@pytest.mark.slow
def test_jacksboro_fit_and_like_api(jacksboro_tif):
    _, dem = jacksboro_tif
    r = at.fit(dem, "cfbs")
    assert r.units == "m" and 0 < r.model.hx <= r.model.hy < 1 and np.isfinite(r.rms)
    new = at.generate_like(dem, r, seed=1)
    assert new.shape == dem.shape and new.attrs["crs"] == "EPSG:4326"
    assert np.array_equal(new.x, dem.x) and np.array_equal(new.y, dem.y)
    assert float(new.min()) == float(dem.min()) and float(new.max()) == float(dem.max())


@pytest.mark.slow
def test_cli_fit_and_generate_like_on_jacksboro(jacksboro_tif, tmp_path):
    import rasterio

    from anisoterrain.cli import main
    from anisoterrain.fit import DEFAULT_CANDIDATES

    path, _ = jacksboro_tif
    out_json, out_png, out_tif = tmp_path / "fit.json", tmp_path / "fit.png", tmp_path / "like.tif"
    with pytest.raises(SystemExit) as done:
        main(["fit", str(path), "--json", str(out_json), "--plot", str(out_png)])
    assert done.value.code == 0
    record = json.loads(out_json.read_text())
    assert record["units"] == "m" and out_png.stat().st_size > 0
    # --model auto: the six candidates ranked by BIC, the best fitted; Jacksboro's increments break between
    # scales (a significant break by the analysis' own F test), and the two-regime model is the one chosen
    ranked = [c["model"] for c in record["choice"]["candidates"]]
    assert sorted(ranked) == sorted(DEFAULT_CANDIDATES) and record["model"]["model"] == ranked[0]
    from anisoterrain.analysis import hurst_by_scale

    assert hurst_by_scale(path).scale_break.significant and ranked[0] == "scale-break"
    with pytest.raises(SystemExit) as done:
        main(["generate", "like", str(path), "-o", str(out_tif), "--seed", "3", "-q"])
    assert done.value.code == 0
    with rasterio.open(path) as a, rasterio.open(out_tif) as b:
        assert a.shape == b.shape and a.transform == b.transform and a.crs == b.crs
        za, zb = a.read(1, masked=True), b.read(1, masked=True)
        assert za.min() == zb.min() and za.max() == zb.max()


def test_cli_errors(tmp_path, capsys):
    from anisoterrain.cli import main
    from anisoterrain.io import write_dem

    flat = tmp_path / "flat.tif"
    write_dem(flat, np.zeros((129, 129), dtype=np.float32), pixel_size=2.0)
    for argv in (
        ["fit", str(flat)],
        ["fit", str(flat), "--model", "nope"],
        ["generate", "like", str(flat), "-o", str(tmp_path / "x.tif")],
    ):
        with pytest.raises(SystemExit) as done:
            main(argv)
        assert done.value.code == 2
        err = capsys.readouterr().err
        assert err.startswith("anisoterrain: error:") and err.count("\n") == 1
    assert not (tmp_path / "x.tif").exists()
