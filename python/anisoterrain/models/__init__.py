"""Terrain models: each a small class that defines its increment variance.

- ``base``: :class:`Model` (the interface: parameters with declared bounds, the increment variance
  ``v(d)``, the displacement deviations of the generators), :class:`FBS`, :class:`CFBS`, :class:`FBM1D`;
- ``bands``: :class:`Bands` (sums of 1D fBm along lattice directions) and :class:`AFBF` (a Hurst function
  of the direction, approximated by bands);
- ``scale_break``: :class:`ScaleBreakFBS` (two Hurst exponents, below and above a break length) and its
  anisotropic forms :class:`AnisotropicScaleBreak` (a stretched lag) and :class:`CFBSScaleBreak` (a CFBS of two-regime processes);
- ``spec``: which classes :func:`anisoterrain.fit` can fit and how (:class:`FitSpec`, the registry);
- ``ridges``: the ridge direction of each model, as a compass bearing.

Theory, generators, fits and plots all work from a model's one definition of its increment variance.
"""

from .bands import (  # noqa: F401
    AFBF,
    AFBF_FIT_NAMES,
    FIT_AZIMUTHS,
    FIT_CELLS,
    MAX_BANDS,
    MAX_COMPONENT,
    QUADRATURE_CELLS,
    SHAPES,
    Bands,
    afbf_anisotropy,
    afbf_directions,
    cos_power_integral,
    default_azimuths,
    lattice_azimuth,
    lattice_direction,
    nearest_lattice_direction,
    shape_values,
)

# Every public name of the modules this package was made from, as before the split into modules.
from .base import (  # noqa: F401
    ANGLE,
    CFBS,
    CORRELATION,
    FBM1D,
    FBS,
    HURST,
    SIGMA,
    WEIGHT,
    Bounds,
    Model,
)
from .registry import fit_spec, fittable_models, model_from_dict, register
from .ridges import ridge_bearing
from .scale_break import AnisotropicScaleBreak, CFBSScaleBreak, ScaleBreakFBS
from .spec import FitSpec, FlatParameters

__all__ = [
    "AFBF",
    "CFBS",
    "FBM1D",
    "FBS",
    "AnisotropicScaleBreak",
    "Bands",
    "CFBSScaleBreak",
    "FitSpec",
    "FlatParameters",
    "Model",
    "ScaleBreakFBS",
    "fit_spec",
    "fittable_models",
    "model_from_dict",
    "register",
    "ridge_bearing",
]
