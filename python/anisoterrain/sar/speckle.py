"""Multiplicative speckle: intensity times a Gamma(L, 1/L) variable, reproducible from a seed.

Fully developed speckle makes the intensity of one look exponentially distributed about its
mean; the average of L independent looks follows Gamma(L, 1/L) (mean 1, variance 1/L), so the
equivalent number of looks mean^2 / variance is L (Goodman 1976; Oliver & Quegan 1998, ch. 4).

Each pixel draws its variable from its own counter-based stream (process 7 of the project's
generator): with 2L standard normals g_1 ... g_2L of the node, an Exp(1) variable is
(g_{2k-1}^2 + g_{2k}^2) / 2, and the Gamma(L, 1/L) variable is the mean of L of them,

.. math:: F = \\frac{1}{2L} \\sum_{i=1}^{2L} g_i^2 .

The value of a pixel depends only on (seed, its row and column in the world), so a window of a
larger image gets the same speckle as the same part of the whole.

References
----------
Goodman, J. W. (1976). Some fundamental properties of speckle. J. Opt. Soc. Am. 66(11), 1145-1150.
Oliver, C. & Quegan, S. (1998). Understanding Synthetic Aperture Radar Images. Artech House.
"""

from __future__ import annotations

import numpy as np

from .._shared.validate import check_int, check_seed

__all__ = ["PROCESS_SPECKLE", "apply_speckle", "speckle_factors"]

#: The generator's process number for speckle (crates/anisoterrain-core/src/rng.rs).
PROCESS_SPECKLE = 7


def speckle_factors(shape, looks, seed, origin=(0, 0)):
    """Gamma(L, 1/L) factors for a grid of ``shape`` whose node (0, 0) is ``origin`` in the world.

    Parameters
    ----------
    shape : (rows, cols)
    looks : int
        Number of looks L >= 1.
    seed : int
        Seed in [0, 2^64).
    origin : (int, int)
        (row, col) of the first node, so that windows of one image share its speckle.

    Returns
    -------
    ndarray (rows, cols), float64
        Independent Gamma(L, 1/L) variables (mean 1, variance 1/L).

    Examples
    --------
    >>> f = speckle_factors((64, 64), 4, seed=3)
    >>> bool((f == speckle_factors((64, 64), 4, seed=3)).all()), f.shape
    (True, (64, 64))
    >>> bool((speckle_factors((2, 3), 4, 3, origin=(10, 20)) == f[10:12, 20:23]).all())
    True
    """
    from .._shared import _core

    looks = check_int("looks", looks, minimum=1)
    seed = check_seed(seed)
    rows, cols = (int(n) for n in shape)
    return _core.sar_speckle_factors(seed, PROCESS_SPECKLE, (int(origin[0]), int(origin[1]), rows, cols), looks)


def apply_speckle(intensity, looks, seed, origin=(0, 0)):
    """``intensity`` times independent Gamma(L, 1/L) factors (see :func:`speckle_factors`).

    Examples
    --------
    >>> out = apply_speckle(np.full((256, 256), 2.0), 1, seed=0)
    >>> bool(1.9 < out.mean() < 2.1)
    True
    """
    intensity = np.asarray(intensity, dtype=np.float64)
    return intensity * speckle_factors(intensity.shape, looks, seed, origin)
