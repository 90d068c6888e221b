"""Generation: the documented algorithm, determinism, windows, worlds, errors."""

from __future__ import annotations

import hashlib
import json

import numpy as np
import pytest
import reference_mpd as ref

import anisoterrain as at
from anisoterrain._shared import _core
from anisoterrain.generation.mpd import displacement_table, stencil_variance

NETS = ["triangle", "quad", "diamond-square"]


# --- the random numbers ---------------------------------------------------------------


def test_philox_matches_numpy_bit_for_bit():
    for seed, counter in [(0, [0, 0, 0, 0]), (2**64 - 1, [5, 2**64 - 3, 1, 0]), (123, [7, 8, 9, 2**63])]:
        assert list(_core.philox_block(seed, counter)) == ref.philox_block(seed, counter)


def test_normals_match_independent_ziggurat():
    zig = ref.Ziggurat()
    got = _core.normals(99, 5, (-3, 4, 3, 5), 6)
    for r in range(3):
        for c in range(5):
            words = ref.node_words(99, 5, 4 + c, -3 + r)
            expect = [zig.sample(words) for _ in range(6)]
            np.testing.assert_allclose(got[r, c], expect, rtol=1e-14, atol=1e-15)


def test_core_equals_reference_triangle_mpd():
    model = at.FBS(0.35, sigma=2.0)
    coarse, table = displacement_table(model, "triangle", 16, 16.0)
    expect = ref.triangle_mpd(42, 16, coarse, table)
    got = at.generate(model, 17, seed=42, dtype="float64", pixel_size=1.0)
    np.testing.assert_allclose(got.values, expect, rtol=0, atol=1e-12)


def _digest(values):
    return hashlib.sha256(np.ascontiguousarray(values, dtype="<f8").tobytes()).hexdigest()[:16]


def golden_terrains():
    """The golden terrains of both normal streams: stream 1's under their names of every earlier
    release, stream 2's prefixed ``stream2-``."""
    out = {}
    for stream, prefix in ((1, ""), (2, "stream2-")):
        how = dict(seed=2009, dtype="float64", stream=stream)
        for net in NETS:
            out[f"{prefix}fbs-{net}"] = at.generate(at.FBS(0.7), (33, 20), net=net, **how)
        out[f"{prefix}cfbs-mpd"] = at.generate(at.CFBS(0.3, 0.6, rho=0.8), (33, 20), **how)
        out[f"{prefix}cfbs-mpd-rotated"] = at.generate(at.CFBS(0.4, 0.8, azimuth=30), (33, 20), **how)
    return out


# Regression guard for the documented algorithm (whose correctness the reference tests
# above establish): if a digest changes, every terrain users made with a seed changes.
# Regenerate the file only for a deliberate, documented change of the algorithm.
GOLDEN_DIGESTS_FILE = "golden_digests.json"


def test_golden_checksums(request):
    path = request.path.parent / GOLDEN_DIGESTS_FILE
    expected = json.loads(path.read_text())
    got = {name: _digest(dem.values) for name, dem in golden_terrains().items()}
    assert got == expected


# --- the displacements -----------------------------------------------------------------


def test_edge_displacement_is_eq5():
    # v(h/2) - v(h)/4 for an axis edge equals eq 5: (1/2^n)^H sigma sqrt(1 - 2^(2H-2)).
    for hurst in (0.2, 0.35, 0.7, 0.9):
        model = at.FBS(hurst, sigma=1.5)
        _, table = displacement_table(model, "quad", 64, 64.0)
        for n in range(1, 7):
            eq5 = (0.5**n) ** hurst * 1.5 * np.sqrt(1 - 2 ** (2 * hurst - 2))
            assert table[n - 1, 0] == pytest.approx(eq5, rel=1e-12)
            assert table[n - 1, 1] == pytest.approx(eq5, rel=1e-12)


