r"""Fit a terrain model to a DEM: the model's increment variance against the DEM's increments.

:func:`fit` measures the mean absolute increment ``E|f(x + d) - f(x)|`` of the DEM at every lag
vector ``d`` that :func:`anisoterrain.analysis.directional_hurst` uses (every azimuth, every lag),
and fits the model's increment variance ``v(d)`` (docs/theory.md#increment-variance) to all of
them jointly. For Gaussian increments

.. math:: E|f(x + d) - f(x)| = \sqrt{2 v(d) / \pi},

so the fit minimises, by :func:`scipy.optimize.least_squares` (trust-region reflective, within
the parameters' declared bounds),

.. math:: \sum_{k, i} \Big[\log m_{k,i} - \tfrac{1}{2} \log \big(2 v(d_{k,i} / L) / \pi\big)\Big]^2

over azimuths k and lags i, with ``m`` the measured means and L the reference length. The
logarithm gives every lag the same weight whatever the size of its increments, as the eq 6-9
estimator does. The variance surface is fitted rather than H(theta): a CFBS shows its larger H
only within about a degree of its smooth axis (docs/theory.md#finite-scale-anisotropy), so
H(theta) sampled every few degrees hardly sees it, while ``v(d)`` changes smoothly with the
direction of ``d`` and pins the axis down from every azimuth at once.

Which models can be fitted is declared with the models: :mod:`anisoterrain.models.spec`.

Standard errors come from the spread over blocks: the DEM is cut into ``blocks x blocks``
tiles, each is fitted over the same lag window, and the standard error of a parameter is the
standard deviation of the tiles' estimates divided by ``sqrt(blocks**2)`` (batch means: the
whole DEM's estimate behaves as the mean of its tiles' when the tiles are nearly independent
at the lags used). docs/fit.md compares them with the spread over independent exact fields.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from .._shared.errors import AnisoterrainError
from .._shared.options import LENGTH, Choice, Integer, Options, Real, Rule, refuse_unknown, take
from .._shared.validate import check_int
from ..analysis.directional import MODES
from ..models.base import Model
from ..models.registry import fit_spec, fittable_models, model_class, register
from ..models.spec import FitSpec, FlatParameters

if TYPE_CHECKING:
    from ..analysis.directional import DirectionalHurst

__all__ = [
    "DEFAULT_DIRECTIONS",
    "FitOptions",
    "FitResult",
    "FitSpec",
    "FlatParameters",
    "fit",
    "fit_spec",
    "fittable_models",
    "register",
]

#: Azimuths measured by default, ``k * 180 / 36`` (theta and theta + 180 share their pairs).
DEFAULT_DIRECTIONS = 36
#: Default tiles per side for the standard errors.
DEFAULT_BLOCKS = 3
#: Open bounds are approached no closer than this (in the parameter's unit).
_OPEN_MARGIN = 1e-4
#: Relative tolerances of the optimiser: parameters to about 1e-6, far below their spread.
_TOLERANCE = 1e-6


# --- the fit -------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class FitResult:
    """What :func:`fit` found, with its report.

    Attributes
    ----------
    model : Model
        The fitted model in its canonical form (its lags in units of ``reference_length``).
    reference_length : float
        L, in ``units``: the lag at which the model's sigmas are the increment deviation.
        Generate with ``reference_length=L`` (meters) to reproduce the fitted variance.
    units : str
        "m" or "pixel" (a bare array without pixel size).
    parameters : tuple of str
        The fitted parameters (the others are held by the model's :class:`FitSpec`).
    stderr : dict
        Standard error of each fitted parameter, from the spread over blocks (NaN when the
        DEM is too small for them).
    stderr_method : str
        How ``stderr`` was found.
    block_models : tuple of Model
        The model fitted to each block, aligned with ``model`` (angles within half a period).
    azimuth : ndarray (K,)
        The measured azimuths, degrees in [0, 180).
    measured_hurst, predicted_hurst : ndarray (K,)
        H(theta) of the eq 6-9 estimator, and what the fitted model predicts at the same lag
        vectors (:meth:`~anisoterrain.models.Model.predicted_hurst`).
    residuals : tuple of K ndarrays
        ``log E|df|`` measured minus fitted, per lag of each azimuth.
    rms_residual : ndarray (K,)
        Root mean square of each azimuth's residuals (0.01 is a 1 % misfit of E|df|).
    lag_window : (float, float)
        Shortest and longest lag, in ``units``.
    note : str
        What the fitted parameters mean (from the model's :class:`FitSpec`).
    analysis : DirectionalHurst
        The measurement fitted.
    cost : float
        Half the sum of squared residuals.
    reference_length_source : str
        "given", "lag window" (its geometric middle), or for :attr:`FitSpec.fit_reference_length`
        "fitted", "fitted, at the end of the scan: ..." or "lag window (no L lowers the cost)".
    choice : ModelChoice, optional
        When the model was chosen by :func:`anisoterrain.fit.choice.fit_best`: every candidate
        with its information criteria, best first.
    """

    model: Model
    reference_length: float
    units: str
    parameters: tuple
    stderr: dict
    stderr_method: str
    block_models: tuple
    azimuth: np.ndarray
    measured_hurst: np.ndarray
    predicted_hurst: np.ndarray
    residuals: tuple
    rms_residual: np.ndarray
    lag_window: tuple
    note: str
    analysis: object
    cost: float
    reference_length_source: str = "lag window"
    choice: Any = None

    @property
    def rms(self) -> float:
        """Root mean square of all residuals."""
        values = np.concatenate(self.residuals)
        return float(np.sqrt(np.mean(values**2)))

    def to_dict(self) -> dict:
        """Plain lists and floats for JSON (NaN becomes None)."""

        def plain(value):
            value = float(value)
            return value if math.isfinite(value) else None

        return {
            "model": self.model.params(),
            "reference_length": plain(self.reference_length),
            "reference_length_source": self.reference_length_source,
            "units": self.units,
            "parameters": list(self.parameters),
            "stderr": {k: plain(v) for k, v in self.stderr.items()},
            "stderr_method": self.stderr_method,
            "block_models": [m.params() for m in self.block_models],
            "note": self.note,
            "lag_window": [plain(v) for v in self.lag_window],
            "azimuth_deg": [plain(v) for v in self.azimuth],
            "measured_hurst": [plain(v) for v in self.measured_hurst],
            "predicted_hurst": [plain(v) for v in self.predicted_hurst],
            "rms_residual": [plain(v) for v in self.rms_residual],
            "residuals": [[plain(v) for v in r] for r in self.residuals],
            "rms": plain(self.rms),
            "cost": plain(self.cost),
            "choice": None if self.choice is None else self.choice.to_dict(),
        }


@dataclass(frozen=True)
class _Problem:
    """The lag vectors (world, units of L) and log E|df| of one measurement, flattened."""

    dx: np.ndarray
    dy: np.ndarray
    log_mean: np.ndarray
    splits: np.ndarray


def _problem(result, reference_length) -> _Problem:
    vectors = [np.asarray(v, dtype=float) for v in result.world_lag_vectors()]
    means = [np.asarray(m, dtype=float) for m in result.mean_abs]
    keep = [np.isfinite(m) & (m > 0) for m in means]
    if not any(k.any() for k in keep):
        raise AnisoterrainError("dem has no relief: every mean absolute increment is 0, there is nothing to fit")
    world = np.concatenate([v[k] for v, k in zip(vectors, keep)]) / reference_length
    log_mean = np.log(np.concatenate([m[k] for m, k in zip(means, keep)]))
    splits = np.cumsum([int(k.sum()) for k in keep])[:-1]
    return _Problem(world[:, 0], world[:, 1], log_mean, splits)


class _Parameters:
    """The map between a model's free parameters and the optimiser's vector."""

    def __init__(self, cls, spec: FitSpec, shape: Model | None = None):
        self.cls, self.spec = cls, spec
        self.flat = spec.flat(shape) if spec.flat is not None else None
        self.bounds = self.flat.bounds if self.flat is not None else cls.bounds
        self.scale = tuple(self.flat.scale) if self.flat is not None else tuple(spec.scale)
        # log-fitted parameters -> the power of s they take when the deviation is multiplied by s
        self.level = {name: 1.0 for name in self.scale}
        if self.flat is not None:
            self.level.update({name: 2.0 for name in self.flat.variance_scale})
            self.scale += tuple(self.flat.variance_scale)
        self.names = tuple(n for n in self.bounds if n not in spec.fixed)
        lower, upper = [], []
        for name in self.names:
            b = self.bounds[name]
            if name in self.scale or name in spec.angles:
                lower.append(-np.inf)
                upper.append(np.inf)
                continue
            margin = _OPEN_MARGIN * (1.0 if not math.isfinite(b.hi - b.lo) else max(b.hi - b.lo, 1.0))
            lower.append(b.lo + margin if b.lo_open else b.lo)
            upper.append(b.hi - margin if b.hi_open else b.hi)
        self.lower, self.upper = np.array(lower), np.array(upper)

    def build(self, values: dict) -> Model:
        """The model with these parameter values (fixed ones included)."""
        return self.flat.build(values) if self.flat is not None else self.cls(**values)

    def value(self, model: Model, name: str) -> float:
        """One parameter's value in a model."""
        return float(self.flat.values(model)[name] if self.flat is not None else getattr(model, name))

    def replace(self, model: Model, **changes) -> Model:
        """``model`` with some parameters changed (flat ones through the flat hook)."""
        if self.flat is None:
            return dataclasses.replace(model, **changes)
        return self.build({**self.flat.values(model), **changes})

    def surrogate(self, x) -> Model:
        """The model of vector ``x`` as the optimiser evaluates it (the spec's surrogate)."""
        model = self.model(x)
        return model if self.spec.surrogate is None else self.spec.surrogate(model)

    def model(self, x) -> Model:
        values = dict(self.spec.fixed)
        for name, value in zip(self.names, x):
            if name in self.scale:
                value = math.exp(value)
            elif name in self.spec.angles:
                value = math.fmod(value, self.spec.angles[name])
            values[name] = float(value)
        return self.build(values)

    def vector(self, model: Model) -> np.ndarray:
        flat = self.flat.values(model) if self.flat is not None else None
        x = []
        for name in self.names:
            value = float(flat[name] if flat is not None else getattr(model, name))
            x.append(math.log(value) if name in self.scale else value)
        return np.clip(np.array(x), self.lower, self.upper)

    def starts(self, template: Model | None, problem: _Problem, count: int | None = None):
        """Starting vectors: the template's values, or the spec's, or the bounds' middle; the
        scale parameters at the data's level; the angles spread over their periods."""
        base = {}
        for name in self.names:
            b = self.bounds[name]
            if template is not None:
                base[name] = self.value(template, name)
            elif name in self.spec.start:
                base[name] = float(self.spec.start[name])
            elif name in self.scale:
                base[name] = 1.0
            elif name in self.spec.angles:
                base[name] = 0.0
            elif math.isfinite(b.lo) and math.isfinite(b.hi):
                base[name] = 0.5 * (b.lo + b.hi)
            elif math.isfinite(b.lo):
                base[name] = b.lo + 1.0
            elif math.isfinite(b.hi):
                base[name] = b.hi - 1.0
            else:
                base[name] = 0.0
        angles = [n for n in self.names if n in self.spec.angles]
        n = (self.spec.starts if count is None else count) if angles else 1
        starts = []
        for j in range(max(n, 1)):
            values = dict(base)
            for name in angles:
                if template is None or j > 0:
                    values[name] = base[name] + j * self.spec.angles[name] / n
            x = self.vector(self.build({**self.spec.fixed, **values}))
            if template is None and self.scale:
                # Multiplying every scale parameter by s multiplies v by s^2: one shift in log.
                level = np.mean(problem.log_mean - _log_mean_abs(self.surrogate(x), problem))
                for i, name in enumerate(self.names):
                    if name in self.scale:
                        x[i] += level * self.level[name]
            starts.append(x)
        return starts


def _log_mean_abs(model: Model, problem: _Problem) -> np.ndarray:
    """log E|df| of a Gaussian field with the model's increment variance at the problem's lags."""
    v = np.asarray(model.increment_variance(problem.dx, problem.dy), dtype=float)
    return 0.5 * np.log(np.maximum(v, 1e-300) * (2.0 / math.pi))


def _solve(params: _Parameters, problem: _Problem, starts):
    from scipy.optimize import least_squares

    def residuals(x):
        try:
            model = params.surrogate(x)
        except ValueError:  # a step outside a bound that the box does not express
            return np.full(problem.log_mean.shape, 1e3)
        return problem.log_mean - _log_mean_abs(model, problem)

    best = None
    for x0 in starts:
        solution = least_squares(
            residuals,
            x0,
            bounds=(params.lower, params.upper),
            method="trf",
            ftol=_TOLERANCE,
            xtol=_TOLERANCE,
            gtol=_TOLERANCE,
        )
        if best is None or solution.cost < best.cost:
            best = solution
    assert best is not None, "_Parameters.starts gives at least one start"
    model = params.model(best.x)
    if params.spec.canonical is not None:
        model = params.spec.canonical(model)
    for name, period in params.spec.angles.items():
        model = params.replace(model, **{name: float(np.mod(params.value(model, name), period)) % period})
    return model, float(best.cost), problem.log_mean - _log_mean_abs(model, problem)


def _aligned(model: Model, reference: Model, params: _Parameters) -> Model:
    """``model`` with each angle moved by whole periods to within half a period of
    ``reference``'s (for the spread of an angle over blocks)."""
    for name, period in params.spec.angles.items():
        value, target = params.value(model, name), params.value(reference, name)
        value = target + ((value - target + period / 2) % period - period / 2)
        model = params.replace(model, **{name: value})
    return model


def _blocks(grid, count):
    """``count x count`` tiles of the DEM's :class:`~anisoterrain.grid.Grid` (windows that keep
    their coordinates and spacing)."""
    rows, cols = grid.shape
    r = np.linspace(0, rows, count + 1).round().astype(int)
    c = np.linspace(0, cols, count + 1).round().astype(int)
    for i in range(count):
        for j in range(count):
            yield grid[r[i] : r[i + 1], c[j] : c[j + 1]]


#: Fewest azimuths a fit accepts when some cannot be measured.
MIN_DIRECTIONS = 6


def _measure(grid, directions, lags, mode, threads):
    """The estimator's measurement of a :class:`~anisoterrain.grid.Grid` at every azimuth it can
    measure.

    When it refuses some azimuth (too few distinct lattice lags along it, say on non-square
    pixels), each azimuth is measured alone and the refused ones are left out, as long as
    :data:`MIN_DIRECTIONS` remain; the result is one measurement of the azimuths kept."""
    from ..analysis.directional import EstimatorSpec, directional_hurst

    estimator = EstimatorSpec(lags=lags, mode=mode)

    def measure(azimuths):
        return directional_hurst(grid, directions=azimuths, estimator=estimator, threads=threads)

    azimuths = np.atleast_1d(np.asarray(directions, dtype=float))
    try:
        return measure(azimuths)
    except ValueError as first:
        parts = []
        for azimuth in azimuths:
            try:
                parts.append(measure([azimuth]))
            except ValueError:
                continue
        if len(parts) < min(MIN_DIRECTIONS, len(azimuths)):
            raise first from None
        return _concatenate(parts)


def _concatenate(parts):
    """One measurement from several of single azimuths: per-azimuth fields joined, the others
    (pixel size, transform, mode, units) taken from the first."""
    count = len(parts[0].azimuth)
    values = {}
    for f in dataclasses.fields(parts[0]):
        first = getattr(parts[0], f.name)
        if isinstance(first, tuple) and len(first) == count and f.name != "pixel_size":
            values[f.name] = tuple(item for p in parts for item in getattr(p, f.name))
        elif isinstance(first, np.ndarray) and first.ndim >= 1 and first.shape[0] == count and f.name != "transform":
            values[f.name] = np.concatenate([getattr(p, f.name) for p in parts])
        else:
            values[f.name] = first
    return type(parts[0])(**values)


@dataclass(frozen=True, eq=False)
class FitOptions(Options):
    """What :func:`fit` measures of a DEM and how it reports the spread of its fit.

    Parameters
    ----------
    lags : sequence of float, optional
        Lag lengths in the DEM's unit (meters when a pixel size is known), as in
        :func:`~anisoterrain.analysis.directional_hurst` (its default window when omitted).
    directions : int or sequence of float
        The number of azimuths ``k * 180 / directions`` (>= 1), or the azimuths in degrees.
    reference_length : float, optional
        L in the DEM's unit (> 0). Default: the geometric mean of the shortest and longest lag,
        where sigma is best determined and least correlated with H; for a model whose family
        changes with L (an AFBF), the L of the smallest cost (:func:`_fitted_reference_length`).
    blocks : int
        Tiles per side (>= 0) for the standard errors (0 or 1: none, reported as NaN).
    mode : {"primitive", "lattice", "interpolate"}
        The estimator's lag vectors. The default, ``"primitive"``, measures each azimuth along
        exact multiples of one lattice vector within a degree of it: a CFBS shows its smooth
        axis only within about a degree (docs/theory.md#finite-scale-anisotropy), and the
        one-window ``"lattice"`` mode borrows nearby lattice directions at short lags, which
        leaves the smooth exponent almost unconstrained (exact CFBS Hx 0.3, Hy 0.7: hy fitted
        at its bound 1.0 in lattice mode, 0.72-0.76 in primitive mode). The model is evaluated
        at every vector actually used, so the fit stays exact in any mode.

    Examples
    --------
    >>> FitOptions(directions=4).azimuths().tolist()
    [0.0, 45.0, 90.0, 135.0]
    >>> FitOptions(blocks=-1)
    Traceback (most recent call last):
    ...
    anisoterrain.AnisoterrainError: blocks must be an integer >= 0, got -1
    """

    lags: Any = None
    directions: Any = DEFAULT_DIRECTIONS
    reference_length: float | None = None
    blocks: int = DEFAULT_BLOCKS
    mode: str = "primitive"

    rules: ClassVar[Mapping[str, Rule]] = {
        "blocks": Integer(minimum=0),
        "reference_length": Real(LENGTH, " (meters)", optional=True),
        "mode": Choice(MODES),
    }

    def _check_together(self):
        if np.ndim(self.directions) == 0:
            object.__setattr__(self, "directions", check_int("directions", self.directions, minimum=1))

    def azimuths(self):
        """The azimuths measured, degrees (``k * 180 / directions`` for a count)."""
        if np.ndim(self.directions) == 0:
            return np.arange(self.directions) * (180.0 / self.directions)
        return np.asarray(self.directions, dtype=float)


def fit(dem, model="cfbs", *, options=None, pixel_size=None, threads=None, **keywords) -> FitResult:
    r"""Fit a terrain model to a DEM's increments in every direction.

    The increments are measured by :func:`anisoterrain.analysis.directional_hurst` (its lag
    vectors and mean absolute increments, at ``directions`` azimuths over half a turn) and the
    model's increment variance is fitted to all of them at once (module docstring):
    ``log E|df| = 0.5 log(2 v(d / L) / pi)``, least squares within the model's bounds.

    A CFBS is fitted with ``p = 1/2`` and ``rho = 0``: its variance depends on p and the sigmas
    only through ``p sigma_x`` and ``(1 - p) sigma_y``, so p is folded into the fitted sigmas
    (a true CFBS(sigma_x, sigma_y, p) fits as sigma_x' = 2 p sigma_x, sigma_y' = 2 (1 - p)
    sigma_y); rho != 0 has no variogram to fit (docs/theory.md#rho-and-the-cross-term). Its
    result is canonical: ``hx <= hy`` and the azimuth of the rough x axis in [0, 180). The
    azimuth is started at six values 30 degrees apart and the best fit kept.

    Parameters
    ----------
    dem : Grid, ndarray, xarray.DataArray, str or PathLike
        Heights, read once by :func:`anisoterrain.grid.as_grid` (a Grid is used as it is; a
        geographic DEM gets metric lags); the blocks of the standard errors are windows of it.
    model : str, Model class or Model
        "cfbs", "fbs", "bands" (hurst and sigma of four bands along 0, 45, 90 and 135 degrees),
        or any model with a :class:`FitSpec` (:func:`fittable_models`); an instance is used as
        the only starting point (and, for Bands, gives the band directions, which are held).
    options : FitOptions, optional
        The ``lags``, the ``directions``, the ``reference_length``, the ``blocks`` of the
        standard errors and the estimator's ``mode`` (:class:`FitOptions`; primitive lag
        vectors at 36 azimuths over analyze's lag window, 3 x 3 blocks, by default).
    pixel_size, threads
        As in :func:`~anisoterrain.analysis.directional_hurst`.
    **keywords
        The fields of ``options``, for a call without it (``fit(dem, "cfbs", blocks=0)``, as in
        earlier releases); not together with it.

    Returns
    -------
    FitResult

    Raises
    ------
    ValueError
        An unknown or unfittable model, a DEM the estimator refuses, a DEM without relief.

    Examples
    --------
    >>> import anisoterrain as at
    >>> dem = at.generate(at.CFBS(0.3, 0.7, azimuth=30.0), 257, seed=2, method="exact")
    >>> r = at.fit(dem, "cfbs", blocks=0)
    >>> round(r.model.hx, 1), abs(r.model.azimuth - 30.0) < 2.0, r.model.hx < r.model.hy
    (0.3, True, True)
    """
    options = take(FitOptions, options, keywords, name="options", function="fit")
    refuse_unknown("fit", keywords)
    cls, template = model_class(model)
    spec = fit_spec(cls)
    from ..grid import as_grid

    grid = as_grid(dem, pixel_size=pixel_size)
    measured = _measure(grid, options.azimuths(), options.lags, options.mode, threads)
    lo, hi = measured.lag_window
    params = _Parameters(cls, spec, template)
    if options.reference_length is not None:
        length, source = options.reference_length, "given"
    elif spec.fit_reference_length:
        length, source = _fitted_reference_length(params, measured, template)
    else:
        length, source = math.sqrt(lo * hi), "lag window"
    problem = _problem(measured, length)
    fitted, cost, residuals = _solve(params, problem, params.starts(template, problem))

    block_models, stderr, method = _block_errors(
        grid, fitted, params, measured, length, options=options, threads=threads
    )
    per_azimuth = tuple(np.split(residuals, problem.splits))
    azimuth = np.asarray(measured.azimuth, dtype=float)
    predicted = fitted.predicted_hurst(azimuth, measured.world_lag_vectors(), reference_length=length)
    return FitResult(
        model=fitted,
        reference_length=float(length),
        units=measured.units,
        parameters=params.names,
        stderr=stderr,
        stderr_method=method,
        block_models=block_models,
        azimuth=azimuth,
        measured_hurst=np.asarray(measured.hurst, dtype=float),
        predicted_hurst=np.asarray(predicted, dtype=float),
        residuals=per_azimuth,
        rms_residual=np.array([float(np.sqrt(np.mean(r**2))) if r.size else math.nan for r in per_azimuth]),
        lag_window=(float(lo), float(hi)),
        note=spec.note,
        analysis=measured,
        cost=cost,
        reference_length_source=source,
    )


#: The reference lengths scanned by :func:`_fitted_reference_length`: the lag window's middle
#: times 4^k, k = 0 .. 7 (up to 16384 times the middle: a topothesy constant far above the lags).
_REFERENCE_SCAN = tuple(4.0**k for k in range(8))
#: ... and the fitted L is kept only when it lowers the cost by this share against the middle.
_REFERENCE_GAIN = 0.01


def _fitted_reference_length(
    params: _Parameters, measured: DirectionalHurst, template: Model | None
) -> tuple[float, str]:
    """(L, how it was found): the reference length whose best fit has the smallest cost, a scan of L over
    :data:`_REFERENCE_SCAN` times the lag window's middle (each fit started from the previous
    one's model), then a bounded Brent search of log L between the scan's neighbours of its best
    (to 5 % in L). An exact AFBF field (beta 0.5 + 0.2 cos 2(theta - 30), topothesy constant at
    1024 m, 513^2 at 2 m): the cost has a shallow minimum at 0.75 to 3 times the true L, and the
    center is within 1 degree of its value at the true L from L / 5 up (docs/fit.md). An L that
    lowers the cost by less than :data:`_REFERENCE_GAIN` against the middle is not taken (an
    isotropic field: L and the topothesy are then one parameter)."""
    from scipy.optimize import minimize_scalar

    lo, hi = measured.lag_window
    middle = math.sqrt(lo * hi)
    cache: dict[float, float] = {}
    previous = [template]

    def cost(log_length):
        if log_length not in cache:
            problem = _problem(measured, math.exp(log_length))
            count = None if previous[0] is template else 1
            model, value, _ = _solve(params, problem, params.starts(previous[0], problem, count=count))
            previous[0] = model
            cache[log_length] = value
        return cache[log_length]

    logs = [math.log(middle * f) for f in _REFERENCE_SCAN]
    costs = [cost(x) for x in logs]
    k = int(np.argmin(costs))
    bounds = (logs[max(k - 1, 0)], logs[min(k + 1, len(logs) - 1)])
    found = minimize_scalar(cost, bounds=bounds, method="bounded", options={"xatol": 0.05})
    best = min([(c, x) for x, c in cache.items()] + [(float(found.fun), float(found.x))])
    # An isotropic field has one parameter in L and tau: keep the middle unless L earns its place.
    if not best[0] < (1.0 - _REFERENCE_GAIN) * costs[0]:
        return middle, "lag window (no L lowers the cost)"
    if best[1] > logs[-1] - 0.1:
        return math.exp(best[1]), "fitted, at the end of the scan: not determined by the data"
    return math.exp(best[1]), "fitted"


def _block_errors(grid, fitted, params, measured, length, *, options, threads):
    """(block models, stderr per parameter, method): the spread of the block fits (``options``
    the :class:`FitOptions`: its blocks, azimuths and mode)."""
    blocks, mode, directions = options.blocks, options.mode, options.azimuths()
    nan = {name: math.nan for name in params.names}
    if blocks < 2:
        return (), nan, "none (blocks < 2)"
    lo, hi = measured.lag_window
    count = max(len(l) for l in measured.lags)
    lags = np.geomspace(lo, hi, max(count, 3))
    models = []
    try:
        for block in _blocks(grid, blocks):
            result = _measure(block, directions, lags, mode, threads)
            problem = _problem(result, length)
            model, _, _ = _solve(params, problem, params.starts(fitted, problem, count=1))
            models.append(_aligned(model, fitted, params))
    except ValueError as err:
        return (), nan, f"none ({blocks} x {blocks} blocks: {err})"
    values = np.array([[params.value(m, n) for n in params.names] for m in models])
    # angles within half a period of the fit's (a model may store them in a range of its own)
    for i, name in enumerate(params.names):
        if name in params.spec.angles:
            period, target = params.spec.angles[name], params.value(fitted, name)
            values[:, i] = target + ((values[:, i] - target + period / 2) % period - period / 2)
    spread = values.std(axis=0, ddof=1) / math.sqrt(len(models))
    method = f"spread over {blocks} x {blocks} blocks (std of the block fits / sqrt({len(models)}))"
    return tuple(models), dict(zip(params.names, (float(s) for s in spread))), method
