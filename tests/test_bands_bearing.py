"""Ridges by compass bearing for band fields: ``Bands(..., ridge_bearing=)`` and
``anisoterrain generate bands --ridge-bearing``, checked on north-up GeoTIFFs read back with plain
NumPy, against the model's increment variance written out here (v(d) = sum_k sigma_k^2
|<d, u_k>|^(2 H_k), d in units of the reference length) rather than the code's own."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from anisoterrain.cli import main

#: The snapping bound (derived in band_models.nearest_lattice_direction): the widest angular gap
#: between primitive directions with |p|, |q| <= 64 is atan(1/64), between an axis and its first
#: neighbour, so the nearest one is at most half of it away.
SNAP_BOUND_DEG = math.degrees(math.atan(1.0 / 64.0)) / 2.0
#: Room for the sampling scatter of a mean of squared increments over a 513^2 field: each holds
#: a few hundred effectively independent 1D increments of a band (one per line t = const, t up to
#: 2 x 512), a relative error near 10 %; 1.5 is above 4 such errors on a ratio of two means.
SCATTER = 1.5


def read_north_up(path):
    """(heights, model params, reference length in pixels) of a north-up GeoTIFF (row 0 north)."""
    import rasterio

    with rasterio.open(path) as src:
        assert src.transform.e < 0 and src.transform.b == 0 and src.transform.d == 0  # north-up
        tags = src.tags()
        pixel = src.transform.a
        return (
            src.read(1).astype(np.float64),
            json.loads(tags["model_params"]),
            float(tags["reference_length_m"]) / pixel,
        )


def mean_square_step(z, east, north):
    """Mean of (z(x + east, y + north) - z(x, y))^2 over a north-up array: east is +col, north is -row."""
    rows, cols = z.shape
    r0, r1 = max(north, 0), rows + min(north, 0)  # the start node's rows: row - north stays inside
    c0, c1 = max(-east, 0), cols - max(east, 0)
    start = z[r0:r1, c0:c1]
    end = z[r0 - north : r1 - north, c0 + east : c1 + east]
    return float(np.mean((end - start) ** 2))


def band_variance(params, east, north, length):
    """v(d) of a band model written from its definition: d = (east, north) pixels / L."""
    d = np.array([east, north], dtype=float) / length
    total = 0.0
    for h, s, a in zip(params["hurst"], params["sigma"], params["azimuth"]):
        u = np.array([math.cos(math.radians(a)), math.sin(math.radians(a))])
        t = abs(float(d @ u))
        total += s * s * (t if t > 1e-12 * np.hypot(*d) else 0.0) ** (2.0 * h)  # cos(45) rounding is no step
    return total


def axis_gap(a, b):
    """Angle between two axes (degrees modulo 180), in [0, 90]."""
    return abs((a - b + 90.0) % 180.0 - 90.0)


@pytest.fixture(scope="module")
def north_east(tmp_path_factory):
    """The README's line, as a user types it: ridges trending north-east."""
    out = tmp_path_factory.mktemp("ne") / "ne.tif"
    args = ["generate", "bands", "--hurst", "0.3,0.7", "--ridge-bearing", "45", "--size", "513", "--seed", "3"]
    with pytest.raises(SystemExit) as done:
        main([*args, "-o", str(out), "-q"])
    assert done.value.code == 0
    return out


def test_ridges_north_east_are_smooth_along_the_north_east_diagonal(north_east):
    z, params, length = read_north_up(north_east)
    for k in (1, 4):
        along = mean_square_step(z, k, k)  # north-east: (col + k, row - k)
        across = mean_square_step(z, -k, k)  # north-west
        # The model: along the ridges only the smooth band moves, (k sqrt 2 / L)^1.4; across only
        # the rough one, (k sqrt 2 / L)^0.6: a ratio (k sqrt 2 / 512)^0.8 = 0.009 (k = 1), 0.027 (k = 4).
        expected = band_variance(params, k, k, length) / band_variance(params, -k, k, length)
        assert expected == pytest.approx((k * math.sqrt(2.0) / 512.0) ** 0.8, rel=1e-9)
        assert along / across < SCATTER * expected
    from anisoterrain.models import model_from_dict
    from anisoterrain.models.ridges import ridge_bearing

    assert ridge_bearing(model_from_dict(params)) == 45.0


