"""Raw echoes and range-Doppler focusing, checked against the textbook impulse response.

Unweighted processing of a band B in range and B_D = 0.886 * 2 v / L_a in azimuth gives a 2D
sinc: -3 dB widths 0.886 c / (2 B) and L_a / 2, peak sidelobes at -13.26 dB (Cumming & Wong
2005, section 2.7); a Hamming window (0.54 + 0.46 cos) widens the mainlobe by 1.30 / 0.886 and
lowers the sidelobes to -42.7 dB (Harris 1978).
"""

import doctest
import importlib
import math

import numpy as np
import pytest
import xarray as xr

from anisoterrain.sar import Radar, impulse_response, point_echo, range_doppler, scene_echo
from anisoterrain.sar.echo import SPEED_OF_LIGHT
from anisoterrain.sar.irf import analyze_cut

C = SPEED_OF_LIGHT


@pytest.fixture(scope="module", params=["sinc", "rect"])
def focused(request):
    radar = Radar(beam=request.param)
    target = (3.0, radar.scene_range + 10.3)
    return radar, target, range_doppler(point_echo([target], radar))


def test_focused_point_target_resolution_pslr_and_position(focused):
    radar, target, image = focused
    irf = impulse_response(image)
    range_theory = 0.886 * C / (2 * radar.bandwidth)
    azimuth_theory = radar.antenna_length / 2
    assert abs(irf.range.resolution / range_theory - 1) < 0.03
    assert abs(irf.azimuth.resolution / azimuth_theory - 1) < 0.03
    assert abs(irf.range.pslr + 13.26) < 0.3
    assert abs(irf.azimuth.pslr + 13.26) < 0.3
    # ISLR of a sinc, mainlobe between the first nulls: -9.68 dB (a finite cut misses a little)
    assert abs(irf.range.islr + 9.68) < 0.5 and abs(irf.azimuth.islr + 9.68) < 0.5
    assert abs(irf.peak_azimuth - target[0]) < 0.05 * azimuth_theory
    assert abs(irf.peak_range - target[1]) < 0.05 * range_theory


@pytest.mark.slow
def test_hamming_weighting_widens_the_mainlobe_and_lowers_the_sidelobes():
    radar = Radar()
    target = (0.0, radar.scene_range)
    irf = impulse_response(range_doppler(point_echo([target], radar), weighting="hamming"))
    ratio = 1.30 / 0.886
    assert abs(irf.range.resolution / (0.886 * C / (2 * radar.bandwidth)) / ratio - 1) < 0.03
    assert abs(irf.azimuth.resolution / (radar.antenna_length / 2) / ratio - 1) < 0.03
    assert irf.range.pslr < -38 and irf.azimuth.pslr < -38
    only_range = impulse_response(
        range_doppler(point_echo([target], radar), range_weighting="hamming", azimuth_weighting=None)
    )
    assert only_range.range.pslr < -38 and abs(only_range.azimuth.pslr + 13.26) < 0.3


@pytest.mark.slow
def test_several_targets_focus_at_their_own_positions():
    radar = Radar()
    r0 = radar.scene_range
    targets = [(-40.0, r0 - 150.0), (25.0, r0 + 12.5), (60.0, r0 + 300.0)]
    image = range_doppler(point_echo(targets, radar, amplitudes=[1.0, 0.5j, 2.0]))
    for x, r in targets:
        irf = impulse_response(image, position=(x, r))
        assert abs(irf.peak_azimuth - x) < 0.3 and abs(irf.peak_range - r) < 0.15
        assert abs(irf.azimuth.resolution / (radar.antenna_length / 2) - 1) < 0.03
    peaks = [impulse_response(image, position=t).peak_intensity for t in targets]
    np.testing.assert_allclose(np.sqrt(np.array(peaks) / peaks[0]), [1.0, 0.5, 2.0], rtol=0.02)


def test_sinc_method_matches_direct_evaluation():
    radar = Radar(beam="rect")
    targets = [(3.0, radar.scene_range + 10.3), (40.0, radar.scene_range + 200.77)]
    direct = point_echo(targets, radar, method="direct")
    fast = point_echo(targets, radar, method="sinc")
    assert direct.shape == fast.shape
    error = np.sum(np.abs(direct.values - fast.values) ** 2) / np.sum(np.abs(direct.values) ** 2)
    # they differ at the chirp's sharp ends, which the sampled formula aliases and the
    # band-limited fractional delay does not
    assert 10 * np.log10(error) < -25
    a = impulse_response(range_doppler(direct), position=targets[1])
    b = impulse_response(range_doppler(fast), position=targets[1])
    assert abs(a.peak_range - b.peak_range) < 0.02 and abs(a.peak_azimuth - b.peak_azimuth) < 0.02
    assert abs(a.range.resolution - b.range.resolution) < 0.01 * a.range.resolution


