"""Normal stream version 2 (Philox4x32-10 in SIMD lanes): bits against an independent Philox, the
documented layout against a pure-Python reference, the normals against exact distribution facts,
and the version recorded, selectable and reproduced."""

from __future__ import annotations

import math

import numpy as np
import pytest
import reference_mpd as ref

import anisoterrain as at
from anisoterrain._shared import _core
from anisoterrain.generation.mpd import displacement_table

# --- bits and layout against independent implementations ------------------------------------


def test_philox4x32_matches_randomgen_bit_for_bit():
    m = 2**32 - 1
    for seed, counter in [(0, [0, 0, 0, 0]), (2**64 - 1, [m, m, m, m]), (123, [7, 8, 9, 2**31]), (5, [m, 0, 1, 3])]:
        assert list(_core.philox4x32_block(seed, counter)) == ref.philox4x32_block(seed, counter)


def test_stream2_normals_match_the_documented_layout():
    # Negative and positive coordinates, odd and even rows and columns (several levels), three
    # normals per node (the first from the shared block's word, the rest from the private stream).
    zig = ref.Ziggurat()
    got = _core.normals(99, 5, (-3, -4, 4, 6), 3, 2)
    for r in range(4):
        for c in range(6):
            expect = zig.node2(99, 5, -4 + c, -3 + r, 3)
            np.testing.assert_allclose(got[r, c], expect, rtol=1e-14, atol=1e-15)


def test_stream2_first_normals_are_the_generators_draws():
    # The triangle MPD of one world square, node by node in pure Python from randomgen's bits.
    model = at.FBS(0.35, sigma=2.0)
    coarse, table = displacement_table(model, "triangle", 16, 16.0)
    expect = ref.triangle_mpd(42, 16, coarse, table, stream=2)
    got = at.generate(model, 17, seed=42, dtype="float64", pixel_size=1.0, stream=2)
    np.testing.assert_allclose(got.values, expect, rtol=0, atol=1e-12)


def test_the_rare_slow_paths_match_the_reference():
    # About 1 % of first words fail the ziggurat's fast test and continue on the private stream; a
    # row of 4096 nodes has ~45 of them, each compared with the reference's wedge, tail and retry.
    zig = ref.Ziggurat()
    got = _core.normals(7, 1, (1, 0, 1, 4096), 1, 2)[0, :, 0]
    slow = []
    for col in range(4096):
        word = ref.first_word2(7, 1, col, 1)
        x = (((word >> 8) + 0.5) * 2.0**-23 - 1.0) * zig.x[word & 0xFF]
        if abs(x) >= zig.x[(word & 0xFF) + 1]:
            slow.append(col)
    assert 15 < len(slow) < 100
    for col in slow:
        assert got[col] == pytest.approx(zig.node2(7, 1, col, 1, 1)[0], rel=1e-14, abs=1e-15)


# --- the normals against exact facts of N(0, 1) ---------------------------------------------


def _draws(seed=2026, shape=(1024, 1024)):
    """First normals of every node of a window under stream 2: all levels of the layout."""
    return _core.normals(seed, 1, (-512, -300, *shape), 1, 2)[..., 0]


def test_stream2_moments_are_those_of_a_standard_normal():
    x = _draws().ravel()
    n = x.size
    # Sample moments about 0 have standard errors sqrt(Var[x^k] / n): Var[x] = 1, Var[x^2] = 2,
    # Var[x^3] = 15, Var[x^4] = 96; 5 standard errors each.
    assert abs(x.mean()) < 5 / math.sqrt(n)
    assert abs(np.mean(x**2) - 1) < 5 * math.sqrt(2 / n)
    assert abs(np.mean(x**3)) < 5 * math.sqrt(15 / n)
    assert abs(np.mean(x**4) - 3) < 5 * math.sqrt(96 / n)
    # The tail beyond the ziggurat's base layer (R = 3.654): P(|x| > R) = 2 Phi(-R), binomial SE.
    p = math.erfc(3.654152885361009 / math.sqrt(2))
    assert abs(np.mean(np.abs(x) > 3.654152885361009) - p) < 5 * math.sqrt(p * (1 - p) / n)


@pytest.mark.slow
def test_stream2_passes_kolmogorov_smirnov_against_the_normal():
    from scipy import stats

    x = _draws(seed=11).ravel()
    d = stats.kstest(x, stats.norm.cdf).statistic
    # The KS statistic of n exact N(0, 1) draws exceeds kstwo.ppf(1 - 1e-6, n) with probability
    # 1e-6 (the 24-bit uniform's discreteness is ~1e-7, far below 1 / sqrt(n) = 1e-3).
    assert d < stats.kstwo.ppf(1 - 1e-6, x.size)
    # The same on a small sample keeps the test able to see a wrong shape at the usual scale.
    assert stats.kstest(x[:5000], stats.norm.cdf).pvalue > 1e-6


