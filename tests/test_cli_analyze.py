"""``anisoterrain analyze``: the table, V and the verdict, JSON and plot outputs, errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

import anisoterrain as at
from anisoterrain.analysis import directional_hurst
from anisoterrain.cli import main
from anisoterrain.cli.analyze import parse_lags
from anisoterrain.io import write_dem


def run(args):
    with pytest.raises(SystemExit) as done:
        main([str(a) for a in args])
    return done.value.code


@pytest.fixture(scope="module")
def tif(tmp_path_factory):
    path = tmp_path_factory.mktemp("dem") / "cfbs.tif"
    write_dem(path, at.generate(at.CFBS(0.3, 0.6), 257, seed=2, method="exact"))
    return path


def test_table_json_and_plot(tif, tmp_path, capsys):
    out_json, out_png = tmp_path / "r.json", tmp_path / "polar.png"
    args = ["analyze", tif, "--json", out_json, "--plot", out_png, "--no-search", "--no-scales", "--no-axes"]
    assert run(args + ["--replicates", "0"]) == 0
    stdout = capsys.readouterr().out.splitlines()
    assert stdout[0].split() == ["azimuth", "H", "C", "D", "r^2", "lags"]
    expect = directional_hurst(tif)
    rows = [line.split() for line in stdout[1:25]]
    np.testing.assert_allclose([float(r[0]) for r in rows], np.arange(24) * 15.0)
    np.testing.assert_allclose([float(r[1]) for r in rows], expect.hurst, atol=5e-4)
    assert stdout[-1] == f"V = {expect.V:.3f} (threshold 0.5): " + ("anisotropic" if expect.V > 0.5 else "isotropic")
    record = json.loads(out_json.read_text())
    for key in ("azimuth_deg", "hurst", "C", "sigma", "D", "r2", "lags", "V", "threshold", "anisotropic"):
        assert key in record
    assert record["hurst"] == pytest.approx(expect.hurst.tolist())
    assert record["V"] == pytest.approx(expect.V) and record["threshold"] == 0.5
    assert record["anisotropic"] == (expect.V > 0.5)
    assert len(record["lags"]) == 24 and record["lags"][0] == pytest.approx(expect.lags[0].tolist())
    assert out_png.read_bytes()[:4] == b"\x89PNG"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["polar.png", "r.json"]  # no temporaries left


def test_options_reach_the_estimator(tif, tmp_path, capsys):
    out = tmp_path / "i.json"
    code = run(
        [
            "analyze",
            tif,
            "--directions",
            "8",
            "--mode",
            "interpolate",
            "--lags",
            "2:64:6",
            "--threshold",
            "0.2",
            "--json",
            out,
        ]
    )
    assert code == 0
    record = json.loads(out.read_text())
    expect = directional_hurst(tif, directions=8, mode="interpolate", lags=np.geomspace(2, 64, 6))
    assert record["mode"] == "interpolate" and len(record["hurst"]) == 8
    assert record["hurst"] == pytest.approx(expect.hurst.tolist())
    assert record["anisotropic"] == (expect.V > 0.2)
    assert "threshold 0.2" in capsys.readouterr().out


@pytest.mark.parametrize("moment", [1, 2])
def test_moment_reaches_the_estimator_the_scales_and_the_json(tif, tmp_path, capsys, moment):
    """--moment is the estimator's moment: the table, the JSON (which records it) and H by scale use it."""
    from anisoterrain.analysis import hurst_by_scale

    out = tmp_path / f"m{moment}.json"
    args = ["analyze", tif, "--directions", "8", "--moment", str(moment), "--json", out, "--no-search", "--no-axes"]
    assert run(args + ["--replicates", "0"]) == 0
    record = json.loads(out.read_text())
    expect = directional_hurst(tif, directions=8, moment=moment)
    assert record["moment"] == moment and record["hurst"] == pytest.approx(expect.hurst.tolist())
    scales = hurst_by_scale(tif, directions=12, moment=moment)
    assert record["scales"]["moment"] == moment
    assert record["scales"]["mean_abs"][0] == pytest.approx(scales.curve.mean_abs[0].tolist())
    report = capsys.readouterr().out
    assert ("madogram (moment 1)" in report) == (moment == 1) and ("E[df^2]" in report) == (moment == 2)


