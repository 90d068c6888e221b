"""anisoterrain.refine: coherence with the coarse cells, NaN, windows and chunks as crops, the
sub-cell roughness, the real-DEM validation against bilinear and bicubic, bad input, the CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest
import xarray as xr

import anisoterrain as at
from anisoterrain.refine import block_mean, refine_from_attrs, subgrid_model
from anisoterrain.refine.histopolation import apply_axis, extend, weights


def _coarse(size=24, seed=1, pixel=30.0):
    dem = at.generate(at.FBS(0.5, sigma=40.0), size, seed=seed, pixel_size=pixel, dtype="float64")
    return dem + 500.0  # a real DEM's offset: the tolerances are relative to the heights


# --- the operators ------------------------------------------------------------------------------


@pytest.mark.parametrize("factor", [2, 3, 4, 8])
def test_mean_weights_keep_block_means_and_reproduce_cubics(factor):
    w = weights("mean", factor)
    assert np.allclose(w.mean(axis=0), [0, 0, 1, 0, 0], atol=1e-15)
    # Cell means of x^3 over [i, i + 1] must give the sub-cell means of x^3 (exact integrals).
    primitive = lambda x: x**4 / 4
    i = 7
    cells = np.array([primitive(i + k + 1) - primitive(i + k) for k in range(-2, 3)])
    edges = i + np.arange(factor + 1) / factor
    assert np.allclose(w @ cells, np.diff(primitive(edges)) * factor, rtol=1e-12)


@pytest.mark.parametrize("factor", [2, 5])
def test_point_weights_keep_nodes_and_reproduce_quadratics(factor):
    w = weights("point", factor)
    assert w[0].tolist() == [0.0, 0.0, 1.0, 0.0, 0.0]
    i = 4
    nodes = np.array([(i + k) ** 2 for k in range(-2, 3)], dtype=float)
    assert np.allclose(w @ nodes, (i + np.arange(factor) / factor) ** 2, rtol=1e-12)


@pytest.mark.parametrize("condition", ["mean", "point"])
def test_planes_are_reproduced_up_to_the_border(condition):
    """Linear extrapolation at the edges: a plane stays a plane in the border cells (no ring)."""
    f, rows, cols = 4, 6, 7
    r, c = np.mgrid[0:rows, 0:cols].astype(float)
    plane = lambda y, x: 3.0 + 0.7 * x - 1.3 * y
    coarse = plane(r + 0.5, c + 0.5) if condition == "mean" else plane(r, c)
    w = weights(condition, f)
    fine = apply_axis(apply_axis(extend(extend(coarse, 1, 2, 2), 0, 2, 2), 1, w), 0, w)
    fr, fc = np.mgrid[0 : rows * f, 0 : cols * f].astype(float)
    expected = plane((fr + 0.5) / f, (fc + 0.5) / f) if condition == "mean" else plane(fr / f, fc / f)
    assert np.allclose(fine, expected, atol=1e-12)


# --- coherence --------------------------------------------------------------------------------


@pytest.mark.parametrize("factor", [2, 4, 5])
def test_block_means_equal_the_coarse_cells_float64(factor):
    coarse = _coarse()
    fine = at.refine(coarse, factor, seed=3, dtype="float64")
    assert fine.shape == (24 * factor, 24 * factor)
    relief = float(coarse.max() - coarse.min())
    assert np.abs(block_mean(fine.values, factor) - coarse.values).max() <= 1e-9 * relief


def test_block_means_float32_to_the_type_precision():
    coarse = _coarse()
    fine = at.refine(coarse, 4, seed=3)
    assert fine.dtype == np.float32
    # Each sample is rounded by at most eps/2 of its magnitude, so is their mean.
    bound = np.finfo(np.float32).eps / 2 * float(np.abs(fine.values).max()) * 1.01
    assert np.abs(block_mean(fine.values, 4) - coarse.values).max() <= bound


def test_point_condition_keeps_the_nodes():
    coarse = _coarse(17)
    fine = at.refine(coarse, 4, seed=3, condition="point", dtype="float64")
    assert fine.shape == (65, 65)
    assert np.abs(fine.values[::4, ::4] - coarse.values).max() <= 1e-12 * float(np.abs(coarse).max())
    assert np.allclose(fine.x.values[::4], coarse.x.values) and np.allclose(fine.y.values[::4], coarse.y.values)


def test_the_detail_is_not_noise_added_and_varies_within_blocks():
    coarse = _coarse()
    fine = at.refine(coarse, 4, seed=3, dtype="float64").values
    smooth = np.kron(coarse.values, np.ones((4, 4)))
    within = fine - smooth
    assert within.std() > 0.01 * float(coarse.std())
    other = at.refine(coarse, 4, seed=4, dtype="float64").values
    assert not np.allclose(fine, other)
    assert np.abs(block_mean(other, 4) - coarse.values).max() < 1e-9 * float(np.abs(coarse).max())


def test_no_seam_at_block_edges():
    """The increment across a block edge is distributed like one inside a block.

    With a block-constant correction the increments across the edges would carry the jumps
    between neighbouring corrections; here the correction is C1 (its slope is continuous), so
    their mean square must match the mean square of the increments inside the blocks within the
    sampling spread of the field (about 10 % over these 4 x 96 x 23 pairs)."""
    flat = xr.DataArray(np.zeros((48, 48)), dims=("y", "x"), attrs={"pixel_size": 30.0})
    fine = at.refine(flat, 4, seed=5, model=at.FBS(0.7, 10.0), dtype="float64").values
    d = np.diff(fine, axis=1) ** 2  # d[:, k] is the increment between columns k and k + 1
    across = d[:, 3::4].mean()
    inside = np.delete(d, np.s_[3::4], axis=1).mean()
    assert 0.75 < across / inside < 1.33


# --- NaN, windows, chunks ---------------------------------------------------------------------------


@pytest.mark.parametrize("condition", ["mean", "point"])
def test_a_missing_cell_is_missing_in_its_block_only(condition):
    coarse = _coarse(20)
    holed = coarse.copy()
    holed[7, 11] = np.nan
    holed[0, 0] = np.nan  # a corner too
    fine = at.refine(holed, 4, seed=3, condition=condition, dtype="float64").values
    missing = ~np.isfinite(fine)
    if condition == "mean":
        expected = np.kron(~np.isfinite(holed.values), np.ones((4, 4), dtype=bool))
        assert (missing == expected).all()
        ok = np.isfinite(holed.values)
        assert np.abs(block_mean(fine, 4)[ok] - holed.values[ok]).max() < 1e-9 * 1000
    else:
        assert missing.sum() == 4 * 4 + 2 * 2  # a node's neighbourhood, a quarter of it at the corner
        assert np.isnan(fine[28, 44]) and np.isnan(fine[0, 0])
        keep = np.isfinite(holed.values)
        assert np.abs(fine[::4, ::4][keep] - holed.values[keep]).max() < 1e-9


@pytest.mark.parametrize("condition", ["mean", "point"])
def test_a_window_computed_alone_equals_the_same_part_of_the_whole(condition):
    coarse = _coarse(20)
    whole = at.refine(coarse, 4, seed=9, condition=condition)
    rows, cols = whole.shape
    for window in [
        (0, 0, 9, 13),
        (5, 3, 30, 17),
        (rows - 11, cols - 6, 11, 6),
        (37, 0, 2, cols),
        (0, cols - 1, rows, 1),
    ]:
        part = at.refine(coarse, 4, seed=9, condition=condition, window=window)
        r, c, h, w = window
        assert (part.values == whole.values[r : r + h, c : c + w]).all(), window
        assert np.array_equal(part.x.values, whole.x.values[c : c + w])
        assert np.array_equal(part.y.values, whole.y.values[r : r + h])


@pytest.mark.parametrize("scheduler", ["threads", "synchronous"])
def test_chunked_on_dask_gives_the_same_bits(scheduler):
    coarse = _coarse(20)
    holed = coarse.copy()
    holed[3, 4] = np.nan
    whole = at.refine(holed, 4, seed=9)
    lazy = at.refine_dask(holed, 4, chunks=(23, 37), seed=9)
    assert lazy.chunks is not None
    got = lazy.compute(scheduler=scheduler)
    assert np.array_equal(got.values, whole.values, equal_nan=True)
    assert got.attrs == whole.attrs


def test_bands_of_the_in_memory_path_are_windows(monkeypatch):
    import sys

    refine_module = sys.modules["anisoterrain.refine"]  # the attribute is the function

    coarse = _coarse(20)
    whole = at.refine(coarse, 4, seed=2)
    monkeypatch.setattr(refine_module, "BAND_POINTS", 80 * 7)
    banded = at.refine(coarse, 4, seed=2)
    assert np.array_equal(banded.values, whole.values)


# --- geometry and attrs ------------------------------------------------------------------------------


def _geographic(heights, step=1 / 1200, lat0=36.7, lon0=-84.4):
    rows, cols = heights.shape
    return xr.DataArray(
        heights,
        dims=("y", "x"),
        coords={"y": lat0 - (np.arange(rows) + 0.5) * step, "x": lon0 + (np.arange(cols) + 0.5) * step},
        attrs={"crs": "EPSG:4326"},
    )


def test_same_bounds_crs_and_orientation():
    coarse = _geographic(_coarse(16).values)
    fine = at.refine(coarse, 4, seed=1)
    assert fine.attrs["crs"] == "EPSG:4326"
    step, fstep = coarse.x.values[1] - coarse.x.values[0], fine.x.values[1] - fine.x.values[0]
    assert np.isclose(fstep, step / 4)
    assert np.isclose(fine.x.values[0] - fstep / 2, coarse.x.values[0] - step / 2)
    assert np.isclose(fine.x.values[-1] + fstep / 2, coarse.x.values[-1] + step / 2)
    assert fine.y.values[0] > fine.y.values[-1]  # north-up as the input
    assert np.isclose(
        fine.y.values[0] - (fine.y.values[1] - fine.y.values[0]) / 2,
        coarse.y.values[0] - (coarse.y.values[1] - coarse.y.values[0]) / 2,
    )


def test_the_model_source_is_recorded_and_refine_from_attrs_repeats_it():
    coarse = _coarse(20)
    default = at.refine(coarse, 4, seed=1)
    given_h = at.refine(coarse, 4, seed=1, subgrid_hurst=0.8)
    given_m = at.refine(coarse, 4, seed=1, model=at.CFBS(0.4, 0.8, 5.0, 5.0), reference_length=100.0)
    assert [d.attrs["refine_model_source"] for d in (default, given_h, given_m)] == [
        "default",
        "subgrid_hurst",
        "model",
    ]
    assert json.loads(given_h.attrs["model_params"])["hurst"] == 0.8
    assert json.loads(given_m.attrs["model_params"])["model"] == "CFBS"
    for dem in (default, given_h, given_m):
        again = refine_from_attrs(coarse, dem.attrs)
        assert np.array_equal(again.values, dem.values) and again.attrs == dem.attrs
    part = refine_from_attrs(coarse, default.attrs, window=(10, 20, 5, 7))
    assert np.array_equal(part.values, default.values[10:15, 20:27])
    with pytest.raises(ValueError, match="sha256"):
        refine_from_attrs(coarse + 1.0, default.attrs)


def test_an_anisotropic_model_refines_along_its_axes():
    """CFBS(hx=0.3, hy=0.9), equal sigmas, L = 4 fine pixels: at one fine pixel the detail's
    increment variance along x exceeds that along y by (1/4)^0.6 / (1/4)^1.8 = 4^1.2 = 5.3."""
    flat = xr.DataArray(np.zeros((40, 40)), dims=("y", "x"), attrs={"pixel_size": 4.0})
    fine = at.refine(flat, 4, seed=2, model=at.CFBS(0.3, 0.9, 1.0, 1.0), reference_length=4.0, dtype="float64").values
    vx = np.mean(np.diff(fine, axis=1) ** 2)
    vy = np.mean(np.diff(fine, axis=0) ** 2)
    assert vx / vy > 2.5


def test_default_roughness_is_smoother_than_the_coarse_cells():
    coarse = _coarse(40)
    chosen = subgrid_model(coarse, 4)
    assert chosen.source == "default"
    assert chosen.model.hurst > chosen.coarse_hurst
    assert chosen.model.hurst <= 0.95
    # A rougher terrain gets a rougher detail.
    rough = at.generate(at.FBS(0.2, sigma=40.0), 40, seed=1, pixel_size=30.0, dtype="float64", method="stein")
    assert subgrid_model(rough, 4).model.hurst < chosen.model.hurst


# --- validation on a real DEM ------------------------------------------------------------------------


def _jacksboro():
    from matplotlib import cbook

    data = cbook.get_sample_data("jacksboro_fault_dem.npz")
    return _geographic(
        data["elevation"].astype(float)[:344, :400], float(data["dx"]), float(data["ymin"]), float(data["xmin"])
    )


def _slopes(heights, px, py):
    gy, gx = np.gradient(heights, py, px)
    s = np.degrees(np.arctan(np.hypot(gx, gy)))
    return np.array([s.mean(), np.median(s), np.percentile(s, 90)])


@pytest.mark.parametrize("factor", [4, 8])
def test_real_dem_slopes_are_far_closer_than_bicubic(factor):
    from scipy import ndimage

    from anisoterrain.grid import as_grid

    original = _jacksboro()
    px, py = as_grid(original).pixel_size
    truth = original.values
    coarse = original.coarsen(y=factor, x=factor).mean()
    fine = at.refine(coarse, factor, seed=1, dtype="float64").values
    bicubic = ndimage.zoom(coarse.values, factor, order=3, grid_mode=True, mode="nearest")
    relief = float(np.ptp(truth))
    assert np.abs(block_mean(fine, factor) - coarse.values).max() <= 1e-9 * relief
    target = _slopes(truth, px, py)
    refined_error = np.abs(_slopes(fine, px, py) - target)
    bicubic_error = np.abs(_slopes(bicubic, px, py) - target)
    assert (refined_error < 0.6 * bicubic_error).all(), (refined_error, bicubic_error)

    # The variogram at sub-cell lags (1 .. F/2 fine pixels, along x): closer to the original's
    # in log than bicubic's.
    def vario(h, lag):
        return np.mean((h[:, lag:] - h[:, :-lag]) ** 2)

    for lag in (1, factor // 2):
        t, r, b = (np.log(vario(h, lag)) for h in (truth, fine, bicubic))
        assert abs(r - t) < abs(b - t)


# --- bad input ------------------------------------------------------------------------------------------


@pytest.mark.parametrize("factor", [1, 0, 2.5, "4", True])
def test_bad_factor(factor):
    with pytest.raises(ValueError, match="factor must be an integer >= 2"):
        at.refine(_coarse(8), factor, seed=1)


def test_bad_inputs():
    coarse = _coarse(8)
    with pytest.raises(ValueError, match="pixel_size is required"):
        at.refine(np.zeros((8, 8)) + np.arange(8), 2, seed=1)
    assert at.refine(np.arange(64.0).reshape(8, 8), 2, seed=1, pixel_size=30.0).shape == (16, 16)
    mirrored = coarse.isel(x=slice(None, None, -1))
    with pytest.raises(ValueError, match="x increasing"):
        at.refine(mirrored, 2, seed=1)
    with pytest.raises(ValueError, match="model must be"):
        at.refine(coarse, 2, seed=1, model="fbs")
    with pytest.raises(ValueError, match="subgrid_hurst must be None"):
        at.refine(coarse, 2, seed=1, model=at.FBS(0.5), subgrid_hurst=0.5)
    with pytest.raises(ValueError, match="subgrid_hurst must be"):
        at.refine(coarse, 2, seed=1, subgrid_hurst=1.2)
    with pytest.raises(ValueError, match="condition must be"):
        at.refine(coarse, 2, seed=1, condition="median")
    with pytest.raises(ValueError, match="window must lie inside"):
        at.refine(coarse, 2, seed=1, window=(0, 0, 17, 4))
    with pytest.raises(ValueError, match="seed"):
        at.refine(coarse, 2, seed=-1)
    with pytest.raises(ValueError, match="at least 5 x 5"):
        at.refine(_coarse(4), 2, seed=1)
    assert at.refine(_coarse(4), 2, seed=1, model=at.FBS(0.5)).shape == (8, 8)


# --- the command line -------------------------------------------------------------------------------


def _run(args):
    from anisoterrain.cli import main

    with pytest.raises(SystemExit) as done:
        main([str(a) for a in args])
    return done.value.code


@pytest.fixture
def coarse_tif(tmp_path):
    from anisoterrain.io import write_dem

    path = tmp_path / "coarse.tif"
    write_dem(path, _coarse(24), crs="EPSG:32633")
    return path


def test_cli_refines_in_memory_and_chunked_to_the_same_bits(tmp_path, coarse_tif, capsys):
    from anisoterrain.io import read_dem

    memory, tiff, zarr = tmp_path / "fine.tif", tmp_path / "chunked.tif", tmp_path / "chunked.zarr"
    assert _run(["refine", coarse_tif, "--factor", 4, "--seed", 5, "-o", memory]) == 0
    assert "from default" in capsys.readouterr().err
    assert _run(["refine", coarse_tif, "--factor", 4, "--seed", 5, "--chunk", 40, "-q", "-o", tiff]) == 0
    assert (
        _run(
            [
                "refine",
                coarse_tif,
                "--factor",
                4,
                "--seed",
                5,
                "--chunk",
                40,
                "--scheduler",
                "synchronous",
                "-q",
                "-o",
                zarr,
            ]
        )
        == 0
    )
    a, b, c = read_dem(memory), read_dem(tiff), read_dem(zarr)
    assert a.shape == (96, 96) and a.attrs["crs"] == "EPSG:32633"
    assert np.array_equal(a.values, b.values) and np.array_equal(a.values, np.asarray(c.values))
    expected = at.refine(read_dem(coarse_tif), 4, seed=5)
    assert np.array_equal(a.values, expected.values)
    assert a.attrs["refine_model_source"] == "default" and len(a.attrs["coarse_file_sha256"]) == 64
    assert np.abs(block_mean(a.values, 4) - read_dem(coarse_tif).values).max() < 1e-3


def test_cli_model_and_subgrid_hurst(tmp_path, coarse_tif, capsys):
    from anisoterrain.io import read_dem

    spec = tmp_path / "model.json"
    spec.write_text(json.dumps(at.CFBS(0.4, 0.8, 2.0, 3.0).params()))
    assert (
        _run(["refine", coarse_tif, "--factor", 2, "--model", spec, "--reference-length", 60, "-o", tmp_path / "m.tif"])
        == 0
    )
    assert "CFBS" in capsys.readouterr().err and read_dem(tmp_path / "m.tif").attrs["refine_model_source"] == "model"
    assert (
        _run(
            [
                "refine",
                coarse_tif,
                "--factor",
                2,
                "--subgrid-hurst",
                0.85,
                "--condition",
                "point",
                "-o",
                tmp_path / "h.npy",
            ]
        )
        == 0
    )
    fine = read_dem(tmp_path / "h.npy")
    assert fine.shape == (47, 47) and fine.attrs["refine_model_source"] == "subgrid_hurst"


def _geotiff(path, transform):
    import rasterio

    with rasterio.open(
        path, "w", driver="GTiff", width=12, height=10, count=1, dtype="float32", crs="EPSG:32633", transform=transform
    ) as dst:
        dst.write(np.arange(120, dtype="float32").reshape(1, 10, 12))
    return path


def test_cli_bad_input_is_one_line_exit_2_and_writes_nothing(tmp_path, coarse_tif, capsys):
    from rasterio.transform import Affine

    out = tmp_path / "out.tif"
    bare = tmp_path / "bare.npy"
    np.save(bare, _coarse(8).values)
    rotated = _geotiff(tmp_path / "rotated.tif", Affine(30.0, 5.0, 0.0, 5.0, -30.0, 300.0))
    south_up = _geotiff(tmp_path / "south.tif", Affine(30.0, 0.0, 0.0, 0.0, 30.0, 0.0))
    cases = [
        (["--factor", 1], "--factor"),
        (["--factor", 2.5], "--factor"),
        (["--factor", 0], "--factor"),
        (["--factor", 2, "--model", "{not json"], "--model"),
        (["--factor", 2, "--model", '{"model": "FBS", "hurst": 1.5}'], "hurst"),
        (["--factor", 2, "--subgrid-hurst", 1.5], "subgrid_hurst"),
        (["--factor", 2, "--pixel-size", "-3"], "--pixel-size"),
        (["--factor", 2, "--chunk", 32, "-o", tmp_path / "out.npy"], "--chunk"),
    ]
    for extra, hint in cases:
        args = ["refine", coarse_tif] + [a for a in extra] + (["-o", out] if "-o" not in extra else [])
        assert _run(args) == 2, extra
        err = capsys.readouterr().err.strip()
        assert err.count("\n") == 0 and err.startswith("anisoterrain: error:") and hint in err, err
    for source, hint in [(bare, "--pixel-size"), (rotated, "rotated"), (south_up, "north-up")]:
        assert _run(["refine", source, "--factor", 2, "-o", out]) == 2
        err = capsys.readouterr().err.strip()
        assert err.count("\n") == 0 and hint in err, err
    assert not out.exists() and not (tmp_path / "out.npy").exists()
    assert _run(["refine", bare, "--factor", 2, "--pixel-size", "30,40", "-q", "-o", out]) == 0
    stamp = out.stat().st_mtime_ns
    assert _run(["refine", coarse_tif, "--factor", 2, "-o", out]) == 2
    assert "--force" in capsys.readouterr().err and out.stat().st_mtime_ns == stamp
    assert _run(["refine", coarse_tif, "--factor", 2, "--force", "-q", "-o", out]) == 0
