"""PyAFBF (Bierme, Moisan & Richard's turning bands) as an external reference for hurst_function.

A step Hurst function, beta = 0.2 within 22.5 degrees of the x axis and 0.7 elsewhere, is given
to PyAFBF (64 bands) and to anisoterrain.AFBF (64 band-limited bands); hurst_function reads
both. PyAFBF samples every band at every integer t = p col + q row, so its bands with |p| or
|q| > 1 carry frequencies beyond the grid's Nyquist frequency that fold into other directions
(docs/bands.md): its nominal beta survives in the rough sector (0.2, the smallest beta, which
the folded power has too) and not elsewhere, where the folded power of the rough bands
dominates the high frequencies and the fit sees beta near 0.1. Our bands do not fold and keep 0.7.

PyAFBF 0.2.9 declares a dependency that the package registry does not have, so it is not part
of the test extra: install it with ``pip install --no-deps pyafbf imageio``; without it the test
is skipped. Its draws come from NumPy's global generator; the test replaces the module's
``randn`` and ``rand`` by a seeded Generator's, so no global state is used or left behind.
"""

from __future__ import annotations

import math
import os

import numpy as np
import pytest

import anisoterrain as at
from anisoterrain.analysis import directional as analysis

SIZE = 512
BANDS = 64
SEEDS = range(3)
INSIDE = [0.0]  # sectors of +-7.5 degrees within the beta = 0.2 band
OUTSIDE = [60.0, 75.0, 90.0, 105.0, 120.0]  # sectors well inside beta = 0.7


def _pyafbf_field(seed, monkeypatch):
    if os.environ.get("CI"):  # make build installs PyAFBF: in CI the comparison must run
        import afbf
    else:
        afbf = pytest.importorskip("afbf", reason="PyAFBF is not installed (pip install --no-deps pyafbf imageio)")
    import afbf.Classes.PeriodicFunction as periodic
    import afbf.Classes.RandomProcess as process

    rng = np.random.default_rng(seed)
    monkeypatch.setattr(process, "randn", lambda *shape: rng.standard_normal(shape))
    monkeypatch.setattr(periodic, "rand", lambda *shape: rng.random(shape) if shape else rng.random())
    hurst = afbf.perfunction("step", 2)
    # Their step function: fparam[0] before finter[0] and after finter[1], fparam[1] between.
    hurst.ChangeParameters(np.array([[0.7, 0.2]]), np.array([[-math.pi / 8, math.pi / 8]]))
    topo = afbf.perfunction("step-constant")
    topo.ChangeParameters(np.array([[1.0]]), np.zeros(topo.finter.shape))
    field = afbf.tbfield("afbf", topo, hurst, BANDS)
    coord = afbf.coordinates(SIZE)
    values = field.Simulate(coord).values.reshape(coord.Ny, coord.Nx)
    # Their first row is the top one (largest y); ours runs along +y.
    return np.flipud(values)


def test_pyafbf_nominal_beta_survives_only_in_its_rough_sector(monkeypatch):
    directions = INSIDE + OUTSIDE
    theirs = np.array(
        [analysis.hurst_function(_pyafbf_field(s, monkeypatch), directions=directions).beta for s in SEEDS]
    )
    model = at.AFBF(hurst={"shape": "step", "inside": 0.2, "outside": 0.7, "center": 0, "width": 45}, bands=BANDS)
    ours = np.array(
        [
            analysis.hurst_function(
                at.generate(model, SIZE, seed=s, method="exact", dtype="float64"), directions=directions
            ).beta
            for s in SEEDS
        ]
    )
    # Tolerance: the estimator's bias (+-0.08) and the spread of a 3-field mean (<= 0.19 / sqrt 3
    # per 256^2 field, less at 512^2), measured on exact band fields (hurst_function docstring).
    tol = 0.08 + 0.19 / math.sqrt(len(SEEDS))
    inside, outside = slice(0, len(INSIDE)), slice(len(INSIDE), None)
    # Where it survives: the rough sector, for both.
    assert abs(theirs[:, inside].mean() - 0.2) < tol, theirs
    assert abs(ours[:, inside].mean() - 0.2) < tol, ours
    # Where it does not: PyAFBF's beta = 0.7 sectors read as rough as the 0.2 one (aliasing);
    # ours keep 0.7.
    assert theirs[:, outside].mean() < 0.7 - 3 * tol, theirs
    assert abs(ours[:, outside].mean() - 0.7) < tol, ours
