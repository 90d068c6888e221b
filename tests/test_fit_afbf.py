"""fit(dem, "afbf"): a cosine Hurst function and a constant topothesy, recovered on exact
Cholesky references of a step Hurst function (variogram computed here by SciPy), on fields of
the package's exact generator, and on an isotropic fBm; the fit's coarse quadrature against its
derived error bound; the report and the command line."""

import json
import math

import numpy as np
import pytest

import anisoterrain as at
from anisoterrain.models.bands import AFBF, FIT_CELLS, afbf_anisotropy
from anisoterrain.models.registry import fit_spec, fittable_models

COSINE = {"shape": "cosine", "mean": 0.5, "amplitude": 0.2, "center": 30.0}


def _doubled_angle_stats(centers):
    """Circular mean and standard deviation (degrees) of axes (period 180)."""
    z = np.exp(2j * np.deg2rad(np.asarray(centers)))
    mean = (np.degrees(np.angle(z.mean())) / 2.0) % 180.0
    sd = np.degrees(np.sqrt(-2.0 * np.log(abs(z.mean())))) / 2.0
    return mean, sd


def _axis_difference(a, b):
    return abs((a - b + 90.0) % 180.0 - 90.0)


def test_registry_bounds_and_template_checks():
    assert fittable_models()["afbf"] is AFBF
    spec = fit_spec(AFBF)
    assert spec.flat is not None and spec.angles == {"hurst.center": 180.0}
    flat = spec.flat(None)
    assert tuple(flat.bounds) == ("hurst.mean", "hurst.amplitude", "hurst.center", "topothesy")
    assert flat.variance_scale == ("topothesy",)
    # build clips the amplitude onto 0 < mean -+ |amplitude| < 1 (continuously)
    m = flat.build({"hurst.mean": 0.8, "hurst.amplitude": 0.4, "hurst.center": 10.0, "topothesy": 2.0})
    assert m.hurst["mean"] + m.hurst["amplitude"] < 1.0 and m.hurst["amplitude"] > 0.19
    with pytest.raises(ValueError, match="cosine hurst and a constant topothesy"):
        spec.flat(AFBF(hurst=0.5))


def test_fit_quadrature_within_its_derived_bound():
    """Product integration with beta frozen at each cell's centre, h = pi / cells: with
    L = log(r |cos s|), beta' <= 2A, beta'' <= 4A, the leading error of the cell sums is
    (h^2 / 12) E_w[|L beta''| + 2 L^2 beta'^2] relative to v (w the integrand's weight), and
    E_w|log|cos s|| <= log 2 < 0.7, E_w log^2|cos s| <= pi^2/12 + log^2 2 < 1.15^2, so
    rel. error <= (h^2 / 12) [4A (l + 0.7) + 8A^2 (l + 1.15)^2], l = |log r|. Reference: the same
    model on 16384 cells (error (16384 / FIT_CELLS)^2 times smaller; the 2048-cell default is
    checked against adaptive quadrature in tests/test_bands.py)."""
    rng = np.random.default_rng(3)
    psi = rng.uniform(-math.pi, math.pi, 200)
    r = np.exp(rng.uniform(math.log(0.01), math.log(10.0), 200))
    dx, dy = r * np.cos(psi), r * np.sin(psi)
    h = math.pi / FIT_CELLS
    for amplitude in (0.1, 0.25, 0.45):
        hurst = {**COSINE, "amplitude": amplitude}
        fine = AFBF(hurst=hurst, quadrature=16384).increment_variance(dx, dy)
        coarse = AFBF(hurst=hurst, quadrature=FIT_CELLS).increment_variance(dx, dy)
        ell = np.abs(np.log(r))
        bound = h**2 / 12 * (4 * amplitude * (ell + 0.7) + 8 * amplitude**2 * (ell + 1.15) ** 2)
        assert np.all(np.abs(coarse / fine - 1) <= bound)
        assert np.max(np.abs(coarse / fine - 1)) > bound.min() / 100  # the bound is not vacuous


# --- (1) exact Cholesky references of a step Hurst function ------------------------------


