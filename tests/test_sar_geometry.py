"""Radar geometry from theory: local incidence, foreshortening, layover and shadow of ridges and cones.

Every expectation is computed here from the flat-earth geometry itself (sensor at height H,
ground distance G0 = H tan(incidence) to the scene centre), never from the module's output.
"""

import math

import numpy as np
import pytest

from anisoterrain.sar import LAYOVER, SHADOW
from anisoterrain.sar import radar_geometry as geometry
from anisoterrain.sar.geometry import Sensor

H = 700e3
INCIDENCE = 35.0


def flat_earth(z, dy, dx=1.0, incidence=INCIDENCE, reference_height=0.0):
    """Ground range, slant range and look angle of every node (sensor toward +y)."""
    rows, cols = z.shape
    g0 = (H - reference_height) * math.tan(math.radians(incidence))
    y = np.arange(rows) * dy - (rows - 1) / 2 * dy
    g = np.broadcast_to((g0 + y)[:, None], z.shape)
    return g, np.hypot(g, H - z), np.arctan2(g, H - z)


def ridge(front, back, h=50.0, rows=260, dy=1.0, top=90, cols=5):
    """A ridge along x: flat ground, a slope of ``front`` degrees up to height h at row ``top``,
    a slope of ``back`` degrees down, flat ground again."""
    y = (np.arange(rows) - top) * dy
    z = np.where(y < 0, h + y * math.tan(math.radians(front)), h - y * math.tan(math.radians(back)))
    return np.repeat(np.maximum(z, 0.0)[:, None], cols, axis=1)


def masks(z, dy=1.0, **kw):
    kw.setdefault("reference_height", 0.0)
    return geometry(z, (1.0, dy), altitude=H, incidence=INCIDENCE, **kw).mask.values


def test_flat_dem_has_empty_masks_and_the_incidence_everywhere():
    z = np.zeros((40, 30))
    for look in (90.0, 270.0, 0.0, 30.0, 123.0):
        g = geometry(z, 2.0, altitude=H, incidence=INCIDENCE, look_azimuth=look)
        assert int(g.mask.max()) == 0
        np.testing.assert_allclose(g.local_incidence.values, g.look_angle.values, atol=1e-9)
        np.testing.assert_allclose(g.foreshortening.values, 1.0, atol=1e-12)
    g = geometry(z, 2.0, altitude=H, incidence=INCIDENCE)
    _, slant, look = flat_earth(z, 2.0)
    np.testing.assert_allclose(g.slant_range.values, slant, rtol=1e-12)
    np.testing.assert_allclose(g.look_angle.values, np.degrees(look), atol=1e-9)
    assert abs(float(g.look_angle[19:21, 14:16].mean()) - INCIDENCE) < 0.01


@pytest.mark.parametrize("alpha", [10.0, 25.0, 45.0, 50.0])
def test_plane_facing_the_sensor_local_incidence_and_foreshortening(alpha):
    dy = 1.0
    rows = 50
    z = np.repeat((np.arange(rows) * dy * math.tan(math.radians(alpha)))[:, None], 6, axis=1)
    g = geometry(z, dy, altitude=H, incidence=INCIDENCE, reference_height=0.0)
    _, _, look = flat_earth(z, dy)
    inner = (slice(2, -2), slice(None))
    expected = np.degrees(look) - alpha  # signed: negative once the slope is steeper than the look angle
    np.testing.assert_allclose(g.local_incidence.values[inner], expected[inner], atol=1e-7)
    np.testing.assert_allclose(
        g.foreshortening.values[inner], (1 - math.tan(math.radians(alpha)) / np.tan(look))[inner], rtol=1e-9
    )
    has_layover = bool((g.mask.values[inner] & LAYOVER).any())
    assert has_layover == (alpha > INCIDENCE)


