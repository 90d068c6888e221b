"""Generation speed and memory against baselines run in the same process.

For each size: anisoterrain FBS (each net) and CFBS (azimuth 0 and rotated); a plain
vectorized NumPy MPD of the same triangle-net algorithm; a scipy.fft spectral synthesis of fBm
of the same size; and the time of a fresh ``np.full`` of the output's shape and dtype, which
pays the same fresh pages that every new output must (NumPy asks the kernel for transparent
huge pages, so this is what a user's new array costs). Peak memory of each anisoterrain
generation is measured in a fresh subprocess, as peak RSS growth over the output array's size.

"x full" is against the fresh ``np.full`` (the honest baseline). Two more fills are shown
for reference: into an anonymous mmap without huge pages ("x mmap", small-page faults) and into
warm pages (the allocator's reuse, no faults at all). Every time is the best of ``--repeat``.

Goals at 8193^2 on a 2-core machine: FBS (every net) within 3x the fresh np.full, CFBS within
2x at azimuth 0 and 3x rotated; at least 15x faster than the NumPy MPD; peak memory at most
1.1x the output.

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
from anisoterrain.generation.mpd import displacement_table


def best_time(fn, repeat):
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return best


def fresh_full(n, dtype=np.float32):
    """A fresh ``np.full`` of the output's shape and dtype: the fresh pages a new output pays."""
    return np.full((n, n), 1.0, dtype=dtype)


def warm_fill(a):
    """Fill an existing array again: warm pages, no page faults."""
    a.fill(1.0)


def mmap_fill(n):
    """Fill a float32 array in an anonymous mmap: fresh small pages (no transparent huge pages
    are asked for), so the first write of each 4 KiB page faults."""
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
        z[::step, h::step] = 0.5 * (rows[:, :-1:step] + rows[:, step::step]) + sd_h * rng.standard_normal(
            z[::step, h::step].shape
        )
        z[h::step, ::step] = 0.5 * (z[:-1:step, ::step] + z[step::step, ::step]) + sd_v * rng.standard_normal(
            z[h::step, ::step].shape
        )
        z[h::step, h::step] = 0.5 * (z[:-1:step, :-1:step] + z[step::step, step::step]) + sd_c * rng.standard_normal(
            z[h::step, h::step].shape
        )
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
model = {"cfbs": at.CFBS(0.3, 0.6), "cfbs30": at.CFBS(0.3, 0.6, azimuth=30.0)}.get(kind, at.FBS(0.7))
net = "triangle" if kind.startswith("cfbs") else kind
at.generate(model, 9, seed=0, net=net)  # load everything before the baseline
open("/proc/self/clear_refs", "w").write("5")
base = status("VmRSS:")
dem = at.generate(model, n, seed=1, net=net)
print((status("VmHWM:") - base) / dem.values.nbytes)
"""


def peak_ratio(n, kind):
    out = subprocess.run([sys.executable, "-c", PEAK_SCRIPT, str(n), kind], capture_output=True, text=True, check=True)
    return float(out.stdout.strip())


CASES = [
    ("FBS triangle", lambda: at.FBS(0.7), "triangle", 3.0),
    ("FBS quad", lambda: at.FBS(0.7), "quad", 3.0),
    ("FBS diamond-square", lambda: at.FBS(0.7), "diamond-square", 3.0),
    ("CFBS azimuth 0", lambda: at.CFBS(0.3, 0.6), "cfbs", 2.0),
    ("CFBS azimuth 30", lambda: at.CFBS(0.3, 0.6, azimuth=30.0), "cfbs30", 3.0),
]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[2049, 4097, 8193])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    header = (
        f"{'size':>6} {'case':>19} {'seconds':>8} {'x full':>7} {'goal':>10} {'x mmap':>7} {'x warm':>7}"
        f" {'NumPy MPD/x':>11} {'FFT/x':>7} {'peak/out':>8}"
    )
    print(header)
    print("-" * len(header))
    for n in args.sizes:
        t_full = best_time(lambda n=n: fresh_full(n), args.repeat)
        t_mmap = best_time(lambda n=n: mmap_fill(n), args.repeat)
        warm = fresh_full(n)
        t_warm = best_time(lambda warm=warm: warm_fill(warm), args.repeat)
        del warm
        t_numpy = best_time(lambda n=n: numpy_triangle_mpd(n, 0.7, 1), 1)
        t_fft = best_time(lambda n=n: spectral_fbm(n, 0.7, 1), 1)
        print(f"{n:>6} {'fresh np.full':>19} {t_full:8.3f}")
        print(f"{n:>6} {'fill (fresh mmap)':>19} {t_mmap:8.3f}")
        print(f"{n:>6} {'fill (warm pages)':>19} {t_warm:8.3f}")
        print(f"{n:>6} {'NumPy MPD':>19} {t_numpy:8.3f} {t_numpy / t_full:7.1f}")
        print(f"{n:>6} {'scipy.fft fBm':>19} {t_fft:8.3f} {t_fft / t_full:7.1f}")
        for label, make, kind, goal in CASES:
            model = make()
            net = "triangle" if kind.startswith("cfbs") else kind
            t = best_time(lambda model=model, n=n, net=net: at.generate(model, n, seed=1, net=net), args.repeat)
            ratio = t / t_full
            verdict = f"<{goal:.0f}x {'met' if ratio <= goal else 'MISSED'}"
            print(
                f"{n:>6} {label:>19} {t:8.3f} {ratio:7.2f} {verdict:>10} {t / t_mmap:7.2f} {t / t_warm:7.1f}"
                f" {t_numpy / t:11.1f} {t_fft / t:7.1f} {peak_ratio(n, kind):8.2f}"
            )
        sys.stdout.flush()


if __name__ == "__main__":
    main()
