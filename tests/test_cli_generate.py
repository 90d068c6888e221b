"""The `generate` command end to end: every format read back, one-line errors, no leftovers."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import anisoterrain as at
from anisoterrain.cli import main


def run(args):
    with pytest.raises(SystemExit) as done:
        main(args)
    return done.value.code


@pytest.mark.parametrize("ext", ["tif", "npy", "png", "nc", "zarr", "hdr", "r16"])
def test_formats_read_back(tmp_path, ext):
    from anisoterrain.io import read_dem

    out = tmp_path / f"dem.{ext}"
    code = run(
        [
            "generate",
            "cfbs",
            "--hx",
            "0.3",
            "--hy",
            "0.6",
            "--rho",
            "0.8",
            "--size",
            "40x50",
            "--seed",
            "3",
            "--relief",
            "100",
            "-q",
            "-o",
            str(out),
        ]
    )
    assert code == 0
    expect = at.generate(at.CFBS(0.3, 0.6, rho=0.8), (40, 50), seed=3, relief=100.0).values
    got = read_dem(out)
    assert got.shape == (40, 50)
    # 16-bit formats quantise to relief / 65535; float formats are exact.
    tol = 100.0 / 65535 if ext in ("png", "r16") else 0.0
    np.testing.assert_allclose(got.values, expect, atol=tol + 1e-6)
    np.testing.assert_allclose(np.diff(got.x.values), 2.0)


def test_fbs_every_net_and_tags(tmp_path):
    from anisoterrain.io import read_dem

    for net in ("triangle", "quad", "diamond-square"):
        out = tmp_path / f"{net}.tif"
        assert (
            run(
                [
                    "generate",
                    "fbs",
                    "--hurst",
                    "0.35",
                    "--net",
                    net,
                    "--size",
                    "33",
                    "--seed",
                    "1",
                    "--pixel-size",
                    "5",
                    "-q",
                    "-o",
                    str(out),
                ]
            )
            == 0
        )
        dem = read_dem(out)
        assert dem.attrs["net"] == net
        assert at.regenerate(dem.attrs).values.tobytes() == dem.values.tobytes()


def test_refuses_to_overwrite_without_force(tmp_path, capsys):
    out = tmp_path / "a.npy"
    assert run(["generate", "fbs", "--hurst", "0.5", "--size", "9", "-q", "-o", str(out)]) == 0
    before = out.read_bytes()
    assert run(["generate", "fbs", "--hurst", "0.5", "--size", "9", "--seed", "2", "-q", "-o", str(out)]) == 2
    assert "--force" in capsys.readouterr().err
    assert out.read_bytes() == before
    assert (
        run(["generate", "fbs", "--hurst", "0.5", "--size", "9", "--seed", "2", "--force", "-q", "-o", str(out)]) == 0
    )
    assert out.read_bytes() != before


@pytest.mark.parametrize(
    "args, option",
    [
        (["fbs", "--hurst", "1.5"], "--hurst"),
        (["fbs", "--hurst", "0.5", "--sigma", "0"], "--sigma"),
        (["cfbs", "--hx", "0.3", "--hy", "0.6", "--p", "2"], "--p"),
        (["cfbs", "--hx", "0.3", "--hy", "0.6", "--rho", "1.5"], "--rho"),
        (["fbs", "--hurst", "0.5", "--size", "abc"], "--size"),
        (["fbs", "--hurst", "0.5", "--pixel-size", "-2"], "--pixel-size"),
        (["fbs", "--hurst", "0.5", "--relief", "0"], "--relief"),
        (["fbs", "--hurst", "0.5", "--net", "hex"], "--net"),
        (["fbs", "--hurst", "0.5", "--seed", "-1"], "--seed"),
        (["fbs", "--hurst", "0.5", "--origin", "1;2"], "--origin"),
        (["cfbs", "--hx", "0.3", "--hy", "0.6", "--rho", "0.5", "--method", "exact"], "rho"),
    ],
)
def test_bad_options_one_line_exit_2_no_file(tmp_path, capsys, args, option):
    out = tmp_path / "x.tif"
    assert run(["generate", *args, "-q", "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and option in err[0] and "Traceback" not in err[0]
    assert list(tmp_path.iterdir()) == []


def test_unknown_extension(tmp_path, capsys):
    assert run(["generate", "fbs", "--hurst", "0.5", "-q", "-o", str(tmp_path / "x.xyz")]) == 2
    assert ".tif" in capsys.readouterr().err


def test_chunked_zarr_equals_in_memory(tmp_path):
    from anisoterrain.io import read_dem

    out = tmp_path / "big.zarr"
    assert (
        run(
            [
                "generate",
                "fbs",
                "--hurst",
                "0.5",
                "--size",
                "300x257",
                "--chunk",
                "64",
                "--seed",
                "7",
                "-q",
                "-o",
                str(out),
            ]
        )
        == 0
    )
    np.testing.assert_array_equal(read_dem(out).values, at.generate(at.FBS(0.5), (300, 257), seed=7).values)


def test_chunked_geotiff_equals_in_memory(tmp_path):
    from anisoterrain.io import read_dem

    out = tmp_path / "big.tif"
    assert (
        run(
            [
                "generate",
                "cfbs",
                "--hx",
                "0.3",
                "--hy",
                "0.6",
                "--size",
                "300x257",
                "--chunk",
                "128",
                "-q",
                "-o",
                str(out),
            ]
        )
        == 0
    )
    np.testing.assert_array_equal(read_dem(out).values, at.generate(at.CFBS(0.3, 0.6), (300, 257), seed=0).values)


def test_console_script_help():
    done = subprocess.run(
        [sys.executable, "-c", "from anisoterrain.cli import main; main(['--help'])"], capture_output=True, text=True
    )
    assert done.returncode == 0
    for command in ("generate", "reproduce", "tiles"):
        assert command in done.stdout


@pytest.mark.slow
def test_chunked_on_an_existing_cluster_by_address(tmp_path):
    distributed = pytest.importorskip("distributed")
    from anisoterrain.io import read_dem

    out = tmp_path / "cluster.zarr"
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        args = ["generate", "fbs", "--hurst", "0.6", "--size", "260x300", "--chunk", "128", "--seed", "4"]
        assert run([*args, "--address", cluster.scheduler_address, "-q", "-o", str(out)]) == 0
        with distributed.Client(cluster) as client:
            # The work ran on the cluster's workers, not in this process.
            assert client.run_on_scheduler(lambda dask_scheduler: len(dask_scheduler.task_prefixes)) > 0
    np.testing.assert_array_equal(read_dem(out).values, at.generate(at.FBS(0.6), (260, 300), seed=4).values)


def test_mesh_decimate(tmp_path, capsys):
    out = tmp_path / "m.obj"
    assert run(["generate", "fbs", "--hurst", "0.5", "--size", "33", "--decimate", "4", "-q", "-o", str(out)]) == 0
    vertices = [line for line in out.read_text().splitlines() if line.startswith("v ")]
    assert len(vertices) == 9 * 9  # every 4th of 33 points per side, the last kept
    assert run(["generate", "fbs", "--hurst", "0.5", "--decimate", "2", "-q", "-o", str(tmp_path / "x.tif")]) == 2
    assert "--decimate" in capsys.readouterr().err


def test_refuses_a_job_that_would_not_fit_in_memory(tmp_path, capsys, monkeypatch):
    import importlib

    gen = importlib.import_module("anisoterrain._validate")
    # 1000^2 float32 is 4 MB: generating and writing a raster (x2.3) fits in 85 % of 12 MiB;
    # a mesh (x17.3) does not.
    monkeypatch.setattr(gen, "memory_limits", lambda *root: [("the memory available now", 12 * 2**20)])
    assert run(["generate", "fbs", "--hurst", "0.5", "--size", "1000", "-q", "-o", str(tmp_path / "m.obj")]) == 2
    err = capsys.readouterr().err
    assert "--chunk" in err and len(err.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == []
    assert run(["generate", "fbs", "--hurst", "0.5", "--size", "1000", "-q", "-o", str(tmp_path / "m.npy")]) == 0


@pytest.mark.slow
def test_unreachable_scheduler_is_one_line(tmp_path, capsys):
    code = run(
        [
            "generate",
            "fbs",
            "--hurst",
            "0.5",
            "--size",
            "64",
            "--chunk",
            "32",
            "--address",
            "tcp://127.0.0.1:9",
            "-q",
            "-o",
            str(tmp_path / "x.zarr"),
        ]
    )
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--address" in err[0]
    assert list(tmp_path.iterdir()) == []


def test_missing_optional_package_is_one_line(tmp_path, capsys, monkeypatch):
    import builtins

    real_import = builtins.__import__

    def no_zarr(name, *args, **kwargs):
        if name == "zarr" or name.startswith("zarr."):
            raise ModuleNotFoundError("No module named 'zarr'", name="zarr")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_zarr)
    assert run(["generate", "fbs", "--hurst", "0.5", "--size", "16", "-q", "-o", str(tmp_path / "x.zarr")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "zarr" in err[0]