@pytest.mark.parametrize(
    ("bearing", "smooth", "rough"),
    [(0.0, (0, 1), (1, 0)), (90.0, (1, 0), (0, 1))],  # (east, north) pixel steps
)
def test_ridges_north_south_and_east_west(run, tmp_path, bearing, smooth, rough):
    out = tmp_path / "b.tif"
    result = run(
        ["generate", "bands", "--hurst", "0.3,0.7", "--ridge-bearing", bearing, "--size", 257, "--seed", 5, "-o", out]
    )
    assert result.exit_code == 0, result.stderr
    assert "snapped" not in result.stderr  # the axes are lattice directions: nothing moved
    z, params, length = read_north_up(out)
    for k in (1, 4):
        steps = [tuple(k * c for c in smooth), tuple(k * c for c in rough)]
        expected = band_variance(params, *steps[0], length) / band_variance(params, *steps[1], length)
        assert expected == pytest.approx((k / length) ** 0.8, rel=1e-9)
        assert mean_square_step(z, *steps[0]) / mean_square_step(z, *steps[1]) < SCATTER * expected


def test_four_bands_at_an_odd_bearing(run, tmp_path):
    from anisoterrain.models.bands import Bands, lattice_direction
    from anisoterrain.models.ridges import ridge_bearing

    out = tmp_path / "b20.tif"
    args = ["generate", "bands", "--hurst", "0.3,0.5,0.7,0.5", "--ridge-bearing", 20, "--size", 513, "--seed", 3]
    result = run([*args, "-o", out])
    assert result.exit_code == 0, result.stderr
    z, params, length = read_north_up(out)
    model = Bands(params["hurst"], params["sigma"], params["azimuth"])
    # The turn, written out: the rough band (azimuth 0) must point across bearing 20, i.e. along
    # azimuth (90 - 20) + 90 = 160; the default 0, 45, 90, 135 all turn by 160 degrees.
    for snapped, wanted in zip(model.azimuth, (160.0, 205.0, 250.0, 295.0)):
        assert 0.0 < axis_gap(snapped, wanted) <= SNAP_BOUND_DEG
    realised = ridge_bearing(model)
    assert 0.0 < axis_gap(realised, 20.0) <= SNAP_BOUND_DEG
    assert f"{realised:.3f} deg realised" in result.stderr and "snapped" in result.stderr
    for p, q in model.directions():
        assert f"{p}:{q}" in result.stderr
    # The rough band is (11, -4) (tan 20 = 0.36397 ~ 4 / 11): the lattice step (4, 11) runs along the
    # ridges exactly, and (11, -4) across them.
    p, q = lattice_direction(model.azimuth[0])
    along_step, across_step = (-q, p), (p, q)
    expected = band_variance(params, *along_step, length) / band_variance(params, *across_step, length)
    assert expected < 0.3  # the rough band's (|t| / L)^0.6 against the others' |t| / L and (|t| / L)^1.4
    assert mean_square_step(z, *along_step) / mean_square_step(z, *across_step) < SCATTER * expected


def test_nearest_lattice_direction_within_the_farey_bound():
    from anisoterrain.models.bands import MAX_COMPONENT, lattice_azimuth, nearest_lattice_direction

    # An independent reference: every primitive direction, by brute force.
    m = MAX_COMPONENT
    angles = np.array(
        sorted(
            {
                lattice_azimuth(p, q)
                for p in range(0, m + 1)
                for q in range(-m, m + 1)
                if (p, q) != (0, 0) and math.gcd(p, q) == 1
            }
        )
    )
    gaps = np.diff(np.concatenate([angles, [angles[0] + 180.0]]))
    assert gaps.max() / 2.0 == pytest.approx(SNAP_BOUND_DEG, rel=1e-12)  # the bound is the widest gap's half
    assert SNAP_BOUND_DEG < 0.45
    targets = np.linspace(-90.0, 90.0, 3001)
    errors = np.array([axis_gap(lattice_azimuth(*nearest_lattice_direction(a)), a) for a in targets])
    nearest = np.min(np.abs((angles[None, :] - targets[:, None] + 90.0) % 180.0 - 90.0), axis=1)
    np.testing.assert_allclose(errors, nearest, rtol=0.0, atol=1e-9)
    assert errors.max() <= SNAP_BOUND_DEG
    # Halfway between the east axis and (64, 1) the bound is reached.
    assert axis_gap(lattice_azimuth(*nearest_lattice_direction(SNAP_BOUND_DEG)), SNAP_BOUND_DEG) == pytest.approx(
        SNAP_BOUND_DEG, rel=1e-9
    )