def test_azimuth_slope_enters_the_unsigned_angle():
    # a plane tilted along azimuth only: cos(theta) = cos(phi) / sqrt(1 + t^2)
    t = 0.5
    z = np.repeat((np.arange(20) * 1.0 * t)[None, :], 30, axis=0)
    g = geometry(z, 1.0, altitude=H, incidence=INCIDENCE, reference_height=float(z.mean()))
    look = np.radians(g.look_angle.values)
    expected = np.degrees(np.arccos(np.cos(look) / math.sqrt(1 + t * t)))
    np.testing.assert_allclose(g.local_incidence.values[:, 2:-2], expected[:, 2:-2], atol=1e-7)


@pytest.mark.parametrize("slope", [33.0, 37.0])
def test_layover_exactly_when_the_front_slope_is_steeper_than_the_incidence(slope):
    z = ridge(slope, 20.0)
    has_layover = bool((masks(z) & LAYOVER).any())
    assert has_layover == (slope > INCIDENCE)


@pytest.mark.parametrize("slope", [53.0, 57.0])
def test_shadow_exactly_when_the_back_slope_is_steeper_than_90_minus_incidence(slope):
    z = ridge(20.0, slope)
    has_shadow = bool((masks(z) & SHADOW).any())
    assert has_shadow == (slope > 90.0 - INCIDENCE)


@pytest.mark.parametrize("slope, layover, shadow", [(30.0, False, False), (45.0, True, False), (60.0, True, True)])
def test_symmetric_ridges(slope, layover, shadow):
    m = masks(ridge(slope, slope))
    assert bool((m & LAYOVER).any()) == layover
    assert bool((m & SHADOW).any()) == shadow
    assert (m == m[:, :1]).all()  # every range line alike


def test_layover_zone_of_a_ridge_from_geometry():
    """A node lies over when another point of its range line has the same slant range: for a
    ridge of top T and front foot F, the slant ranges [R(T), R(F)]."""
    dy, h, front, top = 0.5, 60.0, 55.0, 200
    z = ridge(front, 30.0, h=h, rows=420, dy=dy, top=top)
    m = masks(z, dy)[:, 2]
    _, slant, _ = flat_earth(z, dy)
    slant = slant[:, 2]
    foot = top - int(round(h / math.tan(math.radians(front)) / dy))
    r_top, r_foot = slant[top], slant[foot]
    step = np.abs(np.diff(slant)).max()  # one node's change of slant range
    inside = (slant > r_top + step) & (slant < r_foot - step)
    outside = (slant < r_top - step) | (slant > r_foot + step)
    assert (m[inside] & LAYOVER).all()
    assert not (m[outside] & LAYOVER).any()
    assert (m[foot + 1 : top + 1] & LAYOVER).all()  # the whole front slope
    # the flat ground in front that lies over: from where R = R(T) on z = 0 to the foot
    g0 = H * math.tan(math.radians(INCIDENCE))
    g_foot = g0 + (foot - (z.shape[0] - 1) / 2) * dy
    expected_length = g_foot - math.sqrt(r_top**2 - H**2)
    measured = np.count_nonzero(m[:foot] & LAYOVER) * dy
    assert abs(measured - expected_length) <= dy


@pytest.mark.parametrize("h", [20.0, 60.0])
def test_shadow_length_from_geometry(h):
    """Behind a top at height h and ground range g_t, the ray from the sensor reaches z = 0 at
    g_t H / (H - h): the shadow is g_t h / (H - h) ~ h tan(phi) long."""
    dy, top = 0.25, 200
    z = ridge(20.0, 70.0, h=h, rows=600, dy=dy, top=top)
    m = masks(z, dy)[:, 2]
    g, _, look = flat_earth(z, dy)
    g_top = g[top, 0]
    expected = g_top * h / (H - h)
    assert math.isclose(expected, h * math.tan(look[top, 0]), rel_tol=1e-3)
    shadow = np.flatnonzero(m & SHADOW)
    assert shadow.min() == top + 1  # the back slope, right behind the top
    assert (np.diff(shadow) == 1).all()  # one unbroken run
    assert abs(shadow.size * dy - expected) <= dy


