"""The SAR kernels of the Rust core against independent NumPy references.

The facet accumulation is checked against a vectorized NumPy splat written from the
definition (every facet's footprint [min, max] over its four corners, tent weights integrated
over it, in both coordinates), and is the same for any number of threads; the speckle factors
are the mean of the squares of each node's first 2L normals of the generator's streams.
"""

from __future__ import annotations

import numpy as np
import pytest

from anisoterrain.sar.image import footprint_weights


def _cell_span(lo, hi, n):
    first = np.floor(lo).astype(np.int64)
    count = np.ceil(hi).astype(np.int64) - first + 1
    return first, count, max(int(first.min()), 0), min(int((first + count).max()) - 1, n - 1)


def _corner_extent(array, offset, spacing):
    a, b, c, d = array[:-1, :-1], array[1:, :-1], array[:-1, 1:], array[1:, 1:]
    low = np.minimum(np.minimum(a, b), np.minimum(c, d))
    high = np.maximum(np.maximum(a, b), np.maximum(c, d))
    return (low - offset) / spacing, (high - offset) / spacing


def reference_accumulate(corner_az, corner_range, valid, values, grid):
    """Every (azimuth offset, range offset) pass of all facets at once with np.bincount."""
    a0_, r0_, sa, sr, n_a, n_r = grid
    s_lo, s_hi = _corner_extent(corner_az, a0_, sa)
    r_lo, r_hi = _corner_extent(corner_range, r0_, sr)
    use = valid & np.isfinite(r_lo) & np.isfinite(r_hi)
    s_lo, s_hi, r_lo, r_hi = s_lo[use], s_hi[use], r_lo[use], r_hi[use]
    values = [v[use] for v in values]
    totals = np.zeros((n_a, len(values), n_r))
    a_first, a_count, _, _ = _cell_span(s_lo, s_hi, n_a)
    r_first, r_count, _, _ = _cell_span(r_lo, r_hi, n_r)
    for ja in range(int(a_count.max())):
        for jr in range(int(r_count.max())):
            k_a, k_r = a_first + ja, r_first + jr
            inside = (ja < a_count) & (jr < r_count) & (k_a >= 0) & (k_a < n_a) & (k_r >= 0) & (k_r < n_r)
            w = footprint_weights(s_lo, s_hi, k_a) * footprint_weights(r_lo, r_hi, k_r)
            keep = inside & (w > 0)
            for v, value in enumerate(values):
                cells = np.bincount(k_a[keep] * n_r + k_r[keep], weights=w[keep] * value[keep], minlength=n_a * n_r)
                totals[:, v, :] += cells.reshape(n_a, n_r)
    return totals


def _facets(seed, rows=37, cols=29):
    rng = np.random.default_rng(seed)
    i, j = np.mgrid[0 : rows + 1, 0 : cols + 1].astype(float)
    # an oblique, foreshortened and partly folded mapping of the corners to (azimuth, range)
    corner_az = 0.8 * j + 0.3 * i + 0.2 * rng.standard_normal(i.shape)
    corner_range = 0.9 * i - 0.25 * j + 1.5 * np.sin(0.4 * j) + 0.3 * rng.standard_normal(i.shape) + 8.0
    corner_range[3, 4] = np.nan  # a missing corner drops its four facets
    valid = rng.random((rows, cols)) > 0.1
    values = [rng.random((rows, cols)), np.ones((rows, cols))]
    grid = (-1.0, 0.5, 0.7, 0.6, 50, 60)
    return corner_az, corner_range, valid, values, grid


@pytest.mark.parametrize("seed", [0, 1])
def test_accumulation_matches_the_numpy_reference(seed):
    from anisoterrain._shared._core import sar_accumulate

    corner_az, corner_range, valid, values, grid = _facets(seed)
    got = sar_accumulate(corner_az, corner_range, valid, values, grid)
    want = reference_accumulate(corner_az, corner_range, valid, values, grid)
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)
    assert got[:, 1].sum() > 0.5 * valid.sum()  # most facets land inside the cells


def test_line_accumulation_matches_the_numpy_reference():
    """Facets whose azimuth footprint depends on their row alone (an axis-aligned look)."""
    from anisoterrain._shared._core import sar_accumulate

    corner_az, corner_range, valid, values, grid = _facets(3)
    corner_az = np.broadcast_to(0.55 * np.arange(corner_az.shape[0])[:, None] + 0.2, corner_az.shape).copy()
    got = sar_accumulate(corner_az, corner_range, valid, values, grid, True)
    want = reference_accumulate(corner_az, corner_range, valid, values, grid)
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(got, sar_accumulate(corner_az, corner_range, valid, values, grid, True, threads=1))


def test_accumulation_is_the_same_for_any_thread_count():
    from anisoterrain._shared._core import sar_accumulate

    corner_az, corner_range, valid, values, grid = _facets(2, rows=120, cols=90)
    one = sar_accumulate(corner_az, corner_range, valid, values, grid, threads=1)
    for threads in (2, 3):
        np.testing.assert_array_equal(
            one, sar_accumulate(corner_az, corner_range, valid, values, grid, threads=threads)
        )


def test_speckle_factors_are_the_mean_square_of_the_node_normals():
    from anisoterrain._shared._core import normals
    from anisoterrain.sar.speckle import PROCESS_SPECKLE, speckle_factors

    looks, origin = 3, (5, -7)
    g = normals(11, PROCESS_SPECKLE, (origin[0], origin[1], 6, 9), 2 * looks)
    np.testing.assert_allclose(
        speckle_factors((6, 9), looks, 11, origin), (g * g).sum(axis=-1) / (2 * looks), rtol=1e-14
    )


_DIGEST = """
import hashlib, numpy as np, anisoterrain as at
from anisoterrain.sar import simulate
dem = at.generate(at.FBS(0.6), 65, seed=4, pixel_size=2.0, relief=60.0)
h = hashlib.sha256()
for look in (90.0, 120.0):
    for geometry in ("ground", "slant"):
        ds = simulate(dem, looks=2, seed=3, look_azimuth=look, geometry=geometry)
        for name in sorted(ds.data_vars):
            h.update(np.ascontiguousarray(ds[name].values).tobytes())
print(h.hexdigest())
"""


@pytest.mark.slow
def test_simulate_is_the_same_for_any_thread_count():
    """Every kernel of simulate on 1 and on 2 worker threads: bit-identical images."""
    import os
    import subprocess
    import sys

    digests = set()
    for threads in ("1", "2"):
        env = dict(os.environ, RAYON_NUM_THREADS=threads)
        done = subprocess.run([sys.executable, "-c", _DIGEST], env=env, capture_output=True, text=True, check=True)
        digests.add(done.stdout.strip())
    assert len(digests) == 1
