r"""Local, separable, exactly mean-preserving (or node-interpolating) upsampling operators.

:func:`anisoterrain.refine.refine` needs a linear operator ``P`` from a coarse grid to a grid
``F`` times finer with ``B P = I``: the ``F x F`` block means ``B`` of ``P(c)`` are ``c``
(``condition="mean"``), or the samples at the coarse nodes ``Q`` of ``P(c)`` are ``c``
(``condition="point"``). Both are separable, ``P = P_y \otimes P_x``, so ``B P = (b_y p_y)
\otimes (b_x p_x)`` and the 1-D identity ``b p = I`` is enough. Each 1-D operator maps the unit
``i`` (a coarse cell or a coarse node) to its ``F`` fine samples ``j = 0 .. F-1`` through the
same five weights ``W[j, k]`` on ``c[i - 2 .. i + 2]`` for every unit: a convolution, so any
window of the fine grid needs only two units of the coarse grid around it.

Mean (histopolation). Inside a coarse cell, in the cell's coordinate ``xi`` in [0, 1], the fine
heights are the averages over the sub-cells ``[j/F, (j+1)/F]`` of the quartic

.. math::

    s(\xi) = a_L h_{00} + a_R h_{01} + d_L h_{10} + d_R h_{11}
             + \Big(c_i - \frac{a_L + a_R}{2} - \frac{d_L - d_R}{12}\Big)\, 30\,\xi^2 (1-\xi)^2

(the cubic Hermite basis ``h`` plus a bubble of unit integral that vanishes with its slope at
both ends), with the edge values and slopes of the piecewise parabolic method (Colella and
Woodward 1984, eq 1.6, the fourth-order edge value from cell means), the same on both sides of
each edge:

.. math::

    a_{i+1/2} = \tfrac{7}{12}(c_i + c_{i+1}) - \tfrac{1}{12}(c_{i-1} + c_{i+2}), \qquad
    d_{i+1/2} = \tfrac{1}{12}\big(15 (c_{i+1} - c_i) - (c_{i+2} - c_{i-1})\big).

``s`` integrates to ``c_i`` over its cell by construction (the Hermite part integrates to
``(a_L + a_R)/2 + (d_L - d_R)/12``), so the ``F`` sub-cell averages have mean ``c_i``
exactly; ``s`` and its slope are continuous across cell edges (no block seams), and it
reproduces polynomials up to degree 3 (the cell means of a cubic give that cubic).

Point (interpolation). The fine samples at ``t = j / F`` between nodes ``i`` and ``i + 1`` are
the Catmull-Rom cubic (Keys 1981, ``a = -1/2``): weights ``(0, 1, 0, 0)`` at ``t = 0``, so the
nodes are kept exactly; C1, reproduces quadratics.

Edges: the coarse grid is extended by two units on each side by linear extrapolation
(``c_{-q} = c_0 + q (c_0 - c_1)``), which keeps planes exactly planar up to the border, so the
border units are refined by the same weights as the inner ones (no ring). Whatever the
extension, the block means stay exact: the weights of the other units sum to zero over a block.
"""

from __future__ import annotations

import functools

import numpy as np
from numpy.polynomial import polynomial as poly

__all__ = ["CONDITIONS", "HALO", "apply_axis", "block_reduce", "extend", "weights"]

CONDITIONS = ("mean", "point")

#: Units of the coarse grid a fine sample reads on each side of its own.
HALO = 2


@functools.lru_cache(maxsize=64)
def _weights(condition: str, factor: int) -> np.ndarray:
    if condition == "mean":
        return _mean_weights(factor)
    return _point_weights(factor)


def weights(condition: str, factor: int) -> np.ndarray:
    """The (factor, 5) weights ``W[j, k]`` on ``c[i - 2 + k]`` of fine sample ``j`` of unit ``i``.

    >>> w = weights("mean", 4)
    >>> np.allclose(w.mean(axis=0), [0, 0, 1, 0, 0])
    True
    >>> weights("point", 4)[0].tolist()
    [0.0, 0.0, 1.0, 0.0, 0.0]
    """
    out = _weights(condition, int(factor)).copy()
    out.setflags(write=False)
    return out


