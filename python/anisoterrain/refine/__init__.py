"""Refine: conditional refinement of a coarse DEM to a finer grid (``conditional``), with the
histopolation (cell-mean) interpolation it starts from (``histopolation``)."""

# Every public name of the modules this package was made from, as before the split into modules.
from .conditional import (  # noqa: F401
    BAND_POINTS,
    CONDITIONS,
    LARGE_LAGS,
    MAX_SUBGRID_HURST,
    MIN_ROUGHNESS_RATIO,
    PRIOR_ROUGHNESS_RATIO,
    PROBE_UNITS,
    SMALL_LAGS,
    RefineSpec,
    SubgridModel,
    block_mean,
    refine,
    refine_dask,
    refine_from_attrs,
    subgrid_model,
)

__all__ = [
    "CONDITIONS",
    "MAX_SUBGRID_HURST",
    "PRIOR_ROUGHNESS_RATIO",
    "RefineSpec",
    "SubgridModel",
    "block_mean",
    "refine",
    "refine_dask",
    "refine_from_attrs",
    "subgrid_model",
]
