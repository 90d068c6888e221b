"""Lattice geometry of the directional estimator: which lag vectors measure an azimuth.

In lattice mode an azimuth is measured along the shortest primitive integer vector of the pixel
lattice whose world direction (non-square pixels included) is within a tolerance of it, and
along integer multiples of that vector, each with its true length
(docs/theory.md#estimator-lattice-geometry). In interpolate mode the lags lie exactly on the
azimuth, at real pixel offsets. A plan lists, per azimuth, the lag vectors that fit in the DEM,
their lengths and the lengths that do not fit.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

__all__ = ["DEFAULT_ANGLE_TOLERANCE", "Plan", "angle_deg", "wrap", "lattice_direction", "plan_lattice", "plan_interpolate"]

#: Largest angle, in degrees, between an azimuth and the lattice vector used for it.
DEFAULT_ANGLE_TOLERANCE = 1.0
# Lattice vectors searched: components up to this many pixels.
_SEARCH_RADIUS = 64


class Plan(NamedTuple):
    """The lags of one direction: ``vectors`` (n, 2) pixel offsets (dcol, drow), their
    ``lengths`` (n,) in world units, and the ``dropped`` lengths that do not fit in the DEM."""

    vectors: np.ndarray
    lengths: np.ndarray
    dropped: np.ndarray


def angle_deg(vectors):
    """Direction of (x, y) vectors in degrees, counter-clockwise from +x."""
    return np.degrees(np.arctan2(vectors[..., 1], vectors[..., 0]))


def wrap(angle, period):
    """Angle difference wrapped into [-period/2, period/2)."""
    return (np.asarray(angle) + period / 2) % period - period / 2


def _lattice_candidates(radius=_SEARCH_RADIUS):
    """Primitive integer vectors (dx, dy) with |dx|, |dy| <= radius, one per +-pair."""
    r = np.arange(-radius, radius + 1)
    dx, dy = (a.ravel() for a in np.meshgrid(r, r))
    upper = (dy > 0) | ((dy == 0) & (dx > 0))
    dx, dy = dx[upper], dy[upper]
    prime = np.gcd(dx, dy) == 1
    return np.stack([dx[prime], dy[prime]], axis=1)


_CANDIDATES = _lattice_candidates()


def lattice_direction(azimuth, transform=np.eye(2), tolerance=DEFAULT_ANGLE_TOLERANCE):
    """The primitive lattice vector used for ``azimuth`` in lattice mode.

    The shortest (in world length) primitive integer vector whose world direction is within
    ``tolerance`` degrees of ``azimuth`` (modulo 180), pointing within 90 degrees of it; when
    no vector within the search radius (64 pixels) qualifies, the one of smallest angular
    error.

    Parameters
    ----------
    azimuth : float
        Degrees, world coordinates.
    transform : ndarray (2, 2)
        Pixel offset to world vector (:attr:`anisoterrain.grid.Grid.transform`).
    tolerance : float
        Largest angular error, degrees.

    Returns
    -------
    ndarray (2,) of int64
        (dx, dy) in pixels.

    Examples
    --------
    >>> [lattice_direction(a).tolist() for a in (0, 15, 30, 45, 90, 195)]
    [[1, 0], [4, 1], [5, 3], [1, 1], [0, 1], [-4, -1]]
    >>> lattice_direction(45, np.diag([2.0, 1.0])).tolist()  # 2 m x 1 m pixels
    [1, 2]
    """
    world = _CANDIDATES @ np.asarray(transform, dtype=float).T
    error = np.abs(wrap(angle_deg(world) - float(azimuth), 180.0))
    length = np.hypot(world[:, 0], world[:, 1])
    ok = error <= tolerance + 1e-9
    if ok.any():
        index = np.flatnonzero(ok)[np.lexsort((error[ok], length[ok]))[0]]
    else:
        index = int(np.argmin(error))
    vector = _CANDIDATES[index].astype(np.int64)
    if abs(wrap(angle_deg(world[index]) - float(azimuth), 360.0)) > 90:
        vector = -vector
    return vector


def plan_lattice(half, transform, lags, shape, tolerance):
    """Per azimuth of ``half``: the multiples ``k v`` of its lattice vector nearest ``lags``.

    Each lag is rounded to the nearest multiple (at least one) of the lattice vector's world
    length, so a direction may get fewer distinct lags than given. Returns a list of
    :class:`Plan`.
    """
    rows, cols = shape
    plans = []
    for theta in half:
        v = lattice_direction(theta, transform, tolerance)
        unit = float(np.hypot(*(transform @ v)))
        k = np.unique(np.maximum(1, np.rint(lags / unit)).astype(np.int64))
        vectors = k[:, None] * v[None, :]
        fits = (np.abs(vectors[:, 0]) < cols) & (np.abs(vectors[:, 1]) < rows)
        plans.append(Plan(vectors[fits], k[fits] * unit, k[~fits] * unit))
    return plans


def plan_interpolate(half, transform, lags, shape):
    """Per azimuth of ``half``: the real pixel offsets of ``lags`` exactly along it."""
    rows, cols = shape
    inverse = np.linalg.inv(transform)
    plans = []
    for theta in half:
        rad = math.radians(theta)
        direction = inverse @ np.array([math.cos(rad), math.sin(rad)])
        vectors = lags[:, None] * direction[None, :]
        fits = (np.ceil(np.abs(vectors[:, 0]) - 1e-9) < cols) & (np.ceil(np.abs(vectors[:, 1]) - 1e-9) < rows)
        plans.append(Plan(vectors[fits], lags[fits], lags[~fits]))
    return plans
