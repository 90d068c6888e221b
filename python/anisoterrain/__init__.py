"""anisoterrain: anisotropic fractal terrain.

Generate fractional Brownian surfaces (FBS) and the combined fractal Brownian surfaces (CFBS)
of Xia, Zhou & Yao (2009) by random midpoint displacement, measure their fractal exponent in
every direction, and simulate what a SAR sees of them.
"""

from importlib.metadata import PackageNotFoundError
from importlib.metadata import version as _version

try:
    __version__ = _version("anisoterrain")
except PackageNotFoundError:  # running from a source tree without installing
    __version__ = "0.0.0+unknown"

from .band_models import AFBF, Bands
from .generate import generate, generate_dask, regenerate
from .models import CFBS, FBM1D, FBS, Model, model_from_dict
from .refine import refine, refine_dask

__all__ = [
    "AFBF",
    "CFBS",
    "FBM1D",
    "FBS",
    "Bands",
    "Model",
    "__version__",
    "generate",
    "generate_dask",
    "model_from_dict",
    "refine",
    "refine_dask",
    "regenerate",
]

from .fit import fit

__all__ += ["fit"]
