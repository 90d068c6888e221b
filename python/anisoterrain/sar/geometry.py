"""Side-looking radar geometry over a DEM: slant range, local incidence, layover and shadow.

Conventions: x is east and y north (the DEM's coordinates; a north-up file is read with y
increasing northward). The sensor is given by its ``heading`` (flight bearing, clockwise from
north) and ``look_side`` (right by default, as Sentinel-1), or directly by ``look_azimuth``
(degrees, counter-clockwise from +x toward +y, as every azimuth in the package), the horizontal
direction from the sensor toward the scene (:class:`Sensor`). The default, look_azimuth 90
(looking north, right-looking: heading 270), keeps the paper's axes (Xia et al. 2009,
section 5): columns along azimuth, rows along ground range, the sensor on the side of the
smallest y. The earth is flat, the orbit a straight line at height ``altitude`` above
the datum z = 0, and every point is seen at zero Doppler, from the point of the track nearest
to it. The track is placed so that the look angle to the scene centre, on the plane of the
reference height (the DEM's mean height by default), is ``incidence``.

For a node at horizontal position p with height z:

* ground range g = G0 + (p - c) . u, with u the unit look direction, c the scene centre and
  G0 = (altitude - z_ref) tan(incidence) the ground distance from the nadir track to c;
* azimuth s = (p - c) . v, with v the flight direction: the look direction turned 90 degrees
  counter-clockwise for a right-looking sensor (v = (-sin a, cos a)), clockwise for a
  left-looking one (v = (sin a, -cos a)); see :class:`Sensor` for heading and look side;
* slant range R = sqrt(g^2 + (altitude - z)^2) and look angle phi = atan2(g, altitude - z);
* range slope z_g = grad z . u and the unit vector toward the sensor s_hat = (-sin phi u, cos phi),
  so the cosine of the local incidence angle is
  ``cos(theta_loc) = n . s_hat = (z_g sin(phi) + cos(phi)) / sqrt(1 + |grad z|^2)``;
  ``local_incidence`` is that angle, with the sign of phi - atan(z_g): negative where the slope
  facing the sensor is steeper than the look angle (the facet then lies over);
* foreshortening F = (dR/dg) / (dR/dg on flat ground) = 1 - z_g / tan(phi): 1 on flat ground,
  between 0 and 1 on slopes facing the sensor (compressed), negative in layover, above 1 on
  slopes facing away (stretched).

Masks (codes as in SNAP's layover-shadow mask): 1 layover, 2 shadow, 3 both. Each range line
(a column of nodes for the default look; for a look along no grid axis, the DEM resampled on
the bilinear surface along range lines, twice per node spacing) is scanned from near to far
range (Kropatsch & Strobl 1990):

* shadow: a node whose look angle does not exceed the largest look angle of the nodes nearer to
  the sensor is hidden behind them;
* layover, forward pass: a node whose slant range is not larger than that of some nearer node;
  backward pass: a node whose slant range is not smaller than that of some farther node. Both
  mark every node that shares its slant range with another one.

References
----------
Kropatsch, W. G. & Strobl, D. (1990). The generation of SAR layover and shadow maps from
digital elevation models. IEEE Trans. Geosci. Remote Sens. 28(1), 98-107.
Curlander, J. C. & McDonough, R. N. (1991). Synthetic Aperture Radar: Systems and Signal
Processing, ch. 8. Wiley.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import ClassVar

import numpy as np

from .._shared.directions import SIDES, heading_from_look_azimuth, look_azimuth_from_heading
from .._shared.errors import AnisoterrainError
from .._shared.options import (
    AZIMUTH,
    COORDINATE,
    LENGTH,
    Bounds,
    Choice,
    Options,
    Pair,
    Real,
    Rule,
    refuse_unknown,
    take,
)
from .._shared.validate import check_number
from ._checks import dem_array

__all__ = [
    "LAYOVER",
    "MASK_CODES",
    "SHADOW",
    "NodeGeometry",
    "Placement",
    "RangeLines",
    "Sensor",
    "node_geometry",
    "radar_geometry",
    "radar_masks",
]

#: Mask bit of a node in layover.
LAYOVER = 1
#: Mask bit of a node in radar shadow.
SHADOW = 2
#: Meaning of each mask value.
MASK_CODES = {0: "none", 1: "layover", 2: "shadow", 3: "layover and shadow"}

# Exact unit vectors for the axis-aligned looks, so that a default look keeps x and y separate.
_AXIS_LOOKS = {0: (1.0, 0.0), 90: (0.0, 1.0), 180: (-1.0, 0.0), 270: (0.0, -1.0)}


@dataclasses.dataclass(frozen=True)
class Sensor(Options):
    """A side-looking sensor over flat earth, defined like a real one: a heading and a look side.

    The horizontal look direction is given either as ``heading`` (the bearing of the flight,
    degrees clockwise from north) with ``look_side``, or directly as ``look_azimuth``; the
    other is derived (:func:`anisoterrain.directions.look_azimuth_from_heading`): a right-looking
    sensor looks 90 degrees clockwise from its flight, ``look_azimuth = -heading`` (mod 360),
    a left-looking one ``180 - heading``. North is +y (the DEM's y coordinate; north-up files
    are read so). A Sentinel-1 ascending pass is ``Sensor(heading=350, look_side="right")``:
    ``look_azimuth`` 10, looking east.

    Parameters
    ----------
    altitude : float
        Height of the track above the datum z = 0, meters (> 0; 700 km by default).
    incidence : float
        Look angle at the scene centre on the reference plane, degrees, in (0, 90).
    look_azimuth : float, optional
        Horizontal look direction, degrees counter-clockwise from +x (east) toward +y (north).
        90 (looking north) when neither it nor ``heading`` is given: the paper's axes, flight
        along the columns and range along the rows.
    heading : float, optional
        Flight direction, degrees clockwise from north.
    look_side : {"right", "left"}
        The side the sensor looks to, seen along the flight (right, as Sentinel-1 and most SAR).

    Raises
    ------
    AnisoterrainError
        A bad value (one line naming the field, its range and the value), or ``look_azimuth``
        and ``heading`` that disagree.

    Examples
    --------
    >>> Sensor(heading=350.0).look_azimuth
    10.0
    >>> Sensor(incidence=95.0)
    Traceback (most recent call last):
    ...
    anisoterrain.AnisoterrainError: incidence must be a finite number in (0, 90) degrees, got 95.0
    """

    altitude: float = 700e3
    incidence: float = 35.0
    look_azimuth: float | None = None
    heading: float | None = None
    look_side: str = "right"

    rules: ClassVar[Mapping[str, Rule]] = {
        "altitude": Real(LENGTH, " (meters)"),
        "incidence": Real(Bounds(0.0, 90.0, lo_open=True, hi_open=True), " degrees"),
        "look_side": Choice(SIDES),
        "look_azimuth": Real(AZIMUTH, " (degrees)", optional=True),
        "heading": Real(AZIMUTH, " (degrees, clockwise from north)", optional=True),
    }

    def _check_together(self):
        look = None if self.look_azimuth is None else self.look_azimuth % 360.0
        if self.heading is not None:
            derived = look_azimuth_from_heading(self.heading, self.look_side)
            if look is not None and abs((look - derived + 180.0) % 360.0 - 180.0) > 1e-9:
                raise AnisoterrainError(
                    f"look_azimuth must agree with heading {self.heading:g} looking {self.look_side} "
                    f"({derived:g}), got {self.look_azimuth!r}; give one of them"
                )
            look = derived
        look = 90.0 if look is None else look
        object.__setattr__(self, "look_azimuth", look)
        object.__setattr__(self, "heading", heading_from_look_azimuth(look, self.look_side))

    @property
    def look(self):
        """Unit look direction u = (u_x, u_y) on the ground."""
        exact = _AXIS_LOOKS.get(self.look_azimuth)
        if exact is not None:
            return exact
        angle = math.radians(self.look_azimuth)
        return math.cos(angle), math.sin(angle)

    @property
    def flight(self):
        """Unit flight (azimuth) direction v: the look turned back by 90 degrees toward the
        look side, ``(-u_y, u_x)`` for a right-looking sensor, ``(u_y, -u_x)`` for a left-looking one."""
        ux, uy = self.look
        return (-uy + 0.0, ux + 0.0) if self.look_side == "right" else (uy + 0.0, -ux + 0.0)

    @property
    def axis_aligned(self):
        return self.look_azimuth in _AXIS_LOOKS


def _lattice_spacing(direction, dx, dy):
    """Spacing of the node lattice along a unit direction: 1 / sqrt((d_x/dx)^2 + (d_y/dy)^2)."""
    return 1.0 / math.hypot(direction[0] / dx, direction[1] / dy)


@dataclasses.dataclass
class NodeGeometry:
    """Radar geometry of every node of a grid (arrays of the grid's shape, NaN where invalid).

    ``look_angle`` and ``local_incidence`` are in radians here; ``area`` is the facet's true
    surface area dx dy sqrt(1 + |grad z|^2) and ``projected_area`` its area projected onto the
    plane perpendicular to the look direction, dx dy (z_g sin(phi) + cos(phi)) (Small 2011).
    """

    azimuth: np.ndarray
    ground_range: np.ndarray
    slant_range: np.ndarray
    look_angle: np.ndarray
    cos_local: np.ndarray
    local_incidence: np.ndarray
    foreshortening: np.ndarray
    area: np.ndarray
    projected_area: np.ndarray
    valid: np.ndarray
    mask: np.ndarray
    reference_height: float
    nadir_distance: float

    def crop(self, pad):
        """The same geometry without a border of ``pad`` nodes."""
        if pad == 0:
            return self
        inner = (slice(pad, -pad), slice(pad, -pad))
        fields = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        return NodeGeometry(**{k: (v[inner] if isinstance(v, np.ndarray) else v) for k, v in fields.items()})


def horizontal_coordinates(shape, dx, dy, sensor, *, centre, nadir_distance, offset=(0, 0)):
    """Azimuth s and ground range g (meters) of the nodes of a grid.

    Node (i, j) sits at (x, y) = ((j + offset[1]) dx, (i + offset[0]) dy); ``centre`` is the
    scene centre (x, y) and ``nadir_distance`` G0 the ground distance from the track to it.
    """
    ux, uy = sensor.look
    vx, vy = sensor.flight
    x = (np.arange(shape[1], dtype=np.float64) + offset[1]) * dx - centre[0]
    y = (np.arange(shape[0], dtype=np.float64) + offset[0]) * dy - centre[1]
    ground = nadir_distance + (x[None, :] * ux + y[:, None] * uy)
    azimuth = x[None, :] * vx + y[:, None] * vy
    return np.broadcast_to(azimuth, shape).copy(), np.broadcast_to(ground, shape).copy()


def _reference_height(heights, sensor, reference_height):
    """The height of the plane of the centre look angle (the finite heights' mean by default),
    checked below the sensor's altitude together with the DEM's highest point."""
    finite_heights = heights[np.isfinite(heights)]
    if reference_height is None:
        reference_height = float(finite_heights.mean())
    reference_height = check_number("reference_height", reference_height, unit=" (meters)")
    top = float(finite_heights.max())
    if not sensor.altitude > max(top, reference_height):
        raise AnisoterrainError(
            f"altitude must be above the DEM's highest point and the reference height "
            f"({max(top, reference_height):g} m), got {sensor.altitude:g}"
        )
    return reference_height


@dataclasses.dataclass(frozen=True)
class Placement(Options):
    """Where a grid of nodes lies in the scene of a sensor (:func:`node_geometry`).

    Parameters
    ----------
    reference_height : float, optional
        Height of the plane on which the centre look angle is the sensor's ``incidence``,
        meters; the mean of the grid's finite heights by default.
    offset : (float, float)
        Grid index (row, col) of node (0, 0) in the scene, in nodes (negative for a padded
        border; half nodes for the corners between nodes).
    centre : (float, float), optional
        Scene centre (x, y) in meters; the middle of the grid by default.

    Examples
    --------
    >>> Placement(offset=(-2, -2)).offset
    (-2.0, -2.0)
    >>> Placement(reference_height=float("nan"))
    Traceback (most recent call last):
    ...
    anisoterrain.AnisoterrainError: reference_height must be a finite number in [-1e+09, 1e+09] (meters), got nan
    """

    reference_height: float | None = None
    offset: tuple[float, float] = (0.0, 0.0)
    centre: tuple[float, float] | None = None

    rules: ClassVar[Mapping[str, Rule]] = {
        "reference_height": Real(COORDINATE, " (meters)", optional=True),
        "offset": Pair(positive=False),
        "centre": Pair(positive=False, unit=" (meters)", optional=True, bounds=COORDINATE),
    }


def node_geometry(heights, dx, dy, sensor, *, placement=None, line_spacing=None, masks=True, **keywords):
    """Radar geometry of every node of ``heights`` (see the module docstring for the formulas).

    Parameters
    ----------
    heights : ndarray (rows, cols)
        Heights in meters; NaN marks missing nodes.
    dx, dy : float
        Column and row spacing, meters (x first, as every pixel-size pair of the package).
    sensor : Sensor
    placement : Placement, optional
        The grid's place in the scene: the reference height, the index of node (0, 0) and
        the scene centre; or its fields as keywords (``reference_height``, ``offset``,
        ``centre``), not both.
    line_spacing : float, optional
        Azimuth spacing of the range lines resampled when the look is along no grid axis;
        the lattice spacing along the flight direction by default.
    masks : bool
        Scan for layover and shadow (False leaves ``mask`` at 0).
    """
    placement = take(Placement, placement, keywords, name="placement", function="node_geometry")
    refuse_unknown("node_geometry", keywords)
    offset, centre = placement.offset, placement.centre
    rows, cols = heights.shape
    if centre is None:
        centre = ((offset[1] + (cols - 1) / 2) * dx, (offset[0] + (rows - 1) / 2) * dy)
    reference_height = _reference_height(heights, sensor, placement.reference_height)
    nadir = (sensor.altitude - reference_height) * math.tan(math.radians(sensor.incidence))
    from .._shared import _core

    heights = np.ascontiguousarray(heights, dtype=np.float64)
    azimuth, ground, slant, look_angle, cos_local, local, foreshortening, norm, projected, valid = (
        _core.sar_node_geometry(
            heights,
            float(dy),  # the core's binding takes the row spacing first
            float(dx),
            (float(offset[0]), float(offset[1])),
            sensor.altitude,
            sensor.look,
            sensor.flight,
            (float(centre[0]), float(centre[1])),
            nadir,
        )
    )
    if ground.min() <= 0:
        raise AnisoterrainError(
            f"the scene reaches the sensor's nadir track: incidence must be larger for a scene "
            f"{ground.max() - ground.min():.0f} m wide in range at altitude {sensor.altitude:g} m, got {sensor.incidence:g}"
        )
    if masks:
        tan_phi = ground / (sensor.altitude - heights)  # monotonic in the look angle, as the scan needs
        lines = RangeLines(heights, (dx, dy), line_spacing)
        mask = radar_masks(azimuth, ground, tan_phi, slant, sensor, valid=valid, lines=lines)
    else:
        mask = np.zeros(heights.shape, dtype=np.uint8)
    return NodeGeometry(
        azimuth=azimuth,
        ground_range=ground,
        slant_range=slant,
        look_angle=look_angle,
        cos_local=cos_local,
        local_incidence=local,
        foreshortening=foreshortening,
        area=dx * dy * norm,
        projected_area=dx * dy * projected,
        valid=valid,
        mask=mask,
        reference_height=reference_height,
        nadir_distance=nadir,
    )


def _line_scans(look, slant, reverse=False):
    """Masks of range lines laid along axis 0 (one line per column), near range first (last
    when ``reverse``), scanned by the Rust core.

    ``look`` is any increasing function of the look angle (its tangent here), NaN where missing.
    """
    from .._shared import _core

    return _core.sar_column_masks(
        np.ascontiguousarray(look, dtype=np.float64), np.ascontiguousarray(slant, dtype=np.float64), reverse
    )


@dataclasses.dataclass(frozen=True, eq=False)
class RangeLines(Options):
    """What :func:`radar_masks` needs to resample range lines for a look along no grid axis.

    Parameters
    ----------
    heights : ndarray (rows, cols), optional
        The grid's heights, meters (NaN where missing).
    spacing : (float, float), optional
        The grid's node spacing ``(dx, dy)``, meters.
    line_spacing : float, optional
        Azimuth spacing of the resampled range lines, meters (> 0); the lattice spacing along
        the flight by default.

    Examples
    --------
    >>> RangeLines(spacing=2.0).spacing
    (2.0, 2.0)
    >>> RangeLines(line_spacing=0.0)
    Traceback (most recent call last):
    ...
    anisoterrain.AnisoterrainError: line_spacing must be a finite number in [1e-09, 1e+09] (meters), got 0.0
    """

    heights: np.ndarray | None = None
    spacing: tuple[float, float] | None = None
    line_spacing: float | None = None

    rules: ClassVar[Mapping[str, Rule]] = {
        "spacing": Pair(unit=" (meters)", optional=True, bounds=LENGTH),
        "line_spacing": Real(LENGTH, " (meters)", optional=True),
    }


def radar_masks(azimuth, ground, look, slant, sensor, *, valid=None, lines=None, **keywords):
    """Layover (1) and shadow (2) mask of every node by scanning range lines near to far.

    ``look`` is the look angle or any increasing function of it. For an axis-aligned look each
    grid column (or row) is a range line. Otherwise ``lines`` (a :class:`RangeLines`, or its
    fields ``heights``, ``spacing`` = (dx, dy) and ``line_spacing`` as keywords, not both)
    gives what the resampling needs: the DEM is resampled bilinearly on a grid of range lines,
    ``line_spacing`` apart in azimuth (the lattice spacing along the flight by default) and the
    lattice spacing along the look apart in ground range; the lines are scanned and every node
    takes the mask of the nearest sample. Missing nodes (``valid`` False) neither hide nor
    share a range, and get 0.
    """
    lines = take(RangeLines, lines, keywords, name="lines", function="radar_masks")
    refuse_unknown("radar_masks", keywords)
    if valid is not None:
        look = np.where(valid, look, np.nan)
        slant = np.where(valid, slant, np.nan)
    if sensor.axis_aligned:
        # range lines along axis 0 (the columns) for a look along y, along axis 1 otherwise
        along_y = int(sensor.look_azimuth) in (90, 270)
        reverse = int(sensor.look_azimuth) in (180, 270)
        if along_y:
            mask = _line_scans(look, slant, reverse)
        else:
            mask = _line_scans(look.T, slant.T, reverse).T.copy()
    else:
        if lines.heights is None or lines.spacing is None:
            raise AnisoterrainError("an oblique look needs the heights and the spacing to resample range lines")
        mask = _oblique_masks(azimuth, ground, sensor, valid, lines)
    if valid is not None:
        mask[~valid] = 0
    return mask


_OBLIQUE_OVERSAMPLING = 2  # samples per node spacing along the resampled range lines, both ways


def _oblique_masks(azimuth, ground, sensor, valid, lines):
    """Masks for a look along no grid axis: scan range lines resampled from the DEM.

    The lines are sampled twice per node spacing in azimuth and in ground range on the
    bilinear surface through the nodes (NaN outside the grid or next to a missing node), scanned
    in the Rust core line by line in parallel; every node takes the mask of its nearest sample.
    """
    heights = lines.heights
    use = valid if valid is not None else np.isfinite(heights)
    extents = (float(azimuth[use].min()), float(azimuth[use].max()), float(ground[use].min()), float(ground[use].max()))
    corners = (azimuth[:2, :2], ground[:2, :2])
    spec = oblique_lines(extents, corners, sensor, lines.spacing, lines.line_spacing)
    source = np.ascontiguousarray(np.where(use, heights, np.nan), dtype=np.float64)
    from .._shared import _core

    return _core.sar_oblique_masks(
        source, sensor.altitude, *spec, np.ascontiguousarray(azimuth), np.ascontiguousarray(ground)
    )


def oblique_lines(extents, corners, sensor, spacing, line_spacing=None):
    """The range lines of :func:`_oblique_masks` for nodes whose valid ones span ``extents`` =
    (azimuth min, azimuth max, ground min, ground max) and whose first 2 x 2 nodes have
    ``corners`` = (azimuth, ground): ``(lines, origin, inverse)`` as the core's scans take them,
    ``lines`` = (s0, g0, step_s, step_g, n_s, n_g)."""
    (dx, dy), (azimuth, ground) = spacing, corners
    step_g = _lattice_spacing(sensor.look, dx, dy) / _OBLIQUE_OVERSAMPLING
    step_s = (
        line_spacing if line_spacing is not None else _lattice_spacing(sensor.flight, dx, dy)
    ) / _OBLIQUE_OVERSAMPLING
    s0, g0 = extents[0] - step_s, extents[2] - step_g
    n_s = int(math.ceil((extents[1] + step_s - s0) / step_s)) + 1
    n_g = int(math.ceil((extents[3] + step_g - g0) / step_g)) + 1
    # the grid's (azimuth, ground range) is affine in (col, row): invert it for the samples
    forward = np.array(
        [
            [azimuth[0, 1] - azimuth[0, 0], azimuth[1, 0] - azimuth[0, 0]],
            [ground[0, 1] - ground[0, 0], ground[1, 0] - ground[0, 0]],
        ]
    )
    inverse = np.linalg.inv(forward)
    origin = (float(azimuth[0, 0]), float(ground[0, 0]))
    pairs = ((float(inverse[0, 0]), float(inverse[0, 1])), (float(inverse[1, 0]), float(inverse[1, 1])))
    return (s0, g0, step_s, step_g, n_s, n_g), origin, pairs


def radar_geometry(dem, sensor=None, *, pixel_size=None, reference_height=None, **keywords):
    """Radar geometry of a DEM on its own grid: slant range, local incidence, masks.

    Parameters
    ----------
    dem : Grid, ndarray or xarray.DataArray (rows, cols)
        Heights in meters, rows along ground range (y), columns along azimuth (x).
    sensor : Sensor, optional
        The sensor; or its fields ``altitude``, ``incidence``, ``look_azimuth``, ``heading``,
        ``look_side`` as keywords (not both). A number or pair here is read as ``pixel_size``,
        the second positional argument of earlier releases.
    pixel_size : float or (dx, dy), optional
        Spacing in meters; read from a DataArray's coordinates when omitted.
    reference_height : float, optional
        Height of the plane where the centre look angle equals ``incidence`` (mean height).

    Returns
    -------
    xarray.Dataset
        ``slant_range`` (m), ``ground_range`` (m from the nadir track), ``azimuth`` (m from the
        scene centre), ``look_angle`` and ``local_incidence`` (degrees; the latter signed, see
        the module docstring), ``foreshortening`` and ``mask`` (0 none, 1 layover, 2 shadow,
        3 both), dims ("y", "x").

    Examples
    --------
    >>> import numpy as np
    >>> g = radar_geometry(np.zeros((4, 5)), Sensor(incidence=30.0), pixel_size=10.0)
    >>> bool((g.mask == 0).all()), round(float(g.local_incidence[2, 2]), 3)
    (True, 30.0)
    >>> bool((radar_geometry(np.zeros((4, 5)), 10.0, incidence=30.0) == g).all())
    True
    """
    sensor, pixel_size = sensor_and_pixel_size(sensor, pixel_size, keywords, function="radar_geometry")
    refuse_unknown("radar_geometry", keywords)
    import xarray as xr

    heights, (dx, dy), _, coords = dem_array(dem, pixel_size)
    geo = node_geometry(heights, dx, dy, sensor, placement=Placement(reference_height))
    dims = ("y", "x")
    return xr.Dataset(
        {
            "slant_range": (dims, geo.slant_range, {"units": "m"}),
            "ground_range": (dims, geo.ground_range, {"units": "m"}),
            "azimuth": (dims, geo.azimuth, {"units": "m"}),
            "look_angle": (dims, np.degrees(geo.look_angle), {"units": "degrees"}),
            "local_incidence": (dims, np.degrees(geo.local_incidence), {"units": "degrees"}),
            "foreshortening": (dims, geo.foreshortening, {"units": "1"}),
            "mask": (
                dims,
                geo.mask,
                {"flag_values": [0, 1, 2, 3], "flag_meanings": "none layover shadow layover_and_shadow"},
            ),
        },
        coords=coords,
        attrs=_sensor_attrs(sensor, geo),
    )


def sensor_and_pixel_size(sensor, pixel_size, keywords, *, function):
    """The :class:`Sensor` of a call (given, or built from its keywords in ``keywords``, popped)
    and its pixel size: a number or pair in the place of ``sensor`` is the pixel size, the
    second positional argument of earlier releases (then ``pixel_size`` must not be given too)."""
    if sensor is not None and not isinstance(sensor, Sensor):
        if pixel_size is not None:
            raise AnisoterrainError(
                f"{function}() takes the pixel size as pixel_size= or in the place of the sensor, not both: "
                f"got {sensor!r} and pixel_size={pixel_size!r}"
            )
        sensor, pixel_size = None, sensor
    return take(Sensor, sensor, keywords, name="sensor", function=function), pixel_size


def _sensor_attrs(sensor, geo):
    return {
        "altitude_m": sensor.altitude,
        "incidence_deg": sensor.incidence,
        "look_azimuth_deg": sensor.look_azimuth,
        "heading_deg": sensor.heading,
        "look_side": sensor.look_side,
        "reference_height_m": geo.reference_height,
        "nadir_distance_m": geo.nadir_distance,
        "mask_codes": "0 none, 1 layover, 2 shadow, 3 layover and shadow",
    }
