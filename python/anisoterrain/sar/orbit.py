"""Orbits: a sensor's state vectors (UTC time, ECEF position and velocity), read from files or
built from parameters, and interpolated by the Rust core.

An :class:`Orbit` holds ``n >= 2`` state vectors at strictly increasing times, counted in
seconds from its ``epoch`` (a UTC ``numpy.datetime64``), positions in meters and velocities in
m/s in the Earth-centred, Earth-fixed frame of WGS84 (EPSG:4978). Between two vectors the
core interpolates a cubic Hermite curve through both positions and velocities (error about
``h^4 max|p''''| / 384``, 0.3 mm at Sentinel-1's 10 s spacing); the zero-Doppler time of a
point ``x`` is the root of ``(x - p(t)) . v(t)`` by Newton's method.

Files (:func:`read_orbit`, :func:`write_orbit`; the extension picks the format):

* ``.csv``: a header line ``time_utc,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s`` and one line per vector,
  the time in ISO 8601 UTC (``2024-01-01T00:00:10.000000``);
* ``.json``: ``{"state_vectors": [{"time_utc": ..., "position_m": [x, y, z], "velocity_m_s":
  [vx, vy, vz]}, ...]}``;
* ``.EOF`` (or ``.xml``): a Sentinel-1 Earth Explorer orbit file (``AUX_POEORB``/``AUX_RESORB``):
  the ``<OSV>`` elements of ``Data_Block/List_of_OSVs``, their ``UTC=`` times and ``X``..``VZ``.

:func:`circular_orbit` builds one from parameters: a Keplerian circular orbit (no J2, no drag)
in an inertial frame that coincides with ECEF at the epoch and from which ECEF turns with the
earth's rate, placed so that the scene centre is at zero Doppler at the epoch and sees the
sensor at the given incidence from the given look direction.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np

from .._shared.errors import AnisoterrainError
from .._shared.geodesy import WGS84_A, WGS84_F
from .._shared.options import take
from .geometry import Sensor

__all__ = [
    "EARTH_ROTATION",
    "GM",
    "ORBIT_FORMATS",
    "Orbit",
    "circular_orbit",
    "enu_basis",
    "geodetic_to_ecef",
    "read_orbit",
    "write_orbit",
]

#: WGS84 earth gravitational constant GM (m^3 s^-2) and rotation rate (rad/s).
GM = 3.986004418e14
EARTH_ROTATION = 7.2921150e-5
#: Orbit file extensions and their formats.
ORBIT_FORMATS = {".csv": "CSV", ".json": "JSON", ".eof": "EOF", ".xml": "EOF"}
_CSV_HEADER = "time_utc,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s"


def _utc(text, name="time_utc"):
    text = str(text).strip().removeprefix("UTC=").removesuffix("Z")
    try:
        return np.datetime64(text, "ns")
    except ValueError:
        raise AnisoterrainError(f"{name} must be an ISO 8601 UTC time, got {text!r}") from None


@dataclasses.dataclass(frozen=True, eq=False)
class Orbit:
    """State vectors of a sensor: ``times`` (n,) in seconds from ``epoch`` (UTC), ``positions`` and
    ``velocities`` (n, 3) in ECEF meters and m/s; ``source`` says where they come from.

    Examples
    --------
    >>> o = Orbit(np.datetime64("2024-01-01T00:00:00", "ns"), [0.0, 10.0],
    ...           [[7e6, 0, 0], [7e6, 75e3, 0]], [[0, 7.5e3, 0], [0, 7.5e3, 0]])
    >>> o.states([5.0])[0].round(1).tolist()
    [[7000000.0, 37500.0, 0.0]]
    >>> str(o.utc(5.0))
    '2024-01-01T00:00:05.000000000'
    """

    epoch: np.datetime64
    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    source: str = ""

    def __post_init__(self):
        object.__setattr__(self, "epoch", np.datetime64(self.epoch, "ns"))
        for name, shape in (("times", (-1,)), ("positions", (-1, 3)), ("velocities", (-1, 3))):
            try:
                value = np.ascontiguousarray(np.asarray(getattr(self, name), dtype=np.float64).reshape(shape))
            except ValueError:
                raise AnisoterrainError(
                    f"{name} must be {'n' if shape == (-1,) else 'n x 3'} numbers, got shape "
                    f"{np.shape(getattr(self, name))}"
                ) from None
            object.__setattr__(self, name, value)
        self.states(self.times[:1])  # the core checks count, finiteness and increasing times

    def states(self, times):
        """Interpolated ``(position, velocity, acceleration)`` at ``times`` (seconds from the epoch),
        three (len(times), 3) arrays in ECEF m, m/s, m/s^2."""
        from .._shared import _core

        at = np.ascontiguousarray(np.atleast_1d(np.asarray(times, dtype=np.float64)))
        return _core.sar_orbit_states(self.times, self.positions, self.velocities, at)

    def seconds(self, utc):
        """Seconds from the epoch of a UTC time (ISO text or ``datetime64``)."""
        return float((np.datetime64(utc, "ns") - self.epoch) / np.timedelta64(1, "ns")) * 1e-9

    def utc(self, seconds):
        """The UTC ``datetime64[ns]`` of ``seconds`` from the epoch (a number or an array)."""
        return self.epoch + np.round(np.asarray(seconds, dtype=np.float64) * 1e9).astype("timedelta64[ns]")

    def zero_doppler(self, point, guess=0.0):
        """Zero-Doppler time (seconds from the epoch) of one ECEF point, by Newton's method."""
        x, t = np.asarray(point, dtype=np.float64), float(guess)
        for _ in range(30):
            p, v, a = (s[0] for s in self.states([t]))
            step = float((x - p) @ v) / float((x - p) @ a - v @ v)
            t -= step
            if abs(step) < 1e-9:
                break
        return t

    def shifted(self, offset):
        """The orbit moved by a fixed ECEF vector (a formation flown at a constant offset)."""
        offset = np.asarray(offset, dtype=np.float64).reshape(1, 3)
        return dataclasses.replace(self, positions=self.positions + offset)

    @property
    def utc_times(self):
        """The state vectors' UTC times, ``datetime64[ns]``."""
        return self.utc(self.times)