def _cos_power(alpha, x):
    """int_0^x |cos s|^alpha ds, any real x: odd, B(1/2, (alpha+1)/2) per pi, regularised incomplete beta inside."""
    from scipy.special import beta, betainc

    b = 0.5 * (alpha + 1.0)
    full = beta(0.5, b)
    turns = np.floor((x + math.pi / 2) / math.pi)
    rest = x - turns * math.pi
    return turns * full + np.sign(rest) * 0.5 * full * betainc(0.5, b, np.sin(rest) ** 2)


def _step_variogram(dx, dy, inside, outside, center, width):
    """v(d) = int_{-pi/2}^{pi/2} |<d, u(theta)>|^(2 beta(theta)) dtheta for beta = inside within
    width / 2 of center, outside elsewhere (tau = 1): each piece r^(2 beta) times the arc of |cos|^(2 beta)."""
    r, psi = np.hypot(dx, dy), np.arctan2(dy, dx)
    c, w = math.radians(center), math.radians(width)
    total = np.zeros_like(r)
    for lo, hi, b in ((c - w / 2, c + w / 2, inside), (c + w / 2, c - w / 2 + math.pi, outside)):
        arc = _cos_power(2 * b, hi - psi) - _cos_power(2 * b, lo - psi)
        total += np.where(r > 0, r ** (2 * b), 0.0) * arc
    return total


def _cholesky_fields(size, length, seeds, **step):
    """Exact fields with f(0) = 0: Cholesky of Cov(f(x), f(y)) = (v(x) + v(y) - v(x - y)) / 2 on
    the grid (x along columns, y along rows), lags in units of ``length`` pixels."""
    k = np.arange(-(size - 1), size)
    lag_x, lag_y = np.meshgrid(k, k)
    table = _step_variogram(lag_x / length, lag_y / length, **step)
    rows, cols = np.mgrid[0:size, 0:size]
    x, y = cols.ravel()[1:], rows.ravel()[1:]

    def v(ax, ay):
        return table[ay + size - 1, ax + size - 1]

    cov = 0.5 * (v(x, y)[:, None] + v(x, y)[None, :] - v(x[:, None] - x[None, :], y[:, None] - y[None, :]))
    factor = np.linalg.cholesky(cov)
    for seed in seeds:
        draw = factor @ np.random.default_rng(seed).standard_normal(size * size - 1)
        yield np.concatenate([[0.0], draw]).reshape(size, size)


def test_step_reference_variogram_is_the_models():
    # The test's closed form and AFBF's exact pieces are written apart; they must agree.
    step = dict(inside=0.3, outside=0.7, center=30.0, width=90.0)
    dx, dy = np.meshgrid(np.linspace(-1, 1, 9), np.linspace(-1, 1, 9))
    model = AFBF(hurst={"shape": "step", **step})
    assert np.allclose(_step_variogram(dx, dy, **step), model.increment_variance(dx, dy), rtol=1e-12, atol=0)


def test_cosine_fit_of_cholesky_step_fields_points_at_the_step():
    """beta = 0.3 within 45 degrees of azimuth 30, 0.7 elsewhere: the best cosine has its
    minimum at 30 by symmetry, so its center (the largest beta) is at 120, its mean between the
    two levels and its amplitude > 0. Tolerance: 4 standard errors of the circular mean of the
    seeds' centers (their spread measured here), and the mean and amplitude ordered as the step's."""
    step = dict(inside=0.3, outside=0.7, center=30.0, width=90.0)
    fits = [
        at.fit(z, "afbf", reference_length=64.0, blocks=0, directions=18).model.hurst
        for z in _cholesky_fields(48, 64.0, range(6), **step)
    ]
    centers = [h["center"] % 180.0 for h in fits]
    mean_center, sd = _doubled_angle_stats(centers)
    assert _axis_difference(mean_center, 120.0) < 4 * sd / math.sqrt(len(fits)), (centers, mean_center, sd)
    means = np.array([h["mean"] for h in fits])
    assert 0.3 < means.mean() < 0.7
    assert np.mean([h["amplitude"] for h in fits]) > 0.05


