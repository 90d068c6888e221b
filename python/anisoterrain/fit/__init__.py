"""Fit a model to a DEM: the model's increment variance against the DEM's increments (``engine``);
the model the data prefer by an information criterion (``choice``).

Which classes can be fitted is declared with the models (:mod:`anisoterrain.models.spec`,
:mod:`anisoterrain.models.registry`); the names are re-exported here for the callers that know them
from this package.
"""

from ..models.registry import fit_spec, fittable_models, register
from ..models.spec import FitSpec, FlatParameters
from .choice import DEFAULT_CANDIDATES, ModelChoice, fit_best
from .engine import DEFAULT_BLOCKS, DEFAULT_DIRECTIONS, MIN_DIRECTIONS, FitOptions, FitResult, fit

__all__ = [
    "DEFAULT_BLOCKS",
    "DEFAULT_CANDIDATES",
    "DEFAULT_DIRECTIONS",
    "MIN_DIRECTIONS",
    "FitOptions",
    "FitResult",
    "FitSpec",
    "FlatParameters",
    "ModelChoice",
    "fit",
    "fit_best",
    "fit_spec",
    "fittable_models",
    "register",
]
