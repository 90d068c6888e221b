"""The CFBS's two 1-D lattices and their composition into a terrain (eq 10).

A CFBS is ``f(x, y) = p Bx(u) + (1 - p) By(w)`` with ``(u, w)`` the grid coordinates turned by
the model's azimuth (:class:`anisoterrain.models.CFBS`, ``docs/theory.md#cfbs-separable-sum``).
Every CFBS generator draws the node values of Bx and By on 1-D lattices of spacing
:func:`lattice_spacing` pixels over the spans :func:`cfbs_axes` names, and
:func:`compose_cfbs` (the core's composition) sums them over the window: the 1-D MPD pair of
:mod:`.mpd` and the exact Davies-Harte pair of :mod:`.exact` share these lattices.
"""

from __future__ import annotations

from .._shared import _core
from .._shared.typing import Dtype
from ..models.base import CFBS
from .geometry import Geometry

__all__ = ["cfbs_axes", "compose_cfbs", "lattice_spacing"]


def lattice_spacing(model: CFBS) -> float:
    """Spacing of the CFBS's 1D lattices, in pixels: 1 when the model's axes are the grid's,
    so every pixel is a node; a quarter pixel otherwise, so that interpolating between nodes
    smooths the processes only below a quarter of a pixel."""
    return 1.0 if float(model.azimuth) % 90.0 == 0.0 else 0.25


def cfbs_axes(model: CFBS, geometry: Geometry, window=None):
    """(delta, (u_start, u_count), (w_start, w_count)) of the 1D lattices."""
    delta = lattice_spacing(model)
    u, w = _core.cfbs_spans(model.p, float(model.azimuth), delta, geometry.window if window is None else window)
    return delta, u, w


def compose_cfbs(model: CFBS, geometry: Geometry, axes, *, dtype: Dtype, threads=None):
    """p Bx(u) + (1 - p) By(w) over the window, from node values ``((u0, bx), (w0, by))``."""
    delta, _, _ = cfbs_axes(model, geometry)
    (u0, bx), (w0, by) = axes
    return _core.cfbs_compose(model.p, float(model.azimuth), delta, u0, bx, w0, by, geometry.window, dtype, threads)
