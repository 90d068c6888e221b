"""``make bench``: every row of the speed table against its baseline, at one thread and at all.

Each row is a module ``benchmarks/row_*.py`` whose ``run(quick: bool)`` returns one record of
``_rows.row`` (or a list of them): ratio samples of our work against a baseline a user would run
instead, timed interleaved in one process. Each row runs in a fresh process per thread count
(``RAYON_NUM_THREADS`` and ``ANISOTERRAIN_BENCH_THREADS`` set for it), so the core's thread pool and
the baselines' workers are that count. Printed: min / median / max of the ratios, the goal, met or
missed (on the median); written: every sample, to ``benchmarks/results.json``, from which
``python docs/generate_numbers.py --topic bench`` fills the README's performance table.

    python benchmarks/harness.py [--quick] [--row fbs --row cfbs ...] [--out benchmarks/results.json]

``--quick`` (or ``BENCH_QUICK=1``) runs smaller sizes and fewer rounds (a few minutes).
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROWS = ("fbs", "cfbs", "netcdf", "zarr", "sar", "bands", "estimator", "spectral")

_CHILD = """
import json, sys
sys.path.insert(0, {here!r})
import row_{name} as row
out = row.run({quick})
print(json.dumps(out if isinstance(out, list) else [out]))
"""


def run_row(name, quick, threads):
    """The records of row ``name`` run in a fresh process at ``threads`` (None: all cores)."""
    env = dict(os.environ)
    count = "" if threads is None else str(threads)
    env.update(ANISOTERRAIN_BENCH_THREADS=count, RAYON_NUM_THREADS=count)
    if threads is not None:
        env.update(OMP_NUM_THREADS=count, OPENBLAS_NUM_THREADS=count, MKL_NUM_THREADS=count)
    else:
        for key in ("RAYON_NUM_THREADS", "OMP_NUM_THREADS"):
            env.pop(key, None)
    code = _CHILD.format(here=str(HERE), name=name, quick=quick)
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    if done.returncode != 0:
        return [{"work": name, "error": done.stderr.strip().splitlines()[-1] if done.stderr else "failed"}]
    return json.loads(done.stdout.strip().splitlines()[-1])


def line(record, label):
    """One printed row: work, threads, min/median/max, the goal, met or missed."""
    sys.path.insert(0, str(HERE))
    from _rows import met, summary

    if "error" in record:
        return f"{record['work']:<44} {label:>7}  ERROR: {record['error']}"
    lo, median, hi = summary(record["ratios"])
    sign = "<=" if record["better"] == "lower" else ">="
    unit = "x baseline" if record["better"] == "lower" else "x faster"
    verdict = "met" if met(record) else "MISSED"
    return (
        f"{record['work']:<44} {label:>7}  {lo:7.2f} {median:7.2f} {hi:7.2f} {unit:<10}  "
        f"goal {sign} {record['goal']:g}: {verdict}"
    )


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", default=os.environ.get("BENCH_QUICK", "") not in ("", "0"))
    parser.add_argument("--row", action="append", choices=ROWS, help="run only this row (repeatable)")
    parser.add_argument("--out", type=Path, default=HERE / "results.json")
    args = parser.parse_args(argv)
    names = args.row or list(ROWS)
    print(f"{'work':<44} {'threads':>7}  {'min':>7} {'median':>7} {'max':>7}")
    results = []
    for name in names:
        for threads, label in ((1, "1"), (None, "all")):
            for record in run_row(name, args.quick, threads):
                record.update(row=name, threads_label=label)
                results.append(record)
                print(line(record, label), flush=True)
            write(args, names, results)  # after every row, so an interrupted run keeps what it measured
    print(f"wrote {args.out}", file=sys.stderr)
    return 0


def cpu_line():
    """The CPU's model and the SIMD levels NumPy found on it: the NumPy baselines' speed (and so
    every ratio against them) moves with both, e.g. NumPy's AVX-512 trigonometry."""
    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        from numpy._core._multiarray_umath import __cpu_features__ as features

        found = [name for name in ("AVX2", "AVX512F", "AVX512_ICL") if features.get(name)]
    except ImportError:
        found = []
    return f"{model}; NumPy SIMD: {', '.join(found) or 'baseline'}"


def write(args, names, results):
    """The results so far to ``args.out`` (a run of some rows keeps the file's other rows)."""
    import numpy
    import scipy

    document = {
        "command": "python benchmarks/harness.py" + (" --quick" if args.quick else ""),
        "quick": args.quick,
        "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "machine": f"{platform.system()} {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}",
        "cpu": cpu_line(),
        "load_average": list(os.getloadavg()),
        "versions": {"numpy": numpy.__version__, "scipy": scipy.__version__},
        "rows": results,
    }
    if args.row and args.out.exists():  # a partial run replaces only its rows
        kept = [r for r in json.loads(args.out.read_text())["rows"] if r.get("row") not in names]
        document["rows"] = kept + results
    args.out.write_text(json.dumps(document, indent=1) + "\n")


if __name__ == "__main__":
    sys.exit(main())