def test_k2_agrees_with_the_cfbs_rule():
    from anisoterrain.models import CFBS
    from anisoterrain.models.bands import Bands
    from anisoterrain.models.ridges import ridge_bearing

    lags = np.array([[0.01, 0.0], [0.0, 0.02], [0.013, -0.007], [-0.2, 0.31]])
    cases = [
        (0.3, 0.7, 1.0, 1.0, 0.5),
        (0.8, 0.4, 2.0, 1.0, 0.3),
        (0.5, 0.5, 2.0, 1.0, 0.5),  # equal H: the larger weighted sigma is the rough one
        (0.5, 0.5, 1.0, 3.0, 0.75),  # equal H and equal weighted sigmas: isotropic, no ridge
        (0.5, 0.5, 1.0, 1.0, 0.5),
    ]
    for hx, hy, sx, sy, p in cases:
        for a in (0.0, 30.0, 135.0):
            cfbs = CFBS(hx, hy, sx, sy, p, 0.0, a)
            bands = Bands([hx, hy], [p * sx, (1.0 - p) * sy], [a, a + 90.0])
            # The same field (rho = 0): the same increment variance ...
            np.testing.assert_allclose(
                bands.increment_variance(*lags.T), cfbs.increment_variance(*lags.T), rtol=1e-12, atol=0.0
            )
            # ... and the same ridges.
            cb, bb = ridge_bearing(cfbs), ridge_bearing(bands)
            assert (cb is None) == (bb is None) and (cb is None or axis_gap(cb, bb) < 1e-9)
        if ridge_bearing(CFBS(hx, hy, sx, sy, p)) is None:
            continue
        for bearing in (0.0, 45.0, 90.0, 20.0, 333.0):
            cfbs = CFBS(hx, hy, sx, sy, p, ridge_bearing=bearing)
            bands = Bands([hx, hy], [p * sx, (1.0 - p) * sy], ridge_bearing=bearing)
            assert axis_gap(bands.azimuth[0], cfbs.azimuth) <= SNAP_BOUND_DEG
            assert axis_gap(bands.azimuth[1], cfbs.azimuth + 90.0) <= SNAP_BOUND_DEG
            if bearing % 45.0 == 0.0:  # on the lattice: exactly the CFBS's axes
                assert axis_gap(bands.azimuth[0], cfbs.azimuth) == 0.0


def test_the_model_stores_only_the_snapped_azimuths():
    from anisoterrain.models import model_from_dict
    from anisoterrain.models.bands import Bands
    from anisoterrain.models.ridges import ridge_bearing

    model = Bands([0.3, 0.5, 0.7], ridge_bearing=20.0)  # K = 3: 60 degrees apart, all snapped
    assert "ridge_bearing" not in model.params()
    assert model_from_dict(model.params()) == model
    assert model == Bands([0.3, 0.5, 0.7], azimuth=model.azimuth)
    assert len(model.directions()) == 3  # lattice directions the generators take
    assert axis_gap(ridge_bearing(model), 20.0) <= SNAP_BOUND_DEG
    # The rough band decides, not the order: the same bands listed the other way round.
    turned = Bands([0.7, 0.3], ridge_bearing=45.0)
    assert ridge_bearing(turned) == 45.0 and turned.azimuth[1] == -45.0
    # Equal H: the larger sigma is the rough band.
    assert ridge_bearing(Bands([0.5, 0.5], [1.0, 2.0], ridge_bearing=10.0)) == pytest.approx(10.0, abs=SNAP_BOUND_DEG)


