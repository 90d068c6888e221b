"""Structure-function slopes written independently of the package: the reference that
tests/test_direction_summary.py and docs/generate_numbers.py (topic ``direction_summary``)
compare the direction summary with.

For the lattice direction ``step`` = (dcol, drow) and the multiples k of it nearest the given
lengths, the mean of |z(x + k step) - z(x)|^q over the pairs where both heights are finite; the
slope of log mean on log (k |step|), divided by q, is H: q = 1 the madogram, q = 2 the variogram
(for fBm, E|z(x + h) - z(x)|^q is proportional to |h|^(qH)). :func:`pyafbf_field` is an external field to
compare on: PyAFBF's turning bands, not the package's generators.
"""

from __future__ import annotations

import math

import numpy as np


def plain_structure_slope(heights, step, lengths, pixel_size, order):
    """H from the order-``order`` structure function along ``step`` (module notes); ``pixel_size``
    is ``(dx, dy)`` in meters, ``lengths`` the lags in meters."""
    z = np.asarray(heights, dtype=np.float64)
    rows, cols = z.shape
    unit = math.hypot(step[0] * pixel_size[0], step[1] * pixel_size[1])
    ks = np.unique(np.maximum(1, np.rint(np.asarray(lengths) / unit)).astype(int))
    means = []
    for k in ks:
        dx, dy = k * step[0], k * step[1]
        a = z[max(0, -dy) : rows - max(0, dy), max(0, -dx) : cols - max(0, dx)]
        b = z[max(0, dy) : rows + min(0, dy), max(0, dx) : cols + min(0, dx)]
        d = np.abs(b - a) ** order
        means.append(d[np.isfinite(d)].mean())
    return float(np.polyfit(np.log(ks * unit), np.log(means), 1)[0] / order)


def plain_madogram_slope(heights, step, lengths, pixel_size):
    """H of the plain lattice madogram (mean absolute increment)."""
    return plain_structure_slope(heights, step, lengths, pixel_size, 1)


def plain_variogram_slope(heights, step, lengths, pixel_size):
    """H of the plain lattice variogram (half the slope of the mean squared increment)."""
    return plain_structure_slope(heights, step, lengths, pixel_size, 2)


def pyafbf_field(seed):
    """A 256 x 256 field of PyAFBF (turning bands, step Hurst function 0.2 / 0.7), seeded without global
    state; ImportError when PyAFBF (a test extra) is not installed."""
    import afbf
    import afbf.Classes.PeriodicFunction as periodic
    import afbf.Classes.RandomProcess as process

    rng = np.random.default_rng(seed)
    saved = process.randn, periodic.rand
    process.randn = lambda *shape: rng.standard_normal(shape)
    periodic.rand = lambda *shape: rng.random(shape) if shape else rng.random()
    try:
        hurst = afbf.perfunction("step", 2)
        hurst.ChangeParameters(np.array([[0.7, 0.2]]), np.array([[-math.pi / 8, math.pi / 8]]))
        topo = afbf.perfunction("step-constant")
        topo.ChangeParameters(np.array([[1.0]]), np.zeros(topo.finter.shape))
        field = afbf.tbfield("afbf", topo, hurst, 64)
        coord = afbf.coordinates(256)
        return field.Simulate(coord).values.reshape(coord.Ny, coord.Nx)
    finally:
        process.randn, periodic.rand = saved
