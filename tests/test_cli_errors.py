"""One error type at the command line: a bad value is one line and exit status 2, a bug keeps its
traceback."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import anisoterrain as at
from anisoterrain.io import write_dem


@pytest.fixture()
def dem(tmp_path):
    path = tmp_path / "dem.tif"
    write_dem(path, at.generate(at.FBS(0.5), 65, seed=1), crs="EPSG:32633")
    return path


def test_a_bad_value_is_one_line_and_status_2(dem, tmp_path, run):
    done = run(["sar", dem, "-o", tmp_path / "sar.tif", "--incidence", "95", "-q"])
    assert done.exit_code == 2 and done.stdout == ""
    assert done.stderr.startswith("anisoterrain: error: incidence must be") and done.stderr.count("\n") == 1
    assert "Traceback" not in done.stderr and not (tmp_path / "sar.tif").exists()


def test_the_package_checks_raise_its_error_type():
    from anisoterrain.analysis import directional_hurst

    with pytest.raises(at.AnisoterrainError, match="hurst must be"):
        at.FBS(1.5)
    with pytest.raises(at.AnisoterrainError, match="dem must be a 2-D array"):
        directional_hurst(np.zeros(5))
    assert issubclass(at.AnisoterrainError, ValueError)  # what caught ValueError still catches it


@pytest.mark.parametrize("bug", [ValueError, TypeError])
def test_a_bug_propagates_out_of_main(dem, monkeypatch, bug):
    """A plain ValueError (of NumPy, say) or a TypeError is not the user's mistake: main lets it through."""
    from anisoterrain.analysis import directional
    from anisoterrain.cli import main

    def broken(*args, **kwargs):
        raise bug("an internal mistake")

    monkeypatch.setattr(directional, "directional_hurst", broken)
    with pytest.raises(bug, match="an internal mistake"):
        main(["analyze", str(dem), "--no-search", "--no-scales", "--no-axes"])


def test_a_bug_keeps_its_traceback_on_stderr(dem):
    script = (
        "import sys\n"
        "from anisoterrain.analysis import directional\n"
        "def broken(*args, **kwargs):\n"
        "    raise ValueError('an internal mistake')\n"
        "directional.directional_hurst = broken\n"
        "from anisoterrain.cli import main\n"
        "main(sys.argv[1:])\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", script, "analyze", str(dem), "--no-search", "--no-scales", "--no-axes"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 1
    assert "Traceback (most recent call last)" in done.stderr
    assert "ValueError: an internal mistake" in done.stderr and "anisoterrain: error" not in done.stderr
