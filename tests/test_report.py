"""The reproduction report's discussion says what the numbers show: each claim (verdicts against the paper's,
distances to T, predictions, rho's effect) follows the results it is given, not fixed text."""

from __future__ import annotations

import numpy as np

from anisoterrain.workflows.report import _discussion

T = 0.5
AZIMUTHS = [15.0 * k for k in range(24)]
PAPER = {"DEM1": 0.254, "DEM2": 0.239, "DEM3": 0.774, "DEM4": 0.681}
SEEDS = 10
# A fixed zero-mean pattern: spreads without any random draw.
WIGGLE = np.array([(-1) ** k * (1 + k % 3) for k in range(SEEDS)], dtype=float) / 3


def block(
    v_mean,
    v_spread,
    *,
    v_predicted,
    v_paper=None,
    method="mpd",
    net="triangle",
    rho=None,
    v_predicted_rho0=None,
    h_axes=(0.3, 0.6),
    c_diagonals=(1.0, 1.0),
    h_diagonals=(0.45, 0.45),
):
    """One experiment's entry of results.json (the schema of reproduce.Measured.summary)."""
    v = v_mean + v_spread * (WIGGLE - WIGGLE.mean()) / WIGGLE.std(ddof=1)
    h = np.full(24, 0.45)
    h[[0, 12]], h[[6, 18]] = h_axes[0], h_axes[1]
    h[[3, 15]], h[[9, 21]] = h_diagonals
    c = np.ones(24)
    c[[3, 15]], c[[9, 21]] = c_diagonals
    model = (
        {"model": "CFBS", "hx": h_axes[0], "hy": h_axes[1], "p": 0.5, "rho": rho}
        if rho is not None
        else {"model": "FBS", "hurst": 0.35}
    )
    out = {
        "label": "synthetic",
        "note": "",
        "model": model,
        "method": method,
        "net": net if method == "mpd" else None,
        "seeds": SEEDS,
        "V_seeds": v.tolist(),
        "V_mean": float(v.mean()),
        "V_sd": float(v.std(ddof=1)),
        "V_p05": float(np.percentile(v, 5)),
        "V_p95": float(np.percentile(v, 95)),
        "V_predicted": v_predicted,
        "V_paper": v_paper,
        "threshold": T,
        "anisotropic": bool(v.mean() > T),
        "anisotropic_fraction": float(np.mean(v > T)),
        "anisotropic_predicted": v_predicted > T,
        "azimuth_deg": AZIMUTHS,
        "H_mean": h.tolist(),
        "H_sd": [0.01] * 24,
        "H_predicted": h.tolist(),
        "C_mean": c.tolist(),
        "lags_m": [[2.0, 4.0, 8.0]] * 24,
        "lag_vectors_px": [[[1, 0], [2, 0], [4, 0]]] * 24,
    }
    if v_predicted_rho0 is not None:
        out["V_predicted_rho0"] = v_predicted_rho0
        out["H_predicted_rho0"] = h.tolist()
    return out


def results(*, fbs_v, cfbs_v, rho_shift, exact_v):
    """DEM1-DEM4 with measured mean V ``fbs_v`` / ``cfbs_v``, their rho = 0 reruns shifted by ``rho_shift``
    (same seeds: the paired difference is exactly that), and exact runs with mean V ``exact_v``."""
    ex = {}
    for name in ("DEM1", "DEM2"):
        ex[name] = block(fbs_v, 0.03, v_predicted=0.0, v_paper=PAPER[name], c_diagonals=(1.0, 1.3))
        ex[f"{name}-stein"] = block(0.07, 0.02, v_predicted=0.0, method="stein")
    for name in ("DEM3", "DEM4"):
        ex[name] = block(cfbs_v, 0.05, v_predicted=0.80, v_paper=PAPER[name], rho=0.8, v_predicted_rho0=0.87)
        rho0 = block(cfbs_v - rho_shift, 0.05, v_predicted=0.87, rho=0.0)
        # The same seeds: the rerun differs seed by seed by rho_shift plus a small wiggle of its own.
        rho0["V_seeds"] = [x - rho_shift + 0.002 * w for x, w in zip(ex[name]["V_seeds"], WIGGLE)]
        ex[f"{name}-rho0"] = rho0
        ex[f"{name}-exact"] = block(exact_v, 0.05, v_predicted=0.87, method="exact", rho=0.0)
    return {"settings": {"threshold": T}, "experiments": ex}