def test_diamond_displacement_matches_notes_formula():
    model = at.FBS(0.6)
    s = 0.25
    d1, d2 = (s / 2, s / 2), (s / 2, -s / 2)
    v = model.increment_variance
    notes = (v(*d1) + v(*d2)) / 2 - (2 * v(s, 0) + 2 * v(0, s) + v(2 * d1[0], 2 * d1[1]) + v(2 * d2[0], 2 * d2[1])) / 16
    corners = [(-s / 2, -s / 2), (s / 2, -s / 2), (-s / 2, s / 2), (s / 2, s / 2)]
    assert stencil_variance(v, corners) == pytest.approx(notes, rel=1e-12)


# --- statistics against theory --------------------------------------------------------


def _dyadic_increments(row, world):
    """Mean squared increment at each dyadic lag between nodes of that level."""
    out = {}
    lag = 1
    while lag <= world:
        nodes = row[::lag]
        out[lag] = np.mean(np.diff(nodes) ** 2)
        lag *= 2
    return out


@pytest.mark.parametrize("net", ["triangle", "quad"])
@pytest.mark.parametrize("hurst", [0.35, 0.7])
def test_world_edge_is_exact_fbm_at_dyadic_lags(net, hurst):
    """On the edge of the world square only the two ends of each edge are averaged, so it is
    a 1D MPD: increments between the nodes of level k have variance exactly v(lag) (each new
    node's deviation is v(h/2) - v(h)/4). Over 200 seeds the mean matches within 4 standard
    errors estimated across seeds."""
    world, sigma = 64, 1.3
    model = at.FBS(hurst, sigma=sigma)
    per_seed = []
    for seed in range(200):
        row = at.generate(model, world + 1, seed=seed, net=net, window=(0, 0, 1, world + 1), dtype="float64").values[0]
        per_seed.append(_dyadic_increments(row, world))
    for lag in (1, 2, 8, 32):
        samples = np.array([s[lag] for s in per_seed])
        expect = sigma**2 * (lag / world) ** (2 * hurst)
        se = samples.std(ddof=1) / np.sqrt(len(samples))
        assert abs(samples.mean() - expect) < 4 * se, (lag, samples.mean(), expect)


def test_cfbs_mpd_along_axes_follows_its_processes():
    """p = 1 leaves f = Bx(x): increments along x between level nodes have variance
    sigma_x^2 (lag/L)^(2Hx) and nothing varies along y; likewise p = 0 with By."""
    world = 64
    for p, h, along_rows in ((1.0, 0.3, False), (0.0, 0.8, True)):
        model = at.CFBS(0.3, 0.8, sigma_x=1.0, sigma_y=2.0, p=p)
        sigma = 1.0 if p == 1.0 else 2.0
        per_seed = []
        for seed in range(150):
            dem = at.generate(model, world + 1, seed=seed, dtype="float64").values
            line = dem[:, 5] if along_rows else dem[5, :]
            other = dem[5, :] if along_rows else dem[:, 5]
            assert np.all(other == other[0])
            per_seed.append(_dyadic_increments(line, world))
        for lag in (1, 4, 16):
            samples = np.array([s[lag] for s in per_seed])
            expect = sigma**2 * (lag / world) ** (2 * h)
            se = samples.std(ddof=1) / np.sqrt(len(samples))
            assert abs(samples.mean() - expect) < 4 * se


def test_cfbs_rho_correlates_the_processes_draws():
    """With rho, the unit increments of Bx and By at the same node index correlate at rho
    (before the p weights); read them off the first row and first column at azimuth 0."""
    rho = 0.8
    model = at.CFBS(0.5, 0.5, p=0.5, rho=rho)
    dx, dy = [], []
    for seed in range(30):
        dem = at.generate(model, 257, seed=seed, dtype="float64").values
        dx.append(np.diff(dem[0, :]))
        dy.append(np.diff(dem[:, 0]))
    r = np.corrcoef(np.concatenate(dx), np.concatenate(dy))[0, 1]
    # 7680 pairs: the standard error of r is about (1 - rho^2)/sqrt(n) = 0.004.
    assert abs(r - rho) < 0.03


# --- determinism, windows, worlds -----------------------------------------------------


@pytest.mark.parametrize("net", NETS)
def test_same_seed_same_bits_other_seed_differs(net):
    a = at.generate(at.FBS(0.5), (40, 70), seed=3, net=net)
    b = at.generate(at.FBS(0.5), (40, 70), seed=3, net=net)
    c = at.generate(at.FBS(0.5), (40, 70), seed=4, net=net)
    assert a.values.tobytes() == b.values.tobytes()
    assert not np.array_equal(a.values, c.values)


