r"""Which model the data prefer: every candidate fitted, ranked by the Bayesian information criterion.

:func:`fit_best` fits each candidate model to the same measurement (:func:`anisoterrain.fit`) and
ranks them by

.. math:: \mathrm{BIC} = n_e \ln(\mathrm{RSS} / n) + k \ln n_e, \qquad n_e = n / K

(Schwarz 1978), with ``n`` the measured mean absolute increments (every lag of every azimuth),
RSS the sum of the squared residuals of ``log E|df|``, ``k`` the fitted parameters (plus one
when the reference length is fitted) and ``n_e`` the effective number of independent residuals:
the residuals of one field are far from independent (every azimuth's curve is measured on the
same heights, and a sampling wiggle of the field bends the curves of all azimuths alike), so the
evidence is counted as one curve's lags, ``n`` over the ``K`` azimuths. With ``n`` in place of
``n_e`` an exact fBm field of 257^2 would choose the two-regime model on the bend that every
finite field's long lags show. BIC rather than AIC (Akaike 1974, penalty ``2k``, reported too):
its heavier penalty keeps an extra parameter only when it lowers the misfit clearly. The two-regime model is started at the scale
break that :func:`anisoterrain.analysis.scale.fit_break` finds on the direction-averaged curve; its
anisotropic forms from the fits that came before them (:func:`_two_regime_starts`): ``aniso-break``
from the isotropic two-regime fit (stretch 1.5, the azimuth spread over half a turn), ``cfbs-break``
from the CFBS fit (each axis' exponent on both sides of the two-regime fit's break).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._shared.errors import AnisoterrainError
from .engine import FitResult, fit

__all__ = ["DEFAULT_CANDIDATES", "Candidate", "ModelChoice", "fit_best"]

#: The models tried by default. AFBF is left out (one fit of its quadrature costs 10-50 s on a
#: 400^2 DEM); ``bands``, its approximation by four 1-D bands, stands for it.
DEFAULT_CANDIDATES = ("fbs", "cfbs", "bands", "scale-break", "aniso-break", "cfbs-break")
#: Candidates fitted from the starts of the others (:func:`_two_regime_starts`), in this order.
_STARTED = ("scale-break", "aniso-break", "cfbs-break")


@dataclass(frozen=True)
class Candidate:
    """One fitted candidate: its name, fitted parameters ``k``, residual count ``n``, effective
    count ``n_eff``, RSS, AIC and BIC (module docstring)."""

    model: str
    k: int
    n: int
    n_eff: float
    rss: float
    aic: float
    bic: float


@dataclass(frozen=True)
class ModelChoice:
    """The candidates ranked by BIC (best first) and the criterion used."""

    candidates: tuple
    criterion: str = "BIC"

    @property
    def best(self) -> str:
        return self.candidates[0].model

    def to_dict(self) -> dict:
        return {"criterion": self.criterion, "candidates": [dataclasses.asdict(c) for c in self.candidates]}


def _scored(name: str, result: FitResult) -> Candidate:
    n = int(sum(len(r) for r in result.residuals))
    rss = max(2.0 * float(result.cost), 1e-300)
    k = len(result.parameters) + (1 if result.reference_length_source.startswith("fitted") else 0)
    n_eff = n / max(len(result.residuals), 1)
    base = n_eff * math.log(rss / n)
    return Candidate(name, k, n, n_eff, rss, base + 2.0 * k, base + k * math.log(n_eff))


def _break_start(result: FitResult):
    """A :class:`~anisoterrain.models.ScaleBreakFBS` at the break of the direction-averaged curve of
    ``result``'s measurement (:func:`~anisoterrain.analysis.scale.fit_break`), or None."""
    from ..analysis.scale import fit_break
    from ..models.scale_break import ScaleBreakFBS

    analysis: Any = result.analysis  # the DirectionalHurst measured
    lengths = np.concatenate([np.asarray(v, dtype=float) for v in analysis.lags])
    means = np.concatenate([np.asarray(m, dtype=float) for m in analysis.mean_abs])
    keep = np.isfinite(means) & (means > 0)
    lags = np.unique(lengths[keep])
    curve = np.array([np.exp(np.mean(np.log(means[keep][lengths[keep] == lag]))) for lag in lags])
    found = fit_break(lags, curve)
    if not math.isfinite(found.lag):
        return None
    length = result.reference_length
    h1, h2 = (float(np.clip(h, 0.02, 0.98)) for h in (found.hurst_below, found.hurst_above))
    at_break = float(np.interp(math.log(found.lag), np.log(lags), np.log(curve)))
    sigma = math.exp(at_break - h1 * math.log(found.lag / length)) * math.sqrt(math.pi / 2.0)
    return ScaleBreakFBS(h1, h2, sigma=sigma, break_length=found.lag / length)


