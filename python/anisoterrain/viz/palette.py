"""Colours shared by the figures (:mod:`anisoterrain.viz.landforms`) and the 3D view
(:mod:`anisoterrain.viz.view`), so that a river of one order looks the same in both."""

from __future__ import annotations

import numpy as np

__all__ = ["LAKE_COLOUR", "order_colours"]

#: Colour (RGB in [0, 1]) of the lakes: the filled depressions.
LAKE_COLOUR = (0.25, 0.78, 0.95)


def order_colours(orders: int) -> np.ndarray:
    """RGB colours in [0, 1] of the Strahler orders 1 .. ``orders`` (row k - 1 for order k): blues
    from light to dark, so the trunk streams stand out."""
    import matplotlib

    blues = matplotlib.colormaps["Blues"]
    return np.asarray(blues(np.linspace(0.6, 1.0, max(int(orders), 1)))[:, :3])