def test_npy_with_pixel_size(tmp_path, capsys):
    path = tmp_path / "a.npy"
    heights = at.generate(at.FBS(0.5), 129, seed=3, method="stein").values
    np.save(path, heights)
    assert run(["analyze", path, "--pixel-size", "2", "--directions", "4"]) == 0
    out = capsys.readouterr().out
    assert "lags 2 to 64 m (lattice mode)" in out  # 1 pixel to the floor of 32 pixels, in meters


def test_existing_outputs_need_force(tif, tmp_path, capsys):
    out = tmp_path / "r.json"
    out.write_text("keep")
    assert run(["analyze", tif, "--json", out]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--json" in err and "exists" in err
    assert out.read_text() == "keep"
    assert run(["analyze", tif, "--json", out, "--force", "--directions", "4"]) == 0
    assert json.loads(out.read_text())["azimuth_deg"] == [0.0, 90.0, 180.0, 270.0]


@pytest.mark.parametrize(
    "args, hint",
    [
        (["--lags", "1,2"], "--lags"),
        (["--lags", "a,b,c"], "--lags"),
        (["--lags", "8:2:5"], "--lags"),
        (["--lags", "2,4,8,100000"], "do not fit"),
        (["--directions", "0"], "--directions"),
        (["--mode", "fft"], "--mode"),
        (["--threshold", "-1"], "--threshold"),
        (["--plot", "x.unknownformat"], "--plot"),
    ],
)
def test_errors_are_one_line_and_status_2(tif, tmp_path, capsys, args, hint):
    args = [str(tmp_path / a) if a.startswith("x.") else a for a in args]
    assert run(["analyze", tif, *args]) == 2
    captured = capsys.readouterr()
    assert captured.err.startswith("anisoterrain: error:") and captured.err.count("\n") == 1
    assert hint in captured.err
    assert list(tmp_path.iterdir()) == []


def test_bad_dem_files(tmp_path, capsys):
    assert run(["analyze", tmp_path / "missing.tif"]) == 2
    assert "missing.tif" in capsys.readouterr().err
    nan = tmp_path / "nan.npy"
    np.save(nan, np.full((40, 40), np.nan))
    assert run(["analyze", nan]) == 2
    assert "no finite height" in capsys.readouterr().err
    small = tmp_path / "small.npy"
    np.save(small, np.arange(36.0).reshape(6, 6))
    assert run(["analyze", small]) == 2
    assert "too small for the lags" in capsys.readouterr().err


def test_parse_lags():
    assert parse_lags(None) is None
    assert parse_lags("1, 2,4") == [1.0, 2.0, 4.0]
    assert parse_lags("1:100:3") == pytest.approx([1.0, 10.0, 100.0])


def test_help_lists_examples(capsys):
    assert run(["analyze", "--help"]) == 0
    out = capsys.readouterr().out
    assert "anisoterrain analyze dem3.tif --plot polar.png" in out


def test_corrupt_file_is_one_line(tmp_path, capsys):
    from anisoterrain.cli import main

    bad = tmp_path / "bad.tif"
    bad.write_text("not a tiff")
    with pytest.raises(SystemExit) as done:
        main(["analyze", str(bad)])
    assert done.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "bad.tif" in err[0]


def test_failed_plot_leaves_no_json(tmp_path, monkeypatch):
    from anisoterrain.viz import plot

    dem = tmp_path / "d.npy"
    write_dem(dem, at.generate(at.FBS(0.5), 129, seed=0))

    def broken(*args, **kwargs):
        raise ValueError("plotting failed")

    monkeypatch.setattr(plot, "polar_hurst", broken)
    with pytest.raises(ValueError, match="plotting failed"):  # a bug, not a bad value: it keeps its traceback
        main(["analyze", str(dem), "--json", str(tmp_path / "a.json"), "--plot", str(tmp_path / "a.png")])
    assert not (tmp_path / "a.json").exists() and not (tmp_path / "a.png").exists()


def test_default_report_has_the_fine_search_bands_and_break(tif, tmp_path, capsys):
    from anisoterrain.analysis import dominant_direction

    out_json, scales = tmp_path / "r.json", tmp_path / "scales.png"
    assert run(["analyze", tif, "--json", out_json, "--scale-plot", scales, "--replicates", "20"]) == 0
    out = capsys.readouterr().out
    d = dominant_direction(tif)
    assert f"largest H at azimuth {d.azimuth:.1f} deg, bearing {d.bearing:.1f} deg" in out
    assert f"V = {d.V:.3f}; ridge direction" in out
    assert "H by octave band of lag" in out and "scale break" in out
    record = json.loads(out_json.read_text())
    assert record["dominant_direction"]["V"] == pytest.approx(d.V)
    assert record["verdict"] == record["summary"]["verdict"]
    assert "band_hurst" in record["scales"]
    assert scales.read_bytes()[:4] == b"\x89PNG"


def test_one_verdict_from_the_interval_of_v(tif, tmp_path, capsys):
    """The summary: intervals on H and V, the principal axis, octave rows, and one verdict (the last
    line) that follows V's interval against the threshold; the same seed gives the same numbers."""
    outs = [tmp_path / "a.json", tmp_path / "b.json"]
    for out in outs:
        assert (
            run(["analyze", tif, "--json", out, "--replicates", "20", "--no-search", "--no-scales", "--no-axes"]) == 0
        )
    lines = capsys.readouterr().out.splitlines()
    summary = json.loads(outs[0].read_text())["summary"]
    assert json.loads(outs[1].read_text())["summary"] == summary
    lo, hi = summary["V_ci"]
    expect = "anisotropic" if lo > 0.5 else "isotropic" if hi <= 0.5 else "undetermined"
    assert summary["verdict"] == expect and lines[-1].startswith(f"verdict: {expect} (V = ")
    assert len(summary["hurst_ci"]) == 24 and all(a <= b for a, b in summary["hurst_ci"])
    assert 0 <= summary["axis_azimuth_deg"] < 180 and summary["octaves"] and summary["replicates"] == 20
    assert any(line.startswith("principal axis (ridge direction") for line in lines)
    assert run(["analyze", tif, "--replicates", "5"]) == 2
    assert "--replicates" in capsys.readouterr().err


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda: np.full((64, 64), 3.0), "no relief"),
        (lambda: np.where(np.arange(64)[None, :] < 40, 3.0, np.nan) * np.ones((64, 1)), "no relief"),
    ],
)
def test_degenerate_dems_are_one_line_errors(tmp_path, capsys, make, message):
    path = tmp_path / "flat.npy"
    np.save(path, make())
    assert run(["analyze", path]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err


def test_directions_are_bounded(tif, capsys):
    assert run(["analyze", tif, "--directions", "1000000"]) == 2
    assert "3600" in capsys.readouterr().err


def test_rotated_cfbs_axes_come_from_the_fit(tmp_path, capsys):
    """The smooth axis of a rotated CFBS is about a degree wide in H(theta); the fitted model names it."""
    import re

    path = tmp_path / "rotated.tif"
    write_dem(path, at.generate(at.CFBS(0.3, 0.7, azimuth=30.0), 513, seed=4, method="exact"))
    assert run(["analyze", path, "--no-scales"]) == 0
    line = next(x for x in capsys.readouterr().out.splitlines() if x.startswith("axes of the fitted CFBS"))
    rough, smooth = (float(v) for v in re.findall(r"azimuth ([0-9.]+) deg", line))
    assert abs(rough - 30.0) < 3.0 and abs(smooth - 120.0) < 3.0, line


def test_white_noise_is_undetermined_not_anisotropic(tmp_path, capsys):
    noise = tmp_path / "noise.npy"
    np.save(noise, np.asarray(at.generate(at.FBS(0.5), 129, seed=1).values) * 0 + _white(129))
    assert run(["analyze", noise, "--no-scales", "--no-axes", "--replicates", "20", "--bootstrap", "block"]) == 0
    out = capsys.readouterr().out
    assert "undetermined" in out and "anisotropic" not in out and "not meaningful" in out


def _white(n):
    """Independent normals per pixel (the project's counter-based draws): H is 0 in every direction."""
    from anisoterrain._shared import _core

    return np.asarray(_core.normals(1, 7, (0, 0, n, n), 1))[..., 0]
