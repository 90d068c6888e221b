"""Speed of the directional estimator: the Rust kernel against plain NumPy, in one process.

1025 x 1025 terrain, the paper's 24 azimuths (12 distinct statistics), default lags in
lattice mode. Times the increment sums over the estimator's lag vectors with
``anisoterrain._shared._core.increment_sums`` and with ``anisoterrain.analysis.numpy_increment_sums``
(the same statistic: per lag, the sum of |df| over the pairs where both points are finite,
and their count), the whole ``directional_hurst`` call, and ``hurst_by_scale`` on 8193 x 8193.
Goals, measured in one run: the default analysis of 1025^2 under 0.1 s and at least 20x a plain
NumPy lattice estimator (the NumPy sums over the same lag vectors); ``hurst_by_scale`` of 8193^2
under 5 s (``--scale``).

``--accuracy`` also prints the lattice-vs-interpolate table of docs/analysis.md: bias and
spread of H on exact fields (Stein fBm, exact CFBS), measured, not assumed.

Run: ``.venv/bin/python benchmarks/bench_analyze.py [--accuracy]``
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import anisoterrain as at
from anisoterrain._shared import _core
from anisoterrain.analysis import anisotropy_index, directional_hurst, numpy_increment_sums


def best_time(function, repeats):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return min(times)


def speed(size=1025):
    dem = at.generate(at.CFBS(0.3, 0.6, rho=0.8), size, seed=1)  # float32, the generator's default
    values = dem.values
    result = directional_hurst(dem)
    distinct = {tuple(map(tuple, v)) for v in result.lag_vectors[:12]}
    vectors = np.concatenate(result.lag_vectors[:12]).astype(np.int64)
    print(
        f"terrain {size}x{size} {values.dtype}, 24 azimuths ({len(distinct)} distinct), {len(vectors)} lag vectors, "
        f"lags {result.lag_window[0]:g}-{result.lag_window[1]:g} m"
    )
    rust_sums, rust_counts = _core.increment_sums(values, vectors)
    numpy_sums, numpy_counts = numpy_increment_sums(values, vectors)
    assert np.array_equal(rust_counts, numpy_counts)
    assert np.allclose(rust_sums, numpy_sums, rtol=1e-9), "kernel and NumPy disagree"
    t_rust = best_time(lambda: _core.increment_sums(values, vectors), 7)
    t_rust1 = best_time(lambda: _core.increment_sums(values, vectors, threads=1), 5)
    t_numpy = best_time(lambda: numpy_increment_sums(values, vectors), 2)
    t_full = best_time(lambda: directional_hurst(dem), 5)
    from anisoterrain.analysis import dominant_direction

    t_search = best_time(lambda: dominant_direction(dem), 2)
    print(f"NumPy increment sums      {t_numpy * 1e3:8.1f} ms")
    print(f"Rust kernel (all cores)   {t_rust * 1e3:8.1f} ms   ratio {t_numpy / t_rust:6.1f}x")
    print(f"Rust kernel (1 thread)    {t_rust1 * 1e3:8.1f} ms   ratio {t_numpy / t_rust1:6.1f}x")
    print(f"directional_hurst (all)   {t_full * 1e3:8.1f} ms   ratio {t_numpy / t_full:6.1f}x (NumPy sums only)")
    print(f"dominant_direction        {t_search * 1e3:8.1f} ms   (fine search, about 200 azimuths)")
    met = t_numpy / t_full >= 20 and t_full < 0.1
    print(f"goal >= 20x and < 0.1 s for directional_hurst: {'met' if met else 'NOT met'}")


def scale_speed(size=8193):
    from anisoterrain.analysis.scale import hurst_by_scale

    dem = at.generate(at.FBS(0.5), size, seed=1)  # MPD, float32
    start = time.perf_counter()
    r = hurst_by_scale(dem)
    elapsed = time.perf_counter() - start
    vectors = sum(len(v) for v in r.curve.lag_vectors) // 2
    print(
        f"hurst_by_scale {size}x{size}: {elapsed:.2f} s ({vectors} lag vectors, lags {r.curve.lag_window[0]:g}-"
        f"{r.curve.lag_window[1]:g} m); goal < 5 s: {'met' if elapsed < 5 else 'NOT met'}"
    )


def accuracy(seeds=6):
    """Bias and spread of H, lattice vs interpolate, on exact fields (docs/analysis.md)."""
    print(
        "\nexact fBm (Stein), 513x513, default lags, per mode: bias of H, sd over directions, "
        f"sd of the 24-mean over {seeds} fields, mean V"
    )
    print(f"{'H':>5} {'mode':>12} {'bias':>7} {'sd dir':>7} {'sd mean':>8} {'V':>6}")
    for hurst in (0.2, 0.35, 0.5, 0.7, 0.8):
        fields = [at.generate(at.FBS(hurst), 513, seed=s, method="stein") for s in range(seeds)]
        for mode in ("lattice", "primitive", "interpolate"):
            h = np.array([directional_hurst(f, mode=mode).hurst for f in fields])
            print(
                f"{hurst:5.2f} {mode:>12} {h.mean() - hurst:+7.3f} {h.std(axis=1).mean():7.3f} "
                f"{h.mean(axis=1).std(ddof=1):8.3f} {anisotropy_index(h).mean():6.3f}"
            )
    print(f"\nexact CFBS (rho = 0, Davies-Harte), 513x513, {seeds} fields: H(theta) - predicted_hurst at the lags used")
    print(f"{'model':>22} {'mode':>12} {'bias':>7} {'sd':>7} {'max|mean err|':>14} {'V meas':>7} {'V pred':>7}")
    for model in (at.CFBS(0.3, 0.6), at.CFBS(0.4, 0.8), at.CFBS(0.3, 0.7, p=0.3)):
        fields = [at.generate(model, 513, seed=s, method="exact") for s in range(seeds)]
        reference = fields[0].attrs["reference_length_m"] / fields[0].attrs["pixel_size"]
        for mode in ("lattice", "primitive", "interpolate"):
            errors, hursts = [], []
            for f in fields:
                r = directional_hurst(f, mode=mode)
                predicted = model.predicted_hurst(r.azimuth, r.lag_vectors, reference_length=reference)
                errors.append(r.hurst - predicted)
                hursts.append(r.hurst)
            e = np.array(errors)
            name = f"Hx={model.hx} Hy={model.hy} p={model.p}"
            print(
                f"{name:>22} {mode:>12} {e.mean():+7.3f} {e.std(axis=0).mean():7.3f} {np.abs(e.mean(0)).max():14.3f} "
                f"{anisotropy_index(np.mean(hursts, 0)):7.3f} {anisotropy_index(predicted):7.3f}"
            )


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--size", type=int, default=1025)
    parser.add_argument("--accuracy", action="store_true", help="also print the lattice-vs-interpolate table")
    parser.add_argument("--scale", action="store_true", help="also time hurst_by_scale on 8193 x 8193")
    args = parser.parse_args()
    speed(args.size)
    if args.scale:
        scale_speed()
    if args.accuracy:
        accuracy()
