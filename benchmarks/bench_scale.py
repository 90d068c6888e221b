"""Terrains bigger than memory: chunked generation streamed to Zarr, against in-memory generation.

For each size, in fresh subprocesses (so that peak RSS is the run's own): the chunked
generation written to Zarr (time, Mpoints/s, peak RSS, size on disk) and the in-memory
generation of the same terrain (time, Mpoints/s), and the same chunked generation written as a
tiled BigTIFF. Goals: 16385^2 and 32769^2 to Zarr with peak RSS at most 1.5 GB and at least
80 % of the in-memory throughput ("x memory" at most 1.25); BigTIFF within 2x of Zarr.

    python benchmarks/bench_scale.py [--sizes 16385 32769] [--chunk 4096] [--dir /tmp]
    python benchmarks/bench_scale.py --sizes 65537 --no-memory     # the documented big run

Measured on the project's 2-core, 24 GiB machine (FBS H = 0.7, chunks 4096^2, Zarr v2 with
Blosc-LZ4): 16385^2 5.4 s, peak RSS 0.82 GB; 32769^2 22.9 s, 0.96 GB; 65537^2 (4.3 G points)
68.5 s (63 Mpoints/s), peak RSS 1.13 GB, 11.4 GB on disk.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

RUN = """
import json, sys, time
import anisoterrain as at
from anisoterrain.chunked import write_chunked

def status(key):
    for line in open("/proc/self/status"):
        if line.startswith(key):
            return int(line.split()[1]) * 1024

mode, n, chunk, out = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
model = at.FBS(0.7)
at.generate(model, 9, seed=0)  # imports and first-call costs outside the timing
start = time.perf_counter()
if mode in ("zarr", "tif"):
    write_chunked(model, (n, n), out, chunks=chunk, seed=1, progress=False)
else:
    at.generate(model, n, seed=1)
elapsed = time.perf_counter() - start
print(json.dumps({"seconds": elapsed, "peak_rss": status("VmHWM:")}))
"""


def run(mode, n, chunk, out):
    done = subprocess.run(
        [sys.executable, "-c", RUN, mode, str(n), str(chunk), str(out)], capture_output=True, text=True
    )
    if done.returncode != 0:
        raise SystemExit(done.stderr)
    return json.loads(done.stdout.strip().splitlines()[-1])


def disk_size(path: Path) -> int:
    return sum(f.stat().st_size for f in path.rglob("*") if f.is_file())


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[16385, 32769])
    parser.add_argument("--chunk", type=int, default=4096)
    parser.add_argument("--dir", default=tempfile.gettempdir(), help="Where the outputs go (removed after).")
    parser.add_argument("--no-memory", action="store_true", help="Skip the in-memory comparison.")
    parser.add_argument("--no-tiff", action="store_true", help="Skip the BigTIFF run.")
    args = parser.parse_args()
    header = f"{'size':>6} {'mode':>10} {'seconds':>8} {'Mpts/s':>7} {'peak RSS GB':>11} {'disk GB':>8} {'x memory':>8} {'goal':>12}"
    print(header)
    print("-" * len(header))
    for n in args.sizes:
        points = n * n / 1e6
        m = None if args.no_memory else run("memory", n, args.chunk, "-")
        if m is not None:
            print(
                f"{n:>6} {'in memory':>10} {m['seconds']:8.1f} {points / m['seconds']:7.1f} {m['peak_rss'] / 1e9:11.2f}"
            )
        z = None
        for mode, suffix in (("zarr", ".zarr"), ("tif", ".tif")):
            if mode == "tif" and args.no_tiff:
                continue
            out = Path(args.dir) / f"bench-scale-{n}{suffix}"
            shutil.rmtree(out, ignore_errors=True)
            out.unlink(missing_ok=True)
            r = run(mode, n, args.chunk, out)
            size = disk_size(out) if out.is_dir() else out.stat().st_size
            shutil.rmtree(out, ignore_errors=True)
            out.unlink(missing_ok=True)
            ratio = f"{r['seconds'] / m['seconds']:8.2f}" if m else f"{'':>8}"
            if mode == "zarr":
                z = r
                # throughput at least 80 % of in memory: time at most 1.25x
                goal = f"<1.25x {'met' if m and r['seconds'] <= 1.25 * m['seconds'] else 'MISSED'}" if m else ""
            else:
                goal = (
                    f"{r['seconds'] / z['seconds']:.2f}x zarr {'met' if r['seconds'] <= 2 * z['seconds'] else 'MISSED'}"
                )
            label = "zarr" if mode == "zarr" else "BigTIFF"
            print(
                f"{n:>6} {label:>10} {r['seconds']:8.1f} {points / r['seconds']:7.1f} {r['peak_rss'] / 1e9:11.2f}"
                f" {size / 1e9:8.2f} {ratio} {goal:>12}"
            )
        sys.stdout.flush()


if __name__ == "__main__":
    main()