def geodetic_to_ecef(lon, lat, height):
    """ECEF (x, y, z) in meters of geodetic longitude, latitude (degrees) and ellipsoidal height (m)."""
    e2 = WGS84_F * (2 - WGS84_F)
    lam, phi = np.radians(lon), np.radians(lat)
    n = WGS84_A / np.sqrt(1 - e2 * np.sin(phi) ** 2)
    return np.stack(
        [
            (n + height) * np.cos(phi) * np.cos(lam),
            (n + height) * np.cos(phi) * np.sin(lam),
            (n * (1 - e2) + height) * np.sin(phi),
        ],
        axis=-1,
    )


def enu_basis(lon, lat):
    """Unit east, north and up vectors (ECEF) at geodetic (lon, lat) in degrees."""
    lam, phi = math.radians(lon), math.radians(lat)
    east = np.array([-math.sin(lam), math.cos(lam), 0.0])
    north = np.array([-math.sin(phi) * math.cos(lam), -math.sin(phi) * math.sin(lam), math.cos(phi)])
    up = np.array([math.cos(phi) * math.cos(lam), math.cos(phi) * math.sin(lam), math.sin(phi)])
    return east, north, up


def _initial_state(centre, sensor):
    """Position S0 (ECEF) and inertial velocity of the sensor at the epoch, and the orbit radius."""
    lon, lat, height = centre
    c = geodetic_to_ecef(lon, lat, height)
    east, north, up = enu_basis(lon, lat)
    azimuth, incidence = math.radians(sensor.look_azimuth), math.radians(sensor.incidence)
    look = math.cos(azimuth) * east + math.sin(azimuth) * north
    toward = math.cos(incidence) * up - math.sin(incidence) * look  # scene -> sensor
    radius = float(np.linalg.norm(geodetic_to_ecef(lon, lat, 0.0))) + sensor.altitude
    cd = float(c @ toward)
    s0 = c + (-cd + math.sqrt(cd * cd - float(c @ c) + radius * radius)) * toward
    s_hat = s0 / radius
    line = c - s0
    across = line - (line @ s_hat) * s_hat
    f1 = across / np.linalg.norm(across)
    f2 = np.cross(s_hat, f1)
    speed = math.sqrt(GM / radius)
    spin = np.cross([0.0, 0.0, EARTH_ROTATION], s0)
    cos_beta = float(line @ spin) / (speed * float(np.linalg.norm(across)))
    for beta in (math.acos(cos_beta), -math.acos(cos_beta)):
        w = math.cos(beta) * f1 + math.sin(beta) * f2
        ground_velocity = speed * w - spin
        right = float(np.cross(ground_velocity, s_hat) @ line) > 0
        if right == (sensor.look_side == "right"):
            return s0, w, radius, speed
    raise AnisoterrainError("look_side must be right or left, got " + repr(sensor.look_side))  # unreachable


