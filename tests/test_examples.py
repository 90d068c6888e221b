"""Every script of the examples gallery runs (the picture-making ones at a small size)."""

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"

# (script, arguments): arguments keep the run small; "{tmp}" is a scratch folder.
RUNS = {
    "quickstart.py": ["{tmp}"],
    "chunked_dask.py": ["1025"],
    "seamless_tiles.py": ["{tmp}/tiles"],
    "unbounded_world.py": [],
    "heightmaps.py": ["{tmp}/heightmaps.png", "129"],
    "sar_image.py": ["{tmp}", "129"],
    "fit_and_like.py": ["{tmp}", "257"],
    "refine_real_dem.py": ["{tmp}/refine.png", "4"],
    "bands_afbf.py": ["{tmp}", "129"],
    "fit_afbf.py": ["{tmp}", "257"],
    "conventions.py": ["{tmp}"],
    "erosion_presets.py": ["{tmp}", "129"],
    "landforms.py": ["{tmp}/landforms.png", "{tmp}/layers"],
    "periodic_world.py": ["{tmp}/periodic.png", "65", "{tmp}/periodic.glb"],
    "real_dem_like.py": ["{tmp}", "1"],
    "stream_versions.py": ["513"],
    "erosion_layers.py": ["{tmp}", "65"],
    "huge_world.py": ["{tmp}", "65"],
    "sar_geometry_figure.py": ["{tmp}"],
    "make_orbit_file.py": ["{tmp}"],
    "sar_orbit.py": ["{tmp}"],
    "two_regime_models.py": ["{tmp}", "129"],
}


def test_every_example_is_listed():
    scripts = {p.name for p in EXAMPLES.glob("*.py")}
    assert scripts == set(RUNS), "add new examples to RUNS"


@pytest.mark.parametrize("script", sorted(RUNS))
def test_example_runs(script, tmp_path):
    args = [a.format(tmp=tmp_path) for a in RUNS[script]]
    done = subprocess.run(
        [sys.executable, str(EXAMPLES / script), *args], cwd=tmp_path, capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr[-2000:]
