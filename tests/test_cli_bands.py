"""`generate bands` and `generate afbf`: the written terrain is the library's, every parameter is checked."""

from __future__ import annotations

import numpy as np
import pytest

import anisoterrain as at
from anisoterrain.cli import main
from anisoterrain.models.bands import AFBF, Bands, lattice_azimuth


def run(args):
    with pytest.raises(SystemExit) as done:
        main(args)
    return done.value.code


def test_bands_writes_the_library_field(tmp_path):
    from anisoterrain.io import read_dem

    out = tmp_path / "bands.npy"
    args = [
        "generate",
        "bands",
        "--hurst",
        "0.3,0.6,0.5",
        "--sigma",
        "1,2,0.5",
        "--azimuth",
        "0,2:1,90",
        "--size",
        "40x50",
        "--seed",
        "4",
        "-q",
        "-o",
        str(out),
    ]
    assert run(args) == 0
    model = Bands([0.3, 0.6, 0.5], sigma=[1, 2, 0.5], azimuth=[0, lattice_azimuth(2, 1), 90])
    expect = at.generate(model, (40, 50), seed=4).values
    got = read_dem(out)
    assert got.values.tobytes() == expect.tobytes()
    assert at.regenerate(got.attrs).values.tobytes() == expect.tobytes()


def test_afbf_shapes_by_name_and_json_are_one_model(tmp_path):
    from anisoterrain.io import read_dem

    named, as_json = tmp_path / "a.npy", tmp_path / "b.npy"
    common = ["--bands", "16", "--size", "33", "--seed", "2", "--method", "exact", "-q"]
    assert (
        run(["generate", "afbf", "--hurst", "step:inside=0.2,outside=0.7,center=0,width=45", *common, "-o", str(named)])
        == 0
    )
    assert (
        run(
            [
                "generate",
                "afbf",
                "--hurst",
                '{"shape": "step", "inside": 0.2, "outside": 0.7, "center": 0, "width": 45}',
                *common,
                "-o",
                str(as_json),
            ]
        )
        == 0
    )
    model = AFBF(hurst={"shape": "step", "inside": 0.2, "outside": 0.7, "center": 0, "width": 45}, bands=16)
    expect = at.generate(model, (33, 33), seed=2, method="exact").values
    assert read_dem(named).values.tobytes() == expect.tobytes()
    assert read_dem(as_json).values.tobytes() == expect.tobytes()


def test_afbf_table_shape_and_chunks(tmp_path):
    from anisoterrain.io import read_dem

    out = tmp_path / "t.zarr"
    hurst = "table:azimuth=0/60/120,value=0.3/0.5/0.7,kind=linear"
    assert (
        run(
            [
                "generate",
                "afbf",
                "--hurst",
                hurst,
                "--topothesy",
                "cosine:mean=1,amplitude=0.5,center=10",
                "--bands",
                "8",
                "--size",
                "64x48",
                "--chunk",
                "32",
                "--world-scale",
                "64",
                "-q",
                "-o",
                str(out),
            ]
        )
        == 0
    )
    model = AFBF(
        hurst={"shape": "table", "azimuth": [0, 60, 120], "value": [0.3, 0.5, 0.7], "kind": "linear"},
        topothesy={"shape": "cosine", "mean": 1, "amplitude": 0.5, "center": 10},
        bands=8,
    )
    expect = at.generate(model, (64, 48), seed=0, world_scale=64).values
    np.testing.assert_array_equal(read_dem(out).values, expect)


@pytest.mark.parametrize(
    "args, words",
    [
        (["bands", "--hurst", "0.3,0.6", "--sigma", "1"], ["--sigma", "one value per band (2"]),
        (["bands", "--hurst", "0.3,0.6", "--azimuth", "0"], ["--azimuth", "one direction per band (2"]),
        (["bands", "--hurst", "0.3,1.0", "--azimuth", "0,90"], ["--hurst", "(0, 1)"]),
        (["bands", "--hurst", "0,0.5", "--azimuth", "0,90"], ["--hurst", "(0, 1)"]),
        (["bands", "--hurst", "0.3,x"], ["--hurst", "list of numbers"]),
        (["bands", "--hurst", "0.3,0.6", "--sigma", "1,-2"], ["--sigma", "sigma must be"]),
        (["bands", "--hurst", "0.3,0.6", "--azimuth", "0,10"], ["--azimuth", "lattice direction", "P:Q"]),
        (["bands", "--hurst", "0.3,0.6", "--azimuth", "0,2:2"], ["--azimuth", "coprime"]),
        (["bands", "--hurst", "0.3,0.6", "--azimuth", "0,65:1"], ["--azimuth", "<= 64"]),
        (["bands", "--hurst", ",".join(["0.5"] * 2001)], ["--hurst", "at most 2000"]),
        (["afbf", "--hurst", "1.5"], ["--hurst", "(0, 1)"]),
        (["afbf", "--hurst", "spiral:a=1"], ["--hurst", "step, cosine"]),
        (["afbf", "--hurst", "step:inside=0.2,outside=0.7,width=45,eval=1"], ["--hurst", "step takes"]),
        (["afbf", "--hurst", "cosine:mean=0.5,amplitude=0.6"], ["--hurst", "mean - |amplitude|"]),
        (["afbf", "--hurst", "{bad json"], ["--hurst", "JSON"]),
        (["afbf", "--topothesy", "0"], ["--topothesy", "> 0 somewhere"]),
        (["afbf", "--bands", "0"], ["--bands", "1<=x<=2000"]),
        (["afbf", "--bands", "2001"], ["--bands", "1<=x<=2000"]),
    ],
)
def test_bad_parameters_are_one_line_errors(tmp_path, capsys, args, words):
    out = tmp_path / "x.npy"
    assert run(["generate", *args, "--size", "17", "-q", "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("anisoterrain: error:") and "\n" not in err
    for word in words:
        assert word in err, err
    assert not out.exists()


def test_default_directions_are_snapped_and_said(tmp_path, capsys):
    """Three bands default to 0, 60 and 120 degrees, which no lattice vector of components <= 64 hits: they are
    snapped to the nearest lattice directions, at most atan(1/64) / 2 = 0.45 degrees away, and stderr says so."""
    import math

    out = tmp_path / "three.tif"
    assert run(["generate", "bands", "--hurst", "0.5,0.5,0.5", "--size", "17", "-q", "-o", str(out)]) == 0
    stderr = capsys.readouterr().err
    assert "snapped to the lattice directions" in stderr and "15:26" in stderr
    assert math.degrees(math.atan2(26, 15)) - 60.0 < math.degrees(math.atan(1 / 64)) / 2
    assert out.exists()
