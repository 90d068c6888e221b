"""Band fields: speed against PyAFBF and the CFBS, peak memory against the output.

1. A 1024^2 AFBF (step Hurst function, beta = 0.2 within 22.5 degrees of x, 0.7 elsewhere)
   with 64 and 500 bands by PyAFBF's turning bands (``tbfield.Simulate``, single run) and by
   ``anisoterrain.generate`` (``mpd`` and ``exact``, best of ``--repeat``), in this process.
   Goal: at least 30x faster than PyAFBF.
2. A 16-band MPD field (an AFBF with 16 bands) at 8193^2 against the CFBS at that size.
   Goal: within 4x the CFBS time.
3. Peak memory of each generation in a fresh subprocess: growth of the high-water mark
   (VmHWM, reset after the imports) over the output array's size (Rust allocations included,
   which tracemalloc would not see). Goal: within 1.3x the output.

PyAFBF is optional (``pip install --no-deps pyafbf imageio``: its declared dependencies do not
resolve from the registry); without it part 1 shows our times only.

    python benchmarks/bench_bands.py [--big 8193] [--repeat 3] [--no-pyafbf]
"""

from __future__ import annotations

import argparse
import math
import subprocess
import sys
import time

import numpy as np

import anisoterrain as at

STEP = {"shape": "step", "inside": 0.2, "outside": 0.7, "center": 0, "width": 45}


def best_time(fn, repeat):
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return best


def pyafbf_time(n, bands, seed=0):
    """Seconds of one PyAFBF simulation of n^2 (its draws from a seeded Generator), or None."""
    try:
        import afbf
        import afbf.Classes.PeriodicFunction as periodic
        import afbf.Classes.RandomProcess as process
    except ImportError:
        return None
    rng = np.random.default_rng(seed)
    process.randn = lambda *shape: rng.standard_normal(shape)
    periodic.rand = lambda *shape: rng.random(shape) if shape else rng.random()
    hurst = afbf.perfunction("step", 2)
    hurst.ChangeParameters(np.array([[0.7, 0.2]]), np.array([[-math.pi / 8, math.pi / 8]]))
    topo = afbf.perfunction("step-constant")
    topo.ChangeParameters(np.array([[1.0]]), np.zeros(topo.finter.shape))
    start = time.perf_counter()
    field = afbf.tbfield("afbf", topo, hurst, bands)
    field.Simulate(afbf.coordinates(n))
    return time.perf_counter() - start


PEAK_SCRIPT = """
import sys, anisoterrain as at
def status(key):
    for line in open("/proc/self/status"):
        if line.startswith(key):
            return int(line.split()[1]) * 1024
n, bands, method = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
if bands:
    model = at.AFBF(hurst={"shape": "step", "inside": 0.2, "outside": 0.7, "center": 0, "width": 45}, bands=bands)
else:
    model = at.CFBS(0.3, 0.6)
at.generate(model, 64, seed=0, method=method)  # load everything before the baseline
open("/proc/self/clear_refs", "w").write("5")
base = status("VmRSS:")
dem = at.generate(model, n, seed=1, method=method)
print((status("VmHWM:") - base) / dem.values.nbytes)
"""


def peak_ratio(n, bands, method):
    out = subprocess.run(
        [sys.executable, "-c", PEAK_SCRIPT, str(n), str(bands), method], capture_output=True, text=True, check=True
    )
    return float(out.stdout.strip())


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--big", type=int, default=8193, help="Side of the 16-band vs CFBS comparison.")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--no-pyafbf", action="store_true", help="Skip PyAFBF (slow).")
    args = parser.parse_args()

    print("1024^2 AFBF (step beta), seconds; ratio = PyAFBF / ours")
    print(f"{'bands':>6} {'PyAFBF':>8} {'mpd':>8} {'exact':>8} {'x mpd':>7} {'x exact':>8}")
    for bands in (64, 500):
        model = at.AFBF(hurst=STEP, bands=bands)
        at.generate(model, 64, seed=0)  # warm: imports, band directions
        ours = {
            m: best_time(lambda m=m: at.generate(model, 1024, seed=1, method=m), args.repeat) for m in ("mpd", "exact")
        }
        theirs = None if args.no_pyafbf else pyafbf_time(1024, bands)
        ratio = {m: (f"{theirs / t:7.1f}" if theirs else "      -") for m, t in ours.items()}
        shown = f"{theirs:8.2f}" if theirs else "       -"
        print(f"{bands:6d} {shown} {ours['mpd']:8.3f} {ours['exact']:8.3f} {ratio['mpd']} {ratio['exact']:>8}")

    n = args.big
    print(f"\n{n}^2, seconds")
    cfbs = at.CFBS(0.3, 0.6)
    bands16 = at.AFBF(hurst=STEP, bands=16)
    at.generate(bands16, 64, seed=0)
    t_cfbs = best_time(lambda: at.generate(cfbs, n, seed=1), max(1, args.repeat - 1))
    t_bands = best_time(lambda: at.generate(bands16, n, seed=1), max(1, args.repeat - 1))
    print(f"CFBS {t_cfbs:.2f}   16-band MPD {t_bands:.2f}   ratio {t_bands / t_cfbs:.2f} (goal <= 4)")

    print("\npeak memory growth / output (float32), fresh process")
    print(f"{'case':>28} {'x output':>9}")
    cases = [
        (1024, 64, "mpd"),
        (1024, 64, "exact"),
        (1024, 500, "mpd"),
        (1024, 500, "exact"),
        (1024, 0, "mpd"),
        (4096, 500, "mpd"),
        (4096, 500, "exact"),
        (n, 16, "mpd"),
        (n, 0, "mpd"),
    ]
    for size, bands, method in cases:
        name = f"{size}^2 " + (f"{bands} bands {method}" if bands else "CFBS mpd")
        print(f"{name:>28} {peak_ratio(size, bands, method):9.2f}")


if __name__ == "__main__":
    main()