# --- (2) the package's exact generator -----------------------------------------------------


@pytest.fixture(scope="module")
def generated_fits():
    """Fits of four exact 257^2 AFBF fields with the cosine COSINE, at the generator's L."""
    model = AFBF(hurst=COSINE, topothesy=1.0)
    out = []
    for seed in range(4):
        z = at.generate(model, 257, seed=seed, method="exact")
        out.append(at.fit(z, "afbf", reference_length=float(z.attrs["reference_length_m"]), blocks=0))
    return out


def test_cosine_recovered_on_generated_fields(generated_fits):
    """Mean, amplitude and center within 4 standard errors of the seeds' mean (docs/fit.md has the
    bias and spread over 8 seeds: the bias is well inside that); the spread must be small enough to
    tell the amplitude from 0."""
    est = np.array([[r.model.hurst[k] for k in ("mean", "amplitude")] for r in generated_fits])
    se = est.std(0, ddof=1) / math.sqrt(len(est))
    assert np.all(np.abs(est.mean(0) - [0.5, 0.2]) < 4 * se + 0.01), (est, se)
    assert np.all(est[:, 1] > 0.1)
    center, sd = _doubled_angle_stats([r.model.hurst["center"] % 180.0 for r in generated_fits])
    assert _axis_difference(center, 30.0) < 4 * sd / math.sqrt(len(est)) + 0.5, (center, sd)


def test_center_is_where_the_ridges_run(generated_fits):
    """The fitted center (largest beta) is the azimuth of the field's smallest increments
    (analysis.smoothest_azimuth of the fit's own measurement, the direction the ridges run): the
    seeds' circular mean of it within 2.5 degrees (half the measurement's 5-degree azimuth grid)
    plus 4 standard errors of that mean (the seeds' own spread) of the mean fitted center and of
    the true center. One field's ridge scatters by about 10 degrees at this size (8 seeds: 5 to 35
    degrees around the true 30), so a single field cannot be held to 10 degrees."""
    from anisoterrain.analysis import directional as analysis

    ridges = [float(analysis.smoothest_azimuth(r.analysis)) for r in generated_fits]
    mean, sd = _doubled_angle_stats(ridges)
    center, _ = _doubled_angle_stats([r.model.hurst["center"] for r in generated_fits])
    tolerance = 2.5 + 4 * sd / math.sqrt(len(ridges))
    assert _axis_difference(mean, center) < tolerance, (ridges, center, tolerance)
    assert _axis_difference(mean, COSINE["center"]) < tolerance, (ridges, tolerance)


# --- (3) an isotropic fBm ------------------------------------------------------------------


def test_isotropic_fbm_has_no_significant_amplitude():
    """Stein's exact fBm (H 0.5): the amplitude is small, the Hotelling test over 3 x 3 blocks does
    not find it (p > 0.01), so the center is undefined (NaN)."""
    fits = []
    for seed in range(2):
        z = at.generate(at.FBS(0.5), 257, seed=seed, method="stein")
        fits.append(at.fit(z, "afbf", reference_length=float(z.attrs["reference_length_m"])))
    for r in fits:
        a = afbf_anisotropy(r)
        assert a["p_value"] > 0.01 and a["significant"] is False, a
        assert math.isnan(a["center_azimuth"]) and math.isnan(a["center_bearing"])
        assert abs(r.model.hurst["mean"] - 0.5) < 0.1
    assert np.mean([r.model.hurst["amplitude"] for r in fits]) < 0.1


# --- report and command line ---------------------------------------------------------------