def _two_regime_starts(name, results, fitted):
    """Starting models for the two-regime candidate ``name`` from the fits already in ``results``
    (module docstring); ``fitted(model)`` fits a model (a name or a start) to the DEM."""
    from ..models.base import CFBS
    from ..models.scale_break import AnisotropicScaleBreak, CFBSScaleBreak, ScaleBreakFBS

    if name == "scale-break":
        first = next(iter(results.values()), None) or fitted("fbs")
        start = _break_start(first)
        return [] if start is None else [start]
    iso = results.get("scale-break")
    if iso is None or not isinstance(iso.model, ScaleBreakFBS):
        return []
    m = iso.model
    if name == "aniso-break":
        return [AnisotropicScaleBreak(m.hurst_below, m.hurst_above, m.sigma, m.break_length, ratio=1.5)]
    cfbs = results.get("cfbs")
    if cfbs is None or not isinstance(cfbs.model, CFBS):
        return []
    c = cfbs.model
    b = m.break_length * iso.reference_length / cfbs.reference_length
    same = CFBSScaleBreak(c.hx, c.hx, c.hy, c.hy, c.sigma_x, c.sigma_y, break_length=b, azimuth=c.azimuth)

    def spread(h, step):  # the isotropic fit's bend, on one axis
        return float(np.clip(h + step * (m.hurst_below - m.hurst_above) / 2, 0.02, 0.98))

    bent = dataclasses.replace(
        same, hx_below=spread(c.hx, 1), hx_above=spread(c.hx, -1), hy_below=spread(c.hy, 1), hy_above=spread(c.hy, -1)
    )
    return [same, bent]  # the CFBS itself (equal exponents: any b), and bent as the isotropic fit is


def fit_best(dem, candidates=DEFAULT_CANDIDATES, *, options=None, pixel_size=None, threads=None, **keywords):
    """Fit every candidate model to ``dem`` and return the best by BIC, with the ranking.

    Parameters
    ----------
    dem : Grid, ndarray, xarray.DataArray, str or PathLike
        As in :func:`anisoterrain.fit` (read once).
    candidates : sequence of str
        Model names (:func:`anisoterrain.fit.fittable_models`); ``DEFAULT_CANDIDATES`` by default.
    options, pixel_size, threads, **keywords
        As in :func:`anisoterrain.fit`, the same for every candidate.

    Returns
    -------
    FitResult
        The best candidate's fit, its ``choice`` the :class:`ModelChoice` (all candidates, best first).

    Examples
    --------
    >>> import anisoterrain as at
    >>> dem = at.generate(at.FBS(0.6), 257, seed=3, method="stein")
    >>> fit_best(dem, ("fbs", "cfbs"), blocks=0).choice.best
    'fbs'
    """
    from ..grid import as_grid

    names = [str(c).lower() for c in candidates]
    if not names:
        raise AnisoterrainError("candidates must name at least one model, got none")
    grid = as_grid(dem, pixel_size=pixel_size)

    def fitted(model):
        return fit(grid, model, options=options, threads=threads, **keywords)

    results = {name: fitted(name) for name in names if name not in _STARTED}
    for name in (n for n in _STARTED if n in names):
        starts = _two_regime_starts(name, results, fitted)
        results[name] = min([fitted(name)] + [fitted(s) for s in starts], key=lambda r: r.cost)
    ranked = sorted((_scored(name, r) for name, r in results.items()), key=lambda c: c.bic)
    choice = ModelChoice(tuple(ranked))
    return dataclasses.replace(results[choice.best], choice=choice)
