"""anisoterrain: anisotropic fractal terrain.

Generate fractional Brownian surfaces (FBS) and the combined fractal Brownian surfaces (CFBS)
of Xia, Zhou & Yao (2009) by random midpoint displacement, measure their fractal exponent in
every direction, and simulate what a SAR sees of them.

The package is built in layers, each importing only the layers below it (ARCHITECTURE.md):
``_shared`` (the compiled core, errors, checks, directions, geodesy), ``io`` (every format),
``grid`` (the one DEM reader), ``models``, ``generation``, ``analysis``, ``fit`` and ``refine``,
``landforms``, ``sar``, ``viz``, ``workflows`` and ``cli`` on top. This module only re-exports the
public API.
"""

from . import _compat
from ._shared.errors import AnisoterrainError
from ._shared.version import __version__
from .fit import FitOptions, fit
from .generation import GenerationSpec, generate, generate_dask, regenerate
from .models import AFBF, CFBS, FBM1D, FBS, Bands, Model, model_from_dict
from .refine import RefineSpec, refine, refine_dask
from .workflows import generate_like

__all__ = [
    "AFBF",
    "CFBS",
    "FBM1D",
    "FBS",
    "AnisoterrainError",
    "Bands",
    "FitOptions",
    "GenerationSpec",
    "Model",
    "RefineSpec",
    "__version__",
    "fit",
    "generate",
    "generate_dask",
    "generate_like",
    "model_from_dict",
    "refine",
    "refine_dask",
    "regenerate",
]

_compat.install()
