"""Band models (Bands, AFBF) and their generators: closed forms, windows, exactness, aliasing."""

import json
import math

import numpy as np
import pytest

import anisoterrain as at
from anisoterrain.models.bands import (
    AFBF,
    Bands,
    afbf_directions,
    cos_power_integral,
    lattice_azimuth,
    lattice_direction,
)


def _direction_variance(model, theta_deg, lag=1.0):
    t = np.deg2rad(theta_deg)
    return model.increment_variance(lag * np.cos(t), lag * np.sin(t))


@pytest.mark.parametrize("count, printed", [(2, 1.414), (4, 1.082), (8, 1.020), (16, 1.005)])
def test_equally_spaced_bands_ratio(count, printed):
    # Independent derivation: sum_k |cos(theta - k pi / K)| is smallest on a band, cot(pi / 2K),
    # and largest halfway between two, 1 / sin(pi / 2K); the ratio is 1 / cos(pi / 2K).
    model = Bands([0.5] * count, azimuth=[180.0 * k / count for k in range(count)])  # exactly equal spacing
    theta = np.linspace(0.0, 180.0, 14401)
    v = _direction_variance(model, theta)
    ratio = v.max() / v.min()
    assert ratio == pytest.approx(1.0 / math.cos(math.pi / (2 * count)), rel=1e-6)
    assert round(ratio, 3) == printed
    brute = sum(np.abs(np.cos(np.deg2rad(theta - 180.0 * k / count))) for k in range(count))
    np.testing.assert_allclose(v, brute, rtol=1e-12)


def test_two_bands_are_a_cfbs():
    cfbs = at.CFBS(0.3, 0.7, sigma_x=2.0, sigma_y=0.5, p=0.4, azimuth=30.0)
    bands = Bands([0.3, 0.7], sigma=[0.4 * 2.0, 0.6 * 0.5], azimuth=[30.0, 120.0])
    dx, dy = np.meshgrid(np.linspace(-1, 1, 9), np.linspace(-1, 1, 7))
    np.testing.assert_allclose(
        bands.increment_variance(dx, dy), cfbs.increment_variance(dx, dy), rtol=1e-12, atol=1e-15
    )


def test_models_round_trip_through_json():
    models = [
        Bands([0.2, 0.6, 0.4], sigma=[1, 2, 3], azimuth=[0, lattice_azimuth(2, 1), 90]),
        AFBF(hurst={"shape": "step", "inside": 0.2, "outside": 0.7, "center": 0, "width": 45}, topothesy=2.0, bands=16),
        AFBF(hurst={"shape": "cosine", "mean": 0.5, "amplitude": 0.2, "center": 30}, bands=8),
        AFBF(
            hurst={"shape": "table", "azimuth": [-30, 60], "value": [0.3, 0.6]},
            topothesy={"shape": "table", "azimuth": [0, 45, 90], "value": [1, 0, 2], "kind": "linear"},
        ),
    ]
    for model in models:
        again = at.model_from_dict(json.loads(json.dumps(model.params())))
        assert again == model
        assert type(again) is type(model)


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: Bands([0.5, 0.5], sigma=[1.0]), "sigma must have one value per band"),
        (lambda: Bands([0.5], azimuth=[0, 90]), "azimuth must have one value per band"),
        (lambda: Bands([1.0]), "hurst must be a finite number in"),
        (lambda: Bands([0.5], sigma=[0.0]), "sigma must be a finite number"),
        (lambda: Bands([0.5] * 2001), "number of bands must be an integer in"),
        (lambda: Bands(0.5), "hurst must be a list"),
        (lambda: AFBF(hurst=1.2), "hurst value must be"),
        (lambda: AFBF(hurst={"shape": "cosine", "mean": 0.5, "amplitude": 0.6}), "hurst mean - |amplitude|"),
        (lambda: AFBF(hurst={"shape": "spiral"}), "hurst shape must be one of"),
        (
            lambda: AFBF(hurst={"shape": "step", "inside": 0.2, "outside": 0.7, "width": 45, "eval": "1"}),
            "parameters must be among",
        ),
        (lambda: AFBF(topothesy=0.0), "topothesy must be > 0 somewhere"),
        (lambda: AFBF(bands=0), "bands must be an integer in"),
        (
            lambda: AFBF(hurst={"shape": "table", "azimuth": [0, 10], "value": [0.5]}),
            "hurst value must be a list as long",
        ),
    ],
)
def test_parameters_are_checked(make, match):
    with pytest.raises(ValueError, match=match.replace("|", r"\|").replace("(", r"\(")):
        make()


