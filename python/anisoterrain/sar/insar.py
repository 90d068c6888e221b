r"""Repeat-pass interferometry of a DEM: phase, coherence, height of ambiguity, and the way back
from phase to height.

Two passes see every node at its own zero-Doppler time on each orbit (slant ranges
:math:`R_1`, :math:`R_2`, ellipsoid incidences :math:`\theta_1`, :math:`\theta_2`); with
wavelength :math:`\lambda` the interferogram :math:`s_1 s_2^*` has the phase

.. math::

    \phi = \frac{4\pi}{\lambda}(R_2 - R_1), \qquad
    \phi_{flat} = \phi \text{ of the ellipsoid point } X_0 \text{ at the node's radar coordinates}, \qquad
    \phi_{topo} = \phi - \phi_{flat}.

:math:`X_0` is the point of height 0 on the circle of the node's zero-Doppler time and slant range
:math:`R_1` (the circle of radius :math:`R_1` about the sensor in the zero-Doppler plane), found
by Newton's method on the angle along that circle: the flat-earth phase as a processor removes it
for the radar pixel. Then :math:`\phi_{topo} \approx 2\pi h / h_a` with the height of ambiguity
:math:`h_a = \lambda R_1 \sin\theta_1 / (2 B_\perp)` and the perpendicular baseline
:math:`B_\perp = R_1 |\cos\theta_1 - \cos\theta_2| / \sin\theta_1` (the angle between the two lines
of sight, times :math:`R_1`; Hanssen 2001, eq. 2.5.11).

Coherence is the product of three decorrelations (Zebker & Villasenor 1992):

* geometric (spectral shift, Gatelli et al. 1994): :math:`\gamma_g = \max(0, 1 - c B_\perp /
  (\lambda R_1 \tan\theta_{loc} B_r))` with the range bandwidth :math:`B_r` and the local
  incidence (0 where the facet faces away);
* thermal: :math:`\gamma_t = 1 / (1 + 1/\mathrm{SNR})`, :math:`\mathrm{SNR} = \sigma^0 / \mathrm{NESZ}`
  for both passes;
* temporal: :math:`\gamma_\tau = \exp(-\Delta t / \tau)` for ``days`` between the passes and a
  decorrelation time ``tau_days``;

and 0 on layover and shadow nodes (mixed or no signal; their phases are not mixed here).
The noisy phase is the phase of an ``looks``-look estimate :math:`\sum_k z_{1k} z_{2k}^*`, with
:math:`z_1 = a`, :math:`z_2 = (\gamma a + \sqrt{1 - \gamma^2} b) e^{-i\phi}` for independent
circular complex normals :math:`a, b` drawn from the core's counter-based streams (process 11 of
the seed: reproducible, the same for any window of the DEM). ``phase_unwrapped`` is the true phase
plus that noise (the ideal unwrapping); ``phase_wrapped`` its value in :math:`(-\pi, \pi]`.

:func:`invert_heights` turns the unwrapped phase back into heights on the DEM grid: for each node's
radar coordinates (zero-Doppler time and slant range on the first orbit, what its pixel knows),
Newton's method along the same circle from :math:`X_0` finds the point whose phase is the observed
one, and returns its ellipsoidal height (the height a processor's phase-to-height step gives).

References
----------
Hanssen, R. F. (2001). Radar Interferometry: Data Interpretation and Error Analysis. Kluwer.
Zebker, H. A. & Villasenor, J. (1992). Decorrelation in interferometric radar echoes. IEEE Trans.
Geosci. Remote Sens. 30(5), 950-959.
Gatelli, F. et al. (1994). The wavenumber shift in SAR interferometry. IEEE Trans. Geosci. Remote
Sens. 32(4), 855-865.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import ClassVar

import numpy as np

from .._shared.errors import AnisoterrainError
from .._shared.geodesy import WGS84_A, WGS84_F
from .._shared.options import POSITIVE, Bounds, Integer, Options, Real, Rule, Seed, take
from .backscatter import Surface

__all__ = ["PROCESS_INSAR", "Interferometry", "baseline_orbit", "interferogram", "invert_heights"]

#: The generator's process number for the interferometric phase noise.
PROCESS_INSAR = 11
_C = 299792458.0


@dataclasses.dataclass(frozen=True)
class Interferometry(Options):
    """The radar and the pair: wavelength, noise, bandwidth, time between the passes.

    Parameters
    ----------
    wavelength : float
        Radar wavelength, m (Sentinel-1's C band, 0.05547 m).
    range_bandwidth : float
        Range bandwidth, Hz (56.5 MHz).
    nesz_db : float
        Noise-equivalent sigma zero, dB (-22).
    days : float
        Time between the passes, days (12).
    tau_days : float
        Temporal decorrelation time, days (60).
    looks : int
        Looks of the phase estimate (16).
    seed : int
        Seed of the phase noise.

    Examples
    --------
    >>> Interferometry(looks=0)
    Traceback (most recent call last):
    ...
    anisoterrain.AnisoterrainError: looks must be an integer in [1, 4096], got 0
    """

    wavelength: float = 0.05546576
    range_bandwidth: float = 56.5e6
    nesz_db: float = -22.0
    days: float = 12.0
    tau_days: float = 60.0
    looks: int = 16
    seed: int = 0

    rules: ClassVar[Mapping[str, Rule]] = {
        "wavelength": Real(POSITIVE, " (m)"),
        "range_bandwidth": Real(POSITIVE, " (Hz)"),
        "nesz_db": Real(Bounds(-80.0, 20.0), " (dB)"),
        "days": Real(Bounds(0.0, 1e5), " (days)"),
        "tau_days": Real(POSITIVE, " (days)"),
        "looks": Integer(1, 4096),
        "seed": Seed(),
    }


def baseline_orbit(orbit, centre, perpendicular, parallel=0.0):
    """The second orbit of a pair: ``orbit`` moved by a constant ECEF offset that is, at the zero-Doppler
    time of the ECEF point ``centre``, ``perpendicular`` meters perpendicular to the line of sight
    (in the zero-Doppler plane, positive away from the earth) and ``parallel`` meters along it
    (positive away from the scene)."""
    t = orbit.zero_doppler(centre, 0.5 * (orbit.times[0] + orbit.times[-1]))
    p, v, _ = (s[0] for s in orbit.states([t]))
    los = (p - np.asarray(centre)) / np.linalg.norm(p - np.asarray(centre))  # scene -> sensor
    across = np.cross(los, v / np.linalg.norm(v))
    across /= np.linalg.norm(across)
    if across @ p < 0:
        across = -across
    moved = orbit.shifted(float(perpendicular) * across + float(parallel) * los)
    return dataclasses.replace(
        moved, source=f"{orbit.source}; moved by B_perp {perpendicular:g} m, B_par {parallel:g} m at the scene centre"
    )


def _phase_noise(shape, coherence, looks, seed, phase):
    """The ``looks``-look interferogram's phase for true ``phase`` and ``coherence``, drawn in blocks of rows.

    With ``a = g0 + i g1``, ``b = g2 + i g3`` the sum of ``a conj(gamma a + sqrt(1 - gamma^2) b)`` over the looks is
    ``gamma S_aa + sqrt(1 - gamma^2) (S_re + i S_im)``, ``S_aa = sum(g0^2 + g1^2)``, ``S_re = sum(g0 g2 + g1 g3)``,
    ``S_im = sum(g1 g2 - g0 g3)``: three sums, no complex arrays."""
    from .._shared import _core

    out = np.empty(shape)
    rows_per_block = max(1, 2**22 // max(1, shape[1] * 4 * looks))
    for r0 in range(0, shape[0], rows_per_block):
        rows = min(rows_per_block, shape[0] - r0)
        g = _core.normals(seed, PROCESS_INSAR, (r0, 0, rows, shape[1]), 4 * looks).reshape(rows, shape[1], looks, 4)
        g0, g1, g2, g3 = (g[..., k] for k in range(4))
        s_aa = np.einsum("ijk,ijk->ij", g0, g0) + np.einsum("ijk,ijk->ij", g1, g1)
        s_re = np.einsum("ijk,ijk->ij", g0, g2) + np.einsum("ijk,ijk->ij", g1, g3)
        s_im = np.einsum("ijk,ijk->ij", g1, g2) - np.einsum("ijk,ijk->ij", g0, g3)
        gamma = np.nan_to_num(coherence[r0 : r0 + rows])
        rest = np.sqrt(1 - gamma**2)
        out[r0 : r0 + rows] = np.arctan2(rest * s_im, gamma * s_aa + rest * s_re)
    return phase + out


def _coherence(sigma0, ranges, spec):
    r1, theta1, theta2, local, mask = ranges
    b_perp = r1 * np.abs(np.cos(theta1) - np.cos(theta2)) / np.sin(theta1)
    with np.errstate(invalid="ignore", divide="ignore"):
        tan_local = np.where(local < math.pi / 2, np.tan(local), np.inf)
        geometric = np.clip(1 - _C * b_perp / (spec.wavelength * r1 * tan_local * spec.range_bandwidth), 0.0, 1.0)
        snr = sigma0 / 10 ** (spec.nesz_db / 10)
        thermal = np.where(snr > 0, 1 / (1 + 1 / snr), 0.0)
    temporal = math.exp(-spec.days / spec.tau_days)
    total = geometric * thermal * temporal * (mask == 0)
    return b_perp, geometric, thermal, temporal, total


def interferogram(dem, orbit, second, *, spec=None, surface=None, place=None, **keywords):
    """The interferometric pair of ``dem`` seen from ``orbit`` and ``second`` (see the module notes).

    Parameters
    ----------
    dem : Grid, DataArray or path
        Heights in meters with a CRS (or ``place``).
    orbit, second : Orbit
        The two passes (:func:`baseline_orbit` makes a second one from a baseline).
    spec : Interferometry, optional
        The radar and the pair; or its fields as keywords.
    surface : Surface, optional
        The backscatter law (Muhleman by default), for the thermal decorrelation.
    place : (float, float), optional
        (lon, lat) of a DEM without CRS.

    Returns
    -------
    xarray.Dataset
        On the DEM's grid: ``phase_wrapped``, ``phase_unwrapped``, ``phase_flat``, ``phase_topo`` (rad),
        ``coherence`` and its ``coherence_geometric``, ``coherence_thermal`` factors (the temporal one is an
        attribute), ``height_of_ambiguity`` (m), ``perpendicular_baseline`` (m), ``mask``.
    """
    spec = take(Interferometry, spec, keywords, name="spec", function="interferogram")
    if keywords:
        raise AnisoterrainError(f"interferogram() got unexpected keywords {sorted(keywords)}")
    from ..grid import as_grid
    from .earth import geodetic_nodes
    from .orbital import node_arrays, scene_guess

    grid = as_grid(dem)
    nodes = geodetic_nodes(grid, place)
    g1, _ = scene_guess(orbit, nodes)
    g2, _ = scene_guess(second, nodes)
    t1, r1, th1, local, _, area, mask = node_arrays(nodes, orbit, g1)
    _, r2, th2, *_ = node_arrays(nodes, second, g2, masks=False)
    k = 4 * math.pi / spec.wavelength
    phase, flat = k * (r2 - r1), k * (_flat_ranges(orbit, second, nodes, t1, r1, g2) - r1)
    sigma0 = (Surface() if surface is None else surface).sigma0(local)
    b_perp, geometric, thermal, temporal, coherence = _coherence(sigma0, (r1, th1, th2, local, mask), spec)
    noisy = _phase_noise(grid.shape, coherence, spec.looks, spec.seed, phase)
    with np.errstate(invalid="ignore", divide="ignore"):
        ambiguity = spec.wavelength * r1 * np.sin(th1) / (2 * b_perp)
    layers = {
        "phase_wrapped": (np.angle(np.exp(1j * noisy)), "rad", "interferometric phase, wrapped to (-pi, pi]"),
        "phase_unwrapped": (noisy, "rad", "interferometric phase with noise, ideally unwrapped"),
        "phase_flat": (flat, "rad", "flat-earth phase (the node moved to the ellipsoid)"),
        "phase_topo": (noisy - flat, "rad", "topographic phase: unwrapped phase minus flat-earth phase"),
        "coherence": (coherence, "1", "coherence: geometric x thermal x temporal, 0 in layover and shadow"),
        "coherence_geometric": (geometric, "1", "geometric (spectral shift) decorrelation"),
        "coherence_thermal": (thermal, "1", "thermal (SNR) decorrelation"),
        "height_of_ambiguity": (ambiguity, "m", "height change of one phase cycle"),
        "perpendicular_baseline": (b_perp, "m", "perpendicular baseline at the node"),
        "azimuth_time": (t1, "s", "zero-Doppler time on the first orbit, seconds from its epoch"),
        "slant_range": (r1, "m", "slant range from the first orbit"),
    }
    return _dataset(grid, layers, mask, spec, temporal, (orbit, second))


def _dataset(grid, layers, mask, spec, temporal, orbits):
    import xarray as xr

    from .orbital import _MASK_ATTRS

    dims = ("y", "x")
    data = {name: (dims, v, {"units": u, "long_name": d}) for name, (v, u, d) in layers.items()}
    data["mask"] = (dims, mask, dict(_MASK_ATTRS))
    attrs = {
        **{f"{f.name}": getattr(spec, f.name) for f in dataclasses.fields(spec)},
        "coherence_temporal": temporal,
        "orbit_source": orbits[0].source,
        "second_orbit_source": orbits[1].source,
        "phase_convention": "phase of s1 conj(s2) = 4 pi (R2 - R1) / wavelength",
    }
    if grid.crs:
        attrs["crs"] = str(grid.crs)
    coords = {"y": ("y", np.asarray(grid.y)), "x": ("x", np.asarray(grid.x))}
    return xr.Dataset(data, coords=coords, attrs=attrs)


def _pixels(orbit, nodes, t1, r1):
    """The core's pixel arrays: zero-Doppler times and ranges (n,) and the ECEF points that set them (n, 3)."""
    from .orbit import geodetic_to_ecef

    x = geodetic_to_ecef(nodes.lon, nodes.lat, nodes.height).reshape(-1, 3)
    return np.ascontiguousarray(t1.ravel()), np.ascontiguousarray(r1.ravel()), np.ascontiguousarray(x)


def _flat_ranges(orbit, second, nodes, t1, r1, guess):
    """Slant range from ``second`` of each node's ellipsoid point (the height-0 point of its range-Doppler circle)."""
    from .._shared import _core

    arrays = lambda o: (o.times, o.positions, o.velocities)
    t, r, x = _pixels(orbit, nodes, t1, r1)
    return _core.sar_flat_ranges(t, r, x, arrays(orbit), arrays(second), (WGS84_A, WGS84_F), guess).reshape(t1.shape)


def invert_heights(ifg, dem, orbit, second, *, place=None, steps=4):
    """Heights (m, ellipsoidal, on the DEM's grid) from an :func:`interferogram`'s ``phase_unwrapped``, its
    radar coordinates (``azimuth_time``, ``slant_range``) and its ``wavelength``: for each node, Newton's method
    (``steps`` steps) along the circle of those radar coordinates from the ellipsoid point to the point whose
    phase is the observed one; its height. ``dem`` gives the grid, its CRS and its missing nodes only."""
    from ..grid import as_grid
    from .earth import geodetic_nodes
    from .orbital import scene_guess

    grid = as_grid(dem)
    nodes = geodetic_nodes(grid, place)
    g2, _ = scene_guess(second, nodes)
    from .._shared import _core

    k = 4 * math.pi / float(ifg.attrs["wavelength"])
    t, r, x = _pixels(orbit, nodes, ifg.azimuth_time.values, ifg.slant_range.values)
    phase = np.ascontiguousarray(ifg.phase_unwrapped.values, dtype=np.float64).ravel()
    arrays = lambda o: (o.times, o.positions, o.velocities)
    h = _core.sar_invert_heights(t, r, x, phase, k, arrays(orbit), arrays(second), (WGS84_A, WGS84_F), g2, int(steps))
    h = h.reshape(grid.shape)
    return np.where(np.isfinite(grid.heights), h, np.nan)
