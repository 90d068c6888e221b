"""Analysis: the fractal exponent in every direction, the anisotropy index, scales and Hurst functions.

- ``directional``: :func:`directional_hurst` (eq 6-9), :func:`dominant_direction`, :func:`anisotropy_index`
  (eq 18), :func:`verdict`; the estimator's options: :class:`EstimatorSpec`;
- ``lattice``: the lattice geometry of the lag vectors the estimator uses;
- ``scale``: H by scale and the scale break (:func:`hurst_by_scale`);
- ``hurst_function``: the periodogram sector estimate of beta(theta) (:func:`hurst_function`);
- ``summary``: one direction summary with bootstrap intervals on H(theta) and V, the principal axis and
  one verdict (:func:`direction_summary`, :class:`BootstrapSpec`).
"""

# Every public name of the modules this package was made from, as before the split into modules.
from .directional import (  # noqa: F401
    DEFAULT_ANGLE_TOLERANCE,
    DEFAULT_LAGS_PER_OCTAVE,
    DEFAULT_MAX_LAG_FRACTION,
    DEFAULT_MIN_LONGEST_LAG,
    DETRENDS,
    MAX_DIRECTIONS,
    MIN_LAGS,
    MIN_MEAN_HURST,
    MIN_PAIRS,
    MODES,
    MOMENTS,
    ORDERS,
    WINDOW_LAGS_PER_OCTAVE,
    DirectionalHurst,
    DominantDirection,
    EstimatorSpec,
    anisotropy_index,
    default_lags,
    detrended,
    directional_hurst,
    dominant_direction,
    is_anisotropic,
    lattice_direction,
    mean_abs_scale,
    meters_per_degree,
    numpy_increment_sums,
    numpy_increment_sums2,
    smoothest_azimuth,
    verdict,
)
from .hurst_function import HurstFunction, hurst_function
from .scale import HurstByScale, ScaleBreak, hurst_by_scale
from .summary import BootstrapSpec, DirectionSummary, direction_summary

__all__ = [
    "DEFAULT_ANGLE_TOLERANCE",
    "DEFAULT_LAGS_PER_OCTAVE",
    "DEFAULT_MAX_LAG_FRACTION",
    "DEFAULT_MIN_LONGEST_LAG",
    "DETRENDS",
    "MODES",
    "MOMENTS",
    "ORDERS",
    "WINDOW_LAGS_PER_OCTAVE",
    "BootstrapSpec",
    "DirectionSummary",
    "DirectionalHurst",
    "DominantDirection",
    "EstimatorSpec",
    "HurstByScale",
    "HurstFunction",
    "ScaleBreak",
    "anisotropy_index",
    "default_lags",
    "detrended",
    "direction_summary",
    "directional_hurst",
    "dominant_direction",
    "hurst_by_scale",
    "hurst_function",
    "is_anisotropic",
    "lattice_direction",
    "mean_abs_scale",
    "meters_per_degree",
    "numpy_increment_sums",
    "numpy_increment_sums2",
    "smoothest_azimuth",
    "verdict",
]