def test_lattice_directions():
    assert lattice_direction(0.0) == (1, 0) and lattice_direction(90.0) == (0, 1)
    assert lattice_direction(lattice_azimuth(-3, 7)) == (3, -7)
    with pytest.raises(ValueError, match="azimuth must be a lattice direction"):
        lattice_direction(10.0)
    for count in (1, 7, 64, 500):
        dirs = afbf_directions(count)
        assert len(set(dirs)) == count and all(math.gcd(p, q) == 1 for p, q in dirs)


def test_cos_power_integral_against_quadrature():
    from scipy.integrate import quad

    for alpha in (0.2, 1.0, 1.7):
        for x in (-4.0, -0.3, 0.0, 1.0, 2.5, 7.0):
            ref = quad(
                lambda s, alpha=alpha: abs(math.cos(s)) ** alpha,
                0.0,
                x,
                limit=200,
                points=[p * math.pi / 2 for p in range(-9, 10, 2) if min(0, x) < p * math.pi / 2 < max(0, x)],
            )[0]
            assert float(cos_power_integral(alpha, x)) == pytest.approx(ref, abs=1e-9)


def _afbf_quad(model, dx, dy):
    """The AFBF integral by adaptive quadrature of its definition (an independent reference)."""
    from scipy.integrate import quad

    def integrand(theta_rad):
        deg = math.degrees(theta_rad)
        beta = float(model.hurst_function(deg))
        tau = float(model.topothesy_function(deg))
        return tau * abs(dx * math.cos(theta_rad) + dy * math.sin(theta_rad)) ** (2 * beta)

    cuts = np.deg2rad(np.linspace(-90, 90, 73))
    return sum(quad(integrand, a, b, limit=200)[0] for a, b in zip(cuts[:-1], cuts[1:]))


@pytest.mark.parametrize(
    "model, rel",
    [
        (
            AFBF(
                hurst={"shape": "step", "inside": 0.2, "outside": 0.7, "center": 0, "width": 45},
                topothesy={"shape": "step", "inside": 1.0, "outside": 3.0, "center": 30, "width": 60},
            ),
            1e-6,
        ),
        (
            AFBF(
                hurst={"shape": "cosine", "mean": 0.5, "amplitude": 0.3, "center": 20},
                topothesy={"shape": "cosine", "mean": 1.0, "amplitude": 0.5, "center": -40},
            ),
            1e-5,
        ),
    ],
)
def test_afbf_variance_against_quadrature(model, rel):
    for dx, dy in [(0.1, 0.0), (0.0, 0.3), (0.05, -0.07), (1.0, 1.0)]:
        assert float(model.increment_variance(dx, dy)) == pytest.approx(_afbf_quad(model, dx, dy), rel=rel)


def test_isotropic_afbf_closed_form_and_band_limit():
    from scipy.special import beta as beta_fn

    h = 0.35
    model = AFBF(hurst=h, topothesy=1.0, bands=500)
    # int_{-pi/2}^{pi/2} |cos|^(2h) = B(1/2, h + 1/2)
    assert float(model.increment_variance(0.3, 0.4)) == pytest.approx(0.5 ** (2 * h) * beta_fn(0.5, h + 0.5), rel=1e-12)
    approx = model.band_approximation()
    theta = np.linspace(0, 180, 37)
    np.testing.assert_allclose(
        _direction_variance(approx, theta, 0.2), _direction_variance(model, theta, 0.2), rtol=0.01
    )


BANDS = Bands(
    [0.3, 0.7, 0.5, 0.45],
    sigma=[1.0, 0.5, 2.0, 1.0],
    azimuth=[0, lattice_azimuth(2, 1), lattice_azimuth(-1, 1), lattice_azimuth(1, 3)],
)


@pytest.mark.parametrize(
    "model", [BANDS, AFBF(hurst={"shape": "step", "inside": 0.3, "outside": 0.7, "center": 0, "width": 45}, bands=24)]
)
def test_mpd_windows_are_crops_and_threads_do_not_matter(model):
    kw = dict(seed=11, world_scale=64, dtype="float64")
    whole = np.asarray(at.generate(model, (70, 90), window=(-20, -30, 70, 90), **kw))
    part = np.asarray(at.generate(model, (70, 90), window=(5, -3, 21, 33), **kw))
    np.testing.assert_array_equal(part, whole[25:46, 27:60])
    one = np.asarray(at.generate(model, (70, 90), threads=1, **kw))
    two = np.asarray(at.generate(model, (70, 90), threads=2, **kw))
    np.testing.assert_array_equal(one, two)


def test_exact_window_is_crop():
    whole = np.asarray(at.generate(BANDS, (60, 80), seed=3, method="exact", dtype="float64"))
    part = np.asarray(at.generate(BANDS, (60, 80), seed=3, method="exact", window=(10, 20, 30, 25), dtype="float64"))
    np.testing.assert_array_equal(part, whole[10:40, 20:45])


