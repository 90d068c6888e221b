"""What every row of ``make bench`` shares: the protocol, interleaved timing, thread count, memory.

A row is a module ``benchmarks/row_*.py`` with ``run(quick: bool) -> dict`` returning
:func:`row` of its measurements: the ratio samples of our work against its baseline, timed in the
same process and interleaved (ours, baseline, ours, ...), so that a change of load moves both.
The harness (``benchmarks/harness.py``) runs each row in a fresh process at one thread and at all
threads (``ANISOTERRAIN_BENCH_THREADS``), and reports min/median/max and the goal.
"""

from __future__ import annotations

import gc
import os
import statistics
import subprocess
import sys
import time

#: The environment variable through which the harness sets a row's thread count ("" = all cores).
THREADS_VARIABLE = "ANISOTERRAIN_BENCH_THREADS"


def threads():
    """The thread count this row runs at: an int, or None for all cores."""
    value = os.environ.get(THREADS_VARIABLE, "")
    return int(value) if value else None


def workers():
    """The thread count as a number (scipy.fft's ``workers``, NumPy-side pools)."""
    return threads() or os.cpu_count() or 1


def seconds(function):
    """Wall-clock seconds of one call of ``function`` (its result dropped before returning)."""
    gc.collect()
    start = time.perf_counter()
    result = function()
    elapsed = time.perf_counter() - start
    del result
    return elapsed


def interleaved(functions, repeats, warm=True):
    """``repeats`` rounds of timings of every function of ``functions`` (name -> callable), one
    call of each per round in order (after one untimed call of each when ``warm``): name -> [s]."""
    if warm:
        for function in functions.values():
            seconds(function)
    times = {name: [] for name in functions}
    for _ in range(repeats):
        for name, function in functions.items():
            times[name].append(seconds(function))
    return times


def row(work, baseline, goal, times, *, better="lower", note="", extra=None):
    """The record of one row: ratio samples ours / baseline (``better="lower"``, a goal of at most
    ``goal`` times the baseline) or baseline / ours (``better="higher"``, at least ``goal`` times
    faster), one per interleaved round (``times`` from :func:`interleaved`, with keys "ours" and
    "baseline")."""
    ratios = ratio_samples(times["ours"], times["baseline"], better)
    return {
        "work": work,
        "baseline": baseline,
        "goal": float(goal),
        "better": better,
        "ratios": ratios,
        "seconds": times,
        "threads": threads(),
        "note": note,
        "extra": extra or {},
    }


def ratio_samples(ours, baseline, better="lower"):
    """Per-round ratios ours / baseline (``better="lower"``) or baseline / ours."""
    return [o / b if better == "lower" else b / o for o, b in zip(ours, baseline)]


def summary(ratios):
    """(min, median, max) of ratio samples."""
    return min(ratios), statistics.median(ratios), max(ratios)


def met(record):
    """Whether a row's median ratio meets its goal."""
    median = summary(record["ratios"])[1]
    return median <= record["goal"] if record["better"] == "lower" else median >= record["goal"]


#: Peak resident memory of a script's ``work()`` over the size of what it returns, in a fresh process:
#: the peak is reset (``/proc/self/clear_refs``) after the imports and one warm-up call.
PEAK_SCRIPT = """
import sys
def status(key):
    for line in open("/proc/self/status"):
        if line.startswith(key):
            return int(line.split()[1]) * 1024
exec(sys.argv[1])
work(warm=True)
open("/proc/self/clear_refs", "w").write("5")
base = status("VmRSS:")
out = work(warm=False)
print((status("VmHWM:") - base) / out.nbytes)
"""


def peak_over_output(source):
    """Peak RSS growth of ``work(warm=False)`` (defined by ``source``) over its output's bytes."""
    done = subprocess.run([sys.executable, "-c", PEAK_SCRIPT, source], capture_output=True, text=True, check=True)
    return float(done.stdout.strip())