def circular_orbit(centre, sensor=None, *, epoch="2024-01-01T00:00:00", half_span=60.0, step=10.0, **keywords):
    r"""A circular Keplerian orbit over ``centre`` from a sensor's parameters, sampled as state vectors.

    Parameters
    ----------
    centre : (float, float, float)
        The scene centre: geodetic longitude, latitude (degrees) and ellipsoidal height (m).
    sensor : Sensor, optional
        ``altitude`` (above the ellipsoid below the scene centre), ``incidence`` at the scene
        centre (the angle between the ellipsoid's normal there and the line of sight), the look
        direction (``look_azimuth`` or ``heading``) and ``look_side``; or those fields as keywords.
    epoch : str or numpy.datetime64
        UTC time at which the scene centre is at zero Doppler (time 0 of the orbit).
    half_span, step : float
        The vectors run from ``-half_span`` to ``+half_span`` seconds, ``step`` apart.

    Notes
    -----
    The orbit's radius is :math:`r = |E| + h_s`, with :math:`E` the ellipsoid point below the
    scene centre and :math:`h_s` the altitude; its speed :math:`\sqrt{GM/r}`. The sensor's place
    at the epoch is the point at radius :math:`r` on the ray from the centre at the incidence
    and look direction; the orbit plane is the one through it whose earth-fixed velocity
    :math:`v_i - \omega \times p` is perpendicular to the line of sight to the centre (zero
    Doppler), flown so that the centre lies on the ``look_side``. With the inertial frame equal
    to ECEF at the epoch, :math:`p_{ECEF}(t) = R_z(-\omega t) p_i(t)` and
    :math:`v_{ECEF} = R_z(-\omega t)(v_i - \omega \times p_i)`. The heading of the flight follows
    from zero Doppler and differs from ``sensor.heading`` by the earth rotation's share (a
    fraction of a degree).

    Examples
    --------
    >>> o = circular_orbit((12.5, 41.9, 0.0), altitude=693e3, incidence=35.0, heading=350.0)
    >>> len(o.times), abs(o.zero_doppler(geodetic_to_ecef(12.5, 41.9, 0.0))) < 1e-6  # the centre at time 0
    (13, True)
    """
    sensor = take(Sensor, sensor, keywords, name="sensor", function="circular_orbit")
    if keywords:
        raise AnisoterrainError(f"circular_orbit() got unexpected keywords {sorted(keywords)}")
    s0, w, radius, speed = _initial_state(tuple(float(v) for v in centre), sensor)
    if not (step > 0 and half_span >= step):
        raise AnisoterrainError(f"step must be > 0 and at most half_span, got step {step!r}, half_span {half_span!r}")
    times = np.arange(-round(half_span / step), round(half_span / step) + 1) * float(step)
    s_hat, rate = s0 / radius, speed / radius
    angle = rate * times[:, None]
    p_in = radius * (np.cos(angle) * s_hat + np.sin(angle) * w)
    v_in = speed * (-np.sin(angle) * s_hat + np.cos(angle) * w)
    v_rel = v_in - np.cross([0.0, 0.0, EARTH_ROTATION], p_in)
    turn = EARTH_ROTATION * times

    def rotate(v):
        c, s = np.cos(turn), np.sin(turn)
        return np.stack([c * v[:, 0] + s * v[:, 1], -s * v[:, 0] + c * v[:, 1], v[:, 2]], axis=1)

    source = (
        f"circular orbit: altitude {sensor.altitude:g} m, incidence {sensor.incidence:g} deg, look azimuth "
        f"{sensor.look_azimuth:g} deg ({sensor.look_side}-looking) at lon {centre[0]:g}, lat {centre[1]:g}"
    )
    return Orbit(np.datetime64(epoch, "ns"), times, rotate(p_in), rotate(v_rel), source=source)