def test_exact_field_variogram_matches_closed_form():
    # Mean squared increments over 12 exact fields of 192^2, against v(d) in pixels / L, at lags
    # that project onto every band (m = 1, 2, 1, 3) at a multiple of its node spacing, where
    # each band is an exact fBm; tolerance 4 standard errors of the mean over seeds plus 2 %.
    model = BANDS
    lags = [(3, 0), (0, 2), (3, 2), (-3, 2), (6, 0), (0, 6)]
    size = 192
    runs = []
    for seed in range(12):
        z = np.asarray(
            at.generate(
                model, size, seed=seed, method="exact", reference_length=float(size), pixel_size=1.0, dtype="float64"
            )
        )
        row = []
        for dx, dy in lags:
            a = z[max(0, -dy) : size - max(0, dy), max(0, -dx) : size - max(0, dx)]
            b = z[max(0, dy) : size + min(0, dy), max(0, dx) : size + min(0, dx)]
            row.append(np.mean((b - a) ** 2))
        runs.append(row)
    runs = np.array(runs)
    mean, se = runs.mean(0), runs.std(0, ddof=1) / math.sqrt(len(runs))
    for k, (dx, dy) in enumerate(lags):
        expect = float(model.increment_variance(dx / size, dy / size))
        assert abs(mean[k] - expect) < 4 * se[k] + 0.02 * expect, (dx, dy, mean[k], expect)


def test_sub_node_lags_are_smoothed_by_the_band_limit():
    # Along (1, 3) the nodes are 3 units of t apart; the lag (1, 0) is a third of a node, below
    # the grid's resolution along the band: the band-limited process is smooth there (its
    # increment variance grows like lag^2, not lag^(2H)), so the field's is well below v(d).
    model = Bands([0.45], azimuth=[lattice_azimuth(1, 3)])
    size = 128
    ratio = []
    for seed in range(4):
        z = np.asarray(
            at.generate(
                model, size, seed=seed, method="exact", reference_length=float(size), pixel_size=1.0, dtype="float64"
            )
        )
        ratio.append(np.mean((z[:, 1:] - z[:, :-1]) ** 2) / model.increment_variance(1 / size, 0))
    assert np.mean(ratio) < 0.6


def _offline_fraction(z, p, q, halo=3.0, inner=0.05):
    """Share of the periodogram power (|xi| > inner) farther than ``halo`` bins from the
    line of wave vectors along (p, q) or its periodic images."""
    n = z.shape[0]
    r, c = np.mgrid[0:n, 0:n]
    flat = z - np.polyval(np.polyfit(np.arange(z.size), z.ravel(), 0), 0)
    power = np.abs(np.fft.fft2(flat * np.outer(np.hanning(n), np.hanning(n)))) ** 2
    fy, fx = np.meshgrid(np.fft.fftfreq(n), np.fft.fftfreq(n), indexing="ij")
    u = np.array([p, q]) / math.hypot(p, q)
    dist = np.full(power.shape, np.inf)
    for sx in (-1, 0, 1):
        for sy in (-1, 0, 1):
            gx, gy = fx + sx, fy + sy
            along = gx * u[0] + gy * u[1]
            dist = np.minimum(
                dist,
                np.abs(gx * u[1] - gy * u[0])
                + np.where(np.abs(along) > 0.5 / max(abs(u[0]), abs(u[1])) + halo / n, np.inf, 0),
            )
    keep = np.hypot(fx, fy) > inner
    off = keep & (dist * n > halo)
    return power[off].sum() / power[keep].sum()


def test_a_single_band_does_not_alias():
    # Band (2, 1), H = 1/2. Sampled at every integer t (the naive way), Brownian motion has the
    # spectrum S(nu) = 1 / (4 sin^2 pi nu); the part above nu = 1/4 folds off the line, a share
    # cot(pi / 4) / cot(pi nu0) of the power above nu0 = inner / sqrt(5). Ours keeps it on the line.
    n, p, q = 256, 2, 1
    nu0 = 0.05 / math.sqrt(5)
    theory = 1.0 / (1.0 / math.tan(math.pi * nu0))
    model = Bands([0.5], azimuth=[lattice_azimuth(p, q)])
    ours, naive = [], []
    r, c = np.mgrid[0:n, 0:n]
    t = p * c + q * r
    for seed in range(4):
        ours.append(
            _offline_fraction(np.asarray(at.generate(model, n, seed=seed, method="exact", dtype="float64")), p, q)
        )
        walk = np.cumsum(np.random.default_rng(seed).standard_normal(t.max() + 1))
        naive.append(_offline_fraction(walk[t], p, q))
    assert 0.5 * theory < np.mean(naive) < 1.5 * theory
    assert np.mean(ours) < 0.1 * theory
