"""make bench's protocol (benchmarks/_rows.py): interleaved rounds, ratios, the goal's verdict."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))


def test_interleaved_rounds_call_each_function_in_turn():
    import _rows

    calls = []
    times = _rows.interleaved({"ours": lambda: calls.append("o"), "baseline": lambda: calls.append("b")}, 3)
    # One untimed warm-up call of each, then three rounds in order.
    assert calls == ["o", "b"] * 4
    assert set(times) == {"ours", "baseline"} and all(len(v) == 3 for v in times.values())


@pytest.mark.parametrize(
    "better, ours, baseline, ratios, goal, met",
    [
        ("lower", [2.0, 3.0, 9.0], [1.0, 1.0, 1.0], [2.0, 3.0, 9.0], 3.0, True),
        ("lower", [4.0, 5.0, 1.0], [1.0, 1.0, 1.0], [4.0, 5.0, 1.0], 3.0, False),
        ("higher", [1.0, 2.0, 0.5], [30.0, 40.0, 20.0], [30.0, 20.0, 40.0], 30.0, True),
        ("higher", [1.0, 2.0, 1.0], [10.0, 40.0, 20.0], [10.0, 20.0, 20.0], 30.0, False),
    ],
)
def test_ratios_and_the_verdict_on_the_median(better, ours, baseline, ratios, goal, met):
    import _rows

    record = _rows.row("w", "b", goal, {"ours": ours, "baseline": baseline}, better=better)
    assert record["ratios"] == pytest.approx(ratios)
    assert _rows.summary(record["ratios"]) == (min(ratios), sorted(ratios)[1], max(ratios))
    assert _rows.met(record) is met


def test_the_thread_count_comes_from_the_harness(monkeypatch):
    import _rows

    monkeypatch.setenv(_rows.THREADS_VARIABLE, "1")
    assert _rows.threads() == 1 and _rows.workers() == 1
    monkeypatch.setenv(_rows.THREADS_VARIABLE, "")
    assert _rows.threads() is None and _rows.workers() >= 1
