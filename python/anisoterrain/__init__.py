"""anisoterrain: anisotropic fractal terrain.

Generate fractional Brownian surfaces (FBS) and the combined fractal Brownian surfaces (CFBS)
of Xia, Zhou & Yao (2009) by random midpoint displacement, measure their fractal exponent in
every direction, and simulate what a SAR sees of them.
"""

from importlib.metadata import PackageNotFoundError, version as _version

try:
    __version__ = _version("anisoterrain")
except PackageNotFoundError:  # running from a source tree without installing
    __version__ = "0.0.0+unknown"

from .models import CFBS, FBM1D, FBS, Model, model_from_dict
from .band_models import AFBF, Bands
from .generate import generate, generate_dask, regenerate
from .refine import refine, refine_dask

__all__ = ["__version__", "Model", "FBM1D", "FBS", "CFBS", "Bands", "AFBF", "model_from_dict", "generate", "regenerate", "generate_dask", "refine", "refine_dask"]

from .fit import fit  # noqa: E402

__all__ += ["fit"]