def _from_rows(rows, source):
    if len(rows) < 2:
        raise AnisoterrainError(f"an orbit file must hold at least 2 state vectors, got {len(rows)} in {source}")
    epoch = rows[0][0]
    times = [float((t - epoch) / np.timedelta64(1, "ns")) * 1e-9 for t, _, _ in rows]
    return Orbit(epoch, times, [p for _, p, _ in rows], [v for _, _, v in rows], source=str(source))


def _numbers(values, name, source):
    try:
        out = [float(v) for v in values]
    except (TypeError, ValueError):
        raise AnisoterrainError(f"{name} must be 3 numbers, got {values!r} in {source}") from None
    if len(out) != 3:
        raise AnisoterrainError(f"{name} must be 3 numbers, got {values!r} in {source}")
    return out


def _read_csv(path):
    lines = [line.strip() for line in Path(path).read_text(encoding="utf-8").splitlines() if line.strip()]
    if not lines or lines[0].replace(" ", "") != _CSV_HEADER:
        raise AnisoterrainError(f"an orbit CSV must start with the header {_CSV_HEADER!r}, got {lines[:1]} in {path}")
    rows = []
    for line in lines[1:]:
        cells = line.split(",")
        if len(cells) != 7:
            raise AnisoterrainError(f"an orbit CSV line must have 7 values, got {line!r} in {path}")
        rows.append((_utc(cells[0]), _numbers(cells[1:4], "position", path), _numbers(cells[4:], "velocity", path)))
    return _from_rows(rows, path)


def _read_json(path):
    try:
        vectors = json.loads(Path(path).read_text(encoding="utf-8"))["state_vectors"]
        rows = [
            (
                _utc(v["time_utc"]),
                _numbers(v["position_m"], "position_m", path),
                _numbers(v["velocity_m_s"], "velocity_m_s", path),
            )
            for v in vectors
        ]
    except (json.JSONDecodeError, KeyError, TypeError) as error:
        raise AnisoterrainError(
            f"an orbit JSON must be {{'state_vectors': [{{'time_utc', 'position_m', 'velocity_m_s'}}, ...]}}, "
            f"got {type(error).__name__} {error} in {path}"
        ) from None
    return _from_rows(rows, path)


def _read_eof(path):
    import xml.etree.ElementTree as ET

    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as error:
        raise AnisoterrainError(f"an EOF orbit file must be XML, got {error} in {path}") from None
    rows = []
    for osv in root.iter("OSV"):
        rows.append(
            (
                _utc(osv.findtext("UTC")),
                _numbers([osv.findtext(k) for k in ("X", "Y", "Z")], "X, Y, Z", path),
                _numbers([osv.findtext(k) for k in ("VX", "VY", "VZ")], "VX, VY, VZ", path),
            )
        )
    return _from_rows(rows, path)