def text_of(res) -> str:
    return "\n\n".join(_discussion(res))


def test_verdicts_against_the_paper_and_rho_that_matters():
    text = text_of(results(fbs_v=0.62, cfbs_v=0.30, rho_shift=0.20, exact_v=1.20))
    # FBS measured above T: anisotropic, unlike the paper; CFBS below T: isotropic, unlike the paper.
    for name in ("DEM1", "DEM2"):
        assert f"{name} is judged anisotropic, unlike the paper, which judges it isotropic" in text
        assert f"{name}'s mean V is 0.120 above T" in text
    for name in ("DEM3", "DEM4"):
        assert f"{name} is judged isotropic, unlike the paper, which judges it anisotropic" in text
        assert "0.200 below T" in text
        # rho's paired effect is 0.2 with a tiny spread: far beyond the noise.
        assert f"{name}: rho = 0.8 gives V = 0.300, rho = 0 gives 0.100, a change of +0.200" in text
    assert "For DEM3 and DEM4 rho changes V beyond 2 standard errors" in text
    assert "not distinguishable from the seed-to-seed noise" not in text
    # The exact runs (V = 1.2 against 0.87, standard error 0.05 / sqrt(10)) do not match their prediction.
    assert "within 2 standard errors of the predicted" not in text
    assert "0.330 above the predicted 0.870" in text
    assert "as in the paper" not in text and "far below" not in text and "barely" not in text


def test_verdicts_as_in_the_paper_and_rho_within_the_noise():
    text = text_of(results(fbs_v=0.07, cfbs_v=0.80, rho_shift=0.0, exact_v=0.88))
    for name in ("DEM1", "DEM2"):
        assert f"{name} is judged isotropic, as in the paper" in text
        assert f"{name}'s mean V is 0.430 below T" in text and "its whole 5-95 % range below T" in text
    for name in ("DEM3", "DEM4"):
        assert f"{name} is judged anisotropic, as in the paper" in text
    assert "unlike the paper" not in text
    assert "For DEM3 and DEM4 the change is within 2 standard errors" in text
    assert "rho changes V beyond" not in text
    # V = 0.88 against 0.87 with standard error 0.016: within the spread, and MPD's 0.80 is below it.
    assert "within 2 standard errors of the predicted 0.870" in text
    assert "That shortfall comes from 1D midpoint displacement" in text


def test_paper_values_against_the_spread_and_the_diagonal_artifact():
    res = results(fbs_v=0.07, cfbs_v=0.80, rho_shift=0.0, exact_v=0.88)
    text = text_of(res)
    # The paper's 0.254 and 0.239 lie above a 5-95 % range around 0.07.
    assert "DEM1's 0.254 lies above that range" in text and "points to a noisier estimator" in text
    # C(135)/C(45) = 1.3 with equal slopes: the artifact is in C, not in V.
    assert "C(135°)/C(45°) = 1.30 (DEM1) and 1.30 (DEM2)" in text
    assert "so the slope-based V does not see it" in text
    # Paper values inside the range: no claim of a noisier estimator.
    for name in ("DEM1", "DEM2"):
        res["experiments"][name]["V_paper"] = 0.07
    text = text_of(res)
    assert "lies inside that range" in text and "noisier estimator" not in text


def test_slopes_that_differ_along_the_diagonals_are_reported():
    res = results(fbs_v=0.07, cfbs_v=0.80, rho_shift=0.0, exact_v=0.88)
    res["experiments"]["DEM1"] = block(0.07, 0.03, v_predicted=0.0, v_paper=0.254, h_diagonals=(0.50, 0.40))
    text = text_of(res)
    # H_sd 0.01 over 10 seeds: 0.1 apart is far beyond the standard errors.
    assert "DEM1's H(45°) is 0.100 above H(135°)" in text
    assert "does not see it" not in text


def test_a_single_seed_claims_no_spread():
    res = results(fbs_v=0.07, cfbs_v=0.80, rho_shift=0.1, exact_v=0.88)
    for b in res["experiments"].values():
        b["seeds"], b["V_sd"], b["V_seeds"] = 1, 0.0, b["V_seeds"][:1]
    text = text_of(res)
    assert "a single seed: no spread to judge it by" in text
    assert "within 2 standard errors" not in text
