"""fit(dem, "bands") and fit(dem, Bands(...)): each band's hurst and sigma fitted along fixed
directions, recovered on exact fields; the registry's flat-parameter hook; the command line;
AFBF.band_approximation's weights against a per-band loop."""

import math

import numpy as np
import pytest

import anisoterrain as at
from anisoterrain.models.bands import (
    AFBF,
    FIT_AZIMUTHS,
    Bands,
    _breakpoints,
    afbf_directions,
    lattice_azimuth,
    shape_values,
)
from anisoterrain.models.registry import fit_spec, fittable_models

TRUTH = Bands(hurst=[0.3, 0.7], sigma=[1, 1], azimuth=[0, 90])
SEEDS = range(8)
#: Measured over these 8 exact 513^2 fields: fitted hurst sd 0.040 (band 0) and 0.036 (band 1),
#: log sigma sd 0.037 and 0.039, so the mean of 8 has a standard error of at most 0.014; 0.05 is
#: 3.5 standard errors, and a wrong exponent or a swapped band (off by 0.4) fails it by far.
TOLERANCE = 0.05


@pytest.fixture(scope="module")
def exact_fits():
    """Bands fits of 8 exact fields (the true directions; about 3 s)."""
    out = []
    for seed in SEEDS:
        dem = at.generate(TRUTH, 513, seed=seed, method="exact")
        start = Bands(hurst=[0.5, 0.5], sigma=[1, 1], azimuth=list(TRUTH.azimuth))
        out.append((dem, at.fit(dem, start, blocks=0)))
    return out


def test_bands_hurst_recovered_with_true_directions(exact_fits):
    hurst = np.array([r.model.hurst for _, r in exact_fits])
    assert np.all(np.abs(hurst.mean(axis=0) - TRUTH.hurst) < TOLERANCE)
    assert all(r.model.azimuth == TRUTH.azimuth for _, r in exact_fits)  # the directions are held
    assert all(r.parameters == ("hurst[0]", "hurst[1]", "sigma[0]", "sigma[1]") for _, r in exact_fits)


def test_bands_sigma_recovered_at_the_reference_length(exact_fits):
    """sigma_k at the fit's L is the truth's 1 at the generator's L (its reference_length_m
    attribute) scaled by (L / L_gen)^H_k."""
    logs = []
    for dem, r in exact_fits:
        ratio = r.reference_length / float(dem.attrs["reference_length_m"])
        logs.append(np.log(np.array(r.model.sigma) / ratio ** np.array(TRUTH.hurst)))
    assert np.all(np.abs(np.mean(logs, axis=0)) < TOLERANCE)


def test_default_bands_fit_and_registry():
    """model="bands" fits 4 bands along FIT_AZIMUTHS. On 6 exact 257^2 fields of 4 such bands the
    fitted hurst spread (sd) was 0.04-0.12 per band, so the mean of 6 is within 0.15 (3 standard
    errors of the widest); CFBS and FBS keep their specs without the flat hook."""
    assert fittable_models()["bands"] is Bands and fit_spec(Bands).flat is not None
    assert fit_spec(at.CFBS).flat is None and fit_spec(at.FBS).flat is None
    truth = Bands(hurst=[0.3, 0.5, 0.7, 0.5], azimuth=list(FIT_AZIMUTHS))
    fits = [
        at.fit(at.generate(truth, 257, seed=s, method="exact"), "bands", blocks=2 if s == 0 else 0) for s in range(6)
    ]
    assert all(r.model.azimuth == FIT_AZIMUTHS and len(r.model.hurst) == 4 for r in fits)
    mean = np.mean([r.model.hurst for r in fits], axis=0)
    assert np.all(np.abs(mean - truth.hurst) < 0.15)
    r = fits[0]
    assert set(r.stderr) == {f"{p}[{k}]" for p in ("hurst", "sigma") for k in range(4)}
    assert all(math.isfinite(v) and v > 0 for v in r.stderr.values()) and len(r.block_models) == 4
    assert r.to_dict()["model"]["model"] == "Bands"


