"""`anisoterrain reproduce` end to end at a small size."""

from __future__ import annotations

import json

import pytest

from anisoterrain.cli import main


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    with pytest.raises(SystemExit) as done:
        main(["reproduce", "--out", str(out), "--seeds", "3", "--size", "257", "--quiet"])
    assert done.value.code == 0
    return out, json.loads((out / "results.json").read_text())


def test_files_exist(run):
    out, _ = run
    for name in ("DEM1", "DEM2", "DEM3", "DEM4"):
        assert (out / f"{name}.tif").stat().st_size > 0
        for suffix in ("heightmap", "polar_H", "polar_C"):
            assert (out / f"{name}_{suffix}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    report = (out / "report.md").read_text()
    assert "| DEM3 |" in report and "Discussion" in report
    page = (out / "report.html").read_text()
    assert "data:image/png;base64," in page and "<table>" in page


def test_report_links_a_3d_view_of_each_paper_dem(run):
    out, _ = run
    report = (out / "report.md").read_text()
    for name in ("DEM1", "DEM2", "DEM3", "DEM4"):
        assert f"`{name}_view.html` beside this report" in report
        view = (out / f"{name}_view.html").read_text(encoding="utf-8")
        # The page is the viewer's (its bundled script) and carries the DEM's measured H(theta).
        assert view.startswith("<!DOCTYPE html>") and "three" in view.lower()
        assert f"{name}:" in view and '"analysis":null' not in view and '"analysis"' in view


def test_results_schema_and_verdicts(run):
    _, results = run
    ex = results["experiments"]
    for name in ("DEM1", "DEM2", "DEM3", "DEM4"):
        block = ex[name]
        for key in ("V_mean", "V_sd", "V_p05", "V_p95", "V_predicted", "V_paper", "H_mean", "H_sd", "lags_m", "model"):
            assert key in block
        assert len(block["H_mean"]) == 24 and block["seeds"] == 3
        assert block["V_p05"] <= block["V_mean"] <= block["V_p95"]
    # The paper's verdicts: DEM1/DEM2 isotropic, DEM3/DEM4 anisotropic.
    assert not ex["DEM1"]["anisotropic"] and not ex["DEM2"]["anisotropic"]
    assert ex["DEM3"]["anisotropic"] and ex["DEM4"]["anisotropic"]
    # FBS predictions are exactly isotropic; the comparisons are there.
    assert ex["DEM1"]["V_predicted"] == pytest.approx(0.0, abs=1e-9)
    for extra in ("DEM1-quad", "DEM1-diamond-square", "DEM1-stein", "DEM3-rho0", "DEM3-exact"):
        assert extra in ex


def test_reported_V_matches_a_fresh_analysis_of_the_written_geotiffs(run):
    from anisoterrain.analysis import anisotropy_index, directional_hurst
    from anisoterrain.io import read_dem

    out, results = run
    for name in ("DEM1", "DEM2", "DEM3", "DEM4"):
        # the reproduction's estimator: the paper's eq 6, the madogram (moment 1)
        fresh = directional_hurst(read_dem(out / f"{name}.tif"), directions=24, moment=1)
        # The GeoTIFF holds seed 0's terrain (float32, lossless), so its V is seed 0's.
        assert anisotropy_index(fresh.hurst) == pytest.approx(results["experiments"][name]["V_seeds"][0], abs=1e-9)


@pytest.mark.parametrize(
    "args, option",
    [(["--seeds", "0"], "--seeds"), (["--size", "10"], "--size"), (["--pixel-size", "0"], "--pixel-size")],
)
def test_bad_options(tmp_path, capsys, args, option):
    with pytest.raises(SystemExit) as done:
        main(["reproduce", "--out", str(tmp_path / "x"), *args])
    assert done.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and option in err[0]


def test_refuses_to_overwrite_any_output_without_force(tmp_path, capsys):
    out = tmp_path / "paper"
    out.mkdir()
    (out / "DEM2_polar_C.png").write_bytes(b"mine")
    with pytest.raises(SystemExit) as done:
        main(["reproduce", "--out", str(out), "--seeds", "1", "--size", "129", "--quiet", "--no-compare"])
    assert done.value.code == 2
    assert "DEM2_polar_C.png" in capsys.readouterr().err
    assert sorted(p.name for p in out.iterdir()) == ["DEM2_polar_C.png"]
    assert (out / "DEM2_polar_C.png").read_bytes() == b"mine"