def cone(slope, h=40.0, n=121, d=1.0):
    c = (n - 1) / 2
    y, x = np.mgrid[0:n, 0:n]
    r = np.hypot((x - c) * d, (y - c) * d)
    return np.maximum(h - r * math.tan(math.radians(slope)), 0.0)


@pytest.mark.parametrize("slope", [50.0, 62.0])
def test_cone_masks_are_mirror_symmetric_about_its_range_line(slope):
    z = cone(slope)
    m = masks(z)
    assert (m == m[:, ::-1]).all()
    c = z.shape[0] // 2
    assert (m[:, c] & LAYOVER).any()  # the sensor-facing side lies over
    if slope > 90 - INCIDENCE:
        assert (m[c + 1 :, c] & SHADOW).any() and not (m[: c - 1, :] & SHADOW).any()
    else:
        assert not (m & SHADOW).any()
    # layover exactly where the range slope of a node is steeper than its look angle
    zy = np.gradient(z, 1.0, axis=0)
    _, _, look = flat_earth(z, 1.0)
    steep = zy > np.tan(look) + 0.05
    assert (m[steep] & LAYOVER).all()


def test_look_azimuth_turns_the_masks():
    z = ridge(60.0, 60.0, rows=200, top=100, cols=7)
    m_90 = masks(z)
    m_270 = masks(np.ascontiguousarray(z[::-1]), look_azimuth=270.0)  # mirrored DEM seen from the other side
    np.testing.assert_array_equal(m_270[::-1], m_90)
    m_0 = masks(np.ascontiguousarray(z.T), look_azimuth=0.0)  # the same ridge along y, seen along +x
    np.testing.assert_array_equal(m_0, m_90.T)
    m_oblique = masks(z, look_azimuth=80.0)  # 10 deg off: still both effects, on the same sides
    assert (m_oblique[:100] & LAYOVER).any() and (m_oblique[101:] & SHADOW).any()


def test_missing_heights():
    z = ridge(45.0, 45.0)
    z[120:125, 2] = np.nan
    g = geometry(z, 1.0, altitude=H, incidence=INCIDENCE)
    assert int(g.mask[122, 2]) == 0 and np.isnan(float(g.slant_range[122, 2]))
    assert np.isfinite(g.slant_range.values[:, 0]).all()


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(incidence=0.0), "incidence must be a finite number in"),
        (dict(incidence=90.0), "incidence must be a finite number in"),
        (dict(incidence=float("nan")), "incidence must be"),
        (dict(altitude=-1.0), "altitude must be"),
        (dict(altitude=30.0), "altitude must be above"),
        (dict(look_azimuth="east"), "look_azimuth must be"),
    ],
)
def test_bad_sensor(kwargs, message):
    z = np.full((8, 8), 40.0)
    with pytest.raises(ValueError, match=message):
        geometry(z, 1.0, **kwargs)


def test_bad_dem():
    with pytest.raises(ValueError, match="pixel_size is required"):
        geometry(np.zeros((4, 4)))
    with pytest.raises(ValueError, match="2-D array"):
        geometry(np.zeros(4), 1.0)
    with pytest.raises(ValueError, match="no finite heights"):
        geometry(np.full((4, 4), np.nan), 1.0)
    with pytest.raises(ValueError, match="pixel_size must be"):
        geometry(np.zeros((4, 4)), -2.0)
    with pytest.raises(ValueError, match="nadir"):
        geometry(np.zeros((400, 4)), 1000.0, altitude=1000.0, incidence=1.0)


def test_sensor_vectors():
    s = Sensor(look_azimuth=90)  # right-looking by default: looking north, it flies west
    assert s.look == (0.0, 1.0) and s.flight == (-1.0, 0.0) and s.heading == 270.0
    s = Sensor(look_azimuth=90, look_side="left")  # left-looking: flying east
    assert s.look == (0.0, 1.0) and s.flight == (1.0, 0.0) and s.heading == 90.0
    s = Sensor(look_azimuth=-30)
    assert s.look_azimuth == 330.0
    assert math.isclose(math.hypot(*s.look), 1.0)