def test_range_cell_migration_correction_matters_when_migration_is_large():
    """An airborne L-band radar with a wide beam: the target walks R0 (1 / D - 1), almost three
    range cells, across the aperture. With RCMC it focuses to L_a / 2; without, it smears."""
    radar = Radar(
        carrier=1.27e9,
        bandwidth=20e6,
        pulse_length=20e-6,
        sampling_rate=24e6,
        prf=290.0,
        speed=200.0,
        antenna_length=1.5,
        altitude=5000.0,
        incidence=45.0,
        beam="rect",
    )
    lam_f = radar.wavelength * radar.doppler_bandwidth / 2 / (2 * radar.speed)
    migration = radar.scene_range * (1 / math.sqrt(1 - lam_f**2) - 1)
    assert migration > 2.5 * C / (2 * radar.sampling_rate)
    echo = point_echo([(0.0, radar.scene_range)], radar)
    good = impulse_response(range_doppler(echo))
    assert abs(good.azimuth.resolution / (radar.antenna_length / 2) - 1) < 0.03
    bad = impulse_response(range_doppler(echo, rcmc=False))
    assert bad.peak_intensity < 0.5 * good.peak_intensity


@pytest.mark.slow
def test_scene_echo_puts_a_facet_where_the_geometry_says():
    from anisoterrain.sar import radar_geometry as geometry

    z = np.zeros((16, 16))
    strength = np.zeros_like(z)
    strength[9, 4] = 1.0  # one facet shines
    radar = Radar()
    echo = scene_echo(z, 2.0, radar, strength=strength, seed=1)
    assert echo.attrs["scatterers"] == 1
    geo = geometry(z, 2.0, altitude=radar.altitude, incidence=radar.incidence)
    irf = impulse_response(range_doppler(echo))
    assert abs(irf.peak_azimuth - float(geo.azimuth[9, 4])) < 0.2
    assert abs(irf.peak_range - float(geo.slant_range[9, 4])) < 0.1
    # the amplitude is sqrt(sigma0 * area): the focused peak scales with it
    twice = impulse_response(range_doppler(scene_echo(z, 2.0, radar, strength=4 * strength, seed=1)))
    assert math.isclose(twice.peak_intensity / irf.peak_intensity, 4.0, rel_tol=1e-3)


def test_scene_echo_phases_are_seeded_and_uniform():
    from anisoterrain._shared._core import normals

    z = np.zeros((6, 6))
    radar = Radar(beam="rect")
    a = scene_echo(z, 2.0, radar, seed=5, pulses=64)
    np.testing.assert_array_equal(a.values, scene_echo(z, 2.0, radar, seed=5, pulses=64).values)
    assert not np.array_equal(a.values, scene_echo(z, 2.0, radar, seed=6, pulses=64).values)
    g = normals(5, 8, (0, 0, 200, 200), 2)
    phase = np.arctan2(g[..., 1], g[..., 0]).ravel()
    # uniform on (-pi, pi]: mean resultant length ~ 1 / sqrt(N), quarters equally filled
    assert abs(np.mean(np.exp(1j * phase))) < 4 / math.sqrt(phase.size)
    counts = np.histogram(phase, bins=4, range=(-math.pi, math.pi))[0]
    assert np.all(np.abs(counts / phase.size - 0.25) < 4 * math.sqrt(0.25 * 0.75 / phase.size))


def test_radar_properties_and_errors():
    radar = Radar()
    assert math.isclose(radar.wavelength, C / 5.405e9)
    assert math.isclose(radar.doppler_bandwidth, 0.886 * 2 * radar.speed / radar.antenna_length, rel_tol=1e-5)
    assert math.isclose(radar.azimuth_resolution, radar.antenna_length / 2, rel_tol=1e-5)
    assert Radar.from_attrs(radar.to_attrs()) == radar
    for kwargs, message in [
        (dict(prf=1000.0), "prf must exceed the Doppler bandwidth"),
        (dict(sampling_rate=40e6), "sampling_rate must exceed"),
        (dict(bandwidth=-1.0), "bandwidth must be"),
        (dict(beam="gauss"), "beam must be one of"),
        (dict(incidence=90.0), "incidence must be a finite number in"),
        (dict(antenna_length=0.01), "antenna_length must exceed"),
    ]:
        with pytest.raises(ValueError, match=message):
            Radar(**kwargs)
    with pytest.raises(ValueError, match="targets must have shape"):
        point_echo(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="method must be"):
        point_echo([(0.0, radar.scene_range)], method="fast")
    with pytest.raises(ValueError, match="pulses must be an integer"):
        point_echo([(0.0, radar.scene_range)], pulses=0)
    echo = point_echo([(0.0, radar.scene_range)], Radar(beam="rect"), pulses=32)
    with pytest.raises(ValueError, match="doppler_bandwidth must be at most"):
        range_doppler(echo, doppler_bandwidth=1e5)
    with pytest.raises(ValueError, match="weighting must be"):
        range_doppler(echo, weighting="no-such-window")
    with pytest.raises(ValueError, match="do not describe a radar"):
        range_doppler(xr.DataArray(echo.values, dims=echo.dims, coords=echo.coords))


def test_analyze_cut_on_a_known_sinc():
    from scipy.integrate import quad

    x = np.linspace(-30, 30, 6001)
    cut = analyze_cut(np.sinc(x) ** 2, x[1] - x[0])
    assert abs(cut.resolution - 0.886) < 1e-3
    assert abs(cut.pslr + 13.26) < 0.01
    main = 2 * quad(lambda t: np.sinc(t) ** 2, 0, 1)[0]
    side = 2 * sum(quad(lambda t: np.sinc(t) ** 2, k, k + 1)[0] for k in range(1, 30))
    assert abs(cut.islr - 10 * math.log10(side / main)) < 0.02


@pytest.mark.parametrize("name", ["anisoterrain.sar.echo", "anisoterrain.sar.focus", "anisoterrain.sar.irf"])
def test_docstring_examples(name):
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0