def _mean_weights(factor):
    # Coefficients of a_L, a_R, d_L, d_R on c[i-2 .. i+2].
    a_left = np.array([-1, 7, 7, -1, 0]) / 12.0
    a_right = np.array([0, -1, 7, 7, -1]) / 12.0
    d_left = np.array([1, -15, 15, -1, 0]) / 12.0
    d_right = np.array([0, 1, -15, 15, -1]) / 12.0
    centre = np.array([0, 0, 1, 0, 0], dtype=float)
    bubble_coef = centre - (a_left + a_right) / 2 - (d_left - d_right) / 12
    # Polynomials in xi (increasing powers): the Hermite basis and the bubble.
    h00, h01 = [1, 0, -3, 2], [0, 0, 3, -2]
    h10, h11 = [0, 1, -2, 1], [0, 0, -1, 1]
    bubble = poly.polymul([0, 0, 30], poly.polypow([1, -1], 2))
    basis = [(h00, a_left), (h01, a_right), (h10, d_left), (h11, d_right), (bubble, bubble_coef)]
    edges = np.arange(factor + 1) / factor
    out = np.zeros((factor, 5))
    for p, coef in basis:
        primitive = poly.polyval(edges, poly.polyint(p))
        out += np.outer(np.diff(primitive) * factor, coef)
    return out


def _point_weights(factor):
    t = np.arange(factor) / factor
    out = np.zeros((factor, 5))
    out[:, 1] = (-(t**3) + 2 * t**2 - t) / 2
    out[:, 2] = (3 * t**3 - 5 * t**2 + 2) / 2
    out[:, 3] = (-3 * t**3 + 4 * t**2 + t) / 2
    out[:, 4] = (t**3 - t**2) / 2
    out[0] = (0.0, 0.0, 1.0, 0.0, 0.0)
    return out


def extend(values, axis, before, after):
    """``values`` (float64) with ``before``/``after`` units (0 to 2) added along ``axis`` by
    linear extrapolation from the two units at that end: ``c_{-q} = c_0 + q (c_0 - c_1)``."""
    values = np.moveaxis(np.asarray(values, dtype=np.float64), axis, 0)
    parts = []
    if before:
        step = values[0] - values[1]
        parts += [values[0] + q * step for q in range(before, 0, -1)]
    parts.append(values)
    if after:
        step = values[-1] - values[-2]
        parts += [values[-1] + q * step for q in range(1, after + 1)]
    stacked = np.concatenate([p[None] if p.ndim == values.ndim - 1 else p for p in parts], axis=0)
    return np.moveaxis(stacked, 0, axis)


def apply_axis(values, axis, w):
    """The 1-D operator along ``axis`` of a 2-D float64 array that has :data:`HALO` extra units
    on each side of that axis: ``n + 4`` units in, ``n * F`` fine samples out.

    Sample ``j`` of unit ``i`` is ``sum_k W[j, k] c[i + k]``, summed in the order k = 0..4 (zero
    weights skipped) by elementwise NumPy operations, so every sample gets the same bits in any
    window of the grid.
    """
    factor = w.shape[0]
    units = values.shape[axis] - 2 * HALO
    if axis == 0:
        out = np.zeros((units, factor, values.shape[1]))
        pick = lambda k: values[k : k + units, None, :]
        put = lambda j: out[:, j, :]
    else:
        out = np.zeros((values.shape[0], units, factor))
        pick = lambda k: values[:, k : k + units, None]
        put = lambda j: out[:, :, j]
    for k in range(2 * HALO + 1):
        column = w[:, k]
        if not np.any(column):
            continue
        shifted = pick(k)[:, 0, :] if axis == 0 else pick(k)[:, :, 0]
        for j in range(factor):
            if column[j] != 0.0:
                target = put(j)
                target += column[j] * shifted
    return out.reshape((units * factor, values.shape[1]) if axis == 0 else (values.shape[0], units * factor))


def block_reduce(fine, condition, factor):
    """The coarse view of a fine window that starts at a unit's first sample: the ``F x F``
    block means (summed in a fixed order, then divided by F^2) or the samples at the nodes."""
    factor = int(factor)
    if condition == "point":
        return np.asarray(fine[::factor, ::factor], dtype=np.float64)
    rows, cols = fine.shape[0] // factor, fine.shape[1] // factor
    total = np.zeros((rows, cols))
    for a in range(factor):
        for b in range(factor):
            total += fine[a : rows * factor : factor, b : cols * factor : factor]
    return total / float(factor * factor)
