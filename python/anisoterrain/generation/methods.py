"""Height generators, by method name.

Each entry is ``fn(model, geometry, *, seed, net, dtype, threads) -> ndarray (rows, cols)``
for the window of ``geometry``; :func:`anisoterrain.generate` dispatches here.
"""

from .bands import with_bands
from .exact import exact_cfbs_heights, spectral_heights, stein_heights
from .fourier import fourier_heights
from .mpd import mpd_heights
from .periodic import periodic_heights

METHODS = with_bands(
    {
        "mpd": mpd_heights,
        "exact": exact_cfbs_heights,
        "stein": stein_heights,
        "spectral": spectral_heights,
        "periodic": periodic_heights,
        "fourier": fourier_heights,
    }
)

__all__ = ["METHODS"]
