"""Random midpoint displacement generators: 2D nets for any model, and the CFBS's 1D pair.

The Rust core does the subdivision; this module turns a model's increment variance into the
displacement deviations it needs (docs/theory.md#displacement-variance): a new node M whose parents sit at offsets
a_1 .. a_n from it deviates from the parents' mean by

    Var[f(M) - mean_k f(M + a_k)] = (1/n) sum_k v(a_k) - (1/(2 n^2)) sum_{k != l} v(a_k - a_l),

which is v(h/2) - v(h)/4 for the two ends of an edge h (eq 5 for fBm) and the diamond
formula of docs/theory.md#displacement-variance for the four corners of a square.
"""

from __future__ import annotations

import math

import numpy as np

from .._shared import _core
from .._shared.errors import AnisoterrainError
from .._shared.typing import Dtype, Net
from ..models.base import CFBS, FBM1D, Model
from .cfbs_lattice import cfbs_axes, compose_cfbs
from .geometry import Geometry

__all__ = ["NETS", "cfbs_axes", "compose_cfbs", "displacement_table", "mpd_heights", "stencil_variance"]

_HALF = 0.5
_EDGE_X = [(-_HALF, 0.0), (_HALF, 0.0)]
_EDGE_Y = [(0.0, -_HALF), (0.0, _HALF)]
_DIAGONAL = [(-_HALF, -_HALF), (_HALF, _HALF)]
_CORNERS = [(-_HALF, -_HALF), (_HALF, -_HALF), (-_HALF, _HALF), (_HALF, _HALF)]
_DIAMOND = _EDGE_X + _EDGE_Y

# Parents of each kind of new node, in units of the coarse spacing, as (dx, dy):
# (horizontal edge midpoint, vertical edge midpoint, centre). Mirrors mpd2d.rs's table.
NETS = {
    "triangle": (_EDGE_X, _EDGE_Y, _DIAGONAL),
    "quad": (_EDGE_X, _EDGE_Y, _CORNERS),
    "diamond-square": (_DIAMOND, _DIAMOND, _CORNERS),
}


def stencil_variance(variance, offsets) -> float:
    """Variance of a node minus the mean of its parents at ``offsets`` (lags in units of L).

    ``variance(dx, dy)`` is a model's increment variance.
    """
    a = np.asarray(offsets, dtype=float)
    n = len(a)
    # math.fsum is correctly rounded: the table does not depend on summation order or SIMD.
    to_parents = math.fsum(np.ravel(variance(a[:, 0], a[:, 1]))) / n
    diff = a[:, None, :] - a[None, :, :]
    off_diagonal = ~np.eye(n, dtype=bool)
    between = math.fsum(np.ravel(variance(diff[..., 0], diff[..., 1]))[off_diagonal.ravel()])
    return float(to_parents - between / (2.0 * n * n))


def _sd(variance_value: float, what: str) -> float:
    if variance_value < -1e-12 * max(1.0, abs(variance_value)):
        raise AnisoterrainError(f"the model gives a negative displacement variance ({variance_value:g}) for {what}")
    return float(np.sqrt(max(variance_value, 0.0)))


def displacement_table(model: Model, net: str, world_scale: int, reference_length: float):
    """(coarse_sd, table) for a 2D MPD world: table[k] = deviations of level k+1's
    (horizontal, vertical, centre) nodes, coarse to fine. Lengths in pixels."""
    if net not in NETS:
        raise AnisoterrainError(f"net must be one of {sorted(NETS)}, got {net!r}")
    levels = int(world_scale).bit_length() - 1
    table = np.empty((levels, 3))
    for k in range(levels):
        spacing = (world_scale >> k) / reference_length
        for kind, offsets in enumerate(NETS[net]):
            var = stencil_variance(model.increment_variance, np.asarray(offsets) * spacing)
            table[k, kind] = _sd(var, f"level {k + 1} of the {net} net")
    coarse = _sd(0.5 * float(model.increment_variance(world_scale / reference_length, 0.0)), "the coarsest lattice")
    return coarse, table


def mpd_heights(model: Model, geometry: Geometry, *, seed: int, net: Net, dtype: Dtype, threads=None, stream=1):
    """Heights by MPD: the separable 1D pair for a CFBS (eq 10), a 2D net otherwise; every
    draw from normal stream version ``stream``."""
    if isinstance(model, CFBS):
        axes = cfbs_mpd_axes(model, geometry, seed=seed, threads=threads, stream=stream)
        return compose_cfbs(model, geometry, axes, dtype=dtype, threads=threads)
    coarse, table = displacement_table(model, net, geometry.world_scale, geometry.reference_length)
    return _core.mpd2d(net, seed, geometry.world_scale, coarse, table, geometry.window, dtype, threads, stream)


def _table_1d(process: FBM1D, world_scale: int, reference_length: float):
    levels = int(world_scale).bit_length() - 1
    table = np.empty(levels)
    for k in range(levels):
        spacing = (world_scale >> k) / reference_length
        var = stencil_variance(
            lambda dx, dy: process.increment_variance(np.hypot(dx, dy)), [(-spacing / 2, 0), (spacing / 2, 0)]
        )
        table[k] = _sd(var, f"level {k + 1} of a 1D process")
    coarse = _sd(0.5 * float(process.increment_variance(world_scale / reference_length)), "the coarsest 1D lattice")
    return coarse, table


def cfbs_mpd_axes(model: CFBS, geometry: Geometry, *, seed: int, threads=None, stream=1):
    """Node values of Bx and By by 1D MPD, over the spans the window reads.

    The 1D lattices have spacing ``delta`` pixels, their coarsest nodes lie every
    ``world_scale`` pixels, and their draws are correlated with coefficient rho node by node.
    """
    delta, (u0, nu), (w0, nw) = cfbs_axes(model, geometry)
    scale = int(round(geometry.world_scale / delta))
    length = geometry.reference_length / delta
    mix_y = (model.rho, float(np.sqrt(1.0 - model.rho**2)))
    cx, tx = _table_1d(model.bx, scale, length)
    cy, ty = _table_1d(model.by, scale, length)
    bx = _core.mpd1d(seed, scale, cx, tx, (1.0, 0.0), u0, nu, threads, stream)
    by = _core.mpd1d(seed, scale, cy, ty, mix_y, w0, nw, threads, stream)
    return (u0, bx), (w0, by)