@pytest.mark.parametrize(
    "model, net",
    [(at.FBS(0.35), n) for n in NETS]
    + [(at.CFBS(0.3, 0.6, rho=0.8), "triangle"), (at.CFBS(0.4, 0.8, azimuth=37.5), "triangle")],
)
def test_thread_count_never_changes_bits(model, net):
    runs = [at.generate(model, (300, 211), seed=11, net=net, threads=t).values for t in (1, 2, 3, None)]
    for other in runs[1:]:
        assert other.tobytes() == runs[0].tobytes()


@pytest.mark.parametrize(
    "model, net",
    [(at.FBS(0.7), n) for n in NETS] + [(at.CFBS(0.3, 0.6), "triangle"), (at.CFBS(0.4, 0.8, azimuth=-20), "triangle")],
)
def test_window_equals_crop(model, net):
    whole = at.generate(model, (129, 150), seed=8, net=net).values
    for window in [(0, 0, 1, 1), (17, 33, 40, 51), (128, 0, 1, 150), (5, 149, 100, 1)]:
        r, c, h, w = window
        part = at.generate(model, (129, 150), seed=8, net=net, window=window).values
        assert part.tobytes() == whole[r : r + h, c : c + w].tobytes(), window


def test_explicit_world_is_one_landscape_per_seed():
    model = at.FBS(0.6)
    small = at.generate(model, (50, 60), seed=1, world_scale=256)
    big = at.generate(model, (300, 500), seed=1, world_scale=256)
    assert small.values.tobytes() == big.values[:50, :60].tobytes()
    # Negative offsets: a window west and north of the origin, and one across it.
    across = at.generate(model, (50, 60), seed=1, world_scale=256, window=(-20, -30, 70, 90))
    assert across.values[20:, 30:].tobytes() == small.values.tobytes()
    assert across.x.values[0] == -60.0 and across.y.values[0] == -40.0
    far = at.generate(model, 10, seed=1, world_scale=256, window=(10**9, -(10**9), 3, 4))
    assert np.all(np.isfinite(far.values))


def test_default_world_reproduces_one_square():
    # The default world scale is the smallest power of two covering the shape.
    dem = at.generate(at.FBS(0.5), (1025, 300), seed=0)
    assert dem.attrs["world_scale"] == 1024
    assert at.generate(at.FBS(0.5), (5, 1000), seed=0).attrs["world_scale"] == 1024


def test_long_thin_terrain_does_not_allocate_a_square():
    # 3 x 200001 points with a default world of 262144: only the rows it needs are computed.
    import resource

    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    dem = at.generate(at.FBS(0.5), (3, 200_001), seed=0)
    grown_kib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before
    assert dem.shape == (3, 200_001)
    assert grown_kib < 200 * 1024  # a 262145^2 float32 square would be 256 GiB


def test_float64_and_float32_agree():
    a = at.generate(at.FBS(0.35), 65, seed=2, dtype="float32")
    b = at.generate(at.FBS(0.35), 65, seed=2, dtype="float64")
    assert a.dtype == np.float32 and b.dtype == np.float64
    np.testing.assert_allclose(a.values, b.values, atol=1e-5 * float(np.abs(b).max()))


def test_units_relief_and_coordinates():
    dem = at.generate(at.CFBS(0.3, 0.6), (20, 30), seed=1, pixel_size=2.5, relief=300.0)
    assert float(dem.max() - dem.min()) == pytest.approx(300.0, rel=1e-5)
    assert float(dem.min()) == pytest.approx(0.0, abs=1e-3)
    np.testing.assert_allclose(np.diff(dem.x), 2.5)
    np.testing.assert_allclose(np.diff(dem.y), 2.5)
    assert dem.dims == ("y", "x")