@pytest.mark.parametrize("offset", [(0, 1), (1, 0), (1, 1), (0, 2), (0, 8), (2, 0)])
def test_neighbouring_counters_are_independent(offset):
    # Nodes one and two columns apart share or neighbour a block (lanes, parities, groups), nodes a
    # row apart differ in the row word: the correlation of their normals, and of their squares
    # (dependence beyond linear), is 0 within 5 / sqrt(n) (the SE of a correlation under
    # independence is 1 / sqrt(n)).
    x = _draws(seed=3)
    dr, dc = offset
    a, b = x[: x.shape[0] - dr, : x.shape[1] - dc].ravel(), x[dr:, dc:].ravel()
    bound = 5 / math.sqrt(a.size)
    assert abs(np.corrcoef(a, b)[0, 1]) < bound
    assert abs(np.corrcoef(a**2, b**2)[0, 1]) < bound


def test_streams_1_and_2_draw_independently_and_seeds_differ():
    one = _core.normals(4, 1, (0, 0, 512, 512), 1, 1).ravel()
    two = _core.normals(4, 1, (0, 0, 512, 512), 1, 2).ravel()
    other = _core.normals(5, 1, (0, 0, 512, 512), 1, 2).ravel()
    bound = 5 / math.sqrt(one.size)
    assert abs(np.corrcoef(one, two)[0, 1]) < bound
    assert abs(np.corrcoef(two, other)[0, 1]) < bound


# --- versioned, recorded, reproducible --------------------------------------------------------


def test_stream2_is_bit_identical_across_threads_and_windows():
    model = at.FBS(0.7)
    spec = dict(seed=9, stream=2, world_scale=256, dtype="float64")
    one = at.generate(model, (150, 181), threads=1, **spec)
    two = at.generate(model, (150, 181), threads=2, **spec)
    np.testing.assert_array_equal(one.values, two.values)
    part = at.generate(model, (150, 181), window=(37, 53, 41, 67), **spec)
    np.testing.assert_array_equal(part.values, one.values[37:78, 53:120])


@pytest.mark.parametrize(
    "model, method",
    [
        (at.FBS(0.6), "mpd"),
        (at.CFBS(0.3, 0.7, rho=0.5, azimuth=30), "mpd"),
        (at.FBS(0.6), "stein"),
        (at.FBS(0.6), "spectral"),
        (at.CFBS(0.3, 0.7), "exact"),
        (at.AFBF(0.5, bands=8, quadrature=256), "mpd"),
    ],
)
def test_the_stream_is_recorded_and_regenerated(model, method):
    dem = at.generate(model, (40, 33), seed=8, method=method, stream=2)
    assert dem.attrs["stream"] == 2
    np.testing.assert_array_equal(at.regenerate(dem.attrs).values, dem.values)
    old = at.generate(model, (40, 33), seed=8, method=method)
    assert old.attrs["stream"] == 1
    assert not np.array_equal(old.values, dem.values)


def test_attributes_without_a_stream_reproduce_stream_1():
    # Files written before streams had numbers drew from stream 1.
    dem = at.generate(at.FBS(0.7), 33, seed=4)
    attrs = {k: v for k, v in dem.attrs.items() if k != "stream"}
    np.testing.assert_array_equal(at.regenerate(attrs).values, dem.values)


def test_a_bad_stream_is_refused_naming_it():
    with pytest.raises(at.AnisoterrainError, match="stream must be one of"):
        at.generate(at.FBS(0.7), 17, seed=1, stream=3)
    with pytest.raises(at.AnisoterrainError, match="stream must be 1 or 2, got 0"):
        _core.normals(1, 1, (0, 0, 1, 1), 1, 0)
    with pytest.raises(at.AnisoterrainError, match="process must be below 256 for stream 2"):
        _core.normals(1, 300, (0, 0, 1, 1), 1, 2)


def test_the_command_line_takes_and_records_the_stream(run, tmp_path):
    from anisoterrain.io import read_dem

    out = tmp_path / "s2.nc"
    args = ["generate", "fbs", "--hurst", "0.7", "--size", "33", "--seed", "3", "-o", out, "--quiet"]
    result = run([*args, "--stream", "2"])
    assert result.exit_code == 0, result.output
    dem = read_dem(out)
    assert int(dem.attrs["stream"]) == 2
    np.testing.assert_array_equal(dem.values, at.generate(at.FBS(0.7), 33, seed=3, stream=2).values)
    bad = run([*args, "--force", "--stream", "3"])
    assert bad.exit_code == 2 and "--stream" in bad.stderr