def test_report_json_plot_and_significance(generated_fits, tmp_path):
    from anisoterrain.cli.fit import format_report
    from anisoterrain.viz.plot import polar_fit

    model = AFBF(hurst={**COSINE, "center": 120.0}, topothesy=1.0)
    z = at.generate(model, 257, seed=5, method="exact")
    r = at.fit(z, "afbf", reference_length=float(z.attrs["reference_length_m"]), blocks=3)
    assert set(r.stderr) == {"hurst.mean", "hurst.amplitude", "hurst.center", "topothesy"}
    assert all(math.isfinite(v) and v > 0 for v in r.stderr.values())
    a = afbf_anisotropy(r)
    assert a["significant"] is True and _axis_difference(a["center_azimuth"], 120.0) < 10.0
    # azimuth 120 (counter-clockwise from east) is bearing 330, the axis 150 (clockwise from north)
    assert abs(a["center_bearing"] - (90.0 - a["center_azimuth"]) % 180.0) < 1e-9
    text = format_report(r, "dem.tif")
    assert "hurst.amplitude" in text and "beta(theta) =" in text and "amplitude significant" in text
    assert f"azimuth {a['center_azimuth']:.1f} = bearing {a['center_bearing']:.1f}" in text
    assert "H measured" in text
    json.dumps(r.to_dict(), allow_nan=False)
    polar_fit(r).savefig(tmp_path / "fit.png")
    assert (tmp_path / "fit.png").stat().st_size > 0


def test_cli_fit_afbf_and_analyze_hurst_function(tmp_path, capsys):
    from anisoterrain.cli import main
    from anisoterrain.io import write_dem

    model = AFBF(hurst=COSINE, topothesy=1.0)
    z = at.generate(model, 257, seed=2, method="exact")
    path = tmp_path / "dem.tif"
    write_dem(path, z)
    with pytest.raises(SystemExit) as done:
        main(["fit", str(path), "--model", "afbf", "--blocks", "0", "--directions", "18", "--reference-length", "512"])
    assert done.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith("AFBF fitted to dem.tif") and "hurst.center" in out and "not tested" in out

    with pytest.raises(SystemExit) as done:
        main(["analyze", str(path), "--no-scales"])
    plain = capsys.readouterr().out
    assert done.value.code == 0 and "Hurst function" not in plain
    with pytest.raises(SystemExit) as done:
        main(["analyze", str(path), "--no-scales", "--hurst-function", "--json", str(tmp_path / "a.json")])
    out = capsys.readouterr().out
    assert done.value.code == 0 and out.startswith(plain.rstrip("\n"))  # the default output, then the table
    record = json.loads((tmp_path / "a.json").read_text())["hurst_function"]
    assert record["azimuth_deg"][:3] == [0.0, 15.0, 30.0] and record["bearing_deg"][:3] == [90.0, 75.0, 60.0]
    beta = np.array(record["beta"])
    # a north-up GeoTIFF: the largest beta near azimuth 30, the smallest near 120 (not mirrored)
    assert beta[2] > beta[8]  # azimuth 30 (the truth's largest beta 0.7) against 120 (its smallest 0.3)
    rows = [line.split() for line in out.splitlines() if line.startswith("    30.0")]
    assert rows and rows[-1][:2] == ["30.0", "60.0"]


def test_default_fit_finds_the_reference_length_and_the_direction():
    """Without reference_length the AFBF fit takes the L of the smallest cost (a scan over 4^k
    times the lag window's middle, then Brent). On the generator's field (tau constant at
    1024 m) at 513^2 the middle of the lag window (12 m) would put the center 90 degrees off;
    the fitted L is within the scan's reach of 1024 m and the center within 10 degrees of 30
    (three standard deviations of the centers of three seeds fitted this way: 25.1, 30.7, 30.1)."""
    z = at.generate(AFBF(hurst=COSINE, topothesy=1.0), 513, seed=0, method="exact")
    r = at.fit(z, "afbf", blocks=0)
    assert r.reference_length_source == "fitted"
    assert 1024.0 / 16 < r.reference_length < 1024.0 * 16
    assert _axis_difference(r.model.hurst["center"] % 180.0, COSINE["center"]) < 10.0
    assert abs(r.model.hurst["mean"] - COSINE["mean"]) < 0.1 and r.model.hurst["amplitude"] > 0.1
    middle = at.fit(z, "afbf", blocks=0, reference_length=math.sqrt(r.lag_window[0] * r.lag_window[1]))
    assert middle.cost > r.cost  # the lag window's middle fits worse