def test_cli_fit_bands_prints_the_bands(tmp_path, capsys):
    from anisoterrain.cli import main
    from anisoterrain.io import write_dem

    path = tmp_path / "dem.tif"
    write_dem(path, np.asarray(at.generate(TRUTH, 257, seed=1, method="exact")), pixel_size=2.0)
    with pytest.raises(SystemExit) as done:
        main(["fit", str(path), "--model", "bands", "--blocks", "0"])
    assert done.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith("Bands fitted to dem.tif")
    for k, az in enumerate(FIT_AZIMUTHS):
        assert f"hurst[{k}]" in out and f"sigma[{k}]" in out and f"azimuth[{k}]" in out
        assert any(line.split()[:2] == [f"azimuth[{k}]", f"{az:g}"] for line in out.splitlines())


def _weights_by_loop(model):
    """sigma_k^2 = int over band k's arc of tau, band by band: cut each arc at the shape's
    breakpoints (shifted by +-180) and sum the pieces (math.fsum); cosine in closed form;
    a linear table by the trapezoid rule on 257 points."""
    phi = [lattice_azimuth(p, q) for p, q in afbf_directions(model.bands)]
    spec, out = model.topothesy, []
    for k, centre in enumerate(phi):
        lo = 0.5 * ((phi[k - 1] - 180.0 if k == 0 else phi[k - 1]) + centre) if len(phi) > 1 else centre - 90.0
        hi = 0.5 * (centre + (phi[0] + 180.0 if k == len(phi) - 1 else phi[k + 1])) if len(phi) > 1 else centre + 90.0
        if spec["shape"] == "cosine":
            c = spec["center"]
            sin_part = math.sin(math.radians(2 * (hi - c))) - math.sin(math.radians(2 * (lo - c)))
            out.append(spec["mean"] * math.radians(hi - lo) + 0.5 * spec["amplitude"] * sin_part)
            continue
        bt = _breakpoints(spec)
        if bt is None:
            grid = np.linspace(lo, hi, 257)
            out.append(float(np.trapezoid(shape_values(spec, grid), np.deg2rad(grid))))
            continue
        cuts = [lo, hi] + [b + s for s in (-180.0, 0.0, 180.0) for b in bt if lo < b + s < hi]
        cuts = np.unique(cuts)
        mids = 0.5 * (cuts[:-1] + cuts[1:])
        out.append(math.fsum(shape_values(spec, mids) * np.deg2rad(np.diff(cuts))))
    return np.array(out)


@pytest.mark.parametrize(
    "topothesy",
    [
        1.0,
        {"shape": "step", "inside": 2.0, "outside": 0.25, "center": 80.0, "width": 37.0},
        {"shape": "cosine", "mean": 1.0, "amplitude": 0.6, "center": 20.0},
        {"shape": "table", "azimuth": [-60, 0, 45], "value": [0.5, 1.5, 3.0], "kind": "constant"},
        {"shape": "table", "azimuth": [-60, 0, 45], "value": [0.5, 1.5, 3.0], "kind": "linear"},
    ],
)
@pytest.mark.parametrize("bands", [1, 2, 7, 500])
def test_band_weights_match_a_per_band_loop(topothesy, bands):
    model = AFBF(hurst=0.4, topothesy=topothesy, bands=bands)
    weights = np.square(model.band_approximation().sigma)
    np.testing.assert_allclose(weights, _weights_by_loop(model), rtol=1e-12, atol=1e-12)
    # the arcs tile the half circle: for a piecewise-constant tau (exact cells) the weights add
    # up to its integral over the half circle
    edges, _, tau = model._cells()
    if _breakpoints(model.topothesy) is not None:
        assert weights.sum() == pytest.approx(math.fsum(tau * np.deg2rad(np.diff(edges))), rel=1e-12)
