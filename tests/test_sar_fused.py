"""The fused SAR passes (anisoterrain.sar._fused, the core's sar/fused.rs): the same image as
the formulas give, the same as the per-node path, at any thread count, within the memory bound.

* An independent NumPy reference written from the formulas of anisoterrain.sar.image (facets
  with central-difference normals, Muhleman's law, bilinear tent footprints integrated over the
  facet, beta0 -> sigma0 on the reference plane, bilinear sampling back at the nodes), on a
  gentle 129^2 DEM (no layover or shadow), broadside and at look azimuth 120: 1e-5 relative at
  the nodes away from the border (the float32 output rounds at 6e-8).
* The per-node path (still used for a callable backscatter law) against the fused one on a
  rugged DEM with layover and shadow, speckle and land cover: every layer to float32 rounding,
  the masks identical.
* The same bits with 1 and 2 threads (RAYON_NUM_THREADS in fresh processes).
* Peak memory (the growth of VmHWM in a fresh process) at most 8 times the DEM's float32 bytes,
  the bound the project set itself.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys

import numpy as np
import pytest

import anisoterrain as at
from anisoterrain.sar import muhleman, simulate

PIXEL, ALTITUDE, INCIDENCE = 2.0, 700e3, 35.0


def tent_weight(lo, hi, k):
    """Mean over [lo, hi] of the tent max(0, 1 - |t - k|) (the tent at the centre for a point)."""

    def cdf(x):
        x = np.clip(x, -1.0, 1.0)
        return np.where(x < 0, 0.5 * (1 + x) ** 2, 1 - 0.5 * (1 - x) ** 2)

    width = hi - lo
    point = width < 1e-6
    spread = (cdf(hi - k) - cdf(lo - k)) / np.where(point, 1.0, width)
    return np.where(point, np.maximum(0.0, 1 - np.abs(0.5 * (lo + hi) - k)), spread)


def reference_sigma0(z, look_azimuth):
    """sigma0 of every node of ``z`` from the formulas (module docstring), NaN in the border."""
    rows, cols = z.shape
    a = math.radians(look_azimuth)
    ux, uy = (0.0, 1.0) if look_azimuth == 90 else (math.cos(a), math.sin(a))
    vx, vy = -uy, ux  # right-looking
    nadir = (ALTITUDE - z.mean()) * math.tan(math.radians(INCIDENCE))
    cx, cy = (cols - 1) / 2 * PIXEL, (rows - 1) / 2 * PIXEL

    def place(i, j, heights):
        x, y = j * PIXEL - cx, i * PIXEL - cy
        return x * vx + y * vy, np.hypot(nadir + x * ux + y * uy, ALTITUDE - heights), nadir + x * ux + y * uy

    i, j = np.mgrid[0:rows, 0:cols].astype(np.float64)
    s_node, r_node, _ = place(i, j, z)
    az0, r0 = s_node.min(), r_node.min()
    ds = 1 / math.hypot(vx / PIXEL, vy / PIXEL)
    dr = math.sin(math.radians(INCIDENCE)) / math.hypot(ux / PIXEL, uy / PIXEL)
    n_a, n_r = int((s_node.max() - az0) // ds) + 1, int((r_node.max() - r0) // dr) + 1
    # facets: the interior nodes, corners at the means of the four nodes around them
    zx = (z[1:-1, 2:] - z[1:-1, :-2]) / (2 * PIXEL)
    zy = (z[2:, 1:-1] - z[:-2, 1:-1]) / (2 * PIXEL)
    fi, fj = i[1:-1, 1:-1], j[1:-1, 1:-1]
    _, _, g = place(fi, fj, z[1:-1, 1:-1])
    depth = ALTITUDE - z[1:-1, 1:-1]
    phi = np.arctan2(g, depth)
    cos_local = ((zx * ux + zy * uy) * np.sin(phi) + np.cos(phi)) / np.sqrt(1 + zx**2 + zy**2)
    power = muhleman(np.arccos(np.clip(cos_local, -1, 1))) * PIXEL**2 * np.sqrt(1 + zx**2 + zy**2)
    corner_z = 0.25 * (z[:-1, :-1] + z[1:, :-1] + z[:-1, 1:] + z[1:, 1:])
    ci, cj = np.mgrid[0 : rows - 1, 0 : cols - 1] + 0.5
    cs, cr, _ = place(ci, cj, corner_z)

    def stack(c):  # the four corners of every facet
        return np.stack([c[:-1, :-1], c[1:, :-1], c[:-1, 1:], c[1:, 1:]])

    foot = [(stack(c).min(0).ravel(), stack(c).max(0).ravel()) for c in (cs, cr)]
    (s_lo, s_hi), (r_lo, r_hi) = [((lo - o) / d, (hi - o) / d) for (lo, hi), o, d in zip(foot, (az0, r0), (ds, dr))]
    cells, cover = np.zeros((n_a, n_r)), np.zeros((n_a, n_r))
    for da in range(int(np.max(np.ceil(s_hi) - np.floor(s_lo))) + 1):
        for dk in range(int(np.max(np.ceil(r_hi) - np.floor(r_lo))) + 1):
            ka, kr = np.floor(s_lo) + da, np.floor(r_lo) + dk
            w = tent_weight(s_lo, s_hi, ka) * tent_weight(r_lo, r_hi, kr)
            ok = (ka >= 0) & (ka < n_a) & (kr >= 0) & (kr < n_r) & (w > 0)
            np.add.at(cells, (ka[ok].astype(int), kr[ok].astype(int)), (w * power.ravel())[ok])
            np.add.at(cover, (ka[ok].astype(int), kr[ok].astype(int)), w[ok])
    slant_k = r0 + np.arange(n_r) * dr
    sigma0 = cells / (ds * dr) * np.sin(np.arccos((ALTITUDE - z.mean()) / slant_k))[None, :]
    # bilinear at every node's own (azimuth, slant range)
    a_pos, r_pos = (s_node - az0) / ds, (r_node - r0) / dr
    a0 = np.clip(np.floor(a_pos).astype(int), 0, n_a - 2)
    k0 = np.clip(np.floor(r_pos).astype(int), 0, n_r - 2)
    fa, fr = a_pos - a0, r_pos - k0
    out = (1 - fa) * ((1 - fr) * sigma0[a0, k0] + fr * sigma0[a0, k0 + 1]) + fa * (
        (1 - fr) * sigma0[a0 + 1, k0] + fr * sigma0[a0 + 1, k0 + 1]
    )
    return out


def gentle_dem(n=129):
    return at.generate(at.FBS(0.7), n, seed=3, pixel_size=PIXEL, relief=8.0)


@pytest.mark.parametrize("look_azimuth", [90.0, 120.0])
def test_fused_image_equals_the_formulas(look_azimuth):
    dem = gentle_dem()
    ds = simulate(dem, altitude=ALTITUDE, incidence=INCIDENCE, look_azimuth=look_azimuth)
    assert ds.intensity.dtype == np.float32 and int(ds.mask.max()) == 0  # no layover or shadow here
    z = ds.intensity.values.astype(np.float64)
    expected = reference_sigma0(dem.values.astype(np.float64), look_azimuth)
    inner = (slice(8, -8), slice(8, -8))
    np.testing.assert_allclose(z[inner], expected[inner], rtol=1e-5)


def rugged_dem(n=129):
    return at.generate(at.CFBS(0.4, 0.8, rho=0.8, p=0.25, azimuth=20.0), n, seed=1, pixel_size=PIXEL, relief=60.0)


@pytest.mark.parametrize("look_azimuth", [90.0, 120.0, 0.0, 200.0])
@pytest.mark.parametrize("radiometry", ["sigma0", "gamma0", "beta0"])
def test_fused_path_equals_the_per_node_path(look_azimuth, radiometry):
    dem = rugged_dem()
    strength = np.linspace(0.5, 1.5, dem.size).reshape(dem.shape)
    options = dict(look_azimuth=look_azimuth, looks=3, seed=5, radiometry=radiometry, strength=strength)
    fused = simulate(dem, **options)
    per_node = simulate(dem, backscatter=lambda theta: muhleman(theta), **options)  # a callable: the old path
    mask = fused.mask.values
    assert (mask & 1).any() and (mask & 2).any()  # layover and shadow are exercised
    np.testing.assert_array_equal(mask, per_node.mask.values)
    for name in ("intensity", "intensity_db", "local_incidence", "slant_range", "illuminated_area", "foreshortening"):
        ours, theirs = fused[name].values, per_node[name].values
        assert ours.dtype == np.float32, name
        np.testing.assert_array_equal(np.isnan(ours), np.isnan(theirs), err_msg=name)
        tolerance = 1e-5 * np.abs(theirs) + (1e-4 if name == "intensity_db" else 1e-30)
        assert np.all(np.abs(ours - theirs) <= tolerance, where=np.isfinite(theirs)), name
    attrs = dict(per_node.attrs, backscatter="muhleman")
    assert fused.attrs == attrs


DIGEST = """
import hashlib, numpy as np, anisoterrain as at
from anisoterrain.sar import simulate
dem = at.generate(at.CFBS(0.4, 0.8, rho=0.8, p=0.25, azimuth=20.0), 257, seed=1, pixel_size=2.0, relief=120.0)
for look in (90.0, 120.0):
    ds = simulate(dem, looks=4, seed=9, look_azimuth=look)
    print(hashlib.sha256(ds.intensity.values.tobytes() + ds.mask.values.tobytes()).hexdigest())
