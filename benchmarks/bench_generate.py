"""Generation speed and memory against baselines run in the same process.

For each size: anisoterrain FBS (each net) and CFBS; a plain vectorized NumPy MPD of the same
triangle-net algorithm; a scipy.fft spectral synthesis of fBm of the same size; and the
time to fill a float32 array of that size (the memory-bandwidth limit). Peak memory of each
anisoterrain generation is measured in a fresh subprocess, as peak RSS growth over the
output array's size.

Goals at 8193^2 on a 2-core machine: FBS within 6x the fill time, CFBS within 3x; at least
20x faster than the NumPy MPD and 10x faster than the scipy.fft synthesis; peak memory at
most 1.3x the output. Two fill times are shown: into warm pages (the allocator's reuse) and
into fresh pages (what a new output costs); "x fill" is against the fresh-page fill.

    python benchmarks/bench_generate.py [--sizes 2049 4097 8193] [--repeat 3]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time

import numpy as np
import scipy.fft

import anisoterrain as at
from anisoterrain.generators.mpd import displacement_table


def best_time(fn, repeat):
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return best


def fill(n):
    """Fill a float32 array (best of several runs: the allocator reuses warm pages)."""
    a = np.empty((n, n), dtype=np.float32)
    a.fill(1.0)
    return a


def cold_fill(n):
    """Fill a float32 array in fresh pages, as a new output must: an anonymous mmap, so the
    first write of each page faults, like the generator's first write to its output."""
    import mmap

    buf = mmap.mmap(-1, n * n * 4)
    a = np.frombuffer(buf, dtype=np.float32).reshape(n, n)
    a.fill(1.0)
    del a
    buf.close()


def numpy_triangle_mpd(n, hurst, seed):
    """The triangle-net MPD, vectorized level by level with NumPy (float32 output)."""
    world = n - 1
    model = at.FBS(hurst)
    coarse, table = displacement_table(model, "triangle", world, float(world))
    rng = np.random.default_rng(seed)
    z = np.zeros((n, n), dtype=np.float32)
    z[::world, ::world] = coarse * rng.standard_normal((2, 2))
    step = world
    for sd_h, sd_v, sd_c in table:
        h = step // 2
        rows = z[::step, :]
        z[::step, h::step] = 0.5 * (rows[:, :-1:step] + rows[:, step::step]) + sd_h * rng.standard_normal(z[::step, h::step].shape)
        z[h::step, ::step] = 0.5 * (z[:-1:step, ::step] + z[step::step, ::step]) + sd_v * rng.standard_normal(z[h::step, ::step].shape)
        z[h::step, h::step] = 0.5 * (z[:-1:step, :-1:step] + z[step::step, step::step]) + sd_c * rng.standard_normal(z[h::step, h::step].shape)
        step = h
    return z


def spectral_fbm(n, hurst, seed):
    """FFT spectral synthesis of fBm: white noise shaped by |k|^-(H + 1), float32."""
    rng = np.random.default_rng(seed)
    noise = scipy.fft.rfft2(rng.standard_normal((n, n), dtype=np.float32), workers=-1)
    ky = scipy.fft.fftfreq(n)[:, None]
    kx = scipy.fft.rfftfreq(n)[None, :]
    k = np.hypot(kx, ky).astype(np.float32)
    k[0, 0] = 1.0
    noise *= k ** np.float32(-(hurst + 1.0))
    noise[0, 0] = 0
    return scipy.fft.irfft2(noise, s=(n, n), workers=-1)


# Peak RSS growth of one generation, in a fresh process: Linux's high-water mark (VmHWM) is
# reset after the imports by writing 5 to /proc/self/clear_refs.
PEAK_SCRIPT = """
import sys, numpy as np, anisoterrain as at
def status(key):
    for line in open("/proc/self/status"):
        if line.startswith(key):
            return int(line.split()[1]) * 1024
n, kind = int(sys.argv[1]), sys.argv[2]
model = at.CFBS(0.3, 0.6) if kind == "cfbs" else at.FBS(0.7)
net = "triangle" if kind == "cfbs" else kind
at.generate(model, 9, seed=0, net=net)  # load everything before the baseline
open("/proc/self/clear_refs", "w").write("5")
base = status("VmRSS:")
dem = at.generate(model, n, seed=1, net=net)
print((status("VmHWM:") - base) / dem.values.nbytes)
"""


def peak_ratio(n, kind):
    out = subprocess.run([sys.executable, "-c", PEAK_SCRIPT, str(n), kind], capture_output=True, text=True, check=True)
    return float(out.stdout.strip())


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[2049, 4097, 8193])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    kinds = ["triangle", "quad", "diamond-square", "cfbs"]
    header = f"{'size':>6} {'case':>18} {'seconds':>8} {'x fill':>7} {'x warm':>7} {'NumPy MPD/x':>11} {'FFT/x':>7} {'peak/out':>8}"
    print(header)
    print("-" * len(header))
    for n in args.sizes:
        t_warm = best_time(lambda: fill(n), args.repeat)
        t_fill = best_time(lambda: cold_fill(n), args.repeat)
        t_numpy = best_time(lambda: numpy_triangle_mpd(n, 0.7, 1), 1)
        t_fft = best_time(lambda: spectral_fbm(n, 0.7, 1), 1)
        print(f"{n:>6} {'fill (warm pages)':>18} {t_warm:8.3f}")
        print(f"{n:>6} {'fill (fresh pages)':>18} {t_fill:8.3f}")
        print(f"{n:>6} {'NumPy MPD':>18} {t_numpy:8.3f} {t_numpy / t_fill:7.1f} {t_numpy / t_warm:7.1f}")
        print(f"{n:>6} {'scipy.fft fBm':>18} {t_fft:8.3f} {t_fft / t_fill:7.1f} {t_fft / t_warm:7.1f}")
        for kind in kinds:
            model = at.CFBS(0.3, 0.6) if kind == "cfbs" else at.FBS(0.7)
            net = "triangle" if kind == "cfbs" else kind
            t = best_time(lambda: at.generate(model, n, seed=1, net=net), args.repeat)
            label = "CFBS" if kind == "cfbs" else f"FBS {kind}"
            print(
                f"{n:>6} {label:>18} {t:8.3f} {t / t_fill:7.2f} {t / t_warm:7.1f} {t_numpy / t:11.1f} {t_fft / t:7.1f} {peak_ratio(n, kind):8.2f}"
            )
        sys.stdout.flush()


if __name__ == "__main__":
    main()
