"""Height generators, by method name.

Each entry is ``fn(model, geometry, *, seed, net, dtype, threads) -> ndarray (rows, cols)``
for the window of ``geometry``; :func:`anisoterrain.generate` dispatches here.
"""

from .mpd import mpd_heights

METHODS = {
    "mpd": mpd_heights,
}

__all__ = ["METHODS"]