def test_errors(run, tmp_path):
    from anisoterrain.models.bands import AFBF, Bands
    from anisoterrain.models.ridges import ridge_bearing

    with pytest.raises(ValueError, match="give azimuth or ridge_bearing, not both"):
        Bands([0.3, 0.7], azimuth=[0, 90], ridge_bearing=45.0)
    with pytest.raises(ValueError, match="ridge_bearing needs one roughest band"):
        Bands([0.5, 0.5, 0.5], ridge_bearing=45.0)
    for bad in (math.nan, math.inf):
        with pytest.raises(ValueError, match="ridge_bearing must be"):
            Bands([0.3, 0.7], ridge_bearing=bad)
    assert ridge_bearing(Bands([0.5, 0.5, 0.5, 0.5], azimuth=[0, 45, 90, 135])) is None
    assert ridge_bearing(AFBF(hurst=0.5, topothesy=1.0, bands=8)) is None
    # Four evenly spaced lattice directions share tau equally (to a rounding): no roughest band.
    assert ridge_bearing(AFBF(hurst=0.5, topothesy=1.0, bands=4).band_approximation()) is None
    common = ["generate", "bands", "--size", 33, "-q"]
    for extra, message in [
        (["--hurst", "0.3,0.7", "--azimuth", "0,90", "--ridge-bearing", 45], "give --azimuth or --ridge-bearing"),
        (["--hurst", "0.5,0.5", "--ridge-bearing", 45], "ridge_bearing needs one roughest band"),
        (["--hurst", "0.3,0.7", "--ridge-bearing", "nan"], "ridge_bearing must be"),
        (["--hurst", "0.3,0.7", "--ridge-bearing", "inf"], "ridge_bearing must be"),
    ]:
        result = run([*common, *extra, "-o", tmp_path / "x.tif"])
        assert result.exit_code == 2 and message in result.stderr and "--ridge-bearing" in result.stderr
        assert len(result.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "x.tif").exists()


def test_fit_and_analyze_report_the_ridges_both_ways(run, north_east):
    result = run(["analyze", north_east, "--directions", 8])
    assert result.exit_code == 0, result.stderr
    line = next(s for s in result.stdout.splitlines() if s.startswith("its ridges"))
    assert "bearing 45.0 deg clockwise from north = azimuth 45.0 deg counter-clockwise from east" in line
    result = run(["fit", north_east, "--model", "cfbs", "--blocks", 0])  # a CFBS fitted to the bands file
    assert result.exit_code == 0, result.stderr
    line = next(s for s in result.stdout.splitlines() if s.startswith("ridges"))
    bearing = float(line.split("bearing ")[1].split()[0])
    assert axis_gap(bearing, 45.0) < 5.0
    result = run(["fit", north_east, "--model", "bands", "--blocks", 0])  # four bands held at 0/45/90/135
    assert result.exit_code == 0, result.stderr
    line = next(s for s in result.stdout.splitlines() if s.startswith("ridges"))
    bearing = float(line.split("bearing ")[1].split()[0])
    azimuth = float(line.split("azimuth ")[1].split()[0])
    assert axis_gap(bearing, 90.0 - azimuth) == 0.0 and "smallest increments" in line
    # The fit holds bands at 0/45/90/135; the ridges of the file run along 45, the 45-degree band's
    # direction, whatever weight the fit gives the bands it does not need.
    assert axis_gap(bearing, 45.0) < 5.0


def test_smoothest_azimuth_weighs_each_band_by_its_increments():
    """v(l, theta) = sum sigma_k^2 |l cos(theta - phi_k)|^(2 H_k): with equal sigmas the rough band
    dominates at small l and the smallest increments run across it; a rough band a thousand times
    weaker than the smooth one adds 1e-6 l^0.6 against l^1.4, which cross at l = 1e-7.5: at
    l = 0.01 the increments are smallest across the strong band, and only far below the crossover
    across the rough one."""
    from anisoterrain.models import CFBS, FBS
    from anisoterrain.models.bands import Bands

    assert CFBS(0.3, 0.8, azimuth=30.0).smoothest_azimuth(0.01) == pytest.approx(120.0)
    assert Bands([0.3, 0.7], azimuth=[0.0, 90.0]).smoothest_azimuth(0.01) == pytest.approx(90.0)
    weak_rough = Bands([0.3, 0.7], sigma=[1e-3, 1.0], azimuth=[0.0, 90.0])
    assert weak_rough.smoothest_azimuth(0.01) == pytest.approx(0.0)  # across the strong band
    assert weak_rough.smoothest_azimuth(1e-12) == pytest.approx(90.0)  # far below: the rough band wins
    assert math.isnan(FBS(0.5).smoothest_azimuth(0.01))
