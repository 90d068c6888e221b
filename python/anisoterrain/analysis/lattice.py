"""Lattice geometry of the directional estimator: which lag vectors measure an azimuth.

Lattice mode (:func:`plan_window`) gives every direction the same lag window: for each target
length and azimuth, the integer vector nearest in direction among those whose world length
(non-square pixels included) is within half a step of the target, kept where every azimuth has
one within ``max(tolerance, degrees(p / length))`` of its direction. Primitive mode
(:func:`plan_lattice`) measures an azimuth along the shortest primitive integer vector whose
world direction is within a tolerance of it, and along integer multiples of that vector, each
with its true length (docs/theory.md#estimator-lattice-geometry). In interpolate mode the lags
lie exactly on the azimuth, at real pixel offsets. A plan lists, per azimuth, the lag vectors
that fit in the DEM, their lengths and the lengths that do not fit.
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import numpy as np

__all__ = [
    "DEFAULT_ANGLE_TOLERANCE",
    "Plan",
    "angle_deg",
    "lattice_direction",
    "near_vectors",
    "on_direction",
    "plan_interpolate",
    "plan_lattice",
    "plan_window",
    "wrap",
]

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


#: Pixel offset to world vector of a bare array: square unit pixels.
IDENTITY = np.eye(2)
IDENTITY.setflags(write=False)


def lattice_direction(azimuth, transform=IDENTITY, tolerance=DEFAULT_ANGLE_TOLERANCE):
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


@functools.lru_cache(maxsize=256)
def _band(transform_key, lo, hi):
    """Every integer vector (dx, dy), one per +-pair (dy > 0, or dy == 0 and dx > 0), whose world
    length is in [lo, hi]; sorted by world direction modulo 180 degrees.

    Returns (vectors (n, 2) int64, lengths (n,), directions (n,) in [0, 180))."""
    t = np.array(transform_key, dtype=float).reshape(2, 2)
    m = t.T @ t  # |T v|^2 = a dx^2 + 2 b dx dy + c dy^2
    a, b, c = m[0, 0], m[0, 1], m[1, 1]
    smin = float(np.linalg.svd(t, compute_uv=False).min())
    reach = int(math.ceil(hi / smin)) + 1
    dy = np.arange(0, reach + 1, dtype=np.float64)
    lo2, hi2 = (lo * (1 - 1e-12)) ** 2, (hi * (1 + 1e-12)) ** 2
    # For each dy the dx with a dx^2 + 2 b dy dx + c dy^2 <= hi2 form [centre - wo, centre + wo], and
    # those with it < lo2 form [centre - wi, centre + wi]: the band is the two intervals between.
    centre = -b * dy / a
    disc = lambda r2: np.sqrt(np.maximum((r2 - (c - b * b / a) * dy * dy) / a, 0.0))
    outer, inner = disc(hi2), disc(lo2)
    inside = (c - b * b / a) * dy * dy < lo2
    pieces = []
    for left, right in (
        (np.ceil(centre - outer), np.where(inside, np.ceil(centre - inner) - 1, np.floor(centre + outer))),
        (np.where(inside, np.floor(centre + inner) + 1, np.inf), np.floor(centre + outer)),
    ):
        right = np.minimum(right, np.floor(centre + outer))
        count = np.maximum(right - left + 1, 0).astype(np.int64)
        count[~np.isfinite(left)] = 0
        total = int(count.sum())
        if total == 0:
            continue
        rows = np.repeat(dy.astype(np.int64), count)
        offsets = np.repeat(np.cumsum(count) - count, count)
        cols = np.repeat(np.where(count > 0, left, 0).astype(np.int64), count) + (np.arange(total) - offsets)
        pieces.append(np.stack([cols, rows], axis=1))
    points = np.concatenate(pieces) if pieces else np.zeros((0, 2), dtype=np.int64)
    points = points[(points[:, 1] > 0) | (points[:, 0] > 0)]
    world = points @ t.T
    length = np.hypot(world[:, 0], world[:, 1])
    keep = (length >= lo * (1 - 1e-12)) & (length <= hi * (1 + 1e-12))
    points, world, length = points[keep], world[keep], length[keep]
    direction = np.mod(angle_deg(world), 180.0)
    direction = np.where(direction >= 180.0 - 1e-12, 0.0, direction)
    order = np.lexsort((length, direction))
    points, length, direction = points[order], length[order], direction[order]
    # Vectors of one direction (multiples of one primitive vector) form a group, by length.
    group = np.concatenate([[0], np.cumsum(np.diff(direction) > 1e-9)]) if len(direction) else np.zeros(0, int)
    return points, length, direction, group


def near_vectors(half, transform, target, half_width, tolerance):
    """For each azimuth of ``half`` (degrees): the integer vector nearest in direction to it among
    those whose world length is within a factor ``2 ** half_width`` of ``target``, pointing within
    90 degrees of the azimuth; missing (length NaN) when that vector's direction is more than
    ``max(tolerance, degrees(p / length))`` from the azimuth, ``p`` the smaller pixel size (the
    lattice cannot resolve a direction finer than about 1/length radians).

    Returns (vectors (K, 2) int64, lengths (K,), errors in degrees (K,))."""
    transform = np.asarray(transform, dtype=float)
    factor = 2.0**half_width
    points, length, direction, group = _band(tuple(transform.ravel().tolist()), target / factor, target * factor)
    half = np.asarray(half, dtype=float)
    k = len(half)
    vectors, lengths, errors = np.zeros((k, 2), dtype=np.int64), np.full(k, np.nan), np.full(k, np.nan)
    if len(points) == 0:
        return vectors, lengths, errors
    theta = np.mod(half, 180.0)
    right = np.searchsorted(direction, theta) % len(points)
    left = (right - 1) % len(points)
    err = lambda i: np.abs(wrap(direction[i] - theta, 180.0))
    pick = np.where(
        (err(left) < err(right))
        | (
            (err(left) == err(right))
            & (np.abs(np.log(length[left] / target)) <= np.abs(np.log(length[right] / target)))
        ),
        left,
        right,
    )
    # Within the picked direction's group (same direction, sorted by length): the length nearest
    # the target.
    first = np.searchsorted(group, group[pick], side="left")
    last = np.searchsorted(group, group[pick], side="right") - 1
    key = group * (2.0 * length.max() + 1.0) + length
    at = np.clip(np.searchsorted(key, group[pick] * (2.0 * length.max() + 1.0) + target), first, last)
    below = np.clip(at - 1, first, last)
    pick = np.where(np.abs(np.log(length[below] / target)) <= np.abs(np.log(length[at] / target)), below, at)
    error = err(pick)
    pixel = min(float(np.hypot(*transform[:, 0])), float(np.hypot(*transform[:, 1])))
    ok = error <= np.maximum(tolerance, np.degrees(pixel / length[pick])) + 1e-9
    v = points[pick]
    world_angle = angle_deg(v @ transform.T)
    flip = np.abs(wrap(world_angle - half, 360.0)) > 90
    v = np.where(flip[:, None], -v, v)
    vectors[ok], lengths[ok], errors[ok] = v[ok], length[pick][ok], error[ok]
    return vectors, lengths, errors


def plan_window(half, transform, targets, shape, tolerance, half_width):
    """One physical lag window for every direction: per azimuth of ``half`` and per target length,
    the integer vector of :func:`near_vectors`, or, where that vector is more than ``tolerance``
    off the azimuth (or missing), a multiple of the azimuth's own lattice vector
    (:func:`on_direction`) if it has one within half an octave of the target; a target is kept
    only where every direction has such a vector and it fits in the DEM, so all directions share
    the same lengths (each within a factor ``2 ** half_width``, half an octave for an on-direction
    multiple). Returns a list of :class:`Plan`, whose ``dropped`` holds the targets whose vector
    does not fit in the DEM along that direction. The plans are cached (their arrays are
    read-only)."""
    transform = np.asarray(transform, dtype=float)
    key = (
        tuple(np.asarray(half, dtype=float).tolist()),
        tuple(transform.ravel().tolist()),
        tuple(np.asarray(targets, dtype=float).tolist()),
        tuple(int(n) for n in shape),
        float(tolerance),
        float(half_width),
    )
    return list(_plan_window(*key))


@functools.lru_cache(maxsize=64)
def _plan_window(half, transform_key, targets, shape, tolerance, half_width):
    rows, cols = shape
    half = np.array(half, dtype=float)
    targets = np.array(targets, dtype=float)
    transform = np.array(transform_key, dtype=float).reshape(2, 2)
    extent = float(np.hypot(*(transform @ np.array([cols - 1.0, rows - 1.0]))))
    extent = max(extent, float(np.hypot(*(transform @ np.array([cols - 1.0, 1.0 - rows])))))
    beyond = targets / 2.0**half_width > extent  # no vector of that length fits: not searched
    nothing = (np.zeros((len(half), 2), dtype=np.int64), np.full(len(half), np.nan), None)
    own = on_direction(half, transform, targets, tolerance)
    per_target = [
        nothing if far else near_vectors(half, transform, t, half_width, tolerance) for t, far in zip(targets, beyond)
    ]
    found = []
    for i in range(len(half)):
        vectors = np.array([p[0][i] for p in per_target]).reshape(-1, 2)
        lengths = np.array([p[1][i] for p in per_target])
        errors = np.array([np.nan if p[2] is None else p[2][i] for p in per_target])
        # The azimuth's own multiple where the band has no vector or only one off the azimuth.
        mixing = ~(errors <= tolerance + 1e-9)
        mine = np.isfinite(own[1][i]) & ~beyond & mixing
        vectors[mine], lengths[mine] = own[0][i][mine], own[1][i][mine]
        found.append((vectors, lengths))
    keep = np.ones(len(targets), dtype=bool)
    fits = []
    for vectors, lengths in found:
        fit = (np.abs(vectors[:, 0]) < cols) & (np.abs(vectors[:, 1]) < rows)
        fits.append(fit)
        keep &= np.isfinite(lengths) & fit
    plans = []
    for (vectors, lengths), fit in zip(found, fits):
        _, first = np.unique(vectors[keep], axis=0, return_index=True)
        order = np.sort(first)  # a vector at the edge of two bands is used once
        dropped = targets[(np.isfinite(lengths) & ~fit) | beyond]
        plan = Plan(vectors[keep][order], lengths[keep][order], dropped)
        for array in plan:
            array.setflags(write=False)
        plans.append(plan)
    return tuple(plans)


def on_direction(half, transform, targets, tolerance):
    """Per azimuth of ``half`` and per target length: the multiple ``k v`` (k >= 1) of the azimuth's
    lattice vector ``v`` (:func:`lattice_direction`, within ``tolerance`` degrees) nearest the
    target, where its length is within half an octave of it; missing (length NaN) where no such
    multiple exists (an azimuth off the lattice at that length, or ``v`` longer than the target by
    more than 2 ** (1/2)).

    An azimuth that the lattice resolves is thus measured along itself at every lag: a diagonal
    starts at (1, 1), 1.41 pixels, instead of borrowing the axis vector (1, 0) at one pixel, which
    mixes directions (the increments along (1, 0) are those of the x axis).

    Returns (vectors (K, T, 2) int64, lengths (K, T))."""
    transform = np.asarray(transform, dtype=float)
    targets = np.asarray(targets, dtype=float)
    vectors = np.zeros((len(half), len(targets), 2), dtype=np.int64)
    lengths = np.full((len(half), len(targets)), np.nan)
    for i, theta in enumerate(half):
        v = lattice_direction(theta, transform, tolerance)
        world = transform @ v
        if abs(wrap(angle_deg(world) - theta, 180.0)) > tolerance + 1e-9:
            continue
        unit = float(np.hypot(*world))
        k = np.maximum(1, np.rint(targets / unit)).astype(np.int64)
        ok = np.abs(np.log2(k * unit / targets)) <= 0.5 + 1e-9
        vectors[i, ok] = k[ok, None] * v[None, :]
        lengths[i, ok] = k[ok] * unit
    return vectors, lengths
