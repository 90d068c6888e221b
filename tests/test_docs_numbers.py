"""The measured numbers of README.md and docs/*.md come from ``docs/generate_numbers.py``: a page
that disagrees with its data file, or a cheap data file that disagrees with the code, fails."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def numbers():
    spec = importlib.util.spec_from_file_location("generate_numbers", ROOT / "docs" / "generate_numbers.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_every_marker_matches_its_data_file(numbers):
    problems = numbers.stale(recompute=False)
    assert not problems, "stale numbers; run `make docs`:\n" + "\n".join(problems)


def test_every_topic_has_markers_and_data(numbers):
    used = {topic for page in numbers.PAGES for topic, _, _ in numbers.markers(page.read_text())}
    assert used == set(numbers.TOPICS)
    for name in numbers.TOPICS:
        assert (ROOT / "docs" / "data" / f"{name}.json").exists(), name


@pytest.mark.parametrize(
    "name",
    [
        "formats_sidecar",
        "engine_import",
        "rho_pitfall",
        "sar_irf",
        "reproduction",
        "refine_jacksboro",
        "slope_formula",
        "stein_memory",
        "mpd_diagonals",
    ],
)
def test_cheap_numbers_are_what_the_code_measures_now(numbers, name):
    function, cheap = numbers.TOPICS[name]
    assert cheap
    record = json.loads((ROOT / "docs" / "data" / f"{name}.json").read_text())
    assert record["values"] == function(), f"docs/data/{name}.json is stale; run `make docs`"


def test_expensive_numbers_say_where_they_come_from(numbers):
    for name, (_, cheap) in numbers.TOPICS.items():
        record = json.loads((ROOT / "docs" / "data" / f"{name}.json").read_text())
        assert record["command"].startswith("python docs/generate_numbers.py")
        if not cheap:
            assert record["date"] and record["machine"] and record["versions"], name


def test_a_stale_page_is_caught(numbers, tmp_path):
    page = "x <!-- number:sar_irf.range_pslr -->-99.0<!-- /number --> y"
    values = json.loads((ROOT / "docs" / "data" / "sar_irf.json").read_text())["values"]
    fixed = numbers.filled(page, lambda topic: values)
    assert numbers.markers(page) == [("sar_irf", "range_pslr", "-99.0")]
    assert numbers.markers(fixed) == [("sar_irf", "range_pslr", values["range_pslr"])]