def read_orbit(path):
    """The :class:`Orbit` of a state-vector file (``.csv``, ``.json``, Sentinel-1 ``.EOF``; see the module notes)."""
    kind = ORBIT_FORMATS.get(Path(path).suffix.lower())
    if kind is None:
        raise AnisoterrainError(f"orbit must be a {', '.join(sorted(ORBIT_FORMATS))} file, got {Path(path).name!r}")
    if not Path(path).is_file():
        raise AnisoterrainError(f"orbit must be an existing file, got {str(path)!r}")
    return {"CSV": _read_csv, "JSON": _read_json, "EOF": _read_eof}[kind](path)


def _iso(t):
    return np.datetime_as_string(t, unit="us")


def _eof_text(orbit, mission):
    utc = orbit.utc_times
    lines = [
        '<?xml version="1.0" ?>',
        "<Earth_Explorer_File>",
        "  <Earth_Explorer_Header>",
        "    <Fixed_Header>",
        f"      <File_Description>Synthetic orbit (anisoterrain): {orbit.source}</File_Description>",
        f"      <Mission>{mission}</Mission>",
        "      <File_Type>AUX_POEORB</File_Type>",
        f"      <Validity_Period><Validity_Start>UTC={_iso(utc[0])[:19]}</Validity_Start>"
        f"<Validity_Stop>UTC={_iso(utc[-1])[:19]}</Validity_Stop></Validity_Period>",
        "    </Fixed_Header>",
        "    <Variable_Header><Ref_Frame>EARTH_FIXED</Ref_Frame><Time_Reference>UTC</Time_Reference></Variable_Header>",
        "  </Earth_Explorer_Header>",
        '  <Data_Block type="xml">',
        f'    <List_of_OSVs count="{len(utc)}">',
    ]
    for t, p, v in zip(utc, orbit.positions, orbit.velocities, strict=True):
        lines += ["      <OSV>", f"        <UTC>UTC={_iso(t)}</UTC>"]
        lines += [f'        <{k} unit="m">{x:.6f}</{k}>' for k, x in zip(("X", "Y", "Z"), p, strict=True)]
        lines += [f'        <{k} unit="m/s">{x:.6f}</{k}>' for k, x in zip(("VX", "VY", "VZ"), v, strict=True)]
        lines += ["        <Quality>NOMINAL</Quality>", "      </OSV>"]
    return "\n".join(lines + ["    </List_of_OSVs>", "  </Data_Block>", "</Earth_Explorer_File>", ""])


def _orbit_text(orbit, kind, mission):
    if kind == "EOF":
        return _eof_text(orbit, mission)
    utc = [_iso(t) for t in orbit.utc_times]
    if kind == "JSON":
        vectors = [
            {"time_utc": t, "position_m": p.tolist(), "velocity_m_s": v.tolist()}
            for t, p, v in zip(utc, orbit.positions, orbit.velocities, strict=True)
        ]
        return json.dumps({"source": orbit.source, "state_vectors": vectors}, indent=1) + "\n"
    rows = [
        ",".join([t] + [f"{x:.6f}" for x in (*p, *v)])
        for t, p, v in zip(utc, orbit.positions, orbit.velocities, strict=True)
    ]
    return "\n".join([_CSV_HEADER, *rows, ""])


def write_orbit(path, orbit, *, mission="Sentinel-1A", force=False):
    """Write ``orbit`` as ``.csv``, ``.json`` or a Sentinel-1-style ``.EOF`` (atomically; positions and
    velocities with 6 decimals, times to the microsecond); ``mission`` names the EOF's mission."""
    from ..io import atomic_outputs

    kind = ORBIT_FORMATS.get(Path(path).suffix.lower())
    if kind is None:
        raise AnisoterrainError(f"orbit must be a {', '.join(sorted(ORBIT_FORMATS))} file, got {Path(path).name!r}")
    text = _orbit_text(orbit, kind, mission)
    with atomic_outputs([path], force=force) as (tmp,):
        Path(tmp).write_text(text, encoding="utf-8")
    return Path(path)