def test_reference_length_scales_heights():
    # sigma is the increment deviation at lag L: halving L multiplies heights by 2^H exactly
    # (every displacement scales alike), for the same seed.
    a = at.generate(at.FBS(0.5), 33, seed=1, dtype="float64", pixel_size=1.0, reference_length=32.0)
    b = at.generate(at.FBS(0.5), 33, seed=1, dtype="float64", pixel_size=1.0, reference_length=16.0)
    np.testing.assert_allclose(b.values, a.values * 2**0.5, rtol=1e-12, atol=1e-14)


def test_regenerated_window_of_a_relief_terrain_matches():
    dem = at.generate(at.CFBS(0.3, 0.6, azimuth=10), (60, 70), seed=2, relief=500.0)
    part = at.regenerate(dem.attrs, window=(10, 20, 15, 25))
    assert part.values.tobytes() == dem.values[10:25, 20:45].tobytes()


@pytest.mark.parametrize(
    "method, model", [("stein", at.FBS(0.7)), ("spectral", at.FBS(0.3)), ("exact", at.CFBS(0.3, 0.6))]
)
def test_regenerate_reference_methods(method, model):
    dem = at.generate(model, (40, 33), seed=6, method=method)
    assert at.regenerate(dem.attrs).values.tobytes() == dem.values.tobytes()


def test_attrs_regenerate_exactly():
    dem = at.generate(at.FBS(0.35), (40, 50), seed=77, net="diamond-square", relief=100.0, window=(3, 4, 20, 30))
    again = at.regenerate(dem.attrs)
    assert again.values.tobytes() == dem.values.tobytes()
    assert json.loads(dem.attrs["model_params"]) == {"model": "FBS", "hurst": 0.35, "sigma": 1.0}
    assert dem.attrs["anisoterrain_version"] == at.__version__


# --- errors -----------------------------------------------------------------------------


@pytest.mark.parametrize(
    "make, words",
    [
        (lambda: at.FBS(1.2), ["hurst", "(0, 1)", "1.2"]),
        (lambda: at.FBS(0.0), ["hurst", "(0, 1)"]),
        (lambda: at.FBS(0.5, sigma=-1), ["sigma", "-1"]),
        (lambda: at.FBS(float("nan")), ["hurst", "nan"]),
        (lambda: at.CFBS(0.3, 1.0), ["hy", "(0, 1)"]),
        (lambda: at.CFBS(0.3, 0.6, p=1.5), ["p", "[0, 1]", "1.5"]),
        (lambda: at.CFBS(0.3, 0.6, rho=-2), ["rho", "[-1, 1]", "-2"]),
        (lambda: at.CFBS(0.3, 0.6, sigma_y=0), ["sigma_y", "0"]),
        (lambda: at.CFBS(0.3, 0.6, azimuth=float("inf")), ["azimuth", "inf"]),
        (lambda: at.CFBS("a", 0.6), ["hx", "'a'"]),
    ],
)
def test_model_errors_name_parameter_range_and_value(make, words):
    with pytest.raises(ValueError) as err:
        make()
    for word in words:
        assert word in str(err.value)


@pytest.mark.parametrize(
    "kwargs, word",
    [
        (dict(seed=-1), "seed"),
        (dict(seed=2**64), "seed"),
        (dict(seed=1.5), "seed"),
        (dict(method="magic"), "method"),
        (dict(net="hex"), "net"),
        (dict(dtype="int16"), "dtype"),
        (dict(pixel_size=0), "pixel_size"),
        (dict(relief=-5), "relief"),
        (dict(window=(0, 0, 100, 5)), "window"),
        (dict(window=(0, 0, 0, 5)), "window"),
        (dict(world_scale=48), "world_scale"),
        (dict(reference_length=-1), "reference_length"),
        (dict(threads=0), "threads"),
    ],
)
def test_generate_errors(kwargs, word):
    args = dict(seed=0)
    args.update(kwargs)
    with pytest.raises(ValueError, match=word):
        at.generate(at.FBS(0.5), 16, **args)


def test_shape_errors():
    with pytest.raises(ValueError, match="shape"):
        at.generate(at.FBS(0.5), (0, 5), seed=0)
    with pytest.raises(ValueError, match="shape"):
        at.generate(at.FBS(0.5), "big", seed=0)
    with pytest.raises(ValueError, match="model"):
        at.generate("FBS", 5, seed=0)