"""


def test_same_image_at_one_and_two_threads():
    digests = []
    for threads in ("1", "2"):
        env = dict(os.environ, RAYON_NUM_THREADS=threads)
        done = subprocess.run([sys.executable, "-c", DIGEST], env=env, capture_output=True, text=True, check=True)
        digests.append(done.stdout.split())
    assert digests[0] == digests[1] and len(digests[0]) == 2


PEAK = """
import sys
import anisoterrain as at
from anisoterrain.sar import simulate
def status(key):
    for line in open("/proc/self/status"):
        if line.startswith(key):
            return int(line.split()[1]) * 1024
n, look = int(sys.argv[1]), float(sys.argv[2])
dem = at.generate(at.CFBS(0.4, 0.8, rho=0.8, p=0.25, azimuth=20.0), n, seed=1, pixel_size=2.0, relief=0.035 * n * 2.0)
simulate(dem[:128, :128], looks=4, seed=1, look_azimuth=look)  # warm: imports, thread pool
open("/proc/self/clear_refs", "w").write("5")
base = status("VmRSS:")
out = simulate(dem, looks=4, seed=1, look_azimuth=look)
print((status("VmHWM:") - base) / (n * n * 4))
"""


@pytest.mark.slow
@pytest.mark.skipif(not os.path.exists("/proc/self/clear_refs"), reason="needs Linux's peak-RSS reset")
@pytest.mark.parametrize("look_azimuth", [90.0, 120.0])
def test_peak_memory_is_at_most_8_times_the_dem(look_azimuth):
    n = 2049  # the size of the benchmark's SAR row
    done = subprocess.run(
        [sys.executable, "-c", PEAK, str(n), str(look_azimuth)], capture_output=True, text=True, check=True
    )
    multiple = float(done.stdout.strip())
    # the outputs alone are 6 float32 layers and a uint8 mask: 6.25 times the DEM's float32 bytes
    assert 6.0 < multiple <= 8.0, multiple
