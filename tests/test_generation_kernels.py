"""The generation kernels against plain references: the CFBS composition (a per-pixel NumPy
evaluation of eq 10) at several azimuths on odd sizes, and the bands' per-group 1D MPD draw and
level tables against their one-band-at-a-time definitions."""

from __future__ import annotations

import math

import numpy as np
import pytest

import anisoterrain as at
from anisoterrain._shared import _core
from anisoterrain.generation.bands import _mpd_table
from anisoterrain.models.base import _power

AZIMUTHS = [0.0, 30.0, 45.0, 90.0, 135.0, -60.0]


def compose_reference(p, azimuth, delta, bx0, bx, by0, by, window):
    """p Bx(u) + (1 - p) By(w) pixel by pixel in float64: u = (x cos a + y sin a) / delta,
    w = (y cos a - x sin a) / delta, each process linear between its nodes."""
    row0, col0, rows, cols = window
    y, x = np.meshgrid(
        np.arange(row0, row0 + rows, dtype=float), np.arange(col0, col0 + cols, dtype=float), indexing="ij"
    )
    quarter = {0.0: (1.0, 0.0), 90.0: (0.0, 1.0), 180.0: (-1.0, 0.0), 270.0: (0.0, -1.0)}
    cos, sin = quarter.get(azimuth % 360.0, (math.cos(math.radians(azimuth)), math.sin(math.radians(azimuth))))
    u = (x * cos + y * sin) / delta
    w = (y * cos - x * sin) / delta

    def lerp(values, start, t):
        node = np.floor(t)
        i = (node - start).astype(np.int64)
        frac = t - node
        left = values[i]
        right = values[np.minimum(i + 1, values.size - 1)]
        return np.where(frac == 0.0, left, left + frac * (right - left))

    return p * lerp(bx, bx0, u) + (1.0 - p) * lerp(by, by0, w)


@pytest.mark.parametrize("azimuth", AZIMUTHS)
def test_cfbs_composition_matches_the_per_pixel_formula(azimuth):
    # odd sizes over several of the kernel's row blocks and column tiles, negative offsets
    window = (-37, 11, 131, 1031)
    delta = 1.0 if azimuth % 90.0 == 0.0 else 0.25
    (u0, nu), (w0, nw) = _core.cfbs_spans(0.3, azimuth, delta, window)
    bx = np.sin(np.arange(nu) * 0.7) * 3.1
    by = np.cos(np.arange(nw) * 1.3) * 0.9
    expect = compose_reference(0.3, azimuth, delta, u0, bx, w0, by, window)
    got64 = _core.cfbs_compose(0.3, azimuth, delta, u0, bx, w0, by, window, "float64")
    got32 = _core.cfbs_compose(0.3, azimuth, delta, u0, bx, w0, by, window, "float32")
    assert got64.shape == got32.shape == (131, 1031)
    # NumPy's cos and sin may differ from the core's by an ulp: |u| < 2^13 nodes moves by
    # under 2^13 * 2^-52 * 4 of a node, so a height moves by far less than 1e-9.
    np.testing.assert_allclose(got64, expect, rtol=0, atol=1e-9)
    # float32 is the float64 height rounded once: within half a float32 spacing of it
    half_ulp = np.spacing(np.abs(expect).astype(np.float32)).astype(float) / 2
    assert np.all(np.abs(got32.astype(float) - expect) <= half_ulp + 1e-9)


def test_cfbs_float32_is_the_float64_terrain_rounded():
    model = at.CFBS(0.4, 0.8, azimuth=30)
    how = dict(seed=11, window=(-5, 9, 67, 203), world_scale=1024)
    h64 = at.generate(model, (67, 203), dtype="float64", **how).values
    h32 = at.generate(model, (67, 203), dtype="float32", **how).values
    assert np.array_equal(h64.astype(np.float32).view(np.uint32), h32.view(np.uint32))


def test_level_tables_are_the_levels_one_at_a_time():
    """The array form of the 1D MPD table gives the bits of the level-by-level definition."""
    for hurst, sigma, world_scale, length in [
        (0.2, 1.0, 1 << 20, 1000.0 / 1.3),
        (0.7, 2.5, 64, 7.0),
        (0.5, 0.1, 2, 1.0),
    ]:
        coarse, table = _mpd_table(hurst, sigma, world_scale, length)
        levels = world_scale.bit_length() - 1
        assert table.shape == (levels,)
        for k in range(levels):
            h = (world_scale >> k) / length
            var = sigma**2 * (_power(h / 2.0, 2 * hurst) - _power(h, 2 * hurst) / 4.0)
            assert table[k] == math.sqrt(max(var, 0.0))
        assert coarse == math.sqrt(0.5 * sigma**2 * _power(world_scale / length, 2 * hurst))


def test_group_draw_is_each_band_alone():
    """One band drawn in a group equals the same band drawn by itself (its draws depend on the
    seed, its index and its nodes), and the group's order does not matter."""
    world_scale = 64
    tables = [_mpd_table(h, 1.0, world_scale, 40.0) for h in (0.2, 0.7, 0.5)]
    coarse = [c for c, _ in tables]
    level_sd = np.array([t for _, t in tables])
    spans = [(-20, 50), (3, 7), (100, 129)]
    group = _core.bands_mpd1d(5, [4, 9, 2], world_scale, coarse, level_sd, spans)
    for i, (band, span) in enumerate(zip([4, 9, 2], spans)):
        alone = _core.bands_mpd1d(5, [band], world_scale, coarse[i : i + 1], level_sd[i : i + 1], [span])
        assert np.array_equal(group[i], alone[0]) and group[i].shape == (span[1],)
    reversed_group = _core.bands_mpd1d(5, [2, 9, 4], world_scale, coarse[::-1], level_sd[::-1], spans[::-1])
    assert all(np.array_equal(a, b) for a, b in zip(group, reversed_group[::-1]))
    assert not np.array_equal(
        group[0][:7], _core.bands_mpd1d(6, [4], world_scale, coarse[:1], level_sd[:1], [(-20, 7)])[0]
    )


def test_group_draw_names_mismatched_lengths():
    with pytest.raises(at.AnisoterrainError, match="coarse_sd, level_sd and spans must have one entry per band"):
        _core.bands_mpd1d(1, [0, 1], 4, [1.0], np.ones((2, 2)), [(0, 3), (0, 3)])
